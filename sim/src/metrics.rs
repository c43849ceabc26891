//! Tracking, effort and chattering metrics of controllers.md §5, accumulated sample by sample
//! (bounded memory: only a 20 ms ring buffer is kept), so hour-long runs cost no more memory
//! than short ones.
//!
//! All signals are sampled at the controller rate f_c; τ is the ZOH command actually applied.
//! The metric window is `W = [t_a, t_end]` (`t_a` = `window-start`). Per joint i:
//!
//! * RMS error `sqrt(mean_W e_i²)` (rad), also over the hold window `[T_move, t_end]`; max |e_i|.
//! * Cartesian error ‖p_d − p‖ of the flange (FK), RMS and max (mm).
//! * `t_ε,i`: the earliest time after which |e_i| ≤ ε until t_end, for each band ε (s);
//!   `None` when the last sample is still outside.
//! * Effort `E_i = ∫_W τ_i² dt` (N²·m²·s, exact for a ZOH torque) and the feedback-only effort
//!   `∫_W (τ_i − τ_ff,i)² dt` with `τ_ff = M̂(q_d)q̈_d + ĥ(q_d, q̇_d)`.
//! * Chattering: total variation per second `TV_i = Σ_k |τ_i[k] − τ_i[k−1]| / |W|` (N·m/s) and
//!   high-frequency RMS `HF_i = RMS_W(τ_i − MA₂₀(τ_i))` (N·m), MA₂₀ a centred moving average
//!   over `2m+1` samples, `m = round(0.01 s · f_c)` (only samples with a full window count).
//! * Peak |τ_i| against the effort limit, samples whose command exceeded it, peak |Δτ_i|.
//! * Reaching: the time after which |s_i| stays within the reaching band (units of s).

use controllers::DOF;
use serde::Serialize;

/// Static parameters of the metric accumulator.
#[derive(Clone, Debug, PartialEq)]
pub struct MetricsConfig {
    /// Controller sample period T = 1/f_c (s).
    pub sample_period: f64,
    /// Start of the metric window t_a (s).
    pub window_start: f64,
    /// Start of the hold window, T_move (s).
    pub hold_start: f64,
    /// Error bands ε (rad) for `t_ε`.
    pub bands: Vec<f64>,
    /// Band on |s_i| for the reaching time (rad/s for SMC, rad for NTSM/FGSTSM).
    pub reaching_band: f64,
    /// Joint effort limits τ_max (N·m).
    pub effort_limit: [f64; DOF],
}

/// One controller-rate sample as the metrics see it.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MetricSample {
    /// Time (s).
    pub t: f64,
    /// Joint error e = q_d − q (rad), true state (not the measured one).
    pub e: [f64; DOF],
    /// Torque applied to the plant (N·m), after saturation.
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
}

/// Time after which a condition holds to the end, tracked online.
#[derive(Clone, Copy, Debug)]
struct SettleTracker {
    /// Time of the first sample after the last violation (or window start).
    since: Option<f64>,
}

impl SettleTracker {
    fn new(t0: f64) -> Self {
        Self { since: Some(t0) }
    }
    #[inline]
    fn update(&mut self, inside: bool, t: f64) {
        if !inside {
            self.since = None;
        } else if self.since.is_none() {
            self.since = Some(t);
        }
    }
}

/// Online accumulator of the §5 metrics.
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
    effort: [f64; DOF],
    effort_fb: [f64; DOF],
    tv: [f64; DOF],
    peak_dtau: [f64; DOF],
    prev_tau: Option<[f64; DOF]>,
    peak_tau: [f64; DOF],
    over_limit: [u64; DOF],
    saturated_samples: u64,
    sum_k1: [f64; DOF],
    // Centred moving average: ring of the last 2m+1 torques with running sums.
    half: usize,
    ring: Vec<[f64; DOF]>,
    ring_pos: usize,
    ring_len: usize,
    ring_sum: [f64; DOF],
    hf_sum2: [f64; DOF],
    hf_n: u64,
    t_first: Option<f64>,
    t_last: f64,
}

/// Metrics of one run over the window W, as written to `summary.json`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Metrics {
    /// Window start t_a and end (s).
    pub window: [f64; 2],
    /// Number of controller samples in W.
    pub samples: u64,
    /// RMS joint error over W (rad).
    pub rms_error: [f64; DOF],
    /// RMS joint error over the hold window [T_move, t_end] (rad); 0 if the run ended earlier.
    pub rms_error_hold: [f64; DOF],
    /// Max |e_i| over W (rad).
    pub max_error: [f64; DOF],
    /// Flange position error, RMS over W (mm).
    pub cartesian_rms_mm: f64,
    /// Flange position error, max over W (mm).
    pub cartesian_max_mm: f64,
    /// `t_ε` per band: `(ε, [t_ε,i or None])` (rad, s).
    pub settle_times: Vec<SettleTimes>,
    /// Reaching time per joint (s): after it |s_i| ≤ reaching band; `None` if never.
    pub reaching_time: [Option<f64>; DOF],
    /// The reaching band used (units of s).
    pub reaching_band: f64,
    /// Effort ∫τ_i² dt over W (N²·m²·s).
    pub effort: [f64; DOF],
    /// Total effort Σ_i E_i (N²·m²·s).
    pub effort_total: f64,
    /// Feedback-only effort ∫(τ_i − τ_ff,i)² dt over W (N²·m²·s).
    pub feedback_effort: [f64; DOF],
    /// Total feedback-only effort (N²·m²·s).
    pub feedback_effort_total: f64,
    /// Torque total variation per second (N·m/s).
    pub torque_tv: [f64; DOF],
    /// High-frequency torque RMS, τ minus its centred 20 ms moving average (N·m).
    pub torque_hf_rms: [f64; DOF],
    /// Chattering index: Σ_i TV_i (N·m/s), the scalar used to rank controllers.
    pub chattering_index: f64,
    /// Σ_i HF_i (N·m).
    pub hf_total: f64,
    /// Peak |τ_i| applied (N·m).
    pub peak_torque: [f64; DOF],
    /// Effort limits τ_max (N·m).
    pub effort_limit: [f64; DOF],
    /// Samples whose commanded |τ_i| exceeded τ_max,i.
    pub samples_over_limit: [u64; DOF],
    /// Samples in which saturation clipped at least one joint.
    pub saturated_samples: u64,
    /// Peak |Δτ_i| between consecutive samples (N·m).
    pub peak_torque_step: [f64; DOF],
    /// Time average of the switching gain k1 (rad/s²).
    pub mean_k1: [f64; DOF],
}

/// `t_ε` of every joint for one band ε.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SettleTimes {
    /// The band ε (rad).
    pub band: f64,
    /// Earliest time (s) after which |e_i| ≤ ε to the end; `None` if not reached.
    pub time: [Option<f64>; DOF],
}

impl MetricsAccumulator {
    /// A fresh accumulator.
    pub fn new(cfg: MetricsConfig) -> Self {
        let half = (0.01 / cfg.sample_period).round().max(1.0) as usize;
        let ta = cfg.window_start;
        Self {
            settle: vec![[SettleTracker::new(ta); DOF]; cfg.bands.len()],
            reach: [SettleTracker::new(ta); DOF],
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
            t_last: ta,
        }
    }

    /// Adds one controller sample. Samples before the window start are ignored.
    pub fn push(&mut self, s: &MetricSample) {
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
            for (b, tr) in c.bands.iter().zip(self.settle.iter_mut()) {
                tr[i].update(ae <= *b, s.t);
            }
            self.reach[i].update(s.s[i].abs() <= c.reaching_band, s.t);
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
        let ce = s.cartesian_error;
        self.sum_cart2 += ce * ce;
        self.max_cart = self.max_cart.max(ce);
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
        self.ring_pos = (self.ring_pos + 1) % w;
        if self.ring_len == w {
            // The centre of the full window is `half` samples behind the newest one.
            let centre = self.ring[(self.ring_pos + w - 1 - self.half) % w];
            for i in 0..DOF {
                let r = centre[i] - self.ring_sum[i] / w as f64;
                self.hf_sum2[i] += r * r;
            }
            self.hf_n += 1;
        }
    }

    /// The metrics of everything pushed so far.
    pub fn finish(&self) -> Metrics {
        let c = &self.cfg;
        let n = self.n.max(1) as f64;
        let rms = |s: &[f64; DOF], n: f64| s.map(|v| (v / n).sqrt());
        let t0 = self.t_first.unwrap_or(c.window_start);
        let span = (self.t_last - t0 + c.sample_period).max(c.sample_period);
        let settle_times = c
            .bands
            .iter()
            .zip(&self.settle)
            .map(|(b, tr)| SettleTimes {
                band: *b,
                time: tr.map(|x| x.since),
            })
            .collect();
        let hf = if self.hf_n > 0 {
            rms(&self.hf_sum2, self.hf_n as f64)
        } else {
            [0.0; DOF]
        };
        let tv = self.tv.map(|v| v / span);
        Metrics {
            window: [c.window_start, self.t_last],
            samples: self.n,
            rms_error: rms(&self.sum_e2, n),
            rms_error_hold: if self.n_hold > 0 {
                rms(&self.sum_e2_hold, self.n_hold as f64)
            } else {
                [0.0; DOF]
            },
            max_error: self.max_e,
            cartesian_rms_mm: 1e3 * (self.sum_cart2 / n).sqrt(),
            cartesian_max_mm: 1e3 * self.max_cart,
            settle_times,
            reaching_time: self.reach.map(|x| x.since),
            reaching_band: c.reaching_band,
            effort: self.effort,
            effort_total: self.effort.iter().sum(),
            feedback_effort: self.effort_fb,
            feedback_effort_total: self.effort_fb.iter().sum(),
            torque_tv: tv,
            torque_hf_rms: hf,
            chattering_index: tv.iter().sum(),
            hf_total: hf.iter().sum(),
            peak_torque: self.peak_tau,
            effort_limit: c.effort_limit,
            samples_over_limit: self.over_limit,
            saturated_samples: self.saturated_samples,
            peak_torque_step: self.peak_dtau,
            mean_k1: self.sum_k1.map(|v| v / n),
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
            bands: vec![1e-2, 1e-3],
            reaching_band: 1e-3,
            effort_limit: [1.0; DOF],
        }
    }

    #[test]
    fn constant_torque_has_no_chattering_and_exact_effort() {
        let mut m = MetricsAccumulator::new(cfg());
        for k in 0..1000 {
            m.push(&MetricSample {
                t: k as f64 * 1e-3,
                tau: [0.5; DOF],
                tau_command: [0.5; DOF],
                ..MetricSample::default()
            });
        }
        let r = m.finish();
        assert!(r.torque_tv.iter().all(|v| *v == 0.0));
        assert!(r.torque_hf_rms.iter().all(|v| v.abs() < 1e-12));
        assert!((r.effort[0] - 0.25).abs() < 1e-12);
        assert_eq!(r.samples_over_limit, [0; DOF]);
    }

    #[test]
    fn alternating_torque_is_all_high_frequency() {
        let mut m = MetricsAccumulator::new(cfg());
        for k in 0..1000 {
            let v = if k % 2 == 0 { 1.0 } else { -1.0 };
            m.push(&MetricSample {
                t: k as f64 * 1e-3,
                tau: [v; DOF],
                tau_command: [2.0 * v; DOF],
                saturated: true,
                ..MetricSample::default()
            });
        }
        let r = m.finish();
        // 999 jumps of 2 N·m in 1 s.
        assert!((r.torque_tv[0] - 1998.0).abs() < 1e-9);
        // MA over 21 samples of ±1 is ±1/21, so the residual is 20/21 in magnitude.
        assert!((r.torque_hf_rms[0] - 20.0 / 21.0).abs() < 1e-12);
        assert_eq!(r.samples_over_limit[0], 1000);
        assert_eq!(r.saturated_samples, 1000);
    }

    #[test]
    fn settle_time_is_first_sample_after_last_violation() {
        let mut m = MetricsAccumulator::new(cfg());
        for k in 0..1000 {
            let t = k as f64 * 1e-3;
            let e = if k < 300 {
                0.05
            } else if k < 600 {
                0.005
            } else {
                0.0
            };
            m.push(&MetricSample {
                t,
                e: [e; DOF],
                ..MetricSample::default()
            });
        }
        let r = m.finish();
        assert!((r.settle_times[0].time[0].unwrap() - 0.3).abs() < 1e-12);
        assert!((r.settle_times[1].time[0].unwrap() - 0.6).abs() < 1e-12);
        assert!((r.max_error[0] - 0.05).abs() < 1e-15);
        let expected = 0.005 * (100.0_f64 / 500.0).sqrt();
        assert!((r.rms_error_hold[0] - expected).abs() < 1e-15);
    }
}
