//! The rigid-body models the simulator uses: the generated UR5 / paper / geared code (fast, the nominal
//! plant and the controllers' belief) or the numeric reference of a modified robot (payload,
//! link scaling), behind one `match`-dispatched type.
//!
//! Conventions as in `ur5_dyn_generated`: joint order base → flange, q in rad, q̇ in rad/s,
//! τ in N·m, standard DH frames, base z up. Equation of motion `M(q)q̈ + C(q,q̇)q̇ + g(q) = τ`.

use std::sync::Arc;

use codegen::{NumericModel, Robot, RobotError};
use controllers::{DOF, Dynamics};

use crate::config::{Friction, Mismatch, Payload, RobotName};

/// Flange pose: rotation (base frame) and position (m).
pub type Pose = ([[f64; 3]; 3], [f64; 3]);

/// A rigid-body model of the arm.
#[derive(Clone, Debug)]
pub enum RigidBodyModel {
    /// Generated code for `robots/ur5.toml`.
    Ur5,
    /// Generated code for `robots/ur5-paper.toml`.
    Ur5Paper,
    /// Generated code for `robots/ur5-geared.toml`.
    Ur5Geared,
    /// The parametric generated code of `robots/ur5.toml` at base parameters β (a varied plant).
    Ur5Parametric(Arc<[f64; ur5_dyn_generated::ur5::BASE_PARAMETERS]>),
    /// The parametric generated code of `robots/ur5-paper.toml` at β.
    Ur5PaperParametric(Arc<[f64; ur5_dyn_generated::paper::BASE_PARAMETERS]>),
    /// The parametric generated code of `robots/ur5-geared.toml` at β.
    Ur5GearedParametric(Arc<[f64; ur5_dyn_generated::geared::BASE_PARAMETERS]>),
    /// Numeric recursive Newton–Euler / CRBA of a modified robot whose parameters the generated
    /// code has no place for (≈5–10× slower), e.g. armature on a robot file without any.
    Numeric(Arc<NumericModel>),
}

impl RobotName {
    /// The robot description file text compiled into the generated crate.
    pub fn robot_toml(self) -> &'static str {
        match self {
            RobotName::Ur5 => ur5_dyn_generated::ur5::ROBOT_TOML,
            RobotName::Ur5Paper => ur5_dyn_generated::paper::ROBOT_TOML,
            RobotName::Ur5Geared => ur5_dyn_generated::geared::ROBOT_TOML,
        }
    }
    /// The robot's display name from its file.
    pub fn display_name(self) -> &'static str {
        match self {
            RobotName::Ur5 => ur5_dyn_generated::ur5::NAME,
            RobotName::Ur5Paper => ur5_dyn_generated::paper::NAME,
            RobotName::Ur5Geared => ur5_dyn_generated::geared::NAME,
        }
    }
    /// Joint effort limits τ_max (N·m).
    pub fn effort_limit(self) -> [f64; DOF] {
        match self {
            RobotName::Ur5 => ur5_dyn_generated::ur5::EFFORT_LIMIT,
            RobotName::Ur5Paper => ur5_dyn_generated::paper::EFFORT_LIMIT,
            RobotName::Ur5Geared => ur5_dyn_generated::geared::EFFORT_LIMIT,
        }
    }
    /// Joint velocity limits q̇_max (rad/s).
    pub fn velocity_limit(self) -> [f64; DOF] {
        match self {
            RobotName::Ur5 => ur5_dyn_generated::ur5::VELOCITY_LIMIT,
            RobotName::Ur5Paper => ur5_dyn_generated::paper::VELOCITY_LIMIT,
            RobotName::Ur5Geared => ur5_dyn_generated::geared::VELOCITY_LIMIT,
        }
    }
    /// Joint position limits [lo, hi] (rad), `None` for a continuous joint.
    pub fn position_limit(self) -> [Option<[f64; 2]>; DOF] {
        match self {
            RobotName::Ur5 => ur5_dyn_generated::ur5::POSITION_LIMIT,
            RobotName::Ur5Paper => ur5_dyn_generated::paper::POSITION_LIMIT,
            RobotName::Ur5Geared => ur5_dyn_generated::geared::POSITION_LIMIT,
        }
    }
    /// The generated model of this robot.
    pub fn generated(self) -> RigidBodyModel {
        match self {
            RobotName::Ur5 => RigidBodyModel::Ur5,
            RobotName::Ur5Paper => RigidBodyModel::Ur5Paper,
            RobotName::Ur5Geared => RigidBodyModel::Ur5Geared,
        }
    }

    /// The validated robot description compiled in.
    ///
    /// # Errors
    /// The validator's message (cannot happen for the compiled-in files, which were validated
    /// when the crate was built).
    pub fn robot(self) -> Result<Robot, String> {
        Robot::from_toml_str(self.robot_toml(), self.name()).map_err(|e| e.to_string())
    }

    /// The joint friction of the robot file, `None` if the file has none (the UR files), as
    /// the plant's default friction: `τ_f = F_v q̇ + F_c tanh(q̇/v_s)`.
    pub fn file_friction(self) -> Option<Friction> {
        let robot = self.robot().ok()?;
        let viscous: [f64; DOF] = std::array::from_fn(|i| robot.joints[i].viscous_friction);
        let coulomb: [f64; DOF] = std::array::from_fn(|i| robot.joints[i].coulomb_friction);
        (viscous.iter().chain(&coulomb).any(|v| *v != 0.0)).then_some(Friction {
            viscous,
            coulomb,
            smoothing_velocity: robot.coulomb_velocity_scale,
        })
    }

    /// The switching-gain basis of this robot's `tuned` presets (rad/s²): `1.25·d̄` along the
    /// study's reference (the `paper` quintic, 5 s) for the design bound τ̄/2 = (2.5, 2.5, 2.5,
    /// 0.25, 0.25, 0.25) N·m plus, per joint, the bound of the robot file's own friction along
    /// that reference, `F_c + F_v·max|q̇_d|` (the controllers' model has no friction, so on a
    /// geared arm it is part of the lumped uncertainty); rounded to 3 significant digits
    /// (docs/controllers.md §4, "Presets"). A property of the robot, never of the scenario.
    pub fn tuned_k1(self) -> [f64; DOF] {
        // a constant of the robot: computed once per process (campaigns validate thousands of
        // scenarios)
        static CACHE: [std::sync::OnceLock<[f64; DOF]>; RobotName::ALL.len()] =
            [const { std::sync::OnceLock::new() }; RobotName::ALL.len()];
        let index = RobotName::ALL.iter().position(|&r| r == self).unwrap_or(0);
        *CACHE[index].get_or_init(|| self.compute_tuned_k1())
    }

    fn compute_tuned_k1(self) -> [f64; DOF] {
        use crate::trajectory::{Quintic, Trajectory};
        let reference = Quintic::new(crate::config::PAPER_START, crate::config::PAPER_GOAL, 5.0);
        let samples: Vec<_> = (0..=500)
            .map(|k| reference.sample(k as f64 * 0.01))
            .collect();
        let mut tau_bar = crate::config::DEFAULT_TAU_BAR.map(|t| 0.5 * t);
        if let Some(f) = self.file_friction() {
            let bound = f.bound_along(&samples);
            for j in 0..DOF {
                tau_bar[j] += bound[j];
            }
        }
        let model = self.generated();
        match controllers::acceleration_bound(&model, samples.iter().map(|r| r.q), &tau_bar) {
            Ok(d_bar) => d_bar.map(|d| round_significant(1.25 * d, 3)),
            // The compiled-in models are positive definite along the reference (tested).
            Err(_) => controllers::TUNED_K1,
        }
    }

    /// The robot with the scenario's variations (link `i` mass × `mass_scale[i]`, inertia ×
    /// `inertia_scale[i]`; then the COM shifts and inertia axis/product perturbations of
    /// [`Robot::with_link_perturbation`]; then a point payload rigidly added to link 6; then the
    /// joints' armature replaced), or
    /// `None` when there are none. The varied robot satisfies the robot file bounds of
    /// [`codegen::robot`] (finite, mass ≤ 10⁶ kg, inertia entries ≤ 10⁶ kg·m², …).
    ///
    /// # Errors
    /// [`VariationError`] naming the scenario key whose value makes the robot invalid.
    pub fn varied_robot(
        self,
        mismatch: Option<&Mismatch>,
        payload: Option<&Payload>,
        armature: Option<&[f64; DOF]>,
    ) -> Result<Option<Robot>, VariationError> {
        self.varied_robot_in("plant", mismatch, payload, armature)
    }

    /// [`RobotName::varied_robot`] with the error keys under `section` (`plant` or `model`).
    ///
    /// # Errors
    /// [`VariationError`] naming `SECTION.KEY`.
    pub fn varied_robot_in(
        self,
        section: &str,
        mismatch: Option<&Mismatch>,
        payload: Option<&Payload>,
        armature: Option<&[f64; DOF]>,
    ) -> Result<Option<Robot>, VariationError> {
        if mismatch.is_none() && payload.is_none() && armature.is_none() {
            return Ok(None);
        }
        let mut robot =
            Robot::from_toml_str(self.robot_toml(), self.name()).map_err(|e| VariationError {
                key: "robot".into(),
                message: e.to_string(),
            })?;
        let key_of = |prefix: &str, e: &RobotError| match e {
            RobotError::Invalid { field, .. } => format!("{prefix}.{field}"),
            _ => prefix.to_string(),
        };
        if let Some(m) = mismatch {
            robot = robot
                .with_link_scaling(&m.mass_scale, &m.inertia_scale)
                .map_err(|e| VariationError {
                    key: key_of(&format!("{section}.mismatch"), &e),
                    message: e.to_string(),
                })?;
            if !m.is_scaling_only() {
                robot = robot
                    .with_link_perturbation(
                        &m.com_shift,
                        &m.inertia_axis_scale,
                        &m.inertia_rotation,
                    )
                    .map_err(|e| VariationError {
                        key: key_of(&format!("{section}.mismatch"), &e),
                        message: e.to_string(),
                    })?;
            }
        }
        if let Some(a) = armature {
            robot = robot.with_armature(a).map_err(|e| VariationError {
                key: format!("{section}.armature"),
                message: e.to_string(),
            })?;
        }
        if let Some(p) = payload {
            robot = robot
                .with_payload(p.mass, p.com)
                .map_err(|e| VariationError {
                    key: key_of(&format!("{section}.payload"), &e),
                    message: e.to_string(),
                })?;
        }
        Ok(Some(robot))
    }

    /// Number of base parameters B of the generated module.
    pub fn base_parameter_count(self) -> usize {
        self.base_parameter_names().len()
    }

    /// Name of the standard parameter each base parameter β_b starts from (`Ixx3`, `m2`, …).
    pub fn base_parameter_names(self) -> &'static [&'static str] {
        match self {
            RobotName::Ur5 => &ur5_dyn_generated::ur5::BASE_PARAMETER_NAMES,
            RobotName::Ur5Paper => &ur5_dyn_generated::paper::BASE_PARAMETER_NAMES,
            RobotName::Ur5Geared => &ur5_dyn_generated::geared::BASE_PARAMETER_NAMES,
        }
    }

    /// β of the robot file's own parameters.
    pub fn nominal_base_parameters(self) -> &'static [f64] {
        match self {
            RobotName::Ur5 => &ur5_dyn_generated::ur5::NOMINAL_BASE_PARAMETERS,
            RobotName::Ur5Paper => &ur5_dyn_generated::paper::NOMINAL_BASE_PARAMETERS,
            RobotName::Ur5Geared => &ur5_dyn_generated::geared::NOMINAL_BASE_PARAMETERS,
        }
    }

    /// The grouping β_b = π_i + Σ k·π_d as text, one base parameter per line.
    pub fn base_parameter_grouping(self) -> &'static str {
        match self {
            RobotName::Ur5 => ur5_dyn_generated::ur5::BASE_PARAMETER_GROUPING,
            RobotName::Ur5Paper => ur5_dyn_generated::paper::BASE_PARAMETER_GROUPING,
            RobotName::Ur5Geared => ur5_dyn_generated::geared::BASE_PARAMETER_GROUPING,
        }
    }

    /// β(π) for standard parameters π of this robot's layout, `None` if `pi` has the wrong
    /// length.
    pub fn base_parameters_of(self, pi: &[f64]) -> Option<Vec<f64>> {
        use ur5_dyn_generated::{geared, paper, ur5};
        Some(match self {
            RobotName::Ur5 => ur5::base_parameters(pi.try_into().ok()?).to_vec(),
            RobotName::Ur5Paper => paper::base_parameters(pi.try_into().ok()?).to_vec(),
            RobotName::Ur5Geared => geared::base_parameters(pi.try_into().ok()?).to_vec(),
        })
    }

    /// The generated base regressor Y_b(q, q̇, q̈) (N·m per unit parameter, 6 × B) written
    /// row-major into `out[..6·B]`: τ + τ_friction = Y_b·β.
    ///
    /// # Panics
    /// If `out` is shorter than 6·B (a programming error, not user input).
    pub fn base_regressor_into(
        self,
        q: &[f64; DOF],
        qd: &[f64; DOF],
        qdd: &[f64; DOF],
        out: &mut [f64],
    ) {
        use ur5_dyn_generated::{geared, paper, ur5};
        fn copy<const B: usize>(rows: [[f64; B]; DOF], out: &mut [f64]) {
            for (i, row) in rows.iter().enumerate() {
                out[i * B..(i + 1) * B].copy_from_slice(row);
            }
        }
        match self {
            RobotName::Ur5 => copy(ur5::base_regressor(q, qd, qdd), out),
            RobotName::Ur5Paper => copy(paper::base_regressor(q, qd, qdd), out),
            RobotName::Ur5Geared => copy(geared::base_regressor(q, qd, qdd), out),
        }
    }

    /// The parametric generated code at the base parameters of `robot` (which must have this
    /// robot's kinematics), or `None` when its standard parameters do not fit this module's
    /// (drive terms on a robot file without any).
    pub fn parametric(self, robot: &Robot) -> Option<RigidBodyModel> {
        use ur5_dyn_generated::{geared, paper, ur5};
        let pi = codegen::regressor::standard_parameters(&codegen::Model::new(robot));
        Some(match self {
            RobotName::Ur5 => RigidBodyModel::Ur5Parametric(Arc::new(ur5::base_parameters(
                pi.as_slice().try_into().ok()?,
            ))),
            RobotName::Ur5Paper => RigidBodyModel::Ur5PaperParametric(Arc::new(
                paper::base_parameters(pi.as_slice().try_into().ok()?),
            )),
            RobotName::Ur5Geared => RigidBodyModel::Ur5GearedParametric(Arc::new(
                geared::base_parameters(pi.as_slice().try_into().ok()?),
            )),
        })
    }

    /// The plant model with the scenario's variations: the generated code if there are none,
    /// else the parametric generated code at the varied robot's base parameters (β computed
    /// once here), else (drive terms the file has no place for) the numeric model of
    /// [`RobotName::varied_robot`].
    ///
    /// # Errors
    /// [`VariationError`] when the varied robot is not physical.
    pub fn plant_model(
        self,
        mismatch: Option<&Mismatch>,
        payload: Option<&Payload>,
        armature: Option<&[f64; DOF]>,
    ) -> Result<RigidBodyModel, VariationError> {
        self.plant_model_in("plant", mismatch, payload, armature)
    }

    /// [`RobotName::plant_model`] for the scenario section `section` (`plant`, or `model` for
    /// the controllers' belief), which names the keys in errors.
    ///
    /// # Errors
    /// [`VariationError`] when the varied robot is not physical.
    pub fn plant_model_in(
        self,
        section: &str,
        mismatch: Option<&Mismatch>,
        payload: Option<&Payload>,
        armature: Option<&[f64; DOF]>,
    ) -> Result<RigidBodyModel, VariationError> {
        Ok(
            match self.varied_robot_in(section, mismatch, payload, armature)? {
                None => self.generated(),
                Some(robot) => self.parametric(&robot).unwrap_or_else(|| {
                    RigidBodyModel::Numeric(Arc::new(NumericModel::new(&robot)))
                }),
            },
        )
    }
}

/// A plant variation (`plant.mismatch`, `plant.payload`) that gives an invalid robot.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct VariationError {
    /// The scenario key to blame, e.g. `plant.mismatch.mass-scale` or `plant.payload.mass`.
    pub key: String,
    /// The robot validator's message (names the link, the value and the bound).
    pub message: String,
}

/// `x` rounded to `digits` significant digits.
fn round_significant(x: f64, digits: i32) -> f64 {
    if x == 0.0 || !x.is_finite() {
        return x;
    }
    let scale = 10f64.powi(digits - 1 - x.abs().log10().floor() as i32);
    (x * scale).round() / scale
}

/// Calls `$f` of the fixed-parameter module, `$fp` (β first) of the parametric one, or the
/// numeric model's `$f`.
macro_rules! dispatch {
    ($self:ident, $f:ident / $fp:ident ( $($a:expr),* )) => {
        match $self {
            RigidBodyModel::Ur5 => ur5_dyn_generated::ur5::$f($($a),*),
            RigidBodyModel::Ur5Paper => ur5_dyn_generated::paper::$f($($a),*),
            RigidBodyModel::Ur5Geared => ur5_dyn_generated::geared::$f($($a),*),
            RigidBodyModel::Ur5Parametric(b) => ur5_dyn_generated::ur5::$fp(b, $($a),*),
            RigidBodyModel::Ur5PaperParametric(b) => ur5_dyn_generated::paper::$fp(b, $($a),*),
            RigidBodyModel::Ur5GearedParametric(b) => ur5_dyn_generated::geared::$fp(b, $($a),*),
            RigidBodyModel::Numeric(m) => m.$f($($a),*),
        }
    };
}

impl RigidBodyModel {
    /// q̈ = M(q)⁻¹(τ − C(q,q̇)q̇ − g(q)) (rad/s²).
    #[inline]
    pub fn forward_dynamics(
        &self,
        q: &[f64; DOF],
        qd: &[f64; DOF],
        tau: &[f64; DOF],
    ) -> [f64; DOF] {
        dispatch!(self, forward_dynamics / forward_dynamics_p(q, qd, tau))
    }
    /// τ = M(q)q̈ + C(q,q̇)q̇ + g(q) (N·m).
    #[inline]
    pub fn inverse_dynamics(
        &self,
        q: &[f64; DOF],
        qd: &[f64; DOF],
        qdd: &[f64; DOF],
    ) -> [f64; DOF] {
        dispatch!(self, inverse_dynamics / inverse_dynamics_p(q, qd, qdd))
    }
    /// (M(q), h(q,q̇) = C(q,q̇)q̇ + g(q)) (kg·m², N·m).
    #[inline]
    pub fn mass_matrix_and_bias(
        &self,
        q: &[f64; DOF],
        qd: &[f64; DOF],
    ) -> ([[f64; DOF]; DOF], [f64; DOF]) {
        dispatch!(self, mass_matrix_and_bias / mass_matrix_and_bias_p(q, qd))
    }
    /// M(q) (kg·m²).
    #[inline]
    pub fn mass_matrix(&self, q: &[f64; DOF]) -> [[f64; DOF]; DOF] {
        dispatch!(self, mass_matrix / mass_matrix_p(q))
    }
    /// h(q, q̇) = C(q,q̇)q̇ + g(q) (N·m).
    #[inline]
    pub fn bias(&self, q: &[f64; DOF], qd: &[f64; DOF]) -> [f64; DOF] {
        dispatch!(self, bias / bias_p(q, qd))
    }
    /// g(q) (N·m) = h(q, 0).
    #[inline]
    pub fn gravity(&self, q: &[f64; DOF]) -> [f64; DOF] {
        match self {
            RigidBodyModel::Ur5 => ur5_dyn_generated::ur5::gravity(q),
            RigidBodyModel::Ur5Paper => ur5_dyn_generated::paper::gravity(q),
            RigidBodyModel::Ur5Geared => ur5_dyn_generated::geared::gravity(q),
            RigidBodyModel::Numeric(m) => m.gravity(q),
            parametric => parametric.bias(q, &[0.0; DOF]),
        }
    }
    /// C(q,q̇)q̇ (N·m) = h(q, q̇) − g(q) for the parametric code.
    #[inline]
    pub fn coriolis(&self, q: &[f64; DOF], qd: &[f64; DOF]) -> [f64; DOF] {
        match self {
            RigidBodyModel::Ur5 => ur5_dyn_generated::ur5::coriolis(q, qd),
            RigidBodyModel::Ur5Paper => ur5_dyn_generated::paper::coriolis(q, qd),
            RigidBodyModel::Ur5Geared => ur5_dyn_generated::geared::coriolis(q, qd),
            RigidBodyModel::Numeric(m) => m.coriolis(q, qd),
            parametric => {
                let h = parametric.bias(q, qd);
                let g = parametric.gravity(q);
                std::array::from_fn(|i| h[i] - g[i])
            }
        }
    }
    /// Flange rotation (base frame) and position (m): kinematics only, so the parametric
    /// variants use their module's fixed function.
    #[inline]
    pub fn forward_kinematics(&self, q: &[f64; DOF]) -> Pose {
        match self {
            RigidBodyModel::Ur5 | RigidBodyModel::Ur5Parametric(_) => {
                ur5_dyn_generated::ur5::forward_kinematics(q)
            }
            RigidBodyModel::Ur5Paper | RigidBodyModel::Ur5PaperParametric(_) => {
                ur5_dyn_generated::paper::forward_kinematics(q)
            }
            RigidBodyModel::Ur5Geared | RigidBodyModel::Ur5GearedParametric(_) => {
                ur5_dyn_generated::geared::forward_kinematics(q)
            }
            RigidBodyModel::Numeric(m) => m.forward_kinematics(q),
        }
    }
}

impl Dynamics for RigidBodyModel {
    #[inline]
    fn mass_matrix_and_bias(
        &self,
        q: &[f64; DOF],
        qd: &[f64; DOF],
    ) -> ([[f64; DOF]; DOF], [f64; DOF]) {
        RigidBodyModel::mass_matrix_and_bias(self, q, qd)
    }
}
