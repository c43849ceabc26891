//! A bounded min/max-envelope copy of a run for the figures, plus the full-rate torque in the
//! zoom window that shows chattering.
//!
//! Like an oscilloscope's peak-detect mode, the run is split into at most `max_points` time
//! buckets of equal sample count; each [`Bucket`] keeps, per signal, the first and last value
//! (continuity), the minimum and the maximum (every excursion, e.g. a torque alternating every
//! sample between +50 and −18 N·m) and the minimum of the magnitude (log-scale figures). When
//! every bucket is in use, neighbours merge pairwise (min of mins, max of maxes, first of the
//! first, last of the second) and each bucket then covers twice as many samples, so memory stays
//! bounded for any run length. Min and max ignore NaN; a NaN is kept only in `first`/`last`.

use controllers::DOF;

use crate::SimError;
use crate::simulate::{Sample, SampleSink};

/// Samples kept at full rate in the zoom window at most (a longer window is truncated).
pub const MAX_ZOOM_SAMPLES: usize = 1_000_000;

/// The signals the figures draw, at one time (or, in a [`Bucket`], their envelope).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TracePoint {
    /// t (s).
    pub t: f64,
    /// q (rad).
    pub q: [f64; DOF],
    /// q_d (rad).
    pub q_d: [f64; DOF],
    /// e = q_d − q (rad).
    pub e: [f64; DOF],
    /// ė = q̇_d − q̇ (rad/s).
    pub ed: [f64; DOF],
    /// τ applied over [t, t + T) (N·m), after delay and saturation.
    pub tau: [f64; DOF],
    /// τ commanded by the controller at t (N·m), before saturation.
    pub tau_command: [f64; DOF],
    /// s (rad/s for SMC, rad for NTSM/FGSTSM, 0 for computed torque).
    pub s: [f64; DOF],
    /// k1 (rad/s²).
    pub k1: [f64; DOF],
    /// Flange position (m).
    pub flange: [f64; 3],
    /// Desired flange position (m).
    pub flange_d: [f64; 3],
    /// Flange error ‖p_d − p‖ (m).
    pub flange_error: f64,
    /// Kinetic energy T (J), NaN when the run does not record energy.
    pub kinetic: f64,
    /// Potential energy V (J), NaN when not recorded.
    pub potential: f64,
    /// Mechanical energy E = T + V (J), NaN when not recorded.
    pub energy: f64,
}

impl TracePoint {
    /// The figure signals of one sample.
    pub fn from_sample(s: &Sample) -> Self {
        let d: [f64; 3] = std::array::from_fn(|a| s.flange_desired[a] - s.flange[a]);
        let (kinetic, potential, energy) = s.energy.map_or((f64::NAN, f64::NAN, f64::NAN), |e| {
            (e.kinetic, e.potential, e.total())
        });
        TracePoint {
            t: s.t,
            q: s.q,
            q_d: s.reference.q,
            e: s.error(),
            ed: s.error_rate(),
            tau: s.tau,
            tau_command: s.tau_command,
            s: s.signals.s,
            k1: s.signals.k1,
            flange: s.flange,
            flange_d: s.flange_desired,
            flange_error: (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt(),
            kinetic,
            potential,
            energy,
        }
    }

    /// Applies `f` to every signal of `self` and `o` (the time is kept from `self`).
    fn zip_with(&self, o: &TracePoint, f: impl Fn(f64, f64) -> f64) -> TracePoint {
        let j = |a: [f64; DOF], b: [f64; DOF]| std::array::from_fn(|i| f(a[i], b[i]));
        let c = |a: [f64; 3], b: [f64; 3]| std::array::from_fn(|i| f(a[i], b[i]));
        TracePoint {
            t: self.t,
            q: j(self.q, o.q),
            q_d: j(self.q_d, o.q_d),
            e: j(self.e, o.e),
            ed: j(self.ed, o.ed),
            tau: j(self.tau, o.tau),
            tau_command: j(self.tau_command, o.tau_command),
            s: j(self.s, o.s),
            k1: j(self.k1, o.k1),
            flange: c(self.flange, o.flange),
            flange_d: c(self.flange_d, o.flange_d),
            flange_error: f(self.flange_error, o.flange_error),
            kinetic: f(self.kinetic, o.kinetic),
            potential: f(self.potential, o.potential),
            energy: f(self.energy, o.energy),
        }
    }

    /// Every signal replaced by its magnitude.
    fn abs(&self) -> TracePoint {
        self.zip_with(self, |a, _| a.abs())
    }
}

/// The envelope of consecutive samples: one time bucket of the trace.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bucket {
    /// Samples in the bucket.
    pub count: u64,
    /// The first sample (its `t` is the bucket's first time, s).
    pub first: TracePoint,
    /// The last sample (its `t` is the bucket's last time, s).
    pub last: TracePoint,
    /// Per signal, the smallest value (NaN ignored).
    pub min: TracePoint,
    /// Per signal, the largest value (NaN ignored).
    pub max: TracePoint,
    /// Per signal, the smallest magnitude (NaN ignored).
    pub min_abs: TracePoint,
}

impl Bucket {
    fn new(p: TracePoint) -> Self {
        Bucket {
            count: 1,
            first: p,
            last: p,
            min: p,
            max: p,
            min_abs: p.abs(),
        }
    }

    /// Adds the samples of `later` (which follow `self` in time).
    fn absorb(&mut self, later: &Bucket) {
        self.count += later.count;
        self.last = later.last;
        self.min = self.min.zip_with(&later.min, f64::min);
        self.max = self.max.zip_with(&later.max, f64::max);
        self.min_abs = self.min_abs.zip_with(&later.min_abs, f64::min);
    }

    /// The bucket's first and last sample times (s).
    pub fn span(&self) -> (f64, f64) {
        (self.first.t, self.last.t)
    }
}

/// One full-rate sample of the zoom window.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ZoomPoint {
    /// t (s).
    pub t: f64,
    /// τ applied over [t, t + T) (N·m).
    pub tau: [f64; DOF],
    /// τ commanded (N·m), before saturation.
    pub tau_command: [f64; DOF],
}

/// The bounded trace of one run.
#[derive(Clone, Debug)]
pub struct Trace {
    buckets: Vec<Bucket>,
    zoom: Vec<ZoomPoint>,
    zoom_window: (f64, f64),
    max_buckets: usize,
    per_bucket: u64,
    seen: u64,
}

impl Trace {
    /// A trace keeping at most `max_points` envelope buckets (at least 2) and full-rate torque
    /// in `[zoom_start, zoom_start + zoom_length]` (s).
    pub fn new(max_points: usize, zoom_start: f64, zoom_length: f64) -> Self {
        let max_buckets = max_points.max(2);
        Self {
            buckets: Vec::with_capacity(max_buckets),
            zoom: Vec::new(),
            zoom_window: (zoom_start, zoom_start + zoom_length),
            max_buckets,
            per_bucket: 1,
            seen: 0,
        }
    }

    /// The envelope buckets in time order (one per sample until the trace is full).
    pub fn buckets(&self) -> &[Bucket] {
        &self.buckets
    }

    /// The full-rate samples inside the zoom window.
    pub fn zoom(&self) -> &[ZoomPoint] {
        &self.zoom
    }

    /// The zoom window (s).
    pub fn zoom_window(&self) -> (f64, f64) {
        self.zoom_window
    }

    /// Samples recorded so far.
    pub fn samples(&self) -> u64 {
        self.seen
    }

    /// Samples per full bucket (a power of two).
    pub fn samples_per_bucket(&self) -> u64 {
        self.per_bucket
    }

    /// The most buckets this trace holds.
    pub fn max_buckets(&self) -> usize {
        self.max_buckets
    }

    fn push(&mut self, p: TracePoint) {
        self.seen += 1;
        if let Some(last) = self.buckets.last_mut()
            && last.count < self.per_bucket
        {
            last.absorb(&Bucket::new(p));
            return;
        }
        if self.buckets.len() == self.max_buckets {
            // Merge neighbours pairwise; an odd last bucket stays, half full at the new size.
            let merged: Vec<Bucket> = self
                .buckets
                .chunks(2)
                .map(|c| {
                    let mut b = c[0];
                    if let Some(second) = c.get(1) {
                        b.absorb(second);
                    }
                    b
                })
                .collect();
            self.buckets.clear();
            self.buckets.extend(merged);
            self.per_bucket *= 2;
            if let Some(last) = self.buckets.last_mut()
                && last.count < self.per_bucket
            {
                last.absorb(&Bucket::new(p));
                return;
            }
        }
        self.buckets.push(Bucket::new(p));
    }
}

impl SampleSink for Trace {
    fn record(&mut self, s: &Sample) -> Result<(), SimError> {
        let (z0, z1) = self.zoom_window;
        if s.t >= z0 - 1e-12 && s.t <= z1 + 1e-12 && self.zoom.len() < MAX_ZOOM_SAMPLES {
            self.zoom.push(ZoomPoint {
                t: s.t,
                tau: s.tau,
                tau_command: s.tau_command,
            });
        }
        self.push(TracePoint::from_sample(s));
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(t: f64, tau0: f64) -> Sample {
        let mut s = Sample {
            t,
            ..Sample::default()
        };
        s.tau[0] = tau0;
        s.tau_command[0] = tau0;
        s
    }

    #[test]
    fn trace_stays_bounded_and_spans_the_run() {
        let mut tr = Trace::new(100, 0.5, 0.01);
        for k in 0..10_000 {
            tr.record(&sample(k as f64 * 1e-3, 0.0)).unwrap();
        }
        assert!(tr.buckets().len() <= 100 && tr.buckets().len() >= 50);
        assert_eq!(tr.buckets()[0].first.t, 0.0);
        assert!(tr.buckets().last().unwrap().last.t > 9.998);
        assert_eq!(tr.zoom().len(), 11);
        let total: u64 = tr.buckets().iter().map(|b| b.count).sum();
        assert_eq!(total, 10_000);
        // Buckets are contiguous and in time order.
        for w in tr.buckets().windows(2) {
            assert!(w[0].last.t < w[1].first.t);
        }
    }

    #[test]
    fn period_two_chattering_keeps_both_extremes_in_every_bucket() {
        let mut tr = Trace::new(64, 100.0, 0.0);
        let n = 10_000;
        for k in 0..n {
            let tau = if k % 2 == 0 { 50.0 } else { -18.0 };
            tr.record(&sample(k as f64 * 1e-3, tau)).unwrap();
        }
        assert!(tr.buckets().len() <= 64);
        assert!(
            tr.samples_per_bucket() >= 128,
            "decimated far below the sample count"
        );
        for b in tr.buckets() {
            assert!(b.count >= 2);
            assert!(b.min.tau[0] <= -18.0 + 1e-12, "min {}", b.min.tau[0]);
            assert!(b.max.tau[0] >= 50.0 - 1e-12, "max {}", b.max.tau[0]);
            assert!(b.min.tau_command[0] <= -18.0 + 1e-12);
            assert!(b.max.tau_command[0] >= 50.0 - 1e-12);
            assert_eq!(b.min_abs.tau[0], 18.0);
        }
    }

    #[test]
    fn memory_stays_bounded_for_a_million_samples() {
        let mut tr = Trace::new(2000, 1.0, 0.01);
        let cap = tr.buckets.capacity();
        for k in 0..1_000_000_u64 {
            tr.record(&sample(k as f64 * 1e-3, (k % 7) as f64)).unwrap();
            assert!(tr.buckets().len() <= 2000);
        }
        assert_eq!(tr.buckets.capacity(), cap, "the bucket buffer never grew");
        assert_eq!(tr.samples(), 1_000_000);
        assert!(tr.buckets().len() >= 1000);
        assert_eq!(tr.zoom().len(), 11);
    }

    #[test]
    fn a_one_sample_spike_survives_decimation() {
        let mut tr = Trace::new(50, 100.0, 0.0);
        for k in 0..100_000_u64 {
            let tau = if k == 77_777 { 1234.5 } else { 1.0 };
            let tau = if k == 33_333 { -987.0 } else { tau };
            tr.record(&sample(k as f64 * 1e-3, tau)).unwrap();
        }
        let max = tr
            .buckets()
            .iter()
            .map(|b| b.max.tau[0])
            .fold(f64::MIN, f64::max);
        let min = tr
            .buckets()
            .iter()
            .map(|b| b.min.tau[0])
            .fold(f64::MAX, f64::min);
        assert_eq!(max, 1234.5);
        assert_eq!(min, -987.0);
        let b = tr
            .buckets()
            .iter()
            .find(|b| b.max.tau[0] == 1234.5)
            .unwrap();
        assert!(b.first.t <= 77.777 && 77.777 <= b.last.t);
    }

    #[test]
    fn nan_does_not_hide_the_envelope() {
        let mut tr = Trace::new(2, 100.0, 0.0);
        for (k, v) in [f64::NAN, 3.0, -2.0, f64::NAN, 1e308]
            .into_iter()
            .enumerate()
        {
            tr.record(&sample(k as f64, v)).unwrap();
        }
        let b = tr.buckets()[0];
        assert_eq!(b.min.tau[0], -2.0);
        assert_eq!(b.max.tau[0], 3.0);
        assert_eq!(tr.buckets()[1].max.tau[0], 1e308);
    }
}
