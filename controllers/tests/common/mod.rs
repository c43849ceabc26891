//! Shared test fixtures: a coupled toy arm (test double for `Dynamics`) and a deterministic PRNG.
#![allow(dead_code)] // each test binary uses a different subset

use controllers::{
    ControllerConfig, DOF, Dynamics, FgstsmGains, Law, NtsmGains, Preset, SmcGains, Switching,
    spd_inverse,
};

/// A coupled 6-joint test double: `M(q)_ij = (1 + 0.2i)δ_ij + 0.1 cos(q_i − q_j)(1 − δ_ij)`
/// (diagonally dominant, hence SPD) and `h(q, q̇) = 9.81·sin(q) + 0.05·q̇⊙|q̇|`.
#[derive(Clone, Copy, Debug, Default)]
pub struct ToyArm;

impl Dynamics for ToyArm {
    fn mass_matrix_and_bias(
        &self,
        q: &[f64; DOF],
        qd: &[f64; DOF],
    ) -> ([[f64; DOF]; DOF], [f64; DOF]) {
        let m = std::array::from_fn(|i| {
            std::array::from_fn(|j| {
                if i == j {
                    1.0 + 0.2 * i as f64
                } else {
                    0.1 * (q[i] - q[j]).cos()
                }
            })
        });
        let h = std::array::from_fn(|i| 9.81 * q[i].sin() + 0.05 * qd[i] * qd[i].abs());
        (m, h)
    }
}

/// Plant acceleration `q̈ = M⁻¹(τ − h)` of any model.
pub fn forward_dynamics<D: Dynamics>(
    model: &D,
    q: &[f64; DOF],
    qd: &[f64; DOF],
    tau: &[f64; DOF],
) -> [f64; DOF] {
    let (m, h) = model.mass_matrix_and_bias(q, qd);
    let inv = spd_inverse(&m).expect("test model is SPD");
    std::array::from_fn(|i| (0..DOF).map(|j| inv[i][j] * (tau[j] - h[j])).sum())
}

/// xorshift64* — deterministic pseudo-random numbers for property tests.
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Rng(seed.max(1))
    }
    /// Uniform in [lo, hi).
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let u = (self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 / (1u64 << 53) as f64;
        lo + (hi - lo) * u
    }
    pub fn vector(&mut self, lo: f64, hi: f64) -> [f64; DOF] {
        std::array::from_fn(|_| self.uniform(lo, hi))
    }
}

/// The study's joint positions (rad): start q_i and goal q_f (docs/controllers.md §4).
pub const Q_INITIAL: [f64; DOF] = [
    std::f64::consts::FRAC_PI_6,
    -std::f64::consts::FRAC_PI_6,
    0.0,
    std::f64::consts::FRAC_PI_4,
    std::f64::consts::FRAC_PI_8,
    0.0,
];
pub const Q_FINAL: [f64; DOF] = [
    std::f64::consts::PI,
    -std::f64::consts::FRAC_PI_2,
    -std::f64::consts::FRAC_PI_4,
    0.0,
    std::f64::consts::FRAC_PI_4,
    0.0,
];
/// Duration of the quintic move and of a run (s).
pub const T_MOVE: f64 = 5.0;
pub const T_END: f64 = 8.0;
/// Controller sample period (s): 1 kHz.
pub const T_SAMPLE: f64 = 1e-3;
/// N1 initial offset q(0) − q_i (rad).
pub const N1_OFFSET: [f64; DOF] = [0.05, -0.05, 0.05, -0.05, 0.05, -0.05];

/// Quintic from q_i to q_f over T_MOVE (zero velocity and acceleration at both ends), then hold.
pub fn quintic(t: f64) -> controllers::Reference {
    let tc = t.clamp(0.0, T_MOVE);
    let sigma = tc / T_MOVE;
    let p = sigma * sigma * sigma * (10.0 - 15.0 * sigma + 6.0 * sigma * sigma);
    let (dp, ddp) = if t >= T_MOVE || t <= 0.0 {
        (0.0, 0.0)
    } else {
        (
            30.0 * sigma * sigma * (1.0 - sigma) * (1.0 - sigma) / T_MOVE,
            60.0 * sigma * (1.0 - sigma) * (1.0 - 2.0 * sigma) / (T_MOVE * T_MOVE),
        )
    };
    let mut r = controllers::Reference::default();
    for i in 0..DOF {
        let d = Q_FINAL[i] - Q_INITIAL[i];
        r.q[i] = Q_INITIAL[i] + d * p;
        r.qd[i] = d * dp;
        r.qdd[i] = d * ddp;
    }
    r
}

/// One sample of a closed-loop run.
#[derive(Clone, Copy, Debug)]
pub struct Sample {
    pub t: f64,
    pub e: [f64; DOF],
    pub ed: [f64; DOF],
    pub tau: [f64; DOF],
    pub signals: controllers::ControllerSignals,
}

/// Runs `controller` against the exact generated UR5 plant: ZOH at 1 kHz, one RK4 step of
/// h = 1 ms per sample, `q(0) = q_i + offset`, q̇(0) = 0, plus a torque disturbance τ_d(t),
/// tracking the study's quintic (`quintic`).
pub fn run_ur5(
    controller: &mut dyn controllers::Controller,
    offset: &[f64; DOF],
    t_end: f64,
    disturbance: impl Fn(f64) -> [f64; DOF],
) -> Vec<Sample> {
    run_ur5_tracking(controller, offset, t_end, quintic, disturbance)
}

/// The reference that holds q_i for ever (no motion, so no ZOH lag of a moving feed-forward:
/// the error can decay all the way to the numerical floor).
pub fn hold_initial(_t: f64) -> controllers::Reference {
    controllers::Reference {
        q: Q_INITIAL,
        ..controllers::Reference::default()
    }
}

/// [`run_ur5`] with any reference `reference(t)` instead of the quintic; `q(0) = q_i + offset`.
pub fn run_ur5_tracking(
    controller: &mut dyn controllers::Controller,
    offset: &[f64; DOF],
    t_end: f64,
    reference: impl Fn(f64) -> controllers::Reference,
    disturbance: impl Fn(f64) -> [f64; DOF],
) -> Vec<Sample> {
    use ur5_dyn_generated::ur5::forward_dynamics;
    let mut q: [f64; DOF] = std::array::from_fn(|i| Q_INITIAL[i] + offset[i]);
    let mut qd = [0.0; DOF];
    let steps = (t_end / T_SAMPLE).round() as usize;
    let mut log = Vec::with_capacity(steps + 1);
    controller.reset();
    let add = |a: &[f64; DOF], b: &[f64; DOF], s: f64| -> [f64; DOF] {
        std::array::from_fn(|i| a[i] + s * b[i])
    };
    for k in 0..=steps {
        let t = k as f64 * T_SAMPLE;
        let r = reference(t);
        let state = controllers::JointState { q, qd };
        let tau = controller.torque(t, &state, &r);
        log.push(Sample {
            t,
            e: std::array::from_fn(|i| r.q[i] - q[i]),
            ed: std::array::from_fn(|i| r.qd[i] - qd[i]),
            tau,
            signals: *controller.signals(),
        });
        if k == steps {
            break;
        }
        // RK4 on (q, q̇) with τ held and τ_d evaluated at the stage times.
        let h = T_SAMPLE;
        let f = |tt: f64, q: &[f64; DOF], qd: &[f64; DOF]| {
            let d = disturbance(tt);
            let total: [f64; DOF] = std::array::from_fn(|i| tau[i] + d[i]);
            forward_dynamics(q, qd, &total)
        };
        let a1 = f(t, &q, &qd);
        let (q2, v2) = (add(&q, &qd, h / 2.0), add(&qd, &a1, h / 2.0));
        let a2 = f(t + h / 2.0, &q2, &v2);
        let (q3, v3) = (add(&q, &v2, h / 2.0), add(&qd, &a2, h / 2.0));
        let a3 = f(t + h / 2.0, &q3, &v3);
        let (q4, v4) = (add(&q, &v3, h), add(&qd, &a3, h));
        let a4 = f(t + h, &q4, &v4);
        for i in 0..DOF {
            q[i] += h / 6.0 * (qd[i] + 2.0 * v2[i] + 2.0 * v3[i] + v4[i]);
            qd[i] += h / 6.0 * (a1[i] + 2.0 * a2[i] + 2.0 * a3[i] + a4[i]);
        }
    }
    log
}

/// No disturbance.
pub fn undisturbed(_: f64) -> [f64; DOF] {
    [0.0; DOF]
}

/// max |e_i| over samples with t ∈ [from, to].
pub fn max_error(log: &[Sample], from: f64, to: f64) -> [f64; DOF] {
    let mut m = [0.0f64; DOF];
    for s in log
        .iter()
        .filter(|s| s.t >= from - 1e-12 && s.t <= to + 1e-12)
    {
        for i in 0..DOF {
            m[i] = m[i].max(s.e[i].abs());
        }
    }
    m
}

/// max |τ_i| over the run.
pub fn peak_torque(log: &[Sample]) -> [f64; DOF] {
    let mut m = [0.0f64; DOF];
    for s in log {
        for i in 0..DOF {
            m[i] = m[i].max(s.tau[i].abs());
        }
    }
    m
}

/// t_ε of joint i: the earliest sample time after which |e_i| ≤ ε until the end (None if the
/// last sample violates it).
pub fn settling_time(log: &[Sample], i: usize, eps: f64) -> Option<f64> {
    let last_bad = log.iter().rposition(|s| s.e[i].abs() > eps);
    match last_bad {
        None => Some(0.0),
        Some(k) if k + 1 < log.len() => Some(log[k + 1].t),
        Some(_) => None,
    }
}

/// Reference positions every 10 ms over [0, T_END] (for `acceleration_bound`).
pub fn reference_positions() -> Vec<[f64; DOF]> {
    (0..=(T_END / 0.01).round() as usize)
        .map(|k| quintic(k as f64 * 0.01).q)
        .collect()
}

/// The uncertainty a 1 kHz ZOH injects into an exactly linearised loop, as an acceleration
/// bound: the held torque lags the needed feed-forward τ_ff(t) = M q̈_d + h by at most
/// T·|τ̇_ff|, i.e. d̄_ZOH,i = T·max_t |(M⁻¹(q_d) τ̇_ff)_i| (rad/s²), τ̇_ff by central differences.
pub fn zoh_disturbance_bound() -> [f64; DOF] {
    use ur5_dyn_generated::ur5::{inverse_dynamics, mass_matrix};
    let tau_ff = |t: f64| {
        let r = quintic(t);
        inverse_dynamics(&r.q, &r.qd, &r.qdd)
    };
    let mut d = [0.0f64; DOF];
    let dt = 1e-5;
    for k in 0..=(T_END / 2e-3).round() as usize {
        let t = k as f64 * 2e-3;
        let (a, b) = (tau_ff(t + dt), tau_ff((t - dt).max(0.0)));
        let rate: [f64; DOF] =
            std::array::from_fn(|i| (a[i] - b[i]) / (t + dt - (t - dt).max(0.0)));
        let inv = spd_inverse(&mass_matrix(&quintic(t).q)).expect("SPD");
        for i in 0..DOF {
            let acc: f64 = (0..DOF).map(|j| inv[i][j] * rate[j]).sum();
            d[i] = d[i].max(T_SAMPLE * acc.abs());
        }
    }
    d
}

/// Every preset plus the other switching functions, so each sw variant is exercised.
pub fn configs() -> Vec<ControllerConfig> {
    let mut v: Vec<ControllerConfig> = Law::ALL
        .iter()
        .flat_map(|&l| Preset::ALL.map(|p| ControllerConfig::preset(l, p)))
        .collect();
    for sw in [Switching::Sat, Switching::Tanh, Switching::Pow(0.5)] {
        v.push(ControllerConfig::Smc(SmcGains {
            switching: sw,
            ..SmcGains::paper()
        }));
    }
    for sw in [Switching::Sgn, Switching::Sat, Switching::Pow(0.5)] {
        v.push(ControllerConfig::Ntsm(NtsmGains {
            switching: sw,
            ..NtsmGains::tuned()
        }));
        v.push(ControllerConfig::Fgstsm(FgstsmGains {
            switching: sw,
            ..FgstsmGains::tuned()
        }));
    }
    v
}

/// The tuned FGSTSM with the built-in table written to a `.fis` file named after `tag` (the
/// caller removes the returned path).
pub fn fgstsm_with_table_fis(tag: &str) -> (ControllerConfig, std::path::PathBuf) {
    let fis = controllers::fuzzy::TableScheduler::default()
        .to_sugeno_system()
        .to_fis_string();
    let path = std::env::temp_dir().join(format!("controllers-{tag}-{}.fis", std::process::id()));
    std::fs::write(&path, fis).unwrap();
    let mut config = ControllerConfig::preset(Law::Fgstsm, Preset::Tuned);
    let ControllerConfig::Fgstsm(g) = &mut config else {
        panic!("the FGSTSM preset is an FGSTSM config")
    };
    g.fis_file = Some(path.clone());
    (config, path)
}
