//! The two traits every part of the closed loop talks through: `Dynamics` and `Controller`.

/// Number of joints of every arm in this workspace.
pub const DOF: usize = 6;

/// What a model-based controller needs from its (believed) model of the arm.
///
/// `M̂(q)` is the joint-space mass matrix (kg·m², symmetric positive definite, 6×6) and
/// `ĥ(q, q̇) = Ĉ(q, q̇)q̇ + ĝ(q)` the bias torque (N·m), both in joint coordinates.
pub trait Dynamics {
    /// Returns `(M̂(q), ĥ(q, q̇))` from one fused evaluation. `q` in rad, `qd` in rad/s.
    fn mass_matrix_and_bias(
        &self,
        q: &[f64; DOF],
        qd: &[f64; DOF],
    ) -> ([[f64; DOF]; DOF], [f64; DOF]);

    /// The gravity torque ĝ(q) = ĥ(q, 0) (N·m). The default evaluates the fused M̂, ĥ at q̇ = 0;
    /// models with a cheaper gravity function override it.
    fn gravity(&self, q: &[f64; DOF]) -> [f64; DOF] {
        self.mass_matrix_and_bias(q, &[0.0; DOF]).1
    }
}

/// Measured joint state handed to a controller: positions `q` (rad) and velocities `qd` (rad/s).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct JointState {
    /// Joint positions q (rad).
    pub q: [f64; DOF],
    /// Joint velocities q̇ (rad/s).
    pub qd: [f64; DOF],
}

/// Desired joint trajectory sample: q_d (rad), q̇_d (rad/s), q̈_d (rad/s²).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Reference {
    /// Desired positions q_d (rad).
    pub q: [f64; DOF],
    /// Desired velocities q̇_d (rad/s).
    pub qd: [f64; DOF],
    /// Desired accelerations q̈_d (rad/s²).
    pub qdd: [f64; DOF],
}

/// Internal signals of one control step, for logging; `model` also lets a plant integrator that
/// shares the controller's model reuse its evaluation. Fields a law does not have are 0.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ControllerSignals {
    /// Sliding variable s per joint (rad/s for SMC, rad for NTSM/FGSTSM; 0 for computed torque).
    pub s: [f64; DOF],
    /// Estimate of ṡ per joint (filtered difference for FGSTSM, 0 where unused).
    pub s_dot: [f64; DOF],
    /// Switching gain k1 in effect per joint (rad/s²); the scheduled value for FGSTSM.
    pub k1: [f64; DOF],
    /// Equivalent part of τ: `M̂·v_eq + ĥ` (N·m).
    pub tau_equivalent: [f64; DOF],
    /// Switching/reaching part of τ: `M̂·(K1 ⊙ sw(s) + K2 ⊙ s)` (N·m).
    pub tau_switching: [f64; DOF],
    /// The model evaluation of this step (`None` for laws that do not evaluate M̂ and ĥ).
    pub model: Option<ModelEvaluation>,
}

/// The believed model a law evaluated in one step, at the measured state `(q, q̇)` it was given:
/// `M̂(q)` (kg·m², 6×6, symmetric positive definite) and `ĥ(q, q̇) = Ĉ(q, q̇)q̇ + ĝ(q)` (N·m), in
/// joint coordinates. A plant integrator whose model is the law's and whose sensor is ideal
/// reuses it for the first Runge–Kutta stage instead of evaluating the same model again.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ModelEvaluation {
    /// The measured positions q it was evaluated at (rad).
    pub q: [f64; DOF],
    /// The measured velocities q̇ it was evaluated at (rad/s).
    pub qd: [f64; DOF],
    /// M̂(q) (kg·m²).
    pub mass_matrix: [[f64; DOF]; DOF],
    /// ĥ(q, q̇) (N·m).
    pub bias: [f64; DOF],
}

impl ControllerSignals {
    /// Signals before the first step: everything 0 except the switching gain `k1` in effect.
    pub fn at_rest(k1: [f64; DOF]) -> ControllerSignals {
        ControllerSignals {
            k1,
            ..ControllerSignals::default()
        }
    }
}

/// One tracking controller. A step allocates nothing and is deterministic.
///
/// Two forms of the same law:
///
/// * digital ([`Controller::torque`]): one step per sample instant; internal states (the FGSTSM
///   ṡ filter) advance by one sample per call;
/// * continuous-time ([`Controller::torque_continuous`]): `τ = κ(t, x, z)` and `ż = ζ(t, x, z)`,
///   a pure function of time, the plant state and the law's own continuous state `z ∈ ℝ⁶`
///   (zero-dimensional in effect for laws without one), so an adaptive integrator can call it at
///   stage times and on rejected steps without leaving a trace (docs/controllers.md §3).
pub trait Controller {
    /// Short name used in tables and file names (e.g. `"fgstsm"`).
    fn name(&self) -> &str;
    /// Computes the joint torque τ (N·m) at time `t` (s) for the measured state and reference.
    fn torque(&mut self, t: f64, state: &JointState, reference: &Reference) -> [f64; DOF];
    /// The continuous-time law: returns τ (N·m) and writes the law state's derivative ż (units
    /// of z per second) and the step's signals. Pure: the result depends only on the arguments
    /// and nothing in `self` changes.
    fn torque_continuous(
        &self,
        t: f64,
        state: &JointState,
        reference: &Reference,
        z: &[f64; DOF],
        z_dot: &mut [f64; DOF],
        signals: &mut ControllerSignals,
    ) -> [f64; DOF];
    /// The law state z(0) for the initial plant state (the FGSTSM filter starts at s(0), so
    /// ṡ_f(0) = 0 as in the digital filter); zeros for laws without state.
    fn initial_continuous_state(&self, _state: &JointState, _reference: &Reference) -> [f64; DOF] {
        [0.0; DOF]
    }
    /// Signals of the most recent `torque` call. Their `model`, when present, is that call's
    /// evaluation of the controller's own model at the state it was given.
    fn signals(&self) -> &ControllerSignals;
    /// Clears all internal state (filters, previous samples) before a new run.
    fn reset(&mut self);
}

impl<D: Dynamics + ?Sized> Dynamics for &D {
    #[inline]
    fn mass_matrix_and_bias(
        &self,
        q: &[f64; DOF],
        qd: &[f64; DOF],
    ) -> ([[f64; DOF]; DOF], [f64; DOF]) {
        (**self).mass_matrix_and_bias(q, qd)
    }
    #[inline]
    fn gravity(&self, q: &[f64; DOF]) -> [f64; DOF] {
        (**self).gravity(q)
    }
}

impl<D: Dynamics + ?Sized> Dynamics for Box<D> {
    #[inline]
    fn mass_matrix_and_bias(
        &self,
        q: &[f64; DOF],
        qd: &[f64; DOF],
    ) -> ([[f64; DOF]; DOF], [f64; DOF]) {
        (**self).mass_matrix_and_bias(q, qd)
    }
    #[inline]
    fn gravity(&self, q: &[f64; DOF]) -> [f64; DOF] {
        (**self).gravity(q)
    }
}

impl<C: Controller + ?Sized> Controller for Box<C> {
    fn name(&self) -> &str {
        (**self).name()
    }
    fn torque(&mut self, t: f64, state: &JointState, reference: &Reference) -> [f64; DOF] {
        (**self).torque(t, state, reference)
    }
    fn torque_continuous(
        &self,
        t: f64,
        state: &JointState,
        reference: &Reference,
        z: &[f64; DOF],
        z_dot: &mut [f64; DOF],
        signals: &mut ControllerSignals,
    ) -> [f64; DOF] {
        (**self).torque_continuous(t, state, reference, z, z_dot, signals)
    }
    fn initial_continuous_state(&self, state: &JointState, reference: &Reference) -> [f64; DOF] {
        (**self).initial_continuous_state(state, reference)
    }
    fn signals(&self) -> &ControllerSignals {
        (**self).signals()
    }
    fn reset(&mut self) {
        (**self).reset()
    }
}
