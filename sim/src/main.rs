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
enum RobotArg {
    Ur5,
    Ur5Paper,
    Ur5Geared,
}

impl From<RobotArg> for RobotName {
    fn from(r: RobotArg) -> RobotName {
        match r {
            RobotArg::Ur5 => RobotName::Ur5,
            RobotArg::Ur5Paper => RobotName::Ur5Paper,
            RobotArg::Ur5Geared => RobotName::Ur5Geared,
        }
    }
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
    /// Replace the scenario's robot (plant and nominal model).
    #[arg(long, value_enum)]
    robot: Option<RobotArg>,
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
    /// Evaluate the generated dynamics on JSON-lines states {"q":[6],"qd":[6],"qdd":[6]}.
    ///
    /// Prints one line {"M":[[6]x6],"coriolis":[6],"gravity":[6],"tau":[6]} per state.
    Dynamics {
        /// Which generated model.
        #[arg(long, value_enum, default_value = "ur5")]
        robot: RobotArg,
        /// Input file (default: standard input).
        file: Option<PathBuf>,
    },
    /// List robots, controllers and built-in scenarios.
    List,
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
    let mut sc = Scenario::load_for(&common.scenario, common.robot.map(Into::into))?;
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

fn execute(cli: Cli) -> Result<(), Failure> {
    match cli.command {
        Command::List => {
            outln!("robots:")?;
            for r in RobotName::ALL {
                outln!("  {:<16} {}", r.name(), r.display_name())?;
            }
            outln!("controllers (law × preset: paper, tuned):")?;
            for l in Law::ALL {
                outln!("  {}", l.name())?;
            }
            outln!("scenarios:")?;
            for (name, _) in BUILTIN_SCENARIOS {
                let sc = Scenario::load(name)?;
                outln!("  {:<16} {}", name, sc.description)?;
            }
            Ok(())
        }
        Command::Dynamics { robot, file } => {
            let stdout = std::io::stdout().lock();
            match file {
                None => {
                    let stdin = std::io::stdin().lock();
                    sim::dynamics_io::dynamics_json_lines(robot.into(), stdin, "<stdin>", stdout)?;
                }
                Some(path) => {
                    let f = std::fs::File::open(&path).map_err(|source| SimError::Read {
                        path: path.clone(),
                        source,
                    })?;
                    let origin = path.display().to_string();
                    sim::dynamics_io::dynamics_json_lines(
                        robot.into(),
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
    outln!("convergence check (step halved; rounding floor from q(0) + 1e-12 rad):")?;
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
