//! Classical fourth-order Runge–Kutta with a fixed step.

/// One RK4 step of `ẋ = f(t, x)` from `(t, x)` with step `h`:
/// `x⁺ = x + h/6 (k₁ + 2k₂ + 2k₃ + k₄)`, local error O(h⁵). Four evaluations of `f`.
#[inline]
pub fn rk4_step<const N: usize, F>(f: &mut F, t: f64, x: &[f64; N], h: f64) -> [f64; N]
where
    F: FnMut(f64, &[f64; N]) -> [f64; N],
{
    let k1 = f(t, x);
    let x2: [f64; N] = std::array::from_fn(|i| x[i] + 0.5 * h * k1[i]);
    let k2 = f(t + 0.5 * h, &x2);
    let x3: [f64; N] = std::array::from_fn(|i| x[i] + 0.5 * h * k2[i]);
    let k3 = f(t + 0.5 * h, &x3);
    let x4: [f64; N] = std::array::from_fn(|i| x[i] + h * k3[i]);
    let k4 = f(t + h, &x4);
    std::array::from_fn(|i| x[i] + h / 6.0 * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]))
}

/// Integrates from `t` over `span` seconds with `substeps` equal RK4 steps (`substeps ≥ 1`).
#[inline]
pub fn rk4_substeps<const N: usize, F>(
    f: &mut F,
    t: f64,
    x: &[f64; N],
    span: f64,
    substeps: u32,
) -> [f64; N]
where
    F: FnMut(f64, &[f64; N]) -> [f64; N],
{
    let n = substeps.max(1);
    let h = span / f64::from(n);
    let mut y = *x;
    for k in 0..n {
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
}
