//! URDF input: `robots/ur5.urdf` and a test-only variant with its joint axes off z, a link split
//! in two bodies and extra fixed frames (`tests/data/ur5-turned-axes.urdf`) describe the arm of
//! `robots/ur5.toml`, so M, C(q,q̇)q̇, g, τ and the flange pose agree with it to 1e-12 relative
//! (numerically and through the traced expressions the generated code is emitted from), the
//! base-parameter count is the same, the generated code is no larger; and every malformed URDF
//! is an error naming the file, the line, the element and its name, never a panic.

use codegen::base_parameters::BaseParameters;
use codegen::emit::{BASE_PARAMETER_SEED, BASE_PARAMETER_STATES};
use codegen::expr::Input;
use codegen::terms::{MassMatrixMethod, Selection, TracedFunction, trace_all};
use codegen::{DOF, DhConvention, Model, NumericModel, Robot, RuntimeLocation, generate_module};

const UR5_TOML: &str = include_str!("../../robots/ur5.toml");
const UR5_URDF: &str = include_str!("../../robots/ur5.urdf");
const TURNED: &str = include_str!("data/ur5-turned-axes.urdf");

/// Relative tolerance of every comparison with the DH file.
const TOLERANCE: f64 = 1e-12;
/// Random states per comparison.
const STATES: usize = 1000;

fn dh() -> Robot {
    Robot::from_toml_str(UR5_TOML, "robots/ur5.toml").expect("valid DH robot")
}

fn urdf_robots() -> Vec<(&'static str, Robot)> {
    vec![
        (
            "robots/ur5.urdf",
            Robot::from_urdf_str(UR5_URDF, "robots/ur5.urdf").expect("valid URDF"),
        ),
        (
            "tests/data/ur5-turned-axes.urdf",
            Robot::from_urdf_str(TURNED, "tests/data/ur5-turned-axes.urdf").expect("valid URDF"),
        ),
    ]
}

/// SplitMix64, uniform in [−1, 1).
struct Rng(u64);

impl Rng {
    fn unit(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        2.0 * ((z >> 11) as f64 / (1u64 << 53) as f64) - 1.0
    }

    fn vector(&mut self, scale: f64) -> [f64; DOF] {
        std::array::from_fn(|_| scale * self.unit())
    }
}

/// max |a − b| / max |b| (b the DH reference; its size is never 0 for these quantities).
fn relative_error(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    let size = b.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let diff = a
        .iter()
        .zip(b)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
    diff / size.max(f64::MIN_POSITIVE)
}

/// The DH reference's quantities at one state: M, C q̇, g, τ, flange R and p.
fn quantities(
    n: &NumericModel,
    q: &[f64; DOF],
    qd: &[f64; DOF],
    qdd: &[f64; DOF],
) -> Vec<Vec<f64>> {
    let (r, p) = n.forward_kinematics(q);
    vec![
        n.mass_matrix(q).as_flattened().to_vec(),
        n.coriolis(q, qd).to_vec(),
        n.gravity(q).to_vec(),
        n.inverse_dynamics(q, qd, qdd).to_vec(),
        r.as_flattened().to_vec(),
        p.to_vec(),
    ]
}

const NAMES: [&str; 6] = ["M", "C q̇", "g", "τ", "flange R", "flange p"];

#[test]
fn urdf_robots_have_the_dh_files_dynamics_and_flange_pose_numerically() {
    let reference = NumericModel::new(&dh());
    for (file, robot) in urdf_robots() {
        assert_eq!(robot.convention, DhConvention::Urdf);
        let model = NumericModel::new(&robot);
        let mut rng = Rng(7);
        let mut worst = [0.0f64; 6];
        for _ in 0..STATES {
            let (q, qd, qdd) = (rng.vector(3.2), rng.vector(2.0), rng.vector(5.0));
            let want = quantities(&reference, &q, &qd, &qdd);
            let got = quantities(&model, &q, &qd, &qdd);
            for k in 0..6 {
                worst[k] = worst[k].max(relative_error(&got[k], &want[k]));
            }
        }
        eprintln!("{file}: worst relative errors {:?} for {NAMES:?}", worst);
        for k in 0..6 {
            assert!(
                worst[k] < TOLERANCE,
                "{file}: {} differs from the DH file by {:e} relative",
                NAMES[k],
                worst[k]
            );
        }
    }
}

fn traced(robot: &Robot) -> (Model, Vec<TracedFunction>, usize) {
    let model = Model::new(robot);
    let base = BaseParameters::find(&model, BASE_PARAMETER_STATES, BASE_PARAMETER_SEED)
        .expect("finite regressor");
    // a revolute chain with turned axes and extra fixed frames: still the structural grouping
    assert_eq!(
        base.method,
        codegen::base_parameters::GroupingMethod::Structural,
        "{}",
        robot.name
    );
    let functions = trace_all(
        &model,
        &base,
        MassMatrixMethod::CompositeRigidBody,
        Selection::All,
    );
    (model, functions, base.len())
}

fn evaluate(f: &TracedFunction, q: &[f64; DOF], qd: &[f64; DOF], qdd: &[f64; DOF]) -> Vec<f64> {
    let values = f.graph.evaluate(|input| match input {
        Input::Sin(j) => q[j as usize].sin(),
        Input::Cos(j) => q[j as usize].cos(),
        Input::Qd(j) => qd[j as usize],
        Input::Qdd(j) => qdd[j as usize],
        other => panic!("unexpected input {other:?} in {}", f.name),
    });
    f.outputs.iter().map(|o| values[o.0 as usize]).collect()
}

#[test]
fn urdf_robots_have_the_dh_files_dynamics_through_the_traced_expressions() {
    let (_, reference, _) = traced(&dh());
    let numeric = NumericModel::new(&dh());
    let checked = [
        "mass_matrix",
        "coriolis",
        "gravity",
        "inverse_dynamics",
        "forward_kinematics",
    ];
    for (file, robot) in urdf_robots() {
        let (_, functions, _) = traced(&robot);
        let mut rng = Rng(11);
        let mut worst = vec![0.0f64; checked.len()];
        for _ in 0..STATES {
            let (q, qd, qdd) = (rng.vector(3.2), rng.vector(2.0), rng.vector(5.0));
            for (k, name) in checked.iter().enumerate() {
                let find = |fs: &[TracedFunction]| {
                    let f = fs.iter().find(|f| f.name == *name).expect("traced");
                    evaluate(f, &q, &qd, &qdd)
                };
                let (got, want) = (find(&functions), find(&reference));
                worst[k] = worst[k].max(relative_error(&got, &want));
            }
            // and the DH trace is the numeric reference (so both ends are anchored)
            let m = find_values(&reference, "mass_matrix", &q, &qd, &qdd);
            assert!(relative_error(&m, numeric.mass_matrix(&q).as_flattened()) < TOLERANCE);
        }
        eprintln!("{file}: traced worst relative errors {worst:?} for {checked:?}");
        for (k, name) in checked.iter().enumerate() {
            assert!(
                worst[k] < TOLERANCE,
                "{file}: traced {name} differs from the DH file's by {:e} relative",
                worst[k]
            );
        }
    }
}

fn find_values(
    fs: &[TracedFunction],
    name: &str,
    q: &[f64; DOF],
    qd: &[f64; DOF],
    qdd: &[f64; DOF],
) -> Vec<f64> {
    evaluate(
        fs.iter().find(|f| f.name == name).expect("traced"),
        q,
        qd,
        qdd,
    )
}

#[test]
fn urdf_robots_have_the_dh_files_base_parameter_count() {
    let (_, _, b_dh) = traced(&dh());
    for (file, robot) in urdf_robots() {
        let (_, _, b) = traced(&robot);
        assert_eq!(b, b_dh, "{file}: B = {b}, the DH file has {b_dh}");
    }
}

#[test]
fn generated_code_of_the_shipped_urdf_is_no_larger_than_the_dh_files() {
    let dh = generate_module(&dh(), "robots/ur5.toml", UR5_TOML, RuntimeLocation::Inline)
        .expect("generates");
    let robot = Robot::from_urdf_str(UR5_URDF, "robots/ur5.urdf").expect("valid");
    let urdf = generate_module(&robot, "robots/ur5.urdf", UR5_URDF, RuntimeLocation::Inline)
        .expect("generates");
    assert_eq!(dh.stats.functions.len(), urdf.stats.functions.len());
    for ((name, d, _), (name_u, u, _)) in dh.stats.functions.iter().zip(&urdf.stats.functions) {
        assert_eq!(name, name_u);
        assert!(
            u.total() <= d.total(),
            "{name}: URDF {} operations > DH {}",
            u.total(),
            d.total()
        );
    }
}

#[test]
// π/2 written to 10 digits on purpose, as URDF files write it
#[allow(clippy::approx_constant)]
fn right_angles_written_to_ten_digits_are_snapped_to_exact_rotations() {
    let robot = Robot::from_urdf_str(UR5_URDF, "robots/ur5.urdf").expect("valid");
    for (i, joint) in robot.joints.iter().enumerate() {
        for v in joint.origin.rotation.iter().flatten() {
            assert!(
                [0.0, 1.0, -1.0].contains(v),
                "joint {}: rotation entry {v:e} is not exact",
                i + 1
            );
        }
    }
    // flange → tool0 turn back exactly: the tip frame is frame 6 shifted by d6 along z
    assert_eq!(robot.flange.rotation, codegen::Transform::IDENTITY.rotation);
    assert_eq!(robot.flange.translation, [0.0, 0.0, 0.0823]);
    assert_eq!(codegen::urdf::snap(1.570796327f64.cos()), 0.0);
    assert_eq!(codegen::urdf::snap(1.5708f64.cos()), 1.5708f64.cos());
}

#[test]
fn limits_names_and_citation_come_from_the_urdf() {
    let dh = dh();
    let robot = Robot::from_urdf_str(UR5_URDF, "robots/ur5.urdf").expect("valid");
    assert_eq!(robot.name, dh.name);
    assert_eq!(robot.source, dh.source);
    assert_eq!(robot.gravity, dh.gravity);
    assert_eq!(robot.effort_limits(), dh.effort_limits());
    assert_eq!(robot.velocity_limits(), dh.velocity_limits());
    for i in 0..DOF {
        assert_eq!(robot.joints[i].position_limit, dh.joints[i].position_limit);
    }
    let turned = Robot::from_urdf_str(TURNED, "x.urdf").expect("valid");
    assert_eq!(turned.joints[5].position_limit, None, "continuous joint");
    // damping → viscous, friction → Coulomb
    let with_friction = UR5_URDF.replacen(
        "<axis xyz=\"0 0 1\"/>",
        "<axis xyz=\"0 0 1\"/>\n    <dynamics damping=\"0.25\" friction=\"1.5\"/>",
        1,
    );
    let r = Robot::from_urdf_str(&with_friction, "f.urdf").expect("valid");
    assert_eq!(r.joints[0].viscous_friction, 0.25);
    assert_eq!(r.joints[0].coulomb_friction, 1.5);
    assert_eq!(r.joints[1].viscous_friction, 0.0);
}

#[test]
fn from_file_and_from_str_with_extension_pick_urdf_by_the_extension() {
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/..");
    let from_file = Robot::from_file(format!("{root}/robots/ur5.urdf")).expect("reads");
    assert_eq!(from_file.convention, DhConvention::Urdf);
    let labelled = Robot::from_str_with_extension(UR5_URDF, "robots/UR5.URDF").expect("parses");
    assert_eq!(labelled.convention, DhConvention::Urdf);
    let toml = Robot::from_str_with_extension(UR5_TOML, "robots/ur5.toml").expect("parses");
    assert_eq!(toml, dh());
    // URDF text under a TOML label is a TOML error, not a URDF robot
    assert!(Robot::from_str_with_extension(UR5_URDF, "robots/ur5.toml").is_err());
}

#[test]
fn payload_and_link_scaling_act_on_urdf_robots_as_on_the_dh_file() {
    let com = [0.01, -0.02, 0.05];
    let reference = NumericModel::new(&dh().with_payload(2.0, com).expect("payload"));
    let scales = (
        [1.1, 0.9, 1.2, 0.8, 1.05, 0.95],
        [0.9, 1.1, 0.8, 1.2, 0.95, 1.05],
    );
    let scaled_ref = NumericModel::new(&dh().with_link_scaling(&scales.0, &scales.1).expect("ok"));
    for (file, robot) in urdf_robots() {
        let loaded = NumericModel::new(&robot.with_payload(2.0, com).expect("payload"));
        let scaled = NumericModel::new(&robot.with_link_scaling(&scales.0, &scales.1).expect("ok"));
        let mut rng = Rng(3);
        for _ in 0..200 {
            let (q, qd, qdd) = (rng.vector(3.2), rng.vector(2.0), rng.vector(5.0));
            let e = relative_error(
                &loaded.inverse_dynamics(&q, &qd, &qdd),
                &reference.inverse_dynamics(&q, &qd, &qdd),
            );
            assert!(e < TOLERANCE, "{file}: payload τ differs by {e:e}");
            let e = relative_error(
                &scaled.inverse_dynamics(&q, &qd, &qdd),
                &scaled_ref.inverse_dynamics(&q, &qd, &qdd),
            );
            assert!(e < TOLERANCE, "{file}: scaled τ differs by {e:e}");
        }
    }
}

// ---- errors: file, line, element and name in every message, never a panic ----

/// 1-based line of the first occurrence of `needle` in `text`.
fn line_of(text: &str, needle: &str) -> usize {
    let at = text
        .find(needle)
        .unwrap_or_else(|| panic!("{needle:?} not in text"));
    text[..at].matches('\n').count() + 1
}

fn error_of(text: &str) -> String {
    match Robot::from_urdf_str(text, "robots/x.urdf") {
        Ok(_) => panic!("accepted"),
        Err(e) => e.to_string(),
    }
}

/// Asserts the message starts `robots/x.urdf:LINE: ELEMENT` and contains every word.
fn assert_error(text: &str, line_needle: &str, element: &str, words: &[&str]) {
    let message = error_of(text);
    let line = line_of(text, line_needle);
    let prefix = format!("robots/x.urdf:{line}: {element}");
    assert!(
        message.starts_with(&prefix),
        "expected {prefix:?}…, got {message:?}"
    );
    for w in words {
        assert!(message.contains(w), "{message:?} lacks {w:?}");
    }
}

#[test]
fn malformed_xml_names_the_line() {
    let text = UR5_URDF.replacen("</joint>", "</jont>", 1);
    let message = error_of(&text);
    let line = line_of(&text, "</jont>");
    assert!(
        message.starts_with(&format!("robots/x.urdf:{line}: XML: not well-formed")),
        "{message}"
    );
    assert!(message.contains("joint"), "{message}");
}

#[test]
fn an_actuated_branch_is_not_a_serial_chain() {
    let branch = "  <joint name=\"side_joint\" type=\"revolute\">\n    <parent link=\"forearm_link\"/>\n    \
                  <child link=\"side_link\"/>\n    <limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/>\n  \
                  </joint>\n  <link name=\"side_link\"/>\n</robot>";
    let text = UR5_URDF.replace("</robot>", branch).replace(
        "<codegen:gravity",
        "<codegen:chain tip=\"tool0\"/>\n  <codegen:gravity",
    );
    assert_error(
        &text,
        "<joint name=\"side_joint\"",
        "<joint name=\"side_joint\">",
        &["not a serial chain", "branches off"],
    );
}

#[test]
fn a_link_with_two_parent_joints_is_a_loop() {
    let extra = "  <joint name=\"loop_joint\" type=\"fixed\">\n    <parent link=\"wrist_3_link\"/>\n    \
                 <child link=\"forearm_link\"/>\n  </joint>\n</robot>";
    let text = UR5_URDF.replace("</robot>", extra);
    assert_error(
        &text,
        "<joint name=\"loop_joint\"",
        "<joint name=\"loop_joint\">",
        &["not a serial chain", "forearm_link", "elbow_joint"],
    );
}

#[test]
fn several_root_links_are_not_one_tree() {
    let text = UR5_URDF.replace("</robot>", "  <link name=\"stray\"/>\n</robot>");
    assert_error(
        &text,
        "<link name=\"stray\"",
        "<link name=\"stray\">",
        &["several root links", "base_link"],
    );
}

#[test]
fn prismatic_floating_and_planar_joints_are_unsupported() {
    for kind in ["prismatic", "floating", "planar"] {
        let text = UR5_URDF.replacen(
            "<joint name=\"elbow_joint\" type=\"revolute\">",
            &format!("<joint name=\"elbow_joint\" type=\"{kind}\">"),
            1,
        );
        assert_error(
            &text,
            "<joint name=\"elbow_joint\"",
            "<joint name=\"elbow_joint\">",
            &["unsupported joint type", kind],
        );
    }
}

#[test]
fn a_non_positive_definite_inertia_or_a_negative_mass_is_rejected() {
    let text = UR5_URDF.replacen("ixx=\"0.0151074\"", "ixx=\"-0.0151074\"", 1);
    assert_error(
        &text,
        "ixx=\"-0.0151074\"",
        "<link name=\"upper_arm_link\">",
        &["<inertia>", "positive definite"],
    );
    let text = UR5_URDF.replacen("<mass value=\"2.33\"/>", "<mass value=\"-2.33\"/>", 1);
    assert_error(
        &text,
        "<mass value=\"-2.33\"",
        "<link name=\"forearm_link\">",
        &["<mass>", "negative"],
    );
}

#[test]
fn a_joint_naming_a_missing_link_is_rejected() {
    let text = UR5_URDF.replacen(
        "<child link=\"wrist_2_link\"/>",
        "<child link=\"wrist_two_link\"/>",
        1,
    );
    assert_error(
        &text,
        "<child link=\"wrist_two_link\"",
        "<joint name=\"wrist_2_joint\">",
        &["wrist_two_link", "no <link"],
    );
}

#[test]
fn a_chain_without_six_actuated_joints_is_rejected() {
    let text = UR5_URDF.replacen(
        "<joint name=\"wrist_2_joint\" type=\"revolute\">",
        "<joint name=\"wrist_2_joint\" type=\"fixed\">",
        1,
    );
    assert_error(
        &text,
        "<link name=\"tool0\"",
        "<link name=\"tool0\">",
        &["5 actuated joints", "exactly 6"],
    );
}

#[test]
fn a_malformed_number_names_the_attribute_and_value() {
    let text = UR5_URDF.replacen(
        "<origin xyz=\"-0.425 0 0\"",
        "<origin xyz=\"-0.425 0 0,0\"",
        1,
    );
    assert_error(
        &text,
        "<origin xyz=\"-0.425 0 0,0\"",
        "<joint name=\"elbow_joint\">",
        &["<origin> attribute xyz", "\"0,0\" is not a finite number"],
    );
    let text = UR5_URDF.replacen("effort=\"28.0\"", "effort=\"NaN\"", 1);
    assert_error(
        &text,
        "effort=\"NaN\"",
        "<joint name=\"wrist_1_joint\">",
        &["<limit> attribute effort", "not a finite number"],
    );
}

#[test]
fn several_leaves_without_a_named_tip_are_ambiguous() {
    let text = UR5_URDF.replace(
        "</robot>",
        "  <joint name=\"ee_fixed_joint\" type=\"fixed\">\n    <parent link=\"wrist_3_link\"/>\n    \
         <child link=\"ee_link\"/>\n  </joint>\n  <link name=\"ee_link\"/>\n</robot>",
    );
    assert_error(
        &text,
        "<robot name",
        "<robot name=\"UR5 (CB3)\">",
        &["ambiguous", "ee_link", "tool0"],
    );
    // naming the tip resolves it, and the fixed massless side link changes nothing
    let named = Robot::from_urdf_str_with_chain(&text, "x.urdf", None, Some("tool0")).expect("ok");
    let shipped = Robot::from_urdf_str(UR5_URDF, "robots/ur5.urdf").expect("ok");
    assert_eq!(named.links, shipped.links);
}

#[test]
fn garbled_urdf_files_are_errors_never_panics() {
    let bytes = UR5_URDF.as_bytes();
    let mut rng = Rng(5);
    let mut rejected = 0;
    for _ in 0..400 {
        let cut = ((rng.unit() + 1.0) * 0.5 * bytes.len() as f64) as usize % bytes.len();
        let len = ((rng.unit() + 1.0) * 20.0) as usize;
        let mut garbled = bytes[..cut].to_vec();
        garbled.extend_from_slice(&bytes[(cut + len).min(bytes.len())..]);
        let text = String::from_utf8_lossy(&garbled);
        match Robot::from_urdf_str(&text, "robots/g.urdf") {
            Ok(_) => {}
            Err(e) => {
                rejected += 1;
                assert!(e.to_string().starts_with("robots/g.urdf:"), "{e}");
            }
        }
    }
    assert!(
        rejected > 100,
        "only {rejected} of 400 garbled files were rejected"
    );
}
