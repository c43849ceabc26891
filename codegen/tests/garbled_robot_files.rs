//! Property test over garbled robot files (random byte edits, NaN/inf/1e308/−0 and other edge
//! numbers, deleted and duplicated lines, truncation; see `tests/fuzz/mutate.rs`): the validator
//! never panics and its errors name the file; the `codegen` CLI never panics and exits 0 or 1
//! (its documented codes for a file it can parse as arguments), naming the file on error.
//!
//! Cases: 256 validator cases per seed (the UR5 and paper files as written, and the UR5 file
//! without comments and with a short `source`, so that most edits hit numbers) and 32 CLI
//! cases on the compact seed (each accepted file generates a module, about 0.5 s in a debug
//! build).

#[path = "../../tests/fuzz/mutate.rs"]
mod mutate;

use std::path::PathBuf;
use std::process::Command;
use std::sync::atomic::{AtomicUsize, Ordering};

use codegen::Robot;
use proptest::prelude::*;

const UR5: &str = include_str!("../../robots/ur5.toml");
const UR5_PAPER: &str = include_str!("../../robots/ur5-paper.toml");

/// `robots/ur5.toml` without comments and with a one-word `source`.
fn compact_ur5() -> String {
    UR5.lines()
        .filter(|l| !l.trim_start().starts_with('#'))
        .map(|l| {
            if l.starts_with("source = ") {
                "source = \"test\"".to_string()
            } else {
                l.split(" #").next().unwrap_or(l).to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n")
}

fn check_validator(text: &str) -> Result<(), TestCaseError> {
    if let Err(e) = Robot::from_toml_str(text, "garbled.toml") {
        let msg = e.to_string();
        prop_assert!(msg.starts_with("garbled.toml: "), "{msg}");
    }
    Ok(())
}

proptest! {
    #![proptest_config(mutate::config(256))]

    #[test]
    fn garbled_ur5_toml_is_an_error_naming_the_file_never_a_panic(
        text in mutate::garbled_text(UR5)
    ) {
        check_validator(&text)?;
    }

    #[test]
    fn garbled_ur5_paper_toml_is_an_error_naming_the_file_never_a_panic(
        text in mutate::garbled_text(UR5_PAPER)
    ) {
        check_validator(&text)?;
    }

    #[test]
    fn garbled_compact_ur5_toml_is_an_error_naming_the_file_never_a_panic(
        text in mutate::garbled_text(&compact_ur5())
    ) {
        check_validator(&text)?;
    }
}

static CASE: AtomicUsize = AtomicUsize::new(0);

proptest! {
    #![proptest_config(mutate::config(32))]

    #[test]
    fn garbled_robot_file_gives_codegen_exit_0_or_1_never_a_panic(
        bytes in mutate::garbled(&compact_ur5())
    ) {
        let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("codegen-garbled");
        std::fs::create_dir_all(&dir).expect("temp dir");
        let path = dir.join(format!(
            "garbled-{}-{}.toml",
            std::process::id(),
            CASE.fetch_add(1, Ordering::Relaxed)
        ));
        std::fs::write(&path, &bytes).expect("write");
        let out = Command::new(env!("CARGO_BIN_EXE_codegen"))
            .arg(&path)
            .arg("--stats")
            .output()
            .expect("codegen runs");
        let stderr = String::from_utf8_lossy(&out.stderr);
        let code = out.status.code();
        prop_assert!(matches!(code, Some(0 | 1)), "exit {code:?}: {stderr}");
        prop_assert!(!stderr.contains("panicked"), "{stderr}");
        if code == Some(1) {
            let name = path.file_name().expect("name").to_string_lossy().into_owned();
            prop_assert!(stderr.starts_with("error: ") && stderr.contains(&name), "{stderr}");
        }
        std::fs::remove_file(&path).ok();
    }
}
