//! The generated regressors, every robot file, 1000 random states each: `regressor` equals the
//! numeric regressor entry by entry (1e-12 of the column's size), Y·π reproduces the numeric
//! Newton–Euler torque plus friction of the original (ungrouped) parameters (1e-12 relative),
//! `base_regressor` is exactly the independent columns of `regressor`, and Y_b·β(π) = Y·π for
//! the file's π and for a perturbed π' (1e-12 relative).

use codegen::regressor::{regressor, standard_parameters};
use tests::{ROBOTS, TestRng, relative_error};

const STATES: usize = 1000;

fn times(rows: &[Vec<f64>], x: &[f64]) -> [f64; 6] {
    std::array::from_fn(|i| rows[i].iter().zip(x).map(|(y, p)| y * p).sum())
}

#[test]
fn generated_regressor_equals_the_numeric_one_and_reproduces_the_torque() {
    for r in ROBOTS {
        let numeric = codegen::NumericModel::new(&r.robot());
        let model = numeric.model();
        let pi = standard_parameters(model);
        let mut rng = TestRng::new(0x4E6E);
        let (mut worst_entry, mut worst_torque) = (0.0f64, 0.0f64);
        for _ in 0..STATES {
            let q = rng.vector(std::f64::consts::PI);
            let qd = rng.vector(2.0);
            let qdd = rng.vector(5.0);
            let y = (r.regressor)(&q, &qd, &qdd);
            assert_eq!(y[0].len(), pi.len(), "{}: P columns", r.file);
            let reference = regressor(model, &q, &qd, &qdd);
            for (k, column) in reference.iter().enumerate() {
                let generated: Vec<f64> = (0..6).map(|i| y[i][k]).collect();
                // structural zeros are exact; other columns to 1e-12 of their size (≥ 1)
                let scale = column.iter().fold(1.0f64, |m, v| m.max(v.abs()));
                let d = (0..6).fold(0.0f64, |m, i| m.max((generated[i] - column[i]).abs()));
                worst_entry = worst_entry.max(d / scale);
            }
            let tau = numeric.inverse_dynamics(&q, &qd, &qdd);
            let friction = numeric.friction(&qd);
            let expected: [f64; 6] = std::array::from_fn(|i| tau[i] + friction[i]);
            worst_torque = worst_torque.max(relative_error(&times(&y, &pi), &expected));
        }
        assert!(worst_entry < 1e-12, "{}: Y entries {worst_entry:e}", r.file);
        assert!(
            worst_torque < 1e-12,
            "{}: Y·π vs τ {worst_torque:e}",
            r.file
        );
    }
}

#[test]
fn base_regressor_is_the_independent_columns_and_reproduces_the_torque_through_beta() {
    for r in ROBOTS {
        let robot = r.robot();
        let pi = standard_parameters(codegen::NumericModel::new(&robot).model());
        let perturbed = robot
            .with_link_scaling(
                &[1.3, 0.7, 1.1, 0.9, 1.2, 0.8],
                &[0.8, 1.2, 0.9, 1.1, 0.7, 1.4],
            )
            .and_then(|x| x.with_payload(1.5, [0.02, 0.01, 0.04]))
            .unwrap();
        let pi_perturbed = standard_parameters(codegen::NumericModel::new(&perturbed).model());
        let names: Vec<String> = {
            let numeric = codegen::NumericModel::new(&robot);
            let layout = codegen::regressor::ParameterLayout::of(numeric.model());
            (0..layout.len()).map(|k| layout.name(k)).collect()
        };
        let mut rng = TestRng::new(0xBA5E);
        let mut worst = 0.0f64;
        for _ in 0..STATES {
            let q = rng.vector(std::f64::consts::PI);
            let qd = rng.vector(2.0);
            let qdd = rng.vector(5.0);
            let y = (r.regressor)(&q, &qd, &qdd);
            let yb = (r.base_regressor)(&q, &qd, &qdd);
            let b = yb[0].len();
            assert_eq!(b, r.nominal_base_parameters.len(), "{}: B columns", r.file);
            // every base column is some column of Y, bit for bit
            for c in 0..b {
                let column: Vec<f64> = (0..6).map(|i| yb[i][c]).collect();
                assert!(
                    (0..names.len()).any(|k| (0..6).all(|i| y[i][k] == column[i])),
                    "{}: base column {c} is not a column of Y",
                    r.file
                );
            }
            for p in [&pi, &pi_perturbed] {
                let beta = (r.base_parameters)(p);
                worst = worst.max(relative_error(&times(&yb, &beta), &times(&y, p)));
            }
        }
        assert!(worst < 1e-12, "{}: Y_b·β vs Y·π {worst:e}", r.file);
    }
}
