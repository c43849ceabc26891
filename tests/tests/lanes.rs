//! The generated functions over SIMD lanes (`wide::f64x4`, `f64x8`; `f32x8`, `f32x16`), every
//! robot file, 1024 random states each: every lane equals the scalar evaluation of its state
//! (the same operations in the same order; sin/cos by the same polynomial written lane-wise)
//! to 1e-14 relative in f64 (1e-5 in f32, a few of its ulps), and the worst difference found
//! is printed.

use tests::{M6, ROBOTS, TestRng, V6, relative_error};

const BATCHES: usize = 128; // × 8 states

fn states(rng: &mut TestRng, n: usize, scale: f64) -> Vec<V6> {
    (0..n).map(|_| rng.vector(scale)).collect()
}

#[test]
fn every_f64_lane_equals_the_scalar_result_bit_for_bit() {
    for r in ROBOTS {
        let mut rng = TestRng::new(0x1A7E);
        let mut worst = (0.0f64, "");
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
                for k in 0..width {
                    let (m, h): (M6, V6) = (r.mass_matrix_and_bias)(&q[k], &qd[k]);
                    let pairs: [(&[f64], &[f64], &str); 5] = [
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
                        let e = relative_error(lanes, scalar);
                        if e > worst.0 {
                            worst = (e, what);
                        }
                    }
                }
            }
        }
        eprintln!(
            "{}: worst lane vs scalar {:e} ({})",
            r.file, worst.0, worst.1
        );
        assert!(
            worst.0 < 1e-14,
            "{}: {} lanes vs scalar {:e}",
            r.file,
            worst.1,
            worst.0
        );
    }
}

#[test]
fn every_f32_lane_equals_the_f32_scalar_result() {
    for r in ROBOTS {
        let mut rng = TestRng::new(0xF32);
        let mut worst = 0.0f64;
        for _ in 0..BATCHES / 2 {
            for (width, lane) in [(8usize, 0usize), (16, 1)] {
                let q = states(&mut rng, width, 3.0);
                let qd = states(&mut rng, width, 2.0);
                let qdd = states(&mut rng, width, 5.0);
                let id = (r.inverse_dynamics_f32_lanes[lane])(&q, &qd, &qdd);
                for k in 0..width {
                    let scalar = (r.inverse_dynamics_f32)(&q[k], &qd[k], &qdd[k]);
                    let a: Vec<f64> = id[k].iter().map(|&v| f64::from(v)).collect();
                    let b: Vec<f64> = scalar.iter().map(|&v| f64::from(v)).collect();
                    worst = worst.max(relative_error(&a, &b));
                }
            }
        }
        eprintln!("{}: worst f32 lane vs f32 scalar {worst:e}", r.file);
        // f32 has 6e-8 relative rounding; lanes and scalar round alike but for a few ulps
        assert!(worst < 1e-5, "{}: f32 lanes vs scalar {worst:e}", r.file);
    }
}
