//! The potential energy against physics it does not share code with: its gradient is the gravity
//! torque of the recursive Newton–Euler reference (central differences), and along a zero-torque,
//! frictionless fall the mechanical energy ½q̇ᵀMq̇ + V stays constant.

use codegen::energy::potential_energy_at;
use codegen::{Model, NumericModel, Robot};

fn robot(file: &str) -> Robot {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("..")
        .join(file);
    Robot::from_file(&path).unwrap_or_else(|e| panic!("{e}"))
}

/// A small deterministic generator (SplitMix64) for states in [−π, π].
fn states(n: usize) -> Vec<[f64; 6]> {
    let mut x: u64 = 7;
    let mut next = move || {
        x = x.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = x;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    };
    (0..n)
        .map(|_| std::array::from_fn(|_| std::f64::consts::PI * (2.0 * next() - 1.0)))
        .collect()
}

#[test]
fn the_gradient_of_the_potential_energy_is_the_gravity_torque() {
    for file in [
        "robots/ur5.toml",
        "robots/ur10e.toml",
        "robots/ur5-paper.toml",
        "robots/ur5.urdf",
        "codegen/tests/data/ur5-turned-axes.urdf",
    ] {
        let robot = robot(file);
        let model = Model::new(&robot);
        let numeric = NumericModel::new(&robot);
        let mut worst = 0.0f64;
        for q in states(200) {
            let g = numeric.gravity(&q);
            let scale = g.iter().fold(1.0f64, |m, v| m.max(v.abs()));
            for j in 0..6 {
                // fourth-order central difference, step 1e-3 rad: truncation ~h⁴·V⁽⁵⁾ ≈ 1e-11
                let h = 1e-3;
                let at = |d: f64| {
                    let mut p = q;
                    p[j] += d;
                    potential_energy_at(&model, &p)
                };
                let dv = (8.0 * (at(h) - at(-h)) - (at(2.0 * h) - at(-2.0 * h))) / (12.0 * h);
                worst = worst.max((dv - g[j]).abs() / scale);
            }
        }
        eprintln!("{file}: worst |∂V/∂q − g| / max|g| = {worst:e}");
        assert!(worst < 1e-9, "{file}: {worst:e}");
    }
}

#[test]
fn the_urdf_and_the_dh_description_of_one_arm_have_one_potential_energy() {
    let dh = Model::new(&robot("robots/ur5.toml"));
    for file in ["robots/ur5.urdf", "codegen/tests/data/ur5-turned-axes.urdf"] {
        let urdf = Model::new(&robot(file));
        let mut worst = 0.0f64;
        for q in states(200) {
            let (a, b) = (potential_energy_at(&urdf, &q), potential_energy_at(&dh, &q));
            worst = worst.max((a - b).abs());
        }
        eprintln!("{file}: worst |V_urdf − V_dh| = {worst:e} J");
        assert!(worst < 1e-12 * 200.0, "{file}: {worst:e} J");
    }
}

#[test]
fn a_frictionless_arm_falling_under_zero_torque_conserves_its_energy() {
    let robot = robot("robots/ur5.toml");
    let model = Model::new(&robot);
    let numeric = NumericModel::new(&robot);
    let energy = |q: &[f64; 6], qd: &[f64; 6]| {
        let m = numeric.mass_matrix(q);
        let kinetic: f64 = (0..6)
            .map(|i| (0..6).map(|j| 0.5 * qd[i] * m[i][j] * qd[j]).sum::<f64>())
            .sum();
        kinetic + potential_energy_at(&model, q)
    };
    // RK4 at 0.1 ms from the stretched arm (q = 0), 1 s of fall
    let (mut q, mut qd) = ([0.0; 6], [0.0; 6]);
    let e0 = energy(&q, &qd);
    let f = |q: &[f64; 6], qd: &[f64; 6]| numeric.forward_dynamics(q, qd, &[0.0; 6]);
    let dt = 1e-4;
    let mut worst = 0.0f64;
    let mut fastest = 0.0f64;
    for _ in 0..10_000 {
        let step = |a: &[f64; 6], b: &[f64; 6], k: f64| -> [f64; 6] {
            std::array::from_fn(|i| a[i] + k * b[i])
        };
        let k1v = f(&q, &qd);
        let k1q = qd;
        let (q2, qd2) = (step(&q, &k1q, 0.5 * dt), step(&qd, &k1v, 0.5 * dt));
        let k2v = f(&q2, &qd2);
        let k2q = qd2;
        let (q3, qd3) = (step(&q, &k2q, 0.5 * dt), step(&qd, &k2v, 0.5 * dt));
        let k3v = f(&q3, &qd3);
        let k3q = qd3;
        let (q4, qd4) = (step(&q, &k3q, dt), step(&qd, &k3v, dt));
        let k4v = f(&q4, &qd4);
        let k4q = qd4;
        for i in 0..6 {
            q[i] += dt / 6.0 * (k1q[i] + 2.0 * k2q[i] + 2.0 * k3q[i] + k4q[i]);
            qd[i] += dt / 6.0 * (k1v[i] + 2.0 * k2v[i] + 2.0 * k3v[i] + k4v[i]);
        }
        worst = worst.max((energy(&q, &qd) - e0).abs());
        fastest = fastest.max(qd.iter().fold(0.0f64, |m, v| m.max(v.abs())));
    }
    eprintln!("fall: fastest joint {fastest:.2} rad/s, worst |E − E0| = {worst:e} J");
    // the arm really falls (tens of joules change hands between V and T)
    assert!(fastest > 1.0, "{fastest}");
    assert!(worst < 1e-6, "{worst:e} J");
}
