//! Every built-in scenario loads, builds its plant and reference, and runs its controller for a
//! few samples; `sim list` shows them all.

use std::process::Command;

use sim::config::{BUILTIN_SCENARIOS, GeneratedRobot, Scenario};
use sim::simulate::{NoSink, Simulation};

#[test]
fn every_builtin_scenario_builds_and_starts() {
    for (name, _) in BUILTIN_SCENARIOS {
        let mut sc = Scenario::load(name).unwrap_or_else(|e| panic!("{name}: {e}"));
        sc.duration = 0.005;
        sc.window_start = 0.0;
        let sim = Simulation::new(&sc).unwrap_or_else(|e| panic!("{name}: {e}"));
        for run in std::iter::once(&sc.controller).chain(&sc.compare) {
            let r = sim
                .run(run, &mut NoSink, &mut |_| {})
                .unwrap_or_else(|e| panic!("{name}/{}: {e}", run.label));
            assert!(r.facts.controller_steps >= 1, "{name}/{}", run.label);
        }
    }
}

#[test]
fn sim_list_names_every_builtin_scenario_robot_and_law() {
    let out = Command::new(env!("CARGO_BIN_EXE_sim"))
        .arg("list")
        .output()
        .unwrap();
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    for (name, _) in BUILTIN_SCENARIOS {
        assert!(text.contains(name), "{name} missing");
    }
    for word in [
        "ur5-paper",
        "ur5-geared",
        "computed-torque",
        "smc",
        "ntsm",
        "fgstsm",
    ] {
        assert!(text.contains(word), "{word} missing");
    }
}

#[test]
fn tuned_presets_are_designed_from_each_robots_own_bound() {
    use sim::config::{GeneratedRobot, RobotName};
    // ur5: the derived basis is the documented TUNED_K1 (rounded there to 2–3 digits).
    let k = RobotName::Generated(GeneratedRobot::Ur5).tuned_k1();
    for (a, b) in k.iter().zip(&controllers::TUNED_K1) {
        assert!(
            (a - b).abs() <= 0.02 * b,
            "{k:?} vs {:?}",
            controllers::TUNED_K1
        );
    }
    // ur5-geared: the rotor inertia makes the wrist's inertia-normalised bound about three
    // orders of magnitude smaller, even with the file's own friction added to τ̄ (the
    // controllers' model has none): measured (30.4, 14.5, 21.6, 35.2, 32.2, 26.4) rad/s².
    let g = RobotName::Generated(GeneratedRobot::Ur5Geared).tuned_k1();
    assert!(g[5] < 0.02 * k[5], "{g:?}");
    // The friction part dominates the geared arm's τ̄: without it the basis would be below
    // 1.25·d̄(τ̄/2) ≈ 1.25·(7.2, 4.6, 8.0, 4.7, 4.4, 4.1)/2 ≈ (4.5, 2.9, 5.0, 2.9, 2.8, 2.6).
    assert!(g.iter().all(|&x| x > 10.0), "{g:?}");
    assert!(g.iter().zip(&k).all(|(g, k)| g < k), "{g:?} vs {k:?}");
    // The scenario's robot decides the tuned gains, also when `--robot` replaces it.
    let sc = Scenario::load_for(
        "paper",
        Some(RobotName::Generated(GeneratedRobot::Ur5Geared)),
    )
    .unwrap();
    let mut sc2 = sc.clone();
    sc2.set_controller_preset(controllers::Law::Smc, controllers::Preset::Tuned);
    match &sc2.controller.config {
        controllers::ControllerConfig::Smc(gains) => assert_eq!(gains.k1, g),
        other => panic!("{other:?}"),
    }
}

#[test]
fn the_geared_robot_carries_its_friction_into_the_plant() {
    use sim::config::RobotName;
    let f = RobotName::Generated(GeneratedRobot::Ur5Geared)
        .file_friction()
        .expect("ur5-geared has friction");
    assert_eq!(f.viscous[0], 10.378);
    assert_eq!(f.coulomb[5], 2.329);
    assert!(
        RobotName::Generated(GeneratedRobot::Ur5)
            .file_friction()
            .is_none()
    );
    let sc = Scenario::load_for(
        "paper",
        Some(RobotName::Generated(GeneratedRobot::Ur5Geared)),
    )
    .unwrap();
    let sim = Simulation::new(&sc).unwrap();
    assert_eq!(sim.plant().friction, Some(f));
    // The armature makes the geared wrist far less stiff than the link-only one under the same
    // friction (F_c/(v_s·M_jj)): ≈ 2.3/(0.01·0.12) ≈ 1.9e3 1/s, so 1 kHz RK4 needs 1–2 substeps.
    assert!(
        sim.stiffness().spectral_radius < 1e4,
        "{:?}",
        sim.stiffness()
    );
    assert!(sim.substeps() <= 5);
}

#[test]
fn every_compiled_in_robot_names_the_file_it_was_generated_from() {
    let workspace = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    for r in GeneratedRobot::ALL {
        let text = std::fs::read_to_string(workspace.join(r.file()))
            .unwrap_or_else(|e| panic!("{}: {e}", r.file()));
        assert_eq!(
            text,
            r.robot_file_text(),
            "{} is the text compiled into {}",
            r.file(),
            r.name()
        );
        assert_eq!(r.base_parameter_count(), r.nominal_base_parameters().len());
    }
}
