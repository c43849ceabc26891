//! The closed loop: reference → (sensor) → controller → (delay, saturation) → plant, in the
//! digital mode (ZOH at f_c, RK4 with substeps) or the continuous mode (controller inside the
//! right-hand side of adaptive Dormand–Prince 5(4)), with divergence detection.
//!
//! Every controller of a comparison sees the same reference, initial state, f_c, plant,
//! integrator and noise seed (controllers.md §5 fairness rules): the [`Simulation`] is built
//! once per scenario and [`Simulation::run`] resets everything per controller.

use std::collections::VecDeque;
use std::time::Instant;

use controllers::{Controller, ControllerConfig, ControllerSignals, DOF, JointState, Reference};
use serde::Serialize;

use crate::SimError;
use crate::config::{ControllerRun, Mode, Scenario, TrajectoryKind};
use crate::integrate::{Dopri5, StepStats, rk4_substeps};
use crate::metrics::{MetricSample, Metrics, MetricsAccumulator, MetricsConfig};
use crate::model::RigidBodyModel;
use crate::plant::{Disturbance, Plant, STATE, Sensor};
use crate::trajectory::{AnyTrajectory, ArcSpec, CartesianArc, Quintic, Trajectory};

/// A run stops early when the state is not finite or a joint speed exceeds this multiple of its
/// velocity limit.
pub const DIVERGENCE_VELOCITY_FACTOR: f64 = 10.0;

/// One controller-rate sample of the closed loop, handed to every [`SampleSink`].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Sample {
    /// Time t (s).
    pub t: f64,
    /// True joint positions q (rad).
    pub q: [f64; DOF],
    /// True joint velocities q̇ (rad/s).
    pub qd: [f64; DOF],
    /// Reference (q_d, q̇_d, q̈_d).
    pub reference: Reference,
    /// Torque applied to the plant over [t, t + T) (N·m), after delay and saturation.
    pub tau: [f64; DOF],
    /// Torque the controller commanded at t (N·m).
    pub tau_command: [f64; DOF],
    /// Controller internals of the step at t.
    pub signals: ControllerSignals,
    /// Flange position FK(q), base frame (m).
    pub flange: [f64; 3],
    /// Desired flange position FK(q_d) (m).
    pub flange_desired: [f64; 3],
}

impl Sample {
    /// e = q_d − q (rad).
    pub fn error(&self) -> [f64; DOF] {
        std::array::from_fn(|i| self.reference.q[i] - self.q[i])
    }
    /// ė = q̇_d − q̇ (rad/s).
    pub fn error_rate(&self) -> [f64; DOF] {
        std::array::from_fn(|i| self.reference.qd[i] - self.qd[i])
    }
}

/// A consumer of samples (CSV writer, plot trace, …).
pub trait SampleSink {
    /// Takes one sample; an error stops the run (e.g. the disk is full).
    fn record(&mut self, sample: &Sample) -> Result<(), SimError>;
}

/// Ignores every sample (benchmarks, tests that only need metrics).
#[derive(Clone, Copy, Debug, Default)]
pub struct NoSink;

impl SampleSink for NoSink {
    fn record(&mut self, _: &Sample) -> Result<(), SimError> {
        Ok(())
    }
}

impl<A: SampleSink, B: SampleSink> SampleSink for (A, B) {
    fn record(&mut self, sample: &Sample) -> Result<(), SimError> {
        self.0.record(sample)?;
        self.1.record(sample)
    }
}

impl<S: SampleSink + ?Sized> SampleSink for &mut S {
    fn record(&mut self, sample: &Sample) -> Result<(), SimError> {
        (**self).record(sample)
    }
}

/// Why a run ended before `duration`.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum StopReason {
    /// A state component became NaN or infinite.
    NonFinite {
        /// Time of the state (s).
        t: f64,
        /// 1-based joint.
        joint: usize,
    },
    /// |q̇_i| exceeded 10× the joint's velocity limit.
    VelocityLimit {
        /// Time (s).
        t: f64,
        /// 1-based joint.
        joint: usize,
        /// The velocity (rad/s).
        velocity: f64,
        /// 10 × velocity limit (rad/s).
        threshold: f64,
    },
    /// The adaptive integrator failed (step-size collapse).
    IntegratorFailed {
        /// Time of the last accepted state (s).
        t: f64,
        /// The integrator's message.
        message: String,
    },
}

impl std::fmt::Display for StopReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            StopReason::NonFinite { t, joint } => {
                write!(
                    f,
                    "diverged at t = {t:.4} s: joint {joint} state is not finite"
                )
            }
            StopReason::VelocityLimit {
                t,
                joint,
                velocity,
                threshold,
            } => write!(
                f,
                "diverged at t = {t:.4} s: joint {joint} velocity {velocity:.3} rad/s exceeds \
                 {threshold:.3} rad/s (10 × its limit)"
            ),
            StopReason::IntegratorFailed { t, message } => {
                write!(f, "integrator failed at t = {t:.6} s: {message}")
            }
        }
    }
}

/// Counters and timing of one run.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct RunFacts {
    /// Controller evaluations that produced a recorded sample.
    pub controller_steps: u64,
    /// Controller evaluations in total (continuous mode: one per right-hand side as well).
    pub controller_evaluations: u64,
    /// Plant integration steps (RK4 steps, or accepted adaptive steps).
    pub plant_steps: u64,
    /// Plant right-hand-side evaluations.
    pub rhs_evaluations: u64,
    /// Adaptive step statistics (continuous mode).
    pub adaptive: Option<StepStats>,
    /// Simulated time reached (s).
    pub simulated_time_s: f64,
    /// Wall-clock time of the loop (s), including recording.
    pub wall_time_s: f64,
    /// simulated / wall time.
    pub real_time_factor: f64,
    /// Whether torque saturation engaged at least once.
    pub saturation_engaged: bool,
}

/// The result of one controller on one scenario.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RunResult {
    /// Label (table row, directory name).
    pub label: String,
    /// Control law name.
    pub law: String,
    /// `None` if the run reached `duration`.
    pub stop: Option<StopReason>,
    /// §5 metrics over the samples that were produced.
    pub metrics: Metrics,
    /// Counters and timing.
    pub facts: RunFacts,
    /// The design bound d̄ of the scenario (rad/s²).
    pub d_bar: [f64; DOF],
    /// The smallest switching gain the law can apply (k1, or k1_min for FGSTSM) (rad/s²);
    /// `None` for computed torque.
    pub switching_gain_floor: Option<[f64; DOF]>,
    /// Per joint, whether that floor exceeds d̄ (the reaching condition of §1–§3).
    pub reaching_condition_holds: Option<[bool; DOF]>,
}

/// The smallest switching gain a law applies: K1 (SMC, NTSM) or k1_min (FGSTSM) (rad/s²).
pub fn switching_gain_floor(cfg: &ControllerConfig) -> Option<[f64; DOF]> {
    match cfg {
        ControllerConfig::ComputedTorque(_) => None,
        ControllerConfig::Smc(g) => Some(g.k1),
        ControllerConfig::Ntsm(g) => Some(g.k1),
        ControllerConfig::Fgstsm(g) => Some(g.k1_min),
    }
}

/// A scenario made ready to run: plant, nominal model, reference and d̄, shared by every
/// controller of a comparison.
#[derive(Clone, Debug)]
pub struct Simulation {
    scenario: Scenario,
    plant: Plant,
    nominal: RigidBodyModel,
    trajectory: AnyTrajectory,
    velocity_limit: [f64; DOF],
    d_bar: [f64; DOF],
}

impl Simulation {
    /// Builds plant, nominal model and reference for `scenario`.
    ///
    /// # Errors
    /// [`SimError::Robot`] if a plant variation is not physical, [`SimError::InvalidValue`] if
    /// the arc cannot be tracked.
    pub fn new(scenario: &Scenario) -> Result<Self, SimError> {
        let robot = scenario.robot;
        let plant_model = robot
            .plant_model(scenario.mismatch.as_ref(), scenario.payload.as_ref())
            .map_err(|e| SimError::Robot {
                file: scenario.origin.clone(),
                key: e.key,
                message: e.message,
            })?;
        let nominal = robot.generated();
        let spec = &scenario.trajectory;
        let trajectory = match spec.kind {
            TrajectoryKind::Quintic => {
                AnyTrajectory::Quintic(Quintic::new(spec.start, spec.goal, spec.move_time))
            }
            TrajectoryKind::Arc => {
                let arc = ArcSpec {
                    center_offset: spec.center_offset,
                    axis: spec.axis,
                    angle: spec.angle,
                    move_time: spec.move_time,
                    knot_spacing: spec.knot_spacing,
                };
                let fk = |q: &[f64; DOF]| nominal.forward_kinematics(q);
                AnyTrajectory::Arc(CartesianArc::new(&arc, spec.start, &fk).map_err(|e| {
                    SimError::InvalidValue {
                        file: scenario.origin.clone(),
                        key: "trajectory".into(),
                        value: format!(
                            "arc (center-offset {:?}, axis {:?}, angle {})",
                            spec.center_offset, spec.axis, spec.angle
                        ),
                        reason: e.to_string(),
                    }
                })?)
            }
        };
        let plant = Plant {
            model: plant_model,
            friction: scenario.friction,
            disturbance: Disturbance::new(scenario.disturbance.as_ref(), scenario.seed),
            effort_limit: robot.effort_limit(),
            saturation: scenario.saturation,
        };
        // d̄ along the reference, sampled every 10 ms.
        let n = (scenario.duration / 0.01).ceil() as usize;
        let qs = (0..=n).map(|k| trajectory.sample(k as f64 * 0.01).q);
        let d_bar =
            controllers::acceleration_bound(&nominal, qs, &scenario.design_disturbance_bound)
                .map_err(|e| SimError::Robot {
                    file: scenario.origin.clone(),
                    key: "robot".into(),
                    message: e.to_string(),
                })?;
        Ok(Self {
            scenario: scenario.clone(),
            plant,
            nominal,
            trajectory,
            velocity_limit: robot.velocity_limit(),
            d_bar,
        })
    }

    /// The scenario.
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }
    /// The reference trajectory.
    pub fn trajectory(&self) -> &AnyTrajectory {
        &self.trajectory
    }
    /// The controllers' nominal model.
    pub fn nominal(&self) -> &RigidBodyModel {
        &self.nominal
    }
    /// The plant.
    pub fn plant(&self) -> &Plant {
        &self.plant
    }
    /// d̄ (rad/s²) for the scenario's design disturbance bound.
    pub fn d_bar(&self) -> [f64; DOF] {
        self.d_bar
    }

    /// Builds the controller of `run` over the nominal model.
    ///
    /// # Errors
    /// [`SimError::Controller`] (e.g. an unreadable `.fis` file).
    pub fn build_controller(
        &self,
        run: &ControllerRun,
    ) -> Result<Box<dyn Controller + Send>, SimError> {
        run.config
            .build(self.nominal.clone())
            .map_err(|source| SimError::Controller {
                file: self.scenario.origin.clone(),
                key: run.label.clone(),
                source: Box::new(source),
            })
    }

    /// Runs one controller: builds it, simulates, feeds every sample to `sink` and returns the
    /// metrics. `progress` is called now and then with the simulated time (s).
    ///
    /// # Errors
    /// Only set-up and sink errors; divergence and integrator failure end the run with a
    /// [`StopReason`] in the result, after every sample so far has been recorded.
    pub fn run(
        &self,
        run: &ControllerRun,
        sink: &mut dyn SampleSink,
        progress: &mut dyn FnMut(f64),
    ) -> Result<RunResult, SimError> {
        let mut controller = self.build_controller(run)?;
        self.run_with(run, controller.as_mut(), sink, progress)
    }

    /// Like [`Simulation::run`] with an already built controller (reset first).
    ///
    /// # Errors
    /// As [`Simulation::run`].
    pub fn run_with(
        &self,
        run: &ControllerRun,
        controller: &mut dyn Controller,
        sink: &mut dyn SampleSink,
        progress: &mut dyn FnMut(f64),
    ) -> Result<RunResult, SimError> {
        controller.reset();
        let sc = &self.scenario;
        let period = sc.timing.period();
        let n_steps = (sc.duration * sc.timing.rate).round() as u64;
        let mut metrics = MetricsAccumulator::new(MetricsConfig {
            sample_period: period,
            window_start: sc.window_start,
            hold_start: self.trajectory.settle_time(),
            bands: sc.bands.clone(),
            reaching_band: sc.reaching_band,
            effort_limit: self.plant.effort_limit,
        });
        let r0 = self.trajectory.sample(0.0);
        let mut x = [0.0; STATE];
        for i in 0..DOF {
            x[i] = r0.q[i] + sc.initial_offset[i];
            x[DOF + i] = r0.qd[i] + sc.initial_velocity[i];
        }
        let mut sensor = Sensor::new(sc.sensor, sc.seed, period);
        let mut facts = RunFacts::default();
        let mut stop = None;
        let mut dopri = Dopri5::<STATE>::new(sc.timing.dopri);
        // Computation delay: the command computed at step k is applied at step k + d. Until the
        // first command arrives, the drive holds the nominal gravity/bias torque of q(0).
        let mut delay: VecDeque<[f64; DOF]> = VecDeque::new();
        if sc.timing.delay_samples > 0 {
            let (q0, qd0) = split(&x);
            let hold = self.nominal.mass_matrix_and_bias(&q0, &qd0).1;
            delay.extend(std::iter::repeat_n(hold, sc.timing.delay_samples as usize));
        }
        let start = Instant::now();
        let mut t_reached = 0.0;
        for k in 0..=n_steps {
            let t = k as f64 * period;
            let reference = self.trajectory.sample(t);
            let (q, qd) = split(&x);
            let measured = sensor.measure(&q, &qd);
            let command = controller.torque(t, &measured, &reference);
            facts.controller_steps += 1;
            facts.controller_evaluations += 1;
            let (limited, clipped) = self.plant.saturate(&command);
            let applied = if sc.timing.delay_samples > 0 {
                delay.push_back(limited);
                delay.pop_front().unwrap_or(limited)
            } else {
                limited
            };
            let signals = *controller.signals();
            let flange = self.nominal.forward_kinematics(&q).1;
            let flange_desired = self.nominal.forward_kinematics(&reference.q).1;
            let sample = Sample {
                t,
                q,
                qd,
                reference,
                tau: applied,
                tau_command: command,
                signals,
                flange,
                flange_desired,
            };
            let tau_ff = self
                .nominal
                .inverse_dynamics(&reference.q, &reference.qd, &reference.qdd);
            let cart = ((flange[0] - flange_desired[0]).powi(2)
                + (flange[1] - flange_desired[1]).powi(2)
                + (flange[2] - flange_desired[2]).powi(2))
            .sqrt();
            metrics.push(&MetricSample {
                t,
                e: sample.error(),
                tau: applied,
                tau_command: command,
                tau_ff,
                s: signals.s,
                k1: signals.k1,
                cartesian_error: cart,
                saturated: clipped,
            });
            sink.record(&sample)?;
            t_reached = t;
            if k == n_steps {
                break;
            }
            if k % 1024 == 0 {
                progress(t);
            }
            match sc.timing.mode {
                Mode::Digital => {
                    let plant = &self.plant;
                    let mut f = |tt: f64, xx: &[f64; STATE]| plant.derivative(tt, xx, &applied);
                    x = rk4_substeps(&mut f, t, &x, period, sc.timing.substeps);
                    facts.plant_steps += u64::from(sc.timing.substeps);
                    facts.rhs_evaluations += 4 * u64::from(sc.timing.substeps);
                }
                Mode::Continuous => {
                    let plant = &self.plant;
                    let traj = &self.trajectory;
                    let mut evals = 0_u64;
                    let mut f = |tt: f64, xx: &[f64; STATE]| {
                        let (q, qd) = split(xx);
                        let r = traj.sample(tt);
                        let c = controller.torque(tt, &JointState { q, qd }, &r);
                        evals += 1;
                        let (a, _) = plant.saturate(&c);
                        plant.derivative(tt, xx, &a)
                    };
                    let res = dopri.integrate(&mut f, t, t + period, &mut x);
                    facts.controller_evaluations += evals;
                    if let Err(e) = res {
                        stop = Some(StopReason::IntegratorFailed {
                            t,
                            message: e.to_string(),
                        });
                        break;
                    }
                }
            }
            if let Some(reason) = self.divergence(&x, t + period) {
                stop = Some(reason);
                break;
            }
        }
        if let Mode::Continuous = sc.timing.mode {
            let s = dopri.stats();
            facts.plant_steps = s.accepted;
            facts.rhs_evaluations = s.rhs_evaluations;
            facts.adaptive = Some(s);
        }
        progress(t_reached);
        let wall = start.elapsed().as_secs_f64();
        let m = metrics.finish();
        facts.simulated_time_s = t_reached;
        facts.wall_time_s = wall;
        facts.real_time_factor = if wall > 0.0 {
            t_reached / wall
        } else {
            f64::INFINITY
        };
        facts.saturation_engaged = m.saturated_samples > 0;
        let floor = switching_gain_floor(&run.config);
        Ok(RunResult {
            label: run.label.clone(),
            law: run.config.law().name().to_string(),
            stop,
            metrics: m,
            facts,
            d_bar: self.d_bar,
            switching_gain_floor: floor,
            reaching_condition_holds: floor.map(|k| std::array::from_fn(|i| k[i] > self.d_bar[i])),
        })
    }

    fn divergence(&self, x: &[f64; STATE], t: f64) -> Option<StopReason> {
        for i in 0..DOF {
            if !(x[i].is_finite() && x[DOF + i].is_finite()) {
                return Some(StopReason::NonFinite { t, joint: i + 1 });
            }
        }
        for i in 0..DOF {
            let threshold = DIVERGENCE_VELOCITY_FACTOR * self.velocity_limit[i];
            if x[DOF + i].abs() > threshold {
                return Some(StopReason::VelocityLimit {
                    t,
                    joint: i + 1,
                    velocity: x[DOF + i],
                    threshold,
                });
            }
        }
        None
    }
}

#[inline]
fn split(x: &[f64; STATE]) -> ([f64; DOF], [f64; DOF]) {
    (
        std::array::from_fn(|i| x[i]),
        std::array::from_fn(|i| x[DOF + i]),
    )
}
