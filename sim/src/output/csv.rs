//! Streaming `timeseries.csv`: one row per recorded controller sample, written through a
//! buffer as the run goes (memory stays bounded), flushed when the run ends or stops early.
//!
//! Columns (joint i = 1…6; plain ASCII names that pandas and MATLAB's `readtable` accept, each
//! ending in its unit): `t_s`; `q_i_rad`, `q_des_i_rad`; `qd_i_rad_s`, `qd_des_i_rad_s`;
//! `e_i_rad`; `ed_i_rad_s`; `tau_i_Nm` (applied over [t, t + T)); `tau_cmd_i_Nm` (commanded,
//! before saturation and delay); `s_i` (`s_i_rad_s` for SMC, `s_i_rad` for NTSM/FGSTSM, empty
//! unit `s_i_none` for computed torque, which has none: 0); `k1_i_rad_s2`; `x_m, y_m, z_m` and
//! `x_des_m, y_des_m, z_des_m` (flange position actual and desired, base frame);
//! then, for a run that records energy (the open-loop laws by default, any law with
//! `output.energy = true`), `kinetic_J, potential_J, energy_J` (the plant's mechanical energy
//! T = ½q̇ᵀMq̇, V and E = T + V). Non-finite values are written as `NaN`.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use controllers::DOF;

use crate::SimError;
use crate::simulate::{Sample, SampleSink};

/// The header line (without newline); `s_unit` is the unit suffix of the sliding variable
/// (`rad_s`, `rad` or `none`), `energy` adds the three energy columns.
pub fn csv_header(s_unit: &str, energy: bool) -> String {
    let mut cols = vec!["t_s".to_string()];
    for (name, unit) in [
        ("q", "rad"),
        ("q_des", "rad"),
        ("qd", "rad_s"),
        ("qd_des", "rad_s"),
        ("e", "rad"),
        ("ed", "rad_s"),
        ("tau", "Nm"),
        ("tau_cmd", "Nm"),
        ("s", s_unit),
        ("k1", "rad_s2"),
    ] {
        for i in 1..=DOF {
            cols.push(format!("{name}_{i}_{unit}"));
        }
    }
    for c in ["x_m", "y_m", "z_m", "x_des_m", "y_des_m", "z_des_m"] {
        cols.push(c.to_string());
    }
    if energy {
        for c in ["kinetic_J", "potential_J", "energy_J"] {
            cols.push(c.to_string());
        }
    }
    cols.join(",")
}

/// A CSV sink that writes every `every`-th sample.
#[derive(Debug)]
pub struct CsvWriter {
    out: BufWriter<File>,
    path: PathBuf,
    every: u64,
    energy: bool,
    seen: u64,
    rows: u64,
    line: String,
}

/// Appends `,v` in the shortest round-trip form (`zmij`, e.g. `0.25`, `1.5e-7`), `0` for ±0
/// and `NaN` for any non-finite value.
#[inline]
fn push_num(line: &mut String, v: f64) {
    line.push(',');
    if v == 0.0 {
        line.push('0');
    } else if !v.is_finite() {
        line.push_str("NaN");
    } else {
        line.push_str(zmij::Buffer::new().format_finite(v));
    }
}

impl CsvWriter {
    /// Creates (truncates) `path` and writes the header (`s_unit`, `energy`: see
    /// [`csv_header`]).
    ///
    /// # Errors
    /// [`SimError::Write`] if the file cannot be created.
    pub fn create(path: &Path, every: u64, s_unit: &str, energy: bool) -> Result<Self, SimError> {
        let err = |source| SimError::Write {
            path: path.to_path_buf(),
            source,
        };
        let file = File::create(path).map_err(err)?;
        let mut out = BufWriter::with_capacity(1 << 16, file);
        writeln!(out, "{}", csv_header(s_unit, energy)).map_err(err)?;
        Ok(Self {
            out,
            path: path.to_path_buf(),
            every: every.max(1),
            energy,
            seen: 0,
            rows: 0,
            line: String::with_capacity(1024),
        })
    }

    /// Rows written so far.
    pub fn rows(&self) -> u64 {
        self.rows
    }

    /// Flushes buffered rows to disk.
    ///
    /// # Errors
    /// [`SimError::Write`].
    pub fn flush(&mut self) -> Result<(), SimError> {
        self.out.flush().map_err(|source| SimError::Write {
            path: self.path.clone(),
            source,
        })
    }
}

impl SampleSink for CsvWriter {
    fn record(&mut self, s: &Sample) -> Result<(), SimError> {
        let k = self.seen;
        self.seen += 1;
        if !k.is_multiple_of(self.every) {
            return Ok(());
        }
        let line = &mut self.line;
        line.clear();
        line.push_str(zmij::Buffer::new().format(s.t));
        let e = s.error();
        let ed = s.error_rate();
        for block in [
            &s.q,
            &s.reference.q,
            &s.qd,
            &s.reference.qd,
            &e,
            &ed,
            &s.tau,
            &s.tau_command,
            &s.signals.s,
            &s.signals.k1,
        ] {
            for v in block {
                push_num(line, *v);
            }
        }
        for v in s.flange.iter().chain(&s.flange_desired) {
            push_num(line, *v);
        }
        if self.energy {
            let energy = s
                .energy
                .map_or([f64::NAN; 3], |e| [e.kinetic, e.potential, e.total()]);
            for v in energy {
                push_num(line, v);
            }
        }
        line.push('\n');
        self.rows += 1;
        self.out
            .write_all(line.as_bytes())
            .map_err(|source| SimError::Write {
                path: self.path.clone(),
                source,
            })
    }
}

impl Drop for CsvWriter {
    fn drop(&mut self) {
        let _ = self.out.flush();
    }
}
