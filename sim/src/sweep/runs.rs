//! `runs.csv`: one row per (sample, controller), written as runs finish (append, one flushed
//! line per run) and read back for resume, merge and the summary. Numbers are written in the
//! shortest form that reads back bit-identical, so a summary computed from the file equals one
//! computed from the runs in memory.

use std::collections::BTreeSet;
use std::io::Write;
use std::path::{Path, PathBuf};

use crate::SimError;

/// How a run of a campaign ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum RunStatus {
    /// Ran to `duration`.
    Completed,
    /// A state became non-finite or a joint exceeded `plant.divergence-factor` (default 10) × its velocity limit.
    Diverged,
    /// The adaptive integrator's step size collapsed.
    IntegratorFailed,
    /// The sample's simulation could not be set up (e.g. no stable RK4 substep count for the
    /// drawn plant); no time was simulated.
    SetupFailed,
}

impl RunStatus {
    /// The `status` cell.
    pub fn name(self) -> &'static str {
        match self {
            RunStatus::Completed => "completed",
            RunStatus::Diverged => "diverged",
            RunStatus::IntegratorFailed => "integrator-failed",
            RunStatus::SetupFailed => "setup-failed",
        }
    }

    fn parse(s: &str) -> Option<RunStatus> {
        [
            RunStatus::Completed,
            RunStatus::Diverged,
            RunStatus::IntegratorFailed,
            RunStatus::SetupFailed,
        ]
        .into_iter()
        .find(|v| v.name() == s)
    }
}

/// A swept parameter's value in one sample.
#[derive(Clone, Debug, PartialEq)]
pub enum ParamValue {
    /// A number.
    Number(f64),
    /// Anything else, as written (a word, or an array as `[a;b;c]`).
    Text(String),
}

impl ParamValue {
    /// The number, if it is one.
    pub fn as_f64(&self) -> Option<f64> {
        match self {
            ParamValue::Number(v) => Some(*v),
            ParamValue::Text(_) => None,
        }
    }

    fn cell(&self) -> String {
        match self {
            ParamValue::Number(v) => num(*v),
            ParamValue::Text(t) => t.clone(),
        }
    }

    fn parse(cell: &str) -> ParamValue {
        match cell.parse::<f64>() {
            Ok(v) => ParamValue::Number(v),
            Err(_) => ParamValue::Text(cell.to_string()),
        }
    }
}

/// Shown in tables, titles and figure labels: numbers to 6 significant digits (a logspace value
/// 0.31622776601683805 reads 0.316228, 1.9999999999999998 reads 2); `runs.csv` keeps them exact.
impl std::fmt::Display for ParamValue {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ParamValue::Number(v) if v.is_finite() && *v != 0.0 => {
                let scale = 10f64.powi(5 - v.abs().log10().floor() as i32);
                let rounded = (v * scale).round() / scale;
                let text = num(if rounded.is_finite() { rounded } else { *v });
                f.write_str(text.strip_suffix(".0").unwrap_or(&text))
            }
            _ => f.write_str(&self.cell()),
        }
    }
}

/// One row of `runs.csv`.
#[derive(Clone, Debug, PartialEq)]
pub struct RunRow {
    /// Sample index s = grid·R + replicate (0-based).
    pub sample: u64,
    /// Grid point index (0-based, row-major over the grid axes in spec order).
    pub grid: u64,
    /// Replicate index r (0-based): the Monte Carlo draw, whose seed derives from (spec seed, r).
    pub replicate: u64,
    /// Values of the swept parameters, in the order of [`RunTable::params`].
    pub params: Vec<ParamValue>,
    /// Controller label.
    pub controller: String,
    /// Law name.
    pub law: String,
    /// How the run ended.
    pub status: RunStatus,
    /// Time the run ended (s): `duration` when completed.
    pub stop_time_s: f64,
    /// RK4 substeps per control period (digital mode).
    pub substeps: Option<u32>,
    /// h·ρ of the plant step (RK4 is accurate for h·ρ ≤ 1); `None` in continuous mode.
    pub h_rho: Option<f64>,
    /// Metric values in the order of [`RunTable::metrics`]; `None` = not computed (empty cell).
    pub metrics: Vec<Option<f64>>,
}

impl RunRow {
    /// The (sample, controller) key: unique in a campaign.
    pub fn key(&self) -> (u64, String) {
        (self.sample, self.controller.clone())
    }
}

/// The rows of a campaign with their column names.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct RunTable {
    /// Swept parameter column names.
    pub params: Vec<String>,
    /// Metric column names.
    pub metrics: Vec<String>,
    /// Rows.
    pub rows: Vec<RunRow>,
}

/// Columns between the parameters and the metrics.
const FIXED_MIDDLE: [&str; 6] = [
    "controller",
    "law",
    "status",
    "stop_time_s",
    "substeps",
    "h_rho",
];

/// Shortest round-trip text of `v` (`NaN`, `inf`, `-inf` for the non-finite).
fn num(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    zmij::Buffer::new().format(v).to_string()
}

impl RunTable {
    /// The header line (without newline).
    pub fn header(&self) -> String {
        let mut cols: Vec<&str> = vec!["sample", "grid", "replicate"];
        cols.extend(self.params.iter().map(String::as_str));
        cols.extend(FIXED_MIDDLE);
        cols.extend(self.metrics.iter().map(String::as_str));
        cols.join(",")
    }

    /// One row as a CSV line (without newline).
    pub fn line(&self, row: &RunRow) -> String {
        let mut cells = vec![
            row.sample.to_string(),
            row.grid.to_string(),
            row.replicate.to_string(),
        ];
        cells.extend(row.params.iter().map(ParamValue::cell));
        cells.push(row.controller.clone());
        cells.push(row.law.clone());
        cells.push(row.status.name().into());
        cells.push(num(row.stop_time_s));
        cells.push(row.substeps.map_or(String::new(), |n| n.to_string()));
        cells.push(row.h_rho.map_or(String::new(), num));
        cells.extend(row.metrics.iter().map(|v| v.map_or(String::new(), num)));
        cells.join(",")
    }

    /// Sorts the rows by (sample, controller order) with `order` the controllers' labels.
    pub fn sort(&mut self, order: &[String]) {
        let rank = |label: &str| order.iter().position(|l| l == label).unwrap_or(usize::MAX);
        self.rows.sort_by_key(|r| (r.sample, rank(&r.controller)));
    }

    /// Writes the whole table to `path` through a temporary file renamed into place.
    ///
    /// # Errors
    /// [`SimError::Write`].
    pub fn write_atomic(&self, path: &Path) -> Result<(), SimError> {
        let tmp = path.with_extension("csv.partial");
        let mut text = self.header();
        text.push('\n');
        for row in &self.rows {
            text.push_str(&self.line(row));
            text.push('\n');
        }
        std::fs::write(&tmp, text).map_err(|source| SimError::Write {
            path: tmp.clone(),
            source,
        })?;
        std::fs::rename(&tmp, path).map_err(|source| SimError::Write {
            path: path.to_path_buf(),
            source,
        })
    }

    /// Reads `path`, expecting exactly `params` and `metrics` as columns. A last line without
    /// its newline (a run cut off by a kill) is dropped, and reported as the byte length of the
    /// complete part so the caller can truncate the file there before appending.
    ///
    /// # Errors
    /// [`SimError::Parse`] naming the file, the line and the column for a header that does not
    /// match or a cell that does not parse.
    pub fn read(
        path: &Path,
        params: &[String],
        metrics: &[String],
    ) -> Result<(RunTable, u64), SimError> {
        let text = std::fs::read_to_string(path).map_err(|source| SimError::Read {
            path: path.to_path_buf(),
            source,
        })?;
        let mut table = RunTable {
            params: params.to_vec(),
            metrics: metrics.to_vec(),
            rows: Vec::new(),
        };
        let bad = |line: usize, message: String| SimError::Parse {
            file: path.display().to_string(),
            message: format!("line {line}: {message}"),
        };
        let complete_len = match text.rfind('\n') {
            Some(i) => i + 1,
            None => 0,
        };
        let mut lines = text[..complete_len].lines();
        match lines.next() {
            None => return Ok((table, 0)),
            Some(h) if h == table.header() => {}
            Some(h) => {
                let expected = table.header();
                let (want, got): (Vec<&str>, Vec<&str>) =
                    (expected.split(',').collect(), h.split(',').collect());
                let k = want.iter().zip(&got).take_while(|(a, b)| a == b).count();
                return Err(bad(
                    1,
                    format!(
                        "the header does not match this campaign's columns (another spec or \
                         version wrote it): column {} is `{}`, expected `{}` ({} columns \
                         found, {} expected)",
                        k + 1,
                        got.get(k).copied().unwrap_or("(none)"),
                        want.get(k).copied().unwrap_or("(none)"),
                        got.len(),
                        want.len()
                    ),
                ));
            }
        }
        let n_cols = 3 + params.len() + FIXED_MIDDLE.len() + metrics.len();
        let mut seen = BTreeSet::new();
        for (i, line) in lines.enumerate() {
            let line_no = i + 2;
            let cells: Vec<&str> = line.split(',').collect();
            if cells.len() != n_cols {
                return Err(bad(
                    line_no,
                    format!("expected {n_cols} cells, found {}", cells.len()),
                ));
            }
            let int = |k: usize, name: &str| {
                cells[k].parse::<u64>().map_err(|_| {
                    bad(
                        line_no,
                        format!("column `{name}`: {:?} is not a count", cells[k]),
                    )
                })
            };
            let float = |k: usize, name: &str| {
                cells[k].parse::<f64>().map_err(|_| {
                    bad(
                        line_no,
                        format!("column `{name}`: {:?} is not a number", cells[k]),
                    )
                })
            };
            let opt = |k: usize, name: &str| -> Result<Option<f64>, SimError> {
                if cells[k].is_empty() {
                    Ok(None)
                } else {
                    float(k, name).map(Some)
                }
            };
            let p0 = 3;
            let m0 = p0 + params.len();
            let status = RunStatus::parse(cells[m0 + 2]).ok_or_else(|| {
                bad(
                    line_no,
                    format!("column `status`: unknown status {:?}", cells[m0 + 2]),
                )
            })?;
            let substeps = if cells[m0 + 4].is_empty() {
                None
            } else {
                Some(u32::try_from(int(m0 + 4, "substeps")?).map_err(|_| {
                    bad(
                        line_no,
                        format!("column `substeps`: {:?} is too large", cells[m0 + 4]),
                    )
                })?)
            };
            let first_metric = m0 + FIXED_MIDDLE.len();
            let row = RunRow {
                sample: int(0, "sample")?,
                grid: int(1, "grid")?,
                replicate: int(2, "replicate")?,
                params: cells[p0..m0].iter().map(|c| ParamValue::parse(c)).collect(),
                controller: cells[m0].to_string(),
                law: cells[m0 + 1].to_string(),
                status,
                stop_time_s: float(m0 + 3, "stop_time_s")?,
                substeps,
                h_rho: opt(m0 + 5, "h_rho")?,
                metrics: (0..metrics.len())
                    .map(|k| opt(first_metric + k, &metrics[k]))
                    .collect::<Result<_, _>>()?,
            };
            if !seen.insert(row.key()) {
                return Err(bad(
                    line_no,
                    format!(
                        "duplicate run (sample {}, controller `{}`)",
                        row.sample, row.controller
                    ),
                ));
            }
            table.rows.push(row);
        }
        Ok((table, complete_len as u64))
    }
}

/// Appends rows to `runs.csv` as runs finish: one `write` of a whole line, flushed, per row,
/// so a kill loses at most the line being written (dropped on resume).
pub struct RunsWriter {
    path: PathBuf,
    file: std::fs::File,
    table: RunTable,
    /// Length of the file up to its last complete line.
    good_len: u64,
    /// Set after a failed write: no further row is appended (it could glue onto a fragment).
    failed: bool,
}

impl RunsWriter {
    /// Opens `path` for appending rows of `table`'s columns (`table.rows` is ignored), writing
    /// the header if the file is new, after truncating it to `keep_bytes` (the complete part
    /// [`RunTable::read`] reported).
    ///
    /// # Errors
    /// [`SimError::Write`].
    pub fn open(path: &Path, table: &RunTable, keep_bytes: u64) -> Result<RunsWriter, SimError> {
        let io = |source| SimError::Write {
            path: path.to_path_buf(),
            source,
        };
        let file = std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(path)
            .map_err(io)?;
        file.set_len(keep_bytes).map_err(io)?;
        let mut writer = RunsWriter {
            path: path.to_path_buf(),
            file,
            table: RunTable {
                params: table.params.clone(),
                metrics: table.metrics.clone(),
                rows: Vec::new(),
            },
            good_len: keep_bytes,
            failed: false,
        };
        if keep_bytes == 0 {
            let header = writer.table.header() + "\n";
            writer.write_line(&header)?;
        }
        Ok(writer)
    }

    fn write_line(&mut self, line: &str) -> Result<(), SimError> {
        if self.failed {
            return Err(SimError::Write {
                path: self.path.clone(),
                source: std::io::Error::other("an earlier write to this file failed"),
            });
        }
        match self
            .file
            .write_all(line.as_bytes())
            .and_then(|()| self.file.flush())
        {
            Ok(()) => {
                self.good_len += line.len() as u64;
                Ok(())
            }
            Err(source) => {
                // cut a partial line off, so the file stays a valid log to resume from
                self.failed = true;
                let _ = self.file.set_len(self.good_len);
                Err(SimError::Write {
                    path: self.path.clone(),
                    source,
                })
            }
        }
    }

    /// Appends one row.
    ///
    /// # Errors
    /// [`SimError::Write`].
    pub fn append(&mut self, row: &RunRow) -> Result<(), SimError> {
        let line = self.table.line(row) + "\n";
        self.write_line(&line)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table() -> RunTable {
        RunTable {
            params: vec!["mass-scale".into(), "kind".into()],
            metrics: vec!["rms_error_max_rad".into(), "settle_1e-3_max_s".into()],
            rows: vec![RunRow {
                sample: 3,
                grid: 1,
                replicate: 0,
                params: vec![
                    ParamValue::Number(0.1 + 0.2),
                    ParamValue::Text("arc".into()),
                ],
                controller: "fgstsm".into(),
                law: "fgstsm".into(),
                status: RunStatus::Diverged,
                stop_time_s: 1.234e-3,
                substeps: Some(2),
                h_rho: Some(0.73),
                metrics: vec![Some(1.0 / 3.0), None],
            }],
        }
    }

    #[test]
    fn displayed_values_are_compact_and_cells_exact() {
        let v = ParamValue::Number(10f64.powf(-0.5));
        assert_eq!(v.to_string(), "0.316228");
        assert_eq!(ParamValue::Number(1.9999999999999998).to_string(), "2");
        assert_eq!(ParamValue::Number(0.10000000000000002).to_string(), "0.1");
        assert_eq!(ParamValue::Number(1e-6).to_string(), "1e-6");
        assert_eq!(v.cell(), "0.31622776601683794");
    }

    #[test]
    fn rows_round_trip_bit_identical_and_a_cut_line_is_dropped() {
        let dir = std::env::temp_dir().join(format!("runs-csv-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("runs.csv");
        let t = table();
        t.write_atomic(&path).unwrap();
        let (back, len) = RunTable::read(&path, &t.params, &t.metrics).unwrap();
        assert_eq!(back, t);
        assert_eq!(len, std::fs::metadata(&path).unwrap().len());
        // a partial last line (killed mid-write) is not a row, and appending resumes after it
        let mut text = std::fs::read_to_string(&path).unwrap();
        text.push_str("4,1,0,0.5,ar");
        std::fs::write(&path, &text).unwrap();
        let (back, keep) = RunTable::read(&path, &t.params, &t.metrics).unwrap();
        assert_eq!(back.rows.len(), 1);
        let mut w = RunsWriter::open(&path, &t, keep).unwrap();
        let mut row = t.rows[0].clone();
        row.sample = 4;
        w.append(&row).unwrap();
        let (back, _) = RunTable::read(&path, &t.params, &t.metrics).unwrap();
        assert_eq!(back.rows.len(), 2);
        assert_eq!(back.rows[1], row);
        // a duplicate key is an error naming the line
        w.append(&row).unwrap();
        let err = RunTable::read(&path, &t.params, &t.metrics)
            .unwrap_err()
            .to_string();
        assert!(err.contains("line 4") && err.contains("duplicate"), "{err}");
        // another header is refused
        let other = vec!["other".to_string()];
        let err = RunTable::read(&path, &other, &t.metrics)
            .unwrap_err()
            .to_string();
        assert!(err.contains("header"), "{err}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
