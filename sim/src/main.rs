//! `sim`: closed-loop UR5 tracking simulations from the command line (thin glue over the `sim`
//! library: parse arguments, call it, map errors to exit codes).
//!
//! Exit codes: 0 success; 1 an output could not be written; 2 bad input (arguments, scenario
//! file, key or value); 3 a run stopped early (diverged or step-size collapse) — its outputs up
//! to that point are written; 4 `--check-convergence` found a run that is not converged;
//! 130 interrupted by SIGINT/SIGTERM — the run stopped at its next sample and wrote its outputs
//! with `completed: false`.

use std::io::{BufReader, IsTerminal};
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use clap::{Parser, Subcommand, ValueEnum};
use controllers::{Law, Preset};
use indicatif::{ProgressBar, ProgressStyle};
use sim::SimError;
use sim::config::{BUILTIN_SCENARIOS, RobotName, Scenario};
use sim::experiment::{OutputOptions, compare, run_scenario};
use sim::output::metrics_table;
use sim::simulate::RunResult;
use sim::sweep::runner::{SweepOptions, run_sweep};
use sim::sweep::shard::merge;
use sim::sweep::slurm::{SlurmOptions, submit, write_slurm};
use sim::sweep::spec::{BUILTIN_CAMPAIGNS, Campaign};

#[derive(Parser, Debug)]
#[command(
    name = "sim",
    version,
    about = "Closed-loop UR5 tracking simulation: SMC, NTSM and fuzzy gain-scheduled TSM (FGSTSM)",
    long_about = "Closed-loop UR5 tracking simulation: SMC, NTSM and fuzzy gain-scheduled TSM \
                  (FGSTSM), the study's comparison and its robustness scenarios.\n\n\
                  SCENARIO is a built-in name (see `sim list`) or a path to a TOML scenario file.\n\n\
                  Exit codes: 0 success, 1 output error, 2 bad input, 3 a run stopped early \
                  (diverged or step-size collapse; outputs so far are written), 4 \
                  --check-convergence found an unconverged run, 130 interrupted (SIGINT/SIGTERM; \
                  outputs so far are written, summary.json says completed: false)."
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Clone, Copy, Debug, ValueEnum)]
enum LawArg {
    ComputedTorque,
    Smc,
    Ntsm,
    Fgstsm,
}

impl From<LawArg> for Law {
    fn from(l: LawArg) -> Law {
        match l {
            LawArg::ComputedTorque => Law::ComputedTorque,
            LawArg::Smc => Law::Smc,
            LawArg::Ntsm => Law::Ntsm,
            LawArg::Fgstsm => Law::Fgstsm,
        }
    }
}

#[derive(Clone, Copy, Debug, ValueEnum)]
enum PresetArg {
    Paper,
    Tuned,
}

impl From<PresetArg> for Preset {
    fn from(p: PresetArg) -> Preset {
        match p {
            PresetArg::Paper => Preset::Paper,
            PresetArg::Tuned => Preset::Tuned,
        }
    }
}

#[derive(Clone, Copy, Debug, ValueEnum)]
enum ModeArg {
    Inverse,
    Forward,
    Kinematics,
}

impl From<ModeArg> for sim::dynamics_io::DynamicsMode {
    fn from(m: ModeArg) -> Self {
        use sim::dynamics_io::DynamicsMode;
        match m {
            ModeArg::Inverse => DynamicsMode::Inverse,
            ModeArg::Forward => DynamicsMode::Forward,
            ModeArg::Kinematics => DynamicsMode::Kinematics,
        }
    }
}

/// The robot of `--robot NAME|FILE` (exit 2 if it is neither), with the numeric-model note on
/// standard error for a file that is not compiled in.
fn robot_arg(spec: &str) -> Result<RobotName, Failure> {
    let robot = RobotName::resolve(spec, None).map_err(|e| Failure {
        code: 2,
        error: anyhow::anyhow!("--robot: {e}"),
    })?;
    if let Some(note) = robot.note() {
        eprintln!("{note}");
    }
    Ok(robot)
}

/// [`robot_arg`] of an optional argument.
fn optional_robot_arg(spec: Option<&str>) -> Result<Option<RobotName>, Failure> {
    spec.map(robot_arg).transpose()
}

#[derive(clap::Args, Debug)]
struct Common {
    /// Built-in scenario name or path to a scenario TOML file.
    scenario: String,
    /// Output directory [default: results/<scenario>/<run|compare>]. Refused if it holds
    /// anything but a previous output of the same command (see --force).
    #[arg(short, long)]
    output: Option<PathBuf>,
    /// Write into a non-empty output directory that is not a previous output of this command
    /// (only the files this command writes are replaced).
    #[arg(long)]
    force: bool,
    /// After each run, rerun it at half the integration step and report max |Δq| and |Δτ|
    /// against the rounding floor; exit 4 if a run is not converged.
    #[arg(long)]
    check_convergence: bool,
    /// Tolerance of --check-convergence on max |Δq| (rad, finite, > 0).
    #[arg(
        long,
        value_name = "RAD",
        default_value_t = sim::simulate::DEFAULT_CONVERGENCE_TOLERANCE,
        value_parser = positive_finite,
        requires = "check_convergence"
    )]
    convergence_tolerance: f64,
    /// Run even if an explicit timing.substeps is outside RK4's stability region (warns).
    #[arg(long)]
    allow_unstable: bool,
    /// Write every N-th controller sample to timeseries.csv (overrides the scenario).
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..))]
    record_every: Option<u64>,
    /// Replace the scenario's robot (plant and nominal model): a compiled-in name (`sim list`)
    /// or a robot file path (not compiled in: runs on the numeric model).
    #[arg(long, value_name = "NAME|FILE")]
    robot: Option<String>,
    /// Replace the scenario's seed.
    #[arg(long)]
    seed: Option<u64>,
    /// Do not draw figures.
    #[arg(long)]
    no_plots: bool,
    /// No progress bar.
    #[arg(short, long)]
    quiet: bool,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Run one controller on a scenario: timeseries.csv, summary.json, metrics.md, figures.
    Run {
        #[command(flatten)]
        common: Common,
        /// Use this law instead of the scenario's [controller] [default with --preset: fgstsm].
        #[arg(long, value_enum)]
        law: Option<LawArg>,
        /// Gain preset for --law [default with --law: paper].
        #[arg(long, value_enum)]
        preset: Option<PresetArg>,
    },
    /// Run computed torque, SMC, NTSM and FGSTSM on one scenario; overlays, report.html, table.
    Compare {
        #[command(flatten)]
        common: Common,
        /// Run the four laws at this preset instead of the scenario's [compare] set.
        #[arg(long, value_enum)]
        preset: Option<PresetArg>,
    },
    /// Evaluate the generated dynamics on JSON-lines states, one output line per state.
    ///
    /// --mode inverse (default): {"q":[6],"qd":[6],"qdd":[6]} → {"M":[[6]x6],"coriolis":[6],
    /// "gravity":[6],"tau":[6]}; --mode forward: {"q":[6],"qd":[6],"tau":[6]} → {"qdd":[6]}
    /// (rigid body, no friction); --mode kinematics: {"q":[6]} → {"R":[[3]x3],"p":[3]} (the
    /// flange pose in the base frame, m).
    Dynamics {
        /// Robot: a compiled-in name (`sim list`) or a robot file path (numeric model).
        #[arg(long, value_name = "NAME|FILE", default_value = "ur5")]
        robot: String,
        /// What to evaluate.
        #[arg(long, value_enum, default_value = "inverse")]
        mode: ModeArg,
        /// Input file (default: standard input).
        file: Option<PathBuf>,
    },
    /// Campaigns: a comparison over grids and Monte Carlo draws, in parallel, resumable,
    /// shardable (Slurm); runs.csv, summary.json, metrics.md, figures, report.html.
    ///
    /// `sim sweep SPEC -o DIR` runs (or resumes) a campaign; `sim sweep merge DIR… -o OUT`
    /// merges shard outputs. SPEC is a built-in campaign (see `sim list`) or a spec file.
    Sweep(SweepArgs),
    /// Identify the base parameters β from recorded q (and q̇), τ by weighted least squares.
    ///
    /// DATA are CSV files with columns t_s, q_i_rad, tau_i_Nm and optionally qd_i_rad_s (or t,
    /// qi, taui, qdi), i = 1…6, uniformly sampled: the simulator's own timeseries.csv works.
    /// q, q̇ (or q̇ from q) and τ go through one Hann low-pass over --window; q̇ and q̈ are
    /// central differences of the filtered signal. Writes DIR/parameters.csv, identification.json, report.md.
    Identify {
        /// Recordings (several are stacked).
        #[arg(required = true)]
        data: Vec<PathBuf>,
        /// Compiled-in robot whose generated base regressor is fitted (`sim list`).
        #[arg(long, value_name = "NAME", default_value = "ur5")]
        robot: String,
        /// Output directory.
        #[arg(short, long, default_value = "results/identify")]
        output: PathBuf,
        /// Smoothing window length (s).
        #[arg(long, default_value_t = 0.03, value_parser = positive_finite)]
        window: f64,
        /// Use every N-th filtered sample [default: one window length].
        #[arg(long, value_name = "N", default_value_t = 0)]
        stride: usize,
        /// Trailing fraction of each recording held out for validation.
        #[arg(long, default_value_t = 0.25)]
        validation_fraction: f64,
        /// τ_k was held over [t_k, t_k + Δt) (zero-order hold, as the simulator writes it),
        /// not sampled at t_k: shift it half a period.
        #[arg(long)]
        held_torque: bool,
        /// Also find a physically consistent parameter set (every link's pseudo-inertia ⪰ 0,
        /// drive terms ≥ 0) whose β matches the estimate, by projected least squares.
        #[arg(long)]
        physical: bool,
    },
    /// List robots, controllers, built-in scenarios and campaigns.
    List,
}

#[derive(clap::Args, Debug)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
struct SweepArgs {
    #[command(subcommand)]
    merge: Option<SweepCommand>,
    /// Built-in campaign name or path to a campaign spec (TOML).
    #[arg(required = true)]
    spec: Option<String>,
    /// Output directory [default: results/<campaign>/sweep, or …/shard-I-of-N]. Rerunning the
    /// same command resumes it (completed runs are skipped).
    #[arg(short, long)]
    output: Option<PathBuf>,
    /// Run only shard I of N (1-based): the samples s with s mod N = I − 1.
    #[arg(long, value_name = "I/N", value_parser = parse_shard)]
    shard: Option<(u64, u64)>,
    /// Worker threads [default: every core].
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..=1024))]
    threads: Option<u64>,
    /// Runs advanced together in SIMD lanes per thread: 1 (one run at a time), 4 or 8. Every
    /// row is the same whatever the count; only the speed differs.
    #[arg(long, value_name = "N", default_value_t = sim::sweep::runner::DEFAULT_LANES, value_parser = parse_lanes)]
    lanes: usize,
    /// Rerun and keep the time series of the K best and K worst runs per controller.
    #[arg(long, value_name = "K", default_value_t = 0)]
    keep_timeseries: usize,
    /// Replace the spec's and the scenario's robot: a compiled-in name or a robot file path.
    #[arg(long, value_name = "NAME|FILE")]
    robot: Option<String>,
    /// Start afresh in a folder that holds another campaign or command's output.
    #[arg(long)]
    force: bool,
    /// Do not draw figures or the report.
    #[arg(long)]
    no_plots: bool,
    /// No progress bar.
    #[arg(short, long)]
    quiet: bool,
    /// Measure instead of writing outputs: simulated seconds per wall second of the first
    /// --bench-samples samples, bare runs versus the campaign runner on 1 and on all threads.
    #[arg(long, conflicts_with_all = ["shard", "slurm"])]
    bench: bool,
    /// Samples --bench runs.
    #[arg(long, value_name = "N", default_value_t = 40, requires = "bench")]
    bench_samples: u64,
    /// Write a Slurm job array (one shard per task, --cpus-per-task threads each) and a
    /// dependent merge job into DIR/slurm/ instead of running.
    #[arg(long, conflicts_with_all = ["shard", "threads", "keep_timeseries"])]
    slurm: bool,
    /// --slurm: array tasks [default: min(samples, 100), capped by MaxArraySize].
    #[arg(long, value_name = "N", requires = "slurm", value_parser = clap::value_parser!(u64).range(1..))]
    tasks: Option<u64>,
    /// --slurm: time limit per task (minutes or [D-]HH:MM:SS).
    #[arg(long, requires = "slurm")]
    time: Option<String>,
    /// --slurm: partition.
    #[arg(long, requires = "slurm")]
    partition: Option<String>,
    /// --slurm: CPUs (threads) per task.
    #[arg(long, value_name = "N", default_value_t = 1, requires = "slurm")]
    cpus_per_task: u32,
    /// --slurm: submit the scripts with sbatch.
    #[arg(long, requires = "slurm")]
    submit: bool,
}

#[derive(Subcommand, Debug)]
enum SweepCommand {
    /// Merge the shard folders of one campaign into the outputs of an unsharded run.
    Merge {
        /// Shard output folders (every shard I/N of the campaign, in any order).
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// Output directory.
        #[arg(short, long)]
        output: PathBuf,
        /// Start afresh in a folder that holds something else.
        #[arg(long)]
        force: bool,
        /// Do not draw figures or the report.
        #[arg(long)]
        no_plots: bool,
    },
}

/// Parses `I/N` with 1 ≤ I ≤ N.
fn parse_shard(text: &str) -> Result<(u64, u64), String> {
    let (i, n) = text
        .split_once('/')
        .ok_or_else(|| format!("expected I/N (e.g. 3/10), got {text:?}"))?;
    let i: u64 = i
        .trim()
        .parse()
        .map_err(|_| format!("shard index {i:?} is not a number"))?;
    let n: u64 = n
        .trim()
        .parse()
        .map_err(|_| format!("shard count {n:?} is not a number"))?;
    if n == 0 || i == 0 || i > n {
        return Err(format!("expected 1 ≤ I ≤ N, got {i}/{n}"));
    }
    Ok((i, n))
}

/// `println!` through `sim::stdout::write_stdout`: a closed pipe becomes a quiet exit (code 0),
/// any other failure exit code 1 naming standard output; never a panic.
macro_rules! outln {
    ($($arg:tt)*) => {
        sim::stdout::write_stdout(&format!("{}\n", format_args!($($arg)*))).map_err(Failure::from)
    };
}

/// `print!` through `sim::stdout::write_stdout`.
macro_rules! out {
    ($($arg:tt)*) => {
        sim::stdout::write_stdout(&format!($($arg)*)).map_err(Failure::from)
    };
}

/// Parses a finite number > 0 (a tolerance).
fn positive_finite(text: &str) -> Result<f64, String> {
    let v: f64 = text.parse().map_err(|e| format!("{e}"))?;
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(format!("expected a finite number > 0, got {text}"))
    }
}

/// An error with the exit code it maps to.
struct Failure {
    code: u8,
    error: anyhow::Error,
}

impl From<SimError> for Failure {
    fn from(e: SimError) -> Self {
        let code = if e.is_stdout_closed() {
            0
        } else if e.is_input_error() {
            2
        } else {
            1
        };
        Failure {
            code,
            error: e.into(),
        }
    }
}

fn load(common: &Common) -> Result<Scenario, Failure> {
    let robot = optional_robot_arg(common.robot.as_deref())?;
    let mut sc = Scenario::load_for(&common.scenario, robot)?;
    if robot.is_none()
        && let Some(note) = sc.robot.note()
    {
        eprintln!("{note}");
    }
    if let Some(s) = common.seed {
        sc.seed = s;
    }
    if common.allow_unstable {
        sc.timing.allow_unstable = true;
    }
    Ok(sc)
}

/// Installs the SIGINT/SIGTERM handler: the first signal asks every run to stop at its next
/// sample (outputs are then written); a second one exits at once.
fn interrupt_flag() -> Option<Arc<AtomicBool>> {
    let flag = Arc::new(AtomicBool::new(false));
    let f = flag.clone();
    ctrlc::set_handler(move || {
        if f.swap(true, Ordering::SeqCst) {
            std::process::exit(130);
        }
    })
    .ok()?;
    Some(flag)
}

fn was_interrupted(results: &[RunResult]) -> bool {
    results
        .iter()
        .any(|r| matches!(r.stop, Some(sim::simulate::StopReason::Interrupted { .. })))
}

fn progress_bar(quiet: bool, duration: f64, runs: usize) -> Option<ProgressBar> {
    if quiet || !std::io::stderr().is_terminal() {
        return None;
    }
    let total = (duration * 1000.0 * runs as f64) as u64;
    let pb = ProgressBar::new(total.max(1));
    pb.set_style(
        ProgressStyle::with_template("{msg:>16} [{bar:40}] {percent:>3}% {elapsed}")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    // Hidden until the run has taken a second (see `tick`), so short runs print nothing.
    pb.set_draw_target(indicatif::ProgressDrawTarget::hidden());
    Some(pb)
}

/// Updates the bar; makes it visible once it has existed for more than a second.
fn tick(pb: &ProgressBar, label: &str, position: u64) {
    if pb.is_hidden() && pb.elapsed().as_secs_f64() > 1.0 {
        pb.set_draw_target(indicatif::ProgressDrawTarget::stderr_with_hz(4));
    }
    if pb.message() != label {
        pb.set_message(label.to_string());
    }
    pb.set_position(position);
}

fn report_stops(results: &[RunResult]) -> Result<(), Failure> {
    if was_interrupted(results) {
        return Err(Failure {
            code: 130,
            error: anyhow::anyhow!(
                "interrupted: the runs so far and the interrupted one's samples up to the stop \
                 are written (summary.json: completed: false)"
            ),
        });
    }
    let stopped: Vec<String> = results
        .iter()
        .filter_map(|r| r.stop.as_ref().map(|s| format!("{}: {s}", r.label)))
        .collect();
    if stopped.is_empty() {
        Ok(())
    } else {
        Err(Failure {
            code: 3,
            error: anyhow::anyhow!(
                "{} run(s) stopped early (outputs up to that time are written): {}",
                stopped.len(),
                stopped.join("; ")
            ),
        })
    }
}

fn sweep(args: SweepArgs) -> Result<(), Failure> {
    if let Some(SweepCommand::Merge {
        dirs,
        output,
        force,
        no_plots,
    }) = args.merge
    {
        let summary = merge(&dirs, &output, !no_plots, force)?;
        outln!(
            "merged {} shard folder(s): {} runs of campaign `{}` into {}",
            dirs.len(),
            summary.runs_present,
            summary.campaign.name,
            output.display()
        )?;
        return Ok(());
    }
    let spec = args.spec.unwrap_or_default();
    let robot = optional_robot_arg(args.robot.as_deref())?;
    let campaign = Campaign::load(&spec, robot)?;
    if robot.is_none()
        && let Some(note) = campaign
            .base
            .get("robot")
            .and_then(|v| v.as_str())
            .and_then(|name| RobotName::resolve(name, None).ok())
            .and_then(RobotName::note)
    {
        eprintln!("{note}");
    }
    let name = campaign.info.name.clone();
    let runs_total = campaign.samples() * campaign.info.controllers.len() as u64;
    let default_dir = || {
        let mut d = PathBuf::from("results").join(&name).join("sweep");
        if let Some((i, n)) = args.shard {
            d = d.join(format!("shard-{i}-of-{n}"));
        }
        d
    };
    let dir = args.output.clone().unwrap_or_else(default_dir);
    if args.slurm {
        let exe = std::env::current_exe().map_err(|e| Failure {
            code: 1,
            error: anyhow::anyhow!("cannot locate this program: {e}"),
        })?;
        let opts = SlurmOptions {
            tasks: args.tasks,
            time: args.time,
            partition: args.partition,
            cpus_per_task: args.cpus_per_task,
            submit: args.submit,
            force: args.force,
            plots: !args.no_plots,
        };
        let plan = write_slurm(&campaign, &dir, &exe, &opts)?;
        outln!(
            "campaign `{name}`: {runs_total} runs in {} array tasks; scripts in {}",
            plan.tasks,
            plan.array_script
                .parent()
                .map_or(dir.clone(), PathBuf::from)
                .display()
        )?;
        if let Some(n) = &plan.note {
            outln!("note: {n}")?;
        }
        if opts.submit {
            let (array, merge_id) = submit(&plan)?;
            outln!(
                "submitted: array job {array}, merge job {merge_id} (afterok); watch with `squeue -j {array},{merge_id}`"
            )?;
        } else {
            outln!("submit with: bash {}", plan.submit_script.display())?;
        }
        return Ok(());
    }
    if args.bench {
        return sweep_bench(&campaign, args.bench_samples, args.threads, args.lanes);
    }
    let opts = SweepOptions {
        threads: args.threads.map(|n| n as usize),
        shard: args.shard,
        keep_timeseries: args.keep_timeseries,
        plots: !args.no_plots,
        force: args.force,
        progress: !args.quiet,
        interrupt: interrupt_flag(),
        limit: None,
        lanes: Some(args.lanes),
    };
    let outcome = run_sweep(&campaign, &dir, &opts)?;
    let rate = outcome.simulated_s / outcome.wall_s.max(1e-9);
    if outcome.runs_done == 0 && !outcome.interrupted {
        eprintln!(
            "campaign `{name}`: all {} runs were already in {} ({} did not complete); outputs \
             rewritten from it",
            outcome.runs_expected,
            dir.join("runs.csv").display(),
            outcome.runs_failed
        );
    } else {
        eprintln!(
            "campaign `{name}`: {} runs done now, {} resumed, {} of {} did not complete; {:.2} s \
             wall, {:.0} simulated s per wall s",
            outcome.runs_done,
            outcome.runs_skipped,
            outcome.runs_failed,
            outcome.runs_expected,
            outcome.wall_s,
            rate
        );
    }
    if outcome.interrupted {
        return Err(Failure {
            code: 130,
            error: anyhow::anyhow!(
                "interrupted: every finished run is in {}; rerun the same command to resume",
                dir.join("runs.csv").display()
            ),
        });
    }
    outln!("{}", dir.join("metrics.md").display())?;
    Ok(())
}

/// `sim sweep --bench`: bare runs (each sample's scenario, set-up and the simulation of each
/// controller, nothing else) versus the campaign runner on one and on all threads, over the
/// first `n` samples; three interleaved repetitions, medians reported (the machine is shared).
fn sweep_bench(
    campaign: &Campaign,
    n: u64,
    threads: Option<u64>,
    lanes: usize,
) -> Result<(), Failure> {
    const REPEATS: usize = 3;
    let n = n.min(campaign.samples()).max(1);
    let start = std::time::Instant::now();
    for s in 0..n {
        campaign.sample(s)?;
    }
    let planning = start.elapsed().as_secs_f64() / n as f64;
    let cores = std::thread::available_parallelism().map_or(1, |c| c.get());
    let wide = threads.map_or(cores, |t| t as usize);
    let tmp = std::env::temp_dir().join(format!("sim-sweep-bench-{}", std::process::id()));
    let mut simulated = 0.0;
    let (mut bare, mut one_scalar, mut one, mut many) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let mut accounted = Vec::new();
    for _ in 0..REPEATS {
        let start = std::time::Instant::now();
        simulated = 0.0;
        for s in 0..n {
            let plan = campaign.sample(s)?;
            let sim = sim::simulate::Simulation::new(&plan.scenario)?;
            for run in &plan.scenario.compare {
                let r = sim.run(run, &mut sim::simulate::NoSink, &mut |_| {})?;
                simulated += r.stop.as_ref().map_or(plan.scenario.duration, |s| s.time());
            }
        }
        bare.push(start.elapsed().as_secs_f64());
        for (t, l, times) in [
            (1, 1, &mut one_scalar),
            (1, lanes, &mut one),
            (wide, lanes, &mut many),
        ] {
            let dir = tmp.join(format!("threads-{t}-lanes-{l}"));
            let opts = SweepOptions {
                threads: Some(t),
                limit: Some(n),
                force: true,
                lanes: Some(l),
                ..SweepOptions::default()
            };
            let start = std::time::Instant::now();
            let out = run_sweep(campaign, &dir, &opts)?;
            times.push(start.elapsed().as_secs_f64());
            if t == 1 && l == 1 {
                accounted.push(out.machinery_s / out.bare_run_s);
            }
            let _ = std::fs::remove_dir_all(&dir);
        }
    }
    let _ = std::fs::remove_dir_all(&tmp);
    let median = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let (bare, one_scalar, one, many) = (
        median(&mut bare),
        median(&mut one_scalar),
        median(&mut one),
        median(&mut many),
    );
    let accounted = median(&mut accounted);
    let runs = n * campaign.info.controllers.len() as u64;
    outln!(
        "campaign `{}`: first {n} samples, {runs} runs, {simulated:.0} simulated s; medians of {REPEATS} interleaved repetitions",
        campaign.info.name
    )?;
    outln!(
        "  bare runs, 1 thread                     {bare:8.2} s wall {:8.0} simulated s / wall s",
        simulated / bare
    )?;
    outln!(
        "  campaign runner, 1 thread, 1 lane       {one_scalar:8.2} s wall {:8.0} simulated s / wall s",
        simulated / one_scalar
    )?;
    outln!(
        "  campaign runner, 1 thread, {lanes} lanes      {one:8.2} s wall {:8.0} simulated s / wall s",
        simulated / one
    )?;
    outln!(
        "  campaign runner, {wide} threads, {lanes} lanes     {many:8.2} s wall {:8.0} simulated s / wall s",
        simulated / many
    )?;
    outln!("  building one sample's scenario: {:.3} ms", 1e3 * planning)?;
    outln!(
        "  campaign machinery (planning, validation, rows, summary), timed directly: {:.2} % of \
         the bare simulation time",
        100.0 * accounted
    )?;
    outln!(
        "  wall-time difference, runner on 1 thread, 1 lane versus bare runs: {:+.1} % (noisy \
         on a shared machine)",
        100.0 * (one_scalar / bare - 1.0)
    )?;
    outln!(
        "  lanes: {lanes} lanes over 1 on one thread: {:.2}×; parallel speed-up, {wide} threads \
         over 1: {:.2}×",
        one_scalar / one,
        one / many
    )?;
    Ok(())
}

fn parse_lanes(text: &str) -> Result<usize, String> {
    match text.parse::<usize>() {
        Ok(n) if sim::sweep::runner::LANE_CHOICES.contains(&n) => Ok(n),
        _ => Err(format!("one of {:?}", sim::sweep::runner::LANE_CHOICES)),
    }
}

fn execute(cli: Cli) -> Result<(), Failure> {
    match cli.command {
        Command::List => {
            outln!(
                "robots (compiled in; --robot NAME, or --robot FILE for any robot file; B = base \
                 parameters):"
            )?;
            for r in sim::config::GeneratedRobot::ALL {
                outln!(
                    "  {:<12} {:<30} {:<24} B = {:<3} {}",
                    r.name(),
                    r.display_name(),
                    r.file(),
                    r.base_parameter_count(),
                    sim::robot::source_line(r.robot_file_text(), r.file())
                )?;
            }
            outln!("controllers (law × preset: paper, tuned):")?;
            for l in Law::ALL {
                outln!("  {}", l.name())?;
            }
            outln!("open-loop laws (no gains; the study's open-loop checks):")?;
            for l in Law::OPEN_LOOP {
                let what = match l {
                    Law::ZeroTorque => "τ = 0: free fall",
                    _ => "τ = ĝ(q): gravity-compensated hold",
                };
                outln!("  {:<22} {what}", l.name())?;
            }
            outln!("scenarios:")?;
            for (name, _) in BUILTIN_SCENARIOS {
                let sc = Scenario::load(name)?;
                outln!("  {:<16} {}", name, sc.description)?;
            }
            outln!("campaigns (sim sweep):")?;
            for (name, _) in BUILTIN_CAMPAIGNS {
                let c = Campaign::load(name, None)?;
                outln!(
                    "  {:<22} {} ({} runs)",
                    name,
                    c.info.description,
                    c.samples() * c.info.controllers.len() as u64
                )?;
            }
            Ok(())
        }
        Command::Sweep(args) => sweep(args),
        Command::Identify {
            data,
            robot,
            output,
            window,
            stride,
            validation_fraction,
            held_torque,
            physical,
        } => {
            let input = |e: sim::identify::IdentifyError| Failure {
                code: 2,
                error: e.into(),
            };
            let robot = RobotName::resolve(&robot, None)
                .map_err(|e| Failure {
                    code: 2,
                    error: anyhow::anyhow!("--robot: {e}"),
                })?
                .generated_robot()
                .ok_or_else(|| Failure {
                    code: 2,
                    error: anyhow::anyhow!(
                        "--robot {robot}: identification fits the generated base regressor, so the \
                     robot must be compiled in (copy the file into robots/ and rebuild)"
                    ),
                })?;
            let recordings = data
                .iter()
                .map(|p| sim::identify::data::Recording::read(p))
                .collect::<Result<Vec<_>, _>>()
                .map_err(input)?;
            let options = sim::identify::IdentifyOptions {
                window,
                stride,
                validation_fraction,
                held_torque,
                physical,
            };
            let id = sim::identify::identify(robot, &recordings, &options).map_err(input)?;
            sim::identify::report::write_identification(&output, &id)?;
            out!("{}", sim::identify::report::summary(&id))?;
            outln!(
                "wrote {}/{{parameters.csv, identification.json, report.md}}",
                output.display()
            )?;
            Ok(())
        }
        Command::Dynamics { robot, mode, file } => {
            let robot = robot_arg(&robot)?;
            let stdout = std::io::stdout().lock();
            match file {
                None => {
                    let stdin = std::io::stdin().lock();
                    sim::dynamics_io::dynamics_json_lines(
                        robot,
                        mode.into(),
                        stdin,
                        "<stdin>",
                        stdout,
                    )?;
                }
                Some(path) => {
                    let f = std::fs::File::open(&path).map_err(|source| SimError::Read {
                        path: path.clone(),
                        source,
                    })?;
                    let origin = path.display().to_string();
                    sim::dynamics_io::dynamics_json_lines(
                        robot,
                        mode.into(),
                        BufReader::new(f),
                        &origin,
                        stdout,
                    )?;
                }
            }
            Ok(())
        }
        Command::Run {
            common,
            law,
            preset,
        } => {
            let mut sc = load(&common)?;
            if law.is_some() || preset.is_some() {
                sc.set_controller_preset(
                    law.map_or(Law::Fgstsm, Into::into),
                    preset.map_or(Preset::Paper, Into::into),
                );
            }
            let (dir, opts) = output_target(&common, &sc, "run");
            let pb = progress_bar(common.quiet, sc.duration, 1);
            let result = run_scenario(&sc, &dir, &opts, &mut |label, t| {
                if let Some(pb) = &pb {
                    tick(pb, label, (t * 1000.0) as u64);
                }
            });
            if let Some(pb) = pb {
                pb.finish_and_clear();
            }
            let result = result?;
            print_header(&sc, &result)?;
            out!("{}", metrics_table(std::slice::from_ref(&result)))?;
            outln!("outputs: {}", dir.display())?;
            let checked =
                if common.check_convergence && !was_interrupted(std::slice::from_ref(&result)) {
                    check_convergence(&sc, std::slice::from_ref(&sc.controller), &common)
                } else {
                    Ok(())
                };
            report_stops(std::slice::from_ref(&result))?;
            checked
        }
        Command::Compare { common, preset } => {
            let mut sc = load(&common)?;
            if let Some(p) = preset {
                sc.set_compare_preset(p.into());
            }
            let (dir, opts) = output_target(&common, &sc, "compare");
            let runs = sc.compare.len();
            let pb = progress_bar(common.quiet, sc.duration, runs);
            let mut done = 0_u64;
            let mut last_label = String::new();
            let results = compare(&sc, &dir, &opts, &mut |label, t| {
                if let Some(pb) = &pb {
                    if label != last_label {
                        if !last_label.is_empty() {
                            done += (sc.duration * 1000.0) as u64;
                        }
                        last_label = label.to_string();
                    }
                    tick(pb, label, done + (t * 1000.0) as u64);
                }
            });
            if let Some(pb) = pb {
                pb.finish_and_clear();
            }
            let results = results?;
            if let Some(first) = results.first() {
                print_header(&sc, first)?;
            }
            out!("{}", metrics_table(&results))?;
            outln!("outputs: {} (report.html)", dir.display())?;
            let checked = if common.check_convergence && !was_interrupted(&results) {
                check_convergence(&sc, &sc.compare, &common)
            } else {
                Ok(())
            };
            report_stops(&results)?;
            checked
        }
    }
}

fn print_header(sc: &Scenario, r: &RunResult) -> Result<(), Failure> {
    for w in &r.warnings {
        eprintln!("warning: {w}");
    }
    let f = |v: &[f64; 6]| {
        v.iter()
            .map(|x| sim::output::fmt_num(*x))
            .collect::<Vec<_>>()
            .join(", ")
    };
    outln!("scenario {}: {}", sc.name, sc.description)?;
    outln!(
        "d̄ = ({}) rad/s² for τ̄ = ({}) N·m",
        f(&r.d_bar),
        f(&r.design_torque_bound)
    )?;
    match r.facts.substeps {
        Some(n) => outln!(
            "plant: RK4, {n} substep(s) per {} s control period{}",
            sim::output::fmt_num(sc.timing.period()),
            if sc.timing.substeps.is_none() {
                " (auto, from the plant's stiffness)"
            } else {
                ""
            }
        ),
        None => outln!("plant: adaptive Dormand–Prince 5(4), controller in the right-hand side"),
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match execute(cli).map_err(|f| (f.code, f.error)) {
        Ok(()) => ExitCode::SUCCESS,
        // Standard output was closed by the reader (`| head`): a quiet, successful end.
        Err((0, _)) => ExitCode::SUCCESS,
        Err((code, e)) => {
            // One paragraph, no backtrace. Library errors already include their causes.
            use std::io::Write;
            let _ = writeln!(
                std::io::stderr().lock(),
                "error: {}",
                e.to_string().replace('\n', " ")
            );
            ExitCode::from(code)
        }
    }
}

/// Output folder (default `results/<scenario>/<command>`, so `run` and `compare` never share
/// one) and output options from the common arguments.
fn output_target(common: &Common, sc: &Scenario, command: &str) -> (PathBuf, OutputOptions) {
    let dir = common
        .output
        .clone()
        .unwrap_or_else(|| PathBuf::from("results").join(&sc.name).join(command));
    let opts = OutputOptions {
        record_every: common.record_every,
        plots: !common.no_plots,
        force: common.force,
        interrupt: interrupt_flag(),
        ..OutputOptions::default()
    };
    (dir, opts)
}

/// `--check-convergence`: reruns every run at half the step and prints the comparison.
fn check_convergence(
    sc: &Scenario,
    runs: &[sim::config::ControllerRun],
    common: &Common,
) -> Result<(), Failure> {
    let sim = sim::simulate::Simulation::new(sc)?;
    let mut failed = Vec::new();
    outln!(
        "convergence check (step halved; rounding floor from q(0) ± 1e-12 rad, three directions):"
    )?;
    for run in runs {
        let report = sim.check_convergence(run, common.convergence_tolerance)?;
        outln!("  {report}")?;
        if !report.converged {
            failed.push(run.label.clone());
        }
    }
    if failed.is_empty() {
        Ok(())
    } else {
        Err(Failure {
            code: 4,
            error: anyhow::anyhow!("not converged: {}", failed.join(", ")),
        })
    }
}
