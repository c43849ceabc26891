//! Nonsingular terminal sliding-mode control (\[FYM\] 2002 / \[YYSM\] 2005 continuous form, docs/controllers.md §2).
//!
//! ```text
//! s = e + B ⊙ sig(ė, Γ)                                                (rad)
//! τ = M̂(q)·[q̈_d + (BΓ)⁻¹ ⊙ sig(ė, 2−Γ) + K1 ⊙ sw(s; φ) + K2 ⊙ s] + ĥ(q, q̇)
//! ```
//!
//! β_i > 0 (rad^{1−γ}·s^γ), 1 < γ_i < 2, K1 in rad/s², K2 in 1/s², φ in rad. The closed loop is
//! `ṡ = −ψ(ė) ⊙ (K1 ⊙ sw(s) + K2 ⊙ s + δ)` with `ψ_i = β_iγ_i|ė_i|^{γ_i−1} ≥ 0`. The law is
//! computed only through `sig(ė, γ)` and `sig(ė, 2−γ)` (both 0 at ė = 0, never a division by
//! `|ė|^{γ−1}`), so it is finite everywhere, including `e = ė = 0` exactly.
//!
//! Optional regularisation (docs/controllers.md §2, numerics item 4): for `|ė_i| < ε_i` the term
//! `sig(ė_i, 2−γ_i)` is replaced by `ė_i·ε_i^{1−γ_i}` (continuous at ε, Lipschitz at 0). With
//! [`Regularization::Auto`], `ε_i = (2T/(β_iγ_i))^{1/(γ_i−1)}`, so the local damping gain times
//! the sample period T is 0.5.

use serde::{Deserialize, Serialize};

use crate::gains::{self, GainError};
use crate::lane::{AllJoints, Joints, Lane, Spread, joint_array, joints};
use crate::linearizing::{linearizing_torque, memoryless_steps};
use crate::smc::TUNED_K1;
use crate::switching::sig_pair;
use crate::{Controller, ControllerSignals, DOF, Dynamics, JointState, Reference, Switching};

/// Default controller sample period T (s): 1 kHz.
pub const DEFAULT_SAMPLE_PERIOD: f64 = 1e-3;

fn default_sample_period() -> f64 {
    DEFAULT_SAMPLE_PERIOD
}

/// Regularisation of the equivalent term near ė = 0. TOML: `"off"`, `"auto"` or
/// `{ epsilon = [..6 values in rad/s..] }`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case", deny_unknown_fields)]
pub enum Regularization {
    /// Paper-literal: the bare `sig(ė, 2−γ)` (non-Lipschitz at ė = 0; limit-cycles when sampled).
    #[default]
    Off,
    /// `ε_i = (2T/(β_iγ_i))^{1/(γ_i−1)}` from the sample period T.
    Auto,
    /// Explicit `ε_i ≥ 0` per joint (rad/s); 0 disables it on that joint.
    Epsilon([f64; DOF]),
}

impl Regularization {
    /// The per-joint ε (rad/s) this setting gives for β, γ and the sample period T (s).
    pub fn epsilon(&self, beta: &[f64; DOF], gamma: &[f64; DOF], sample_period: f64) -> [f64; DOF] {
        match *self {
            Regularization::Off => [0.0; DOF],
            Regularization::Auto => std::array::from_fn(|i| {
                (2.0 * sample_period / (beta[i] * gamma[i])).powf(1.0 / (gamma[i] - 1.0))
            }),
            Regularization::Epsilon(eps) => eps,
        }
    }
}

/// Gains of the NTSM law. TOML keys: `beta`, `gamma`, `k1`, `k2`, `switching`, `phi`,
/// `regularization` (default `"off"`), `sample-period` (s, default 0.001).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case", deny_unknown_fields)]
pub struct NtsmGains {
    /// Surface coefficient β per joint (rad^{1−γ}·s^γ, > 0).
    pub beta: [f64; DOF],
    /// Surface exponent γ per joint (1 < γ < 2).
    pub gamma: [f64; DOF],
    /// Switching gain K1 per joint (rad/s², ≥ 0).
    pub k1: [f64; DOF],
    /// Proportional reaching gain K2 per joint (1/s², ≥ 0).
    pub k2: [f64; DOF],
    /// Switching function `sw`.
    pub switching: Switching,
    /// Width φ of `sw` per joint (rad, > 0 unless `switching = "sgn"`).
    pub phi: [f64; DOF],
    /// Regularisation of `sig(ė, 2−γ)` near ė = 0.
    #[serde(default)]
    pub regularization: Regularization,
    /// Controller sample period T (s, > 0); used by `Regularization::Auto`.
    #[serde(default = "default_sample_period")]
    pub sample_period: f64,
}

/// The paper's surface β (docs/controllers.md §4 reading: β₁, β₂ uncertain).
pub(crate) const PAPER_BETA: [f64; DOF] = [0.2, 0.21, 0.55, 0.62, 0.49, 0.32];
/// The paper's surface γ (docs/controllers.md §4 reading; γ₃ unreadable, 1.75 midway).
pub(crate) const PAPER_GAMMA: [f64; DOF] = [1.88, 1.88, 1.75, 1.65, 1.48, 1.40];
/// The paper's K2 (1/s²), read with confidence.
pub(crate) const PAPER_K2: [f64; DOF] = [10.0, 9.0, 13.0, 3.0, 32.0, 43.0];
/// k1_ref: the paper's SMC K1 (rad/s²), the reference switching authority for NTSM/FGSTSM.
pub(crate) const PAPER_K1_REF: [f64; DOF] = [19.0, 16.0, 18.0, 18.0, 18.0, 18.0];

impl NtsmGains {
    /// Paper-literal NTSM: β, γ, K2 of docs/controllers.md §4, K1 = k1_ref = (19, 16, 18, 18, 18, 18) rad/s²,
    /// `tanh(S)` (φ = 1 rad), no regularisation, T = 1 ms.
    ///
    /// Expect crawling from an initial offset (docs/controllers.md §2: ≈ 6·10⁻³ rad/s at |s| = 0.05 rad) and
    /// limit-cycling of the equivalent term near ė = 0 (γ close to 2).
    pub fn paper() -> Self {
        Self {
            beta: PAPER_BETA,
            gamma: PAPER_GAMMA,
            k1: PAPER_K1_REF,
            k2: PAPER_K2,
            switching: Switching::Tanh,
            phi: [1.0; DOF],
            regularization: Regularization::Off,
            sample_period: DEFAULT_SAMPLE_PERIOD,
        }
    }

    /// Improved NTSM: the paper's surface (β, γ) and K2 with docs/controllers.md's corrections and K1 from
    /// the d̄ bound.
    ///
    /// * `K1 = 1.25·d̄` = [`crate::TUNED_K1`] for τ̄ = (2.5, 2.5, 2.5, 0.25, 0.25, 0.25) N·m
    ///   (the reasoning is in `SmcGains::tuned`): the reaching condition `k1 > d̄` holds with
    ///   25 % margin for that disturbance.
    /// * `tanh(s/φ)` with φ = 0.01 rad instead of 1 rad (removes the crawl, docs/controllers.md §2 "Tuning"),
    ///   widened to `φ_i = k1_i/5000 s⁻²` where that is larger (joints 4–6), so the layer's
    ///   position gain `k1/φ` stays ≤ 5000 s⁻² (ω ≈ 71 rad/s, ω·T ≈ 0.07 at 1 kHz): with
    ///   φ = 0.01 rad the wrist's k1/φ = 2.4·10⁵ s⁻² limit-cycles at the sample rate.
    /// * `Regularization::Auto` at T = 1 ms: removes the limit cycle of `sig(ė, 2−γ)`.
    ///
    /// Predicted band under the design disturbance: `|s_i| ≤ Δ_i = φ_i·artanh(d̄_i/k1_i) =
    /// 1.10·φ_i`, hence `|e_i| ≤ 2Δ_i` (0.022 rad on joints 1–3); exact convergence without one.
    pub fn tuned() -> Self {
        Self::tuned_for(&TUNED_K1)
    }

    /// [`Self::tuned`] designed for another model: `k1` = 1.25·d̄ of that model (rad/s²); φ
    /// follows from it by the same rule.
    pub fn tuned_for(k1: &[f64; DOF]) -> Self {
        Self {
            beta: PAPER_BETA,
            gamma: PAPER_GAMMA,
            k1: *k1,
            k2: PAPER_K2,
            switching: Switching::Tanh,
            phi: tuned_phi(k1),
            regularization: Regularization::Auto,
            sample_period: DEFAULT_SAMPLE_PERIOD,
        }
    }

    /// Checks β > 0, γ ∈ (1, 2), K1, K2 ≥ 0, φ > 0 (if used), ε ≥ 0 and T > 0.
    pub fn validate(&self) -> Result<(), GainError> {
        gains::nonnegative("k1", &self.k1)?;
        validate_terminal(
            &self.beta,
            &self.gamma,
            &self.k2,
            self.switching,
            &self.phi,
            &self.regularization,
            self.sample_period,
        )
    }
}

/// Tanh width of the tuned NTSM/FGSTSM presets: `max(0.01 rad, k1/5000 s⁻²)` per joint.
pub(crate) fn tuned_phi(k1: &[f64; DOF]) -> [f64; DOF] {
    k1.map(|k| (k / 5000.0).max(0.01))
}

/// Validation shared by NTSM and FGSTSM (everything except K1).
pub(crate) fn validate_terminal(
    beta: &[f64; DOF],
    gamma: &[f64; DOF],
    k2: &[f64; DOF],
    switching: Switching,
    phi: &[f64; DOF],
    regularization: &Regularization,
    sample_period: f64,
) -> Result<(), GainError> {
    gains::positive("beta", beta)?;
    gains::gamma_in_range(gamma)?;
    gains::nonnegative("k2", k2)?;
    gains::switching(switching, phi)?;
    gains::scalar_in_open(
        "sample-period",
        sample_period,
        0.0,
        f64::INFINITY,
        "T > 0 (s)",
    )?;
    if let Regularization::Epsilon(eps) = regularization {
        gains::nonnegative("regularization.epsilon", eps)?;
    }
    Ok(())
}

/// Constants of the terminal surface of one joint (`T = f64`, or one joint splat over a batch of
/// states) or of all six joints in lanes (`T = Joints`).
#[derive(Clone, Copy, Debug)]
pub(crate) struct SurfaceConstants<T> {
    beta: T,
    gamma: T,
    inv_beta_gamma: T,
    /// Regularisation threshold ε (rad/s); 0 = off.
    eps: T,
    /// ε^{1−γ} (0 when ε = 0).
    slope: T,
}

impl<T: Lane> SurfaceConstants<T> {
    /// `(s, a)`: `s = e + β sig(ė, γ)` (rad) and the equivalent acceleration
    /// `a = (βγ)⁻¹·sig_ε(ė, 2−γ)` (rad/s²). Finite for every finite input; lane-wise and
    /// branch-free: one `ln` and one `exp` give both powers ([`sig_pair`]), and inside the band
    /// |ė| < ε the linear `ė·ε^{1−γ}` replaces `sig(ė, 2−γ)` by a select.
    #[inline(always)]
    pub(crate) fn evaluate(&self, e: T, ed: T) -> (T, T) {
        let (sig_gamma, sig_two_minus_gamma) = sig_pair(ed, self.gamma);
        let sig_eq = T::select(ed.abs().lt(self.eps), ed * self.slope, sig_two_minus_gamma);
        (e + self.beta * sig_gamma, self.inv_beta_gamma * sig_eq)
    }
}

impl SurfaceConstants<[f64; DOF]> {
    /// The per-joint constants spread over lanes as `how` says.
    pub(crate) fn spread<T, S: Spread<T>>(&self, how: &S) -> SurfaceConstants<T> {
        SurfaceConstants {
            beta: how.spread(&self.beta),
            gamma: how.spread(&self.gamma),
            inv_beta_gamma: how.spread(&self.inv_beta_gamma),
            eps: how.spread(&self.eps),
            slope: how.spread(&self.slope),
        }
    }
}

/// The terminal surface `s = e + B ⊙ sig(ė, Γ)` and the equivalent term of NTSM and FGSTSM.
#[derive(Clone, Debug)]
pub(crate) struct TerminalSurface {
    per_joint: SurfaceConstants<[f64; DOF]>,
}

impl TerminalSurface {
    /// Builds the constants (inputs already validated).
    pub(crate) fn new(
        beta: &[f64; DOF],
        gamma: &[f64; DOF],
        regularization: &Regularization,
        sample_period: f64,
    ) -> Self {
        let eps = regularization.epsilon(beta, gamma, sample_period);
        let per_joint = SurfaceConstants {
            beta: *beta,
            gamma: *gamma,
            inv_beta_gamma: std::array::from_fn(|i| 1.0 / (beta[i] * gamma[i])),
            eps,
            slope: std::array::from_fn(|i| {
                if eps[i] > 0.0 {
                    eps[i].powf(1.0 - gamma[i])
                } else {
                    0.0
                }
            }),
        };
        Self { per_joint }
    }

    /// The per-joint constants.
    pub(crate) fn per_joint(&self) -> &SurfaceConstants<[f64; DOF]> {
        &self.per_joint
    }

    /// Regularisation thresholds ε in use (rad/s).
    pub(crate) fn epsilon(&self) -> &[f64; DOF] {
        &self.per_joint.eps
    }

    /// Diagnostic `ψ_i = β_iγ_i|ė_i|^{γ_i−1}` (≥ 0, finite; never used as a divisor).
    pub(crate) fn psi(&self, ed: &[f64; DOF]) -> [f64; DOF] {
        let c = &self.per_joint;
        std::array::from_fn(|i| c.beta[i] * c.gamma[i] * ed[i].abs().powf(c.gamma[i] - 1.0))
    }
}

/// The NTSM law's constants of one joint or of all joints in lanes.
#[derive(Clone, Copy, Debug)]
pub(crate) struct NtsmConstants<T> {
    surface: SurfaceConstants<T>,
    k1: T,
    k2: T,
    inv_phi: T,
}

impl NtsmConstants<[f64; DOF]> {
    /// The law's constants of `gains` (validated) over their `surface`.
    pub(crate) fn new(gains: &NtsmGains, surface: &TerminalSurface) -> Self {
        Self {
            surface: *surface.per_joint(),
            k1: gains.k1,
            k2: gains.k2,
            inv_phi: gains::reciprocal(&gains.phi),
        }
    }

    /// The per-joint constants spread over lanes as `how` says.
    pub(crate) fn spread<T, S: Spread<T>>(&self, how: &S) -> NtsmConstants<T> {
        NtsmConstants {
            surface: self.surface.spread(how),
            k1: how.spread(&self.k1),
            k2: how.spread(&self.k2),
            inv_phi: how.spread(&self.inv_phi),
        }
    }
}

impl<T: Lane> NtsmConstants<T> {
    /// `(s, v_eq, v_sw)` from `e`, `ė` and `q̈_d`: the surface (rad), the equivalent
    /// acceleration `q̈_d + (βγ)⁻¹ sig_ε(ė, 2−γ)` and the switching acceleration
    /// `k1·sw(s; φ) + k2·s` (rad/s²).
    #[inline(always)]
    pub(crate) fn accelerations(&self, switching: Switching, e: T, ed: T, qdd: T) -> (T, T, T) {
        let (s, a) = self.surface.evaluate(e, ed);
        let v_sw = self.k1 * switching.eval(s, self.inv_phi) + self.k2 * s;
        (s, qdd + a, v_sw)
    }
}

/// Nonsingular terminal sliding-mode controller over the believed model `M`.
#[derive(Clone, Debug)]
pub struct Ntsm<M> {
    model: M,
    gains: NtsmGains,
    surface: TerminalSurface,
    joints: NtsmConstants<Joints>,
    signals: ControllerSignals,
}

impl<M: Dynamics> Ntsm<M> {
    /// Builds the controller after validating `gains`.
    pub fn new(model: M, gains: NtsmGains) -> Result<Self, GainError> {
        gains.validate()?;
        let surface = TerminalSurface::new(
            &gains.beta,
            &gains.gamma,
            &gains.regularization,
            gains.sample_period,
        );
        let joints = NtsmConstants::new(&gains, &surface).spread(&AllJoints);
        let signals = ControllerSignals::at_rest(gains.k1);
        Ok(Self {
            model,
            joints,
            gains,
            surface,
            signals,
        })
    }

    /// The gains in use.
    pub fn gains(&self) -> &NtsmGains {
        &self.gains
    }

    /// Regularisation thresholds ε in use (rad/s; 0 where off).
    pub fn epsilon(&self) -> &[f64; DOF] {
        self.surface.epsilon()
    }

    /// Diagnostic `ψ(ė) = B ⊙ Γ ⊙ |ė|^{Γ−1}` (the factor of the realised reaching law).
    pub fn psi(&self, ed: &[f64; DOF]) -> [f64; DOF] {
        self.surface.psi(ed)
    }
}

impl<M: Dynamics> Ntsm<M> {
    /// The law (memoryless): τ and its signals for one state, all joints at once in lanes.
    fn evaluate(
        &self,
        state: &JointState,
        reference: &Reference,
        signals: &mut ControllerSignals,
    ) -> [f64; DOF] {
        let e: [f64; DOF] = std::array::from_fn(|i| reference.q[i] - state.q[i]);
        let ed: [f64; DOF] = std::array::from_fn(|i| reference.qd[i] - state.qd[i]);
        let (s, v_eq, v_sw) = self.joints.accelerations(
            self.gains.switching,
            joints(&e),
            joints(&ed),
            joints(&reference.qdd),
        );
        signals.s = joint_array(s);
        linearizing_torque(
            &self.model,
            state,
            &joint_array(v_eq),
            &joint_array(v_sw),
            signals,
        )
    }
}

impl<M: Dynamics> Controller for Ntsm<M> {
    fn name(&self) -> &str {
        "ntsm"
    }

    memoryless_steps! {
        /// One NTSM step. Signals: `s` (rad), `k1` (constant),
        /// `tau_equivalent = M̂(q̈_d + (BΓ)⁻¹ sig(ė, 2−Γ)) + ĥ`, `tau_switching = M̂(K1 sw(s) + K2 s)`;
        /// `s_dot` is 0.
    }

    fn signals(&self) -> &ControllerSignals {
        &self.signals
    }

    fn reset(&mut self) {
        self.signals = ControllerSignals::at_rest(self.gains.k1);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lane::OneJoint;

    #[test]
    fn auto_epsilon_matches_note_values() {
        // docs/controllers.md §2 numerics item 4: at 1 kHz with the paper's β/γ,
        // ε ≈ (2.6e-3, 2.5e-3, 2.7e-4, 6.8e-5, 4.7e-6, 1.3e-6) rad/s.
        let eps = Regularization::Auto.epsilon(&PAPER_BETA, &PAPER_GAMMA, 1e-3);
        let documented = [2.6e-3, 2.5e-3, 2.7e-4, 6.8e-5, 4.7e-6, 1.3e-6];
        for i in 0..DOF {
            assert!(
                (eps[i] / documented[i] - 1.0).abs() < 0.05,
                "joint {}: {} vs {}",
                i + 1,
                eps[i],
                documented[i]
            );
        }
    }

    #[test]
    fn regularized_damping_gain_times_period_is_half() {
        let t = 1e-3;
        let surface = TerminalSurface::new(&PAPER_BETA, &PAPER_GAMMA, &Regularization::Auto, t);
        for i in 0..DOF {
            let ed = 0.5 * surface.epsilon()[i];
            let (_, a) = surface.per_joint().spread(&OneJoint(i)).evaluate(0.0, ed);
            assert!(((a / ed) * t - 0.5).abs() < 1e-9);
        }
    }

    #[test]
    fn surface_at_origin_is_exactly_zero() {
        let surface = TerminalSurface::new(&PAPER_BETA, &PAPER_GAMMA, &Regularization::Off, 1e-3);
        for i in 0..DOF {
            for (e, ed) in [(0.0, 0.0), (-0.0, -0.0), (0.0, -0.0)] {
                let joint: SurfaceConstants<f64> = surface.per_joint().spread(&OneJoint(i));
                assert_eq!(joint.evaluate(e, ed), (0.0, 0.0));
            }
        }
    }
}
