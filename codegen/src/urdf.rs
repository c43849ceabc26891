//! URDF robot descriptions: a serial chain of six revolute/continuous joints read into a
//! [`Robot`] of the [`DhConvention::Urdf`] convention.
//!
//! # Parser
//!
//! Our own reader on the `roxmltree` crate (a read-only XML tree with no dependencies of its
//! own, no DTD or entity expansion, and text positions for every node), not `urdf-rs`: every
//! error here names the file, the LINE, the element and its `name` attribute, e.g.
//! `robots/x.urdf:42: <joint name="elbow">: <limit> attribute effort = "abc" is not a number`,
//! which `urdf-rs` cannot (it keeps no positions).
//!
//! # What is read
//!
//! * `<robot name>` → [`Robot::name`].
//! * `<link>` with an optional `<inertial>`: `<origin xyz rpy>` (the centre of mass and the axes
//!   of the inertia tensor), `<mass value>`, `<inertia ixx ixy ixz iyy iyz izz>` (about the
//!   centre of mass). A link without `<inertial>`, or with mass 0, is massless. `<visual>`,
//!   `<collision>` are ignored.
//! * `<joint type>` of type `revolute`, `continuous` or `fixed` (`prismatic`, `floating`,
//!   `planar` and `<mimic>` are errors), with `<parent link>`, `<child link>`,
//!   `<origin xyz rpy>` (default identity; R = Rz(yaw)·Ry(pitch)·Rx(roll)), `<axis xyz>` (default
//!   `1 0 0` as in the URDF specification; any direction, normalised), `<limit effort velocity
//!   lower upper>` (required on actuated joints; `lower`/`upper` default 0 and give
//!   [`crate::Joint::position_limit`] for `revolute`, `None` for `continuous`), `<dynamics damping
//!   friction>` → viscous and Coulomb friction (default 0).
//! * Project-specific elements in the namespace [`NAMESPACE`] (a URDF tool ignores them):
//!   `<codegen:source>` text → [`Robot::source`] (runs of white space, newlines included, become
//!   one space), `<codegen:chain base="…" tip="…"/>` (either attribute optional),
//!   `<codegen:gravity xyz="…"/>` (default `0 0 -9.81` m/s²) and
//!   `<codegen:coulomb-velocity-scale value="…"/>` (default
//!   [`crate::robot::DEFAULT_COULOMB_VELOCITY_SCALE`]). URDF has no rotor inertia: armature is 0.
//!
//! # The chain
//!
//! The links and joints must form one tree (every link the child of at most one joint, one root,
//! no loop, every referenced link defined). The arm is the path from the base link (default: the
//! root) to the tip link (default: the only leaf; with several leaves, name it with
//! `<codegen:chain tip>` or [`Robot::from_urdf_str_with_chain`]); it must hold exactly six
//! actuated joints. Links hanging off the path by fixed joints only are rigidly part of the link
//! they hang from and are merged into it (mass, centre of mass and inertia combined by the
//! parallel-axis theorem, in that link's frame); a branch with an actuated joint is an error (not
//! a serial chain); what hangs off the base link is part of the fixed base and ignored.
//!
//! Each actuated joint's frame is turned so that its axis is +z (child link frame · R_a with
//! R_a·z = axis): the joint origin becomes C·R_a, and the link's inertials and the next joint's
//! origin are re-expressed in the turned frame. Fixed joints between actuated joints are folded
//! into the next joint's origin, and those after the last actuated joint into
//! [`Robot::flange`]. Every rotation entry within [`SNAP_TOLERANCE`] of 0 or ±1 (and every
//! factor's cos/sin) is snapped to the exact value — `1.570796327` is π/2 — and every
//! translation component below [`TRANSLATION_SNAP`] m to 0, so the structural zeros of
//! right-angle frames survive into the generated code.

use std::collections::HashMap;

use roxmltree::{Document, Node};

use crate::robot::{
    Checker, DOF, DhConvention, Joint, Link, MAX_ANGLE, MAX_COULOMB_VELOCITY_SCALE, MAX_EFFORT,
    MAX_GRAVITY, MAX_INERTIA, MAX_LENGTH, MAX_MASS, MAX_NAME_CHARS, MAX_SOURCE_CHARS,
    MAX_VELOCITY_LIMIT, MAX_VISCOUS_FRICTION, MIN_COULOMB_VELOCITY_SCALE, Robot, RobotError,
    Transform, check_inertia,
};

/// Namespace URI of the project-specific elements (`xmlns:codegen="urn:ur5-fgstsm:codegen"`).
pub const NAMESPACE: &str = "urn:ur5-fgstsm:codegen";

/// Rotation entries (and cos/sin of rpy angles) within this of 0 or ±1 are snapped exactly.
pub const SNAP_TOLERANCE: f64 = 1e-9;

/// Translation components (m) of magnitude below this are snapped to 0.
pub const TRANSLATION_SNAP: f64 = 1e-9;

/// Default gravity of a URDF robot (m/s², base frame; URDF's z points up).
pub const DEFAULT_GRAVITY: [f64; 3] = [0.0, 0.0, -9.81];

/// `v` snapped to exactly 0, 1 or −1 when within [`SNAP_TOLERANCE`] of it.
pub fn snap(v: f64) -> f64 {
    for target in [0.0, 1.0, -1.0] {
        if (v - target).abs() <= SNAP_TOLERANCE {
            return target;
        }
    }
    v
}

/// Every entry of `r` [`snap`]ped.
pub fn snap_rotation(r: [[f64; 3]; 3]) -> [[f64; 3]; 3] {
    r.map(|row| row.map(snap))
}

fn snap_translation(p: [f64; 3]) -> [f64; 3] {
    p.map(|v| if v.abs() < TRANSLATION_SNAP { 0.0 } else { v })
}

fn mat_mul(a: &[[f64; 3]; 3], b: &[[f64; 3]; 3]) -> [[f64; 3]; 3] {
    std::array::from_fn(|i| {
        std::array::from_fn(|j| a[i][0] * b[0][j] + a[i][1] * b[1][j] + a[i][2] * b[2][j])
    })
}

fn transpose(a: &[[f64; 3]; 3]) -> [[f64; 3]; 3] {
    std::array::from_fn(|i| std::array::from_fn(|j| a[j][i]))
}

/// R = Rz(yaw)·Ry(pitch)·Rx(roll) for URDF's `rpy = [roll, pitch, yaw]` (rad), each factor's
/// cos/sin and the product [`snap`]ped.
pub fn rpy_rotation(rpy: [f64; 3]) -> [[f64; 3]; 3] {
    let cs = |a: f64| (snap(a.cos()), snap(a.sin()));
    let (cr, sr) = cs(rpy[0]);
    let (cp, sp) = cs(rpy[1]);
    let (cy, sy) = cs(rpy[2]);
    let rx = [[1.0, 0.0, 0.0], [0.0, cr, -sr], [0.0, sr, cr]];
    let ry = [[cp, 0.0, sp], [0.0, 1.0, 0.0], [-sp, 0.0, cp]];
    let rz = [[cy, -sy, 0.0], [sy, cy, 0.0], [0.0, 0.0, 1.0]];
    snap_rotation(mat_mul(&rz, &mat_mul(&ry, &rx)))
}

/// The rotation R_a (snapped) of least angle with R_a·z = `axis` (a unit vector); a turn by π
/// about x for `axis` = −z.
pub fn axis_rotation(axis: [f64; 3]) -> [[f64; 3]; 3] {
    let [x, y, z] = axis;
    if z <= -1.0 + 1e-12 {
        return [[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]];
    }
    // Rodrigues with v = z × a = (−y, x, 0), cos = z: R = 1 + [v]× + [v]×²/(1 + z)
    let k = 1.0 / (1.0 + z);
    snap_rotation([
        [1.0 - k * x * x, -k * x * y, x],
        [-k * x * y, 1.0 - k * y * y, y],
        [-x, -y, z],
    ])
}

/// A rigid body: mass, centre of mass and inertia about it, in some frame (a massless body has
/// mass 0 and contributes nothing).
#[derive(Clone, Copy, Debug)]
struct Body {
    mass: f64,
    com: [f64; 3],
    inertia: [[f64; 3]; 3],
}

impl Body {
    const NONE: Body = Body {
        mass: 0.0,
        com: [0.0; 3],
        inertia: [[0.0; 3]; 3],
    };

    /// This body (given in a child frame) in the parent frame of `t`.
    fn moved(&self, t: &Transform) -> Body {
        Body {
            mass: self.mass,
            com: t.apply(self.com),
            inertia: t.rotate_tensor(&self.inertia),
        }
    }

    /// The union of two bodies given in the same frame (parallel-axis theorem).
    fn merged(&self, other: &Body) -> Body {
        if other.mass == 0.0 {
            return *self;
        }
        if self.mass == 0.0 {
            return *other;
        }
        let total = self.mass + other.mass;
        let com: [f64; 3] =
            std::array::from_fn(|k| (self.mass * self.com[k] + other.mass * other.com[k]) / total);
        let mut inertia = [[0.0; 3]; 3];
        for b in [self, other] {
            let r: [f64; 3] = std::array::from_fn(|k| b.com[k] - com[k]);
            let rr = r[0] * r[0] + r[1] * r[1] + r[2] * r[2];
            for i in 0..3 {
                for j in 0..3 {
                    let delta = if i == j { rr } else { 0.0 };
                    inertia[i][j] += b.inertia[i][j] + b.mass * (delta - r[i] * r[j]);
                }
            }
        }
        Body {
            mass: total,
            com,
            inertia,
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Kind {
    Revolute,
    Continuous,
    Fixed,
}

struct UrdfLink<'a, 'i> {
    name: &'a str,
    node: Node<'a, 'i>,
    body: Body,
}

struct UrdfJoint<'a, 'i> {
    name: &'a str,
    node: Node<'a, 'i>,
    kind: Kind,
    parent: usize,
    child: usize,
    origin: Transform,
    axis: [f64; 3],
    /// effort, velocity, lower, upper (actuated joints only)
    limit: [f64; 4],
    damping: f64,
    friction: f64,
}

struct Reader<'a, 'i> {
    origin: &'a str,
    doc: &'a Document<'i>,
}

/// The element as errors show it: `<joint name="elbow">` (the name escaped as in Rust debug
/// output, so control characters cannot break the message).
fn describe(node: Node<'_, '_>) -> String {
    let tag = node.tag_name().name();
    match node.attribute("name") {
        Some(name) => format!("<{tag} name={name:?}>"),
        None => format!("<{tag}>"),
    }
}

impl<'a, 'i> Reader<'a, 'i> {
    fn line(&self, node: Node<'_, '_>) -> u32 {
        self.doc.text_pos_at(node.range().start).row
    }

    /// An error at `node`'s line, attributed to `owner` (the named link/joint/robot element).
    fn error(&self, node: Node<'_, '_>, owner: Node<'_, '_>, message: String) -> RobotError {
        RobotError::Urdf {
            origin: self.origin.to_string(),
            line: self.line(node),
            element: describe(owner),
            message,
        }
    }

    /// A validator error ([`RobotError::Invalid`]) re-placed at `node`'s line and `owner`.
    fn relocate(&self, node: Node<'_, '_>, owner: Node<'_, '_>, e: RobotError) -> RobotError {
        match e {
            RobotError::Invalid {
                field,
                value,
                reason,
                ..
            } => self.error(node, owner, format!("{field} = {value}: {reason}")),
            other => other,
        }
    }

    fn checker(&self) -> Checker<'a> {
        Checker::new(self.origin)
    }

    fn tag(node: Node<'_, '_>) -> String {
        format!("<{}>", node.tag_name().name())
    }

    /// The attribute `attr` of `node` as `N` numbers; `default` when absent.
    fn numbers<const N: usize>(
        &self,
        node: Node<'_, '_>,
        owner: Node<'_, '_>,
        attr: &str,
        default: Option<[f64; N]>,
    ) -> Result<[f64; N], RobotError> {
        let where_ = if node == owner {
            format!("attribute {attr}")
        } else {
            format!("{} attribute {attr}", Self::tag(node))
        };
        let Some(text) = node.attribute(attr) else {
            return default.ok_or_else(|| self.error(node, owner, format!("{where_} is missing")));
        };
        let words: Vec<&str> = text.split_whitespace().collect();
        if words.len() != N {
            return Err(self.error(
                node,
                owner,
                format!(
                    "{where_} = {text:?}: expected {N} number{}, found {}",
                    if N == 1 { "" } else { "s" },
                    words.len()
                ),
            ));
        }
        let mut out = [0.0; N];
        for (k, w) in words.iter().enumerate() {
            out[k] = match w.parse::<f64>() {
                Ok(v) if v.is_finite() => v,
                _ => {
                    return Err(self.error(
                        node,
                        owner,
                        format!("{where_} = {text:?}: {w:?} is not a finite number"),
                    ));
                }
            };
        }
        Ok(out)
    }

    fn number(
        &self,
        node: Node<'_, '_>,
        owner: Node<'_, '_>,
        attr: &str,
        default: Option<f64>,
    ) -> Result<f64, RobotError> {
        Ok(self.numbers::<1>(node, owner, attr, default.map(|d| [d]))?[0])
    }

    /// The only child element named `tag` (no namespace), if any; a second one is an error.
    fn child(&self, node: Node<'a, 'i>, tag: &str) -> Result<Option<Node<'a, 'i>>, RobotError> {
        let mut found = None;
        for c in node
            .children()
            .filter(|c| c.is_element() && c.tag_name().namespace().is_none())
            .filter(|c| c.tag_name().name() == tag)
        {
            if let Some(first) = found {
                return Err(self.error(
                    c,
                    node,
                    format!(
                        "a second <{tag}> (only one is allowed; the first is on line {})",
                        self.line(first)
                    ),
                ));
            }
            found = Some(c);
        }
        Ok(found)
    }

    /// `<origin xyz rpy>` (identity when absent), bounded and snapped.
    fn origin_of(&self, node: Node<'a, 'i>, owner: Node<'_, '_>) -> Result<Transform, RobotError> {
        let Some(o) = self.child(node, "origin")? else {
            return Ok(Transform::IDENTITY);
        };
        let xyz = self.numbers(o, owner, "xyz", Some([0.0; 3]))?;
        let rpy = self.numbers(o, owner, "rpy", Some([0.0; 3]))?;
        let check = self.checker();
        check
            .magnitude("", "<origin> xyz", &xyz, MAX_LENGTH, "m")
            .and_then(|()| check.magnitude("", "<origin> rpy", &rpy, MAX_ANGLE, "rad"))
            .map_err(|e| self.relocate(o, owner, e))?;
        Ok(Transform {
            rotation: rpy_rotation(rpy),
            translation: snap_translation(xyz),
        })
    }

    fn name_of(&self, node: Node<'a, 'i>) -> Result<&'a str, RobotError> {
        node.attribute("name")
            .ok_or_else(|| self.error(node, node, "attribute name is missing".into()))
    }

    fn link(&self, node: Node<'a, 'i>) -> Result<UrdfLink<'a, 'i>, RobotError> {
        let name = self.name_of(node)?;
        let mut body = Body::NONE;
        if let Some(inertial) = self.child(node, "inertial")? {
            let frame = self.origin_of(inertial, node)?;
            let Some(mass_node) = self.child(inertial, "mass")? else {
                return Err(self.error(inertial, node, "<inertial> has no <mass>".into()));
            };
            let mass = self.number(mass_node, node, "value", None)?;
            if mass < 0.0 {
                return Err(self.error(
                    mass_node,
                    node,
                    format!("<mass> value = {mass}: a mass must not be negative"),
                ));
            }
            self.checker()
                .bounded("", "<mass> value", mass, true, MAX_MASS, "kg")
                .map_err(|e| self.relocate(mass_node, node, e))?;
            let Some(inertia_node) = self.child(inertial, "inertia")? else {
                return Err(self.error(inertial, node, "<inertial> has no <inertia>".into()));
            };
            let mut v = [0.0; 6];
            for (k, attr) in ["ixx", "ixy", "ixz", "iyy", "iyz", "izz"]
                .iter()
                .enumerate()
            {
                v[k] = self.number(inertia_node, node, attr, None)?;
            }
            let [xx, xy, xz, yy, yz, zz] = v;
            let inertia = [[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]];
            self.checker()
                .magnitude("", "<inertia>", &v, MAX_INERTIA, "kg·m²")
                .map_err(|e| self.relocate(inertia_node, node, e))?;
            if mass > 0.0 {
                check_inertia(&inertia).map_err(|reason| {
                    self.error(
                        inertia_node,
                        node,
                        format!(
                            "<inertia> ixx={xx} ixy={xy} ixz={xz} iyy={yy} iyz={yz} izz={zz}: {reason}"
                        ),
                    )
                })?;
                // the inertial frame's origin is the centre of mass; its axes are those of I
                body = Body {
                    mass,
                    com: frame.translation,
                    inertia: frame.rotate_tensor(&inertia),
                };
            }
        }
        Ok(UrdfLink { name, node, body })
    }

    fn joint(
        &self,
        node: Node<'a, 'i>,
        links: &HashMap<&str, usize>,
    ) -> Result<UrdfJoint<'a, 'i>, RobotError> {
        let name = self.name_of(node)?;
        let Some(kind) = node.attribute("type") else {
            return Err(self.error(node, node, "attribute type is missing".into()));
        };
        let kind = match kind {
            "revolute" => Kind::Revolute,
            "continuous" => Kind::Continuous,
            "fixed" => Kind::Fixed,
            "prismatic" | "floating" | "planar" => {
                return Err(self.error(
                    node,
                    node,
                    format!(
                        "unsupported joint type {kind:?}: only revolute, continuous and fixed \
                         joints are supported"
                    ),
                ));
            }
            other => {
                return Err(self.error(node, node, format!("unknown joint type {other:?}")));
            }
        };
        let link_of = |tag: &str| -> Result<usize, RobotError> {
            let Some(c) = self.child(node, tag)? else {
                return Err(self.error(node, node, format!("<{tag} link=…> is missing")));
            };
            let Some(l) = c.attribute("link") else {
                return Err(self.error(c, node, format!("<{tag}> attribute link is missing")));
            };
            links.get(l).copied().ok_or_else(|| {
                self.error(
                    c,
                    node,
                    format!("<{tag}> link = {l:?}: no <link name={l:?}> is defined"),
                )
            })
        };
        let parent = link_of("parent")?;
        let child = link_of("child")?;
        if parent == child {
            return Err(self.error(
                node,
                node,
                "parent and child are the same link (a loop)".into(),
            ));
        }
        let origin = self.origin_of(node, node)?;
        let mut axis = [0.0, 0.0, 1.0];
        let mut limit = [0.0; 4];
        let (mut damping, mut friction) = (0.0, 0.0);
        if kind != Kind::Fixed {
            if let Some(m) = self.child(node, "mimic")? {
                return Err(self.error(
                    m,
                    node,
                    "<mimic> is not supported: every actuated joint must be independent".into(),
                ));
            }
            let a = match self.child(node, "axis")? {
                Some(a) => (a, self.numbers(a, node, "xyz", Some([1.0, 0.0, 0.0]))?),
                None => (node, [1.0, 0.0, 0.0]),
            };
            let norm = (a.1[0] * a.1[0] + a.1[1] * a.1[1] + a.1[2] * a.1[2]).sqrt();
            if norm <= 1e-9 {
                return Err(self.error(
                    a.0,
                    node,
                    format!("<axis> xyz = {:?}: the axis must not be zero", a.1),
                ));
            }
            axis = a.1.map(|v| snap(v / norm));
            let Some(l) = self.child(node, "limit")? else {
                return Err(self.error(
                    node,
                    node,
                    "an actuated joint needs <limit effort=… velocity=…>".into(),
                ));
            };
            let effort = self.number(l, node, "effort", None)?;
            let velocity = self.number(l, node, "velocity", None)?;
            let check = self.checker();
            check
                .bounded("", "<limit> effort", effort, false, MAX_EFFORT, "N·m")
                .and_then(|()| {
                    check.bounded(
                        "",
                        "<limit> velocity",
                        velocity,
                        false,
                        MAX_VELOCITY_LIMIT,
                        "rad/s",
                    )
                })
                .map_err(|e| self.relocate(l, node, e))?;
            let (mut lower, mut upper) = (0.0, 0.0);
            if kind == Kind::Revolute {
                lower = self.number(l, node, "lower", Some(0.0))?;
                upper = self.number(l, node, "upper", Some(0.0))?;
                check
                    .magnitude("", "<limit> lower/upper", &[lower, upper], MAX_ANGLE, "rad")
                    .map_err(|e| self.relocate(l, node, e))?;
                if lower >= upper {
                    return Err(self.error(
                        l,
                        node,
                        format!(
                            "<limit> lower = {lower}, upper = {upper}: the lower limit must be \
                             below the upper limit (a revolute joint without limits is \
                             type=\"continuous\")"
                        ),
                    ));
                }
            }
            limit = [effort, velocity, lower, upper];
            if let Some(d) = self.child(node, "dynamics")? {
                damping = self.number(d, node, "damping", Some(0.0))?;
                friction = self.number(d, node, "friction", Some(0.0))?;
                check
                    .bounded(
                        "",
                        "<dynamics> damping",
                        damping,
                        true,
                        MAX_VISCOUS_FRICTION,
                        "N·m·s/rad",
                    )
                    .and_then(|()| {
                        check.bounded("", "<dynamics> friction", friction, true, MAX_EFFORT, "N·m")
                    })
                    .map_err(|e| self.relocate(d, node, e))?;
            }
        }
        Ok(UrdfJoint {
            name,
            node,
            kind,
            parent,
            child,
            origin,
            axis,
            limit,
            damping,
            friction,
        })
    }
}

/// Runs of white space (newlines included) collapsed to one space, ends trimmed.
fn collapse_whitespace(text: &str) -> String {
    text.split_whitespace().collect::<Vec<_>>().join(" ")
}

impl Robot {
    /// Parses and validates a URDF robot description held in memory (module docs of
    /// [`crate::urdf`]); `origin` names it in errors. The chain runs from the root link (or
    /// `<codegen:chain base>`) to the only leaf link (or `<codegen:chain tip>`).
    pub fn from_urdf_str(text: &str, origin: &str) -> Result<Robot, RobotError> {
        Robot::from_urdf_str_with_chain(text, origin, None, None)
    }

    /// [`Robot::from_urdf_str`] with the chain's base and tip links named by the caller
    /// (`None`: the file's `<codegen:chain>`, else the root link / the only leaf link).
    pub fn from_urdf_str_with_chain(
        text: &str,
        origin: &str,
        base: Option<&str>,
        tip: Option<&str>,
    ) -> Result<Robot, RobotError> {
        let doc = Document::parse(text).map_err(|e| RobotError::Urdf {
            origin: origin.to_string(),
            line: e.pos().row,
            element: "XML".to_string(),
            message: format!("not well-formed: {e}"),
        })?;
        let r = Reader { origin, doc: &doc };
        read(&r, base, tip)
    }
}

fn read(r: &Reader<'_, '_>, base: Option<&str>, tip: Option<&str>) -> Result<Robot, RobotError> {
    let root = r.doc.root_element();
    if root.tag_name().name() != "robot" || root.tag_name().namespace().is_some() {
        return Err(r.error(
            root,
            root,
            "the root element must be <robot> (is this a URDF file?)".into(),
        ));
    }
    let Some(name) = root.attribute("name") else {
        return Err(r.error(root, root, "attribute name is missing".into()));
    };
    let check = r.checker();
    check
        .text("name", name, MAX_NAME_CHARS)
        .map_err(|e| r.relocate(root, root, e))?;

    let mut source = String::new();
    let mut chain: (Option<&str>, Option<&str>) = (None, None);
    let mut chain_node = root;
    let mut gravity = DEFAULT_GRAVITY;
    let mut coulomb_velocity_scale = crate::robot::DEFAULT_COULOMB_VELOCITY_SCALE;
    let mut link_nodes = Vec::new();
    let mut joint_nodes = Vec::new();
    for c in root.children().filter(|c| c.is_element()) {
        let tag = c.tag_name();
        match (tag.namespace(), tag.name()) {
            (None, "link") => link_nodes.push(c),
            (None, "joint") => joint_nodes.push(c),
            (Some(NAMESPACE), "source") => {
                source = collapse_whitespace(c.text().unwrap_or_default());
                if c.children().any(|n| n.is_element()) {
                    return Err(r.error(c, c, "<codegen:source> must hold text only".into()));
                }
                check
                    .text("<codegen:source>", &source, MAX_SOURCE_CHARS)
                    .map_err(|e| r.relocate(c, c, e))?;
            }
            (Some(NAMESPACE), "chain") => {
                chain = (c.attribute("base"), c.attribute("tip"));
                chain_node = c;
            }
            (Some(NAMESPACE), "gravity") => {
                gravity = r.numbers(c, c, "xyz", None)?;
                let norm = gravity.iter().map(|g| g * g).sum::<f64>().sqrt();
                if norm > MAX_GRAVITY {
                    return Err(r.error(
                        c,
                        c,
                        format!(
                            "xyz = {gravity:?}: |gravity| = {norm:e} m/s² exceeds the bound \
                             {MAX_GRAVITY:e} m/s²"
                        ),
                    ));
                }
            }
            (Some(NAMESPACE), "coulomb-velocity-scale") => {
                coulomb_velocity_scale = r.number(c, c, "value", None)?;
                check
                    .bounded(
                        "",
                        "value",
                        coulomb_velocity_scale,
                        false,
                        MAX_COULOMB_VELOCITY_SCALE,
                        "rad/s",
                    )
                    .map_err(|e| r.relocate(c, c, e))?;
                if coulomb_velocity_scale < MIN_COULOMB_VELOCITY_SCALE {
                    return Err(r.error(
                        c,
                        c,
                        format!(
                            "value = {coulomb_velocity_scale:?}: is below the bound \
                             {MIN_COULOMB_VELOCITY_SCALE:e} rad/s"
                        ),
                    ));
                }
            }
            (Some(NAMESPACE), other) => {
                return Err(r.error(
                    c,
                    c,
                    format!(
                        "unknown element <codegen:{other}> (known: source, chain, gravity, \
                         coulomb-velocity-scale)"
                    ),
                ));
            }
            _ => {} // material, transmission, gazebo, ros2_control, …
        }
    }

    // links
    let mut links: Vec<UrdfLink<'_, '_>> = Vec::new();
    let mut link_index: HashMap<&str, usize> = HashMap::new();
    for node in link_nodes {
        let link = r.link(node)?;
        if let Some(&k) = link_index.get(link.name) {
            return Err(r.error(
                node,
                node,
                format!(
                    "a second link of this name (the first is on line {})",
                    r.line(links[k].node)
                ),
            ));
        }
        link_index.insert(link.name, links.len());
        links.push(link);
    }
    if links.is_empty() {
        return Err(r.error(root, root, "the robot has no <link>".into()));
    }
    // joints
    let mut joints: Vec<UrdfJoint<'_, '_>> = Vec::new();
    let mut joint_names: HashMap<&str, usize> = HashMap::new();
    let mut parent_joint: Vec<Option<usize>> = vec![None; links.len()];
    let mut child_joints: Vec<Vec<usize>> = vec![Vec::new(); links.len()];
    for node in joint_nodes {
        let joint = r.joint(node, &link_index)?;
        if let Some(&k) = joint_names.get(joint.name) {
            return Err(r.error(
                node,
                node,
                format!(
                    "a second joint of this name (the first is on line {})",
                    r.line(joints[k].node)
                ),
            ));
        }
        if let Some(k) = parent_joint[joint.child] {
            return Err(r.error(
                node,
                node,
                format!(
                    "not a serial chain: link {:?} is already the child of <joint name={:?}> \
                     (line {}); a link has at most one parent joint (a loop or a closed chain)",
                    links[joint.child].name,
                    joints[k].name,
                    r.line(joints[k].node)
                ),
            ));
        }
        parent_joint[joint.child] = Some(joints.len());
        child_joints[joint.parent].push(joints.len());
        joint_names.insert(joint.name, joints.len());
        joints.push(joint);
    }
    // one tree
    let roots: Vec<usize> = (0..links.len())
        .filter(|&l| parent_joint[l].is_none())
        .collect();
    match roots.as_slice() {
        [] => {
            return Err(r.error(
                root,
                root,
                "not a serial chain: every link is the child of a joint, so the joints form a loop"
                    .into(),
            ));
        }
        [_] => {}
        [first, second, ..] => {
            return Err(r.error(
                links[*second].node,
                links[*second].node,
                format!(
                    "not a serial chain: several root links (no parent joint): {:?} (line {}) \
                     and this one; the links must form one tree",
                    links[*first].name,
                    r.line(links[*first].node)
                ),
            ));
        }
    }
    let root_link = roots[0];
    let mut reached = vec![false; links.len()];
    let mut stack = vec![root_link];
    while let Some(l) = stack.pop() {
        reached[l] = true;
        stack.extend(child_joints[l].iter().map(|&j| joints[j].child));
    }
    if let Some(l) = (0..links.len()).find(|&l| !reached[l]) {
        return Err(r.error(
            links[l].node,
            links[l].node,
            format!(
                "not a serial chain: this link is not connected to the root link {:?}: its \
                 joints form a loop",
                links[root_link].name
            ),
        ));
    }

    // base and tip
    let find = |name: &str, what: &str| -> Result<usize, RobotError> {
        link_index.get(name).copied().ok_or_else(|| {
            r.error(
                chain_node,
                chain_node,
                format!("the chain's {what} link {name:?} is not defined"),
            )
        })
    };
    let base = match base.or(chain.0) {
        Some(name) => find(name, "base")?,
        None => root_link,
    };
    let tip = match tip.or(chain.1) {
        Some(name) => find(name, "tip")?,
        None => {
            let mut leaves = Vec::new();
            let mut stack = vec![base];
            while let Some(l) = stack.pop() {
                if child_joints[l].is_empty() {
                    leaves.push(l);
                }
                stack.extend(child_joints[l].iter().map(|&j| joints[j].child));
            }
            leaves.sort_unstable();
            if leaves.len() != 1 {
                let names: Vec<String> = leaves
                    .iter()
                    .map(|&l| format!("{:?}", links[l].name))
                    .collect();
                return Err(r.error(
                    root,
                    root,
                    format!(
                        "the tip link is ambiguous: the tree has {} leaf links ({}); name it with \
                         <codegen:chain tip=\"…\"/>",
                        leaves.len(),
                        names.join(", ")
                    ),
                ));
            }
            leaves[0]
        }
    };
    // the path base → tip
    let mut path: Vec<usize> = Vec::new(); // joints, tip first
    let mut l = tip;
    while l != base {
        let Some(j) = parent_joint[l] else {
            return Err(r.error(
                links[tip].node,
                links[tip].node,
                format!(
                    "the tip link is not below the base link {:?}",
                    links[base].name
                ),
            ));
        };
        path.push(j);
        l = joints[j].parent;
    }
    path.reverse();
    let actuated: Vec<usize> = path
        .iter()
        .copied()
        .filter(|&j| joints[j].kind != Kind::Fixed)
        .collect();
    if actuated.len() != DOF {
        let names: Vec<String> = actuated
            .iter()
            .map(|&j| format!("{:?}", joints[j].name))
            .collect();
        return Err(r.error(
            links[tip].node,
            links[tip].node,
            format!(
                "the chain from {:?} to this tip link has {} actuated joints ({}); exactly {DOF} \
                 are required",
                links[base].name,
                actuated.len(),
                names.join(", ")
            ),
        ));
    }
    let on_path: Vec<bool> = {
        let mut v = vec![false; joints.len()];
        for &j in &path {
            v[j] = true;
        }
        v
    };

    // Every off-path subtree of a path link must be fixed; returns its bodies in link `l`'s frame.
    let off_path_body = |l: usize| -> Result<Body, RobotError> {
        let mut body = Body::NONE;
        let mut stack: Vec<(usize, Transform)> = child_joints[l]
            .iter()
            .filter(|&&j| !on_path[j])
            .map(|&j| (j, Transform::IDENTITY))
            .collect();
        while let Some((j, t)) = stack.pop() {
            let joint = &joints[j];
            if joint.kind != Kind::Fixed {
                return Err(r.error(
                    joint.node,
                    joint.node,
                    format!(
                        "not a serial chain: this actuated joint branches off the chain from {:?} \
                         to {:?}",
                        links[base].name, links[tip].name
                    ),
                ));
            }
            let t = compose(&t, &joint.origin);
            body = body.merged(&links[joint.child].body.moved(&t));
            stack.extend(child_joints[joint.child].iter().map(|&k| (k, t)));
        }
        Ok(body)
    };
    // base's off-path subtree: only checked (it is part of the fixed base)
    off_path_body(base)?;

    // Walk the path: bodies[k] in the turned frame of actuated joint k.
    let mut bodies = [Body::NONE; DOF];
    let mut origins = [Transform::IDENTITY; DOF];
    let mut owners = [root; DOF]; // the child link element of each actuated joint
    // maps the current path link's frame into the frame of the current body (base: base frame)
    let mut acc = Transform::IDENTITY;
    let mut k: Option<usize> = None;
    for &j in &path {
        let joint = &joints[j];
        let child = joint.child;
        if joint.kind == Kind::Fixed {
            acc = compose(&acc, &joint.origin);
        } else {
            let next = k.map_or(0, |k| k + 1);
            let ra = axis_rotation(joint.axis);
            let c = compose(&acc, &joint.origin);
            origins[next] = Transform {
                rotation: snap_rotation(mat_mul(&c.rotation, &ra)),
                translation: c.translation,
            };
            acc = Transform {
                rotation: transpose(&ra),
                translation: [0.0; 3],
            };
            k = Some(next);
            owners[next] = links[child].node;
        }
        // before the first actuated joint everything is part of the fixed base (checked only)
        let own = links[child].body.merged(&off_path_body(child)?);
        if let Some(k) = k {
            bodies[k] = bodies[k].merged(&own.moved(&acc));
        }
    }
    let flange = Transform {
        rotation: snap_rotation(acc.rotation),
        translation: snap_translation(acc.translation),
    };

    let mut robot_joints = Vec::with_capacity(DOF);
    for (i, &j) in actuated.iter().enumerate() {
        let joint = &joints[j];
        let [effort, velocity, lower, upper] = joint.limit;
        robot_joints.push(Joint {
            d: 0.0,
            a: 0.0,
            alpha: 0.0,
            offset: 0.0,
            position_limit: (joint.kind == Kind::Revolute).then_some([lower, upper]),
            velocity_limit: velocity,
            effort_limit: effort,
            armature: 0.0,
            viscous_friction: joint.damping,
            coulomb_friction: joint.friction,
            origin: Transform {
                rotation: origins[i].rotation,
                translation: snap_translation(origins[i].translation),
            },
        });
        check
            .magnitude(
                "",
                "joint origin xyz",
                &origins[i].translation,
                MAX_LENGTH,
                "m",
            )
            .map_err(|e| r.relocate(joint.node, joint.node, e))?;
    }
    let mut robot_links = Vec::with_capacity(DOF);
    for (i, b) in bodies.iter().enumerate() {
        let link = Link {
            mass: b.mass,
            com: b.com,
            inertia: b.inertia,
        };
        check.link("", &link).map_err(|e| match e {
            RobotError::Invalid {
                field,
                value,
                reason,
                ..
            } => r.error(
                owners[i],
                owners[i],
                format!(
                    "the body moved by <joint name={:?}> (this link and those fixed to it) has \
                     {field} {value}: {reason}",
                    joints[actuated[i]].name
                ),
            ),
            other => other,
        })?;
        robot_links.push(link);
    }
    Ok(Robot {
        name: name.to_string(),
        source,
        origin: r.origin.to_string(),
        convention: DhConvention::Urdf,
        gravity,
        coulomb_velocity_scale,
        joints: robot_joints
            .try_into()
            .expect("six actuated joints checked above"),
        links: robot_links.try_into().expect("six bodies"),
        flange,
    })
}

/// `a · b` with the rotation snapped.
fn compose(a: &Transform, b: &Transform) -> Transform {
    let t = a.compose(b);
    Transform {
        rotation: snap_rotation(t.rotation),
        translation: t.translation,
    }
}
