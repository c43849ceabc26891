//! Membership functions: MATLAB-compatible `trimf`/`trapmf`, and the uniform 5-term partition.

/// Triangular membership function with feet `a`, `c` and peak `b` (MATLAB `trimf [a b c]`).
///
/// `μ(x) = max(0, min((x−a)/(b−a), (c−x)/(c−b)))`, with MATLAB's conventions for degenerate
/// sides: `μ(b) = 1` even when `a = b` or `b = c`, and a vertical side is 0 outside.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Triangle {
    /// Left foot (μ = 0 at and left of it).
    pub a: f64,
    /// Peak (μ = 1).
    pub b: f64,
    /// Right foot (μ = 0 at and right of it).
    pub c: f64,
}

impl Triangle {
    /// Evaluates μ(x) ∈ [0, 1]. NaN gives 0.
    #[inline]
    pub fn eval(&self, x: f64) -> f64 {
        let Triangle { a, b, c } = *self;
        if x == b {
            1.0
        } else if x > a && x < b {
            (x - a) / (b - a)
        } else if x > b && x < c {
            (c - x) / (c - b)
        } else {
            0.0
        }
    }
}

/// Trapezoidal membership function (MATLAB `trapmf [a b c d]`): rises on (a, b), 1 on [b, c],
/// falls on (c, d).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Trapezoid {
    /// Left foot.
    pub a: f64,
    /// Left shoulder.
    pub b: f64,
    /// Right shoulder.
    pub c: f64,
    /// Right foot.
    pub d: f64,
}

impl Trapezoid {
    /// Evaluates μ(x) ∈ [0, 1]. NaN gives 0.
    #[inline]
    pub fn eval(&self, x: f64) -> f64 {
        let Trapezoid { a, b, c, d } = *self;
        let rise = if x >= b {
            1.0
        } else if x > a {
            (x - a) / (b - a)
        } else {
            0.0
        };
        let fall = if x <= c {
            1.0
        } else if x < d {
            (d - x) / (d - c)
        } else {
            0.0
        };
        if x.is_nan() { 0.0 } else { rise.min(fall) }
    }
}

/// An input membership function of a `.fis` system.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum MembershipFunction {
    /// `trimf`.
    Triangle(Triangle),
    /// `trapmf`.
    Trapezoid(Trapezoid),
}

impl MembershipFunction {
    /// Evaluates μ(x) ∈ [0, 1].
    #[inline]
    pub fn eval(&self, x: f64) -> f64 {
        match self {
            MembershipFunction::Triangle(t) => t.eval(x),
            MembershipFunction::Trapezoid(t) => t.eval(x),
        }
    }
}

/// Number of linguistic terms per input of the built-in scheduler (NB, N, ZO, P, PB).
pub const TERMS: usize = 5;

/// Names of the five input terms, in order of their centres −1, −½, 0, ½, 1.
pub const TERM_NAMES: [&str; TERMS] = ["NB", "N", "ZO", "P", "PB"];

/// Five uniform triangles on the normalised universe [−1, 1] (docs/controllers.md §3, step 2).
///
/// Centres `c_k = −1 + k/2`, half-width ½: `μ_k(x) = max(0, 1 − |x − c_k|/0.5)`. The input is
/// clamped to [−1, 1] first, so NB and PB act as shoulders, and `Σ_k μ_k(x) = 1` for every x.
/// At most two adjacent terms are non-zero.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct UniformPartition;

impl UniformPartition {
    /// The k-th triangle as a MATLAB `trimf` (feet ½ beyond the centre, so NB = [−1.5 −1 −0.5]).
    pub fn triangle(k: usize) -> Triangle {
        let c = -1.0 + 0.5 * k as f64;
        Triangle {
            a: c - 0.5,
            b: c,
            c: c + 0.5,
        }
    }

    /// All five memberships of `x` (clamped to [−1, 1]; NaN is treated as 0), by evaluating
    /// each triangle.
    pub fn memberships(x: f64) -> [f64; TERMS] {
        let x = crate::sat(x);
        std::array::from_fn(|k| Self::triangle(k).eval(x))
    }

    /// [`Self::memberships`] lane-wise and branch-free: with `t = 2(sat(x) + 1) ∈ [0, 4]`,
    /// `μ_j = max(0, 1 − |t − j|)`, the uniform triangles peaking at t = j. At most two are
    /// non-zero, and they sum to 1 up to rounding.
    #[inline(always)]
    pub fn memberships_lanes<T: crate::Lane>(x: T) -> [T; TERMS] {
        let t = (crate::sat(x) + T::lit(1.0)) * T::lit(2.0);
        std::array::from_fn(|j| T::lit(0.0).max(T::lit(1.0) - (t - T::lit(j as f64)).abs()))
    }

    /// Sparse form of [`Self::memberships`]: `(k, [μ_k, μ_{k+1}])` with k ∈ 0..=3, the only
    /// terms that can be non-zero. O(1), no loop over terms.
    #[inline]
    pub fn activation(x: f64) -> (usize, [f64; 2]) {
        let t = (crate::sat(x) + 1.0) * 2.0; // ∈ [0, 4]
        // Truncation = floor for t ≥ 0 (a cast, not a libm `floor` call on baseline x86-64).
        let k = ((t as u32) as usize).min(TERMS - 2);
        let f = t - k as f64;
        (k, [1.0 - f, f])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matlab_trimf_conventions() {
        let t = Triangle {
            a: -1.0,
            b: 0.0,
            c: 1.0,
        };
        assert_eq!(t.eval(0.0), 1.0);
        assert_eq!(t.eval(-0.25), 0.75);
        assert_eq!(t.eval(1.0), 0.0);
        assert_eq!(t.eval(f64::NAN), 0.0);
        // Degenerate left side: 1 at the peak, 0 to the left.
        let shoulder = Triangle {
            a: -1.0,
            b: -1.0,
            c: -0.5,
        };
        assert_eq!(shoulder.eval(-1.0), 1.0);
        assert_eq!(shoulder.eval(-1.1), 0.0);
        assert_eq!(shoulder.eval(-0.75), 0.5);
    }

    #[test]
    fn trapmf_shape() {
        let t = Trapezoid {
            a: 0.0,
            b: 1.0,
            c: 2.0,
            d: 4.0,
        };
        assert_eq!(t.eval(0.5), 0.5);
        assert_eq!(t.eval(1.5), 1.0);
        assert_eq!(t.eval(3.0), 0.5);
        assert_eq!(t.eval(5.0), 0.0);
        assert_eq!(t.eval(f64::NAN), 0.0);
    }

    #[test]
    fn uniform_partition_sums_to_one_and_sparse_form_agrees() {
        for k in -300..=300 {
            let x = k as f64 / 200.0; // covers [−1.5, 1.5], beyond the universe too
            let dense = UniformPartition::memberships(x);
            assert!((dense.iter().sum::<f64>() - 1.0).abs() < 1e-15, "x = {x}");
            let (j, mu) = UniformPartition::activation(x);
            for (term, &m) in dense.iter().enumerate() {
                let sparse = if term == j {
                    mu[0]
                } else if term == j + 1 {
                    mu[1]
                } else {
                    0.0
                };
                assert!((m - sparse).abs() < 1e-15, "x = {x}, term {term}");
            }
        }
        assert_eq!(
            UniformPartition::memberships(f64::NAN),
            UniformPartition::memberships(0.0)
        );
    }
}
