//! Tracking controllers for a 6-DoF arm: computed torque, SMC, nonsingular terminal SMC and
//! fuzzy gain-scheduled terminal SMC (FGSTSM), with the signs of `docs/controllers.md`.
//!
//! Conventions (every law): joint errors are `e = q_d − q` and `ė = q̇_d − q̇` (rad, rad/s);
//! every gain is diagonal and applied elementwise; the torque has the common structure
//! `τ = M̂(q)·v + ĥ(q, q̇)` with `ĥ = Ĉ(q, q̇)q̇ + ĝ(q)` (N·m), and the switching terms of `v`
//! enter with a **plus** sign (more torque raises q̈, which lowers ë).
//!
//! | law | type | gains | preset constructors |
//! | --- | --- | --- | --- |
//! | computed torque | [`ComputedTorque`] | [`ComputedTorqueGains`] | `paper()`, `tuned()` |
//! | SMC | [`Smc`] | [`SmcGains`] | `paper()`, `tuned()` |
//! | NTSM | [`Ntsm`] | [`NtsmGains`] | `paper()`, `tuned()` |
//! | FGSTSM | [`Fgstsm`] | [`FgstsmGains`] | `paper()`, `tuned()` |
//!
//! [`ControllerConfig`] builds any of them by name, preset or TOML; [`acceleration_bound`]
//! computes docs/controllers.md's d̄. [`Dynamics`] is implemented for `ur5_dyn_generated::GeneratedRobot` (every compiled-in robot),
//! `ur5_dyn_generated::BaseParameterSet`, `codegen::NumericModel` and [`PerturbedModel`]. The fuzzy scheduler is the reusable [`fuzzy`] module.
//!
//! Every tracking law is written once over a [`Lane`] type (`f64`, or several states in SIMD
//! lanes) with the branch-free functions of [`fast_math`]: NTSM and FGSTSM evaluate their six
//! joints in lanes of one value (SMC and computed torque joint by joint, with the same
//! per-element operations), and [`LaneController`] runs a batch of independent runs, one per
//! lane, equal to the scalar law lane for lane, bit for bit.

mod batch;
mod bound;
mod computed_torque;
mod config;
pub mod fast_math;
mod fgstsm;
pub mod fuzzy;
mod gains;
mod interface;
pub mod lane;
mod linearizing;
mod models;
mod ntsm;
mod open_loop;
mod reaching;
mod smc;
mod switching;

pub use batch::{
    LaneController, LaneDynamics, LaneLawError, LaneReference, LaneSignals, LaneState,
};
pub use bound::{NotPositiveDefinite, acceleration_bound, spd_inverse};
pub use computed_torque::{ComputedTorque, ComputedTorqueGains};
pub use config::{ConfigError, ControllerConfig, Law, Preset};
pub use fgstsm::{DEFAULT_S_DOT_TIME_CONSTANT, Fgstsm, FgstsmGains, SDotFilter};
pub use gains::GainError;
pub use interface::{
    Controller, ControllerSignals, DOF, Dynamics, JointState, ModelEvaluation, Reference,
};
pub use lane::Lane;
pub use models::PerturbedModel;
pub use ntsm::{DEFAULT_SAMPLE_PERIOD, Ntsm, NtsmGains, Regularization};
pub use open_loop::{GravityCompensation, OpenLoopSettings, ZeroTorque};
pub use reaching::{NoBand, reaching_band};
pub use smc::{Smc, SmcGains, TUNED_K1};
pub use switching::{Switching, sat, sgn, sig, sig_pair, sig_regularized, tanh};
