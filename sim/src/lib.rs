//! Closed-loop tracking simulation of the UR5 (see issue 4).
pub mod config;
mod error;
pub mod integrate;
pub mod metrics;
pub mod trajectory;
pub use error::SimError;
