//! Rigid-body dynamics of every robot file in `robots/` (the UR5 first), generated at build time by `codegen`.
//!
//! Every function is flat, branch-free and loop-free straight-line code on fixed-size arrays,
//! generic over the float type ([`Real`]: `f64`, `f32`), with sin/cos of each joint computed once
//! by a branch-free polynomial. Nothing allocates; the crate builds `no_std` without its default
//! `std` feature.
//!
//! Conventions (all functions): joint order base → flange; `q` in rad, `qd` in rad/s, `qdd` in
//! rad/s², `tau` in N·m; standard DH frames of the robot file, base z up, gravity as in the file.
//! The equation of motion is `M(q)q̈ + C(q,q̇)q̇ + g(q) = τ` (friction, see `friction`, is separate).
//!
//! | function | returns |
//! | --- | --- |
//! | `mass_matrix(q)` | M(q), 6×6, kg·m² |
//! | `gravity(q)` | g(q), N·m |
//! | `coriolis(q, qd)` | C(q,q̇)q̇, N·m |
//! | `bias(q, qd)` | h = C(q,q̇)q̇ + g(q), N·m |
//! | `coriolis_matrix(q, qd)` | C(q,q̇) (Christoffel form, Ṁ − 2C skew), N·m·s/rad |
//! | `inverse_dynamics(q, qd, qdd)` | τ = M q̈ + C q̇ + g, N·m |
//! | `mass_matrix_and_bias(q, qd)` | (M, h) from one fused evaluation |
//! | `forward_dynamics(q, qd, tau)` | q̈ = M⁻¹(τ − h), rad/s² (unrolled tip-first UDUᵀ solve) |
//! | `solve_mass_matrix(m, b)` | x = M⁻¹b for M as `mass_matrix_and_bias` returns it (its structural constants folded in; not for any other matrix) |
//! | `forward_kinematics(q)` | flange (R, p) in the base frame, p in m |
//! | `friction(qd)` | F_v q̇ + F_c tanh(q̇/v_s), N·m (zero for the UR files) |
//! | `base_parameters(pi)` | base parameters β(π) of standard parameters π (`STANDARD_PARAMETERS` long) |
//! | `parametric_coefficients(beta)` | the coefficients k (`PARAMETRIC_COEFFICIENTS` long) of base parameters β (`BASE_PARAMETERS` long): the numbers of the parametric functions that depend on β, computed once per β |
//! | `inverse_dynamics_p(k, q, qd, qdd)`, `mass_matrix_p(k, q)`, `bias_p(k, q, qd)`, `mass_matrix_and_bias_p(k, q, qd)`, `forward_dynamics_p(k, q, qd, tau)` | the same dynamics for any β given at run time through its k: a perturbed plant without regenerating code |
//! | `sparse_parametric_coefficients(beta)`, `inverse_dynamics_ps(k, …)`, `mass_matrix_ps`, `bias_ps`, `mass_matrix_and_bias_ps`, `forward_dynamics_ps` | the same for β that is zero wherever the robot file's is (`SPARSE_BASE_PARAMETERS`), as scaled masses and inertias keep it: the arithmetic of the fixed functions, within 2–12 % of their operation counts |
//!
//! `NOMINAL_BASE_PARAMETERS` is β of the robot file, `BASE_PARAMETER_GROUPING` the grouping as
//! text and `STANDARD_PARAMETER_NAMES`/`BASE_PARAMETER_NAMES` name the entries (see
//! `codegen::regressor` and `codegen::base_parameters`).
//!
//! Every robot file in `robots/` is compiled in as a module named after its file stem
//! (`robots/ur10e.toml` → [`ur10e`], `robots/ur5-paper.toml` → [`ur5_paper`]), and
//! [`GeneratedRobot`] is one dispatch type over all of them: its name, file, limits, base
//! parameters and every dynamics function, so that callers name no robot in their code
//! (`GeneratedRobot::from_name("ur10e")`). [`BaseParameterSet`] carries β of one robot with the
//! coefficients of the parametric family that fits it (the sparse one when β keeps the file's
//! zeros up to rounding, else the general one), computed once; [`BaseParameterLanes`] the same
//! for a batch of β over SIMD lanes. Adding an arm is dropping a file into `robots/`; editing or adding a file
//! regenerates the code on the next build.
//!
//! [`paper`] (= [`ur5_paper`]) is the fitted parameter set that reproduces the study's
//! g(0) = [0, −51.4896, −14.6133, 0, 0, 0] N·m; [`geared`] (= [`ur5_geared`]) is the UR5 with
//! estimated rotor inertia and friction. The crate root re-exports [`ur5`].
//!
//! ```
//! use ur5_dyn_generated::ur5;
//! let q: [f64; 6] = [0.1, -1.2, 0.8, 0.0, 0.5, 0.0];
//! let qd: [f64; 6] = [0.3, 0.0, -0.2, 0.1, 0.0, 0.0];
//! let (m, h) = ur5::mass_matrix_and_bias(&q, &qd); // kg·m², N·m
//! let tau: [f64; 6] = [0.0, 60.0, 20.0, 0.0, 0.0, 0.0];
//! let qdd = ur5::forward_dynamics(&q, &qd, &tau); // rad/s²
//! // the inverse dynamics of that acceleration gives the torque back
//! let back = ur5::inverse_dynamics(&q, &qd, &qdd);
//! assert!(back.iter().zip(&tau).all(|(a, b)| (a - b).abs() < 1e-9));
//! // and M q̈ + h is the same torque
//! let mqdd_h: Vec<f64> = (0..6).map(|i| (0..6).map(|j| m[i][j] * qdd[j]).sum::<f64>() + h[i]).collect();
//! assert!(mqdd_h.iter().zip(&tau).all(|(a, b)| (a - b).abs() < 1e-9));
//! ```
#![cfg_attr(not(feature = "std"), no_std)]

mod real {
    include!(concat!(env!("OUT_DIR"), "/real.rs"));
}
pub use real::{Real, sin_cos_f64, sin_cos6_f64, sin_cos6_f64x4x2};

include!(concat!(env!("OUT_DIR"), "/registry_generated.rs"));

mod registry;
pub use registry::{BaseParameterLanes, BaseParameterLengthError, ParametricValues};

/// The fitted set that reproduces the study's printed gravity torque (`robots/ur5-paper.toml`);
/// use it only to reproduce the study. The same module as [`ur5_paper`].
pub use ur5_paper as paper;

/// `robots/ur5.toml` plus estimated rotor (armature) inertia and joint friction (derived
/// estimates, not a UR5 identification; see the file): the same module as [`ur5_geared`]. The
/// armature is part of `mass_matrix`; `friction` returns the file's friction.
pub use ur5_geared as geared;

pub use ur5::*;

/// nalgebra adapters: the same functions on `nalgebra` fixed-size types.
#[cfg(feature = "nalgebra")]
pub mod na {
    use nalgebra::{Matrix3, Matrix6, Vector3, Vector6};

    fn arr(v: &Vector6<f64>) -> [f64; 6] {
        [v[0], v[1], v[2], v[3], v[4], v[5]]
    }

    fn mat(m: &[[f64; 6]; 6]) -> Matrix6<f64> {
        Matrix6::from_fn(|i, j| m[i][j])
    }

    /// M(q) (kg·m²) of the UR5.
    pub fn mass_matrix(q: &Vector6<f64>) -> Matrix6<f64> {
        mat(&super::ur5::mass_matrix(&arr(q)))
    }

    /// C(q, q̇) (Christoffel form) of the UR5.
    pub fn coriolis_matrix(q: &Vector6<f64>, qd: &Vector6<f64>) -> Matrix6<f64> {
        mat(&super::ur5::coriolis_matrix(&arr(q), &arr(qd)))
    }

    /// g(q) (N·m) of the UR5.
    pub fn gravity(q: &Vector6<f64>) -> Vector6<f64> {
        Vector6::from(super::ur5::gravity(&arr(q)))
    }

    /// h = C(q, q̇)q̇ + g(q) (N·m) of the UR5.
    pub fn bias(q: &Vector6<f64>, qd: &Vector6<f64>) -> Vector6<f64> {
        Vector6::from(super::ur5::bias(&arr(q), &arr(qd)))
    }

    /// τ = M q̈ + C q̇ + g (N·m) of the UR5.
    pub fn inverse_dynamics(
        q: &Vector6<f64>,
        qd: &Vector6<f64>,
        qdd: &Vector6<f64>,
    ) -> Vector6<f64> {
        Vector6::from(super::ur5::inverse_dynamics(&arr(q), &arr(qd), &arr(qdd)))
    }

    /// q̈ = M⁻¹(τ − h) (rad/s²) of the UR5.
    pub fn forward_dynamics(
        q: &Vector6<f64>,
        qd: &Vector6<f64>,
        tau: &Vector6<f64>,
    ) -> Vector6<f64> {
        Vector6::from(super::ur5::forward_dynamics(&arr(q), &arr(qd), &arr(tau)))
    }

    /// Flange orientation and position (m) of the UR5 in the base frame.
    pub fn forward_kinematics(q: &Vector6<f64>) -> (Matrix3<f64>, Vector3<f64>) {
        let (r, p) = super::ur5::forward_kinematics(&arr(q));
        (Matrix3::from_fn(|i, j| r[i][j]), Vector3::from(p))
    }
}
