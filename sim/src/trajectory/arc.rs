//! A Cartesian arc of the flange, tracked in joint space.
//!
//! The flange position follows a circular arc `p_d(θ) = c + Rot(n̂, θ)(p₀ − c)` about the
//! centre `c = p₀ + offset` (base frame, m), with the flange orientation held at its start
//! value R₀. The arc angle follows the quintic blend, `θ(t) = Θ·b(t/T)`, so the motion starts
//! and ends at rest. The joint path `Q(θ)` is solved by Newton's method on the 6-vector pose
//! residual (position error and the orientation error `½ Σᵢ rᵢ × r_d,ᵢ`), warm-started along
//! the arc. At knots spaced `Δt` apart the joint reference is
//! `q = Q(θ)`, `q̇ = Q′θ̇`, `q̈ = Q″θ̇² + Q′θ̈` (Q′, Q″ by central differences in θ), and
//! between knots it is interpolated by quintic Hermite segments, so `q_d` is C² in time and
//! the trajectory stays a pure function of t.

use super::{Trajectory, quintic_blend};
use controllers::{DOF, Reference};

/// Most knots an arc may have: `move_time / knot_spacing` ≤ 10⁶ (each knot costs three
/// inverse-kinematics solves and 152 bytes, so the limit is about 150 MB and a few seconds).
pub const MAX_KNOTS: f64 = 1e6;

/// Flange pose from forward kinematics: rotation (base frame) and position (m).
pub type Pose = ([[f64; 3]; 3], [f64; 3]);

/// Geometry and timing of a flange arc.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ArcSpec {
    /// Vector from the start flange position to the arc centre, base frame (m).
    pub center_offset: [f64; 3],
    /// Rotation axis of the arc, base frame (normalised internally; must be non-zero).
    pub axis: [f64; 3],
    /// Swept angle Θ (rad), right-handed about `axis`.
    pub angle: f64,
    /// Move duration T (s) over which θ goes from 0 to Θ.
    pub move_time: f64,
    /// Knot spacing Δt (s) of the joint-space interpolation.
    pub knot_spacing: f64,
}

/// Why an arc cannot be tracked.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ArcError {
    /// Newton's method did not reach the pose: the arc leaves the reachable workspace.
    #[error(
        "inverse kinematics did not converge at θ = {theta:.4} rad: the arc leaves the reachable workspace or starts at or crosses a kinematic singularity"
    )]
    Unreachable {
        /// Arc angle (rad) where inverse kinematics failed.
        theta: f64,
    },
    /// The pose Jacobian is singular along the arc.
    #[error("the arc passes through a kinematic singularity at θ = {theta:.4} rad")]
    Singular {
        /// Arc angle (rad) where the Jacobian lost rank.
        theta: f64,
    },
    /// `move_time / knot_spacing` exceeds [`MAX_KNOTS`].
    #[error(
        "move time / knot spacing = {knots:e} knots exceeds the limit {MAX_KNOTS:e}; use a larger knot spacing"
    )]
    TooManyKnots {
        /// The number of knots the spacing asks for.
        knots: f64,
    },
    /// The axis is zero or the geometry is not finite.
    #[error("invalid arc geometry: {0}")]
    Geometry(&'static str),
}

/// Joint-space knots of a flange arc; see the module docs for the construction.
#[derive(Clone, Debug)]
pub struct CartesianArc {
    knots: Vec<Reference>,
    dt: f64,
    move_time: f64,
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// Rodrigues rotation of `v` about the unit axis `k` by `theta`.
fn rotate(k: [f64; 3], theta: f64, v: [f64; 3]) -> [f64; 3] {
    let (s, c) = theta.sin_cos();
    let kxv = cross(k, v);
    let kv = k[0] * v[0] + k[1] * v[1] + k[2] * v[2];
    std::array::from_fn(|i| v[i] * c + kxv[i] * s + k[i] * kv * (1.0 - c))
}

/// Solves the 6×6 system `a·x = b` by Gaussian elimination with partial pivoting; `None` if a
/// pivot falls below `1e-12` times the largest entry.
pub(crate) fn solve6(mut a: [[f64; 6]; 6], mut b: [f64; 6]) -> Option<[f64; 6]> {
    let scale = a
        .iter()
        .flat_map(|r| r.iter())
        .fold(0.0_f64, |m, v| m.max(v.abs()));
    if scale.is_nan() || scale <= 0.0 || !scale.is_finite() {
        return None;
    }
    for col in 0..6 {
        let piv = (col..6).max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))?;
        if a[piv][col].abs() < 1e-12 * scale {
            return None;
        }
        a.swap(col, piv);
        b.swap(col, piv);
        for row in col + 1..6 {
            let f = a[row][col] / a[col][col];
            for k in col..6 {
                a[row][k] -= f * a[col][k];
            }
            b[row] -= f * b[col];
        }
    }
    let mut x = [0.0; 6];
    for row in (0..6).rev() {
        let mut acc = b[row];
        for k in row + 1..6 {
            acc -= a[row][k] * x[k];
        }
        x[row] = acc / a[row][row];
    }
    Some(x)
}

struct Ik<'a> {
    fk: &'a dyn Fn(&[f64; DOF]) -> Pose,
    rot_d: [[f64; 3]; 3],
}

impl Ik<'_> {
    fn residual(&self, q: &[f64; DOF], p_d: [f64; 3]) -> [f64; 6] {
        let (r, p) = (self.fk)(q);
        let mut o = [0.0; 3];
        for i in 0..3 {
            let ri = [r[0][i], r[1][i], r[2][i]];
            let rdi = [self.rot_d[0][i], self.rot_d[1][i], self.rot_d[2][i]];
            let c = cross(ri, rdi);
            for k in 0..3 {
                o[k] += 0.5 * c[k];
            }
        }
        [
            p[0] - p_d[0],
            p[1] - p_d[1],
            p[2] - p_d[2],
            o[0],
            o[1],
            o[2],
        ]
    }

    fn solve(&self, mut q: [f64; DOF], p_d: [f64; 3], theta: f64) -> Result<[f64; DOF], ArcError> {
        const DELTA: f64 = 1e-7;
        for _ in 0..40 {
            let r = self.residual(&q, p_d);
            let norm = r.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
            if !norm.is_finite() {
                return Err(ArcError::Unreachable { theta });
            }
            if norm < 1e-13 {
                return Ok(q);
            }
            let mut jac = [[0.0; 6]; 6];
            for j in 0..DOF {
                let mut qp = q;
                let mut qm = q;
                qp[j] += DELTA;
                qm[j] -= DELTA;
                let (rp, rm) = (self.residual(&qp, p_d), self.residual(&qm, p_d));
                for i in 0..6 {
                    jac[i][j] = (rp[i] - rm[i]) / (2.0 * DELTA);
                }
            }
            let step = solve6(jac, r.map(|v| -v)).ok_or(ArcError::Singular { theta })?;
            // Damp very large steps: they mean a far-off branch, not a Newton correction.
            let big = step.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
            let f = if big > 0.2 { 0.2 / big } else { 1.0 };
            for j in 0..DOF {
                q[j] += f * step[j];
            }
        }
        let r = self.residual(&q, p_d);
        if r.iter().all(|v| v.abs() < 1e-10) {
            Ok(q)
        } else {
            Err(ArcError::Unreachable { theta })
        }
    }
}

impl CartesianArc {
    /// Builds the arc starting at joint configuration `q_start`, with flange kinematics `fk`.
    ///
    /// # Errors
    /// [`ArcError`] when the geometry is degenerate, the arc leaves the workspace, crosses a
    /// singularity, or the joint path jumps between branches (> 0.5 rad between knots).
    pub fn new(
        spec: &ArcSpec,
        q_start: [f64; DOF],
        fk: &dyn Fn(&[f64; DOF]) -> Pose,
    ) -> Result<Self, ArcError> {
        let n = spec.axis;
        let norm = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
        if norm.is_nan() || norm <= 1e-12 || !norm.is_finite() {
            return Err(ArcError::Geometry(
                "the axis must be a non-zero finite vector",
            ));
        }
        if !(spec.move_time > 0.0 && spec.knot_spacing > 0.0 && spec.angle.is_finite()) {
            return Err(ArcError::Geometry(
                "move time and knot spacing must be > 0 and the angle finite",
            ));
        }
        let knots_wanted = (spec.move_time / spec.knot_spacing).ceil();
        if knots_wanted.is_nan() || knots_wanted > MAX_KNOTS {
            return Err(ArcError::TooManyKnots {
                knots: knots_wanted,
            });
        }
        let axis = n.map(|v| v / norm);
        let (rot0, p0) = fk(&q_start);
        let c: [f64; 3] = std::array::from_fn(|i| p0[i] + spec.center_offset[i]);
        let r0: [f64; 3] = std::array::from_fn(|i| p0[i] - c[i]);
        let ik = Ik { fk, rot_d: rot0 };
        let p_of = |theta: f64| -> [f64; 3] {
            let r = rotate(axis, theta, r0);
            std::array::from_fn(|i| c[i] + r[i])
        };

        let segments = knots_wanted.max(1.0) as usize;
        let dt = spec.move_time / segments as f64;
        let h = 1e-3;
        let mut knots = Vec::with_capacity(segments + 1);
        let mut q_prev = q_start;
        for k in 0..=segments {
            let t = k as f64 * dt;
            let (b, db, ddb) = quintic_blend(t / spec.move_time);
            let theta = spec.angle * b;
            let theta_d = spec.angle * db / spec.move_time;
            let theta_dd = spec.angle * ddb / (spec.move_time * spec.move_time);
            let q = ik.solve(q_prev, p_of(theta), theta)?;
            if q.iter().zip(&q_prev).any(|(a, b)| (a - b).abs() > 0.5) {
                return Err(ArcError::Singular { theta });
            }
            let qp = ik.solve(q, p_of(theta + h), theta + h)?;
            let qm = ik.solve(q, p_of(theta - h), theta - h)?;
            let mut r = Reference {
                q,
                ..Reference::default()
            };
            for i in 0..DOF {
                let d1 = (qp[i] - qm[i]) / (2.0 * h);
                let d2 = (qp[i] - 2.0 * q[i] + qm[i]) / (h * h);
                r.qd[i] = d1 * theta_d;
                r.qdd[i] = d2 * theta_d * theta_d + d1 * theta_dd;
            }
            knots.push(r);
            q_prev = q;
        }
        Ok(Self {
            knots,
            dt,
            move_time: spec.move_time,
        })
    }

    /// Joint configuration at the end of the arc (rad), held afterwards.
    pub fn goal(&self) -> [f64; DOF] {
        self.knots.last().map_or([0.0; DOF], |k| k.q)
    }
}

/// Quintic Hermite interpolation on one segment of length `h`, `u ∈ [0, 1]`: matches value,
/// first and second derivative at both ends.
#[inline]
pub(crate) fn hermite5(a: &Reference, b: &Reference, u: f64, h: f64) -> Reference {
    let u2 = u * u;
    let u3 = u2 * u;
    let u4 = u3 * u;
    let u5 = u4 * u;
    // Basis functions and their u-derivatives.
    let h0 = [
        1.0 - 10.0 * u3 + 15.0 * u4 - 6.0 * u5,
        -30.0 * u2 + 60.0 * u3 - 30.0 * u4,
        -60.0 * u + 180.0 * u2 - 120.0 * u3,
    ];
    let h1 = [
        u - 6.0 * u3 + 8.0 * u4 - 3.0 * u5,
        1.0 - 18.0 * u2 + 32.0 * u3 - 15.0 * u4,
        -36.0 * u + 96.0 * u2 - 60.0 * u3,
    ];
    let h2 = [
        0.5 * u2 - 1.5 * u3 + 1.5 * u4 - 0.5 * u5,
        u - 4.5 * u2 + 6.0 * u3 - 2.5 * u4,
        1.0 - 9.0 * u + 18.0 * u2 - 10.0 * u3,
    ];
    let h3 = [
        10.0 * u3 - 15.0 * u4 + 6.0 * u5,
        30.0 * u2 - 60.0 * u3 + 30.0 * u4,
        60.0 * u - 180.0 * u2 + 120.0 * u3,
    ];
    let h4 = [
        -4.0 * u3 + 7.0 * u4 - 3.0 * u5,
        -12.0 * u2 + 28.0 * u3 - 15.0 * u4,
        -24.0 * u + 84.0 * u2 - 60.0 * u3,
    ];
    let h5 = [
        0.5 * u3 - u4 + 0.5 * u5,
        1.5 * u2 - 4.0 * u3 + 2.5 * u4,
        3.0 * u - 12.0 * u2 + 10.0 * u3,
    ];
    let mut r = Reference::default();
    let inv = [1.0, 1.0 / h, 1.0 / (h * h)];
    for i in 0..DOF {
        let (p0, v0, a0) = (a.q[i], a.qd[i] * h, a.qdd[i] * h * h);
        let (p1, v1, a1) = (b.q[i], b.qd[i] * h, b.qdd[i] * h * h);
        let val = |d: usize| {
            (p0 * h0[d] + v0 * h1[d] + a0 * h2[d] + p1 * h3[d] + v1 * h4[d] + a1 * h5[d]) * inv[d]
        };
        r.q[i] = val(0);
        r.qd[i] = val(1);
        r.qdd[i] = val(2);
    }
    r
}

impl Trajectory for CartesianArc {
    fn sample(&self, t: f64) -> Reference {
        let last = self.knots.len() - 1;
        if let Some(rest) = super::held(t, self.move_time, &self.knots[0].q, &self.knots[last].q) {
            return rest;
        }
        let x = t / self.dt;
        let k = (x.floor() as usize).min(last - 1);
        hermite5(&self.knots[k], &self.knots[k + 1], x - k as f64, self.dt)
    }

    fn settle_time(&self) -> f64 {
        self.move_time
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hermite_reproduces_a_quintic_polynomial() {
        let p =
            |t: f64| 1.0 + 2.0 * t - t * t + 0.5 * t.powi(3) - 0.2 * t.powi(4) + 0.1 * t.powi(5);
        let dp = |t: f64| 2.0 - 2.0 * t + 1.5 * t * t - 0.8 * t.powi(3) + 0.5 * t.powi(4);
        let ddp = |t: f64| -2.0 + 3.0 * t - 2.4 * t * t + 2.0 * t.powi(3);
        let mk = |t: f64| Reference {
            q: [p(t); DOF],
            qd: [dp(t); DOF],
            qdd: [ddp(t); DOF],
        };
        let (t0, h) = (0.3, 0.7);
        let (a, b) = (mk(t0), mk(t0 + h));
        for &u in &[0.0, 0.25, 0.5, 0.9, 1.0] {
            let r = hermite5(&a, &b, u, h);
            let t = t0 + u * h;
            assert!((r.q[0] - p(t)).abs() < 1e-12);
            assert!((r.qd[0] - dp(t)).abs() < 1e-11);
            assert!((r.qdd[0] - ddp(t)).abs() < 1e-10);
        }
    }

    /// A planar 2-link-like toy kinematics padded to 6 joints, so the arc machinery can be
    /// tested without the robot crates: position = (q0, q1, q2), orientation = Rz(q3)Ry(q4)Rx(q5).
    fn toy_fk(q: &[f64; DOF]) -> Pose {
        let (s3, c3) = q[3].sin_cos();
        let (s4, c4) = q[4].sin_cos();
        let (s5, c5) = q[5].sin_cos();
        let r = [
            [c3 * c4, c3 * s4 * s5 - s3 * c5, c3 * s4 * c5 + s3 * s5],
            [s3 * c4, s3 * s4 * s5 + c3 * c5, s3 * s4 * c5 - c3 * s5],
            [-s4, c4 * s5, c4 * c5],
        ];
        (r, [q[0], q[1], q[2]])
    }

    #[test]
    fn arc_tracks_the_circle_with_constant_orientation() {
        let spec = ArcSpec {
            center_offset: [0.0, 0.1, 0.0],
            axis: [0.0, 0.0, 1.0],
            angle: std::f64::consts::FRAC_PI_2,
            move_time: 2.0,
            knot_spacing: 0.01,
        };
        let q0 = [0.3, 0.2, 0.1, 0.2, 0.1, -0.1];
        let arc = CartesianArc::new(&spec, q0, &toy_fk).unwrap();
        let c = [0.3, 0.3, 0.1];
        for &t in &[0.0, 0.37, 1.0, 1.55, 2.0, 3.0] {
            let r = arc.sample(t);
            let (rot, p) = toy_fk(&r.q);
            let rad = ((p[0] - c[0]).powi(2) + (p[1] - c[1]).powi(2)).sqrt();
            assert!((rad - 0.1).abs() < 1e-9, "radius {rad} at t = {t}");
            let (rot0, _) = toy_fk(&q0);
            for i in 0..3 {
                for j in 0..3 {
                    assert!((rot[i][j] - rot0[i][j]).abs() < 1e-9);
                }
            }
        }
        let end = arc.sample(2.0).q;
        assert!((end[0] - 0.3 - 0.1).abs() < 1e-9 && (end[1] - 0.3).abs() < 1e-9);
        // Velocity is the derivative of position (C¹ across knots).
        let h = 1e-6;
        for &t in &[0.5, 1.005, 1.7] {
            let (m, p) = (arc.sample(t - h), arc.sample(t + h));
            let v = arc.sample(t).qd;
            for i in 0..3 {
                assert!(((p.q[i] - m.q[i]) / (2.0 * h) - v[i]).abs() < 1e-6);
            }
        }
    }

    #[test]
    fn arc_knot_spacing_1e_9_or_1e_300_is_too_many_knots_not_an_abort() {
        for knot_spacing in [1e-9, 1e-300, 5e-324] {
            let spec = ArcSpec {
                center_offset: [0.0, 0.0, -0.1],
                axis: [1.0, 0.0, 0.0],
                angle: 1.0,
                move_time: 5.0,
                knot_spacing,
            };
            let started = std::time::Instant::now();
            let err = CartesianArc::new(&spec, [0.3; DOF], &toy_fk).unwrap_err();
            assert!(matches!(err, ArcError::TooManyKnots { .. }), "{err}");
            assert!(err.to_string().contains("1e6"), "{err}");
            assert!(started.elapsed().as_secs() < 1);
        }
    }

    #[test]
    fn unreachable_arc_is_an_error() {
        // Toy FK with a bounded workspace: position saturates, so a large arc cannot be reached.
        let fk = |q: &[f64; DOF]| -> Pose {
            let (r, p) = toy_fk(q);
            (r, p.map(f64::tanh))
        };
        let spec = ArcSpec {
            center_offset: [0.0, 0.0, 2.0],
            axis: [1.0, 0.0, 0.0],
            angle: 3.0,
            move_time: 1.0,
            knot_spacing: 0.01,
        };
        assert!(CartesianArc::new(&spec, [0.0; DOF], &fk).is_err());
    }
}
