//! Closed-loop throughput of each controller on the `paper` scenario at 1 kHz (ZOH + RK4,
//! metrics included, no file output): one iteration simulates 1 s, so the reported time per
//! iteration is the inverse of the real-time factor (e.g. 0.5 ms ⇔ 2000× real time).

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use sim::config::Scenario;
use sim::simulate::{NoSink, Simulation};

fn closed_loop(c: &mut Criterion) {
    let mut scenario = Scenario::load("paper").expect("built-in scenario");
    scenario.duration = 1.0;
    let sim = Simulation::new(&scenario).expect("paper scenario builds");
    let mut group = c.benchmark_group("closed_loop_1s_at_1kHz");
    for run in &scenario.compare {
        let mut controller = sim.build_controller(run).expect("preset builds");
        group.bench_function(run.label.as_str(), |b| {
            b.iter(|| {
                let r = sim
                    .run_with(run, controller.as_mut(), &mut NoSink, &mut |_| {})
                    .expect("runs");
                black_box(r.metrics.rms_error)
            })
        });
    }
    group.finish();

    let model = sim.nominal().clone();
    let q = [0.3, -0.8, 0.5, 0.2, 0.4, 0.1];
    let qd = [0.1, 0.2, -0.3, 0.4, -0.5, 0.6];
    let tau = [1.0, 40.0, 10.0, 1.0, 0.5, 0.1];
    let mut g = c.benchmark_group("model");
    g.bench_function("forward_dynamics", |b| {
        b.iter(|| model.forward_dynamics(black_box(&q), black_box(&qd), black_box(&tau)))
    });
    g.bench_function("mass_matrix_and_bias", |b| {
        b.iter(|| model.mass_matrix_and_bias(black_box(&q), black_box(&qd)))
    });
    g.bench_function("forward_kinematics", |b| {
        b.iter(|| model.forward_kinematics(black_box(&q)))
    });
    g.bench_function("inverse_dynamics", |b| {
        b.iter(|| model.inverse_dynamics(black_box(&q), black_box(&qd), black_box(&tau)))
    });
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20).warm_up_time(std::time::Duration::from_millis(500)).measurement_time(std::time::Duration::from_secs(2));
    targets = closed_loop
}
criterion_main!(benches);
