//! Which robot a run uses: one compiled in (generated code, the fast path) or a robot file read at
//! run time (the numeric model), named the same way on the command line and in scenario files.
//!
//! `--robot NAME|FILE` and a scenario's `robot = "…"` take the name of a compiled-in robot (the
//! file stem of a file in `robots/`, e.g. `ur5`, `ur10e`, `ur5-paper`) or the path of a robot
//! file. A path whose text is exactly a compiled-in file's is that compiled-in robot; any other
//! file is validated and run on the numeric recursive model, and [`RobotName::note`] says so and
//! how to compile it in. A file is validated once per process and kept for its lifetime (later
//! resolutions re-read its text only to see that it is unchanged), so a [`RobotName`] is `Copy`
//! and campaigns validating thousands of scenarios parse the file once.

use std::path::{Path, PathBuf};
use std::sync::{Mutex, OnceLock};

use codegen::Robot;
use controllers::DOF;
pub use ur5_dyn_generated::GeneratedRobot;

/// A robot file read at run time: validated, not compiled in.
#[derive(Debug)]
pub struct RobotFile {
    /// The path as it resolves (absolute), used as the robot's name.
    pub path: PathBuf,
    /// The file's text.
    pub text: String,
    /// The validated description.
    pub robot: Robot,
    /// The robot's `tuned` switching-gain basis, computed on first use.
    pub(crate) tuned_k1: OnceLock<[f64; DOF]>,
}

/// The robot of a run: the plant and the controllers' nominal model.
#[derive(Clone, Copy, Debug)]
pub enum RobotName {
    /// A robot compiled into `ur5-dyn-generated` (every file in `robots/`).
    Generated(GeneratedRobot),
    /// A robot file read at run time, evaluated by the numeric model.
    File(&'static RobotFile),
}

impl PartialEq for RobotName {
    fn eq(&self, other: &RobotName) -> bool {
        match (self, other) {
            (RobotName::Generated(a), RobotName::Generated(b)) => a == b,
            (RobotName::File(a), RobotName::File(b)) => std::ptr::eq(*a, *b),
            _ => false,
        }
    }
}

impl Eq for RobotName {}

impl Default for RobotName {
    /// The study's arm, `ur5` (or the first compiled-in robot if `robots/ur5.toml` was removed).
    fn default() -> RobotName {
        RobotName::Generated(GeneratedRobot::from_name("ur5").unwrap_or(GeneratedRobot::ALL[0]))
    }
}

impl From<GeneratedRobot> for RobotName {
    fn from(robot: GeneratedRobot) -> RobotName {
        RobotName::Generated(robot)
    }
}

/// A `--robot` / `robot =` value that names neither a compiled-in robot nor a valid robot file.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum RobotSpecError {
    /// Not a compiled-in name, and no file at that path.
    #[error(
        "unknown robot `{spec}`: not a compiled-in robot ({known}) and no such file{}",
        resolved.as_ref().map_or(String::new(), |p| format!(" ({})", p.display()))
    )]
    Unknown {
        /// What was written.
        spec: String,
        /// The path it was looked for at, if it was resolved against a folder.
        resolved: Option<PathBuf>,
        /// The compiled-in names, comma-separated.
        known: String,
    },
    /// The file exists but cannot be read.
    #[error("cannot read robot file {}: {message}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// The system's message.
        message: String,
    },
    /// The file is not a valid robot description (the validator's message names file, field
    /// and value).
    #[error("{message}")]
    Invalid {
        /// The validator's message.
        message: String,
    },
}

/// Robot files read so far in this process (kept for its lifetime).
static FILES: Mutex<Vec<&'static RobotFile>> = Mutex::new(Vec::new());

impl RobotName {
    /// The robot named by `spec`: a compiled-in name, else a robot file path, resolved against
    /// `base` when relative (the scenario file's folder; `None` = the working directory).
    ///
    /// # Errors
    /// [`RobotSpecError`] naming the value, and for a file the validator's message.
    pub fn resolve(spec: &str, base: Option<&Path>) -> Result<RobotName, RobotSpecError> {
        if let Some(robot) = GeneratedRobot::from_name(spec) {
            return Ok(RobotName::Generated(robot));
        }
        let written = Path::new(spec);
        let path = match base {
            Some(dir) if written.is_relative() => dir.join(written),
            _ => written.to_path_buf(),
        };
        if !path.is_file() {
            return Err(RobotSpecError::Unknown {
                spec: spec.to_string(),
                resolved: (path != written).then_some(path),
                known: GeneratedRobot::ALL.map(|r| r.name()).join(", "),
            });
        }
        let path = std::fs::canonicalize(&path).unwrap_or(path);
        let text = std::fs::read_to_string(&path).map_err(|e| RobotSpecError::Read {
            path: path.clone(),
            message: e.to_string(),
        })?;
        if let Some(robot) = GeneratedRobot::from_file_text(&text) {
            return Ok(RobotName::Generated(robot));
        }
        let mut files = FILES
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner());
        if let Some(known) = files.iter().find(|f| f.path == path && f.text == text) {
            return Ok(RobotName::File(known));
        }
        let label = path.display().to_string();
        let robot =
            Robot::from_str_with_extension(&text, &label).map_err(|e| RobotSpecError::Invalid {
                message: e.to_string(),
            })?;
        let file: &'static RobotFile = Box::leak(Box::new(RobotFile {
            path,
            text,
            robot,
            tuned_k1: OnceLock::new(),
        }));
        files.push(file);
        Ok(RobotName::File(file))
    }

    /// The name to write back (summary, campaign tables): the compiled-in name, or the file's
    /// absolute path, which [`RobotName::resolve`] reads back to the same robot.
    pub fn name(self) -> String {
        match self {
            RobotName::Generated(r) => r.name().to_string(),
            RobotName::File(f) => f.path.display().to_string(),
        }
    }

    /// The robot file: workspace-relative for a compiled-in robot, else the path read.
    pub fn file(self) -> String {
        match self {
            RobotName::Generated(r) => r.file().to_string(),
            RobotName::File(f) => f.path.display().to_string(),
        }
    }

    /// The compiled-in robot, `None` for a file read at run time.
    pub fn generated_robot(self) -> Option<GeneratedRobot> {
        match self {
            RobotName::Generated(r) => Some(r),
            RobotName::File(_) => None,
        }
    }

    /// The robot description file's text.
    pub fn robot_file_text(self) -> &'static str {
        match self {
            RobotName::Generated(r) => r.robot_file_text(),
            RobotName::File(f) => &f.text,
        }
    }

    /// The robot's display name from its file.
    pub fn display_name(self) -> &'static str {
        match self {
            RobotName::Generated(r) => r.display_name(),
            RobotName::File(f) => &f.robot.name,
        }
    }

    /// A one-line note for a robot that is not compiled in (what it runs on and how to compile
    /// it in), `None` for a compiled-in robot.
    pub fn note(self) -> Option<String> {
        match self {
            RobotName::Generated(_) => None,
            RobotName::File(f) => Some(format!(
                "note: robot file {} is not compiled in: it runs on the numeric model (about 5–10× \
                 slower than generated code); to compile it in, copy it into the workspace's \
                 robots/ folder and rebuild, then name it by its file stem",
                f.path.display()
            )),
        }
    }

    /// Joint effort limits τ_max (N·m).
    pub fn effort_limit(self) -> [f64; DOF] {
        match self {
            RobotName::Generated(r) => r.effort_limit(),
            RobotName::File(f) => f.robot.effort_limits(),
        }
    }

    /// Joint velocity limits q̇_max (rad/s).
    pub fn velocity_limit(self) -> [f64; DOF] {
        match self {
            RobotName::Generated(r) => r.velocity_limit(),
            RobotName::File(f) => f.robot.velocity_limits(),
        }
    }

    /// Joint position limits [lo, hi] (rad), `None` for a continuous joint.
    pub fn position_limit(self) -> [Option<[f64; 2]>; DOF] {
        match self {
            RobotName::Generated(r) => r.position_limit(),
            RobotName::File(f) => std::array::from_fn(|i| f.robot.joints[i].position_limit),
        }
    }
}

/// The citation (`source`) of a robot file's text, cut to its first 90 characters (with `…`),
/// for listings; empty if the text is not a valid robot file.
pub fn source_line(text: &str, file: &str) -> String {
    let Ok(robot) = Robot::from_str_with_extension(text, file) else {
        return String::new();
    };
    let source = robot
        .source
        .split_whitespace()
        .collect::<Vec<_>>()
        .join(" ");
    if source.chars().count() <= 90 {
        source
    } else {
        source.chars().take(89).collect::<String>() + "…"
    }
}
