//! Symmetric positive definite solve M x = b by an LDLᵀ factorisation, for any [`Scalar`].
//!
//! Written with fixed loop bounds only, so tracing it symbolically yields a fully unrolled,
//! branch-free solve: D_j = M_jj − Σ_k L_jk² D_k, L_ij = (M_ij − Σ_k L_ik L_jk D_k)/D_j, then
//! forward substitution, diagonal scaling and back substitution. No square roots.

use crate::robot::DOF;
use crate::scalar::Scalar;

/// x = M⁻¹ b for a symmetric positive definite M (only its lower triangle is read).
pub fn solve_spd<T: Scalar>(ctx: T::Context, m: &[[T; DOF]; DOF], b: &[T; DOF]) -> [T; DOF] {
    let zero = T::constant(ctx, 0.0);
    let mut l = [[zero; DOF]; DOF];
    let mut d = [zero; DOF];
    let mut d_inv = [zero; DOF];
    for j in 0..DOF {
        let mut djj = m[j][j];
        for k in 0..j {
            djj = djj - l[j][k] * l[j][k] * d[k];
        }
        d[j] = djj;
        d_inv[j] = djj.recip();
        for i in j + 1..DOF {
            let mut v = m[i][j];
            for k in 0..j {
                v = v - l[i][k] * l[j][k] * d[k];
            }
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
