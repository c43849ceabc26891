//! Parametric (base parameters β as a runtime argument) versus fixed-parameter generated
//! dynamics of the UR5, on the same pre-generated random states, β = the nominal base
//! parameters. Run: `cargo bench -p ur5-dyn-generated --bench parametric`.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use ur5_dyn_generated::ur5;

const STATES: usize = 1024;

type V6 = [f64; 6];

fn states() -> Vec<(V6, V6, V6, V6)> {
    let mut x = 0x2545_F491_4F6C_DD1Du64;
    let mut next = move |scale: f64| {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        scale * ((x >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0)
    };
    (0..STATES)
        .map(|_| {
            (
                std::array::from_fn(|_| next(std::f64::consts::PI)),
                std::array::from_fn(|_| next(2.0)),
                std::array::from_fn(|_| next(5.0)),
                std::array::from_fn(|_| next(20.0)),
            )
        })
        .collect()
}

fn pair<R>(
    c: &mut Criterion,
    name: &str,
    s: &[(V6, V6, V6, V6)],
    fixed: impl Fn(&(V6, V6, V6, V6)) -> R,
    parametric: impl Fn(&(V6, V6, V6, V6)) -> R,
) {
    let mut group = c.benchmark_group(name);
    let mut i = 0usize;
    group.bench_function("fixed", |b| {
        b.iter(|| {
            i = (i + 1) % STATES;
            black_box(fixed(black_box(&s[i])))
        })
    });
    let mut i = 0usize;
    group.bench_function("parametric", |b| {
        b.iter(|| {
            i = (i + 1) % STATES;
            black_box(parametric(black_box(&s[i])))
        })
    });
    group.finish();
}

fn parametric(c: &mut Criterion) {
    let s = states();
    let beta = ur5::NOMINAL_BASE_PARAMETERS;
    let b = &beta;
    pair(
        c,
        "inverse_dynamics",
        &s,
        |x| ur5::inverse_dynamics(&x.0, &x.1, &x.2),
        |x| ur5::inverse_dynamics_p(black_box(b), &x.0, &x.1, &x.2),
    );
    pair(
        c,
        "mass_matrix",
        &s,
        |x| ur5::mass_matrix(&x.0),
        |x| ur5::mass_matrix_p(black_box(b), &x.0),
    );
    pair(
        c,
        "bias",
        &s,
        |x| ur5::bias(&x.0, &x.1),
        |x| ur5::bias_p(black_box(b), &x.0, &x.1),
    );
    pair(
        c,
        "mass_matrix_and_bias",
        &s,
        |x| ur5::mass_matrix_and_bias(&x.0, &x.1),
        |x| ur5::mass_matrix_and_bias_p(black_box(b), &x.0, &x.1),
    );
    pair(
        c,
        "forward_dynamics",
        &s,
        |x| ur5::forward_dynamics(&x.0, &x.1, &x.3),
        |x| ur5::forward_dynamics_p(black_box(b), &x.0, &x.1, &x.3),
    );
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(50).warm_up_time(std::time::Duration::from_millis(500)).measurement_time(std::time::Duration::from_secs(2));
    targets = parametric
}
criterion_main!(benches);
