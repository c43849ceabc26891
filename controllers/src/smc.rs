//! Conventional sliding-mode control on the linear surface `s = ė + Λe` (\[SL\] ch. 7, docs/controllers.md §1).
//!
//! ```text
//! s = ė + Λ ⊙ e                                   (rad/s)
//! τ = M̂(q)·[q̈_d + Λ ⊙ ė + K1 ⊙ sw(s; φ) + K2 ⊙ s] + ĥ(q, q̇)
//! ```
//!
//! With the exact model the closed loop is `ṡ = −K1 ⊙ sw(s) − K2 ⊙ s − δ`; with `Sgn` and
//! `k1_i > d̄_i` the surface is reached in finite time, after which `e` decays as `e^{−λt}`
//! (asymptotic only: ln 10/λ per decade). With `Sat` the error settles to
//! `|e_i| ≤ d̄_i/((k1_i/φ_i + k2_i)·λ_i)`; a ZOH loop at period T needs `(k1/φ + k2)·T ≲ 0.5`.

use serde::{Deserialize, Serialize};

use crate::gains::{self, GainError};
use crate::lane::Lane;
use crate::linearizing::{linearizing_torque, memoryless_steps};
use crate::{Controller, ControllerSignals, DOF, Dynamics, JointState, Reference, Switching};

/// Switching gain of the `tuned` presets (rad/s²): `1.25·d̄` for τ̄ = (2.5, 2.5, 2.5, 0.25, 0.25,
/// 0.25) N·m along the study's trajectory on the generated UR5 (see [`SmcGains::tuned`]).
pub const TUNED_K1: [f64; DOF] = [43.0, 23.0, 46.0, 70.0, 153.0, 2440.0];

/// Gains of the SMC law. TOML keys: `lambda`, `k1`, `k2`, `switching`, `phi`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case", deny_unknown_fields)]
pub struct SmcGains {
    /// Surface slope Λ per joint (1/s, > 0).
    pub lambda: [f64; DOF],
    /// Switching gain K1 per joint (rad/s², ≥ 0).
    pub k1: [f64; DOF],
    /// Proportional reaching gain K2 per joint (1/s, ≥ 0).
    pub k2: [f64; DOF],
    /// Switching function `sw`.
    pub switching: Switching,
    /// Width φ of `sw` per joint (rad/s, > 0 unless `switching = "sgn"`).
    pub phi: [f64; DOF],
}

impl SmcGains {
    /// The paper's SMC as read in docs/controllers.md §4: Λ = 3 s⁻¹, K1 = (19, 16, 18, 18, 18, 18) rad/s²,
    /// K2 = (7, 6, 8, 5, 3.5, 5) s⁻¹, the discontinuous `Sgn` of the study's chattering figure
    /// (φ = 0.05 rad/s is stored for switching to `Sat` but unused by `Sgn`).
    pub fn paper() -> Self {
        Self {
            lambda: [3.0; DOF],
            k1: [19.0, 16.0, 18.0, 18.0, 18.0, 18.0],
            k2: [7.0, 6.0, 8.0, 5.0, 3.5, 5.0],
            switching: Switching::Sgn,
            phi: [0.05; DOF],
        }
    }

    /// Boundary-layer SMC designed from the d̄ bound, the torque limits and the 1 kHz sampling limit.
    ///
    /// * `K1 = 1.25·d̄` ([`TUNED_K1`]) for the design torque bound τ̄ = (2.5, 2.5, 2.5, 0.25,
    ///   0.25, 0.25) N·m, half docs/controllers.md's D1 amplitude. On the generated UR5 model along the
    ///   study's trajectory, [`crate::acceleration_bound`] gives d̄ ≈ (34.0, 18.7, 37.0, 55.7, 123,
    ///   1953) rad/s² for it. (The wrist entries are far above the prototype figures of docs/controllers.md values because
    ///   `robots/ur5.toml` has no motor-side inertia: M₆₆ ≈ 1.3·10⁻⁴ kg·m².) Half of D1 is the
    ///   largest design fraction tried (0.1, 0.2, 0.3, 0.5, 1) whose K1 keeps the N1 peak torque
    ///   inside the UR5 limits; the full amplitude would need ≈ 224 N·m on joint 1.
    /// * `φ_i = k1_i/400 s⁻¹`, so the layer's linear gain `k1/φ + k2 = 405 s⁻¹` gives
    ///   `(k1/φ + k2)·T = 0.405 < 0.5` at T = 1 ms (discrete stability, docs/controllers.md §1 "Sampling").
    /// * Λ = 5 s⁻¹ (ln 10/λ = 0.46 s per decade instead of 0.77 s), K2 = 5 s⁻¹.
    ///
    /// Predicted steady band under the design disturbance: `|s_i| ≤ d̄_i/405`, `|e_i| ≤ d̄_i/2025`.
    pub fn tuned() -> Self {
        Self::tuned_for(&TUNED_K1)
    }

    /// [`Self::tuned`] designed for another model: `k1` = 1.25·d̄ of that model for the same
    /// τ̄ (rad/s²); φ, Λ and K2 follow from it by the same rules.
    pub fn tuned_for(k1: &[f64; DOF]) -> Self {
        Self {
            lambda: [5.0; DOF],
            k1: *k1,
            k2: [5.0; DOF],
            switching: Switching::Sat,
            phi: k1.map(|k| (k / 400.0).max(1e-6)),
        }
    }

    /// Checks Λ > 0, K1 ≥ 0, K2 ≥ 0, φ > 0 (if used) and the switching exponent.
    pub fn validate(&self) -> Result<(), GainError> {
        gains::positive("lambda", &self.lambda)?;
        gains::nonnegative("k1", &self.k1)?;
        gains::nonnegative("k2", &self.k2)?;
        gains::switching(self.switching, &self.phi)
    }
}

/// Sliding-mode controller on `s = ė + Λe` over the believed model `M`.
#[derive(Clone, Debug)]
pub struct Smc<M> {
    model: M,
    gains: SmcGains,
    inv_phi: [f64; DOF],
    signals: ControllerSignals,
}

impl<M: Dynamics> Smc<M> {
    /// Builds the controller after validating `gains`.
    pub fn new(model: M, gains: SmcGains) -> Result<Self, GainError> {
        gains.validate()?;
        let inv_phi = gains::reciprocal(&gains.phi);
        let signals = ControllerSignals::at_rest(gains.k1);
        Ok(Self {
            model,
            gains,
            inv_phi,
            signals,
        })
    }

    /// The gains in use.
    pub fn gains(&self) -> &SmcGains {
        &self.gains
    }
}

impl<M: Dynamics> Smc<M> {
    /// The law (memoryless): τ and its signals for one state.
    fn evaluate(
        &self,
        state: &JointState,
        reference: &Reference,
        signals: &mut ControllerSignals,
    ) -> [f64; DOF] {
        let g = &self.gains;
        let mut v_eq = [0.0; DOF];
        let mut v_sw = [0.0; DOF];
        for i in 0..DOF {
            let e = reference.q[i] - state.q[i];
            let ed = reference.qd[i] - state.qd[i];
            let (s, eq, sw) = smc_accelerations(
                (g.lambda[i], g.k1[i], g.k2[i], self.inv_phi[i]),
                g.switching,
                e,
                ed,
                reference.qdd[i],
            );
            signals.s[i] = s;
            v_eq[i] = eq;
            v_sw[i] = sw;
        }
        linearizing_torque(&self.model, state, &v_eq, &v_sw, signals)
    }
}

/// One joint of the SMC law, lane-wise: `(s, v_eq, v_sw)` with `s = ė + λe` (rad/s),
/// `v_eq = q̈_d + λė` and `v_sw = k1·sw(s; φ) + k2·s` (rad/s²); `(λ, k1, k2, 1/φ)` are the
/// joint's gains.
#[inline(always)]
pub(crate) fn smc_accelerations<T: Lane>(
    (lambda, k1, k2, inv_phi): (T, T, T, T),
    switching: Switching,
    e: T,
    ed: T,
    qdd: T,
) -> (T, T, T) {
    let s = ed + lambda * e;
    (
        s,
        qdd + lambda * ed,
        k1 * switching.eval(s, inv_phi) + k2 * s,
    )
}

impl<M: Dynamics> Controller for Smc<M> {
    fn name(&self) -> &str {
        "smc"
    }

    memoryless_steps! {
        /// One SMC step. Signals: `s` (rad/s), `k1` (constant), `tau_equivalent = M̂(q̈_d + Λė) + ĥ`,
        /// `tau_switching = M̂(K1 sw(s) + K2 s)`; `s_dot` is 0.
    }

    fn signals(&self) -> &ControllerSignals {
        &self.signals
    }

    fn reset(&mut self) {
        self.signals = ControllerSignals::at_rest(self.gains.k1);
    }
}
