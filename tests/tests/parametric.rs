//! The parametric generated functions (base parameters β as a runtime argument), every robot
//! file: at the nominal β they equal the fixed-parameter functions (τ, M, h to 1e-13 relative;
//! q̈ to 1e-12, as the solve amplifies the two codes' different rounding by cond M), and a
//! perturbed plant (link masses and inertias scaled, a payload) through `…_p` with β(π') equals
//! the numeric model of the perturbed robot (1e-12 relative), at 1000 random states each.

use codegen::regressor::standard_parameters;
use tests::{ROBOTS, TestRng, relative_error};

const STATES: usize = 1000;

#[test]
fn parametric_at_the_nominal_base_parameters_equals_the_fixed_functions() {
    for r in ROBOTS {
        let beta = r.nominal_base_parameters;
        let model = codegen::NumericModel::new(&r.robot());
        assert_eq!(
            (r.base_parameters)(&standard_parameters(model.model())),
            beta.to_vec(),
            "{}: the generated β(π) of the file's π is NOMINAL_BASE_PARAMETERS",
            r.file
        );
        let mut rng = TestRng::new(0xBE7A);
        let (mut worst, mut worst_qdd) = (0.0f64, 0.0f64);
        for _ in 0..STATES {
            let q = rng.vector(std::f64::consts::PI);
            let qd = rng.vector(2.0);
            let qdd = rng.vector(5.0);
            let tau = rng.vector(20.0);
            let (m, h) = (r.mass_matrix_and_bias)(&q, &qd);
            let (mp, hp) = (r.mass_matrix_and_bias_p)(beta, &q, &qd);
            for e in [
                relative_error(
                    &(r.inverse_dynamics_p)(beta, &q, &qd, &qdd),
                    &(r.inverse_dynamics)(&q, &qd, &qdd),
                ),
                relative_error((r.mass_matrix_p)(beta, &q).as_flattened(), m.as_flattened()),
                relative_error(&(r.bias_p)(beta, &q, &qd), &h),
                relative_error(mp.as_flattened(), m.as_flattened()),
                relative_error(&hp, &h),
            ] {
                worst = worst.max(e);
            }
            worst_qdd = worst_qdd.max(relative_error(
                &(r.forward_dynamics_p)(beta, &q, &qd, &tau),
                &(r.forward_dynamics)(&q, &qd, &tau),
            ));
        }
        assert!(worst < 1e-13, "{}: parametric vs fixed {worst:e}", r.file);
        assert!(
            worst_qdd < 1e-12,
            "{}: q̈ parametric vs fixed {worst_qdd:e}",
            r.file
        );
    }
}

#[test]
fn a_perturbed_plant_through_the_parametric_code_equals_its_numeric_model() {
    for r in ROBOTS {
        let robot = r.robot();
        let perturbed = robot
            .with_link_scaling(
                &[1.2, 0.8, 1.1, 0.9, 1.3, 0.7],
                &[0.9, 1.2, 0.8, 1.1, 0.7, 1.3],
            )
            .and_then(|x| x.with_payload(2.0, [0.01, -0.02, 0.05]))
            .unwrap();
        let numeric = codegen::NumericModel::new(&perturbed);
        let beta = (r.base_parameters)(&standard_parameters(numeric.model()));
        let mut rng = TestRng::new(0xD1FF);
        let mut worst = 0.0f64;
        for _ in 0..STATES {
            let q = rng.vector(std::f64::consts::PI);
            let qd = rng.vector(2.0);
            let qdd = rng.vector(5.0);
            let tau = rng.vector(20.0);
            for e in [
                relative_error(
                    &(r.inverse_dynamics_p)(&beta, &q, &qd, &qdd),
                    &numeric.inverse_dynamics(&q, &qd, &qdd),
                ),
                relative_error(
                    (r.mass_matrix_p)(&beta, &q).as_flattened(),
                    numeric.mass_matrix(&q).as_flattened(),
                ),
                relative_error(&(r.bias_p)(&beta, &q, &qd), &numeric.bias(&q, &qd)),
                relative_error(
                    &(r.forward_dynamics_p)(&beta, &q, &qd, &tau),
                    &numeric.forward_dynamics(&q, &qd, &tau),
                ),
            ] {
                worst = worst.max(e);
            }
        }
        assert!(
            worst < 1e-12,
            "{}: parametric vs perturbed numeric {worst:e}",
            r.file
        );
    }
}
