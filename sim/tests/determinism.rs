//! Identical seeds give identical results, bit for bit; different seeds give different noise.

use sim::config::Scenario;
use sim::simulate::{Sample, SampleSink, Simulation};

#[derive(Default)]
struct All(Vec<Sample>);

impl SampleSink for All {
    fn record(&mut self, s: &Sample) -> Result<(), sim::SimError> {
        self.0.push(*s);
        Ok(())
    }
}

fn run(seed: u64) -> (Vec<Sample>, sim::simulate::RunResult) {
    let mut scenario = Scenario::load("noise").unwrap();
    scenario.duration = 0.5;
    scenario.seed = seed;
    // Band-limited disturbance noise is seeded too.
    scenario.disturbance = Some(sim::config::DisturbanceSpec::Noise {
        rms: [1.0, 1.0, 1.0, 0.01, 0.01, 0.01],
        bandwidth: 20.0,
        components: 16,
    });
    let sim = Simulation::new(&scenario).unwrap();
    let mut all = All::default();
    let r = sim
        .run(&scenario.controller, &mut all, &mut |_| {})
        .unwrap();
    (all.0, r)
}

#[test]
fn identical_seeds_give_identical_runs() {
    let (a, ra) = run(42);
    let (b, rb) = run(42);
    assert_eq!(a.len(), b.len());
    assert!(a == b, "samples differ");
    assert_eq!(ra.metrics, rb.metrics);
}

#[test]
fn different_seeds_give_different_runs() {
    let (a, _) = run(1);
    let (b, _) = run(2);
    assert!(a.iter().zip(&b).any(|(x, y)| x.tau != y.tau));
}
