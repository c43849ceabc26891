//! Symbolic recursive Newton–Euler code generator for serial arms described by DH tables or URDF.
//!
//! Data flow: a robot file (`robots/*.toml`, or `robots/*.urdf` through [`urdf`]) is validated into a [`Robot`]; [`Model`] holds its
//! precomputed constants; the algorithms ([`rnea`], [`crba`], [`kinematics`], [`solve`]) are
//! written once over [`Scalar`], so with `f64` they are the numeric reference ([`NumericModel`])
//! and with [`expr::Sym`] they trace an expression DAG ([`terms`]); [`factor`] collects like terms
//! and pulls shared multipliers out of its sums, and [`emit`] turns it into flat, branch-free Rust.

pub mod base_parameters;
pub mod breakdown;
pub mod coefficients;
pub mod crba;
pub mod diff;
pub mod emit;
pub mod energy;
pub mod expr;
pub mod factor;
pub mod fast_hash;
pub mod inertials;
pub mod kinematics;
pub mod model;
pub mod numeric;
pub mod poly;
pub mod regressor;
pub mod representative;
pub mod rnea;
pub mod robot;
pub mod robot_files;
pub mod scalar;
pub mod solve;
pub mod terms;
pub mod urdf;

pub use emit::{
    GenerateError, GeneratedModule, OperationCounts, RuntimeLocation, generate_module,
    generate_runtime,
};
pub use model::Model;
pub use numeric::NumericModel;
pub use robot::{DOF, DhConvention, Joint, Link, Robot, RobotError, Transform};
pub use scalar::Scalar;
