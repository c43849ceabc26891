//! The regressor and the base parameters against the numeric inverse dynamics, on every robot
//! file: τ + τ_friction = Y·π at 1000 random states (1e-12 relative), Y_b·β = Y·π, the base
//! regressor has full column rank, and the grouping does not depend on the sampled states.

use codegen::base_parameters::{
    BaseParameters, GroupingMethod, stacked_regressor, structural_null_vectors,
};
use codegen::regressor::{ParameterLayout, regressor, standard_parameters};
use codegen::{DOF, NumericModel, Robot};

fn robots() -> Vec<(String, NumericModel)> {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../robots");
    let mut out: Vec<(String, NumericModel)> = std::fs::read_dir(dir)
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .map(|p| {
            let robot = Robot::from_file(&p).unwrap();
            (
                p.file_stem().unwrap().to_string_lossy().into_owned(),
                NumericModel::new(&robot),
            )
        })
        .collect();
    out.sort_by(|a, b| a.0.cmp(&b.0));
    assert!(out.len() >= 10, "every robot file");
    out
}

/// splitmix64 in [−1, 1].
fn unit(state: &mut u64) -> f64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^= z >> 31;
    (z >> 11) as f64 / (1u64 << 52) as f64 - 1.0
}

fn state(seed: &mut u64) -> ([f64; DOF], [f64; DOF], [f64; DOF]) {
    (
        std::array::from_fn(|_| 3.0 * unit(seed)),
        std::array::from_fn(|_| 3.0 * unit(seed)),
        std::array::from_fn(|_| 10.0 * unit(seed)),
    )
}

fn times(columns: &[[f64; DOF]], p: &[f64]) -> [f64; DOF] {
    std::array::from_fn(|i| columns.iter().zip(p).map(|(c, v)| c[i] * v).sum())
}

#[test]
fn the_regressor_times_the_standard_parameters_is_the_inverse_dynamics() {
    for (name, robot) in robots() {
        let model = robot.model();
        let pi = standard_parameters(model);
        assert_eq!(pi.len(), ParameterLayout::of(model).len());
        let mut seed = 17;
        for _ in 0..1000 {
            let (q, qd, qdd) = state(&mut seed);
            let tau = robot.inverse_dynamics(&q, &qd, &qdd);
            let friction = robot.friction(&qd);
            let y = regressor(model, &q, &qd, &qdd);
            let y_pi = times(&y, &pi);
            for i in 0..DOF {
                let expected = tau[i] + friction[i];
                let err = (y_pi[i] - expected).abs() / expected.abs().max(1.0);
                assert!(
                    err < 1e-12,
                    "{name}: joint {} Yπ = {} vs {expected}",
                    i + 1,
                    y_pi[i]
                );
            }
        }
    }
}

#[test]
fn base_parameters_reproduce_the_dynamics_have_full_rank_and_do_not_depend_on_the_states() {
    for (name, robot) in robots() {
        let model = robot.model();
        let base = BaseParameters::find(model, 60, 1).expect("finite");
        let again = BaseParameters::find(model, 90, 12345).expect("finite");
        assert_eq!(base.independent, again.independent, "{name}: base set");
        for (g1, g2) in base.grouping.iter().zip(&again.grouping) {
            assert_eq!(g1.len(), g2.len(), "{name}: grouping structure");
            for (a, b) in g1.iter().zip(g2) {
                assert_eq!(a.0, b.0, "{name}");
                assert!(
                    (a.1 - b.1).abs() < 1e-9 * a.1.abs().max(1.0),
                    "{name}: {a:?} {b:?}"
                );
            }
        }
        let pi = standard_parameters(model);
        let beta = base.of(&pi);
        let mut seed = 99;
        for _ in 0..200 {
            let (q, qd, qdd) = state(&mut seed);
            let y = regressor(model, &q, &qd, &qdd);
            let full = times(&y, &pi);
            let reduced = times(&base.select(&y), &beta);
            for i in 0..DOF {
                assert!(
                    (full[i] - reduced[i]).abs() < 1e-11 * full[i].abs().max(1.0),
                    "{name}: joint {} {} vs {}",
                    i + 1,
                    full[i],
                    reduced[i]
                );
            }
        }
        // full column rank on fresh states: the smallest singular value of the normalised
        // base regressor stays well away from zero
        let y = stacked_regressor(model, 120, 777);
        let yb = nalgebra::DMatrix::from_fn(y.nrows(), base.len(), |r, c| {
            y[(r, base.independent[c])] / y.column(base.independent[c]).norm()
        });
        let sv = yb.singular_values();
        let (lo, hi) = (sv.min(), sv.max());
        assert!(
            lo > 1e-8 * hi,
            "{name}: base regressor rank deficient ({lo:e} / {hi:e})"
        );
        println!(
            "{name}: P = {}, B = {}, unidentifiable {}, conditioning {:.1e}",
            pi.len(),
            base.len(),
            base.unidentifiable.len(),
            hi / lo
        );
    }
}

/// The closed-form null vectors of the grouping rules, checked on the regressor itself (Newton–
/// Euler over π = e_k; the rules share only the model's constant link transforms with it):
/// moving a body that is symmetric about joint j's axis from link j
/// to link j − 1 changes no torque, Y·n = 0 at random states.
#[test]
fn the_structural_null_vectors_change_no_torque() {
    for (name, robot) in robots() {
        let model = robot.model();
        let n = structural_null_vectors(model);
        // three per joint, and with drive terms the armature of joint 1 and of joint 2 (whose
        // axis is perpendicular to joint 1's on every UR arm)
        let drive = ParameterLayout::of(model).drive;
        assert_eq!(n.ncols(), 3 * DOF + if drive { 2 } else { 0 }, "{name}");
        let mut seed = 5;
        for _ in 0..200 {
            let (q, qd, qdd) = state(&mut seed);
            let y = regressor(model, &q, &qd, &qdd);
            // size of a generic torque of this state, to scale the tolerance
            let size = y
                .iter()
                .flat_map(|c| c.iter())
                .fold(1.0f64, |m, v| m.max(v.abs()));
            for (c, col) in n.column_iter().enumerate() {
                let v: Vec<f64> = col.iter().copied().collect();
                let tau = times(&y, &v);
                for (i, t) in tau.iter().enumerate() {
                    assert!(
                        t.abs() <= 1e-12 * size,
                        "{name}: null vector {c} (joint {}), torque {} = {t:e}",
                        c / 3 + 1,
                        i + 1
                    );
                }
            }
        }
    }
}

/// Every robot file is a revolute chain, so its grouping is the structural one; its
/// coefficients agree with least squares over the sampled regressor (K = Y_I⁺·Y_D) to 1e-9, and
/// those that are ±1 or products of DH lengths come out as such, not as fitted numbers.
#[test]
fn the_grouping_is_structural_and_agrees_with_least_squares() {
    for (name, robot) in robots() {
        let model = robot.model();
        let base = BaseParameters::find(model, 60, 1).expect("finite");
        assert_eq!(base.method, GroupingMethod::Structural, "{name}");
        let y = stacked_regressor(model, 60, 1);
        let cols =
            |set: &[usize]| nalgebra::DMatrix::from_fn(y.nrows(), set.len(), |r, c| y[(r, set[c])]);
        let svd = cols(&base.independent).svd(true, true);
        for (b, group) in base.grouping.iter().enumerate() {
            for &(d, k) in group {
                let fitted = svd.solve(&cols(&[d]), 1e-12).unwrap()[(b, 0)];
                assert!(
                    (k - fitted).abs() <= 1e-9 * k.abs().max(1.0),
                    "{name}: K[β{}][{}] = {k} vs least squares {fitted}",
                    b + 1,
                    base.layout.name(d)
                );
            }
        }
    }
    // the UR5 (standard DH, a₂ = −0.425 m, d₄ = 0.10915 m): exact unit coefficients and
    // products of its lengths
    let ur5 = robots().into_iter().find(|(n, _)| n == "ur5").unwrap().1;
    let base = BaseParameters::find(ur5.model(), 60, 1).unwrap();
    let coefficients: Vec<f64> = base.grouping.iter().flatten().map(|g| g.1).collect();
    assert!(coefficients.iter().filter(|k| k.abs() == 1.0).count() >= 20);
    assert!(coefficients.contains(&(0.10915 * 0.10915)));
    assert!(coefficients.contains(&0.10915));
    assert!(!coefficients.iter().any(|k| {
        let near_one = (k.abs() - 1.0).abs();
        near_one > 0.0 && near_one < 1e-12
    }));
}
