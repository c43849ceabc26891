//! Weighted least squares for the base parameters: τ = Y_b(q, q̇, q̈)·β + e.
//!
//! The rows of Y_b and τ over the estimation samples are stacked (6 per sample). A first
//! ordinary least-squares solve gives the residual variance of each joint,
//! σ_j² = ‖e_j‖² / (n − B/6) (n samples, so the B degrees of freedom are shared over the six
//! joints); the rows of joint j are then weighted by 1/σ_j and solved again (Gautier's weighted
//! least squares; the weights are scaled by max σ_j, which changes no estimate). Both solves use the SVD of the stacked, column-scaled matrix. The covariance
//! of the estimate is σ_w²·(Y_wᵀY_w)⁻¹ with σ_w² the weighted residual variance (≈ 1), and the
//! standard deviation of β_b is the square root of its diagonal. The condition number of the
//! column-scaled Y_w says how well the data excites the parameters; above
//! [`MAX_CONDITION`] the estimate is refused.

use controllers::DOF;
use nalgebra::{DMatrix, DVector};

use super::differentiate::FilteredSample;
use crate::robot::GeneratedRobot;

/// Largest condition number of the column-scaled regressor that is still solved.
pub const MAX_CONDITION: f64 = 1e10;

/// The weighted least-squares estimate.
#[derive(Clone, Debug, PartialEq)]
pub struct Estimate {
    /// β̂ (units of each base parameter: kg, kg·m, kg·m², N·m·s/rad, N·m).
    pub beta: Vec<f64>,
    /// Standard deviation of each β̂_b.
    pub std: Vec<f64>,
    /// Residual standard deviation of each joint from the first (unweighted) pass (N·m).
    pub joint_sigma: [f64; DOF],
    /// Condition number of the column-scaled weighted regressor.
    pub condition: f64,
    /// Samples used (each six equations).
    pub samples: usize,
}

/// Why no estimate was computed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum EstimateError {
    /// Fewer equations than unknowns.
    #[error("{samples} samples give {} equations for {parameters} base parameters: record longer or lower --stride", 6 * samples)]
    TooFewSamples {
        /// Samples available.
        samples: usize,
        /// B.
        parameters: usize,
    },
    /// The data does not excite every base parameter.
    #[error(
        "the data does not excite every base parameter (condition number {condition:.3e} > {MAX_CONDITION:e}): use a richer trajectory (more joints moving, varied speeds)"
    )]
    NotExciting {
        /// Condition number found.
        condition: f64,
    },
}

/// Stacks Y_b (6n × B, row-major rows per sample) and τ (6n) over `samples`.
pub fn stack(robot: GeneratedRobot, samples: &[FilteredSample]) -> (DMatrix<f64>, DVector<f64>) {
    let b = robot.base_parameter_count();
    let mut rows = vec![0.0; DOF * b];
    let mut y = DMatrix::zeros(DOF * samples.len(), b);
    let mut tau = DVector::zeros(DOF * samples.len());
    for (s, sample) in samples.iter().enumerate() {
        let written = robot.base_regressor_into(&sample.q, &sample.qd, &sample.qdd, &mut rows);
        debug_assert!(written.is_ok(), "rows hold 6·B entries");
        for i in 0..DOF {
            for c in 0..b {
                y[(DOF * s + i, c)] = rows[i * b + c];
            }
            tau[DOF * s + i] = sample.tau[i];
        }
    }
    (y, tau)
}

/// Least squares by SVD of the column-scaled matrix: (solution, (AᵀA)⁻¹ diagonal, condition).
fn solve(a: &DMatrix<f64>, rhs: &DVector<f64>) -> (DVector<f64>, DMatrix<f64>, f64) {
    let scale: Vec<f64> = a
        .column_iter()
        .map(|c| {
            let n = c.norm();
            if n > 0.0 { n } else { 1.0 }
        })
        .collect();
    let mut scaled = a.clone();
    for (k, mut c) in scaled.column_iter_mut().enumerate() {
        c /= scale[k];
    }
    let svd = scaled.svd(true, true);
    let s = &svd.singular_values;
    let biggest = s.max();
    let smallest = s.min();
    let condition = if smallest > 0.0 {
        biggest / smallest
    } else {
        f64::INFINITY
    };
    let (Some(u), Some(v_t)) = (&svd.u, &svd.v_t) else {
        return (
            DVector::zeros(a.ncols()),
            DMatrix::zeros(a.ncols(), a.ncols()),
            f64::INFINITY,
        );
    };
    let utb = u.transpose() * rhs;
    let n = a.ncols();
    let mut x = DVector::zeros(n);
    let mut cov = DMatrix::zeros(n, n);
    for k in 0..s.len() {
        if s[k] <= 0.0 {
            continue;
        }
        let vk = v_t.row(k).transpose();
        x += &vk * (utb[k] / s[k]);
        cov += &vk * vk.transpose() / (s[k] * s[k]);
    }
    // undo the column scaling: x_k = x̃_k / scale_k, cov_kl = coṽ_kl / (scale_k scale_l)
    for k in 0..n {
        x[k] /= scale[k];
        for l in 0..n {
            cov[(k, l)] /= scale[k] * scale[l];
        }
    }
    (x, cov, condition)
}

/// Gautier's weighted least squares over `samples` (see the module docs).
///
/// # Errors
/// [`EstimateError`] when there are too few samples or the data does not excite β.
pub fn weighted_least_squares(
    robot: GeneratedRobot,
    samples: &[FilteredSample],
) -> Result<Estimate, EstimateError> {
    let b = robot.base_parameter_count();
    let n = samples.len();
    if DOF * n <= b + DOF {
        return Err(EstimateError::TooFewSamples {
            samples: n,
            parameters: b,
        });
    }
    let (y, tau) = stack(robot, samples);
    let (first, _, condition) = solve(&y, &tau);
    if condition.is_nan() || condition > MAX_CONDITION {
        return Err(EstimateError::NotExciting { condition });
    }
    let residual = &tau - &y * &first;
    let dof = (n as f64 - b as f64 / DOF as f64).max(1.0);
    let joint_sigma: [f64; DOF] = std::array::from_fn(|i| {
        let ss: f64 = (0..n).map(|s| residual[DOF * s + i].powi(2)).sum();
        (ss / dof).sqrt()
    });
    // σ_j is floored at 1e-6 of the largest (a joint the model explains almost exactly would
    // otherwise dominate the fit), and every weight is 1 when all residuals vanish (exact data)
    let largest = joint_sigma.iter().copied().fold(0.0, f64::max);
    let weight: [f64; DOF] = std::array::from_fn(|i| {
        if largest > 0.0 {
            largest / joint_sigma[i].max(1e-6 * largest)
        } else {
            1.0
        }
    });
    let mut yw = y;
    let mut tw = tau;
    for s in 0..n {
        for i in 0..DOF {
            let r = DOF * s + i;
            yw.row_mut(r).scale_mut(weight[i]);
            tw[r] *= weight[i];
        }
    }
    let (beta, cov, condition) = solve(&yw, &tw);
    if condition.is_nan() || condition > MAX_CONDITION {
        return Err(EstimateError::NotExciting { condition });
    }
    let rw = &tw - &yw * &beta;
    let sigma_w2 = rw.norm_squared() / ((DOF * n - b) as f64);
    let std = (0..b).map(|k| (sigma_w2 * cov[(k, k)]).sqrt()).collect();
    Ok(Estimate {
        beta: beta.iter().copied().collect(),
        std,
        joint_sigma,
        condition,
        samples: n,
    })
}

/// How well base parameters `beta` predict the torque over `samples`.
#[derive(Clone, Debug, PartialEq)]
pub struct Prediction {
    /// Per joint ‖τ_j − ŷ_j‖ / ‖τ_j‖.
    pub joint_relative_error: [f64; DOF],
    /// ‖τ − ŷ‖ / ‖τ‖ over all joints.
    pub relative_error: f64,
    /// Per joint RMS of τ_j − ŷ_j (N·m).
    pub joint_rms: [f64; DOF],
}

/// Predicts τ = Y_b·β over `samples` and compares with the recorded (filtered) torque.
pub fn predict(robot: GeneratedRobot, beta: &[f64], samples: &[FilteredSample]) -> Prediction {
    let b = robot.base_parameter_count();
    let mut rows = vec![0.0; DOF * b];
    let mut err = [0.0; DOF];
    let mut norm = [0.0; DOF];
    for sample in samples {
        let written = robot.base_regressor_into(&sample.q, &sample.qd, &sample.qdd, &mut rows);
        debug_assert!(written.is_ok(), "rows hold 6·B entries");
        for i in 0..DOF {
            let y: f64 = (0..b).map(|c| rows[i * b + c] * beta[c]).sum();
            err[i] += (sample.tau[i] - y).powi(2);
            norm[i] += sample.tau[i].powi(2);
        }
    }
    let n = samples.len().max(1) as f64;
    let ratio = |e: f64, t: f64| if t > 0.0 { (e / t).sqrt() } else { e.sqrt() };
    Prediction {
        joint_relative_error: std::array::from_fn(|i| ratio(err[i], norm[i])),
        relative_error: ratio(err.iter().sum(), norm.iter().sum()),
        joint_rms: std::array::from_fn(|i| (err[i] / n).sqrt()),
    }
}
