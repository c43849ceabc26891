//! A closed or full standard output never makes `codegen` panic: a broken pipe (the reader went
//! away, `| head -0`) is a quiet exit 0, a full device is exit 1 naming standard output.

use std::process::{Command, Stdio};

fn codegen(args: &[&str]) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_codegen"));
    c.current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
        .args(args)
        .stderr(Stdio::piped());
    c
}

#[test]
fn codegen_stats_into_a_closed_pipe_exits_quietly_instead_of_panicking() {
    for args in [
        &["robots/ur5.toml", "--stats"][..],
        &["robots/ur5.toml"][..],
    ] {
        let (reader, writer) = std::io::pipe().expect("pipe");
        drop(reader); // every write now fails with EPIPE
        let out = codegen(args).stdout(writer).output().expect("codegen runs");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(0), "{args:?}: {stderr}");
        assert!(stderr.is_empty(), "{args:?}: {stderr}");
    }
}

#[test]
fn codegen_into_dev_full_exits_1_naming_standard_output() {
    let Ok(full) = std::fs::OpenOptions::new().write(true).open("/dev/full") else {
        eprintln!("no /dev/full on this system; skipped");
        return;
    };
    for args in [
        &["robots/ur5.toml", "--stats"][..],
        &["robots/ur5.toml"][..],
    ] {
        let out = codegen(args)
            .stdout(full.try_clone().expect("clone"))
            .output()
            .expect("codegen runs");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{args:?}: {stderr}");
        assert!(stderr.contains("standard output"), "{args:?}: {stderr}");
        assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
        assert_eq!(stderr.lines().count(), 1, "{args:?}: one line: {stderr}");
    }
}
