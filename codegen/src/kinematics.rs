//! Forward kinematics of the flange (frame 6) for any [`Scalar`].

use crate::model::Model;
use crate::rnea::{JointTrig, link_transforms};
use crate::robot::DOF;
use crate::scalar::{Mat3, Scalar, Vec3, add3, mat_mul, mat_vec};

/// Orientation ^0R_6 and position ^0p_6 (m) of the flange frame in the base frame.
pub fn flange_pose<T: Scalar>(
    model: &Model,
    ctx: T::Context,
    trig: &JointTrig<T>,
) -> (Mat3<T>, Vec3<T>) {
    let (rot, pos) = link_transforms(model, ctx, trig);
    let mut r = rot[0];
    let mut p = pos[0];
    for i in 1..DOF {
        p = add3(p, mat_vec(&r, pos[i]));
        r = mat_mul(&r, &rot[i]);
    }
    (r, p)
}
