//! Symmetric positive definite solve M x = b by a tip-first factorisation M = U·D·Uᵀ, for any [`Scalar`].
//!
//! U is unit upper triangular and D diagonal: the LDLᵀ factorisation of M with its rows and
//! columns taken in reverse order (Featherstone's LTDL for a serial chain). The order changes the
//! rounding, not the mathematics, and it matters to the generated code: the tip joint's diagonal entry M_nn is a constant
//! (the last link's inertia about its own axis), so the first pivot's reciprocal folds to a
//! number, and the entries a wrist's structure makes zero or repeats (the UR5's M₅₆ = 0,
//! M₅₅ constant, M₂₆ = M₃₆ = M₄₆) fold and share in the following pivots; factoring from the base
//! instead starts from M₁₁, the densest entry.
//!
//! Written with fixed loop bounds only, so tracing it symbolically yields a fully unrolled,
//! branch-free solve. Column by column from the last, `w_ij = M_ij − Σ_{k>j} U_ik·w_jk` (i ≤ j)
//! is U_ij·D_j, the undivided entry: `D_j = w_jj`, `U_ij = w_ij·(1/D_j)` (one reciprocal per
//! column); keeping w for the earlier columns makes every update term one product instead of
//! U_ik·U_jk·D_k's two. Then y = U⁻¹b (from the last row up), diagonal scaling and x = U⁻ᵀy
//! (from the first row down). No square roots.

use crate::robot::DOF;
use crate::scalar::Scalar;

/// x = M⁻¹ b for a symmetric positive definite M (only its lower triangle is read).
pub fn solve_spd<T: Scalar>(ctx: T::Context, m: &[[T; DOF]; DOF], b: &[T; DOF]) -> [T; DOF] {
    let zero = T::constant(ctx, 0.0);
    // u[i][j] = U_ij and w[i][j] = U_ij·D_j above the diagonal (i < j)
    let mut u = [[zero; DOF]; DOF];
    let mut w = [[zero; DOF]; DOF];
    let mut d_inv = [zero; DOF];
    for j in (0..DOF).rev() {
        let mut djj = m[j][j];
        for k in j + 1..DOF {
            djj = djj - u[j][k] * w[j][k];
        }
        d_inv[j] = djj.recip();
        for i in (0..j).rev() {
            // M_ij = M_ji: the lower triangle's entry
            let mut v = m[j][i];
            for k in j + 1..DOF {
                v = v - u[i][k] * w[j][k];
            }
            w[i][j] = v;
            u[i][j] = v * d_inv[j];
        }
    }
    let mut y = *b;
    for i in (0..DOF).rev() {
        for k in i + 1..DOF {
            y[i] = y[i] - u[i][k] * y[k];
        }
    }
    for i in 0..DOF {
        y[i] = y[i] * d_inv[i];
    }
    for i in 0..DOF {
        for k in 0..i {
            y[i] = y[i] - u[k][i] * y[k];
        }
    }
    y
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A well-conditioned SPD matrix AᵀA + I from a fixed pseudo-random A, and a right-hand side.
    fn spd_system(seed: u64) -> ([[f64; DOF]; DOF], [f64; DOF]) {
        let mut state = seed;
        let mut next = || {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (state >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        let a: [[f64; DOF]; DOF] = std::array::from_fn(|_| std::array::from_fn(|_| next()));
        let m = std::array::from_fn(|i| {
            std::array::from_fn(|j| {
                (0..DOF).map(|k| a[k][i] * a[k][j]).sum::<f64>() + f64::from(u8::from(i == j))
            })
        });
        (m, std::array::from_fn(|_| next()))
    }

    #[test]
    fn the_solution_satisfies_the_system() {
        for seed in 1..200 {
            let (m, b) = spd_system(seed);
            let x = solve_spd((), &m, &b);
            for i in 0..DOF {
                let residual: f64 = (0..DOF).map(|j| m[i][j] * x[j]).sum::<f64>() - b[i];
                assert!(residual.abs() <= 1e-12, "seed {seed} row {i}: {residual:e}");
            }
        }
    }

    #[test]
    fn only_the_lower_triangle_is_read() {
        let (m, b) = spd_system(7);
        let mut garbled = m;
        for (i, row) in garbled.iter_mut().enumerate() {
            for entry in &mut row[i + 1..] {
                *entry = f64::NAN;
            }
        }
        assert_eq!(solve_spd((), &garbled, &b), solve_spd((), &m, &b));
    }
}
