//! Adaptive Dormand–Prince 5(4) (Dormand & Prince 1980; Hairer, Nørsett & Wanner, *Solving
//! ODEs I*, §II.4–5): the 7-stage FSAL pair behind MATLAB's `ode45`.
//!
//! The error of a step is measured in Hairer's scaled RMS norm
//! `err = sqrt( 1/N Σᵢ (δᵢ / (atol + rtol·max(|xᵢ|, |x⁺ᵢ|)))² )`, a step is accepted when
//! `err ≤ 1`, and the next step is `h·min(5, max(0.2, 0.9·err^(−1/5)))`. The solver keeps the
//! step size (and the FSAL derivative) between calls, so a run integrated sample by sample
//! behaves like one long integration that stops at every sample time.

/// Tolerances and limits of the adaptive integrator.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dopri5Options {
    /// Relative tolerance (dimensionless), > 0.
    pub rtol: f64,
    /// Absolute tolerance (state units: rad and rad/s), > 0.
    pub atol: f64,
    /// First trial step (s).
    pub initial_step: f64,
    /// Largest step (s).
    pub max_step: f64,
    /// Smallest step (s): a step that must shrink below it is a step-size collapse.
    pub min_step: f64,
    /// Maximum number of attempted steps in one call of [`Dopri5::integrate`] (one sample
    /// interval in the simulator): more is treated as a step-size collapse.
    pub max_steps_per_call: u64,
}

impl Default for Dopri5Options {
    fn default() -> Self {
        Self {
            rtol: 1e-8,
            atol: 1e-10,
            initial_step: 1e-4,
            max_step: 1e-2,
            min_step: 1e-12,
            max_steps_per_call: 1_000_000,
        }
    }
}

/// Step statistics of an adaptive run.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct StepStats {
    /// Accepted steps.
    pub accepted: u64,
    /// Rejected steps (error too large or a non-finite stage).
    pub rejected: u64,
    /// Right-hand-side evaluations.
    pub rhs_evaluations: u64,
    /// Smallest accepted step (s); `+∞` before the first step. Steps shortened only to land
    /// on a requested end time are not counted.
    pub smallest_step: f64,
    /// Largest accepted step (s).
    pub largest_step: f64,
}

/// Failure of the adaptive integrator.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum IntegrateError {
    /// The controller would need a step below `min_step`: the right-hand side is too stiff or
    /// not smooth enough (the NTSM law is not Lipschitz at ė = 0, controllers.md §2).
    #[error(
        "step size collapsed at t = {t:.6} s: h = {step:.3e} s < min-step {min_step:.3e} s \
         (right-hand side too stiff or not smooth; run this controller in digital mode)"
    )]
    StepSizeCollapse {
        /// Time (s) of the failed step.
        t: f64,
        /// Step (s) that would have been needed.
        step: f64,
        /// Configured minimum (s).
        min_step: f64,
    },
    /// Too many attempted steps in one call: the step size has collapsed to a tiny but
    /// still admissible value (a relay-like or non-Lipschitz right-hand side), and the run
    /// would take hours.
    #[error(
        "step size collapsed between t = {t0:.6} s and t = {t1:.6} s: more than {max_steps} \
         steps (smallest {smallest:.3e} s) for one sample interval (right-hand side not smooth; \
         run this controller in digital mode)"
    )]
    TooManySteps {
        /// Interval start (s).
        t0: f64,
        /// Interval end (s).
        t1: f64,
        /// The configured limit.
        max_steps: u64,
        /// Smallest accepted step in this call (s).
        smallest: f64,
    },
}

// Dormand–Prince 5(4) tableau.
const C2: f64 = 1.0 / 5.0;
const C3: f64 = 3.0 / 10.0;
const C4: f64 = 4.0 / 5.0;
const C5: f64 = 8.0 / 9.0;
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
const B1: f64 = 35.0 / 384.0;
const B3: f64 = 500.0 / 1113.0;
const B4: f64 = 125.0 / 192.0;
const B5: f64 = -2187.0 / 6784.0;
const B6: f64 = 11.0 / 84.0;
// Error coefficients e = b (5th order) − b̂ (4th order).
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;

/// Adaptive Dormand–Prince 5(4) integrator state: options, the current step proposal, the
/// first-same-as-last derivative and the statistics.
#[derive(Clone, Debug)]
pub struct Dopri5<const N: usize> {
    options: Dopri5Options,
    h: f64,
    fsal: Option<(f64, [f64; N])>,
    stats: StepStats,
}

impl<const N: usize> Dopri5<N> {
    /// A fresh integrator with `options` (validated by the scenario loader).
    pub fn new(options: Dopri5Options) -> Self {
        Self {
            options,
            h: options.initial_step,
            fsal: None,
            stats: StepStats {
                smallest_step: f64::INFINITY,
                ..StepStats::default()
            },
        }
    }

    /// Statistics accumulated over every call so far.
    pub fn stats(&self) -> StepStats {
        self.stats
    }

    /// Forgets the cached derivative, e.g. after the right-hand side changed discontinuously.
    pub fn invalidate_derivative(&mut self) {
        self.fsal = None;
    }

    /// Advances `x` from `t0` to exactly `t1 > t0` with adaptive steps.
    ///
    /// # Errors
    /// [`IntegrateError::StepSizeCollapse`] when the step would fall below `min_step`, and
    /// [`IntegrateError::TooManySteps`] when the per-call limit is exceeded. `x` then holds the
    /// last accepted state.
    pub fn integrate<F>(
        &mut self,
        f: &mut F,
        t0: f64,
        t1: f64,
        x: &mut [f64; N],
    ) -> Result<(), IntegrateError>
    where
        F: FnMut(f64, &[f64; N]) -> [f64; N],
    {
        let o = self.options;
        let mut t = t0;
        let mut k1 = match self.fsal {
            Some((tf, k)) if tf == t0 => k,
            _ => {
                self.stats.rhs_evaluations += 1;
                f(t, x)
            }
        };
        let mut attempts = 0_u64;
        let mut smallest = f64::INFINITY;
        while t < t1 {
            attempts += 1;
            if attempts > o.max_steps_per_call {
                return Err(IntegrateError::TooManySteps {
                    t0,
                    t1,
                    max_steps: o.max_steps_per_call,
                    smallest,
                });
            }
            let remaining = t1 - t;
            let mut h = self.h.min(o.max_step);
            let landing = h >= remaining * (1.0 - 1e-12);
            if landing {
                h = remaining;
            }
            let y = *x;
            let s2: [f64; N] = std::array::from_fn(|i| y[i] + h * A21 * k1[i]);
            let k2 = f(t + C2 * h, &s2);
            let s3: [f64; N] = std::array::from_fn(|i| y[i] + h * (A31 * k1[i] + A32 * k2[i]));
            let k3 = f(t + C3 * h, &s3);
            let s4: [f64; N] =
                std::array::from_fn(|i| y[i] + h * (A41 * k1[i] + A42 * k2[i] + A43 * k3[i]));
            let k4 = f(t + C4 * h, &s4);
            let s5: [f64; N] = std::array::from_fn(|i| {
                y[i] + h * (A51 * k1[i] + A52 * k2[i] + A53 * k3[i] + A54 * k4[i])
            });
            let k5 = f(t + C5 * h, &s5);
            let s6: [f64; N] = std::array::from_fn(|i| {
                y[i] + h * (A61 * k1[i] + A62 * k2[i] + A63 * k3[i] + A64 * k4[i] + A65 * k5[i])
            });
            let k6 = f(t + h, &s6);
            let y_new: [f64; N] = std::array::from_fn(|i| {
                y[i] + h * (B1 * k1[i] + B3 * k3[i] + B4 * k4[i] + B5 * k5[i] + B6 * k6[i])
            });
            let k7 = f(t + h, &y_new);
            self.stats.rhs_evaluations += 6;

            let mut acc = 0.0;
            for i in 0..N {
                let d = h
                    * (E1 * k1[i] + E3 * k3[i] + E4 * k4[i] + E5 * k5[i] + E6 * k6[i] + E7 * k7[i]);
                let sc = o.atol + o.rtol * y[i].abs().max(y_new[i].abs());
                acc += (d / sc) * (d / sc);
            }
            let err = (acc / N as f64).sqrt();

            if err.is_finite() && err <= 1.0 {
                t = if landing { t1 } else { t + h };
                *x = y_new;
                k1 = k7;
                self.stats.accepted += 1;
                if !landing {
                    self.stats.smallest_step = self.stats.smallest_step.min(h);
                    smallest = smallest.min(h);
                }
                self.stats.largest_step = self.stats.largest_step.max(h);
                let fac = if err == 0.0 {
                    5.0
                } else {
                    (0.9 * err.powf(-0.2)).clamp(0.2, 5.0)
                };
                // A landing step may be artificially short; do not let it shrink the proposal.
                self.h = if landing {
                    self.h.max(h * fac)
                } else {
                    h * fac
                };
            } else {
                self.stats.rejected += 1;
                let fac = if err.is_finite() {
                    (0.9 * err.powf(-0.2)).clamp(0.1, 1.0)
                } else {
                    0.1
                };
                self.h = h * fac;
            }
            if self.h < o.min_step {
                return Err(IntegrateError::StepSizeCollapse {
                    t,
                    step: self.h,
                    min_step: o.min_step,
                });
            }
        }
        self.fsal = Some((t1, k1));
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exponential_decay_meets_the_tolerance() {
        let mut f = |_t: f64, x: &[f64; 1]| [-2.0 * x[0]];
        let mut solver = Dopri5::<1>::new(Dopri5Options {
            rtol: 1e-9,
            atol: 1e-12,
            ..Dopri5Options::default()
        });
        let mut x = [1.0];
        let mut t = 0.0;
        for _ in 0..100 {
            solver.integrate(&mut f, t, t + 0.03, &mut x).unwrap();
            t += 0.03;
        }
        assert!((x[0] - (-2.0 * t).exp()).abs() < 1e-9);
        let s = solver.stats();
        assert!(s.accepted > 0 && s.smallest_step > 0.0);
    }

    #[test]
    fn nonlipschitz_right_hand_side_collapses_with_an_error() {
        // ẋ = −sign(x)·|x|^0.1 ·1e3 chatters through 0: the step must collapse, not hang.
        let mut f = |_t: f64, x: &[f64; 1]| [-1e3 * x[0].signum() * x[0].abs().powf(0.1)];
        let mut solver = Dopri5::<1>::new(Dopri5Options {
            min_step: 1e-9,
            ..Dopri5Options::default()
        });
        let mut x = [1.0];
        let r = solver.integrate(&mut f, 0.0, 1.0, &mut x);
        assert!(
            matches!(r, Err(IntegrateError::StepSizeCollapse { .. })),
            "{r:?}"
        );
    }

    #[test]
    fn kepler_orbit_closes() {
        // Circular orbit of period 2π: the state returns to the start.
        let mut f = |_t: f64, x: &[f64; 4]| {
            let r3 = (x[0] * x[0] + x[1] * x[1]).powf(1.5);
            [x[2], x[3], -x[0] / r3, -x[1] / r3]
        };
        let mut solver = Dopri5::<4>::new(Dopri5Options::default());
        let mut x = [1.0, 0.0, 0.0, 1.0];
        solver
            .integrate(&mut f, 0.0, 2.0 * std::f64::consts::PI, &mut x)
            .unwrap();
        assert!((x[0] - 1.0).abs() < 1e-6 && x[1].abs() < 1e-6, "{x:?}");
    }
}
