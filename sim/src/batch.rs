//! Batched closed loops: N independent runs advanced in lockstep, one per SIMD lane.
//!
//! [`simulate_batch`] runs up to `T::LANES` members — each a [`Simulation`] (its own plant,
//! perturbed through the parametric generated code, its own disturbance, sensor and noise seed)
//! and a [`ControllerRun`] — through the digital closed loop at once: the controller
//! ([`LaneController`]) and the plant's RK4 integration ([`LaneModel`]) evaluate every lane in
//! one SIMD pass, and so do the metrics when the members share one metrics configuration
//! ([`LaneMetrics`], else each run pushes its own samples), and so do saturation, the
//! computation delay and the divergence check (each lane at its own run's limits); the
//! reference, the sensor and the disturbance and friction torques stay per run (scalar, the
//! code the single run uses). Every operation on a lane is the single run's, so
//! each member's result equals its [`Simulation::run`] result bit for bit
//! (`sim/tests/batch.rs`); only the wall-time facts differ (a member's wall time is the batch's
//! divided by its members).
//!
//! A run that diverges is recorded as the single run would record it, then masked: its lane
//! restarts from its initial state and its samples are no longer counted. Nothing is
//! allocated per step.
//!
//! Members batch together when [`batch_key`] says they are alike (same law and gains, same
//! timing and substeps, the same kind of plant and belief model of one robot, the same
//! disturbance/friction structure); runs the batch cannot take (continuous mode, open-loop
//! laws, energy recording, a model only the numeric reference evaluates) return
//! [`NotBatchable`] and run alone.

use std::time::Instant;

use controllers::{
    ControllerConfig, ControllerSignals, DOF, JointState, Lane, LaneController, LaneDynamics,
    LaneLawError, LaneReference, LaneState, Reference,
};
use ur5_dyn_generated::{BaseParameterLanes, GeneratedRobot};

use crate::SimError;
use crate::config::{ControllerRun, Mode};
use crate::integrate::{rk4_substeps, rk4_substeps_from_slope};
use crate::mass_solve::accelerations;
use crate::metrics::{LaneMetricSample, LaneMetrics, MetricsAccumulator};
use crate::model::RigidBodyModel;
use crate::plant::{Disturbance, Plant, STATE, Sensor, split, stack_state};
use crate::simulate::{
    ReferenceTerms, RunFacts, RunResult, Sample, Simulation, StopReason, metric_sample,
};
use crate::trajectory::Trajectory;

/// A rigid-body model over lanes: the fixed generated code of one robot (the same model in
/// every lane) or the parametric generated code at each lane's own β.
#[derive(Clone, Copy, Debug)]
pub enum LaneModel<T> {
    /// One compiled-in robot's fixed code.
    Generated(GeneratedRobot),
    /// The parametric code of one robot, lane k at run k's β.
    Parametric(BaseParameterLanes<T>),
}

impl<T: Lane> LaneModel<T> {
    /// The lanes' models, if they are all the same robot's fixed code or all one robot's
    /// parametric code (`None` for a mix, or a numeric model).
    pub fn of(models: &[&RigidBodyModel]) -> Option<Self> {
        let first = models.first()?;
        match first {
            RigidBodyModel::Generated(robot) => models
                .iter()
                .all(|m| matches!(m, RigidBodyModel::Generated(r) if r == robot))
                .then_some(LaneModel::Generated(*robot)),
            RigidBodyModel::Parametric(set) => {
                let robot = set.robot();
                let mut sets = Vec::with_capacity(T::LANES);
                for k in 0..T::LANES {
                    match models.get(k).unwrap_or(first) {
                        RigidBodyModel::Parametric(b) if b.robot() == robot => sets.push(&**b),
                        _ => return None,
                    }
                }
                BaseParameterLanes::from_sets(&sets, |lane| T::from_lanes(lane))
                    .ok()
                    .map(LaneModel::Parametric)
            }
            RigidBodyModel::Numeric(_) => None,
        }
    }

    /// The robot.
    pub fn robot(&self) -> GeneratedRobot {
        match self {
            LaneModel::Generated(r) => *r,
            LaneModel::Parametric(b) => b.robot(),
        }
    }

    /// q̈ = M⁻¹(τ − h) of every lane (rad/s²).
    #[inline]
    pub fn forward_dynamics(&self, q: &[T; DOF], qd: &[T; DOF], tau: &[T; DOF]) -> [T; DOF] {
        match self {
            LaneModel::Generated(r) => r.forward_dynamics_lanes(q, qd, tau),
            LaneModel::Parametric(b) => b.forward_dynamics(q, qd, tau),
        }
    }

    /// q̈ = M⁻¹(τ − h) of every lane (rad/s²) for this model's own (M, h) at the lane's state
    /// (kg·m², N·m; from [`LaneDynamics::mass_matrix_and_bias`]): the fixed code's solve with
    /// M's structural entries folded in, or the full tip-first solve for the parametric code,
    /// whose M has no fixed entries. Both give the bits of the full solve.
    #[inline]
    pub fn accelerations(&self, m: &[[T; DOF]; DOF], tau: &[T; DOF], h: &[T; DOF]) -> [T; DOF] {
        match self {
            LaneModel::Generated(r) => {
                r.solve_mass_matrix_lanes(m, &std::array::from_fn(|i| tau[i] - h[i]))
            }
            LaneModel::Parametric(_) => accelerations(m, tau, h),
        }
    }
}

impl<T: Lane> LaneDynamics<T> for LaneModel<T> {
    #[inline]
    fn mass_matrix_and_bias(&self, q: &[T; DOF], qd: &[T; DOF]) -> ([[T; DOF]; DOF], [T; DOF]) {
        match self {
            LaneModel::Generated(r) => r.mass_matrix_and_bias_lanes(q, qd),
            LaneModel::Parametric(b) => b.mass_matrix_and_bias(q, qd),
        }
    }
}

/// Why a run cannot join a batch (it runs alone, with [`Simulation::run`]).
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum NotBatchable {
    /// The continuous mode integrates the law inside an adaptive step.
    #[error("continuous-mode runs are not batched")]
    ContinuousMode,
    /// The open-loop laws have no lane form.
    #[error("law `{0}` is not batched")]
    Law(&'static str),
    /// Energy is recorded per sample by the single run.
    #[error("runs that record energy are not batched")]
    RecordsEnergy,
    /// Only the generated code runs over lanes.
    #[error("the {0} model is numeric (not compiled in); it is not batched")]
    NumericModel(&'static str),
}

/// What members of one batch must share.
#[derive(Clone, Debug, PartialEq)]
pub struct BatchKey {
    config: ControllerConfig,
    rate: f64,
    steps: u64,
    substeps: u32,
    delay_samples: u32,
    plant: ModelKind,
    belief: ModelKind,
    disturbed: bool,
    friction: bool,
    reuses_model: bool,
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum ModelKind {
    Generated(GeneratedRobot),
    Parametric(GeneratedRobot),
}

impl ModelKind {
    fn of(model: &RigidBodyModel, what: &'static str) -> Result<Self, NotBatchable> {
        match model {
            RigidBodyModel::Generated(r) => Ok(ModelKind::Generated(*r)),
            RigidBodyModel::Parametric(b) => Ok(ModelKind::Parametric(b.robot())),
            RigidBodyModel::Numeric(_) => Err(NotBatchable::NumericModel(what)),
        }
    }
}

/// The key of `run` on `sim`: members with equal keys can share a batch.
///
/// # Errors
/// [`NotBatchable`] naming why the run must run alone.
pub fn batch_key(sim: &Simulation, run: &ControllerRun) -> Result<BatchKey, NotBatchable> {
    let sc = sim.scenario();
    if sc.timing.mode != Mode::Digital {
        return Err(NotBatchable::ContinuousMode);
    }
    let law = run.config.law();
    if law.is_open_loop() {
        return Err(NotBatchable::Law(law.name()));
    }
    if sim.records_energy(run) {
        return Err(NotBatchable::RecordsEnergy);
    }
    let plant = sim.plant();
    Ok(BatchKey {
        config: run.config.clone(),
        rate: sc.timing.rate,
        steps: steps(sim),
        substeps: sim.substeps(),
        delay_samples: sc.timing.delay_samples,
        plant: ModelKind::of(&plant.model, "plant")?,
        belief: ModelKind::of(sim.nominal(), "controller's")?,
        disturbed: !matches!(plant.disturbance, Disturbance::None),
        friction: plant.friction.is_some(),
        reuses_model: sim.reuses_controller_model(),
    })
}

fn steps(sim: &Simulation) -> u64 {
    let sc = sim.scenario();
    (sc.duration * sc.timing.rate).round() as u64
}

/// The widest lane type a batch takes (`wide::f64x8`).
pub const MAX_LANES: usize = 8;

/// One run of a batch: a simulation and the controller run on it.
#[derive(Clone, Copy, Debug)]
pub struct BatchMember<'a> {
    /// The scenario's simulation (plant, reference, sensor, seeds).
    pub simulation: &'a Simulation,
    /// The controller.
    pub run: &'a ControllerRun,
}

/// The per-run (scalar) part of a member's loop.
struct RunState<'a> {
    sim: &'a Simulation,
    run: &'a ControllerRun,
    sensor: Sensor,
    metrics: MetricsAccumulator,
    facts: RunFacts,
    x0: [f64; STATE],
    stop: Option<StopReason>,
    t_reached: f64,
}

/// Runs `members` (1 to `T::LANES` of them, with equal [`batch_key`]s) in lockstep and returns
/// their results in order, each equal to the member's single run (wall time aside).
///
/// # Errors
/// [`SimError::InvalidValue`] for an empty or too large batch or members that do not share a
/// key (naming the first that differs and why); [`SimError::Controller`] for a controller
/// that cannot be built.
pub fn simulate_batch<T: Lane>(members: &[BatchMember<'_>]) -> Result<Vec<RunResult>, SimError> {
    let invalid = |reason: String| SimError::InvalidValue {
        file: members
            .first()
            .map_or_else(String::new, |m| m.simulation.scenario().origin.clone()),
        key: "batch".into(),
        value: format!("{} members", members.len()),
        reason,
    };
    let Some(first) = members.first() else {
        return Err(invalid("a batch needs at least one member".into()));
    };
    if T::LANES > MAX_LANES {
        return Err(invalid(format!("{} lanes; at most {MAX_LANES}", T::LANES)));
    }
    if members.len() > T::LANES {
        return Err(invalid(format!(
            "{} members for {} lanes",
            members.len(),
            T::LANES
        )));
    }
    let key = batch_key(first.simulation, first.run).map_err(|e| invalid(e.to_string()))?;
    for (k, m) in members.iter().enumerate() {
        match batch_key(m.simulation, m.run) {
            Ok(other) if other == key => {}
            Ok(_) => {
                return Err(invalid(format!(
                    "member {k} ({}) differs from member 0 in law, timing or model kind",
                    m.simulation.scenario().origin
                )));
            }
            Err(e) => return Err(invalid(format!("member {k}: {e}"))),
        }
    }
    // lanes beyond the members repeat member 0 (computed, never reported)
    let member = |k: usize| members.get(k).unwrap_or(first);
    let plants: Vec<&RigidBodyModel> = (0..T::LANES)
        .map(|k| &member(k).simulation.plant().model)
        .collect();
    let beliefs: Vec<&RigidBodyModel> = (0..T::LANES)
        .map(|k| member(k).simulation.nominal())
        .collect();
    let (Some(plant_model), Some(belief)) = (LaneModel::<T>::of(&plants), LaneModel::of(&beliefs))
    else {
        return Err(invalid("the members' models are not one robot's".into()));
    };
    let nominal_robot = belief.robot();
    let mut controller =
        LaneController::new(&first.run.config, belief).map_err(|error| match error {
            LaneLawError::Config(source) => SimError::Controller {
                file: first.simulation.scenario().origin.clone(),
                key: first.run.label.clone(),
                source: Box::new(source),
            },
            unsupported @ LaneLawError::Unsupported(_) => invalid(unsupported.to_string()),
        })?;

    let sc0 = first.simulation.scenario();
    let period = sc0.timing.period();
    let n_steps = key.steps;
    let substeps = key.substeps;
    // each member's metrics configuration (its reaching bands are solved for: built once; the
    // padding lanes repeat member 0's)
    let mut metrics_configs: Vec<_> = members
        .iter()
        .map(|m| m.simulation.metrics_config(m.run))
        .collect();
    metrics_configs.resize(T::LANES, metrics_configs[0].clone());
    let mut lanes: Vec<RunState<'_>> = (0..T::LANES)
        .map(|k| {
            let m = member(k);
            let sim = m.simulation;
            let sc = sim.scenario();
            let x0 = sim.initial_plant_state(&[0.0; DOF]);
            RunState {
                sim,
                run: m.run,
                sensor: Sensor::new(sc.sensor, sc.seed, period),
                metrics: MetricsAccumulator::new(metrics_configs[k].clone()),
                facts: RunFacts {
                    substeps: Some(substeps),
                    ..RunFacts::default()
                },
                x0,
                stop: None,
                t_reached: 0.0,
            }
        })
        .collect();
    let mut x: [T; STATE] = std::array::from_fn(|i| T::from_lanes(|k| lanes[k].x0[i]));
    let mut delay = LaneDelay::new(&lanes);
    let limits = LaneLimits::new(&lanes);
    // Lanes with one metrics configuration (a campaign over plants) accumulate their metrics
    // together, lane-wise; otherwise each run pushes its own samples.
    let mut lane_metrics = metrics_configs
        .iter()
        .all(|c| *c == metrics_configs[0])
        .then(|| LaneMetrics::<T>::new(metrics_configs[0].clone()));
    // an ideal sensor measures the true state: the lanes need not be unpacked for it
    let ideal_sensors = lanes
        .iter()
        .all(|lane| lane.sim.scenario().sensor.is_ideal());

    // The reference, its flange position and the feed-forward torque of the metrics are
    // computed once per sample instant when every member tracks the same reference with the
    // same nominal model (a Monte Carlo over plants), else per member.
    let shared = members.iter().all(|m| {
        m.simulation.scenario().trajectory == sc0.trajectory
            && m.simulation
                .nominal()
                .is_same_model(first.simulation.nominal())
    });
    let start = Instant::now();
    // each run's true (q, q̇) at this sample instant
    let mut true_state = [([0.0; DOF], [0.0; DOF]); MAX_LANES];
    let mut references = [Reference::default(); MAX_LANES];
    let mut desired = [[0.0; 3]; MAX_LANES];
    let mut feed_forward = [[0.0; DOF]; MAX_LANES];
    let mut reference_terms = [ReferenceTerms::default(); MAX_LANES];
    let mut measured = [JointState::default(); MAX_LANES];
    for k in 0..=n_steps {
        let t = k as f64 * period;
        let last = k >= n_steps;
        for (l, lane) in lanes.iter_mut().enumerate() {
            // a shared reference is computed in lane 0 only and read from there
            if !shared || l == 0 {
                let r = lane.sim.trajectory().sample(t);
                let terms = reference_terms[l].update(lane.sim.nominal(), &r);
                references[l] = r;
                desired[l] = terms.flange_desired;
                feed_forward[l] = terms.tau_ff;
            }
            if ideal_sensors && lane_metrics.is_some() {
                continue;
            }
            let q = std::array::from_fn(|i| x[i].lane(l));
            let qd = std::array::from_fn(|i| x[DOF + i].lane(l));
            measured[l] = lane.sensor.measure(&q, &qd);
            true_state[l] = (q, qd);
        }
        let flange = nominal_robot
            .forward_kinematics_lanes(&std::array::from_fn(|i| x[i]))
            .1;
        let state = if ideal_sensors {
            LaneState {
                q: std::array::from_fn(|i| x[i]),
                qd: std::array::from_fn(|i| x[DOF + i]),
            }
        } else {
            LaneState {
                q: std::array::from_fn(|i| T::from_lanes(|l| measured[l].q[i])),
                qd: std::array::from_fn(|i| T::from_lanes(|l| measured[l].qd[i])),
            }
        };
        // per-lane values into lanes; one value splat when every lane has it (a shared reference)
        let gather = |value: &dyn Fn(usize) -> f64| -> T {
            if shared {
                T::lit(value(0))
            } else {
                T::from_lanes(value)
            }
        };
        let reference = LaneReference {
            q: std::array::from_fn(|i| gather(&|l| references[l].q[i])),
            qd: std::array::from_fn(|i| gather(&|l| references[l].qd[i])),
            qdd: std::array::from_fn(|i| gather(&|l| references[l].qdd[i])),
        };
        let command = controller.torque(&state, &reference);
        let signals = controller.signals();
        let (limited, unclipped) = limits.saturate(&command);
        let applied = delay.delayed(limited);
        let clipped_bits = !T::mask_bits(unclipped);
        for (l, lane) in lanes.iter_mut().enumerate() {
            if lane.stop.is_some() {
                continue;
            }
            lane.facts.controller_steps += 1;
            lane.facts.controller_evaluations += 1;
            lane.t_reached = t;
            if lane_metrics.is_some() {
                continue;
            }
            let source = if shared { 0 } else { l };
            let clipped = clipped_bits & (1 << l) != 0;
            let sample = Sample {
                t,
                q: true_state[l].0,
                qd: true_state[l].1,
                reference: references[source],
                tau: std::array::from_fn(|i| applied[i].lane(l)),
                tau_command: std::array::from_fn(|i| command[i].lane(l)),
                signals: ControllerSignals {
                    s: std::array::from_fn(|i| signals.s[i].lane(l)),
                    s_dot: std::array::from_fn(|i| signals.s_dot[i].lane(l)),
                    k1: std::array::from_fn(|i| signals.k1[i].lane(l)),
                    tau_equivalent: std::array::from_fn(|i| signals.tau_equivalent[i].lane(l)),
                    tau_switching: std::array::from_fn(|i| signals.tau_switching[i].lane(l)),
                    // the metrics do not read the model evaluation
                    model: None,
                },
                flange: std::array::from_fn(|i| flange[i].lane(l)),
                flange_desired: desired[source],
                energy: None,
            };
            lane.metrics.push(&metric_sample(
                &sample,
                feed_forward[source],
                clipped,
                !last,
            ));
        }
        if let Some(metrics) = &mut lane_metrics {
            // ‖p − p_d‖ in the single run's order of operations
            let d: [T; 3] = std::array::from_fn(|i| flange[i] - gather(&|l| desired[l][i]));
            metrics.push(&LaneMetricSample {
                t,
                e: std::array::from_fn(|i| reference.q[i] - x[i]),
                tau: applied,
                tau_command: command,
                tau_ff: std::array::from_fn(|i| gather(&|l| feed_forward[l][i])),
                s: signals.s,
                k1: signals.k1,
                cartesian_error: (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt(),
                // 1 where a joint was clipped, as the single run's flag
                saturated: T::select(unclipped, T::lit(0.0), T::lit(1.0)),
                applied: !last,
            });
        }
        if last || lanes.iter().all(|l| l.stop.is_some()) {
            break;
        }
        // the plant over [t, t + T) with each lane's held torque
        let tau = applied;
        let lanes_ref = &lanes;
        // τ + τ_d(t) − τ_f(q̇) of every lane, each run's own disturbance and friction
        let net_torque = |tt: f64, qd: &[T; DOF]| -> [T; DOF] {
            let mut net = tau;
            if key.disturbed {
                let per_lane: [[f64; DOF]; MAX_LANES] = std::array::from_fn(|l| {
                    lanes_ref
                        .get(l)
                        .map_or([0.0; DOF], |lane| lane.sim.plant().disturbance.torque(tt))
                });
                for i in 0..DOF {
                    net[i] = net[i] + T::from_lanes(|l| per_lane[l][i]);
                }
            }
            if key.friction {
                let per_lane: [[f64; DOF]; MAX_LANES] = std::array::from_fn(|l| {
                    lanes_ref.get(l).map_or([0.0; DOF], |lane| {
                        let qd_l = std::array::from_fn(|i| qd[i].lane(l));
                        lane.sim.plant().friction_torque(&qd_l)
                    })
                });
                for i in 0..DOF {
                    net[i] = net[i] - T::from_lanes(|l| per_lane[l][i]);
                }
            }
            net
        };
        let mut f = |tt: f64, xx: &[T; STATE]| -> [T; STATE] {
            let (q, qd) = split(xx);
            let qdd = plant_model.forward_dynamics(&q, &qd, &net_torque(tt, &qd));
            stack_state(&qd, &qdd)
        };
        x = if key.reuses_model {
            // the controller's M̂, ĥ of this sample are the plant's at x (as in the single run)
            let (_, qd) = split(&x);
            let qdd =
                plant_model.accelerations(&signals.mass_matrix, &net_torque(t, &qd), &signals.bias);
            let k1 = stack_state(&qd, &qdd);
            rk4_substeps_from_slope(&mut f, t, &x, period, substeps, &k1)
        } else {
            rk4_substeps(&mut f, t, &x, period, substeps)
        };
        let t_next = t + period;
        // lanes the lane-wise check cannot clear get the single run's check, which names why
        let suspect_bits = !T::mask_bits(limits.within(&x));
        for (l, lane) in lanes.iter_mut().enumerate() {
            if lane.stop.is_some() {
                continue;
            }
            lane.facts.plant_steps += u64::from(substeps);
            lane.facts.rhs_evaluations += 4 * u64::from(substeps);
            lane.facts.model_reuses += u64::from(key.reuses_model);
            let diverged = if suspect_bits & (1 << l) != 0 {
                let xl: [f64; STATE] = std::array::from_fn(|i| x[i].lane(l));
                lane.sim.divergence(&xl, t_next)
            } else {
                None
            };
            if let Some(reason) = diverged {
                lane.stop = Some(reason);
            } else if lane.sim.interrupted() {
                lane.stop = Some(StopReason::Interrupted { t: lane.t_reached });
            }
            if lane.stop.is_some() {
                if let Some(metrics) = &lane_metrics {
                    lane.metrics = metrics.lane(l);
                }
                // masked: the lane restarts from its initial state, its samples uncounted
                for (i, xi) in x.iter_mut().enumerate() {
                    let mut values = [0.0; MAX_LANES];
                    for (j, v) in values.iter_mut().enumerate().take(T::LANES) {
                        *v = if j == l { lane.x0[i] } else { xi.lane(j) };
                    }
                    *xi = T::from_lanes(|j| values[j]);
                }
            }
        }
    }
    if let Some(metrics) = &lane_metrics {
        // the members' lanes (the padding lanes are never reported)
        for (l, lane) in lanes.iter_mut().enumerate().take(members.len()) {
            if lane.stop.is_none() {
                lane.metrics = metrics.lane(l);
            }
        }
    }
    let wall = start.elapsed().as_secs_f64() / members.len() as f64;
    let results = lanes
        .into_iter()
        .take(members.len())
        .map(|lane| {
            lane.sim.run_result(
                lane.run,
                lane.stop,
                lane.metrics,
                lane.facts,
                lane.t_reached,
                wall,
                None,
            )
        })
        .collect();
    Ok(results)
}

/// Saturation limits and divergence thresholds of every lane, each its own run's.
struct LaneLimits<T: Lane> {
    /// τ_max per joint (N·m), +∞ in lanes whose plant does not saturate.
    effort: [T; DOF],
    /// Lanes whose plant does not saturate.
    unsaturated: T::Mask,
    /// `divergence-factor` × velocity limit per joint (rad/s).
    divergence_speed: [T; DOF],
}

/// A mask with every lane true.
#[inline(always)]
fn all_lanes<T: Lane>() -> T::Mask {
    T::lit(0.0).eq(T::lit(0.0))
}

impl<T: Lane> LaneLimits<T> {
    fn new(lanes: &[RunState<'_>]) -> Self {
        Self::of(|l| (lanes[l].sim.plant(), lanes[l].sim.divergence_thresholds()))
    }

    /// The limits of lane l's plant and its divergence thresholds (rad/s), `lane(l)`.
    fn of<'p>(lane: impl Fn(usize) -> (&'p Plant, [f64; DOF])) -> Self {
        let lanes: Vec<(&Plant, [f64; DOF])> = (0..T::LANES).map(lane).collect();
        Self {
            effort: std::array::from_fn(|i| {
                T::from_lanes(|l| {
                    let (plant, _) = lanes[l];
                    if plant.saturation {
                        plant.effort_limit[i]
                    } else {
                        f64::INFINITY
                    }
                })
            }),
            unsaturated: T::from_lanes(|l| f64::from(u8::from(!lanes[l].0.saturation)))
                .eq(T::lit(1.0)),
            divergence_speed: std::array::from_fn(|i| T::from_lanes(|l| lanes[l].1[i])),
        }
    }

    /// `clamp(τ, −τ_max, τ_max)` lane-wise (the single run's `Plant::saturate`: NaN passes
    /// through) and the mask of lanes none of whose joints changed (NaN counts as changed in a
    /// saturating plant, as there; a plant without saturation is never clipped).
    #[inline]
    fn saturate(&self, command: &[T; DOF]) -> ([T; DOF], T::Mask) {
        let mut all = all_lanes::<T>();
        let limited = std::array::from_fn(|i| {
            let (c, limit) = (command[i], self.effort[i]);
            let v = T::select(c.lt(-limit), -limit, T::select(c.gt(limit), limit, c));
            all = all & v.eq(c);
            v
        });
        (limited, self.unsaturated | all)
    }

    /// The lanes whose state is finite with every |q̇ᵢ| within its threshold: for them the
    /// single run's divergence check finds nothing (a lane outside may still pass it).
    #[inline]
    fn within(&self, x: &[T; STATE]) -> T::Mask {
        let infinity = T::lit(f64::INFINITY);
        let mut ok = all_lanes::<T>();
        for i in 0..DOF {
            let (q, speed) = (x[i].abs(), x[DOF + i].abs());
            // |x| < ∞ is false for ±∞ and NaN
            ok = ok
                & q.lt(infinity)
                & speed.lt(infinity)
                & (speed.lt(self.divergence_speed[i]) | speed.eq(self.divergence_speed[i]));
        }
        ok
    }
}

/// The computation delay of every lane: the torque limited `delay-samples` samples ago, from
/// each run's initial hold torques (the single run's queue as a ring over samples, each slot
/// holding every lane's torque).
struct LaneDelay<T> {
    ring: Vec<[T; DOF]>,
    next: usize,
}

impl<T: Lane> LaneDelay<T> {
    fn new(lanes: &[RunState<'_>]) -> Self {
        let queues: Vec<_> = lanes
            .iter()
            .map(|lane| lane.sim.initial_delay_queue(&lane.x0))
            .collect();
        let samples = queues.first().map_or(0, |q| q.len());
        Self {
            ring: (0..samples)
                .map(|j| std::array::from_fn(|i| T::from_lanes(|l| queues[l][j][i])))
                .collect(),
            next: 0,
        }
    }

    /// The torque to apply now, given this sample's `limited` torque (N·m).
    #[inline]
    fn delayed(&mut self, limited: [T; DOF]) -> [T; DOF] {
        match self.ring.get_mut(self.next) {
            None => limited,
            Some(slot) => {
                let out = std::mem::replace(slot, limited);
                self.next = (self.next + 1) % self.ring.len();
                out
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use wide::f64x4;

    /// Awkward torques and states: NaN, ±∞, ±0, values at, just inside and beyond a limit.
    const SPECIAL: [f64; 10] = [
        f64::NAN,
        f64::INFINITY,
        f64::NEG_INFINITY,
        0.0,
        -0.0,
        10.0,
        -10.0,
        9.999_999_999_999_998,
        -10.000_000_000_000_002,
        1e300,
    ];

    fn plant(saturation: bool) -> Plant {
        Plant {
            model: RigidBodyModel::Generated(GeneratedRobot::Ur5),
            friction: None,
            disturbance: Disturbance::None,
            effort_limit: [10.0, 10.0, 10.0, 5.0, 5.0, 5.0],
            saturation,
        }
    }

    #[test]
    fn lane_saturation_is_each_plants_saturate() {
        // lanes 0 and 2 saturate, 1 and 3 do not
        let plants = [plant(true), plant(false), plant(true), plant(false)];
        let limits = LaneLimits::<f64x4>::of(|l| (&plants[l], [1.0; DOF]));
        for a in 0..SPECIAL.len() {
            for b in 0..SPECIAL.len() {
                // lane l's command: SPECIAL values rotated per lane and joint
                let tau = |l: usize| -> [f64; DOF] {
                    std::array::from_fn(|i| SPECIAL[(a + b * i + l) % SPECIAL.len()])
                };
                let command = std::array::from_fn(|i| f64x4::from_lanes(|l| tau(l)[i]));
                let (limited, unclipped) = limits.saturate(&command);
                let unclipped = <f64x4 as Lane>::mask_bits(unclipped);
                for (l, p) in plants.iter().enumerate() {
                    let (expected, clipped) = p.saturate(&tau(l));
                    for i in 0..DOF {
                        assert_eq!(limited[i].lane(l).to_bits(), expected[i].to_bits());
                    }
                    assert_eq!(unclipped & (1 << l) == 0, clipped, "lane {l}: {:?}", tau(l));
                }
            }
        }
    }

    #[test]
    fn lanes_within_their_limits_are_those_the_single_check_clears() {
        // each lane its own thresholds: divergence factor 0.5·(l + 1)
        let lane_sims: Vec<Simulation> = (0..4)
            .map(|l| {
                let mut scenario = crate::config::Scenario::load("paper").unwrap();
                scenario.divergence_factor = 0.5 * (l + 1) as f64;
                Simulation::new(&scenario).unwrap()
            })
            .collect();
        let plant = plant(true);
        let thresholds = |l: usize| lane_sims[l].divergence_thresholds();
        let limits = LaneLimits::<f64x4>::of(|l| (&plant, thresholds(l)));
        let value = |k: usize, l: usize, i: usize| match k % 6 {
            0 => SPECIAL[(k / 6) % SPECIAL.len()],
            1 => thresholds(l)[i % DOF],
            2 => -thresholds(l)[i % DOF],
            3 => thresholds(l)[i % DOF].next_up(),
            _ => 0.1 * (k + i) as f64,
        };
        let mut suspects = 0;
        for k in 0..400 {
            let state = |l: usize| -> [f64; STATE] {
                std::array::from_fn(|i| {
                    if (i + l + k).is_multiple_of(7) {
                        value(k + l, l, i)
                    } else {
                        0.01
                    }
                })
            };
            let x = std::array::from_fn(|i| f64x4::from_lanes(|l| state(l)[i]));
            let ok = <f64x4 as Lane>::mask_bits(limits.within(&x));
            for l in 0..4 {
                let stops = lane_sims[l].divergence(&state(l), 0.0).is_some();
                // exact: no lane the single check stops is cleared, and no other is suspected
                assert_eq!(ok & (1 << l) == 0, stops, "{:?}", state(l));
                suspects += u32::from(stops);
            }
        }
        assert!(suspects > 100, "{suspects} diverging states");
    }
}
