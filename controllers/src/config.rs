//! Controller factory: a serde/TOML configuration tagged by `law`, named presets, and `build`.
//!
//! ```toml
//! law = "fgstsm"          # computed-torque | smc | ntsm | fgstsm | zero-torque | gravity-compensation
//! preset = "tuned"        # optional: start from a preset, then override keys below
//! phi = [0.02, 0.02, 0.02, 0.02, 0.02, 0.02]
//! ```
//!
//! Without `preset`, every required key of the law's gain struct must be given. Keys are
//! kebab-case and unknown keys are rejected.

use std::fmt;
use std::path::{Path, PathBuf};
use std::str::FromStr;

use serde::{Deserialize, Deserializer, Serialize};

use crate::fuzzy::{FisError, GainSurface, SugenoSystem};
use crate::gains::GainError;
use crate::{
    ComputedTorque, ComputedTorqueGains, Controller, Dynamics, Fgstsm, FgstsmGains,
    GravityCompensation, Ntsm, NtsmGains, OpenLoopSettings, Smc, SmcGains, ZeroTorque,
};

/// A configuration that cannot be turned into a controller.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    /// Malformed TOML, a missing or unknown key, or a value of the wrong type.
    #[error("controller config: {0}")]
    Toml(#[from] toml::de::Error),
    /// A gain fails validation (names field and joint).
    #[error("controller gains: {0}")]
    Gain(#[from] GainError),
    /// `law = "…"` is missing or not a string.
    #[error(
        "controller config: missing string key `law` (computed-torque, smc, ntsm, fgstsm, \
         zero-torque, gravity-compensation)"
    )]
    MissingLaw,
    /// Unknown law name.
    #[error(
        "unknown control law '{0}' (expected computed-torque, smc, ntsm, fgstsm, zero-torque or \
         gravity-compensation)"
    )]
    UnknownLaw(String),
    /// Unknown preset name (or `preset` not a string).
    #[error("unknown controller preset '{0}' (expected paper or tuned)")]
    UnknownPreset(String),
    /// The `.fis` file named by `fis-file` cannot be read.
    #[error("cannot read fuzzy system {}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The `.fis` file is malformed or uses an unsupported feature (names the line).
    #[error(transparent)]
    Fis(#[from] FisError),
}

/// The control laws: the four tracking laws and the two open-loop checks.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Law {
    /// Computed torque (PD on the feedback linearisation).
    ComputedTorque,
    /// SMC on `s = ė + Λe`.
    Smc,
    /// Nonsingular terminal SMC.
    Ntsm,
    /// Fuzzy gain-scheduled terminal SMC.
    Fgstsm,
    /// τ = 0: the free fall of the study's open-loop check (Fig. 6).
    ZeroTorque,
    /// τ = ĝ(q): the gravity-compensated hold of the study's open-loop check (Fig. 7).
    GravityCompensation,
}

impl Law {
    /// The four tracking laws, baseline first: the default set of every comparison.
    pub const ALL: [Law; 4] = [Law::ComputedTorque, Law::Smc, Law::Ntsm, Law::Fgstsm];

    /// The two open-loop laws (they ignore the reference).
    pub const OPEN_LOOP: [Law; 2] = [Law::ZeroTorque, Law::GravityCompensation];

    /// Every law: [`Law::ALL`] then [`Law::OPEN_LOOP`].
    pub const EVERY: [Law; 6] = [
        Law::ComputedTorque,
        Law::Smc,
        Law::Ntsm,
        Law::Fgstsm,
        Law::ZeroTorque,
        Law::GravityCompensation,
    ];

    /// Whether the law is an open-loop check (no feedback of the tracking error).
    pub fn is_open_loop(self) -> bool {
        matches!(self, Law::ZeroTorque | Law::GravityCompensation)
    }

    /// The `law = "…"` name (also the controller's `name()`).
    pub fn name(self) -> &'static str {
        match self {
            Law::ComputedTorque => "computed-torque",
            Law::Smc => "smc",
            Law::Ntsm => "ntsm",
            Law::Fgstsm => "fgstsm",
            Law::ZeroTorque => "zero-torque",
            Law::GravityCompensation => "gravity-compensation",
        }
    }
}

impl fmt::Display for Law {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Law {
    type Err = ConfigError;
    fn from_str(s: &str) -> Result<Self, ConfigError> {
        Law::EVERY
            .into_iter()
            .find(|l| l.name() == s)
            .ok_or_else(|| ConfigError::UnknownLaw(s.to_string()))
    }
}

/// Named gain sets.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Preset {
    /// The study's gains as read in docs/controllers.md §4 (reproduction).
    Paper,
    /// Gains chosen from docs/controllers.md's d̄ bound and the sampling limits (see each `tuned()`).
    Tuned,
}

impl Preset {
    /// Both presets.
    pub const ALL: [Preset; 2] = [Preset::Paper, Preset::Tuned];

    /// `"paper"` or `"tuned"`.
    pub fn name(self) -> &'static str {
        match self {
            Preset::Paper => "paper",
            Preset::Tuned => "tuned",
        }
    }
}

impl fmt::Display for Preset {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Preset {
    type Err = ConfigError;
    fn from_str(s: &str) -> Result<Self, ConfigError> {
        Preset::ALL
            .into_iter()
            .find(|p| p.name() == s)
            .ok_or_else(|| ConfigError::UnknownPreset(s.to_string()))
    }
}

/// Any controller's configuration, tagged by `law` in TOML.
///
/// `Deserialize` goes through [`ControllerConfig::from_toml_table`], so a scenario file can
/// embed a `[controller]` table with `law`, an optional `preset` and overrides, and gets the
/// same validation and error messages.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(tag = "law", rename_all = "kebab-case")]
#[allow(clippy::large_enum_variant)] // built once per run, never in a hot loop
pub enum ControllerConfig {
    /// `law = "computed-torque"`.
    ComputedTorque(ComputedTorqueGains),
    /// `law = "smc"`.
    Smc(SmcGains),
    /// `law = "ntsm"`.
    Ntsm(NtsmGains),
    /// `law = "fgstsm"`.
    Fgstsm(FgstsmGains),
    /// `law = "zero-torque"` (no settings).
    ZeroTorque(OpenLoopSettings),
    /// `law = "gravity-compensation"` (no settings).
    GravityCompensation(OpenLoopSettings),
}

impl ControllerConfig {
    /// The preset gains of a law, `tuned` designed for the generated UR5 ([`crate::TUNED_K1`]).
    pub fn preset(law: Law, preset: Preset) -> Self {
        Self::preset_for(law, preset, &crate::TUNED_K1)
    }

    /// The preset gains of a law with the `tuned` presets designed for a model whose
    /// switching-gain basis is `tuned_k1` = 1.25·d̄ (rad/s², see `SmcGains::tuned`); the `paper`
    /// preset does not depend on the model.
    pub fn preset_for(law: Law, preset: Preset, tuned_k1: &[f64; crate::DOF]) -> Self {
        match (law, preset) {
            (Law::ComputedTorque, Preset::Paper) => {
                Self::ComputedTorque(ComputedTorqueGains::paper())
            }
            (Law::ComputedTorque, Preset::Tuned) => {
                Self::ComputedTorque(ComputedTorqueGains::tuned())
            }
            (Law::Smc, Preset::Paper) => Self::Smc(SmcGains::paper()),
            (Law::Smc, Preset::Tuned) => Self::Smc(SmcGains::tuned_for(tuned_k1)),
            (Law::Ntsm, Preset::Paper) => Self::Ntsm(NtsmGains::paper()),
            (Law::Ntsm, Preset::Tuned) => Self::Ntsm(NtsmGains::tuned_for(tuned_k1)),
            (Law::Fgstsm, Preset::Paper) => Self::Fgstsm(FgstsmGains::paper()),
            (Law::Fgstsm, Preset::Tuned) => Self::Fgstsm(FgstsmGains::tuned_for(tuned_k1)),
            // no gains: every preset is the law itself
            (Law::ZeroTorque, _) => Self::ZeroTorque(OpenLoopSettings {}),
            (Law::GravityCompensation, _) => Self::GravityCompensation(OpenLoopSettings {}),
        }
    }

    /// `preset(law.parse()?, preset.parse()?)`, e.g. `from_names("fgstsm", "tuned")`.
    pub fn from_names(law: &str, preset: &str) -> Result<Self, ConfigError> {
        Ok(Self::preset(law.parse()?, preset.parse()?))
    }

    /// Parses a TOML document (see the module docs; `preset` optional) and validates it.
    pub fn from_toml_str(text: &str) -> Result<Self, ConfigError> {
        Self::from_toml_table(toml::from_str(text)?)
    }

    /// Like [`Self::from_toml_str`] for an already parsed table (e.g. a `[controller]` section of
    /// a scenario file).
    pub fn from_toml_table(table: toml::Table) -> Result<Self, ConfigError> {
        Self::from_toml_table_for(table, &crate::TUNED_K1)
    }

    /// Like [`Self::from_toml_table`], with a `preset = "tuned"` designed for the model whose
    /// switching-gain basis is `tuned_k1` (see [`Self::preset_for`]).
    pub fn from_toml_table_for(
        mut table: toml::Table,
        tuned_k1: &[f64; crate::DOF],
    ) -> Result<Self, ConfigError> {
        let Some(toml::Value::String(law)) = table.get("law") else {
            return Err(ConfigError::MissingLaw);
        };
        let law: Law = law.parse()?;
        let merged = match table.remove("preset") {
            None => table,
            Some(toml::Value::String(preset)) => {
                let base = Self::preset_for(law, preset.parse()?, tuned_k1);
                let mut merged = toml::Table::try_from(&base).expect("presets serialise to TOML");
                merged.extend(table);
                merged
            }
            Some(other) => return Err(ConfigError::UnknownPreset(other.to_string())),
        };
        let config = Self::from_law_table(law, merged)?;
        config.validate()?;
        Ok(config)
    }

    /// Deserialises the law's own gain struct (not through the tagged enum, so serde's error
    /// keeps the offending key).
    fn from_law_table(law: Law, mut table: toml::Table) -> Result<Self, ConfigError> {
        table.remove("law");
        Ok(match law {
            Law::ComputedTorque => Self::ComputedTorque(table.try_into()?),
            Law::Smc => Self::Smc(table.try_into()?),
            Law::Ntsm => Self::Ntsm(table.try_into()?),
            Law::Fgstsm => Self::Fgstsm(table.try_into()?),
            Law::ZeroTorque => Self::ZeroTorque(table.try_into()?),
            Law::GravityCompensation => Self::GravityCompensation(table.try_into()?),
        })
    }

    /// The configuration as TOML (with `law`, every key explicit), e.g. for a run's report.
    pub fn to_toml_string(&self) -> String {
        toml::to_string(self).expect("controller configs serialise to TOML")
    }

    /// Which law this configures.
    pub fn law(&self) -> Law {
        match self {
            Self::ComputedTorque(_) => Law::ComputedTorque,
            Self::Smc(_) => Law::Smc,
            Self::Ntsm(_) => Law::Ntsm,
            Self::Fgstsm(_) => Law::Fgstsm,
            Self::ZeroTorque(_) => Law::ZeroTorque,
            Self::GravityCompensation(_) => Law::GravityCompensation,
        }
    }

    /// Validates the gains (the `.fis` file, if any, is read only by [`Self::build`]).
    pub fn validate(&self) -> Result<(), GainError> {
        match self {
            Self::ComputedTorque(g) => g.validate(),
            Self::Smc(g) => g.validate(),
            Self::Ntsm(g) => g.validate(),
            Self::Fgstsm(g) => g.validate(),
            Self::ZeroTorque(_) | Self::GravityCompensation(_) => Ok(()),
        }
    }

    /// The controller sample period T (s) the law was configured for, if it uses one (NTSM for
    /// `Regularization::Auto`, FGSTSM for the ṡ filter).
    pub fn sample_period(&self) -> Option<f64> {
        match self {
            Self::Ntsm(g) => Some(g.sample_period),
            Self::Fgstsm(g) => Some(g.sample_period),
            Self::ComputedTorque(_)
            | Self::Smc(_)
            | Self::ZeroTorque(_)
            | Self::GravityCompensation(_) => None,
        }
    }

    /// Sets the sample period T (s) where the law uses one, so it matches the loop that runs it.
    pub fn set_sample_period(&mut self, sample_period: f64) {
        match self {
            Self::Ntsm(g) => g.sample_period = sample_period,
            Self::Fgstsm(g) => g.sample_period = sample_period,
            Self::ComputedTorque(_)
            | Self::Smc(_)
            | Self::ZeroTorque(_)
            | Self::GravityCompensation(_) => {}
        }
    }

    /// Makes a relative `fis-file` relative to `base` (the directory of the config file).
    pub fn resolve_paths(&mut self, base: &Path) {
        if let Self::Fgstsm(FgstsmGains {
            fis_file: Some(path),
            ..
        }) = self
            && path.is_relative()
        {
            *path = base.join(&*path);
        }
    }

    /// Builds the controller over the believed model (any [`Dynamics`], e.g. a
    /// `Box<dyn Dynamics + Send>`, `ur5_dyn_generated::GeneratedRobot` or a `PerturbedModel`). Reads the
    /// `.fis` file of an FGSTSM config.
    pub fn build<M>(&self, model: M) -> Result<Box<dyn Controller + Send>, ConfigError>
    where
        M: Dynamics + Send + 'static,
    {
        Ok(match self {
            Self::ComputedTorque(g) => Box::new(ComputedTorque::new(model, g.clone())?),
            Self::Smc(g) => Box::new(Smc::new(model, g.clone())?),
            Self::Ntsm(g) => Box::new(Ntsm::new(model, g.clone())?),
            Self::Fgstsm(g) => Box::new(Fgstsm::with_surface(
                model,
                g.clone(),
                Self::fgstsm_surface(g)?,
            )?),
            Self::ZeroTorque(_) => Box::new(ZeroTorque::new()),
            Self::GravityCompensation(_) => Box::new(GravityCompensation::new(model)),
        })
    }
}

impl ControllerConfig {
    /// The FGSTSM gain surface: the built-in table, or the `.fis` file `gains.fis_file` names
    /// (read and checked here).
    ///
    /// # Errors
    /// [`ConfigError::Io`] naming the file, the `.fis` parser's error, or an invalid table.
    pub(crate) fn fgstsm_surface(gains: &FgstsmGains) -> Result<GainSurface, ConfigError> {
        Ok(match &gains.fis_file {
            None => gains.table_surface()?,
            Some(path) => {
                let text = std::fs::read_to_string(path).map_err(|source| ConfigError::Io {
                    path: path.clone(),
                    source,
                })?;
                let origin = path.display().to_string();
                let system = SugenoSystem::from_fis_str(&text, &origin)?;
                system.check_normalized_scheduler(&origin)?;
                GainSurface::Fis(system)
            }
        })
    }
}

impl<'de> Deserialize<'de> for ControllerConfig {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        let table = toml::Table::deserialize(deserializer)?;
        Self::from_toml_table(table).map_err(serde::de::Error::custom)
    }
}
