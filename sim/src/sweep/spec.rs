//! Campaign spec files (`sim sweep SPEC.toml`): serde/TOML with kebab-case keys and unknown keys
//! rejected, validated once into a [`Campaign`] whose errors name the file, the key and the
//! value. The format is documented in docs/campaigns.md; the built-in specs are in
//! `sim/campaigns/`.
//!
//! ```toml
//! name = "robustness-mass"
//! scenario = "paper"              # base scenario: built-in name or path (relative to the spec)
//! seed = 1                        # Monte Carlo draws of replicate r derive from (seed, r) only
//! samples = 1                     # replicates R per grid point
//! controllers = ["computed-torque", "smc", "ntsm", "fgstsm"]   # or inline controller tables
//! pairs = [["fgstsm", "smc"]]     # paired differences a − b
//! [set]                           # fixed changes to the base scenario, by key path
//! "plant.mismatch.mass-scale" = [1, 1, 1, 1, 1, 1]
//! [[grid]]                        # several grid axes form the full grid
//! path = "plant.mismatch.mass-scale"
//! linspace = [0.5, 2.0, 7]        # or values = [...], logspace = [a, b, n]
//! [[random]]                      # Monte Carlo axes, one draw per replicate
//! path = "plant.mismatch.inertia-scale"
//! distribution = "uniform"        # uniform(low, high) | normal(mean, std) | lognormal(mu, sigma) | choice(values)
//! low = 0.8
//! high = 1.2
//! elementwise = true              # one draw per number at the path
//! ```

use std::path::{Path, PathBuf};

use rand_distr::{LogNormal, Normal, Uniform};
use serde::Deserialize;
use toml::Value;

use super::runs::ParamValue;
use super::stats::DEFAULT_BOOTSTRAP_RESAMPLES;
use super::summary::{CampaignInfo, ControllerInfo, GridAxisInfo, RandomAxisInfo};
use super::toml_path::{ApplyMode, KeyPath, count_numbers, number_suffixes};
use crate::SimError;
use crate::config::{BUILTIN_SCENARIOS, RobotName, Scenario, path_component_problem};

/// The built-in campaigns: `(name, TOML text)`, listed by `sim list`.
pub const BUILTIN_CAMPAIGNS: &[(&str, &str)] = &[
    (
        "robustness-mass",
        include_str!("../../campaigns/robustness-mass.toml"),
    ),
    (
        "robustness-payload",
        include_str!("../../campaigns/robustness-payload.toml"),
    ),
    (
        "robustness-disturbance",
        include_str!("../../campaigns/robustness-disturbance.toml"),
    ),
    (
        "robustness-noise",
        include_str!("../../campaigns/robustness-noise.toml"),
    ),
    (
        "robustness-armature",
        include_str!("../../campaigns/robustness-armature.toml"),
    ),
    (
        "monte-carlo-params",
        include_str!("../../campaigns/monte-carlo-params.toml"),
    ),
    (
        "gain-tuning",
        include_str!("../../campaigns/gain-tuning.toml"),
    ),
];

/// Largest number of samples G·R of one campaign.
pub const MAX_SAMPLES: u64 = 10_000_000;
/// Largest number of values of one grid axis.
pub const MAX_AXIS_VALUES: i64 = 100_000;
/// Largest bootstrap resample count.
pub const MAX_BOOTSTRAP: i64 = 100_000;
/// Draws a `resample` axis may take before the sample is declared infeasible.
pub const MAX_RESAMPLES: u32 = 1000;

/// A spec file as written.
#[derive(Clone, Debug, Deserialize)]
#[serde(rename_all = "kebab-case", deny_unknown_fields)]
pub struct SpecFile {
    /// Campaign name (default: the file stem); names the output folder.
    pub name: Option<String>,
    /// One-line description.
    pub description: Option<String>,
    /// Base scenario: built-in name or path relative to the spec file.
    pub scenario: String,
    /// Robot replacing the scenario's: a compiled-in name or a robot file path relative to the
    /// spec file.
    pub robot: Option<String>,
    /// Spec seed (default 0).
    pub seed: Option<u64>,
    /// Replicates per grid point (default 1).
    pub samples: Option<i64>,
    /// Preset of controllers named by law (default `paper`).
    pub preset: Option<String>,
    /// Controllers: law names, or controller tables with an optional `label`.
    pub controllers: Option<Vec<ControllerEntry>>,
    /// Paired differences `[a, b]` by label (default `[["fgstsm", "smc"]]` when both run).
    pub pairs: Option<Vec<[String; 2]>>,
    /// Bootstrap resamples of the paired mean (default 2000).
    pub bootstrap: Option<i64>,
    /// Fixed changes to the base scenario: key paths (or nested tables) to values.
    pub set: Option<toml::Table>,
    /// Grid axes.
    pub grid: Option<Vec<GridFile>>,
    /// Monte Carlo axes.
    pub random: Option<Vec<RandomFile>>,
}

/// A `controllers` entry.
#[derive(Clone, Debug, Deserialize)]
#[serde(untagged)]
pub enum ControllerEntry {
    /// A law at the spec's preset.
    Law(String),
    /// A controller table (`law`, `preset`, gains, optional `label`).
    Table(toml::Table),
}

/// `[[grid]]`.
#[derive(Clone, Debug, Deserialize)]
#[serde(rename_all = "kebab-case", deny_unknown_fields)]
pub struct GridFile {
    /// Key path (`controller.…` for controller gains), or several that take the same value.
    pub path: OneOrMany,
    /// Column name (default: the path).
    pub name: Option<String>,
    /// Explicit values.
    pub values: Option<Vec<Value>>,
    /// `[first, last, count]`, evenly spaced.
    pub linspace: Option<(f64, f64, i64)>,
    /// `[first, last, count]`, geometrically spaced (first, last > 0).
    pub logspace: Option<(f64, f64, i64)>,
    /// `set` (default), `scale` or `add`.
    pub mode: Option<ApplyMode>,
    /// Controller axes only: the labels or laws it applies to (default: every controller).
    pub laws: Option<Vec<String>>,
}

/// A key path or a list of them.
#[derive(Clone, Debug, Deserialize)]
#[serde(untagged)]
pub enum OneOrMany {
    /// One path.
    One(String),
    /// Several paths set to the same value.
    Many(Vec<String>),
}

impl OneOrMany {
    fn paths(&self) -> Vec<String> {
        match self {
            OneOrMany::One(p) => vec![p.clone()],
            OneOrMany::Many(v) => v.clone(),
        }
    }
}

/// `[[random]]`.
#[derive(Clone, Debug, Deserialize)]
#[serde(rename_all = "kebab-case", deny_unknown_fields)]
pub struct RandomFile {
    /// Key path.
    pub path: String,
    /// Name (column stem; default: the path).
    pub name: Option<String>,
    /// `uniform`, `normal`, `lognormal` or `choice`.
    pub distribution: String,
    /// uniform: lower end.
    pub low: Option<f64>,
    /// uniform: upper end.
    pub high: Option<f64>,
    /// normal: mean.
    pub mean: Option<f64>,
    /// normal: standard deviation (≥ 0).
    pub std: Option<f64>,
    /// lognormal: mean of ln X.
    pub mu: Option<f64>,
    /// lognormal: standard deviation of ln X (≥ 0).
    pub sigma: Option<f64>,
    /// choice: the values, drawn with equal probability.
    pub values: Option<Vec<Value>>,
    /// One independent draw per number at the path (default false: one draw for all).
    pub elementwise: Option<bool>,
    /// `set` (default), `scale` or `add`.
    pub mode: Option<ApplyMode>,
    /// Smallest admissible draw.
    pub min: Option<f64>,
    /// Largest admissible draw.
    pub max: Option<f64>,
    /// A draw outside [min, max]: `error` (default), `clip` or `resample`.
    pub outside: Option<String>,
    /// Controller axes only: the labels or laws it applies to.
    pub laws: Option<Vec<String>>,
}

/// A distribution of a Monte Carlo axis.
#[derive(Clone, Debug, PartialEq)]
pub enum Distribution {
    /// Uniform on [low, high].
    Uniform {
        /// Lower end.
        low: f64,
        /// Upper end.
        high: f64,
    },
    /// Normal N(mean, std²).
    Normal {
        /// Mean.
        mean: f64,
        /// Standard deviation.
        std: f64,
    },
    /// ln X ~ N(mu, sigma²).
    LogNormal {
        /// Mean of ln X.
        mu: f64,
        /// Standard deviation of ln X.
        sigma: f64,
    },
    /// One of `values`, equally likely.
    Choice(Vec<Value>),
}

impl std::fmt::Display for Distribution {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Distribution::Uniform { low, high } => write!(f, "uniform({low}, {high})"),
            Distribution::Normal { mean, std } => write!(f, "normal({mean}, {std})"),
            Distribution::LogNormal { mu, sigma } => {
                write!(f, "lognormal(ln X ~ N({mu}, {sigma}))")
            }
            Distribution::Choice(v) => {
                let items: Vec<String> = v.iter().map(Value::to_string).collect();
                write!(f, "choice({})", items.join(", "))
            }
        }
    }
}

/// What a draw outside [min, max] does.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OutsidePolicy {
    /// The campaign is rejected, naming the sample.
    Error,
    /// The draw is clipped to the bound.
    Clip,
    /// The draw is repeated (from the same replicate's generator).
    Resample,
}

/// Where an axis writes: the scenario, or the controller tables.
#[derive(Clone, Debug, PartialEq)]
pub enum Target {
    /// A scenario key path.
    Scenario(KeyPath),
    /// A key path inside the controller tables of the listed labels.
    Controller {
        /// The path inside each table.
        path: KeyPath,
        /// Controller labels it applies to.
        labels: Vec<String>,
    },
}

/// A validated grid axis.
#[derive(Clone, Debug, PartialEq)]
pub struct GridAxis {
    /// Column name.
    pub name: String,
    /// Where it writes (every target gets the value).
    pub targets: Vec<Target>,
    /// How it combines.
    pub mode: ApplyMode,
    /// Values.
    pub values: Vec<Value>,
}

/// A validated Monte Carlo axis.
#[derive(Clone, Debug, PartialEq)]
pub struct RandomAxis {
    /// Name (column stem).
    pub name: String,
    /// Where it writes.
    pub target: Target,
    /// How it combines.
    pub mode: ApplyMode,
    /// The distribution.
    pub distribution: Distribution,
    /// One draw per number at the path.
    pub elementwise: bool,
    /// Number of draws per replicate (1, or the count of numbers at the path).
    pub draws: usize,
    /// Column names, one per draw.
    pub columns: Vec<String>,
    /// Admissible range of a draw.
    pub bounds: [Option<f64>; 2],
    /// What a draw outside it does.
    pub outside: OutsidePolicy,
}

/// A validated campaign.
#[derive(Clone, Debug)]
pub struct Campaign {
    /// Where the spec came from (file path or `built-in campaign `NAME``), for messages.
    pub origin: String,
    /// The spec file path (for Slurm scripts) or the built-in name.
    pub source: SpecSource,
    /// What the outputs say about it.
    pub info: CampaignInfo,
    /// The base scenario's TOML tree with `[set]` applied and the controllers in
    /// `compare.run`.
    pub base: toml::Table,
    /// Directory relative scenario paths (`.fis` files) resolve against.
    pub base_dir: Option<PathBuf>,
    /// Robot override.
    pub robot: Option<RobotName>,
    /// Seed of the base scenario (used when R = 1, so a grid point equals a single run).
    pub base_seed: u64,
    /// Grid axes.
    pub grid: Vec<GridAxis>,
    /// Monte Carlo axes.
    pub random: Vec<RandomAxis>,
    /// Metric columns.
    pub metric_columns: Vec<String>,
    /// The `[t_ε]` bands of the base scenario (rad).
    pub bands: Vec<f64>,
}

/// Where a spec was read from.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum SpecSource {
    /// A built-in campaign.
    Builtin(String),
    /// A file (absolute path).
    File(PathBuf),
}

impl SpecSource {
    /// How to name it on a command line (`sim sweep ARG`).
    pub fn argument(&self) -> String {
        match self {
            SpecSource::Builtin(n) => n.clone(),
            SpecSource::File(p) => p.display().to_string(),
        }
    }
}

struct Check<'a> {
    file: &'a str,
}

impl Check<'_> {
    fn err(&self, key: &str, value: impl std::fmt::Display, reason: &str) -> SimError {
        SimError::InvalidValue {
            file: self.file.to_string(),
            key: key.to_string(),
            value: value.to_string(),
            reason: reason.to_string(),
        }
    }
}

/// Flattens `[set]` into (path, value) pairs: a key holding a table (written unquoted, as
/// `plant.payload.mass = 1`) is walked into; a quoted key with dots or brackets is a path.
fn flatten_set(prefix: &str, table: &toml::Table, out: &mut Vec<(String, Value)>) {
    for (k, v) in table {
        let path = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        match v {
            Value::Table(t) if !k.contains('[') => flatten_set(&path, t, out),
            _ => out.push((path, v.clone())),
        }
    }
}

fn linspace(a: f64, b: f64, n: usize) -> Vec<f64> {
    if n == 1 {
        return vec![a];
    }
    (0..n)
        .map(|i| {
            if i == n - 1 {
                b
            } else {
                a + (b - a) * i as f64 / (n - 1) as f64
            }
        })
        .collect()
}

impl Campaign {
    /// Loads a built-in campaign by name, or else a spec file by path; `robot` overrides the
    /// spec's and the scenario's robot (CLI `--robot`).
    ///
    /// # Errors
    /// [`SimError::UnknownScenario`] if it is neither; otherwise those of
    /// [`Campaign::from_toml_str`].
    pub fn load(name_or_path: &str, robot: Option<RobotName>) -> Result<Campaign, SimError> {
        if let Some((name, text)) = BUILTIN_CAMPAIGNS.iter().find(|(n, _)| *n == name_or_path) {
            return Campaign::from_toml_str(
                text,
                &format!("built-in campaign `{name}`"),
                name,
                None,
                SpecSource::Builtin(name.to_string()),
                robot,
            );
        }
        let path = PathBuf::from(name_or_path);
        if !path.is_file() {
            return Err(SimError::UnknownCampaign {
                name: name_or_path.to_string(),
                builtins: BUILTIN_CAMPAIGNS
                    .iter()
                    .map(|(n, _)| *n)
                    .collect::<Vec<_>>()
                    .join(", "),
            });
        }
        let text = std::fs::read_to_string(&path).map_err(|source| SimError::Read {
            path: path.clone(),
            source,
        })?;
        let stem = path
            .file_stem()
            .map_or_else(|| "sweep".to_string(), |s| s.to_string_lossy().into_owned());
        let absolute = std::fs::canonicalize(&path).unwrap_or(path.clone());
        Campaign::from_toml_str(
            &text,
            &path.display().to_string(),
            &stem,
            absolute.parent(),
            SpecSource::File(absolute.clone()),
            robot,
        )
    }

    /// Parses and validates a spec; `dir` resolves a relative `scenario` path.
    ///
    /// # Errors
    /// [`SimError::Parse`] for TOML syntax, unknown keys and wrong types;
    /// [`SimError::InvalidValue`] for a bad value, naming the key (`grid[2].linspace`, …).
    pub fn from_toml_str(
        text: &str,
        origin: &str,
        default_name: &str,
        dir: Option<&Path>,
        source: SpecSource,
        robot: Option<RobotName>,
    ) -> Result<Campaign, SimError> {
        let raw: SpecFile = toml::from_str(text).map_err(|e| SimError::Parse {
            file: origin.to_string(),
            message: e.to_string().trim_end().to_string(),
        })?;
        Campaign::validate(raw, origin, default_name, dir, source, robot)
    }

    fn validate(
        raw: SpecFile,
        origin: &str,
        default_name: &str,
        dir: Option<&Path>,
        source: SpecSource,
        robot_override: Option<RobotName>,
    ) -> Result<Campaign, SimError> {
        let c = Check { file: origin };
        let name = raw.name.unwrap_or_else(|| default_name.to_string());
        if let Some(problem) = path_component_problem(&name) {
            return Err(c.err("name", format!("{name:?}"), &problem));
        }
        let description = raw.description.unwrap_or_default();
        let seed = raw.seed.unwrap_or(0);
        let replicates = raw.samples.unwrap_or(1);
        if replicates < 1 {
            return Err(c.err(
                "samples",
                replicates,
                "expected an integer ≥ 1 (replicates per grid point)",
            ));
        }
        let bootstrap = raw.bootstrap.unwrap_or(DEFAULT_BOOTSTRAP_RESAMPLES as i64);
        if !(0..=MAX_BOOTSTRAP).contains(&bootstrap) {
            return Err(c.err(
                "bootstrap",
                bootstrap,
                &format!("expected 0 to {MAX_BOOTSTRAP}"),
            ));
        }

        // Base scenario: built-in, or a file next to the spec.
        let (scenario_text, scenario_origin, scenario_dir) =
            match BUILTIN_SCENARIOS.iter().find(|(n, _)| *n == raw.scenario) {
                Some((n, t)) => (t.to_string(), format!("built-in scenario `{n}`"), None),
                None => {
                    let p =
                        dir.map_or_else(|| PathBuf::from(&raw.scenario), |d| d.join(&raw.scenario));
                    let text = std::fs::read_to_string(&p).map_err(|e| {
                        c.err(
                            "scenario",
                            format!("{:?}", raw.scenario),
                            &format!(
                                "not a built-in scenario ({}) and not a readable file {}: {e}",
                                BUILTIN_SCENARIOS
                                    .iter()
                                    .map(|(n, _)| *n)
                                    .collect::<Vec<_>>()
                                    .join(", "),
                                p.display()
                            ),
                        )
                    })?;
                    let parent = p.parent().map(Path::to_path_buf);
                    (text, p.display().to_string(), parent)
                }
            };
        let mut base: toml::Table =
            scenario_text
                .parse()
                .map_err(|e: toml::de::Error| SimError::Parse {
                    file: scenario_origin.clone(),
                    message: e.to_string().trim_end().to_string(),
                })?;
        // The robot: the override, the spec's (relative to the spec), or the scenario's
        // (relative to the scenario), written back resolved so every sample names the same one.
        let robot = match (robot_override, &raw.robot, base.get("robot")) {
            (Some(r), _, _) => r,
            (None, Some(spec), _) => RobotName::resolve(spec, dir)
                .map_err(|e| c.err("robot", format!("{spec:?}"), &e.to_string()))?,
            (None, None, Some(Value::String(spec))) => {
                RobotName::resolve(spec, scenario_dir.as_deref()).map_err(|e| {
                    c.err(
                        &format!("scenario `{}`: robot", raw.scenario),
                        format!("{spec:?}"),
                        &e.to_string(),
                    )
                })?
            }
            (None, None, None) => RobotName::default(),
            (None, None, Some(other)) => {
                return Err(c.err(
                    &format!("scenario `{}`: robot", raw.scenario),
                    other.to_string(),
                    "expected a string: a compiled-in robot name or a robot file path",
                ));
            }
        };
        base.insert("robot".into(), Value::String(robot.name()));
        base.insert("name".into(), Value::String(name.clone()));
        base.remove("controller");
        base.remove("output");
        let tuned_k1 = robot.tuned_k1();
        let base_seed = base.get("seed").and_then(Value::as_integer).unwrap_or(0) as u64;

        // Controllers → `compare.run` tables with labels.
        let preset = raw.preset.unwrap_or_else(|| "paper".to_string());
        let entries = raw.controllers.unwrap_or_else(|| {
            controllers::Law::ALL
                .iter()
                .map(|l| ControllerEntry::Law(l.name().to_string()))
                .collect()
        });
        if entries.is_empty() {
            return Err(c.err("controllers", "[]", "expected at least one controller"));
        }
        let mut tables = Vec::new();
        let mut infos: Vec<ControllerInfo> = Vec::new();
        for (i, e) in entries.into_iter().enumerate() {
            let key = format!("controllers[{}]", i + 1);
            let mut t = match e {
                ControllerEntry::Law(law) => {
                    let mut t = toml::Table::new();
                    t.insert("law".into(), Value::String(law));
                    t.insert("preset".into(), Value::String(preset.clone()));
                    t
                }
                ControllerEntry::Table(t) => t,
            };
            let law = t
                .get("law")
                .and_then(Value::as_str)
                .unwrap_or_default()
                .to_string();
            let label = match t.remove("label") {
                Some(Value::String(l)) => l,
                Some(other) => {
                    return Err(c.err(&format!("{key}.label"), other, "expected a string"));
                }
                None => law.clone(),
            };
            // Expand the preset into every gain, so axes can set, scale or add to any of them.
            let cfg = controllers::ControllerConfig::from_toml_table_for(t.clone(), &tuned_k1)
                .map_err(|e| c.err(&key, Value::Table(t.clone()), &e.to_string()))?;
            let mut t = toml::Table::try_from(&cfg)
                .map_err(|e| c.err(&key, &law, &format!("cannot expand the gains: {e}")))?;
            if let Some(problem) = path_component_problem(&label) {
                return Err(c.err(&format!("{key}.label"), format!("{label:?}"), &problem));
            }
            if infos.iter().any(|x| x.label == label) {
                return Err(c.err(
                    &format!("{key}.label"),
                    format!("{label:?}"),
                    "two controllers have this label; give one a distinct `label`",
                ));
            }
            t.insert("label".into(), Value::String(label.clone()));
            infos.push(ControllerInfo { label, law });
            tables.push(Value::Table(t));
        }
        let mut compare = toml::Table::new();
        compare.insert("run".into(), Value::Array(tables));
        base.insert("compare".into(), Value::Table(compare));

        let labels: Vec<String> = infos.iter().map(|i| i.label.clone()).collect();
        let target_of =
            |key: &str, path: &str, laws: Option<Vec<String>>| -> Result<Target, SimError> {
                let kp = KeyPath::parse(path).map_err(|r| c.err(key, format!("{path:?}"), &r))?;
                match kp.root() {
                    "seed" | "name" | "compare" => Err(c.err(
                        key,
                        format!("{path:?}"),
                        "the campaign sets this itself (seeds derive from the spec seed; \
                     controllers come from `controllers`)",
                    )),
                    "robot" => Err(c.err(
                        key,
                        format!("{path:?}"),
                        "a campaign has one robot: set it with the spec's top-level `robot = …` \
                         (or --robot), which also designs the `tuned` presets for it",
                    )),
                    "controller" => {
                        let tail = kp.tail().ok_or_else(|| {
                            c.err(
                                key,
                                format!("{path:?}"),
                                "expected `controller.KEY`, a gain of the controllers",
                            )
                        })?;
                        let chosen = match laws {
                            None => labels.clone(),
                            Some(l) => {
                                let chosen: Vec<String> = infos
                                    .iter()
                                    .filter(|i| l.contains(&i.label) || l.contains(&i.law))
                                    .map(|i| i.label.clone())
                                    .collect();
                                if chosen.is_empty() {
                                    return Err(c.err(
                                        &key.replace(".path", ".laws"),
                                        format!("{l:?}"),
                                        &format!(
                                            "matches none of the controllers ({})",
                                            labels.join(", ")
                                        ),
                                    ));
                                }
                                chosen
                            }
                        };
                        Ok(Target::Controller {
                            path: tail,
                            labels: chosen,
                        })
                    }
                    _ if laws.is_some() => Err(c.err(
                        &key.replace(".path", ".laws"),
                        format!("{laws:?}"),
                        "`laws` applies to `controller.…` paths only",
                    )),
                    _ => Ok(Target::Scenario(kp)),
                }
            };

        // [set]
        let mut sets = Vec::new();
        flatten_set("", &raw.set.unwrap_or_default(), &mut sets);
        for (path, v) in sets {
            let key = format!("set.\"{path}\"");
            let target = target_of(&key, &path, None)?;
            write_target(&mut base, &target, ApplyMode::Set, &v)
                .map_err(|r| c.err(&key, &v, &r))?;
        }

        // Grid axes.
        let mut grid = Vec::new();
        for (k, g) in raw.grid.unwrap_or_default().into_iter().enumerate() {
            let key = format!("grid[{}]", k + 1);
            let paths = g.path.paths();
            if paths.is_empty() {
                return Err(c.err(
                    &format!("{key}.path"),
                    "[]",
                    "expected at least one key path",
                ));
            }
            let targets = paths
                .iter()
                .map(|p| target_of(&format!("{key}.path"), p, g.laws.clone()))
                .collect::<Result<Vec<_>, _>>()?;
            let count = |n: i64, what: &str| -> Result<usize, SimError> {
                if (1..=MAX_AXIS_VALUES).contains(&n) {
                    Ok(n as usize)
                } else {
                    Err(c.err(&format!("{key}.{what}"), n, &format!("the count must be 1 to {MAX_AXIS_VALUES} (an empty range has no grid points)")))
                }
            };
            let values: Vec<Value> = match (g.values, g.linspace, g.logspace) {
                (Some(v), None, None) => {
                    if v.is_empty() {
                        return Err(c.err(
                            &format!("{key}.values"),
                            "[]",
                            "an empty list has no grid points",
                        ));
                    }
                    v
                }
                (None, Some((a, b, n)), None) => {
                    let n = count(n, "linspace")?;
                    if !(a.is_finite() && b.is_finite()) {
                        return Err(c.err(
                            &format!("{key}.linspace"),
                            format!("[{a}, {b}, {n}]"),
                            "expected finite ends",
                        ));
                    }
                    linspace(a, b, n).into_iter().map(Value::Float).collect()
                }
                (None, None, Some((a, b, n))) => {
                    let n = count(n, "logspace")?;
                    if !(a.is_finite() && b.is_finite() && a > 0.0 && b > 0.0) {
                        return Err(c.err(&format!("{key}.logspace"), format!("[{a}, {b}, {n}]"), "expected finite ends > 0 (the values run from the first to the last geometrically)"));
                    }
                    linspace(a.ln(), b.ln(), n)
                        .into_iter()
                        .enumerate()
                        .map(|(i, x)| {
                            Value::Float(if i == 0 {
                                a
                            } else if i == n - 1 {
                                b
                            } else {
                                x.exp()
                            })
                        })
                        .collect()
                }
                _ => {
                    return Err(c.err(
                        &key,
                        paths.join(", "),
                        "expected exactly one of `values`, `linspace`, `logspace`",
                    ));
                }
            };
            for v in &values {
                check_cell_text(&c, &format!("{key}.values"), v)?;
            }
            let name = g.name.unwrap_or_else(|| paths.join("+"));
            grid.push(GridAxis {
                name,
                targets,
                mode: g.mode.unwrap_or_default(),
                values,
            });
        }

        // Monte Carlo axes.
        let mut random = Vec::new();
        let raw_random = raw.random.unwrap_or_default();
        if !raw_random.is_empty() && raw.samples.is_none() {
            return Err(c.err(
                "samples",
                "(missing)",
                "Monte Carlo axes need `samples = N` (replicates per grid point)",
            ));
        }
        for (k, r) in raw_random.into_iter().enumerate() {
            let key = format!("random[{}]", k + 1);
            let target = target_of(&format!("{key}.path"), &r.path, r.laws)?;
            let need = |v: Option<f64>, what: &str| -> Result<f64, SimError> {
                match v {
                    Some(x) if x.is_finite() => Ok(x),
                    Some(x) => Err(c.err(&format!("{key}.{what}"), x, "expected a finite number")),
                    None => Err(c.err(
                        &format!("{key}.{what}"),
                        "(missing)",
                        &format!("`{}` needs `{what}`", r.distribution),
                    )),
                }
            };
            let distribution = match r.distribution.as_str() {
                "uniform" => {
                    let (low, high) = (need(r.low, "low")?, need(r.high, "high")?);
                    if low > high {
                        return Err(c.err(
                            &format!("{key}.high"),
                            high,
                            &format!("expected high ≥ low = {low}"),
                        ));
                    }
                    if low < high && Uniform::new_inclusive(low, high).is_err() {
                        return Err(c.err(
                            &format!("{key}.high"),
                            high,
                            &format!("the range [{low}, {high}] is not finite"),
                        ));
                    }
                    Distribution::Uniform { low, high }
                }
                "normal" => {
                    let (mean, std) = (need(r.mean, "mean")?, need(r.std, "std")?);
                    if std < 0.0 || Normal::new(mean, std).is_err() {
                        return Err(c.err(
                            &format!("{key}.std"),
                            std,
                            "expected a finite standard deviation ≥ 0",
                        ));
                    }
                    Distribution::Normal { mean, std }
                }
                "lognormal" => {
                    let (mu, sigma) = (need(r.mu, "mu")?, need(r.sigma, "sigma")?);
                    if sigma < 0.0 || LogNormal::new(mu, sigma).is_err() {
                        return Err(c.err(
                            &format!("{key}.sigma"),
                            sigma,
                            "expected a finite standard deviation of ln X ≥ 0",
                        ));
                    }
                    Distribution::LogNormal { mu, sigma }
                }
                "choice" => match r.values {
                    Some(v) if !v.is_empty() => {
                        for x in &v {
                            check_cell_text(&c, &format!("{key}.values"), x)?;
                        }
                        Distribution::Choice(v)
                    }
                    _ => {
                        return Err(c.err(
                            &format!("{key}.values"),
                            "(missing or empty)",
                            "`choice` needs a non-empty `values` list",
                        ));
                    }
                },
                other => {
                    return Err(c.err(
                        &format!("{key}.distribution"),
                        format!("{other:?}"),
                        "expected `uniform`, `normal`, `lognormal` or `choice`",
                    ));
                }
            };
            let outside = match r.outside.as_deref() {
                None | Some("error") => OutsidePolicy::Error,
                Some("clip") => OutsidePolicy::Clip,
                Some("resample") => OutsidePolicy::Resample,
                Some(o) => {
                    return Err(c.err(
                        &format!("{key}.outside"),
                        format!("{o:?}"),
                        "expected `error`, `clip` or `resample`",
                    ));
                }
            };
            let bounds = [r.min, r.max];
            for (b, what) in bounds.iter().zip(["min", "max"]) {
                if let Some(x) = b
                    && !x.is_finite()
                {
                    return Err(c.err(&format!("{key}.{what}"), x, "expected a finite number"));
                }
            }
            if let [Some(lo), Some(hi)] = bounds
                && lo > hi
            {
                return Err(c.err(
                    &format!("{key}.max"),
                    hi,
                    &format!("expected max ≥ min = {lo}"),
                ));
            }
            if matches!(distribution, Distribution::Choice(_)) && (bounds != [None, None]) {
                return Err(c.err(
                    &format!("{key}.min"),
                    "…",
                    "`min`/`max` apply to numeric distributions, not `choice`",
                ));
            }
            let elementwise = r.elementwise.unwrap_or(false);
            let name = r.name.unwrap_or_else(|| r.path.clone());
            let (draws, columns) = if elementwise {
                if let Target::Controller { path, labels } = &target {
                    let count = |l: &String| {
                        let one = Target::Controller {
                            path: path.clone(),
                            labels: vec![l.clone()],
                        };
                        read_target(&base, &one).map_or(0, count_numbers)
                    };
                    let counts: Vec<usize> = labels.iter().map(count).collect();
                    if counts.iter().any(|&n| n != counts[0]) {
                        return Err(c.err(
                            &format!("{key}.laws"),
                            format!("{labels:?}"),
                            &format!(
                                "`{}` holds {counts:?} numbers in these controllers; elementwise \
                                 draws need the same shape in each (restrict `laws`)",
                                r.path
                            ),
                        ));
                    }
                }
                let current = read_target(&base, &target);
                let n = current.map_or(0, count_numbers);
                if n == 0 {
                    return Err(c.err(&format!("{key}.elementwise"), true, &format!("`{}` holds no numbers in the base scenario to draw for; set its shape in [set] (e.g. an array of zeros)", r.path)));
                }
                let suffixes = current.map(number_suffixes).unwrap_or_default();
                (n, suffixes.iter().map(|s| format!("{name}{s}")).collect())
            } else {
                (1, vec![name.clone()])
            };
            random.push(RandomAxis {
                name,
                target,
                mode: r.mode.unwrap_or_default(),
                distribution,
                elementwise,
                draws,
                columns,
                bounds,
                outside,
            });
        }

        // column names: CSV-safe, unique, not a fixed column
        let mut names: Vec<&str> = vec![
            "sample",
            "grid",
            "replicate",
            "controller",
            "law",
            "status",
            "stop_time_s",
            "substeps",
            "h_rho",
        ];
        for (k, a) in grid.iter().enumerate() {
            check_column(&c, &format!("grid[{}].name", k + 1), &a.name, &mut names)?;
        }
        for (k, a) in random.iter().enumerate() {
            for col in &a.columns {
                check_column(&c, &format!("random[{}].name", k + 1), col, &mut names)?;
            }
        }
        let samples = grid
            .iter()
            .try_fold(replicates as u64, |n, a| {
                n.checked_mul(a.values.len() as u64)
            })
            .unwrap_or(u64::MAX);
        if samples > MAX_SAMPLES {
            return Err(c.err(
                "samples",
                samples,
                &format!("grid points × samples exceeds {MAX_SAMPLES}"),
            ));
        }

        // Pairs.
        let pairs = match raw.pairs {
            Some(p) => {
                for (i, [a, b]) in p.iter().enumerate() {
                    for x in [a, b] {
                        if !labels.contains(x) {
                            return Err(c.err(
                                &format!("pairs[{}]", i + 1),
                                format!("{x:?}"),
                                &format!("not a controller label ({})", labels.join(", ")),
                            ));
                        }
                    }
                    if a == b {
                        return Err(c.err(
                            &format!("pairs[{}]", i + 1),
                            format!("{a:?}"),
                            "a pair compares two different controllers",
                        ));
                    }
                }
                p
            }
            None if labels.iter().any(|l| l == "fgstsm") && labels.iter().any(|l| l == "smc") => {
                vec![["fgstsm".to_string(), "smc".to_string()]]
            }
            None => Vec::new(),
        };

        // Validate the base as a scenario once (named errors for [set] and controllers).
        let origin_of_base = format!("{origin} (base scenario {scenario_origin} with [set])");
        let probe = Scenario::from_toml_table_for(
            base.clone(),
            &origin_of_base,
            &name,
            scenario_dir.as_deref(),
            None,
        )?;
        let bands = probe.bands.clone();
        let metric_columns = super::columns::metric_columns(&bands);
        let info = CampaignInfo {
            name,
            description,
            scenario: scenario_origin,
            robot: probe.robot.name().to_string(),
            duration_s: probe.duration,
            seed,
            replicates: replicates as u64,
            grid: grid
                .iter()
                .map(|a| GridAxisInfo {
                    name: a.name.clone(),
                    path: a
                        .targets
                        .iter()
                        .map(target_text)
                        .collect::<Vec<_>>()
                        .join(" + "),
                    mode: a.mode.name().into(),
                    values: a.values.iter().map(param_value).collect(),
                })
                .collect(),
            random: random
                .iter()
                .map(|a| RandomAxisInfo {
                    name: a.name.clone(),
                    path: target_text(&a.target),
                    distribution: describe_random(a),
                    columns: a.columns.clone(),
                })
                .collect(),
            controllers: infos,
            pairs,
            bootstrap: bootstrap as usize,
        };
        Ok(Campaign {
            origin: origin.to_string(),
            source,
            info,
            base,
            base_dir: scenario_dir,
            robot: robot_override,
            base_seed,
            grid,
            random,
            metric_columns,
            bands,
        })
    }

    /// The swept-parameter column names of `runs.csv`: grid axes, then every draw.
    pub fn param_columns(&self) -> Vec<String> {
        self.grid
            .iter()
            .map(|a| a.name.clone())
            .chain(self.random.iter().flat_map(|a| a.columns.iter().cloned()))
            .collect()
    }

    /// The input files of the runs as text: the robot's name and file text, and a CSV
    /// reference's text (a file edited between a run and its resume changes the runs).
    fn robot_fingerprint(&self) -> String {
        let robot = self.robot.or_else(|| {
            let spec = self.base.get("robot").and_then(Value::as_str)?;
            RobotName::resolve(spec, self.base_dir.as_deref()).ok()
        });
        let robot = robot.map_or_else(String::new, |r| {
            format!("{} {}", r.name(), r.robot_file_text())
        });
        // a CSV reference: its text too (an edited file changes the runs)
        let reference = self
            .base
            .get("trajectory")
            .and_then(|t| t.get("file"))
            .and_then(Value::as_str)
            .map_or_else(String::new, |file| {
                let path = match &self.base_dir {
                    Some(dir) if Path::new(file).is_relative() => dir.join(file),
                    _ => PathBuf::from(file),
                };
                std::fs::read_to_string(&path).unwrap_or_default()
            });
        format!("{robot}\n{reference}")
    }

    /// A fingerprint of everything that determines the runs (not the shard or thread count):
    /// a resumed or merged output must have the same one.
    pub fn fingerprint(&self) -> String {
        // What determines the runs: the base tree (with controllers), the axes, the seeds, the
        // robot and the program (its version and a hash of the sources it was built from).
        // The description, pairs and bootstrap count only shape the summary.
        let text = format!(
            "{:?}\n{:?}\n{:?}\n{} {} {} {:?}\n{} {}",
            self.base,
            self.grid,
            self.random,
            self.info.seed,
            self.info.replicates,
            self.base_seed,
            self.robot_fingerprint(),
            env!("CARGO_PKG_VERSION"),
            env!("SIM_SOURCE_HASH"),
        );
        // FNV-1a, 64 bit: stable across platforms and releases of the standard library.
        let mut h: u64 = 0xcbf2_9ce4_8422_2325;
        for b in text.bytes() {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0100_0000_01b3);
        }
        format!("{h:016x}")
    }
}

/// A text value that becomes a `runs.csv` cell: no commas, quotes or control characters.
fn check_cell_text(c: &Check<'_>, key: &str, v: &Value) -> Result<(), SimError> {
    match v {
        Value::String(s) if s.contains([',', '"']) || s.chars().any(char::is_control) => Err(c.err(
            key,
            format!("{s:?}"),
            "a text value may not contain commas, quotes or control characters (it is a CSV cell)",
        )),
        Value::Array(a) => a.iter().try_for_each(|x| check_cell_text(c, key, x)),
        _ => Ok(()),
    }
}

/// A parameter column name: non-empty, CSV-safe, not another column's name.
fn check_column<'a>(
    c: &Check<'_>,
    key: &str,
    name: &'a str,
    names: &mut Vec<&'a str>,
) -> Result<(), SimError> {
    if name.is_empty() || name.contains([',', '"']) || name.chars().any(char::is_control) {
        return Err(c.err(
            key,
            format!("{name:?}"),
            "a column name must be non-empty, without commas, quotes or control characters",
        ));
    }
    if names.contains(&name) {
        return Err(c.err(
            key,
            format!("{name:?}"),
            "another column has this name; give the axis a distinct `name`",
        ));
    }
    names.push(name);
    Ok(())
}

/// The text of a target path as the spec wrote it.
fn target_text(t: &Target) -> String {
    match t {
        Target::Scenario(p) => p.to_string(),
        Target::Controller { path, labels } => format!("controller.{path} ({})", labels.join(", ")),
    }
}

fn describe_random(a: &RandomAxis) -> String {
    let mut s = format!("{} {}", a.mode.name(), a.distribution);
    if a.elementwise {
        s.push_str(&format!(", elementwise ({} draws)", a.draws));
    }
    match a.bounds {
        [None, None] => {}
        [lo, hi] => s.push_str(&format!(
            ", admissible [{}, {}] ({})",
            lo.map_or("−∞".into(), |v| v.to_string()),
            hi.map_or("∞".into(), |v| v.to_string()),
            match a.outside {
                OutsidePolicy::Error => "outside: error",
                OutsidePolicy::Clip => "outside: clip",
                OutsidePolicy::Resample => "outside: resample",
            }
        )),
    }
    s
}

/// A TOML value as a `runs.csv` parameter cell.
pub fn param_value(v: &Value) -> ParamValue {
    match v {
        Value::Float(x) => ParamValue::Number(*x),
        Value::Integer(i) => ParamValue::Number(*i as f64),
        Value::String(s) => ParamValue::Text(s.clone()),
        Value::Array(a) => ParamValue::Text(format!(
            "[{}]",
            a.iter()
                .map(|x| param_value(x).to_string())
                .collect::<Vec<_>>()
                .join(";")
        )),
        other => ParamValue::Text(other.to_string().replace(',', ";")),
    }
}

/// The value at a target in `table` (the first of the controller tables for controller paths).
pub fn read_target<'a>(table: &'a toml::Table, target: &Target) -> Option<&'a Value> {
    match target {
        Target::Scenario(p) => p.get(table),
        Target::Controller { path, labels } => controller_tables(table)
            .into_iter()
            .find(|t| {
                labels
                    .iter()
                    .any(|l| t.get("label").and_then(Value::as_str) == Some(l))
            })
            .and_then(|t| path.get(t)),
    }
}

fn controller_tables(table: &toml::Table) -> Vec<&toml::Table> {
    table
        .get("compare")
        .and_then(|c| c.get("run"))
        .and_then(Value::as_array)
        .map(|a| a.iter().filter_map(Value::as_table).collect())
        .unwrap_or_default()
}

/// Applies `x` with `mode` at `target` in `table`.
///
/// # Errors
/// The reason of [`super::toml_path::apply`] or [`KeyPath::set`].
pub fn write_target(
    table: &mut toml::Table,
    target: &Target,
    mode: ApplyMode,
    x: &Value,
) -> Result<(), String> {
    use super::toml_path::apply;
    match target {
        Target::Scenario(p) => {
            let v = apply(p.get(table), mode, x)?;
            p.set(table, v)
        }
        Target::Controller { path, labels } => {
            let runs = table
                .get_mut("compare")
                .and_then(|c| c.get_mut("run"))
                .and_then(Value::as_array_mut)
                .ok_or("the campaign has no controllers")?;
            for run in runs.iter_mut().filter_map(Value::as_table_mut) {
                let mine = run
                    .get("label")
                    .and_then(Value::as_str)
                    .is_some_and(|l| labels.iter().any(|x| x == l));
                if mine {
                    let v = apply(path.get(run), mode, x)?;
                    path.set(run, v)?;
                }
            }
            Ok(())
        }
    }
}
