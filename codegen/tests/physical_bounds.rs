//! Numbers the generator cannot fold without leaving the range of `f64` are rejected by the
//! validator with the documented bound, and if a hand-built robot still overflows, generation
//! returns a named error instead of panicking; the CLI never panics on such a file.

use std::path::PathBuf;
use std::process::Command;

use codegen::{GenerateError, Robot, RuntimeLocation, generate_module};

const UR5: &str = include_str!("../../robots/ur5.toml");

/// `text` with `key = …` in the `index`-th (0-based) table headed `section` set to `value`.
fn replace_value(text: &str, section: &str, index: usize, key: &str, value: &str) -> String {
    let mut seen = None;
    let mut out = Vec::new();
    let mut done = false;
    for line in text.lines() {
        if line.trim_start().starts_with(section) {
            seen = Some(seen.map_or(0, |k: usize| k + 1));
        }
        let t = line.trim_start();
        if !done
            && seen == Some(index)
            && t.starts_with(key)
            && t[key.len()..].trim_start().starts_with('=')
        {
            out.push(format!("{key} = {value}"));
            done = true;
        } else {
            out.push(line.to_string());
        }
    }
    assert!(done, "no {key} in {section} #{index}");
    out.join("\n") + "\n"
}

fn replace_top(text: &str, key: &str, value: &str) -> String {
    let start = text.find(&format!("\n{key} = ")).expect("key present") + 1;
    let end = start + text[start..].find('\n').expect("line ends");
    format!("{}{key} = {value}{}", &text[..start], &text[end..])
}

/// `(what, file text, substrings the error must contain)`.
fn cases() -> Vec<(&'static str, String, Vec<&'static str>)> {
    vec![
        (
            "joint d = 1e200",
            replace_value(UR5, "[[joint]]", 0, "d", "1e200"),
            vec!["joint 1", "`d`", "1e200", "1e2 m"],
        ),
        (
            "joint a = -1e3",
            replace_value(UR5, "[[joint]]", 1, "a", "-1000.0"),
            vec!["joint 2", "`a`", "-1000", "1e2 m"],
        ),
        (
            "com = [1e200, 0, 0]",
            replace_value(UR5, "[[link]]", 2, "com", "[1e200, 0.0, 0.0]"),
            vec!["link 3", "`com`", "1e200", "1e2 m"],
        ),
        (
            "gravity = [0, 0, -1e308]",
            replace_top(UR5, "gravity", "[0.0, 0.0, -1e308]"),
            vec!["robot", "`gravity`", "1e308", "1e3 m/s²"],
        ),
        (
            "mass = 1e7",
            replace_value(UR5, "[[link]]", 0, "mass", "1e7"),
            vec!["link 1", "`mass`", "10000000", "1e6 kg"],
        ),
        (
            "inertia entry 1e7",
            UR5.replacen("[0.014972358333333331, 0.0, 0.0],", "[1e7, 0.0, 0.0],", 1),
            vec!["link 1", "`inertia`", "1e6 kg·m²"],
        ),
        (
            "alpha = 1e300",
            replace_value(UR5, "[[joint]]", 3, "alpha", "1e300"),
            vec!["joint 4", "`alpha`", "1e2 rad"],
        ),
        (
            "velocity-limit = 1e300",
            replace_value(UR5, "[[joint]]", 0, "velocity-limit", "1e300"),
            vec!["joint 1", "`velocity-limit`", "1e4 rad/s"],
        ),
        (
            "effort-limit = 1e300",
            replace_value(UR5, "[[joint]]", 0, "effort-limit", "1e300"),
            vec!["joint 1", "`effort-limit`", "1e7 N·m"],
        ),
        (
            "position-limit = [-1e300, 1e300]",
            replace_value(UR5, "[[joint]]", 0, "position-limit", "[-1e300, 1e300]"),
            vec!["joint 1", "`position-limit`", "1e2 rad"],
        ),
        (
            "coulomb-velocity-scale = 1e-320",
            format!("coulomb-velocity-scale = 1e-320\n{UR5}"),
            vec!["`coulomb-velocity-scale`", "1e-6 rad/s"],
        ),
    ]
}

#[test]
fn joint_d_1e200_com_1e200_and_gravity_1e308_are_rejected_with_the_bound() {
    for (what, text, needles) in cases() {
        let err = Robot::from_toml_str(&text, "huge.toml")
            .err()
            .unwrap_or_else(|| panic!("{what}: accepted"))
            .to_string();
        assert!(err.starts_with("huge.toml: "), "{what}: {err}");
        for n in needles {
            assert!(err.contains(n), "{what}: {err:?} lacks {n:?}");
        }
    }
}

#[test]
fn constant_folding_overflow_is_a_named_error_not_a_panic() {
    let valid = Robot::from_toml_str(UR5, "robots/ur5.toml").expect("valid robot");
    let mut huge_d = valid.clone();
    huge_d.joints[1].d = 1e200;
    // a₂ enters only products of non-constant terms: caught by evaluating the traced graph
    let mut huge_a = valid.clone();
    huge_a.joints[1].a = 1e200;
    let mut huge_com = valid.clone();
    huge_com.links[1].com = [1e200, 0.0, 0.0];
    let mut huge_gravity = valid.clone();
    huge_gravity.gravity = [0.0, 0.0, -1e308];
    let mut tiny_vs = valid.clone();
    tiny_vs.coulomb_velocity_scale = 1e-320;
    for (what, robot) in [
        ("d", huge_d),
        ("a", huge_a),
        ("com", huge_com),
        ("gravity", huge_gravity),
        ("coulomb-velocity-scale", tiny_vs),
    ] {
        match generate_module(&robot, "robots/ur5.toml", UR5, RuntimeLocation::Inline) {
            Err(e @ GenerateError::Overflow { .. }) => {
                let msg = e.to_string();
                assert!(msg.starts_with("robots/ur5.toml: "), "{what}: {msg}");
                assert!(msg.contains("arithmetic overflow"), "{what}: {msg}");
            }
            Err(e) => panic!("{what}: wrong error {e}"),
            Ok(_) => panic!("{what}: generated a module from non-finite constants"),
        }
    }
}

#[test]
fn cli_reports_out_of_range_robot_files_with_exit_1_and_no_panic() {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("codegen-physical-bounds");
    std::fs::create_dir_all(&dir).expect("temp dir");
    for (k, (what, text, needles)) in cases().into_iter().enumerate() {
        let path = dir.join(format!("case{k}.toml"));
        std::fs::write(&path, text).expect("write robot file");
        let out = Command::new(env!("CARGO_BIN_EXE_codegen"))
            .arg(&path)
            .arg("--stats")
            .output()
            .expect("codegen runs");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{what}: {stderr}");
        assert!(!stderr.contains("panicked"), "{what}: {stderr}");
        assert!(
            stderr.contains(&format!("case{k}.toml")),
            "{what}: {stderr}"
        );
        for n in needles {
            assert!(stderr.contains(n), "{what}: {stderr:?} lacks {n:?}");
        }
    }
}
