//! Adaptive Dormand–Prince 5(4) (Dormand & Prince 1980; Hairer, Nørsett & Wanner, *Solving
//! ODEs I*, §II.4–5): the 7-stage FSAL pair behind MATLAB's `ode45`.
//!
//! The error of a step is measured in Hairer's scaled RMS norm
//! `err = sqrt( 1/N Σᵢ (δᵢ / (atol + rtol·max(|xᵢ|, |x⁺ᵢ|)))² )`, a step is accepted when
//! `err ≤ 1`, and the next step is `h·min(facmax, max(0.2, 0.9·err^(−1/5)))` with facmax = 5,
//! or 1 for the accepted step right after a rejection (Hairer's rule: the step that just failed
//! was too long, so do not grow again at once); a rejected step retries with
//! `h·min(1, max(0.1, 0.9·err^(−1/5)))`. The solver keeps the step size (and the FSAL
//! derivative, see [`Dopri5`] for when it is reused) between calls, so a run integrated sample
//! by sample behaves like one long integration that stops at every sample time.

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
    /// not smooth enough (the NTSM law is not Lipschitz at ė = 0, docs/controllers.md §2).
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

/// Derivative at the end of the last accepted step of a successful call, with the time and
/// the state the integrator left there (first same as last).
#[derive(Clone, Copy, Debug)]
struct Fsal<const N: usize> {
    t: f64,
    x: [f64; N],
    k: [f64; N],
}

/// One attempted step, recorded by the unit tests' step trace.
#[cfg(test)]
#[derive(Clone, Copy, Debug)]
struct TraceStep {
    t: f64,
    h: f64,
    accepted: bool,
}

/// Adaptive Dormand–Prince 5(4) integrator state: options, the current step proposal, the
/// first-same-as-last derivative and the statistics.
///
/// # Caller contract for the cached derivative (FSAL)
///
/// Each successful [`integrate`](Self::integrate) ends with `f(t1, x(t1))` already evaluated;
/// the next call reuses it instead of evaluating `f(t0, x)` again, saving one right-hand-side
/// evaluation per call. The reuse is tracked by step, not by comparing times for equality:
/// the next call reuses the derivative exactly when
///
/// * the previous call succeeded (an error forgets it),
/// * [`invalidate_derivative`](Self::invalidate_derivative) was not called since,
/// * the state handed in is, bit for bit, the state that call left in `x` (any change to any
///   component from outside, e.g. a controller writing its own part of an augmented state at
///   a sample, makes the integrator evaluate `f(t0, x)` afresh), and
/// * `t0` is that call's `t1` up to rounding (a caller computing sample times as `k·T` and
///   `k·T + T` differs by an ulp or two; a real jump in time is not a continuation).
///
/// What the integrator cannot see is a change of `f` itself: if anything `f` reads besides
/// `(t, x)` changes between two calls (a parameter, a held input, controller memory outside
/// `x`), call [`invalidate_derivative`](Self::invalidate_derivative) before the next call.
#[derive(Clone, Debug)]
pub struct Dopri5<const N: usize> {
    options: Dopri5Options,
    h: f64,
    fsal: Option<Fsal<N>>,
    /// The last attempted step was rejected: the next accepted step may not propose a larger
    /// one (facmax = 1, Hairer II.4).
    after_rejection: bool,
    stats: StepStats,
    #[cfg(test)]
    trace: Vec<TraceStep>,
}

impl<const N: usize> Dopri5<N> {
    /// A fresh integrator with `options` (validated by the scenario loader).
    pub fn new(options: Dopri5Options) -> Self {
        Self {
            options,
            h: options.initial_step,
            fsal: None,
            after_rejection: false,
            stats: StepStats {
                smallest_step: f64::INFINITY,
                ..StepStats::default()
            },
            #[cfg(test)]
            trace: Vec::new(),
        }
    }

    /// Statistics accumulated over every call so far.
    pub fn stats(&self) -> StepStats {
        self.stats
    }

    /// Forgets the cached derivative: call it when the right-hand side changed between two
    /// calls in a way the state does not show (see the caller contract on [`Dopri5`]).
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
        // Reuse only the derivative of the state this integrator left (see the type's docs);
        // taking it also forgets it, so an error below leaves nothing stale behind.
        let mut k1 = match self.fsal.take() {
            Some(c) if continues(&c, t0, x) => c.k,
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

            let accepted = err.is_finite() && err <= 1.0;
            #[cfg(test)]
            self.trace.push(TraceStep { t, h, accepted });
            if accepted {
                t = if landing { t1 } else { t + h };
                *x = y_new;
                k1 = k7;
                self.stats.accepted += 1;
                if !landing {
                    self.stats.smallest_step = self.stats.smallest_step.min(h);
                    smallest = smallest.min(h);
                }
                self.stats.largest_step = self.stats.largest_step.max(h);
                // facmax = 5, or 1 right after a rejection (the rejected step was too long).
                let fac_max = if self.after_rejection { 1.0 } else { 5.0 };
                self.after_rejection = false;
                let fac = if err == 0.0 {
                    fac_max
                } else {
                    (0.9 * err.powf(-0.2)).clamp(0.2, fac_max)
                };
                // A landing step may be artificially short; do not let it shrink the proposal.
                self.h = if landing {
                    self.h.max(h * fac)
                } else {
                    h * fac
                };
            } else {
                self.stats.rejected += 1;
                self.after_rejection = true;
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
        self.fsal = Some(Fsal {
            t: t1,
            x: *x,
            k: k1,
        });
        Ok(())
    }
}

/// Whether a call starting at `(t0, x)` continues where the call that cached `c` ended: the
/// same state bit for bit and the same time up to the rounding of the caller's sample times.
fn continues<const N: usize>(c: &Fsal<N>, t0: f64, x: &[f64; N]) -> bool {
    let same_state = c.x.iter().zip(x).all(|(a, b)| a.to_bits() == b.to_bits());
    same_state && (t0 - c.t).abs() <= 64.0 * f64::EPSILON * c.t.abs().max(t0.abs())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Options with `rtol = atol = tol` and no cap on the step, so the step size is set by the
    /// error control alone.
    fn tolerance(tol: f64) -> Dopri5Options {
        Dopri5Options {
            rtol: tol,
            atol: tol,
            max_step: 1e9,
            ..Dopri5Options::default()
        }
    }

    /// Accepted steps that directly follow a rejection, with the attempt after them.
    fn steps_after_rejections<const N: usize>(solver: &Dopri5<N>) -> Vec<(TraceStep, TraceStep)> {
        solver
            .trace
            .windows(3)
            .filter(|w| !w[0].accepted && w[1].accepted)
            .map(|w| (w[1], w[2]))
            .collect()
    }

    /// Global error at `t_end` of y' = −y, y' = 2y and the harmonic oscillator (ω = 2π), each
    /// integrated in one call from 0 with `options`, relative to the closed form's scale.
    fn closed_form_errors(options: Dopri5Options) -> [f64; 3] {
        let decay = {
            let mut s = Dopri5::<1>::new(options);
            let mut x = [1.0];
            s.integrate(&mut |_t, x: &[f64; 1]| [-x[0]], 0.0, 5.0, &mut x)
                .unwrap();
            (x[0] - (-5.0f64).exp()).abs()
        };
        let growth = {
            let mut s = Dopri5::<1>::new(options);
            let mut x = [1.0];
            s.integrate(&mut |_t, x: &[f64; 1]| [2.0 * x[0]], 0.0, 3.0, &mut x)
                .unwrap();
            (x[0] / 6.0f64.exp() - 1.0).abs()
        };
        let oscillator = {
            let w = 2.0 * std::f64::consts::PI;
            let mut s = Dopri5::<2>::new(options);
            let mut x = [1.0, 0.0];
            s.integrate(
                &mut |_t, x: &[f64; 2]| [x[1], -w * w * x[0]],
                0.0,
                5.25,
                &mut x,
            )
            .unwrap();
            // x(t) = cos ωt, ẋ = −ω sin ωt; at 5.25 periods: (0, −ω).
            (x[0] - 0.0).abs().max((x[1] / w + 1.0).abs())
        };
        [decay, growth, oscillator]
    }

    #[test]
    fn global_error_scales_with_the_tolerance() {
        let tols = [1e-4, 1e-7, 1e-10];
        let errors = tols.map(|tol| closed_form_errors(tolerance(tol)));
        for (p, name) in ["y' = -y", "y' = 2y", "oscillator"].iter().enumerate() {
            for (k, tol) in tols.iter().enumerate() {
                println!("{name}: tol {tol:.0e}: error {:.3e}", errors[k][p]);
            }
            for k in 0..tols.len() {
                // The local error is kept below tol per step, so the global one is a modest
                // multiple of tol on these well-conditioned problems (measured: error/tol =
                // 0.10–0.20 for y' = −y, 0.7–1.4 for y' = 2y, 8.8–9.4 for 5.25 periods of the
                // oscillator), and not far below it (no step much shorter than needed).
                let ratio = errors[k][p] / tols[k];
                assert!(
                    (0.01..=20.0).contains(&ratio),
                    "{name}: error {:.3e} at tol {:.0e}",
                    errors[k][p],
                    tols[k]
                );
            }
            for k in 0..tols.len() - 1 {
                // tol / 1000 must buy at least two orders of magnitude (≈ 1000^{5/5..5/4}).
                assert!(
                    errors[k + 1][p] <= 1e-2 * errors[k][p],
                    "{name}: error {:.3e} at tol {:.0e} vs {:.3e} at {:.0e}",
                    errors[k + 1][p],
                    tols[k + 1],
                    errors[k][p],
                    tols[k]
                );
            }
        }
    }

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
    fn a_sudden_front_forces_rejections_and_still_meets_the_tolerance() {
        // y' = sech²((t − 2)/w)/w, y = tanh((t − 2)/w) + c: flat, then a jump of 2 over ~w. The
        // step grows to the cap on the flat part and must be rejected (shrunk) at the front;
        // the cap (2.5·w) keeps a stage inside the front, so no step jumps over it unseen.
        let w = 2e-2;
        let mut f = |t: f64, _x: &[f64; 1]| {
            let c = ((t - 2.0) / w).cosh();
            [1.0 / (w * c * c)]
        };
        let tol = 1e-8;
        let mut solver = Dopri5::<1>::new(Dopri5Options {
            max_step: 2.5 * w,
            ..tolerance(tol)
        });
        let mut x = [(-2.0 / w).tanh()];
        solver.integrate(&mut f, 0.0, 4.0, &mut x).unwrap();
        let s = solver.stats();
        println!(
            "front: {s:?}, error {:.3e}",
            (x[0] - (2.0 / w).tanh()).abs()
        );
        assert!(s.rejected >= 2, "{s:?}");
        assert_eq!(s.largest_step, 2.5 * w, "{s:?}");
        // Every rejection is at the front (measured: 9, from t = 1.866 s to 2.036 s), and the
        // steps through it are much shorter than w.
        let front = |t: f64| (t - 2.0).abs() < 10.0 * w;
        assert!(solver.trace.iter().all(|st| st.accepted || front(st.t)));
        let through = solver
            .trace
            .iter()
            .filter(|st| st.accepted && (st.t - 2.0).abs() < w)
            .map(|st| st.h)
            .fold(f64::INFINITY, f64::min);
        assert!(
            through < 0.2 * w,
            "smallest step at the front {through:.3e} s"
        );
        assert!((x[0] - (2.0 / w).tanh()).abs() <= 10.0 * tol * 2.0, "{x:?}");
        // facmax = 1: the step after an accepted step that followed a rejection is no longer.
        let after = steps_after_rejections(&solver);
        assert!(!after.is_empty());
        for (acc, next) in after {
            assert!(next.h <= acc.h, "grew from {:.3e} to {:.3e}", acc.h, next.h);
        }
    }

    #[test]
    fn a_too_large_initial_step_is_rejected_and_the_retry_does_not_grow() {
        let tol = 1e-10;
        let mut solver = Dopri5::<2>::new(Dopri5Options {
            initial_step: 0.5,
            ..tolerance(tol)
        });
        let w = 2.0 * std::f64::consts::PI;
        let mut x = [1.0, 0.0];
        solver
            .integrate(
                &mut |_t, x: &[f64; 2]| [x[1], -w * w * x[0]],
                0.0,
                2.0,
                &mut x,
            )
            .unwrap();
        assert!(!solver.trace[0].accepted, "h0 = 0.5 s at tol 1e-10 passed");
        assert!(solver.stats().rejected >= 1);
        assert!(
            (x[0] - 1.0).abs() <= 10.0 * tol && (x[1] / w).abs() <= 10.0 * tol,
            "{x:?}"
        );
        let after = steps_after_rejections(&solver);
        assert!(!after.is_empty());
        for (acc, next) in after {
            assert!(next.h <= acc.h, "grew from {:.3e} to {:.3e}", acc.h, next.h);
        }
    }

    /// The harmonic oscillator integrated sample by sample as the simulator does (`t = k·T`,
    /// `[t, t + T]`, so `t + T` and the next `k·T` differ by rounding at many boundaries).
    fn sampled_oscillator(solver: &mut Dopri5<2>, x: &mut [f64; 2], calls: usize, evals: &mut u64) {
        let w = 3.0;
        let period = 1e-3;
        for k in 0..calls {
            let t = k as f64 * period;
            let mut f = |_t: f64, x: &[f64; 2]| {
                *evals += 1;
                [x[1], -w * w * x[0]]
            };
            solver.integrate(&mut f, t, t + period, x).unwrap();
        }
    }

    #[test]
    fn the_cached_derivative_is_reused_at_every_sample_boundary() {
        let mut solver = Dopri5::<2>::new(Dopri5Options::default());
        let mut x = [1.0, 0.0];
        let mut evals = 0;
        let calls = 2000;
        sampled_oscillator(&mut solver, &mut x, calls, &mut evals);
        let boundaries_with_rounding = (1..calls)
            .filter(|&k| (k - 1) as f64 * 1e-3 + 1e-3 != k as f64 * 1e-3)
            .count();
        assert!(boundaries_with_rounding > 100, "{boundaries_with_rounding}");
        let s = solver.stats();
        // One evaluation at the very start, six per attempted step, none per boundary.
        assert_eq!(
            s.rhs_evaluations,
            1 + 6 * (s.accepted + s.rejected),
            "{s:?}"
        );
        assert_eq!(evals, s.rhs_evaluations);
        let t = calls as f64 * 1e-3;
        assert!((x[0] - (3.0 * t).cos()).abs() < 1e-8, "{x:?}");
    }

    #[test]
    fn a_changed_state_or_time_or_an_invalidation_is_not_reused() {
        let mut solver = Dopri5::<2>::new(Dopri5Options::default());
        let mut x = [1.0, 0.0];
        let mut evals = 0;
        sampled_oscillator(&mut solver, &mut x, 10, &mut evals);
        // The first point `f` is evaluated at in one call from t0 to t1.
        let first_point = |solver: &mut Dopri5<2>, t0: f64, t1: f64, x: &mut [f64; 2]| {
            let mut first = None;
            let mut f = |tt: f64, x: &[f64; 2]| {
                first.get_or_insert((tt, *x));
                [x[1], -9.0 * x[0]]
            };
            solver.integrate(&mut f, t0, t1, x).unwrap();
            first.unwrap()
        };
        // Unchanged: continues without a fresh evaluation at (t, x).
        let t = 10.0 * 1e-3;
        let (t_first, _) = first_point(&mut solver, t, t + 1e-3, &mut x);
        assert!(t_first > t, "re-evaluated at the start: {t_first}");
        // One component changed by one ulp: evaluated afresh at the new state.
        let t = t + 1e-3;
        x[1] = f64::from_bits(x[1].to_bits() + 1);
        let x_changed = x;
        assert_eq!(
            first_point(&mut solver, t, t + 1e-3, &mut x),
            (t, x_changed)
        );
        // Same state, a real jump in time: not a continuation.
        let t = t + 1e-3;
        let x_before = x;
        assert_eq!(
            first_point(&mut solver, t + 0.5, t + 0.501, &mut x),
            (t + 0.5, x_before)
        );
        // Explicit invalidation (the right-hand side changed).
        let t = t + 0.501;
        solver.invalidate_derivative();
        let x_before = x;
        assert_eq!(first_point(&mut solver, t, t + 1e-3, &mut x), (t, x_before));
        // An error forgets the derivative too: x holds the last accepted state, not the end.
        let mut stiff = Dopri5::<1>::new(Dopri5Options {
            max_steps_per_call: 3,
            ..Dopri5Options::default()
        });
        let mut y = [1.0];
        let mut evals = 0;
        let mut g = |_t: f64, x: &[f64; 1]| {
            evals += 1;
            [-x[0]]
        };
        assert!(stiff.integrate(&mut g, 0.0, 1.0, &mut y).is_err());
        let before = evals;
        let y_left = y;
        let mut seen = None;
        let mut g = |tt: f64, x: &[f64; 1]| {
            seen.get_or_insert((tt, *x));
            [-x[0]]
        };
        stiff.integrate(&mut g, 0.5, 0.502, &mut y).unwrap();
        assert_eq!(seen, Some((0.5, y_left)));
        assert!(before > 0);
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
