//! Every law over SIMD lanes against the scalar law, lane by lane and bit for bit: 4 and 8
//! lanes, every preset and switching function, regularisation on and off, a `.fis` scheduler,
//! the fixed generated belief and a different β per lane, over 200 steps of evolving states
//! (so the FGSTSM filter's history is compared too).

mod common;

use common::{Q_FINAL, Q_INITIAL, Rng, configs, fgstsm_with_table_fis};
use controllers::{
    Controller, ControllerConfig, DOF, FgstsmGains, JointState, Lane, LaneController, LaneDynamics,
    LaneLawError, LaneReference, LaneState, Law, NtsmGains, Preset, Reference, Regularization,
};
use ur5_dyn_generated::{BaseParameterLanes, BaseParameterSet, GeneratedRobot};
use wide::{f64x4, f64x8};

/// Every preset and switching function, plus explicit and automatic ε.
fn every_config() -> Vec<ControllerConfig> {
    let mut v = configs();
    v.push(ControllerConfig::Ntsm(NtsmGains {
        regularization: Regularization::Epsilon([1e-3, 0.0, 2e-2, 1e-4, 0.0, 5e-3]),
        ..NtsmGains::paper()
    }));
    v.push(ControllerConfig::Fgstsm(FgstsmGains {
        regularization: Regularization::Auto,
        ..FgstsmGains::paper()
    }));
    v
}

/// The state of lane k at step n: near the study's path, with rates that cross zero (so
/// sig's zero handling and the ε-band are exercised), and exact zeros now and then.
fn state_of(rng: &mut Rng, n: usize) -> (JointState, Reference) {
    let mid: [f64; DOF] = std::array::from_fn(|i| 0.5 * (Q_INITIAL[i] + Q_FINAL[i]));
    let q = std::array::from_fn(|i| mid[i] + rng.uniform(-0.3, 0.3));
    let mut qd: [f64; DOF] = rng.vector(-0.5, 0.5);
    let r_q = std::array::from_fn(|i| q[i] + rng.uniform(-0.05, 0.05) * rng.uniform(0.0, 1.0));
    let mut r_qd: [f64; DOF] =
        std::array::from_fn(|i| qd[i] + rng.uniform(-1e-2, 1e-2) * rng.uniform(0.0, 1.0).powi(4));
    if n.is_multiple_of(7) {
        // ė = 0 exactly on some joints, ±0 mixed
        r_qd[1] = qd[1];
        qd[4] = -0.0;
        r_qd[4] = 0.0;
    }
    (
        JointState { q, qd },
        Reference {
            q: r_q,
            qd: r_qd,
            qdd: rng.vector(-2.0, 2.0),
        },
    )
}

fn pack<T: Lane>(lanes: &[[f64; DOF]]) -> [T; DOF] {
    std::array::from_fn(|i| T::from_lanes(|k| lanes[k][i]))
}

/// Runs the scalar law on every lane's state with `scalar_model(k)` and the lane law with
/// `lane_model`; asserts every torque and signal equal bit for bit.
fn assert_lanes_equal_scalar<T: Lane, M: LaneDynamics<T>, D>(
    config: &ControllerConfig,
    lane_model: M,
    scalar_model: impl Fn(usize) -> D,
    seed: u64,
) where
    D: controllers::Dynamics + Send + 'static,
{
    let n = T::LANES;
    let mut lanes = LaneController::<T, M>::new(config, lane_model).unwrap();
    let mut scalars: Vec<_> = (0..n)
        .map(|k| config.build(scalar_model(k)).unwrap())
        .collect();
    let mut rng = Rng::new(seed);
    for step in 0..200 {
        if step == 120 {
            lanes.reset();
            scalars.iter_mut().for_each(|c| c.reset());
        }
        let drawn: Vec<_> = (0..n).map(|_| state_of(&mut rng, step)).collect();
        let pick = |f: &dyn Fn(&(JointState, Reference)) -> [f64; DOF]| -> Vec<[f64; DOF]> {
            drawn.iter().map(f).collect()
        };
        let state = LaneState {
            q: pack(&pick(&|d| d.0.q)),
            qd: pack(&pick(&|d| d.0.qd)),
        };
        let reference = LaneReference {
            q: pack(&pick(&|d| d.1.q)),
            qd: pack(&pick(&|d| d.1.qd)),
            qdd: pack(&pick(&|d| d.1.qdd)),
        };
        let tau = lanes.torque(&state, &reference);
        let signals = *lanes.signals();
        for (k, scalar) in scalars.iter_mut().enumerate() {
            let expected = scalar.torque(0.0, &drawn[k].0, &drawn[k].1);
            let es = scalar.signals();
            let what = format!("{} lane {k} of {n}, step {step}", config.law().name());
            for i in 0..DOF {
                let pairs = [
                    ("tau", tau[i].lane(k), expected[i]),
                    ("s", signals.s[i].lane(k), es.s[i]),
                    ("s_dot", signals.s_dot[i].lane(k), es.s_dot[i]),
                    ("k1", signals.k1[i].lane(k), es.k1[i]),
                    (
                        "tau_equivalent",
                        signals.tau_equivalent[i].lane(k),
                        es.tau_equivalent[i],
                    ),
                    (
                        "tau_switching",
                        signals.tau_switching[i].lane(k),
                        es.tau_switching[i],
                    ),
                ];
                for (name, got, want) in pairs {
                    assert!(
                        got.to_bits() == want.to_bits(),
                        "{what}: {name}[{i}] = {got:e}, scalar {want:e}"
                    );
                }
            }
            // the model evaluation a plant integrator may reuse
            let model = es.model.expect("a tracking law evaluates its model");
            for i in 0..DOF {
                let (got, want) = (signals.bias[i].lane(k), model.bias[i]);
                assert!(got.to_bits() == want.to_bits(), "{what}: bias[{i}]");
                for j in 0..DOF {
                    let (got, want) = (signals.mass_matrix[i][j].lane(k), model.mass_matrix[i][j]);
                    assert!(got.to_bits() == want.to_bits(), "{what}: M[{i}][{j}]");
                }
            }
        }
    }
}

#[test]
fn every_law_over_lanes_equals_the_scalar_law_with_the_fixed_model() {
    let robot = GeneratedRobot::Ur5;
    for (c, config) in every_config().iter().enumerate() {
        if config.law().is_open_loop() {
            continue;
        }
        assert_lanes_equal_scalar::<f64x4, _, _>(config, robot, |_| robot, 10 + c as u64);
        assert_lanes_equal_scalar::<f64x8, _, _>(config, robot, |_| robot, 40 + c as u64);
    }
}

/// β of `robot` perturbed for lane `k`: every entry scaled by 1 ± 0.1, so that the zeros of the
/// robot file stay (the sparse parametric family), or with `general` also those zeros made
/// 1e-3·(1 + k) (the general family).
fn perturbed_beta(robot: GeneratedRobot, k: usize, general: bool) -> Vec<f64> {
    robot
        .nominal_base_parameters()
        .iter()
        .enumerate()
        .map(|(j, &b)| match (b == 0.0, general) {
            (true, true) => 1e-3 * (1 + k) as f64,
            _ => b * (1.0 + 0.1 * ((k + j) as f64).sin()),
        })
        .collect()
}

/// Lane k: the set of `perturbed_beta(robot, k, general)`; the general family built from β
/// lanes (`BaseParameterLanes::new`), the sparse one from the scalar sets.
fn beta_lanes<T: Lane>(robot: GeneratedRobot, general: bool) -> BaseParameterLanes<T> {
    let per_lane: Vec<Vec<f64>> = (0..T::LANES)
        .map(|k| perturbed_beta(robot, k, general))
        .collect();
    if general {
        let packed: Vec<T> = (0..robot.base_parameter_count())
            .map(|j| T::from_lanes(|k| per_lane[k][j]))
            .collect();
        BaseParameterLanes::new(robot, &packed).unwrap()
    } else {
        let sets: Vec<BaseParameterSet> = per_lane
            .iter()
            .map(|beta| robot.base_parameter_set(beta).unwrap())
            .collect();
        let sets: Vec<&BaseParameterSet> = sets.iter().collect();
        let lanes = BaseParameterLanes::from_sets(&sets, |f| T::from_lanes(f)).unwrap();
        assert!(lanes.is_sparse());
        lanes
    }
}

#[test]
fn every_law_over_lanes_equals_the_scalar_law_with_a_beta_per_lane() {
    for robot in [GeneratedRobot::Ur5, GeneratedRobot::Ur10e] {
        for general in [false, true] {
            let scalar = |k: usize| -> BaseParameterSet {
                let set = robot
                    .base_parameter_set(&perturbed_beta(robot, k, general))
                    .unwrap();
                assert_eq!(set.is_sparse(), !general);
                set
            };
            for (c, config) in every_config().iter().enumerate() {
                if config.law().is_open_loop() {
                    continue;
                }
                assert_lanes_equal_scalar::<f64x4, _, _>(
                    config,
                    beta_lanes::<f64x4>(robot, general),
                    scalar,
                    70 + c as u64,
                );
                assert_lanes_equal_scalar::<f64x8, _, _>(
                    config,
                    beta_lanes::<f64x8>(robot, general),
                    scalar,
                    90 + c as u64,
                );
            }
        }
    }
}

#[test]
fn a_fis_scheduler_over_lanes_equals_the_scalar_law() {
    let (config, path) = fgstsm_with_table_fis("batch");
    let robot = GeneratedRobot::Ur5;
    assert_lanes_equal_scalar::<f64x8, _, _>(&config, robot, |_| robot, 3);
    std::fs::remove_file(&path).unwrap();
}

#[test]
fn open_loop_laws_and_invalid_gains_are_refused_by_name() {
    for law in Law::OPEN_LOOP {
        let config = ControllerConfig::preset(law, Preset::Paper);
        let err = LaneController::<f64x4, _>::new(&config, GeneratedRobot::Ur5).unwrap_err();
        assert!(matches!(err, LaneLawError::Unsupported(_)));
        assert!(err.to_string().contains(law.name()), "{err}");
    }
    let bad = ControllerConfig::Ntsm(NtsmGains {
        gamma: [2.5; DOF],
        ..NtsmGains::paper()
    });
    let err = LaneController::<f64x4, _>::new(&bad, GeneratedRobot::Ur5).unwrap_err();
    assert!(matches!(err, LaneLawError::Config(_)));
    assert!(err.to_string().contains("gamma"), "{err}");
}
