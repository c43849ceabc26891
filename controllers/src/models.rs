//! [`Dynamics`] for the generated UR5 models and for a numeric, possibly perturbed, model.
//!
//! Every compiled-in robot (`ur5_dyn_generated::GeneratedRobot`) is the fast path: one fused,
//! branch-free `mass_matrix_and_bias`; `ur5_dyn_generated::BaseParameterSet` is the same code at
//! run-time base parameters. [`PerturbedModel`] evaluates any validated `codegen::Robot` with the
//! numeric recursive reference (exact, ~5–10× slower), for a controller whose belief differs
//! from the plant (scaled links, payload, another file).

use codegen::{NumericModel, Robot, RobotError};
use ur5_dyn_generated::{BaseParameterSet, GeneratedRobot};

use crate::{DOF, Dynamics};

/// `Dynamics` through a generated type's own fused `mass_matrix_and_bias` and `gravity`.
macro_rules! generated_dynamics {
    ($ty:ty, $what:literal) => {
        impl Dynamics for $ty {
            #[doc = concat!("The ", $what, " fused `mass_matrix_and_bias`.")]
            #[inline]
            fn mass_matrix_and_bias(
                &self,
                q: &[f64; DOF],
                qd: &[f64; DOF],
            ) -> ([[f64; DOF]; DOF], [f64; DOF]) {
                (*self).mass_matrix_and_bias(q, qd)
            }

            #[doc = concat!("The ", $what, " gravity torque.")]
            #[inline]
            fn gravity(&self, q: &[f64; DOF]) -> [f64; DOF] {
                (*self).gravity(q)
            }
        }
    };
}

generated_dynamics!(GeneratedRobot, "robot's generated");
generated_dynamics!(BaseParameterSet, "parametric generated code's (at these β)");

impl Dynamics for NumericModel {
    /// Numeric RNEA + CRBA of the robot the model was built from.
    #[inline]
    fn mass_matrix_and_bias(
        &self,
        q: &[f64; DOF],
        qd: &[f64; DOF],
    ) -> ([[f64; DOF]; DOF], [f64; DOF]) {
        NumericModel::mass_matrix_and_bias(self, q, qd)
    }

    #[inline]
    fn gravity(&self, q: &[f64; DOF]) -> [f64; DOF] {
        NumericModel::gravity(self, q)
    }
}

/// A controller's believed model evaluated numerically from a (modified) robot description.
#[derive(Clone, Debug)]
pub struct PerturbedModel {
    robot: Robot,
    model: NumericModel,
}

impl PerturbedModel {
    /// Model of an arbitrary validated robot description.
    pub fn new(robot: Robot) -> Self {
        let model = NumericModel::new(&robot);
        Self { robot, model }
    }

    /// A compiled-in robot's file (embedded in the generated crate) evaluated numerically.
    ///
    /// # Errors
    /// The validator's error (cannot happen: the compiled-in files were validated at build time).
    pub fn of(robot: GeneratedRobot) -> Result<Self, RobotError> {
        Ok(Self::new(Self::file_robot(robot)?))
    }

    /// `robot` with link i's mass × `mass_scale[i]` and inertia about its COM ×
    /// `inertia_scale[i]` (COM unchanged), e.g. docs/controllers.md's U1 mismatch
    /// (1.2, 0.8, 1.2, 0.8, 1.2, 0.8).
    ///
    /// # Errors
    /// [`RobotError::Invalid`] naming the link and scale that make the robot unphysical.
    pub fn scaled(
        robot: GeneratedRobot,
        mass_scale: &[f64; DOF],
        inertia_scale: &[f64; DOF],
    ) -> Result<Self, RobotError> {
        Ok(Self::new(
            Self::file_robot(robot)?.with_link_scaling(mass_scale, inertia_scale)?,
        ))
    }

    /// `robot` with a point mass `mass` (kg) fixed at `com_in_flange` (m, flange frame).
    ///
    /// # Errors
    /// [`RobotError::Invalid`] for a negative, non-finite or too large payload.
    pub fn with_payload(
        robot: GeneratedRobot,
        mass: f64,
        com_in_flange: [f64; 3],
    ) -> Result<Self, RobotError> {
        Ok(Self::new(
            Self::file_robot(robot)?.with_payload(mass, com_in_flange)?,
        ))
    }

    /// The robot description this model evaluates.
    pub fn robot(&self) -> &Robot {
        &self.robot
    }

    /// The numeric model (also usable as a plant: `forward_dynamics`, `inverse_dynamics`, …).
    pub fn numeric(&self) -> &NumericModel {
        &self.model
    }

    fn file_robot(robot: GeneratedRobot) -> Result<Robot, RobotError> {
        Robot::from_str_with_extension(robot.robot_file_text(), robot.file())
    }
}

impl Dynamics for PerturbedModel {
    #[inline]
    fn mass_matrix_and_bias(
        &self,
        q: &[f64; DOF],
        qd: &[f64; DOF],
    ) -> ([[f64; DOF]; DOF], [f64; DOF]) {
        self.model.mass_matrix_and_bias(q, qd)
    }

    #[inline]
    fn gravity(&self, q: &[f64; DOF]) -> [f64; DOF] {
        self.model.gravity(q)
    }
}
