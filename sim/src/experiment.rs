//! What `sim run` and `sim compare` do, as library functions: run controllers on a scenario and
//! write their outputs (CSV, JSON, figures, report) into a directory.
//!
//! Layout of `sim run SCENARIO -o DIR`: `DIR/timeseries.csv`, `DIR/summary.json`,
//! `DIR/metrics.md`, `DIR/*.png|svg`. Layout of `sim compare SCENARIO -o DIR`:
//! `DIR/<label>/timeseries.csv` and `DIR/<label>/summary.json` per controller, overlay figures
//! `DIR/*.png|svg`, `DIR/summary.json` (all runs), `DIR/metrics.md` and `DIR/report.html`.
//!
//! Output folders are never mixed ([`prepare_output_dir`]): each holds a marker
//! `.sim-output.json` naming the command that wrote it; a non-empty folder without a marker of
//! the same command is refused unless `force`, and a folder that is reused has the previous
//! output's files removed first. `summary.json` is written to a temporary name and renamed into
//! place, and a stale one is removed before a run starts, so a folder never holds a summary of
//! one run beside the time series of another.

use std::path::{Path, PathBuf};

use crate::SimError;
use crate::config::{ControllerRun, Scenario};
use crate::output::{
    CsvWriter, FIGURES, Figure, FigureContext, PlotSeries, RunSummary, Trace, draw_figures,
    metrics_markdown, write_json, write_report,
};
use crate::simulate::{RunResult, Simulation};

/// Most rows one `timeseries.csv` may get (≈ 1.2 kB each, so ≈ 12 GB); a longer or faster run
/// must decimate with `output.record-every` / `--record-every`.
pub const MAX_CSV_ROWS: u64 = 10_000_000;

/// Refuses a run whose time series would exceed [`MAX_CSV_ROWS`] rows, naming the key to change.
///
/// # Errors
/// [`SimError::InvalidValue`] for `output.record-every`.
pub fn check_output_size(scenario: &Scenario, opts: &OutputOptions) -> Result<(), SimError> {
    let every = opts.record_every.unwrap_or(scenario.record_every).max(1);
    let samples = (scenario.duration * scenario.timing.rate).round() + 1.0;
    let rows = (samples / every as f64).ceil();
    if rows > MAX_CSV_ROWS as f64 {
        let needed = (samples / MAX_CSV_ROWS as f64).ceil();
        return Err(SimError::InvalidValue {
            file: scenario.origin.clone(),
            key: "output.record-every".into(),
            value: every.to_string(),
            reason: format!(
                "timeseries.csv would get {rows:.3e} rows (about {:.0} GB; duration {} s at {} Hz), \
                 more than the limit of {MAX_CSV_ROWS}: set `output.record-every` (or \
                 --record-every) to at least {needed:.0}",
                rows * 1.2e-6,
                scenario.duration,
                scenario.timing.rate
            ),
        });
    }
    Ok(())
}

/// The marker file of an output folder.
pub const OUTPUT_MARKER: &str = ".sim-output.json";

/// Which command wrote an output folder.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OutputKind {
    /// `sim run`.
    Run,
    /// `sim compare`.
    Compare,
}

impl OutputKind {
    fn name(self) -> &'static str {
        match self {
            OutputKind::Run => "run",
            OutputKind::Compare => "compare",
        }
    }
}

/// Files a run or comparison writes at the top of its folder (besides figures).
const RUN_FILES: &[&str] = &[
    "timeseries.csv",
    "summary.json",
    "metrics.md",
    "report.html",
];

fn io_err(path: &Path) -> impl Fn(std::io::Error) -> SimError + '_ {
    move |source| SimError::Write {
        path: path.to_path_buf(),
        source,
    }
}

/// Makes `dir` ready for the output of `kind`: creates it, or checks that it is empty or a
/// previous output of the same command (its marker), and removes that previous output's files
/// (top-level files, figures, and the run folders the marker lists). With `force` a non-empty
/// folder of another kind is reused too (only files this program writes are removed).
///
/// # Errors
/// [`SimError::OutputInUse`] for a non-empty folder that is not a previous output of `kind`
/// (without `force`); [`SimError::Write`] for I/O failures.
pub fn prepare_output_dir(
    dir: &Path,
    kind: OutputKind,
    labels: &[&str],
    force: bool,
) -> Result<(), SimError> {
    if dir.exists() {
        let marker = dir.join(OUTPUT_MARKER);
        let previous: Option<serde_json::Value> = std::fs::read_to_string(&marker)
            .ok()
            .and_then(|t| serde_json::from_str(&t).ok());
        let empty = std::fs::read_dir(dir)
            .map_err(io_err(dir))?
            .next()
            .is_none();
        let same = previous
            .as_ref()
            .and_then(|v| v.get("command"))
            .and_then(|c| c.as_str())
            == Some(kind.name());
        if !empty && !same && !force {
            let what = match previous.as_ref().and_then(|v| v.get("command")) {
                Some(c) => format!("it holds the output of `sim {}`", c.as_str().unwrap_or("?")),
                None => "it is not empty and is not an output folder of `sim`".to_string(),
            };
            return Err(SimError::OutputInUse {
                path: dir.to_path_buf(),
                reason: format!(
                    "{what}; choose another `-o` folder, or pass --force to write into it \
                     (only files `sim {}` writes are replaced)",
                    kind.name()
                ),
            });
        }
        // Remove what a previous output left, so the folder never mixes two runs.
        let mut old_runs: Vec<String> = previous
            .as_ref()
            .and_then(|v| v.get("runs"))
            .and_then(|r| r.as_array())
            .map(|a| {
                a.iter()
                    .filter_map(|x| x.as_str().map(String::from))
                    .collect()
            })
            .unwrap_or_default();
        old_runs.extend(labels.iter().map(|l| l.to_string()));
        for f in RUN_FILES {
            remove_if_exists(&dir.join(f))?;
        }
        for fig in FIGURES {
            for ext in ["png", "svg"] {
                remove_if_exists(&dir.join(format!("{}.{ext}", fig.stem)))?;
            }
        }
        for label in old_runs {
            let sub = dir.join(&label);
            if sub.is_dir() {
                for f in RUN_FILES {
                    remove_if_exists(&sub.join(f))?;
                }
                // Leaves a folder the user put other files into.
                let _ = std::fs::remove_dir(&sub);
            }
        }
    }
    std::fs::create_dir_all(dir).map_err(io_err(dir))?;
    let marker = serde_json::json!({
        "command": kind.name(),
        "runs": labels,
        "written_by": concat!("sim ", env!("CARGO_PKG_VERSION")),
    });
    let path = dir.join(OUTPUT_MARKER);
    std::fs::write(&path, marker.to_string() + "\n").map_err(io_err(&path))
}

/// Removes `path` if it exists.
pub(crate) fn remove_if_exists(path: &Path) -> Result<(), SimError> {
    match std::fs::remove_file(path) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
        Err(source) => Err(SimError::Write {
            path: path.to_path_buf(),
            source,
        }),
    }
}

/// Writes `value` as JSON to `path` through a temporary file renamed into place.
fn write_json_atomic<T: serde::Serialize>(path: &Path, value: &T) -> Result<(), SimError> {
    let tmp: PathBuf = path.with_extension("json.partial");
    write_json(&tmp, value)?;
    std::fs::rename(&tmp, path).map_err(io_err(path))
}

/// Output options shared by `run` and `compare`.
#[derive(Clone, Debug)]
pub struct OutputOptions {
    /// CSV decimation override (`--record-every`); `None` keeps the scenario's.
    pub record_every: Option<u64>,
    /// Draw figures (and, for compare, the report).
    pub plots: bool,
    /// Points per series kept for the figures.
    pub max_plot_points: usize,
    /// Write into a non-empty folder that is not a previous output of the same command.
    pub force: bool,
    /// Set by a signal handler: every run stops at its next sample and keeps its outputs.
    pub interrupt: Option<std::sync::Arc<std::sync::atomic::AtomicBool>>,
}

impl Default for OutputOptions {
    fn default() -> Self {
        Self {
            record_every: None,
            plots: true,
            max_plot_points: 2000,
            force: false,
            interrupt: None,
        }
    }
}

fn create_dir(dir: &Path) -> Result<(), SimError> {
    std::fs::create_dir_all(dir).map_err(|source| SimError::Write {
        path: dir.to_path_buf(),
        source,
    })
}

/// Runs one controller, streaming `dir/timeseries.csv` and writing `dir/summary.json`.
/// Returns the result and the plot trace. The CSV is flushed even if the run stops early.
///
/// # Errors
/// Set-up and I/O errors (a diverged run is a result, not an error).
pub fn run_into(
    sim: &Simulation,
    run: &ControllerRun,
    dir: &Path,
    opts: &OutputOptions,
    progress: &mut dyn FnMut(f64),
) -> Result<(RunResult, Trace), SimError> {
    create_dir(dir)?;
    remove_if_exists(&dir.join("summary.json"))?;
    let sc = sim.scenario();
    let every = opts.record_every.unwrap_or(sc.record_every);
    let s_unit = match run.config.law() {
        controllers::Law::ComputedTorque
        | controllers::Law::ZeroTorque
        | controllers::Law::GravityCompensation => "none",
        controllers::Law::Smc => "rad_s",
        controllers::Law::Ntsm | controllers::Law::Fgstsm => "rad",
    };
    let mut csv = CsvWriter::create(
        &dir.join("timeseries.csv"),
        every,
        s_unit,
        sim.records_energy(run),
    )?;
    let mut trace = Trace::new(opts.max_plot_points, sc.zoom_start, sc.zoom_length);
    let result = {
        let mut sinks = (&mut csv, &mut trace);
        sim.run(run, &mut sinks, progress)
    };
    csv.flush()?;
    let result = result?;
    let summary = RunSummary::new(sim, &run.config, &result, Some(csv.rows()));
    write_json_atomic(&dir.join("summary.json"), &summary)?;
    Ok((result, trace))
}

/// `sim run`: the scenario's `[controller]` (or `run`) into `dir`, with figures.
///
/// # Errors
/// Set-up and I/O errors.
pub fn run_scenario(
    scenario: &Scenario,
    dir: &Path,
    opts: &OutputOptions,
    progress: &mut dyn FnMut(&str, f64),
) -> Result<RunResult, SimError> {
    check_output_size(scenario, opts)?;
    let sim = prepared(scenario, opts)?;
    let run = &scenario.controller;
    prepare_output_dir(dir, OutputKind::Run, &[], opts.force)?;
    let (result, trace) = run_into(&sim, run, dir, opts, &mut |t| progress(&run.label, t))?;
    write_text(
        &dir.join("metrics.md"),
        &metrics_markdown(std::slice::from_ref(&result)),
    )?;
    if opts.plots {
        draw_figures(
            dir,
            &[PlotSeries {
                label: &run.label,
                law: run.config.law(),
                trace: &trace,
            }],
            &FigureContext::from_scenario(scenario, sim.plant().effort_limit),
        )?;
    }
    Ok(result)
}

/// `sim compare`: every controller of `scenario.compare` on the same scenario, each into
/// `dir/<label>/`, then the overlays, `summary.json`, `metrics.md` and `report.html` in `dir`.
///
/// # Errors
/// Set-up and I/O errors.
pub fn compare(
    scenario: &Scenario,
    dir: &Path,
    opts: &OutputOptions,
    progress: &mut dyn FnMut(&str, f64),
) -> Result<Vec<RunResult>, SimError> {
    check_output_size(scenario, opts)?;
    let sim = prepared(scenario, opts)?;
    let labels: Vec<&str> = scenario.compare.iter().map(|r| r.label.as_str()).collect();
    prepare_output_dir(dir, OutputKind::Compare, &labels, opts.force)?;
    let mut results = Vec::with_capacity(scenario.compare.len());
    let mut traces = Vec::with_capacity(scenario.compare.len());
    for run in &scenario.compare {
        let (r, t) = run_into(&sim, run, &dir.join(&run.label), opts, &mut |t| {
            progress(&run.label, t)
        })?;
        let interrupted = matches!(
            r.stop,
            Some(crate::simulate::StopReason::Interrupted { .. })
        );
        results.push(r);
        traces.push(t);
        if interrupted {
            break;
        }
    }
    write_json_atomic(
        &dir.join("summary.json"),
        &serde_json::json!({
            "scenario": scenario.echo(),
            "completed": results.len() == scenario.compare.len()
                && results.iter().all(|r| r.stop.is_none()),
            "substeps": sim.substeps(),
            "stiffness": sim.stiffness(),
            "warnings": sim.warnings(),
            "runs": results,
        }),
    )?;
    write_text(&dir.join("metrics.md"), &metrics_markdown(&results))?;
    let figures: Vec<Figure> = if opts.plots {
        let series: Vec<PlotSeries> = scenario
            .compare
            .iter()
            .zip(&traces)
            .map(|(run, t)| PlotSeries {
                label: &run.label,
                law: run.config.law(),
                trace: t,
            })
            .collect();
        let ctx = FigureContext::from_scenario(scenario, sim.plant().effort_limit);
        draw_figures(dir, &series, &ctx)?
    } else {
        Vec::new()
    };
    write_report(dir, scenario, &results, &figures)?;
    Ok(results)
}

/// The simulation of `scenario` with the interrupt flag of `opts`.
fn prepared(scenario: &Scenario, opts: &OutputOptions) -> Result<Simulation, SimError> {
    let sim = Simulation::new(scenario)?;
    Ok(match &opts.interrupt {
        Some(flag) => sim.with_interrupt(flag.clone()),
        None => sim,
    })
}

fn write_text(path: &Path, text: &str) -> Result<(), SimError> {
    std::fs::write(path, text).map_err(|source| SimError::Write {
        path: path.to_path_buf(),
        source,
    })
}
