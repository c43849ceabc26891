//! Identification of the base parameters β from recorded joint data (`sim identify`).
//!
//! Data flow: CSV recordings ([`data`]) → one low-pass on q (or q̇) and τ, derivatives as
//! central differences of the filtered signal ([`differentiate`]) → each recording split into an
//! estimation part and a trailing validation part → weighted least squares over the
//! generated base regressor Y_b ([`estimate`]) → optionally a physically consistent π whose β
//! matches ([`consistent`]) → the estimate with standard deviations and the validation error,
//! next to the robot file's own β ([`report`]).

pub mod consistent;
pub mod data;
pub mod differentiate;
pub mod estimate;
pub mod report;

use std::path::PathBuf;

use crate::robot::{GeneratedRobot, RobotName};
use data::Recording;
use differentiate::{FilteredSample, Smoother, filter};
use estimate::{Estimate, EstimateError, Prediction, predict, weighted_least_squares};

/// What went wrong in identification; every message names the file (and line) at fault.
#[derive(Debug, thiserror::Error)]
pub enum IdentifyError {
    /// A data file cannot be read.
    #[error("{}: cannot read: {source}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// A data file is malformed.
    #[error("{file}: line {line}: {message}")]
    Data {
        /// The file.
        file: String,
        /// 1-based line.
        line: usize,
        /// What is wrong, with the column and value.
        message: String,
    },
    /// An option is out of range.
    #[error("invalid option `{option}` = {value}: {reason}")]
    Option {
        /// The option.
        option: &'static str,
        /// Its value.
        value: String,
        /// What was expected.
        reason: String,
    },
    /// The least-squares problem cannot be solved from this data.
    #[error("{origin}: {source}")]
    Estimate {
        /// The recordings.
        origin: String,
        /// Why.
        source: EstimateError,
    },
}

/// Settings of one identification.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IdentifyOptions {
    /// Smoothing window length (s); rounded to an odd number of samples ≥ 5.
    pub window: f64,
    /// Use every `stride`-th filtered sample (0: one window length, so the filtered noise of
    /// consecutive samples used is nearly uncorrelated).
    pub stride: usize,
    /// Trailing fraction of each recording kept out of the estimate for validation (0: none;
    /// samples within a window of the split are used by neither part).
    pub validation_fraction: f64,
    /// The recorded τ_k is the torque held over [t_k, t_k + Δt) (a zero-order hold, as in the
    /// simulator's `timeseries.csv`), not a sample at t_k: it is then moved to the sample
    /// instants as ½(τ_{k−1} + τ_k), removing the half-period lag of the hold.
    pub held_torque: bool,
    /// Also find a physically consistent π whose β matches the estimate ([`consistent`]).
    pub physical: bool,
}

impl Default for IdentifyOptions {
    fn default() -> Self {
        IdentifyOptions {
            window: 0.03,
            stride: 0,
            validation_fraction: 0.25,
            held_torque: false,
            physical: false,
        }
    }
}

/// The result of [`identify`].
#[derive(Clone, Debug, PartialEq)]
pub struct Identification {
    /// Robot whose base regressor was used.
    pub robot: GeneratedRobot,
    /// Names of the recordings.
    pub recordings: Vec<String>,
    /// Options used, with the window in samples and the stride resolved.
    pub options: IdentifyOptions,
    /// Sample period of the recordings (s).
    pub sample_period: f64,
    /// Half-width of the window (samples).
    pub half_width: usize,
    /// Stride (samples) in use.
    pub stride: usize,
    /// The estimate.
    pub estimate: Estimate,
    /// β̂ on the validation samples (`None` when there are none, e.g. a fraction of 0).
    pub validation: Option<Prediction>,
    /// The robot file's β on the validation samples (what identification improved on).
    pub nominal_validation: Option<Prediction>,
    /// Validation samples used.
    pub validation_samples: usize,
    /// The physically consistent set, if asked for, with its β's validation (if any).
    pub physical: Option<(consistent::Consistent, Option<Prediction>)>,
}

/// Torques held over [t_k, t_k + Δt) moved to the instants t_k: ½(τ_{k−1} + τ_k) (the first
/// sample is kept).
fn at_sample_instants(tau: &[[f64; controllers::DOF]]) -> Vec<[f64; controllers::DOF]> {
    (0..tau.len())
        .map(|k| {
            if k == 0 {
                tau[0]
            } else {
                std::array::from_fn(|i| 0.5 * (tau[k - 1][i] + tau[k][i]))
            }
        })
        .collect()
}

/// Identifies β of `robot` from `recordings` (see the module docs).
///
/// # Errors
/// [`IdentifyError`] for bad options, recordings of different sample periods, or data that
/// cannot determine β.
pub fn identify(
    robot: GeneratedRobot,
    recordings: &[Recording],
    options: &IdentifyOptions,
) -> Result<Identification, IdentifyError> {
    if !(options.validation_fraction >= 0.0 && options.validation_fraction < 0.9) {
        return Err(IdentifyError::Option {
            option: "--validation-fraction",
            value: options.validation_fraction.to_string(),
            reason: "expected a fraction in [0, 0.9)".into(),
        });
    }
    let Some(first) = recordings.first() else {
        return Err(IdentifyError::Option {
            option: "DATA",
            value: "(none)".into(),
            reason: "give at least one recording".into(),
        });
    };
    let dt = first.dt;
    if let Some(r) = recordings.iter().find(|r| (r.dt - dt).abs() > 1e-6 * dt) {
        return Err(IdentifyError::Option {
            option: "DATA",
            value: r.origin.clone(),
            reason: format!(
                "sample period {} s differs from {}'s {dt} s",
                r.dt, first.origin
            ),
        });
    }
    if !(options.window.is_finite() && options.window > 0.0) {
        return Err(IdentifyError::Option {
            option: "--window",
            value: options.window.to_string(),
            reason: "expected a positive window length in seconds".into(),
        });
    }
    // the window must fit into the longest recording with room for the central differences
    let longest = recordings.iter().map(Recording::len).max().unwrap_or(0);
    let half_width_f = (options.window / dt / 2.0).round().max(2.0);
    if 2.0 * half_width_f + 3.0 > longest as f64 {
        return Err(IdentifyError::Option {
            option: "--window",
            value: options.window.to_string(),
            reason: format!(
                "a window of {} samples does not fit into the longest recording ({longest} samples of {dt} s)",
                2.0 * half_width_f + 1.0
            ),
        });
    }
    let half_width = half_width_f as usize;
    let stride = if options.stride == 0 {
        2 * half_width + 1
    } else {
        options.stride
    };
    let window = Smoother::new(half_width, dt);
    let mut estimation: Vec<FilteredSample> = Vec::new();
    let mut validation: Vec<FilteredSample> = Vec::new();
    for r in recordings {
        let tau = if options.held_torque {
            at_sample_instants(&r.tau)
        } else {
            r.tau.clone()
        };
        let samples = filter(&r.q, r.qd.as_deref(), &tau, &window, stride);
        let split = (r.len() as f64 * (1.0 - options.validation_fraction)) as usize;
        // samples whose window reaches across the split would see data of both parts
        let guard = half_width + 1;
        for s in samples {
            if s.index + guard < split {
                estimation.push(s);
            } else if s.index >= split + guard {
                validation.push(s);
            }
        }
    }
    let origin = recordings
        .iter()
        .map(|r| r.origin.as_str())
        .collect::<Vec<_>>()
        .join(", ");
    let estimate = weighted_least_squares(robot, &estimation)
        .map_err(|source| IdentifyError::Estimate { origin, source })?;
    let (validation_prediction, nominal_validation) = if validation.is_empty() {
        (None, None)
    } else {
        (
            Some(predict(robot, &estimate.beta, &validation)),
            Some(predict(robot, robot.nominal_base_parameters(), &validation)),
        )
    };
    let physical = if options.physical {
        let file =
            RobotName::Generated(robot)
                .robot()
                .map_err(|message| IdentifyError::Option {
                    option: "--robot",
                    value: robot.name().into(),
                    reason: message,
                })?;
        let model = codegen::Model::new(&file);
        let base = codegen::base_parameters::BaseParameters::find(
            &model,
            codegen::emit::BASE_PARAMETER_STATES,
            codegen::emit::BASE_PARAMETER_SEED,
        )
        .map_err(|e| IdentifyError::Option {
            option: "--robot",
            value: robot.name().into(),
            reason: e.to_string(),
        })?;
        let pi0 = codegen::regressor::standard_parameters(&model);
        let set = consistent::consistent_parameters(
            &consistent::grouping_matrix(&base),
            &estimate.beta,
            &estimate.std,
            &pi0,
        );
        let prediction = (!validation.is_empty()).then(|| predict(robot, &set.beta, &validation));
        Some((set, prediction))
    } else {
        None
    };
    Ok(Identification {
        robot,
        recordings: recordings.iter().map(|r| r.origin.clone()).collect(),
        options: *options,
        sample_period: dt,
        half_width,
        stride,
        estimate,
        validation: validation_prediction,
        nominal_validation,
        validation_samples: validation.len(),
        physical,
    })
}
