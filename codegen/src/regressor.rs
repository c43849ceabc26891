//! Linearity of the dynamics in the inertial parameters: τ = Y(q, q̇, q̈)·π.
//!
//! π holds, per link i (frame i axes, about the frame origin), the ten standard parameters
//! `m, m·c_x, m·c_y, m·c_z, I_xx, I_xy, I_xz, I_yy, I_yz, I_zz` (kg, kg·m, kg·m²), then, when the
//! robot file has drive terms, per joint `I_a` (armature), `F_v` (viscous) and `F_c` (Coulomb)
//! friction. Newton–Euler is linear in (m, h, I_O) link by link, so column k of Y is the
//! inverse dynamics of the robot's kinematics with π = e_k (every other parameter zero); the
//! drive columns are q̈_i, q̇_i and tanh(q̇_i/v_s) on row i. The link columns are computed by
//! the same generic [`rnea::inverse_dynamics`] as everything else ([`link_regressor_columns`]),
//! so with `f64` they are the numeric regressor and with the symbolic scalar they trace a
//! generated one.

use crate::model::Model;
use crate::rnea::{self, JointTrig};
use crate::robot::DOF;
use crate::scalar::Scalar;

/// Standard parameters per link.
pub const LINK_PARAMETERS: usize = 10;
/// Drive parameters per joint (armature, viscous, Coulomb).
pub const JOINT_PARAMETERS: usize = 3;

/// Names of a link's ten parameters, in π order.
pub const LINK_PARAMETER_NAMES: [&str; LINK_PARAMETERS] = [
    "m", "mx", "my", "mz", "Ixx", "Ixy", "Ixz", "Iyy", "Iyz", "Izz",
];
/// Names of a joint's drive parameters, in π order.
pub const JOINT_PARAMETER_NAMES: [&str; JOINT_PARAMETERS] = ["Ia", "Fv", "Fc"];

/// Which parameters π has for a robot: the 60 link parameters, and the 18 drive parameters
/// when the robot file has any armature or friction.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ParameterLayout {
    /// Whether π includes the drive parameters.
    pub drive: bool,
}

impl ParameterLayout {
    /// The layout for `model`'s robot.
    pub fn of(model: &Model) -> ParameterLayout {
        let any = |v: &[f64; DOF]| v.iter().any(|&x| x != 0.0);
        ParameterLayout {
            drive: any(&model.armature)
                || any(&model.viscous_friction)
                || any(&model.coulomb_friction),
        }
    }

    /// Number of parameters P (60 or 78).
    pub fn len(&self) -> usize {
        DOF * LINK_PARAMETERS
            + if self.drive {
                DOF * JOINT_PARAMETERS
            } else {
                0
            }
    }

    /// Always false (there is at least one link).
    pub fn is_empty(&self) -> bool {
        false
    }

    /// Name of parameter k, e.g. `Ixx3` or `Fv6` (1-based link/joint numbers).
    pub fn name(&self, k: usize) -> String {
        let links = DOF * LINK_PARAMETERS;
        if k < links {
            format!(
                "{}{}",
                LINK_PARAMETER_NAMES[k % LINK_PARAMETERS],
                k / LINK_PARAMETERS + 1
            )
        } else {
            let j = k - links;
            format!(
                "{}{}",
                JOINT_PARAMETER_NAMES[j % JOINT_PARAMETERS],
                j / JOINT_PARAMETERS + 1
            )
        }
    }
}

/// The standard parameter vector π of `model` (see the module docs for the order).
pub fn standard_parameters(model: &Model) -> Vec<f64> {
    let layout = ParameterLayout::of(model);
    let mut pi = Vec::with_capacity(layout.len());
    for i in 0..DOF {
        let h = model.first_moment[i];
        let io = &model.inertia_origin[i];
        pi.extend([
            model.mass[i],
            h[0],
            h[1],
            h[2],
            io[0][0],
            io[0][1],
            io[0][2],
            io[1][1],
            io[1][2],
            io[2][2],
        ]);
    }
    if layout.drive {
        for i in 0..DOF {
            pi.extend([
                model.armature[i],
                model.viscous_friction[i],
                model.coulomb_friction[i],
            ]);
        }
    }
    pi
}

/// `model`'s kinematics with every inertial and drive parameter zero.
fn massless(model: &Model) -> Model {
    let mut m = model.clone();
    m.mass = [0.0; DOF];
    m.first_moment = [[0.0; 3]; DOF];
    m.inertia_origin = [[[0.0; 3]; 3]; DOF];
    m.inertia_com = [[[0.0; 3]; 3]; DOF];
    m.armature = [0.0; DOF];
    m.viscous_friction = [0.0; DOF];
    m.coulomb_friction = [0.0; DOF];
    m
}

/// Sets link parameter `p` (0…9, module order) of link `i` of `m` to 1.
fn set_unit(m: &mut Model, i: usize, p: usize) {
    match p {
        0 => m.mass[i] = 1.0,
        1..=3 => m.first_moment[i][p - 1] = 1.0,
        _ => {
            let (a, b) = [(0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2)][p - 4];
            m.inertia_origin[i][a][b] = 1.0;
            m.inertia_origin[i][b][a] = 1.0;
        }
    }
}

/// The 60 link columns of the regressor Y(q, q̇, q̈), each six torques (N·m per unit
/// parameter): Σ_k Y[k]·π_k = M q̈ + C q̇ + g (+ the drive terms, see [`regressor`]).
pub fn link_regressor_columns<T: Scalar>(
    model: &Model,
    ctx: T::Context,
    trig: &JointTrig<T>,
    qd: &[T; DOF],
    qdd: &[T; DOF],
    forms: rnea::MomentForms,
) -> Vec<[T; DOF]> {
    let base = massless(model);
    let mut columns = Vec::with_capacity(DOF * LINK_PARAMETERS);
    for i in 0..DOF {
        for p in 0..LINK_PARAMETERS {
            let mut unit = base.clone();
            set_unit(&mut unit, i, p);
            let inertials = crate::inertials::Inertials::of(&unit, ctx);
            columns.push(rnea::inverse_dynamics_with(
                &unit, &inertials, ctx, trig, qd, qdd, true, forms,
            ));
        }
    }
    columns
}

/// The full numeric regressor, P columns (link columns, then q̈_i, q̇_i, tanh(q̇_i/v_s) on row i
/// per joint when the layout has drive terms): τ + τ_friction = Σ_k Y[k]·π_k (N·m).
pub fn regressor(
    model: &Model,
    q: &[f64; DOF],
    qd: &[f64; DOF],
    qdd: &[f64; DOF],
) -> Vec<[f64; DOF]> {
    let mut columns = link_regressor_columns(
        model,
        (),
        &JointTrig::of(q),
        qd,
        qdd,
        rnea::MomentForms::default(),
    );
    if ParameterLayout::of(model).drive {
        for i in 0..DOF {
            let on_row = |v: f64| {
                let mut c = [0.0; DOF];
                c[i] = v;
                c
            };
            columns.push(on_row(qdd[i]));
            columns.push(on_row(qd[i]));
            columns.push(on_row((qd[i] / model.coulomb_velocity_scale).tanh()));
        }
    }
    columns
}

/// A copy of `model` whose inertial (and drive) parameters are `pi` (module order); the
/// kinematics are unchanged. `inertia_com` and `com` are not used by the dynamics and are
/// recomputed for completeness where the mass is nonzero.
pub fn with_parameters(model: &Model, pi: &[f64]) -> Model {
    let layout = ParameterLayout::of(model);
    let mut m = model.clone();
    for i in 0..DOF {
        let p = &pi[i * LINK_PARAMETERS..(i + 1) * LINK_PARAMETERS];
        m.mass[i] = p[0];
        m.first_moment[i] = [p[1], p[2], p[3]];
        m.inertia_origin[i] = [[p[4], p[5], p[6]], [p[5], p[7], p[8]], [p[6], p[8], p[9]]];
        m.com[i] = if p[0] != 0.0 {
            [p[1] / p[0], p[2] / p[0], p[3] / p[0]]
        } else {
            [0.0; 3]
        };
    }
    if layout.drive && pi.len() >= layout.len() {
        let d = DOF * LINK_PARAMETERS;
        for i in 0..DOF {
            m.armature[i] = pi[d + JOINT_PARAMETERS * i];
            m.viscous_friction[i] = pi[d + JOINT_PARAMETERS * i + 1];
            m.coulomb_friction[i] = pi[d + JOINT_PARAMETERS * i + 2];
        }
    }
    m
}
