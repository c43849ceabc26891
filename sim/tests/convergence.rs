//! Every built-in scenario integrates to a converged result at its default settings: halving
//! the RK4 step (or dividing the adaptive tolerances by 32) changes q by at most the default
//! tolerance (1e-8 rad) or, for laws whose limit cycles amplify rounding, by at most 10× the
//! closed loop's own response to a 1e-12 rad change of q(0) (the rounding floor: the largest of
//! three probe directions). Also: the
//! automatic substep count follows the stiffness, and an unstable explicit count is refused.

use sim::config::Scenario;
use sim::simulate::{DEFAULT_CONVERGENCE_TOLERANCE, NoSink, Simulation};

fn check(name: &str) {
    let sc = Scenario::load(name).unwrap();
    let sim = Simulation::new(&sc).unwrap();
    let report = sim
        .check_convergence(&sc.controller, DEFAULT_CONVERGENCE_TOLERANCE)
        .unwrap();
    eprintln!("{name}: {report}");
    if report.stopped.is_some() {
        // A run that stops early (the wrist diverges under D1/D2 on robots/ur5.toml) is compared
        // up to its stop.
        assert!(report.within_tolerance, "{report}");
        return;
    }
    assert!(report.converged, "{report}");
}

macro_rules! converges {
    ($($test:ident => $name:literal),* $(,)?) => {
        $(
            #[test]
            fn $test() {
                check($name);
            }
        )*
        #[test]
        fn every_builtin_scenario_has_a_convergence_test() {
            let tested = [$($name),*];
            for (name, _) in sim::config::BUILTIN_SCENARIOS {
                assert!(tested.contains(name), "no convergence test for {name}");
            }
        }
    };
}

converges! {
    paper_converges => "paper",
    offset_converges => "offset",
    disturbance_converges => "disturbance",
    disturbance_arm_converges => "disturbance-arm",
    step_converges => "step",
    mismatch_converges => "mismatch",
    payload_converges => "payload",
    friction_converges => "friction",
    noise_converges => "noise",
    sampled_500hz_converges => "sampled-500hz",
    saturation_converges => "saturation",
    all_converges => "all",
    arc_converges => "arc",
    continuous_converges => "continuous",
    gain_range_converges => "gain-range",
    free_fall_converges => "free-fall",
    gravity_hold_converges => "gravity-hold",
}

#[test]
fn auto_substeps_follow_the_friction_stiffness_of_the_light_wrist() {
    let sc = Scenario::load("friction").unwrap();
    let sim = Simulation::new(&sc).unwrap();
    let st = sim.stiffness();
    // The smoothed Coulomb slope of joint 6 over its link-only inertia: F_c/(v_s·M₆₆) ≈
    // 0.5/(0.01 · 1.3e-4) ≈ 3.8e5 1/s dominates; "auto" takes h·ρ ≤ 1, h ≤ 2.6 µs.
    assert_eq!(st.dominant_friction_joint(), Some(6), "{st:?}");
    assert!(
        st.spectral_radius > 3e5 && st.spectral_radius < 6e5,
        "{st:?}"
    );
    let n = sim.substeps();
    let h_rho = sim::stiffness::RK4_ACCURATE_H_RHO;
    assert!(f64::from(n) * h_rho >= st.spectral_radius * 1e-3, "{n}");
    assert!(
        f64::from(n - 1) * h_rho < st.spectral_radius * 1e-3,
        "{n} is not the smallest"
    );
    // The geared wrist (armature 0.12 kg·m²) under its own friction: ρ ≈ 1.9e3 1/s, 2 substeps.
    let geared = Simulation::new(
        &Scenario::load_for(
            "paper",
            Some(sim::config::RobotName::Generated(
                sim::config::GeneratedRobot::Ur5Geared,
            )),
        )
        .unwrap(),
    )
    .unwrap();
    assert_eq!(geared.substeps(), 2, "{:?}", geared.stiffness());
    // The nominal plant without friction is not stiff at 1 kHz.
    let paper = Simulation::new(&Scenario::load("paper").unwrap()).unwrap();
    assert_eq!(paper.substeps(), 1);
}

#[test]
fn an_unstable_explicit_substep_count_is_refused_naming_the_key() {
    let text = sim::config::BUILTIN_SCENARIOS
        .iter()
        .find(|(n, _)| *n == "friction")
        .unwrap()
        .1
        .replace("[timing]\nsubsteps = \"auto\"", "[timing]\nsubsteps = 4");
    let sc = Scenario::from_toml_str(&text, "f.toml", "f", None).unwrap();
    let err = Simulation::new(&sc).unwrap_err().to_string();
    assert!(
        err.contains("f.toml") && err.contains("timing.substeps") && err.contains("joint 6"),
        "{err}"
    );
    // Allowed explicitly, it runs, with a warning that names the key.
    let mut sc = sc;
    sc.timing.allow_unstable = true;
    sc.duration = 0.01;
    let sim = Simulation::new(&sc).unwrap();
    assert_eq!(sim.substeps(), 4);
    assert!(sim.warnings()[0].contains("timing.substeps"));
    let _ = sim.run(&sc.controller, &mut NoSink, &mut |_| {}).unwrap();
}

#[test]
fn the_check_detects_an_unconverged_integration() {
    // 4 substeps on the stiff wrist (allowed with a warning) is the README's old friction setup:
    // its results differ from the converged ones by far more than the rounding floor.
    let text = sim::config::BUILTIN_SCENARIOS
        .iter()
        .find(|(n, _)| *n == "friction")
        .unwrap()
        .1
        .replace(
            "[timing]\nsubsteps = \"auto\"",
            "[timing]\nsubsteps = 4\nallow-unstable = true",
        );
    let mut sc = Scenario::from_toml_str(&text, "f.toml", "f", None).unwrap();
    sc.duration = 1.0;
    let sim = Simulation::new(&sc).unwrap();
    let report = sim
        .check_convergence(&sc.controller, DEFAULT_CONVERGENCE_TOLERANCE)
        .unwrap();
    assert!(!report.converged, "{report}");
}

#[test]
fn every_law_of_the_paper_comparison_converges_on_both_plants() {
    use sim::config::{GeneratedRobot, RobotName};
    for robot in [
        RobotName::Generated(GeneratedRobot::Ur5),
        RobotName::Generated(GeneratedRobot::Ur5Geared),
    ] {
        for preset in [controllers::Preset::Paper, controllers::Preset::Tuned] {
            let mut sc = Scenario::load_for("paper", Some(robot)).unwrap();
            sc.set_compare_preset(preset);
            let sim = Simulation::new(&sc).unwrap();
            for run in &sc.compare {
                let report = sim
                    .check_convergence(run, DEFAULT_CONVERGENCE_TOLERANCE)
                    .unwrap();
                eprintln!("{} {preset}: {report}", robot.name());
                assert!(report.converged, "{} {preset}: {report}", robot.name());
            }
        }
    }
}
