//! The metrics tables printed by `sim run` / `sim compare` and written to `metrics.md` and the
//! report: a summary row per controller (per-joint metrics reduced to the worst joint, which is
//! named; efforts and chattering summed over joints), per-joint tables of every metric, and
//! notes saying why a cell is missing (`—`). A missing value is never printed as 0.

use crate::metrics::Metrics;
use crate::simulate::{RunResult, StopReason};

/// The mark of a metric that was not computed.
pub const MISSING: &str = "—";

/// Formats a number compactly: 3 significant digits, scientific outside [1e-2, 1e5).
pub fn fmt_num(v: f64) -> String {
    if v.is_nan() {
        "NaN".into()
    } else if v == 0.0 {
        "0".into()
    } else if !v.is_finite() {
        if v > 0.0 { "inf".into() } else { "-inf".into() }
    } else if (1e-2..1e5).contains(&v.abs()) {
        let digits = (2 - v.abs().log10().floor() as i32).max(0) as usize;
        format!("{v:.digits$}")
    } else {
        format!("{v:.2e}")
    }
}

fn fmt_opt(v: Option<f64>) -> String {
    v.map_or_else(|| MISSING.to_string(), fmt_num)
}

/// The worst (largest) joint of a per-joint vector: `(value, 1-based joint)`; NaN wins.
pub fn worst_joint(v: &[f64]) -> Option<(f64, usize)> {
    let mut best: Option<(f64, usize)> = None;
    for (i, &x) in v.iter().enumerate() {
        match best {
            _ if x.is_nan() => return Some((x, i + 1)),
            Some((b, _)) if b >= x => {}
            _ => best = Some((x, i + 1)),
        }
    }
    best
}

fn worst_cell(v: Option<&[f64]>) -> String {
    match v.and_then(worst_joint) {
        None => MISSING.to_string(),
        Some((x, j)) => format!("{} (j{j})", fmt_num(x)),
    }
}

/// The worst-joint settle time for band index `b` and its joint: `None` if a joint never
/// settles (or the run stopped early).
pub fn worst_settle(r: &RunResult, b: usize) -> Option<(f64, usize)> {
    let st = r.metrics.settle_times.get(b)?;
    let times: Option<Vec<f64>> = st.time.iter().copied().collect();
    worst_joint(&times?)
}

/// The run's status cell.
pub fn status_cell(r: &RunResult) -> String {
    match &r.stop {
        None if r.facts.saturation_engaged => "ok (saturated)".into(),
        None => "ok".into(),
        Some(StopReason::IntegratorFailed { t, .. }) => format!("step collapse @{t:.3}s"),
        Some(StopReason::NonFinite { t, joint } | StopReason::VelocityLimit { t, joint, .. }) => {
            format!("diverged j{joint} @{t:.3}s")
        }
        Some(StopReason::Interrupted { t }) => format!("interrupted @{t:.3}s"),
    }
}

fn band_label(b: f64) -> String {
    format!("t_{} (s)", fmt_num(b))
}

/// The column names and one row of cells per run (shared by the text and HTML tables).
pub fn table_cells(results: &[RunResult]) -> (Vec<String>, Vec<Vec<String>>) {
    let bands: Vec<f64> = results
        .first()
        .map(|r| r.metrics.settle_times.iter().map(|s| s.band).collect())
        .unwrap_or_default();
    let mut head = vec![
        "controller".to_string(),
        "RMS e (rad)".into(),
        "max abs e (rad)".into(),
        "RMS e hold (rad)".into(),
        "flange RMS (mm)".into(),
    ];
    for b in &bands {
        head.push(band_label(*b));
    }
    head.extend([
        "effort (N²m²s)".to_string(),
        "feedback effort".into(),
        "TV (N·m/s)".into(),
        "HF RMS (N·m)".into(),
        "peak τ/limit".into(),
        "real-time ×".into(),
        "status".into(),
    ]);
    let rows = results
        .iter()
        .map(|r| {
            let m = &r.metrics;
            let mut row = vec![
                r.label.clone(),
                worst_cell(m.rms_error.as_ref().map(|v| &v[..])),
                worst_cell(m.max_error.as_ref().map(|v| &v[..])),
                worst_cell(m.rms_error_hold.as_ref().map(|v| &v[..])),
                fmt_opt(m.cartesian_rms_mm),
            ];
            for b in 0..bands.len() {
                // All joints at 0 (never left the band) needs no joint name.
                row.push(worst_settle(r, b).map_or_else(
                    || MISSING.into(),
                    |(t, j)| {
                        if t == 0.0 {
                            "0".into()
                        } else {
                            format!("{} (j{j})", fmt_num(t))
                        }
                    },
                ));
            }
            let ratio: Option<Vec<f64>> = m
                .peak_torque
                .map(|p| p.iter().zip(&m.effort_limit).map(|(p, l)| p / l).collect());
            row.extend([
                fmt_opt(m.effort_total),
                fmt_opt(m.feedback_effort_total),
                fmt_opt(m.chattering_index),
                fmt_opt(m.hf_total),
                worst_cell(ratio.as_deref()),
                // A run that never advanced has no real-time factor.
                if r.facts.simulated_time_s > 0.0 {
                    fmt_num(r.facts.real_time_factor)
                } else {
                    MISSING.to_string()
                },
                status_cell(r),
            ]);
            row
        })
        .collect();
    (head, rows)
}

/// Why cells are missing: one line per run and reason (grouped), for the notes under a table.
pub fn missing_notes(results: &[RunResult]) -> Vec<String> {
    let mut out = Vec::new();
    for r in results {
        let mut by_reason: Vec<(String, Vec<String>)> = Vec::new();
        for (key, why) in &r.metrics.missing {
            match by_reason.iter_mut().find(|(w, _)| w == why) {
                Some((_, keys)) => keys.push(key.clone()),
                None => by_reason.push((why.clone(), vec![key.clone()])),
            }
        }
        for (why, keys) in by_reason {
            out.push(format!("{}: {} — {why}", r.label, keys.join(", ")));
        }
    }
    out
}

/// One per-joint table: a title and rows `controller | joint 1 … joint 6`.
#[derive(Clone, Debug, PartialEq)]
pub struct JointTable {
    /// Metric and unit.
    pub title: String,
    /// One row per run: label, then six cells.
    pub rows: Vec<Vec<String>>,
}

fn joint_row(label: &str, v: Option<[f64; 6]>) -> Vec<String> {
    let mut row = vec![label.to_string()];
    match v {
        None => row.extend(std::iter::repeat_n(MISSING.to_string(), 6)),
        Some(v) => row.extend(v.iter().map(|x| fmt_num(*x))),
    }
    row
}

fn joint_row_opt(label: &str, v: &[Option<f64>; 6]) -> Vec<String> {
    let mut row = vec![label.to_string()];
    row.extend(v.iter().map(|x| fmt_opt(*x)));
    row
}

/// Every per-joint metric as its own table (rows: controllers; columns: joints 1–6).
pub fn joint_tables(results: &[RunResult]) -> Vec<JointTable> {
    let mut tables = Vec::new();
    let mut simple = |title: &str, get: &dyn Fn(&Metrics) -> Option<[f64; 6]>| {
        tables.push(JointTable {
            title: title.to_string(),
            rows: results
                .iter()
                .map(|r| joint_row(&r.label, get(&r.metrics)))
                .collect(),
        });
    };
    simple("RMS error e (rad)", &|m| m.rms_error);
    simple("max |e| (rad)", &|m| m.max_error);
    simple("RMS error over the hold window (rad)", &|m| {
        m.rms_error_hold
    });
    simple("torque total variation TV (N·m/s)", &|m| m.torque_tv);
    simple("high-frequency torque RMS HF (N·m)", &|m| m.torque_hf_rms);
    simple("peak |τ| (N·m)", &|m| m.peak_torque);
    simple("effort ∫τ² dt (N²·m²·s)", &|m| m.effort);
    simple(
        "feedback effort ∫(τ − τ_ff)² dt (N²·m²·s)",
        &|m| m.feedback_effort,
    );
    simple("mean switching gain k1 (rad/s²)", &|m| m.mean_k1);
    let bands: Vec<f64> = results
        .first()
        .map(|r| r.metrics.settle_times.iter().map(|s| s.band).collect())
        .unwrap_or_default();
    for (b, band) in bands.iter().enumerate() {
        tables.push(JointTable {
            title: format!("t_ε for ε = {} rad (s, from t = 0)", fmt_num(*band)),
            rows: results
                .iter()
                .map(|r| {
                    let t = r.metrics.settle_times.get(b).map_or([None; 6], |s| s.time);
                    joint_row_opt(&r.label, &t)
                })
                .collect(),
        });
    }
    for (b, w) in bands.windows(2).enumerate() {
        tables.push(JointTable {
            title: format!(
                "decade step t_{} − t_{} (s): shrinking = finite-time, constant ≈ ln10/λ = exponential",
                fmt_num(w[1]),
                fmt_num(w[0])
            ),
            rows: results
                .iter()
                .map(|r| {
                    let s = r
                        .metrics
                        .decade_steps
                        .get(b)
                        .map_or([None; 6], |d| d.step);
                    joint_row_opt(&r.label, &s)
                })
                .collect(),
        });
    }
    tables.push(JointTable {
        title: "reaching band Δ (units of each law's s)".into(),
        rows: results
            .iter()
            .map(|r| joint_row_opt(&r.label, &r.metrics.reaching_band))
            .collect(),
    });
    tables.push(JointTable {
        title: "reaching time: |s| ≤ Δ from then on (s, from t = 0)".into(),
        rows: results
            .iter()
            .map(|r| joint_row_opt(&r.label, &r.metrics.reaching_time))
            .collect(),
    });
    tables
}

fn text_table(head: &[String], rows: &[Vec<String>]) -> String {
    let mut width: Vec<usize> = head.iter().map(|h| h.chars().count()).collect();
    for r in rows {
        for (w, c) in width.iter_mut().zip(r) {
            *w = (*w).max(c.chars().count());
        }
    }
    let line = |cells: &[String]| {
        let mut s = String::from("|");
        for (c, w) in cells.iter().zip(&width) {
            let pad = w - c.chars().count();
            s.push(' ');
            s.push_str(c);
            s.push_str(&" ".repeat(pad));
            s.push_str(" |");
        }
        s.push('\n');
        s
    };
    let mut out = line(head);
    out.push('|');
    for w in &width {
        out.push_str(&"-".repeat(w + 2));
        out.push('|');
    }
    out.push('\n');
    for r in rows {
        out.push_str(&line(r));
    }
    out
}

/// One line per run that recorded the plant's energy: E(0), the largest |E − E(0)| and that
/// drift relative to the largest kinetic energy of the run (the conservation check of a
/// frictionless zero-torque fall).
pub fn energy_lines(results: &[RunResult]) -> Vec<String> {
    results
        .iter()
        .filter_map(|r| {
            let e = r.energy?;
            let relative = e.relative().map_or_else(
                || format!("the arm held still: max T = {:.1e} J", e.max_kinetic),
                |x| {
                    format!(
                        "{x:.2e} of the largest kinetic energy {:.4} J",
                        e.max_kinetic
                    )
                },
            );
            Some(format!(
                "{}: E(0) = {:.6} J, max |E − E(0)| = {:.3e} J ({relative})",
                r.label, e.initial, e.max_abs_change
            ))
        })
        .collect()
}

/// The summary table of the runs as fixed-width markdown (worst joint named for per-joint
/// metrics; TV and HF summed over joints), followed by the energy lines of the runs that
/// recorded energy and the notes on missing cells.
pub fn metrics_table(results: &[RunResult]) -> String {
    let (head, rows) = table_cells(results);
    let mut out = text_table(&head, &rows);
    let energy = energy_lines(results);
    if !energy.is_empty() {
        out.push_str("\nMechanical energy E = T + V of the plant:\n");
        for line in energy {
            out.push_str("* ");
            out.push_str(&line);
            out.push('\n');
        }
    }
    let notes = missing_notes(results);
    if !notes.is_empty() {
        out.push_str("\nMissing (—):\n");
        for n in notes {
            out.push_str("* ");
            out.push_str(&n);
            out.push('\n');
        }
    }
    out
}

/// `metrics.md`: the summary table, then every per-joint table.
pub fn metrics_markdown(results: &[RunResult]) -> String {
    let mut out = String::from(
        "# Metrics\n\nWorst joint in brackets (jN) for per-joint metrics; effort, TV and HF \
         summed over joints; t_ε measured from t = 0 (docs/metrics.md).\n\n",
    );
    out.push_str(&metrics_table(results));
    out.push_str("\n## Per joint\n");
    let head: Vec<String> = std::iter::once("controller".to_string())
        .chain((1..=6).map(|j| format!("joint {j}")))
        .collect();
    for t in joint_tables(results) {
        out.push_str(&format!("\n### {}\n\n", t.title));
        out.push_str(&text_table(&head, &t.rows));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_are_compact() {
        assert_eq!(fmt_num(0.0), "0");
        assert_eq!(fmt_num(1.23456), "1.23");
        assert_eq!(fmt_num(123.456), "123");
        assert_eq!(fmt_num(1.5e-5), "1.50e-5");
        assert_eq!(fmt_num(0.0123), "0.0123");
        assert_eq!(fmt_opt(None), MISSING);
    }

    #[test]
    fn the_worst_joint_is_named() {
        assert_eq!(worst_joint(&[1.0, 3.0, 2.0]), Some((3.0, 2)));
        assert_eq!(worst_cell(Some(&[1e-4, 5e-4, 2e-4])), "5.00e-4 (j2)");
        assert_eq!(worst_cell(None), MISSING);
        let nan = worst_joint(&[1.0, f64::NAN]).unwrap();
        assert!(nan.0.is_nan() && nan.1 == 2);
    }
}
