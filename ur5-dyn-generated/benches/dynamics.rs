//! Generated versus recursive dynamics of the UR5 on the same pre-generated random states.
//!
//! "generated" is the flat code of this crate; "recursive" is `codegen::NumericModel`, the
//! optimised numeric Newton–Euler / composite-rigid-body reference on fixed-size arrays.
//! The `parametric_*` groups compare the parametric functions (their coefficients of β
//! computed once at run time, both families) with the fixed ones. The `lanes_*` groups evaluate 8 states per iteration as 8 scalar calls,
//! 2 calls over `wide::f64x4` and 1 over `wide::f64x8` (states packed into lanes beforehand),
//! so the time per iteration divided by 8 is the time per state. Run: `cargo bench -p
//! ur5-dyn-generated --bench dynamics` (add `-- parametric` or `-- lanes` for those groups only).

use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use ur5_dyn_generated::ur5;
use wide::{f64x4, f64x8};

const STATES: usize = 1024;

struct State {
    q: [f64; 6],
    qd: [f64; 6],
    qdd: [f64; 6],
    tau: [f64; 6],
}

fn states() -> Vec<State> {
    let mut x = 0x2545_F491_4F6C_DD1Du64;
    let mut next = move |scale: f64| {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        scale * ((x >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0)
    };
    (0..STATES)
        .map(|_| State {
            q: std::array::from_fn(|_| next(std::f64::consts::PI)),
            qd: std::array::from_fn(|_| next(2.0)),
            qdd: std::array::from_fn(|_| next(5.0)),
            tau: std::array::from_fn(|_| next(20.0)),
        })
        .collect()
}

/// Two implementations of one function, `labels.0` and `labels.1`, in one criterion group.
fn bench_two<R>(
    c: &mut Criterion,
    name: &str,
    labels: (&str, &str),
    states: &[State],
    first: impl Fn(&State) -> R,
    second: impl Fn(&State) -> R,
) {
    bench_each(c, name, states, &[(labels.0, &first), (labels.1, &second)]);
}

/// Generated versus recursive.
fn bench_pair<R>(
    c: &mut Criterion,
    name: &str,
    states: &[State],
    generated: impl Fn(&State) -> R,
    recursive: impl Fn(&State) -> R,
) {
    bench_two(
        c,
        name,
        ("generated", "recursive"),
        states,
        generated,
        recursive,
    );
}

/// A labelled implementation of a function of a state.
type Implementation<'a, R> = (&'a str, &'a dyn Fn(&State) -> R);

/// Implementations of one function, one criterion function per `(label, implementation)`, in
/// one group.
fn bench_each<R>(
    c: &mut Criterion,
    name: &str,
    states: &[State],
    implementations: &[Implementation<'_, R>],
) {
    let mut group = c.benchmark_group(name);
    for (label, f) in implementations {
        let mut i = 0usize;
        group.bench_function(*label, |b| {
            b.iter(|| {
                i = (i + 1) % STATES;
                black_box(f(black_box(&states[i])))
            })
        });
    }
    group.finish();
}

/// Parametric (coefficients of the nominal β computed once, beforehand) versus fixed generated
/// code: groups `parametric_NAME`, functions `fixed`, `general` (`…_p`) and `sparse`
/// (`…_ps`); and the once-per-β cost, group `parametric_coefficients`.
fn parametric(c: &mut Criterion) {
    let s = states();
    let beta = &ur5::NOMINAL_BASE_PARAMETERS;
    let k = &ur5::parametric_coefficients::<f64>(beta);
    let ks = &ur5::sparse_parametric_coefficients::<f64>(beta);
    bench_each(
        c,
        "parametric_inverse_dynamics",
        &s,
        &[
            ("fixed", &|x| ur5::inverse_dynamics(&x.q, &x.qd, &x.qdd)),
            ("general", &|x| {
                ur5::inverse_dynamics_p(black_box(k), &x.q, &x.qd, &x.qdd)
            }),
            ("sparse", &|x| {
                ur5::inverse_dynamics_ps(black_box(ks), &x.q, &x.qd, &x.qdd)
            }),
        ],
    );
    bench_each(
        c,
        "parametric_bias",
        &s,
        &[
            ("fixed", &|x| ur5::bias(&x.q, &x.qd)),
            ("general", &|x| ur5::bias_p(black_box(k), &x.q, &x.qd)),
            ("sparse", &|x| ur5::bias_ps(black_box(ks), &x.q, &x.qd)),
        ],
    );
    bench_each(
        c,
        "parametric_forward_dynamics",
        &s,
        &[
            ("fixed", &|x| ur5::forward_dynamics(&x.q, &x.qd, &x.tau)),
            ("general", &|x| {
                ur5::forward_dynamics_p(black_box(k), &x.q, &x.qd, &x.tau)
            }),
            ("sparse", &|x| {
                ur5::forward_dynamics_ps(black_box(ks), &x.q, &x.qd, &x.tau)
            }),
        ],
    );
    bench_each(
        c,
        "parametric_mass_matrix",
        &s,
        &[
            ("fixed", &|x| ur5::mass_matrix(&x.q)),
            ("general", &|x| ur5::mass_matrix_p(black_box(k), &x.q)),
            ("sparse", &|x| ur5::mass_matrix_ps(black_box(ks), &x.q)),
        ],
    );
    bench_each(
        c,
        "parametric_mass_matrix_and_bias",
        &s,
        &[
            ("fixed", &|x| ur5::mass_matrix_and_bias(&x.q, &x.qd)),
            ("general", &|x| {
                ur5::mass_matrix_and_bias_p(black_box(k), &x.q, &x.qd)
            }),
            ("sparse", &|x| {
                ur5::mass_matrix_and_bias_ps(black_box(ks), &x.q, &x.qd)
            }),
        ],
    );
    let mut group = c.benchmark_group("parametric_coefficients");
    group.bench_function("general", |b| {
        b.iter(|| ur5::parametric_coefficients::<f64>(black_box(beta)))
    });
    group.bench_function("sparse", |b| {
        b.iter(|| ur5::sparse_parametric_coefficients::<f64>(black_box(beta)))
    });
    group.finish();
}

/// The same arm generated from `robots/ur5.urdf` versus from `robots/ur5.toml`: groups
/// `urdf_NAME`, functions `dh` and `urdf`.
fn urdf(c: &mut Criterion) {
    use ur5_dyn_generated::ur5_urdf;
    let s = states();
    bench_two(
        c,
        "urdf_forward_dynamics",
        ("dh", "urdf"),
        &s,
        |x| ur5::forward_dynamics(&x.q, &x.qd, &x.tau),
        |x| ur5_urdf::forward_dynamics(&x.q, &x.qd, &x.tau),
    );
    bench_two(
        c,
        "urdf_mass_matrix_and_bias",
        ("dh", "urdf"),
        &s,
        |x| ur5::mass_matrix_and_bias(&x.q, &x.qd),
        |x| ur5_urdf::mass_matrix_and_bias(&x.q, &x.qd),
    );
    bench_two(
        c,
        "urdf_inverse_dynamics",
        ("dh", "urdf"),
        &s,
        |x| ur5::inverse_dynamics(&x.q, &x.qd, &x.qdd),
        |x| ur5_urdf::inverse_dynamics(&x.q, &x.qd, &x.qdd),
    );
    bench_two(
        c,
        "urdf_gravity",
        ("dh", "urdf"),
        &s,
        |x| ur5::gravity(&x.q),
        |x| ur5_urdf::gravity(&x.q),
    );
}

fn dynamics(c: &mut Criterion) {
    let robot =
        codegen::Robot::from_toml_str(ur5::ROBOT_TOML, "robots/ur5.toml").expect("valid robot");
    let reference = codegen::NumericModel::new(&robot);
    let r = &reference;
    let s = states();
    bench_pair(
        c,
        "gravity",
        &s,
        |x| ur5::gravity(&x.q),
        |x| r.gravity(&x.q),
    );
    bench_pair(
        c,
        "coriolis",
        &s,
        |x| ur5::coriolis(&x.q, &x.qd),
        |x| r.coriolis(&x.q, &x.qd),
    );
    bench_pair(
        c,
        "bias",
        &s,
        |x| ur5::bias(&x.q, &x.qd),
        |x| r.bias(&x.q, &x.qd),
    );
    bench_pair(
        c,
        "mass_matrix",
        &s,
        |x| ur5::mass_matrix(&x.q),
        |x| r.mass_matrix(&x.q),
    );
    bench_pair(
        c,
        "inverse_dynamics",
        &s,
        |x| ur5::inverse_dynamics(&x.q, &x.qd, &x.qdd),
        |x| r.inverse_dynamics(&x.q, &x.qd, &x.qdd),
    );
    bench_pair(
        c,
        "mass_matrix_and_bias",
        &s,
        |x| ur5::mass_matrix_and_bias(&x.q, &x.qd),
        |x| r.mass_matrix_and_bias(&x.q, &x.qd),
    );
    bench_pair(
        c,
        "forward_dynamics",
        &s,
        |x| ur5::forward_dynamics(&x.q, &x.qd, &x.tau),
        |x| r.forward_dynamics(&x.q, &x.qd, &x.tau),
    );
    bench_pair(
        c,
        "sincos6",
        &s,
        |x| x.q.map(ur5_dyn_generated::sin_cos_f64),
        |x| x.q.map(f64::sin_cos),
    );
}

/// 8 consecutive states packed into lanes: (q, q̇, q̈, τ) for 2 × f64x4 and 1 × f64x8.
struct Packed {
    x4: Vec<[[f64x4; 6]; 4]>,
    x8: Vec<[[f64x8; 6]; 4]>,
}

fn packed(states: &[State]) -> Packed {
    let field = |s: &State, f: usize| match f {
        0 => s.q,
        1 => s.qd,
        2 => s.qdd,
        _ => s.tau,
    };
    let x4 = states
        .chunks(4)
        .map(|c| {
            std::array::from_fn(|f| {
                std::array::from_fn(|j| f64x4::new(std::array::from_fn(|k| field(&c[k], f)[j])))
            })
        })
        .collect();
    let x8 = states
        .chunks(8)
        .map(|c| {
            std::array::from_fn(|f| {
                std::array::from_fn(|j| f64x8::new(std::array::from_fn(|k| field(&c[k], f)[j])))
            })
        })
        .collect();
    Packed { x4, x8 }
}

/// One function over 8 states: scalar ×8, f64x4 ×2, f64x8 ×1.
fn bench_lanes<R1, R4, R8>(
    c: &mut Criterion,
    name: &str,
    s: &[State],
    p: &Packed,
    scalar: impl Fn(&State) -> R1,
    x4: impl Fn(&[[f64x4; 6]; 4]) -> R4,
    x8: impl Fn(&[[f64x8; 6]; 4]) -> R8,
) {
    let mut group = c.benchmark_group(format!("lanes_{name}"));
    group.throughput(Throughput::Elements(8));
    let mut i = 0usize;
    group.bench_function("scalar", |b| {
        b.iter(|| {
            i = (i + 8) % STATES;
            for k in 0..8 {
                black_box(scalar(black_box(&s[i + k])));
            }
        })
    });
    let mut i = 0usize;
    group.bench_function("f64x4", |b| {
        b.iter(|| {
            i = (i + 2) % p.x4.len();
            black_box(x4(black_box(&p.x4[i])));
            black_box(x4(black_box(&p.x4[i + 1])));
        })
    });
    let mut i = 0usize;
    group.bench_function("f64x8", |b| {
        b.iter(|| {
            i = (i + 1) % p.x8.len();
            black_box(x8(black_box(&p.x8[i])));
        })
    });
    group.finish();
}

fn lanes(c: &mut Criterion) {
    let s = states();
    let p = packed(&s);
    bench_lanes(
        c,
        "forward_dynamics",
        &s,
        &p,
        |x| ur5::forward_dynamics(&x.q, &x.qd, &x.tau),
        |x| ur5::forward_dynamics(&x[0], &x[1], &x[3]),
        |x| ur5::forward_dynamics(&x[0], &x[1], &x[3]),
    );
    bench_lanes(
        c,
        "mass_matrix_and_bias",
        &s,
        &p,
        |x| ur5::mass_matrix_and_bias(&x.q, &x.qd),
        |x| ur5::mass_matrix_and_bias(&x[0], &x[1]),
        |x| ur5::mass_matrix_and_bias(&x[0], &x[1]),
    );
    bench_lanes(
        c,
        "inverse_dynamics",
        &s,
        &p,
        |x| ur5::inverse_dynamics(&x.q, &x.qd, &x.qdd),
        |x| ur5::inverse_dynamics(&x[0], &x[1], &x[2]),
        |x| ur5::inverse_dynamics(&x[0], &x[1], &x[2]),
    );
    bench_lanes(
        c,
        "gravity",
        &s,
        &p,
        |x| ur5::gravity(&x.q),
        |x| ur5::gravity(&x[0]),
        |x| ur5::gravity(&x[0]),
    );
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(30).warm_up_time(std::time::Duration::from_millis(500)).measurement_time(std::time::Duration::from_secs(2));
    targets = dynamics, parametric, lanes, urdf
}
criterion_main!(benches);
