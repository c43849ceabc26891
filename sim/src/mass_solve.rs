//! q̈ = M⁻¹ b for a mass matrix already evaluated, for one state (`f64`) or a batch of states in
//! SIMD lanes: the plant's first Runge–Kutta stage when it reuses the controller's M̂ and ĥ, for
//! the parametric and numeric models (the fixed generated code has its own `solve_mass_matrix`,
//! which folds M's structural entries and gives the same bits as this solve).
//!
//! The factorisation is the generator's own tip-first UDUᵀ factorisation ([`codegen::solve::solve_spd`], the solve the
//! generated forward dynamics is traced from), run over any [`Lane`] type through a transparent
//! wrapper, so lane k of a batch is bit for bit the `f64` solve of state k.

use std::ops::{Add, Mul, Neg, Sub};

use codegen::Scalar;
use controllers::{DOF, Lane};

/// A lane value seen as the generator's [`Scalar`] (the four operations and 1/x of the lane).
#[derive(Clone, Copy, Debug)]
#[repr(transparent)]
struct LaneScalar<T>(T);

impl<T: Lane> Add for LaneScalar<T> {
    type Output = Self;
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        Self(self.0 + o.0)
    }
}

impl<T: Lane> Sub for LaneScalar<T> {
    type Output = Self;
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        Self(self.0 - o.0)
    }
}

impl<T: Lane> Mul for LaneScalar<T> {
    type Output = Self;
    #[inline(always)]
    fn mul(self, o: Self) -> Self {
        Self(self.0 * o.0)
    }
}

impl<T: Lane> Neg for LaneScalar<T> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        Self(-self.0)
    }
}

impl<T: Lane> Scalar for LaneScalar<T> {
    type Context = ();
    #[inline(always)]
    fn constant(_: (), value: f64) -> Self {
        Self(T::lit(value))
    }
    #[inline(always)]
    fn recip(self) -> Self {
        Self(T::lit(1.0) / self.0)
    }
}

/// `M⁻¹(τ − h)` (rad/s²) for a symmetric positive definite `m` (kg·m², only its lower triangle
/// is read), the torque `tau` and the bias `h` (N·m), lane by lane. No branch: a matrix that is
/// not positive definite gives non-finite or meaningless lanes, as the generated forward dynamics
/// does, and the simulator's divergence check stops such a run.
#[inline]
pub fn accelerations<T: Lane>(m: &[[T; DOF]; DOF], tau: &[T; DOF], h: &[T; DOF]) -> [T; DOF] {
    let m = m.map(|row| row.map(LaneScalar));
    let b = std::array::from_fn(|i| LaneScalar(tau[i] - h[i]));
    codegen::solve::solve_spd((), &m, &b).map(|x| x.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use ur5_dyn_generated::GeneratedRobot;
    use wide::f64x4;

    /// A state of the UR5 and a torque, from a small deterministic generator.
    fn state(k: usize) -> ([f64; DOF], [f64; DOF], [f64; DOF]) {
        let v = |i: usize, scale: f64| scale * ((k * 7 + i * 13) as f64 * 0.37).sin();
        (
            std::array::from_fn(|i| v(i, 3.0)),
            std::array::from_fn(|i| v(i + 6, 2.0)),
            std::array::from_fn(|i| v(i + 12, 40.0)),
        )
    }

    #[test]
    fn solve_agrees_with_the_generated_forward_dynamics() {
        let robot = GeneratedRobot::Ur5;
        for k in 0..200 {
            let (q, qd, tau) = state(k);
            let (m, h) = robot.mass_matrix_and_bias(&q, &qd);
            let got = accelerations(&m, &tau, &h);
            let want = robot.forward_dynamics(&q, &qd, &tau);
            let scale = want.iter().fold(1.0f64, |a, w| a.max(w.abs()));
            for i in 0..DOF {
                // two UDUᵀ solves of one matrix: they differ only in rounding
                assert!(
                    (got[i] - want[i]).abs() <= 1e-12 * scale,
                    "state {k}, joint {i}: {} vs {}",
                    got[i],
                    want[i]
                );
            }
            // and M·q̈ + h gives the torque back
            for i in 0..DOF {
                let r: f64 = h[i] + (0..DOF).map(|j| m[i][j] * got[j]).sum::<f64>();
                assert!(
                    (r - tau[i]).abs() <= 1e-11 * (1.0 + tau[i].abs()),
                    "residual"
                );
            }
        }
    }

    #[test]
    fn every_lane_is_the_scalar_solve() {
        let robot = GeneratedRobot::Ur5;
        let states: Vec<_> = (0..4).map(state).collect();
        let evals: Vec<_> = states
            .iter()
            .map(|(q, qd, _)| robot.mass_matrix_and_bias(q, qd))
            .collect();
        let m: [[f64x4; DOF]; DOF] = std::array::from_fn(|i| {
            std::array::from_fn(|j| f64x4::from_lanes(|k| evals[k].0[i][j]))
        });
        let h = std::array::from_fn(|i| f64x4::from_lanes(|k| evals[k].1[i]));
        let tau = std::array::from_fn(|i| f64x4::from_lanes(|k| states[k].2[i]));
        let lanes = accelerations(&m, &tau, &h);
        for k in 0..4 {
            let one = accelerations(&evals[k].0, &states[k].2, &evals[k].1);
            for i in 0..DOF {
                assert_eq!(lanes[i].lane(k).to_bits(), one[i].to_bits());
            }
        }
    }
}
