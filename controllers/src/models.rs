//! [`Dynamics`] for the generated UR5 models and for a numeric, possibly perturbed, model.
//!
//! The generated models (`ur5_dyn_generated::Ur5`, `Ur5Paper`) are the fast path: one fused,
//! branch-free `mass_matrix_and_bias`. [`PerturbedModel`] evaluates any validated
//! `codegen::Robot` with the numeric recursive reference (exact, ~5–10× slower), for a
//! controller whose belief differs from the plant (scaled links, payload, another file).

use codegen::{NumericModel, Robot, RobotError};
use ur5_dyn_generated::{Ur5, Ur5Geared, Ur5Paper};

use crate::{DOF, Dynamics};

/// `Dynamics` for a generated model marker: its fused, branch-free `mass_matrix_and_bias`.
macro_rules! generated_dynamics {
    ($marker:ty, $module:ident, $file:literal) => {
        impl Dynamics for $marker {
            #[doc = concat!("Generated `", stringify!($module), "::mass_matrix_and_bias` (", $file, ").")]
            #[inline]
            fn mass_matrix_and_bias(
                &self,
                q: &[f64; DOF],
                qd: &[f64; DOF],
            ) -> ([[f64; DOF]; DOF], [f64; DOF]) {
                ur5_dyn_generated::$module::mass_matrix_and_bias(q, qd)
            }
        }
    };
}

generated_dynamics!(Ur5, ur5, "robots/ur5.toml");
generated_dynamics!(Ur5Paper, paper, "robots/ur5-paper.toml");
generated_dynamics!(Ur5Geared, geared, "robots/ur5-geared.toml");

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

    /// The nominal UR5 (robots/ur5.toml, embedded in the generated crate) evaluated numerically.
    pub fn ur5() -> Result<Self, RobotError> {
        Ok(Self::new(Self::ur5_robot()?))
    }

    /// UR5 with link i's mass × `mass_scale[i]` and inertia about its COM × `inertia_scale[i]`
    /// (COM unchanged), e.g. docs/controllers.md's U1 mismatch (1.2, 0.8, 1.2, 0.8, 1.2, 0.8).
    pub fn ur5_scaled(
        mass_scale: &[f64; DOF],
        inertia_scale: &[f64; DOF],
    ) -> Result<Self, RobotError> {
        Ok(Self::new(
            Self::ur5_robot()?.with_link_scaling(mass_scale, inertia_scale)?,
        ))
    }

    /// UR5 with a point mass `mass` (kg) fixed at `com_in_flange` (m, flange frame).
    pub fn ur5_with_payload(mass: f64, com_in_flange: [f64; 3]) -> Result<Self, RobotError> {
        Ok(Self::new(
            Self::ur5_robot()?.with_payload(mass, com_in_flange)?,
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

    fn ur5_robot() -> Result<Robot, RobotError> {
        Robot::from_toml_str(ur5_dyn_generated::ur5::ROBOT_TOML, "ur5.toml")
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
}
