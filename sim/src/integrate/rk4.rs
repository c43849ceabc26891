//! Classical fourth-order Runge–Kutta with a fixed step, for one state (`f64`) or a batch of
//! states in SIMD lanes (any [`Lane`] type; lane k is then, bit for bit, the `f64` integration
//! of state k).

use controllers::Lane;

/// One RK4 step of `ẋ = f(t, x)` from `(t, x)` with step `h`:
/// `x⁺ = x + h/6 (k₁ + 2k₂ + 2k₃ + k₄)`, local error O(h⁵). Four evaluations of `f`.
#[inline]
pub fn rk4_step<T: Lane, const N: usize, F>(f: &mut F, t: f64, x: &[T; N], h: f64) -> [T; N]
where
    F: FnMut(f64, &[T; N]) -> [T; N],
{
    let k1 = f(t, x);
    rk4_step_from_slope(f, t, x, h, &k1)
}

/// [`rk4_step`] whose first slope `k₁ = f(t, x)` the caller already has (three evaluations of
/// `f`). With `k₁` exactly `f(t, x)` the result is [`rk4_step`]'s bit for bit.
#[inline]
pub fn rk4_step_from_slope<T: Lane, const N: usize, F>(
    f: &mut F,
    t: f64,
    x: &[T; N],
    h: f64,
    k1: &[T; N],
) -> [T; N]
where
    F: FnMut(f64, &[T; N]) -> [T; N],
{
    let (half_h, full_h, sixth_h) = (T::lit(0.5 * h), T::lit(h), T::lit(h / 6.0));
    let two = T::lit(2.0);
    let x2: [T; N] = std::array::from_fn(|i| x[i] + half_h * k1[i]);
    let k2 = f(t + 0.5 * h, &x2);
    let x3: [T; N] = std::array::from_fn(|i| x[i] + half_h * k2[i]);
    let k3 = f(t + 0.5 * h, &x3);
    let x4: [T; N] = std::array::from_fn(|i| x[i] + full_h * k3[i]);
    let k4 = f(t + h, &x4);
    std::array::from_fn(|i| x[i] + sixth_h * (k1[i] + two * (k2[i] + k3[i]) + k4[i]))
}

/// Integrates from `t` over `span` seconds with `substeps` equal RK4 steps (`substeps ≥ 1`).
#[inline]
pub fn rk4_substeps<T: Lane, const N: usize, F>(
    f: &mut F,
    t: f64,
    x: &[T; N],
    span: f64,
    substeps: u32,
) -> [T; N]
where
    F: FnMut(f64, &[T; N]) -> [T; N],
{
    let n = substeps.max(1);
    let h = span / f64::from(n);
    let mut y = *x;
    for k in 0..n {
        y = rk4_step(f, t + f64::from(k) * h, &y, h);
    }
    y
}

/// [`rk4_substeps`] whose first substep starts from the slope `k₁ = f(t, x)` the caller already
/// has (e.g. from a model evaluation it shares).
#[inline]
pub fn rk4_substeps_from_slope<T: Lane, const N: usize, F>(
    f: &mut F,
    t: f64,
    x: &[T; N],
    span: f64,
    substeps: u32,
    k1: &[T; N],
) -> [T; N]
where
    F: FnMut(f64, &[T; N]) -> [T; N],
{
    let n = substeps.max(1);
    let h = span / f64::from(n);
    let mut y = rk4_step_from_slope(f, t, x, h, k1);
    for k in 1..n {
        y = rk4_step(f, t + f64::from(k) * h, &y, h);
    }
    y
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn harmonic_oscillator_is_fourth_order() {
        // ẍ = −x, x(0) = 1: exact x(t) = cos t. Error should fall ~16× when h halves.
        let mut f = |_t: f64, x: &[f64; 2]| [x[1], -x[0]];
        let mut err = |n: u32| {
            let y = rk4_substeps(&mut f, 0.0, &[1.0, 0.0], 2.0, n);
            (y[0] - 2.0_f64.cos()).abs()
        };
        let (e1, e2) = (err(20), err(40));
        let ratio = e1 / e2;
        assert!((12.0..20.0).contains(&ratio), "ratio {ratio}");
        assert!(e2 < 1e-6);
    }

    #[test]
    fn a_given_first_slope_is_the_evaluated_one() {
        // a nonlinear, time-dependent field: ẋ₀ = x₁, ẋ₁ = −sin x₀ + cos 3t
        let mut f = |t: f64, x: &[f64; 2]| [x[1], -x[0].sin() + (3.0 * t).cos()];
        let x = [0.3, -0.7];
        for n in [1, 2, 5] {
            let k1 = f(0.25, &x);
            let given = rk4_substeps_from_slope(&mut f, 0.25, &x, 0.1, n, &k1);
            let evaluated = rk4_substeps(&mut f, 0.25, &x, 0.1, n);
            assert_eq!(
                given.map(f64::to_bits),
                evaluated.map(f64::to_bits),
                "{n} substeps"
            );
        }
        // and the slope is used: a wrong one changes the result
        let wrong = [0.0, 0.0];
        let y = rk4_substeps_from_slope(&mut f, 0.25, &x, 0.1, 1, &wrong);
        assert_ne!(y, rk4_substeps(&mut f, 0.25, &x, 0.1, 1));
    }
}
