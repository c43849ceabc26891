//! The constant part of a robot, precomputed once from a validated [`Robot`]: DH twists as
//! exact cos/sin, joint axes and offsets in link frames, and inertias about the frame origin.
//!
//! Both DH conventions are reduced to one description of joint i (frame i is carried by link i):
//! * `rotation(i)` = ^{i−1}R_i(q_i), the orientation of frame i in frame i−1;
//! * the joint axis `axis[i]` (unit, frame i) passes through a point that sits at `axis_point_parent[i]`
//!   in frame i−1 coordinates (fixed in link i−1) and at `−axis_to_origin[i]` in frame i
//!   coordinates (fixed in link i);
//! * the origin of frame i in frame i−1 is `axis_point_parent[i] + R_i·axis_to_origin[i]`.
//!
//! Standard DH: axis = (0, sin α, cos α), axis point = origin of frame i−1, so
//! `axis_point_parent = 0` and `axis_to_origin = (a, d sin α, d cos α)`.
//! Modified DH: axis = (0, 0, 1) through the origin of frame i, so `axis_to_origin = 0` and
//! `axis_point_parent = (a, −d sin α, d cos α)`.
//!
//! URDF ([`DhConvention::Urdf`], `T_i = C_i·Rz(q_i)` in the robot's link frames): reduced to the
//! standard-DH shape, with model frame i−1 := the joint frame of joint i (URDF frame i−1 · C_i,
//! z on joint i's axis), so `^{i−1}R_i = Rz(q_i)·R_{E_i}` with the constant `E_i = C_{i+1}` (and
//! `E_6` = the flange transform, so model frame 6 is the flange frame), axis = third row of
//! `R_{E_i}` (= R_{E_i}ᵀ·z), `axis_point_parent = 0`, `axis_to_origin = R_{E_i}ᵀ·p_{E_i}`. Link i's
//! inertials are moved from URDF frame i into model frame i (c' = R_Eᵀ(c − p_E), I' = R_Eᵀ I R_E);
//! model frame 0 sits at [`Model::base`] = C_1 in the base frame, gravity is expressed in it, and
//! forward kinematics prepend it. A URDF written with DH-shaped origins (C_{i+1} = Tz(d_i)·Tx(a_i)·
//! Rx(α_i)) so gives exactly the standard-DH model of the same arm, with the same structural zeros
//! and so the same generated code size.

use crate::robot::{DOF, DhConvention, Robot, Transform};
use crate::scalar::{Mat3, Scalar, Vec3, add3, lift3, mat_vec};

/// cos and sin of `angle`, exact (0, ±1) when the angle is within 1e-12 rad of a multiple of π/2,
/// so that structural zeros vanish from the generated code.
pub fn exact_cos_sin(angle: f64) -> (f64, f64) {
    let quarter_turns = angle / std::f64::consts::FRAC_PI_2;
    let k = quarter_turns.round();
    if (angle - k * std::f64::consts::FRAC_PI_2).abs() < 1e-12 {
        match (k as i64).rem_euclid(4) {
            0 => (1.0, 0.0),
            1 => (0.0, 1.0),
            2 => (-1.0, 0.0),
            _ => (0.0, -1.0),
        }
    } else {
        (angle.cos(), angle.sin())
    }
}

/// The inertia about the frame origin of a body of mass `m` with centre of mass `c` and inertia
/// `inertia_com` about it (parallel axes): I_O = I_c + m(|c|²·1 − c cᵀ).
fn inertia_about_origin(m: f64, c: [f64; 3], inertia_com: &[[f64; 3]; 3]) -> [[f64; 3]; 3] {
    let cc = c[0] * c[0] + c[1] * c[1] + c[2] * c[2];
    std::array::from_fn(|r| {
        std::array::from_fn(|s| {
            let delta = if r == s { cc } else { 0.0 };
            inertia_com[r][s] + m * (delta - c[r] * c[s])
        })
    })
}

/// Precomputed constants of a robot; see the module docs for the frame conventions.
#[derive(Clone, Debug, PartialEq)]
pub struct Model {
    /// DH convention.
    pub convention: DhConvention,
    /// (cos α_i, sin α_i), exact for multiples of π/2.
    pub twist: [(f64, f64); DOF],
    /// (cos offset_i, sin offset_i), exact for multiples of π/2.
    pub angle_offset: [(f64, f64); DOF],
    /// DH d_i (m).
    pub d: [f64; DOF],
    /// DH a_i (m).
    pub a: [f64; DOF],
    /// Joint axis in frame i (unit).
    pub axis: [[f64; 3]; DOF],
    /// Vector from the joint axis point to the origin of frame i, in frame i (m).
    pub axis_to_origin: [[f64; 3]; DOF],
    /// Joint axis point in frame i−1 (m).
    pub axis_point_parent: [[f64; 3]; DOF],
    /// Link mass (kg).
    pub mass: [f64; DOF],
    /// First moment of mass m·c in frame i (kg·m).
    pub first_moment: [[f64; 3]; DOF],
    /// Centre of mass in frame i (m).
    pub com: [[f64; 3]; DOF],
    /// Inertia about the centre of mass, frame i axes (kg·m²).
    pub inertia_com: [[[f64; 3]; 3]; DOF],
    /// Inertia about the origin of frame i, frame i axes (kg·m²).
    pub inertia_origin: [[[f64; 3]; 3]; DOF],
    /// Rotor inertia on M's diagonal (kg·m²).
    pub armature: [f64; DOF],
    /// Viscous friction (N·m·s/rad).
    pub viscous_friction: [f64; DOF],
    /// Coulomb friction (N·m).
    pub coulomb_friction: [f64; DOF],
    /// Coulomb smoothing velocity (rad/s).
    pub coulomb_velocity_scale: f64,
    /// Gravity in frame 0 (m/s²): the base frame for DH files, `R_baseᵀ·g` for URDF.
    pub gravity: [f64; 3],
    /// [`DhConvention::Urdf`]: the constant rotation R_{E_i} in `^{i−1}R_i = Rz(q_i)·R_{E_i}`
    /// (module docs); `Rx(α_i)` (exact cos/sin) for DH files, which use `twist` instead.
    pub joint_rotation: [[[f64; 3]; 3]; DOF],
    /// Pose of frame 0 in the robot's base frame, prepended by forward kinematics (the identity
    /// for DH files; C_1 for URDF).
    pub base: Transform,
    /// Pose of the flange frame in frame 6, appended by forward kinematics (the robot's
    /// [`Robot::flange`] for DH robots, always the identity there for robot files; the identity
    /// for URDF, whose model frame 6 is the flange frame).
    pub flange: Transform,
}

impl Model {
    /// Precomputes the constants of `robot`.
    pub fn new(robot: &Robot) -> Model {
        if robot.convention == DhConvention::Urdf {
            return Model::new_urdf(robot);
        }
        let twist = std::array::from_fn(|i| exact_cos_sin(robot.joints[i].alpha));
        let angle_offset = std::array::from_fn(|i| exact_cos_sin(robot.joints[i].offset));
        let d = std::array::from_fn(|i| robot.joints[i].d);
        let a = std::array::from_fn(|i| robot.joints[i].a);
        let (axis, axis_to_origin, axis_point_parent) = match robot.convention {
            DhConvention::Standard => (
                std::array::from_fn(|i| {
                    let (ca, sa): (f64, f64) = twist[i];
                    [0.0, sa, ca]
                }),
                std::array::from_fn(|i| {
                    let (ca, sa): (f64, f64) = twist[i];
                    [a[i], d[i] * sa, d[i] * ca]
                }),
                [[0.0; 3]; DOF],
            ),
            DhConvention::Modified => (
                [[0.0, 0.0, 1.0]; DOF],
                [[0.0; 3]; DOF],
                std::array::from_fn(|i| {
                    let (ca, sa): (f64, f64) = twist[i];
                    [a[i], -d[i] * sa, d[i] * ca]
                }),
            ),
            DhConvention::Urdf => unreachable!("handled by Model::new_urdf above"),
        };
        let mass = std::array::from_fn(|i| robot.links[i].mass);
        let com: [[f64; 3]; DOF] = std::array::from_fn(|i| robot.links[i].com);
        let first_moment = std::array::from_fn(|i| {
            let m = robot.links[i].mass;
            let c = robot.links[i].com;
            [m * c[0], m * c[1], m * c[2]]
        });
        let inertia_com: [[[f64; 3]; 3]; DOF] = std::array::from_fn(|i| robot.links[i].inertia);
        let inertia_origin = std::array::from_fn(|i| {
            inertia_about_origin(robot.links[i].mass, robot.links[i].com, &inertia_com[i])
        });
        Model {
            convention: robot.convention,
            twist,
            angle_offset,
            d,
            a,
            axis,
            axis_to_origin,
            axis_point_parent,
            mass,
            first_moment,
            com,
            inertia_com,
            inertia_origin,
            armature: std::array::from_fn(|i| robot.joints[i].armature),
            viscous_friction: std::array::from_fn(|i| robot.joints[i].viscous_friction),
            coulomb_friction: std::array::from_fn(|i| robot.joints[i].coulomb_friction),
            coulomb_velocity_scale: robot.coulomb_velocity_scale,
            gravity: robot.gravity,
            joint_rotation: std::array::from_fn(|i| {
                let (ca, sa): (f64, f64) = twist[i];
                [[1.0, 0.0, 0.0], [0.0, ca, -sa], [0.0, sa, ca]]
            }),
            base: Transform::IDENTITY,
            flange: robot.flange,
        }
    }

    /// The URDF reduction of the module docs.
    fn new_urdf(robot: &Robot) -> Model {
        // E_i = C_{i+1}, E_6 = flange: model frame i in URDF frame i
        let e: [Transform; DOF] = std::array::from_fn(|i| {
            if i + 1 < DOF {
                robot.joints[i + 1].origin
            } else {
                robot.flange
            }
        });
        let base = robot.joints[0].origin;
        let rt_vec = |r: &[[f64; 3]; 3], v: [f64; 3]| -> [f64; 3] {
            std::array::from_fn(|k| r[0][k] * v[0] + r[1][k] * v[1] + r[2][k] * v[2])
        };
        let axis = std::array::from_fn(|i| e[i].rotation[2]);
        let axis_to_origin = std::array::from_fn(|i| rt_vec(&e[i].rotation, e[i].translation));
        let com: [[f64; 3]; DOF] = std::array::from_fn(|i| e[i].apply_inverse(robot.links[i].com));
        let inertia_com: [[[f64; 3]; 3]; DOF] =
            std::array::from_fn(|i| e[i].rotate_tensor_inverse(&robot.links[i].inertia));
        let mass: [f64; DOF] = std::array::from_fn(|i| robot.links[i].mass);
        let first_moment = std::array::from_fn(|i| {
            let c = com[i];
            [mass[i] * c[0], mass[i] * c[1], mass[i] * c[2]]
        });
        let inertia_origin =
            std::array::from_fn(|i| inertia_about_origin(mass[i], com[i], &inertia_com[i]));
        Model {
            convention: DhConvention::Urdf,
            twist: [(1.0, 0.0); DOF],
            angle_offset: std::array::from_fn(|i| exact_cos_sin(robot.joints[i].offset)),
            d: [0.0; DOF],
            a: [0.0; DOF],
            axis,
            axis_to_origin,
            axis_point_parent: [[0.0; 3]; DOF],
            mass,
            first_moment,
            com,
            inertia_com,
            inertia_origin,
            armature: std::array::from_fn(|i| robot.joints[i].armature),
            viscous_friction: std::array::from_fn(|i| robot.joints[i].viscous_friction),
            coulomb_friction: std::array::from_fn(|i| robot.joints[i].coulomb_friction),
            coulomb_velocity_scale: robot.coulomb_velocity_scale,
            gravity: rt_vec(&base.rotation, robot.gravity),
            joint_rotation: std::array::from_fn(|i| e[i].rotation),
            base,
            flange: Transform::IDENTITY,
        }
    }

    /// (sin θ_i, cos θ_i) for θ_i = q_i + offset_i, from (sin q_i, cos q_i).
    #[inline(always)]
    pub fn joint_angle<T: Scalar>(&self, ctx: T::Context, i: usize, sin_q: T, cos_q: T) -> (T, T) {
        let (co, so) = self.angle_offset[i];
        if so == 0.0 && co == 1.0 {
            return (sin_q, cos_q);
        }
        let co = T::constant(ctx, co);
        let so = T::constant(ctx, so);
        (sin_q * co + cos_q * so, cos_q * co - sin_q * so)
    }

    /// ^{i−1}R_i for joint angle θ_i given as (sin θ, cos θ).
    #[inline(always)]
    pub fn rotation<T: Scalar>(&self, ctx: T::Context, i: usize, st: T, ct: T) -> Mat3<T> {
        let (ca, sa) = self.twist[i];
        let ca = T::constant(ctx, ca);
        let sa = T::constant(ctx, sa);
        let zero = T::constant(ctx, 0.0);
        match self.convention {
            // Rz(θ)·Rx(α)
            DhConvention::Standard => [
                [ct, -(st * ca), st * sa],
                [st, ct * ca, -(ct * sa)],
                [zero, sa, ca],
            ],
            // Rx(α)·Rz(θ)
            DhConvention::Modified => [
                [ct, -st, zero],
                [ca * st, ca * ct, -sa],
                [sa * st, sa * ct, ca],
            ],
            // Rz(θ)·R_E: rows ct·e₀ − st·e₁, st·e₀ + ct·e₁, e₂ (zero entries of R_E fold away)
            DhConvention::Urdf => {
                let e = &self.joint_rotation[i];
                let c = |v: f64| T::constant(ctx, v);
                [
                    std::array::from_fn(|k| ct * c(e[0][k]) - st * c(e[1][k])),
                    std::array::from_fn(|k| st * c(e[0][k]) + ct * c(e[1][k])),
                    std::array::from_fn(|k| c(e[2][k])),
                ]
            }
        }
    }

    /// Origin of frame i in frame i−1, given ^{i−1}R_i.
    #[inline(always)]
    pub fn origin_in_parent<T: Scalar>(&self, ctx: T::Context, i: usize, rot: &Mat3<T>) -> Vec3<T> {
        add3(
            lift3(ctx, self.axis_point_parent[i]),
            mat_vec(rot, lift3(ctx, self.axis_to_origin[i])),
        )
    }
}
