//! `Dynamics` implementations (generated, paper, numeric/perturbed) and the d̄ helper.

mod common;

use common::{Q_INITIAL, Rng, reference_positions};
use controllers::{Dynamics, PerturbedModel, acceleration_bound};
use ur5_dyn_generated::GeneratedRobot;

fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * (1.0 + a.abs().max(b.abs()))
}

/// The numeric recursive reference (RNEA + CRBA) of a robot file: an independent path.
fn numeric(toml: &str, origin: &str) -> codegen::NumericModel {
    codegen::NumericModel::new(&codegen::Robot::from_toml_str(toml, origin).unwrap())
}

#[test]
fn generated_models_evaluate_their_own_robot_file() {
    // Each `Dynamics` marker (and a boxed one) against the numeric model of the file it claims
    // to be generated from, over random states; swapping the two files would differ by the
    // link parameters (Ur5 vs Ur5Paper: g(0)₂ −53.8 vs −51.5 N·m).
    let ur5 = numeric(ur5_dyn_generated::ur5::ROBOT_TOML, "ur5.toml");
    let paper = numeric(ur5_dyn_generated::paper::ROBOT_TOML, "ur5-paper.toml");
    let boxed: Box<dyn Dynamics + Send> = Box::new(GeneratedRobot::Ur5);
    let mut rng = Rng::new(3);
    for _ in 0..200 {
        let (q, qd) = (rng.vector(-3.0, 3.0), rng.vector(-2.0, 2.0));
        for (name, got, reference) in [
            // Through the trait: the markers also have inherent methods of the same name,
            // which method-call syntax would pick instead.
            (
                "Ur5",
                Dynamics::mass_matrix_and_bias(&GeneratedRobot::Ur5, &q, &qd),
                &ur5,
            ),
            (
                "Box<GeneratedRobot::Ur5>",
                boxed.mass_matrix_and_bias(&q, &qd),
                &ur5,
            ),
            (
                "Ur5Paper",
                Dynamics::mass_matrix_and_bias(&GeneratedRobot::Ur5Paper, &q, &qd),
                &paper,
            ),
        ] {
            let (m, h) = reference.mass_matrix_and_bias(&q, &qd);
            for i in 0..6 {
                assert!(
                    close(got.1[i], h[i], 1e-10),
                    "{name}: h_{} = {} vs {}",
                    i + 1,
                    got.1[i],
                    h[i]
                );
                for j in 0..6 {
                    assert!(
                        close(got.0[i][j], m[i][j], 1e-10),
                        "{name}: M_{}{} = {} vs {}",
                        i + 1,
                        j + 1,
                        got.0[i][j],
                        m[i][j]
                    );
                }
            }
        }
    }
}

#[test]
fn gravity_at_zero_matches_the_docs_oracle() {
    // docs/controllers.md §7: g(0) ≈ (0, −53.8, −15.6, 0, 0, 0) N·m with UR's DH and masses (z up); the paper
    // model reproduces the study's (0, −51.49, −14.61, …).
    let (_, h) = GeneratedRobot::Ur5.mass_matrix_and_bias(&[0.0; 6], &[0.0; 6]);
    let expected = [0.0, -53.8, -15.6, 0.0, 0.0, 0.0];
    for i in 0..6 {
        assert!(
            (h[i] - expected[i]).abs() < 0.05 + 0.01 * expected[i].abs(),
            "g(0) = {h:?}"
        );
    }
    let (_, h) = GeneratedRobot::Ur5Paper.mass_matrix_and_bias(&[0.0; 6], &[0.0; 6]);
    assert!(
        (h[1] + 51.49).abs() < 0.05 && (h[2] + 14.61).abs() < 0.05,
        "paper g(0) = {h:?}"
    );
}

#[test]
fn perturbed_model_with_unit_scaling_is_the_nominal_model() {
    let nominal = PerturbedModel::of(GeneratedRobot::Ur5).unwrap();
    let unit = PerturbedModel::scaled(GeneratedRobot::Ur5, &[1.0; 6], &[1.0; 6]).unwrap();
    let mismatch = PerturbedModel::scaled(
        GeneratedRobot::Ur5,
        &[1.2, 0.8, 1.2, 0.8, 1.2, 0.8],
        &[1.2, 0.8, 1.2, 0.8, 1.2, 0.8],
    )
    .unwrap();
    let payload = PerturbedModel::with_payload(GeneratedRobot::Ur5, 2.0, [0.0, 0.0, 0.05]).unwrap();
    let mut rng = Rng::new(8);
    for _ in 0..20 {
        let (q, qd) = (rng.vector(-3.0, 3.0), rng.vector(-2.0, 2.0));
        let (mg, hg) = GeneratedRobot::Ur5.mass_matrix_and_bias(&q, &qd);
        for model in [&nominal, &unit] {
            let (m, h) = model.mass_matrix_and_bias(&q, &qd);
            for i in 0..6 {
                assert!(close(h[i], hg[i], 1e-9));
                for j in 0..6 {
                    assert!(close(m[i][j], mg[i][j], 1e-9));
                }
            }
        }
        let (mm, _) = mismatch.mass_matrix_and_bias(&q, &qd);
        assert!(
            (mm[1][1] - mg[1][1]).abs() > 1e-3,
            "U1 mismatch must change M"
        );
        let (_, hp) = payload.mass_matrix_and_bias(&q, &[0.0; 6]);
        let (_, hn) = nominal.mass_matrix_and_bias(&q, &[0.0; 6]);
        assert!(
            (hp[1] - hn[1]).abs() > 1e-3 || q[1].cos().abs() < 1e-2,
            "a payload must change gravity"
        );
    }
    assert_eq!(nominal.robot().links.len(), 6);
    assert!(
        PerturbedModel::scaled(
            GeneratedRobot::Ur5,
            &[1.0, -1.0, 1.0, 1.0, 1.0, 1.0],
            &[1.0; 6]
        )
        .is_err()
    );
}

/// Inverse by Gauss–Jordan elimination with partial pivoting (not the crate's Cholesky).
fn gauss_jordan_inverse(m: &[[f64; 6]; 6]) -> [[f64; 6]; 6] {
    let mut a = *m;
    let mut inv: [[f64; 6]; 6] =
        std::array::from_fn(|i| std::array::from_fn(|j| f64::from(u8::from(i == j))));
    for c in 0..6 {
        let p = (c..6)
            .max_by(|&x, &y| a[x][c].abs().total_cmp(&a[y][c].abs()))
            .unwrap();
        a.swap(c, p);
        inv.swap(c, p);
        let d = a[c][c];
        for j in 0..6 {
            a[c][j] /= d;
            inv[c][j] /= d;
        }
        for r in (0..6).filter(|&r| r != c) {
            let f = a[r][c];
            for j in 0..6 {
                a[r][j] -= f * a[c][j];
                inv[r][j] -= f * inv[c][j];
            }
        }
    }
    inv
}

#[test]
fn acceleration_bound_is_the_row_sum_of_the_inverse_inertia() {
    // d̄_i = max_k Σ_j |(M⁻¹(q_k))_ij| τ̄_j exactly, over the study's reference and over random
    // position sets, with M from the numeric model and M⁻¹ by Gauss–Jordan.
    let ur5 = numeric(ur5_dyn_generated::ur5::ROBOT_TOML, "ur5.toml");
    let row_sums = |q: &[f64; 6], tau_bar: &[f64; 6]| -> [f64; 6] {
        let inv = gauss_jordan_inverse(&ur5.mass_matrix(q));
        std::array::from_fn(|i| (0..6).map(|j| inv[i][j].abs() * tau_bar[j]).sum())
    };
    let by_hand = |qs: &[[f64; 6]], tau_bar: &[f64; 6]| -> [f64; 6] {
        qs.iter().fold([0.0f64; 6], |acc, q| {
            let r = row_sums(q, tau_bar);
            std::array::from_fn(|i| acc[i].max(r[i]))
        })
    };
    let refs = reference_positions();
    let tau_bar = [5.0, 5.0, 5.0, 0.5, 0.5, 0.5];
    let d = acceleration_bound(&GeneratedRobot::Ur5, refs.iter().copied(), &tau_bar).unwrap();
    let expected = by_hand(&refs, &tau_bar);
    for i in 0..6 {
        assert!(
            close(d[i], expected[i], 1e-9),
            "joint {}: {} vs {}",
            i + 1,
            d[i],
            expected[i]
        );
    }
    let mut rng = Rng::new(17);
    for _ in 0..50 {
        let qs: Vec<[f64; 6]> = (0..8).map(|_| rng.vector(-3.0, 3.0)).collect();
        let tau_bar = rng.vector(0.0, 10.0);
        let d = acceleration_bound(&GeneratedRobot::Ur5, qs.iter().copied(), &tau_bar).unwrap();
        let expected = by_hand(&qs, &tau_bar);
        for i in 0..6 {
            assert!(close(d[i], expected[i], 1e-9), "joint {}", i + 1);
        }
        // It bounds the acceleration of every admissible disturbance |τ_d,j| ≤ τ̄_j.
        for q in &qs {
            let inv = gauss_jordan_inverse(&ur5.mass_matrix(q));
            let tau_d: [f64; 6] = std::array::from_fn(|j| tau_bar[j] * rng.uniform(-1.0, 1.0));
            for i in 0..6 {
                let delta: f64 = (0..6).map(|j| inv[i][j] * tau_d[j]).sum();
                assert!(delta.abs() <= d[i] * (1.0 + 1e-12));
            }
        }
    }
    let d = acceleration_bound(&GeneratedRobot::Ur5, refs.iter().copied(), &tau_bar).unwrap();
    let d2 = acceleration_bound(
        &GeneratedRobot::Ur5,
        refs.iter().copied(),
        &tau_bar.map(|t| 2.0 * t),
    )
    .unwrap();
    for i in 0..6 {
        assert!(close(d2[i], 2.0 * d[i], 1e-12));
    }
    // The UR5's shoulder–elbow coupling makes d̄ ≫ τ̄/M_ii (docs/controllers.md §0).
    let (m, _) = GeneratedRobot::Ur5.mass_matrix_and_bias(&Q_INITIAL, &[0.0; 6]);
    assert!(d[2] > 2.0 * tau_bar[2] / m[2][2]);
    // The tuned presets' K1 is 1.25·d̄ for τ̄ = (2.5, 2.5, 2.5, 0.25, 0.25, 0.25) N·m.
    let design = acceleration_bound(
        &GeneratedRobot::Ur5,
        refs,
        &[2.5, 2.5, 2.5, 0.25, 0.25, 0.25],
    )
    .unwrap();
    for i in 0..6 {
        assert!(
            (controllers::TUNED_K1[i] / (1.25 * design[i]) - 1.0).abs() < 0.02,
            "joint {}: {design:?}",
            i + 1
        );
    }
}
