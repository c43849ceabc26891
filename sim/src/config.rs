//! Scenario files: serde/TOML with kebab-case keys and unknown keys rejected, validated once
//! into a [`Scenario`] whose errors name the file, the key and the value.
//!
//! A scenario fixes everything that is the same for every controller it is run with: robot,
//! reference, initial state, timing, plant variations, sensor noise, seed and metric settings
//! (docs/scenarios.md, "Fairness rules"). The `[controller]` table selects the controller of
//! `sim run`; `[[compare.run]]` entries (default: the four laws at `compare.preset`) the set of
//! `sim compare`. Controller tables are handed to [`controllers::ControllerConfig`], which
//! validates the gains.
//!
//! ```toml
//! name = "paper"                # results/<name>: letters, digits, - _ . (not . or ..), ≤ 100
//! robot = "ur5"                 # a robots/ file stem (ur5, ur10e, ur5-paper, …) or a robot file path
//! duration = 8.0                # t_end (s)
//! seed = 0
//! [controller]
//! law = "fgstsm"                # computed-torque | smc | ntsm | fgstsm
//! preset = "paper"              # paper | tuned, then per-gain overrides
//! [trajectory]
//! kind = "quintic"              # quintic | arc
//! move-time = 5.0
//! [timing]
//! mode = "digital"              # digital (ZOH + RK4) | continuous (Dormand–Prince)
//! rate = 1000.0                 # controller rate f_c (Hz)
//! ```
//! The built-in scenarios in `sim/scenarios/` show every section.

use std::collections::BTreeMap;
use std::f64::consts::PI;
use std::path::{Path, PathBuf};

use controllers::{ControllerConfig, DOF, Law, Preset};
use serde::{Deserialize, Serialize};

use crate::SimError;
use crate::integrate::Dopri5Options;

/// The study's start configuration q_i = (π/6, −π/6, 0, π/4, π/8, 0) rad (docs/controllers.md §4).
pub const PAPER_START: [f64; DOF] = [PI / 6.0, -PI / 6.0, 0.0, PI / 4.0, PI / 8.0, 0.0];
/// The study's goal configuration q_f = (π, −π/2, −π/4, 0, π/4, 0) rad.
pub const PAPER_GOAL: [f64; DOF] = [PI, -PI / 2.0, -PI / 4.0, 0.0, PI / 4.0, 0.0];
/// Largest RK4 substep count per control period (explicit or automatic).
pub const MAX_SUBSTEPS: u32 = 10_000;
/// Default design disturbance bound τ̄ = (5, 5, 5, 0.5, 0.5, 0.5) N·m for d̄ (docs/controllers.md §0).
pub const DEFAULT_TAU_BAR: [f64; DOF] = [5.0, 5.0, 5.0, 0.5, 0.5, 0.5];

/// The built-in scenarios: `(name, TOML text)`, listed by `sim list`.
pub const BUILTIN_SCENARIOS: &[(&str, &str)] = &[
    ("paper", include_str!("../scenarios/paper.toml")),
    ("offset", include_str!("../scenarios/offset.toml")),
    ("disturbance", include_str!("../scenarios/disturbance.toml")),
    (
        "disturbance-arm",
        include_str!("../scenarios/disturbance-arm.toml"),
    ),
    ("step", include_str!("../scenarios/step.toml")),
    ("mismatch", include_str!("../scenarios/mismatch.toml")),
    ("payload", include_str!("../scenarios/payload.toml")),
    ("friction", include_str!("../scenarios/friction.toml")),
    ("noise", include_str!("../scenarios/noise.toml")),
    (
        "sampled-500hz",
        include_str!("../scenarios/sampled-500hz.toml"),
    ),
    ("saturation", include_str!("../scenarios/saturation.toml")),
    ("all", include_str!("../scenarios/all.toml")),
    ("arc", include_str!("../scenarios/arc.toml")),
    ("continuous", include_str!("../scenarios/continuous.toml")),
    ("gain-range", include_str!("../scenarios/gain-range.toml")),
    ("free-fall", include_str!("../scenarios/free-fall.toml")),
    (
        "gravity-hold",
        include_str!("../scenarios/gravity-hold.toml"),
    ),
];

pub use crate::robot::{GeneratedRobot, RobotName};

/// Plant integration / controller timing mode.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Mode {
    /// Digital controller at `rate` with zero-order hold; plant by RK4 with `substeps`.
    #[default]
    Digital,
    /// Controller evaluated at every right-hand side; plant by adaptive Dormand–Prince 5(4);
    /// samples are recorded at `rate`.
    Continuous,
}

/// Kind of reference trajectory.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum TrajectoryKind {
    /// Joint-space quintic from `start` to `goal`, then hold.
    #[default]
    Quintic,
    /// Flange arc from `start`, tracked in joint space, then hold.
    Arc,
    /// Knots (t, q and optionally q̇, q̈) read from the CSV file `file`, then hold
    /// ([`crate::trajectory::TableTrajectory`]).
    Csv,
}

// ---------------------------------------------------------------------------------------------
// Raw file types (what serde reads).

/// A scenario file as written (every field optional; defaults in [`Scenario`]).
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(rename_all = "kebab-case", deny_unknown_fields)]
pub struct ScenarioFile {
    /// Scenario name (default: the file stem).
    pub name: Option<String>,
    /// One-line description.
    pub description: Option<String>,
    /// Robot: a compiled-in name or a robot file path, relative to the scenario file (default
    /// `ur5`; see [`RobotName::resolve`]).
    pub robot: Option<String>,
    /// Simulated duration t_end (s, default 8).
    pub duration: Option<f64>,
    /// Seed of every random signal (default 0).
    pub seed: Option<u64>,
    /// Controller of `sim run`: a `controllers::ControllerConfig` table.
    pub controller: Option<toml::Table>,
    /// Controllers of `sim compare`.
    pub compare: Option<CompareFile>,
    /// Reference trajectory.
    pub trajectory: Option<TrajectoryFile>,
    /// Initial state.
    pub initial: Option<InitialFile>,
    /// Timing and integrator.
    pub timing: Option<TimingFile>,
    /// Plant variations.
    pub plant: Option<PlantFile>,
    /// The controllers' model of the arm (default: the robot file).
    pub model: Option<ModelFile>,
    /// Sensor noise.
    pub sensor: Option<SensorFile>,
    /// Metric settings.
    pub metrics: Option<MetricsFile>,
    /// Output settings.
    pub output: Option<OutputFile>,
}

/// `[compare]`.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(rename_all = "kebab-case", deny_unknown_fields)]
pub struct CompareFile {
    /// Preset of the default four laws (default `paper`).
    pub preset: Option<String>,
    /// Explicit list of runs; each is a controller table plus an optional `label`.
    pub run: Option<Vec<toml::Table>>,
}

/// `[trajectory]`.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(rename_all = "kebab-case", deny_unknown_fields)]
pub struct TrajectoryFile {
    /// `quintic` (default) or `arc`.
    pub kind: Option<TrajectoryKind>,
    /// Start configuration q_i (rad).
    pub start: Option<[f64; DOF]>,
    /// Goal configuration q_f (rad), quintic only.
    pub goal: Option<[f64; DOF]>,
    /// Move duration T_move (s).
    pub move_time: Option<f64>,
    /// Arc: vector from the start flange position to the centre, base frame (m).
    pub center_offset: Option<[f64; 3]>,
    /// Arc: rotation axis, base frame.
    pub axis: Option<[f64; 3]>,
    /// Arc: swept angle (rad).
    pub angle: Option<f64>,
    /// Arc: knot spacing (s).
    pub knot_spacing: Option<f64>,
    /// Csv: the reference file, relative to the scenario file.
    pub file: Option<String>,
}

/// `[initial]`.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(rename_all = "kebab-case", deny_unknown_fields)]
pub struct InitialFile {
    /// q(0) − q_d(0) (rad), e.g. N1's 0.05·(1, −1, 1, −1, 1, −1).
    pub offset: Option<[f64; DOF]>,
    /// q̇(0) (rad/s).
    pub velocity: Option<[f64; DOF]>,
}

/// `[timing]`.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(rename_all = "kebab-case", deny_unknown_fields)]
pub struct TimingFile {
    /// `digital` (default) or `continuous`.
    pub mode: Option<Mode>,
    /// Controller (and recording) rate f_c (Hz, default 1000).
    pub rate: Option<f64>,
    /// RK4 substeps per control period: `"auto"` (default: chosen from the plant's stiffness) or
    /// a count.
    pub substeps: Option<SubstepsFile>,
    /// Run even if an explicit `substeps` is outside RK4's stability region (default false;
    /// the CLI's `--allow-unstable` sets it).
    pub allow_unstable: Option<bool>,
    /// Computation delay in samples (0 or more; default 0).
    pub delay_samples: Option<u32>,
    /// Continuous mode: relative tolerance (default 1e-8).
    pub rtol: Option<f64>,
    /// Continuous mode: absolute tolerance (default 1e-10).
    pub atol: Option<f64>,
    /// Continuous mode: smallest step before a step-size collapse is declared (s, default 1e-9).
    pub min_step: Option<f64>,
    /// Continuous mode: largest step (s, default one sample period).
    pub max_step: Option<f64>,
    /// Continuous mode: more attempted steps than this in one sample interval count as a
    /// step-size collapse (default 1000).
    pub max_steps_per_sample: Option<u64>,
}

/// `timing.substeps`: `"auto"` or a positive count.
#[derive(Clone, Debug, Deserialize)]
#[serde(untagged)]
pub enum SubstepsFile {
    /// An explicit count.
    Count(i64),
    /// A word (only `"auto"` is valid).
    Word(String),
}

/// `[plant]`.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(rename_all = "kebab-case", deny_unknown_fields)]
pub struct PlantFile {
    /// Clamp the applied torque to ±τ_max (default false: violations are only counted).
    pub saturation: Option<bool>,
    /// Joint friction in the plant.
    pub friction: Option<FrictionFile>,
    /// Payload at the flange.
    pub payload: Option<PayloadFile>,
    /// Per-link mass and inertia scale factors of the plant.
    pub mismatch: Option<MismatchFile>,
    /// External disturbance torque.
    pub disturbance: Option<DisturbanceFile>,
    /// Rotor inertia (armature) of the plant's joints, replacing the robot file's (kg·m²).
    pub armature: Option<[f64; DOF]>,
    /// A run stops as diverged when some |q̇_i| exceeds this multiple of the joint's velocity
    /// limit (default 10; a free fall of the wrist is fast without diverging).
    pub divergence_factor: Option<f64>,
}

/// `[model]`: what the controllers believe the arm is (M̂, ĥ, ĝ, the feedforward, d̄): the robot
/// file varied like the plant (`payload`, `mismatch`, `armature`, same keys as `[plant]`). The
/// belief and the plant are then two base-parameter vectors of the same generated code.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(rename_all = "kebab-case", deny_unknown_fields)]
pub struct ModelFile {
    /// A payload the controllers know of.
    pub payload: Option<PayloadFile>,
    /// Link scaling and perturbation of the controllers' model.
    pub mismatch: Option<MismatchFile>,
    /// Rotor inertia the controllers' model has (kg·m²).
    pub armature: Option<[f64; DOF]>,
}

/// `[plant.friction]`: `τ_f = F_v q̇ + F_c tanh(q̇/v_s)`.
#[derive(Clone, Debug, Deserialize)]
#[serde(rename_all = "kebab-case", deny_unknown_fields)]
pub struct FrictionFile {
    /// Viscous coefficients F_v (N·m·s/rad).
    pub viscous: [f64; DOF],
    /// Coulomb levels F_c (N·m).
    pub coulomb: [f64; DOF],
    /// Smoothing velocity v_s (rad/s, default 0.01).
    pub smoothing_velocity: Option<f64>,
}

/// `[plant.payload]`.
#[derive(Clone, Debug, Deserialize)]
#[serde(rename_all = "kebab-case", deny_unknown_fields)]
pub struct PayloadFile {
    /// Point mass (kg).
    pub mass: f64,
    /// Centre of mass in the flange frame (m).
    pub com: [f64; 3],
}

/// `[plant.mismatch]`: plant link i has mass × `mass-scale[i]`, inertia × `inertia-scale[i]`;
/// optionally its centre of mass shifted, and the diagonal and products of its inertia about the
/// centre of mass perturbed independently (every inertial parameter, for Monte Carlo).
#[derive(Clone, Debug, Deserialize)]
#[serde(rename_all = "kebab-case", deny_unknown_fields)]
pub struct MismatchFile {
    /// Mass scale per link.
    pub mass_scale: [f64; DOF],
    /// Inertia (about the COM) scale per link (default: equal to `mass-scale`).
    pub inertia_scale: Option<[f64; DOF]>,
    /// COM shift per link, link DH frame (m; default 0).
    pub com_shift: Option<[[f64; 3]; DOF]>,
    /// Scale of the second moments of mass (Σ_xx, Σ_yy, Σ_zz) about the COM along the link
    /// axes, Σ = ½·tr(I)·1 − I, per link (default 1; any positive scale stays physical).
    pub inertia_axis_scale: Option<[[f64; 3]; DOF]>,
    /// Rotation vector (rad, axis × angle, link frame) turning each link's inertia about its
    /// COM, I' = R·I·Rᵀ (default 0): moves the products of inertia, stays physical.
    pub inertia_rotation: Option<[[f64; 3]; DOF]>,
}

/// `[plant.disturbance]`, tagged by `kind`.
#[derive(Clone, Debug, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum DisturbanceFile {
    /// `τ_d = torque` for `t ≥ start-time`.
    Step {
        /// Torque (N·m).
        torque: [f64; DOF],
        /// Onset (s).
        #[serde(rename = "start-time")]
        start_time: f64,
    },
    /// `τ_d,j = A_j sin(2π f t + j·phase-step)` (j = 0…5).
    Sine {
        /// Amplitudes A (N·m).
        amplitude: [f64; DOF],
        /// Frequency f (Hz).
        frequency: f64,
        /// Phase step between joints (rad, default π/3).
        #[serde(rename = "phase-step")]
        phase_step: Option<f64>,
    },
    /// Band-limited noise: a seeded sum of sines with frequencies in (0, bandwidth] Hz.
    Noise {
        /// RMS per joint (N·m).
        rms: [f64; DOF],
        /// Bandwidth (Hz).
        bandwidth: f64,
        /// Number of sine components (default 64).
        components: Option<u32>,
    },
}

/// `[sensor]`.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(rename_all = "kebab-case", deny_unknown_fields)]
pub struct SensorFile {
    /// Standard deviation of the white noise on q (rad).
    pub q_std: Option<f64>,
    /// Standard deviation of the white noise on q̇ (rad/s).
    pub qd_std: Option<f64>,
    /// Measure q̇ as a filtered backward difference of q_m instead (default false).
    pub velocity_from_difference: Option<bool>,
    /// Time constant of that difference filter (s, default 2e-3).
    pub velocity_filter_time_constant: Option<f64>,
}

/// `[metrics]`.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(rename_all = "kebab-case", deny_unknown_fields)]
pub struct MetricsFile {
    /// Window start t_a (s, default 0).
    pub window_start: Option<f64>,
    /// Bands ε for t_ε (rad, default 1e-2, 1e-3, 1e-4, 1e-5).
    pub bands: Option<Vec<f64>>,
    /// Reaching band on |s_i|, one value or one per joint (units of each law's s; default: the
    /// law's own band Δ_i, see `controllers::reaching_band`).
    pub reaching_band: Option<BandFile>,
    /// τ̄ of the d̄ bound (N·m; default from the disturbance, else (5, 5, 5, 0.5, 0.5, 0.5)).
    pub design_disturbance_bound: Option<[f64; DOF]>,
}

/// `metrics.reaching-band`: one number for every joint or six.
#[derive(Clone, Debug, Deserialize)]
#[serde(untagged)]
pub enum BandFile {
    /// The same band on every joint.
    All(f64),
    /// One band per joint.
    PerJoint([f64; DOF]),
}

/// `[output]`.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(rename_all = "kebab-case", deny_unknown_fields)]
pub struct OutputFile {
    /// Write every N-th controller sample to `timeseries.csv` (default 1).
    pub record_every: Option<u64>,
    /// Start of the full-rate torque zoom figure (s, default 6).
    pub zoom_start: Option<f64>,
    /// Length of that window (s, default 0.1).
    pub zoom_length: Option<f64>,
    /// Record the plant's mechanical energy (`kinetic_J`, `potential_J`, `energy_J` in
    /// timeseries.csv, the energy figure, the drift in summary.json); default: for the
    /// open-loop laws only (it costs a mass matrix and the link poses per sample).
    pub energy: Option<bool>,
}

// ---------------------------------------------------------------------------------------------
// Validated scenario.

/// Friction `τ_f = F_v ⊙ q̇ + F_c ⊙ tanh(q̇/v_s)` (N·m).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Friction {
    /// F_v (N·m·s/rad).
    pub viscous: [f64; DOF],
    /// F_c (N·m).
    pub coulomb: [f64; DOF],
    /// v_s (rad/s).
    pub smoothing_velocity: f64,
}

impl Friction {
    /// The friction's bound along a reference, `F_c,j + F_v,j · max|q̇_d,j|` per joint (N·m):
    /// what the controllers' friction-free model leaves in the lumped uncertainty.
    pub fn bound_along(&self, reference: &[controllers::Reference]) -> [f64; DOF] {
        std::array::from_fn(|j| {
            let peak = reference.iter().map(|r| r.qd[j].abs()).fold(0.0, f64::max);
            self.coulomb[j] + self.viscous[j] * peak
        })
    }
}

/// Payload: point mass at a flange-frame position.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Payload {
    /// Mass (kg).
    pub mass: f64,
    /// COM in the flange frame (m).
    pub com: [f64; 3],
}

/// Plant link scaling and perturbation (`[plant.mismatch]`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Mismatch {
    /// Mass scale per link.
    pub mass_scale: [f64; DOF],
    /// Inertia scale per link.
    pub inertia_scale: [f64; DOF],
    /// COM shift per link, link DH frame (m).
    pub com_shift: [[f64; 3]; DOF],
    /// Scale of the second moments of mass (Σ_xx, Σ_yy, Σ_zz) about the COM per link.
    pub inertia_axis_scale: [[f64; 3]; DOF],
    /// Rotation vector turning each link's inertia about its COM (rad).
    pub inertia_rotation: [[f64; 3]; DOF],
}

impl Mismatch {
    /// Link masses × `mass_scale[i]` and inertias about the COM × `inertia_scale[i]`, nothing
    /// else perturbed (the `[plant.mismatch]` table with only `mass-scale` and
    /// `inertia-scale`).
    pub fn link_scaling(mass_scale: [f64; DOF], inertia_scale: [f64; DOF]) -> Self {
        Self {
            mass_scale,
            inertia_scale,
            com_shift: [[0.0; 3]; DOF],
            inertia_axis_scale: [[1.0; 3]; DOF],
            inertia_rotation: [[0.0; 3]; DOF],
        }
    }

    /// True if only the per-link mass and inertia scales are set (no COM or axis perturbation).
    pub fn is_scaling_only(&self) -> bool {
        self.com_shift == [[0.0; 3]; DOF]
            && self.inertia_axis_scale == [[1.0; 3]; DOF]
            && self.inertia_rotation == [[0.0; 3]; DOF]
    }
}

/// External disturbance torque τ_d(t) (N·m).
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum DisturbanceSpec {
    /// Step of `torque` at `start_time`.
    Step {
        /// N·m.
        torque: [f64; DOF],
        /// s.
        start_time: f64,
    },
    /// Sine `A_j sin(2πft + j·Δφ)`.
    Sine {
        /// N·m.
        amplitude: [f64; DOF],
        /// Hz.
        frequency: f64,
        /// rad.
        phase_step: f64,
    },
    /// Band-limited noise.
    Noise {
        /// N·m RMS.
        rms: [f64; DOF],
        /// Hz.
        bandwidth: f64,
        /// Number of sine components.
        components: u32,
    },
}

impl DisturbanceSpec {
    /// A per-joint bound |τ_d,j| ≤ τ̄_j (N·m); 3·RMS for noise.
    pub fn bound(&self) -> [f64; DOF] {
        match self {
            Self::Step { torque, .. } => torque.map(f64::abs),
            Self::Sine { amplitude, .. } => amplitude.map(f64::abs),
            Self::Noise { rms, .. } => rms.map(|r| 3.0 * r.abs()),
        }
    }
}

/// Sensor noise and velocity measurement.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct SensorSpec {
    /// σ of q (rad).
    pub q_std: f64,
    /// σ of q̇ (rad/s).
    pub qd_std: f64,
    /// q̇ from a filtered difference of q_m.
    pub velocity_from_difference: bool,
    /// Filter time constant (s).
    pub velocity_filter_time_constant: f64,
}

impl SensorSpec {
    /// True if no noise and no velocity estimation: the controller sees the true state.
    pub fn is_ideal(&self) -> bool {
        self.q_std == 0.0 && self.qd_std == 0.0 && !self.velocity_from_difference
    }
}

/// Reference trajectory description (built against the robot kinematics by the simulator).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TrajectorySpec {
    /// Kind.
    pub kind: TrajectoryKind,
    /// q_i (rad).
    pub start: [f64; DOF],
    /// q_f (rad), quintic only.
    pub goal: [f64; DOF],
    /// T_move (s).
    pub move_time: f64,
    /// Arc centre offset (m).
    pub center_offset: [f64; 3],
    /// Arc axis.
    pub axis: [f64; 3],
    /// Arc angle (rad).
    pub angle: f64,
    /// Arc knot spacing (s).
    pub knot_spacing: f64,
    /// Csv: the reference file read (as resolved).
    pub file: Option<String>,
    /// Csv: the knots read from `file` (validated against the robot's limits).
    #[serde(skip)]
    pub table: Option<std::sync::Arc<crate::trajectory::TableTrajectory>>,
}

/// Timing of the closed loop.
#[derive(Clone, Debug, PartialEq)]
pub struct Timing {
    /// Mode.
    pub mode: Mode,
    /// f_c (Hz).
    pub rate: f64,
    /// RK4 substeps per period: `None` = automatic (from the stiffness estimate).
    pub substeps: Option<u32>,
    /// Run even if an explicit substep count is unstable (with a warning).
    pub allow_unstable: bool,
    /// Computation delay (samples).
    pub delay_samples: u32,
    /// Adaptive integrator options (continuous mode).
    pub dopri: Dopri5Options,
}

impl Timing {
    /// Controller period T = 1/f_c (s).
    pub fn period(&self) -> f64 {
        1.0 / self.rate
    }
}

/// One controller of a comparison.
#[derive(Clone, Debug, PartialEq)]
pub struct ControllerRun {
    /// Label used in tables, legends and the sub-directory name.
    pub label: String,
    /// Validated controller configuration.
    pub config: ControllerConfig,
}

/// A validated scenario.
#[derive(Clone, Debug, PartialEq)]
pub struct Scenario {
    /// Where it came from (file path or `built-in:NAME`), for messages.
    pub origin: String,
    /// Name.
    pub name: String,
    /// Description.
    pub description: String,
    /// Robot.
    pub robot: RobotName,
    /// t_end (s).
    pub duration: f64,
    /// Seed.
    pub seed: u64,
    /// Controller of `sim run`.
    pub controller: ControllerRun,
    /// Controllers of `sim compare`.
    pub compare: Vec<ControllerRun>,
    /// Reference.
    pub trajectory: TrajectorySpec,
    /// q(0) − q_d(0) (rad).
    pub initial_offset: [f64; DOF],
    /// q̇(0) (rad/s).
    pub initial_velocity: [f64; DOF],
    /// Timing.
    pub timing: Timing,
    /// Clamp torques at the limits.
    pub saturation: bool,
    /// Friction.
    pub friction: Option<Friction>,
    /// Payload.
    pub payload: Option<Payload>,
    /// Mismatch.
    pub mismatch: Option<Mismatch>,
    /// Plant rotor inertia replacing the robot file's (kg·m²).
    pub armature: Option<[f64; DOF]>,
    /// The controllers' model (`[model]`); no variation = the robot file.
    pub belief: Belief,
    /// Disturbance.
    pub disturbance: Option<DisturbanceSpec>,
    /// Sensor.
    pub sensor: SensorSpec,
    /// Metric window start (s).
    pub window_start: f64,
    /// t_ε bands (rad).
    pub bands: Vec<f64>,
    /// Reaching band override per joint (units of each law's s); `None` = each law's Δ_i.
    pub reaching_band: Option<[f64; DOF]>,
    /// τ̄ for d̄ (N·m).
    pub design_disturbance_bound: [f64; DOF],
    /// CSV decimation.
    pub record_every: u64,
    /// Zoom window start (s).
    pub zoom_start: f64,
    /// Zoom window length (s).
    pub zoom_length: f64,
    /// Energy recording: `Some(on)` as written, `None` = for the open-loop laws only.
    pub record_energy: Option<bool>,
    /// Stop a run when some |q̇_i| exceeds this multiple of its velocity limit.
    pub divergence_factor: f64,
}

/// The variations of the robot file the controllers' model has (`[model]`).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Belief {
    /// Payload.
    pub payload: Option<Payload>,
    /// Mismatch.
    pub mismatch: Option<Mismatch>,
    /// Rotor inertia (kg·m²).
    pub armature: Option<[f64; DOF]>,
}

/// Longest scenario `name` or `[[compare.run]]` `label` (characters).
pub const MAX_NAME_CHARS: usize = 100;

/// Files a run or comparison writes at the top level of its folder (figures are `STEM.png` and
/// `STEM.svg` for each of [`crate::output::FIGURES`]); no run label may equal one of them.
pub const TOP_LEVEL_FILES: &[&str] = &[
    "summary.json",
    "summary.json.partial",
    "metrics.md",
    "report.html",
    "timeseries.csv",
    crate::experiment::OUTPUT_MARKER,
];

/// Why `value` is not a single safe path component, if it is not one: it must be 1 to
/// [`MAX_NAME_CHARS`] ASCII letters, digits, `-`, `_` or `.`, and not `.` or `..` (so it can
/// never name a parent, the folder itself, an absolute path or a nested path).
pub fn path_component_problem(value: &str) -> Option<String> {
    if value.is_empty() {
        return Some("expected a non-empty name".into());
    }
    if value.chars().count() > MAX_NAME_CHARS {
        return Some(format!("expected at most {MAX_NAME_CHARS} characters"));
    }
    if let Some(ch) = value
        .chars()
        .find(|ch| !(ch.is_ascii_alphanumeric() || matches!(ch, '-' | '_' | '.')))
    {
        return Some(format!(
            "contains {ch:?}: expected only letters, digits, `-`, `_` or `.` (it names a directory)"
        ));
    }
    if value == "." || value == ".." {
        return Some("`.` and `..` are not directory names (it names a directory)".into());
    }
    None
}

struct Checker<'a> {
    file: &'a str,
}

impl Checker<'_> {
    fn err(&self, key: &str, value: impl std::fmt::Debug, reason: &str) -> SimError {
        SimError::InvalidValue {
            file: self.file.to_string(),
            key: key.to_string(),
            value: format!("{value:?}"),
            reason: reason.to_string(),
        }
    }
    fn positive(&self, key: &str, v: f64) -> Result<f64, SimError> {
        if v.is_finite() && v > 0.0 {
            Ok(v)
        } else {
            Err(self.err(key, v, "expected a finite number > 0"))
        }
    }
    fn nonnegative(&self, key: &str, v: f64) -> Result<f64, SimError> {
        if v.is_finite() && v >= 0.0 {
            Ok(v)
        } else {
            Err(self.err(key, v, "expected a finite number ≥ 0"))
        }
    }
    fn finite<const N: usize>(&self, key: &str, v: [f64; N]) -> Result<[f64; N], SimError> {
        if v.iter().all(|x| x.is_finite()) {
            Ok(v)
        } else {
            Err(self.err(key, v, "expected finite numbers"))
        }
    }
    fn nonnegative_all<const N: usize>(
        &self,
        key: &str,
        v: [f64; N],
    ) -> Result<[f64; N], SimError> {
        if v.iter().all(|x| x.is_finite() && *x >= 0.0) {
            Ok(v)
        } else {
            Err(self.err(key, v, "expected finite numbers ≥ 0"))
        }
    }
    fn positive_all<const N: usize>(&self, key: &str, v: [f64; N]) -> Result<[f64; N], SimError> {
        if v.iter().all(|x| x.is_finite() && *x > 0.0) {
            Ok(v)
        } else {
            Err(self.err(key, v, "expected finite numbers > 0"))
        }
    }
}

/// Validates `[SECTION.payload]`, `[SECTION.mismatch]` and `SECTION.armature` (`section` is
/// `plant` or `model`), and that the robot varied by them is still physical.
#[allow(clippy::type_complexity)]
fn variations(
    c: &Checker<'_>,
    robot: RobotName,
    section: &str,
    payload: Option<PayloadFile>,
    mismatch: Option<MismatchFile>,
    armature: Option<[f64; DOF]>,
    origin: &str,
) -> Result<(Option<Payload>, Option<Mismatch>, Option<[f64; DOF]>), SimError> {
    let key = |k: &str| format!("{section}.{k}");
    let payload = match payload {
        None => None,
        Some(pl) => Some(Payload {
            mass: c.nonnegative(&key("payload.mass"), pl.mass)?,
            com: c.finite(&key("payload.com"), pl.com)?,
        }),
    };
    let mismatch = match mismatch {
        None => None,
        Some(m) => {
            let mass_scale = c.positive_all(&key("mismatch.mass-scale"), m.mass_scale)?;
            let inertia_scale = c.positive_all(
                &key("mismatch.inertia-scale"),
                m.inertia_scale.unwrap_or(mass_scale),
            )?;
            let rows = |k: &str, v: Option<[[f64; 3]; DOF]>, default: f64| {
                let v = v.unwrap_or([[default; 3]; DOF]);
                if v.iter().flatten().all(|x| x.is_finite()) {
                    Ok(v)
                } else {
                    Err(c.err(&key(k), v, "expected finite numbers"))
                }
            };
            Some(Mismatch {
                mass_scale,
                inertia_scale,
                com_shift: rows("mismatch.com-shift", m.com_shift, 0.0)?,
                inertia_axis_scale: rows("mismatch.inertia-axis-scale", m.inertia_axis_scale, 1.0)?,
                inertia_rotation: rows("mismatch.inertia-rotation", m.inertia_rotation, 0.0)?,
            })
        }
    };
    let armature = match armature {
        None => None,
        Some(a) => Some(c.nonnegative_all(&key("armature"), a)?),
    };
    // the varied robot must itself be valid (e.g. mass-scale 1e308 gives an infinite mass)
    if let Err(e) = robot.varied_robot_in(
        section,
        mismatch.as_ref(),
        payload.as_ref(),
        armature.as_ref(),
    ) {
        return Err(SimError::Robot {
            file: origin.to_string(),
            key: e.key,
            message: e.message,
        });
    }
    Ok((payload, mismatch, armature))
}

fn controller_from_table(
    file: &str,
    key: &str,
    table: toml::Table,
    rate: f64,
    base: Option<&Path>,
    tuned_k1: &[f64; DOF],
) -> Result<ControllerConfig, SimError> {
    let wrap = |source| SimError::Controller {
        file: file.to_string(),
        key: key.to_string(),
        source: Box::new(source),
    };
    let mut cfg = ControllerConfig::from_toml_table_for(table, tuned_k1).map_err(wrap)?;
    // The law's sampled parts (ṡ filter, ε regularisation) must match the loop that runs it.
    cfg.set_sample_period(1.0 / rate);
    if let Some(base) = base {
        cfg.resolve_paths(base);
    }
    cfg.validate()
        .map_err(|e| wrap(controllers::ConfigError::Gain(e)))?;
    Ok(cfg)
}

/// Adds the line number to an error inside a `[controller]` or `[[compare.run]]` table: those
/// tables are validated by the controllers crate after parsing, which sees no positions, so the
/// offending key is looked up in the text of its section.
fn locate_controller_error(e: SimError, text: &str) -> SimError {
    let SimError::Controller { file, key, source } = e else {
        return e;
    };
    let message = source.to_string();
    let field = message
        .split("unknown field `")
        .nth(1)
        .or_else(|| message.split("missing field `").nth(1))
        .or_else(|| message.split('`').nth(1).map(|_| ""))
        .and_then(|rest| rest.split('`').next())
        .filter(|f| !f.is_empty());
    // The section: `[controller]`, or the n-th `[[compare.run]]`.
    let (header, nth) = if key == "controller" {
        ("[controller]", 1)
    } else if let Some(n) = key
        .strip_prefix("compare.run[")
        .and_then(|r| r.strip_suffix(']'))
        .and_then(|n| n.parse::<usize>().ok())
    {
        ("[[compare.run]]", n)
    } else {
        return SimError::Controller { file, key, source };
    };
    let mut seen = 0;
    let mut in_section = false;
    let mut section_line = None;
    let mut hit = None;
    for (i, line) in text.lines().enumerate() {
        let t = line.trim();
        if t.starts_with('[') {
            in_section = t.starts_with(header) && {
                seen += 1;
                seen == nth
            };
            if in_section {
                section_line = Some((i + 1, t.to_string()));
            }
            continue;
        }
        if in_section
            && let Some(f) = field
            && let Some(rest) = t.strip_prefix(f)
            && rest.trim_start().starts_with('=')
        {
            hit = Some((i + 1, t.to_string()));
            break;
        }
    }
    match hit.or(section_line) {
        Some((line, src)) => SimError::Parse {
            file,
            message: format!("line {line} (`{src}`): in `{key}`: {message}"),
        },
        None => SimError::Controller { file, key, source },
    }
}

/// One-line parser message: `line L, column C (`source line`): what`.
fn parse_message(text: &str, e: &toml::de::Error) -> String {
    let what = e.message().trim_end();
    match e.span() {
        None => what.to_string(),
        Some(span) => {
            let start = span.start.min(text.len());
            let before = &text[..start];
            let line = before.matches('\n').count() + 1;
            let line_start = before.rfind('\n').map_or(0, |i| i + 1);
            let column = text[line_start..start].chars().count() + 1;
            let source = text[line_start..].lines().next().unwrap_or("").trim();
            format!("line {line}, column {column} (`{source}`): {what}")
        }
    }
}

impl Scenario {
    /// Loads a built-in scenario by name, or else a TOML file by path.
    ///
    /// # Errors
    /// [`SimError::UnknownScenario`] if it is neither; otherwise any error of
    /// [`Scenario::from_toml_str`].
    pub fn load(name_or_path: &str) -> Result<Scenario, SimError> {
        Scenario::load_for(name_or_path, None)
    }

    /// Like [`Scenario::load`] with the robot replaced before validation (CLI `--robot`), so the
    /// `tuned` presets are designed for that robot.
    ///
    /// # Errors
    /// As [`Scenario::load`].
    pub fn load_for(name_or_path: &str, robot: Option<RobotName>) -> Result<Scenario, SimError> {
        if let Some((name, text)) = BUILTIN_SCENARIOS.iter().find(|(n, _)| *n == name_or_path) {
            return Scenario::from_toml_str_for(
                text,
                &format!("built-in scenario `{name}`"),
                name,
                None,
                robot,
            );
        }
        let path = PathBuf::from(name_or_path);
        if !path.exists() {
            return Err(SimError::UnknownScenario {
                name: name_or_path.to_string(),
                builtins: BUILTIN_SCENARIOS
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
        let stem = path.file_stem().map_or_else(
            || "scenario".to_string(),
            |s| s.to_string_lossy().into_owned(),
        );
        Scenario::from_toml_str_for(
            &text,
            &path.display().to_string(),
            &stem,
            path.parent(),
            robot,
        )
    }

    /// Parses and validates a scenario. `origin` names the file in messages, `default_name` is
    /// used when the file has no `name`, and `base` resolves relative paths (a `.fis` file).
    ///
    /// # Errors
    /// [`SimError::Parse`] for TOML syntax, unknown keys and wrong types;
    /// [`SimError::InvalidValue`] for out-of-range values; [`SimError::Controller`] for bad gains.
    pub fn from_toml_str(
        text: &str,
        origin: &str,
        default_name: &str,
        base: Option<&Path>,
    ) -> Result<Scenario, SimError> {
        Scenario::from_toml_str_for(text, origin, default_name, base, None)
    }

    /// Like [`Scenario::from_toml_str`] with the file's `robot` replaced by `robot` if given.
    ///
    /// # Errors
    /// As [`Scenario::from_toml_str`].
    pub fn from_toml_str_for(
        text: &str,
        origin: &str,
        default_name: &str,
        base: Option<&Path>,
        robot: Option<RobotName>,
    ) -> Result<Scenario, SimError> {
        let raw: ScenarioFile = toml::from_str(text).map_err(|e| SimError::Parse {
            file: origin.to_string(),
            message: parse_message(text, &e),
        })?;
        Scenario::validate(raw, origin, default_name, base, robot)
            .map_err(|e| locate_controller_error(e, text))
    }

    /// Like [`Scenario::from_toml_str_for`] for a TOML tree already parsed (campaigns build one
    /// per sample from the base scenario and the axis values).
    ///
    /// # Errors
    /// As [`Scenario::from_toml_str`] (without line numbers).
    pub fn from_toml_table_for(
        table: toml::Table,
        origin: &str,
        default_name: &str,
        base: Option<&Path>,
        robot: Option<RobotName>,
    ) -> Result<Scenario, SimError> {
        let raw: ScenarioFile =
            toml::Value::Table(table)
                .try_into()
                .map_err(|e: toml::de::Error| SimError::Parse {
                    file: origin.to_string(),
                    message: e.to_string().trim_end().to_string(),
                })?;
        Scenario::validate(raw, origin, default_name, base, robot)
    }

    fn validate(
        raw: ScenarioFile,
        origin: &str,
        default_name: &str,
        base: Option<&Path>,
        robot_override: Option<RobotName>,
    ) -> Result<Scenario, SimError> {
        let c = Checker { file: origin };
        let robot = match (robot_override, &raw.robot) {
            (Some(robot), _) => robot,
            (None, None) => RobotName::default(),
            (None, Some(spec)) => {
                RobotName::resolve(spec, base).map_err(|e| c.err("robot", spec, &e.to_string()))?
            }
        };
        let duration = c.positive("duration", raw.duration.unwrap_or(8.0))?;

        // Timing first: controller configs need the sample period.
        let t = raw.timing.unwrap_or_default();
        let rate = c.positive("timing.rate", t.rate.unwrap_or(1000.0))?;
        if rate > 1e6 {
            return Err(c.err("timing.rate", rate, "expected at most 1e6 Hz"));
        }
        let samples = duration * rate;
        if samples > 1e10 {
            return Err(c.err("duration", duration, "duration × rate exceeds 1e10 samples"));
        }
        let substeps = match t.substeps {
            None => None,
            Some(SubstepsFile::Word(w)) if w == "auto" => None,
            Some(SubstepsFile::Word(w)) => {
                return Err(c.err(
                    "timing.substeps",
                    w,
                    "expected \"auto\" or an integer 1 ≤ substeps ≤ 10000",
                ));
            }
            Some(SubstepsFile::Count(n)) => {
                if !(1..=MAX_SUBSTEPS as i64).contains(&n) {
                    return Err(c.err(
                        "timing.substeps",
                        n,
                        "expected \"auto\" or an integer 1 ≤ substeps ≤ 10000",
                    ));
                }
                Some(n as u32)
            }
        };
        let delay_samples = t.delay_samples.unwrap_or(0);
        if delay_samples > 100 {
            return Err(c.err(
                "timing.delay-samples",
                delay_samples,
                "expected at most 100",
            ));
        }
        let mode = t.mode.unwrap_or_default();
        let period = 1.0 / rate;
        // the period is the default of `timing.max-step`: blame the rate, the key the user wrote
        if !period.is_finite() {
            return Err(c.err(
                "timing.rate",
                rate,
                &format!("the sample period 1/rate = {period} s is not finite"),
            ));
        }
        let rtol = c.positive("timing.rtol", t.rtol.unwrap_or(1e-8))?;
        let atol = c.positive("timing.atol", t.atol.unwrap_or(1e-10))?;
        let min_step = c.positive("timing.min-step", t.min_step.unwrap_or(1e-9))?;
        let max_step = c.positive("timing.max-step", t.max_step.unwrap_or(period))?;
        let max_steps_per_sample = t.max_steps_per_sample.unwrap_or(1000);
        if max_steps_per_sample == 0 {
            return Err(c.err("timing.max-steps-per-sample", 0, "expected an integer ≥ 1"));
        }
        if min_step >= max_step {
            let reason = match t.max_step {
                Some(_) => "expected min-step < max-step".to_string(),
                None => format!(
                    "expected min-step < max-step (default: the period 1/rate = {period} s)"
                ),
            };
            return Err(c.err("timing.min-step", min_step, &reason));
        }
        if mode == Mode::Continuous && delay_samples > 0 {
            return Err(c.err(
                "timing.delay-samples",
                delay_samples,
                "a computation delay needs mode = \"digital\"",
            ));
        }
        let timing = Timing {
            mode,
            rate,
            substeps,
            allow_unstable: t.allow_unstable.unwrap_or(false),
            delay_samples,
            dopri: Dopri5Options {
                rtol,
                atol,
                initial_step: (0.1 * period).min(max_step),
                max_step,
                min_step,
                max_steps_per_call: max_steps_per_sample,
            },
        };

        // Controllers (the `tuned` presets are designed for the scenario's robot).
        let tuned_k1 = robot.tuned_k1();
        let ctrl_table = raw.controller.unwrap_or_else(|| {
            let mut t = toml::Table::new();
            t.insert("law".into(), "fgstsm".into());
            t.insert("preset".into(), "paper".into());
            t
        });
        let controller_cfg =
            controller_from_table(origin, "controller", ctrl_table, rate, base, &tuned_k1)?;
        let controller = ControllerRun {
            label: controller_cfg.law().name().to_string(),
            config: controller_cfg,
        };
        let cmp = raw.compare.unwrap_or_default();
        let preset_name = cmp.preset.unwrap_or_else(|| "paper".to_string());
        let preset: Preset = preset_name.parse().map_err(|_| {
            c.err(
                "compare.preset",
                &preset_name,
                "expected `paper` or `tuned`",
            )
        })?;
        let compare = match cmp.run {
            None => Law::ALL
                .iter()
                .map(|&law| {
                    let mut cfg = ControllerConfig::preset_for(law, preset, &tuned_k1);
                    cfg.set_sample_period(period);
                    ControllerRun {
                        label: law.name().to_string(),
                        config: cfg,
                    }
                })
                .collect(),
            Some(runs) => {
                if runs.is_empty() {
                    return Err(c.err("compare.run", "[]", "expected at least one run"));
                }
                let mut out: Vec<ControllerRun> = Vec::with_capacity(runs.len());
                for (i, mut table) in runs.into_iter().enumerate() {
                    let key = format!("compare.run[{}]", i + 1);
                    let label = match table.remove("label") {
                        None => None,
                        Some(toml::Value::String(s)) => Some(s),
                        Some(v) => {
                            return Err(c.err(&format!("{key}.label"), v, "expected a string"));
                        }
                    };
                    let config = controller_from_table(origin, &key, table, rate, base, &tuned_k1)?;
                    let label = label.unwrap_or_else(|| config.law().name().to_string());
                    if let Some(reason) = path_component_problem(&label) {
                        return Err(c.err(&format!("{key}.label"), &label, &reason));
                    }
                    // Compared ignoring case: the folders must not collide on case-insensitive
                    // file systems either.
                    let figure = crate::output::FIGURES.iter().any(|f| {
                        label.eq_ignore_ascii_case(&format!("{}.png", f.stem))
                            || label.eq_ignore_ascii_case(&format!("{}.svg", f.stem))
                    });
                    if figure
                        || TOP_LEVEL_FILES
                            .iter()
                            .any(|f| label.eq_ignore_ascii_case(f))
                    {
                        return Err(c.err(
                            &format!("{key}.label"),
                            &label,
                            "is the name of a file the comparison writes next to the run folders",
                        ));
                    }
                    if out.iter().any(|r| r.label.eq_ignore_ascii_case(&label)) {
                        return Err(c.err(
                            &format!("{key}.label"),
                            &label,
                            "labels must be unique (ignoring case: they name folders)",
                        ));
                    }
                    out.push(ControllerRun { label, config });
                }
                out
            }
        };

        // Trajectory.
        let tr = raw.trajectory.unwrap_or_default();
        let kind = tr.kind.unwrap_or_default();
        let trajectory = TrajectorySpec {
            kind,
            start: c.finite("trajectory.start", tr.start.unwrap_or(PAPER_START))?,
            goal: c.finite("trajectory.goal", tr.goal.unwrap_or(PAPER_GOAL))?,
            move_time: c.positive("trajectory.move-time", tr.move_time.unwrap_or(5.0))?,
            center_offset: c.finite(
                "trajectory.center-offset",
                tr.center_offset.unwrap_or([0.0, 0.0, -0.15]),
            )?,
            axis: c.finite("trajectory.axis", tr.axis.unwrap_or([1.0, 0.0, 0.0]))?,
            angle: c.finite("trajectory.angle", [tr.angle.unwrap_or(PI)])?[0],
            knot_spacing: c.positive("trajectory.knot-spacing", tr.knot_spacing.unwrap_or(0.01))?,
            file: None,
            table: None,
        };
        let mut trajectory = trajectory;
        if kind == TrajectoryKind::Csv {
            let given: Vec<&str> = [
                ("start", tr.start.is_some()),
                ("goal", tr.goal.is_some()),
                ("move-time", tr.move_time.is_some()),
                ("center-offset", tr.center_offset.is_some()),
                ("axis", tr.axis.is_some()),
                ("angle", tr.angle.is_some()),
                ("knot-spacing", tr.knot_spacing.is_some()),
            ]
            .into_iter()
            .filter_map(|(k, set)| set.then_some(k))
            .collect();
            if !given.is_empty() {
                return Err(c.err(
                    "trajectory.kind",
                    "csv",
                    &format!(
                        "a CSV reference takes only `file` (the file gives start, times and \
                         duration); remove {}",
                        given.join(", ")
                    ),
                ));
            }
            let Some(file) = &tr.file else {
                return Err(c.err(
                    "trajectory.file",
                    "(none)",
                    "kind = \"csv\" needs `file`, the reference's CSV path (relative to the \
                     scenario file)",
                ));
            };
            let path = match base {
                Some(dir) if Path::new(file).is_relative() => dir.join(file),
                _ => PathBuf::from(file),
            };
            let text = std::fs::read_to_string(&path).map_err(|e| {
                c.err(
                    "trajectory.file",
                    file,
                    &format!("cannot read {}: {e}", path.display()),
                )
            })?;
            let table = crate::trajectory::TableTrajectory::parse(
                &text,
                &robot.position_limit(),
                &robot.velocity_limit(),
            )
            .map_err(|e| {
                c.err(
                    "trajectory.file",
                    file,
                    &format!("{}:{}: {}", path.display(), e.line, e.message),
                )
            })?;
            trajectory.start = table.start();
            trajectory.goal = table.end();
            trajectory.move_time = crate::trajectory::Trajectory::settle_time(&table);
            trajectory.table = Some(std::sync::Arc::new(table));
            trajectory.file = Some(path.display().to_string());
        } else if let Some(file) = &tr.file {
            return Err(c.err(
                "trajectory.file",
                file,
                "`file` applies only to kind = \"csv\"",
            ));
        }
        if kind == TrajectoryKind::Quintic
            && (tr.center_offset.is_some() || tr.axis.is_some() || tr.angle.is_some())
        {
            return Err(c.err(
                "trajectory.kind",
                "quintic",
                "center-offset, axis and angle apply only to kind = \"arc\"",
            ));
        }
        if kind == TrajectoryKind::Arc && tr.goal.is_some() {
            return Err(c.err(
                "trajectory.goal",
                tr.goal,
                "an arc ends where its geometry ends; `goal` applies only to kind = \"quintic\"",
            ));
        }
        if kind == TrajectoryKind::Arc {
            let a = trajectory.axis;
            if a.iter().map(|x| x * x).sum::<f64>() < 1e-24 {
                return Err(c.err("trajectory.axis", a, "expected a non-zero vector"));
            }
            // knots = move-time / knot-spacing, bounded before the arc allocates them
            let knots = (trajectory.move_time / trajectory.knot_spacing).ceil();
            if knots > crate::trajectory::MAX_ARC_KNOTS {
                let (key, value) = match tr.knot_spacing {
                    Some(v) => ("trajectory.knot-spacing", v),
                    None => ("trajectory.move-time", trajectory.move_time),
                };
                return Err(c.err(
                    key,
                    value,
                    &format!(
                        "move-time / knot-spacing = {knots:e} arc knots would exceed the limit {:e}",
                        crate::trajectory::MAX_ARC_KNOTS
                    ),
                ));
            }
        }

        let ini = raw.initial.unwrap_or_default();
        let initial_offset = c.finite("initial.offset", ini.offset.unwrap_or([0.0; DOF]))?;
        let initial_velocity = c.finite("initial.velocity", ini.velocity.unwrap_or([0.0; DOF]))?;
        // Positions far outside a joint's range are not a motion the arm can make, and the
        // trigonometry loses all precision there (q = 1e18 rad): reject them, naming the key.
        let limits = robot.position_limit();
        let start_q: [f64; DOF] = std::array::from_fn(|i| trajectory.start[i] + initial_offset[i]);
        let mut checks = vec![
            ("trajectory.start", trajectory.start),
            ("initial.offset", start_q),
        ];
        if kind == TrajectoryKind::Quintic {
            checks.push(("trajectory.goal", trajectory.goal));
        }
        for (key, q) in checks {
            for i in 0..DOF {
                let [lo, hi] = limits[i].unwrap_or([
                    -crate::dynamics_io::CONTINUOUS_JOINT_BOUND,
                    crate::dynamics_io::CONTINUOUS_JOINT_BOUND,
                ]);
                if !(lo..=hi).contains(&q[i]) {
                    let what = if key == "initial.offset" {
                        format!("q(0) = start + offset = {:?} rad on joint {}", q[i], i + 1)
                    } else {
                        format!("{:?} rad on joint {}", q[i], i + 1)
                    };
                    return Err(c.err(
                        key,
                        q,
                        &format!(
                            "{what} is outside the joint's position range [{lo}, {hi}] rad of \
                             robot `{}`",
                            robot.name()
                        ),
                    ));
                }
            }
        }

        // Plant.
        let p = raw.plant.unwrap_or_default();
        let friction = match p.friction {
            None => None,
            Some(f) => Some(Friction {
                viscous: c.nonnegative_all("plant.friction.viscous", f.viscous)?,
                coulomb: c.nonnegative_all("plant.friction.coulomb", f.coulomb)?,
                smoothing_velocity: c.positive(
                    "plant.friction.smoothing-velocity",
                    f.smoothing_velocity.unwrap_or(0.01),
                )?,
            }),
        };
        let (payload, mismatch, armature) = variations(
            &c, robot, "plant", p.payload, p.mismatch, p.armature, origin,
        )?;
        let m = raw.model.unwrap_or_default();
        let (belief_payload, belief_mismatch, belief_armature) = variations(
            &c, robot, "model", m.payload, m.mismatch, m.armature, origin,
        )?;
        let belief = Belief {
            payload: belief_payload,
            mismatch: belief_mismatch,
            armature: belief_armature,
        };
        let disturbance = match p.disturbance {
            None => None,
            Some(DisturbanceFile::Step { torque, start_time }) => Some(DisturbanceSpec::Step {
                torque: c.finite("plant.disturbance.torque", torque)?,
                start_time: c.finite("plant.disturbance.start-time", [start_time])?[0],
            }),
            Some(DisturbanceFile::Sine {
                amplitude,
                frequency,
                phase_step,
            }) => Some(DisturbanceSpec::Sine {
                amplitude: c.finite("plant.disturbance.amplitude", amplitude)?,
                frequency: c.nonnegative("plant.disturbance.frequency", frequency)?,
                phase_step: c.finite(
                    "plant.disturbance.phase-step",
                    [phase_step.unwrap_or(PI / 3.0)],
                )?[0],
            }),
            Some(DisturbanceFile::Noise {
                rms,
                bandwidth,
                components,
            }) => {
                let components = components.unwrap_or(64);
                if components == 0 || components > 4096 {
                    return Err(c.err(
                        "plant.disturbance.components",
                        components,
                        "expected 1 ≤ components ≤ 4096",
                    ));
                }
                Some(DisturbanceSpec::Noise {
                    rms: c.nonnegative_all("plant.disturbance.rms", rms)?,
                    bandwidth: c.positive("plant.disturbance.bandwidth", bandwidth)?,
                    components,
                })
            }
        };

        let s = raw.sensor.unwrap_or_default();
        let sensor = SensorSpec {
            q_std: c.nonnegative("sensor.q-std", s.q_std.unwrap_or(0.0))?,
            qd_std: c.nonnegative("sensor.qd-std", s.qd_std.unwrap_or(0.0))?,
            velocity_from_difference: s.velocity_from_difference.unwrap_or(false),
            velocity_filter_time_constant: c.positive(
                "sensor.velocity-filter-time-constant",
                s.velocity_filter_time_constant.unwrap_or(2e-3),
            )?,
        };
        if mode == Mode::Continuous && !sensor.is_ideal() {
            return Err(c.err(
                "timing.mode",
                "continuous",
                "sensor noise and velocity estimation are sampled signals; use mode = \"digital\"",
            ));
        }

        let m = raw.metrics.unwrap_or_default();
        let window_start = c.nonnegative("metrics.window-start", m.window_start.unwrap_or(0.0))?;
        if window_start >= duration {
            return Err(c.err(
                "metrics.window-start",
                window_start,
                "expected a window start before the end of the run (`duration`)",
            ));
        }
        // Samples are taken at k/rate for k = 0…round(duration·rate): at least one must fall in
        // the window, or every window metric would be empty.
        let last_sample = (duration * rate).round();
        if (window_start * rate - 1e-9).ceil() > last_sample {
            return Err(c.err(
                "metrics.window-start",
                window_start,
                &format!(
                    "the metric window [{window_start}, {duration}] s holds no controller sample \
                     at {rate} Hz (the last one is at {} s)",
                    last_sample / rate
                ),
            ));
        }
        let bands = m.bands.unwrap_or_else(|| vec![1e-2, 1e-3, 1e-4, 1e-5]);
        if bands.is_empty()
            || bands.len() > 16
            || bands.iter().any(|b| !(b.is_finite() && *b > 0.0))
        {
            return Err(c.err(
                "metrics.bands",
                &bands,
                "expected 1 to 16 finite bands > 0 (rad)",
            ));
        }
        let reaching_band = match m.reaching_band {
            None => None,
            Some(BandFile::All(b)) => Some([c.positive("metrics.reaching-band", b)?; DOF]),
            Some(BandFile::PerJoint(b)) => Some(c.positive_all("metrics.reaching-band", b)?),
        };
        let design_disturbance_bound = c.nonnegative_all(
            "metrics.design-disturbance-bound",
            m.design_disturbance_bound.unwrap_or_else(|| {
                disturbance
                    .as_ref()
                    .map_or(DEFAULT_TAU_BAR, DisturbanceSpec::bound)
            }),
        )?;

        let o = raw.output.unwrap_or_default();
        let record_every = o.record_every.unwrap_or(1);
        if record_every == 0 {
            return Err(c.err(
                "output.record-every",
                record_every,
                "expected an integer ≥ 1",
            ));
        }
        let zoom_start = c.nonnegative(
            "output.zoom-start",
            o.zoom_start.unwrap_or(6.0f64.min(0.75 * duration)),
        )?;
        let zoom_length = c.positive("output.zoom-length", o.zoom_length.unwrap_or(0.1))?;
        let divergence_factor = c.positive(
            "plant.divergence-factor",
            p.divergence_factor
                .unwrap_or(crate::simulate::DIVERGENCE_VELOCITY_FACTOR),
        )?;

        // the name becomes the folder results/<name>: one safe path component (a default name
        // is a file stem or a built-in name, already a single component)
        if let Some(name) = &raw.name
            && let Some(reason) = path_component_problem(name)
        {
            return Err(c.err("name", name, &reason));
        }
        let name = raw.name.unwrap_or_else(|| default_name.to_string());
        Ok(Scenario {
            origin: origin.to_string(),
            description: raw.description.unwrap_or_default(),
            name,
            robot,
            duration,
            seed: raw.seed.unwrap_or(0),
            controller,
            compare,
            trajectory,
            initial_offset,
            initial_velocity,
            timing,
            saturation: p.saturation.unwrap_or(false),
            friction,
            payload,
            mismatch,
            armature,
            belief,
            disturbance,
            sensor,
            window_start,
            bands,
            reaching_band,
            design_disturbance_bound,
            record_every,
            zoom_start,
            zoom_length,
            record_energy: o.energy,
            divergence_factor,
        })
    }

    /// Replaces the controller of `sim run` by a preset of `law` (CLI `--law/--preset`).
    pub fn set_controller_preset(&mut self, law: Law, preset: Preset) {
        let mut cfg = ControllerConfig::preset_for(law, preset, &self.robot.tuned_k1());
        cfg.set_sample_period(self.timing.period());
        self.controller = ControllerRun {
            label: law.name().to_string(),
            config: cfg,
        };
    }

    /// Replaces the comparison set by the four laws at `preset` (CLI `compare --preset`).
    pub fn set_compare_preset(&mut self, preset: Preset) {
        let tuned_k1 = self.robot.tuned_k1();
        self.compare = Law::ALL
            .iter()
            .map(|&law| {
                let mut cfg = ControllerConfig::preset_for(law, preset, &tuned_k1);
                cfg.set_sample_period(self.timing.period());
                ControllerRun {
                    label: law.name().to_string(),
                    config: cfg,
                }
            })
            .collect();
    }

    /// A JSON-friendly echo of the resolved settings (for `summary.json`).
    pub fn echo(&self) -> BTreeMap<&'static str, serde_json::Value> {
        use serde_json::json;
        let mut m = BTreeMap::new();
        m.insert("name", json!(self.name));
        m.insert("origin", json!(self.origin));
        m.insert("description", json!(self.description));
        m.insert("robot", json!(self.robot.name()));
        m.insert("duration_s", json!(self.duration));
        m.insert("seed", json!(self.seed));
        m.insert("trajectory", json!(self.trajectory));
        m.insert("initial_offset_rad", json!(self.initial_offset));
        m.insert("initial_velocity_rad_s", json!(self.initial_velocity));
        m.insert(
            "timing",
            json!({
                "mode": self.timing.mode,
                "rate_hz": self.timing.rate,
                "substeps": self.timing.substeps.map_or_else(|| json!("auto"), |n| json!(n)),
                "allow_unstable": self.timing.allow_unstable,
                "delay_samples": self.timing.delay_samples,
                "rtol": self.timing.dopri.rtol,
                "atol": self.timing.dopri.atol,
                "min_step_s": self.timing.dopri.min_step,
                "max_step_s": self.timing.dopri.max_step,
                "max_steps_per_sample": self.timing.dopri.max_steps_per_call,
            }),
        );
        m.insert("saturation", json!(self.saturation));
        m.insert("friction", json!(self.friction));
        m.insert("payload", json!(self.payload));
        m.insert("mismatch", json!(self.mismatch));
        m.insert("armature_kg_m2", json!(self.armature));
        m.insert(
            "model",
            json!({
                "payload": self.belief.payload,
                "mismatch": self.belief.mismatch,
                "armature_kg_m2": self.belief.armature,
            }),
        );
        m.insert("disturbance", json!(self.disturbance));
        m.insert("sensor", json!(self.sensor));
        m.insert(
            "design_disturbance_bound_nm",
            json!(self.design_disturbance_bound),
        );
        m.insert("divergence_factor", json!(self.divergence_factor));
        m.insert(
            "record_energy",
            self.record_energy
                .map_or_else(|| json!("open-loop laws"), |on| json!(on)),
        );
        m
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_builtin_scenario_validates() {
        for (name, _) in BUILTIN_SCENARIOS {
            let s = Scenario::load(name).unwrap_or_else(|e| panic!("{name}: {e}"));
            assert_eq!(s.name, *name);
            assert!(!s.description.is_empty(), "{name} has no description");
        }
    }

    #[test]
    fn unknown_key_names_the_key() {
        let e = Scenario::from_toml_str("[timing]\nrat = 5\n", "x.toml", "x", None).unwrap_err();
        let msg = e.to_string();
        assert!(msg.contains("x.toml") && msg.contains("rat"), "{msg}");
    }

    #[test]
    fn an_empty_metric_window_is_rejected_naming_the_key() {
        let e = Scenario::from_toml_str(
            "duration = 0.0004\n[metrics]\nwindow-start = 0.0003\n",
            "w.toml",
            "w",
            None,
        )
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("w.toml") && e.contains("metrics.window-start"),
            "{e}"
        );
        // One sample in the window is enough.
        assert!(
            Scenario::from_toml_str(
                "duration = 0.002\n[metrics]\nwindow-start = 0.0015\n",
                "w.toml",
                "w",
                None
            )
            .is_ok()
        );
    }

    #[test]
    fn an_unknown_controller_key_is_reported_with_its_line() {
        let text = "name = \"x\"\n[controller]\nlaw = \"smc\"\npreset = \"paper\"\nlamda = 3.0\n";
        let e = Scenario::from_toml_str(text, "c.toml", "c", None)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("c.toml") && e.contains("line 5") && e.contains("lamda"),
            "{e}"
        );
        let text = "[[compare.run]]\nlaw = \"smc\"\npreset = \"paper\"\n\n[[compare.run]]\nlaw = \"ntsm\"\npreset = \"paper\"\nk9 = 1\n";
        let e = Scenario::from_toml_str(text, "c.toml", "c", None)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("line 8") && e.contains("compare.run[2]") && e.contains("k9"),
            "{e}"
        );
    }

    #[test]
    fn bad_value_names_key_and_value() {
        let e =
            Scenario::from_toml_str("[timing]\nrate = -5.0\n", "x.toml", "x", None).unwrap_err();
        let msg = e.to_string();
        assert!(msg.contains("timing.rate") && msg.contains("-5"), "{msg}");
    }
}
