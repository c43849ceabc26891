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
use crate::csv_table::{CsvTable, TableError};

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
        let table = CsvTable::parse(text).map_err(|e| err(e.line, e.message))?;
        let h = table.header_line();
        let (t_col, q_cols) = table
            .time_and_position_columns()
            .map_err(|e| err(e.line, e.message))?;
        let tau_cols = table.joint_columns("tau", "Nm", "tau").ok_or_else(|| {
            err(
                h,
                "missing a torque column `tau_i_Nm` (or `taui`), i = 1…6".into(),
            )
        })?;
        let qd_cols = table.joint_columns("qd", "rad_s", "qd");
        let mut t = Vec::new();
        let mut q = Vec::new();
        let mut qd = Vec::new();
        let mut tau = Vec::new();
        let mut numbers = Vec::new();
        let cell = |e: TableError| err(e.line, e.message);
        for row in table.rows() {
            let number = row.line;
            let time = row.value(t_col).map_err(cell)?;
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
            q.push(row.joints(&q_cols).map_err(cell)?);
            tau.push(row.joints(&tau_cols).map_err(cell)?);
            if let Some(cols) = &qd_cols {
                qd.push(row.joints(cols).map_err(cell)?);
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
