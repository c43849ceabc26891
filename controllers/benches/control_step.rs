//! One control step of each law (including its M̂/ĥ evaluation) against the bare fused `mass_matrix_and_bias`.
//!
//! Target (issue 3): the FGSTSM step costs at most 1.5× the fused M + h evaluation it contains.

use std::hint::black_box;

use controllers::lane::{Joints, joint_array, joints};
use controllers::{Controller, ControllerConfig, JointState, Law, Preset, Reference};
use criterion::{Criterion, criterion_group, criterion_main};
use ur5_dyn_generated::GeneratedRobot;
use ur5_dyn_generated::Real;

/// A state/reference pair near the middle of the study's move, with non-zero errors.
fn sample() -> (JointState, Reference) {
    let q = [1.8, -1.0, -0.4, 0.4, 0.6, 0.1];
    let state = JointState {
        q,
        qd: [0.5, -0.2, -0.3, -0.1, 0.05, 0.01],
    };
    let reference = Reference {
        q: q.map(|x| x + 0.003),
        qd: [0.51, -0.21, -0.29, -0.1, 0.051, 0.0],
        qdd: [0.3, -0.1, -0.2, -0.2, 0.1, 0.0],
    };
    (state, reference)
}

fn control_step(c: &mut Criterion) {
    let (state, reference) = sample();
    let mut group = c.benchmark_group("control_step");
    group.bench_function("fused mass_matrix_and_bias", |b| {
        b.iter(|| {
            ur5_dyn_generated::ur5::mass_matrix_and_bias(black_box(&state.q), black_box(&state.qd))
        })
    });
    for law in Law::ALL {
        for preset in Preset::ALL {
            let config = ControllerConfig::preset(law, preset);
            // Concrete (statically dispatched) controller over the generated model.
            let mut controller: Box<dyn Controller + Send> =
                config.build(GeneratedRobot::Ur5).unwrap();
            let mut t = 0.0;
            group.bench_function(format!("{law}/{preset}"), |b| {
                b.iter(|| {
                    t += 1e-3;
                    controller.torque(black_box(t), black_box(&state), black_box(&reference))
                })
            });
        }
    }
    group.finish();
}

/// Where a terminal-law step spends its time beyond M̂/ĥ: the per-joint elementary functions
/// (six joints each), for comparison with the reference `sig` through libm `powf`.
fn step_parts(c: &mut Criterion) {
    let ed = [0.013, -0.2, 0.0007, -0.04, 0.3, 0.00001];
    let gamma = [1.88, 1.88, 1.75, 1.65, 1.48, 1.4];
    let mut group = c.benchmark_group("step_parts");
    group.bench_function("sig_pair x6 (joints in lanes)", |b| {
        b.iter(|| {
            let (x, g) = (joints(black_box(&ed)), joints(&gamma));
            let (a, b) = controllers::sig_pair(x, g);
            joint_array(a + b)
        })
    });
    group.bench_function("sig via powf x12", |b| {
        b.iter(|| {
            let ed = black_box(&ed);
            (0..6)
                .map(|i| {
                    controllers::sig(ed[i], gamma[i]) + controllers::sig(ed[i], 2.0 - gamma[i])
                })
                .sum::<f64>()
        })
    });
    group.bench_function("tanh x6 (joints in lanes)", |b| {
        b.iter(|| {
            let x = joints(black_box(&ed));
            joint_array(controllers::tanh(x * Joints::lit(100.0)))
        })
    });
    let gains = controllers::FgstsmGains::tuned();
    let scheduler = gains.scheduler(gains.table_surface().unwrap()).unwrap();
    group.bench_function("fuzzy k1 x6", |b| {
        b.iter(|| scheduler.k1_all(black_box(&ed), black_box(&ed.map(|x| 10.0 * x))))
    });
    group.finish();
}

criterion_group!(benches, control_step, step_parts);
criterion_main!(benches);
