//! The rigid-body models the simulator uses: the generated code of a compiled-in robot (fast, the
//! nominal plant and the controllers' belief), its parametric generated code at the base
//! parameters of a varied robot (payload, link scaling), or the numeric reference (a robot file
//! read at run time, or drive terms the generated code has no place for), behind one
//! `match`-dispatched type.
//!
//! Conventions as in `ur5_dyn_generated`: joint order base → flange, q in rad, q̇ in rad/s,
//! τ in N·m, standard DH frames, base z up. Equation of motion `M(q)q̈ + C(q,q̇)q̇ + g(q) = τ`.

use std::sync::Arc;

use codegen::{NumericModel, Robot, RobotError};
use controllers::{DOF, Dynamics};

use ur5_dyn_generated::{BaseParameterSet, GeneratedRobot};

use crate::config::{Friction, Mismatch, Payload};
use crate::robot::RobotName;

/// Flange pose: rotation (base frame) and position (m).
pub type Pose = ([[f64; 3]; 3], [f64; 3]);

/// A rigid-body model of the arm.
#[derive(Clone, Debug)]
pub enum RigidBodyModel {
    /// The generated code of a compiled-in robot file.
    Generated(GeneratedRobot),
    /// The parametric generated code of a compiled-in robot at base parameters β (a varied
    /// plant or belief; β computed once when the model is built).
    Parametric(Arc<BaseParameterSet>),
    /// Numeric recursive Newton–Euler / CRBA (≈5–10× slower): a robot file that is not compiled
    /// in, or a modified robot whose parameters the generated code has no place for (armature on
    /// a robot file without any).
    Numeric(Arc<NumericModel>),
}

impl RobotName {
    /// The generated model of this robot.
    ///
    /// The generated code for a compiled-in robot, the numeric model for a robot file read at
    /// run time.
    pub fn generated(self) -> RigidBodyModel {
        match self {
            RobotName::Generated(r) => RigidBodyModel::Generated(r),
            RobotName::File(f) => RigidBodyModel::Numeric(Arc::new(NumericModel::new(&f.robot))),
        }
    }

    /// The validated robot description.
    ///
    /// # Errors
    /// The validator's message (cannot happen: compiled-in files were validated when the crate
    /// was built, and files read at run time when they were read).
    pub fn robot(self) -> Result<Robot, String> {
        match self {
            RobotName::Generated(r) => {
                Robot::from_str_with_extension(r.robot_file_text(), r.file())
                    .map_err(|e| e.to_string())
            }
            RobotName::File(f) => Ok(f.robot.clone()),
        }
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
        static CACHE: [std::sync::OnceLock<[f64; DOF]>; GeneratedRobot::ALL.len()] =
            [const { std::sync::OnceLock::new() }; GeneratedRobot::ALL.len()];
        match self {
            RobotName::Generated(r) => {
                let index = GeneratedRobot::ALL
                    .iter()
                    .position(|&a| a == r)
                    .unwrap_or(0);
                *CACHE[index].get_or_init(|| self.compute_tuned_k1())
            }
            RobotName::File(f) => *f.tuned_k1.get_or_init(|| self.compute_tuned_k1()),
        }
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
        let mut robot = self.robot().map_err(|message| VariationError {
            key: "robot".into(),
            message,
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

    /// The parametric generated code at the base parameters of `robot` (which must have this
    /// robot's kinematics), or `None` when this robot is not compiled in or the standard
    /// parameters of `robot` do not fit its module's (drive terms on a robot file without any).
    pub fn parametric(self, robot: &Robot) -> Option<RigidBodyModel> {
        let generated = self.generated_robot()?;
        let pi = codegen::regressor::standard_parameters(&codegen::Model::new(robot));
        let beta = generated.base_parameters(&pi).ok()?;
        Some(RigidBodyModel::Parametric(Arc::new(beta)))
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
        let varied = self.varied_robot_in(section, mismatch, payload, armature)?;
        Ok(self.model_of(varied.as_ref()))
    }

    /// The model of this robot varied into `varied` (from [`RobotName::varied_robot_in`]):
    /// the generated code if `None`, else the parametric generated code at its base parameters,
    /// else (drive terms the file has no place for) its numeric model.
    pub fn model_of(self, varied: Option<&Robot>) -> RigidBodyModel {
        match varied {
            None => self.generated(),
            Some(robot) => self
                .parametric(robot)
                .unwrap_or_else(|| RigidBodyModel::Numeric(Arc::new(NumericModel::new(robot)))),
        }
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

/// Calls `$f` of the generated robot, of the parametric β set, or of the numeric model.
macro_rules! dispatch {
    ($self:ident, $f:ident ( $($a:expr),* )) => {
        match $self {
            RigidBodyModel::Generated(r) => r.$f($($a),*),
            RigidBodyModel::Parametric(b) => b.$f($($a),*),
            RigidBodyModel::Numeric(m) => m.$f($($a),*),
        }
    };
}

impl RigidBodyModel {
    /// Whether `other` is the same generated code at the same parameters (every function then
    /// returns the same bits); numeric models are never the same as anything.
    pub fn is_same_model(&self, other: &RigidBodyModel) -> bool {
        match (self, other) {
            (RigidBodyModel::Generated(x), RigidBodyModel::Generated(y)) => x == y,
            (RigidBodyModel::Parametric(x), RigidBodyModel::Parametric(y)) => x == y,
            _ => false,
        }
    }

    /// q̈ = M(q)⁻¹(τ − C(q,q̇)q̇ − g(q)) (rad/s²).
    #[inline]
    pub fn forward_dynamics(
        &self,
        q: &[f64; DOF],
        qd: &[f64; DOF],
        tau: &[f64; DOF],
    ) -> [f64; DOF] {
        dispatch!(self, forward_dynamics(q, qd, tau))
    }
    /// q̈ = M⁻¹(τ − h) (rad/s²) for this model's own M(q) and h(q, q̇) (kg·m², N·m) at some
    /// state, as [`RigidBodyModel::mass_matrix_and_bias`] returned them: the generated code's
    /// solve with M's structural entries folded in, else the full tip-first solve (the same bits
    /// either way). `m` must be that evaluation: for the fixed generated code the entries its
    /// structure fixes (M₆₆, M₅₅, M₅₆ on the UR5) are the code's, not read from `m`.
    #[inline]
    pub fn accelerations(
        &self,
        m: &[[f64; DOF]; DOF],
        tau: &[f64; DOF],
        h: &[f64; DOF],
    ) -> [f64; DOF] {
        match self {
            RigidBodyModel::Generated(r) => {
                r.solve_mass_matrix(m, &std::array::from_fn(|i| tau[i] - h[i]))
            }
            _ => crate::mass_solve::accelerations(m, tau, h),
        }
    }

    /// τ = M(q)q̈ + C(q,q̇)q̇ + g(q) (N·m).
    #[inline]
    pub fn inverse_dynamics(
        &self,
        q: &[f64; DOF],
        qd: &[f64; DOF],
        qdd: &[f64; DOF],
    ) -> [f64; DOF] {
        dispatch!(self, inverse_dynamics(q, qd, qdd))
    }
    /// (M(q), h(q,q̇) = C(q,q̇)q̇ + g(q)) (kg·m², N·m).
    #[inline]
    pub fn mass_matrix_and_bias(
        &self,
        q: &[f64; DOF],
        qd: &[f64; DOF],
    ) -> ([[f64; DOF]; DOF], [f64; DOF]) {
        dispatch!(self, mass_matrix_and_bias(q, qd))
    }
    /// M(q) (kg·m²).
    #[inline]
    pub fn mass_matrix(&self, q: &[f64; DOF]) -> [[f64; DOF]; DOF] {
        dispatch!(self, mass_matrix(q))
    }
    /// h(q, q̇) = C(q,q̇)q̇ + g(q) (N·m).
    #[inline]
    pub fn bias(&self, q: &[f64; DOF], qd: &[f64; DOF]) -> [f64; DOF] {
        dispatch!(self, bias(q, qd))
    }
    /// g(q) (N·m) = h(q, 0).
    #[inline]
    pub fn gravity(&self, q: &[f64; DOF]) -> [f64; DOF] {
        dispatch!(self, gravity(q))
    }
    /// C(q,q̇)q̇ (N·m) (h(q, q̇) − g(q) for the parametric code).
    #[inline]
    pub fn coriolis(&self, q: &[f64; DOF], qd: &[f64; DOF]) -> [f64; DOF] {
        dispatch!(self, coriolis(q, qd))
    }
    /// Flange rotation (base frame) and position (m).
    #[inline]
    pub fn forward_kinematics(&self, q: &[f64; DOF]) -> Pose {
        dispatch!(self, forward_kinematics(q))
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

    #[inline]
    fn gravity(&self, q: &[f64; DOF]) -> [f64; DOF] {
        RigidBodyModel::gravity(self, q)
    }
}
