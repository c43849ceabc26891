//! Composite-rigid-body algorithm for the joint-space mass matrix M(q), for any [`Scalar`].
//!
//! The inertia of the subtree rooted at link i (mass, first moment h, inertia about the origin
//! I_O, all in frame i) is accumulated from the flange inwards. A unit rate of joint i moves the
//! whole subtree rigidly with ω = u_i and origin velocity v_O = u_i × ρ_i; its momentum wrench
//! (L = m v_O + ω × h, H_O = h × v_O + I_O ω) is carried inwards, and its moment about each
//! joint axis j ≤ i is M_ji (Walker and Orin 1982). Armature is added to the diagonal.

use crate::inertials::Inertials;
use crate::model::Model;
use crate::rnea::{JointTrig, link_transforms};
use crate::robot::DOF;
use crate::scalar::{Mat3, Scalar, Vec3, add3, cross, dot, lift3, mat_mul, mat_vec, scale3};

/// Mass, first moment (kg·m) and inertia about the frame origin (kg·m²) of a rigid body.
#[derive(Clone, Copy)]
struct BodyInertia<T> {
    mass: T,
    first_moment: Vec3<T>,
    inertia: Mat3<T>,
}

/// Expresses `body` (given in a child frame at `p` with orientation `r` in the parent frame)
/// in the parent frame: h' = R h + m p, I' = R I Rᵀ + m(|p|²E − ppᵀ) + 2(p·Rh)E − p(Rh)ᵀ − (Rh)pᵀ.
fn to_parent<T: Scalar>(
    ctx: T::Context,
    body: &BodyInertia<T>,
    r: &Mat3<T>,
    p: Vec3<T>,
) -> BodyInertia<T> {
    let rh = mat_vec(r, body.first_moment);
    let first_moment = add3(rh, scale3(body.mass, p));
    let rt: Mat3<T> = std::array::from_fn(|i| std::array::from_fn(|j| r[j][i]));
    let rotated = mat_mul(&mat_mul(r, &body.inertia), &rt);
    let pp = dot(p, p);
    let ph = dot(p, rh);
    let two = T::constant(ctx, 2.0);
    let inertia = std::array::from_fn(|i| {
        std::array::from_fn(|j| {
            let mut v = rotated[i][j] - body.mass * p[i] * p[j] - p[i] * rh[j] - rh[i] * p[j];
            if i == j {
                v = v + body.mass * pp + two * ph;
            }
            v
        })
    });
    BodyInertia {
        mass: body.mass,
        first_moment,
        inertia,
    }
}

/// The joint-space mass matrix M(q) (kg·m², symmetric).
pub fn mass_matrix<T: Scalar>(
    model: &Model,
    ctx: T::Context,
    trig: &JointTrig<T>,
) -> [[T; DOF]; DOF] {
    mass_matrix_with(model, &Inertials::of(model, ctx), ctx, trig)
}

/// [`mass_matrix`] with the inertial parameters given as scalars: the parametric form.
pub fn mass_matrix_with<T: Scalar>(
    model: &Model,
    inertials: &Inertials<T>,
    ctx: T::Context,
    trig: &JointTrig<T>,
) -> [[T; DOF]; DOF] {
    let zero = T::constant(ctx, 0.0);
    let (rot, pos) = link_transforms(model, ctx, trig);
    let mut composite: [BodyInertia<T>; DOF] = std::array::from_fn(|i| BodyInertia {
        mass: inertials.mass[i],
        first_moment: inertials.first_moment[i],
        inertia: inertials.inertia_origin[i],
    });
    for i in (1..DOF).rev() {
        let child = to_parent(ctx, &composite[i], &rot[i], pos[i]);
        let parent = &mut composite[i - 1];
        parent.mass = parent.mass + child.mass;
        parent.first_moment = add3(parent.first_moment, child.first_moment);
        parent.inertia = std::array::from_fn(|r| {
            std::array::from_fn(|s| parent.inertia[r][s] + child.inertia[r][s])
        });
    }
    let mut m = [[zero; DOF]; DOF];
    for i in 0..DOF {
        let body = &composite[i];
        let u = lift3(ctx, model.axis[i]);
        let v = cross(u, lift3(ctx, model.axis_to_origin[i]));
        let mut f = add3(scale3(body.mass, v), cross(u, body.first_moment));
        let mut n = add3(cross(body.first_moment, v), mat_vec(&body.inertia, u));
        for j in (0..=i).rev() {
            if j < i {
                let fr = mat_vec(&rot[j + 1], f);
                n = add3(mat_vec(&rot[j + 1], n), cross(pos[j + 1], fr));
                f = fr;
            }
            let uj = lift3(ctx, model.axis[j]);
            let rho = lift3(ctx, model.axis_to_origin[j]);
            let value = dot(uj, add3(n, cross(rho, f)));
            m[j][i] = value;
            m[i][j] = value;
        }
        m[i][i] = m[i][i] + inertials.armature[i];
    }
    m
}
