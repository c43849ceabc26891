//! Computed-torque control: PD on the model-based feedback linearisation (the baseline).
//!
//! ```text
//! τ = M̂(q)·[q̈_d + Kd ⊙ ė + Kp ⊙ e] + ĥ(q, q̇),    e = q_d − q,  ė = q̇_d − q̇
//! ```
//!
//! With the exact model the closed loop is `ë + Kd ⊙ ė + Kp ⊙ e = −δ` per joint (δ the lumped
//! uncertainty as an acceleration, `docs/controllers.md` (U)), so a constant δ leaves
//! `e = −δ/Kp`. SMC with `K1 = 0` is this law with `Kp = K2Λ`, `Kd = K2 + Λ` (docs/controllers.md §1).

use serde::{Deserialize, Serialize};

use crate::gains::{self, GainError};
use crate::lane::Lane;
use crate::linearizing::{linearizing_torque, memoryless_steps};
use crate::{Controller, ControllerSignals, DOF, Dynamics, JointState, Reference};

/// Diagonal PD gains of the computed-torque law. TOML keys: `kp`, `kd`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case", deny_unknown_fields)]
pub struct ComputedTorqueGains {
    /// Position gain Kp per joint (1/s², ≥ 0).
    pub kp: [f64; DOF],
    /// Velocity gain Kd per joint (1/s, ≥ 0).
    pub kd: [f64; DOF],
}

impl ComputedTorqueGains {
    /// The PD the paper's SMC reduces to with K1 = 0: `Kp = K2Λ`, `Kd = K2 + Λ` with Λ = 3 s⁻¹
    /// and K2 = (7, 6, 8, 5, 3.5, 5) s⁻¹ (docs/controllers.md §1, "baseline for free"; §4 gain readings).
    pub fn paper() -> Self {
        let k2 = [7.0, 6.0, 8.0, 5.0, 3.5, 5.0];
        let lambda = 3.0;
        Self {
            kp: k2.map(|k| k * lambda),
            kd: k2.map(|k| k + lambda),
        }
    }

    /// Critically damped at ω_n = 20 rad/s on every joint: `Kp = ω_n² = 400 s⁻²`,
    /// `Kd = 2ω_n = 40 s⁻¹`.
    ///
    /// Justification: a bounded lumped uncertainty |δ_i| ≤ d̄_i leaves |e_i| ≲ d̄_i/ω_n², so the
    /// gain should be as high as the actuators allow. The binding limit is the N1 start: the
    /// feedback acceleration is `Kp·e = 20 rad/s²` at the 0.05 rad offsets, ≈ 54 N·m on joint 1
    /// (M₁₁ ≈ 2.6 kg·m²); ω_n ≈ 28 rad/s would already use the whole 150 N·m. The bandwidth is far
    /// below the 1 kHz sample rate (`Kd·T = 0.04`). Against the `tuned` SMC design bound
    /// d̄ ≈ (34, 19, 37, 56, 123, 1953) rad/s² this predicts `|e| ≲ d̄/400`.
    pub fn tuned() -> Self {
        Self {
            kp: [400.0; DOF],
            kd: [40.0; DOF],
        }
    }

    /// Checks that both gains are finite and ≥ 0.
    pub fn validate(&self) -> Result<(), GainError> {
        gains::nonnegative("kp", &self.kp)?;
        gains::nonnegative("kd", &self.kd)
    }
}

/// Computed-torque (inverse-dynamics PD) controller over the believed model `M`.
#[derive(Clone, Debug)]
pub struct ComputedTorque<M> {
    model: M,
    gains: ComputedTorqueGains,
    signals: ControllerSignals,
}

impl<M: Dynamics> ComputedTorque<M> {
    /// Builds the controller after validating `gains`.
    pub fn new(model: M, gains: ComputedTorqueGains) -> Result<Self, GainError> {
        gains.validate()?;
        Ok(Self {
            model,
            gains,
            signals: ControllerSignals::default(),
        })
    }

    /// The gains in use.
    pub fn gains(&self) -> &ComputedTorqueGains {
        &self.gains
    }
}

impl<M: Dynamics> ComputedTorque<M> {
    /// The law (memoryless): τ and its signals for one state.
    fn evaluate(
        &self,
        state: &JointState,
        reference: &Reference,
        signals: &mut ControllerSignals,
    ) -> [f64; DOF] {
        let g = &self.gains;
        let v_fb = std::array::from_fn(|i| {
            let e = reference.q[i] - state.q[i];
            let ed = reference.qd[i] - state.qd[i];
            pd_feedback(g.kp[i], g.kd[i], e, ed)
        });
        linearizing_torque(&self.model, state, &reference.qdd, &v_fb, signals)
    }
}

/// The PD feedback acceleration `Kd·ė + Kp·e` (rad/s²) of one joint, lane-wise.
#[inline(always)]
pub(crate) fn pd_feedback<T: Lane>(kp: T, kd: T, e: T, ed: T) -> T {
    kd * ed + kp * e
}

impl<M: Dynamics> Controller for ComputedTorque<M> {
    fn name(&self) -> &str {
        "computed-torque"
    }

    memoryless_steps! {
        /// `τ = M̂(q̈_d + Kd ė + Kp e) + ĥ`. Signals: `tau_equivalent = M̂ q̈_d + ĥ` (feed-forward and
        /// linearisation), `tau_switching = M̂(Kd ė + Kp e)` (the PD feedback); s, ṡ, k1 are 0.
    }

    fn signals(&self) -> &ControllerSignals {
        &self.signals
    }

    fn reset(&mut self) {
        self.signals = ControllerSignals::default();
    }
}
