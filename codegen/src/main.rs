//! `codegen ROBOT.toml|ROBOT.urdf -o FILE.rs [--stats]`: writes the generated dynamics module of any
//! robot file (TOML DH table, or URDF by the `.urdf` extension).
//!
//! Exit codes: 0 success, also when standard output is closed early (a broken pipe, e.g.
//! `codegen robots/ur5.toml --stats | head -0`: the rest of the output is dropped quietly);
//! 1 any error (unreadable or invalid robot file, generation failure, unwritable output file, a
//! full or failing standard output), printed as one `error: …` line on standard error;
//! 2 bad arguments.

use std::io::Write as _;
use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, Result};
use clap::Parser;

/// Generate flat, branch-free Rust dynamics (M, C, g, τ, forward dynamics, FK) from a robot file.
#[derive(Parser)]
#[command(version, about)]
struct Args {
    /// Robot description file: TOML (DH), e.g. robots/ur10.toml, or URDF (`.urdf`), e.g.
    /// robots/ur5.urdf.
    robot: PathBuf,
    /// Output file; the module is standalone (it contains the `Real` trait) and needs `libm`.
    #[arg(short, long)]
    output: Option<PathBuf>,
    /// Print multiplications, additions, negations, divisions and sin/cos calls per function.
    #[arg(long)]
    stats: bool,
}

/// Standard output was closed by the reader (broken pipe): not an error, stop quietly.
#[derive(Debug, thiserror::Error)]
#[error("standard output was closed")]
struct StdoutClosed;

/// Writes `text` to standard output, mapping a broken pipe to [`StdoutClosed`] and any other
/// failure (e.g. no space left on `/dev/full`) to an error naming standard output.
fn write_stdout(out: &mut impl std::io::Write, text: &str) -> Result<()> {
    out.write_all(text.as_bytes())
        .and_then(|()| out.flush())
        .map_err(|e| {
            if e.kind() == std::io::ErrorKind::BrokenPipe {
                anyhow::Error::new(StdoutClosed)
            } else {
                anyhow::Error::new(e).context("cannot write to standard output")
            }
        })
}

fn main() -> ExitCode {
    let args = Args::parse();
    match run(&args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) if e.is::<StdoutClosed>() => ExitCode::SUCCESS,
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
    let mut stdout = std::io::stdout().lock();
    if args.stats {
        let st = &module.stats;
        let mut text = format!(
            "{} ({}), M(q) by {:?}; {} base parameters of {} ({:?} grouping)\n",
            robot.name,
            label,
            st.mass_matrix_method,
            st.base_parameters,
            st.standard_parameters,
            st.grouping
        );
        let width = module
            .stats
            .functions
            .iter()
            .map(|(name, _, _)| name.chars().count())
            .max()
            .unwrap_or(0)
            .max(22);
        text += &format!("{:<width$} operation counts\n", "function");
        for (name, counts, method) in &module.stats.functions {
            let via = match method {
                codegen::terms::MassMatrixMethod::CompositeRigidBody => "",
                codegen::terms::MassMatrixMethod::Columns => "  (M by columns)",
            };
            text += &format!(
                "{name:<width$} {counts}   total {:>5}{via}\n",
                counts.total()
            );
        }
        text += &format!(
            "\n{:<width$} operations by the inputs they read (sin/cos of q implied)\n",
            "function"
        );
        for ((name, _, _), by_inputs) in module.stats.functions.iter().zip(&module.stats.by_inputs)
        {
            text += &format!("{name:<width$} {by_inputs}\n");
        }
        write_stdout(&mut stdout, &text)?;
    }
    match &args.output {
        Some(path) => std::fs::write(path, &module.source)
            .with_context(|| format!("cannot write {}", path.display()))?,
        None if !args.stats => write_stdout(&mut stdout, &module.source)?,
        None => {}
    }
    Ok(())
}
