//! Symmetric positive definite solve M x = b by an LDLᵀ factorisation, for any [`Scalar`].
//!
//! Written with fixed loop bounds only, so tracing it symbolically yields a fully unrolled,
//! branch-free solve. Column by column, `w_ij = M_ij − Σ_{k<j} L_ik·w_jk` (i ≥ j) is L_ij·D_j,
//! the undivided entry: `D_j = w_jj`, `L_ij = w_ij·(1/D_j)` (one reciprocal per column); keeping w for the later columns makes
//! every update term one product instead of L_ik·L_jk·D_k's two. Then forward substitution,
//! diagonal scaling and back substitution. No square roots.

use crate::robot::DOF;
use crate::scalar::Scalar;

/// x = M⁻¹ b for a symmetric positive definite M (only its lower triangle is read).
pub fn solve_spd<T: Scalar>(ctx: T::Context, m: &[[T; DOF]; DOF], b: &[T; DOF]) -> [T; DOF] {
    let zero = T::constant(ctx, 0.0);
    // l[i][j] = L_ij and w[i][j] = L_ij·D_j below the diagonal
    let mut l = [[zero; DOF]; DOF];
    let mut w = [[zero; DOF]; DOF];
    let mut d_inv = [zero; DOF];
    for j in 0..DOF {
        let mut djj = m[j][j];
        for k in 0..j {
            djj = djj - l[j][k] * w[j][k];
        }
        d_inv[j] = djj.recip();
        for i in j + 1..DOF {
            let mut v = m[i][j];
            for k in 0..j {
                v = v - l[i][k] * w[j][k];
            }
            w[i][j] = v;
            l[i][j] = v * d_inv[j];
        }
    }
    let mut y = *b;
    for i in 0..DOF {
        for k in 0..i {
            y[i] = y[i] - l[i][k] * y[k];
        }
    }
    for i in 0..DOF {
        y[i] = y[i] * d_inv[i];
    }
    for i in (0..DOF).rev() {
        for k in i + 1..DOF {
            y[i] = y[i] - l[k][i] * y[k];
        }
    }
    y
}
