//! Batched closed loops against single runs: every member of a batch gets, bit for bit, the
//! metrics, stop reason and counters of its own `Simulation::run`, for every law, 4 and 8
//! lanes, full and partial batches, perturbed plants (parametric code, a β per lane), sensor
//! noise, disturbances, friction, saturating and non-saturating plants, members with their own
//! metric settings and a run that diverges while the others go on.

use sim::batch::{BatchMember, NotBatchable, batch_key, simulate_batch};
use sim::config::{ControllerRun, DisturbanceSpec, Mismatch, Scenario};
use sim::simulate::{NoSink, RunResult, Simulation};
use wide::{f64x4, f64x8};

/// `paper` for `duration` s with plant k's link masses and inertias scaled by 1 ± 0.15 (a
/// parametric plant per member), and the members' own noise seeds.
fn perturbed(k: usize, duration: f64, base: &str) -> Scenario {
    let mut scenario = Scenario::load(base).unwrap();
    scenario.duration = duration;
    scenario.seed = 100 + k as u64;
    let f = |j: usize| 1.0 + 0.15 * ((3 * k + j) as f64).sin();
    scenario.mismatch = Some(Mismatch::link_scaling(
        std::array::from_fn(f),
        std::array::from_fn(|j| f(j + 7)),
    ));
    scenario
}

/// The result without the wall-clock facts (the only part a batch shares), as text: `Debug`
/// prints every f64 as its shortest round-trip form, so equal text is equal bits (±0 included).
fn comparable(mut r: RunResult) -> String {
    r.facts.wall_time_s = 0.0;
    r.facts.real_time_factor = 0.0;
    format!("{r:?}")
}

fn single(sim: &Simulation, run: &ControllerRun) -> String {
    comparable(sim.run(run, &mut NoSink, &mut |_| {}).unwrap())
}

/// Every member of `sims` × each of the scenario's runs, batched with `T` in chunks of
/// `chunk`, equals its single run.
fn assert_batches_equal_single_runs<T: controllers::Lane>(sims: &[Simulation], chunk: usize) {
    let runs = sims[0].scenario().compare.clone();
    for run in &runs {
        for group in sims.chunks(chunk) {
            let members: Vec<BatchMember<'_>> = group
                .iter()
                .map(|simulation| BatchMember { simulation, run })
                .collect();
            let batched = simulate_batch::<T>(&members).unwrap();
            assert_eq!(batched.len(), group.len());
            for (k, (b, sim)) in batched.into_iter().zip(group).enumerate() {
                let alone = single(sim, run);
                let b = comparable(b);
                assert!(
                    b == alone,
                    "{} lane {k} of {}: batched {b}\nalone {alone}",
                    run.label,
                    T::LANES,
                );
            }
        }
    }
}

#[test]
fn perturbed_plants_in_lanes_equal_their_single_runs() {
    let sims: Vec<Simulation> = (0..8)
        .map(|k| Simulation::new(&perturbed(k, 1.0, "paper")).unwrap())
        .collect();
    assert!(
        sims.iter()
            .all(|s| matches!(s.plant().model, sim::model::RigidBodyModel::Parametric(_)))
    );
    assert_batches_equal_single_runs::<f64x4>(&sims, 4);
    assert_batches_equal_single_runs::<f64x8>(&sims, 8);
    // a partial batch: 3 members in 8 lanes
    assert_batches_equal_single_runs::<f64x8>(&sims[..3], 3);
}

#[test]
fn members_with_their_own_metric_settings_equal_their_single_runs() {
    // the lanes cannot share one metrics accumulator: each run pushes its own samples
    let sims: Vec<Simulation> = (0..4)
        .map(|k| {
            let mut s = perturbed(k, 0.5, "paper");
            s.window_start = 0.05 * k as f64;
            s.bands = vec![1e-2, 1e-3 * (k + 1) as f64];
            Simulation::new(&s).unwrap()
        })
        .collect();
    assert_batches_equal_single_runs::<f64x4>(&sims, 4);
    assert_batches_equal_single_runs::<f64x8>(&sims, 4);
}

/// `s` on `ur5-geared` (its friction in the plant) with two samples of computation delay and a
/// band-limited disturbance noise.
fn geared_delayed_and_disturbed(mut s: Scenario) -> Simulation {
    s.timing.delay_samples = 2;
    s.disturbance = Some(DisturbanceSpec::Noise {
        rms: [1.0, 1.0, 1.0, 0.01, 0.01, 0.01],
        bandwidth: 20.0,
        components: 8,
    });
    s.robot = sim::robot::RobotName::resolve("ur5-geared", None).unwrap();
    s.friction = s.robot.file_friction();
    Simulation::new(&s).unwrap()
}

#[test]
fn noise_disturbance_friction_and_delay_per_lane_equal_their_single_runs() {
    let sims: Vec<Simulation> = (0..4)
        .map(|k| {
            let mut s = perturbed(k, 0.6, "noise");
            // velocity by filtered difference of the noisy positions
            s.sensor.velocity_from_difference = true;
            geared_delayed_and_disturbed(s)
        })
        .collect();
    assert!(sims[0].plant().friction.is_some());
    assert_batches_equal_single_runs::<f64x4>(&sims, 4);
    assert_batches_equal_single_runs::<f64x8>(&sims, 4);
}

#[test]
fn the_first_stage_reuse_with_friction_delay_disturbance_and_a_parametric_plant() {
    // ideal sensors and plants that are their controllers' models: ur5-geared (friction in the
    // plant only, which the first stage adds to the net torque) with a computation delay and a
    // disturbance, and a varied plant that the controllers believe exactly (parametric code on
    // both sides, compared by value)
    let sims: Vec<Simulation> = (0..4)
        .map(|k| {
            let mut s = Scenario::load("paper").unwrap();
            s.duration = 0.6;
            s.seed = 7 + k as u64;
            s.initial_offset = [0.005 * k as f64; 6];
            geared_delayed_and_disturbed(s)
        })
        .collect();
    assert!(sims[0].plant().friction.is_some());
    assert!(sims.iter().all(|s| s.reuses_controller_model()));
    assert_batches_equal_single_runs::<f64x4>(&sims, 4);
    let varied: Vec<Simulation> = (0..4)
        .map(|k| {
            let mut s = perturbed(k, 0.6, "paper");
            s.belief.mismatch = s.mismatch;
            Simulation::new(&s).unwrap()
        })
        .collect();
    assert!(varied.iter().all(|s| matches!(
        s.nominal(),
        sim::model::RigidBodyModel::Parametric(_)
    ) && s.reuses_controller_model()));
    let run = &varied[0].scenario().compare[3];
    let alone = varied[0].run(run, &mut NoSink, &mut |_| {}).unwrap();
    assert_eq!(alone.facts.model_reuses, 600);
    assert_batches_equal_single_runs::<f64x8>(&varied, 4);
}

#[test]
fn the_nominal_plant_in_lanes_equals_its_single_run() {
    let sims: Vec<Simulation> = (0..4)
        .map(|k| {
            let mut s = Scenario::load("paper").unwrap();
            s.duration = 1.0;
            s.initial_offset = [0.01 * k as f64; 6];
            Simulation::new(&s).unwrap()
        })
        .collect();
    assert!(matches!(
        sims[0].plant().model,
        sim::model::RigidBodyModel::Generated(_)
    ));
    // plant = belief, ideal sensor: every first RK4 stage takes the controller's M̂, ĥ, in the
    // single run and (the counters are part of the comparison) in the batch
    assert!(sims[0].reuses_controller_model());
    let run = sims[0].scenario().compare[0].clone();
    let alone = sims[0].run(&run, &mut NoSink, &mut |_| {}).unwrap();
    assert_eq!(alone.facts.model_reuses, 1000);
    assert_batches_equal_single_runs::<f64x4>(&sims, 4);
    // and with a lane that diverges (masked, restarted) among eight
    let mut sims = sims;
    sims.extend((4..8).map(|k| {
        let mut s = Scenario::load("paper").unwrap();
        s.duration = 1.0;
        s.initial_offset = [-0.01 * k as f64; 6];
        s.divergence_factor = if k == 5 { 0.02 } else { s.divergence_factor };
        Simulation::new(&s).unwrap()
    }));
    let stopped = sims[5].run(&run, &mut NoSink, &mut |_| {}).unwrap();
    assert!(stopped.stop.is_some(), "lane 5 is meant to diverge");
    assert_batches_equal_single_runs::<f64x8>(&sims, 8);
}

#[test]
fn saturating_and_unsaturated_plants_in_lanes_equal_their_single_runs() {
    // the study's move in 1 s: the commands reach the effort limits; every other lane's plant
    // clamps them, the others only count the violations
    // eight perturbed plants, every other one saturating; `own_window`: each run its own metric
    // window, so each pushes its own samples and the clipped flag is read per lane
    let plants = |own_window: bool| -> Vec<Simulation> {
        (0..8)
            .map(|k| {
                let mut s = perturbed(k, 0.6, "saturation");
                s.saturation = k % 2 == 0;
                if own_window {
                    s.window_start = 0.05 * k as f64;
                }
                Simulation::new(&s).unwrap()
            })
            .collect()
    };
    let sims = plants(false);
    let run = sims[0].scenario().compare[1].clone();
    let saturated: Vec<u64> = sims
        .iter()
        .map(|sim| {
            let r = sim.run(&run, &mut NoSink, &mut |_| {}).unwrap();
            r.metrics.saturated_samples
        })
        .collect();
    for (k, n) in saturated.iter().enumerate() {
        // clipping happens in the saturating lanes and only there
        assert_eq!(*n > 0, k % 2 == 0, "lane {k}: {n} clipped samples");
    }
    assert_batches_equal_single_runs::<f64x8>(&sims, 8);
    assert_batches_equal_single_runs::<f64x4>(&sims, 3);
    let own_metrics = plants(true);
    assert_batches_equal_single_runs::<f64x8>(&own_metrics, 8);
}

#[test]
fn a_diverging_lane_stops_as_alone_and_the_others_go_on() {
    let mut sims: Vec<Simulation> = (0..4)
        .map(|k| Simulation::new(&perturbed(k, 1.0, "paper")).unwrap())
        .collect();
    // member 2 trips the velocity guard early (its factor is tiny); the others run to the end
    let mut tight = perturbed(2, 1.0, "paper");
    tight.divergence_factor = 0.02;
    sims[2] = Simulation::new(&tight).unwrap();
    let run = &sims[0].scenario().compare[3].clone();
    let members: Vec<BatchMember<'_>> = sims
        .iter()
        .map(|simulation| BatchMember { simulation, run })
        .collect();
    let batched = simulate_batch::<f64x4>(&members).unwrap();
    for (k, (b, sim)) in batched.into_iter().zip(&sims).enumerate() {
        let alone = single(sim, run);
        assert_eq!(alone.contains("stop: Some"), k == 2, "lane {k}: {alone}");
        // a perturbed plant is not the controllers' model: nothing is reused
        assert!(!sim.reuses_controller_model() && alone.contains("model_reuses: 0"));
        assert!(comparable(b) == alone, "lane {k}");
    }
}

#[test]
fn runs_a_batch_cannot_take_are_named() {
    let mut s = Scenario::load("free-fall").unwrap();
    s.duration = 0.1;
    let sim = Simulation::new(&s).unwrap();
    let run = &s.compare[0];
    assert!(matches!(
        batch_key(&sim, run),
        Err(NotBatchable::Law(_) | NotBatchable::RecordsEnergy)
    ));
    let mut c = Scenario::load("paper").unwrap();
    c.timing.mode = sim::config::Mode::Continuous;
    let continuous = Simulation::new(&c).unwrap();
    assert_eq!(
        batch_key(&continuous, &c.compare[0]),
        Err(NotBatchable::ContinuousMode)
    );
    // members that differ (law) are refused with a message naming the member
    let p = Scenario::load("paper").unwrap();
    let a = Simulation::new(&p).unwrap();
    let members = [
        BatchMember {
            simulation: &a,
            run: &p.compare[0],
        },
        BatchMember {
            simulation: &a,
            run: &p.compare[1],
        },
    ];
    let err = simulate_batch::<f64x4>(&members).unwrap_err().to_string();
    assert!(err.contains("member 1"), "{err}");
    let too_many = vec![members[0]; 5];
    let err = simulate_batch::<f64x4>(&too_many).unwrap_err().to_string();
    assert!(err.contains("5 members"), "{err}");
}
