//! The study's comparison on the `paper` scenario (N0, nominal model): the chattering claim and
//! convergence of every controller to the hold position, asserted on the metrics.

use controllers::DOF;
use sim::config::Scenario;
use sim::simulate::{NoSink, RunResult, Sample, SampleSink, Simulation};

struct Last(Option<Sample>);

impl SampleSink for Last {
    fn record(&mut self, s: &Sample) -> Result<(), sim::SimError> {
        self.0 = Some(*s);
        Ok(())
    }
}

fn run_all(scenario: &Scenario) -> Vec<(RunResult, Sample)> {
    let sim = Simulation::new(scenario).expect("scenario builds");
    scenario
        .compare
        .iter()
        .map(|run| {
            let mut last = Last(None);
            let r = sim.run(run, &mut last, &mut |_| {}).expect("run completes");
            (r, last.0.expect("at least one sample"))
        })
        .collect()
}

fn by_label<'a>(runs: &'a [(RunResult, Sample)], label: &str) -> &'a RunResult {
    &runs
        .iter()
        .find(|(r, _)| r.label == label)
        .expect("label present")
        .0
}

#[test]
fn fgstsm_chatters_less_than_smc_sgn_on_the_paper_scenario() {
    let scenario = Scenario::load("paper").unwrap();
    let runs = run_all(&scenario);
    let smc = by_label(&runs, "smc");
    let fgstsm = by_label(&runs, "fgstsm");
    // The paper preset's SMC uses the discontinuous sgn (the study's chattering figure).
    assert!(matches!(
        scenario.compare.iter().find(|r| r.label == "smc").unwrap().config,
        controllers::ControllerConfig::Smc(ref g) if g.switching == controllers::Switching::Sgn
    ));
    assert!(smc.stop.is_none() && fgstsm.stop.is_none());
    // Measured: total variation 2.79e5 vs 1.32e4 N·m (ratio 21.1), high-frequency RMS 136 vs
    // 6.5 N·m (ratio 21.0). Require an order of magnitude, so losing half the gap fails.
    let tv_ratio = smc.metrics.chattering_index.unwrap() / fgstsm.metrics.chattering_index.unwrap();
    assert!(
        tv_ratio >= 10.0,
        "TV: smc {} / fgstsm {} = {tv_ratio:.1} < 10",
        smc.metrics.chattering_index.unwrap(),
        fgstsm.metrics.chattering_index.unwrap()
    );
    let hf_ratio = smc.metrics.hf_total.unwrap() / fgstsm.metrics.hf_total.unwrap();
    assert!(
        hf_ratio >= 10.0,
        "HF: smc {} / fgstsm {} = {hf_ratio:.1} < 10",
        smc.metrics.hf_total.unwrap(),
        fgstsm.metrics.hf_total.unwrap()
    );
}

/// Every law at the paper gains ends at the hold position q_f: within 0.15 mrad per joint at
/// t_end (≈ 0.06–0.14 mm at the flange for the UR5's 0.4–0.9 m reach), at rest within
/// 0.03 rad/s. Measured: largest end error 4.6e-5 rad (FGSTSM joint 1; hold RMS errors are
/// ≤ 9.6e-5 rad), largest end speed 9.6e-3 rad/s (SMC's sgn chattering); both bounds are
/// about 3× that. N0 starts on the reference, so this checks tracking plus settling, not
/// reaching.
#[test]
fn every_controller_converges_to_the_hold_position() {
    let scenario = Scenario::load("paper").unwrap();
    let goal = scenario.trajectory.goal;
    for (r, last) in run_all(&scenario) {
        assert!(r.stop.is_none(), "{}: {:?}", r.label, r.stop);
        assert!((last.t - scenario.duration).abs() < 1e-9);
        for i in 0..DOF {
            let e = (goal[i] - last.q[i]).abs();
            assert!(
                e < 1.5e-4,
                "{}: joint {} is {e} rad from q_f",
                r.label,
                i + 1
            );
            assert!(
                last.qd[i].abs() < 0.03,
                "{}: joint {} still moving at {} rad/s",
                r.label,
                i + 1,
                last.qd[i]
            );
        }
        // The reference really is the hold by then.
        assert_eq!(last.reference.q, goal);
    }
}

/// Metrics are computed over every sample and the run facts add up.
#[test]
fn run_facts_are_consistent() {
    let mut scenario = Scenario::load("paper").unwrap();
    scenario.duration = 0.5;
    let sim = Simulation::new(&scenario).unwrap();
    let r = sim
        .run(&scenario.controller, &mut NoSink, &mut |_| {})
        .unwrap();
    assert_eq!(r.facts.controller_steps, 501);
    assert_eq!(r.metrics.samples, 501);
    assert_eq!(r.facts.plant_steps, 500);
    assert_eq!(r.facts.rhs_evaluations, 2000);
    assert!(r.facts.real_time_factor > 0.0);
    assert!(r.d_bar.iter().all(|d| *d > 0.0));
}
