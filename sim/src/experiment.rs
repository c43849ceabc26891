//! What `sim run` and `sim compare` do, as library functions: run controllers on a scenario and
//! write their outputs (CSV, JSON, figures, report) into a directory.
//!
//! Layout of `sim run SCENARIO -o DIR`: `DIR/timeseries.csv`, `DIR/summary.json`,
//! `DIR/metrics.md`, `DIR/*.png|svg`. Layout of `sim compare SCENARIO -o DIR`:
//! `DIR/<label>/timeseries.csv` and `DIR/<label>/summary.json` per controller, overlay figures
//! `DIR/*.png|svg`, `DIR/summary.json` (all runs), `DIR/metrics.md` and `DIR/report.html`.

use std::path::Path;

use crate::SimError;
use crate::config::{ControllerRun, Scenario};
use crate::output::{
    CsvWriter, Figure, FigureContext, PlotSeries, RunSummary, Trace, draw_figures, metrics_table,
    write_json, write_report,
};
use crate::simulate::{RunResult, Simulation};

/// Output options shared by `run` and `compare`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OutputOptions {
    /// CSV decimation override (`--record-every`); `None` keeps the scenario's.
    pub record_every: Option<u64>,
    /// Draw figures (and, for compare, the report).
    pub plots: bool,
    /// Points per series kept for the figures.
    pub max_plot_points: usize,
}

impl Default for OutputOptions {
    fn default() -> Self {
        Self {
            record_every: None,
            plots: true,
            max_plot_points: 2000,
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
    let sc = sim.scenario();
    let every = opts.record_every.unwrap_or(sc.record_every);
    let mut csv = CsvWriter::create(&dir.join("timeseries.csv"), every)?;
    let mut trace = Trace::new(opts.max_plot_points, sc.zoom_start, sc.zoom_length);
    let result = {
        let mut sinks = (&mut csv, &mut trace);
        sim.run(run, &mut sinks, progress)
    };
    csv.flush()?;
    let result = result?;
    let summary = RunSummary::new(sc, run.config.to_toml_string(), &result, Some(csv.rows()));
    write_json(&dir.join("summary.json"), &summary)?;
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
    let sim = Simulation::new(scenario)?;
    let run = &scenario.controller;
    let (result, trace) = run_into(&sim, run, dir, opts, &mut |t| progress(&run.label, t))?;
    write_text(
        &dir.join("metrics.md"),
        &metrics_table(std::slice::from_ref(&result)),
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
    let sim = Simulation::new(scenario)?;
    create_dir(dir)?;
    let mut results = Vec::with_capacity(scenario.compare.len());
    let mut traces = Vec::with_capacity(scenario.compare.len());
    for run in &scenario.compare {
        let (r, t) = run_into(&sim, run, &dir.join(&run.label), opts, &mut |t| {
            progress(&run.label, t)
        })?;
        results.push(r);
        traces.push(t);
    }
    write_json(
        &dir.join("summary.json"),
        &serde_json::json!({
            "scenario": scenario.echo(),
            "runs": results,
        }),
    )?;
    write_text(&dir.join("metrics.md"), &metrics_table(&results))?;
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

fn write_text(path: &Path, text: &str) -> Result<(), SimError> {
    std::fs::write(path, text).map_err(|source| SimError::Write {
        path: path.to_path_buf(),
        source,
    })
}
