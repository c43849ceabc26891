//! Campaigns on a real Slurm scheduler: a single-node cluster (slurm-wlm and munge from
//! Debian's packages, installed by `scripts/slurm-local.sh` if missing; daemons started with a
//! minimal configuration in a temporary folder) runs a small sweep as a job array plus a
//! dependent merge job; the merged outputs must equal a local run's. The daemons are stopped
//! afterwards, whatever the outcome.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::{Duration, Instant};

use sim::sweep::runner::{SweepOptions, run_sweep};
use sim::sweep::spec::Campaign;

const SCRIPT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../scripts/slurm-local.sh");

/// Stops the cluster when dropped (also when the test fails).
struct Cluster {
    dir: PathBuf,
}

impl Cluster {
    fn up(dir: &Path) -> Cluster {
        let out = Command::new("bash")
            .args([SCRIPT, "up"])
            .arg(dir)
            .output()
            .expect("bash runs");
        let cluster = Cluster {
            dir: dir.to_path_buf(),
        };
        assert!(
            out.status.success(),
            "the local Slurm cluster did not start (needs root or slurm-wlm and munge \
             installed):\n{}{}",
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        );
        cluster
    }

    fn conf(&self) -> PathBuf {
        self.dir.join("slurm.conf")
    }

    fn run(&self, program: &str, args: &[&str]) -> Output {
        Command::new(program)
            .args(args)
            .env("SLURM_CONF", self.conf())
            .output()
            .unwrap_or_else(|e| panic!("{program} cannot run: {e}"))
    }
}

impl Drop for Cluster {
    fn drop(&mut self) {
        let _ = Command::new("bash")
            .args([SCRIPT, "down"])
            .arg(&self.dir)
            .status();
    }
}

#[test]
fn a_sweep_runs_as_a_slurm_job_array_and_merges_to_the_local_result() {
    let root = std::env::temp_dir().join(format!("slurm-test-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&root);
    std::fs::create_dir_all(&root).unwrap();
    let spec = root.join("spec.toml");
    std::fs::write(
        &spec,
        r#"
name = "slurm-small"
scenario = "paper"
seed = 5
samples = 3
controllers = ["smc", "fgstsm"]
[set]
duration = 0.3
"initial.offset" = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
[[grid]]
path = "plant.disturbance.amplitude"
values = [0.0, 2.0]
[set.plant.disturbance]
kind = "sine"
amplitude = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
frequency = 1.0
[[random]]
path = "initial.offset"
distribution = "uniform"
low = -0.01
high = 0.01
elementwise = true
"#,
    )
    .unwrap();
    let cluster = Cluster::up(&root.join("cluster"));
    let out = root.join("out");
    let exe = env!("CARGO_BIN_EXE_sim");
    let submitted = Command::new(exe)
        .args([
            "sweep",
            spec.to_str().unwrap(),
            "--slurm",
            "--tasks",
            "4",
            "--submit",
            "-o",
        ])
        .arg(&out)
        .env("SLURM_CONF", cluster.conf())
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&submitted.stdout).to_string();
    assert!(
        submitted.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&submitted.stderr)
    );
    assert!(stdout.contains("4 array tasks"), "{stdout}");
    // "submitted: array job A, merge job M (afterok); …"
    let ids: Vec<String> = stdout
        .split("job ")
        .skip(1)
        .filter_map(|s| s.split([',', ' ']).next().map(String::from))
        .collect();
    assert_eq!(ids.len(), 2, "{stdout}");
    let (array, merge) = (&ids[0], &ids[1]);
    let script = std::fs::read_to_string(out.join("slurm/merge.sbatch")).unwrap();
    assert!(script.contains("sweep merge"), "{script}");
    // wait until both jobs have left the queue
    let start = Instant::now();
    loop {
        let q = cluster.run("squeue", &["-h", "-j", &format!("{array},{merge}")]);
        if String::from_utf8_lossy(&q.stdout).trim().is_empty() {
            break;
        }
        assert!(
            start.elapsed() < Duration::from_secs(300),
            "jobs still queued after 300 s:\n{}",
            String::from_utf8_lossy(&q.stdout)
        );
        std::thread::sleep(Duration::from_millis(500));
    }
    let job = cluster.run("scontrol", &["show", "job", merge]);
    let job = String::from_utf8_lossy(&job.stdout).to_string();
    let logs: Vec<String> = std::fs::read_dir(out.join("slurm/logs"))
        .map(|d| {
            d.filter_map(|e| e.ok())
                .map(|e| std::fs::read_to_string(e.path()).unwrap_or_default())
                .collect()
        })
        .unwrap_or_default();
    assert!(
        job.contains("JobState=COMPLETED"),
        "merge job did not complete:\n{job}\nlogs:\n{}",
        logs.join("\n---\n")
    );
    let tasks = cluster.run("scontrol", &["show", "job", array]);
    let tasks = String::from_utf8_lossy(&tasks.stdout).to_string();
    assert_eq!(tasks.matches("JobState=COMPLETED").count(), 4, "{tasks}");
    // four shard folders, merged into exactly what a local run writes
    for i in 1..=4 {
        assert!(
            out.join(format!("shards/{i:05}/runs.csv")).is_file(),
            "shard {i}"
        );
    }
    let campaign = Campaign::load(spec.to_str().unwrap(), None).unwrap();
    let local = root.join("local");
    run_sweep(
        &campaign,
        &local,
        &SweepOptions {
            plots: false,
            ..SweepOptions::default()
        },
    )
    .unwrap();
    for f in ["runs.csv", "summary.json"] {
        assert_eq!(
            std::fs::read_to_string(out.join(f)).unwrap(),
            std::fs::read_to_string(local.join(f)).unwrap(),
            "{f} of the Slurm run differs from the local run"
        );
    }
    drop(cluster);
    std::fs::remove_dir_all(&root).unwrap();
}
