//! Closed-loop tracking of the study's trajectory with the exact generated UR5 as plant
//! (1 kHz ZOH, one RK4 step of 1 ms per sample), against docs/controllers.md's predictions.
//!
//! Every tolerance below is computed from a formula of docs/controllers.md, not from a recorded run:
//! * N0 (no offset): the only uncertainty is the ZOH. The held torque lags the needed one by at
//!   most T·|τ̇_ff|, an acceleration bound d̄_ZOH = T·max|M⁻¹τ̇_ff| (`zoh_disturbance_bound`),
//!   and docs/controllers.md's steady-band formulas turn it into an error bound per law.
//! * N1 (0.05 rad offsets): SMC decays at ln 10/λ per decade; NTSM settles in the finite time
//!   t_s of docs/controllers.md §2 step 3; the paper-literal NTSM crawls as docs/controllers.md §2 "Tuning facts" predicts.

mod common;

use common::{
    N1_OFFSET, Sample, T_END, T_MOVE, T_SAMPLE, hold_initial, max_error, peak_torque,
    reference_positions, run_ur5, run_ur5_tracking, settling_time, undisturbed,
    zoh_disturbance_bound,
};
use controllers::{
    ComputedTorque, ComputedTorqueGains, Controller, ControllerConfig, Fgstsm, FgstsmGains, Law,
    Ntsm, NtsmGains, Preset, Smc, SmcGains, Switching, acceleration_bound,
};
use ur5_dyn_generated::GeneratedRobot;
use ur5_dyn_generated::ur5::EFFORT_LIMIT;

/// The paper's SMC gains with the boundary layer φ = 0.05 rad/s (docs/controllers.md §1 default at 1 kHz).
fn smc_sat_paper() -> SmcGains {
    SmcGains {
        switching: Switching::Sat,
        ..SmcGains::paper()
    }
}

fn assert_below(what: &str, got: &[f64; 6], bound: &[f64; 6]) {
    for i in 0..6 {
        assert!(
            got[i] <= bound[i],
            "{what}: joint {}: {:.3e} > bound {:.3e} (all: {got:?} vs {bound:?})",
            i + 1,
            got[i],
            bound[i]
        );
    }
}

#[test]
fn n0_errors_stay_within_the_zoh_bands() {
    let d = zoh_disturbance_bound();
    let zero = [0.0; 6];

    // SMC-Sat: |s| ≤ d̄/(k1/φ + k2), |e| ≤ |s|/λ (docs/controllers.md §1, boundary layer).
    let g = smc_sat_paper();
    let mut c = Smc::new(GeneratedRobot::Ur5, g.clone()).unwrap();
    let log = run_ur5(&mut c, &zero, T_END, undisturbed);
    let bound: [f64; 6] =
        std::array::from_fn(|i| d[i] / (g.lambda[i] * (g.k1[i] / g.phi[i] + g.k2[i])));
    let err = max_error(&log, 0.0, T_END);
    assert_below("SMC-Sat N0", &err, &bound);
    // The §7 oracle of docs/controllers.md (|e| < 1e-5 rad) for the arm joints; the wrist of robots/ur5.toml is
    // much lighter than the prototype figures of docs/controllers.md, so its ZOH band (above) is wider there.
    assert_below(
        "SMC-Sat N0 (docs/controllers.md §7)",
        &[err[0], err[1], err[2], 0.0, 0.0, 0.0],
        &[1e-5; 6],
    );

    // Computed torque: ë + Kd ė + Kp e = δ has static gain 1/Kp.
    for gains in [ComputedTorqueGains::paper(), ComputedTorqueGains::tuned()] {
        let bound: [f64; 6] = std::array::from_fn(|i| d[i] / gains.kp[i]);
        let mut c = ComputedTorque::new(GeneratedRobot::Ur5, gains).unwrap();
        assert_below(
            "CT N0",
            &max_error(&run_ur5(&mut c, &zero, T_END, undisturbed), 0.0, T_END),
            &bound,
        );
    }

    // Tuned NTSM/FGSTSM (tanh): |s| ≤ Δ = φ artanh(d̄/k1) and |e| ≤ 2Δ (docs/controllers.md §2); FGSTSM at
    // worst has k1 = k1_min.
    let g = NtsmGains::tuned();
    let bound: [f64; 6] = std::array::from_fn(|i| 2.0 * g.phi[i] * (d[i] / g.k1[i]).atanh());
    let mut c = Ntsm::new(GeneratedRobot::Ur5, g).unwrap();
    assert_below(
        "NTSM tuned N0",
        &max_error(&run_ur5(&mut c, &zero, T_END, undisturbed), 0.0, T_END),
        &bound,
    );
    let g = FgstsmGains::tuned();
    let bound: [f64; 6] = std::array::from_fn(|i| 2.0 * g.phi[i] * (d[i] / g.k1_min[i]).atanh());
    let mut c = Fgstsm::new(GeneratedRobot::Ur5, g).unwrap();
    assert_below(
        "FGSTSM tuned N0",
        &max_error(&run_ur5(&mut c, &zero, T_END, undisturbed), 0.0, T_END),
        &bound,
    );
}

/// (t_{1e-2}, t_{1e-3}, t_{1e-4}) of every joint.
fn decade_times(log: &[Sample]) -> [[f64; 3]; 6] {
    std::array::from_fn(|i| {
        [1e-2, 1e-3, 1e-4].map(|eps| {
            settling_time(log, i, eps)
                .unwrap_or_else(|| panic!("joint {} never within {eps}", i + 1))
        })
    })
}

#[test]
fn n1_smc_converges_exponentially_at_ln10_over_lambda_per_decade() {
    let g = smc_sat_paper();
    let mut c = Smc::new(GeneratedRobot::Ur5, g.clone()).unwrap();
    let log = run_ur5(&mut c, &N1_OFFSET, T_END, undisturbed);
    for (i, t) in decade_times(&log).iter().enumerate() {
        // On the surface ė = −λe: ln 10/λ = 0.768 s per decade. The layer's own pole is at
        // k1/φ + k2 ≈ 390 s⁻¹, so the increments match to a few ms; allow ±10 %.
        let per_decade = std::f64::consts::LN_10 / g.lambda[i];
        for k in 0..2 {
            let step = t[k + 1] - t[k];
            assert!(
                (step / per_decade - 1.0).abs() < 0.1,
                "joint {}: decade {k} took {step:.3} s",
                i + 1
            );
        }
    }
}

/// docs/controllers.md §2 step 3: time to slide from |e| = e0 to 0 on s = 0.
fn terminal_time(beta: f64, gamma: f64, e0: f64) -> f64 {
    gamma / (gamma - 1.0) * beta.powf(1.0 / gamma) * e0.powf((gamma - 1.0) / gamma)
}

/// (t_{1e-2}, t_{1e-3}, t_{1e-4}, t_{1e-5}) of every joint, from the start of the run.
fn four_decade_times(log: &[Sample]) -> [[f64; 4]; 6] {
    std::array::from_fn(|i| {
        [1e-2, 1e-3, 1e-4, 1e-5].map(|eps| {
            settling_time(log, i, eps)
                .unwrap_or_else(|| panic!("joint {} never within {eps}", i + 1))
        })
    })
}

/// The finite-time signature of decade times `t`: the time per decade shrinks (the last of the
/// three decades takes at most half the first) or all four are within five samples (the error
/// drops through them at once). An exponential law needs a constant ln 10/λ per decade: ratio
/// ≈ 1 (a double pole approaches 1 from below). On the terminal surface, |e|^{(γ−1)/γ} falls
/// linearly in time, so the ratio is 10^{−2(γ−1)/γ}: 0.12 (γ = 1.88) to 0.27 (γ = 1.4).
fn has_finite_time_signature(t: &[f64; 4]) -> bool {
    let first = t[1] - t[0];
    let last = t[3] - t[2];
    last <= 0.5 * first || t[3] - t[0] <= 5.0 * T_SAMPLE
}

/// The N1 offset regulated at q_i: with no moving reference there is no ZOH band, so the error
/// decays through all four decades by the law's own dynamics (3 s covers four decades of the
/// slowest law used here, the tuned SMC at 0.46 s per decade).
fn n1_hold_decades(config: &ControllerConfig) -> [[f64; 4]; 6] {
    let mut c = config.build(GeneratedRobot::Ur5).unwrap();
    four_decade_times(&run_ur5_tracking(
        &mut *c,
        &N1_OFFSET,
        3.0,
        hold_initial,
        undisturbed,
    ))
}

#[test]
fn n1_tuned_terminal_laws_converge_in_finite_time() {
    // The criterion discriminates: the exponential laws fail it on every joint. Measured:
    // tuned computed torque 0.143, 0.133, 0.130 s per decade (ratio 0.91), tuned SMC 0.46 s
    // per decade (ratio 1.00).
    for law in [Law::ComputedTorque, Law::Smc] {
        let t = n1_hold_decades(&ControllerConfig::preset(law, Preset::Tuned));
        for (i, t) in t.iter().enumerate() {
            assert!(
                !has_finite_time_signature(t),
                "{law} joint {}: exponential law passes the finite-time criterion: {t:?}",
                i + 1
            );
        }
    }
    for config in [
        ControllerConfig::preset(Law::Ntsm, Preset::Tuned),
        ControllerConfig::preset(Law::Fgstsm, Preset::Tuned),
    ] {
        let (beta, gamma) = match &config {
            ControllerConfig::Ntsm(g) => (g.beta, g.gamma),
            ControllerConfig::Fgstsm(g) => (g.beta, g.gamma),
            _ => unreachable!(),
        };
        // Shrinking decades (measured ratios 0.13–0.27 for both laws, matching 10^{−2(γ−1)/γ}).
        for (i, t) in n1_hold_decades(&config).iter().enumerate() {
            assert!(
                has_finite_time_signature(t),
                "{} joint {}: decade times {t:?} (differences {:?})",
                config.law(),
                i + 1,
                [t[1] - t[0], t[2] - t[1], t[3] - t[2]]
            );
        }
        // Tracking the quintic, the finite time of docs/controllers.md §2 step 3 still holds to 1e-4 rad.
        let mut c = config.build(GeneratedRobot::Ur5).unwrap();
        let log = run_ur5(&mut *c, &N1_OFFSET, T_END, undisturbed);
        for (i, t) in decade_times(&log).iter().enumerate() {
            // Reaching from |s(0)| = 0.05 rad takes tens of ms with k1 ≥ 7.7 rad/s²; sliding
            // then needs at most t_s(0.05 rad). Allow 1.5·t_s + 0.1 s for the ZOH and the layer.
            let t_s = terminal_time(beta[i], gamma[i], 0.05);
            assert!(
                t[2] <= 1.5 * t_s + 0.1,
                "{} joint {}: t_1e-4 = {:.3} s > {:.3} s",
                c.name(),
                i + 1,
                t[2],
                1.5 * t_s + 0.1
            );
        }
        assert!(
            max_error(&log, 1.0, T_END).iter().all(|&e| e < 1e-4),
            "{}",
            c.name()
        );
    }
}

#[test]
fn n1_paper_ntsm_crawls_as_predicted() {
    // docs/controllers.md §2: with tanh(S) (φ = 1) the reaching term cannot beat the damper (βγ)⁻¹sig(ė, 2−γ):
    // ė ≈ −(βγ(k1·tanh(s) + k2·s))^{1/(2−γ)} ≈ −(a·s)^p, a = βγ(k1 + k2), p = 1/(2−γ). Integrated,
    // s(t)^{1−p} = s(0)^{1−p} + (p−1)a^p·t, and e ≈ s because ė is tiny. Joints 1–2 stay
    // above 1e-2 rad for the whole run (docs/controllers.md's "1e-2 not reached within 8 s").
    let g = NtsmGains::paper();
    let mut c = Ntsm::new(GeneratedRobot::Ur5, g.clone()).unwrap();
    let log = run_ur5(&mut c, &N1_OFFSET, T_END, undisturbed);
    let last = log.last().unwrap();
    for i in 0..2 {
        let (a, p) = (
            g.beta[i] * g.gamma[i] * (g.k1[i] + g.k2[i]),
            1.0 / (2.0 - g.gamma[i]),
        );
        let s_end = (0.05f64.powf(1.0 - p) + (p - 1.0) * a.powf(p) * T_END).powf(1.0 / (1.0 - p));
        let e_end = last.e[i].abs();
        assert!(e_end > 1e-2, "joint {}: |e(8 s)| = {e_end}", i + 1);
        assert!(
            (e_end / s_end - 1.0).abs() < 0.15,
            "joint {}: |e(8 s)| = {e_end:.4} vs crawl law {s_end:.4}",
            i + 1
        );
    }
}

#[test]
fn n1_tuned_presets_respect_torque_limits_and_computed_torque_matches_its_poles() {
    for law in Law::ALL {
        let mut c = ControllerConfig::preset(law, Preset::Tuned)
            .build(GeneratedRobot::Ur5)
            .unwrap();
        let log = run_ur5(&mut *c, &N1_OFFSET, T_END, undisturbed);
        assert_below(
            &format!("{law} tuned N1 peak torque"),
            &peak_torque(&log),
            &EFFORT_LIMIT,
        );
        if law == Law::ComputedTorque {
            // Double pole at ω = 20 rad/s: e(t) = e0(1 + ωt)e^{−ωt}; from 0.05 rad to 1e-4 rad.
            let omega = 20.0f64;
            let mut t_pred = 0.0;
            while 0.05 * (1.0 + omega * t_pred) * (-omega * t_pred).exp() > 1e-4 {
                t_pred += 1e-4;
            }
            for i in 0..6 {
                let t = settling_time(&log, i, 1e-4).unwrap();
                assert!(
                    (t - t_pred).abs() < 0.05,
                    "joint {}: t_1e-4 = {t:.3} s, predicted {t_pred:.3} s",
                    i + 1
                );
            }
        }
    }
}

#[test]
fn tuned_laws_keep_the_predicted_band_under_their_design_disturbance() {
    // τ_d = τ̄_design (the torque bound the tuned K1 = 1.25·d̄ was designed for) as a step at 2 s.
    let tau_bar = [2.5, 2.5, 2.5, 0.25, 0.25, 0.25];
    let d_bar = acceleration_bound(&GeneratedRobot::Ur5, reference_positions(), &tau_bar).unwrap();
    let step = |t: f64| if t >= 2.0 { tau_bar } else { [0.0; 6] };

    // SMC: |e| ≤ d̄/((k1/φ + k2)·λ) (docs/controllers.md §1).
    let g = SmcGains::tuned();
    let bound: [f64; 6] =
        std::array::from_fn(|i| d_bar[i] / ((g.k1[i] / g.phi[i] + g.k2[i]) * g.lambda[i]));
    let mut c = Smc::new(GeneratedRobot::Ur5, g).unwrap();
    assert_below(
        "SMC tuned, step τ̄",
        &max_error(&run_ur5(&mut c, &[0.0; 6], T_END, step), 0.0, T_END),
        &bound,
    );

    // NTSM (tanh): |e| ≤ 2Δ, Δ = φ·artanh(d̄/k1) (docs/controllers.md §2), d̄/k1 = 0.8 by design.
    let g = NtsmGains::tuned();
    let bound: [f64; 6] = std::array::from_fn(|i| 2.0 * g.phi[i] * (d_bar[i] / g.k1[i]).atanh());
    assert!(
        d_bar.iter().zip(&g.k1).all(|(d, k)| d < k),
        "tuned K1 must exceed d̄: {d_bar:?}"
    );
    let mut c = Ntsm::new(GeneratedRobot::Ur5, g).unwrap();
    assert_below(
        "NTSM tuned, step τ̄",
        &max_error(&run_ur5(&mut c, &[0.0; 6], T_END, step), 0.0, T_END),
        &bound,
    );
}

#[test]
fn sgn_smc_chatters_at_the_sample_rate_and_sat_does_not() {
    // docs/controllers.md §1 "Sampling": Sgn in a ZOH loop gives torque steps of about ±M̂·k1 every sample.
    let max_step = |log: &[Sample], i: usize| {
        log.windows(2)
            .filter(|w| w[0].t >= 1.0)
            .map(|w| (w[1].tau[i] - w[0].tau[i]).abs())
            .fold(0.0, f64::max)
    };
    let mut sgn = Smc::new(GeneratedRobot::Ur5, SmcGains::paper()).unwrap();
    let log = run_ur5(&mut sgn, &[0.0; 6], 3.0, undisturbed);
    let mut sat = Smc::new(GeneratedRobot::Ur5, smc_sat_paper()).unwrap();
    let log_sat = run_ur5(&mut sat, &[0.0; 6], 3.0, undisturbed);
    let (m, _) = ur5_dyn_generated::ur5::mass_matrix_and_bias(&common::Q_INITIAL, &[0.0; 6]);
    let k1 = SmcGains::paper().k1;
    // Joint 2: a sign flip of s_2 alone changes τ_2 by 2·M₂₂·k1₂; require at least M₂₂·k1₂.
    assert!(
        max_step(&log, 1) >= m[1][1] * k1[1],
        "sgn: max |Δτ₂| = {}",
        max_step(&log, 1)
    );
    for i in 0..3 {
        assert!(
            max_step(&log_sat, i) < 0.01 * m[i][i] * k1[i],
            "sat joint {}: {}",
            i + 1,
            max_step(&log_sat, i)
        );
    }
}

#[test]
fn fgstsm_raises_k1_off_the_surface_and_lowers_it_on_the_surface() {
    // Tuned FGSTSM; a step τ_d = τ̄_design/3 at t = 2 s. By construction k1_min = 1.25·d̄(τ̄/3),
    // so δ < k1_min and the state must return to the surface (docs/controllers.md §3: every NTSM conclusion
    // holds while k1_min > d̄). The measured ṡ has s·ṡ > 0 right after the step, which the rule
    // table answers with a larger gain; back on the surface (s, ṡ in the ZO core) it is ≈ VS.
    let g = FgstsmGains::tuned();
    let tau_d = [
        2.5 / 3.0,
        2.5 / 3.0,
        2.5 / 3.0,
        0.25 / 3.0,
        0.25 / 3.0,
        0.25 / 3.0,
    ];
    let d_bar = acceleration_bound(&GeneratedRobot::Ur5, reference_positions(), &tau_d).unwrap();
    assert!(d_bar.iter().zip(&g.k1_min).all(|(d, k)| d < k));
    let mut c = Fgstsm::new(GeneratedRobot::Ur5, g.clone()).unwrap();
    let log = run_ur5(&mut c, &[0.0; 6], T_END, |t| {
        if t >= 2.0 { tau_d } else { [0.0; 6] }
    });
    let window = |a: f64, b: f64| {
        log.iter()
            .filter(move |s| s.t >= a - 1e-9 && s.t < b - 1e-9)
    };
    let range: [f64; 6] = std::array::from_fn(|i| g.k1_max[i] - g.k1_min[i]);
    let fraction = |s: &Sample, i: usize| (s.signals.k1[i] - g.k1_min[i]) / range[i];

    // Joints the step loads with a sizeable share of their guaranteed authority:
    // |δ_i| = |(M⁻¹(q_d(2 s))τ_d)_i| ≥ 0.2·k1_min,i (computed, not chosen: joints 3–6 here).
    let inv = controllers::spd_inverse(&ur5_dyn_generated::ur5::mass_matrix(
        &common::quintic(2.0).q,
    ))
    .unwrap();
    let loaded: Vec<usize> = (0..6)
        .filter(|&i| (0..6).map(|j| inv[i][j] * tau_d[j]).sum::<f64>().abs() >= 0.2 * g.k1_min[i])
        .collect();
    assert!(!loaded.is_empty());
    for i in 0..6 {
        // On the surface before the step: VS (within 2 % of the range).
        let before = window(1.5, 2.0).map(|s| fraction(s, i)).fold(0.0, f64::max);
        assert!(
            before < 0.02,
            "joint {}: k1 fraction {before:.3} before the step",
            i + 1
        );
        let peak = window(2.0, 2.2).map(|s| fraction(s, i)).fold(0.0, f64::max);
        // Back on the surface in the hold phase: ṡ ≈ 0 and k1 at most half-way back up.
        let late = window(T_MOVE + 1.0, T_END)
            .map(|s| fraction(s, i))
            .fold(0.0, f64::max);
        assert!(
            late <= (0.5 * peak).max(0.05),
            "joint {}: k1 fraction {late:.3} late vs peak {peak:.3}",
            i + 1
        );
        let sd_late = window(T_MOVE + 1.0, T_END)
            .map(|s| s.signals.s_dot[i].abs())
            .fold(0.0, f64::max);
        assert!(
            sd_late < 0.02 * g.s_dot_universe[i],
            "joint {}: |ṡ| = {sd_late}",
            i + 1
        );
        if !loaded.contains(&i) {
            continue;
        }
        // Pushed off the surface: the measured ṡ points away from it (s·ṡ > 0) with |ṡ| ≥ 0.2·D,
        // where the table gives at least F(0, ±0.2) = VS + 0.4·(S − VS) = 0.1 of the range.
        let away = window(2.0, 2.1)
            .filter(|s| s.signals.s[i] * s.signals.s_dot[i] > 0.0)
            .map(|s| s.signals.s_dot[i].abs() / g.s_dot_universe[i])
            .fold(0.0, f64::max);
        assert!(
            away >= 0.2,
            "joint {}: measured |ṡ|/D moving away only {away:.3}",
            i + 1
        );
        assert!(
            peak >= 0.1,
            "joint {}: k1 rose only to fraction {peak:.3}",
            i + 1
        );
    }
    // The controller is sampled: every logged step is one sample apart.
    assert!(
        log.windows(2)
            .all(|w| (w[1].t - w[0].t - T_SAMPLE).abs() < 1e-9)
    );
}

#[test]
fn every_preset_tracks_without_nan_or_divergence() {
    // All eight presets on N0 and N1: finite signals, and after the move (the hold, [5 s, 8 s])
    // an error far below the 0.05 rad offset. Measured maxima over every joint: paper presets
    // 3.5e-4 rad (SMC N0, joint 5), tuned presets 1.2e-6 rad (FGSTSM, joint 2); the bounds
    // leave about 3× and 8×. The paper-literal terminal laws from N1 are the exception: they
    // crawl (docs/controllers.md §2, `n1_paper_ntsm_crawls_as_predicted`) and are still at up to 0.047 rad,
    // so for them the hold error must be shrinking: the last second's maximum below the
    // first's (measured ratios 0.58–0.98).
    for law in Law::ALL {
        for preset in Preset::ALL {
            for offset in [[0.0; 6], N1_OFFSET] {
                let mut c: Box<dyn Controller + Send> = ControllerConfig::preset(law, preset)
                    .build(GeneratedRobot::Ur5)
                    .unwrap();
                let log = run_ur5(&mut *c, &offset, T_END, undisturbed);
                assert!(
                    log.iter()
                        .all(|s| s.tau.iter().chain(&s.signals.s).all(|v| v.is_finite()))
                );
                let err = max_error(&log, T_MOVE, T_END);
                let crawls = preset == Preset::Paper
                    && matches!(law, Law::Ntsm | Law::Fgstsm)
                    && offset != [0.0; 6];
                if crawls {
                    let early = max_error(&log, T_MOVE, T_MOVE + 1.0);
                    let late = max_error(&log, T_END - 1.0, T_END);
                    for i in 0..6 {
                        assert!(
                            late[i] < early[i] && early[i] < 0.05,
                            "{law}/{preset} N1 joint {}: hold error {:.3e} → {:.3e}",
                            i + 1,
                            early[i],
                            late[i]
                        );
                    }
                } else {
                    let bound = match preset {
                        Preset::Paper => 1e-3,
                        Preset::Tuned => 1e-5,
                    };
                    assert_below(&format!("{law}/{preset} after the move"), &err, &[bound; 6]);
                }
            }
        }
    }
}
