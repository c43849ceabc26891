//! `codegen ROBOT.toml -o FILE.rs [--stats]`: writes the generated dynamics module of any robot file.
//!
//! Exit codes: 0 success; 1 any error (unreadable or invalid robot file, generation failure,
//! unwritable output), printed as one `error: …` line on standard error; 2 bad arguments.

use std::io::Write as _;
use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, Result};
use clap::Parser;

/// Generate flat, branch-free Rust dynamics (M, C, g, τ, forward dynamics, FK) from a robot file.
#[derive(Parser)]
#[command(version, about)]
struct Args {
    /// Robot description file (TOML), e.g. robots/ur10.toml.
    robot: PathBuf,
    /// Output file; the module is standalone (it contains the `Real` trait) and needs `libm`.
    #[arg(short, long)]
    output: Option<PathBuf>,
    /// Print multiplications, additions, negations, divisions and sin/cos calls per function.
    #[arg(long)]
    stats: bool,
}

fn main() -> ExitCode {
    let args = Args::parse();
    match run(&args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            // `{:#}` prints the cause chain on one line; never a backtrace, never a panic if
            // standard error itself is closed
            let _ = writeln!(std::io::stderr().lock(), "error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

fn run(args: &Args) -> Result<()> {
    let robot = codegen::Robot::from_file(&args.robot)?;
    let text = std::fs::read_to_string(&args.robot)
        .with_context(|| format!("cannot read {}", args.robot.display()))?;
    let label = args.robot.display().to_string();
    let module = codegen::generate_module(&robot, &label, &text, codegen::RuntimeLocation::Inline)?;
    if args.stats {
        println!(
            "{} ({}), M(q) by {:?}",
            robot.name, label, module.stats.mass_matrix_method
        );
        println!("{:<22} operation counts", "function");
        for (name, counts, method) in &module.stats.functions {
            let via = match method {
                codegen::terms::MassMatrixMethod::CompositeRigidBody => "",
                codegen::terms::MassMatrixMethod::Columns => "  (M by columns)",
            };
            println!("{name:<22} {counts}   total {:>5}{via}", counts.total());
        }
    }
    match &args.output {
        Some(path) => std::fs::write(path, &module.source)
            .with_context(|| format!("cannot write {}", path.display()))?,
        None if !args.stats => print!("{}", module.source),
        None => {}
    }
    Ok(())
}
