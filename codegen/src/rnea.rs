//! Recursive Newton–Euler inverse dynamics, written once for any [`Scalar`].
//!
//! τ = M(q)q̈ + C(q,q̇)q̇ + g(q) (+ armature·q̈). Velocities and accelerations are propagated from
//! the base outwards in link frames, then link wrenches are accumulated inwards (Luh, Walker and
//! Paul 1980, in the frame conventions of [`crate::model`]). Per link the force and the moment
//! about the frame origin are
//! `F = m·a_O + ω̇ × h + ω × (ω × h)` and `n_O = I_O ω̇ + ω × (I_O ω) + h × a_O`,
//! with `h = m·c` the first moment and `I_O` the inertia about the origin. Gravity enters as a
//! base acceleration −g.

use crate::inertials::Inertials;
use crate::model::Model;
use crate::robot::DOF;
use crate::scalar::{Mat3, Scalar, Vec3, add3, cross, dot, lift3, mat_t_vec, mat_vec, scale3};

/// Sine and cosine of each joint coordinate q_i (not of q_i + offset_i).
#[derive(Clone, Copy, Debug)]
pub struct JointTrig<T> {
    /// sin q_i.
    pub sin: [T; DOF],
    /// cos q_i.
    pub cos: [T; DOF],
}

impl JointTrig<f64> {
    /// Evaluates sin and cos of every joint with the standard library.
    pub fn of(q: &[f64; DOF]) -> JointTrig<f64> {
        let mut sin = [0.0; DOF];
        let mut cos = [0.0; DOF];
        for i in 0..DOF {
            (sin[i], cos[i]) = q[i].sin_cos();
        }
        JointTrig { sin, cos }
    }
}

/// Orientation ^{i−1}R_i and origin position (frame i−1 coordinates, m) of every link frame.
pub fn link_transforms<T: Scalar>(
    model: &Model,
    ctx: T::Context,
    trig: &JointTrig<T>,
) -> ([Mat3<T>; DOF], [Vec3<T>; DOF]) {
    let rot: [Mat3<T>; DOF] = std::array::from_fn(|i| {
        let (st, ct) = model.joint_angle(ctx, i, trig.sin[i], trig.cos[i]);
        model.rotation(ctx, i, st, ct)
    });
    let pos = std::array::from_fn(|i| model.origin_in_parent(ctx, i, &rot[i]));
    (rot, pos)
}

/// Joint torques τ (N·m) for joint rates `qd` (rad/s) and accelerations `qdd` (rad/s²).
/// With `with_gravity = false` the base is not accelerated (gravity-free dynamics).
pub fn inverse_dynamics<T: Scalar>(
    model: &Model,
    ctx: T::Context,
    trig: &JointTrig<T>,
    qd: &[T; DOF],
    qdd: &[T; DOF],
    with_gravity: bool,
) -> [T; DOF] {
    let inertials = Inertials::of(model, ctx);
    inverse_dynamics_with(
        model,
        &inertials,
        ctx,
        trig,
        qd,
        qdd,
        with_gravity,
        MomentForms::default(),
    )
}

/// How Newton–Euler writes a link's rotational moment I_O·ω̇ + ω × (I_O·ω): one value, two
/// sequences of operations. Which is shorter depends on the link's numbers and on the function
/// (the generator chooses per link and function, see `terms`); the numeric reference uses the
/// default.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum MomentForm {
    /// [`rotational_moment`]: through the U = [ω̇]× + [ω]×[ω]× the link forms anyway.
    #[default]
    ThroughU,
    /// I_O·ω̇ + ω × (I_O·ω) as written.
    Separate,
}

/// The [`MomentForm`] of each link (index i for link i + 1).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct MomentForms(pub [MomentForm; DOF]);

/// [`inverse_dynamics`] with the inertial parameters given as scalars (the kinematics and
/// gravity from `model`; the parametric form) and each link's moment written in its `forms`.
#[allow(clippy::too_many_arguments)]
pub fn inverse_dynamics_with<T: Scalar>(
    model: &Model,
    inertials: &Inertials<T>,
    ctx: T::Context,
    trig: &JointTrig<T>,
    qd: &[T; DOF],
    qdd: &[T; DOF],
    with_gravity: bool,
    forms: MomentForms,
) -> [T; DOF] {
    let zero = T::constant(ctx, 0.0);
    let (rot, _) = link_transforms(model, ctx, trig);
    let mut w: Vec3<T> = [zero; 3];
    let mut wd: Vec3<T> = [zero; 3];
    let g = model.gravity;
    let mut acc: Vec3<T> = if with_gravity {
        lift3(ctx, [-g[0], -g[1], -g[2]])
    } else {
        [zero; 3]
    };
    let mut force: [Vec3<T>; DOF] = [[zero; 3]; DOF];
    let mut moment: [Vec3<T>; DOF] = [[zero; 3]; DOF];
    for i in 0..DOF {
        let r = &rot[i];
        let u = lift3(ctx, model.axis[i]);
        // acceleration of the joint-axis point, a point of link i−1
        let x = lift3(ctx, model.axis_point_parent[i]);
        let acc_axis_parent = add3(acc, add3(cross(wd, x), cross(w, cross(w, x))));
        let acc_axis = mat_t_vec(r, acc_axis_parent);
        let w_parent = mat_t_vec(r, w);
        let wd_parent = mat_t_vec(r, wd);
        let w_rel = scale3(qd[i], u);
        w = add3(w_parent, w_rel);
        wd = add3(add3(wd_parent, scale3(qdd[i], u)), cross(w_parent, w_rel));
        let rho = lift3(ctx, model.axis_to_origin[i]);
        // U·v = ω̇ × v + ω × (ω × v), U formed once per link and shared by ρ and h
        let u_mat = angular_acceleration_operator(w, wd);
        acc = add3(acc_axis, mat_vec(&u_mat, rho));
        let m = inertials.mass[i];
        let h = inertials.first_moment[i];
        let inertia = inertials.inertia_origin[i];
        force[i] = add3(scale3(m, acc), mat_vec(&u_mat, h));
        let rotational = match forms.0[i] {
            MomentForm::ThroughU => rotational_moment(&u_mat, &inertia, wd),
            MomentForm::Separate => add3(mat_vec(&inertia, wd), cross(w, mat_vec(&inertia, w))),
        };
        moment[i] = add3(rotational, cross(h, acc));
    }
    let mut tau = [zero; DOF];
    let mut f: Vec3<T> = [zero; 3];
    let mut n: Vec3<T> = [zero; 3];
    for i in (0..DOF).rev() {
        if i + 1 < DOF {
            // n is already the moment about the axis point of joint i+1 (see below)
            let f_child = mat_vec(&rot[i + 1], f);
            let x = lift3(ctx, model.axis_point_parent[i + 1]);
            n = add3(mat_vec(&rot[i + 1], n), cross(x, f_child));
            f = f_child;
        }
        f = add3(f, force[i]);
        n = add3(n, moment[i]);
        // moment about the joint-axis point: n + ρ × f (ρ constant in frame i)
        let rho = lift3(ctx, model.axis_to_origin[i]);
        n = add3(n, cross(rho, f));
        let u = lift3(ctx, model.axis[i]);
        tau[i] = dot(u, n) + inertials.armature[i] * qdd[i];
    }
    tau
}

/// U = [ω̇]× + [ω]×[ω]×, so that U·v = ω̇ × v + ω × (ω × v) for any v; [ω]×[ω]× = ωωᵀ − |ω|²·1.
pub fn angular_acceleration_operator<T: Scalar>(w: Vec3<T>, wd: Vec3<T>) -> Mat3<T> {
    let [x, y, z] = w;
    let (xx, yy, zz) = (x * x, y * y, z * z);
    let (xy, xz, yz) = (x * y, x * z, y * z);
    [
        [-(yy + zz), xy - wd[2], xz + wd[1]],
        [xy + wd[2], -(xx + zz), yz - wd[0]],
        [xz - wd[1], yz + wd[0], -(xx + yy)],
    ]
}

/// The rotational part of a link's moment about its origin, I_O·ω̇ + ω × (I_O·ω) (N·m, link
/// frame), written through U = [ω̇]× + [ω]×[ω]× of [`angular_acceleration_operator`], which the
/// link has formed already: summing r × (U·r) over the link's mass gives vex(U·J − J·Uᵀ) with
/// J = Σ m·r·rᵀ = ½·tr(I_O)·1 − I_O, that is
/// `tr(I_O)·ω̇ − [(U·I)₃₂ − (U·I)₂₃, (U·I)₁₃ − (U·I)₃₁, (U·I)₂₁ − (U·I)₁₂]`.
/// Only the six off-diagonal entries of U·I_O are formed, and U's entries are shared with the
/// link's ω̇ × ρ + ω × (ω × ρ) and ω̇ × h + ω × (ω × h); after grouping I_O,yy is zero (it is
/// carried by XXR = Ixx − Iyy), so this mostly costs fewer operations than I·ω̇ and ω × (I·ω)
/// apart (`robots/ur5.toml`: h 291 → 277, τ 336 → 326).
pub fn rotational_moment<T: Scalar>(u: &Mat3<T>, inertia: &Mat3<T>, wd: Vec3<T>) -> Vec3<T> {
    let ui = |k: usize, j: usize| {
        u[k][0] * inertia[0][j] + u[k][1] * inertia[1][j] + u[k][2] * inertia[2][j]
    };
    let trace = inertia[0][0] + inertia[1][1] + inertia[2][2];
    [
        trace * wd[0] - (ui(2, 1) - ui(1, 2)),
        trace * wd[1] - (ui(0, 2) - ui(2, 0)),
        trace * wd[2] - (ui(1, 0) - ui(0, 1)),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The two moment forms are one value: for random ω, ω̇ and symmetric inertias (not only
    /// physical ones: the identity is linear in I), agreement to 1e-13 of the terms' size.
    #[test]
    fn the_moment_through_u_equals_the_euler_moment() {
        let mut rng = crate::base_parameters::Unit(0x9e37_79b9_7f4a_7c15);
        let mut unit = || rng.next();
        for _ in 0..1000 {
            let w: Vec3<f64> = [3.0 * unit(), 3.0 * unit(), 3.0 * unit()];
            let wd: Vec3<f64> = [10.0 * unit(), 10.0 * unit(), 10.0 * unit()];
            let (a, b, c, d, e, f) = (unit(), unit(), unit(), unit(), unit(), unit());
            let inertia: Mat3<f64> = [[a, d, e], [d, b, f], [e, f, c]];
            let through_u = rotational_moment(&angular_acceleration_operator(w, wd), &inertia, wd);
            let euler = add3(mat_vec(&inertia, wd), cross(w, mat_vec(&inertia, w)));
            for k in 0..3 {
                assert!(
                    (through_u[k] - euler[k]).abs() <= 1e-13 * 100.0,
                    "{through_u:?} {euler:?}"
                );
            }
        }
    }
}
