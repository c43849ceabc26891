//! Signals and standard output: SIGTERM/SIGINT stop a run at its next sample with every complete
//! row flushed and `summary.json` written (`completed: false`, exit 130); a reused output folder
//! never keeps the previous run's summary; a closed stdout is a quiet exit, a full one exit 1.

use std::io::Read;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn sim() -> Command {
    Command::new(env!("CARGO_BIN_EXE_sim"))
}

fn temp_dir(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("sim-signals-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// Waits for `path` to exist (the run has started writing), up to 60 s.
fn wait_for(path: &Path) {
    let start = Instant::now();
    while !path.exists() {
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "{} never appeared",
            path.display()
        );
        std::thread::sleep(Duration::from_millis(20));
    }
}

fn terminate_mid_run(signal: &str, dir: &Path) -> std::process::Output {
    // `friction` on the link-only UR5 needs ~190 RK4 substeps per sample: seconds of work.
    let mut child = sim()
        .args(["run", "friction", "--no-plots", "-q", "-o"])
        .arg(dir)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    wait_for(&dir.join("timeseries.csv"));
    std::thread::sleep(Duration::from_millis(300));
    let status = Command::new("kill")
        .args([signal, &child.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success());
    let start = Instant::now();
    loop {
        if child.try_wait().unwrap().is_some() {
            break;
        }
        assert!(
            start.elapsed() < Duration::from_secs(30),
            "did not stop after {signal}"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    child.wait_with_output().unwrap()
}

fn assert_complete_partial_output(dir: &Path, out: &std::process::Output) {
    assert_eq!(
        out.status.code(),
        Some(130),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("interrupted"), "{stderr}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["completed"], false);
    assert_eq!(summary["result"]["stop"]["kind"], "interrupted");
    let csv = std::fs::read_to_string(dir.join("timeseries.csv")).unwrap();
    let mut lines = csv.lines();
    let fields = lines.next().unwrap().split(',').count();
    let rows: Vec<&str> = lines.collect();
    assert!(rows.len() > 1 && rows.len() < 8001, "{} rows", rows.len());
    for r in &rows {
        assert_eq!(r.split(',').count(), fields, "cut row: {r}");
        assert!(
            r.split(',').all(|v| v.parse::<f64>().is_ok()),
            "bad row: {r}"
        );
    }
    assert_eq!(summary["csv_rows"].as_u64(), Some(rows.len() as u64));
}

#[test]
fn sigterm_stops_the_run_and_keeps_complete_outputs() {
    let dir = temp_dir("term");
    let out = terminate_mid_run("-TERM", &dir);
    assert_complete_partial_output(&dir, &out);
}

#[test]
fn sigint_stops_the_run_and_keeps_complete_outputs() {
    let dir = temp_dir("int");
    let out = terminate_mid_run("-INT", &dir);
    assert_complete_partial_output(&dir, &out);
}

#[test]
fn a_reused_folder_never_keeps_the_previous_runs_summary() {
    let dir = temp_dir("reuse");
    let status = sim()
        .args(["run", "paper", "--no-plots", "-q", "-o"])
        .arg(&dir)
        .stdout(Stdio::null())
        .status()
        .unwrap();
    assert!(status.success());
    let out = terminate_mid_run("-TERM", &dir);
    assert_complete_partial_output(&dir, &out);
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["scenario"]["name"], "friction");
}

#[test]
fn a_folder_of_another_command_or_with_user_files_is_refused() {
    let dir = temp_dir("refuse");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("notes.txt"), "mine").unwrap();
    let out = sim()
        .args(["run", "paper", "--no-plots", "-q", "-o"])
        .arg(&dir)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("--force") && err.contains(&*dir.display().to_string()),
        "{err}"
    );
    // With --force it runs and the user's file survives.
    let out = sim()
        .args(["run", "paper", "--no-plots", "-q", "--force", "-o"])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(out.status.success());
    assert_eq!(
        std::fs::read_to_string(dir.join("notes.txt")).unwrap(),
        "mine"
    );
    // A `compare` output is not overwritten by `run`.
    let cmp = temp_dir("refuse-compare");
    let ok = sim()
        .args(["compare", "paper", "--no-plots", "-q", "-o"])
        .arg(&cmp)
        .output()
        .unwrap();
    assert!(ok.status.success());
    let out = sim()
        .args(["run", "paper", "--no-plots", "-q", "-o"])
        .arg(&cmp)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("sim compare"));
}

#[test]
fn a_closed_stdout_is_a_quiet_exit_and_a_full_one_is_exit_1() {
    let mut child = sim()
        .arg("list")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let status = child.wait().unwrap();
    let mut err = String::new();
    child
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut err)
        .unwrap();
    assert_eq!(status.code(), Some(0), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    if Path::new("/dev/full").exists() {
        let full = std::fs::OpenOptions::new()
            .write(true)
            .open("/dev/full")
            .unwrap();
        let out = sim().arg("list").stdout(full).output().unwrap();
        assert_eq!(out.status.code(), Some(1));
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            err.contains("standard output") && !err.contains("panicked"),
            "{err}"
        );
    }
}
