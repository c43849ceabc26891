//! The study's open-loop checks: the zero-torque fall conserves the frictionless arm's energy to
//! the integration error (which shrinks at RK4's order when the step halves), the gravity-
//! compensated hold stays put to rounding on any arm, a wrong belief makes it drift, and energy
//! is recorded for the open-loop laws by default and for any law on request.

use sim::config::{RobotName, Scenario};
use sim::simulate::{NoSink, RunResult, Simulation};

/// The built-in scenario `name` with `edits` (from, to) applied to its text, then `tables`
/// appended.
fn scenario(name: &str, edits: &[(&str, &str)], tables: &str) -> Scenario {
    let (_, text) = sim::config::BUILTIN_SCENARIOS
        .iter()
        .find(|(n, _)| *n == name)
        .expect("built-in");
    let mut text = text.to_string();
    for (from, to) in edits {
        assert!(text.contains(from), "{name} has `{from}`");
        text = text.replace(from, to);
    }
    text.push('\n');
    text.push_str(tables);
    Scenario::from_toml_str(&text, name, name, None).unwrap_or_else(|e| panic!("{e}"))
}

fn run(sc: &Scenario) -> RunResult {
    let sim = Simulation::new(sc).unwrap_or_else(|e| panic!("{e}"));
    let r = sim
        .run(&sc.controller, &mut NoSink, &mut |_| {})
        .expect("runs");
    assert!(r.stop.is_none(), "ran to the end: {:?}", r.stop);
    r
}

fn worst_error(r: &RunResult) -> f64 {
    r.metrics
        .max_error
        .expect("computed")
        .iter()
        .fold(0.0f64, |m, e| m.max(e.abs()))
}

#[test]
fn the_free_fall_conserves_energy_to_the_integration_error() {
    let with = |n: &str| {
        run(&scenario(
            "free-fall",
            &[("substeps = 16", &format!("substeps = {n}"))],
            "",
        ))
    };
    let (coarse, fine) = (with("1"), with("4"));
    let shipped = run(&scenario("free-fall", &[], ""));
    let (ec, ef) = (
        coarse.energy.expect("recorded"),
        fine.energy.expect("recorded"),
    );
    let es = shipped.energy.expect("recorded");
    eprintln!(
        "free fall: E(0) = {} J, max T = {} J, drift {:e} J at h = 1 ms, {:e} J at h = 0.25 ms, \
         {:e} J at 1/16 ms",
        ec.initial, ec.max_kinetic, ec.max_abs_change, ef.max_abs_change, es.max_abs_change
    );
    assert!(es.relative().unwrap() < 1e-9, "{es:?}");
    // the arm falls: tens of joules move between V and T, the wrist spins
    assert!(ec.max_kinetic > 20.0, "{ec:?}");
    assert!(worst_error(&coarse) > 1.0);
    // conserved to the integration error, which shrinks at about RK4's order (4⁴ = 256)
    assert!(ec.relative().unwrap() < 2e-6, "{ec:?}");
    assert_eq!(shipped.facts.substeps, Some(16));
    assert!(
        ef.max_abs_change < ec.max_abs_change / 50.0,
        "{:e} vs {:e}",
        ef.max_abs_change,
        ec.max_abs_change
    );
}

#[test]
fn gravity_compensation_holds_any_arm_still_and_a_wrong_belief_drifts() {
    for robot in ["ur5", "ur10e", "ur3e", "ur5-urdf"] {
        let sc = Scenario::load_for(
            "gravity-hold",
            Some(RobotName::resolve(robot, None).unwrap()),
        )
        .unwrap();
        let held = run(&sc);
        let e = worst_error(&held);
        eprintln!("{robot}: gravity-compensated hold, worst |q − q_i| = {e:e} rad");
        assert!(e < 1e-10, "{robot}: {e:e}");
        let energy = held.energy.expect("recorded");
        assert!(energy.max_abs_change < 1e-9, "{robot}: {energy:?}");
    }
    // the same posture without compensation falls
    let mut sc = Scenario::load("gravity-hold").unwrap();
    sc.set_controller_preset(controllers::Law::ZeroTorque, controllers::Preset::Paper);
    assert!(worst_error(&run(&sc)) > 0.1);
    // a belief with a payload the arm does not carry: the over-compensated arm drifts
    let wrong = scenario(
        "gravity-hold",
        &[],
        "[model.payload]\nmass = 1.0\ncom = [0.0, 0.0, 0.05]\n",
    );
    let e = worst_error(&run(&wrong));
    eprintln!("hold with a 1 kg payload the arm does not have: worst error {e:e} rad");
    assert!(e > 1e-2, "{e:e}");
}

#[test]
fn energy_is_recorded_for_the_open_loop_laws_by_default_and_on_request() {
    let short = [("duration = 8.0", "duration = 0.5")];
    assert!(
        run(&scenario("paper", &short, "")).energy.is_none(),
        "not recorded for a tracking law by default"
    );
    let e = run(&scenario("paper", &short, "[output]\nenergy = true\n"))
        .energy
        .expect("recorded on request");
    // the controller does work on the arm: the energy changes, and it is finite
    assert!(
        e.max_abs_change.is_finite() && e.max_abs_change > 0.0,
        "{e:?}"
    );
    let off = scenario(
        "free-fall",
        &[("[output]\n", "[output]\nenergy = false\n")],
        "",
    );
    assert!(
        run(&off).energy.is_none(),
        "output.energy = false turns it off"
    );
}
