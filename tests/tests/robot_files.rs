//! Bad robot files: one per validation rule, each giving an error that names the file, the
//! joint or link and the field; and no input, however mangled, makes the loader panic.

use codegen::{Robot, RobotError};

const GOOD: &str = include_str!("../../robots/ur5.toml");

fn load(text: &str) -> Result<Robot, RobotError> {
    Robot::from_toml_str(text, "bad.toml")
}

/// Replaces the `n`-th (0-based) occurrence of `from` with `to`.
fn replace_nth(text: &str, from: &str, to: &str, n: usize) -> String {
    let (idx, _) = text
        .match_indices(from)
        .nth(n)
        .unwrap_or_else(|| panic!("{from:?} #{n} not in file"));
    format!("{}{}{}", &text[..idx], to, &text[idx + from.len()..])
}

fn expect_error(text: &str, needles: &[&str]) {
    let err = load(text)
        .expect_err("the file must be rejected")
        .to_string();
    assert!(err.contains("bad.toml"), "error names the file: {err}");
    for needle in needles {
        assert!(
            err.contains(needle),
            "error {err:?} should mention {needle:?}"
        );
    }
}

#[test]
fn the_shipped_file_is_valid() {
    let robot = load(GOOD).expect("robots/ur5.toml is valid");
    assert_eq!(robot.links[1].mass, 8.393);
}

#[test]
fn unknown_key_is_rejected_with_its_name() {
    expect_error(
        &replace_nth(GOOD, "mass = 3.7", "mass = 3.7\nmas = 1.0", 0),
        &["mas"],
    );
    expect_error(&format!("colour = \"red\"\n{GOOD}"), &["colour"]);
}

#[test]
fn wrong_array_lengths_are_rejected() {
    expect_error(
        &replace_nth(
            GOOD,
            "com = [0.0, -0.02561, 0.00193]",
            "com = [0.0, -0.02561]",
            0,
        ),
        &["com"],
    );
    let five_joints = replace_nth(
        GOOD,
        "[[joint]]\nd = 0.0\na = -0.425",
        "[[joint_removed]]\nd = 0.0\na = -0.425",
        0,
    );
    assert!(load(&five_joints).is_err());
    // drop the last [[link]] table
    let idx = GOOD.rfind("[[link]]").expect("links");
    expect_error(&GOOD[..idx], &["link", "6"]);
}

#[test]
fn non_finite_numbers_are_rejected() {
    expect_error(
        &replace_nth(GOOD, "d = 0.089159", "d = nan", 0),
        &["joint 1", "`d`", "NaN", "finite"],
    );
    expect_error(
        &replace_nth(GOOD, "mass = 2.33", "mass = inf", 0),
        &["link 3", "mass"],
    );
    expect_error(
        &replace_nth(
            GOOD,
            "gravity = [0.0, 0.0, -9.81]",
            "gravity = [0.0, nan, -9.81]",
            0,
        ),
        &["gravity"],
    );
}

#[test]
fn non_positive_mass_is_rejected() {
    expect_error(
        &replace_nth(GOOD, "mass = 1.219", "mass = 0.0", 1),
        &["link 5", "mass", "> 0"],
    );
    expect_error(
        &replace_nth(GOOD, "mass = 3.7", "mass = -3.7", 0),
        &["link 1", "mass", "-3.7"],
    );
}

#[test]
fn asymmetric_inertia_is_rejected() {
    let text = replace_nth(GOOD, "[0.0, 0.0021942, 0.0]", "[0.0, 0.0021942, 0.0005]", 0);
    expect_error(&text, &["link 4", "inertia", "symmetric"]);
}

#[test]
fn inertia_that_is_not_positive_definite_is_rejected() {
    let text = replace_nth(
        GOOD,
        "[0.0, 0.0, 0.014972358333333331]",
        "[0.0, 0.0, -0.014972358333333331]",
        0,
    );
    expect_error(&text, &["link 1", "inertia", "positive definite"]);
}

#[test]
fn inertia_violating_the_triangle_inequality_is_rejected() {
    // principal moments (0.0151, 0.1339, 0.5) on link 2: 0.0151 + 0.1339 < 0.5
    let text = replace_nth(
        GOOD,
        "[0.0, 0.0, 0.13388583541666665]",
        "[0.0, 0.0, 0.5]",
        0,
    );
    expect_error(&text, &["link 2", "inertia", "triangle"]);
}

#[test]
fn unknown_convention_is_rejected() {
    let text = GOOD.replace("convention = \"standard\"", "convention = \"craig\"");
    expect_error(&text, &["convention", "craig", "standard", "modified"]);
}

#[test]
fn non_positive_limits_and_negative_friction_are_rejected() {
    expect_error(
        &replace_nth(GOOD, "effort-limit = 150.0", "effort-limit = -1.0", 2),
        &["joint 3", "effort-limit"],
    );
    let text = replace_nth(
        GOOD,
        "effort-limit = 28.0",
        "effort-limit = 28.0\nviscous-friction = -0.1",
        0,
    );
    expect_error(&text, &["joint 4", "viscous-friction"]);
}

#[test]
fn missing_file_names_the_path() {
    let err = Robot::from_file("/nonexistent/robot.toml")
        .expect_err("no such file")
        .to_string();
    assert!(err.contains("/nonexistent/robot.toml"), "{err}");
}

#[test]
fn mangled_input_never_panics() {
    // every prefix of the file, and every file with one byte-class mutation, loads or errors
    let bytes = GOOD.as_bytes();
    for end in (0..bytes.len()).step_by(7) {
        if let Ok(prefix) = std::str::from_utf8(&bytes[..end]) {
            let _ = load(prefix);
        }
    }
    let substitutions = ["0", "-", "[", "]", "=", "\"", "e", "\n", "nan"];
    for (k, pos) in (0..bytes.len()).step_by(31).enumerate() {
        if !GOOD.is_char_boundary(pos) || !GOOD.is_char_boundary(pos + 1) {
            continue;
        }
        let s = substitutions[k % substitutions.len()];
        let text = format!("{}{}{}", &GOOD[..pos], s, &GOOD[pos + 1..]);
        let _ = load(&text);
    }
}

#[test]
fn plant_variations_validate_their_inputs() {
    let robot = load(GOOD).expect("valid");
    assert!(
        robot
            .with_link_scaling(&[1.0, 1.0, -1.0, 1.0, 1.0, 1.0], &[1.0; 6])
            .is_err()
    );
    assert!(robot.with_payload(f64::NAN, [0.0; 3]).is_err());
    let heavy = robot
        .with_payload(2.0, [0.0, 0.0, 0.05])
        .expect("valid payload");
    assert!((heavy.links[5].mass - robot.links[5].mass - 2.0).abs() < 1e-15);
    // the payload's gravity torque appears at the wrist and shoulder
    let a = codegen::NumericModel::new(&robot).gravity(&[0.0, -1.0, 0.5, 0.3, 0.4, 0.0]);
    let b = codegen::NumericModel::new(&heavy).gravity(&[0.0, -1.0, 0.5, 0.3, 0.4, 0.0]);
    assert!(
        (b[1] - a[1]).abs() > 1.0,
        "2 kg at the flange changes the shoulder torque"
    );
}
