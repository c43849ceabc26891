//! The branch-free `exp`, `ln` and `tanh` against the standard library over their whole ranges
//! and over the ranges the control laws use, with the bounds the module documents; and every
//! SIMD lane equal, bit for bit, to the scalar evaluation.

use controllers::Lane;
use controllers::fast_math::{exp, ln, pow, tanh};
use wide::{f64x4, f64x8};

/// A deterministic SplitMix64 stream of uniforms in [0, 1).
fn uniforms(seed: u64, n: usize) -> impl Iterator<Item = f64> {
    let mut x = seed;
    (0..n).map(move |_| {
        x = x.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = x;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    })
}

#[test]
fn exp_is_within_its_bound_over_the_whole_normal_range() {
    let mut worst = 0.0f64;
    for u in uniforms(1, 2_000_000) {
        let x = -708.0 + u * (709.0 + 708.0);
        let (fast, std) = (exp(x), f64::exp(x));
        worst = worst.max(((fast - std) / std).abs());
    }
    // and densely where the laws evaluate it: (2−γ)·ln|ė| ∈ [−30, 5]
    for u in uniforms(2, 1_000_000) {
        let x = -30.0 + 35.0 * u;
        let (fast, std) = (exp(x), f64::exp(x));
        worst = worst.max(((fast - std) / std).abs());
    }
    eprintln!("exp: worst relative error {worst:e}");
    assert!(worst <= 2.3e-16, "{worst:e}");
    assert_eq!(exp(0.0), 1.0);
    // subnormal results within one subnormal ulp of the standard library's
    for u in uniforms(11, 200_000) {
        let x = -745.0 + 37.0 * u;
        let (fast, std) = (exp(x), f64::exp(x));
        assert!(
            (fast - std).abs() <= 5e-324f64.max(2.3e-16 * std),
            "exp({x}) = {fast:e} vs {std:e}"
        );
    }
    // and up to the overflow threshold, then +∞ as the standard library gives
    for u in uniforms(12, 100_000) {
        let x = 709.0 + 0.782_712_893_384 * u;
        let (fast, std) = (exp(x), f64::exp(x));
        assert!(
            ((fast - std) / std).abs() <= 2.3e-16,
            "exp({x}) = {fast:e} vs {std:e}"
        );
    }
    assert_eq!(exp(709.8f64), f64::INFINITY);
    // 0 below, +∞ above, and NaN stays NaN
    assert_eq!(exp(-1e6), 0.0);
    assert_eq!(exp(f64::NEG_INFINITY), 0.0);
    assert_eq!(exp(1e6), f64::INFINITY);
    assert_eq!(exp(f64::INFINITY), f64::INFINITY);
    assert!(exp(f64::NAN).is_nan());
}

#[test]
fn ln_is_within_its_bound_over_the_whole_positive_range() {
    let mut worst_rel = 0.0f64;
    let mut worst_abs_near_one = 0.0f64;
    let mut check = |x: f64| {
        let (fast, std) = (ln(x), f64::ln(x));
        let abs = (fast - std).abs();
        if std.abs() > 0.5 {
            worst_rel = worst_rel.max(abs / std.abs());
        } else {
            worst_abs_near_one = worst_abs_near_one.max(abs);
        }
    };
    // log-uniform over every normal and subnormal binade
    for u in uniforms(3, 2_000_000) {
        check(2f64.powf(-1074.0 + u * (1024.0 + 1074.0)));
    }
    // near 1, where ln is small, and over the laws' |ė| ∈ [1e-12, 100] rad/s
    for u in uniforms(4, 1_000_000) {
        check(0.5 + u);
        check(10f64.powf(-12.0 + 14.0 * u));
    }
    eprintln!(
        "ln: worst relative error {worst_rel:e} (|ln x| > 0.5), worst absolute {worst_abs_near_one:e} (|ln x| ≤ 0.5)"
    );
    assert!(worst_rel <= 2.3e-16, "{worst_rel:e}");
    assert!(worst_abs_near_one <= 2.3e-16, "{worst_abs_near_one:e}");
    assert_eq!(ln(1.0), 0.0);
    assert!((ln(f64::MIN_POSITIVE) - f64::MIN_POSITIVE.ln()).abs() < 1e-12);
    // finite at 0, so a masked lane never carries a NaN; +∞ and NaN pass, x < 0 is NaN
    assert!(ln(0.0f64).is_finite() && ln(0.0f64) < -745.0);
    assert_eq!(ln(f64::INFINITY), f64::INFINITY);
    assert!(ln(f64::NAN).is_nan() && ln(-1.0f64).is_nan() && ln(f64::NEG_INFINITY).is_nan());
    assert_eq!(ln(f64::MAX), f64::MAX.ln());
    assert!((ln(5e-324) - 5e-324f64.ln()).abs() < 1e-12);
}

#[test]
fn tanh_is_within_1e_14_and_odd_over_the_whole_line() {
    let mut worst = 0.0f64;
    let mut x = 1e-300f64;
    while x < 50.0 {
        for x in [x, x * 1.000_001, 0.01 * (1.0 - 1e-12), 0.01] {
            let (fast, std) = (tanh(x), f64::tanh(x));
            worst = worst.max(((fast - std) / std).abs());
            assert_eq!(tanh(-x), -fast);
        }
        x *= 1.13;
    }
    eprintln!("tanh: worst relative error {worst:e}");
    assert!(worst <= 1e-14, "{worst:e}");
    assert_eq!(tanh(0.0f64), 0.0);
    assert_eq!(tanh(1e3f64), 1.0);
    assert_eq!(tanh(f64::NEG_INFINITY), -1.0);
    assert!(tanh(f64::NAN).is_nan());
}

#[test]
fn pow_matches_powf_and_is_zero_at_zero() {
    let mut worst = 0.0f64;
    for (u, v) in uniforms(5, 200_000).zip(uniforms(6, 200_000)) {
        let x = 10f64.powf(-12.0 + 14.0 * u);
        let a = 0.05 + 2.9 * v;
        let (fast, std) = (pow(x, a), x.powf(a));
        let scale = 2.0 + 2.0 * (a * x.ln()).abs();
        worst = worst.max(((fast - std) / std).abs() / scale);
    }
    eprintln!("pow: worst relative error / (2 + 2|a ln x|) = {worst:e}");
    assert!(worst <= 4.5e-16, "{worst:e}");
    assert_eq!(pow(0.0f64, 0.7), 0.0);
    assert_eq!(pow(0.0f64, 1.3), 0.0);
    // non-finite inputs stay non-finite, as with powf
    assert_eq!(pow(f64::INFINITY, 0.5), f64::INFINITY);
    assert!(pow(f64::NAN, 0.5).is_nan());
    assert_eq!(pow(1e300f64, 2.0), f64::INFINITY);
    // the signed powers: exactly +0 at ±0, NaN stays NaN
    use controllers::{sig, sig_pair};
    assert_eq!(sig(-0.0f64, 0.5).to_bits(), 0.0f64.to_bits());
    assert_eq!(sig(0.0f64, 1.5).to_bits(), 0.0f64.to_bits());
    assert!(sig(f64::NAN, 0.5).is_nan());
    let (a, b) = sig_pair(f64::NAN, 1.5);
    assert!(a.is_nan() && b.is_nan());
}

/// Lane k of a 4- and an 8-lane evaluation equals the scalar evaluation of lane k, bit for bit.
fn assert_lanes_equal(
    name: &str,
    f4: impl Fn(f64x4) -> f64x4,
    f8: impl Fn(f64x8) -> f64x8,
    f1: impl Fn(f64) -> f64,
    inputs: &[f64],
) {
    for chunk in inputs.chunks_exact(8) {
        let x8 = f64x8::from_lanes(|k| chunk[k]);
        let x4 = f64x4::from_lanes(|k| chunk[k]);
        let (y8, y4) = (f8(x8), f4(x4));
        for k in 0..8 {
            let scalar = f1(chunk[k]);
            assert_eq!(
                y8.lane(k).to_bits(),
                scalar.to_bits(),
                "{name}({}) lane {k} of 8",
                chunk[k]
            );
            if k < 4 {
                assert_eq!(
                    y4.lane(k).to_bits(),
                    scalar.to_bits(),
                    "{name}({}) lane {k} of 4",
                    chunk[k]
                );
            }
        }
    }
}

#[test]
fn every_lane_equals_the_scalar_evaluation() {
    let wide_range: Vec<f64> = uniforms(7, 80_000).map(|u| -720.0 + 1440.0 * u).collect();
    assert_lanes_equal("exp", exp, exp, exp, &wide_range);
    let mut positive: Vec<f64> = uniforms(8, 80_000)
        .map(|u| 2f64.powf(-1074.0 + 2097.0 * u))
        .collect();
    positive.extend([
        0.0,
        5e-324,
        f64::MIN_POSITIVE,
        1.0,
        2.0,
        std::f64::consts::SQRT_2,
        0.0,
        1e300,
    ]);
    assert_lanes_equal("ln", ln, ln, ln, &positive);
    let mut small: Vec<f64> = uniforms(9, 80_000).map(|u| (u - 0.5) * 40.0).collect();
    small.extend([0.0, -0.0, 0.01, -0.01, 1e-300, -1e-300, 30.0, -30.0]);
    assert_lanes_equal("tanh", tanh, tanh, tanh, &small);
    let rates: Vec<f64> = uniforms(10, 80_000)
        .map(|u| 10f64.powf(-12.0 + 14.0 * u))
        .collect();
    assert_lanes_equal(
        "pow",
        |x| pow(x, f64x4::splat(0.57)),
        |x| pow(x, f64x8::splat(0.57)),
        |x| pow(x, 0.57),
        &rates,
    );
}
