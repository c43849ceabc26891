//! Checks of the generated dynamics against formulations that share no code with Newton–Euler:
//! the Jacobian mass matrix, the potential-energy gradient, Ṁ = C + Cᵀ, C(q, 0) = 0, energy
//! conservation of free motion, and forward/inverse dynamics consistency. The kinematics here
//! are written independently with nalgebra homogeneous transforms.

use nalgebra::{Matrix3, Matrix4, Matrix6, Vector3, Vector6};
use tests::{GeneratedRobot, ROBOTS, TestRng, V6, relative_error};

/// Standard-DH link transforms, COM positions, joint axes and link rotations in the base frame.
struct Frames {
    /// Origin and z axis of frame i−1 (joint i's axis) for i = 1..6.
    joint_origin: [Vector3<f64>; 6],
    joint_axis: [Vector3<f64>; 6],
    /// COM of link i and rotation of frame i, base frame.
    com: [Vector3<f64>; 6],
    rot: [Matrix3<f64>; 6],
}

fn dh(theta: f64, d: f64, a: f64, alpha: f64) -> Matrix4<f64> {
    let (st, ct) = theta.sin_cos();
    let (sa, ca) = alpha.sin_cos();
    Matrix4::new(
        ct,
        -st * ca,
        st * sa,
        a * ct, //
        st,
        ct * ca,
        -ct * sa,
        a * st, //
        0.0,
        sa,
        ca,
        d, //
        0.0,
        0.0,
        0.0,
        1.0,
    )
}

fn frames(robot: &codegen::Robot, q: &V6) -> Frames {
    let urdf = match robot.convention {
        codegen::DhConvention::Standard => false,
        codegen::DhConvention::Urdf => true,
        other => panic!("{}: no independent kinematics for {other:?}", robot.origin),
    };
    let mut t = Matrix4::identity();
    let mut joint_origin = [Vector3::zeros(); 6];
    let mut joint_axis = [Vector3::zeros(); 6];
    let mut com = [Vector3::zeros(); 6];
    let mut rot = [Matrix3::identity(); 6];
    for i in 0..6 {
        let j = &robot.joints[i];
        if urdf {
            // URDF form: T_i = C_i·Rz(q_i), the joint turning about z of its own frame
            let c = &j.origin;
            t *= Matrix4::new(
                c.rotation[0][0],
                c.rotation[0][1],
                c.rotation[0][2],
                c.translation[0],
                c.rotation[1][0],
                c.rotation[1][1],
                c.rotation[1][2],
                c.translation[1],
                c.rotation[2][0],
                c.rotation[2][1],
                c.rotation[2][2],
                c.translation[2],
                0.0,
                0.0,
                0.0,
                1.0,
            );
        }
        joint_origin[i] = t.fixed_view::<3, 1>(0, 3).into_owned();
        joint_axis[i] = t.fixed_view::<3, 1>(0, 2).into_owned();
        if urdf {
            t *= dh(q[i] + j.offset, 0.0, 0.0, 0.0);
        } else {
            t *= dh(q[i] + j.offset, j.d, j.a, j.alpha);
        }
        let c = robot.links[i].com;
        let p = t * nalgebra::Vector4::new(c[0], c[1], c[2], 1.0);
        com[i] = p.xyz();
        rot[i] = t.fixed_view::<3, 3>(0, 0).into_owned();
    }
    Frames {
        joint_origin,
        joint_axis,
        com,
        rot,
    }
}

/// M = Σ mᵢ Jᵥᵢᵀ Jᵥᵢ + Jωᵢᵀ Rᵢ Iᵢ Rᵢᵀ Jωᵢ + diag(armature).
fn jacobian_mass_matrix(robot: &codegen::Robot, q: &V6) -> Matrix6<f64> {
    let f = frames(robot, q);
    let mut m = Matrix6::zeros();
    for i in 0..6 {
        let mut jv = nalgebra::Matrix3x6::zeros();
        let mut jw = nalgebra::Matrix3x6::zeros();
        for j in 0..=i {
            let z = f.joint_axis[j];
            jv.set_column(j, &z.cross(&(f.com[i] - f.joint_origin[j])));
            jw.set_column(j, &z);
        }
        let inertia = Matrix3::from_fn(|r, c| robot.links[i].inertia[r][c]);
        let world_inertia = f.rot[i] * inertia * f.rot[i].transpose();
        m += robot.links[i].mass * jv.transpose() * jv + jw.transpose() * world_inertia * jw;
    }
    for i in 0..6 {
        m[(i, i)] += robot.joints[i].armature;
    }
    m
}

/// V(q) = −Σ mᵢ gᵀ p_cᵢ (J).
fn potential_energy(robot: &codegen::Robot, q: &V6) -> f64 {
    let f = frames(robot, q);
    let g = Vector3::from(robot.gravity);
    (0..6)
        .map(|i| -robot.links[i].mass * g.dot(&f.com[i]))
        .sum()
}

fn mat(m: &[[f64; 6]; 6]) -> Matrix6<f64> {
    Matrix6::from_fn(|i, j| m[i][j])
}

fn each_robot(mut check: impl FnMut(&GeneratedRobot, &codegen::Robot)) {
    for model in ROBOTS {
        let robot = model.robot();
        check(model, &robot);
    }
}

#[test]
fn mass_matrix_equals_the_jacobian_formula() {
    // Two algebraically different sums of the same terms: agreement to 1e-12 relative.
    each_robot(|model, robot| {
        let mut rng = TestRng::new(1);
        for _ in 0..300 {
            let q = rng.vector(3.2);
            let m = (model.mass_matrix)(&q);
            let j = jacobian_mass_matrix(robot, &q);
            let err = relative_error(m.as_flattened(), j.transpose().as_slice());
            assert!(
                err < 1e-12,
                "{}: M vs Jacobian formula: {err:e}",
                model.file
            );
        }
    });
}

#[test]
fn mass_matrix_is_symmetric_positive_definite() {
    each_robot(|model, _| {
        let mut rng = TestRng::new(2);
        for _ in 0..300 {
            let q = rng.vector(3.2);
            let m = mat(&(model.mass_matrix)(&q));
            assert_eq!(m, m.transpose(), "{}: M is exactly symmetric", model.file);
            let min = m.symmetric_eigenvalues().min();
            assert!(min > 0.0, "{}: smallest eigenvalue {min:e}", model.file);
            assert!(m.cholesky().is_some(), "{}", model.file);
        }
    });
}

#[test]
fn gravity_is_the_gradient_of_the_potential_energy() {
    // Central differences with h = 1e-6: truncation ~h²·|V'''| ≈ 1e-11, rounding ~ε|V|/h ≈ 1e-8 N·m.
    let h = 1e-6;
    each_robot(|model, robot| {
        let mut rng = TestRng::new(3);
        for _ in 0..100 {
            let q = rng.vector(3.2);
            let g = (model.gravity)(&q);
            let grad: V6 = std::array::from_fn(|i| {
                let mut qp = q;
                let mut qm = q;
                qp[i] += h;
                qm[i] -= h;
                (potential_energy(robot, &qp) - potential_energy(robot, &qm)) / (2.0 * h)
            });
            let scale = tests::norm_inf(&g).max(1.0);
            let err = tests::diff_inf(&g, &grad) / scale;
            assert!(err < 1e-7, "{}: g vs ∂V/∂q: {err:e}", model.file);
        }
    });
}

#[test]
fn coriolis_vanishes_at_zero_velocity() {
    each_robot(|model, _| {
        let mut rng = TestRng::new(4);
        for _ in 0..100 {
            let q = rng.vector(3.2);
            let c = (model.coriolis_matrix)(&q, &[0.0; 6]);
            assert!(
                c.as_flattened().iter().all(|&x| x == 0.0),
                "{}: C(q,0) ≠ 0",
                model.file
            );
            assert!(
                (model.coriolis)(&q, &[0.0; 6]).iter().all(|&x| x == 0.0),
                "{}",
                model.file
            );
        }
    });
}

#[test]
fn mass_matrix_derivative_is_c_plus_c_transpose() {
    // Ṁ by central differences along q̇ (h = 1e-6): agreement to 1e-7 relative to ‖Ṁ‖; then
    // Ṁ − 2C is skew-symmetric: xᵀ(Ṁ − 2C)x = 0.
    let h = 1e-6;
    each_robot(|model, _| {
        let mut rng = TestRng::new(5);
        for _ in 0..100 {
            let q = rng.vector(3.2);
            let qd = rng.vector(1.5);
            let qp: V6 = std::array::from_fn(|i| q[i] + h * qd[i]);
            let qm: V6 = std::array::from_fn(|i| q[i] - h * qd[i]);
            let mdot =
                (mat(&(model.mass_matrix)(&qp)) - mat(&(model.mass_matrix)(&qm))) / (2.0 * h);
            let c = mat(&(model.coriolis_matrix)(&q, &qd));
            let sum = c + c.transpose();
            let err = (mdot - sum).abs().max() / mdot.abs().max().max(1e-3);
            assert!(err < 1e-6, "{}: Ṁ vs C + Cᵀ: {err:e}", model.file);
            let n = mdot - 2.0 * c;
            let x = Vector6::from(rng.vector(1.0));
            let quad = (x.transpose() * n * x)[0];
            assert!(
                quad.abs() < 1e-6 * mdot.abs().max().max(1e-3),
                "{}: xᵀ(Ṁ−2C)x = {quad:e}",
                model.file
            );
        }
    });
}

#[test]
fn forward_dynamics_inverts_inverse_dynamics() {
    each_robot(|model, _| {
        let mut rng = TestRng::new(6);
        for _ in 0..300 {
            let q = rng.vector(3.2);
            let qd = rng.vector(2.0);
            let qdd = rng.vector(5.0);
            let tau = (model.inverse_dynamics)(&q, &qd, &qdd);
            let back = (model.forward_dynamics)(&q, &qd, &tau);
            let err = relative_error(&back, &qdd);
            assert!(err < 1e-10, "{}: FD(ID(q̈)) vs q̈: {err:e}", model.file);
        }
    });
}

fn energy(model: &GeneratedRobot, robot: &codegen::Robot, q: &V6, qd: &V6) -> (f64, f64) {
    let m = mat(&(model.mass_matrix)(q));
    let v = Vector6::from(*qd);
    (0.5 * (v.transpose() * m * v)[0], potential_energy(robot, q))
}

#[test]
fn free_motion_conserves_energy() {
    // τ = 0, no friction, RK4 with h = 0.2 ms for 5 s from a moving start. The drift of
    // E = T + V is bounded by 1e-8 of the largest kinetic energy reached (a datum-free scale).
    let model = ROBOTS
        .iter()
        .find(|g| g.file == "robots/ur5.toml")
        .expect("ur5 generated");
    let robot = model.robot();
    let h = 2e-4;
    let mut q: V6 = [0.3, -1.2, 0.8, -0.4, 1.1, 0.2];
    let mut qd: V6 = [0.5, -0.3, 0.8, 1.0, -0.6, 0.9];
    let zero = [0.0; 6];
    let f = |q: &V6, qd: &V6| (model.forward_dynamics)(q, qd, &zero);
    let (t0, v0) = energy(model, &robot, &q, &qd);
    let e0 = t0 + v0;
    let mut max_kinetic = t0;
    let mut max_drift = 0.0f64;
    for _ in 0..(5.0 / h) as usize {
        let k1v = f(&q, &qd);
        let k1q = qd;
        let q2: V6 = std::array::from_fn(|i| q[i] + 0.5 * h * k1q[i]);
        let qd2: V6 = std::array::from_fn(|i| qd[i] + 0.5 * h * k1v[i]);
        let k2v = f(&q2, &qd2);
        let k2q = qd2;
        let q3: V6 = std::array::from_fn(|i| q[i] + 0.5 * h * k2q[i]);
        let qd3: V6 = std::array::from_fn(|i| qd[i] + 0.5 * h * k2v[i]);
        let k3v = f(&q3, &qd3);
        let k3q = qd3;
        let q4: V6 = std::array::from_fn(|i| q[i] + h * k3q[i]);
        let qd4: V6 = std::array::from_fn(|i| qd[i] + h * k3v[i]);
        let k4v = f(&q4, &qd4);
        let k4q = qd4;
        for i in 0..6 {
            q[i] += h / 6.0 * (k1q[i] + 2.0 * k2q[i] + 2.0 * k3q[i] + k4q[i]);
            qd[i] += h / 6.0 * (k1v[i] + 2.0 * k2v[i] + 2.0 * k3v[i] + k4v[i]);
        }
        let (t, v) = energy(model, &robot, &q, &qd);
        max_kinetic = max_kinetic.max(t);
        max_drift = max_drift.max((t + v - e0).abs());
    }
    assert!(
        max_kinetic > 1.0,
        "the arm really moved (max T = {max_kinetic} J)"
    );
    let rel = max_drift / max_kinetic;
    eprintln!("energy drift {max_drift:e} J, max kinetic energy {max_kinetic:.3} J, ratio {rel:e}");
    assert!(
        rel < 1e-8,
        "energy drift {max_drift:e} J = {rel:e} of max kinetic energy {max_kinetic:.3} J"
    );
}

#[test]
fn paper_model_reproduces_the_study_gravity_torque() {
    let g = ur5_dyn_generated::paper::gravity(&[0.0f64; 6]);
    let expect = [0.0, -51.4896, -14.6133, 0.0, 0.0, 0.0];
    for i in 0..6 {
        assert!(
            (g[i] - expect[i]).abs() < 5e-4,
            "joint {}: {} vs {}",
            i + 1,
            g[i],
            expect[i]
        );
    }
}

#[test]
fn ur5_gravity_at_zero_matches_the_design_note_sanity_value() {
    // docs/controllers.md §7: g(0) ≈ (0, −53.8, −15.6, 0, 0, 0) N·m with UR's DH and masses, z up.
    let g = ur5_dyn_generated::ur5::gravity(&[0.0f64; 6]);
    assert!(g[0].abs() < 1e-12 && g[3].abs() < 1e-12 && g[4].abs() < 1e-12 && g[5].abs() < 1e-12);
    assert!((g[1] + 53.80).abs() < 0.01, "g2(0) = {}", g[1]);
    assert!((g[2] + 15.64).abs() < 0.01, "g3(0) = {}", g[2]);
}
