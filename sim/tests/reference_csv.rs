//! A user's reference trajectory from CSV: it passes through every row, its interpolated
//! derivatives approach the true ones at the spline's order, the shipped example runs and tracks,
//! and every malformed or out-of-limit file is an error naming the file, line, column and value.

use std::path::{Path, PathBuf};

use controllers::DOF;
use sim::config::Scenario;
use sim::simulate::{NoSink, Simulation};
use sim::trajectory::{TableTrajectory, Trajectory};

const PI: f64 = std::f64::consts::PI;

fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// q(t) = A (1 − cos ωt)/2 per joint, and its derivatives.
fn wave(t: f64, i: usize) -> (f64, f64, f64) {
    let a = 0.1 * (i as f64 + 1.0);
    let w = 2.0 * PI / 2.0;
    (
        a * (1.0 - (w * t).cos()) / 2.0,
        a * w * (w * t).sin() / 2.0,
        a * w * w * (w * t).cos() / 2.0,
    )
}

fn table(step: f64, rows: usize, derivatives: usize) -> String {
    let mut s = String::from("t");
    for (name, count) in [("q", 0), ("qd", 1), ("qdd", 2)] {
        if count <= derivatives {
            for i in 1..=DOF {
                s.push_str(&format!(",{name}{i}"));
            }
        }
    }
    s.push('\n');
    for k in 0..rows {
        let t = k as f64 * step;
        s.push_str(&format!("{t}"));
        for d in 0..=derivatives {
            for i in 0..DOF {
                let v = wave(t, i);
                s.push_str(&format!(",{}", [v.0, v.1, v.2][d]));
            }
        }
        s.push('\n');
    }
    s
}

const FREE: [Option<[f64; 2]>; DOF] = [None; DOF];
const FAST: [f64; DOF] = [10.0; DOF];

#[test]
fn the_reference_passes_every_row_and_its_derivatives_converge() {
    for derivatives in [0, 1, 2] {
        let mut worst = [0.0f64; 3];
        let mut previous = [f64::INFINITY; 3];
        for step in [0.04, 0.02, 0.01] {
            let rows = (2.0 / step) as usize + 1;
            let r = TableTrajectory::parse(&table(step, rows, derivatives), &FREE, &FAST)
                .unwrap_or_else(|e| panic!("{e:?}"));
            assert_eq!(r.len(), rows);
            assert!((r.settle_time() - 2.0).abs() < 1e-12);
            // through every row, with the row's own q̇ and q̈ (the first row included)
            for k in 0..rows - 1 {
                let (t, knot) = r.knot(k).unwrap();
                let s = r.sample(t);
                for i in 0..DOF {
                    assert!((s.q[i] - wave(t, i).0).abs() < 1e-15, "row {k}");
                    assert!((s.qd[i] - knot.qd[i]).abs() < 1e-12, "row {k}: q̇");
                    assert!((s.qdd[i] - knot.qdd[i]).abs() < 1e-9, "row {k}: q̈");
                    if derivatives >= 1 {
                        assert_eq!(knot.qd[i], wave(t, i).1, "row {k}: the file's q̇");
                    }
                }
            }
            // between rows, away from the natural ends (where q̈ = 0 is imposed), against the
            // true derivatives
            worst = [0.0; 3];
            for k in 0..1000 {
                let t = 0.5 + k as f64 * 1e-3;
                let s = r.sample(t);
                for i in 0..DOF {
                    let (q, qd, qdd) = wave(t, i);
                    worst[0] = worst[0].max((s.q[i] - q).abs());
                    worst[1] = worst[1].max((s.qd[i] - qd).abs());
                    worst[2] = worst[2].max((s.qdd[i] - qdd).abs());
                }
            }
            eprintln!(
                "derivatives given {derivatives}, step {step}: worst q, q̇, q̈ errors {worst:?}"
            );
            for d in 0..3 {
                assert!(
                    worst[d] < previous[d] || worst[d] < 1e-9,
                    "{d}: {worst:?} vs {previous:?}"
                );
            }
            previous = worst;
        }
        // at the finest step the reference is the wave to spline accuracy
        assert!(
            worst[0] < 1e-6 && worst[1] < 1e-4 && worst[2] < 1e-2,
            "{worst:?}"
        );
    }
}

#[test]
fn a_reference_that_starts_moving_keeps_its_first_velocity() {
    let csv = "t,q1,q2,q3,q4,q5,q6,qd1,qd2,qd3,qd4,qd5,qd6\n\
               0,0,0,0,0,0,0,0.5,0,0,0,0,0\n\
               1,0.5,0,0,0,0,0,0.5,0,0,0,0,0\n\
               2,1.0,0,0,0,0,0,0,0,0,0,0,0\n";
    let r = TableTrajectory::parse(csv, &FREE, &FAST).unwrap();
    assert_eq!(r.sample(0.0).qd[0], 0.5);
    assert_eq!(r.sample(-1e-9).qd[0], 0.0, "at rest before the start");
    assert_eq!(r.sample(2.0).q[0], 1.0);
    assert_eq!(r.end()[0], 1.0);
}

#[test]
fn the_shipped_example_runs_and_tracks() {
    let sc = Scenario::load(
        &workspace()
            .join("examples/wave-reference.toml")
            .display()
            .to_string(),
    )
    .unwrap_or_else(|e| panic!("{e}"));
    let mut ct = sc.clone();
    ct.set_controller_preset(controllers::Law::ComputedTorque, controllers::Preset::Paper);
    let sim = Simulation::new(&ct).unwrap();
    let r = sim.run(&ct.controller, &mut NoSink, &mut |_| {}).unwrap();
    assert!(r.stop.is_none());
    let e = r
        .metrics
        .max_error
        .unwrap()
        .iter()
        .fold(0.0f64, |m, v| m.max(v.abs()));
    eprintln!("computed torque on the CSV reference: worst error {e:e} rad");
    assert!(e < 5e-3, "{e:e}");
    // the reference moved the arm: the first and the middle rows differ
    let table = sc.trajectory.table.as_ref().expect("read");
    let (_, first) = table.knot(0).unwrap();
    let (_, middle) = table.knot(table.len() / 4).unwrap();
    assert!((first.q[2] - middle.q[2]).abs() > 0.1);
    assert_eq!(sc.trajectory.start, first.q);
}

fn error_of(csv: &str) -> String {
    let dir =
        PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("csv-ref-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("ref.csv"), csv).unwrap();
    Scenario::from_toml_str(
        "[trajectory]\nkind = \"csv\"\nfile = \"ref.csv\"\n",
        "user.toml",
        "user",
        Some(&dir),
    )
    .expect_err("rejected")
    .to_string()
}

#[test]
fn bad_reference_files_are_named_errors() {
    let good = table(0.1, 21, 0);
    let lines: Vec<&str> = good.lines().collect();
    let with_line = |k: usize, new: &str| {
        let mut l = lines.clone();
        l[k] = new;
        l.join("\n")
    };
    let cases: Vec<(String, Vec<&str>)> = vec![
        (
            with_line(3, "0.2,0,9.5,0,0,0,0"),
            vec!["ref.csv:4", "q_2_rad", "9.5", "position range"],
        ),
        (
            with_line(3, "0.1,0,0,0,0,0,0"),
            vec!["ref.csv:4", "does not increase"],
        ),
        (
            with_line(1, "0.5,0,0,0,0,0,0"),
            vec!["ref.csv:2", "must be 0"],
        ),
        (
            with_line(2, "0.1,0,NaN,0,0,0,0"),
            vec!["ref.csv:3", "q2", "not finite"],
        ),
        (
            with_line(2, "0.1,0,x,0,0,0,0"),
            vec!["ref.csv:3", "q2", "not a number"],
        ),
        (
            good.replace("q6", "z6"),
            vec!["ref.csv:1", "position column"],
        ),
        (
            good.replacen("t,", "t,qd1,", 1),
            vec!["ref.csv:1", "all six joints or none"],
        ),
        (lines[..2].join("\n"), vec!["1 data rows"]),
        // 2 rad in 0.1 s on the UR5's wrist (limit π rad/s)
        (
            with_line(2, "0.1,0,0,0,0,0,2.0"),
            vec!["velocity limit", "q̇_6", "interpolated"],
        ),
    ];
    for (csv, needles) in cases {
        let err = error_of(&csv);
        for n in needles.iter().chain(&["user.toml", "trajectory.file"]) {
            assert!(err.contains(n), "`{n}` missing from {err}");
        }
    }
    // keys that the file provides are refused beside it
    let err = Scenario::from_toml_str(
        "[trajectory]\nkind = \"csv\"\nfile = \"x.csv\"\nmove-time = 2.0\n",
        "user.toml",
        "user",
        None,
    )
    .unwrap_err()
    .to_string();
    assert!(err.contains("move-time"), "{err}");
    let err = Scenario::from_toml_str("[trajectory]\nkind = \"csv\"\n", "user.toml", "user", None)
        .unwrap_err()
        .to_string();
    assert!(err.contains("needs `file`"), "{err}");
}
