//! ODE integrators for the plant state `x = (q, q̇)`: fixed-step classical RK4 (the digital
//! mode, with the control torque held between samples) and adaptive Dormand–Prince 5(4)
//! (the continuous mode, like MATLAB's `ode45`).
//!
//! Both work on fixed-size arrays `[f64; N]` and a right-hand side `f(t, x) -> ẋ` given as a
//! `FnMut` closure, so the closed loop stays allocation-free.
//!
//! Why our own Dormand–Prince: the maintained Rust ODE crates checked (`ode_solvers` 0.6.2)
//! depend on nalgebra 0.34, while this workspace pins one nalgebra major (0.35); the method is
//! ~150 lines with the published tableau and Hairer's error norm and step control, tested
//! below against closed-form solutions.

mod dopri5;
mod rk4;

pub use dopri5::{Dopri5, Dopri5Options, IntegrateError, StepStats};
pub use rk4::{rk4_step, rk4_step_from_slope, rk4_substeps, rk4_substeps_from_slope};
