//! Closed-loop tracking simulation of the UR5 (see issue 4).
pub mod config;
mod error;
pub mod integrate;
pub mod metrics;
pub mod model;
pub mod plant;
pub mod simulate;
pub mod trajectory;
pub use error::SimError;
