//! Tracking, effort and chattering metrics (docs/metrics.md), accumulated sample by sample
//! (bounded memory: only a 20 ms ring buffer is kept), so hour-long runs cost no more memory
//! than short ones.
//!
//! All signals are sampled at the controller rate f_c. The metric window is `W = [t_a, t_end]`
//! (`t_a` = `window-start`). Per joint i:
//!
//! * RMS error `sqrt(mean_W e_i²)` (rad), also over the hold window `[T_move, t_end]`; max |e_i|.
//! * Cartesian error ‖p_d − p‖ of the flange (FK), RMS and max (mm).
//! * `t_ε,i`: the earliest time, measured from the start of the run (t = 0, never clamped to
//!   `t_a`), after which |e_i| ≤ ε until t_end, for each band ε (s); and the successive
//!   differences of these decade times (finite-time convergence: they shrink; exponential:
//!   they stay ≈ ln 10/λ).
//! * Effort `E_i = ∫_W τ_i² dt` (N²·m²·s, exact for a ZOH torque) and the feedback-only effort
//!   `∫_W (τ_i − τ_ff,i)² dt` with `τ_ff = M̂(q_d)q̈_d + ĥ(q_d, q̇_d)`.
//! * Chattering: total variation per second `TV_i = Σ_k |τ_i[k] − τ_i[k−1]| / |W|` (N·m/s) and
//!   high-frequency RMS `HF_i = RMS_W(τ_i − MA₂₀(τ_i))` (N·m), MA₂₀ a centred moving average
//!   over `2m+1` samples, `m = round(0.01 s · f_c)` (only samples with a full window count).
//! * Peak |τ_i| against the effort limit, samples whose command exceeded it, peak |Δτ_i|.
//! * Reaching: the time (from t = 0) after which |s_i| stays within the law's band Δ_i.
//!
//! Torque metrics count only torques that were applied to the plant: the sample at t_end is
//! recorded but its command never acts, so it enters neither effort, TV, HF nor the peaks.
//! A metric that could not be computed is `None` (JSON `null`, printed `—`) and
//! [`Metrics::missing`] says why; it is never reported as 0.

use std::collections::BTreeMap;

use controllers::DOF;
use serde::Serialize;

mod lanes;
pub use lanes::{LaneMetricSample, LaneMetrics};

/// Static parameters of the metric accumulator.
#[derive(Clone, Debug, PartialEq)]
pub struct MetricsConfig {
    /// Controller sample period T = 1/f_c (s).
    pub sample_period: f64,
    /// Start of the metric window t_a (s).
    pub window_start: f64,
    /// Start of the hold window, T_move (s).
    pub hold_start: f64,
    /// End of the run as configured, t_end (s).
    pub duration: f64,
    /// Error bands ε (rad) for `t_ε`, largest first.
    pub bands: Vec<f64>,
    /// Band Δ_i on |s_i| for the reaching time (units of the law's s), or why there is none.
    pub reaching_band: [Result<f64, String>; DOF],
    /// Joint effort limits τ_max (N·m).
    pub effort_limit: [f64; DOF],
    /// Whether the law has a switching gain k1 (computed torque has none).
    pub has_switching_gain: bool,
}

/// One controller-rate sample as the metrics see it.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MetricSample {
    /// Time (s).
    pub t: f64,
    /// Joint error e = q_d − q (rad), true state (not the measured one).
    pub e: [f64; DOF],
    /// Torque applied to the plant over [t, t + T) (N·m), after saturation.
    pub tau: [f64; DOF],
    /// Torque commanded by the controller (N·m), before saturation.
    pub tau_command: [f64; DOF],
    /// Feed-forward torque of the reference τ_ff (N·m).
    pub tau_ff: [f64; DOF],
    /// Sliding variable s.
    pub s: [f64; DOF],
    /// Switching gain k1 in effect (rad/s²).
    pub k1: [f64; DOF],
    /// Flange position error ‖p_d − p‖ (m).
    pub cartesian_error: f64,
    /// Whether saturation clipped the command at this sample.
    pub saturated: bool,
    /// Whether this torque acts on the plant (false for the last sample at t_end).
    pub applied: bool,
}

/// Time after which a condition holds to the end, tracked online.
#[derive(Clone, Copy, Debug)]
struct SettleTracker {
    /// Time of the first sample after the last violation; `None` while outside.
    since: Option<f64>,
}

impl SettleTracker {
    const START: Self = Self { since: None };
    #[inline]
    fn update(&mut self, inside: bool, t: f64) {
        if !inside {
            self.since = None;
        } else if self.since.is_none() {
            self.since = Some(t);
        }
    }
}

/// Online accumulator of the metrics.
#[derive(Clone, Debug)]
pub struct MetricsAccumulator {
    cfg: MetricsConfig,
    n: u64,
    sum_e2: [f64; DOF],
    max_e: [f64; DOF],
    n_hold: u64,
    sum_e2_hold: [f64; DOF],
    sum_cart2: f64,
    max_cart: f64,
    settle: Vec<[SettleTracker; DOF]>,
    reach: [SettleTracker; DOF],
    n_applied: u64,
    effort: [f64; DOF],
    effort_fb: [f64; DOF],
    tv: [f64; DOF],
    peak_dtau: [f64; DOF],
    prev_tau: Option<[f64; DOF]>,
    peak_tau: [f64; DOF],
    over_limit: [u64; DOF],
    saturated_samples: u64,
    sum_k1: [f64; DOF],
    // Centred moving average: ring of the last 2m+1 applied torques with running sums.
    half: usize,
    ring: Vec<[f64; DOF]>,
    ring_pos: usize,
    ring_len: usize,
    ring_sum: [f64; DOF],
    hf_sum2: [f64; DOF],
    hf_n: u64,
    t_first: Option<f64>,
    t_last: f64,
    t_last_applied: Option<f64>,
    t_seen: Option<f64>,
}

/// `t_ε` of every joint for one band ε.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SettleTimes {
    /// The band ε (rad).
    pub band: f64,
    /// Earliest time from t = 0 (s) after which |e_i| ≤ ε to the end; `None` if never (or the
    /// run stopped early).
    pub time: [Option<f64>; DOF],
}

/// Successive difference of two decade times, `t(ε_to) − t(ε_from)`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct DecadeStep {
    /// The larger band (rad).
    pub from_band: f64,
    /// The smaller band (rad).
    pub to_band: f64,
    /// Per joint (s); `None` where either time is missing.
    pub step: [Option<f64>; DOF],
}

/// Metrics of one run, as written to `summary.json`. `None` = not computed; see `missing`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Metrics {
    /// Window start t_a and the last sample time in it (s).
    pub window: [f64; 2],
    /// Number of controller samples in W.
    pub samples: u64,
    /// Whether the run covered the whole window (it did not stop early).
    pub complete: bool,
    /// RMS joint error over W (rad).
    pub rms_error: Option<[f64; DOF]>,
    /// RMS joint error over the hold window [T_move, t_end] (rad).
    pub rms_error_hold: Option<[f64; DOF]>,
    /// Max |e_i| over W (rad).
    pub max_error: Option<[f64; DOF]>,
    /// Flange position error, RMS over W (mm).
    pub cartesian_rms_mm: Option<f64>,
    /// Flange position error, max over W (mm).
    pub cartesian_max_mm: Option<f64>,
    /// `t_ε` per band (from t = 0).
    pub settle_times: Vec<SettleTimes>,
    /// Successive differences of the decade times.
    pub decade_steps: Vec<DecadeStep>,
    /// Reaching time per joint (s, from t = 0): after it |s_i| ≤ Δ_i; `None` if never or no band.
    pub reaching_time: [Option<f64>; DOF],
    /// The band Δ_i used (units of the law's s); `None` where the law has none.
    pub reaching_band: [Option<f64>; DOF],
    /// Effort ∫τ_i² dt over W (N²·m²·s).
    pub effort: Option<[f64; DOF]>,
    /// Total effort Σ_i E_i (N²·m²·s).
    pub effort_total: Option<f64>,
    /// Feedback-only effort ∫(τ_i − τ_ff,i)² dt over W (N²·m²·s).
    pub feedback_effort: Option<[f64; DOF]>,
    /// Total feedback-only effort (N²·m²·s).
    pub feedback_effort_total: Option<f64>,
    /// Torque total variation per second (N·m/s).
    pub torque_tv: Option<[f64; DOF]>,
    /// High-frequency torque RMS, τ minus its centred 20 ms moving average (N·m).
    pub torque_hf_rms: Option<[f64; DOF]>,
    /// Chattering index: Σ_i TV_i (N·m/s), the scalar used to rank controllers.
    pub chattering_index: Option<f64>,
    /// Σ_i HF_i (N·m).
    pub hf_total: Option<f64>,
    /// Peak |τ_i| applied (N·m).
    pub peak_torque: Option<[f64; DOF]>,
    /// Effort limits τ_max (N·m).
    pub effort_limit: [f64; DOF],
    /// Samples whose commanded |τ_i| exceeded τ_max,i.
    pub samples_over_limit: [u64; DOF],
    /// Samples in which saturation clipped at least one joint.
    pub saturated_samples: u64,
    /// Peak |Δτ_i| between consecutive applied samples (N·m).
    pub peak_torque_step: Option<[f64; DOF]>,
    /// Time average of the switching gain k1 (rad/s²); `None` for laws without one.
    pub mean_k1: Option<[f64; DOF]>,
    /// Why a metric is `None`: metric name → reason.
    pub missing: BTreeMap<String, String>,
}

impl MetricsAccumulator {
    /// A fresh accumulator.
    pub fn new(cfg: MetricsConfig) -> Self {
        let half = (0.01 / cfg.sample_period).round().max(1.0) as usize;
        Self {
            settle: vec![[SettleTracker::START; DOF]; cfg.bands.len()],
            reach: [SettleTracker::START; DOF],
            ring: vec![[0.0; DOF]; 2 * half + 1],
            half,
            cfg,
            n: 0,
            sum_e2: [0.0; DOF],
            max_e: [0.0; DOF],
            n_hold: 0,
            sum_e2_hold: [0.0; DOF],
            sum_cart2: 0.0,
            max_cart: 0.0,
            n_applied: 0,
            effort: [0.0; DOF],
            effort_fb: [0.0; DOF],
            tv: [0.0; DOF],
            peak_dtau: [0.0; DOF],
            prev_tau: None,
            peak_tau: [0.0; DOF],
            over_limit: [0; DOF],
            saturated_samples: 0,
            sum_k1: [0.0; DOF],
            ring_pos: 0,
            ring_len: 0,
            ring_sum: [0.0; DOF],
            hf_sum2: [0.0; DOF],
            hf_n: 0,
            t_first: None,
            t_last: 0.0,
            t_last_applied: None,
            t_seen: None,
        }
    }

    /// Adds one controller sample (every sample of the run, in time order). Samples before the
    /// window start count only for `t_ε` and the reaching time.
    pub fn push(&mut self, s: &MetricSample) {
        self.t_seen = Some(s.t);
        for i in 0..DOF {
            let ae = s.e[i].abs();
            for (b, tr) in self.cfg.bands.iter().zip(self.settle.iter_mut()) {
                tr[i].update(ae <= *b, s.t);
            }
            if let Ok(band) = self.cfg.reaching_band[i] {
                self.reach[i].update(s.s[i].abs() <= band, s.t);
            }
        }
        let c = &self.cfg;
        if s.t < c.window_start - 1e-12 {
            return;
        }
        let dt = c.sample_period;
        self.t_first.get_or_insert(s.t);
        self.t_last = s.t;
        self.n += 1;
        let hold = s.t >= c.hold_start - 1e-12;
        if hold {
            self.n_hold += 1;
        }
        for i in 0..DOF {
            let e = s.e[i];
            self.sum_e2[i] += e * e;
            if hold {
                self.sum_e2_hold[i] += e * e;
            }
            let ae = e.abs();
            // NaN-safe max: a NaN error makes the max NaN (never silently ignored).
            if ae > self.max_e[i] || ae.is_nan() {
                self.max_e[i] = ae;
            }
        }
        let ce = s.cartesian_error;
        self.sum_cart2 += ce * ce;
        self.max_cart = self.max_cart.max(ce);
        if !s.applied {
            return;
        }
        self.n_applied += 1;
        self.t_last_applied = Some(s.t);
        for i in 0..DOF {
            let tau = s.tau[i];
            self.effort[i] += tau * tau * dt;
            let fb = tau - s.tau_ff[i];
            self.effort_fb[i] += fb * fb * dt;
            self.peak_tau[i] = self.peak_tau[i].max(tau.abs());
            if s.tau_command[i].abs() > c.effort_limit[i] {
                self.over_limit[i] += 1;
            }
            self.sum_k1[i] += s.k1[i];
        }
        if s.saturated {
            self.saturated_samples += 1;
        }
        if let Some(prev) = self.prev_tau {
            for i in 0..DOF {
                let d = (s.tau[i] - prev[i]).abs();
                self.tv[i] += d;
                self.peak_dtau[i] = self.peak_dtau[i].max(d);
            }
        }
        self.prev_tau = Some(s.tau);
        self.push_ring(&s.tau);
    }

    fn push_ring(&mut self, tau: &[f64; DOF]) {
        let w = self.ring.len();
        if self.ring_len == w {
            let old = self.ring[self.ring_pos];
            for i in 0..DOF {
                self.ring_sum[i] -= old[i];
            }
        } else {
            self.ring_len += 1;
        }
        self.ring[self.ring_pos] = *tau;
        for i in 0..DOF {
            self.ring_sum[i] += tau[i];
        }
        // wrap by comparison, not `%` (an integer division per sample)
        self.ring_pos += 1;
        if self.ring_pos == w {
            self.ring_pos = 0;
        }
        if self.ring_len == w {
            // The centre of the full window (w = 2·half + 1) is `half` samples behind the newest
            // one: index ring_pos − 1 − half mod w = ring_pos + half mod w.
            let mut centre = self.ring_pos + self.half;
            if centre >= w {
                centre -= w;
            }
            let centre = self.ring[centre];
            for i in 0..DOF {
                let r = centre[i] - self.ring_sum[i] / w as f64;
                self.hf_sum2[i] += r * r;
            }
            self.hf_n += 1;
        }
    }

    /// The metrics of everything pushed so far. `stopped_at` is the time a run stopped early
    /// (`None` if it reached `duration`): window metrics of a stopped run are not computed.
    pub fn finish(&self, stopped_at: Option<f64>) -> Metrics {
        let c = &self.cfg;
        let mut missing = BTreeMap::new();
        let mut miss = |key: &str, why: String| {
            missing.insert(key.to_string(), why);
        };
        let rms = |s: &[f64; DOF], n: u64| s.map(|v| (v / n as f64).sqrt());
        let window_end = c.duration;
        let complete = stopped_at.is_none();
        // A window that was not completed (or is empty) gives no window metrics.
        let window_reason = if let Some(t) = stopped_at {
            Some(format!(
                "the run stopped at t = {t:.6} s, before the end of the metric window [{}, {window_end}] s",
                c.window_start
            ))
        } else if self.n == 0 {
            Some(format!(
                "the metric window [{}, {window_end}] s holds no sample",
                c.window_start
            ))
        } else {
            None
        };
        let window_keys = [
            "rms_error",
            "max_error",
            "cartesian_rms_mm",
            "cartesian_max_mm",
            "effort",
            "feedback_effort",
            "torque_tv",
            "peak_torque",
            "peak_torque_step",
        ];
        let ok = window_reason.is_none();
        if let Some(why) = &window_reason {
            for k in window_keys {
                miss(k, why.clone());
            }
        }
        let rms_error_hold = if !ok {
            miss("rms_error_hold", window_reason.clone().unwrap_or_default());
            None
        } else if self.n_hold == 0 {
            miss(
                "rms_error_hold",
                format!(
                    "no sample in the hold window [{}, {window_end}] s",
                    c.hold_start
                ),
            );
            None
        } else {
            Some(rms(&self.sum_e2_hold, self.n_hold))
        };
        let torque_ok = ok && self.n_applied > 0;
        if ok && self.n_applied == 0 {
            for k in [
                "effort",
                "feedback_effort",
                "torque_tv",
                "peak_torque",
                "peak_torque_step",
            ] {
                miss(k, "no applied torque in the metric window".into());
            }
        }
        let hf = if !ok {
            miss("torque_hf_rms", window_reason.clone().unwrap_or_default());
            None
        } else if self.hf_n == 0 {
            miss(
                "torque_hf_rms",
                format!(
                    "fewer applied samples than the {}-sample moving-average window",
                    self.ring.len()
                ),
            );
            None
        } else {
            Some(rms(&self.hf_sum2, self.hf_n))
        };
        // TV per second over the span of applied torques, |W| = n_applied · T.
        let span = self.n_applied as f64 * c.sample_period;
        let tv = torque_ok.then(|| self.tv.map(|v| v / span));
        let settle_times: Vec<SettleTimes> = c
            .bands
            .iter()
            .zip(&self.settle)
            .map(|(b, tr)| SettleTimes {
                band: *b,
                time: if complete {
                    tr.map(|x| x.since)
                } else {
                    [None; DOF]
                },
            })
            .collect();
        for st in &settle_times {
            let key = format!("t_eps[{:e}]", st.band);
            if !complete {
                miss(&key, window_reason.clone().unwrap_or_default());
            } else if st.time.iter().any(Option::is_none) {
                let joints: Vec<String> = st
                    .time
                    .iter()
                    .enumerate()
                    .filter(|(_, t)| t.is_none())
                    .map(|(i, _)| (i + 1).to_string())
                    .collect();
                miss(
                    &key,
                    format!(
                        "joint(s) {} still outside |e| ≤ {:e} rad at the end of the run",
                        joints.join(", "),
                        st.band
                    ),
                );
            }
        }
        let decade_steps = settle_times
            .windows(2)
            .map(|w| DecadeStep {
                from_band: w[0].band,
                to_band: w[1].band,
                step: std::array::from_fn(|i| match (w[0].time[i], w[1].time[i]) {
                    (Some(a), Some(b)) => Some(b - a),
                    _ => None,
                }),
            })
            .collect();
        let reaching_band: [Option<f64>; DOF] =
            std::array::from_fn(|i| c.reaching_band[i].clone().ok());
        let reaching_time: [Option<f64>; DOF] = std::array::from_fn(|i| {
            if complete && c.reaching_band[i].is_ok() {
                self.reach[i].since
            } else {
                None
            }
        });
        for i in 0..DOF {
            let key = format!("reaching_time[{}]", i + 1);
            match &c.reaching_band[i] {
                Err(why) => miss(&key, why.clone()),
                Ok(band) if complete && reaching_time[i].is_none() => miss(
                    &key,
                    format!(
                        "|s_{}| still above its band {band:e} at the end of the run",
                        i + 1
                    ),
                ),
                Ok(_) if !complete => miss(&key, window_reason.clone().unwrap_or_default()),
                Ok(_) => {}
            }
        }
        let mean_k1 = if !c.has_switching_gain {
            miss("mean_k1", "the law has no switching gain k1".into());
            None
        } else if torque_ok {
            Some(self.sum_k1.map(|v| v / self.n_applied as f64))
        } else {
            miss(
                "mean_k1",
                window_reason
                    .clone()
                    .unwrap_or_else(|| "no applied sample".into()),
            );
            None
        };
        let effort = torque_ok.then_some(self.effort);
        let feedback_effort = torque_ok.then_some(self.effort_fb);
        Metrics {
            window: [c.window_start, self.t_last.max(c.window_start)],
            samples: self.n,
            complete,
            rms_error: ok.then(|| rms(&self.sum_e2, self.n)),
            rms_error_hold,
            max_error: ok.then_some(self.max_e),
            cartesian_rms_mm: ok.then(|| 1e3 * (self.sum_cart2 / self.n as f64).sqrt()),
            cartesian_max_mm: ok.then_some(1e3 * self.max_cart),
            settle_times,
            decade_steps,
            reaching_time,
            reaching_band,
            effort,
            effort_total: effort.map(|e| e.iter().sum()),
            feedback_effort,
            feedback_effort_total: feedback_effort.map(|e| e.iter().sum()),
            torque_tv: tv,
            torque_hf_rms: hf,
            chattering_index: tv.map(|v| v.iter().sum()),
            hf_total: hf.map(|v| v.iter().sum()),
            peak_torque: torque_ok.then_some(self.peak_tau),
            effort_limit: c.effort_limit,
            samples_over_limit: self.over_limit,
            saturated_samples: self.saturated_samples,
            peak_torque_step: torque_ok.then_some(self.peak_dtau),
            mean_k1,
            missing,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cfg() -> MetricsConfig {
        MetricsConfig {
            sample_period: 1e-3,
            window_start: 0.0,
            hold_start: 0.5,
            duration: 0.999,
            bands: vec![1e-2, 1e-3],
            reaching_band: std::array::from_fn(|_| Ok(1e-3)),
            effort_limit: [1.0; DOF],
            has_switching_gain: true,
        }
    }

    fn sample(k: usize, last: usize) -> MetricSample {
        MetricSample {
            t: k as f64 * 1e-3,
            applied: k != last,
            ..MetricSample::default()
        }
    }

    #[test]
    fn constant_torque_has_no_chattering_and_exact_effort() {
        let mut m = MetricsAccumulator::new(cfg());
        for k in 0..=1000 {
            m.push(&MetricSample {
                tau: [0.5; DOF],
                tau_command: [0.5; DOF],
                ..sample(k, 1000)
            });
        }
        let r = m.finish(None);
        assert!(r.torque_tv.unwrap().iter().all(|v| *v == 0.0));
        assert!(r.torque_hf_rms.unwrap().iter().all(|v| v.abs() < 1e-12));
        // 1000 applied samples of 1 ms: ∫0.25 dt = 0.25 exactly; the sample at t_end is not applied.
        assert!((r.effort.unwrap()[0] - 0.25).abs() < 1e-12);
        assert_eq!(r.samples_over_limit, [0; DOF]);
    }

    #[test]
    fn the_unapplied_last_sample_enters_neither_effort_nor_tv() {
        let mut m = MetricsAccumulator::new(cfg());
        for k in 0..=10 {
            let v = if k == 10 { 100.0 } else { 1.0 };
            m.push(&MetricSample {
                tau: [v; DOF],
                tau_command: [v; DOF],
                ..sample(k, 10)
            });
        }
        let r = m.finish(None);
        assert_eq!(r.torque_tv.unwrap()[0], 0.0);
        assert!((r.effort.unwrap()[0] - 10.0 * 1e-3).abs() < 1e-15);
        assert_eq!(r.peak_torque.unwrap()[0], 1.0);
        assert_eq!(r.samples_over_limit[0], 0);
    }

    #[test]
    fn alternating_torque_is_all_high_frequency() {
        let mut m = MetricsAccumulator::new(cfg());
        for k in 0..=1000 {
            let v = if k % 2 == 0 { 1.0 } else { -1.0 };
            m.push(&MetricSample {
                tau: [v; DOF],
                tau_command: [2.0 * v; DOF],
                saturated: true,
                ..sample(k, 1000)
            });
        }
        let r = m.finish(None);
        // 999 jumps of 2 N·m over 1000 applied samples (1 s).
        assert!((r.torque_tv.unwrap()[0] - 1998.0).abs() < 1e-9);
        // MA over 21 samples of ±1 is ±1/21, so the residual is 20/21 in magnitude.
        assert!((r.torque_hf_rms.unwrap()[0] - 20.0 / 21.0).abs() < 1e-12);
        assert_eq!(r.samples_over_limit[0], 1000);
        assert_eq!(r.saturated_samples, 1000);
    }

    #[test]
    fn settle_time_is_measured_from_the_run_start_not_the_window_start() {
        let mut c = cfg();
        c.window_start = 0.5;
        let mut m = MetricsAccumulator::new(c);
        for k in 0..=1000 {
            let e = if k < 300 {
                0.05
            } else if k < 400 {
                0.005
            } else {
                0.0
            };
            m.push(&MetricSample {
                e: [e; DOF],
                ..sample(k, 1000)
            });
        }
        let r = m.finish(None);
        // Both settle before the window start (0.5 s) and are still reported as 0.3 / 0.4 s.
        assert!((r.settle_times[0].time[0].unwrap() - 0.3).abs() < 1e-12);
        assert!((r.settle_times[1].time[0].unwrap() - 0.4).abs() < 1e-12);
        assert!((r.decade_steps[0].step[0].unwrap() - 0.1).abs() < 1e-12);
        assert_eq!(r.max_error.unwrap()[0], 0.0);
    }

    #[test]
    fn settle_time_is_first_sample_after_last_violation() {
        let mut m = MetricsAccumulator::new(cfg());
        for k in 0..=1000 {
            let e = if k < 300 {
                0.05
            } else if k < 600 {
                0.005
            } else {
                0.0
            };
            m.push(&MetricSample {
                e: [e; DOF],
                ..sample(k, 1000)
            });
        }
        let r = m.finish(None);
        assert!((r.settle_times[0].time[0].unwrap() - 0.3).abs() < 1e-12);
        assert!((r.settle_times[1].time[0].unwrap() - 0.6).abs() < 1e-12);
        assert!((r.max_error.unwrap()[0] - 0.05).abs() < 1e-15);
        let expected = 0.005 * (100.0_f64 / 501.0).sqrt();
        assert!((r.rms_error_hold.unwrap()[0] - expected).abs() < 1e-15);
    }

    #[test]
    fn a_stopped_run_reports_window_metrics_as_missing_with_the_reason() {
        let mut m = MetricsAccumulator::new(cfg());
        for k in 0..5 {
            m.push(&sample(k, 1000));
        }
        let r = m.finish(Some(0.004));
        assert!(r.rms_error.is_none() && r.torque_tv.is_none() && r.rms_error_hold.is_none());
        assert!(
            r.settle_times
                .iter()
                .all(|s| s.time.iter().all(Option::is_none))
        );
        assert!(r.missing["rms_error"].contains("stopped at t = 0.004"));
        assert!(!r.complete);
    }

    #[test]
    fn a_band_never_entered_and_a_law_without_k1_are_missing_not_zero() {
        let mut c = cfg();
        c.has_switching_gain = false;
        c.reaching_band = std::array::from_fn(|_| Err("no sliding variable".into()));
        let mut m = MetricsAccumulator::new(c);
        for k in 0..=1000 {
            m.push(&MetricSample {
                e: [0.02; DOF],
                ..sample(k, 1000)
            });
        }
        let r = m.finish(None);
        assert!(r.settle_times[0].time.iter().all(Option::is_none));
        assert!(r.missing["t_eps[1e-2]"].contains("still outside"));
        assert!(r.mean_k1.is_none() && r.missing.contains_key("mean_k1"));
        assert!(r.reaching_time.iter().all(Option::is_none));
        assert_eq!(r.missing["reaching_time[1]"], "no sliding variable");
    }
}
