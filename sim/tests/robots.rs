//! Every robot file is a model: each file in `robots/` is compiled in under its file stem, and
//! any other robot file given by path (`--robot FILE`, `robot = "FILE"`) runs on the numeric
//! model with a note, tracking exactly as the generated code of the same arm does.

use std::path::{Path, PathBuf};
use std::process::Command;

use sim::config::{GeneratedRobot, RobotName, Scenario};
use sim::simulate::{NoSink, Simulation};

fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn tmp_dir(name: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("robots-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// `robots/ur10e.toml` with one comment line added: the same arm, not the compiled-in text.
fn ur10e_copy(dir: &Path) -> PathBuf {
    let text = std::fs::read_to_string(workspace().join("robots/ur10e.toml")).unwrap();
    let path = dir.join("my-ur10e.toml");
    std::fs::write(&path, format!("# a user's copy\n{text}")).unwrap();
    path
}

fn worst_error(sc: &Scenario) -> f64 {
    let sim = Simulation::new(sc).unwrap_or_else(|e| panic!("{e}"));
    let r = sim
        .run(&sc.controller, &mut NoSink, &mut |_| {})
        .expect("runs");
    assert!(r.stop.is_none(), "ran to the end: {:?}", r.stop);
    r.metrics
        .max_error
        .expect("computed")
        .iter()
        .fold(0.0f64, |m, e| m.max(e.abs()))
}

const COMPUTED_TORQUE: &str =
    "duration = 2.0\n[controller]\nlaw = \"computed-torque\"\npreset = \"paper\"\n";

#[test]
fn every_file_in_robots_is_compiled_in_under_its_stem() {
    let stems: Vec<String> = codegen::robot_files::robot_files(&workspace().join("robots"))
        .unwrap()
        .into_iter()
        .map(|e| e.name)
        .collect();
    // the URDF of the UR5 sits beside its TOML file, so it is named `ur5-urdf`
    assert!(stems.iter().any(|s| s == "ur5-urdf"), "{stems:?}");
    let compiled: Vec<&str> = GeneratedRobot::ALL.iter().map(|r| r.name()).collect();
    assert_eq!(
        compiled, stems,
        "one compiled-in robot per robot file, sorted"
    );
    for stem in &stems {
        let robot = GeneratedRobot::from_name(stem).expect("compiled in");
        let text = std::fs::read_to_string(workspace().join(robot.file())).unwrap();
        assert_eq!(text, robot.robot_file_text(), "{stem}");
        assert_eq!(
            RobotName::resolve(stem, None).unwrap(),
            RobotName::Generated(robot)
        );
        // the file's path is the compiled-in robot too (same text)
        let by_path = workspace().join(robot.file());
        assert_eq!(
            RobotName::resolve(&by_path.display().to_string(), None).unwrap(),
            RobotName::Generated(robot)
        );
        assert!(RobotName::Generated(robot).note().is_none());
    }
}

#[test]
fn the_dispatch_type_evaluates_each_robots_own_module() {
    // Different arms give different dynamics at one state, and the dispatch type returns the
    // module's own function of each (the generated crate's `ur5` module is the reference).
    let q = [0.3, -1.1, 0.9, 0.2, -0.4, 0.7];
    let qd = [0.5, -0.2, 0.3, 0.1, 0.4, -0.6];
    let ur5 = GeneratedRobot::Ur5;
    assert_eq!(
        ur5.mass_matrix_and_bias(&q, &qd),
        ur5_dyn_generated::ur5::mass_matrix_and_bias(&q, &qd)
    );
    let mut gravities: Vec<[f64; 6]> = GeneratedRobot::ALL.iter().map(|r| r.gravity(&q)).collect();
    gravities.dedup();
    // ur5-geared adds only drive terms (same links as ur5): every other pair differs
    assert!(
        gravities.len() >= GeneratedRobot::ALL.len() - 1,
        "{gravities:?}"
    );
    for r in GeneratedRobot::ALL {
        let nominal = r.nominal_base_parameter_set();
        assert_eq!(nominal.robot(), r);
        assert_eq!(nominal.values(), r.nominal_base_parameters());
        let fixed = r.forward_dynamics(&q, &qd, &[1.0; 6]);
        let parametric = nominal.forward_dynamics(&q, &qd, &[1.0; 6]);
        for i in 0..6 {
            assert!(
                (fixed[i] - parametric[i]).abs() <= 1e-9 * (1.0 + fixed[i].abs()),
                "{}: {fixed:?} vs {parametric:?}",
                r.name()
            );
        }
        let wrong = vec![0.0; r.base_parameter_count() + 1];
        let err = r.base_parameter_set(&wrong).unwrap_err();
        assert_eq!((err.expected, err.found), (wrong.len() - 1, wrong.len()));
    }
}

#[test]
fn a_robot_file_not_compiled_in_runs_on_the_numeric_model_and_tracks_like_the_generated_code() {
    let dir = tmp_dir("numeric");
    let path = ur10e_copy(&dir);
    let robot = RobotName::resolve(&path.display().to_string(), None).unwrap();
    assert!(matches!(robot, RobotName::File(_)), "{robot:?}");
    let note = robot
        .note()
        .expect("a note for a file that is not compiled in");
    assert!(
        note.contains("my-ur10e.toml") && note.contains("numeric model"),
        "{note}"
    );
    assert!(
        note.contains("robots/"),
        "says how to compile it in: {note}"
    );
    // read once per process: the same path resolves to the same robot
    assert_eq!(
        RobotName::resolve(&path.display().to_string(), None).unwrap(),
        robot
    );

    let generated = Scenario::from_toml_str(
        &format!("robot = \"ur10e\"\n{COMPUTED_TORQUE}"),
        "generated.toml",
        "generated",
        None,
    )
    .unwrap();
    // the scenario names the file relative to its own folder
    let by_file = Scenario::from_toml_str(
        &format!("robot = \"my-ur10e.toml\"\n{COMPUTED_TORQUE}"),
        "by-file.toml",
        "by-file",
        Some(&dir),
    )
    .unwrap();
    assert_eq!(by_file.robot, robot);
    assert_eq!(by_file.robot.tuned_k1(), generated.robot.tuned_k1());
    let e_generated = worst_error(&generated);
    let e_numeric = worst_error(&by_file);
    eprintln!("worst error: generated {e_generated:e} rad, numeric {e_numeric:e} rad");
    // the same arm: only rounding differs between the generated and the numeric model
    assert!(
        (e_generated - e_numeric).abs() <= 1e-9 * e_generated,
        "{e_generated:e} vs {e_numeric:e}"
    );
    // and the arm is not the UR5
    let ur5 = Scenario::from_toml_str(COMPUTED_TORQUE, "ur5.toml", "ur5", None).unwrap();
    assert!((worst_error(&ur5) - e_generated).abs() > 1e-6 * e_generated);
}

#[test]
fn unknown_or_invalid_robots_are_named_errors() {
    let err = Scenario::from_toml_str("robot = \"ur99\"\n", "s.toml", "s", None).unwrap_err();
    let text = err.to_string();
    for needle in [
        "s.toml",
        "robot",
        "ur99",
        "ur10e",
        "ur5-paper",
        "no such file",
    ] {
        assert!(text.contains(needle), "`{needle}` missing from {text}");
    }
    let dir = tmp_dir("invalid");
    let good = std::fs::read_to_string(workspace().join("robots/ur5.toml")).unwrap();
    let bad = good.replacen("mass = 3.7", "mass = -3.7", 1);
    assert_ne!(good, bad, "the test edits the first link's mass");
    std::fs::write(dir.join("bad.toml"), &bad).unwrap();
    let err = Scenario::from_toml_str("robot = \"bad.toml\"\n", "s.toml", "s", Some(&dir))
        .unwrap_err()
        .to_string();
    for needle in ["s.toml", "bad.toml", "mass", "-3.7"] {
        assert!(err.contains(needle), "`{needle}` missing from {err}");
    }
}

fn sim_cli(args: &[&str]) -> (Option<i32>, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_sim"))
        .args(args)
        .output()
        .unwrap();
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn the_cli_takes_a_name_or_a_file_and_lists_every_robot() {
    let (code, out, _) = sim_cli(&["list"]);
    assert_eq!(code, Some(0));
    for r in GeneratedRobot::ALL {
        let line = out
            .lines()
            .find(|l| l.trim_start().starts_with(&format!("{} ", r.name())))
            .unwrap_or_else(|| panic!("{} missing from {out}", r.name()));
        assert!(line.contains(r.file()), "{line}");
        assert!(line.contains("B = "), "{line}");
    }
    assert!(
        out.contains("Universal Robots"),
        "source lines listed: {out}"
    );

    let dir = tmp_dir("cli");
    let path = ur10e_copy(&dir);
    let file = path.display().to_string();
    let state = r#"{"q":[0.1,-1.0,0.5,0,0.3,0],"qd":[0,0,0,0,0,0],"qdd":[0,0,0,0,0,0]}"#;
    std::fs::write(dir.join("state.jsonl"), format!("{state}\n")).unwrap();
    let input = dir.join("state.jsonl").display().to_string();
    let (code, by_name, err) = sim_cli(&["dynamics", "--robot", "ur10e", &input]);
    assert_eq!(code, Some(0), "{err}");
    let (code, by_file, err) = sim_cli(&["dynamics", "--robot", &file, &input]);
    assert_eq!(code, Some(0), "{err}");
    assert!(err.contains("not compiled in"), "{err}");
    let torque = |line: &str| -> Vec<f64> {
        let v: serde_json::Value = serde_json::from_str(line.trim()).unwrap();
        v["tau"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect()
    };
    let (a, b) = (torque(&by_name), torque(&by_file));
    for i in 0..6 {
        assert!(
            (a[i] - b[i]).abs() <= 1e-9 * (1.0 + a[i].abs()),
            "{a:?} vs {b:?}"
        );
    }

    let (code, _, err) = sim_cli(&["dynamics", "--robot", "nope.toml", &input]);
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("nope.toml") && err.contains("ur5-geared"),
        "{err}"
    );
    let (code, _, err) = sim_cli(&["identify", &input, "--robot", &file]);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("compiled in"), "{err}");
}

#[test]
fn the_urdf_of_the_ur5_is_compiled_in_and_tracks_as_the_dh_file_does() {
    let urdf = RobotName::resolve("ur5-urdf", None).unwrap();
    assert_eq!(
        RobotName::resolve(
            &workspace().join("robots/ur5.urdf").display().to_string(),
            None
        )
        .unwrap(),
        urdf
    );
    let run = |robot: &str| {
        worst_error(
            &Scenario::from_toml_str(
                &format!("robot = {robot:?}\n{COMPUTED_TORQUE}"),
                "urdf.toml",
                "urdf",
                Some(&workspace()),
            )
            .unwrap(),
        )
    };
    let dh = run("ur5");
    let generated_urdf = run("ur5-urdf");
    // a URDF file that is not compiled in: the numeric model reads the URDF
    let dir = tmp_dir("urdf");
    let text = std::fs::read_to_string(workspace().join("robots/ur5.urdf")).unwrap();
    let copy = dir.join("my-ur5.urdf");
    std::fs::write(
        &copy,
        text.replacen("<robot", "<!-- a user's copy -->\n<robot", 1),
    )
    .unwrap();
    let numeric_urdf = run(&copy.display().to_string());
    eprintln!(
        "worst error: DH {dh:e}, URDF generated {generated_urdf:e}, URDF numeric {numeric_urdf:e}"
    );
    for e in [generated_urdf, numeric_urdf] {
        assert!((e - dh).abs() <= 1e-9 * dh, "{e:e} vs {dh:e}");
    }
}

#[test]
fn a_bad_urdf_given_by_path_is_an_error_naming_its_line_and_element() {
    let dir = tmp_dir("bad-urdf");
    let text = std::fs::read_to_string(workspace().join("robots/ur5.urdf")).unwrap();
    let (line, _) = text
        .lines()
        .enumerate()
        .find(|(_, l)| l.contains("name=\"elbow_joint\""))
        .expect("the elbow joint");
    let bad = text.replacen(
        "name=\"elbow_joint\" type=\"revolute\"",
        "name=\"elbow_joint\" type=\"prismatic\"",
        1,
    );
    assert_ne!(bad, text, "the test edits the elbow joint's type");
    let path = dir.join("bad.urdf");
    std::fs::write(&path, bad).unwrap();
    let state = dir.join("state.jsonl");
    std::fs::write(&state, "{\"q\":[0,0,0,0,0,0]}\n").unwrap();
    let (code, _, err) = sim_cli(&[
        "dynamics",
        "--mode",
        "kinematics",
        "--robot",
        &path.display().to_string(),
        &state.display().to_string(),
    ]);
    assert_eq!(code, Some(2), "{err}");
    for needle in [
        "bad.urdf".to_string(),
        format!(":{}:", line + 1),
        "elbow_joint".to_string(),
        "prismatic".to_string(),
    ] {
        assert!(err.contains(&needle), "`{needle}` missing from {err}");
    }
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn a_campaign_names_its_robot_once_at_the_top() {
    use sim::sweep::spec::{Campaign, SpecSource};
    let load = |text: &str| {
        Campaign::from_toml_str(
            text,
            "spec.toml",
            "spec",
            None,
            SpecSource::Builtin("test".into()),
            None,
        )
    };
    let base = "scenario = \"paper\"\ncontrollers = [\"smc\"]\n";
    let top = load(&format!("robot = \"ur10e\"\n{base}[set]\nduration = 0.1\n")).unwrap();
    assert_eq!(
        top.base.get("robot").and_then(|v| v.as_str()),
        Some("ur10e")
    );
    for set in [
        "[set]\nrobot = \"ur10e\"\n",
        "[[grid]]\nname = \"r\"\npath = \"robot\"\nvalues = [\"ur5\", \"ur10e\"]\n",
    ] {
        let err = load(&format!("{base}{set}")).unwrap_err().to_string();
        assert!(err.contains("robot") && err.contains("top-level"), "{err}");
    }
}

/// The built-in scenarios whose plant is varied run on the parametric generated code, and on the
/// family the variation allows: masses and inertias scaled (`mismatch`) and a payload on the
/// flange axis (`payload`) keep the robot file's zero base parameters (the sparse family, with
/// the fixed code's arithmetic); a centre of mass moved off the axes needs the general family.
#[test]
fn varied_plants_run_on_the_parametric_family_their_variation_allows() {
    use sim::model::RigidBodyModel;
    let family = |scenario: &Scenario| match &Simulation::new(scenario).unwrap().plant().model {
        RigidBodyModel::Parametric(set) => Some(set.is_sparse()),
        _ => None,
    };
    for name in ["mismatch", "payload"] {
        let scenario = Scenario::load(name).unwrap();
        assert_eq!(family(&scenario), Some(true), "{name}");
    }
    let mut off_axis = Scenario::load("payload").unwrap();
    off_axis.payload.as_mut().expect("a payload").com = [0.02, 0.0, 0.05];
    assert_eq!(
        family(&off_axis),
        Some(false),
        "payload off the flange axis"
    );
    assert_eq!(
        family(&Scenario::load("paper").unwrap()),
        None,
        "nominal plant: fixed code"
    );
}
