//! The numeric reference: the generic algorithms instantiated with `f64` on fixed-size arrays.
//!
//! This is the honest recursive baseline the generated code is compared against: recursive
//! Newton–Euler for τ, h, g; a composite-rigid-body pass for M; a tip-first UDUᵀ factorisation for forward dynamics;
//! constant transforms precomputed in [`Model`]; no allocation.

use crate::crba;
use crate::kinematics;
use crate::model::Model;
use crate::rnea::{self, JointTrig};
use crate::robot::{DOF, Robot};
use crate::solve::solve_spd;

/// A robot's dynamics evaluated numerically (SI units, joint coordinates, base frame for poses).
#[derive(Clone, Debug, PartialEq)]
pub struct NumericModel {
    model: Model,
}

impl NumericModel {
    /// Precomputes the constants of `robot`.
    pub fn new(robot: &Robot) -> NumericModel {
        NumericModel {
            model: Model::new(robot),
        }
    }

    /// The precomputed constants.
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// τ = M(q)q̈ + C(q,q̇)q̇ + g(q) (N·m).
    pub fn inverse_dynamics(
        &self,
        q: &[f64; DOF],
        qd: &[f64; DOF],
        qdd: &[f64; DOF],
    ) -> [f64; DOF] {
        rnea::inverse_dynamics(&self.model, (), &JointTrig::of(q), qd, qdd, true)
    }

    /// g(q) (N·m).
    pub fn gravity(&self, q: &[f64; DOF]) -> [f64; DOF] {
        rnea::inverse_dynamics(
            &self.model,
            (),
            &JointTrig::of(q),
            &[0.0; DOF],
            &[0.0; DOF],
            true,
        )
    }

    /// C(q,q̇)q̇ (N·m).
    pub fn coriolis(&self, q: &[f64; DOF], qd: &[f64; DOF]) -> [f64; DOF] {
        rnea::inverse_dynamics(&self.model, (), &JointTrig::of(q), qd, &[0.0; DOF], false)
    }

    /// h = C(q,q̇)q̇ + g(q) (N·m).
    pub fn bias(&self, q: &[f64; DOF], qd: &[f64; DOF]) -> [f64; DOF] {
        rnea::inverse_dynamics(&self.model, (), &JointTrig::of(q), qd, &[0.0; DOF], true)
    }

    /// M(q) (kg·m²) by the composite-rigid-body algorithm.
    pub fn mass_matrix(&self, q: &[f64; DOF]) -> [[f64; DOF]; DOF] {
        crba::mass_matrix(&self.model, (), &JointTrig::of(q))
    }

    /// (M(q), h(q, q̇)) sharing one sin/cos evaluation.
    pub fn mass_matrix_and_bias(
        &self,
        q: &[f64; DOF],
        qd: &[f64; DOF],
    ) -> ([[f64; DOF]; DOF], [f64; DOF]) {
        let trig = JointTrig::of(q);
        (
            crba::mass_matrix(&self.model, (), &trig),
            rnea::inverse_dynamics(&self.model, (), &trig, qd, &[0.0; DOF], true),
        )
    }

    /// q̈ = M(q)⁻¹(τ − h(q, q̇)) (rad/s²).
    pub fn forward_dynamics(
        &self,
        q: &[f64; DOF],
        qd: &[f64; DOF],
        tau: &[f64; DOF],
    ) -> [f64; DOF] {
        let (m, h) = self.mass_matrix_and_bias(q, qd);
        let rhs: [f64; DOF] = std::array::from_fn(|i| tau[i] - h[i]);
        solve_spd((), &m, &rhs)
    }

    /// Flange orientation ^0R_6 and position ^0p_6 (m) in the base frame (for URDF robots the
    /// tip link's frame, see [`crate::kinematics::flange_pose`]).
    pub fn forward_kinematics(&self, q: &[f64; DOF]) -> ([[f64; 3]; 3], [f64; 3]) {
        kinematics::flange_pose(&self.model, (), &JointTrig::of(q))
    }

    /// Joint friction τ_f = F_v q̇ + F_c tanh(q̇/v_s) from the robot file (N·m).
    pub fn friction(&self, qd: &[f64; DOF]) -> [f64; DOF] {
        let m = &self.model;
        std::array::from_fn(|i| {
            m.viscous_friction[i] * qd[i]
                + m.coulomb_friction[i] * (qd[i] / m.coulomb_velocity_scale).tanh()
        })
    }
}
