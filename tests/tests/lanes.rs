//! The generated functions over SIMD lanes (`wide::f64x4`, `f64x8`; `f32x8`, `f32x16`), every
//! robot file, 1024 random states each (forward and inverse dynamics, g, M, h and the tanh
//! friction): every lane equals the scalar evaluation of its state
//! bit for bit — stricter than the 1e-14 relative the lanes are specified to. The lanes run
//! the scalar code's own operations in the same order, none fused, with sin/cos by the same
//! polynomial written lane-wise (the `wide` crate's own sin/cos uses fused multiply-adds and
//! differs from the scalar by an ulp; the runtime must not call it).

use tests::{M6, ROBOTS, TestRng, V6};

const BATCHES: usize = 128; // × 8 states

fn states(rng: &mut TestRng, n: usize, scale: f64) -> Vec<V6> {
    (0..n).map(|_| rng.vector(scale)).collect()
}

#[test]
fn every_f64_lane_equals_the_scalar_result_bit_for_bit() {
    for r in ROBOTS {
        let mut rng = TestRng::new(0x1A7E);
        for _ in 0..BATCHES {
            for (width, lane) in [(4usize, 0usize), (8, 1)] {
                // angles over several turns exercise every quadrant of the lane sin/cos
                let q = states(&mut rng, width, 20.0);
                let qd = states(&mut rng, width, 2.0);
                let x = states(&mut rng, width, 20.0);
                let fd = (r.forward_dynamics_lanes[lane])(&q, &qd, &x);
                let id = (r.inverse_dynamics_lanes[lane])(&q, &qd, &x);
                let g = (r.gravity_lanes[lane])(&q);
                let mh = (r.mass_matrix_and_bias_lanes[lane])(&q, &qd);
                let fr = (r.friction_lanes[lane])(&qd);
                for k in 0..width {
                    let (m, h): (M6, V6) = (r.mass_matrix_and_bias)(&q[k], &qd[k]);
                    let pairs: [(&[f64], &[f64], &str); 6] = [
                        (&fr[k], &(r.friction)(&qd[k]), "friction"),
                        (
                            &fd[k],
                            &(r.forward_dynamics)(&q[k], &qd[k], &x[k]),
                            "forward_dynamics",
                        ),
                        (
                            &id[k],
                            &(r.inverse_dynamics)(&q[k], &qd[k], &x[k]),
                            "inverse_dynamics",
                        ),
                        (&g[k], &(r.gravity)(&q[k]), "gravity"),
                        (mh[k].0.as_flattened(), m.as_flattened(), "mass_matrix"),
                        (&mh[k].1, &h, "bias"),
                    ];
                    for (lanes, scalar, what) in pairs {
                        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                        assert_eq!(
                            bits(lanes),
                            bits(scalar),
                            "{}: {what}, lane {k} of {width}",
                            r.file
                        );
                    }
                }
            }
        }
    }
}

#[test]
fn every_f32_lane_equals_the_f32_scalar_result() {
    for r in ROBOTS {
        let mut rng = TestRng::new(0xF32);
        for _ in 0..BATCHES / 2 {
            for (width, lane) in [(8usize, 0usize), (16, 1)] {
                let q = states(&mut rng, width, 3.0);
                let qd = states(&mut rng, width, 2.0);
                let qdd = states(&mut rng, width, 5.0);
                let id = (r.inverse_dynamics_f32_lanes[lane])(&q, &qd, &qdd);
                for k in 0..width {
                    let scalar = (r.inverse_dynamics_f32)(&q[k], &qd[k], &qdd[k]);
                    assert_eq!(
                        id[k].map(f32::to_bits),
                        scalar.map(f32::to_bits),
                        "{}: lane {k} of {width}",
                        r.file
                    );
                }
            }
        }
    }
}

/// `f64`'s six-angle sin/cos (what every scalar generated function calls) runs two f64x4 passes of the lane kernel;
/// it must give the bits of the portable array form `sin_cos6_f64` for every finite angle, so the
/// scalar results do not depend on which runtime a crate includes.
#[test]
fn the_scalar_six_angle_sin_cos_is_the_portable_one_bit_for_bit() {
    use std::f64::consts::FRAC_PI_4;
    use ur5_dyn_generated::{Real, sin_cos6_f64, sin_cos6_f64x4x2};
    let mut rng = TestRng::new(0x5C6);
    let mut angles: Vec<f64> = vec![0.0, -0.0, 1e-300, -1e-300, f64::MIN_POSITIVE, 1e6, -1e6];
    // every quadrant boundary of the first 64 octants, and an ulp either side
    for k in -64..=64 {
        let x = f64::from(k) * FRAC_PI_4;
        if k != 0 {
            // for x ≠ 0 the neighbouring bit patterns are the neighbouring floats
            angles.extend([
                x,
                f64::from_bits(x.to_bits() + 1),
                f64::from_bits(x.to_bits() - 1),
            ]);
        }
    }
    for scale in [1e-8, 1.0, 10.0, 1e3, 1e5] {
        angles.extend((0..20_000).map(|_| rng.uniform(-scale, scale)));
    }
    // beyond the accurate range too: both give the same bits wherever they are finite
    angles.extend([1e16, -1e16, 3.3e17, 1e300, -1e300, f64::MAX]);
    while !angles.len().is_multiple_of(6) {
        angles.push(0.5);
    }
    for chunk in angles.chunks_exact(6) {
        let x: [f64; 6] = chunk.try_into().unwrap();
        let (s, c) = sin_cos6_f64x4x2(&x);
        let (ps, pc) = sin_cos6_f64(&x);
        let (rs, rc) = <f64 as Real>::sin_cos6(&x);
        for i in 0..6 {
            assert_eq!(s[i].to_bits(), ps[i].to_bits(), "sin {}", x[i]);
            assert_eq!(c[i].to_bits(), pc[i].to_bits(), "cos {}", x[i]);
            assert_eq!(
                (rs[i].to_bits(), rc[i].to_bits()),
                (s[i].to_bits(), c[i].to_bits())
            );
        }
    }
}
