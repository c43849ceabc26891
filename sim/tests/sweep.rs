//! Campaign runner (`sim sweep`): determinism across thread counts and shard splits, merge
//! equal to an unsharded run, resume after SIGTERM, named spec errors, and a grid point equal
//! to the single run of the same scenario.

use std::path::{Path, PathBuf};
use std::process::Command;

use sim::config::Scenario;
use sim::simulate::{NoSink, Simulation};
use sim::sweep::columns::metric_values;
use sim::sweep::runner::{SweepOptions, run_sweep};
use sim::sweep::runs::RunTable;
use sim::sweep::shard::merge;
use sim::sweep::spec::Campaign;

fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("sweep-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A small campaign: 3 grid points × 2 Monte Carlo replicates × 2 controllers, 0.3 s each.
const SMALL: &str = r#"
name = "small"
scenario = "paper"
seed = 11
samples = 2
controllers = ["smc", "fgstsm"]
[set]
duration = 0.3
"plant.mismatch.mass-scale" = [1.0, 1.0, 1.0, 1.0, 1.0, 1.0]
"initial.offset" = [0.01, -0.01, 0.01, 0.0, 0.0, 0.0]
plant.payload = { mass = 0.0, com = [0.0, 0.0, 0.05] }
[[grid]]
name = "payload"
path = "plant.payload.mass"
values = [0.0, 1.0, 2.5]
[[random]]
name = "mass"
path = "plant.mismatch.mass-scale"
distribution = "uniform"
low = 0.9
high = 1.1
elementwise = true
"#;

fn write_spec(dir: &Path, text: &str) -> PathBuf {
    let p = dir.join("spec.toml");
    std::fs::write(&p, text).unwrap();
    p
}

fn opts(threads: usize, shard: Option<(u64, u64)>) -> SweepOptions {
    SweepOptions {
        threads: Some(threads),
        shard,
        plots: false,
        ..SweepOptions::default()
    }
}

fn read(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap()
}

#[test]
fn results_do_not_depend_on_threads_shards_or_order_and_merge_equals_one_run() {
    let root = temp("determinism");
    let spec = write_spec(&root, SMALL);
    let c = Campaign::load(spec.to_str().unwrap(), None).unwrap();
    assert_eq!(c.samples(), 6);
    let one = root.join("one");
    let two = root.join("two");
    let out1 = run_sweep(&c, &one, &opts(1, None)).unwrap();
    assert_eq!((out1.runs_expected, out1.runs_done), (12, 12));
    run_sweep(&c, &two, &opts(2, None)).unwrap();
    assert_eq!(read(&one.join("runs.csv")), read(&two.join("runs.csv")));
    assert_eq!(
        read(&one.join("summary.json")),
        read(&two.join("summary.json"))
    );
    // shards: 3 of them, run in reverse order, then merged
    let mut dirs = Vec::new();
    for i in (1..=3).rev() {
        let d = root.join(format!("shard{i}"));
        let o = run_sweep(&c, &d, &opts(1, Some((i, 3)))).unwrap();
        assert_eq!(o.runs_expected, 4);
        dirs.push(d);
    }
    let merged = root.join("merged");
    merge(&dirs, &merged, false, false).unwrap();
    assert_eq!(read(&one.join("runs.csv")), read(&merged.join("runs.csv")));
    assert_eq!(
        read(&one.join("summary.json")),
        read(&merged.join("summary.json"))
    );
    // a missing shard or a repeated one is refused by name
    let err = merge(&dirs[..2], &root.join("m2"), false, false)
        .unwrap_err()
        .to_string();
    assert!(err.contains("missing"), "{err}");
    let twice = vec![dirs[0].clone(), dirs[0].clone(), dirs[1].clone()];
    let err = merge(&twice, &root.join("m3"), false, false)
        .unwrap_err()
        .to_string();
    assert!(err.contains("twice"), "{err}");
    // controllers of a sample share its plant: the draws are in the row, equal for both
    let t = RunTable::read(&one.join("runs.csv"), &c.param_columns(), &c.metric_columns)
        .unwrap()
        .0;
    for pair in t.rows.chunks(2) {
        assert_eq!(pair[0].sample, pair[1].sample);
        assert_eq!(pair[0].params, pair[1].params);
    }
    // replicates share their draws across grid points (common random numbers)
    let mass = |s: u64| t.rows.iter().find(|r| r.sample == s).unwrap().params[1..].to_vec();
    assert_eq!(mass(0), mass(2));
    assert_ne!(mass(0), mass(1));
    std::fs::remove_dir_all(&root).unwrap();
}

#[test]
fn results_do_not_depend_on_the_lane_count() {
    // 6 samples × 4 controllers on parametric plants (the payload grid, the mass draws), a
    // sensor noise level drawn per replicate (its own seed), and zero torque: an open-loop law
    // that runs alone beside the batched ones
    let text = SMALL.replace(
        "controllers = [\"smc\", \"fgstsm\"]",
        "controllers = [\"smc\", \"fgstsm\", \"ntsm\", \"zero-torque\"]\npairs = [[\"fgstsm\", \"smc\"]]",
    ) + "\n[[random]]\nname = \"q-std\"\npath = \"sensor.q-std\"\ndistribution = \"uniform\"\nlow = 0.0\nhigh = 1e-4\n";
    let root = temp("lanes");
    let spec = write_spec(&root, &text);
    let c = Campaign::load(spec.to_str().unwrap(), None).unwrap();
    // the samples do share batches: the batched laws' keys agree across samples, the
    // open-loop law has none
    let sims: Vec<Simulation> = (0..c.samples())
        .map(|s| Simulation::new(&c.sample(s).unwrap().scenario).unwrap())
        .collect();
    for run in &sims[0].scenario().compare {
        let keys: Vec<_> = sims
            .iter()
            .map(|sim| sim::batch::batch_key(sim, run))
            .collect();
        if run.config.law().is_open_loop() {
            assert!(keys.iter().all(Result::is_err));
        } else {
            assert!(
                keys.iter().all(|k| k.is_ok() && *k == keys[0]),
                "{}",
                run.label
            );
        }
    }
    let mut outputs = Vec::new();
    for (lanes, threads) in [(1, 1), (4, 2), (8, 1), (8, 2)] {
        let dir = root.join(format!("lanes{lanes}-threads{threads}"));
        let o = run_sweep(
            &c,
            &dir,
            &SweepOptions {
                lanes: Some(lanes),
                ..opts(threads, None)
            },
        )
        .unwrap();
        assert_eq!((o.runs_expected, o.runs_done), (24, 24));
        outputs.push((read(&dir.join("runs.csv")), read(&dir.join("summary.json"))));
    }
    for (k, out) in outputs.iter().enumerate().skip(1) {
        assert!(out.0 == outputs[0].0, "runs.csv of case {k} differs");
        assert!(out.1 == outputs[0].1, "summary.json of case {k} differs");
    }
    let err = run_sweep(
        &c,
        &root.join("bad"),
        &SweepOptions {
            lanes: Some(3),
            ..opts(1, None)
        },
    )
    .unwrap_err()
    .to_string();
    assert!(err.contains("--lanes") && err.contains('3'), "{err}");
    std::fs::remove_dir_all(&root).unwrap();
}

#[test]
fn a_grid_point_is_the_single_run_of_the_same_scenario() {
    let root = temp("single");
    let spec = write_spec(
        &root,
        r#"
scenario = "paper"
controllers = ["fgstsm"]
[set]
duration = 0.4
"plant.mismatch.mass-scale" = [1.0, 1.0, 1.0, 1.0, 1.0, 1.0]
[[grid]]
path = "plant.mismatch.mass-scale"
values = [0.8, 1.3]
"#,
    );
    let c = Campaign::load(spec.to_str().unwrap(), None).unwrap();
    run_sweep(&c, &root.join("out"), &opts(2, None)).unwrap();
    let t = RunTable::read(
        &root.join("out/runs.csv"),
        &c.param_columns(),
        &c.metric_columns,
    )
    .unwrap()
    .0;
    // the same scenario written by hand, run by the simulator directly
    let text = r#"
duration = 0.4
[controller]
law = "fgstsm"
preset = "paper"
[plant.mismatch]
mass-scale = [1.3, 1.3, 1.3, 1.3, 1.3, 1.3]
"#;
    let sc = Scenario::from_toml_str(text, "by hand", "x", None).unwrap();
    let sim = Simulation::new(&sc).unwrap();
    let r = sim.run(&sc.controller, &mut NoSink, &mut |_| {}).unwrap();
    let expected = metric_values(&r.metrics, &sc.bands);
    let row = t.rows.iter().find(|r| r.grid == 1).unwrap();
    assert_eq!(row.metrics, expected);
    std::fs::remove_dir_all(&root).unwrap();
}

/// The error of a spec with `top` keys, `[set]` keys `set` and the tables `body`, or
/// `accepted` if it plans and runs.
fn spec_error3(top: &str, set: &str, body: &str) -> String {
    let text = format!(
        "scenario = \"paper\"\ncontrollers = [\"smc\"]\n{top}\n[set]\nduration = 0.05\n{set}\n{body}"
    );
    static CALLS: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let n = CALLS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let root = temp(&format!("spec-error-{n}"));
    let spec = write_spec(&root, &text);
    let c = Campaign::load(spec.to_str().unwrap(), None);
    let message = match c {
        Err(e) => e.to_string(),
        // errors of a drawn sample surface when the campaign plans its samples
        Ok(c) => run_sweep(&c, &root.join("out"), &opts(1, None))
            .map(|_| "accepted".to_string())
            .unwrap_or_else(|e| e.to_string()),
    };
    std::fs::remove_dir_all(&root).unwrap();
    message
}

fn spec_error(body: &str) -> String {
    spec_error3("", "", body)
}

#[test]
fn spec_errors_name_the_key_and_the_value() {
    let e = spec_error("[[grid]]\npath = \"plant.mismatch.mass-scal\"\nvalues = [1.0]\n");
    assert!(e.contains("mass-scal"), "{e}");
    let e = spec_error("[[grid]]\npath = \"sensor.q-std\"\nlinspace = [0.0, 1.0, 0]\n");
    assert!(e.contains("grid[1].linspace") && e.contains("empty"), "{e}");
    let e = spec_error("[[grid]]\npath = \"sensor.q-std\"\nvalues = []\n");
    assert!(e.contains("grid[1].values"), "{e}");
    let e = spec_error3(
        "samples = 3",
        "",
        "[[random]]\npath = \"sensor.q-std\"\ndistribution = \"normal\"\nmean = 0.0\nstd = -1.0\n",
    );
    assert!(e.contains("random[1].std") && e.contains("-1"), "{e}");
    let e = spec_error3("samples = 0", "", "");
    assert!(e.contains("`samples` = 0"), "{e}");
    let e = spec_error(
        "[[random]]\npath = \"sensor.q-std\"\ndistribution = \"uniform\"\nlow = 0.0\nhigh = 1e-4\n",
    );
    assert!(e.contains("samples"), "{e}");
    let e = spec_error("[[grid]]\npath = \"seed\"\nvalues = [1]\n");
    assert!(e.contains("grid[1].path"), "{e}");
    let e = spec_error("[[grid]]\npath = \"controller.k9\"\nvalues = [1.0]\n");
    assert!(e.contains("k9"), "{e}");
    // a distribution that makes a mass ≤ 0: rejected, naming the sample, the key and the value…
    let scale = "\"plant.mismatch.mass-scale\" = [1.0, 1.0, 1.0, 1.0, 1.0, 1.0]";
    let mass = "[[random]]\npath = \"plant.mismatch.mass-scale\"\ndistribution = \"normal\"\n\
                mean = 1.0\nstd = 1.0\nelementwise = true\n";
    let e = spec_error3("samples = 40", scale, mass);
    assert!(
        e.contains("sample") && e.contains("plant.mismatch.mass-scale") && e.contains("> 0"),
        "{e}"
    );
    // …or kept admissible as the spec says
    let e = spec_error3(
        "samples = 40",
        scale,
        &format!("{mass}min = 0.05\nmax = 3.0\noutside = \"error\"\n"),
    );
    assert!(e.contains("admissible range"), "{e}");
    for policy in ["clip", "resample"] {
        let e = spec_error3(
            "samples = 40",
            scale,
            &format!("{mass}min = 0.05\noutside = \"{policy}\"\n"),
        );
        assert_eq!(e, "accepted", "{policy}");
    }
}

#[test]
fn a_killed_sweep_resumes_to_the_same_outputs_without_duplicates() {
    let root = temp("resume");
    let spec = write_spec(
        &root,
        r#"
scenario = "paper"
seed = 3
samples = 30
controllers = ["smc", "ntsm"]
[set]
duration = 0.5
"initial.offset" = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
[[random]]
path = "initial.offset"
distribution = "normal"
mean = 0.0
std = 0.01
elementwise = true
"#,
    );
    let exe = env!("CARGO_BIN_EXE_sim");
    let killed = root.join("killed");
    let mut child = Command::new(exe)
        .args([
            "sweep",
            spec.to_str().unwrap(),
            "--threads",
            "1",
            "--no-plots",
            "-q",
            "-o",
        ])
        .arg(&killed)
        .spawn()
        .unwrap();
    // wait for a few rows, then SIGTERM
    let runs = killed.join("runs.csv");
    let start = std::time::Instant::now();
    loop {
        let lines = std::fs::read_to_string(&runs).map_or(0, |t| t.lines().count());
        if lines >= 5 || start.elapsed().as_secs() > 120 {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let status = Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success());
    let code = child.wait().unwrap().code();
    let c = Campaign::load(spec.to_str().unwrap(), None).unwrap();
    let partial = RunTable::read(&runs, &c.param_columns(), &c.metric_columns)
        .unwrap()
        .0;
    if code == Some(130) {
        assert!(partial.rows.len() < 60, "interrupted but complete");
    } else {
        // the machine was fast enough to finish first: still a valid outcome, nothing to resume
        assert_eq!(code, Some(0));
    }
    // rerun: resumes, finishes, and equals an uninterrupted run
    let status = Command::new(exe)
        .args(["sweep", spec.to_str().unwrap(), "--no-plots", "-q", "-o"])
        .arg(&killed)
        .status()
        .unwrap();
    assert!(status.success());
    let clean = root.join("clean");
    run_sweep(&c, &clean, &opts(2, None)).unwrap();
    let resumed = read(&runs);
    assert_eq!(resumed, read(&clean.join("runs.csv")));
    assert_eq!(
        read(&killed.join("summary.json")),
        read(&clean.join("summary.json"))
    );
    // no duplicate rows (the reader rejects duplicates) and every run present
    let t = RunTable::read(&runs, &c.param_columns(), &c.metric_columns)
        .unwrap()
        .0;
    assert_eq!(t.rows.len(), 60);
    // another campaign in the same folder is refused by name
    let other = write_spec(
        &root,
        "scenario = \"paper\"\ncontrollers = [\"smc\"]\n[set]\nduration = 0.05\n",
    );
    let c2 = Campaign::load(other.to_str().unwrap(), None).unwrap();
    let err = run_sweep(&c2, &killed, &opts(1, None))
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("another spec") && err.contains("--force"),
        "{err}"
    );
    std::fs::remove_dir_all(&root).unwrap();
}

#[test]
fn kept_time_series_are_the_best_and_worst_runs_rerun_exactly() {
    let root = temp("keep");
    let spec = write_spec(&root, SMALL);
    let c = Campaign::load(spec.to_str().unwrap(), None).unwrap();
    let dir = root.join("out");
    let o = SweepOptions {
        keep_timeseries: 1,
        ..opts(2, None)
    };
    run_sweep(&c, &dir, &o).unwrap();
    let t = RunTable::read(&dir.join("runs.csv"), &c.param_columns(), &c.metric_columns)
        .unwrap()
        .0;
    let col = c
        .metric_columns
        .iter()
        .position(|m| m == "rms_error_max_rad")
        .unwrap();
    for label in ["smc", "fgstsm"] {
        let mut mine: Vec<_> = t.rows.iter().filter(|r| r.controller == label).collect();
        mine.sort_by(|a, b| a.metrics[col].unwrap().total_cmp(&b.metrics[col].unwrap()));
        for (row, tag) in [(mine[0], "best"), (mine[mine.len() - 1], "worst")] {
            let sub = dir.join(format!("timeseries/{label}-s{}-{tag}", row.sample));
            let csv = std::fs::read_to_string(sub.join("timeseries.csv")).unwrap();
            // 0.3 s at 1 kHz: 301 samples and the header
            assert_eq!(csv.lines().count(), 302, "{}", sub.display());
            let summary: serde_json::Value =
                serde_json::from_str(&std::fs::read_to_string(sub.join("summary.json")).unwrap())
                    .unwrap();
            let rms = summary["result"]["metrics"]["rms_error"]
                .as_array()
                .unwrap()
                .iter()
                .map(|v| v.as_f64().unwrap())
                .fold(f64::MIN, f64::max);
            assert_eq!(Some(rms), row.metrics[col], "the rerun is the same run");
        }
    }
    std::fs::remove_dir_all(&root).unwrap();
}

#[test]
fn more_spec_errors_are_named() {
    let big: String = (1..=4)
        .map(|k| format!("[[grid]]\nname = \"a{k}\"\npath = \"sensor.q-std\"\nlinspace = [0.0, 1e-6, 65536]\n"))
        .collect();
    let e = spec_error(&big);
    assert!(e.contains("exceeds"), "{e}");
    let e = spec_error("[[grid]]\nname = \"a,b\"\npath = \"sensor.q-std\"\nvalues = [0.0]\n");
    assert!(e.contains("grid[1].name") && e.contains("comma"), "{e}");
    let e = spec_error("[[grid]]\nname = \"status\"\npath = \"sensor.q-std\"\nvalues = [0.0]\n");
    assert!(e.contains("another column"), "{e}");
    let e = spec_error3(
        "samples = 2",
        "",
        "[[random]]\npath = \"sensor.q-std\"\ndistribution = \"uniform\"\nlow = -1e308\nhigh = 1e308\n",
    );
    assert!(
        e.contains("random[1].high") && e.contains("not finite"),
        "{e}"
    );
}

#[test]
fn elementwise_gain_draws_scale_each_controllers_own_gains() {
    let root = temp("gains");
    let spec = write_spec(
        &root,
        r#"
scenario = "paper"
samples = 2
seed = 4
controllers = ["smc", "ntsm"]
[set]
duration = 0.05
[[random]]
path = "controller.phi"
mode = "scale"
distribution = "uniform"
low = 0.5
high = 2.0
elementwise = true
"#,
    );
    let c = Campaign::load(spec.to_str().unwrap(), None).unwrap();
    let plan = c.sample(1).unwrap();
    let draws: Vec<f64> = plan.params.iter().map(|p| p.as_f64().unwrap()).collect();
    assert_eq!(draws.len(), 6);
    let phi = |k: usize| -> Vec<f64> {
        let t = toml::Table::try_from(&plan.scenario.compare[k].config).unwrap();
        t["phi"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_float().unwrap())
            .collect()
    };
    let base = |law| {
        let cfg =
            controllers::ControllerConfig::preset_for(law, controllers::Preset::Paper, &[0.0; 6]);
        let t = toml::Table::try_from(&cfg).unwrap();
        t["phi"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_float().unwrap())
            .collect::<Vec<_>>()
    };
    for (k, law) in [controllers::Law::Smc, controllers::Law::Ntsm]
        .into_iter()
        .enumerate()
    {
        let b = base(law);
        for j in 0..6 {
            assert_eq!(phi(k)[j], b[j] * draws[j], "controller {k} joint {j}");
        }
    }
    std::fs::remove_dir_all(&root).unwrap();
}

#[test]
fn a_sample_that_cannot_be_set_up_is_a_result_and_the_folder_is_locked_while_running() {
    let root = temp("setup");
    // an explicit single RK4 substep is stable for the base plant but not once a drawn
    // viscous friction of 10–20 N·m·s/rad acts on the light wrist
    let spec = write_spec(
        &root,
        r#"
scenario = "paper"
samples = 2
controllers = ["smc", "fgstsm"]
[set]
duration = 0.05
"timing.substeps" = 1
plant.friction = { viscous = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0], coulomb = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0] }
[[random]]
path = "plant.friction.viscous"
distribution = "uniform"
low = 10.0
high = 20.0
"#,
    );
    let c = Campaign::load(spec.to_str().unwrap(), None).unwrap();
    let dir = root.join("out");
    let out = run_sweep(&c, &dir, &opts(1, None)).unwrap();
    assert_eq!((out.runs_expected, out.runs_failed), (4, 4));
    let summary: serde_json::Value =
        serde_json::from_str(&read(&dir.join("summary.json"))).unwrap();
    let g = &summary["groups"][0]["controllers"][0];
    assert_eq!(g["failure_rate"], 1.0);
    assert_eq!(g["statuses"]["setup-failed"], 2);
    // a second process cannot write into a folder that is being written
    let lock = sim::sweep::output::DirLock::take(&dir).unwrap();
    let err = run_sweep(&c, &dir, &opts(1, None)).unwrap_err().to_string();
    assert!(
        err.contains(".sweep.lock") && err.contains("running a sweep"),
        "{err}"
    );
    drop(lock);
    run_sweep(&c, &dir, &opts(1, None)).unwrap();
    std::fs::remove_dir_all(&root).unwrap();
}
