//! Potential energy of the arm in gravity, for any [`Scalar`]: V(q) = −Σᵢ gᵀ(mᵢ ⁰pᵢ + ⁰Rᵢ hᵢ).
//!
//! ⁰Rᵢ and ⁰pᵢ are the orientation and origin of link frame i in frame 0 (from
//! [`crate::rnea::link_transforms`]), hᵢ = mᵢcᵢ the first moment of link i in its own frame and g
//! the gravitational acceleration in frame 0 (m/s²); when frame 0 is not the robot's base (a
//! URDF's first joint origin, `Model::base`), the constant −M·g_baseᵀp_base moves the reference
//! to the base origin. So V is in J and zero when every centre of mass lies in the plane through
//! the base origin normal to g, for DH and URDF descriptions of one arm alike. Its gradient is the
//! gravity torque, ∂V/∂q = g(q), and with the kinetic energy ½q̇ᵀM(q)q̇ it is the mechanical
//! energy a zero-torque, frictionless arm conserves.

use crate::model::Model;
use crate::rnea::{JointTrig, link_transforms};
use crate::robot::DOF;
use crate::scalar::{Scalar, Vec3, add3, dot, lift3, mat_mul, mat_vec, scale3};

/// V(q) (J) for the joint sines and cosines `trig`.
pub fn potential_energy<T: Scalar>(model: &Model, ctx: T::Context, trig: &JointTrig<T>) -> T {
    let (rot, pos) = link_transforms(model, ctx, trig);
    let g: Vec3<T> = lift3(ctx, model.gravity);
    let mut r = rot[0];
    let mut p = pos[0];
    let mut v = T::constant(ctx, 0.0);
    for i in 0..DOF {
        if i > 0 {
            p = add3(p, mat_vec(&r, pos[i]));
            r = mat_mul(&r, &rot[i]);
        }
        // m·⁰p + ⁰R·h: the link's first moment about the base origin, base frame
        let moment = add3(
            scale3(T::constant(ctx, model.mass[i]), p),
            mat_vec(&r, lift3(ctx, model.first_moment[i])),
        );
        v = v - dot(g, moment);
    }
    // frame 0 may sit away from the robot's base (a URDF's first joint origin C₁ = (R_b, p_b)):
    // measure V from the base origin, −M·g_baseᵀ p_b with g_base = R_b·g₀ and M the total mass
    let (rb, pb) = (&model.base.rotation, model.base.translation);
    let g0 = model.gravity;
    let g_base: [f64; 3] =
        std::array::from_fn(|r| rb[r][0] * g0[0] + rb[r][1] * g0[1] + rb[r][2] * g0[2]);
    let total_mass: f64 = model.mass.iter().sum();
    let offset = -total_mass * (g_base[0] * pb[0] + g_base[1] * pb[1] + g_base[2] * pb[2]);
    v + T::constant(ctx, offset)
}

/// V(q) (J) evaluated in f64.
pub fn potential_energy_at(model: &Model, q: &[f64; DOF]) -> f64 {
    potential_energy::<f64>(model, (), &JointTrig::of(q))
}
