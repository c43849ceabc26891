//! The truth model of the closed loop: rigid-body dynamics (possibly varied), joint friction,
//! an external disturbance torque, torque saturation, and the sensors.
//!
//! Plant (docs/controllers.md §0): `M(q)q̈ + C(q,q̇)q̇ + g(q) + τ_f(q̇) = τ + τ_d(t)`, state
//! `x = (q, q̇)` ∈ ℝ¹², so `ẋ = (q̇, FD(q, q̇, τ + τ_d(t) − τ_f(q̇)))`.

use std::f64::consts::TAU;

use controllers::{DOF, JointState, ModelEvaluation};
use rand::{Rng, SeedableRng, rngs::Xoshiro256PlusPlus};
use rand_distr::{Distribution, StandardNormal};

use crate::config::{DisturbanceSpec, Friction, SensorSpec};
use crate::model::RigidBodyModel;

/// Plant state dimension (q and q̇).
pub const STATE: usize = 2 * DOF;

/// External disturbance τ_d(t) (N·m), a deterministic function of time (so the adaptive
/// integrator sees a smooth right-hand side).
#[derive(Clone, Debug, PartialEq)]
pub enum Disturbance {
    /// No disturbance.
    None,
    /// `τ_d = torque` for t ≥ start.
    Step {
        /// N·m.
        torque: [f64; DOF],
        /// s.
        start: f64,
    },
    /// `τ_d,j = A_j sin(2πft + jΔφ)`.
    Sine {
        /// A (N·m).
        amplitude: [f64; DOF],
        /// 2πf (rad/s).
        omega: f64,
        /// Δφ (rad).
        phase_step: f64,
    },
    /// Band-limited noise: `τ_d,j = Σ_k a_j sin(2π f_k t + φ_kj)` with K stratified random
    /// frequencies `f_k ∈ (0, B]`, random phases and `a_j = rms_j·sqrt(2/K)` (so the RMS is
    /// `rms_j`); drawn once from the scenario seed.
    Noise {
        /// 2π f_k (rad/s).
        omegas: Vec<f64>,
        /// φ_kj (rad), K × 6.
        phases: Vec<[f64; DOF]>,
        /// a_j (N·m).
        amplitude: [f64; DOF],
    },
}

impl Disturbance {
    /// Builds the disturbance; `seed` fixes the noise realisation.
    pub fn new(spec: Option<&DisturbanceSpec>, seed: u64) -> Self {
        match spec {
            None => Disturbance::None,
            Some(DisturbanceSpec::Step { torque, start_time }) => Disturbance::Step {
                torque: *torque,
                start: *start_time,
            },
            Some(DisturbanceSpec::Sine {
                amplitude,
                frequency,
                phase_step,
            }) => Disturbance::Sine {
                amplitude: *amplitude,
                omega: TAU * frequency,
                phase_step: *phase_step,
            },
            Some(DisturbanceSpec::Noise {
                rms,
                bandwidth,
                components,
            }) => {
                // A stream independent of the sensor noise's.
                let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed ^ 0x6469_7374_7572_6221);
                let k = *components as usize;
                let mut uniform = || (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
                let omegas = (0..k)
                    .map(|i| TAU * bandwidth * (i as f64 + uniform().max(1e-9)) / k as f64)
                    .collect();
                let phases = (0..k)
                    .map(|_| std::array::from_fn(|_| TAU * uniform()))
                    .collect();
                let scale = (2.0 / k as f64).sqrt();
                Disturbance::Noise {
                    omegas,
                    phases,
                    amplitude: rms.map(|r| r * scale),
                }
            }
        }
    }

    /// τ_d(t) (N·m).
    #[inline]
    pub fn torque(&self, t: f64) -> [f64; DOF] {
        match self {
            Disturbance::None => [0.0; DOF],
            Disturbance::Step { torque, start } => {
                if t >= *start {
                    *torque
                } else {
                    [0.0; DOF]
                }
            }
            Disturbance::Sine {
                amplitude,
                omega,
                phase_step,
            } => std::array::from_fn(|j| amplitude[j] * (omega * t + j as f64 * phase_step).sin()),
            Disturbance::Noise {
                omegas,
                phases,
                amplitude,
            } => {
                let mut out = [0.0; DOF];
                for (w, ph) in omegas.iter().zip(phases) {
                    for j in 0..DOF {
                        out[j] += (w * t + ph[j]).sin();
                    }
                }
                std::array::from_fn(|j| amplitude[j] * out[j])
            }
        }
    }
}

/// The truth model.
#[derive(Clone, Debug)]
pub struct Plant {
    /// Rigid-body dynamics of the plant.
    pub model: RigidBodyModel,
    /// Joint friction, if any.
    pub friction: Option<Friction>,
    /// External disturbance.
    pub disturbance: Disturbance,
    /// τ_max (N·m).
    pub effort_limit: [f64; DOF],
    /// Whether commands are clamped to ±τ_max.
    pub saturation: bool,
}

impl Plant {
    /// Friction `τ_f = F_v ⊙ q̇ + F_c ⊙ tanh(q̇/v_s)` (N·m); tanh smooths the Coulomb
    /// discontinuity over |q̇| ≲ v_s.
    #[inline]
    pub fn friction_torque(&self, qd: &[f64; DOF]) -> [f64; DOF] {
        match &self.friction {
            None => [0.0; DOF],
            Some(f) => std::array::from_fn(|i| {
                f.viscous[i] * qd[i] + f.coulomb[i] * (qd[i] / f.smoothing_velocity).tanh()
            }),
        }
    }

    /// Applied torque: `clamp(τ, −τ_max, τ_max)` if saturation is on, else τ. The flag is true
    /// when at least one joint was clipped.
    #[inline]
    pub fn saturate(&self, tau: &[f64; DOF]) -> ([f64; DOF], bool) {
        if !self.saturation {
            return (*tau, false);
        }
        let mut clipped = false;
        let out = std::array::from_fn(|i| {
            let l = self.effort_limit[i];
            let v = tau[i].clamp(-l, l);
            clipped |= v != tau[i];
            v
        });
        (out, clipped)
    }

    /// The net torque `τ + τ_d(t) − τ_f(q̇)` (N·m) that drives the rigid body, for the applied
    /// torque `tau` at time `t` (s) and joint velocities `qd` (rad/s).
    #[inline]
    pub fn net_torque(&self, t: f64, qd: &[f64; DOF], tau: &[f64; DOF]) -> [f64; DOF] {
        let mut net = *tau;
        if !matches!(self.disturbance, Disturbance::None) {
            let d = self.disturbance.torque(t);
            for i in 0..DOF {
                net[i] += d[i];
            }
        }
        if self.friction.is_some() {
            let f = self.friction_torque(qd);
            for i in 0..DOF {
                net[i] -= f[i];
            }
        }
        net
    }

    /// `ẋ = (q̇, M⁻¹(τ + τ_d(t) − τ_f(q̇) − C q̇ − g))` for the applied torque `tau`.
    #[inline]
    pub fn derivative(&self, t: f64, x: &[f64; STATE], tau: &[f64; DOF]) -> [f64; STATE] {
        let (q, qd) = split(x);
        let net = self.net_torque(t, &qd, tau);
        let qdd = self.model.forward_dynamics(&q, &qd, &net);
        stack_state(&qd, &qdd)
    }

    /// [`Plant::derivative`] with the plant's M(q) and h(q, q̇) at `x` already evaluated
    /// (`model`, e.g. a controller's evaluation when its model is the plant's and it measured
    /// `x` exactly): `q̈ = M⁻¹(τ_net − h)` by the generator's tip-first U·D·Uᵀ solve
    /// ([`RigidBodyModel::accelerations`]), no model evaluation. `model` must be an evaluation
    /// of the plant's own model (its fixed code reads only the entries of M̂ its structure
    /// does not fix).
    #[inline]
    pub fn derivative_with_model(
        &self,
        t: f64,
        x: &[f64; STATE],
        tau: &[f64; DOF],
        model: &ModelEvaluation,
    ) -> [f64; STATE] {
        let (_, qd) = split(x);
        let net = self.net_torque(t, &qd, tau);
        let qdd = self
            .model
            .accelerations(&model.mass_matrix, &net, &model.bias);
        stack_state(&qd, &qdd)
    }
}

/// `(q, q̇)` of a plant state `x = (q, q̇)`.
#[inline(always)]
pub(crate) fn split<T: Copy>(x: &[T; STATE]) -> ([T; DOF], [T; DOF]) {
    (
        std::array::from_fn(|i| x[i]),
        std::array::from_fn(|i| x[DOF + i]),
    )
}

/// The state derivative `ẋ = (q̇, q̈)`.
#[inline(always)]
pub(crate) fn stack_state<T: Copy>(qd: &[T; DOF], qdd: &[T; DOF]) -> [T; STATE] {
    std::array::from_fn(|i| if i < DOF { qd[i] } else { qdd[i - DOF] })
}

/// The joint sensors: white Gaussian noise on q and q̇ (seeded), or q̇ estimated as a
/// first-order filtered backward difference of the measured q,
/// `q̇_m[k] = a q̇_m[k−1] + (1−a)(q_m[k] − q_m[k−1])/T`, `a = exp(−T/τ_v)`.
#[derive(Clone, Debug)]
pub struct Sensor {
    spec: SensorSpec,
    rng: Xoshiro256PlusPlus,
    period: f64,
    prev_q: Option<[f64; DOF]>,
    velocity: [f64; DOF],
}

impl Sensor {
    /// A sensor sampled with period `period` (s), noise drawn from `seed`.
    pub fn new(spec: SensorSpec, seed: u64, period: f64) -> Self {
        Self {
            spec,
            rng: Xoshiro256PlusPlus::seed_from_u64(seed),
            period,
            prev_q: None,
            velocity: [0.0; DOF],
        }
    }

    /// The measurement of the true state (q, q̇) at one sample.
    #[inline]
    pub fn measure(&mut self, q: &[f64; DOF], qd: &[f64; DOF]) -> JointState {
        if self.spec.is_ideal() {
            return JointState { q: *q, qd: *qd };
        }
        let mut m = JointState { q: *q, qd: *qd };
        if self.spec.q_std > 0.0 {
            for v in &mut m.q {
                let n: f64 = StandardNormal.sample(&mut self.rng);
                *v += self.spec.q_std * n;
            }
        }
        if self.spec.velocity_from_difference {
            match self.prev_q {
                None => self.velocity = *qd,
                Some(prev) => {
                    let a = (-self.period / self.spec.velocity_filter_time_constant).exp();
                    for i in 0..DOF {
                        let diff = (m.q[i] - prev[i]) / self.period;
                        self.velocity[i] = a * self.velocity[i] + (1.0 - a) * diff;
                    }
                }
            }
            self.prev_q = Some(m.q);
            m.qd = self.velocity;
        } else if self.spec.qd_std > 0.0 {
            for v in &mut m.qd {
                let n: f64 = StandardNormal.sample(&mut self.rng);
                *v += self.spec.qd_std * n;
            }
        }
        m
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn band_limited_noise_has_the_requested_rms_and_is_seeded() {
        let spec = DisturbanceSpec::Noise {
            rms: [2.0; DOF],
            bandwidth: 20.0,
            components: 64,
        };
        let d = Disturbance::new(Some(&spec), 7);
        assert_eq!(d, Disturbance::new(Some(&spec), 7));
        assert_ne!(d, Disturbance::new(Some(&spec), 8));
        let n = 200_000;
        let mut acc = 0.0;
        for k in 0..n {
            let v = d.torque(k as f64 * 1e-3)[0];
            acc += v * v;
        }
        let rms = (acc / n as f64).sqrt();
        assert!((rms - 2.0).abs() < 0.1, "rms {rms}");
    }

    #[test]
    fn sensor_noise_is_reproducible() {
        let spec = SensorSpec {
            q_std: 1e-4,
            qd_std: 1e-3,
            velocity_from_difference: false,
            velocity_filter_time_constant: 2e-3,
        };
        let mut a = Sensor::new(spec, 3, 1e-3);
        let mut b = Sensor::new(spec, 3, 1e-3);
        for _ in 0..10 {
            assert_eq!(
                a.measure(&[0.0; DOF], &[0.0; DOF]),
                b.measure(&[0.0; DOF], &[0.0; DOF])
            );
        }
    }
}
