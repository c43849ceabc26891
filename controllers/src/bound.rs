//! The design bound d̄ on the lumped uncertainty along a reference (docs/controllers.md §0).
//!
//! A torque disturbance with `|τ_d,j| ≤ τ̄_j` reaches the sliding dynamics as the acceleration
//! `δ = M⁻¹τ_d`, so `|δ_i| ≤ Σ_j |(M̂⁻¹)_ij| τ̄_j`. The switching gains must exceed
//! `d̄_i = max_t Σ_j |(M̂⁻¹(q_d(t)))_ij| τ̄_j` for the reaching conditions to hold.

use crate::{DOF, Dynamics};

/// The mass matrix of the model is not symmetric positive definite at some sample.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error(
    "M̂(q) is not positive definite at reference sample {sample} (pivot {pivot} of column {column})"
)]
pub struct NotPositiveDefinite {
    /// 0-based index of the reference sample.
    pub sample: usize,
    /// 1-based column whose Cholesky pivot failed.
    pub column: usize,
    /// The failing pivot value.
    pub pivot: f64,
}

/// Inverse of a symmetric positive definite 6×6 matrix by Cholesky factorisation.
///
/// Returns `Err((column, pivot))` (1-based column) when a pivot is ≤ 0 or not finite.
#[allow(clippy::needless_range_loop)] // triangular index arithmetic reads best as in the textbook
pub fn spd_inverse(m: &[[f64; DOF]; DOF]) -> Result<[[f64; DOF]; DOF], (usize, f64)> {
    // M = L Lᵀ.
    let mut l = [[0.0; DOF]; DOF];
    for j in 0..DOF {
        let mut d = m[j][j];
        for k in 0..j {
            d -= l[j][k] * l[j][k];
        }
        if !(d > 0.0 && d.is_finite()) {
            return Err((j + 1, d));
        }
        let ljj = d.sqrt();
        l[j][j] = ljj;
        for i in j + 1..DOF {
            let mut v = m[i][j];
            for k in 0..j {
                v -= l[i][k] * l[j][k];
            }
            l[i][j] = v / ljj;
        }
    }
    // Solve L Lᵀ X = I column by column.
    let mut inv = [[0.0; DOF]; DOF];
    for c in 0..DOF {
        let mut y = [0.0; DOF];
        for i in 0..DOF {
            let mut v = if i == c { 1.0 } else { 0.0 };
            for k in 0..i {
                v -= l[i][k] * y[k];
            }
            y[i] = v / l[i][i];
        }
        for i in (0..DOF).rev() {
            let mut v = y[i];
            for k in i + 1..DOF {
                v -= l[k][i] * inv[k][c];
            }
            inv[i][c] = v / l[i][i];
        }
    }
    Ok(inv)
}

/// Acceleration bound `d̄_i = max_k Σ_j |(M̂⁻¹(q_k))_ij| τ̄_j` (rad/s²) over reference positions
/// `q_k` (rad), for the torque bound `tau_bar` = τ̄ (N·m, ≥ 0).
///
/// Sample the reference densely enough to catch the maximum (e.g. every 10 ms of the quintic
/// and the hold). Returns zeros for an empty reference.
pub fn acceleration_bound<D, I>(
    model: &D,
    reference: I,
    tau_bar: &[f64; DOF],
) -> Result<[f64; DOF], NotPositiveDefinite>
where
    D: Dynamics + ?Sized,
    I: IntoIterator<Item = [f64; DOF]>,
{
    let mut d_bar = [0.0f64; DOF];
    for (sample, q) in reference.into_iter().enumerate() {
        let (m, _) = model.mass_matrix_and_bias(&q, &[0.0; DOF]);
        let inv = spd_inverse(&m).map_err(|(column, pivot)| NotPositiveDefinite {
            sample,
            column,
            pivot,
        })?;
        for i in 0..DOF {
            let row: f64 = (0..DOF).map(|j| inv[i][j].abs() * tau_bar[j].abs()).sum();
            d_bar[i] = d_bar[i].max(row);
        }
    }
    Ok(d_bar)
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Constant([[f64; DOF]; DOF]);
    impl Dynamics for Constant {
        fn mass_matrix_and_bias(
            &self,
            _: &[f64; DOF],
            _: &[f64; DOF],
        ) -> ([[f64; DOF]; DOF], [f64; DOF]) {
            (self.0, [0.0; DOF])
        }
    }

    fn sample_spd() -> [[f64; DOF]; DOF] {
        std::array::from_fn(|i| {
            std::array::from_fn(|j| {
                if i == j {
                    2.0 + i as f64
                } else {
                    0.3 / (1.0 + (i + j) as f64)
                }
            })
        })
    }

    #[test]
    #[allow(clippy::needless_range_loop)]
    fn inverse_times_matrix_is_identity() {
        let m = sample_spd();
        let inv = spd_inverse(&m).unwrap();
        for i in 0..DOF {
            for j in 0..DOF {
                let p: f64 = (0..DOF).map(|k| m[i][k] * inv[k][j]).sum();
                assert!((p - if i == j { 1.0 } else { 0.0 }).abs() < 1e-13);
            }
        }
        let mut bad = m;
        bad[3][3] = -1.0;
        assert_eq!(spd_inverse(&bad).unwrap_err().0, 4);
    }

    #[test]
    fn diagonal_bound_is_tau_over_inertia() {
        let mut m = [[0.0; DOF]; DOF];
        for (i, row) in m.iter_mut().enumerate() {
            row[i] = 0.5 * (i + 1) as f64;
        }
        let d = acceleration_bound(&Constant(m), [[0.0; DOF]; 3], &[1.0; DOF]).unwrap();
        for (i, &di) in d.iter().enumerate() {
            assert!((di - 2.0 / (i + 1) as f64).abs() < 1e-14);
        }
    }
}
