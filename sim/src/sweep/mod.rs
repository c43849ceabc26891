//! Campaigns (`sim sweep`): the same comparison over grids of scenario and gain values and over
//! Monte Carlo draws of plant uncertainty, run in parallel, streamed to `runs.csv`, resumable,
//! shardable (Slurm job arrays) and summarised with quantiles, failure rates and paired
//! differences with bootstrap intervals (docs/campaigns.md).
//!
//! Data flow: a spec file ([`spec`]) is validated into a [`spec::Campaign`]; [`plan`] turns
//! sample index s = g·R + r into a scenario (grid point g's values and replicate r's draws,
//! seeded by (spec seed, r) only); [`runner`] simulates the pending samples on a thread pool and
//! appends one [`runs`] row per (sample, controller); [`summary`] computes `summary.json` and
//! `metrics.md` from the rows alone; [`figures`] and [`report`] draw them; [`shard`] merges
//! shard outputs and [`slurm`] writes the job-array scripts.

pub mod columns;
pub mod figures;
pub mod report;
pub mod runs;
pub mod stats;
pub mod summary;
