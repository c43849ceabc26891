//! The study's open-loop checks as laws: zero torque (the free fall of its Fig. 6) and gravity
//! compensation (the hold of its Fig. 7).
//!
//! ```text
//! zero-torque:           τ = 0
//! gravity-compensation:  τ = ĝ(q)        (the believed model's gravity torque, N·m)
//! ```
//!
//! Neither uses the reference. Started at rest, a frictionless arm under zero torque falls and
//! conserves its mechanical energy ½q̇ᵀMq̇ + V(q); under gravity compensation with the exact model
//! it stays where it started (q̈ = M⁻¹(ĝ − g) = 0), and with a wrong model it drifts.

use serde::{Deserialize, Serialize};

use crate::linearizing::memoryless_steps;
use crate::{Controller, ControllerSignals, DOF, Dynamics, JointState, Reference};

/// The (empty) settings of an open-loop law: TOML accepts `law` and `preset` only.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case", deny_unknown_fields)]
pub struct OpenLoopSettings {}

/// τ = 0. Signals are all 0.
#[derive(Clone, Debug, Default)]
pub struct ZeroTorque {
    signals: ControllerSignals,
}

impl ZeroTorque {
    /// The zero-torque law.
    pub fn new() -> Self {
        Self::default()
    }

    fn evaluate(
        &self,
        _state: &JointState,
        _reference: &Reference,
        signals: &mut ControllerSignals,
    ) -> [f64; DOF] {
        *signals = ControllerSignals::default();
        [0.0; DOF]
    }
}

impl Controller for ZeroTorque {
    fn name(&self) -> &str {
        "zero-torque"
    }

    memoryless_steps! {
        /// `τ = 0`.
    }

    fn signals(&self) -> &ControllerSignals {
        &self.signals
    }

    fn reset(&mut self) {
        self.signals = ControllerSignals::default();
    }
}

/// τ = ĝ(q) over the believed model `M`. Signals: `tau_equivalent = ĝ(q)`, the rest 0.
#[derive(Clone, Debug)]
pub struct GravityCompensation<M> {
    model: M,
    signals: ControllerSignals,
}

impl<M: Dynamics> GravityCompensation<M> {
    /// The gravity-compensation law over `model`.
    pub fn new(model: M) -> Self {
        Self {
            model,
            signals: ControllerSignals::default(),
        }
    }

    fn evaluate(
        &self,
        state: &JointState,
        _reference: &Reference,
        signals: &mut ControllerSignals,
    ) -> [f64; DOF] {
        let tau = self.model.gravity(&state.q);
        *signals = ControllerSignals {
            tau_equivalent: tau,
            ..ControllerSignals::default()
        };
        tau
    }
}

impl<M: Dynamics> Controller for GravityCompensation<M> {
    fn name(&self) -> &str {
        "gravity-compensation"
    }

    memoryless_steps! {
        /// `τ = ĝ(q)`.
    }

    fn signals(&self) -> &ControllerSignals {
        &self.signals
    }

    fn reset(&mut self) {
        self.signals = ControllerSignals::default();
    }
}
