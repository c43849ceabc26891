//! A diverging run stops cleanly at the first bad state, names the reason, time and joint, and
//! keeps every sample written so far (CSV flushed, summary written, CLI exit code 3).

use std::path::PathBuf;
use std::process::Command;

use sim::config::Scenario;
use sim::experiment::{OutputOptions, run_into};
use sim::simulate::{Simulation, StopReason};

/// Computed torque at the paper gains cannot hold a 1 N·m step on joint 6 (≈ 7600 rad/s² on
/// the wrist's 1.3e-4 kg·m²): the wrist spins up past 10× its velocity limit within ~20 ms.
const DIVERGING: &str = r#"
name = "diverging"
description = "1 N m step on joint 6 at t = 0.3 s"
duration = 2.0
[controller]
law = "computed-torque"
preset = "paper"
[plant.disturbance]
kind = "step"
torque = [0.0, 0.0, 0.0, 0.0, 0.0, 1.0]
start-time = 0.3
"#;

fn out_dir(name: &str) -> PathBuf {
    let d =
        PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

#[test]
fn diverging_run_stops_with_reason_and_keeps_its_samples() {
    let scenario = Scenario::from_toml_str(DIVERGING, "diverging.toml", "diverging", None).unwrap();
    let sim = Simulation::new(&scenario).unwrap();
    let dir = out_dir("diverging-lib");
    let (result, trace) = run_into(
        &sim,
        &scenario.controller,
        &dir,
        &OutputOptions::default(),
        &mut |_| {},
    )
    .unwrap();
    let stop = result.stop.clone().expect("the run diverges");
    let (t, joint) = match stop {
        StopReason::VelocityLimit {
            t,
            joint,
            velocity,
            threshold,
        } => {
            assert!(velocity.abs() > threshold);
            (t, joint)
        }
        StopReason::NonFinite { t, joint } => (t, joint),
        other => panic!("unexpected stop {other:?}"),
    };
    assert_eq!(joint, 6);
    assert!(t > 0.3 && t < 0.5, "t = {t}");

    // Every controller sample up to the stop is in the CSV, each row complete and finite.
    let csv = std::fs::read_to_string(dir.join("timeseries.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse::<f64>().unwrap()).collect())
        .collect();
    assert_eq!(rows.len() as u64, result.facts.controller_steps);
    assert!(
        rows.iter()
            .all(|r| r.len() == header.len() && r.iter().all(|v| v.is_finite()))
    );
    let t_last = rows.last().unwrap()[0];
    assert!(
        (t_last + 1e-3 - t).abs() < 1e-9,
        "last row at {t_last}, stop at {t}"
    );
    assert!(trace.buckets().last().unwrap().last.t <= t_last);

    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["completed"], false);
    assert_eq!(summary["result"]["stop"]["joint"], 6);
    assert!(
        summary["stop_message"]
            .as_str()
            .unwrap()
            .contains("joint 6")
    );
}

#[test]
fn cli_exits_3_and_writes_outputs_for_a_diverging_run() {
    let dir = out_dir("diverging-cli");
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("diverging.toml");
    std::fs::write(&file, DIVERGING).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_sim"))
        .args(["run", file.to_str().unwrap(), "--no-plots", "-q", "-o"])
        .arg(dir.join("out"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(3));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("diverged") && err.contains("joint 6") && !err.contains("panicked"),
        "{err}"
    );
    assert!(dir.join("out/timeseries.csv").exists() && dir.join("out/summary.json").exists());
}
