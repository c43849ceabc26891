//! Elementwise helpers of the sliding-mode laws: `sgn`, `sig`, `sat` and the switching function `sw(s; φ)`.
//!
//! All of them follow `docs/controllers.md` §0: `sgn(±0) = 0` (unlike [`f64::signum`]), and
//! `sig(x, a) = |x|^a·sgn(x)` never raises a negative base to a fractional power, so it is
//! NaN-free for every finite `x` and `a > 0`.

use serde::{Deserialize, Serialize};

use crate::fast_math;
use crate::lane::Lane;

/// Sign function with `sgn(0) = sgn(−0) = 0`: +1 for x > 0, −1 for x < 0, 0 otherwise.
///
/// NaN maps to 0 (a NaN input is a caller bug; this keeps the output bounded). Lane-wise.
#[inline]
pub fn sgn<T: Lane>(x: T) -> T {
    let zero = T::lit(0.0);
    T::select(
        x.gt(zero),
        T::lit(1.0),
        T::select(x.lt(zero), T::lit(-1.0), zero),
    )
}

/// Signed power `sig(x, a) = |x|^a·sgn(x)` for `a > 0`, as `exp(a·ln|x|)` with the sign of x
/// ([`fast_math`]'s branch-free exp and ln; a few ulp per unit of |a·ln|x||).
///
/// Returns exactly `0.0` at `x = ±0.0`; odd in `x`; `sig(x, 1) = x` exactly (by a select). For
/// `a > 1` its derivative is `a·|x|^{a−1}` (continuous, 0 at the origin, no sign factor).
/// Lane-wise in both arguments (a lane may hold another joint's exponent).
#[inline]
pub fn sig<T: Lane>(x: T, a: T) -> T {
    let zero = T::lit(0.0);
    T::select(
        a.eq(T::lit(1.0)),
        x,
        T::select(x.eq(zero), zero, fast_math::pow(x.abs(), a).copysign(x)),
    )
}

/// The two signed powers of the NTSM law, `(sig(x, γ), sig(x, 2−γ))`, from one `ln` and one `exp`.
///
/// `b = |x|^{2−γ} = exp((2−γ)·ln|x|)` and then `|x|^γ = (|x|/b)·|x|`. This is safe where docs/controllers.md's
/// numerics rule forbids `ė/|ė|^{γ−1}`: the divisor is the *positive*-power term, and for
/// 1 < γ < 2 and x ≠ 0 it is `b ≥ |x|` (|x| ≤ 1) or `b > 1` (|x| > 1), so it never underflows
/// to 0 (even `(5e-324)^{2−γ} > 0`); the quotient `|x|/b = |x|^{γ−1}` is bounded (≤ 1 for
/// |x| ≤ 1) and only ever multiplies. Half the cost of two powers; relative error a few ulp per
/// unit of |ln|x|| (asserted ≤ 4.5e-16·(2 + 2|ln|x||), 2.6e-14 for |x| ∈ [1e-12, 10] rad/s, against `powf`). Exactly
/// `(0, 0)` at `x = ±0`. Lane-wise in both arguments and branch-free.
#[inline]
pub fn sig_pair<T: Lane>(x: T, gamma: T) -> (T, T) {
    let ax = x.abs();
    let zero = x.eq(T::lit(0.0));
    // at x = 0, ln gives a finite −746.5; the select drops whatever b and the quotient are
    let b = fast_math::exp((T::lit(2.0) - gamma) * fast_math::ln(ax));
    (
        T::select(zero, T::lit(0.0), (ax / b * ax).copysign(x)),
        T::select(zero, T::lit(0.0), b.copysign(x)),
    )
}

/// `tanh x`, odd, relative error ≤ 1e-14 ([`fast_math::tanh`]).
#[inline]
pub fn tanh<T: Lane>(x: T) -> T {
    fast_math::tanh(x)
}

/// Saturation `sat(x) = clamp(x, −1, 1)` (NaN maps to 0, like [`sgn`]). Lane-wise.
#[inline]
pub fn sat<T: Lane>(x: T) -> T {
    let inside = T::select(x.eq(x), x, T::lit(0.0));
    T::select(
        x.gt(T::lit(1.0)),
        T::lit(1.0),
        T::select(x.lt(T::lit(-1.0)), T::lit(-1.0), inside),
    )
}

/// The switching function `sw(s; φ)` of a sliding-mode law (`docs/controllers.md` §0).
///
/// TOML: `switching = "sgn"`, `"sat"`, `"tanh"` or `{ pow = 0.5 }` (the exponent ρ). The width
/// φ is a separate per-joint parameter (`phi`) in the units of `s` (rad/s for SMC, rad for
/// NTSM/FGSTSM); `Sgn` ignores it.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case", deny_unknown_fields)]
pub enum Switching {
    /// `sgn(s)`: the true discontinuous relay (chatters at the sample rate in a ZOH loop).
    Sgn,
    /// `sat(s/φ)`: boundary layer of half-width φ.
    Sat,
    /// `tanh(s/φ)`: smooth layer; the paper's `tanh(S)` is φ = 1.
    Tanh,
    /// `sig(s/φ, ρ)` with 0 < ρ < 1: continuous, finite-time reaching (\[YYSM\] style).
    Pow(f64),
}

impl Switching {
    /// Evaluates `sw(s; φ)` given `inv_phi = 1/φ` (precomputed by the controller), lane-wise
    /// (the match is on the configuration, never on the data).
    #[inline]
    pub fn eval<T: Lane>(self, s: T, inv_phi: T) -> T {
        match self {
            Switching::Sgn => sgn(s),
            Switching::Sat => sat(s * inv_phi),
            Switching::Tanh => tanh(s * inv_phi),
            Switching::Pow(rho) => sig(s * inv_phi, T::lit(rho)),
        }
    }

    /// Whether the width φ enters the function (all variants except `Sgn`).
    pub fn uses_width(self) -> bool {
        !matches!(self, Switching::Sgn)
    }
}

/// Regularised signed power used by the NTSM equivalent term (`docs/controllers.md` §2,
/// numerics item 4): `ė·ε^{1−γ}` for `|ė| < ε`, `sig(ė, 2−γ)` otherwise.
///
/// `slope = ε^{1−γ}` is precomputed (0 when ε = 0, so the linear branch is never taken and no
/// `0·∞` can appear). The two branches agree at `|ė| = ε`, so the result is continuous and,
/// unlike the bare `sig(ė, 2−γ)`, Lipschitz at the origin.
#[inline]
pub fn sig_regularized<T: Lane>(x: T, exponent: T, eps: T, slope: T) -> T {
    T::select(x.abs().lt(eps), x * slope, sig(x, exponent))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sgn_of_signed_zero_is_zero() {
        assert_eq!(sgn(0.0), 0.0);
        assert_eq!(sgn(-0.0), 0.0);
        assert_eq!(sgn(1e-300), 1.0);
        assert_eq!(sgn(-1e-300), -1.0);
        assert_eq!(sgn(f64::NAN), 0.0);
        // The pitfall this function exists for.
        assert_eq!((-0.0f64).signum(), -1.0);
    }

    #[test]
    fn sig_is_nan_free_odd_and_identity_at_one() {
        for a in [0.1, 0.5, 0.12, 1.0, 1.4, 1.88, 1.999] {
            assert_eq!(sig(0.0, a), 0.0);
            assert_eq!(sig(-0.0, a), 0.0);
            for x in [1e-300, 1e-12, 0.3, 1.0, 7.5, 1e10] {
                assert!(sig(x, a).is_finite());
                assert_eq!(sig(-x, a), -sig(x, a));
                // Positive, except that |x|^a may underflow to +0 for tiny x.
                assert!(sig(x, a) > 0.0 || (x < 1e-100 && sig(x, a) == 0.0));
            }
        }
        for x in [-3.0, -1e-7, 0.0, 2.5e-4, 9.0] {
            assert_eq!(sig(x, 1.0), x);
        }
    }

    #[test]
    fn sig_matches_powf_within_its_bound() {
        for a in [0.1, 0.5, 1.2, 1.88, 3.0] {
            let mut x = 1e-300f64;
            while x < 1e100 {
                let exact = x.powf(a);
                let tol = 4.5e-16 * (2.0 + 2.0 * (a * x.ln()).abs());
                for x in [x, -x] {
                    let v: f64 = sig(x, a);
                    assert!(
                        (v - exact.copysign(x)).abs() <= tol * exact + 1e-300,
                        "sig({x}, {a}) = {v} vs {exact}"
                    );
                }
                x *= 3.7;
            }
        }
    }

    #[test]
    fn sig_derivative_matches_finite_difference() {
        for gamma in [1.2, 1.5, 1.88] {
            for x in [-0.7, -0.01, 0.003, 0.2, 1.3] {
                let h = 1e-6 * (1.0 + f64::abs(x));
                let fd = (sig(x + h, gamma) - sig(x - h, gamma)) / (2.0 * h);
                let exact = gamma * f64::abs(x).powf(gamma - 1.0);
                assert!(
                    (fd - exact).abs() <= 1e-6 * exact.max(1.0),
                    "γ={gamma} x={x}"
                );
            }
            // At the origin the derivative is 0 (one-sided quotients → 0).
            let h = 1e-8;
            assert!((sig(h, gamma) / h).abs() < 1e-1);
        }
    }

    #[test]
    fn sig_pair_matches_sig() {
        for gamma in [1.001, 1.4, 1.5, 1.88, 1.999] {
            let mut x = 5e-324f64;
            while x < 1e100 {
                for x in [x, -x] {
                    let (a, b) = sig_pair(x, gamma);
                    let powf = |a: f64| x.abs().powf(a).copysign(x);
                    let (ea, eb) = (powf(gamma), powf(2.0 - gamma));
                    assert!(
                        a.is_finite() && b.is_finite() && b != 0.0,
                        "x = {x}, γ = {gamma}"
                    );
                    // exp(a·ln|x|) inherits the rounding of its argument: allow a few ulp per
                    // unit of |ln x| (2.6e-14 for |x| ∈ [1e-12, 10]); absolute below 1e-300.
                    let tol = 4.5e-16 * (2.0 + 2.0 * x.abs().ln().abs());
                    assert!(
                        (a - ea).abs() <= tol * ea.abs() + 1e-300,
                        "x = {x}, γ = {gamma}: {a} vs {ea}"
                    );
                    // (b is subnormal only for |x| < 1e-300: one subnormal ulp there)
                    assert!(
                        (b - eb).abs() <= tol * eb.abs() + 1e-300,
                        "x = {x}, γ = {gamma}: {b} vs {eb}"
                    );
                }
                x *= 7.3;
            }
        }
        assert_eq!(sig_pair(0.0, 1.5), (0.0, 0.0));
        assert_eq!(sig_pair(-0.0, 1.5), (0.0, 0.0));
    }

    #[test]
    fn tanh_matches_std_and_is_odd() {
        let mut x = 1e-300f64;
        while x < 50.0 {
            for x in [x, x * 1.000_001, 0.01 * (1.0 - 1e-12), 0.01] {
                let (a, e) = (tanh(x), x.tanh());
                assert!((a - e).abs() <= 1e-14 * e.abs(), "tanh({x}) = {a} vs {e}");
                assert_eq!(tanh(-x), -a);
            }
            x *= 1.37;
        }
        assert_eq!(tanh(0.0), 0.0);
        assert_eq!(tanh(-0.0), 0.0);
        assert_eq!(tanh(1e3), 1.0);
        assert_eq!(tanh(f64::NEG_INFINITY), -1.0);
    }

    #[test]
    fn switching_functions_are_bounded_and_odd() {
        for sw in [
            Switching::Sgn,
            Switching::Sat,
            Switching::Tanh,
            Switching::Pow(0.5),
        ] {
            assert_eq!(sw.eval(0.0, 20.0), 0.0);
            assert_eq!(sw.eval(-0.0, 20.0), 0.0);
            for s in [1e-6, 0.01, 0.2, 5.0] {
                let v = sw.eval(s, 20.0);
                assert!(v > 0.0 && v <= 1.0 || matches!(sw, Switching::Pow(_)));
                assert_eq!(sw.eval(-s, 20.0), -v);
            }
        }
        assert_eq!(Switching::Sat.eval(0.01, 50.0), 0.5);
        assert_eq!(Switching::Sat.eval(1.0, 50.0), 1.0);
    }

    #[test]
    fn regularized_sig_is_continuous_at_epsilon() {
        let (gamma, eps) = (1.88f64, 2.6e-3f64);
        let slope = eps.powf(1.0 - gamma);
        let below = sig_regularized(eps * (1.0 - 1e-12), 2.0 - gamma, eps, slope);
        let above = sig_regularized(eps, 2.0 - gamma, eps, slope);
        assert!((below - above).abs() < 1e-10);
        assert_eq!(sig_regularized(0.0, 2.0 - gamma, 0.0, 0.0), 0.0);
        assert_eq!(sig_regularized(-0.0, 2.0 - gamma, eps, slope), 0.0);
    }
}
