//! Forward kinematics of the flange for any [`Scalar`]: frame 6, with the model's constant base
//! and flange transforms (identities for DH files, which then cost nothing) around the chain.

use crate::model::Model;
use crate::rnea::{JointTrig, link_transforms};
use crate::robot::DOF;
use crate::scalar::{Mat3, Scalar, Vec3, add3, lift3, lift33, mat_mul, mat_vec};

/// Orientation and position (m) of the flange frame in the base frame:
/// `base · ^0T_6(q) · flange` (for DH files ^0R_6 and ^0p_6).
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
    if !model.flange.is_identity() {
        let f = &model.flange;
        p = add3(p, mat_vec(&r, lift3(ctx, f.translation)));
        r = mat_mul(&r, &lift33(ctx, &f.rotation));
    }
    if !model.base.is_identity() {
        let b = lift33(ctx, &model.base.rotation);
        p = add3(lift3(ctx, model.base.translation), mat_vec(&b, p));
        r = mat_mul(&b, &r);
    }
    (r, p)
}
