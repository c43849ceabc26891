//! A physically consistent parameter set whose base parameters match an estimate.
//!
//! β̂ says nothing about the directions of π that grouping removes, and it may itself be
//! unphysical (a negative combination of masses, say). This finds standard parameters π with
//! every link's pseudo-inertia J_i ⪰ 0 and non-negative drive parameters minimising
//!
//! f(π) = ½‖W(K·π − β̂)‖² + ½λ‖π − π₀‖²,
//!
//! W = diag(1/σ_b) from the estimate, K the grouping (β = K·π), π₀ the robot file's parameters
//! (which the null directions of K stay close to) and λ = 10⁻⁶·‖KᵀWᵀWK‖₂. The link pseudo-inertia
//! is J = [[Σ, h], [hᵀ, m]] with Σ = ½tr(I_O)·1 − I_O the second moments about the link origin:
//! J ⪰ 0 is exactly "a mass distribution exists" (m ≥ 0, and the inertia about the centre of
//! mass satisfies the triangle inequalities). The minimisation is accelerated projected gradient
//! (FISTA) in coordinates in which ‖x‖ = ‖J‖_F, so the projection is the eigenvalue clip of each
//! J at 0. f is convex and the set is convex, so the iteration converges to the minimum as the
//! iterations grow; it runs [`ITERATIONS`] and reports its last relative step.

use controllers::DOF;
use nalgebra::{DMatrix, DVector, Matrix4};

/// Iterations of the projected gradient.
pub const ITERATIONS: usize = 20_000;

/// Standard parameters per link.
const LINK: usize = 10;

/// The projected set and how well it matches.
#[derive(Clone, Debug, PartialEq)]
pub struct Consistent {
    /// π (the order of `codegen::regressor`).
    pub pi: Vec<f64>,
    /// β(π).
    pub beta: Vec<f64>,
    /// max_b |β(π)_b − β̂_b| / σ_b.
    pub worst_deviation: f64,
    /// ‖W(β(π) − β̂)‖₂ (a consistent estimate gives about √B or less).
    pub weighted_residual: f64,
    /// Smallest eigenvalue of each link's pseudo-inertia (kg·m², ≥ 0 up to rounding).
    pub min_eigenvalue: [f64; DOF],
    /// ‖x_k − x_{k−1}‖ / ‖x_k‖ of the last iteration: how far from converged the iteration
    /// stopped (FISTA has no exact stopping test; about 1e-12 or less means converged).
    pub final_relative_step: f64,
}

/// x (Frobenius coordinates of J) → π of one link: m, h, I_O (module order).
fn link_pi(x: &[f64]) -> [f64; LINK] {
    let r = std::f64::consts::FRAC_1_SQRT_2;
    let (sxx, syy, szz) = (x[0], x[1], x[2]);
    let (sxy, sxz, syz) = (x[3] * r, x[4] * r, x[5] * r);
    let h = [x[6] * r, x[7] * r, x[8] * r];
    let m = x[9];
    // I = tr(Σ)·1 − Σ
    [
        m,
        h[0],
        h[1],
        h[2],
        syy + szz,
        -sxy,
        -sxz,
        sxx + szz,
        -syz,
        sxx + syy,
    ]
}

/// The 10 × 10 matrix A of `link_pi` (π_link = A x).
fn link_map() -> DMatrix<f64> {
    DMatrix::from_fn(LINK, LINK, |r, c| {
        let mut e = [0.0; LINK];
        e[c] = 1.0;
        link_pi(&e)[r]
    })
}

fn pseudo_inertia(x: &[f64]) -> Matrix4<f64> {
    let r = std::f64::consts::FRAC_1_SQRT_2;
    let (sxy, sxz, syz) = (x[3] * r, x[4] * r, x[5] * r);
    let h = [x[6] * r, x[7] * r, x[8] * r];
    Matrix4::new(
        x[0], sxy, sxz, h[0], //
        sxy, x[1], syz, h[1], //
        sxz, syz, x[2], h[2], //
        h[0], h[1], h[2], x[9],
    )
}

fn from_pseudo_inertia(j: &Matrix4<f64>, x: &mut [f64]) {
    let s = std::f64::consts::SQRT_2;
    x[0] = j[(0, 0)];
    x[1] = j[(1, 1)];
    x[2] = j[(2, 2)];
    x[3] = s * j[(0, 1)];
    x[4] = s * j[(0, 2)];
    x[5] = s * j[(1, 2)];
    x[6] = s * j[(0, 3)];
    x[7] = s * j[(1, 3)];
    x[8] = s * j[(2, 3)];
    x[9] = j[(3, 3)];
}

/// Projects x onto the feasible set: each link's J clipped to J ⪰ 0, drive entries ≥ 0.
fn project(x: &mut [f64]) {
    for link in 0..DOF {
        let part = &mut x[LINK * link..LINK * (link + 1)];
        let eig = pseudo_inertia(part).symmetric_eigen();
        let clipped = eig.eigenvalues.map(|v| v.max(0.0));
        let j = eig.eigenvectors * Matrix4::from_diagonal(&clipped) * eig.eigenvectors.transpose();
        from_pseudo_inertia(&j, part);
    }
    for v in x.iter_mut().skip(LINK * DOF) {
        *v = v.max(0.0);
    }
}

/// The block-diagonal map x → π (links by `link_map`, drive entries unchanged).
fn full_map(p: usize) -> DMatrix<f64> {
    let a = link_map();
    let mut m = DMatrix::zeros(p, p);
    for link in 0..DOF {
        m.view_mut((LINK * link, LINK * link), (LINK, LINK))
            .copy_from(&a);
    }
    for k in LINK * DOF..p {
        m[(k, k)] = 1.0;
    }
    m
}

/// Finds the consistent set (see the module docs). `grouping` is K (B × P), `beta` and `std`
/// the estimate, `pi0` the robot file's π.
pub fn consistent_parameters(
    grouping: &DMatrix<f64>,
    beta: &[f64],
    std: &[f64],
    pi0: &[f64],
) -> Consistent {
    let (b, p) = grouping.shape();
    let w = DVector::from_iterator(b, std.iter().map(|s| 1.0 / s.max(1e-300)));
    let wk = DMatrix::from_fn(b, p, |r, c| w[r] * grouping[(r, c)]);
    let wb = DVector::from_iterator(b, (0..b).map(|r| w[r] * beta[r]));
    let a = full_map(p);
    let ata = a.transpose() * &a;
    // data term in x: ½‖WKAx − Wβ̂‖², regulariser ½λ‖Ax − π₀‖²
    let g = &wk * &a;
    let gtg = g.transpose() * &g;
    let gtb = g.transpose() * &wb;
    let data_norm = gtg.clone().symmetric_eigen().eigenvalues.max();
    let lambda = 1e-6 * data_norm;
    let pi0 = DVector::from_column_slice(pi0);
    let hessian = &gtg + &ata * lambda;
    let lipschitz = hessian
        .clone()
        .symmetric_eigen()
        .eigenvalues
        .max()
        .max(1e-300);
    let linear = &gtb + a.transpose() * &pi0 * lambda;
    // start at the robot file's parameters (feasible for a valid file)
    let mut x = a
        .clone()
        .lu()
        .solve(&pi0)
        .unwrap_or_else(|| DVector::zeros(p));
    project(x.as_mut_slice());
    let mut y = x.clone();
    let mut t = 1.0f64;
    let mut final_relative_step = f64::NAN;
    for _ in 0..ITERATIONS {
        let gradient = &hessian * &y - &linear;
        let mut next = &y - gradient / lipschitz;
        project(next.as_mut_slice());
        let t_next = 0.5 * (1.0 + (1.0 + 4.0 * t * t).sqrt());
        y = &next + (&next - &x) * ((t - 1.0) / t_next);
        final_relative_step = (&next - &x).norm() / next.norm().max(1e-300);
        x = next;
        t = t_next;
    }
    let pi = &a * &x;
    let beta_pi = grouping * &pi;
    let deviation: Vec<f64> = (0..b).map(|r| (beta_pi[r] - beta[r]) * w[r]).collect();
    let min_eigenvalue = std::array::from_fn(|link| {
        pseudo_inertia(&x.as_slice()[LINK * link..LINK * (link + 1)])
            .symmetric_eigen()
            .eigenvalues
            .min()
    });
    Consistent {
        pi: pi.iter().copied().collect(),
        beta: beta_pi.iter().copied().collect(),
        worst_deviation: deviation.iter().fold(0.0, |m, d| m.max(d.abs())),
        weighted_residual: deviation.iter().map(|d| d * d).sum::<f64>().sqrt(),
        min_eigenvalue,
        final_relative_step,
    }
}

/// K (B × P) of a robot's base parameters: β = K·π.
pub fn grouping_matrix(base: &codegen::base_parameters::BaseParameters) -> DMatrix<f64> {
    let p = base.layout.len();
    let mut k = DMatrix::zeros(base.len(), p);
    for (b, (&i, group)) in base.independent.iter().zip(&base.grouping).enumerate() {
        k[(b, i)] = 1.0;
        for &(d, c) in group {
            k[(b, d)] = c;
        }
    }
    k
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frobenius_coordinates_round_trip_and_keep_the_norm() {
        let x: Vec<f64> = (0..LINK).map(|k| 0.1 * k as f64 - 0.3).collect();
        let j = pseudo_inertia(&x);
        let mut back = vec![0.0; LINK];
        from_pseudo_inertia(&j, &mut back);
        for k in 0..LINK {
            assert!((back[k] - x[k]).abs() < 1e-15);
        }
        let norm_x: f64 = x.iter().map(|v| v * v).sum::<f64>().sqrt();
        assert!((j.norm() - norm_x).abs() < 1e-14);
    }

    #[test]
    fn a_point_mass_has_a_rank_one_pseudo_inertia() {
        // m = 2 kg at c = (0.1, −0.2, 0.3): Σ = m c cᵀ, h = m c, so J = m [c; 1][c; 1]ᵀ
        let (m, c) = (2.0, [0.1, -0.2, 0.3]);
        let s = std::f64::consts::SQRT_2;
        let x = [
            m * c[0] * c[0],
            m * c[1] * c[1],
            m * c[2] * c[2],
            s * m * c[0] * c[1],
            s * m * c[0] * c[2],
            s * m * c[1] * c[2],
            s * m * c[0],
            s * m * c[1],
            s * m * c[2],
            m,
        ];
        let eig = pseudo_inertia(&x).symmetric_eigen().eigenvalues;
        let mut v: Vec<f64> = eig.iter().copied().collect();
        v.sort_by(f64::total_cmp);
        assert!(v[0].abs() < 1e-14 && v[1].abs() < 1e-14 && v[2].abs() < 1e-14);
        assert!((v[3] - m * (1.0 + 0.14)).abs() < 1e-13);
        // and its inertia about the origin is m(|c|²1 − ccᵀ)
        let pi = link_pi(&x);
        assert!((pi[4] - m * (c[1] * c[1] + c[2] * c[2])).abs() < 1e-15);
        assert!((pi[5] + m * c[0] * c[1]).abs() < 1e-15);
    }
}
