//! Property test over garbled scenario files and `sim dynamics` input (random byte edits,
//! NaN/inf/1e308/−0 and other edge numbers, deleted and duplicated lines (duplicated keys),
//! truncation; see `tests/fuzz/mutate.rs`): nothing panics, every error names the origin file,
//! `sim dynamics` never prints `null` or a non-finite number and exits 0 or 2 (its documented
//! codes for good and bad input).
//!
//! Cases: 384 scenario cases (over all built-in scenarios), 256 `dynamics` library cases and
//! 24 `sim dynamics` CLI cases.

#[path = "../../tests/fuzz/mutate.rs"]
mod mutate;

use std::path::PathBuf;
use std::process::Command;
use std::sync::atomic::{AtomicUsize, Ordering};

use proptest::prelude::*;
use sim::config::{BUILTIN_SCENARIOS, GeneratedRobot, RobotName, Scenario};

const STATES: &str = r#"{"q":[0.1,-0.5,0.3,0,0.2,0],"qd":[0.1,0,0,0,0,0],"qdd":[0,0,0,0.5,0,0]}

{"q":[0,0,0,0,0,0],"qd":[0,0,0,0,0,0],"qdd":[0,0,0,0,0,0]}
{"q":[1,2,3,-1,-2,-3],"qd":[1,1,1,1,1,1],"qdd":[-1,-1,-1,-1,-1,-1]}
"#;

fn garbled_scenario() -> impl Strategy<Value = String> {
    proptest::sample::select(BUILTIN_SCENARIOS)
        .prop_flat_map(|(_, text)| mutate::garbled_text(text))
}

/// Every output line is a JSON object of finite numbers (no `null`).
fn check_output(out: &str) -> Result<(), TestCaseError> {
    prop_assert!(!out.contains("null"), "{out}");
    for line in out.lines() {
        let v: serde_json::Value = serde_json::from_str(line).expect("output is JSON");
        for key in ["M", "coriolis", "gravity", "tau"] {
            prop_assert!(v.get(key).is_some(), "{line}");
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(mutate::config(384))]

    #[test]
    fn garbled_scenario_is_an_error_naming_the_file_never_a_panic(text in garbled_scenario()) {
        if let Err(e) = Scenario::from_toml_str(&text, "garbled.toml", "garbled", None) {
            let msg = e.to_string();
            prop_assert!(msg.starts_with("garbled.toml: "), "{msg}");
            prop_assert!(e.is_input_error(), "{msg}");
        }
    }
}

proptest! {
    #![proptest_config(mutate::config(256))]

    #[test]
    fn garbled_dynamics_lines_are_an_error_naming_the_line_never_null(
        bytes in mutate::garbled(STATES)
    ) {
        let mut out = Vec::new();
        let result = sim::dynamics_io::dynamics_json_lines(
            RobotName::Generated(GeneratedRobot::Ur5),
            Default::default(),
            &bytes[..],
            "garbled.jsonl",
            &mut out,
        );
        check_output(&String::from_utf8(out).expect("UTF-8 output"))?;
        if let Err(e) = result {
            let msg = e.to_string();
            prop_assert!(msg.starts_with("garbled.jsonl:"), "{msg}");
        }
    }
}

static CASE: AtomicUsize = AtomicUsize::new(0);

proptest! {
    #![proptest_config(mutate::config(24))]

    #[test]
    fn garbled_dynamics_file_gives_exit_0_or_2_never_a_panic(bytes in mutate::garbled(STATES)) {
        let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("sim-garbled");
        std::fs::create_dir_all(&dir).expect("temp dir");
        let path = dir.join(format!(
            "garbled-{}-{}.jsonl",
            std::process::id(),
            CASE.fetch_add(1, Ordering::Relaxed)
        ));
        std::fs::write(&path, &bytes).expect("write");
        let out = Command::new(env!("CARGO_BIN_EXE_sim"))
            .arg("dynamics")
            .arg(&path)
            .output()
            .expect("sim runs");
        let stderr = String::from_utf8_lossy(&out.stderr);
        let code = out.status.code();
        prop_assert!(matches!(code, Some(0 | 2)), "exit {code:?}: {stderr}");
        prop_assert!(!stderr.contains("panicked"), "{stderr}");
        check_output(&String::from_utf8_lossy(&out.stdout))?;
        if code == Some(2) {
            let name = path.file_name().expect("name").to_string_lossy().into_owned();
            prop_assert!(stderr.starts_with("error: ") && stderr.contains(&name), "{stderr}");
        }
        std::fs::remove_file(&path).ok();
    }
}
