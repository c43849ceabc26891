//! Branch-free `exp`, `ln`, `tanh` and signed powers for the control laws, over any [`Lane`] type.
//!
//! Range reduction by the binary exponent and fixed polynomials, written only with arithmetic,
//! comparisons with lane-wise selects and exponent-field bit moves, so the same code evaluates
//! one state (`f64`), six joints at once (the compiler vectorises the per-joint loops) or
//! 4/8 states in SIMD lanes, bit for bit alike.
//!
//! * [`exp`]: x = k·ln 2 + r with k = ⌊x/ln 2 + ½⌋ and |r| ≤ ln 2/2 (a two-constant Cody–Waite
//!   split), e^r by its Taylor polynomial to degree 13 (truncation < 3e-17 relative), then
//!   2^k as 2^⌊k/2⌋·2^(k−⌊k/2⌋), each factor by writing its exponent + 1023 into the exponent
//!   field, so subnormal results are rounded once, as the standard library does. x is clamped
//!   to [−746, 746], beyond which the result is 0 or +∞ anyway: `exp(−∞) = 0`, `exp(+∞) = +∞`
//!   (and +∞ from x > 709.78, as in the standard library); NaN stays NaN.
//! * [`ln`]: x = m·2^e with m ∈ [√½, √2) read from the bits (subnormals are first scaled by
//!   2⁵⁴), ln m = 2 artanh s with s = (m − 1)/(m + 1), |s| ≤ 0.1716, by its series to s¹⁹
//!   (truncation < 1e-17 relative), plus e·ln 2 in two parts. `ln(+∞) = +∞`, `ln(NaN)` and
//!   `ln(x < 0)` are NaN; at x = 0 it returns −1077·ln 2 (finite, so a masked lane never makes
//!   a NaN).
//!
//! Error against the standard library, measured over the full ranges and densely over the
//! laws' arguments (`controllers/tests/fast_math.rs`; measured worst, then the bound the tests
//! assert): `exp` 2.2e-16 relative on [−708, 709.7] (bound 2.3e-16, 1–2 ulp; subnormal results
//! within one subnormal ulp); `ln` 2.2e-16 relative where |ln x| > 0.5 and 1.1e-16 absolute
//! near x = 1, over every normal and subnormal binade (bounds 2.3e-16); `tanh` 2.4e-15 relative
//! (bound 1e-14); the powers |x|^a = exp(a·ln|x|) 1.1e-16·(2 + 2|a·ln|x||) relative (bound
//! 4.5e-16·(2 + 2|a·ln|x||): 2.6e-14 for |x| ∈ [1e-12, 10] and a ≤ 1).

use crate::lane::Lane;

/// ln 2 split so that k·LN2_HI is exact for |k| < 2¹¹ (Cody–Waite).
const LN2_HI: f64 = 0.693_147_180_369_123_8;
const LN2_LO: f64 = 1.908_214_929_270_587_7e-10;
/// 2⁵⁴, the pre-scale of subnormal arguments of [`ln`].
const TWO_54: f64 = 18_014_398_509_481_984.0;

/// e^x, branch-free (see the module documentation for range and error).
#[inline(always)]
pub fn exp<T: Lane>(x: T) -> T {
    // lit.max(x) and lit.min(x) pass a NaN x through (the second operand wins on NaN)
    let x = T::lit(746.0).min(T::lit(-746.0).max(x));
    let k = (x * T::lit(core::f64::consts::LOG2_E) + T::lit(0.5)).floor();
    let r = (x - k * T::lit(LN2_HI)) - k * T::lit(LN2_LO);
    // e^r = 1 + (r + r²·Q(r)), |r| ≤ 0.3466, Q the Taylor tail 1/2! + r/3! + … + r¹¹/13! by
    // Estrin's scheme (short dependency chain); the large 1 is added last, so the rounding of
    // the tail stays below half an ulp of the result
    let c = |x: f64| T::lit(x);
    let r2 = r * r;
    let r4 = r2 * r2;
    let r8 = r4 * r4;
    let q01 = c(0.5) + c(1.0 / 6.0) * r;
    let q23 = c(1.0 / 24.0) + c(1.0 / 120.0) * r;
    let q45 = c(1.0 / 720.0) + c(1.0 / 5_040.0) * r;
    let q67 = c(1.0 / 40_320.0) + c(1.0 / 362_880.0) * r;
    let q89 = c(1.0 / 3_628_800.0) + c(1.0 / 39_916_800.0) * r;
    let q1011 = c(1.0 / 479_001_600.0) + c(1.0 / 6_227_020_800.0) * r;
    let q03 = q01 + q23 * r2;
    let q47 = q45 + q67 * r2;
    let q811 = q89 + q1011 * r2;
    let q = (q03 + q47 * r4) + q811 * r8;
    let p = c(1.0) + (r + r2 * q);
    // 2^k for k ∈ [−1077, 1077] in two exact factors, each within [−1022, 1023] (the product
    // overflows to +∞ or rounds to 0 where e^x does)
    let half = (k * T::lit(0.5)).floor();
    p * T::pow2_of_integer(half) * T::pow2_of_integer(k - half)
}

/// ln x, branch-free (see the module documentation): finite x ≥ 0 by the series, +∞ and NaN
/// passed through, NaN for x < 0.
#[inline(always)]
pub fn ln<T: Lane>(x: T) -> T {
    let finite = x.lt(T::lit(f64::INFINITY));
    let negative = x.lt(T::lit(0.0));
    let y = ln_finite(x);
    // NaN and +∞ fail `finite` and come back as themselves
    T::select(negative, T::lit(f64::NAN), T::select(finite, y, x))
}

/// ln x for finite x ≥ 0 (the series part of [`ln`]).
#[inline(always)]
fn ln_finite<T: Lane>(x: T) -> T {
    let tiny = x.lt(T::lit(f64::MIN_POSITIVE));
    let x = x * T::select(tiny, T::lit(TWO_54), T::lit(1.0));
    let (exponent, m) = x.exponent_and_mantissa();
    // m ∈ [√2, 2) moves to [√½, 1) and counts in the exponent
    let high = m.gt(T::lit(core::f64::consts::SQRT_2));
    let m = m * T::select(high, T::lit(0.5), T::lit(1.0));
    let e = exponent + T::select(high, T::lit(1.0), T::lit(0.0))
        - T::select(tiny, T::lit(54.0), T::lit(0.0));
    let s = (m - T::lit(1.0)) / (m + T::lit(1.0));
    let z = s * s;
    // 2 artanh s = 2s(1 + z/3 + z²/5 + … + z⁹/19), the tail z/3 + … by Estrin's scheme
    let c = |x: f64| T::lit(x);
    let z2 = z * z;
    let z4 = z2 * z2;
    let z8 = z4 * z4;
    let q01 = c(1.0 / 3.0) + c(1.0 / 5.0) * z;
    let q23 = c(1.0 / 7.0) + c(1.0 / 9.0) * z;
    let q45 = c(1.0 / 11.0) + c(1.0 / 13.0) * z;
    let q67 = c(1.0 / 15.0) + c(1.0 / 17.0) * z;
    let q03 = q01 + q23 * z2;
    let q47 = q45 + q67 * z2;
    let p = (q03 + q47 * z4) + c(1.0 / 19.0) * z8;
    let two_s = T::lit(2.0) * s;
    // the small parts are added first
    e * T::lit(LN2_HI) + (two_s + (two_s * z * p + e * T::lit(LN2_LO)))
}

/// `tanh x`, odd, relative error ≤ 1e-14: `(1 − e^{−2|x|})/(1 + e^{−2|x|})` with the sign of x,
/// and the Taylor polynomial `x − x³/3 + 2x⁵/15 − 17x⁷/315` below |x| = 0.01, where the quotient
/// would cancel (both are evaluated; a select keeps one).
#[inline(always)]
pub fn tanh<T: Lane>(x: T) -> T {
    let a = x.abs();
    let z = x * x;
    let series = x
        * (T::lit(1.0)
            + z * (T::lit(-1.0 / 3.0) + z * (T::lit(2.0 / 15.0) + z * T::lit(-17.0 / 315.0))));
    let e = exp(T::lit(-2.0) * a);
    let quotient = ((T::lit(1.0) - e) / (T::lit(1.0) + e)).copysign(x);
    T::select(a.lt(T::lit(0.01)), series, quotient)
}

/// |x|^a for a > 0 and x ≥ 0 as `exp(a·ln x)`, exactly 0 at x = 0 (lane-wise in both).
#[inline(always)]
pub fn pow<T: Lane>(x: T, a: T) -> T {
    let p = exp(a * ln(x));
    T::select(x.eq(T::lit(0.0)), T::lit(0.0), p)
}
