//! The tracking laws over SIMD lanes: one controller advancing a batch of independent runs.
//!
//! Lane k of a [`LaneController`]'s state, reference, model and output belongs to run k. Each
//! law is the scalar law's own per-joint functions (`NtsmConstants::accelerations`,
//! `smc_accelerations`, …) evaluated joint by joint over the lanes of states, where the scalar
//! law evaluates them once over the joints in lanes; every operation is lane-wise and the same
//! in both, so lane k equals, bit for bit, the scalar law run on state k
//! (`controllers/tests/batch.rs`). Digital form only (one step per sample); the open-loop laws
//! and the continuous-time form run one state at a time.

use ur5_dyn_generated::{BaseParameterLanes, GeneratedRobot};

use crate::computed_torque::pd_feedback;
use crate::config::ConfigError;
use crate::fgstsm::{FgstsmConstants, SDotFilter};
use crate::fuzzy::{FuzzyGainScheduler, SchedulerConstants};
use crate::lane::{Lane, OneJoint};
use crate::linearizing::linearize;
use crate::ntsm::{NtsmConstants, TerminalSurface};
use crate::smc::smc_accelerations;
use crate::{ControllerConfig, DOF, Switching, gains};

/// A believed model over lanes: `(M̂(q), ĥ(q, q̇))` of every lane's state (kg·m², N·m).
pub trait LaneDynamics<T: Lane> {
    /// `(M̂, ĥ)` of every lane, `q` in rad, `qd` in rad/s.
    fn mass_matrix_and_bias(&self, q: &[T; DOF], qd: &[T; DOF]) -> ([[T; DOF]; DOF], [T; DOF]);
}

impl<T: Lane> LaneDynamics<T> for GeneratedRobot {
    /// The robot's fixed generated code, the same belief in every lane.
    #[inline]
    fn mass_matrix_and_bias(&self, q: &[T; DOF], qd: &[T; DOF]) -> ([[T; DOF]; DOF], [T; DOF]) {
        self.mass_matrix_and_bias_lanes(q, qd)
    }
}

impl<T: Lane> LaneDynamics<T> for BaseParameterLanes<T> {
    /// The parametric generated code, each lane at its own β.
    #[inline]
    fn mass_matrix_and_bias(&self, q: &[T; DOF], qd: &[T; DOF]) -> ([[T; DOF]; DOF], [T; DOF]) {
        BaseParameterLanes::mass_matrix_and_bias(self, q, qd)
    }
}

/// Joint positions (rad) and velocities (rad/s) of a batch of runs, one run per lane.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LaneState<T> {
    /// q per joint.
    pub q: [T; DOF],
    /// q̇ per joint.
    pub qd: [T; DOF],
}

/// Desired q (rad), q̇ (rad/s), q̈ (rad/s²) of a batch of runs, one run per lane.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LaneReference<T> {
    /// q_d per joint.
    pub q: [T; DOF],
    /// q̇_d per joint.
    pub qd: [T; DOF],
    /// q̈_d per joint.
    pub qdd: [T; DOF],
}

/// [`crate::ControllerSignals`] of a batch of runs, one run per lane (same units and meaning).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LaneSignals<T> {
    /// Sliding variable s per joint (0 for computed torque).
    pub s: [T; DOF],
    /// Estimate of ṡ per joint (FGSTSM; 0 elsewhere).
    pub s_dot: [T; DOF],
    /// Switching gain k1 in effect per joint.
    pub k1: [T; DOF],
    /// `M̂·v_eq + ĥ` (N·m).
    pub tau_equivalent: [T; DOF],
    /// `M̂·(k1 ⊙ sw(s) + K2 ⊙ s)` (N·m).
    pub tau_switching: [T; DOF],
    /// M̂(q) of the step's measured state (kg·m²; 0 before the first step).
    pub mass_matrix: [[T; DOF]; DOF],
    /// ĥ(q, q̇) of the step's measured state (N·m; 0 before the first step).
    pub bias: [T; DOF],
}

impl<T: Lane> LaneSignals<T> {
    fn at_rest(k1: [T; DOF]) -> Self {
        let zero = [T::lit(0.0); DOF];
        Self {
            s: zero,
            s_dot: zero,
            k1,
            tau_equivalent: zero,
            tau_switching: zero,
            mass_matrix: [zero; DOF],
            bias: zero,
        }
    }
}

/// A law that has no form over lanes.
#[derive(Debug, thiserror::Error)]
pub enum LaneLawError {
    /// The configuration is invalid (as for the scalar law).
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// Open-loop laws run one state at a time.
    #[error("law `{0}` has no batched form (it runs one state at a time)")]
    Unsupported(&'static str),
}

/// The FGSTSM law's state and constants over lanes.
#[derive(Clone, Debug)]
struct FgstsmLanes<T> {
    joints: [FgstsmConstants<T>; DOF],
    scheduler: FuzzyGainScheduler,
    scheduler_joints: [SchedulerConstants<T>; DOF],
    switching: Switching,
    filter: SDotFilter<T>,
}

#[derive(Clone, Debug)]
enum LaneLaw<T> {
    ComputedTorque {
        kp: [T; DOF],
        kd: [T; DOF],
    },
    Smc {
        gains: [(T, T, T, T); DOF],
        switching: Switching,
    },
    Ntsm {
        joints: [NtsmConstants<T>; DOF],
        switching: Switching,
    },
    Fgstsm(Box<FgstsmLanes<T>>),
}

/// A tracking law over a batch of runs (one per lane of `T`), believing the model `M`.
#[derive(Clone, Debug)]
pub struct LaneController<T, M> {
    model: M,
    law: LaneLaw<T>,
    signals: LaneSignals<T>,
    at_rest: LaneSignals<T>,
    name: &'static str,
}

impl<T: Lane, M: LaneDynamics<T>> LaneController<T, M> {
    /// The law `config` describes (validated as [`ControllerConfig::build`] does; a `.fis` file
    /// is read here) over lanes, believing `model`.
    ///
    /// # Errors
    /// The configuration's errors, or [`LaneLawError::Unsupported`] for an open-loop law.
    pub fn new(config: &ControllerConfig, model: M) -> Result<Self, LaneLawError> {
        let name = config.law().name();
        let lit = |x: &[f64; DOF]| x.map(T::lit);
        let (law, k1_at_rest) = match config {
            ControllerConfig::ComputedTorque(g) => {
                g.validate().map_err(ConfigError::from)?;
                (
                    LaneLaw::ComputedTorque {
                        kp: lit(&g.kp),
                        kd: lit(&g.kd),
                    },
                    [0.0; DOF],
                )
            }
            ControllerConfig::Smc(g) => {
                g.validate().map_err(ConfigError::from)?;
                let inv_phi = gains::reciprocal(&g.phi);
                let gains = std::array::from_fn(|i| {
                    (
                        T::lit(g.lambda[i]),
                        T::lit(g.k1[i]),
                        T::lit(g.k2[i]),
                        T::lit(inv_phi[i]),
                    )
                });
                (
                    LaneLaw::Smc {
                        gains,
                        switching: g.switching,
                    },
                    g.k1,
                )
            }
            ControllerConfig::Ntsm(g) => {
                g.validate().map_err(ConfigError::from)?;
                let surface =
                    TerminalSurface::new(&g.beta, &g.gamma, &g.regularization, g.sample_period);
                let constants = NtsmConstants::new(g, &surface);
                (
                    LaneLaw::Ntsm {
                        joints: std::array::from_fn(|i| constants.spread(&OneJoint(i))),
                        switching: g.switching,
                    },
                    g.k1,
                )
            }
            ControllerConfig::Fgstsm(g) => {
                g.validate().map_err(ConfigError::from)?;
                let scheduler = g
                    .scheduler(ControllerConfig::fgstsm_surface(g)?)
                    .map_err(ConfigError::from)?;
                let surface =
                    TerminalSurface::new(&g.beta, &g.gamma, &g.regularization, g.sample_period);
                let constants = FgstsmConstants::new(g, &surface);
                let fgstsm = FgstsmLanes {
                    joints: std::array::from_fn(|i| constants.spread(&OneJoint(i))),
                    scheduler_joints: std::array::from_fn(|i| scheduler.constants(&OneJoint(i))),
                    scheduler,
                    switching: g.switching,
                    filter: SDotFilter::new(g.sample_period, g.s_dot_time_constant),
                };
                (LaneLaw::Fgstsm(Box::new(fgstsm)), [0.0; DOF])
            }
            ControllerConfig::ZeroTorque(_) | ControllerConfig::GravityCompensation(_) => {
                return Err(LaneLawError::Unsupported(name));
            }
        };
        let at_rest = LaneSignals::at_rest(lit(&k1_at_rest));
        Ok(Self {
            model,
            law,
            signals: at_rest,
            at_rest,
            name,
        })
    }

    /// The law's name (`law = "…"`).
    pub fn name(&self) -> &'static str {
        self.name
    }

    /// One digital step of every lane's law (N·m per joint); the FGSTSM ṡ filter advances by
    /// one sample. Allocates nothing.
    pub fn torque(&mut self, state: &LaneState<T>, reference: &LaneReference<T>) -> [T; DOF] {
        let e: [T; DOF] = std::array::from_fn(|i| reference.q[i] - state.q[i]);
        let ed: [T; DOF] = std::array::from_fn(|i| reference.qd[i] - state.qd[i]);
        let signals = &mut self.signals;
        let (v_eq, v_sw) = match &mut self.law {
            LaneLaw::ComputedTorque { kp, kd } => (
                reference.qdd,
                std::array::from_fn(|i| pd_feedback(kp[i], kd[i], e[i], ed[i])),
            ),
            LaneLaw::Smc { gains, switching } => {
                let mut v_eq = [T::lit(0.0); DOF];
                let mut v_sw = [T::lit(0.0); DOF];
                for i in 0..DOF {
                    let (s, eq, sw) =
                        smc_accelerations(gains[i], *switching, e[i], ed[i], reference.qdd[i]);
                    signals.s[i] = s;
                    v_eq[i] = eq;
                    v_sw[i] = sw;
                }
                (v_eq, v_sw)
            }
            LaneLaw::Ntsm { joints, switching } => {
                let mut v_eq = [T::lit(0.0); DOF];
                let mut v_sw = [T::lit(0.0); DOF];
                for i in 0..DOF {
                    let (s, eq, sw) =
                        joints[i].accelerations(*switching, e[i], ed[i], reference.qdd[i]);
                    signals.s[i] = s;
                    v_eq[i] = eq;
                    v_sw[i] = sw;
                }
                (v_eq, v_sw)
            }
            LaneLaw::Fgstsm(law) => {
                let mut v_eq = [T::lit(0.0); DOF];
                for i in 0..DOF {
                    let (s, eq) =
                        law.joints[i].surface_and_equivalent(e[i], ed[i], reference.qdd[i]);
                    signals.s[i] = s;
                    v_eq[i] = eq;
                }
                let s_dot = *law.filter.update(&signals.s);
                let mut v_sw = [T::lit(0.0); DOF];
                for i in 0..DOF {
                    let (k1, sw) = law.joints[i].switching_acceleration(
                        &law.scheduler,
                        &law.scheduler_joints[i],
                        law.switching,
                        signals.s[i],
                        s_dot[i],
                    );
                    signals.k1[i] = k1;
                    v_sw[i] = sw;
                }
                signals.s_dot = s_dot;
                (v_eq, v_sw)
            }
        };
        let (m, h) = self.model.mass_matrix_and_bias(&state.q, &state.qd);
        let (tau, tau_equivalent, tau_switching) = linearize(&m, &h, &v_eq, &v_sw);
        self.signals.tau_equivalent = tau_equivalent;
        self.signals.tau_switching = tau_switching;
        self.signals.mass_matrix = m;
        self.signals.bias = h;
        tau
    }

    /// The signals of the last step (before the first: at rest, as the scalar law's).
    pub fn signals(&self) -> &LaneSignals<T> {
        &self.signals
    }

    /// Forgets the history of every lane (as [`crate::Controller::reset`]).
    pub fn reset(&mut self) {
        if let LaneLaw::Fgstsm(law) = &mut self.law {
            law.filter.reset();
        }
        self.signals = self.at_rest;
    }
}
