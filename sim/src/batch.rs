//! Batched closed loops: N independent runs advanced in lockstep, one per SIMD lane.
//!
//! [`simulate_batch`] runs up to `T::LANES` members — each a [`Simulation`] (its own plant,
//! perturbed through the parametric generated code, its own disturbance, sensor and noise seed)
//! and a [`ControllerRun`] — through the digital closed loop at once: the controller
//! ([`LaneController`]) and the plant's RK4 integration ([`LaneModel`]) evaluate every lane in
//! one SIMD pass, and so do the metrics when the members share one metrics configuration
//! ([`LaneMetrics`], else each run pushes its own samples); the reference, the sensor,
//! saturation, the computation delay and the disturbance and friction torques stay per run
//! (scalar, the code the single run uses). Every operation on a lane is the single run's, so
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

use std::collections::VecDeque;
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
use crate::plant::{Disturbance, STATE, Sensor, split, stack_state};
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
    delay: VecDeque<[f64; DOF]>,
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
                delay: sim.initial_delay_queue(&x0),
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
    let mut applied: [[f64; DOF]; MAX_LANES] = [[0.0; DOF]; MAX_LANES];
    let mut references = [Reference::default(); MAX_LANES];
    let mut desired = [[0.0; 3]; MAX_LANES];
    let mut feed_forward = [[0.0; DOF]; MAX_LANES];
    let mut reference_terms = [ReferenceTerms::default(); MAX_LANES];
    let mut measured = [JointState::default(); MAX_LANES];
    let mut clipped_lanes = [false; MAX_LANES];
    for k in 0..=n_steps {
        let t = k as f64 * period;
        let last = k >= n_steps;
        for (l, lane) in lanes.iter_mut().enumerate() {
            if !shared || l == 0 {
                let r = lane.sim.trajectory().sample(t);
                let terms = reference_terms[l].update(lane.sim.nominal(), &r);
                references[l] = r;
                desired[l] = terms.flange_desired;
                feed_forward[l] = terms.tau_ff;
            } else {
                references[l] = references[0];
                desired[l] = desired[0];
                feed_forward[l] = feed_forward[0];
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
        for (l, lane) in lanes.iter_mut().enumerate() {
            let sim = lane.sim;
            let tau_command = std::array::from_fn(|i| command[i].lane(l));
            let (limited, clipped) = sim.plant().saturate(&tau_command);
            applied[l] = sim.delayed(&mut lane.delay, limited);
            clipped_lanes[l] = clipped;
            if lane.stop.is_some() {
                continue;
            }
            lane.facts.controller_steps += 1;
            lane.facts.controller_evaluations += 1;
            lane.t_reached = t;
            if lane_metrics.is_some() {
                continue;
            }
            let reference = references[l];
            let sample = Sample {
                t,
                q: true_state[l].0,
                qd: true_state[l].1,
                reference,
                tau: applied[l],
                tau_command,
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
                flange_desired: desired[l],
                energy: None,
            };
            lane.metrics
                .push(&metric_sample(&sample, feed_forward[l], clipped, !last));
        }
        if let Some(metrics) = &mut lane_metrics {
            let pack = |v: &[[f64; DOF]; MAX_LANES]| -> [T; DOF] {
                std::array::from_fn(|i| T::from_lanes(|l| v[l][i]))
            };
            // ‖p − p_d‖ in the single run's order of operations
            let d: [T; 3] = std::array::from_fn(|i| flange[i] - gather(&|l| desired[l][i]));
            metrics.push(&LaneMetricSample {
                t,
                e: std::array::from_fn(|i| reference.q[i] - x[i]),
                tau: pack(&applied),
                tau_command: command,
                tau_ff: std::array::from_fn(|i| gather(&|l| feed_forward[l][i])),
                s: signals.s,
                k1: signals.k1,
                cartesian_error: (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt(),
                saturated: T::from_lanes(|l| f64::from(u8::from(clipped_lanes[l]))),
                applied: !last,
            });
        }
        if last || lanes.iter().all(|l| l.stop.is_some()) {
            break;
        }
        // the plant over [t, t + T) with each lane's held torque
        let tau: [T; DOF] = std::array::from_fn(|i| T::from_lanes(|l| applied[l][i]));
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
        for (l, lane) in lanes.iter_mut().enumerate() {
            if lane.stop.is_some() {
                continue;
            }
            lane.facts.plant_steps += u64::from(substeps);
            lane.facts.rhs_evaluations += 4 * u64::from(substeps);
            lane.facts.model_reuses += u64::from(key.reuses_model);
            let xl: [f64; STATE] = std::array::from_fn(|i| x[i].lane(l));
            if let Some(reason) = lane.sim.divergence(&xl, t_next) {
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
