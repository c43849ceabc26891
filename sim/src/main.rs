//! `sim`: closed-loop UR5 tracking simulations from the command line (thin glue over the `sim`
//! library: parse arguments, call it, map errors to exit codes).
//!
//! Exit codes: 0 success; 1 an output could not be written; 2 bad input (arguments, scenario
//! file, key or value); 3 a run stopped early (diverged or step-size collapse) — its outputs up
//! to that point are written.

use std::io::{BufReader, IsTerminal};
use std::path::PathBuf;
use std::process::ExitCode;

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
                  (diverged or step-size collapse; outputs so far are written)."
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
}

impl From<RobotArg> for RobotName {
    fn from(r: RobotArg) -> RobotName {
        match r {
            RobotArg::Ur5 => RobotName::Ur5,
            RobotArg::Ur5Paper => RobotName::Ur5Paper,
        }
    }
}

#[derive(clap::Args, Debug)]
struct Common {
    /// Built-in scenario name or path to a scenario TOML file.
    scenario: String,
    /// Output directory (created; default results/<scenario>).
    #[arg(short, long)]
    output: Option<PathBuf>,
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
        /// Use this law (with --preset, default paper) instead of the scenario's [controller].
        #[arg(long, value_enum)]
        law: Option<LawArg>,
        /// Preset for --law.
        #[arg(long, value_enum, requires = "law")]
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

/// An error with the exit code it maps to.
struct Failure {
    code: u8,
    error: anyhow::Error,
}

impl From<SimError> for Failure {
    fn from(e: SimError) -> Self {
        let code = if e.is_input_error() { 2 } else { 1 };
        Failure {
            code,
            error: e.into(),
        }
    }
}

fn load(common: &Common) -> Result<Scenario, Failure> {
    let mut sc = Scenario::load(&common.scenario)?;
    if let Some(r) = common.robot {
        sc.robot = r.into();
    }
    if let Some(s) = common.seed {
        sc.seed = s;
    }
    Ok(sc)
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
            println!("robots:");
            for r in RobotName::ALL {
                println!("  {:<16} {}", r.name(), r.display_name());
            }
            println!("controllers (law × preset: paper, tuned):");
            for l in Law::ALL {
                println!("  {}", l.name());
            }
            println!("scenarios:");
            for (name, _) in BUILTIN_SCENARIOS {
                let sc = Scenario::load(name)?;
                println!("  {:<16} {}", name, sc.description);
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
            if let Some(l) = law {
                sc.set_controller_preset(l.into(), preset.map_or(Preset::Paper, Into::into));
            }
            let (dir, opts) = output_target(&common, &sc);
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
            print_header(&sc, &result);
            print!("{}", metrics_table(std::slice::from_ref(&result)));
            println!("outputs: {}", dir.display());
            report_stops(std::slice::from_ref(&result))
        }
        Command::Compare { common, preset } => {
            let mut sc = load(&common)?;
            if let Some(p) = preset {
                sc.set_compare_preset(p.into());
            }
            let (dir, opts) = output_target(&common, &sc);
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
                print_header(&sc, first);
            }
            print!("{}", metrics_table(&results));
            println!("outputs: {} (report.html)", dir.display());
            report_stops(&results)
        }
    }
}

fn print_header(sc: &Scenario, r: &RunResult) {
    let f = |v: &[f64; 6]| {
        v.iter()
            .map(|x| sim::output::fmt_num(*x))
            .collect::<Vec<_>>()
            .join(", ")
    };
    println!("scenario {}: {}", sc.name, sc.description);
    println!(
        "d̄ = ({}) rad/s² for τ̄ = ({}) N·m",
        f(&r.d_bar),
        f(&sc.design_disturbance_bound)
    );
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match execute(cli).map_err(|f| (f.code, f.error)) {
        Ok(()) => ExitCode::SUCCESS,
        Err((code, e)) => {
            // One paragraph, no backtrace. Library errors already include their causes.
            eprintln!("error: {}", e.to_string().replace('\n', " "));
            ExitCode::from(code)
        }
    }
}

/// Output folder (default `results/<scenario>`) and output options from the common arguments.
fn output_target(common: &Common, sc: &Scenario) -> (PathBuf, OutputOptions) {
    let dir = common
        .output
        .clone()
        .unwrap_or_else(|| PathBuf::from("results").join(&sc.name));
    let opts = OutputOptions {
        record_every: common.record_every,
        plots: !common.no_plots,
        ..OutputOptions::default()
    };
    (dir, opts)
}
