//! Zero-order Takagi–Sugeno fuzzy systems: membership functions, the K1 rule table, inference and `.fis` I/O.
//!
//! The built-in scheduler ([`TableScheduler`]) is docs/controllers.md §3: five uniform triangles per
//! normalised input, a 5×5 rule table, product t-norm, weighted average. [`SugenoSystem`] is a
//! general zero-order Sugeno system read from (and written to) MATLAB's `.fis` text format, so
//! a scheduler tuned in MATLAB can replace the table. [`FuzzyGainScheduler`] adds the per-joint
//! scaling and gain range.

mod fis;
mod membership;
mod rules;
mod scheduler;

pub use fis::{
    AndMethod, Connective, Defuzzification, FisError, FisInput, FisOutput, FisRule,
    InputMembership, MAX_INPUTS as FIS_MAX_INPUTS, MAX_MFS as FIS_MAX_MFS,
    MAX_PARAMS as FIS_MAX_PARAMS, MAX_RULES as FIS_MAX_RULES, OrMethod, SugenoSystem,
};
pub use membership::{
    MembershipFunction, TERM_NAMES, TERMS, Trapezoid, Triangle, UniformPartition,
};
pub use rules::{OutputLabel, RuleTable};
pub(crate) use scheduler::SchedulerConstants;
pub use scheduler::{DEFAULT_SINGLETONS, FuzzyGainScheduler, GainSurface, TableScheduler};
