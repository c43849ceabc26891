//! `sim dynamics`: evaluate the generated dynamics on states read as JSON lines.
//!
//! Input, one object per line (blank lines skipped): `{"q":[6],"qd":[6],"qdd":[6]}` (rad,
//! rad/s, rad/s²). Output, one line each: `{"M":[[6]x6],"coriolis":[6],"gravity":[6],"tau":[6]}`
//! with M(q) (kg·m²), C(q,q̇)q̇, g(q) and τ = M q̈ + C q̇ + g (N·m), from the generated code.

use std::io::{BufRead, Write};

use controllers::DOF;
use serde::{Deserialize, Serialize};

use crate::SimError;
use crate::config::RobotName;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct StateLine {
    q: [f64; DOF],
    qd: [f64; DOF],
    qdd: [f64; DOF],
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
/// [`SimError::DynamicsInput`] naming the line for malformed or non-finite input;
/// [`SimError::Read`] / [`SimError::Write`] for I/O, [`SimError::StdoutClosed`] when `output`
/// reports a broken pipe.
pub fn dynamics_json_lines(
    robot: RobotName,
    input: impl BufRead,
    origin: &str,
    mut output: impl Write,
) -> Result<usize, SimError> {
    let model = robot.generated();
    let mut n = 0;
    // `output` is standard output in the CLI: a broken pipe is `SimError::StdoutClosed`
    let out_err = crate::stdout::classify_stdout_error;
    for (i, line) in input.lines().enumerate() {
        let line = line.map_err(|source| SimError::Read {
            path: origin.into(),
            source,
        })?;
        if line.trim().is_empty() {
            continue;
        }
        let bad = |message: String| SimError::DynamicsInput {
            origin: origin.to_string(),
            line: i + 1,
            message,
        };
        let s: StateLine = serde_json::from_str(&line).map_err(|e| {
            bad(format!(
                "{e}; expected {{\"q\":[6 numbers],\"qd\":[6 numbers],\"qdd\":[6 numbers]}}"
            ))
        })?;
        for (name, v) in [("q", &s.q), ("qd", &s.qd), ("qdd", &s.qdd)] {
            if let Some(j) = v.iter().position(|x| !x.is_finite()) {
                return Err(bad(format!("`{name}[{j}]` = {} is not finite", v[j])));
            }
        }
        let out = DynamicsLine {
            m: model.mass_matrix(&s.q),
            coriolis: model.coriolis(&s.q, &s.qd),
            gravity: model.gravity(&s.q),
            tau: model.inverse_dynamics(&s.q, &s.qd, &s.qdd),
        };
        serde_json::to_writer(&mut output, &out).map_err(|e| out_err(std::io::Error::other(e)))?;
        output.write_all(b"\n").map_err(out_err)?;
        n += 1;
    }
    output.flush().map_err(out_err)?;
    Ok(n)
}
