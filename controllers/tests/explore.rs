mod common;
use common::*;
use controllers::*;
use ur5_dyn_generated::Ur5;

fn d1(t: f64) -> [f64; 6] {
    let a = [5.0, 5.0, 5.0, 0.5, 0.5, 0.5];
    std::array::from_fn(|j| a[j] * (2.0 * std::f64::consts::PI * t + j as f64 * std::f64::consts::PI / 3.0).sin())
}
fn half_d2(t: f64) -> [f64; 6] { if t >= 2.0 { [2.5/3.0, 2.5/3.0, 2.5/3.0, 0.25/3.0, 0.25/3.0, 0.25/3.0] } else { [0.0; 6] } }

#[test]
fn explore() {
    let refq: Vec<[f64; 6]> = (0..=800).map(|k| quintic(k as f64 * 0.01).q).collect();
    let d = acceleration_bound(&Ur5, refq.iter().copied(), &[2.5, 2.5, 2.5, 0.25, 0.25, 0.25]).unwrap();
    let k1 = d.map(|x| 1.25 * x);
    eprintln!("k1 = {}", f(&k1));
    let k1r = [43.0, 23.0, 46.0, 70.0, 153.0, 2440.0];
    let phi: [f64; 6] = k1r.map(|k: f64| (k / 5000.0).max(0.01));
    eprintln!("phi = {}", f(&phi));
    let ntsm = NtsmGains { k1: k1r, phi, ..NtsmGains::tuned() };
    let fg = FgstsmGains { k1_max: k1r, k1_min: k1r.map(|k| k / 3.0), phi, s_universe: phi.map(|p| 5.0 * p), s_dot_universe: phi.map(|p| 50.0 * p), ..FgstsmGains::tuned() };
    let cfgs = vec![
        ("smc", ControllerConfig::Smc(SmcGains { k1: k1r, phi: k1r.map(|k| k / 400.0), ..SmcGains::tuned() })),
        ("ntsm", ControllerConfig::Ntsm(ntsm.clone())),
        ("ntsm-phi.01", ControllerConfig::Ntsm(NtsmGains { phi: [0.01; 6], ..ntsm.clone() })),
        ("fg", ControllerConfig::Fgstsm(fg.clone())),
        
    ];
    for (name, cfg) in &cfgs {
        for case in ["D2h"] {
            let mut c = cfg.build(Ur5).unwrap();
            let off = if case == "N1" { N1_OFFSET } else { [0.0; 6] };
            let log = match case { "D1" => run_ur5(&mut *c, &off, T_END, d1), "D2h" => run_ur5(&mut *c, &off, T_END, half_d2), _ => run_ur5(&mut *c, &off, T_END, undisturbed) };
            let me = max_error(&log, if case == "N0" { 0.0 } else { 1.0 }, T_END);
            let pk = peak_torque(&log);
            let te: Vec<Vec<Option<f64>>> = (0..6).map(|i| [1e-2, 1e-3, 1e-4, 1e-5].iter().map(|&e| settling_time(&log, i, e)).collect()).collect();
            eprintln!("  {name:12} {case} maxe={} peak={}", f(&me), f(&pk));
            if case == "N1" { eprintln!("      te1={:?} te6={:?}", te[0], te[5]); }
            if case == "D2h" && name.starts_with("fg") {
                for &tt in &[1.5, 1.99, 2.005, 2.01, 2.02, 2.05, 2.1, 2.2, 2.5, 3.0, 4.0, 6.0] {
                    let s = &log[(tt / 1e-3f64).round() as usize];
                    eprintln!("      t={tt:5} k1={} s={} sd={}", f(&s.signals.k1), f(&s.signals.s), f(&s.signals.s_dot));
                }
            }
        }
    }
}
fn f(v: &[f64;6]) -> String { v.iter().map(|x| format!("{x:9.2e}")).collect::<Vec<_>>().join(" ") }
#[test]
fn zoh() {
    let d = zoh_disturbance_bound();
    eprintln!("dzoh = {}", f(&d));
    let g = SmcGains { switching: Switching::Sat, ..SmcGains::paper() };
    let pred: [f64; 6] = std::array::from_fn(|i| d[i] / (g.lambda[i] * (g.k1[i] / g.phi[i] + g.k2[i])));
    eprintln!("smc-sat pred = {}", f(&pred));
    let ct = ComputedTorqueGains::tuned();
    eprintln!("ct pred = {}", f(&std::array::from_fn(|i| d[i] / ct.kp[i])));
    let ct = ComputedTorqueGains::paper();
    eprintln!("ctpaper pred = {}", f(&std::array::from_fn(|i| d[i] / ct.kp[i])));
    let n = NtsmGains::tuned();
    eprintln!("ntsm pred = {}", f(&std::array::from_fn(|i| 2.0 * n.phi[i] * (d[i] / n.k1[i]).atanh())));
}
