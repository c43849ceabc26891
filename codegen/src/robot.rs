//! Robot description files: the raw TOML format and the validated [`Robot`].
//!
//! A TOML file describes a serial arm of [`DOF`] revolute joints with Denavit–Hartenberg
//! kinematics and per-link rigid-body inertia. Raw (as written) and validated types are
//! different: only [`Robot::from_toml_str`] / [`Robot::from_file`] (and the URDF reader,
//! [`crate::urdf`]) produce a `Robot`, and every error names the file, the joint or link index
//! (or, for URDF, the line and element) and the field.
//!
//! # Physical bounds
//!
//! Every number must be finite and lie within generous physical bounds, so that no product the
//! generator folds (m·c·c, g·m·l, 1/v_s, …) can leave the range of `f64`:
//!
//! | quantity | bound |
//! |---|---|
//! | DH lengths `d`, `a`; each `com` coordinate | ≤ [`MAX_LENGTH`] = 100 m in magnitude |
//! | angles `alpha`, `offset`, `position-limit` | ≤ [`MAX_ANGLE`] = 100 rad in magnitude |
//! | link `mass` | > 0 and ≤ [`MAX_MASS`] = 10⁶ kg |
//! | each `inertia` entry, `armature` | ≤ [`MAX_INERTIA`] = 10⁶ kg·m² in magnitude |
//! | `gravity` (Euclidean norm) | ≤ [`MAX_GRAVITY`] = 10³ m/s² |
//! | `velocity-limit` | > 0 and ≤ [`MAX_VELOCITY_LIMIT`] = 10⁴ rad/s |
//! | `effort-limit`, `coulomb-friction` | ≤ [`MAX_EFFORT`] = 10⁷ N·m |
//! | `viscous-friction` | ≤ [`MAX_VISCOUS_FRICTION`] = 10⁷ N·m·s/rad |
//! | `coulomb-velocity-scale` | in [[`MIN_COULOMB_VELOCITY_SCALE`], [`MAX_COULOMB_VELOCITY_SCALE`]] = [10⁻⁶, 10³] rad/s |
//!
//! [`Robot::with_link_scaling`] and [`Robot::with_payload`] check their result against the
//! same bounds.

use std::path::Path;

use serde::Deserialize;

/// Number of joints every robot file must describe.
pub const DOF: usize = 6;

/// Denavit–Hartenberg convention of a robot file.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DhConvention {
    /// Standard (distal) DH: `T_i = Rz(q_i + offset_i)·Tz(d_i)·Tx(a_i)·Rx(α_i)`; joint i turns
    /// about z of frame i−1, link i carries frame i at its distal end.
    Standard,
    /// Modified (proximal, Craig) DH: `T_i = Rx(α_i)·Tx(a_i)·Rz(q_i + offset_i)·Tz(d_i)`; joint i
    /// turns about z of frame i, which link i carries.
    Modified,
    /// A general constant transform per joint, as URDF writes it (see [`crate::urdf`]):
    /// `T_i = C_i·Rz(q_i)` with `C_i` = [`Joint::origin`]; joint i turns about z of frame i
    /// (the axis was rotated onto +z at load time), which link i carries. The flange (tip link)
    /// frame is frame 6 · [`Robot::flange`]. The DH fields `d`, `a`, `alpha`, `offset` are 0.
    Urdf,
}

/// A constant rigid transform from a child frame to a parent frame: a point with coordinates
/// x in the child frame has coordinates `R·x + p` in the parent frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transform {
    /// Rotation R (row-major, orthonormal, det +1): the child axes in parent coordinates are its
    /// columns.
    pub rotation: [[f64; 3]; 3],
    /// Translation p (m): the child frame's origin in parent coordinates.
    pub translation: [f64; 3],
}

impl Transform {
    /// The identity transform.
    pub const IDENTITY: Transform = Transform {
        rotation: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        translation: [0.0; 3],
    };

    /// True if this is exactly the identity.
    pub fn is_identity(&self) -> bool {
        *self == Transform::IDENTITY
    }

    /// `self · other`: `other` maps a grandchild frame into the child frame of `self`.
    pub fn compose(&self, other: &Transform) -> Transform {
        let r = &self.rotation;
        let rotation = std::array::from_fn(|i| {
            std::array::from_fn(|j| (0..3).map(|k| r[i][k] * other.rotation[k][j]).sum())
        });
        Transform {
            rotation,
            translation: self.apply(other.translation),
        }
    }

    /// `R·x + p`: the parent coordinates of the child point `x`.
    pub fn apply(&self, x: [f64; 3]) -> [f64; 3] {
        let r = &self.rotation;
        std::array::from_fn(|i| {
            r[i][0] * x[0] + r[i][1] * x[1] + r[i][2] * x[2] + self.translation[i]
        })
    }

    /// `Rᵀ·(x − p)`: the child coordinates of the parent point `x`.
    pub fn apply_inverse(&self, x: [f64; 3]) -> [f64; 3] {
        let r = &self.rotation;
        let d: [f64; 3] = std::array::from_fn(|k| x[k] - self.translation[k]);
        std::array::from_fn(|i| r[0][i] * d[0] + r[1][i] * d[1] + r[2][i] * d[2])
    }

    /// `R·I·Rᵀ`: a tensor given in child axes, in parent axes.
    pub fn rotate_tensor(&self, inertia: &[[f64; 3]; 3]) -> [[f64; 3]; 3] {
        rotate_tensor(&self.rotation, inertia)
    }

    /// `Rᵀ·I·R`: a tensor given in parent axes, in child axes.
    pub fn rotate_tensor_inverse(&self, inertia: &[[f64; 3]; 3]) -> [[f64; 3]; 3] {
        let r = &self.rotation;
        let rt: [[f64; 3]; 3] = std::array::from_fn(|i| std::array::from_fn(|j| r[j][i]));
        rotate_tensor(&rt, inertia)
    }
}

/// `R·I·Rᵀ`, made exactly symmetric (the mean of the two off-diagonal results).
fn rotate_tensor(r: &[[f64; 3]; 3], inertia: &[[f64; 3]; 3]) -> [[f64; 3]; 3] {
    let full: [[f64; 3]; 3] = std::array::from_fn(|a| {
        std::array::from_fn(|b| {
            let mut v = 0.0;
            for x in 0..3 {
                for y in 0..3 {
                    v += r[a][x] * inertia[x][y] * r[b][y];
                }
            }
            v
        })
    });
    std::array::from_fn(|a| std::array::from_fn(|b| 0.5 * (full[a][b] + full[b][a])))
}

/// One validated joint: DH parameters, limits, rotor inertia and friction.
#[derive(Clone, Debug, PartialEq)]
pub struct Joint {
    /// DH link offset d (m).
    pub d: f64,
    /// DH link length a (m).
    pub a: f64,
    /// DH link twist α (rad).
    pub alpha: f64,
    /// Constant added to the joint angle, θ = q + offset (rad).
    pub offset: f64,
    /// Position limits [lo, hi] (rad), `None` for a continuous joint.
    pub position_limit: Option<[f64; 2]>,
    /// Velocity limit (rad/s), > 0.
    pub velocity_limit: f64,
    /// Effort (torque) limit (N·m), > 0.
    pub effort_limit: f64,
    /// Reflected rotor inertia added to M's diagonal (kg·m²), ≥ 0.
    pub armature: f64,
    /// Viscous friction coefficient F_v (N·m·s/rad), ≥ 0.
    pub viscous_friction: f64,
    /// Coulomb friction level F_c (N·m), ≥ 0.
    pub coulomb_friction: f64,
    /// [`DhConvention::Urdf`] only: the constant transform C_i from frame i−1 to the joint frame
    /// (frame i at q_i = 0), `T_i = C_i·Rz(q_i)`; the identity for DH files, which do not use it.
    pub origin: Transform,
}

/// One validated link: mass, centre of mass and inertia about the centre of mass, in the link's
/// frame (DH frame i; for [`DhConvention::Urdf`] the URDF link frame with its joint axis turned
/// onto +z, all links rigidly attached to it by fixed joints merged in).
#[derive(Clone, Debug, PartialEq)]
pub struct Link {
    /// Mass m (kg), > 0.
    pub mass: f64,
    /// Centre of mass in the link's DH frame (m).
    pub com: [f64; 3],
    /// Inertia tensor about the centre of mass, in the axes of the link's DH frame (kg·m²);
    /// symmetric positive definite and satisfying the triangle inequality.
    pub inertia: [[f64; 3]; 3],
}

/// A validated robot description.
#[derive(Clone, Debug, PartialEq)]
pub struct Robot {
    /// Human-readable name.
    pub name: String,
    /// Citation of the numbers.
    pub source: String,
    /// Where the description was read from (file path or a caller-given label).
    pub origin: String,
    /// DH convention of `joints`.
    pub convention: DhConvention,
    /// Gravitational acceleration in the base frame (m/s²), e.g. `[0, 0, −9.81]`.
    pub gravity: [f64; 3],
    /// Coulomb friction smoothing velocity v_s (rad/s): τ_c = F_c·tanh(q̇/v_s).
    pub coulomb_velocity_scale: f64,
    /// Joints 1..6, base to flange.
    pub joints: [Joint; DOF],
    /// Links 1..6, base to flange.
    pub links: [Link; DOF],
    /// The flange (tip link) frame in frame 6: forward kinematics report it and
    /// [`Robot::with_payload`] takes the payload's centre of mass in it. The identity for DH
    /// files; for URDF the fixed joints from the last actuated joint's child to the tip link.
    pub flange: Transform,
}

/// Everything that can be wrong with a robot description.
#[derive(Debug, thiserror::Error)]
pub enum RobotError {
    /// The file could not be read.
    #[error("{origin}: cannot read the robot file: {error}")]
    Io {
        /// File path.
        origin: String,
        /// Underlying error (in the message, so not also a `source` that `{:#}` would repeat).
        error: std::io::Error,
    },
    /// The TOML is malformed, has an unknown key, a missing key or a wrong type or length.
    #[error("{origin}: {message}")]
    Parse {
        /// File path or label.
        origin: String,
        /// The parser's message, which names the key and position.
        message: String,
    },
    /// A value is syntactically fine but physically or logically invalid.
    #[error("{origin}: {location}: field `{field}` = {value}: {reason}")]
    Invalid {
        /// File path or label.
        origin: String,
        /// `joint N`, `link N` (1-based) or `robot`.
        location: String,
        /// Field name as written in the file.
        field: String,
        /// The offending value, printed.
        value: String,
        /// Why it is rejected.
        reason: String,
    },
    /// Something is wrong in a URDF file: malformed XML, an unsupported construct, a malformed
    /// or out-of-bounds number, or a kinematic structure that is not a serial chain of six
    /// actuated joints. Printed as `origin:line: <element name="…">: message`.
    #[error("{origin}:{line}: {element}: {message}")]
    Urdf {
        /// File path or label.
        origin: String,
        /// 1-based line of the offending element (or of the XML syntax error).
        line: u32,
        /// The element with its name attribute as written, e.g. `<joint name="elbow">`
        /// (`XML` for a syntax error).
        element: String,
        /// What is wrong, naming the attribute or child element and its value.
        message: String,
    },
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields, rename_all = "kebab-case")]
struct RawRobot {
    name: String,
    #[serde(default)]
    source: String,
    convention: String,
    gravity: [f64; 3],
    #[serde(default)]
    coulomb_velocity_scale: Option<f64>,
    joint: Vec<RawJoint>,
    link: Vec<RawLink>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields, rename_all = "kebab-case")]
struct RawJoint {
    d: f64,
    a: f64,
    alpha: f64,
    #[serde(default)]
    offset: f64,
    #[serde(default)]
    position_limit: Option<[f64; 2]>,
    velocity_limit: f64,
    effort_limit: f64,
    #[serde(default)]
    armature: f64,
    #[serde(default)]
    viscous_friction: f64,
    #[serde(default)]
    coulomb_friction: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields, rename_all = "kebab-case")]
struct RawLink {
    mass: f64,
    com: [f64; 3],
    inertia: [[f64; 3]; 3],
}

/// Default Coulomb smoothing velocity (rad/s).
pub const DEFAULT_COULOMB_VELOCITY_SCALE: f64 = 0.01;

pub(crate) struct Checker<'a> {
    origin: &'a str,
}

impl Checker<'_> {
    pub(crate) fn new(origin: &str) -> Checker<'_> {
        Checker { origin }
    }

    pub(crate) fn invalid(
        &self,
        location: &str,
        field: &str,
        value: String,
        reason: &str,
    ) -> RobotError {
        RobotError::Invalid {
            origin: self.origin.to_string(),
            location: location.to_string(),
            field: field.to_string(),
            value,
            reason: reason.to_string(),
        }
    }

    pub(crate) fn finite(
        &self,
        location: &str,
        field: &str,
        values: &[f64],
    ) -> Result<(), RobotError> {
        match values.iter().find(|v| !v.is_finite()) {
            Some(v) => {
                Err(self.invalid(location, field, format!("{v}"), "must be a finite number"))
            }
            None => Ok(()),
        }
    }

    /// A free-text field (`name`, `source`) that reaches generated code and terminals: at most
    /// `max_chars` characters, no control characters (newline, NUL, …) and no invisible
    /// formatting or bidirectional-override characters; see [`is_unsafe_text_char`].
    pub(crate) fn text(
        &self,
        field: &str,
        value: &str,
        max_chars: usize,
    ) -> Result<(), RobotError> {
        let shown = || format!("{:?}", truncate_chars(value, 80));
        if value.trim().is_empty() {
            return Err(self.invalid("robot", field, shown(), "must not be empty"));
        }
        let n = value.chars().count();
        if n > max_chars {
            return Err(self.invalid(
                "robot",
                field,
                shown(),
                &format!("is {n} characters long; at most {max_chars} are allowed"),
            ));
        }
        if let Some(c) = value.chars().find(|&c| is_unsafe_text_char(c)) {
            return Err(self.invalid(
                "robot",
                field,
                shown(),
                &format!(
                    "contains the character {:?} (U+{:04X}); control, invisible formatting and \
                     bidirectional-override characters are not allowed",
                    c, c as u32
                ),
            ));
        }
        Ok(())
    }

    /// Finite and |v| ≤ `max` for every value; `unit` completes the message.
    pub(crate) fn magnitude(
        &self,
        location: &str,
        field: &str,
        values: &[f64],
        max: f64,
        unit: &str,
    ) -> Result<(), RobotError> {
        if let Some(v) = values.iter().find(|v| !v.is_finite()) {
            return Err(self.invalid(
                location,
                field,
                format!("{v}"),
                &format!("must be a finite number (bound: magnitude ≤ {max:e} {unit})"),
            ));
        }
        match values.iter().find(|v| v.abs() > max) {
            Some(v) => Err(self.invalid(
                location,
                field,
                format!("{v:?}"),
                &format!("magnitude exceeds the bound {max:e} {unit}"),
            )),
            None => Ok(()),
        }
    }

    /// Finite, > 0 (or ≥ 0 when `allow_zero`) and ≤ `max`.
    pub(crate) fn bounded(
        &self,
        location: &str,
        field: &str,
        v: f64,
        allow_zero: bool,
        max: f64,
        unit: &str,
    ) -> Result<(), RobotError> {
        if !v.is_finite() {
            return Err(self.invalid(
                location,
                field,
                format!("{v}"),
                &format!("must be a finite number (bound: ≤ {max:e} {unit})"),
            ));
        }
        if allow_zero {
            self.non_negative(location, field, v)?;
        } else {
            self.positive(location, field, v)?;
        }
        if v > max {
            return Err(self.invalid(
                location,
                field,
                format!("{v:?}"),
                &format!("exceeds the bound {max:e} {unit}"),
            ));
        }
        Ok(())
    }

    /// The physical bounds of a link (module docs, "Physical bounds").
    pub(crate) fn link(&self, location: &str, link: &Link) -> Result<(), RobotError> {
        self.bounded(location, "mass", link.mass, false, MAX_MASS, "kg")?;
        self.magnitude(location, "com", &link.com, MAX_LENGTH, "m")?;
        self.magnitude(
            location,
            "inertia",
            link.inertia.as_flattened(),
            MAX_INERTIA,
            "kg·m²",
        )?;
        check_inertia(&link.inertia).map_err(|reason| {
            self.invalid(location, "inertia", format!("{:?}", link.inertia), &reason)
        })
    }

    pub(crate) fn positive(&self, location: &str, field: &str, v: f64) -> Result<(), RobotError> {
        self.finite(location, field, &[v])?;
        if v > 0.0 {
            Ok(())
        } else {
            Err(self.invalid(location, field, format!("{v}"), "must be > 0"))
        }
    }

    pub(crate) fn non_negative(
        &self,
        location: &str,
        field: &str,
        v: f64,
    ) -> Result<(), RobotError> {
        self.finite(location, field, &[v])?;
        if v >= 0.0 {
            Ok(())
        } else {
            Err(self.invalid(location, field, format!("{v}"), "must be ≥ 0"))
        }
    }
}

/// Largest |d|, |a| and |com coordinate| (m).
pub const MAX_LENGTH: f64 = 100.0;
/// Largest |alpha|, |offset| and |position limit| (rad).
pub const MAX_ANGLE: f64 = 100.0;
/// Largest link mass (kg).
pub const MAX_MASS: f64 = 1e6;
/// Largest |inertia entry| and armature (kg·m²).
pub const MAX_INERTIA: f64 = 1e6;
/// Largest |gravity| (m/s²).
pub const MAX_GRAVITY: f64 = 1e3;
/// Largest velocity limit (rad/s).
pub const MAX_VELOCITY_LIMIT: f64 = 1e4;
/// Largest effort limit and Coulomb friction level (N·m).
pub const MAX_EFFORT: f64 = 1e7;
/// Largest viscous friction coefficient (N·m·s/rad).
pub const MAX_VISCOUS_FRICTION: f64 = 1e7;
/// Smallest Coulomb smoothing velocity (rad/s).
pub const MIN_COULOMB_VELOCITY_SCALE: f64 = 1e-6;
/// Largest Coulomb smoothing velocity (rad/s).
pub const MAX_COULOMB_VELOCITY_SCALE: f64 = 1e3;

/// Longest accepted `name` (characters).
pub const MAX_NAME_CHARS: usize = 200;
/// Longest accepted `source` citation (characters).
pub const MAX_SOURCE_CHARS: usize = 16_384;

/// True for characters a robot file's `name` or `source` may not contain: control characters
/// (C0, DEL, C1: newline, carriage return, tab, NUL, escape, …), the line and paragraph
/// separators U+2028/U+2029, zero-width and joiner characters U+200B–U+200F, the bidirectional
/// embedding/override/isolate controls U+202A–U+202E and U+2066–U+2069, the Arabic letter mark
/// U+061C, the word joiner and invisible operators U+2060–U+2064, and the byte-order mark U+FEFF.
pub fn is_unsafe_text_char(c: char) -> bool {
    c.is_control()
        || matches!(
            c,
            '\u{061C}'
                | '\u{200B}'..='\u{200F}'
                | '\u{2028}'..='\u{202E}'
                | '\u{2060}'..='\u{2064}'
                | '\u{2066}'..='\u{2069}'
                | '\u{FEFF}'
        )
}

fn truncate_chars(s: &str, n: usize) -> String {
    match s.char_indices().nth(n) {
        Some((i, _)) => format!("{}…", &s[..i]),
        None => s.to_string(),
    }
}

/// Rewrites an [`RobotError::Invalid`] as `f(location, field, value, reason)` returns it
/// (used to blame the input of a derived robot, e.g. the scale that made a link too heavy).
fn reattribute(
    e: RobotError,
    f: impl FnOnce(&str, &str, &str, &str) -> (String, String, String, String),
) -> RobotError {
    match e {
        RobotError::Invalid {
            origin,
            location,
            field,
            value,
            reason,
        } => {
            let (location, field, value, reason) = f(&location, &field, &value, &reason);
            RobotError::Invalid {
                origin,
                location,
                field,
                value,
                reason,
            }
        }
        other => other,
    }
}

/// Checks that `inertia` is a physically valid rotational inertia about a centre of mass:
/// symmetric, positive definite, and its principal moments satisfy the triangle inequality
/// `I_a + I_b ≥ I_c`. Returns a reason on failure.
pub fn check_inertia(inertia: &[[f64; 3]; 3]) -> Result<(), String> {
    let scale = inertia.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
    if scale == 0.0 {
        return Err("inertia is zero; a rigid link needs a positive definite inertia".into());
    }
    for (i, j) in [(0, 1), (0, 2), (1, 2)] {
        if (inertia[i][j] - inertia[j][i]).abs() > 1e-9 * scale {
            return Err(format!(
                "inertia is not symmetric: I[{i}][{j}] = {} but I[{j}][{i}] = {}",
                inertia[i][j], inertia[j][i]
            ));
        }
    }
    let m = nalgebra::Matrix3::from_fn(|i, j| 0.5 * (inertia[i][j] + inertia[j][i]));
    let mut eig: Vec<f64> = m.symmetric_eigenvalues().iter().copied().collect();
    eig.sort_by(f64::total_cmp);
    if eig[0] <= 0.0 {
        return Err(format!(
            "inertia is not positive definite (principal moments {:.6e}, {:.6e}, {:.6e})",
            eig[0], eig[1], eig[2]
        ));
    }
    if eig[0] + eig[1] < eig[2] * (1.0 - 1e-9) {
        return Err(format!(
            "principal moments {:.6e} + {:.6e} < {:.6e} violate the triangle inequality",
            eig[0], eig[1], eig[2]
        ));
    }
    Ok(())
}

impl Robot {
    /// Reads and validates a robot file.
    pub fn from_file(path: impl AsRef<Path>) -> Result<Robot, RobotError> {
        let path = path.as_ref();
        let origin = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|error| RobotError::Io {
            origin: origin.clone(),
            error,
        })?;
        Robot::from_str_with_extension(&text, &origin)
    }

    /// Parses and validates a robot description held in memory, as URDF when `origin` (a file
    /// path or label) ends in `.urdf` (any letter case) and as TOML otherwise: what
    /// [`Robot::from_file`] does after reading the file, for callers (build scripts, embedded
    /// copies) that hold the text and the file name.
    pub fn from_str_with_extension(text: &str, origin: &str) -> Result<Robot, RobotError> {
        if is_urdf_label(origin) {
            Robot::from_urdf_str(text, origin)
        } else {
            Robot::from_toml_str(text, origin)
        }
    }

    /// Parses and validates a robot description held in memory; `origin` names it in errors.
    pub fn from_toml_str(text: &str, origin: &str) -> Result<Robot, RobotError> {
        let raw: RawRobot = toml::from_str(text).map_err(|e| RobotError::Parse {
            origin: origin.to_string(),
            message: e.to_string().trim_end().to_string(),
        })?;
        validate(raw, origin)
    }

    /// Returns a copy with link i's mass × `mass_scale[i]` and its inertia about the centre of
    /// mass × `inertia_scale[i]` (centres of mass unchanged): the non-uniform model mismatch of
    /// docs/controllers.md §5 (U1).
    pub fn with_link_scaling(
        &self,
        mass_scale: &[f64; DOF],
        inertia_scale: &[f64; DOF],
    ) -> Result<Robot, RobotError> {
        let check = Checker {
            origin: &self.origin,
        };
        let mut out = self.clone();
        for (i, link) in out.links.iter_mut().enumerate() {
            let loc = format!("link {}", i + 1);
            check.positive(&loc, "mass-scale", mass_scale[i])?;
            check.positive(&loc, "inertia-scale", inertia_scale[i])?;
            link.mass *= mass_scale[i];
            for row in link.inertia.iter_mut() {
                for v in row.iter_mut() {
                    *v *= inertia_scale[i];
                }
            }
            // the scaled link must satisfy the file's bounds; blame the scale that broke it
            check.link(&loc, link).map_err(|e| {
                let scale = |field: &str| match field {
                    "mass" => ("mass-scale", mass_scale[i]),
                    _ => ("inertia-scale", inertia_scale[i]),
                };
                reattribute(e, |location, field, value, reason| {
                    let (name, factor) = scale(field);
                    (
                        location.to_string(),
                        name.to_string(),
                        format!("{factor:?}"),
                        format!("the scaled link {field} is {value}, which {reason}"),
                    )
                })
            })?;
        }
        Ok(out)
    }

    /// Returns a copy with each link's centre of mass moved by `com_shift[i]` (m, link DH
    /// frame); the second moments of its mass distribution about the centre of mass along the
    /// link axes, Σ_kk of Σ = ½·tr(I)·1 − I (Σ_xx = ∫ρx², …), multiplied by `axis_scale[i]`
    /// (I rebuilt as tr(Σ)·1 − Σ, so any positive scales keep the triangle inequality); and
    /// the result turned by the rotation vector `rotation[i]` (rad, axis × angle, link frame):
    /// I' = R·I·Rᵀ, which moves the products of inertia and keeps consistency. Together these
    /// perturb every one of a link's ten inertial parameters (Monte Carlo campaigns) while
    /// staying physically consistent; the result is still checked (positive definite, triangle
    /// inequality, file bounds) and an error names the link and the perturbation.
    pub fn with_link_perturbation(
        &self,
        com_shift: &[[f64; 3]; DOF],
        axis_scale: &[[f64; 3]; DOF],
        rotation: &[[f64; 3]; DOF],
    ) -> Result<Robot, RobotError> {
        let check = Checker {
            origin: &self.origin,
        };
        let mut out = self.clone();
        for (i, link) in out.links.iter_mut().enumerate() {
            let loc = format!("link {}", i + 1);
            check.finite(&loc, "com-shift", &com_shift[i])?;
            check.finite(&loc, "inertia-rotation", &rotation[i])?;
            for &s in &axis_scale[i] {
                check.positive(&loc, "inertia-axis-scale", s)?;
            }
            let half_trace = 0.5 * (0..3).map(|k| link.inertia[k][k]).sum::<f64>();
            let mut sigma = nalgebra::Matrix3::from_fn(|a, b| {
                let delta = if a == b { half_trace } else { 0.0 };
                delta - link.inertia[a][b]
            });
            for k in 0..3 {
                link.com[k] += com_shift[i][k];
                // Σ_kk scaled, and the products of Σ with it so Σ keeps its correlation
                for j in 0..3 {
                    sigma[(k, j)] *= axis_scale[i][k].sqrt();
                    sigma[(j, k)] *= axis_scale[i][k].sqrt();
                }
            }
            let r = nalgebra::Rotation3::new(nalgebra::Vector3::from(rotation[i]));
            let turned = r.matrix() * sigma * r.matrix().transpose();
            let trace = turned.trace();
            for a in 0..3 {
                for b in 0..3 {
                    let delta = if a == b { trace } else { 0.0 };
                    link.inertia[a][b] = delta - turned[(a, b)];
                }
            }
            check.link(&loc, link).map_err(|e| {
                reattribute(e, |location, field, value, reason| {
                    let (name, shown) = match field {
                        "com" => ("com-shift", format!("{:?}", com_shift[i])),
                        _ => (
                            "inertia-axis-scale",
                            format!(
                                "{:?} with inertia-rotation {:?}",
                                axis_scale[i], rotation[i]
                            ),
                        ),
                    };
                    (
                        location.to_string(),
                        name.to_string(),
                        shown,
                        format!("the perturbed link {field} is {value}, which {reason}"),
                    )
                })
            })?;
        }
        Ok(out)
    }

    /// Returns a copy with joint i's rotor inertia (armature, reflected through the gear, kg·m²)
    /// set to `armature[i]` (each finite, ≥ 0 and within the file bound).
    pub fn with_armature(&self, armature: &[f64; DOF]) -> Result<Robot, RobotError> {
        let check = Checker {
            origin: &self.origin,
        };
        let mut out = self.clone();
        for (i, joint) in out.joints.iter_mut().enumerate() {
            let loc = format!("joint {}", i + 1);
            check.bounded(&loc, "armature", armature[i], true, MAX_INERTIA, "kg·m²")?;
            joint.armature = armature[i];
        }
        Ok(out)
    }

    /// Returns a copy with a point mass `mass` (kg) rigidly fixed to the flange (link 6) at
    /// `com_in_flange` (m, flange frame: DH frame 6 for DH files, the tip link's frame for URDF,
    /// mapped into link 6's frame by [`Robot::flange`]). Link 6's mass, centre of mass and inertia
    /// about the new centre of mass are combined by the parallel-axis theorem. The payload's
    /// mass and position, and the combined link, must satisfy the file's bounds (module docs).
    pub fn with_payload(&self, mass: f64, com_in_flange: [f64; 3]) -> Result<Robot, RobotError> {
        let check = Checker {
            origin: &self.origin,
        };
        check.bounded("payload", "mass", mass, true, MAX_MASS, "kg")?;
        check.magnitude("payload", "com", &com_in_flange, MAX_LENGTH, "m")?;
        let mut out = self.clone();
        if mass == 0.0 {
            return Ok(out);
        }
        let com = if self.flange.is_identity() {
            com_in_flange
        } else {
            self.flange.apply(com_in_flange)
        };
        let link = &mut out.links[DOF - 1];
        let m1 = link.mass;
        let total = m1 + mass;
        let c: [f64; 3] = std::array::from_fn(|k| (m1 * link.com[k] + mass * com[k]) / total);
        // Parallel axis: I_c = I_1 + m1 (|r1|²E − r1 r1ᵀ) + m2 (|r2|²E − r2 r2ᵀ), r = body com − c.
        let r1: [f64; 3] = std::array::from_fn(|k| link.com[k] - c[k]);
        let r2: [f64; 3] = std::array::from_fn(|k| com[k] - c[k]);
        let mut inertia = link.inertia;
        for (m, r) in [(m1, r1), (mass, r2)] {
            let rr = r[0] * r[0] + r[1] * r[1] + r[2] * r[2];
            for (i, row) in inertia.iter_mut().enumerate() {
                for (j, v) in row.iter_mut().enumerate() {
                    let delta = if i == j { rr } else { 0.0 };
                    *v += m * (delta - r[i] * r[j]);
                }
            }
        }
        link.mass = total;
        link.com = c;
        link.inertia = inertia;
        check.link(&format!("link {DOF}"), link).map_err(|e| {
            reattribute(e, |location, field, value, reason| {
                // the combined inertia grows with mass·distance²: blame the payload's mass
                let (name, shown) = match field {
                    "com" => ("com", format!("{com_in_flange:?}")),
                    _ => ("mass", format!("{mass:?}")),
                };
                (
                    "payload".to_string(),
                    name.to_string(),
                    shown,
                    format!("{location} with this payload has {field} {value}: {reason}"),
                )
            })
        })?;
        Ok(out)
    }

    /// Effort limits of all joints (N·m).
    pub fn effort_limits(&self) -> [f64; DOF] {
        std::array::from_fn(|i| self.joints[i].effort_limit)
    }

    /// Velocity limits of all joints (rad/s).
    pub fn velocity_limits(&self) -> [f64; DOF] {
        std::array::from_fn(|i| self.joints[i].velocity_limit)
    }
}

/// True if `origin` names a URDF file (ends in `.urdf`, any letter case).
pub fn is_urdf_label(origin: &str) -> bool {
    Path::new(origin)
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("urdf"))
}

fn validate(raw: RawRobot, origin: &str) -> Result<Robot, RobotError> {
    let check = Checker { origin };
    check.text("name", &raw.name, MAX_NAME_CHARS)?;
    if !raw.source.is_empty() {
        check.text("source", &raw.source, MAX_SOURCE_CHARS)?;
    }
    let convention = match raw.convention.as_str() {
        "standard" => DhConvention::Standard,
        "modified" => DhConvention::Modified,
        other => {
            return Err(check.invalid(
                "robot",
                "convention",
                format!("{other:?}"),
                "unknown DH convention; expected \"standard\" or \"modified\"",
            ));
        }
    };
    check.finite("robot", "gravity", &raw.gravity)?;
    let g_norm = raw.gravity.iter().map(|g| g * g).sum::<f64>().sqrt();
    if g_norm > MAX_GRAVITY {
        return Err(check.invalid(
            "robot",
            "gravity",
            format!("{:?}", raw.gravity),
            &format!("|gravity| = {g_norm:e} m/s² exceeds the bound {MAX_GRAVITY:e} m/s²"),
        ));
    }
    let coulomb_velocity_scale = raw
        .coulomb_velocity_scale
        .unwrap_or(DEFAULT_COULOMB_VELOCITY_SCALE);
    check.bounded(
        "robot",
        "coulomb-velocity-scale",
        coulomb_velocity_scale,
        false,
        MAX_COULOMB_VELOCITY_SCALE,
        "rad/s",
    )?;
    if coulomb_velocity_scale < MIN_COULOMB_VELOCITY_SCALE {
        return Err(check.invalid(
            "robot",
            "coulomb-velocity-scale",
            format!("{coulomb_velocity_scale:?}"),
            &format!("is below the bound {MIN_COULOMB_VELOCITY_SCALE:e} rad/s"),
        ));
    }
    if raw.joint.len() != DOF {
        return Err(check.invalid(
            "robot",
            "joint",
            format!("{} entries", raw.joint.len()),
            "exactly 6 [[joint]] tables are required",
        ));
    }
    if raw.link.len() != DOF {
        return Err(check.invalid(
            "robot",
            "link",
            format!("{} entries", raw.link.len()),
            "exactly 6 [[link]] tables are required",
        ));
    }
    let mut joints = Vec::with_capacity(DOF);
    for (i, j) in raw.joint.into_iter().enumerate() {
        let loc = format!("joint {}", i + 1);
        check.magnitude(&loc, "d", &[j.d], MAX_LENGTH, "m")?;
        check.magnitude(&loc, "a", &[j.a], MAX_LENGTH, "m")?;
        check.magnitude(&loc, "alpha", &[j.alpha], MAX_ANGLE, "rad")?;
        check.magnitude(&loc, "offset", &[j.offset], MAX_ANGLE, "rad")?;
        if let Some(p) = j.position_limit {
            check.magnitude(&loc, "position-limit", &p, MAX_ANGLE, "rad")?;
            if p[0] >= p[1] {
                return Err(check.invalid(
                    &loc,
                    "position-limit",
                    format!("{p:?}"),
                    "lower limit must be below upper limit",
                ));
            }
        }
        let velocity = (j.velocity_limit, MAX_VELOCITY_LIMIT);
        check.bounded(
            &loc,
            "velocity-limit",
            velocity.0,
            false,
            velocity.1,
            "rad/s",
        )?;
        check.bounded(
            &loc,
            "effort-limit",
            j.effort_limit,
            false,
            MAX_EFFORT,
            "N·m",
        )?;
        check.bounded(&loc, "armature", j.armature, true, MAX_INERTIA, "kg·m²")?;
        let viscous = (j.viscous_friction, MAX_VISCOUS_FRICTION);
        check.bounded(
            &loc,
            "viscous-friction",
            viscous.0,
            true,
            viscous.1,
            "N·m·s/rad",
        )?;
        check.bounded(
            &loc,
            "coulomb-friction",
            j.coulomb_friction,
            true,
            MAX_EFFORT,
            "N·m",
        )?;
        joints.push(Joint {
            d: j.d,
            a: j.a,
            alpha: j.alpha,
            offset: j.offset,
            position_limit: j.position_limit,
            velocity_limit: j.velocity_limit,
            effort_limit: j.effort_limit,
            armature: j.armature,
            viscous_friction: j.viscous_friction,
            coulomb_friction: j.coulomb_friction,
            origin: Transform::IDENTITY,
        });
    }
    let mut links = Vec::with_capacity(DOF);
    for (i, l) in raw.link.into_iter().enumerate() {
        let loc = format!("link {}", i + 1);
        let link = Link {
            mass: l.mass,
            com: l.com,
            inertia: l.inertia,
        };
        check.link(&loc, &link)?;
        links.push(link);
    }
    Ok(Robot {
        name: raw.name,
        source: raw.source,
        origin: origin.to_string(),
        convention,
        gravity: raw.gravity,
        coulomb_velocity_scale,
        joints: joints.try_into().expect("length checked above"),
        links: links.try_into().expect("length checked above"),
        flange: Transform::IDENTITY,
    })
}
