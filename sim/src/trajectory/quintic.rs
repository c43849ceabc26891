//! The study's joint-space move: a minimum-jerk quintic from `q_i` to `q_f` over `T_move`,
//! then a hold at `q_f` (docs/controllers.md §4).

use super::Trajectory;
use controllers::{DOF, Reference};

/// The quintic blend `b(σ) = 10σ³ − 15σ⁴ + 6σ⁵` and its first two derivatives with respect
/// to σ, for σ clamped to [0, 1]. `b(0) = 0`, `b(1) = 1`, and `b′`, `b″` vanish at both ends.
#[inline]
pub fn quintic_blend(sigma: f64) -> (f64, f64, f64) {
    if sigma <= 0.0 {
        return (0.0, 0.0, 0.0);
    }
    if sigma >= 1.0 {
        return (1.0, 0.0, 0.0);
    }
    let s2 = sigma * sigma;
    let s3 = s2 * sigma;
    let b = s3 * (10.0 + sigma * (-15.0 + 6.0 * sigma));
    let db = s2 * (30.0 + sigma * (-60.0 + 30.0 * sigma));
    let ddb = sigma * (60.0 + sigma * (-180.0 + 120.0 * sigma));
    (b, db, ddb)
}

/// Per-joint quintic: `q_d(t) = q_i + (q_f − q_i)·b(t/T)`, `q̇_d = (q_f − q_i)·b′/T`,
/// `q̈_d = (q_f − q_i)·b″/T²`, with zero velocity and acceleration at both ends; hold after `T`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Quintic {
    /// Start configuration q_i (rad).
    pub start: [f64; DOF],
    /// Goal configuration q_f (rad), held after the move.
    pub goal: [f64; DOF],
    /// Move duration T_move (s), > 0.
    pub move_time: f64,
}

impl Quintic {
    /// A quintic move from `start` to `goal` in `move_time` seconds (must be > 0; validated by
    /// the scenario loader).
    pub fn new(start: [f64; DOF], goal: [f64; DOF], move_time: f64) -> Self {
        Self {
            start,
            goal,
            move_time,
        }
    }
}

impl Trajectory for Quintic {
    #[inline]
    fn sample(&self, t: f64) -> Reference {
        let inv_t = 1.0 / self.move_time;
        let (b, db, ddb) = quintic_blend(t * inv_t);
        let mut r = Reference::default();
        for i in 0..DOF {
            let d = self.goal[i] - self.start[i];
            r.q[i] = self.start[i] + d * b;
            r.qd[i] = d * db * inv_t;
            r.qdd[i] = d * ddb * inv_t * inv_t;
        }
        r
    }

    fn settle_time(&self) -> f64 {
        self.move_time
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn endpoints_are_at_rest_and_derivatives_match_finite_differences() {
        let q = Quintic::new(
            [0.0, 1.0, -1.0, 0.5, 0.2, 0.0],
            [1.0, -1.0, 0.0, 0.0, 0.4, 2.0],
            5.0,
        );
        let a = q.sample(0.0);
        let b = q.sample(5.0);
        assert_eq!(a.q, q.start);
        assert_eq!(b.q, q.goal);
        assert!(a.qd.iter().chain(b.qd.iter()).all(|v| *v == 0.0));
        let h = 1e-5;
        for &t in &[0.7, 2.5, 4.1] {
            let (m, c, p) = (q.sample(t - h), q.sample(t), q.sample(t + h));
            for i in 0..DOF {
                assert!(((p.q[i] - m.q[i]) / (2.0 * h) - c.qd[i]).abs() < 1e-8);
                assert!(((p.qd[i] - m.qd[i]) / (2.0 * h) - c.qdd[i]).abs() < 1e-7);
            }
        }
        assert_eq!(q.sample(7.0).q, q.goal);
    }
}
