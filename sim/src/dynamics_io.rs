//! `sim dynamics`: evaluate a robot's dynamics on states read as JSON lines.
//!
//! One object per line (blank lines skipped), by [`DynamicsMode`]:
//!
//! | mode | input | output |
//! | --- | --- | --- |
//! | `inverse` (default) | `{"q":[6],"qd":[6],"qdd":[6]}` (rad, rad/s, rad/s²) | `{"M":[[6]x6],"coriolis":[6],"gravity":[6],"tau":[6]}`: M(q) (kg·m²), C(q,q̇)q̇, g(q), τ = M q̈ + C q̇ + g (N·m) |
//! | `forward` | `{"q":[6],"qd":[6],"tau":[6]}` (τ in N·m) | `{"qdd":[6]}`: q̈ = M⁻¹(τ − C q̇ − g) (rad/s²), rigid body only (no friction) |
//! | `kinematics` | `{"q":[6]}` | `{"R":[[3]x3],"p":[3]}`: the flange orientation (rows) and position (m) in the base frame |
//!
//! Every value comes from the robot's generated code (the numeric model for a robot file that is
//! not compiled in); a field the mode does not read is an error.
//!
//! Input limits, each violation an error naming the line: a line holds at most
//! [`MAX_LINE_BYTES`] (64 KiB) and is UTF-8; every number is finite; each position lies within
//! its joint's position limits from the robot file, or within ±[`CONTINUOUS_JOINT_BOUND`]
//! (100 rad) for a continuous joint. Every output number must be finite too (an input whose
//! dynamics overflow is an error, never `null`).

use std::io::{BufRead, Read as _, Write};

use controllers::DOF;
use serde::{Deserialize, Serialize};

use crate::SimError;
use crate::config::RobotName;

/// Longest input line accepted (bytes, without the newline).
pub const MAX_LINE_BYTES: usize = 64 * 1024;

/// Largest |q| (rad) accepted for a joint without position limits.
pub const CONTINUOUS_JOINT_BOUND: f64 = 100.0;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct StateLine {
    q: [f64; DOF],
    qd: Option<[f64; DOF]>,
    qdd: Option<[f64; DOF]>,
    tau: Option<[f64; DOF]>,
}

/// What `sim dynamics` evaluates (see the module docs).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum DynamicsMode {
    /// M, C q̇, g and τ from q, q̇, q̈.
    #[default]
    Inverse,
    /// q̈ from q, q̇, τ.
    Forward,
    /// The flange pose from q.
    Kinematics,
}

impl DynamicsMode {
    /// The mode's name on the command line.
    pub fn name(self) -> &'static str {
        match self {
            DynamicsMode::Inverse => "inverse",
            DynamicsMode::Forward => "forward",
            DynamicsMode::Kinematics => "kinematics",
        }
    }

    /// The input fields (besides `q`): which of qd, qdd, tau.
    fn fields(self) -> [bool; 3] {
        match self {
            DynamicsMode::Inverse => [true, true, false],
            DynamicsMode::Forward => [true, false, true],
            DynamicsMode::Kinematics => [false, false, false],
        }
    }

    fn expected(self) -> &'static str {
        match self {
            DynamicsMode::Inverse => r#"{"q":[6 numbers],"qd":[6 numbers],"qdd":[6 numbers]}"#,
            DynamicsMode::Forward => r#"{"q":[6 numbers],"qd":[6 numbers],"tau":[6 numbers]}"#,
            DynamicsMode::Kinematics => r#"{"q":[6 numbers]}"#,
        }
    }
}

#[derive(Serialize)]
struct ForwardLine {
    qdd: [f64; DOF],
}

#[derive(Serialize)]
struct KinematicsLine {
    #[serde(rename = "R")]
    r: [[f64; 3]; 3],
    p: [f64; 3],
}

#[derive(Serialize)]
struct DynamicsLine {
    #[serde(rename = "M")]
    m: [[f64; DOF]; DOF],
    coriolis: [f64; DOF],
    gravity: [f64; DOF],
    tau: [f64; DOF],
}

/// Reads JSON-lines states from `input` (named `origin` in errors) and writes one JSON line of
/// dynamics per state to `output`. Returns the number of states.
///
/// # Errors
/// [`SimError::DynamicsInput`] naming the line for a line that is too long, not UTF-8,
/// malformed, non-finite, has a position outside its joint's range, or non-finite dynamics;
/// [`SimError::Read`] / [`SimError::Write`] for I/O, [`SimError::StdoutClosed`] when `output`
/// reports a broken pipe.
pub fn dynamics_json_lines(
    robot: RobotName,
    mode: DynamicsMode,
    mut input: impl BufRead,
    origin: &str,
    mut output: impl Write,
) -> Result<usize, SimError> {
    let model = robot.generated();
    let mut n = 0;
    // `output` is standard output in the CLI: a broken pipe is `SimError::StdoutClosed`
    let out_err = crate::stdout::classify_stdout_error;
    let limits = robot.position_limit();
    let mut buf = Vec::new();
    let mut line_no = 0;
    loop {
        buf.clear();
        // at most one byte past the limit, so an endless line (`/dev/zero`) is never buffered
        let read = (&mut input)
            .take(MAX_LINE_BYTES as u64 + 1)
            .read_until(b'\n', &mut buf)
            .map_err(|source| SimError::Read {
                path: origin.into(),
                source,
            })?;
        if read == 0 {
            break;
        }
        line_no += 1;
        let bad = |message: String| SimError::DynamicsInput {
            origin: origin.to_string(),
            line: line_no,
            message,
        };
        if buf.last() == Some(&b'\n') {
            buf.pop();
            if buf.last() == Some(&b'\r') {
                buf.pop();
            }
        } else if buf.len() > MAX_LINE_BYTES {
            return Err(bad(format!(
                "line is longer than {MAX_LINE_BYTES} bytes (the limit)"
            )));
        }
        let line = std::str::from_utf8(&buf).map_err(|e| {
            bad(format!(
                "line is not valid UTF-8 (invalid byte at offset {})",
                e.valid_up_to()
            ))
        })?;
        if line.trim().is_empty() {
            continue;
        }
        let s: StateLine = serde_json::from_str(line)
            .map_err(|e| bad(format!("{e}; expected {}", mode.expected())))?;
        let given = [
            ("qd", s.qd.as_ref()),
            ("qdd", s.qdd.as_ref()),
            ("tau", s.tau.as_ref()),
        ];
        for ((name, value), wanted) in given.iter().zip(mode.fields()) {
            match (value, wanted) {
                (None, true) => {
                    return Err(bad(format!(
                        "missing field `{name}`; --mode {} expects {}",
                        mode.name(),
                        mode.expected()
                    )));
                }
                (Some(_), false) => {
                    return Err(bad(format!(
                        "field `{name}` is not an input of --mode {}; expected {}",
                        mode.name(),
                        mode.expected()
                    )));
                }
                _ => {}
            }
        }
        for (name, v) in std::iter::once(("q", Some(&s.q))).chain(given) {
            let Some(v) = v else { continue };
            if let Some(j) = v.iter().position(|x| !x.is_finite()) {
                return Err(bad(format!("`{name}[{j}]` = {} is not finite", v[j])));
            }
        }
        for (j, (&q, limit)) in s.q.iter().zip(&limits).enumerate() {
            let [lo, hi] = limit.unwrap_or([-CONTINUOUS_JOINT_BOUND, CONTINUOUS_JOINT_BOUND]);
            if !(lo..=hi).contains(&q) {
                let what = if limit.is_some() {
                    "the joint's position limits"
                } else {
                    "the bound for a continuous joint"
                };
                return Err(bad(format!(
                    "`q[{j}]` = {q:e} rad (joint {}) is outside {what} [{lo}, {hi}] rad",
                    j + 1
                )));
            }
        }
        let zero = [0.0; DOF];
        let (qd, qdd, tau) = (
            s.qd.unwrap_or(zero),
            s.qdd.unwrap_or(zero),
            s.tau.unwrap_or(zero),
        );
        let not_finite = |name: &str, v: f64| {
            bad(format!(
                "the dynamics at this state are not finite (`{name}` has {v}): \
                 velocities, accelerations or torques too large"
            ))
        };
        let check = |fields: &[(&str, &[f64])]| -> Result<(), SimError> {
            for (name, values) in fields {
                if let Some(v) = values.iter().find(|v| !v.is_finite()) {
                    return Err(not_finite(name, *v));
                }
            }
            Ok(())
        };
        let written = match mode {
            DynamicsMode::Inverse => {
                let out = DynamicsLine {
                    m: model.mass_matrix(&s.q),
                    coriolis: model.coriolis(&s.q, &qd),
                    gravity: model.gravity(&s.q),
                    tau: model.inverse_dynamics(&s.q, &qd, &qdd),
                };
                check(&[
                    ("M", out.m.as_flattened()),
                    ("coriolis", &out.coriolis[..]),
                    ("gravity", &out.gravity[..]),
                    ("tau", &out.tau[..]),
                ])?;
                serde_json::to_writer(&mut output, &out)
            }
            DynamicsMode::Forward => {
                let out = ForwardLine {
                    qdd: model.forward_dynamics(&s.q, &qd, &tau),
                };
                check(&[("qdd", &out.qdd[..])])?;
                serde_json::to_writer(&mut output, &out)
            }
            DynamicsMode::Kinematics => {
                let (r, p) = model.forward_kinematics(&s.q);
                let out = KinematicsLine { r, p };
                check(&[("R", out.r.as_flattened()), ("p", &out.p[..])])?;
                serde_json::to_writer(&mut output, &out)
            }
        };
        written.map_err(|e| out_err(std::io::Error::other(e)))?;
        output.write_all(b"\n").map_err(out_err)?;
        n += 1;
    }
    output.flush().map_err(out_err)?;
    Ok(n)
}
