//! Filtering and differentiation of uniformly sampled joint data, the same low-pass on every
//! signal ("parallel filtering").
//!
//! The low-pass s is a Hann (raised-cosine) window of 2w + 1 samples,
//! s_j ∝ 1 + cos(πj/(w + 1)), j = −w…w, normalised to Σ s_j = 1: symmetric (no phase lag),
//! positive, and smooth down to zero at its ends. Derivatives are the same smoother applied to
//! central differences, q̇_f = s ∗ (q_{k+1} − q_{k−1})/(2Δt) and
//! q̈_f = s ∗ (q_{k+1} − 2q_k + q_{k−1})/Δt², so q̇_f and q̈_f are exactly the central
//! differences of q_f = s ∗ q, and τ_f = s ∗ τ sees the same response: τ_f = Y_b(q_f, q̇_f,
//! q̈_f)·β holds up to the curvature of Y over one window. (Differentiating a local fit instead
//! gives each signal a different response and biases the estimate; a kernel with a step at its
//! ends, like the Savitzky–Golay smoother, amplifies position noise into q̈ by its edge weights
//! over Δt².) A wider window lowers the noise on q̈ and smooths more of the motion. The first
//! and last w + 1 samples get no estimate.

use controllers::DOF;

/// The smoothing weights of one centred window.
#[derive(Clone, Debug, PartialEq)]
pub struct Smoother {
    /// Half-width w (samples).
    pub half_width: usize,
    /// Sample period Δt (s).
    pub dt: f64,
    weights: Vec<f64>,
}

impl Smoother {
    /// The Hann smoother of half-width `half_width` (≥ 2) for sample period `dt` (s).
    pub fn new(half_width: usize, dt: f64) -> Smoother {
        let w = half_width.max(2);
        let raw: Vec<f64> = (0..=2 * w)
            .map(|j| {
                let x = (j as f64 - w as f64) / (w as f64 + 1.0);
                1.0 + (std::f64::consts::PI * x).cos()
            })
            .collect();
        let total: f64 = raw.iter().sum();
        Smoother {
            half_width: w,
            dt,
            weights: raw.iter().map(|v| v / total).collect(),
        }
    }

    /// Σ_j s_j · f(k + j − w) for a per-sample function f.
    fn smooth(&self, k: usize, f: impl Fn(usize) -> [f64; DOF]) -> [f64; DOF] {
        let mut out = [0.0; DOF];
        for (j, c) in self.weights.iter().enumerate() {
            let v = f(k + j - self.half_width);
            for i in 0..DOF {
                out[i] += c * v[i];
            }
        }
        out
    }

    /// Smoothed value at sample k (w ≤ k < len − w).
    pub fn value(&self, x: &[[f64; DOF]], k: usize) -> [f64; DOF] {
        self.smooth(k, |m| x[m])
    }

    /// Smoothed first derivative at sample k (w + 1 ≤ k < len − w − 1), per second.
    pub fn first(&self, x: &[[f64; DOF]], k: usize) -> [f64; DOF] {
        let h = 0.5 / self.dt;
        self.smooth(k, |m| {
            std::array::from_fn(|i| h * (x[m + 1][i] - x[m - 1][i]))
        })
    }

    /// Smoothed second derivative at sample k (w + 1 ≤ k < len − w − 1), per second².
    pub fn second(&self, x: &[[f64; DOF]], k: usize) -> [f64; DOF] {
        let h = 1.0 / (self.dt * self.dt);
        self.smooth(k, |m| {
            std::array::from_fn(|i| h * (x[m + 1][i] - 2.0 * x[m][i] + x[m - 1][i]))
        })
    }
}

/// Filtered states and torque at one sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FilteredSample {
    /// Sample index in the recording.
    pub index: usize,
    /// q (rad), q̇ (rad/s), q̈ (rad/s²), τ (N·m), all through the same filter.
    pub q: [f64; DOF],
    /// q̇.
    pub qd: [f64; DOF],
    /// q̈.
    pub qdd: [f64; DOF],
    /// τ.
    pub tau: [f64; DOF],
}

/// Filters every `stride`-th interior sample: q̇ and q̈ from the recorded q̇ when present
/// (its value and first derivative), else from q (first and second derivatives).
pub fn filter(
    q: &[[f64; DOF]],
    qd: Option<&[[f64; DOF]]>,
    tau: &[[f64; DOF]],
    window: &Smoother,
    stride: usize,
) -> Vec<FilteredSample> {
    let w = window.half_width;
    if q.len() < 2 * w + 3 {
        return Vec::new();
    }
    (w + 1..q.len() - w - 1)
        .step_by(stride.max(1))
        .map(|k| {
            let (v, a) = match qd {
                Some(qd) => (window.value(qd, k), window.first(qd, k)),
                None => (window.first(q, k), window.second(q, k)),
            };
            FilteredSample {
                index: k,
                q: window.value(q, k),
                qd: v,
                qdd: a,
                tau: window.value(tau, k),
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn derivatives_are_the_central_differences_of_the_smoothed_signal() {
        let dt = 1e-3;
        let f = |t: f64| (3.0 * t).sin() + 0.2 * t * t * t;
        let x: Vec<[f64; DOF]> = (0..300).map(|k| [f(k as f64 * dt); DOF]).collect();
        let sm = Smoother::new(10, dt);
        for k in [12, 150, 287] {
            let (a, b, c) = (
                sm.value(&x, k - 1)[0],
                sm.value(&x, k)[0],
                sm.value(&x, k + 1)[0],
            );
            let first = (c - a) / (2.0 * dt);
            let second = (c - 2.0 * b + a) / (dt * dt);
            assert!((sm.first(&x, k)[0] - first).abs() < 1e-9, "k {k}");
            assert!(
                (sm.second(&x, k)[0] - second).abs() < 1e-5 * second.abs().max(1.0),
                "k {k}"
            );
        }
    }

    #[test]
    fn a_line_is_kept_and_a_slow_sine_is_differentiated_closely() {
        let dt = 1e-3;
        let line: Vec<[f64; DOF]> = (0..100).map(|k| [0.5 + 2.0 * k as f64 * dt; DOF]).collect();
        let sm = Smoother::new(10, dt);
        assert!((sm.value(&line, 50)[0] - (0.5 + 0.1)).abs() < 1e-14);
        assert!((sm.first(&line, 50)[0] - 2.0).abs() < 1e-10);
        assert!(sm.second(&line, 50)[0].abs() < 1e-6);
        // 1 Hz sine, 41-sample window: the Hann response at 1 Hz is 1 − O((ωwΔt)²) ≈ 0.99
        let omega = std::f64::consts::TAU;
        let x: Vec<[f64; DOF]> = (0..2000)
            .map(|k| [(omega * k as f64 * dt).sin(); DOF])
            .collect();
        let sm = Smoother::new(20, dt);
        for k in (100..1900).step_by(97) {
            let t = k as f64 * dt;
            let a = sm.second(&x, k)[0];
            let exact = -omega * omega * (omega * t).sin();
            assert!(
                (a - exact).abs() < 1e-2 * omega * omega,
                "k {k}: {a} vs {exact}"
            );
        }
    }
}
