//! The metrics accumulator over SIMD lanes: the [`MetricsAccumulator`] of every run of a batch,
//! each sum, maximum, count and settle time updated for all lanes in one pass.
//!
//! Every lane performs the IEEE operations of [`MetricsAccumulator::push`] in its order (a
//! data-dependent choice is a comparison and a lane-wise select), so [`LaneMetrics::lane`]
//! returns, bit for bit, the accumulator the scalar pushes of that lane's samples build
//! (`sim/tests/batch.rs` compares whole batched runs with single runs; the unit test below
//! compares accumulators sample by sample). It needs the lanes to share one [`MetricsConfig`]:
//! what is common to all of them (time, window, the counts of samples) is kept once, in a scalar
//! accumulator that also carries the configuration.

use controllers::{DOF, Lane};

use super::{MetricsAccumulator, MetricsConfig, SettleTracker};

/// One controller sample of every lane (the lane form of [`super::MetricSample`]).
#[derive(Clone, Copy, Debug)]
pub struct LaneMetricSample<T> {
    /// Time (s), common to the lanes.
    pub t: f64,
    /// Joint error e = q_d − q (rad), true state.
    pub e: [T; DOF],
    /// Torque applied over [t, t + T) (N·m), after saturation and delay.
    pub tau: [T; DOF],
    /// Torque commanded (N·m), before saturation.
    pub tau_command: [T; DOF],
    /// Feed-forward torque of the reference τ_ff (N·m).
    pub tau_ff: [T; DOF],
    /// Sliding variable s.
    pub s: [T; DOF],
    /// Switching gain k1 in effect (rad/s²).
    pub k1: [T; DOF],
    /// Flange position error ‖p_d − p‖ (m).
    pub cartesian_error: T,
    /// 1 where saturation clipped the command at this sample, else 0.
    pub saturated: T,
    /// Whether this torque acts on the plant (false for the last sample), common to the lanes.
    pub applied: bool,
}

/// [`MetricsAccumulator`] of `T::LANES` runs with one configuration. A settle time that is not
/// running is NaN (the scalar tracker's `None`); counts are exact integers held as `f64`.
#[derive(Clone, Debug)]
pub struct LaneMetrics<T> {
    /// The lane-independent part: configuration, sample counts, window times, ring position.
    common: MetricsAccumulator,
    sum_e2: [T; DOF],
    max_e: [T; DOF],
    sum_e2_hold: [T; DOF],
    sum_cart2: T,
    max_cart: T,
    settle: Vec<[T; DOF]>,
    reach: [T; DOF],
    effort: [T; DOF],
    effort_fb: [T; DOF],
    tv: [T; DOF],
    peak_dtau: [T; DOF],
    prev_tau: Option<[T; DOF]>,
    peak_tau: [T; DOF],
    over_limit: [T; DOF],
    saturated_samples: T,
    sum_k1: [T; DOF],
    ring: Vec<[T; DOF]>,
    ring_sum: [T; DOF],
    hf_sum2: [T; DOF],
}

/// The settle tracker's update, lane-wise: outside → not running; inside and not running → t.
#[inline(always)]
fn track<T: Lane>(since: T, inside: T::Mask, t: T) -> T {
    T::select(
        inside,
        T::select(since.eq(since), since, t),
        T::lit(f64::NAN),
    )
}

/// `f64::max(current, x)` for a `current` that is never NaN: x where it is larger, else current
/// (also where x is NaN).
#[inline(always)]
fn f64_max<T: Lane>(current: T, x: T) -> T {
    T::select(x.gt(current), x, current)
}

impl<T: Lane> LaneMetrics<T> {
    /// Fresh accumulators for `T::LANES` runs sharing `cfg`.
    pub fn new(cfg: MetricsConfig) -> Self {
        let common = MetricsAccumulator::new(cfg);
        let zero = [T::lit(0.0); DOF];
        Self {
            settle: vec![[T::lit(f64::NAN); DOF]; common.settle.len()],
            reach: [T::lit(f64::NAN); DOF],
            ring: vec![zero; common.ring.len()],
            common,
            sum_e2: zero,
            max_e: zero,
            sum_e2_hold: zero,
            sum_cart2: T::lit(0.0),
            max_cart: T::lit(0.0),
            effort: zero,
            effort_fb: zero,
            tv: zero,
            peak_dtau: zero,
            prev_tau: None,
            peak_tau: zero,
            over_limit: zero,
            saturated_samples: T::lit(0.0),
            sum_k1: zero,
            ring_sum: zero,
            hf_sum2: zero,
        }
    }

    /// Adds one sample of every lane ([`MetricsAccumulator::push`] lane-wise).
    pub fn push(&mut self, s: &LaneMetricSample<T>) {
        let common = &mut self.common;
        common.t_seen = Some(s.t);
        let t = T::lit(s.t);
        for i in 0..DOF {
            let ae = s.e[i].abs();
            for (b, tr) in common.cfg.bands.iter().zip(self.settle.iter_mut()) {
                // `ae <= b` is `!(ae > b)` only where ae is not NaN: compare as the scalar does
                let inside = ae.lt(T::lit(*b)) | ae.eq(T::lit(*b));
                tr[i] = track(tr[i], inside, t);
            }
            if let Ok(band) = common.cfg.reaching_band[i] {
                let abs_s = s.s[i].abs();
                let inside = abs_s.lt(T::lit(band)) | abs_s.eq(T::lit(band));
                self.reach[i] = track(self.reach[i], inside, t);
            }
        }
        let c = &common.cfg;
        if s.t < c.window_start - 1e-12 {
            return;
        }
        let dt = T::lit(c.sample_period);
        common.t_first.get_or_insert(s.t);
        common.t_last = s.t;
        common.n += 1;
        let hold = s.t >= c.hold_start - 1e-12;
        if hold {
            common.n_hold += 1;
        }
        for i in 0..DOF {
            let e = s.e[i];
            self.sum_e2[i] = self.sum_e2[i] + e * e;
            if hold {
                self.sum_e2_hold[i] = self.sum_e2_hold[i] + e * e;
            }
            let ae = e.abs();
            // NaN-safe max: a NaN error makes the max NaN (`ae.eq(ae)` fails only for NaN)
            self.max_e[i] = T::select(
                ae.gt(self.max_e[i]),
                ae,
                T::select(ae.eq(ae), self.max_e[i], ae),
            );
        }
        let ce = s.cartesian_error;
        self.sum_cart2 = self.sum_cart2 + ce * ce;
        self.max_cart = f64_max(self.max_cart, ce);
        if !s.applied {
            return;
        }
        common.n_applied += 1;
        common.t_last_applied = Some(s.t);
        for i in 0..DOF {
            let tau = s.tau[i];
            self.effort[i] = self.effort[i] + tau * tau * dt;
            let fb = tau - s.tau_ff[i];
            self.effort_fb[i] = self.effort_fb[i] + fb * fb * dt;
            self.peak_tau[i] = f64_max(self.peak_tau[i], tau.abs());
            let over = s.tau_command[i].abs().gt(T::lit(c.effort_limit[i]));
            self.over_limit[i] = self.over_limit[i] + T::select(over, T::lit(1.0), T::lit(0.0));
            self.sum_k1[i] = self.sum_k1[i] + s.k1[i];
        }
        self.saturated_samples = self.saturated_samples + s.saturated;
        if let Some(prev) = self.prev_tau {
            for i in 0..DOF {
                let d = (s.tau[i] - prev[i]).abs();
                self.tv[i] = self.tv[i] + d;
                self.peak_dtau[i] = f64_max(self.peak_dtau[i], d);
            }
        }
        self.prev_tau = Some(s.tau);
        self.push_ring(&s.tau);
    }

    /// [`MetricsAccumulator::push_ring`] lane-wise.
    fn push_ring(&mut self, tau: &[T; DOF]) {
        let common = &mut self.common;
        let w = self.ring.len();
        if common.ring_len == w {
            let old = self.ring[common.ring_pos];
            for i in 0..DOF {
                self.ring_sum[i] = self.ring_sum[i] - old[i];
            }
        } else {
            common.ring_len += 1;
        }
        self.ring[common.ring_pos] = *tau;
        for i in 0..DOF {
            self.ring_sum[i] = self.ring_sum[i] + tau[i];
        }
        common.ring_pos += 1;
        if common.ring_pos == w {
            common.ring_pos = 0;
        }
        if common.ring_len == w {
            let mut centre = common.ring_pos + common.half;
            if centre >= w {
                centre -= w;
            }
            let centre = self.ring[centre];
            let width = T::lit(w as f64);
            for i in 0..DOF {
                let r = centre[i] - self.ring_sum[i] / width;
                self.hf_sum2[i] = self.hf_sum2[i] + r * r;
            }
            common.hf_n += 1;
        }
    }

    /// The scalar accumulator of lane `k`: bit for bit the one its samples pushed one by one
    /// build.
    pub fn lane(&self, k: usize) -> MetricsAccumulator {
        let of = |v: &[T; DOF]| v.map(|x| x.lane(k));
        let since = |v: &[T; DOF]| {
            v.map(|x| {
                let t = x.lane(k);
                SettleTracker {
                    since: (!t.is_nan()).then_some(t),
                }
            })
        };
        let count = |v: &[T; DOF]| v.map(|x| x.lane(k) as u64);
        let mut acc = self.common.clone();
        // every per-lane field by name, so a field added to the accumulator must be placed here
        let MetricsAccumulator {
            cfg: _,
            n: _,
            sum_e2,
            max_e,
            n_hold: _,
            sum_e2_hold,
            sum_cart2,
            max_cart,
            settle,
            reach,
            n_applied: _,
            effort,
            effort_fb,
            tv,
            peak_dtau,
            prev_tau,
            peak_tau,
            over_limit,
            saturated_samples,
            sum_k1,
            half: _,
            ring,
            ring_pos: _,
            ring_len: _,
            ring_sum,
            hf_sum2,
            hf_n: _,
            t_first: _,
            t_last: _,
            t_last_applied: _,
            t_seen: _,
        } = &mut acc;
        *sum_e2 = of(&self.sum_e2);
        *max_e = of(&self.max_e);
        *sum_e2_hold = of(&self.sum_e2_hold);
        *sum_cart2 = self.sum_cart2.lane(k);
        *max_cart = self.max_cart.lane(k);
        *settle = self.settle.iter().map(since).collect();
        *reach = since(&self.reach);
        *effort = of(&self.effort);
        *effort_fb = of(&self.effort_fb);
        *tv = of(&self.tv);
        *peak_dtau = of(&self.peak_dtau);
        *prev_tau = self.prev_tau.as_ref().map(of);
        *peak_tau = of(&self.peak_tau);
        *over_limit = count(&self.over_limit);
        *saturated_samples = self.saturated_samples.lane(k) as u64;
        *sum_k1 = of(&self.sum_k1);
        *ring = self.ring.iter().map(of).collect();
        *ring_sum = of(&self.ring_sum);
        *hf_sum2 = of(&self.hf_sum2);
        acc
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::metrics::MetricSample;

    fn config() -> MetricsConfig {
        MetricsConfig {
            sample_period: 1e-3,
            window_start: 0.01,
            hold_start: 0.15,
            duration: 0.3,
            bands: vec![1e-1, 1e-2, 1e-3],
            reaching_band: std::array::from_fn(|i| {
                if i == 4 {
                    Err("no band".into())
                } else {
                    Ok(0.02 * (i + 1) as f64)
                }
            }),
            effort_limit: [150.0, 150.0, 150.0, 28.0, 28.0, 28.0],
            has_switching_gain: true,
        }
    }

    /// A decaying, oscillating sample of lane `l` at step `k`, with exact repeats (ties), values
    /// past the effort limit, a clipped sample and one NaN error in lane 2.
    fn sample(l: usize, k: usize, last: usize) -> MetricSample {
        let t = k as f64 * 1e-3;
        let decay = (-(t * (20.0 + l as f64))).exp();
        let wave = |i: usize, f: f64| (f * t * (1.0 + 0.3 * i as f64) + l as f64).sin();
        let mut e: [f64; DOF] = std::array::from_fn(|i| 0.2 * decay * wave(i, 40.0));
        if l == 2 && k == 170 {
            e[3] = f64::NAN;
        }
        // a NaN torque and flange error in lane 1: the maxima keep their value (f64::max)
        let poisoned = l == 1 && k == 200;
        let tau: [f64; DOF] = std::array::from_fn(|i| {
            if poisoned && i == 2 {
                f64::NAN
            } else if k.is_multiple_of(7) {
                // a repeated torque: zero steps and ties in every maximum
                10.0
            } else {
                160.0 * wave(i, 300.0) * decay.sqrt()
            }
        });
        let flange = std::array::from_fn::<f64, 3, _>(|i| 0.01 * wave(i, 5.0));
        let desired = std::array::from_fn::<f64, 3, _>(|i| 0.01 * wave(i + 3, 5.0));
        let cartesian_error = ((flange[0] - desired[0]).powi(2)
            + (flange[1] - desired[1]).powi(2)
            + (flange[2] - desired[2]).powi(2))
        .sqrt();
        let cartesian_error = if poisoned { f64::NAN } else { cartesian_error };
        MetricSample {
            t,
            e,
            tau,
            tau_command: tau.map(|x| 1.1 * x),
            tau_ff: std::array::from_fn(|i| 5.0 * wave(i, 2.0)),
            s: std::array::from_fn(|i| 0.05 * decay * wave(i, 60.0)),
            k1: std::array::from_fn(|i| 1.0 + decay * wave(i, 1.0).abs()),
            cartesian_error,
            saturated: (k + l).is_multiple_of(11),
            applied: k < last,
        }
    }

    fn pack<T: Lane>(f: impl Fn(usize) -> [f64; DOF]) -> [T; DOF] {
        let v: Vec<[f64; DOF]> = (0..T::LANES).map(f).collect();
        std::array::from_fn(|i| T::from_lanes(|l| v[l][i]))
    }

    #[test]
    fn every_lane_is_its_scalar_accumulator_bit_for_bit() {
        lanes_equal_scalars::<wide::f64x4>();
        lanes_equal_scalars::<wide::f64x8>();
    }

    fn lanes_equal_scalars<T: Lane>() {
        let last = 300;
        let mut scalars: Vec<MetricsAccumulator> = (0..T::LANES)
            .map(|_| MetricsAccumulator::new(config()))
            .collect();
        let mut lanes = LaneMetrics::<T>::new(config());
        for k in 0..=last {
            let samples: Vec<MetricSample> = (0..T::LANES).map(|l| sample(l, k, last)).collect();
            for (acc, s) in scalars.iter_mut().zip(&samples) {
                acc.push(s);
            }
            lanes.push(&LaneMetricSample {
                t: samples[0].t,
                e: pack(|l| samples[l].e),
                tau: pack(|l| samples[l].tau),
                tau_command: pack(|l| samples[l].tau_command),
                tau_ff: pack(|l| samples[l].tau_ff),
                s: pack(|l| samples[l].s),
                k1: pack(|l| samples[l].k1),
                cartesian_error: T::from_lanes(|l| samples[l].cartesian_error),
                saturated: T::from_lanes(|l| f64::from(u8::from(samples[l].saturated))),
                applied: samples[0].applied,
            });
            if k == 120 {
                // a snapshot mid-run (a lane that stops) is the scalar accumulator so far
                for (l, acc) in scalars.iter().enumerate() {
                    assert_eq!(format!("{:?}", lanes.lane(l)), format!("{acc:?}"));
                }
            }
        }
        for (l, acc) in scalars.iter().enumerate() {
            // Debug prints every f64 exactly (shortest round trip), NaN as NaN
            assert_eq!(
                format!("{:?}", lanes.lane(l)),
                format!("{acc:?}"),
                "lane {l}"
            );
            let (a, b) = (lanes.lane(l).finish(None), acc.finish(None));
            assert_eq!(format!("{a:?}"), format!("{b:?}"), "lane {l}");
        }
        // the test exercises what it means to: settling, a NaN maximum, saturation, limits
        let lane0 = scalars[0].finish(None);
        assert!(lane0.settle_times[1].time.iter().all(Option::is_some));
        assert!(scalars[2].finish(None).max_error.unwrap()[3].is_nan());
        assert!(lane0.saturated_samples > 0);
        assert!(lane0.samples_over_limit.iter().any(|&n| n > 0));
        let lane1 = scalars[1].finish(None);
        assert!(lane1.peak_torque.unwrap()[2].is_finite() && lane1.cartesian_max_mm.is_some());
    }

    #[test]
    fn the_lane_square_root_is_the_scalar_one() {
        for x in [0.0, 1e-300, 2.0, 0.3, 1e300, f64::NAN, f64::INFINITY] {
            let lanes = wide::f64x4::from_lanes(|l| x * (l + 1) as f64);
            for l in 0..4 {
                let want = (x * (l + 1) as f64).sqrt();
                assert_eq!(lanes.sqrt().lane(l).to_bits(), want.to_bits(), "{x}");
            }
        }
    }
}
