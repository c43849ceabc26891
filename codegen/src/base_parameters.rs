//! Base (identifiable) parameters: the columns of the regressor that are linearly independent
//! over all states, and the linear combinations β = π_I + K·π_D of the standard parameters that
//! the dynamics actually depend on (τ = Y·π = Y_I·β for every state).
//!
//! Found numerically: Y stacked over random states (positions over the joint range, velocities
//! and accelerations of order one) is factored by QR with column pivoting; the numerical rank is
//! the number of diagonal entries of R above `1e-9·|R₁₁|`; the pivoted independent columns I,
//! taken in parameter order, define β, and K = Y_I⁺·Y_D (least squares, exact to rounding since
//! Y_D lies in the span of Y_I). An entry K_bd whose share |K_bd|·‖Y_b‖ of column d is below
//! 1e-10·‖Y_d‖ (max norms over the stacked states) is a structural zero and dropped.

use nalgebra::DMatrix;

use crate::model::Model;
use crate::regressor::{ParameterLayout, regressor, standard_parameters};
use crate::robot::DOF;

/// Relative threshold on |R_kk| / |R_11| for the numerical rank.
pub const RANK_TOLERANCE: f64 = 1e-9;
/// |K_bd|·‖Y_b‖ below this fraction of ‖Y_d‖ is a structural zero.
pub const GROUPING_ZERO: f64 = 1e-10;

/// The base parameters of a robot.
#[derive(Clone, Debug, PartialEq)]
pub struct BaseParameters {
    /// Parameter layout of π.
    pub layout: ParameterLayout,
    /// Indices into π of the independent (base) columns, ascending; B = `independent.len()`.
    pub independent: Vec<usize>,
    /// Per base parameter b, the dependent parameters d with their coefficient K[b][d]:
    /// β_b = π_{independent[b]} + Σ K[b][d]·π_d.
    pub grouping: Vec<Vec<(usize, f64)>>,
    /// Parameters whose column is identically zero (they never affect τ).
    pub unidentifiable: Vec<usize>,
}

/// Deterministic pseudo-random numbers in [−1, 1] (splitmix64), so the grouping does not depend
/// on a random-number crate.
struct Unit(u64);

impl Unit {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }
}

/// Y stacked over `states` random states drawn from `seed` (6·states × P).
pub fn stacked_regressor(model: &Model, states: usize, seed: u64) -> DMatrix<f64> {
    let p = ParameterLayout::of(model).len();
    let mut rng = Unit(seed);
    let mut y = DMatrix::zeros(DOF * states, p);
    for s in 0..states {
        let q: [f64; DOF] = std::array::from_fn(|_| std::f64::consts::PI * rng.next());
        let qd: [f64; DOF] = std::array::from_fn(|_| 2.0 * rng.next());
        let qdd: [f64; DOF] = std::array::from_fn(|_| 5.0 * rng.next());
        for (k, col) in regressor(model, &q, &qd, &qdd).iter().enumerate() {
            for i in 0..DOF {
                y[(DOF * s + i, k)] = col[i];
            }
        }
    }
    y
}

/// No basis exists: the regressor of a robot whose numbers overflow f64 (or whose squares do,
/// in the rank test) is not a finite matrix.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
#[error("the regressor is not representable in f64 (entry {value}): the robot's numbers overflow")]
pub struct NonFiniteRegressor {
    /// The first non-finite entry, or the largest entry when its square overflows.
    pub value: f64,
}

impl BaseParameters {
    /// Finds the base parameters of `model` from Y stacked over `states` random states.
    pub fn find(
        model: &Model,
        states: usize,
        seed: u64,
    ) -> Result<BaseParameters, NonFiniteRegressor> {
        let layout = ParameterLayout::of(model);
        let y = stacked_regressor(model, states, seed);
        if let Some(&value) = y.iter().find(|v| !v.is_finite()) {
            return Err(NonFiniteRegressor { value });
        }
        let p = y.ncols();
        let scale: Vec<f64> = (0..p).map(|k| y.column(k).amax()).collect();
        let biggest = scale.iter().copied().fold(0.0, f64::max);
        let unidentifiable: Vec<usize> = (0..p)
            .filter(|&k| scale[k] <= GROUPING_ZERO * biggest)
            .collect();
        // Greedy independence in parameter order by QR with column pivoting on the
        // column-normalised matrix: a column joins the base set if it is not (to the rank
        // tolerance) a combination of those before it. Processing in order makes the chosen
        // set the lexicographically first basis: independent of the sampled states.
        let mut independent: Vec<usize> = Vec::new();
        for k in 0..p {
            if unidentifiable.contains(&k) {
                continue;
            }
            let mut trial = independent.clone();
            trial.push(k);
            if rank(&normalised(&y, &trial)) == trial.len() {
                independent = trial;
            }
        }
        if independent.is_empty() {
            // every column norm overflowed (or Y is zero): no rank decision is possible
            return Err(NonFiniteRegressor { value: biggest });
        }
        let dependent: Vec<usize> = (0..p)
            .filter(|k| !independent.contains(k) && !unidentifiable.contains(k))
            .collect();
        // K = Y_I⁺ Y_D by least squares (SVD), columns of the dependent parameters
        let yi = select(&y, &independent);
        let svd = yi.clone().svd(true, true);
        let mut grouping = vec![Vec::new(); independent.len()];
        for &d in &dependent {
            let col = y.column(d).into_owned();
            let k = svd
                .solve(&col, 1e-12)
                .unwrap_or_else(|_| nalgebra::DVector::zeros(independent.len()));
            for (b, &v) in k.iter().enumerate() {
                // relative to the columns' sizes (K carries units such as m²): a coefficient
                // whose share of column d is below GROUPING_ZERO is rounding of an exact zero
                if v.abs() * scale[independent[b]] > GROUPING_ZERO * scale[d] {
                    grouping[b].push((d, v));
                }
            }
        }
        Ok(BaseParameters {
            layout,
            independent,
            grouping,
            unidentifiable,
        })
    }

    /// Number of base parameters B.
    pub fn len(&self) -> usize {
        self.independent.len()
    }

    /// True if there are none.
    pub fn is_empty(&self) -> bool {
        self.independent.is_empty()
    }

    /// β(π): the base parameters of the standard parameters `pi`.
    pub fn of(&self, pi: &[f64]) -> Vec<f64> {
        self.independent
            .iter()
            .zip(&self.grouping)
            // left to right, as the generated `base_parameters` adds them (bit-identical)
            .map(|(&i, group)| group.iter().fold(pi[i], |acc, &(d, k)| acc + k * pi[d]))
            .collect()
    }

    /// The base regressor Y_b (the independent columns of `columns`).
    pub fn select<T: Copy>(&self, columns: &[[T; DOF]]) -> Vec<[T; DOF]> {
        self.independent.iter().map(|&k| columns[k]).collect()
    }

    /// The grouping as text, one base parameter per line: `β3 = Ixx2 + 0.18·m3 − …`.
    pub fn describe(&self) -> String {
        let mut out = String::new();
        for (b, (&i, group)) in self.independent.iter().zip(&self.grouping).enumerate() {
            out.push_str(&format!("β{} = {}", b + 1, self.layout.name(i)));
            for &(d, k) in group {
                let sign = if k < 0.0 { '−' } else { '+' };
                out.push_str(&format!(" {sign} {:.12}·{}", k.abs(), self.layout.name(d)));
            }
            out.push('\n');
        }
        out
    }

    /// β of `model`'s own parameters.
    pub fn nominal(&self, model: &Model) -> Vec<f64> {
        self.of(&standard_parameters(model))
    }
}

fn select(y: &DMatrix<f64>, cols: &[usize]) -> DMatrix<f64> {
    DMatrix::from_fn(y.nrows(), cols.len(), |r, c| y[(r, cols[c])])
}

fn normalised(y: &DMatrix<f64>, cols: &[usize]) -> DMatrix<f64> {
    let mut m = select(y, cols);
    for mut c in m.column_iter_mut() {
        let n = c.norm();
        if n > 0.0 {
            c /= n;
        }
    }
    m
}

/// Numerical rank by QR with column pivoting.
fn rank(m: &DMatrix<f64>) -> usize {
    let qr = m.clone().col_piv_qr();
    let r = qr.r();
    let first = r[(0, 0)].abs();
    (0..r.nrows().min(r.ncols()))
        .filter(|&k| r[(k, k)].abs() > RANK_TOLERANCE * first)
        .count()
}
