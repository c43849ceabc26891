//! Every robot in `robots/`: the emitted code agrees with the numeric recursive reference.
//!
//! Tolerance: 1e-12 relative (‖model − ref‖∞ ≤ 1e-12·‖ref‖∞) at 1000 random states per robot, for
//! M, g, C q̇, h, τ, the fused M+h, forward dynamics and the flange pose (measured worst cases are
//! a few 1e-15; forward dynamics, which solves with an M of condition number up to ~10⁵, stays
//! within 1e-12 because both sides run the same tip-first U·D·Uᵀ order on nearly identical M).

use tests::{GeneratedRobot, ROBOTS, TestRng, V6, norm_inf, relative_error};

const STATES: usize = 1000;
const TOL: f64 = 1e-12;

fn check_robot(model: &GeneratedRobot) {
    let robot = model.robot();
    let reference = codegen::NumericModel::new(&robot);
    let mut rng = TestRng::new(0x5EED_0000 + model.file.len() as u64);
    let mut worst = [0.0f64; 8];
    for _ in 0..STATES {
        let q = rng.vector(std::f64::consts::PI);
        let qd = rng.vector(2.0);
        let qdd = rng.vector(5.0);
        let tau = rng.vector(20.0);
        let m_ref = reference.mass_matrix(&q);
        let m_gen = (model.mass_matrix)(&q);
        let e = [
            relative_error(m_gen.as_flattened(), m_ref.as_flattened()),
            relative_error(&(model.gravity)(&q), &reference.gravity(&q)),
            relative_error(&(model.coriolis)(&q, &qd), &reference.coriolis(&q, &qd)),
            relative_error(&(model.bias)(&q, &qd), &reference.bias(&q, &qd)),
            relative_error(
                &(model.inverse_dynamics)(&q, &qd, &qdd),
                &reference.inverse_dynamics(&q, &qd, &qdd),
            ),
            {
                let (m, h) = (model.mass_matrix_and_bias)(&q, &qd);
                relative_error(m.as_flattened(), m_ref.as_flattened())
                    .max(relative_error(&h, &reference.bias(&q, &qd)))
            },
            {
                let (r, p) = (model.forward_kinematics)(&q);
                let (r0, p0) = reference.forward_kinematics(&q);
                relative_error(r.as_flattened(), r0.as_flattened()).max(relative_error(&p, &p0))
            },
            relative_error(
                &(model.forward_dynamics)(&q, &qd, &tau),
                &reference.forward_dynamics(&q, &qd, &tau),
            ),
        ];
        for (w, v) in worst.iter_mut().zip(e) {
            *w = w.max(v);
        }
    }
    let names = ["M", "g", "Cq̇", "h", "τ", "M+h", "FK", "FD"];
    eprintln!(
        "{}: worst relative errors {:?}",
        model.file,
        names
            .iter()
            .zip(worst.map(|w| format!("{w:.1e}")))
            .collect::<Vec<_>>()
    );
    for (name, w) in names.iter().zip(worst) {
        assert!(
            w <= TOL,
            "{}: {name} differs from the reference by {w:e} relative (limit {TOL:e})",
            model.file
        );
    }
}

#[test]
fn every_robot_file_matches_the_numeric_reference() {
    assert!(
        ROBOTS.len() >= 10,
        "all ten robot files are generated, found {}",
        ROBOTS.len()
    );
    for model in ROBOTS {
        check_robot(model);
    }
}

#[test]
fn christoffel_coriolis_matrix_times_qd_is_the_coriolis_torque() {
    for model in ROBOTS {
        let mut rng = TestRng::new(7);
        for _ in 0..200 {
            let q = rng.vector(3.0);
            let qd = rng.vector(2.0);
            let c = (model.coriolis_matrix)(&q, &qd);
            let cqd: V6 = std::array::from_fn(|i| (0..6).map(|j| c[i][j] * qd[j]).sum());
            let expect = (model.coriolis)(&q, &qd);
            let err = relative_error(&cqd, &expect);
            assert!(err < 1e-11, "{}: C(q,q̇)q̇ vs coriolis: {err:e}", model.file);
        }
    }
}

#[test]
fn friction_is_zero_for_files_without_friction() {
    for model in ROBOTS {
        let robot = model.robot();
        let has = robot
            .joints
            .iter()
            .any(|j| j.viscous_friction != 0.0 || j.coulomb_friction != 0.0);
        if !has {
            assert_eq!(
                norm_inf(&(model.friction)(&[1.0; 6])),
                0.0,
                "{}",
                model.file
            );
        }
    }
}

#[test]
fn f32_instantiation_tracks_f64() {
    let q = [0.3f64, -1.1, 0.7, 0.2, -0.5, 1.3];
    let qf = q.map(|x| x as f32);
    let m64 = ur5_dyn_generated::ur5::mass_matrix(&q);
    let m32 = ur5_dyn_generated::ur5::mass_matrix(&qf);
    let m32: Vec<f64> = m32.as_flattened().iter().map(|&x| f64::from(x)).collect();
    let err = relative_error(&m32, m64.as_flattened());
    assert!(err < 1e-5, "f32 mass matrix relative error {err:e}");
    let g32 = ur5_dyn_generated::ur5::gravity(&qf).map(f64::from);
    assert!(relative_error(&g32, &ur5_dyn_generated::ur5::gravity(&q)) < 1e-5);
}

#[test]
fn branch_free_sin_cos_is_accurate_to_a_few_ulp() {
    let mut rng = TestRng::new(11);
    let mut worst = 0.0f64;
    for i in 0..200_000 {
        let x = if i < 1000 {
            (i as f64 - 500.0) * std::f64::consts::FRAC_PI_4
        } else {
            rng.uniform(-100.0, 100.0)
        };
        let (s, c) = tests::sin_cos_f64(x);
        worst = worst.max((s - x.sin()).abs()).max((c - x.cos()).abs());
    }
    assert!(worst <= 4.0 * f64::EPSILON, "max |error| {worst:e}");
    let (s, c) = tests::sin_cos_f64(f64::NAN);
    assert!(s.is_nan() && c.is_nan(), "NaN propagates");
}

/// `solve_mass_matrix` folds the entries of M that the robot's structure fixes (its constants and
/// repeated entries), so for the M that `mass_matrix_and_bias` returns it must be, bit for bit, the
/// full tip-first solve that reads all of them (`codegen::solve::solve_spd` in f64); and,
/// independently of both, x must solve M x = b: q̈ = M⁻¹(τ − h) is the generated forward dynamics
/// at τ (1e-12 relative, as forward dynamics against the reference above).
#[test]
fn the_structured_mass_matrix_solve_is_the_full_solve_bit_for_bit() {
    for r in ROBOTS {
        let mut rng = TestRng::new(0x501E + r.file.len() as u64);
        let mut worst = 0.0f64;
        for _ in 0..STATES {
            let q = rng.vector(20.0);
            let qd = rng.vector(2.0);
            let tau = rng.vector(50.0);
            let (m, h) = (r.mass_matrix_and_bias)(&q, &qd);
            let b: V6 = std::array::from_fn(|i| tau[i] - h[i]);
            let folded = (r.solve_mass_matrix)(&m, &b);
            let full = codegen::solve::solve_spd((), &m, &b);
            assert_eq!(
                folded.map(f64::to_bits),
                full.map(f64::to_bits),
                "{}: q = {q:?}",
                r.file
            );
            worst = worst.max(relative_error(
                &folded,
                &(r.forward_dynamics)(&q, &qd, &tau),
            ));
        }
        eprintln!(
            "{}: solve_mass_matrix vs forward dynamics {worst:.1e}",
            r.file
        );
        assert!(worst <= TOL, "{}: {worst:e} relative", r.file);
    }
}
