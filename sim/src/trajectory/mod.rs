//! Reference trajectories in joint space: a quintic point-to-point move then a hold, a Cartesian
//! arc of the flange tracked in joint space, and a user's table of knots read from CSV.
//!
//! Every trajectory is a pure function of time (`&self`, no hidden state), so the same
//! reference can be sampled by the ZOH loop, by the adaptive integrator at arbitrary times and
//! by the metrics (feed-forward torque) without coordination.

mod arc;
mod quintic;
mod table;

pub use arc::{ArcError, ArcSpec, CartesianArc, MAX_KNOTS as MAX_ARC_KNOTS};
pub use quintic::{Quintic, quintic_blend};
pub use table::{MAX_ROWS as MAX_TABLE_ROWS, TableTrajectory};

use controllers::Reference;

/// A desired joint motion `t ↦ (q_d, q̇_d, q̈_d)` (rad, rad/s, rad/s²), constant after
/// [`Trajectory::settle_time`].
pub trait Trajectory: Send + Sync {
    /// Samples the reference at time `t` (s). Before 0 it returns the start at rest; after
    /// the settle time it returns the final hold position at rest.
    fn sample(&self, t: f64) -> Reference;
    /// Time (s) from which the reference is a constant hold (the move duration `T_move`).
    fn settle_time(&self) -> f64;
}

/// The reference outside a motion on [0, `end`]: `first` at rest before 0 (and for a NaN time),
/// `last` at rest from `end` on; `None` inside.
#[inline]
pub(crate) fn held(
    t: f64,
    end: f64,
    first: &[f64; controllers::DOF],
    last: &[f64; controllers::DOF],
) -> Option<Reference> {
    let q = if t.is_nan() || t <= 0.0 {
        *first
    } else if t >= end {
        *last
    } else {
        return None;
    };
    Some(Reference {
        q,
        ..Reference::default()
    })
}

/// A trajectory chosen at run time (keeps the closed loop monomorphic and `match`-dispatched).
#[derive(Clone, Debug)]
pub enum AnyTrajectory {
    /// Joint-space quintic then hold.
    Quintic(Quintic),
    /// Flange arc through inverse kinematics, interpolated by quintic Hermite segments.
    Arc(CartesianArc),
    /// Knots from a CSV file, joined by quintic Hermite segments.
    Table(std::sync::Arc<TableTrajectory>),
}

impl Trajectory for AnyTrajectory {
    #[inline]
    fn sample(&self, t: f64) -> Reference {
        match self {
            Self::Quintic(q) => q.sample(t),
            Self::Arc(a) => a.sample(t),
            Self::Table(k) => k.sample(t),
        }
    }
    fn settle_time(&self) -> f64 {
        match self {
            Self::Quintic(q) => q.settle_time(),
            Self::Arc(a) => a.settle_time(),
            Self::Table(k) => k.settle_time(),
        }
    }
}
