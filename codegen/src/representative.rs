//! The standard parameters a fixed-parameter function folds in: of all π′ with the robot's
//! torques, one whose zeros make that function short.
//!
//! Every π′ = π + N·z, with N the null vectors of the regressor (Y·N = 0: the structural moves
//! of [`crate::base_parameters::structural_null_vectors`] and a unit vector per unidentifiable
//! parameter), gives Y·π′ = Y·π, so the same M, h and τ at every state. Choosing a set D′ of as many parameters as
//! N has independent columns and asking π′_D′ = 0 fixes z (when N restricted to D′ is
//! invertible); the base parameters' own choice D (the dependent and unidentifiable parameters)
//! gives π′ = β in the base slots, the default. Newton–Euler over π′ drops every product with a
//! zero, and which products those are depends on D′: for `robots/ur5.toml` moving the zeros
//! takes τ from 326 operations to 315, h from 277 to 264 and M from 180 to 165 (`--stats`, with
//! every link moment through U; choosing the form per link then takes one more off τ and h).
//!
//! [`Representatives::shortest`] searches D′ by single exchanges (one parameter leaves D′, one
//! joins), keeping an exchange whenever the function's operation count drops, until no exchange
//! helps or [`MAX_SWEEPS`] passes are done: deterministic, and a local optimum (random restarts
//! from that optimum found a representative one operation shorter for the UR5's τ, none for h
//! or M).

use crate::base_parameters::{
    BaseParameters, Elimination, GroupingMethod, eliminate, null_vectors, vector_sizes,
};
use crate::model::Model;
use crate::regressor::standard_parameters;

/// Passes over all exchanges at most.
pub const MAX_SWEEPS: usize = 6;

/// A π′ with an entry above this multiple of Σ|π_k| is refused: it would reach the robot's
/// torques by cancelling large terms (a nearly singular exchange, e.g. a first moment zeroed
/// through an axis offset of a micrometre), losing digits the operation count does not see.
pub const GROWTH_LIMIT: f64 = 10.0;

/// |π′_k| at or below this many ulps of the size of the sum that formed it is the rounding of
/// an exact zero and is folded as 0 (as for the base parameters, see
/// [`crate::terms::FOLDED_ZERO_ULPS`]).
const ZERO_ULPS: f64 = 64.0;

/// The robot's standard parameters, its null vectors and the default zero set.
#[derive(Clone, Debug)]
pub struct Representatives {
    pi: Vec<f64>,
    /// Null vectors of Y, each of length P.
    nulls: Vec<Vec<f64>>,
    /// The default zero set D (dependent parameters), ascending.
    dependent: Vec<usize>,
    /// Parameters always zero (their columns of Y are zero).
    unidentifiable: Vec<usize>,
    /// Parameters some null vector moves: the only ones that can join the zero set.
    movable: Vec<usize>,
}

impl Representatives {
    /// The representatives of `model`'s parameters, or `None` when the grouping is numerical
    /// (no exact null vectors to move along; the default representative is then the only one).
    pub fn new(model: &Model, base: &BaseParameters) -> Option<Representatives> {
        if base.method != GroupingMethod::Structural {
            return None;
        }
        let pi = standard_parameters(model);
        let p = pi.len();
        let nulls = null_vectors(model, &base.unidentifiable);
        let dependent: Vec<usize> = (0..p)
            .filter(|k| !base.independent.contains(k) && !base.unidentifiable.contains(k))
            .collect();
        let movable = (0..p)
            .filter(|&k| !base.unidentifiable.contains(&k))
            .filter(|&k| nulls.iter().any(|n| n[k] != 0.0))
            .collect();
        Some(Representatives {
            pi,
            nulls,
            dependent,
            unidentifiable: base.unidentifiable.clone(),
            movable,
        })
    }

    /// π′ with π′_d = 0 for every d in `zeros` and for the unidentifiable parameters, or `None`
    /// if no null combination does that (N restricted to the set is singular) or it would need
    /// entries beyond [`GROWTH_LIMIT`].
    pub fn with_zeros(&self, zeros: &[usize]) -> Option<Vec<f64>> {
        let mut rows = self.nulls.clone();
        let sizes = vector_sizes(&rows);
        let mut set: Vec<usize> = zeros.iter().chain(&self.unidentifiable).copied().collect();
        set.sort_unstable_by(|a, b| b.cmp(a));
        // Gauss–Jordan on the zero set: row_d has 1 at d and 0 at every other member
        let Elimination { pivots, .. } = eliminate(&mut rows, &sizes, &set)?;
        // π′ = π − Σ_d π_d·row_d, the size of each sum kept to recognise a rounded zero
        let mut out = self.pi.clone();
        let mut size: Vec<f64> = self.pi.iter().map(|v| v.abs()).collect();
        for &(d, r) in &pivots {
            let f = self.pi[d];
            if f != 0.0 {
                for (k, v) in rows[r].iter().enumerate() {
                    out[k] -= f * v;
                    size[k] += (f * v).abs();
                }
            }
        }
        for &(d, _) in &pivots {
            out[d] = 0.0;
        }
        for (v, s) in out.iter_mut().zip(&size) {
            if v.abs() <= ZERO_ULPS * f64::EPSILON * s {
                *v = 0.0;
            }
        }
        let total: f64 = self.pi.iter().map(|v| v.abs()).sum();
        if out
            .iter()
            .any(|v| !v.is_finite() || v.abs() > GROWTH_LIMIT * total)
        {
            return None;
        }
        Some(out)
    }

    /// Starting from `start` (the default representative, whose cost is that of the base
    /// parameters' own zeros), the π′ of the exchanges that lower `cost` (module docs); `start`
    /// itself if none does.
    pub fn shortest(&self, start: Vec<f64>, mut cost: impl FnMut(&[f64]) -> usize) -> Vec<f64> {
        let mut zeros = self.dependent.clone();
        let mut best = cost(&start);
        let mut best_pi = start;
        for _ in 0..MAX_SWEEPS {
            let mut improved = false;
            for slot in 0..zeros.len() {
                for &k in &self.movable {
                    if zeros.contains(&k) {
                        continue;
                    }
                    let mut trial = zeros.clone();
                    trial[slot] = k;
                    let Some(pi) = self.with_zeros(&trial) else {
                        continue;
                    };
                    let c = cost(&pi);
                    if c < best {
                        (best, best_pi, zeros) = (c, pi, trial);
                        improved = true;
                    }
                }
            }
            if !improved {
                break;
            }
        }
        best_pi
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::base_parameters::BaseParameters;
    use crate::regressor::regressor;
    use crate::robot::{DOF, Robot};

    const UR5: &str = include_str!("../../robots/ur5.toml");

    fn ur5() -> (Model, BaseParameters) {
        let robot = Robot::from_toml_str(UR5, "ur5.toml").expect("valid robot");
        let model = Model::new(&robot);
        let base = BaseParameters::find(&model, 64, 7).expect("base parameters");
        (model, base)
    }

    fn torque(columns: &[[f64; DOF]], pi: &[f64]) -> [f64; DOF] {
        std::array::from_fn(|i| columns.iter().zip(pi).map(|(c, p)| c[i] * p).sum())
    }

    /// Every valid zero set gives a π′ with the robot's torques (Y·π′ = Y·π to 1e-12 of the
    /// torque scale, at random states), zero on the set; the default set gives the base
    /// parameters in their slots.
    #[test]
    fn every_representative_has_the_robots_torques() {
        let (model, base) = ur5();
        let reps = Representatives::new(&model, &base).expect("structural grouping");
        let pi = standard_parameters(&model);
        let beta = base.nominal(&model);
        let default = reps
            .with_zeros(&reps.dependent)
            .expect("the default set is valid");
        for (b, &i) in base.independent.iter().enumerate() {
            assert!(
                (default[i] - beta[b]).abs() <= 1e-12 * (1.0 + beta[b].abs()),
                "β{b}"
            );
        }
        let mut rng = crate::base_parameters::Unit(0x2545_f491_4f6c_dd1d);
        let mut unit = || rng.next();
        let mut checked = 0;
        for slot in 0..reps.dependent.len() {
            for &k in &reps.movable {
                let mut zeros = reps.dependent.clone();
                if zeros.contains(&k) {
                    continue;
                }
                zeros[slot] = k;
                let Some(other) = reps.with_zeros(&zeros) else {
                    continue;
                };
                assert!(zeros.iter().all(|&d| other[d] == 0.0));
                for _ in 0..3 {
                    let q: [f64; DOF] = std::array::from_fn(|_| 3.0 * unit());
                    let qd: [f64; DOF] = std::array::from_fn(|_| 2.0 * unit());
                    let qdd: [f64; DOF] = std::array::from_fn(|_| 2.0 * unit());
                    let columns = regressor(&model, &q, &qd, &qdd);
                    let (want, got) = (torque(&columns, &pi), torque(&columns, &other));
                    let scale = want.iter().fold(1.0f64, |m, v| m.max(v.abs()));
                    for i in 0..DOF {
                        assert!((want[i] - got[i]).abs() <= 1e-12 * scale, "{zeros:?}: τ{i}");
                    }
                }
                checked += 1;
            }
        }
        // the UR5 has 50
        assert!(checked >= 40, "only {checked} valid exchanges");
    }

    /// A singular zero set (a parameter no null vector moves, with the default set's members
    /// kept) is refused rather than giving a π′ with other torques.
    #[test]
    fn a_zero_set_no_null_combination_reaches_is_refused() {
        let (model, base) = ur5();
        let reps = Representatives::new(&model, &base).expect("structural grouping");
        let fixed = (0..base.layout.len())
            .find(|k| !reps.movable.contains(k) && !reps.unidentifiable.contains(k))
            .expect("some parameter no null vector moves");
        let mut zeros = reps.dependent.clone();
        zeros[0] = fixed;
        assert_eq!(reps.with_zeros(&zeros), None);
    }

    /// The search never returns something costlier than its start, and finds the cheaper
    /// representative of a cost that counts the nonzero entries of chosen parameters.
    #[test]
    fn the_search_only_lowers_the_cost() {
        let (model, base) = ur5();
        let reps = Representatives::new(&model, &base).expect("structural grouping");
        let start = reps.with_zeros(&reps.dependent).expect("valid");
        let penalised: Vec<usize> = base.independent.iter().copied().step_by(3).collect();
        let cost = |pi: &[f64]| penalised.iter().filter(|&&k| pi[k] != 0.0).count();
        let before = cost(&start);
        let found = reps.shortest(start, cost);
        assert!(cost(&found) < before, "{} → {}", before, cost(&found));
    }
}
