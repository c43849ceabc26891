//! One-step properties of every law with the exact generated UR5 model: signs, docs/controllers.md's §7
//! identities, finiteness at e = ė = 0 (±0.0), signals and determinism.

mod common;

use common::{Q_FINAL, Q_INITIAL, Rng, configs};
use controllers::{
    Controller, ControllerConfig, Fgstsm, FgstsmGains, JointState, Law, Ntsm, NtsmGains, Reference,
    Regularization, Smc, SmcGains, Switching,
};
use ur5_dyn_generated::GeneratedRobot;
use ur5_dyn_generated::ur5::{bias, forward_dynamics, mass_matrix_and_bias};

fn mid_reference() -> [f64; 6] {
    std::array::from_fn(|i| 0.5 * (Q_INITIAL[i] + Q_FINAL[i]))
}

#[test]
fn positive_error_produces_torque_that_reduces_it_on_every_joint() {
    for config in configs() {
        for q_d in [Q_INITIAL, mid_reference(), Q_FINAL] {
            for j in 0..6 {
                for sign in [1.0, -1.0] {
                    // Position error e_j = q_d,j − q_j = sign·0.02 rad, everything else exact.
                    let mut state = JointState {
                        q: q_d,
                        qd: [0.0; 6],
                    };
                    state.q[j] -= sign * 0.02;
                    let r = Reference {
                        q: q_d,
                        qd: [0.0; 6],
                        qdd: [0.0; 6],
                    };
                    let mut c = config.build(GeneratedRobot::Ur5).unwrap();
                    let tau = c.torque(0.0, &state, &r);
                    let h = bias(&state.q, &state.qd);
                    let qdd = forward_dynamics(&state.q, &state.qd, &tau);
                    let name = format!("{} joint {} sign {sign}", c.name(), j + 1);
                    // q̈_j has the sign of e_j, so q_j moves towards q_d,j; τ_j − ĥ_j = M_jj v_j too.
                    assert!(qdd[j] * sign > 0.0, "{name}: q̈ = {qdd:?}");
                    assert!(
                        (tau[j] - h[j]) * sign > 0.0,
                        "{name}: τ − ĥ = {}",
                        tau[j] - h[j]
                    );
                    // The exact model decouples: the other joints are not accelerated.
                    for i in (0..6).filter(|&i| i != j) {
                        assert!(
                            qdd[i].abs() <= 1e-9 * qdd[j].abs().max(1.0),
                            "{name}: q̈_{} = {}",
                            i + 1,
                            qdd[i]
                        );
                    }
                    // Same for a velocity error ė_j = sign·0.05 rad/s at e = 0.
                    let mut state = JointState {
                        q: q_d,
                        qd: [0.0; 6],
                    };
                    state.qd[j] -= sign * 0.05;
                    c.reset();
                    let tau = c.torque(0.0, &state, &r);
                    let qdd = forward_dynamics(&state.q, &state.qd, &tau);
                    assert!(qdd[j] * sign > 0.0, "{name} (velocity): q̈ = {qdd:?}");
                }
            }
        }
    }
}

/// Random (q, q̇, q_d, q̇_d, q̈_d) around the study's workspace with |ė_i| ≥ 0.01 rad/s.
fn random_case(rng: &mut Rng) -> (JointState, Reference) {
    let q = std::array::from_fn(|i| Q_INITIAL[i] + rng.uniform(-1.0, 1.0));
    let qd = rng.vector(-1.0, 1.0);
    let r = Reference {
        q: std::array::from_fn(|i| q[i] + rng.uniform(-0.1, 0.1)),
        qd: std::array::from_fn(|i| {
            let ed = rng.uniform(0.01, 0.5)
                * if rng.uniform(0.0, 1.0) < 0.5 {
                    -1.0
                } else {
                    1.0
                };
            qd[i] + ed
        }),
        qdd: rng.vector(-2.0, 2.0),
    };
    (JointState { q, qd }, r)
}

#[test]
fn equivalent_control_keeps_the_state_on_its_surface() {
    // docs/controllers.md §7: exact model, K1 = K2 = 0, δ = 0 ⇒ ṡ = ė + ψ⊙ë = 0 (NTSM), ṡ = ë + Λė = 0 (SMC).
    let ntsm_gains = NtsmGains {
        k1: [0.0; 6],
        k2: [0.0; 6],
        ..NtsmGains::paper()
    };
    let mut ntsm = Ntsm::new(GeneratedRobot::Ur5, ntsm_gains).unwrap();
    let fg_gains = FgstsmGains {
        k1_min: [0.0; 6],
        k1_max: [0.0; 6],
        k2: [0.0; 6],
        ..FgstsmGains::paper()
    };
    let mut fg = Fgstsm::new(GeneratedRobot::Ur5, fg_gains).unwrap();
    let smc_gains = SmcGains {
        k1: [0.0; 6],
        k2: [0.0; 6],
        ..SmcGains::paper()
    };
    let mut smc = Smc::new(GeneratedRobot::Ur5, smc_gains.clone()).unwrap();
    let mut rng = Rng::new(2024);
    for _ in 0..200 {
        let (state, r) = random_case(&mut rng);
        let ed: [f64; 6] = std::array::from_fn(|i| r.qd[i] - state.qd[i]);
        let psi = ntsm.psi(&ed);
        for c in [&mut ntsm as &mut dyn Controller, &mut fg] {
            let tau = c.torque(0.0, &state, &r);
            let qdd = forward_dynamics(&state.q, &state.qd, &tau);
            for i in 0..6 {
                let s_dot = ed[i] + psi[i] * (r.qdd[i] - qdd[i]);
                assert!(s_dot.abs() < 1e-9, "{}: ṡ_{} = {s_dot}", c.name(), i + 1);
            }
        }
        let tau = smc.torque(0.0, &state, &r);
        let qdd = forward_dynamics(&state.q, &state.qd, &tau);
        for i in 0..6 {
            let s_dot = (r.qdd[i] - qdd[i]) + smc_gains.lambda[i] * ed[i];
            assert!(s_dot.abs() < 1e-9, "smc: ṡ_{} = {s_dot}", i + 1);
        }
    }
}

#[test]
fn reaching_law_signs_match_the_docs() {
    // docs/controllers.md §7: exact model, K2 = 0, Sgn ⇒ s_i ṡ_i = −ψ_i k1_i |s_i| (NTSM), −k1_i |s_i| (SMC).
    let ntsm_gains = NtsmGains {
        k2: [0.0; 6],
        switching: Switching::Sgn,
        ..NtsmGains::paper()
    };
    let mut ntsm = Ntsm::new(GeneratedRobot::Ur5, ntsm_gains.clone()).unwrap();
    let smc_gains = SmcGains {
        k2: [0.0; 6],
        switching: Switching::Sgn,
        ..SmcGains::paper()
    };
    let mut smc = Smc::new(GeneratedRobot::Ur5, smc_gains.clone()).unwrap();
    let mut rng = Rng::new(99);
    for _ in 0..200 {
        let (state, r) = random_case(&mut rng);
        let ed: [f64; 6] = std::array::from_fn(|i| r.qd[i] - state.qd[i]);
        let psi = ntsm.psi(&ed);
        let tau = ntsm.torque(0.0, &state, &r);
        let s = ntsm.signals().s;
        let qdd = forward_dynamics(&state.q, &state.qd, &tau);
        for i in 0..6 {
            let s_dot = ed[i] + psi[i] * (r.qdd[i] - qdd[i]);
            let expected = -psi[i] * ntsm_gains.k1[i] * s[i].abs();
            assert!(
                s[i] * s_dot < 0.0,
                "NTSM joint {}: s·ṡ = {}",
                i + 1,
                s[i] * s_dot
            );
            assert!(
                (s[i] * s_dot - expected).abs() < 1e-9 * (1.0 + expected.abs()),
                "NTSM joint {}",
                i + 1
            );
        }
        let tau = smc.torque(0.0, &state, &r);
        let s = smc.signals().s;
        let qdd = forward_dynamics(&state.q, &state.qd, &tau);
        for i in 0..6 {
            let s_dot = (r.qdd[i] - qdd[i]) + smc_gains.lambda[i] * ed[i];
            let expected = -smc_gains.k1[i] * s[i].abs();
            assert!(
                s[i] * s_dot < 0.0
                    && (s[i] * s_dot - expected).abs() < 1e-9 * (1.0 + expected.abs())
            );
        }
    }
}

#[test]
fn terminal_laws_are_finite_at_zero_error_including_signed_zeros() {
    let zero_combinations = [(0.0, 0.0), (-0.0, 0.0), (0.0, -0.0), (-0.0, -0.0)];
    let laws: Vec<ControllerConfig> = configs()
        .into_iter()
        .filter(|c| matches!(c.law(), Law::Ntsm | Law::Fgstsm))
        .collect();
    for config in &laws {
        for q_d in [Q_INITIAL, Q_FINAL] {
            for &(zq, zv) in &zero_combinations {
                // e = q_d − q and ė = q̇_d − q̇ are exactly ±0 (−0.0 − 0.0 = −0.0 where q_d = 0).
                let r = Reference {
                    q: q_d.map(|x| if x == 0.0 { zq } else { x }),
                    qd: [zv; 6],
                    qdd: [0.3; 6],
                };
                let state = JointState {
                    q: q_d,
                    qd: [0.0; 6],
                };
                let mut c = config.build(GeneratedRobot::Ur5).unwrap();
                let tau = c.torque(0.0, &state, &r);
                // v = q̈_d exactly, so τ = M̂ q̈_d + ĥ.
                let (m, h) = mass_matrix_and_bias(&state.q, &state.qd);
                for i in 0..6 {
                    let expected: f64 = h[i] + (0..6).map(|j| m[i][j] * 0.3).sum::<f64>();
                    assert!(
                        tau[i].is_finite() && (tau[i] - expected).abs() < 1e-9,
                        "{}: τ = {tau:?}",
                        c.name()
                    );
                    assert_eq!(c.signals().s[i], 0.0);
                    assert_eq!(c.signals().tau_switching[i], 0.0);
                }
            }
            // e = 0 with a tiny ė, and ė = 0 with a tiny e: finite, no NaN from 0^negative.
            for (de, ded) in [
                (0.0, 1e-300),
                (0.0, -5e-324),
                (1e-300, 0.0),
                (-1e-12, 0.0),
                (1e-8, -1e-8),
            ] {
                let r = Reference {
                    q: q_d,
                    qd: [0.0; 6],
                    qdd: [0.0; 6],
                };
                let state = JointState {
                    q: q_d.map(|x| x - de),
                    qd: [-ded; 6],
                };
                let mut c = config.build(GeneratedRobot::Ur5).unwrap();
                let tau = c.torque(0.0, &state, &r);
                let sig = c.signals();
                let all = tau
                    .iter()
                    .chain(&sig.s)
                    .chain(&sig.s_dot)
                    .chain(&sig.k1)
                    .chain(&sig.tau_equivalent);
                assert!(
                    all.copied().all(f64::is_finite),
                    "{}: {tau:?} {sig:?}",
                    c.name()
                );
            }
        }
    }
}

/// `sw(s; φ)` written out from the definitions (std `tanh`, `powf`), not through `Switching::eval`.
fn switching_by_hand(sw: Switching, s: f64, phi: f64) -> f64 {
    let sign = if s > 0.0 {
        1.0
    } else if s < 0.0 {
        -1.0
    } else {
        0.0
    };
    match sw {
        Switching::Sgn => sign,
        Switching::Sat => (s / phi).clamp(-1.0, 1.0),
        Switching::Tanh => (s / phi).tanh(),
        Switching::Pow(rho) => (s / phi).abs().powf(rho) * sign,
    }
}

/// The regularisation threshold ε_i of docs/controllers.md §2 numerics 4, from its definition.
fn epsilon_by_hand(reg: &Regularization, beta: f64, gamma: f64, t: f64, i: usize) -> f64 {
    match reg {
        Regularization::Off => 0.0,
        Regularization::Auto => (2.0 * t / (beta * gamma)).powf(1.0 / (gamma - 1.0)),
        Regularization::Epsilon(eps) => eps[i],
    }
}

/// `(τ_eq, τ_sw)` of one step computed by hand from the laws' formulas with M̂ and ĥ of the
/// numeric recursive model of the same robot file (an independent path from the generated
/// code the controllers use): τ_eq = M̂ v_eq + ĥ, τ_sw = M̂ v_sw, with
/// * CT: v_eq = q̈_d, v_sw = Kd ė + Kp e;
/// * SMC: s = ė + Λe, v_eq = q̈_d + Λė, v_sw = K1 sw(s) + K2 s;
/// * NTSM/FGSTSM: s = e + β|ė|^γ sgn ė, v_eq = q̈_d + (βγ)⁻¹ sig_ε(ė, 2−γ) (ė ε^{1−γ} inside
///   |ė| < ε), v_sw = K1 sw(s) + K2 s, with FGSTSM's K1 the scheduled `k1` it reports.
fn torque_by_hand(
    config: &ControllerConfig,
    model: &codegen::NumericModel,
    state: &JointState,
    r: &Reference,
    k1_scheduled: &[f64; 6],
) -> ([f64; 6], [f64; 6]) {
    let mut v_eq = [0.0; 6];
    let mut v_sw = [0.0; 6];
    let signed_power = |x: f64, a: f64| {
        if x == 0.0 {
            0.0
        } else {
            x.abs().powf(a) * x.signum()
        }
    };
    for i in 0..6 {
        let (e, ed) = (r.q[i] - state.q[i], r.qd[i] - state.qd[i]);
        let terminal = |beta: &[f64; 6],
                        gamma: &[f64; 6],
                        reg: &Regularization,
                        t: f64,
                        k1: f64,
                        k2: f64,
                        sw: Switching,
                        phi: f64| {
            let (b, g) = (beta[i], gamma[i]);
            let s = e + b * signed_power(ed, g);
            let eps = epsilon_by_hand(reg, b, g, t, i);
            let sig_eps = if ed.abs() < eps {
                ed * eps.powf(1.0 - g)
            } else {
                signed_power(ed, 2.0 - g)
            };
            (
                r.qdd[i] + sig_eps / (b * g),
                k1 * switching_by_hand(sw, s, phi) + k2 * s,
            )
        };
        (v_eq[i], v_sw[i]) = match config {
            ControllerConfig::ZeroTorque(_) | ControllerConfig::GravityCompensation(_) => {
                unreachable!("tracking laws only")
            }
            ControllerConfig::ComputedTorque(g) => (r.qdd[i], g.kd[i] * ed + g.kp[i] * e),
            ControllerConfig::Smc(g) => {
                let s = ed + g.lambda[i] * e;
                (
                    r.qdd[i] + g.lambda[i] * ed,
                    g.k1[i] * switching_by_hand(g.switching, s, g.phi[i]) + g.k2[i] * s,
                )
            }
            ControllerConfig::Ntsm(g) => terminal(
                &g.beta,
                &g.gamma,
                &g.regularization,
                g.sample_period,
                g.k1[i],
                g.k2[i],
                g.switching,
                g.phi[i],
            ),
            ControllerConfig::Fgstsm(g) => terminal(
                &g.beta,
                &g.gamma,
                &g.regularization,
                g.sample_period,
                k1_scheduled[i],
                g.k2[i],
                g.switching,
                g.phi[i],
            ),
        };
    }
    let (m, h) = model.mass_matrix_and_bias(&state.q, &state.qd);
    let times = |v: &[f64; 6]| -> [f64; 6] {
        std::array::from_fn(|i| (0..6).map(|j| m[i][j] * v[j]).sum())
    };
    let (mv_eq, mv_sw) = (times(&v_eq), times(&v_sw));
    (std::array::from_fn(|i| mv_eq[i] + h[i]), mv_sw)
}

/// Like `random_case`, but |ė_i| log-uniform in [1e-7, 3e-3] rad/s: across the auto ε of the
/// tuned presets (1.3e-6 to 2.6e-3 rad/s), so both branches of sig_ε are taken.
fn small_velocity_error_case(rng: &mut Rng) -> (JointState, Reference) {
    let (state, mut r) = random_case(rng);
    for i in 0..6 {
        let magnitude = 10f64.powf(rng.uniform(-7.0, (3e-3f64).log10()));
        let sign = if rng.uniform(0.0, 1.0) < 0.5 {
            -1.0
        } else {
            1.0
        };
        r.qd[i] = state.qd[i] + sign * magnitude;
    }
    (state, r)
}

#[test]
fn signals_describe_the_step() {
    let robot =
        codegen::Robot::from_toml_str(ur5_dyn_generated::ur5::ROBOT_TOML, "ur5.toml").unwrap();
    let numeric = codegen::NumericModel::new(&robot);
    let mut rng = Rng::new(5);
    let mut inside_band = 0;
    for config in configs() {
        let mut c = config.build(GeneratedRobot::Ur5).unwrap();
        for k in 0..40 {
            let (state, r) = if k % 2 == 0 {
                random_case(&mut rng)
            } else {
                small_velocity_error_case(&mut rng)
            };
            let tau = c.torque(k as f64 * 1e-3, &state, &r);
            let sig = *c.signals();
            let (tau_eq, tau_sw) = torque_by_hand(&config, &numeric, &state, &r, &sig.k1);
            for i in 0..6 {
                let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * (1.0 + a.abs().max(b.abs()));
                assert!(
                    close(tau[i], tau_eq[i] + tau_sw[i])
                        && close(sig.tau_equivalent[i], tau_eq[i])
                        && close(sig.tau_switching[i], tau_sw[i]),
                    "{} joint {}: τ = {} (eq {}, sw {}) vs by hand {} (eq {}, sw {})",
                    c.name(),
                    i + 1,
                    tau[i],
                    sig.tau_equivalent[i],
                    sig.tau_switching[i],
                    tau_eq[i] + tau_sw[i],
                    tau_eq[i],
                    tau_sw[i]
                );
                let (e, ed) = (r.q[i] - state.q[i], r.qd[i] - state.qd[i]);
                match &config {
                    ControllerConfig::ZeroTorque(_) | ControllerConfig::GravityCompensation(_) => {
                        unreachable!("tracking laws only")
                    }
                    ControllerConfig::ComputedTorque(_) => assert_eq!(sig.s[i], 0.0),
                    ControllerConfig::Smc(g) => {
                        assert_eq!(sig.s[i], ed + g.lambda[i] * e);
                        assert_eq!(sig.k1[i], g.k1[i]);
                    }
                    ControllerConfig::Ntsm(g) => {
                        let s = e + g.beta[i] * controllers::sig(ed, g.gamma[i]);
                        assert!((sig.s[i] - s).abs() < 1e-12 * (1.0 + s.abs()));
                        assert_eq!(sig.k1[i], g.k1[i]);
                        let eps =
                            epsilon_by_hand(&g.regularization, g.beta[i], g.gamma[i], 1e-3, i);
                        inside_band += usize::from(ed.abs() < eps);
                    }
                    ControllerConfig::Fgstsm(g) => {
                        let s = e + g.beta[i] * controllers::sig(ed, g.gamma[i]);
                        assert!((sig.s[i] - s).abs() < 1e-12 * (1.0 + s.abs()));
                        assert!(sig.k1[i] >= g.k1_min[i] && sig.k1[i] <= g.k1_max[i]);
                        if k == 0 {
                            assert_eq!(sig.s_dot[i], 0.0, "filter starts at ṡ = 0");
                        }
                    }
                }
            }
        }
    }
    // The regularised branch of the NTSM equivalent term was exercised.
    assert!(inside_band > 20, "{inside_band}");
}

#[test]
fn steps_are_deterministic_and_reset_clears_state() {
    let mut rng = Rng::new(11);
    let cases: Vec<_> = (0..100).map(|_| random_case(&mut rng)).collect();
    for config in configs() {
        let mut c = config.build(GeneratedRobot::Ur5).unwrap();
        let run = |c: &mut Box<dyn Controller + Send>| -> Vec<([f64; 6], controllers::ControllerSignals)> {
            cases.iter().enumerate().map(|(k, (s, r))| (c.torque(k as f64 * 1e-3, s, r), *c.signals())).collect()
        };
        let first = run(&mut c);
        c.reset();
        let second = run(&mut c);
        assert_eq!(first, second, "{}", c.name());
        let mut fresh = config.build(GeneratedRobot::Ur5).unwrap();
        assert_eq!(first, run(&mut fresh), "{}", c.name());
    }
}

#[test]
fn regularization_makes_the_equivalent_term_lipschitz() {
    // docs/controllers.md §2 numerics 3–4: without ε the slope of (βγ)⁻¹sig(ė, 2−γ) is unbounded at ė = 0;
    // with ε = auto it is exactly 1/(2T) there.
    let reference = Reference {
        q: Q_INITIAL,
        ..Reference::default()
    };
    let accel = |reg: Regularization, ed: f64| {
        let gains = NtsmGains {
            k1: [0.0; 6],
            k2: [0.0; 6],
            regularization: reg,
            ..NtsmGains::paper()
        };
        let mut c = Ntsm::new(GeneratedRobot::Ur5, gains).unwrap();
        let state = JointState {
            q: Q_INITIAL,
            qd: [-ed; 6],
        };
        let tau = c.torque(0.0, &state, &reference);
        (
            c.signals().tau_equivalent,
            tau,
            forward_dynamics(&state.q, &state.qd, &tau),
        )
    };
    let h = 1e-9; // below every auto ε (the smallest is 1.3e-6 rad/s)
    let (_, _, off) = accel(Regularization::Off, h);
    let (_, _, auto) = accel(Regularization::Auto, h);
    let (_, _, rest) = accel(Regularization::Auto, 0.0);
    let (_, _, rest_off) = accel(Regularization::Off, 0.0);
    for i in 0..6 {
        let slope_auto = (auto[i] - rest[i]) / h;
        let slope_off = (off[i] - rest_off[i]) / h;
        assert!(
            (slope_auto * 1e-3 - 0.5).abs() < 1e-3,
            "joint {}: slope·T = {}",
            i + 1,
            slope_auto * 1e-3
        );
        assert!(
            slope_off * 1e-3 > 5.0,
            "joint {}: bare slope·T = {}",
            i + 1,
            slope_off * 1e-3
        );
    }
}
