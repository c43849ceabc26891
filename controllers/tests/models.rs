//! `Dynamics` implementations (generated, paper, numeric/perturbed) and the d̄ helper.

mod common;

use common::{Q_FINAL, Q_INITIAL, Rng, reference_positions};
use controllers::{Dynamics, PerturbedModel, acceleration_bound, spd_inverse};
use ur5_dyn_generated::{Ur5, Ur5Paper};

fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * (1.0 + a.abs().max(b.abs()))
}

#[test]
fn generated_models_forward_the_fused_evaluation() {
    let mut rng = Rng::new(3);
    for _ in 0..20 {
        let (q, qd) = (rng.vector(-3.0, 3.0), rng.vector(-2.0, 2.0));
        assert_eq!(
            Ur5.mass_matrix_and_bias(&q, &qd),
            ur5_dyn_generated::ur5::mass_matrix_and_bias(&q, &qd)
        );
        assert_eq!(
            Ur5Paper.mass_matrix_and_bias(&q, &qd),
            ur5_dyn_generated::paper::mass_matrix_and_bias(&q, &qd)
        );
        let boxed: Box<dyn Dynamics + Send> = Box::new(Ur5);
        assert_eq!(
            boxed.mass_matrix_and_bias(&q, &qd),
            Ur5.mass_matrix_and_bias(&q, &qd)
        );
    }
}

#[test]
fn gravity_at_zero_matches_the_note() {
    // Note §7: g(0) ≈ (0, −53.8, −15.6, 0, 0, 0) N·m with UR's DH and masses (z up); the paper
    // model reproduces the study's (0, −51.49, −14.61, …).
    let (_, h) = Ur5.mass_matrix_and_bias(&[0.0; 6], &[0.0; 6]);
    let expected = [0.0, -53.8, -15.6, 0.0, 0.0, 0.0];
    for i in 0..6 {
        assert!(
            (h[i] - expected[i]).abs() < 0.05 + 0.01 * expected[i].abs(),
            "g(0) = {h:?}"
        );
    }
    let (_, h) = Ur5Paper.mass_matrix_and_bias(&[0.0; 6], &[0.0; 6]);
    assert!(
        (h[1] + 51.49).abs() < 0.05 && (h[2] + 14.61).abs() < 0.05,
        "paper g(0) = {h:?}"
    );
}

#[test]
fn perturbed_model_with_unit_scaling_is_the_nominal_model() {
    let nominal = PerturbedModel::ur5().unwrap();
    let unit = PerturbedModel::ur5_scaled(&[1.0; 6], &[1.0; 6]).unwrap();
    let mismatch = PerturbedModel::ur5_scaled(
        &[1.2, 0.8, 1.2, 0.8, 1.2, 0.8],
        &[1.2, 0.8, 1.2, 0.8, 1.2, 0.8],
    )
    .unwrap();
    let payload = PerturbedModel::ur5_with_payload(2.0, [0.0, 0.0, 0.05]).unwrap();
    let mut rng = Rng::new(8);
    for _ in 0..20 {
        let (q, qd) = (rng.vector(-3.0, 3.0), rng.vector(-2.0, 2.0));
        let (mg, hg) = Ur5.mass_matrix_and_bias(&q, &qd);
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
    assert!(PerturbedModel::ur5_scaled(&[1.0, -1.0, 1.0, 1.0, 1.0, 1.0], &[1.0; 6]).is_err());
}

#[test]
fn acceleration_bound_is_the_row_sum_of_the_inverse_inertia() {
    let refs = reference_positions();
    let tau_bar = [5.0, 5.0, 5.0, 0.5, 0.5, 0.5];
    let d = acceleration_bound(&Ur5, refs.iter().copied(), &tau_bar).unwrap();
    // Independent evaluation at the two ends only is a lower bound; doubling τ̄ doubles d̄.
    for q in [Q_INITIAL, Q_FINAL] {
        let inv = spd_inverse(&ur5_dyn_generated::ur5::mass_matrix(&q)).unwrap();
        for i in 0..6 {
            let row: f64 = (0..6).map(|j| inv[i][j].abs() * tau_bar[j]).sum();
            assert!(row <= d[i] * (1.0 + 1e-12));
        }
    }
    let d2 = acceleration_bound(&Ur5, refs.iter().copied(), &tau_bar.map(|t| 2.0 * t)).unwrap();
    for i in 0..6 {
        assert!(close(d2[i], 2.0 * d[i], 1e-12));
    }
    // The UR5's shoulder–elbow coupling makes d̄ ≫ τ̄/M_ii (note §0).
    let (m, _) = Ur5.mass_matrix_and_bias(&Q_INITIAL, &[0.0; 6]);
    assert!(d[2] > 2.0 * tau_bar[2] / m[2][2]);
    // The tuned presets' K1 is 1.25·d̄ for τ̄ = (2.5, 2.5, 2.5, 0.25, 0.25, 0.25) N·m.
    let design = acceleration_bound(&Ur5, refs, &[2.5, 2.5, 2.5, 0.25, 0.25, 0.25]).unwrap();
    for i in 0..6 {
        assert!(
            (controllers::TUNED_K1[i] / (1.25 * design[i]) - 1.0).abs() < 0.02,
            "joint {}: {design:?}",
            i + 1
        );
    }
}
