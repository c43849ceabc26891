//! How stiff the plant is, and how many RK4 substeps per control period keep the digital-mode
//! integration stable and converged (docs/scenarios.md, "Substeps").
//!
//! In the digital mode the torque is held between samples, so the ODE RK4 integrates is the
//! plant alone, `ẋ = f(t, x; τ)`. Its stiffness is the spectral radius ρ of the Jacobian
//! `J = ∂f/∂x` (12×12): the rigid-body terms, and above all the friction slope
//! `∂τ_f/∂q̇ = F_v + F_c/v_s` (at q̇ = 0) divided by the joint inertia, which on a light wrist
//! reaches 10⁵ 1/s. RK4's stability region contains the left half-disc of radius 2.61: an explicit
//! step with `h·ρ > 2.0` (a 30 % margin) is refused as unstable. The automatic choice goes further
//! and takes `h·ρ ≤ 1.0`, where RK4 also resolves the fastest mode (its amplification per step is
//! within 2 % of e^{hλ}, against a factor 2 at h·ρ = 2), so a step-halving check finds the runs
//! converged to ~1e-9 rad even on a stiff friction mode.
//!
//! ρ is estimated numerically (central-difference Jacobian, eigenvalues by Schur decomposition)
//! at a bounded number of points along the reference, each at the reference velocity and at
//! rest (where the smoothed Coulomb slope is largest), with the torque held at the reference's
//! inverse dynamics. The cost does not grow with the run's duration.

use controllers::DOF;
use nalgebra::SMatrix;
use serde::Serialize;

use crate::plant::{Plant, STATE};
use crate::trajectory::{AnyTrajectory, Trajectory};

/// `h·ρ` allowed for RK4 (its stability region contains the left half-disc of radius 2.61).
pub const RK4_STABLE_H_RHO: f64 = 2.0;
/// `h·ρ` of the automatic substep choice: RK4 resolves the fastest mode, not only stays stable.
pub const RK4_ACCURATE_H_RHO: f64 = 1.0;
/// Points along the reference at which the Jacobian is evaluated (at most).
pub const STIFFNESS_POINTS: usize = 101;

/// The plant's stiffness along a run.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct StiffnessEstimate {
    /// Largest |λ| of ∂f/∂x over the points checked (1/s).
    pub spectral_radius: f64,
    /// Time of the reference point where it occurs (s).
    pub at_time: f64,
    /// Whether it occurs at rest (q̇ = 0) rather than at the reference velocity.
    pub at_rest: bool,
    /// Per joint, the largest friction slope over the inertia `(F_v + F_c/v_s)/M_jj` (1/s).
    pub friction_rate: [f64; DOF],
}

impl StiffnessEstimate {
    /// The joint with the largest friction rate, if friction is what dominates ρ (≥ half of it).
    pub fn dominant_friction_joint(&self) -> Option<usize> {
        let (j, r) =
            self.friction_rate
                .iter()
                .enumerate()
                .fold(
                    (0, 0.0_f64),
                    |(bj, br), (j, &r)| if r > br { (j, r) } else { (bj, br) },
                );
        (r >= 0.5 * self.spectral_radius && r > 0.0).then_some(j + 1)
    }

    /// Smallest RK4 substep count per period `T` (s) with `h·ρ ≤ RK4_STABLE_H_RHO` (stable).
    pub fn stable_substeps(&self, period: f64) -> u64 {
        substeps_for(self.spectral_radius * period, RK4_STABLE_H_RHO)
    }

    /// The automatic RK4 substep count per period `T` (s): the smallest with
    /// `h·ρ ≤ RK4_ACCURATE_H_RHO`.
    pub fn required_substeps(&self, period: f64) -> u64 {
        substeps_for(self.spectral_radius * period, RK4_ACCURATE_H_RHO)
    }

    /// `h·ρ` for `substeps` steps per period `T`.
    pub fn h_rho(&self, period: f64, substeps: u32) -> f64 {
        self.spectral_radius * period / f64::from(substeps.max(1))
    }
}

fn substeps_for(rho_t: f64, h_rho: f64) -> u64 {
    let n = (rho_t / h_rho).ceil();
    if n.is_finite() {
        (n as u64).max(1)
    } else {
        u64::MAX
    }
}

/// Estimates the plant's stiffness along `trajectory` over `[0, duration]` (see the module docs).
pub fn estimate_stiffness(
    plant: &Plant,
    trajectory: &AnyTrajectory,
    duration: f64,
    initial_offset: &[f64; DOF],
) -> StiffnessEstimate {
    // The reference is constant after its settle time: sample up to there, plus the end.
    let span = duration.min(trajectory.settle_time()).max(0.0);
    let mut times: Vec<f64> = (0..STIFFNESS_POINTS)
        .map(|k| span * k as f64 / (STIFFNESS_POINTS - 1) as f64)
        .collect();
    times.push(duration);
    let mut best = StiffnessEstimate {
        spectral_radius: 0.0,
        at_time: 0.0,
        at_rest: true,
        friction_rate: [0.0; DOF],
    };
    let friction_slope: [f64; DOF] = match &plant.friction {
        None => [0.0; DOF],
        Some(f) => std::array::from_fn(|i| f.viscous[i] + f.coulomb[i] / f.smoothing_velocity),
    };
    for (k, &t) in times.iter().enumerate() {
        let r = trajectory.sample(t);
        let mut q = r.q;
        if k == 0 {
            for i in 0..DOF {
                q[i] += initial_offset[i];
            }
        }
        let tau = plant.model.inverse_dynamics(&q, &r.qd, &r.qdd);
        let m = plant.model.mass_matrix(&q);
        for i in 0..DOF {
            let rate = friction_slope[i] / m[i][i];
            if rate.is_finite() && rate > best.friction_rate[i] {
                best.friction_rate[i] = rate;
            }
        }
        for at_rest in [false, true] {
            let qd = if at_rest { [0.0; DOF] } else { r.qd };
            let mut x = [0.0; STATE];
            x[..DOF].copy_from_slice(&q);
            x[DOF..].copy_from_slice(&qd);
            let rho = spectral_radius(&jacobian(plant, t, &x, &tau));
            if rho.is_finite() && rho > best.spectral_radius {
                best.spectral_radius = rho;
                best.at_time = t;
                best.at_rest = at_rest;
            }
        }
    }
    best
}

/// Central-difference Jacobian ∂f/∂x of the plant at `(t, x)` with the torque held.
fn jacobian(
    plant: &Plant,
    t: f64,
    x: &[f64; STATE],
    tau: &[f64; DOF],
) -> SMatrix<f64, STATE, STATE> {
    let mut j = SMatrix::<f64, STATE, STATE>::zeros();
    for c in 0..STATE {
        // Velocities: a step well inside the Coulomb smoothing band, so its slope is resolved.
        let h = if c < DOF {
            1e-7 * x[c].abs().max(1.0)
        } else {
            1e-7
        };
        let mut xp = *x;
        let mut xm = *x;
        xp[c] += h;
        xm[c] -= h;
        let fp = plant.derivative(t, &xp, tau);
        let fm = plant.derivative(t, &xm, tau);
        for r in 0..STATE {
            j[(r, c)] = (fp[r] - fm[r]) / (2.0 * h);
        }
    }
    j
}

/// Largest eigenvalue magnitude (NaN if the matrix is not finite).
fn spectral_radius(j: &SMatrix<f64, STATE, STATE>) -> f64 {
    if j.iter().any(|v| !v.is_finite()) {
        return f64::NAN;
    }
    j.complex_eigenvalues()
        .iter()
        .map(|z| z.norm())
        .fold(0.0, f64::max)
}

#[cfg(test)]
mod tests {
    /// RK4's stability function R(z) = 1 + z + z²/2 + z³/6 + z⁴/24.
    fn r(re: f64, im: f64) -> (f64, f64) {
        // Horner in complex arithmetic.
        let c = [1.0 / 24.0, 1.0 / 6.0, 0.5, 1.0, 1.0];
        let (mut a, mut b) = (0.0, 0.0);
        for k in c {
            let (na, nb) = (a * re - b * im + k, a * im + b * re);
            a = na;
            b = nb;
        }
        (a, b)
    }

    #[test]
    fn the_chosen_margin_is_inside_rk4_stability_region() {
        // |R(z)| ≤ 1 on the left half-disc of radius RK4_STABLE_H_RHO · 1.3.
        let radius = super::RK4_STABLE_H_RHO * 1.3;
        for k in 0..=720 {
            let th = std::f64::consts::FRAC_PI_2 + std::f64::consts::PI * k as f64 / 720.0;
            for m in 1..=50 {
                let rr = radius * m as f64 / 50.0;
                let (a, b) = r(rr * th.cos(), rr * th.sin());
                assert!(
                    a * a + b * b <= 1.0 + 1e-12,
                    "unstable at |z| = {rr}, arg = {th}"
                );
            }
        }
        // …and just past the real-axis boundary (−2.785) it is not.
        let (a, _) = r(-2.9, 0.0);
        assert!(a.abs() > 1.0);
    }
}
