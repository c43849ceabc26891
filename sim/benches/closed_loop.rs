//! Closed-loop throughput of each controller on the `paper` scenario at 1 kHz (ZOH + RK4,
//! metrics included, no file output): one iteration simulates 1 s, so the reported time per
//! iteration is the inverse of the real-time factor (e.g. 0.5 ms ⇔ 2000× real time). The
//! `_mismatch` and `_payload` groups do the same for those scenarios, whose plants run on the
//! parametric generated code.
//!
//! The batched groups run 4 or 8 such runs in SIMD lanes per iteration (`simulate_batch`):
//! criterion's throughput (elements/s) is then the aggregate real-time factor of one core —
//! on the nominal plant (the fixed generated code) and on eight perturbed plants (the
//! parametric code, a β per lane, as in `monte-carlo-params`).

use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use sim::batch::{BatchMember, simulate_batch};
use sim::config::{Mismatch, Scenario};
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

    // the scenarios whose plant differs from the controllers' model: the parametric code
    for name in ["mismatch", "payload"] {
        let mut varied = Scenario::load(name).expect("built-in scenario");
        varied.duration = 1.0;
        let simulation = Simulation::new(&varied).expect("built-in scenario builds");
        let mut group = c.benchmark_group(format!("closed_loop_1s_at_1kHz_{name}"));
        for run in &varied.compare {
            let mut controller = simulation.build_controller(run).expect("preset builds");
            group.bench_function(run.label.as_str(), |b| {
                b.iter(|| {
                    let r = simulation
                        .run_with(run, controller.as_mut(), &mut NoSink, &mut |_| {})
                        .expect("runs");
                    black_box(r.metrics.rms_error)
                })
            });
        }
        group.finish();
    }

    // eight perturbed plants: link masses and inertias scaled by 1 ± 0.15
    let perturbed: Vec<Simulation> = (0..8)
        .map(|k| {
            let mut s = scenario.clone();
            let f = |j: usize| 1.0 + 0.15 * ((3 * k + j) as f64).sin();
            s.mismatch = Some(Mismatch::link_scaling(
                std::array::from_fn(f),
                std::array::from_fn(|j| f(j + 7)),
            ));
            Simulation::new(&s).expect("perturbed paper scenario builds")
        })
        .collect();
    let nominal: Vec<&Simulation> = vec![&sim; 8];
    let perturbed: Vec<&Simulation> = perturbed.iter().collect();
    for (plants, sims) in [("nominal", &nominal), ("perturbed", &perturbed)] {
        for lanes in [4usize, 8] {
            let mut group = c.benchmark_group(format!("closed_loop_batch_{plants}_x{lanes}"));
            group.throughput(Throughput::Elements(lanes as u64));
            for run in &scenario.compare {
                let members: Vec<BatchMember<'_>> = sims[..lanes]
                    .iter()
                    .map(|&simulation| BatchMember { simulation, run })
                    .collect();
                group.bench_function(run.label.as_str(), |b| {
                    b.iter(|| {
                        let r = if lanes == 4 {
                            simulate_batch::<wide::f64x4>(&members)
                        } else {
                            simulate_batch::<wide::f64x8>(&members)
                        }
                        .expect("runs");
                        black_box(r[0].metrics.rms_error)
                    })
                });
            }
            group.finish();
        }
    }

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
    // the first Runge–Kutta stage's solve with the controller's M̂, ĥ: the model's own (the
    // generated code's, M's structural entries folded) against the full tip-first solve
    let (m, h) = model.mass_matrix_and_bias(&q, &qd);
    g.bench_function("accelerations", |b| {
        b.iter(|| model.accelerations(black_box(&m), black_box(&tau), black_box(&h)))
    });
    g.bench_function("accelerations_full_solve", |b| {
        b.iter(|| sim::mass_solve::accelerations(black_box(&m), black_box(&tau), black_box(&h)))
    });
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20).warm_up_time(std::time::Duration::from_millis(500)).measurement_time(std::time::Duration::from_secs(2));
    targets = closed_loop
}
criterion_main!(benches);
