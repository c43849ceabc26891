//! Every class of bad input gives its own error, naming the file, the key and the value, and
//! the CLI turns each into exit code 2 with a one-paragraph message and no panic.

use std::path::PathBuf;
use std::process::Command;

use sim::SimError;
use sim::config::{GeneratedRobot, RobotName, Scenario};
use sim::simulate::Simulation;

fn load(text: &str) -> Result<Scenario, SimError> {
    Scenario::from_toml_str(text, "bad.toml", "bad", None)
}

/// `(what, file text, substrings the message must contain)`.
const CASES: &[(&str, &str, &[&str])] = &[
    ("TOML syntax", "duration = = 3\n", &["bad.toml", "line 1"]),
    (
        "unknown top-level key",
        "durration = 3.0\n",
        &["bad.toml", "durration"],
    ),
    (
        "unknown nested key",
        "[timing]\nrat = 5.0\n",
        &["bad.toml", "rat"],
    ),
    (
        "wrong type",
        "[timing]\nrate = \"fast\"\n",
        &["bad.toml", "rate", "fast"],
    ),
    (
        "unknown robot",
        "robot = \"ur99\"\n",
        &["bad.toml", "ur99", "ur5-paper", "no such file"],
    ),
    (
        "wrong array length",
        "[initial]\noffset = [0.1, 0.2]\n",
        &["bad.toml", "offset"],
    ),
    (
        "negative rate",
        "[timing]\nrate = -5.0\n",
        &["timing.rate", "-5"],
    ),
    ("zero duration", "duration = 0.0\n", &["duration", "0.0"]),
    (
        "zero substeps",
        "[timing]\nsubsteps = 0\n",
        &["timing.substeps", "0"],
    ),
    (
        "NaN value",
        "[initial]\noffset = [nan, 0.0, 0.0, 0.0, 0.0, 0.0]\n",
        &["initial.offset", "NaN"],
    ),
    (
        "window after end",
        "duration = 2.0\n[metrics]\nwindow-start = 3.0\n",
        &["metrics.window-start", "3.0"],
    ),
    (
        "zero decimation",
        "[output]\nrecord-every = 0\n",
        &["output.record-every", "0"],
    ),
    (
        "negative payload",
        "[plant.payload]\nmass = -1.0\ncom = [0.0, 0.0, 0.0]\n",
        &["plant.payload.mass", "-1"],
    ),
    (
        "zero mismatch scale",
        "[plant.mismatch]\nmass-scale = [1.0, 0.0, 1.0, 1.0, 1.0, 1.0]\n",
        &["plant.mismatch.mass-scale"],
    ),
    (
        "negative friction",
        "[plant.friction]\nviscous = [1.0, -1.0, 1.0, 1.0, 1.0, 1.0]\ncoulomb = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]\n",
        &["plant.friction.viscous"],
    ),
    (
        "unknown disturbance kind",
        "[plant.disturbance]\nkind = \"chirp\"\n",
        &["bad.toml", "chirp"],
    ),
    (
        "noise in continuous mode",
        "[timing]\nmode = \"continuous\"\n[sensor]\nq-std = 1e-4\n",
        &["timing.mode", "continuous"],
    ),
    (
        "gamma out of range",
        "[controller]\nlaw = \"ntsm\"\npreset = \"paper\"\ngamma = [2.5, 1.88, 1.75, 1.65, 1.48, 1.4]\n",
        &["bad.toml", "controller", "gamma", "2.5"],
    ),
    (
        "negative gain",
        "[controller]\nlaw = \"smc\"\npreset = \"paper\"\nk1 = [-1.0, 16.0, 18.0, 18.0, 18.0, 18.0]\n",
        &["controller", "k1", "-1"],
    ),
    (
        "unknown law",
        "[controller]\nlaw = \"pid\"\n",
        &["controller", "pid"],
    ),
    (
        "unknown preset",
        "[controller]\nlaw = \"smc\"\npreset = \"best\"\n",
        &["controller", "best"],
    ),
    (
        "unknown gain key",
        "[controller]\nlaw = \"smc\"\npreset = \"paper\"\nk3 = 1.0\n",
        &["controller", "k3"],
    ),
    (
        "duplicate compare label",
        "[[compare.run]]\nlaw = \"smc\"\npreset = \"paper\"\n[[compare.run]]\nlaw = \"smc\"\npreset = \"tuned\"\n",
        &["compare.run[2].label", "smc"],
    ),
    (
        "bad compare preset",
        "[compare]\npreset = \"fast\"\n",
        &["compare.preset", "fast"],
    ),
    (
        "rate 1e-310 blamed on the rate, not the unwritten max-step",
        "[timing]\nrate = 1e-310\n",
        &["bad.toml", "timing.rate", "1e-310", "period"],
    ),
    (
        "min-step above the default max-step names the default",
        "[timing]\nmin-step = 0.01\n",
        &["timing.min-step", "0.01", "default: the period 1/rate"],
    ),
    (
        "name escaping results/",
        "name = \"../../x\"\n",
        &["bad.toml", "`name`", "../../x", "/"],
    ),
    (
        "absolute name",
        "name = \"/tmp/x\"\n",
        &["`name`", "/tmp/x"],
    ),
    ("name dot-dot", "name = \"..\"\n", &["`name`", "`..`"]),
    ("name dot", "name = \".\"\n", &["`name`", "`.`"]),
    ("empty name", "name = \"\"\n", &["`name`", "non-empty"]),
    (
        "name with a newline",
        "name = \"a\\nb\"\n",
        &["`name`", "\\n"],
    ),
    (
        "name with a backslash",
        "name = \"..\\\\x\"\n",
        &["`name`", "\\\\"],
    ),
    (
        "overlong name",
        "name = \"aaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaa\"\n",
        &["`name`", "100 characters"],
    ),
    (
        "compare label dot-dot",
        "[[compare.run]]\nlaw = \"smc\"\npreset = \"paper\"\nlabel = \"..\"\n",
        &["compare.run[1].label", "`..`"],
    ),
    (
        "compare label dot",
        "[[compare.run]]\nlaw = \"smc\"\npreset = \"paper\"\nlabel = \".\"\n",
        &["compare.run[1].label", "`.`"],
    ),
    (
        "compare label with a slash",
        "[[compare.run]]\nlaw = \"smc\"\npreset = \"paper\"\nlabel = \"../x\"\n",
        &["compare.run[1].label", "'/'"],
    ),
    (
        "compare label equal to a top-level file",
        "[[compare.run]]\nlaw = \"smc\"\npreset = \"paper\"\nlabel = \"summary.json\"\n",
        &["compare.run[1].label", "summary.json", "file"],
    ),
    (
        "compare label equal to the report",
        "[[compare.run]]\nlaw = \"smc\"\npreset = \"paper\"\nlabel = \"report.html\"\n",
        &["compare.run[1].label", "report.html"],
    ),
    (
        "compare label equal to a figure",
        "[[compare.run]]\nlaw = \"smc\"\npreset = \"paper\"\nlabel = \"torques.png\"\n",
        &["compare.run[1].label", "torques.png"],
    ),
    (
        "arc keys on a quintic",
        "[trajectory]\nangle = 1.0\n",
        &["trajectory.kind", "arc"],
    ),
];

#[test]
fn each_bad_scenario_gives_its_error() {
    for (what, text, needles) in CASES {
        let err = match load(text) {
            Ok(_) => panic!("{what}: accepted"),
            Err(e) => e.to_string(),
        };
        for n in *needles {
            assert!(err.contains(n), "{what}: `{n}` missing from: {err}");
        }
    }
}

#[test]
fn positions_far_outside_the_joint_range_are_rejected_not_run() {
    // q₂ = 1e18 rad used to run "ok" with a peak torque 2e21 times the limit.
    for (text, key) in [
        (
            "[trajectory]\nstart = [0.0, 1e18, 0.0, 0.0, 0.0, 0.0]\ngoal = [0.0, 1e18, 0.0, 0.0, 0.0, 0.0]\n",
            "trajectory.start",
        ),
        (
            "[trajectory]\ngoal = [0.0, 0.0, 4.0, 0.0, 0.0, 0.0]\n",
            "trajectory.goal",
        ),
        (
            "[initial]\noffset = [0.0, 0.0, 0.0, 0.0, 0.0, 7.0]\n",
            "initial.offset",
        ),
    ] {
        let err = load(text).unwrap_err().to_string();
        assert!(
            err.contains("bad.toml") && err.contains(key) && err.contains("position range"),
            "{err}"
        );
    }
}

#[test]
fn set_up_cost_does_not_grow_with_the_duration() {
    // d̄ and the stiffness estimate sample a bounded number of reference points: a 1e6 s run
    // that diverges after a few samples is set up as fast as an 8 s one (no timing assertion:
    // the old per-10-ms pre-pass made this test take ~25 s, the bounded one milliseconds).
    let sc = load("duration = 1e6\n[plant.disturbance]\nkind = \"step\"\ntorque = [0, 0, 0, 0, 0, 50]\nstart-time = 0.0\n")
        .unwrap();
    let sim = Simulation::new(&sc).unwrap();
    let r = sim
        .run(&sc.controller, &mut sim::simulate::NoSink, &mut |_| {})
        .unwrap();
    assert!(r.stop.is_some(), "the wrist must diverge at once");
    assert!(r.facts.controller_steps < 1000);
}

#[test]
fn a_time_series_of_terabytes_is_refused_naming_the_key() {
    // duration 1e6 s at 1 kHz used to start writing a 1.2 TB timeseries.csv.
    let sc = load("duration = 1e6\n").unwrap();
    let opts = sim::experiment::OutputOptions::default();
    let err = sim::experiment::check_output_size(&sc, &opts)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("output.record-every") && err.contains("bad.toml"),
        "{err}"
    );
    // Decimated enough, it is accepted.
    let opts = sim::experiment::OutputOptions {
        record_every: Some(1000),
        ..Default::default()
    };
    sim::experiment::check_output_size(&sc, &opts).unwrap();
}

#[test]
fn reserved_or_case_colliding_labels_are_refused() {
    for (text, needle) in [
        (
            "[[compare.run]]\nlaw = \"smc\"\npreset = \"paper\"\nlabel = \".sim-output.json\"\n",
            "compare.run[1].label",
        ),
        (
            "[[compare.run]]\nlaw = \"smc\"\npreset = \"paper\"\nlabel = \"a\"\n[[compare.run]]\nlaw = \"ntsm\"\npreset = \"paper\"\nlabel = \"A\"\n",
            "compare.run[2].label",
        ),
    ] {
        let err = load(text).unwrap_err().to_string();
        assert!(err.contains(needle), "{err}");
    }
}

#[test]
fn an_unreachable_arc_is_rejected_when_the_simulation_is_built() {
    let sc = load(
        "[trajectory]\nkind = \"arc\"\ncenter-offset = [0.0, 0.0, 3.0]\naxis = [1.0, 0.0, 0.0]\nangle = 3.0\n",
    )
    .expect("the file itself is valid");
    let err = Simulation::new(&sc).unwrap_err().to_string();
    assert!(
        err.contains("bad.toml") && err.contains("trajectory") && err.contains("θ"),
        "{err}"
    );
}

#[test]
fn arc_knot_spacing_1e_9_or_1e_300_is_rejected_naming_the_key_not_an_abort() {
    for spacing in ["1e-9", "1e-300", "5e-324"] {
        let text = format!(
            "[trajectory]\nkind = \"arc\"\ncenter-offset = [0.0, 0.0, -0.15]\nknot-spacing = {spacing}\n"
        );
        let started = std::time::Instant::now();
        let err = load(&text).expect_err("too many knots").to_string();
        assert!(
            err.contains("bad.toml")
                && err.contains("trajectory.knot-spacing")
                && err.contains("1e6"),
            "{spacing}: {err}"
        );
        assert!(started.elapsed().as_secs() < 2, "{spacing}: too slow");
    }
    // a huge move time with the default spacing names the key the user wrote
    let err = load("[trajectory]\nkind = \"arc\"\nmove-time = 1e300\n")
        .expect_err("too many knots")
        .to_string();
    assert!(err.contains("trajectory.move-time"), "{err}");
    // the limit itself is fine
    load("[trajectory]\nkind = \"arc\"\nmove-time = 5.0\nknot-spacing = 1e-5\n")
        .expect("5·10⁵ knots are allowed");
}

#[test]
fn timing_rate_1e_310_is_blamed_on_the_rate_not_on_max_step() {
    let err = load("[timing]\nrate = 1e-310\n")
        .expect_err("rejected")
        .to_string();
    assert!(err.contains("`timing.rate` = 1e-310"), "{err}");
    assert!(
        !err.contains("max-step"),
        "blames a key the file does not have: {err}"
    );
    // a written max-step is still checked under its own name
    let err = load("[timing]\nmax-step = inf\n")
        .expect_err("rejected")
        .to_string();
    assert!(err.contains("`timing.max-step` = inf"), "{err}");
}

#[test]
fn an_unknown_scenario_name_lists_the_builtins() {
    let err = Scenario::load("no-such-scenario").unwrap_err().to_string();
    assert!(
        err.contains("no-such-scenario") && err.contains("paper") && err.contains("sampled-500hz"),
        "{err}"
    );
}

fn tmp(name: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("bad-input-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d.join(name)
}

fn sim_cli(args: &[&str], stdin: Option<&str>) -> (Option<i32>, String, String) {
    use std::io::Write;
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_sim"));
    cmd.args(args)
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped());
    let mut child = cmd.spawn().unwrap();
    {
        let mut input = child.stdin.take().unwrap();
        if let Some(s) = stdin {
            input.write_all(s.as_bytes()).unwrap();
        }
    }
    let out = child.wait_with_output().unwrap();
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn cli_maps_bad_input_to_exit_code_2_without_panicking() {
    let file = tmp("bad-rate.toml");
    std::fs::write(&file, "[timing]\nrate = -5.0\n").unwrap();
    let out = tmp("out");
    let cases: Vec<(Vec<String>, Vec<&str>)> = vec![
        (
            vec![
                "run".into(),
                file.display().to_string(),
                "-o".into(),
                out.display().to_string(),
            ],
            vec!["bad-rate.toml", "timing.rate", "-5"],
        ),
        (
            vec!["compare".into(), "nope".into()],
            vec!["unknown scenario `nope`"],
        ),
        (
            vec![
                "run".into(),
                "paper".into(),
                "--record-every".into(),
                "0".into(),
            ],
            vec!["record-every"],
        ),
        (vec!["frobnicate".into()], vec!["frobnicate"]),
    ];
    for (args, needles) in cases {
        let a: Vec<&str> = args.iter().map(String::as_str).collect();
        let (code, _, err) = sim_cli(&a, None);
        assert_eq!(code, Some(2), "{args:?}: {err}");
        assert!(
            !err.contains("panicked") && !err.contains("RUST_BACKTRACE"),
            "{err}"
        );
        for n in needles {
            assert!(err.contains(n), "{args:?}: `{n}` missing from {err}");
        }
    }
}

#[test]
fn dynamics_reads_json_lines_and_names_the_bad_line() {
    let good = r#"{"q":[0,0,0,0,0,0],"qd":[0,0,0,0,0,0],"qdd":[0,0,0,0,0,0]}"#;
    let (code, out, err) = sim_cli(
        &["dynamics", "--robot", "ur5"],
        Some(&format!("{good}\n\n{good}\n")),
    );
    assert_eq!(code, Some(0), "{err}");
    let lines: Vec<serde_json::Value> = out
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), 2);
    // At q = 0 the stretched arm holds gravity on joints 2 and 3 only, and τ = g at rest.
    let g: Vec<f64> = serde_json::from_value(lines[0]["gravity"].clone()).unwrap();
    let tau: Vec<f64> = serde_json::from_value(lines[0]["tau"].clone()).unwrap();
    assert!(g[1] < -40.0 && g[2] < -10.0 && g[0].abs() < 1e-9, "{g:?}");
    // two generated functions (g alone and the full τ), equal to rounding
    assert!(
        g.iter()
            .zip(&tau)
            .all(|(a, b)| (a - b).abs() <= 1e-12 * (1.0 + b.abs())),
        "g {g:?} vs τ {tau:?}"
    );
    let m: Vec<Vec<f64>> = serde_json::from_value(lines[0]["M"].clone()).unwrap();
    assert!((0..6).all(|i| (0..6).all(|j| (m[i][j] - m[j][i]).abs() < 1e-12)));

    let (code, _, err) = sim_cli(
        &["dynamics", "--robot", "ur5-paper"],
        Some(&format!(
            "{good}\n{{\"q\":[0,0,0],\"qd\":[0,0,0,0,0,0],\"qdd\":[0,0,0,0,0,0]}}\n"
        )),
    );
    assert_eq!(code, Some(2));
    assert!(
        err.contains("<stdin>:2") && !err.contains("panicked"),
        "{err}"
    );
}

fn dynamics_lib(input: &[u8]) -> Result<String, String> {
    let mut out = Vec::new();
    sim::dynamics_io::dynamics_json_lines(
        RobotName::Generated(GeneratedRobot::Ur5),
        Default::default(),
        input,
        "states.jsonl",
        &mut out,
    )
    .map(|_| String::from_utf8(out).expect("utf-8 output"))
    .map_err(|e| e.to_string())
}

const GOOD: &str = r#"{"q":[0,0,0,0,0,0],"qd":[0,0,0,0,0,0],"qdd":[0,0,0,0,0,0]}"#;

#[test]
fn dynamics_dev_zero_is_a_line_too_long_error_not_an_abort() {
    // an endless line without a newline: the reader stops after 64 KiB + 1 byte
    let err = sim::dynamics_io::dynamics_json_lines(
        RobotName::Generated(GeneratedRobot::Ur5),
        Default::default(),
        std::io::BufReader::new(std::io::repeat(0)),
        "zeros",
        std::io::sink(),
    )
    .unwrap_err()
    .to_string();
    assert!(
        err.starts_with("zeros:1: ") && err.contains("65536 bytes"),
        "{err}"
    );
    let long = format!("{GOOD}\n{}\n", " ".repeat(70_000));
    let err = dynamics_lib(long.as_bytes()).unwrap_err();
    assert!(err.starts_with("states.jsonl:2: "), "{err}");
    // exactly at the limit is fine (a padded valid line)
    let padded = format!(
        "{GOOD}{}\n",
        " ".repeat(sim::dynamics_io::MAX_LINE_BYTES - GOOD.len())
    );
    assert_eq!(
        dynamics_lib(padded.as_bytes())
            .expect("64 KiB line")
            .lines()
            .count(),
        1
    );
    if std::path::Path::new("/dev/zero").exists() {
        let (code, out, err) = sim_cli(&["dynamics", "/dev/zero"], None);
        assert_eq!(code, Some(2), "{err}");
        assert!(out.is_empty());
        assert!(
            err.contains("/dev/zero:1") && err.contains("65536"),
            "{err}"
        );
    }
}

#[test]
fn dynamics_non_utf8_line_names_its_line_number() {
    let mut input = format!("{GOOD}\n").into_bytes();
    input.extend_from_slice(b"{\"q\":[0,0,0,0,0,\xff]}\n");
    let err = dynamics_lib(&input).unwrap_err();
    assert!(
        err.starts_with("states.jsonl:2: ") && err.contains("UTF-8"),
        "{err}"
    );
    let file = tmp("latin1.jsonl");
    std::fs::write(&file, &input).unwrap();
    let (code, _, err) = sim_cli(&["dynamics", &file.display().to_string()], None);
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("latin1.jsonl:2") && err.contains("UTF-8"),
        "{err}"
    );
}

#[test]
fn dynamics_q2_1e18_beyond_the_joint_limits_is_rejected_not_printed() {
    for (q, joint) in [
        ("[0,1e18,0,0,0,0]", "joint 2"),
        ("[0,1e100,0,0,0,0]", "joint 2"),
        ("[0,0,3.2,0,0,0]", "joint 3"), // the elbow is limited to ±π
        ("[0,0,0,0,0,-7]", "joint 6"),
    ] {
        let line = format!("{GOOD}\n{{\"q\":{q},\"qd\":[0,0,0,0,0,0],\"qdd\":[0,0,0,0,0,0]}}\n");
        let err = dynamics_lib(line.as_bytes()).unwrap_err();
        assert!(
            err.starts_with("states.jsonl:2: ") && err.contains(joint) && err.contains("limits"),
            "{q}: {err}"
        );
        let (code, out, err) = sim_cli(&["dynamics"], Some(&line));
        assert_eq!(code, Some(2), "{q}: {err}");
        assert!(
            err.contains("<stdin>:2") && err.contains(joint),
            "{q}: {err}"
        );
        assert!(!out.contains("null"), "{out}");
    }
    // within the limits is fine
    let ok = r#"{"q":[6.0,-6.0,3.1,0,0,0],"qd":[0,0,0,0,0,0],"qdd":[0,0,0,0,0,0]}"#;
    dynamics_lib(ok.as_bytes()).expect("inside the limits");
}

#[test]
fn dynamics_non_finite_output_is_an_error_never_null() {
    let line = r#"{"q":[0,0.5,0,0,0,0],"qd":[1e200,1e200,1e200,0,0,0],"qdd":[0,0,0,0,0,0]}"#;
    let err = dynamics_lib(line.as_bytes()).unwrap_err();
    assert!(
        err.starts_with("states.jsonl:1: ") && err.contains("not finite"),
        "{err}"
    );
    let (code, out, err) = sim_cli(&["dynamics"], Some(line));
    assert_eq!(code, Some(2), "{err}");
    assert!(!out.contains("null"), "{out}");
}

#[test]
fn mass_scale_1e308_or_payload_mass_1e308_is_rejected_naming_the_key() {
    let cases = [
        (
            "[plant.mismatch]\nmass-scale = [1e308, 1.0, 1.0, 1.0, 1.0, 1.0]\ninertia-scale = [1.0, 1.0, 1.0, 1.0, 1.0, 1.0]\n",
            "plant.mismatch.mass-scale",
            "link 1",
        ),
        (
            "[plant.mismatch]\nmass-scale = [1.0, 1.0, 1.0, 1.0, 1.0, 1.0]\ninertia-scale = [1.0, 1.0, 1e308, 1.0, 1.0, 1.0]\n",
            "plant.mismatch.inertia-scale",
            "link 3",
        ),
        // inertia-scale defaults to mass-scale: the mass is blamed first
        (
            "[plant.mismatch]\nmass-scale = [1.0, 1e7, 1.0, 1.0, 1.0, 1.0]\n",
            "plant.mismatch.mass-scale",
            "link 2",
        ),
        (
            "[plant.payload]\nmass = 1e308\ncom = [0.0, 0.0, 0.05]\n",
            "plant.payload.mass",
            "1e308",
        ),
        (
            "[plant.payload]\nmass = 1.0\ncom = [0.0, 0.0, 1e200]\n",
            "plant.payload.com",
            "1e200",
        ),
        // the payload alone is at the bound, link 6 plus payload exceeds it
        (
            "[plant.payload]\nmass = 1e6\ncom = [0.0, 0.0, 0.05]\n",
            "plant.payload.mass",
            "link 6 with this payload",
        ),
    ];
    for (text, key, needle) in cases {
        let err = load(text)
            .expect_err("varied robot must be rejected")
            .to_string();
        assert!(
            err.starts_with("bad.toml: ") && err.contains(key) && err.contains(needle),
            "{key}: {err}"
        );
        assert!(err.contains("bound"), "{key}: {err}");
    }
    // the CLI: exit 2 (bad input), not 3 (state not finite)
    let file = tmp("heavy.toml");
    std::fs::write(&file, cases[0].0).unwrap();
    let out = tmp("heavy-out");
    let (code, _, err) = sim_cli(
        &[
            "run",
            &file.display().to_string(),
            "-o",
            &out.display().to_string(),
            "--no-plots",
            "-q",
        ],
        None,
    );
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("plant.mismatch.mass-scale"), "{err}");
}

/// Runs the CLI in `cwd` and returns (exit code, stderr).
fn sim_cli_in(cwd: &std::path::Path, args: &[&str]) -> (Option<i32>, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_sim"))
        .current_dir(cwd)
        .args(args)
        .stdin(std::process::Stdio::null())
        .output()
        .unwrap();
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn scenario_name_dot_dot_cannot_write_outside_results() {
    // every place a user string becomes a path: the scenario `name` (results/<name>) and each
    // `[[compare.run]]` `label` (<output>/<label>)
    let root = tmp("escape");
    let cwd = root.join("a").join("b");
    std::fs::create_dir_all(&cwd).unwrap();
    let abs = root.join("absolute-target");
    let cases: Vec<(String, &str, &str)> = vec![
        ("name = \"../../x\"\n".into(), "run", "`name`"),
        (
            format!("name = {:?}\n", abs.display().to_string()),
            "run",
            "`name`",
        ),
        ("name = \"..\"\n".into(), "compare", "`name`"),
        (
            "[[compare.run]]\nlaw = \"smc\"\npreset = \"paper\"\nlabel = \"..\"\n".into(),
            "compare",
            "compare.run[1].label",
        ),
        (
            "[[compare.run]]\nlaw = \"smc\"\npreset = \"paper\"\nlabel = \".\"\n".into(),
            "compare",
            "compare.run[1].label",
        ),
    ];
    for (text, command, key) in cases {
        let file = cwd.join("escape.toml");
        std::fs::write(&file, format!("duration = 0.01\n{text}")).unwrap();
        let (code, err) = sim_cli_in(&cwd, &[command, "escape.toml", "--no-plots", "-q"]);
        assert_eq!(code, Some(2), "{text}: {err}");
        assert!(
            err.contains("escape.toml") && err.contains(key),
            "{text}: {err}"
        );
        assert!(!err.contains("panicked"), "{err}");
        assert!(
            !root.join("x").exists() && !abs.exists(),
            "{text}: wrote outside results/"
        );
        assert!(
            !cwd.join("results").exists(),
            "{text}: created results/ for a bad file"
        );
    }
    // a file stem is a safe default name: results/<stem>/run
    std::fs::write(cwd.join("ok.toml"), "duration = 0.01\n").unwrap();
    let (code, err) = sim_cli_in(&cwd, &["run", "ok.toml", "--no-plots", "-q"]);
    assert_eq!(code, Some(0), "{err}");
    assert!(
        cwd.join("results")
            .join("ok")
            .join("run")
            .join("summary.json")
            .exists()
    );
}

fn dynamics_mode(mode: sim::dynamics_io::DynamicsMode, input: &str) -> Result<String, String> {
    let mut out = Vec::new();
    sim::dynamics_io::dynamics_json_lines(
        RobotName::Generated(GeneratedRobot::Ur5),
        mode,
        input.as_bytes(),
        "modes.jsonl",
        &mut out,
    )
    .map(|_| String::from_utf8(out).expect("utf-8 output"))
    .map_err(|e| e.to_string())
}

#[test]
fn dynamics_forward_and_kinematics_modes_round_trip_and_name_bad_fields() {
    use sim::dynamics_io::DynamicsMode::{Forward, Inverse, Kinematics};
    let (q, qd, tau) = (
        [0.1, -1.2, 0.8, 0.0, 0.5, 0.0],
        [0.3, 0.0, -0.2, 0.1, 0.0, 0.0],
        [0.0, 60.0, 20.0, 0.0, 0.0, 0.0],
    );
    let line = |fields: &[(&str, [f64; 6])]| {
        let mut m = serde_json::Map::new();
        for (k, v) in fields {
            m.insert((*k).into(), serde_json::json!(v));
        }
        serde_json::Value::Object(m).to_string() + "\n"
    };
    // forward, then inverse of the result, gives the torque back
    let out = dynamics_mode(Forward, &line(&[("q", q), ("qd", qd), ("tau", tau)])).unwrap();
    let qdd: [f64; 6] = serde_json::from_value(
        serde_json::from_str::<serde_json::Value>(&out).unwrap()["qdd"].clone(),
    )
    .unwrap();
    let back = dynamics_mode(Inverse, &line(&[("q", q), ("qd", qd), ("qdd", qdd)])).unwrap();
    let back: [f64; 6] = serde_json::from_value(
        serde_json::from_str::<serde_json::Value>(&back).unwrap()["tau"].clone(),
    )
    .unwrap();
    for j in 0..6 {
        assert!(
            (back[j] - tau[j]).abs() < 1e-9,
            "joint {j}: {} vs {}",
            back[j],
            tau[j]
        );
    }
    // kinematics at q = 0 against the DH closed form of the robot file's numbers: the arm
    // stretched along −x: p = (−(a₂ + a₃), −(d₄ + d₆), d₁ − d₅)
    let robot = RobotName::Generated(GeneratedRobot::Ur5).robot().unwrap();
    let (a, d): (Vec<f64>, Vec<f64>) = robot.joints.iter().map(|j| (j.a, j.d)).unzip();
    let out = dynamics_mode(Kinematics, &line(&[("q", [0.0; 6])])).unwrap();
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let p: [f64; 3] = serde_json::from_value(v["p"].clone()).unwrap();
    let expected = [a[1] + a[2], -(d[3] + d[5]), d[0] - d[4]];
    for k in 0..3 {
        assert!(
            (p[k] - expected[k]).abs() < 1e-12,
            "p {p:?} vs {expected:?}"
        );
    }
    let r: [[f64; 3]; 3] = serde_json::from_value(v["R"].clone()).unwrap();
    let det = r[0][0] * (r[1][1] * r[2][2] - r[1][2] * r[2][1])
        - r[0][1] * (r[1][0] * r[2][2] - r[1][2] * r[2][0])
        + r[0][2] * (r[1][0] * r[2][1] - r[1][1] * r[2][0]);
    assert!((det - 1.0).abs() < 1e-12, "R is a rotation: det {det}");
    // fields the mode does not read, or misses, are named with the line
    for (mode, text, needle) in [
        (
            Forward,
            line(&[("q", q), ("qd", qd)]),
            "missing field `tau`",
        ),
        (
            Forward,
            line(&[("q", q), ("qd", qd), ("qdd", qd)]),
            "`qdd` is not an input of --mode forward",
        ),
        (
            Kinematics,
            line(&[("q", q), ("qd", qd)]),
            "`qd` is not an input of --mode kinematics",
        ),
        (
            Inverse,
            line(&[("q", q), ("qd", qd), ("qdd", qd), ("tau", tau)]),
            "`tau` is not an input",
        ),
    ] {
        let err = dynamics_mode(mode, &text).unwrap_err();
        assert!(
            err.starts_with("modes.jsonl:1: ") && err.contains(needle),
            "{err}"
        );
    }
}
