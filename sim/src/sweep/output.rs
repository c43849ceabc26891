//! A campaign's output folder: the marker that makes reruns resume (same fingerprint and
//! shard) and refuses to mix campaigns, `campaign.json` (what merge needs), and the final
//! outputs written from `runs.csv` alone.

use std::path::{Path, PathBuf};

use serde_json::json;

use super::runner::{SweepOptions, timeseries_dir};
use super::runs::{RunStatus, RunTable};
use super::spec::Campaign;
use super::summary::{SweepSummary, summarise, summary_markdown};
use crate::SimError;
use crate::experiment::{OUTPUT_MARKER, OutputOptions, remove_if_exists, run_into};
use crate::simulate::Simulation;

/// Files a sweep writes at the top of its folder (besides figures, listed in the marker).
pub const SWEEP_FILES: &[&str] = &[
    "runs.csv",
    "runs.csv.partial",
    "summary.json",
    "summary.json.partial",
    "metrics.md",
    "report.html",
    "campaign.json",
];

/// An exclusive claim on a campaign folder (`.sweep.lock` holding the process id), so two
/// processes never append to the same `runs.csv`; released when dropped. A lock whose process
/// is gone (killed with SIGKILL) is taken over.
#[derive(Debug)]
pub struct DirLock {
    path: PathBuf,
}

/// The lock file's name.
pub const LOCK_FILE: &str = ".sweep.lock";

impl DirLock {
    /// Takes the lock of `dir`.
    ///
    /// # Errors
    /// [`SimError::Locked`] when a live process holds it; [`SimError::Write`].
    pub fn take(dir: &Path) -> Result<DirLock, SimError> {
        std::fs::create_dir_all(dir).map_err(io(dir))?;
        let path = dir.join(LOCK_FILE);
        for _ in 0..2 {
            match std::fs::File::create_new(&path) {
                Ok(mut f) => {
                    use std::io::Write;
                    writeln!(f, "{}", std::process::id()).map_err(io(&path))?;
                    return Ok(DirLock { path });
                }
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                    let holder = std::fs::read_to_string(&path).unwrap_or_default();
                    let pid: Option<u32> = holder.trim().parse().ok();
                    let alive = pid.is_some_and(|p| Path::new(&format!("/proc/{p}")).exists());
                    if alive {
                        return Err(SimError::Locked {
                            path,
                            reason: format!(
                                "process {} is running a sweep in this folder; wait for it, or \
                                 use another `-o` folder",
                                holder.trim()
                            ),
                        });
                    }
                    // a stale lock of a process that no longer exists
                    remove_if_exists(&path)?;
                }
                Err(source) => return Err(SimError::Write { path, source }),
            }
        }
        Err(SimError::Locked {
            path,
            reason: "could not take the lock (another process keeps taking it)".into(),
        })
    }
}

impl Drop for DirLock {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.path);
    }
}

/// What [`prepare_sweep_dir`] found.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct OutputState {
    /// The folder holds this campaign's (and shard's) earlier output: resume it.
    pub resume: bool,
}

fn io(path: &Path) -> impl Fn(std::io::Error) -> SimError + '_ {
    move |source| SimError::Write {
        path: path.to_path_buf(),
        source,
    }
}

fn read_marker(dir: &Path) -> Option<serde_json::Value> {
    std::fs::read_to_string(dir.join(OUTPUT_MARKER))
        .ok()
        .and_then(|t| serde_json::from_str(&t).ok())
}

fn shard_json(shard: Option<(u64, u64)>) -> serde_json::Value {
    shard.map_or(serde_json::Value::Null, |(i, n)| json!([i, n]))
}

/// Writes the marker of `campaign` (and `shard`) into `dir`, listing `figures` (file names).
fn write_marker(
    campaign: &Campaign,
    dir: &Path,
    shard: Option<(u64, u64)>,
    figures: &[String],
) -> Result<(), SimError> {
    let marker = json!({
        "command": "sweep",
        "campaign": campaign.info.name,
        "fingerprint": campaign.fingerprint(),
        "shard": shard_json(shard),
        "figures": figures,
        "written_by": concat!("sim ", env!("CARGO_PKG_VERSION")),
    });
    let path = dir.join(OUTPUT_MARKER);
    std::fs::write(&path, marker.to_string() + "\n").map_err(io(&path))
}

/// Removes what an earlier sweep wrote into `dir` (its files, the figures its marker lists and
/// the kept time series).
fn clear_sweep_files(dir: &Path, marker: Option<&serde_json::Value>) -> Result<(), SimError> {
    for f in SWEEP_FILES {
        remove_if_exists(&dir.join(f))?;
    }
    let figures = marker
        .and_then(|m| m.get("figures"))
        .and_then(|f| f.as_array())
        .cloned()
        .unwrap_or_default();
    for f in figures.iter().filter_map(|f| f.as_str()) {
        if crate::config::path_component_problem(f).is_none() {
            remove_if_exists(&dir.join(f))?;
        }
    }
    let ts = timeseries_dir(dir);
    if ts.is_dir() {
        std::fs::remove_dir_all(&ts).map_err(io(&ts))?;
    }
    Ok(())
}

/// Makes `dir` ready for `campaign` (shard `shard`): resume when it holds the same campaign and
/// shard, start fresh when it is new or empty, refuse otherwise unless `force`.
///
/// # Errors
/// [`SimError::OutputInUse`] naming what the folder holds; [`SimError::Write`].
pub fn prepare_sweep_dir(
    campaign: &Campaign,
    dir: &Path,
    shard: Option<(u64, u64)>,
    force: bool,
) -> Result<OutputState, SimError> {
    let fingerprint = campaign.fingerprint();
    if dir.exists() {
        let marker = read_marker(dir);
        let empty = std::fs::read_dir(dir)
            .map_err(io(dir))?
            .flatten()
            .all(|e| e.file_name() == LOCK_FILE);
        let command = marker
            .as_ref()
            .and_then(|m| m.get("command"))
            .and_then(|c| c.as_str());
        let same = command == Some("sweep")
            && marker
                .as_ref()
                .and_then(|m| m.get("fingerprint"))
                .and_then(|f| f.as_str())
                == Some(fingerprint.as_str());
        let same_shard = marker.as_ref().and_then(|m| m.get("shard")) == Some(&shard_json(shard));
        if same && same_shard {
            return Ok(OutputState { resume: true });
        }
        if !empty && !force {
            let what = match (command, same) {
                (Some("sweep"), true) => format!(
                    "it holds shard {} of this campaign, not {}",
                    marker
                        .as_ref()
                        .and_then(|m| m.get("shard"))
                        .map_or("?".into(), |s| s.to_string()),
                    shard_json(shard)
                ),
                (Some("sweep"), false) => format!(
                    "it holds campaign `{}` with another spec, robot or program version \
                     (fingerprint {} ≠ {fingerprint})",
                    marker
                        .as_ref()
                        .and_then(|m| m.get("campaign"))
                        .and_then(|c| c.as_str())
                        .unwrap_or("?"),
                    marker
                        .as_ref()
                        .and_then(|m| m.get("fingerprint"))
                        .and_then(|c| c.as_str())
                        .unwrap_or("?"),
                ),
                (Some(c), _) => format!("it holds the output of `sim {c}`"),
                (None, _) => "it is not empty and is not an output folder of `sim`".into(),
            };
            return Err(SimError::OutputInUse {
                path: dir.to_path_buf(),
                reason: format!(
                    "{what}; choose another `-o` folder, or pass --force to start this campaign \
                     there afresh (only files `sim sweep` writes are replaced)"
                ),
            });
        }
        clear_sweep_files(dir, marker.as_ref())?;
    }
    std::fs::create_dir_all(dir).map_err(io(dir))?;
    write_marker(campaign, dir, shard, &[])?;
    let info = json!({
        "fingerprint": fingerprint,
        "campaign": campaign.info,
        "samples": campaign.samples(),
        "shard": shard_json(shard),
        "param_columns": campaign.param_columns(),
        "metric_columns": campaign.metric_columns,
        "spec": campaign.source.argument(),
        "robot_override": campaign.robot.map(|r| r.name()),
    });
    let path = dir.join("campaign.json");
    crate::output::write_json(&path, &info)?;
    Ok(OutputState { resume: false })
}

fn write_text(path: &Path, text: &str) -> Result<(), SimError> {
    std::fs::write(path, text).map_err(io(path))
}

/// Writes the final outputs of the rows in `table` (read back from `runs.csv`): the sorted
/// `runs.csv` (only when `complete`: until then it stays the append log), `summary.json`,
/// `metrics.md`, and with `opts.plots` the figures and `report.html`; then the kept time series.
///
/// # Errors
/// [`SimError::Write`], and set-up errors of a kept rerun.
pub fn finish_outputs(
    campaign: &Campaign,
    dir: &Path,
    mut table: RunTable,
    expected: u64,
    opts: &SweepOptions,
    complete: bool,
) -> Result<SweepSummary, SimError> {
    let order: Vec<String> = campaign
        .info
        .controllers
        .iter()
        .map(|c| c.label.clone())
        .collect();
    table.sort(&order);
    if complete {
        table.write_atomic(&dir.join("runs.csv"))?;
    }
    let summary = summarise(
        &campaign.info,
        &table,
        expected,
        opts.shard.map(|(i, n)| [i, n]),
    );
    let tmp = dir.join("summary.json.partial");
    crate::output::write_json(&tmp, &summary)?;
    std::fs::rename(&tmp, dir.join("summary.json")).map_err(io(dir))?;
    let markdown = summary_markdown(&summary);
    write_text(&dir.join("metrics.md"), &markdown)?;
    let mut figure_files = Vec::new();
    if opts.plots {
        let figures = super::figures::write_figures(dir, &summary, &table)?;
        for f in &figures {
            figure_files.push(format!("{}.png", f.stem));
            figure_files.push(format!("{}.svg", f.stem));
        }
        super::report::write_report(dir, &summary, &figures, &markdown)?;
    }
    write_marker(campaign, dir, opts.shard, &figure_files)?;
    if complete && opts.keep_timeseries > 0 {
        keep_timeseries(campaign, dir, &table, opts.keep_timeseries)?;
    }
    Ok(summary)
}

/// Reruns the `k` best and `k` worst completed runs per controller (by worst-joint RMS error)
/// with their full time series into `dir/timeseries/LABEL-sS-{best,worst}/`. A rerun is the
/// same run: every sample is a deterministic function of the spec.
fn keep_timeseries(
    campaign: &Campaign,
    dir: &Path,
    table: &RunTable,
    k: usize,
) -> Result<(), SimError> {
    let Some(col) = table.metrics.iter().position(|m| m == "rms_error_max_rad") else {
        return Ok(());
    };
    let root = timeseries_dir(dir);
    for c in &campaign.info.controllers {
        let mut ranked: Vec<(f64, u64)> = table
            .rows
            .iter()
            .filter(|r| r.controller == c.label && r.status == RunStatus::Completed)
            .filter_map(|r| r.metrics[col].map(|v| (v, r.sample)))
            .collect();
        ranked.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        let mut chosen: Vec<(u64, &str)> =
            ranked.iter().take(k).map(|&(_, s)| (s, "best")).collect();
        for &(_, s) in ranked.iter().rev().take(k) {
            if !chosen.iter().any(|&(x, _)| x == s) {
                chosen.push((s, "worst"));
            }
        }
        for (s, tag) in chosen {
            let plan = campaign.sample(s)?;
            let sim = Simulation::new(&plan.scenario)?;
            let Some(run) = plan.scenario.compare.iter().find(|r| r.label == c.label) else {
                continue;
            };
            let sub: PathBuf = root.join(format!("{}-s{s}-{tag}", c.label));
            let opts = OutputOptions {
                plots: false,
                ..OutputOptions::default()
            };
            run_into(&sim, run, &sub, &opts, &mut |_| {})?;
        }
    }
    Ok(())
}
