//! The step every law shares: `τ = M̂(q)·v + ĥ(q, q̇)`, split into its equivalent and switching parts.

use crate::lane::Lane;
use crate::{ControllerSignals, DOF, Dynamics, JointState, ModelEvaluation};

/// Evaluates the model once and returns `τ = M̂·(v_eq + v_sw) + ĥ` (N·m).
///
/// `v_eq` is the equivalent (model-cancelling) acceleration, e.g. `q̈_d + Λė` (rad/s²), and
/// `v_sw` the switching/reaching acceleration `K1 ⊙ sw(s) + K2 ⊙ s` (rad/s²). The parts
/// `τ_eq = M̂·v_eq + ĥ` and `τ_sw = M̂·v_sw` are written to `signals`, and so are M̂ and ĥ
/// (`signals.model`); `τ = τ_eq + τ_sw`.
#[inline]
pub(crate) fn linearizing_torque<M: Dynamics + ?Sized>(
    model: &M,
    state: &JointState,
    v_eq: &[f64; DOF],
    v_sw: &[f64; DOF],
    signals: &mut ControllerSignals,
) -> [f64; DOF] {
    let (m, h) = model.mass_matrix_and_bias(&state.q, &state.qd);
    let (tau, tau_equivalent, tau_switching) = linearize(&m, &h, v_eq, v_sw);
    signals.tau_equivalent = tau_equivalent;
    signals.tau_switching = tau_switching;
    signals.model = Some(ModelEvaluation {
        q: state.q,
        qd: state.qd,
        mass_matrix: m,
        bias: h,
    });
    tau
}

/// `(τ, τ_eq, τ_sw)` with `τ_eq = M̂·v_eq + ĥ`, `τ_sw = M̂·v_sw` and `τ = τ_eq + τ_sw` (N·m),
/// lane-wise (every law's last step, for one state or a batch of states in lanes).
#[inline(always)]
pub(crate) fn linearize<T: Lane>(
    m: &[[T; DOF]; DOF],
    h: &[T; DOF],
    v_eq: &[T; DOF],
    v_sw: &[T; DOF],
) -> ([T; DOF], [T; DOF], [T; DOF]) {
    let mut tau = [T::lit(0.0); DOF];
    let mut tau_eq = [T::lit(0.0); DOF];
    let mut tau_sw = [T::lit(0.0); DOF];
    for i in 0..DOF {
        let (mut eq, mut sw) = (h[i], T::lit(0.0));
        for j in 0..DOF {
            eq = eq + m[i][j] * v_eq[j];
            sw = sw + m[i][j] * v_sw[j];
        }
        tau_eq[i] = eq;
        tau_sw[i] = sw;
        tau[i] = eq + sw;
    }
    (tau, tau_eq, tau_sw)
}

/// The two `Controller` steps of a memoryless law (no state between samples) with an inherent
/// `fn evaluate(&self, &JointState, &Reference, &mut ControllerSignals) -> [f64; DOF]` and a
/// `signals` field: the digital step stores the signals, the continuous-time step is `evaluate`
/// itself with ż = 0. The doc comment given is the digital step's.
macro_rules! memoryless_steps {
    ($(#[$doc:meta])*) => {
        $(#[$doc])*
        fn torque(&mut self, _t: f64, state: &JointState, reference: &Reference) -> [f64; DOF] {
            let mut signals = self.signals;
            let tau = self.evaluate(state, reference, &mut signals);
            self.signals = signals;
            tau
        }

        /// The law has no state: ż = 0 and τ is the digital step's law at (t, x).
        fn torque_continuous(
            &self,
            _t: f64,
            state: &JointState,
            reference: &Reference,
            _z: &[f64; DOF],
            z_dot: &mut [f64; DOF],
            signals: &mut ControllerSignals,
        ) -> [f64; DOF] {
            *z_dot = [0.0; DOF];
            self.evaluate(state, reference, signals)
        }
    };
}
pub(crate) use memoryless_steps;
