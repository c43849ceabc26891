//! The metric columns of `runs.csv`: every metric of a single run's summary, per joint and
//! aggregated, flattened to named numbers with units (a missing metric is an empty cell).

use controllers::DOF;

use crate::metrics::Metrics;

/// How a per-joint metric is aggregated over the six joints.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Aggregate {
    /// The worst joint (largest value), as the single-run table reports it.
    Max,
    /// The sum over joints, as the single-run summary's totals.
    Sum,
    /// None (the metric has no aggregate of its own, or a total is a separate metric).
    None,
}

/// One per-joint metric: its column stem, unit suffix and aggregate.
struct JointMetric {
    stem: &'static str,
    unit: &'static str,
    aggregate: Aggregate,
    get: fn(&Metrics) -> Option<[f64; DOF]>,
}

fn opt_u64(v: [u64; DOF]) -> Option<[f64; DOF]> {
    Some(v.map(|x| x as f64))
}

const JOINT_METRICS: &[JointMetric] = &[
    JointMetric {
        stem: "rms_error",
        unit: "rad",
        aggregate: Aggregate::Max,
        get: |m| m.rms_error,
    },
    JointMetric {
        stem: "rms_error_hold",
        unit: "rad",
        aggregate: Aggregate::Max,
        get: |m| m.rms_error_hold,
    },
    JointMetric {
        stem: "max_error",
        unit: "rad",
        aggregate: Aggregate::Max,
        get: |m| m.max_error,
    },
    JointMetric {
        stem: "reaching_time",
        unit: "s",
        aggregate: Aggregate::Max,
        get: |m| all_or_none(m.reaching_time),
    },
    JointMetric {
        stem: "effort",
        unit: "n2m2s",
        aggregate: Aggregate::None,
        get: |m| m.effort,
    },
    JointMetric {
        stem: "feedback_effort",
        unit: "n2m2s",
        aggregate: Aggregate::None,
        get: |m| m.feedback_effort,
    },
    JointMetric {
        stem: "torque_tv",
        unit: "nm_per_s",
        aggregate: Aggregate::None,
        get: |m| m.torque_tv,
    },
    JointMetric {
        stem: "torque_hf_rms",
        unit: "nm",
        aggregate: Aggregate::None,
        get: |m| m.torque_hf_rms,
    },
    JointMetric {
        stem: "peak_torque",
        unit: "nm",
        aggregate: Aggregate::Max,
        get: |m| m.peak_torque,
    },
    JointMetric {
        stem: "peak_torque_step",
        unit: "nm",
        aggregate: Aggregate::Max,
        get: |m| m.peak_torque_step,
    },
    JointMetric {
        stem: "samples_over_limit",
        unit: "count",
        aggregate: Aggregate::Sum,
        get: |m| opt_u64(m.samples_over_limit),
    },
    JointMetric {
        stem: "mean_k1",
        unit: "rad_per_s2",
        aggregate: Aggregate::None,
        get: |m| m.mean_k1,
    },
];

/// A per-joint array whose entries are all present, else `None` (a joint that never reached its
/// band makes the worst-joint time missing, not the best of the others).
fn all_or_none(v: [Option<f64>; DOF]) -> Option<[f64; DOF]> {
    if v.iter().all(Option::is_some) {
        Some(v.map(|x| x.unwrap_or(f64::NAN)))
    } else {
        None
    }
}

/// Reads one scalar metric of a run.
type ScalarGetter = fn(&Metrics) -> Option<f64>;

/// Scalar metrics: column name and getter.
const SCALAR_METRICS: &[(&str, ScalarGetter)] = &[
    ("cartesian_rms_mm", |m| m.cartesian_rms_mm),
    ("cartesian_max_mm", |m| m.cartesian_max_mm),
    ("effort_total_n2m2s", |m| m.effort_total),
    ("feedback_effort_total_n2m2s", |m| m.feedback_effort_total),
    ("chattering_index_nm_per_s", |m| m.chattering_index),
    ("hf_total_nm", |m| m.hf_total),
    ("saturated_samples_count", |m| {
        Some(m.saturated_samples as f64)
    }),
];

/// The headline (aggregated) metrics that the summary compares in pairs and the figures draw:
/// `(column, label for tables and axes)`.
pub const HEADLINE_METRICS: &[(&str, &str)] = &[
    ("rms_error_max_rad", "RMS joint error, worst joint (rad)"),
    ("max_error_max_rad", "max |e|, worst joint (rad)"),
    (
        "rms_error_hold_max_rad",
        "RMS error in the hold, worst joint (rad)",
    ),
    ("cartesian_rms_mm", "flange RMS error (mm)"),
    ("settle_1e-3_max_s", "t(1e-3 rad), worst joint (s)"),
    ("chattering_index_nm_per_s", "chattering index Σ TV (N·m/s)"),
    ("hf_total_nm", "HF torque Σ RMS (N·m)"),
    ("effort_total_n2m2s", "effort Σ ∫τ² (N²·m²·s)"),
    ("peak_torque_max_nm", "peak |τ|, worst joint (N·m)"),
];

/// The metric column names for runs with the bands `bands` (rad) of `t_ε`, in CSV order:
/// per-joint columns `STEM_jN_UNIT`, then the aggregate `STEM_max_UNIT` or `STEM_total_UNIT`,
/// then the scalars, then `settle_EPS_jN_s` and `settle_EPS_max_s` per band.
pub fn metric_columns(bands: &[f64]) -> Vec<String> {
    let mut out = Vec::new();
    for m in JOINT_METRICS {
        for j in 1..=DOF {
            out.push(format!("{}_j{j}_{}", m.stem, m.unit));
        }
        match m.aggregate {
            Aggregate::Max => out.push(format!("{}_max_{}", m.stem, m.unit)),
            Aggregate::Sum => out.push(format!("{}_total_{}", m.stem, m.unit)),
            Aggregate::None => {}
        }
    }
    out.extend(SCALAR_METRICS.iter().map(|(name, _)| name.to_string()));
    for &band in bands {
        let eps = band_name(band);
        for j in 1..=DOF {
            out.push(format!("settle_{eps}_j{j}_s"));
        }
        out.push(format!("settle_{eps}_max_s"));
    }
    out
}

/// A band as it appears in column names: `1e-3` for 0.001.
pub fn band_name(band: f64) -> String {
    let s = format!("{band:e}");
    s.replace("e-0", "e-")
}

/// The values of [`metric_columns`] for one run's metrics, in the same order (`None` = missing).
pub fn metric_values(m: &Metrics, bands: &[f64]) -> Vec<Option<f64>> {
    let mut out = Vec::new();
    for jm in JOINT_METRICS {
        let v = (jm.get)(m);
        for j in 0..DOF {
            out.push(v.map(|v| v[j]));
        }
        match jm.aggregate {
            Aggregate::Max => out.push(v.map(|v| v.iter().copied().fold(f64::MIN, f64::max))),
            Aggregate::Sum => out.push(v.map(|v| v.iter().sum())),
            Aggregate::None => {}
        }
    }
    out.extend(SCALAR_METRICS.iter().map(|(_, get)| get(m)));
    for &band in bands {
        let times = m
            .settle_times
            .iter()
            .find(|s| s.band == band)
            .map(|s| s.time)
            .unwrap_or([None; DOF]);
        out.extend(times.iter().copied());
        out.push(all_or_none(times).map(|v| v.iter().copied().fold(f64::MIN, f64::max)));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn columns_and_values_line_up_and_headlines_exist() {
        let bands = [1e-2, 1e-3];
        let cols = metric_columns(&bands);
        let cfg = crate::metrics::MetricsConfig {
            sample_period: 1e-3,
            window_start: 0.0,
            hold_start: 0.5,
            duration: 1.0,
            bands: bands.to_vec(),
            reaching_band: std::array::from_fn(|_| Ok(1e-3)),
            effort_limit: [1.0; DOF],
            has_switching_gain: true,
        };
        let m = crate::metrics::MetricsAccumulator::new(cfg).finish(None);
        assert_eq!(metric_values(&m, &bands).len(), cols.len());
        for (h, _) in HEADLINE_METRICS {
            assert!(cols.iter().any(|c| c == h), "{h} is not a column");
        }
        let mut sorted = cols.clone();
        sorted.sort();
        sorted.dedup();
        assert_eq!(sorted.len(), cols.len(), "duplicate column names");
        assert_eq!(band_name(1e-3), "1e-3");
        assert_eq!(band_name(1e-2), "1e-2");
    }
}
