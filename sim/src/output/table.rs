//! The metrics table printed by `sim run` / `sim compare` (plain text, one row per controller;
//! per-joint metrics reduced to the worst joint, efforts and chattering summed over joints).

use crate::simulate::RunResult;

fn worst(v: &[f64]) -> f64 {
    v.iter().fold(
        0.0_f64,
        |m, x| if x.is_nan() { f64::NAN } else { m.max(*x) },
    )
}

/// Formats a number compactly: 3 significant digits, scientific outside [1e-2, 1e5).
pub fn fmt_num(v: f64) -> String {
    if v.is_nan() {
        "NaN".into()
    } else if v == 0.0 {
        "0".into()
    } else if (1e-2..1e5).contains(&v.abs()) {
        let digits = (2 - v.abs().log10().floor() as i32).max(0) as usize;
        format!("{v:.digits$}")
    } else {
        format!("{v:.2e}")
    }
}

/// The worst-joint settle time for band index `b`: `None` if a joint never settles.
pub fn worst_settle(r: &RunResult, b: usize) -> Option<f64> {
    let st = r.metrics.settle_times.get(b)?;
    st.time.iter().try_fold(0.0_f64, |m, t| t.map(|t| m.max(t)))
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
        head.push(format!("t_{} (s)", fmt_num(*b)));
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
                fmt_num(worst(&m.rms_error)),
                fmt_num(worst(&m.max_error)),
                fmt_num(worst(&m.rms_error_hold)),
                fmt_num(m.cartesian_rms_mm),
            ];
            for b in 0..bands.len() {
                row.push(worst_settle(r, b).map_or_else(|| "never".into(), fmt_num));
            }
            let ratio: Vec<f64> = m
                .peak_torque
                .iter()
                .zip(&m.effort_limit)
                .map(|(p, l)| p / l)
                .collect();
            row.extend([
                fmt_num(m.effort_total),
                fmt_num(m.feedback_effort_total),
                fmt_num(m.chattering_index),
                fmt_num(m.hf_total),
                fmt_num(worst(&ratio)),
                fmt_num(r.facts.real_time_factor),
                match &r.stop {
                    None if r.facts.saturation_engaged => "ok (saturated)".into(),
                    None => "ok".into(),
                    Some(s) => match s {
                        crate::simulate::StopReason::IntegratorFailed { t, .. } => {
                            format!("step collapse @{t:.3}s")
                        }
                        crate::simulate::StopReason::NonFinite { t, joint }
                        | crate::simulate::StopReason::VelocityLimit { t, joint, .. } => {
                            format!("diverged j{joint} @{t:.3}s")
                        }
                    },
                },
            ]);
            row
        })
        .collect();
    (head, rows)
}

/// A fixed-width text table of the runs (worst joint for per-joint metrics; TV and HF summed
/// over joints).
pub fn metrics_table(results: &[RunResult]) -> String {
    let (head, rows) = table_cells(results);
    let mut width: Vec<usize> = head.iter().map(|h| h.chars().count()).collect();
    for r in &rows {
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
    let mut out = line(&head);
    out.push('|');
    for w in &width {
        out.push_str(&"-".repeat(w + 2));
        out.push('|');
    }
    out.push('\n');
    for r in &rows {
        out.push_str(&line(r));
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
    }
}
