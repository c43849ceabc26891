//! A bounded, decimated copy of a run for the figures: at most `max_points` samples (when
//! full, every other point is dropped and the stride doubles), plus the full-rate torque in the
//! zoom window that shows chattering.

use controllers::DOF;

use crate::SimError;
use crate::simulate::{Sample, SampleSink};

/// The signals the figures draw, at one time.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TracePoint {
    /// t (s).
    pub t: f64,
    /// q (rad).
    pub q: [f64; DOF],
    /// q_d (rad).
    pub q_d: [f64; DOF],
    /// e (rad).
    pub e: [f64; DOF],
    /// ė (rad/s).
    pub ed: [f64; DOF],
    /// τ applied (N·m).
    pub tau: [f64; DOF],
    /// s.
    pub s: [f64; DOF],
    /// k1 (rad/s²).
    pub k1: [f64; DOF],
    /// Flange position (m).
    pub flange: [f64; 3],
    /// Desired flange position (m).
    pub flange_d: [f64; 3],
}

/// The bounded trace of one run.
#[derive(Clone, Debug)]
pub struct Trace {
    /// Decimated points in time order.
    pub points: Vec<TracePoint>,
    /// Full-rate `(t, τ)` inside the zoom window.
    pub zoom: Vec<(f64, [f64; DOF])>,
    zoom_window: (f64, f64),
    max_points: usize,
    stride: u64,
    seen: u64,
}

impl Trace {
    /// A trace keeping at most `max_points` points and full-rate torque in
    /// `[zoom_start, zoom_start + zoom_length]`.
    pub fn new(max_points: usize, zoom_start: f64, zoom_length: f64) -> Self {
        Self {
            points: Vec::with_capacity(max_points.max(2)),
            zoom: Vec::new(),
            zoom_window: (zoom_start, zoom_start + zoom_length),
            max_points: max_points.max(2),
            stride: 1,
            seen: 0,
        }
    }

    /// The zoom window (s).
    pub fn zoom_window(&self) -> (f64, f64) {
        self.zoom_window
    }
}

impl SampleSink for Trace {
    fn record(&mut self, s: &Sample) -> Result<(), SimError> {
        let (z0, z1) = self.zoom_window;
        if s.t >= z0 - 1e-12 && s.t <= z1 + 1e-12 && self.zoom.len() < 1_000_000 {
            self.zoom.push((s.t, s.tau));
        }
        let k = self.seen;
        self.seen += 1;
        if !k.is_multiple_of(self.stride) {
            return Ok(());
        }
        if self.points.len() == self.max_points {
            let mut i = 0;
            self.points.retain(|_| {
                i += 1;
                i % 2 == 1
            });
            self.stride *= 2;
            if !k.is_multiple_of(self.stride) {
                return Ok(());
            }
        }
        self.points.push(TracePoint {
            t: s.t,
            q: s.q,
            q_d: s.reference.q,
            e: s.error(),
            ed: s.error_rate(),
            tau: s.tau,
            s: s.signals.s,
            k1: s.signals.k1,
            flange: s.flange,
            flange_d: s.flange_desired,
        });
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trace_stays_bounded_and_spans_the_run() {
        let mut tr = Trace::new(100, 0.5, 0.01);
        for k in 0..10_000 {
            let s = Sample {
                t: k as f64 * 1e-3,
                ..Sample::default()
            };
            tr.record(&s).unwrap();
        }
        assert!(tr.points.len() <= 100 && tr.points.len() >= 50);
        assert_eq!(tr.points[0].t, 0.0);
        assert!(tr.points.last().unwrap().t > 9.8);
        assert_eq!(tr.zoom.len(), 11);
    }
}
