//! `summary.json`: the scenario as resolved, the controller configuration, the §5 metrics, the
//! run facts and the d̄ / reaching-condition check of one run.

use std::collections::BTreeMap;
use std::path::Path;

use serde::Serialize;

use controllers::ControllerConfig;

use crate::SimError;
use crate::simulate::{RunResult, Simulation};
use crate::stiffness::StiffnessEstimate;

/// What `summary.json` holds for one run.
#[derive(Clone, Debug, Serialize)]
pub struct RunSummary<'a> {
    /// Resolved scenario settings.
    pub scenario: BTreeMap<&'static str, serde_json::Value>,
    /// Controller label.
    pub label: &'a str,
    /// Controller configuration as JSON (every key explicit, including `law`).
    pub controller_config: serde_json::Value,
    /// RK4 substeps per control period in use (digital mode).
    pub substeps: Option<u32>,
    /// The plant's stiffness estimate behind the substep count.
    pub stiffness: StiffnessEstimate,
    /// Set-up warnings (e.g. an unstable substep count allowed with --allow-unstable).
    pub warnings: Vec<String>,
    /// True if the run reached `duration`.
    pub completed: bool,
    /// Why it stopped early, as text (also in `result.stop`).
    pub stop_message: Option<String>,
    /// Metrics, facts and d̄.
    pub result: &'a RunResult,
    /// CSV rows written.
    pub csv_rows: Option<u64>,
}

impl<'a> RunSummary<'a> {
    /// Assembles the summary of `result` of `config` on `sim`.
    pub fn new(
        sim: &Simulation,
        config: &ControllerConfig,
        result: &'a RunResult,
        csv_rows: Option<u64>,
    ) -> Self {
        Self {
            scenario: sim.scenario().echo(),
            label: &result.label,
            controller_config: serde_json::to_value(config).unwrap_or(serde_json::Value::Null),
            substeps: result.facts.substeps,
            stiffness: sim.stiffness().clone(),
            warnings: sim.warnings().to_vec(),
            completed: result.stop.is_none(),
            stop_message: result.stop.as_ref().map(ToString::to_string),
            result,
            csv_rows,
        }
    }
}

/// Writes any serialisable value as pretty JSON (non-finite numbers become `null`).
///
/// # Errors
/// [`SimError::Write`].
pub fn write_json<T: Serialize>(path: &Path, value: &T) -> Result<(), SimError> {
    let text = serde_json::to_string_pretty(value).map_err(|e| SimError::Write {
        path: path.to_path_buf(),
        source: std::io::Error::other(e),
    })?;
    std::fs::write(path, text + "\n").map_err(|source| SimError::Write {
        path: path.to_path_buf(),
        source,
    })
}
