//! The error type of the simulation library: every message names the file, the key and the
//! offending value where there is one, in one paragraph, for the CLI to print as is.

use std::path::PathBuf;

/// Everything that can stop a simulation from being set up or its outputs from being written.
///
/// A run that *starts* and then diverges or loses its integrator is not an error: it ends with
/// a [`crate::simulate::StopReason`] and keeps its outputs.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    /// A value in a scenario file is out of range or inconsistent.
    #[error("{file}: invalid value for `{key}` = {value}: {reason}")]
    InvalidValue {
        /// Scenario file (or built-in name).
        file: String,
        /// Dotted key path, e.g. `timing.rate`.
        key: String,
        /// The value as written.
        value: String,
        /// What was expected.
        reason: String,
    },
    /// The scenario file is not valid TOML, has an unknown key, or a value of the wrong type.
    #[error("{file}: {message}")]
    Parse {
        /// Scenario file (or built-in name).
        file: String,
        /// The parser's message (names line, column and key).
        message: String,
    },
    /// The `[controller]` (or a `[[compare.run]]`) table cannot be turned into a controller.
    #[error("{file}: in `{key}`: {source}")]
    Controller {
        /// Scenario file.
        file: String,
        /// Table path, e.g. `controller` or `compare.run[2]`.
        key: String,
        /// The controllers crate's error (names the gain and joint), boxed to keep
        /// `Result<_, SimError>` small.
        source: Box<controllers::ConfigError>,
    },
    /// The plant variation (payload, mismatch) gives an invalid robot.
    #[error("{file}: in `{key}`: {message}")]
    Robot {
        /// Scenario file.
        file: String,
        /// Key of the variation.
        key: String,
        /// The robot validator's message.
        message: String,
    },
    /// Neither a built-in campaign nor a spec file.
    #[error("unknown campaign `{name}`: not a built-in campaign ({builtins}) and not a file")]
    UnknownCampaign {
        /// What the user typed.
        name: String,
        /// Comma-separated built-in names.
        builtins: String,
    },
    /// Another process is writing the same campaign folder.
    #[error("{}: {reason}", path.display())]
    Locked {
        /// The lock file.
        path: PathBuf,
        /// Who holds it and what to do.
        reason: String,
    },
    /// Neither a built-in scenario nor a readable file.
    #[error("unknown scenario `{name}`: not a built-in scenario ({builtins}) and no such file")]
    UnknownScenario {
        /// What the user typed.
        name: String,
        /// Comma-separated built-in names.
        builtins: String,
    },
    /// Reading an input failed.
    #[error("cannot read {}: {source}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// Writing an output failed.
    #[error("cannot write {}: {source}", path.display())]
    Write {
        /// The file or directory.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The output folder holds something this command must not overwrite.
    #[error("output folder {}: {reason}", path.display())]
    OutputInUse {
        /// The folder.
        path: PathBuf,
        /// Why, and what to do.
        reason: String,
    },
    /// Drawing a figure failed.
    #[error("cannot draw {}: {message}", path.display())]
    Plot {
        /// The figure file.
        path: PathBuf,
        /// What the plotting backend said.
        message: String,
    },
    /// Standard output was closed by its reader (a broken pipe, e.g. `sim list | head -1`).
    /// Not a failure: the CLI should stop writing and exit quietly with code 0
    /// ([`SimError::is_stdout_closed`]); see [`crate::stdout`].
    #[error("standard output was closed (broken pipe)")]
    StdoutClosed,
    /// A line of `sim dynamics` input is not a valid state.
    #[error("{origin}:{line}: {message}")]
    DynamicsInput {
        /// Input file name or `<stdin>`.
        origin: String,
        /// 1-based line number.
        line: usize,
        /// What is wrong with it.
        message: String,
    },
}

impl SimError {
    /// True for errors caused by user input (bad file, key, value), as opposed to I/O failures
    /// while writing outputs. The CLI maps these to exit code 2.
    pub fn is_input_error(&self) -> bool {
        !matches!(
            self,
            SimError::Write { .. } | SimError::Plot { .. } | SimError::StdoutClosed
        )
    }

    /// True when standard output was closed by its reader (broken pipe): the CLI should exit
    /// quietly with code 0 instead of reporting an error.
    pub fn is_stdout_closed(&self) -> bool {
        matches!(self, SimError::StdoutClosed)
    }
}
