//! Continuous mode (controller inside the Dormand–Prince right-hand side): a smooth law
//! integrates with step statistics; the non-Lipschitz NTSM stops with a step-size collapse
//! instead of running for hours (controllers.md §2 numerics, item 3).

use controllers::{Law, Preset};
use sim::config::Scenario;
use sim::simulate::{NoSink, Simulation, StopReason};

fn scenario(law: Law) -> Scenario {
    let mut sc = Scenario::load("continuous").unwrap();
    sc.duration = 0.05;
    sc.set_controller_preset(law, Preset::Paper);
    sc
}

#[test]
fn computed_torque_integrates_adaptively_and_tracks_exactly() {
    let sc = scenario(Law::ComputedTorque);
    let sim = Simulation::new(&sc).unwrap();
    let r = sim.run(&sc.controller, &mut NoSink, &mut |_| {}).unwrap();
    assert!(r.stop.is_none(), "{:?}", r.stop);
    let stats = r.facts.adaptive.expect("adaptive statistics");
    assert!(stats.accepted >= 50 && stats.smallest_step > 0.0);
    assert_eq!(stats.rhs_evaluations, r.facts.rhs_evaluations);
    // Exact model, zero initial error, continuous computed torque: e stays at round-off.
    assert!(
        r.metrics.max_error.iter().all(|e| *e < 1e-9),
        "{:?}",
        r.metrics.max_error
    );
}

#[test]
fn ntsm_in_continuous_mode_stops_with_a_step_size_collapse() {
    let sc = scenario(Law::Ntsm);
    let sim = Simulation::new(&sc).unwrap();
    let r = sim.run(&sc.controller, &mut NoSink, &mut |_| {}).unwrap();
    match &r.stop {
        Some(StopReason::IntegratorFailed { message, .. }) => {
            assert!(message.contains("step size collapsed"), "{message}");
        }
        other => panic!("expected a step-size collapse, got {other:?}"),
    }
}
