//! Recorded joint data for identification: read from CSV, validated, with named errors.
//!
//! Columns are found by name in the header, in any order, extra columns ignored: time `t_s`
//! (or `t`), positions `q_i_rad` (or `qi`), torques `tau_i_Nm` (or `taui`), and optionally
//! velocities `qd_i_rad_s` (or `qdi`), joints i = 1…6. These are the names of the simulator's
//! own `timeseries.csv`. Time must increase with a uniform step (relative spread ≤ 1e-6), as
//! the filtering and differentiation assume; every value must be finite.

use std::path::Path;

use controllers::DOF;

use super::IdentifyError;

/// Uniformly sampled joint data (SI units).
#[derive(Clone, Debug, PartialEq)]
pub struct Recording {
    /// Where it came from (for messages).
    pub origin: String,
    /// Sample period (s).
    pub dt: f64,
    /// Time of the first sample (s).
    pub t0: f64,
    /// q per sample (rad).
    pub q: Vec<[f64; DOF]>,
    /// q̇ per sample (rad/s), if recorded.
    pub qd: Option<Vec<[f64; DOF]>>,
    /// τ per sample (N·m).
    pub tau: Vec<[f64; DOF]>,
    /// The file line of each sample (1-based), for messages.
    pub lines: Vec<usize>,
}

/// The column index of the first of `names` present in `header`.
fn find(header: &[&str], names: &[String]) -> Option<usize> {
    names
        .iter()
        .find_map(|n| header.iter().position(|h| h.trim() == n))
}

fn joint_columns(header: &[&str], long: &str, unit: &str, short: &str) -> Option<[usize; DOF]> {
    let mut out = [0; DOF];
    for (i, slot) in out.iter_mut().enumerate() {
        let j = i + 1;
        *slot = find(
            header,
            &[format!("{long}_{j}_{unit}"), format!("{short}{j}")],
        )?;
    }
    Some(out)
}

impl Recording {
    /// Reads `path` (see the module docs for the format).
    ///
    /// # Errors
    /// [`IdentifyError::Read`] if the file cannot be read, [`IdentifyError::Data`] naming the
    /// file, line, column and value otherwise.
    pub fn read(path: &Path) -> Result<Recording, IdentifyError> {
        let text = std::fs::read_to_string(path).map_err(|source| IdentifyError::Read {
            path: path.to_path_buf(),
            source,
        })?;
        Recording::parse(&text, &path.display().to_string())
    }

    /// Parses CSV text; `origin` names it in errors.
    ///
    /// # Errors
    /// [`IdentifyError::Data`].
    pub fn parse(text: &str, origin: &str) -> Result<Recording, IdentifyError> {
        let err = |line: usize, message: String| IdentifyError::Data {
            file: origin.to_string(),
            line,
            message,
        };
        let mut lines = text
            .lines()
            .enumerate()
            .filter(|(_, l)| !l.trim().is_empty());
        let (header_index, header_line) = lines
            .next()
            .ok_or_else(|| err(1, "empty file: expected a header line".into()))?;
        let h = header_index + 1;
        let header: Vec<&str> = header_line
            .trim_start_matches('\u{feff}')
            .split(',')
            .collect();
        if let Some((k, name)) = header
            .iter()
            .enumerate()
            .find(|(k, n)| header[..*k].iter().any(|m| m.trim() == n.trim()))
        {
            return Err(err(
                h,
                format!("column `{}` appears twice (column {})", name.trim(), k + 1),
            ));
        }
        let t_col = find(&header, &["t_s".into(), "t".into()])
            .ok_or_else(|| err(h, "no time column `t_s` (or `t`)".into()))?;
        let q_cols = joint_columns(&header, "q", "rad", "q").ok_or_else(|| {
            err(
                h,
                "missing a position column `q_i_rad` (or `qi`), i = 1…6".into(),
            )
        })?;
        let tau_cols = joint_columns(&header, "tau", "Nm", "tau").ok_or_else(|| {
            err(
                h,
                "missing a torque column `tau_i_Nm` (or `taui`), i = 1…6".into(),
            )
        })?;
        let qd_cols = joint_columns(&header, "qd", "rad_s", "qd");
        let mut t = Vec::new();
        let mut q = Vec::new();
        let mut qd = Vec::new();
        let mut tau = Vec::new();
        let mut numbers = Vec::new();
        for (k, line) in lines {
            let number = k + 1;
            let cells: Vec<&str> = line.split(',').collect();
            let value = |c: usize| -> Result<f64, IdentifyError> {
                let name = header.get(c).map_or("?", |h| h.trim());
                let cell = cells.get(c).map(|s| s.trim()).ok_or_else(|| {
                    err(
                        number,
                        format!("column `{name}` missing ({} cells)", cells.len()),
                    )
                })?;
                let v: f64 = cell
                    .parse()
                    .map_err(|_| err(number, format!("`{name}` = {cell:?} is not a number")))?;
                if v.is_finite() {
                    Ok(v)
                } else {
                    Err(err(number, format!("`{name}` = {cell} is not finite")))
                }
            };
            let joints = |cols: &[usize; DOF]| -> Result<[f64; DOF], IdentifyError> {
                let mut out = [0.0; DOF];
                for (o, &c) in out.iter_mut().zip(cols) {
                    *o = value(c)?;
                }
                Ok(out)
            };
            let time = value(t_col)?;
            if let Some(&last) = t.last()
                && time <= last
            {
                return Err(err(
                    number,
                    format!("time {time} does not increase (previous {last})"),
                ));
            }
            t.push(time);
            numbers.push(number);
            q.push(joints(&q_cols)?);
            tau.push(joints(&tau_cols)?);
            if let Some(cols) = &qd_cols {
                qd.push(joints(cols)?);
            }
        }
        if t.len() < 2 {
            return Err(err(1, format!("{} data rows: need at least 2", t.len())));
        }
        // every step equals the first (relative spread ≤ 1e-6); the period is then the mean
        let first = t[1] - t[0];
        if let Some(k) = (1..t.len()).find(|&k| ((t[k] - t[k - 1]) - first).abs() > 1e-6 * first) {
            return Err(err(
                numbers[k],
                format!(
                    "time step {} differs from the first step {first}: the data must be uniformly sampled",
                    t[k] - t[k - 1]
                ),
            ));
        }
        let dt = (t[t.len() - 1] - t[0]) / (t.len() - 1) as f64;
        Ok(Recording {
            origin: origin.to_string(),
            dt,
            t0: t[0],
            q,
            qd: qd_cols.map(|_| qd),
            tau,
            lines: numbers,
        })
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.q.len()
    }

    /// True if there are none (never, for a parsed recording).
    pub fn is_empty(&self) -> bool {
        self.q.is_empty()
    }
}
