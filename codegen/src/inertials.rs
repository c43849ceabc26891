//! The inertial parameters the dynamics algorithms read, as scalars of any [`Scalar`]: the
//! robot file's constants (fixed-parameter code and the numeric reference), or expressions of
//! runtime inputs (the parametric code, whose parameters are the base parameters β).

use crate::model::Model;
use crate::robot::DOF;
use crate::scalar::{Mat3, Scalar, Vec3, lift3, lift33};

/// Per link, in frame i: mass m (kg), first moment h = m·c (kg·m), inertia about the frame
/// origin I_O (kg·m², symmetric); per joint the armature I_a (kg·m², on M's diagonal).
#[derive(Clone, Copy, Debug)]
pub struct Inertials<T> {
    /// m_i.
    pub mass: [T; DOF],
    /// h_i.
    pub first_moment: [Vec3<T>; DOF],
    /// I_O,i.
    pub inertia_origin: [Mat3<T>; DOF],
    /// I_a,i.
    pub armature: [T; DOF],
}

impl<T: Scalar> Inertials<T> {
    /// The constants of `model`.
    pub fn of(model: &Model, ctx: T::Context) -> Inertials<T> {
        Inertials {
            mass: std::array::from_fn(|i| T::constant(ctx, model.mass[i])),
            first_moment: std::array::from_fn(|i| lift3(ctx, model.first_moment[i])),
            inertia_origin: std::array::from_fn(|i| lift33(ctx, &model.inertia_origin[i])),
            armature: std::array::from_fn(|i| T::constant(ctx, model.armature[i])),
        }
    }

    /// The inertials of a standard parameter vector given as scalars (`pi[k]`, in the order of
    /// [`crate::regressor`]: ten per link, then armature, viscous, Coulomb per joint if
    /// `pi` is that long; friction entries are ignored here).
    pub fn from_standard(ctx: T::Context, pi: &[T]) -> Inertials<T> {
        use crate::regressor::{JOINT_PARAMETERS, LINK_PARAMETERS};
        let zero = T::constant(ctx, 0.0);
        let links = DOF * LINK_PARAMETERS;
        Inertials {
            mass: std::array::from_fn(|i| pi[LINK_PARAMETERS * i]),
            first_moment: std::array::from_fn(|i| {
                let p = &pi[LINK_PARAMETERS * i..];
                [p[1], p[2], p[3]]
            }),
            inertia_origin: std::array::from_fn(|i| {
                let p = &pi[LINK_PARAMETERS * i..];
                [[p[4], p[5], p[6]], [p[5], p[7], p[8]], [p[6], p[8], p[9]]]
            }),
            armature: std::array::from_fn(|i| {
                pi.get(links + JOINT_PARAMETERS * i)
                    .copied()
                    .unwrap_or(zero)
            }),
        }
    }
}
