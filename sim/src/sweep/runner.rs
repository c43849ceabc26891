//! Executes a campaign: the pending samples of a shard on a thread pool (rayon), one row per
//! (sample, controller) appended to `runs.csv` as each run finishes, a progress bar with ETA on
//! a terminal, interruption at the next sample boundary of every run (nothing written is lost),
//! and the final outputs (sorted `runs.csv`, `summary.json`, `metrics.md`, figures, report and
//! the `--keep-timeseries` reruns) once every run of the shard is present.
//!
//! The unit of work is a chunk of up to `--lanes` consecutive samples: each sample's plant,
//! reference and noise are built once and shared by its controllers (common random numbers),
//! and each controller's runs over the chunk's samples advance together in SIMD lanes
//! ([`crate::batch::simulate_batch`]), which gives every row exactly as a single run would
//! (`sim/tests/batch.rs`, `sim/tests/sweep.rs`). Runs the batch cannot take (continuous mode,
//! open-loop laws, numeric models, …) run alone.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Instant;

use rayon::prelude::*;

use super::columns::metric_values;
use super::output::{OutputState, finish_outputs, prepare_sweep_dir};
use super::plan::SamplePlan;
use super::runs::{RunRow, RunStatus, RunTable, RunsWriter};
use super::spec::Campaign;
use crate::SimError;
use crate::batch::{BatchKey, BatchMember, batch_key, simulate_batch};
use crate::config::{ControllerRun, Mode};
use crate::simulate::{NoSink, Simulation, StopReason};

/// Options of `sim sweep`.
#[derive(Clone, Debug, Default)]
pub struct SweepOptions {
    /// Worker threads (default: every core).
    pub threads: Option<usize>,
    /// Shard `(i, n)`, 1-based: samples s with s mod n = i − 1.
    pub shard: Option<(u64, u64)>,
    /// Rerun and keep the time series of the K best and K worst runs per controller.
    pub keep_timeseries: usize,
    /// Draw figures and the report.
    pub plots: bool,
    /// Replace an output folder that holds something else.
    pub force: bool,
    /// Show a progress bar (on a terminal).
    pub progress: bool,
    /// Stop flag (SIGINT/SIGTERM).
    pub interrupt: Option<Arc<AtomicBool>>,
    /// Only the first N samples of the shard (`--bench`).
    pub limit: Option<u64>,
    /// Runs advanced together in SIMD lanes (1, 4 or 8; `None`: [`DEFAULT_LANES`]).
    pub lanes: Option<usize>,
}

/// SIMD lanes per batch unless `--lanes` says otherwise: 8 f64 lanes (one AVX-512 register,
/// two AVX2 registers).
pub const DEFAULT_LANES: usize = 8;

/// The lane counts a sweep takes.
pub const LANE_CHOICES: [usize; 3] = [1, 4, 8];

/// What a sweep did.
#[derive(Clone, Debug, PartialEq)]
pub struct SweepOutcome {
    /// Runs this shard consists of.
    pub runs_expected: u64,
    /// Runs that were already in `runs.csv` (resumed).
    pub runs_skipped: u64,
    /// Runs simulated now.
    pub runs_done: u64,
    /// Runs that did not complete (diverged, integrator failure), over the whole shard.
    pub runs_failed: u64,
    /// Whether the sweep was interrupted before every run was present.
    pub interrupted: bool,
    /// Simulated seconds of the runs done now.
    pub simulated_s: f64,
    /// Wall time (s) of the simulation phase.
    pub wall_s: f64,
    /// Σ of the bare simulation times (s): each sample's set-up and its runs, as `sim run`
    /// would spend them (the overhead figure's denominator).
    pub bare_run_s: f64,
    /// Σ of the campaign machinery's own times (s): validating and building the samples,
    /// writing rows, reading them back, the summary and outputs (measured directly).
    pub machinery_s: f64,
}

/// The samples of shard `(i, n)` (all samples without one).
pub fn shard_samples(total: u64, shard: Option<(u64, u64)>) -> impl Iterator<Item = u64> {
    let (i, n) = shard.unwrap_or((1, 1));
    (0..total).filter(move |s| s % n == i - 1)
}

/// Checks that every row of `table` (read from `path`) belongs to shard `shard` of `campaign`
/// (a sample of the campaign with s mod n = i − 1) and names one of its controllers, so a
/// resumed or merged folder never mixes in another shard's or campaign's runs.
///
/// # Errors
/// [`SimError::Parse`] naming the file, the sample and the controller.
pub fn check_rows(
    table: &RunTable,
    campaign: &Campaign,
    shard: Option<(u64, u64)>,
    path: &Path,
) -> Result<(), SimError> {
    let (i, n) = shard.unwrap_or((1, 1));
    let total = campaign.samples();
    let bad = |message: String| SimError::Parse {
        file: path.display().to_string(),
        message,
    };
    for row in &table.rows {
        if row.sample >= total || row.sample % n != i - 1 {
            return Err(bad(format!(
                "sample {} does not belong to shard {i}/{n} of a campaign of {total} samples \
                 (the folder holds another shard's or campaign's runs)",
                row.sample
            )));
        }
        if !campaign
            .info
            .controllers
            .iter()
            .any(|c| c.label == row.controller)
        {
            return Err(bad(format!(
                "controller `{}` (sample {}) is not one of the campaign's",
                row.controller, row.sample
            )));
        }
    }
    Ok(())
}

/// A run's row from its result.
fn row_of(
    plan: &SamplePlan,
    sim: &Simulation,
    label: &str,
    law: &str,
    stop: Option<&StopReason>,
    metrics: &crate::metrics::Metrics,
    bands: &[f64],
) -> RunRow {
    let sc = sim.scenario();
    let status = match stop {
        None => RunStatus::Completed,
        Some(StopReason::IntegratorFailed { .. }) => RunStatus::IntegratorFailed,
        Some(_) => RunStatus::Diverged,
    };
    let digital = sc.timing.mode == Mode::Digital;
    RunRow {
        sample: plan.sample,
        grid: plan.grid,
        replicate: plan.replicate,
        params: plan.params.clone(),
        controller: label.to_string(),
        law: law.to_string(),
        status,
        stop_time_s: stop.map_or(sc.duration, StopReason::time),
        substeps: digital.then(|| sim.substeps()),
        h_rho: digital.then(|| {
            sim.stiffness().spectral_radius * sc.timing.period() / f64::from(sim.substeps())
        }),
        metrics: metric_values(metrics, bands),
    }
}

/// One run's outcome in a sample.
#[derive(Clone, Debug)]
pub struct RunOutcome {
    /// The row; `None` for a run that was interrupted (not a result: rerun on resume).
    pub row: Option<RunRow>,
    /// Bare simulation time (s); the first run of a sample also carries its set-up.
    pub bare_s: f64,
    /// Why the run could not be set up, if it could not (its row says `setup-failed`).
    pub setup_error: Option<String>,
}

/// A `setup-failed` row: nothing was simulated, every metric is missing.
fn setup_failed_row(campaign: &Campaign, plan: &SamplePlan, label: &str, law: &str) -> RunRow {
    RunRow {
        sample: plan.sample,
        grid: plan.grid,
        replicate: plan.replicate,
        params: plan.params.clone(),
        controller: label.to_string(),
        law: law.to_string(),
        status: RunStatus::SetupFailed,
        stop_time_s: 0.0,
        substeps: None,
        h_rho: None,
        metrics: vec![None; campaign.metric_columns.len()],
    }
}

/// The outcomes of the controllers `missing[k]` of each sample `plans[k]` (in the scenario's
/// controller order), with each controller's runs of the chunk advanced together in up to
/// `lanes` SIMD lanes where they can be, the rest one at a time (the rows are those of single
/// runs whatever `lanes` is). The samples share their controllers' plant, reference and noise.
/// A run that cannot be set up is a result (`setup-failed`), not an error: one awkward draw
/// must not stop a campaign that could never then be finished.
pub fn simulate_samples(
    campaign: &Campaign,
    plans: &[(SamplePlan, Vec<String>)],
    interrupt: Option<&Arc<AtomicBool>>,
    lanes: usize,
) -> Vec<Vec<RunOutcome>> {
    let lanes = lanes.clamp(1, crate::batch::MAX_LANES);
    // set-up: one simulation per sample
    let mut setup_s = vec![0.0; plans.len()];
    let sims: Vec<Result<Simulation, String>> = plans
        .iter()
        .zip(&mut setup_s)
        .map(|((plan, _), setup)| {
            let start = Instant::now();
            let sim = Simulation::new(&plan.scenario).map_err(|e| e.to_string());
            // a sample that cannot be set up counts no set-up time (as with one lane)
            *setup = if sim.is_ok() {
                start.elapsed().as_secs_f64()
            } else {
                0.0
            };
            sim.map(|sim| match interrupt {
                Some(flag) => sim.with_interrupt(flag.clone()),
                None => sim,
            })
        })
        .collect();
    let mut outcomes: Vec<Vec<Option<RunOutcome>>> = plans
        .iter()
        .map(|(plan, missing)| {
            let n = plan
                .scenario
                .compare
                .iter()
                .filter(|r| missing.contains(&r.label))
                .count();
            vec![None; n]
        })
        .collect();
    // (sample, slot in its outcomes, run) of every run to do
    let mut todo: Vec<Pending<'_>> = Vec::new();
    for (k, ((plan, missing), sim)) in plans.iter().zip(&sims).enumerate() {
        let runs = plan
            .scenario
            .compare
            .iter()
            .filter(|r| missing.contains(&r.label));
        for (slot, run) in runs.enumerate() {
            match sim {
                Ok(_) => todo.push((k, slot, run)),
                Err(e) => {
                    outcomes[k][slot] = Some(setup_failed(campaign, plan, run, e.clone(), 0.0));
                }
            }
        }
    }
    let sim_of = |k: usize| sims[k].as_ref().expect("only set-up samples are to do");
    // group the runs by batch key, in order; the rest run alone
    let mut groups: Vec<(BatchKey, Vec<Pending<'_>>)> = Vec::new();
    let mut alone = Vec::new();
    for item in todo {
        match batch_key(sim_of(item.0), item.2) {
            Ok(key) => match groups
                .iter_mut()
                .find(|(k, g)| *k == key && g.len() < lanes)
            {
                Some((_, g)) => g.push(item),
                None => groups.push((key, vec![item])),
            },
            Err(_) => alone.push(item),
        }
    }
    // a run with no partner runs alone: a batch of one costs a full batch's width
    groups.retain(|(_, g)| {
        if g.len() == 1 {
            alone.push(g[0]);
            false
        } else {
            true
        }
    });
    let interrupted = || interrupt.is_some_and(|f| f.load(Ordering::Relaxed));
    let skipped = || RunOutcome {
        row: None,
        bare_s: 0.0,
        setup_error: None,
    };
    for (_, group) in &groups {
        if interrupted() {
            for &(k, slot, _) in group {
                outcomes[k][slot] = Some(skipped());
            }
            continue;
        }
        let members: Vec<BatchMember<'_>> = group
            .iter()
            .map(|&(k, _, run)| BatchMember {
                simulation: sim_of(k),
                run,
            })
            .collect();
        // the narrowest lane type that holds the group: a batch costs its full width
        let batched = if members.len() <= 4 {
            simulate_batch::<wide::f64x4>(&members)
        } else {
            simulate_batch::<wide::f64x8>(&members)
        };
        match batched {
            Ok(results) => {
                for (&(k, slot, run), result) in group.iter().zip(results) {
                    let bare_s = result.facts.wall_time_s;
                    outcomes[k][slot] = Some(outcome_of(
                        campaign,
                        &plans[k].0,
                        sim_of(k),
                        run,
                        Ok(result),
                        bare_s,
                    ));
                }
            }
            Err(e) => {
                for &(k, slot, run) in group {
                    outcomes[k][slot] = Some(outcome_of(
                        campaign,
                        &plans[k].0,
                        sim_of(k),
                        run,
                        Err(e.to_string()),
                        0.0,
                    ));
                }
            }
        }
    }
    for (k, slot, run) in alone {
        if interrupted() {
            outcomes[k][slot] = Some(skipped());
            continue;
        }
        let sim = sim_of(k);
        let start = Instant::now();
        let result = sim
            .run(run, &mut NoSink, &mut |_| {})
            .map_err(|e| e.to_string());
        let bare_s = start.elapsed().as_secs_f64();
        outcomes[k][slot] = Some(outcome_of(campaign, &plans[k].0, sim, run, result, bare_s));
    }
    outcomes
        .into_iter()
        .zip(setup_s)
        .map(|(sample, setup)| {
            let mut sample: Vec<RunOutcome> = sample.into_iter().flatten().collect();
            if let Some(first) = sample.first_mut() {
                first.bare_s += setup;
            }
            sample
        })
        .collect()
}

/// The outcome of a run that could not be set up (`error` says why).
fn setup_failed(
    campaign: &Campaign,
    plan: &SamplePlan,
    run: &ControllerRun,
    error: String,
    bare_s: f64,
) -> RunOutcome {
    RunOutcome {
        row: Some(setup_failed_row(
            campaign,
            plan,
            &run.label,
            run.config.law().name(),
        )),
        bare_s,
        setup_error: Some(error),
    }
}

/// A run to do: (sample index in the chunk, slot in that sample's outcomes, the run).
type Pending<'a> = (usize, usize, &'a ControllerRun);

/// A run's outcome from its result (`bare_s` its simulation time).
fn outcome_of(
    campaign: &Campaign,
    plan: &SamplePlan,
    sim: &Simulation,
    run: &ControllerRun,
    result: Result<crate::simulate::RunResult, String>,
    bare_s: f64,
) -> RunOutcome {
    let law = run.config.law().name();
    match result {
        Err(e) => setup_failed(campaign, plan, run, e, bare_s),
        Ok(result) => RunOutcome {
            row: match &result.stop {
                Some(StopReason::Interrupted { .. }) => None,
                stop => Some(row_of(
                    plan,
                    sim,
                    &run.label,
                    law,
                    stop.as_ref(),
                    &result.metrics,
                    &campaign.bands,
                )),
            },
            bare_s,
            setup_error: None,
        },
    }
}

/// Set-up failures printed as warnings (the rest are only counted in the summary).
const MAX_SETUP_WARNINGS: u64 = 10;

/// Runs (or resumes) `campaign` into `dir`.
///
/// # Errors
/// Spec/sample validation errors (before any run), set-up errors of a sample, I/O errors.
pub fn run_sweep(
    campaign: &Campaign,
    dir: &Path,
    opts: &SweepOptions,
) -> Result<SweepOutcome, SimError> {
    let samples: Vec<u64> = shard_samples(campaign.samples(), opts.shard)
        .take(opts.limit.map_or(usize::MAX, |n| n as usize))
        .collect();
    let labels: Vec<String> = campaign
        .info
        .controllers
        .iter()
        .map(|c| c.label.clone())
        .collect();
    let runs_expected = samples.len() as u64 * labels.len() as u64;
    let lanes = opts.lanes.unwrap_or(DEFAULT_LANES);
    if !LANE_CHOICES.contains(&lanes) {
        return Err(SimError::InvalidValue {
            file: "command line".into(),
            key: "--lanes".into(),
            value: lanes.to_string(),
            reason: format!("one of {LANE_CHOICES:?}"),
        });
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(opts.threads.unwrap_or(0))
        .build()
        .map_err(|e| SimError::InvalidValue {
            file: "command line".into(),
            key: "--threads".into(),
            value: format!("{:?}", opts.threads),
            reason: e.to_string(),
        })?;

    // Every sample must be a valid scenario before anything runs (named errors, nothing lost).
    let validation_start = Instant::now();
    pool.install(|| campaign.check_samples(&samples))?;
    campaign.check_setup()?;
    let validation_s = validation_start.elapsed().as_secs_f64();

    let _lock = super::output::DirLock::take(dir)?;
    let state: OutputState = prepare_sweep_dir(campaign, dir, opts.shard, opts.force)?;
    let runs_path = dir.join("runs.csv");
    let empty = RunTable {
        params: campaign.param_columns(),
        metrics: campaign.metric_columns.clone(),
        rows: Vec::new(),
    };
    let (existing, keep) = if state.resume && runs_path.exists() {
        RunTable::read(&runs_path, &empty.params, &empty.metrics)?
    } else {
        (empty.clone(), 0)
    };
    check_rows(&existing, campaign, opts.shard, &runs_path)?;
    let done: BTreeSet<(u64, String)> = existing.rows.iter().map(RunRow::key).collect();
    let pending: Vec<(u64, Vec<String>)> = samples
        .iter()
        .map(|&s| {
            let missing: Vec<String> = labels
                .iter()
                .filter(|l| !done.contains(&(s, (*l).clone())))
                .cloned()
                .collect();
            (s, missing)
        })
        .filter(|(_, m)| !m.is_empty())
        .collect();
    let runs_skipped = done.len() as u64;
    let writer = Mutex::new(RunsWriter::open(&runs_path, &empty, keep)?);

    let bar = progress_bar(opts.progress, runs_expected, runs_skipped);
    let simulated_ns = AtomicU64::new(0);
    let bare_ns = AtomicU64::new(0);
    let machinery_ns = AtomicU64::new(0);
    let ns = |t: Instant| t.elapsed().as_nanos() as u64;
    let done_now = AtomicU64::new(0);
    let start = Instant::now();
    let interrupt = opts.interrupt.as_ref();
    let first_error: Mutex<Option<SimError>> = Mutex::new(None);
    let last_log = Mutex::new(Instant::now());
    let setup_warnings = AtomicU64::new(0);
    pool.install(|| {
        // chunks of up to `lanes` samples, but small enough to give every thread work
        let threads = rayon::current_num_threads().max(1);
        let chunk = pending.len().div_ceil(threads).clamp(1, lanes);
        pending.par_chunks(chunk).for_each(|chunk| {
            if interrupt.is_some_and(|f| f.load(Ordering::Relaxed))
                || first_error.lock().map(|e| e.is_some()).unwrap_or(true)
            {
                return;
            }
            let plan_start = Instant::now();
            let mut plans = Vec::with_capacity(chunk.len());
            for (s, missing) in chunk {
                match campaign.sample(*s) {
                    Ok(plan) => plans.push((plan, missing.clone())),
                    Err(e) => {
                        if let Ok(mut slot) = first_error.lock() {
                            slot.get_or_insert(e);
                        }
                        return;
                    }
                }
            }
            machinery_ns.fetch_add(ns(plan_start), Ordering::Relaxed);
            let outcomes = simulate_samples(campaign, &plans, interrupt, lanes);
            for ((plan, _), sample_outcomes) in plans.iter().zip(outcomes) {
                let s = plan.sample;
                for outcome in sample_outcomes {
                    bare_ns.fetch_add((outcome.bare_s * 1e9) as u64, Ordering::Relaxed);
                    if let Some(reason) = &outcome.setup_error
                        && setup_warnings.fetch_add(1, Ordering::Relaxed) < MAX_SETUP_WARNINGS
                    {
                        eprintln!("warning: sample {s}: recorded as setup-failed: {reason}");
                    }
                    let Some(row) = outcome.row else { continue };
                    let write_start = Instant::now();
                    let appended = writer
                        .lock()
                        .map_err(|_| SimError::Parse {
                            file: runs_path.display().to_string(),
                            message: "a worker panicked while writing".into(),
                        })
                        .and_then(|mut w| w.append(&row));
                    machinery_ns.fetch_add(ns(write_start), Ordering::Relaxed);
                    if let Err(e) = appended {
                        if let Ok(mut slot) = first_error.lock() {
                            slot.get_or_insert(e);
                        }
                        return;
                    }
                    simulated_ns.fetch_add((row.stop_time_s * 1e9) as u64, Ordering::Relaxed);
                    done_now.fetch_add(1, Ordering::Relaxed);
                    if let Some(b) = &bar {
                        b.inc(1);
                    } else if opts.progress {
                        log_progress(&last_log, &done_now, runs_expected, runs_skipped, start);
                    }
                }
            }
        });
    });
    let wall_s = start.elapsed().as_secs_f64();
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    drop(writer);
    if let Some(e) = first_error.into_inner().ok().flatten() {
        return Err(e);
    }

    let finish_start = Instant::now();
    let (table, _) = RunTable::read(&runs_path, &empty.params, &empty.metrics)?;
    let present = table.rows.len() as u64;
    let interrupted = present < runs_expected;
    let runs_failed = table
        .rows
        .iter()
        .filter(|r| r.status != RunStatus::Completed)
        .count() as u64;
    finish_outputs(campaign, dir, table, runs_expected, opts, !interrupted)?;
    let machinery_s = machinery_ns.load(Ordering::Relaxed) as f64 * 1e-9
        + validation_s
        + finish_start.elapsed().as_secs_f64();
    Ok(SweepOutcome {
        runs_expected,
        runs_skipped,
        runs_done: done_now.load(Ordering::Relaxed),
        runs_failed,
        interrupted,
        simulated_s: simulated_ns.load(Ordering::Relaxed) as f64 * 1e-9,
        wall_s,
        bare_run_s: bare_ns.load(Ordering::Relaxed) as f64 * 1e-9,
        machinery_s,
    })
}

/// Without a terminal (a batch job's log), one progress line at most every 30 s.
fn log_progress(last: &Mutex<Instant>, done: &AtomicU64, total: u64, skipped: u64, start: Instant) {
    let Ok(mut last) = last.lock() else { return };
    if last.elapsed().as_secs_f64() < 30.0 {
        return;
    }
    *last = Instant::now();
    let now = done.load(Ordering::Relaxed);
    let elapsed = start.elapsed().as_secs_f64();
    let left = total.saturating_sub(skipped + now);
    let eta = if now > 0 {
        elapsed / now as f64 * left as f64
    } else {
        f64::NAN
    };
    eprintln!(
        "sweep: {}/{total} runs ({:.0} %), {elapsed:.0} s elapsed, ETA {eta:.0} s",
        skipped + now,
        100.0 * (skipped + now) as f64 / total.max(1) as f64
    );
}

fn progress_bar(show: bool, total: u64, done: u64) -> Option<indicatif::ProgressBar> {
    use std::io::IsTerminal;
    if !show || !std::io::stderr().is_terminal() {
        return None;
    }
    let bar = indicatif::ProgressBar::new(total);
    if let Ok(style) = indicatif::ProgressStyle::with_template(
        "{spinner} [{elapsed_precise}] {bar:40} {pos}/{len} runs ({per_sec}, ETA {eta})",
    ) {
        bar.set_style(style);
    }
    bar.set_position(done);
    bar.reset_eta();
    Some(bar)
}

/// Where the `--keep-timeseries` reruns go.
pub fn timeseries_dir(dir: &Path) -> PathBuf {
    dir.join("timeseries")
}
