//! The parametric generated functions (coefficients of the base parameters β computed at run
//! time), both families, every robot file: at the nominal β they equal the fixed-parameter
//! functions (τ, M, h to 1e-13 relative; q̈ to 1e-12, as the solve amplifies the two codes'
//! different rounding by cond M); a perturbed plant through them with β(π') equals the numeric
//! model of the perturbed robot (1e-12 relative), at 1000 random states each — the general
//! family (`…_p`) for a perturbation that moves centres of mass off the file's axes (a payload
//! off the flange axis), the sparse family (`…_ps`) for one that keeps the file's zeros (link
//! masses and inertias scaled); and the registry picks the family that fits.

use codegen::regressor::standard_parameters;
use tests::{GeneratedRobot, Parametric, ROBOTS, TestRng, relative_error};

const STATES: usize = 1000;

/// A reference model: (q, q̇, q̈, τ) → τ, M, h, q̈.
type Reference<'a> = &'a dyn Fn(&[f64; 6], &[f64; 6], &[f64; 6], &[f64; 6]) -> References;

/// The largest relative error of `family` at `beta` against (τ, M, h) of `reference`, and that
/// of q̈ separately, over [`STATES`] random states.
fn worst_errors(
    family: &Parametric,
    beta: &[f64],
    reference: Reference<'_>,
    seed: u64,
) -> (f64, f64) {
    let mut rng = TestRng::new(seed);
    let (mut worst, mut worst_qdd) = (0.0f64, 0.0f64);
    for _ in 0..STATES {
        let q = rng.vector(std::f64::consts::PI);
        let qd = rng.vector(2.0);
        let qdd = rng.vector(5.0);
        let tau = rng.vector(20.0);
        let r = reference(&q, &qd, &qdd, &tau);
        let (mp, hp) = (family.mass_matrix_and_bias)(beta, &q, &qd);
        for e in [
            relative_error(&(family.inverse_dynamics)(beta, &q, &qd, &qdd), &r.tau),
            relative_error(
                (family.mass_matrix)(beta, &q).as_flattened(),
                r.m.as_flattened(),
            ),
            relative_error(&(family.bias)(beta, &q, &qd), &r.h),
            relative_error(mp.as_flattened(), r.m.as_flattened()),
            relative_error(&hp, &r.h),
        ] {
            worst = worst.max(e);
        }
        worst_qdd = worst_qdd.max(relative_error(
            &(family.forward_dynamics)(beta, &q, &qd, &tau),
            &r.qdd,
        ));
    }
    (worst, worst_qdd)
}

/// τ(q, q̇, q̈), M(q), h(q, q̇) and q̈(q, q̇, τ) of a reference model.
struct References {
    tau: [f64; 6],
    m: [[f64; 6]; 6],
    h: [f64; 6],
    qdd: [f64; 6],
}

fn fixed(r: &GeneratedRobot) -> impl Fn(&[f64; 6], &[f64; 6], &[f64; 6], &[f64; 6]) -> References {
    |q, qd, qdd, tau| {
        let (m, h) = (r.mass_matrix_and_bias)(q, qd);
        References {
            tau: (r.inverse_dynamics)(q, qd, qdd),
            m,
            h,
            qdd: (r.forward_dynamics)(q, qd, tau),
        }
    }
}

fn numeric(
    model: &codegen::NumericModel,
) -> impl Fn(&[f64; 6], &[f64; 6], &[f64; 6], &[f64; 6]) -> References {
    |q, qd, qdd, tau| References {
        tau: model.inverse_dynamics(q, qd, qdd),
        m: model.mass_matrix(q),
        h: model.bias(q, qd),
        qdd: model.forward_dynamics(q, qd, tau),
    }
}

/// The robot scaled link by link (masses and inertias; centres of mass kept).
fn scaled(robot: &codegen::Robot) -> codegen::Robot {
    robot
        .with_link_scaling(
            &[1.2, 0.8, 1.1, 0.9, 1.3, 0.7],
            &[0.9, 1.2, 0.8, 1.1, 0.7, 1.3],
        )
        .unwrap()
}

#[test]
fn both_families_at_the_nominal_base_parameters_equal_the_fixed_functions() {
    for r in ROBOTS {
        let beta = r.nominal_base_parameters;
        let model = codegen::NumericModel::new(&r.robot());
        assert_eq!(
            (r.base_parameters)(&standard_parameters(model.model())),
            beta.to_vec(),
            "{}: the generated β(π) of the file's π is NOMINAL_BASE_PARAMETERS",
            r.file
        );
        for (family, name) in r.parametric.iter().zip(["general", "sparse"]) {
            let (worst, worst_qdd) = worst_errors(family, beta, &fixed(r), 0xBE7A);
            assert!(worst < 1e-13, "{} {name}: vs fixed {worst:e}", r.file);
            assert!(
                worst_qdd < 1e-12,
                "{} {name}: q̈ vs fixed {worst_qdd:e}",
                r.file
            );
        }
    }
}

#[test]
fn a_plant_with_centres_of_mass_moved_through_the_general_family_equals_its_numeric_model() {
    let mut moved = 0;
    for r in ROBOTS {
        let perturbed = scaled(&r.robot())
            .with_payload(2.0, [0.01, -0.02, 0.05])
            .unwrap();
        let model = codegen::NumericModel::new(&perturbed);
        let beta = (r.base_parameters)(&standard_parameters(model.model()));
        moved += usize::from(leaves_the_sparse_family(r, &beta));
        let (worst, worst_qdd) = worst_errors(&r.parametric[0], &beta, &numeric(&model), 0xD1FF);
        assert!(
            worst.max(worst_qdd) < 1e-12,
            "{}: general family vs perturbed numeric {worst:e}, q̈ {worst_qdd:e}",
            r.file
        );
    }
    assert!(
        moved >= ROBOTS.len() / 2,
        "the payload makes a β non-zero that the file has zero for at least half the robot files ({moved})"
    );
}

/// Whether β is clearly non-zero (beyond 1e-9) somewhere the robot file's β is zero.
fn leaves_the_sparse_family(r: &GeneratedRobot, beta: &[f64]) -> bool {
    beta.iter()
        .zip(r.sparse_base_parameters)
        .any(|(&b, &kept)| !kept && b.abs() > 1e-9)
}

#[test]
fn a_scaled_plant_through_the_sparse_family_equals_its_numeric_model() {
    for r in ROBOTS {
        let perturbed = scaled(&r.robot());
        let model = codegen::NumericModel::new(&perturbed);
        let beta = (r.base_parameters)(&standard_parameters(model.model()));
        for (b, (&value, &kept)) in beta.iter().zip(r.sparse_base_parameters).enumerate() {
            let nominal = r.nominal_base_parameters[b];
            assert!(
                kept || value.abs() <= 1e-12 * (1.0 + nominal.abs()),
                "{}: β{} = {value:e} of a scaled plant where the file's is zero",
                r.file,
                b + 1
            );
        }
        for (family, name) in r.parametric.iter().zip(["general", "sparse"]) {
            let (worst, worst_qdd) = worst_errors(family, &beta, &numeric(&model), 0x5CA1);
            assert!(
                worst.max(worst_qdd) < 1e-12,
                "{} {name}: vs scaled numeric {worst:e}, q̈ {worst_qdd:e}",
                r.file
            );
        }
    }
}

/// `ur5_dyn_generated`'s `BaseParameterSet` holds the sparse family's coefficients exactly when
/// β keeps the file's zeros (a scaled plant does, an off-axis payload does not where the file
/// has zeros), and evaluates the perturbed plant either way.
#[test]
fn the_registry_uses_the_sparse_family_only_where_it_fits() {
    for robot in ur5_dyn_generated::GeneratedRobot::ALL {
        let file = ROBOTS
            .iter()
            .find(|r| r.file == robot.file())
            .expect("every compiled-in robot is in the test registry");
        assert!(
            robot.nominal_base_parameter_set().is_sparse(),
            "{}",
            file.file
        );
        let scaled_robot = scaled(&file.robot());
        let off_axis = scaled_robot.with_payload(2.0, [0.01, -0.02, 0.05]).unwrap();
        for plant in [&scaled_robot, &off_axis] {
            let model = codegen::NumericModel::new(plant);
            let pi = standard_parameters(model.model());
            let set = robot.base_parameters(&pi).unwrap();
            let sparse = !leaves_the_sparse_family(file, &(file.base_parameters)(&pi));
            assert_eq!(set.is_sparse(), sparse, "{}", file.file);
            let mut rng = TestRng::new(0x5E7);
            for _ in 0..100 {
                let q = rng.vector(std::f64::consts::PI);
                let qd = rng.vector(2.0);
                let tau = rng.vector(20.0);
                let e = relative_error(
                    &set.forward_dynamics(&q, &qd, &tau),
                    &model.forward_dynamics(&q, &qd, &tau),
                );
                assert!(e < 1e-12, "{} (sparse {sparse}): {e:e}", file.file);
            }
        }
        // β given directly: sparse only if exactly zero where the file's is
        let mut beta = robot.nominal_base_parameters().to_vec();
        assert!(robot.base_parameter_set(&beta).unwrap().is_sparse());
        if let Some(b) = file.sparse_base_parameters.iter().position(|&kept| !kept) {
            beta[b] = 1e-3;
            assert!(!robot.base_parameter_set(&beta).unwrap().is_sparse());
        }
    }
}

/// Random standard parameters near the file's (every entry × (1 ± 0.2) plus ± 0.01, so that
/// the file's zeros and its tiny values — `ur5-paper` has a product of inertia of 1e-25 — move
/// too): the general family at β(π) equals numeric Newton–Euler and composite-rigid-body over π
/// (τ, h, M to 1e-11 relative; q̈ through the residual M q̈ + h − τ, 1e-9 of its terms' size);
/// the sparse family does at the π whose β the file has zero are moved to zero (the head π_i of
/// each such β_b lowered by β_b).
#[test]
fn both_families_at_random_parameters_equal_newton_euler_over_those_parameters() {
    use codegen::rnea::{JointTrig, MomentForms, inverse_dynamics_with};
    for r in ROBOTS {
        let robot = r.robot();
        let model = codegen::Model::new(&robot);
        let base = codegen::base_parameters::BaseParameters::find(
            &model,
            codegen::emit::BASE_PARAMETER_STATES,
            codegen::emit::BASE_PARAMETER_SEED,
        )
        .unwrap();
        let mut rng = TestRng::new(0xA11);
        for trial in 0..4 {
            let mut pi: Vec<f64> = standard_parameters(&model)
                .iter()
                .map(|&p| p * (1.0 + rng.uniform(-0.2, 0.2)) + rng.uniform(-0.01, 0.01))
                .collect();
            let mut beta = (r.base_parameters)(&pi);
            let (family, name) = if trial % 2 == 0 {
                (&r.parametric[0], "general")
            } else {
                for (b, &kept) in r.sparse_base_parameters.iter().enumerate() {
                    if !kept {
                        pi[base.independent[b]] -= beta[b];
                    }
                }
                beta = (r.base_parameters)(&pi);
                (&r.parametric[1], "sparse")
            };
            let inertials = codegen::inertials::Inertials::<f64>::from_standard((), &pi);
            let mut worst = 0.0f64;
            for _ in 0..200 {
                let q = rng.vector(std::f64::consts::PI);
                let qd = rng.vector(2.0);
                let qdd = rng.vector(5.0);
                let trig = JointTrig {
                    sin: q.map(f64::sin),
                    cos: q.map(f64::cos),
                };
                let newton_euler = |qd: &[f64; 6], qdd: &[f64; 6]| {
                    let forms = MomentForms::default();
                    inverse_dynamics_with(&model, &inertials, (), &trig, qd, qdd, true, forms)
                };
                let tau = newton_euler(&qd, &qdd);
                let h = newton_euler(&qd, &[0.0; 6]);
                let m = codegen::crba::mass_matrix_with(&model, &inertials, (), &trig);
                worst = worst
                    .max(relative_error(
                        &(family.inverse_dynamics)(&beta, &q, &qd, &qdd),
                        &tau,
                    ))
                    .max(relative_error(&(family.bias)(&beta, &q, &qd), &h))
                    .max(relative_error(
                        (family.mass_matrix)(&beta, &q).as_flattened(),
                        m.as_flattened(),
                    ));
                let qdd_p = (family.forward_dynamics)(&beta, &q, &qd, &tau);
                for i in 0..6 {
                    let terms: f64 = (0..6).map(|j| (m[i][j] * qdd_p[j]).abs()).sum::<f64>()
                        + h[i].abs()
                        + tau[i].abs();
                    let residual: f64 =
                        (0..6).map(|j| m[i][j] * qdd_p[j]).sum::<f64>() + h[i] - tau[i];
                    assert!(
                        residual.abs() <= 1e-9 * terms,
                        "{} {name}: M q̈ + h − τ = {residual:e} on joint {}",
                        r.file,
                        i + 1
                    );
                }
            }
            assert!(
                worst < 1e-11,
                "{} {name}: vs Newton–Euler over π {worst:e}",
                r.file
            );
        }
    }
}
