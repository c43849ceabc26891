//! Closed-loop tracking simulation of the UR5 (see issue 4).
pub mod integrate;
pub mod metrics;
pub mod trajectory;
