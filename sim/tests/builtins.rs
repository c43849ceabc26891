//! Every built-in scenario loads, builds its plant and reference, and runs its controller for a
//! few samples; `sim list` shows them all.

use std::process::Command;

use sim::config::{BUILTIN_SCENARIOS, Scenario};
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
    for word in ["ur5-paper", "computed-torque", "smc", "ntsm", "fgstsm"] {
        assert!(text.contains(word), "{word} missing");
    }
}
