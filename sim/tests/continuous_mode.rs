//! Continuous mode (controller inside the Dormand–Prince right-hand side): a smooth law
//! integrates with step statistics; the non-Lipschitz NTSM stops with a step-size collapse
//! instead of running for hours (docs/controllers.md §2 numerics, item 3); the FGSTSM law's
//! ṡ filter is integrated with the plant, so rejected steps and stage evaluations leave no
//! trace.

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
        r.metrics.max_error.unwrap().iter().all(|e| *e < 1e-9),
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

/// Records q and the scheduled k1 at every sample.
#[derive(Default)]
struct Record(Vec<([f64; 6], [f64; 6])>);

impl sim::simulate::SampleSink for Record {
    fn record(&mut self, s: &sim::simulate::Sample) -> Result<(), sim::SimError> {
        self.0.push((s.q, s.signals.k1));
        Ok(())
    }
}

#[test]
fn rejected_steps_leave_no_trace_in_the_fgstsm_filter() {
    // The tuned FGSTSM is Lipschitz (ε-regularised), so continuous mode integrates it. From an
    // offset start the scheduler moves k1 across its range.
    let mut sc = scenario(Law::Fgstsm);
    sc.set_controller_preset(Law::Fgstsm, Preset::Tuned);
    sc.duration = 0.2;
    sc.initial_offset = [0.02, -0.02, 0.02, -0.02, 0.02, -0.02];
    let run = |initial_step: f64| {
        let mut s = sc.clone();
        s.timing.dopri.initial_step = initial_step;
        let sim = Simulation::new(&s).unwrap();
        let mut rec = Record::default();
        let r = sim.run(&s.controller, &mut rec, &mut |_| {}).unwrap();
        assert!(r.stop.is_none(), "{:?}", r.stop);
        (rec.0, r.facts.adaptive.unwrap())
    };
    // A first step of a whole sample period is rejected several times; a tiny one never is.
    let (a, stats_a) = run(1e-3);
    let (b, stats_b) = run(1e-7);
    assert!(
        stats_a.rejected > stats_b.rejected,
        "{stats_a:?} vs {stats_b:?}"
    );
    let k1_range = controllers::TUNED_K1.map(|k| k * (1.0 - 1.0 / 3.0));
    let mut max_dq = 0.0_f64;
    let mut max_dk1 = 0.0_f64;
    let mut k1_moved = 0.0_f64;
    for ((qa, ka), (qb, kb)) in a.iter().zip(&b) {
        for i in 0..6 {
            max_dq = max_dq.max((qa[i] - qb[i]).abs());
            max_dk1 = max_dk1.max((ka[i] - kb[i]).abs() / k1_range[i]);
        }
        k1_moved = k1_moved.max((ka[0] - a[0].1[0]).abs());
    }
    // The two runs differ only by the integrator's step sequence: tolerance-level differences
    // (rtol 1e-8), not the up-to-50 %-of-the-gain-range jumps of a filter advanced per call.
    assert!(max_dq < 1e-7, "max |Δq| = {max_dq:e}");
    assert!(max_dk1 < 1e-4, "max |Δk1|/range = {max_dk1:e}");
    assert!(
        k1_moved > 0.05 * k1_range[0],
        "the scheduler did not move: {k1_moved}"
    );
}
