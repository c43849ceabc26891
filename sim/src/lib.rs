//! Closed-loop tracking simulation of the UR5: the study's comparison (SMC versus FGSTSM) and
//! the robustness scenarios it claimed but never showed (issue 4, docs/controllers.md §5).
//!
//! Data flow: a scenario file ([`config`]) is validated into a [`config::Scenario`]; a
//! [`simulate::Simulation`] builds the plant ([`plant`], [`model`]), the reference
//! ([`trajectory`]) and d̄; each controller (from the `controllers` crate) runs in the digital
//! (ZOH + RK4) or continuous (Dormand–Prince, [`integrate`]) loop; samples stream into the CSV
//! writer, the plot trace and the [`metrics`] accumulator; [`output`] writes JSON, figures and
//! the report; [`experiment`] strings this together for the `sim` binary.
//!
//! Units everywhere: SI, joint angles in rad, torques in N·m, flange positions in m in the
//! base frame (z up).

pub mod batch;
pub mod config;
pub mod csv_table;
pub mod dynamics_io;
pub mod energy;
mod error;
pub mod experiment;
pub mod identify;
pub mod integrate;
pub mod mass_solve;
pub mod metrics;
pub mod model;
pub mod output;
pub mod plant;
pub mod robot;
pub mod simulate;
pub mod stdout;
pub mod stiffness;
pub mod sweep;
pub mod trajectory;

pub use error::SimError;
