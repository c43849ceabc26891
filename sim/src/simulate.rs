//! The closed loop: reference → (sensor) → controller → (delay, saturation) → plant, in the
//! digital mode (ZOH at f_c, RK4 with substeps sized from the plant's stiffness) or the
//! continuous mode (the controller's continuous-time law inside the right-hand side of adaptive
//! Dormand–Prince 5(4), with its own state integrated beside the plant's), with divergence
//! detection and interruption.
//!
//! Every controller of a comparison sees the same reference, initial state, f_c, plant,
//! integrator and noise seed (docs/scenarios.md, fairness rules): the [`Simulation`] is built
//! once per scenario and [`Simulation::run`] resets everything per controller.
//!
//! In the continuous mode the right-hand side is a pure function of `(t, x, z)`: `x` the
//! plant state, `z` the law's continuous state (the FGSTSM ṡ filter), so stage evaluations and
//! rejected steps leave no trace (see [`ClosedLoopRhs`]).

use std::collections::VecDeque;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, OnceLock};
use std::time::Instant;

use codegen::Robot;
use controllers::{Controller, ControllerConfig, ControllerSignals, DOF, JointState, Reference};
use serde::Serialize;

use crate::SimError;
use crate::config::{ControllerRun, MAX_SUBSTEPS, Mode, Scenario, TrajectoryKind};
use crate::energy::{Energy, EnergyDrift, EnergyProbe};
use crate::integrate::{Dopri5, Dopri5Options, StepStats, rk4_substeps, rk4_substeps_from_slope};
use crate::metrics::{MetricSample, Metrics, MetricsAccumulator, MetricsConfig};
use crate::model::RigidBodyModel;
use crate::plant::{Disturbance, Plant, STATE, Sensor, split};
use crate::stiffness::{
    RK4_ACCURATE_H_RHO, RK4_STABLE_H_RHO, StiffnessEstimate, estimate_stiffness,
};
use crate::trajectory::{AnyTrajectory, ArcSpec, CartesianArc, Quintic, Trajectory};

/// Dimension of the continuous-mode state: plant (q, q̇) and the law's state z.
pub const AUGMENTED: usize = STATE + DOF;
/// Points along the reference at which d̄ is evaluated (at most; independent of `duration`).
pub const D_BAR_POINTS: usize = 2001;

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
    /// The plant's kinetic and potential energy (J), `None` unless the run records it
    /// ([`Simulation::records_energy`]).
    pub energy: Option<Energy>,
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
    /// |q̇_i| exceeded `plant.divergence-factor` (default 10) × the joint's velocity limit.
    VelocityLimit {
        /// Time (s).
        t: f64,
        /// 1-based joint.
        joint: usize,
        /// The velocity (rad/s).
        velocity: f64,
        /// The divergence factor × velocity limit (rad/s).
        threshold: f64,
    },
    /// The adaptive integrator failed (step-size collapse).
    IntegratorFailed {
        /// Time of the last accepted state (s).
        t: f64,
        /// The integrator's message.
        message: String,
    },
    /// Interrupted (SIGINT/SIGTERM or a caller's flag) before the end.
    Interrupted {
        /// Time of the last recorded sample (s).
        t: f64,
    },
}

impl StopReason {
    /// Time at which the run stopped (s).
    pub fn time(&self) -> f64 {
        match self {
            StopReason::NonFinite { t, .. }
            | StopReason::VelocityLimit { t, .. }
            | StopReason::IntegratorFailed { t, .. }
            | StopReason::Interrupted { t } => *t,
        }
    }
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
                 {threshold:.3} rad/s (`plant.divergence-factor` × its limit)"
            ),
            StopReason::IntegratorFailed { t, message } => {
                write!(f, "integrator failed at t = {t:.6} s: {message}")
            }
            StopReason::Interrupted { t } => write!(f, "interrupted at t = {t:.4} s"),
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
    /// Of those, the first RK4 stages that took the controller's M̂, ĥ of the sample instead of
    /// evaluating the plant's model ([`Simulation::reuses_controller_model`]).
    pub model_reuses: u64,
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
    /// RK4 substeps per control period (digital mode).
    pub substeps: Option<u32>,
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
    /// The torque bound τ̄ behind d̄ (N·m): design bound plus the plant friction's bound.
    pub design_torque_bound: [f64; DOF],
    /// The smallest switching gain the law can apply (k1, or k1_min for FGSTSM) (rad/s²);
    /// `None` for computed torque.
    pub switching_gain_floor: Option<[f64; DOF]>,
    /// Per joint, whether that floor exceeds d̄ (the reaching condition, docs/controllers.md
    /// §1–§3).
    pub reaching_condition_holds: Option<[bool; DOF]>,
    /// Set-up warnings (an unstable substep count allowed with `--allow-unstable`).
    pub warnings: Vec<String>,
    /// The mechanical energy's first value and largest change over the run, `None` when the
    /// run did not record energy.
    pub energy: Option<EnergyDrift>,
}

/// The smallest switching gain a law applies: K1 (SMC, NTSM) or k1_min (FGSTSM) (rad/s²).
pub fn switching_gain_floor(cfg: &ControllerConfig) -> Option<[f64; DOF]> {
    match cfg {
        ControllerConfig::ComputedTorque(_)
        | ControllerConfig::ZeroTorque(_)
        | ControllerConfig::GravityCompensation(_) => None,
        ControllerConfig::Smc(g) => Some(g.k1),
        ControllerConfig::Ntsm(g) => Some(g.k1),
        ControllerConfig::Fgstsm(g) => Some(g.k1_min),
    }
}

/// A scenario made ready to run: plant, nominal model, reference, d̄ and the RK4 substep count,
/// shared by every controller of a comparison.
#[derive(Clone, Debug)]
pub struct Simulation {
    scenario: Scenario,
    plant: Plant,
    nominal: RigidBodyModel,
    trajectory: AnyTrajectory,
    velocity_limit: [f64; DOF],
    d_bar: [f64; DOF],
    design_torque_bound: [f64; DOF],
    stiffness: StiffnessEstimate,
    substeps: u32,
    warnings: Vec<String>,
    interrupt: Option<Arc<AtomicBool>>,
    /// The plant's varied robot (`None`: the robot file), for the energy probe.
    plant_robot: Option<Robot>,
    /// Built on the first run that records energy; `None` inside if the robot cannot be read.
    energy: OnceLock<Option<EnergyProbe>>,
}

/// Per-run integration settings (the scenario's, or the convergence check's refinements).
#[derive(Clone, Copy, Debug, PartialEq)]
struct Integration {
    substeps: u32,
    dopri: Dopri5Options,
    /// Added to q(0) (rad, per joint): the convergence check's rounding-floor probes.
    initial_perturbation: [f64; DOF],
}

impl Simulation {
    /// Builds plant, nominal model, reference, d̄ and the RK4 substep count for `scenario`.
    ///
    /// # Errors
    /// [`SimError::Robot`] if a plant variation is not physical, [`SimError::InvalidValue`] if
    /// the arc cannot be tracked or an explicit `timing.substeps` is outside RK4's stability
    /// region (unless `timing.allow-unstable`), or if no admissible substep count is stable.
    pub fn new(scenario: &Scenario) -> Result<Self, SimError> {
        let robot = scenario.robot;
        // the plant's robot with the scenario's variations (`None`: the robot file itself), read
        // once for the plant model and, if a run records energy, its potential energy
        let plant_robot = robot
            .varied_robot(
                scenario.mismatch.as_ref(),
                scenario.payload.as_ref(),
                scenario.armature.as_ref(),
            )
            .map_err(|e| SimError::Robot {
                file: scenario.origin.clone(),
                key: e.key,
                message: e.message,
            })?;
        let plant_model = robot.model_of(plant_robot.as_ref());
        // the controllers' belief: the same generated code at its own β when `[model]` varies
        // the robot file
        let belief = &scenario.belief;
        let nominal = robot
            .plant_model_in(
                "model",
                belief.mismatch.as_ref(),
                belief.payload.as_ref(),
                belief.armature.as_ref(),
            )
            .map_err(|e| SimError::Robot {
                file: scenario.origin.clone(),
                key: e.key,
                message: e.message,
            })?;
        let spec = &scenario.trajectory;
        let trajectory = match spec.kind {
            TrajectoryKind::Csv => match &spec.table {
                Some(table) => AnyTrajectory::Table(table.clone()),
                None => {
                    return Err(SimError::InvalidValue {
                        file: scenario.origin.clone(),
                        key: "trajectory.file".into(),
                        value: "(none)".into(),
                        reason: "kind = \"csv\" without a table read".into(),
                    });
                }
            },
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
        // The scenario's friction replaces the robot file's (the UR files have none).
        let friction = scenario.friction.or_else(|| robot.file_friction());
        let plant = Plant {
            model: plant_model,
            friction,
            disturbance: Disturbance::new(scenario.disturbance.as_ref(), scenario.seed),
            effort_limit: robot.effort_limit(),
            saturation: scenario.saturation,
        };
        let (d_bar, design_torque_bound) =
            design_bound(scenario, &nominal, &trajectory, friction.as_ref())?;
        let stiffness = estimate_stiffness(
            &plant,
            &trajectory,
            scenario.duration,
            &scenario.initial_offset,
        );
        let mut warnings = Vec::new();
        let substeps = choose_substeps(scenario, &stiffness, friction.is_some(), &mut warnings)?;
        Ok(Self {
            scenario: scenario.clone(),
            plant,
            nominal,
            trajectory,
            velocity_limit: robot.velocity_limit(),
            d_bar,
            design_torque_bound,
            stiffness,
            substeps,
            warnings,
            interrupt: None,
            plant_robot,
            energy: OnceLock::new(),
        })
    }

    /// Whether `run` records the plant's energy: the scenario's `output.energy`, by default
    /// only for the open-loop laws.
    pub fn records_energy(&self, run: &ControllerRun) -> bool {
        self.scenario
            .record_energy
            .unwrap_or_else(|| run.config.law().is_open_loop())
    }

    /// The plant's energy probe, built on first use (most runs never record energy).
    fn energy_probe(&self) -> Option<&EnergyProbe> {
        self.energy
            .get_or_init(|| {
                let robot = match &self.plant_robot {
                    Some(varied) => Ok(varied.clone()),
                    None => self.scenario.robot.robot(),
                };
                robot
                    .ok()
                    .map(|r| EnergyProbe::new(self.plant.model.clone(), &r))
            })
            .as_ref()
    }

    /// Stops every run at its next sample once `flag` is set (e.g. by a SIGINT handler); the
    /// run ends with [`StopReason::Interrupted`] and keeps what it recorded.
    pub fn with_interrupt(mut self, flag: Arc<AtomicBool>) -> Self {
        self.interrupt = Some(flag);
        self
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
    /// d̄ (rad/s²) for [`Simulation::design_torque_bound`].
    pub fn d_bar(&self) -> [f64; DOF] {
        self.d_bar
    }
    /// The torque bound τ̄ behind d̄ (N·m): the scenario's design bound plus the plant
    /// friction's bound along the reference.
    pub fn design_torque_bound(&self) -> [f64; DOF] {
        self.design_torque_bound
    }
    /// The plant's stiffness estimate.
    pub fn stiffness(&self) -> &StiffnessEstimate {
        &self.stiffness
    }
    /// RK4 substeps per control period in use (digital mode).
    pub fn substeps(&self) -> u32 {
        self.substeps
    }
    /// Warnings of the set-up (an unstable explicit substep count allowed by the user).
    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }

    /// Whether the plant's first RK4 stage of a sample period may take the controller's M̂, ĥ
    /// of that sample instead of evaluating M and h again: digital mode, an ideal sensor (the
    /// law evaluates its model at the true state) and a belief that is the plant's model (the
    /// same generated code at the same parameters). The batch does the same, so a batched run
    /// stays its single run bit for bit.
    pub fn reuses_controller_model(&self) -> bool {
        self.scenario.timing.mode == Mode::Digital
            && self.scenario.sensor.is_ideal()
            && self.plant.model.is_same_model(&self.nominal)
    }

    fn integration(&self) -> Integration {
        Integration {
            substeps: self.substeps,
            dopri: self.scenario.timing.dopri,
            initial_perturbation: [0.0; DOF],
        }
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
    /// Only set-up and sink errors; divergence, integrator failure and interruption end the run
    /// with a [`StopReason`] in the result, after every sample so far has been recorded.
    pub fn run(
        &self,
        run: &ControllerRun,
        sink: &mut dyn SampleSink,
        progress: &mut dyn FnMut(f64),
    ) -> Result<RunResult, SimError> {
        let mut controller = self.build_controller(run)?;
        self.run_with(run, controller.as_mut(), sink, progress)
    }

    /// Like [`Simulation::run`] with an already built controller (reset first). The controller
    /// must be built over [`Simulation::nominal`] (as [`Simulation::build_controller`] does):
    /// when that model is the plant's ([`Simulation::reuses_controller_model`]), the model
    /// evaluation it reports in its signals at the plant's true state is the plant's first RK4
    /// stage.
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
        self.run_integrated(run, controller, sink, progress, self.integration())
    }

    pub(crate) fn metrics_config(&self, run: &ControllerRun) -> MetricsConfig {
        let sc = &self.scenario;
        let period = sc.timing.period();
        let law_bands = controllers::reaching_band(&run.config, &self.d_bar, period);
        let reaching_band = std::array::from_fn(|i| match (&sc.reaching_band, law_bands[i]) {
            (_, Err(controllers::NoBand::NoSlidingVariable)) => {
                Err("the law has no sliding variable".to_string())
            }
            (Some(b), _) => Ok(b[i]),
            (None, Ok(b)) => Ok(b),
            (None, Err(controllers::NoBand::GainsBelowBound)) => Err(format!(
                "no reaching band: k1 ≤ d̄ = {:.3} rad/s² and K2 = 0 on joint {}",
                self.d_bar[i],
                i + 1
            )),
        });
        MetricsConfig {
            sample_period: period,
            window_start: sc.window_start,
            hold_start: self.trajectory.settle_time(),
            duration: sc.duration,
            bands: sc.bands.clone(),
            reaching_band,
            effort_limit: self.plant.effort_limit,
            has_switching_gain: switching_gain_floor(&run.config).is_some(),
        }
    }

    fn run_integrated(
        &self,
        run: &ControllerRun,
        controller: &mut dyn Controller,
        sink: &mut dyn SampleSink,
        progress: &mut dyn FnMut(f64),
        integration: Integration,
    ) -> Result<RunResult, SimError> {
        let mut metrics = MetricsAccumulator::new(self.metrics_config(run));
        let start = Instant::now();
        let mut lp = ClosedLoop::new(self, controller, integration);
        if self.records_energy(run) {
            lp.energy = self.energy_probe();
        }
        let mut energy: Option<EnergyDrift> = None;
        let mut stop = None;
        let mut t_reached;
        loop {
            let sample = lp.sample();
            let last = lp.is_last();
            metrics.push(&lp.metric_sample(&sample, !last));
            if let Some(e) = sample.energy {
                match &mut energy {
                    None => energy = Some(EnergyDrift::start(e)),
                    Some(drift) => drift.push(e),
                }
            }
            sink.record(&sample)?;
            t_reached = sample.t;
            if last {
                break;
            }
            if lp.k.is_multiple_of(1024) {
                progress(sample.t);
            }
            if let Some(reason) = lp.advance(&sample) {
                stop = Some(reason);
                break;
            }
            if self.interrupted() {
                stop = Some(StopReason::Interrupted { t: t_reached });
                break;
            }
        }
        progress(t_reached);
        let wall = start.elapsed().as_secs_f64();
        let facts = lp.finish();
        Ok(self.run_result(run, stop, metrics, facts, t_reached, wall, energy))
    }

    /// The result of `run` from its finished loop: metrics closed at the stop time, the facts
    /// completed with the time reached (s) and the wall time (s).
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn run_result(
        &self,
        run: &ControllerRun,
        stop: Option<StopReason>,
        metrics: MetricsAccumulator,
        mut facts: RunFacts,
        t_reached: f64,
        wall: f64,
        energy: Option<EnergyDrift>,
    ) -> RunResult {
        let m = metrics.finish(stop.as_ref().map(StopReason::time));
        facts.simulated_time_s = t_reached;
        facts.wall_time_s = wall;
        facts.real_time_factor = if wall > 0.0 {
            t_reached / wall
        } else {
            f64::INFINITY
        };
        facts.saturation_engaged = m.saturated_samples > 0;
        let floor = switching_gain_floor(&run.config);
        RunResult {
            label: run.label.clone(),
            law: run.config.law().name().to_string(),
            stop,
            metrics: m,
            facts,
            d_bar: self.d_bar,
            design_torque_bound: self.design_torque_bound,
            switching_gain_floor: floor,
            reaching_condition_holds: floor.map(|k| std::array::from_fn(|i| k[i] > self.d_bar[i])),
            warnings: self.warnings.clone(),
            energy,
        }
    }

    /// The plant state (q, q̇) at t = 0: the reference's plus the scenario's offsets, plus
    /// `perturbation` (rad) on every q (the convergence check's rounding probe; 0 otherwise).
    pub(crate) fn initial_plant_state(&self, perturbation: &[f64; DOF]) -> [f64; STATE] {
        let sc = &self.scenario;
        let r0 = self.trajectory.sample(0.0);
        std::array::from_fn(|i| {
            if i < DOF {
                r0.q[i] + sc.initial_offset[i] + perturbation[i]
            } else {
                r0.qd[i - DOF] + sc.initial_velocity[i - DOF]
            }
        })
    }

    /// The computation delay's initial queue: until the first command arrives, the drive holds
    /// the nominal bias torque of the initial state.
    pub(crate) fn initial_delay_queue(&self, x0: &[f64; STATE]) -> VecDeque<[f64; DOF]> {
        let samples = self.scenario.timing.delay_samples as usize;
        let mut delay = VecDeque::with_capacity(samples + 1);
        if samples > 0 {
            let (q0, qd0) = split(x0);
            let hold = self.nominal.mass_matrix_and_bias(&q0, &qd0).1;
            delay.extend(std::iter::repeat_n(hold, samples));
        }
        delay
    }

    /// The torque applied at this sample: `limited` after the computation delay.
    pub(crate) fn delayed(
        &self,
        delay: &mut VecDeque<[f64; DOF]>,
        limited: [f64; DOF],
    ) -> [f64; DOF] {
        if self.scenario.timing.delay_samples > 0 {
            delay.push_back(limited);
            delay.pop_front().unwrap_or(limited)
        } else {
            limited
        }
    }

    pub(crate) fn interrupted(&self) -> bool {
        self.interrupt
            .as_ref()
            .is_some_and(|f| f.load(Ordering::Relaxed))
    }

    /// The convergence check of `--check-convergence`: runs `run` at the scenario's step, at
    /// half of it (twice the RK4 substeps; in continuous mode tolerances ÷ 32, which halves a
    /// fifth-order step), and three times more at half the step from q(0) perturbed by
    /// 1e-12 rad in the directions of [`CONVERGENCE_PROBE_SIGNS`] (the rounding-amplification
    /// floor: the largest difference any of them makes), in lockstep, and compares them sample
    /// by sample.
    ///
    /// # Errors
    /// Set-up errors of the controller.
    pub fn check_convergence(
        &self,
        run: &ControllerRun,
        tolerance: f64,
    ) -> Result<ConvergenceReport, SimError> {
        let base = self.integration();
        let mut fine = base;
        fine.substeps = base.substeps.saturating_mul(2).min(2 * MAX_SUBSTEPS);
        fine.dopri.rtol /= 32.0;
        fine.dopri.atol /= 32.0;
        fine.dopri.max_steps_per_call = fine.dopri.max_steps_per_call.saturating_mul(2);
        // The rounding floor is measured at the finer step, where the integration is at least
        // as stable as at the base step.
        let probe = |signs: &[f64; DOF]| {
            let mut probe = fine;
            probe.initial_perturbation = signs.map(|s| s * CONVERGENCE_PROBE);
            probe
        };
        let mut c0 = self.build_controller(run)?;
        let mut c1 = self.build_controller(run)?;
        let mut probe_controllers = CONVERGENCE_PROBE_SIGNS
            .iter()
            .map(|_| self.build_controller(run))
            .collect::<Result<Vec<_>, _>>()?;
        let mut a = ClosedLoop::new(self, c0.as_mut(), base);
        let mut b = ClosedLoop::new(self, c1.as_mut(), fine);
        let mut probes: Vec<ClosedLoop<'_>> = probe_controllers
            .iter_mut()
            .zip(&CONVERGENCE_PROBE_SIGNS)
            .map(|(c, signs)| ClosedLoop::new(self, c.as_mut(), probe(signs)))
            .collect();
        let mut report = ConvergenceReport {
            label: run.label.clone(),
            mode: self.scenario.timing.mode,
            substeps: [base.substeps, fine.substeps],
            rtol: [base.dopri.rtol, fine.dopri.rtol],
            max_dq: 0.0,
            max_dq_at: 0.0,
            max_dtau: 0.0,
            floor_dq: 0.0,
            floor_dtau: 0.0,
            tolerance,
            compared_until: 0.0,
            stopped: None,
            h_rho: None,
            within_tolerance: false,
            converged: false,
        };
        // Differences of the last `guard` samples are held back: if the runs stop (diverge),
        // the divergence itself is not compared, only the motion up to 10 ms before it.
        let guard = ((0.01 / self.scenario.timing.period()).ceil() as usize).max(10);
        let mut pending: VecDeque<(f64, f64, f64, f64, f64)> = VecDeque::with_capacity(guard + 1);
        let fold = |report: &mut ConvergenceReport, d: (f64, f64, f64, f64, f64)| {
            let (t, dq, dtau, fdq, fdtau) = d;
            if dq > report.max_dq || dq.is_nan() {
                report.max_dq = dq;
                report.max_dq_at = t;
            }
            report.max_dtau = report.max_dtau.max(dtau);
            report.floor_dq = report.floor_dq.max(fdq);
            report.floor_dtau = report.floor_dtau.max(fdtau);
            report.compared_until = t;
        };
        let mut probe_running = [true; CONVERGENCE_PROBE_SIGNS.len()];
        let mut stop_a: Option<StopReason> = None;
        let mut stop_b: Option<f64> = None;
        let mut steps_after_stop = 0;
        loop {
            let (sa, sb) = (a.sample(), b.sample());
            let sp: [Sample; CONVERGENCE_PROBE_SIGNS.len()] =
                std::array::from_fn(|k| probes[k].sample());
            if stop_a.is_none() && stop_b.is_none() {
                let mut d = (sa.t, 0.0_f64, 0.0_f64, 0.0_f64, 0.0_f64);
                for i in 0..DOF {
                    let dq = (sa.q[i] - sb.q[i]).abs();
                    d.1 = if dq.is_nan() { dq } else { d.1.max(dq) };
                    d.2 = d.2.max((sa.tau[i] - sb.tau[i]).abs());
                    for (sp, _) in sp.iter().zip(&probe_running).filter(|(_, r)| **r) {
                        d.3 = d.3.max((sb.q[i] - sp.q[i]).abs());
                        d.4 = d.4.max((sb.tau[i] - sp.tau[i]).abs());
                    }
                }
                pending.push_back(d);
                if pending.len() > guard
                    && let Some(old) = pending.pop_front()
                {
                    fold(&mut report, old);
                }
            }
            if a.is_last() || steps_after_stop > 4 * guard {
                break;
            }
            // After the first stop, the other run goes on (up to 4 guard windows) to see whether
            // it stops at the same time: then the stop is not an integration artefact.
            if stop_a.is_none() {
                stop_a = a.advance(&sa);
            }
            if stop_b.is_none() {
                stop_b = b.advance(&sb).map(|r| r.time());
            }
            // a probe that stops is not compared any further (its state after the stop is
            // not a trajectory of the closed loop)
            for ((p, sp), running) in probes.iter_mut().zip(&sp).zip(probe_running.iter_mut()) {
                if *running && p.advance(sp).is_some() {
                    *running = false;
                }
            }
            if stop_a.is_some() || stop_b.is_some() {
                steps_after_stop += 1;
                if stop_a.is_some() && stop_b.is_some() {
                    break;
                }
            }
            if self.interrupted() {
                report.stopped = Some(StopReason::Interrupted { t: sa.t }.to_string());
                break;
            }
        }
        let same_stop = match (&stop_a, stop_b) {
            (None, None) => {
                while let Some(d) = pending.pop_front() {
                    fold(&mut report, d);
                }
                true
            }
            (Some(ra), Some(tb)) => {
                report.stopped = Some(format!("{ra} (at half the step: t = {tb:.4} s)"));
                (ra.time() - tb).abs() <= 2.0 * self.scenario.timing.period()
            }
            (Some(ra), None) => {
                report.stopped = Some(format!("{ra}; at half the step the run does not stop"));
                false
            }
            (None, Some(tb)) => {
                report.stopped = Some(format!(
                    "at half the step the run stops at t = {tb:.4} s; at the full step it does not"
                ));
                false
            }
        };
        report.h_rho = match self.scenario.timing.mode {
            Mode::Digital => Some(
                self.stiffness
                    .h_rho(self.scenario.timing.period(), base.substeps),
            ),
            Mode::Continuous => None,
        };
        let stable = report.h_rho.is_none_or(|x| x <= RK4_STABLE_H_RHO);
        report.within_tolerance = same_stop
            && stable
            && report.max_dq.is_finite()
            && report.max_dq <= tolerance.max(FLOOR_FACTOR * report.floor_dq);
        report.converged = report.stopped.is_none() && report.within_tolerance;
        Ok(report)
    }
}

/// q(0) perturbation of the rounding-floor probes of the convergence check (rad).
pub const CONVERGENCE_PROBE: f64 = 1e-12;
/// The directions of the rounding-floor probes (signs per joint): a chaotic closed loop (a
/// limit cycle of a non-Lipschitz law) amplifies perturbations by amounts that depend on their
/// direction by an order of magnitude, so the floor is the largest response of three.
pub const CONVERGENCE_PROBE_SIGNS: [[f64; DOF]; 3] =
    [[1.0; DOF], [-1.0; DOF], [1.0, -1.0, 1.0, -1.0, 1.0, -1.0]];
/// A step-halving difference up to this multiple of the rounding floor counts as converged.
pub const FLOOR_FACTOR: f64 = 10.0;
/// Default tolerance of the convergence check on max |Δq| (rad). Smooth laws on a non-stiff
/// plant agree to ~1e-12 rad; a stiff friction mode resolved at `h·ρ ≤ 1` costs at most a few
/// 1e-9 rad in its heavily damped transient.
pub const DEFAULT_CONVERGENCE_TOLERANCE: f64 = 1e-8;

/// What `--check-convergence` reports for one controller.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ConvergenceReport {
    /// Controller label.
    pub label: String,
    /// Mode.
    pub mode: Mode,
    /// RK4 substeps per period of the two runs (digital mode).
    pub substeps: [u32; 2],
    /// Relative tolerances of the two runs (continuous mode).
    pub rtol: [f64; 2],
    /// max over samples and joints of |q_h − q_{h/2}| (rad).
    pub max_dq: f64,
    /// Time of that maximum (s).
    pub max_dq_at: f64,
    /// max |τ_h − τ_{h/2}| (N·m).
    pub max_dtau: f64,
    /// max |q_{h/2} − q_{h/2}(q(0) + 1e-12 rad·s)| over the probe directions s of
    /// [`CONVERGENCE_PROBE_SIGNS`] (rad): how much the closed loop amplifies a rounding-sized
    /// perturbation; step-halving differences below `FLOOR_FACTOR ×` this are rounding. A probe
    /// that stops (diverges) counts up to its last sample before the stop.
    pub floor_dq: f64,
    /// The same for τ (N·m).
    pub floor_dtau: f64,
    /// The absolute tolerance on max |Δq| (rad).
    pub tolerance: f64,
    /// Last compared sample time (s).
    pub compared_until: f64,
    /// Why the comparison stopped early, if it did.
    pub stopped: Option<String>,
    /// `h·ρ` of the base step against the plant's stiffness (digital mode); above
    /// `RK4_STABLE_H_RHO` the run is never reported converged (an unstable integration also
    /// amplifies the floor probe).
    pub h_rho: Option<f64>,
    /// `max_dq ≤ max(tolerance, FLOOR_FACTOR · floor_dq)` over the samples compared, and, if
    /// the run stops, the half-step run stops within two samples of it (up to 10 ms before the
    /// stop are compared).
    pub within_tolerance: bool,
    /// `within_tolerance` over the whole run (it did not stop early).
    pub converged: bool,
}

impl std::fmt::Display for ConvergenceReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let how = match self.mode {
            Mode::Digital => format!("RK4 {} vs {} substeps", self.substeps[0], self.substeps[1]),
            Mode::Continuous => format!("rtol {:.1e} vs {:.1e}", self.rtol[0], self.rtol[1]),
        };
        let verdict = if self.converged {
            if self.max_dq <= self.tolerance {
                "converged".to_string()
            } else {
                format!(
                    "converged to the rounding floor (the closed loop amplifies a 1e-12 rad \
                     perturbation to {:.2e} rad)",
                    self.floor_dq
                )
            }
        } else if let Some(x) = self.h_rho.filter(|x| *x > RK4_STABLE_H_RHO) {
            format!(
                "NOT CONVERGED: h·ρ = {x:.3} is outside RK4's stability region (≤ {RK4_STABLE_H_RHO})"
            )
        } else if let Some(s) = &self.stopped {
            format!(
                "{} up to the stop; not checked to the end: {s}",
                if self.within_tolerance {
                    "within tolerance"
                } else {
                    "NOT CONVERGED"
                }
            )
        } else {
            "NOT CONVERGED".to_string()
        };
        write!(
            f,
            "{}: {how}: max |Δq| = {:.2e} rad (at t = {:.3} s), max |Δτ| = {:.2e} N·m; rounding \
             floor {:.2e} rad / {:.2e} N·m; tolerance {:.0e} rad: {verdict}",
            self.label,
            self.max_dq,
            self.max_dq_at,
            self.max_dtau,
            self.floor_dq,
            self.floor_dtau,
            self.tolerance
        )
    }
}

/// d̄ along the reference at a bounded number of points (the reference is constant after its
/// settle time, so the points cover `[0, min(duration, settle)]` and the end).
///
/// The torque bound is the scenario's design bound plus, when the plant has friction, the
/// friction's own bound along the reference `F_c + F_v·max|q̇_d|`: the controllers' model has no
/// friction, so it is part of the lumped uncertainty. Returns (d̄ in rad/s², τ̄ used in N·m).
fn design_bound(
    scenario: &Scenario,
    nominal: &RigidBodyModel,
    trajectory: &AnyTrajectory,
    friction: Option<&crate::config::Friction>,
) -> Result<([f64; DOF], [f64; DOF]), SimError> {
    let span = scenario.duration.min(trajectory.settle_time()).max(0.0);
    let n = ((span / 0.01).ceil() as usize).clamp(1, D_BAR_POINTS - 1);
    let refs: Vec<Reference> = (0..=n)
        .map(|k| trajectory.sample(span * k as f64 / n as f64))
        .chain(std::iter::once(trajectory.sample(scenario.duration)))
        .collect();
    let mut tau_bar = scenario.design_disturbance_bound;
    if let Some(f) = friction {
        let bound = f.bound_along(&refs);
        for j in 0..DOF {
            tau_bar[j] += bound[j];
        }
    }
    let qs = refs.iter().map(|r| r.q);
    controllers::acceleration_bound(nominal, qs, &tau_bar)
        .map(|d| (d, tau_bar))
        .map_err(|e| SimError::Robot {
            file: scenario.origin.clone(),
            key: "robot".into(),
            message: e.to_string(),
        })
}

/// The RK4 substep count: automatic from the stiffness, or the explicit count if it is stable.
fn choose_substeps(
    scenario: &Scenario,
    stiffness: &StiffnessEstimate,
    friction: bool,
    warnings: &mut Vec<String>,
) -> Result<u32, SimError> {
    let timing = &scenario.timing;
    let period = timing.period();
    let required = stiffness.required_substeps(period);
    let cause = match stiffness.dominant_friction_joint() {
        Some(j) => format!(
            "the smoothed Coulomb/viscous friction of joint {j}: (F_v + F_c/v_s)/M_{j}{j} = \
             {:.3e} 1/s",
            stiffness.friction_rate[j - 1]
        ),
        None => "the rigid-body dynamics".to_string(),
    };
    let fix_keys = if friction {
        "or a larger `plant.friction.smoothing-velocity`, which lowers the stiffness"
    } else {
        "the stiffness is the rigid body's own"
    };
    if timing.mode == Mode::Continuous {
        return Ok(1);
    }
    match timing.substeps {
        None => {
            if required > u64::from(MAX_SUBSTEPS) {
                return Err(SimError::InvalidValue {
                    file: scenario.origin.clone(),
                    key: "timing.substeps".into(),
                    value: "\"auto\"".into(),
                    reason: format!(
                        "the plant's stiffest mode is {:.3e} 1/s ({cause}); \"auto\" keeps h·ρ ≤ \
                         {RK4_ACCURATE_H_RHO}, i.e. {required} substeps per {period:.3e} s period, \
                         more than the limit of {MAX_SUBSTEPS}: use a larger \
                         `plant.friction.smoothing-velocity` or a higher `timing.rate`",
                        stiffness.spectral_radius
                    ),
                });
            }
            Ok(required as u32)
        }
        Some(n) => {
            let h_rho = stiffness.h_rho(period, n);
            if h_rho <= RK4_STABLE_H_RHO {
                return Ok(n);
            }
            let message = format!(
                "{n} RK4 substeps per {period:.3e} s period give h·ρ = {h_rho:.3} > \
                 {RK4_STABLE_H_RHO} (the plant's stiffest mode is {:.3e} 1/s: {cause}); RK4 is \
                 unstable or far from converged there: use `substeps = \"auto\"` ({required} \
                 here, h·ρ ≤ {RK4_ACCURATE_H_RHO}) or at least {stable} ({fix_keys})",
                stiffness.spectral_radius,
                stable = stiffness.stable_substeps(period)
            );
            if timing.allow_unstable {
                warnings.push(format!(
                    "{}: `timing.substeps`: {message}; running anyway (--allow-unstable)",
                    scenario.origin
                ));
                Ok(n)
            } else {
                Err(SimError::InvalidValue {
                    file: scenario.origin.clone(),
                    key: "timing.substeps".into(),
                    value: n.to_string(),
                    reason: format!("{message}; or pass --allow-unstable"),
                })
            }
        }
    }
}

/// The closed-loop right-hand side of the continuous mode, `ẏ = F(t, y)` with
/// `y = (q, q̇, z)`: the law's continuous-time torque (saturated if the scenario clamps)
/// drives the plant, and the law's state derivative is appended. A pure function of `(t, y)`.
pub struct ClosedLoopRhs<'a> {
    plant: &'a Plant,
    trajectory: &'a AnyTrajectory,
    controller: &'a dyn Controller,
}

impl<'a> ClosedLoopRhs<'a> {
    /// The right-hand side over `plant`, `trajectory` and `controller`.
    pub fn new(
        plant: &'a Plant,
        trajectory: &'a AnyTrajectory,
        controller: &'a dyn Controller,
    ) -> Self {
        Self {
            plant,
            trajectory,
            controller,
        }
    }

    /// `F(t, y)`; also returns the applied torque and the law's signals.
    #[inline]
    pub fn eval(
        &self,
        t: f64,
        y: &[f64; AUGMENTED],
    ) -> ([f64; AUGMENTED], [f64; DOF], [f64; DOF], ControllerSignals) {
        let x: [f64; STATE] = std::array::from_fn(|i| y[i]);
        let z: [f64; DOF] = std::array::from_fn(|i| y[STATE + i]);
        let (q, qd) = split(&x);
        let r = self.trajectory.sample(t);
        let mut z_dot = [0.0; DOF];
        let mut signals = ControllerSignals::default();
        let command = self.controller.torque_continuous(
            t,
            &JointState { q, qd },
            &r,
            &z,
            &mut z_dot,
            &mut signals,
        );
        let (applied, _) = self.plant.saturate(&command);
        let xd = self.plant.derivative(t, &x, &applied);
        let mut out = [0.0; AUGMENTED];
        out[..STATE].copy_from_slice(&xd);
        out[STATE..].copy_from_slice(&z_dot);
        (out, applied, command, signals)
    }
}

/// One closed loop in progress: state, controller, sensor, delay line and integrator.
struct ClosedLoop<'a> {
    sim: &'a Simulation,
    controller: &'a mut dyn Controller,
    integration: Integration,
    y: [f64; AUGMENTED],
    sensor: Sensor,
    delay: VecDeque<[f64; DOF]>,
    dopri: Dopri5<AUGMENTED>,
    k: u64,
    n_steps: u64,
    period: f64,
    facts: RunFacts,
    last_clipped: bool,
    /// The probe of a run that records energy.
    energy: Option<&'a EnergyProbe>,
    /// Whether the plant's first RK4 stage reuses the controller's model evaluation
    /// ([`Simulation::reuses_controller_model`]).
    reuses_model: bool,
    /// The reference terms of the latest sample.
    reference_terms: ReferenceTerms,
}

impl<'a> ClosedLoop<'a> {
    fn new(
        sim: &'a Simulation,
        controller: &'a mut dyn Controller,
        integration: Integration,
    ) -> Self {
        controller.reset();
        let sc = &sim.scenario;
        let period = sc.timing.period();
        let r0 = sim.trajectory.sample(0.0);
        let x0 = sim.initial_plant_state(&integration.initial_perturbation);
        let mut y = [0.0; AUGMENTED];
        y[..STATE].copy_from_slice(&x0);
        let (q0, qd0) = split(&x0);
        let z0 = controller.initial_continuous_state(&JointState { q: q0, qd: qd0 }, &r0);
        y[STATE..].copy_from_slice(&z0);
        // Computation delay: the command computed at step k is applied at step k + d.
        let delay = sim.initial_delay_queue(&x0);
        Self {
            sim,
            controller,
            integration,
            y,
            sensor: Sensor::new(sc.sensor, sc.seed, period),
            delay,
            dopri: Dopri5::new(integration.dopri),
            k: 0,
            n_steps: (sc.duration * sc.timing.rate).round() as u64,
            period,
            facts: RunFacts {
                substeps: (sc.timing.mode == Mode::Digital).then_some(integration.substeps),
                ..RunFacts::default()
            },
            last_clipped: false,
            energy: None,
            reuses_model: sim.reuses_controller_model(),
            reference_terms: ReferenceTerms::default(),
        }
    }

    fn is_last(&self) -> bool {
        self.k >= self.n_steps
    }

    fn plant_state(&self) -> [f64; STATE] {
        std::array::from_fn(|i| self.y[i])
    }

    /// The sample at t_k: measures, evaluates the controller (digital mode: advances its
    /// discrete state), saturates and delays.
    fn sample(&mut self) -> Sample {
        let sim = self.sim;
        let t = self.k as f64 * self.period;
        let reference = sim.trajectory.sample(t);
        let (q, qd) = split(&self.plant_state());
        let (command, signals) = match sim.scenario.timing.mode {
            Mode::Digital => {
                let measured = self.sensor.measure(&q, &qd);
                let c = self.controller.torque(t, &measured, &reference);
                (c, *self.controller.signals())
            }
            Mode::Continuous => {
                let rhs = ClosedLoopRhs::new(&sim.plant, &sim.trajectory, &*self.controller);
                let (_, _, c, s) = rhs.eval(t, &self.y);
                (c, s)
            }
        };
        self.facts.controller_steps += 1;
        self.facts.controller_evaluations += 1;
        let (limited, clipped) = sim.plant.saturate(&command);
        self.last_clipped = clipped;
        let applied = sim.delayed(&mut self.delay, limited);
        Sample {
            t,
            q,
            qd,
            reference,
            tau: applied,
            tau_command: command,
            signals,
            flange: sim.nominal.forward_kinematics(&q).1,
            flange_desired: self
                .reference_terms
                .update(&sim.nominal, &reference)
                .flange_desired,
            energy: self.energy.map(|probe| probe.energy(&q, &qd)),
        }
    }

    /// The metrics' view of the sample [`ClosedLoop::sample`] just returned.
    fn metric_sample(&self, sample: &Sample, applied: bool) -> MetricSample {
        // the terms `sample()` computed for this sample's reference
        debug_assert_eq!(
            self.reference_terms.flange_desired, sample.flange_desired,
            "metric_sample of another sample than the last"
        );
        let tau_ff = self.reference_terms.tau_ff;
        metric_sample(sample, tau_ff, self.last_clipped, applied)
    }

    /// Integrates the plant over [t_k, t_k+1) with the sample's held torque (digital mode) or
    /// the continuous-time law (continuous mode); then checks for divergence. In digital mode,
    /// when the controller's model is the plant's and it measured the true state, the first
    /// RK4 stage takes the controller's M̂, ĥ of this sample instead of evaluating them again.
    fn advance(&mut self, sample: &Sample) -> Option<StopReason> {
        let sim = self.sim;
        let t = self.k as f64 * self.period;
        match sim.scenario.timing.mode {
            Mode::Digital => {
                let plant = &sim.plant;
                let applied = &sample.tau;
                let mut f = |tt: f64, xx: &[f64; STATE]| plant.derivative(tt, xx, applied);
                let n = self.integration.substeps;
                let x0 = self.plant_state();
                // the controller's evaluation, if it was made at exactly this state
                let (q0, qd0) = split(&x0);
                let bits = |v: &[f64; DOF]| v.map(f64::to_bits);
                let shared = sample.signals.model.as_ref().filter(|m| {
                    self.reuses_model && bits(&m.q) == bits(&q0) && bits(&m.qd) == bits(&qd0)
                });
                let x = match shared {
                    Some(model) => {
                        let k1 = plant.derivative_with_model(t, &x0, applied, model);
                        self.facts.model_reuses += 1;
                        rk4_substeps_from_slope(&mut f, t, &x0, self.period, n, &k1)
                    }
                    None => rk4_substeps(&mut f, t, &x0, self.period, n),
                };
                self.y[..STATE].copy_from_slice(&x);
                self.facts.plant_steps += u64::from(n);
                self.facts.rhs_evaluations += 4 * u64::from(n);
            }
            Mode::Continuous => {
                let rhs = ClosedLoopRhs::new(&sim.plant, &sim.trajectory, &*self.controller);
                let mut f = |tt: f64, yy: &[f64; AUGMENTED]| rhs.eval(tt, yy).0;
                let res = self
                    .dopri
                    .integrate(&mut f, t, t + self.period, &mut self.y);
                if let Err(e) = res {
                    return Some(StopReason::IntegratorFailed {
                        t,
                        message: e.to_string(),
                    });
                }
            }
        }
        self.k += 1;
        sim.divergence(&self.plant_state(), t + self.period)
    }

    fn finish(mut self) -> RunFacts {
        if self.sim.scenario.timing.mode == Mode::Continuous {
            let s = self.dopri.stats();
            self.facts.plant_steps = s.accepted;
            self.facts.rhs_evaluations = s.rhs_evaluations;
            self.facts.controller_evaluations += s.rhs_evaluations;
            self.facts.adaptive = Some(s);
        }
        self.facts
    }
}

/// The reference's flange position (m) and the nominal feed-forward torque τ_ff = ID(q_d, q̇_d,
/// q̈_d) (N·m) of the latest sample, recomputed only when the reference changes: a held
/// reference (the hold phase of a move) reuses them, bit for bit what a recomputation gives.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct ReferenceTerms {
    key: Option<[u64; 3 * DOF]>,
    /// Flange position of q_d (m).
    pub(crate) flange_desired: [f64; 3],
    /// τ_ff (N·m).
    pub(crate) tau_ff: [f64; DOF],
}

impl ReferenceTerms {
    /// The terms of reference `r` on the `nominal` model.
    #[inline]
    pub(crate) fn update(&mut self, nominal: &RigidBodyModel, r: &Reference) -> &Self {
        let key: [u64; 3 * DOF] = std::array::from_fn(|k| {
            let v = match k / DOF {
                0 => r.q[k % DOF],
                1 => r.qd[k % DOF],
                _ => r.qdd[k % DOF],
            };
            v.to_bits()
        });
        if self.key != Some(key) {
            self.key = Some(key);
            self.flange_desired = nominal.forward_kinematics(&r.q).1;
            self.tau_ff = nominal.inverse_dynamics(&r.q, &r.qd, &r.qdd);
        }
        self
    }
}

/// The metrics' view of a sample: `tau_ff` the nominal inverse dynamics of its reference (N·m),
/// `saturated` whether its command was clipped, `applied` whether its torque acts on the plant
/// (not the last sample).
pub(crate) fn metric_sample(
    sample: &Sample,
    tau_ff: [f64; DOF],
    saturated: bool,
    applied: bool,
) -> MetricSample {
    let (p, pd) = (sample.flange, sample.flange_desired);
    let cart = ((p[0] - pd[0]).powi(2) + (p[1] - pd[1]).powi(2) + (p[2] - pd[2]).powi(2)).sqrt();
    MetricSample {
        t: sample.t,
        e: sample.error(),
        tau: sample.tau,
        tau_command: sample.tau_command,
        tau_ff,
        s: sample.signals.s,
        k1: sample.signals.k1,
        cartesian_error: cart,
        saturated,
        applied,
    }
}

impl Simulation {
    /// The joint speeds (rad/s) beyond which [`Simulation::divergence`] stops the run:
    /// `divergence-factor` × each joint's velocity limit.
    pub(crate) fn divergence_thresholds(&self) -> [f64; DOF] {
        std::array::from_fn(|i| self.scenario.divergence_factor * self.velocity_limit[i])
    }

    /// Why the run must stop at t (s) with plant state `x`, if it must: a non-finite state or a
    /// joint speed beyond `divergence-factor` × its limit.
    pub(crate) fn divergence(&self, x: &[f64; STATE], t: f64) -> Option<StopReason> {
        for i in 0..DOF {
            if !(x[i].is_finite() && x[DOF + i].is_finite()) {
                return Some(StopReason::NonFinite { t, joint: i + 1 });
            }
        }
        let thresholds = self.divergence_thresholds();
        for i in 0..DOF {
            let threshold = thresholds[i];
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Scenario;
    use controllers::{ControllerConfig, Law, Preset};

    /// Runs `run` on `sim` in the digital loop with the first-stage reuse on or off; returns
    /// q at every sample and the result.
    fn run_with_reuse(
        sim: &Simulation,
        run: &ControllerRun,
        reuse: bool,
    ) -> (Vec<[f64; DOF]>, RunResult) {
        let mut controller = sim.build_controller(run).unwrap();
        let mut metrics = MetricsAccumulator::new(sim.metrics_config(run));
        let mut lp = ClosedLoop::new(sim, &mut *controller, sim.integration());
        lp.reuses_model = reuse;
        let mut qs = Vec::new();
        loop {
            let sample = lp.sample();
            let last = lp.is_last();
            metrics.push(&lp.metric_sample(&sample, !last));
            qs.push(sample.q);
            if last {
                break;
            }
            assert!(lp.advance(&sample).is_none());
        }
        let t = qs.len() as f64 * sim.scenario().timing.period();
        let facts = lp.finish();
        let result = sim.run_result(run, None, metrics, facts, t, 1.0, None);
        (qs, result)
    }

    #[test]
    fn the_first_stage_reuse_changes_only_rounding() {
        // Two closed loops that differ only in rounding: the first 100 ms agree to 1e-12 rad;
        // over the whole run the tracking metrics (RMS and max error, effort) of the smooth laws
        // agree to 1e-12 relative (measured ≤ 3.4e-13), those of the terminal laws, whose
        // sampled limit cycles amplify rounding, to 1e-3 (measured ≤ 2.5e-4, in joint 4's
        // RMS error of 3e-5 rad).
        let sc = Scenario::load("paper").unwrap();
        let sim = Simulation::new(&sc).unwrap();
        assert!(sim.reuses_controller_model());
        for run in &sc.compare {
            let (q_reuse, with) = run_with_reuse(&sim, run, true);
            let (q_eval, without) = run_with_reuse(&sim, run, false);
            // one reuse per sample period (the first stage of its first substep)
            let periods = with.facts.plant_steps / u64::from(with.facts.substeps.unwrap());
            assert_eq!(with.facts.model_reuses, periods);
            assert_eq!(without.facts.model_reuses, 0);
            let early = (0.1 / sc.timing.period()) as usize;
            let mut differs = false;
            for (k, (a, b)) in q_reuse.iter().zip(&q_eval).enumerate() {
                for i in 0..DOF {
                    differs |= a[i] != b[i];
                    if k <= early {
                        assert!((a[i] - b[i]).abs() <= 1e-12, "{} sample {k}", run.label);
                    }
                }
            }
            // the reuse is a different (equally exact) rounding, so it must show somewhere
            assert!(differs, "{}: reuse had no effect", run.label);
            let (m, n) = (&with.metrics, &without.metrics);
            let rel = match run.config.law() {
                Law::Ntsm | Law::Fgstsm => 1e-3,
                _ => 1e-12,
            };
            let close = |x: f64, y: f64| (x - y).abs() <= rel * x.abs().max(y.abs());
            let pairs = [
                (m.rms_error.unwrap(), n.rms_error.unwrap()),
                (m.max_error.unwrap(), n.max_error.unwrap()),
                (m.effort.unwrap(), n.effort.unwrap()),
            ];
            for (x, y) in pairs {
                for i in 0..DOF {
                    assert!(close(x[i], y[i]), "{}: {} vs {}", run.label, x[i], y[i]);
                }
            }
        }
    }

    #[test]
    fn reference_terms_are_the_recomputed_ones_at_every_sample() {
        // `paper` moves for 5 s and holds to 8 s: the terms change during the move and repeat
        // during the hold; either way they equal a fresh evaluation bit for bit
        let sc = Scenario::load("paper").unwrap();
        let sim = Simulation::new(&sc).unwrap();
        let nominal = sim.nominal();
        let mut terms = ReferenceTerms::default();
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        for k in (0..8000).step_by(7) {
            let r = sim.trajectory().sample(k as f64 * 1e-3);
            let cached = *terms.update(nominal, &r);
            let fk = nominal.forward_kinematics(&r.q).1;
            let id = nominal.inverse_dynamics(&r.q, &r.qd, &r.qdd);
            assert_eq!(bits(&cached.flange_desired), bits(&fk), "sample {k}");
            assert_eq!(bits(&cached.tau_ff), bits(&id), "sample {k}");
        }
    }

    #[test]
    fn continuous_rhs_is_a_pure_function_of_time_and_state() {
        let sc = Scenario::load("continuous").unwrap();
        let sim = Simulation::new(&sc).unwrap();
        let mut cfg = ControllerConfig::preset(Law::Fgstsm, Preset::Paper);
        cfg.set_sample_period(sc.timing.period());
        let controller = cfg.build(sim.nominal().clone()).unwrap();
        let rhs = ClosedLoopRhs::new(sim.plant(), sim.trajectory(), &*controller);
        let r = sim.trajectory().sample(0.3);
        let mut y = [0.0; AUGMENTED];
        for i in 0..DOF {
            y[i] = r.q[i] + 0.01;
            y[DOF + i] = r.qd[i] - 0.02;
            y[STATE + i] = 0.003 * i as f64;
        }
        let first = rhs.eval(0.3, &y);
        // Evaluations elsewhere (stage points, rejected steps) leave no trace.
        for k in 0..50 {
            let mut other = y;
            other[k % AUGMENTED] += 0.1 * k as f64;
            let _ = rhs.eval(0.3 + 1e-4 * k as f64, &other);
        }
        let again = rhs.eval(0.3, &y);
        assert_eq!(first.0, again.0);
        assert_eq!(first.1, again.1);
        // The filter state is part of the state: its derivative is (s − z)/τ_f.
        let s = first.3.s;
        for i in 0..DOF {
            let expected = (s[i] - y[STATE + i]) / controllers::DEFAULT_S_DOT_TIME_CONSTANT;
            assert!((first.0[STATE + i] - expected).abs() <= 1e-9 * expected.abs().max(1.0));
        }
    }
}
