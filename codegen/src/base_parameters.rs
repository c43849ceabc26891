//! Base (identifiable) parameters: the columns of the regressor that are linearly independent
//! over all states, and the linear combinations β = π_I + K·π_D of the standard parameters that
//! the dynamics actually depend on (τ = Y·π = Y_I·β for every state).
//!
//! The base set I is found numerically: Y stacked over random states (positions over the joint
//! range, velocities and accelerations of order one) is tested for rank column by column in
//! parameter order (QR with column pivoting; the numerical rank counts the diagonal entries of
//! R above `1e-9·|R₁₁|`), so I is the lexicographically first basis of Y's columns, and the
//! columns whose size is below 1e-10 of the largest are unidentifiable.
//!
//! The coefficients K are exact, from the structure of a revolute chain (the grouping rules of
//! Khalil and Gautier, in coordinate-free form): the part of link j's mass distribution that is
//! invariant under rotation about joint j's axis — a mass at a point A_j of the axis, a first
//! moment along the axis u_j, and an inertia ∝ 1 − u_j u_jᵀ about A_j — moves with link j − 1 as
//! it does with link j (every point of the axis has the same velocity in both, and ω_j differs
//! from ω_{j−1} only along u_j), so moving it from link j to link j − 1 (or, for joint 1, into
//! the fixed base) changes no torque. Each such move is a null vector n of Y (Y·n = 0): three
//! per joint, written in closed form from the constant link transforms, plus a unit vector per
//! unidentifiable column. Gauss–Jordan elimination of these vectors on the dependent
//! parameters D (every parameter not in I), from the last parameter to the first, leaves one
//! vector per d ∈ D with 1 at d, 0 at the other dependent parameters and −K[·][d] on I, so
//! Y_d = Y_I·K[·][d] with coefficients computed from the DH constants in a few operations, not
//! fitted. If the structural vectors do not span Y's null space (a chain with more than these
//! dependencies) or their K does not reproduce Y_D on the sampled states to 1e-9, K falls back
//! to least squares K = Y_I⁺·Y_D ([`GroupingMethod::Numerical`]). An entry K_bd whose share
//! |K_bd|·‖Y_b‖ of column d is below 1e-10·‖Y_d‖ (max norms over the stacked states) is a
//! structural zero and dropped.

use nalgebra::DMatrix;

use crate::model::Model;
use crate::regressor::{
    JOINT_PARAMETERS, LINK_PARAMETERS, ParameterLayout, regressor, standard_parameters,
};
use crate::robot::DOF;

/// Relative threshold on |R_kk| / |R_11| for the numerical rank.
pub const RANK_TOLERANCE: f64 = 1e-9;
/// |K_bd|·‖Y_b‖ below this fraction of ‖Y_d‖ is a structural zero.
pub const GROUPING_ZERO: f64 = 1e-10;

/// How the grouping coefficients K were computed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GroupingMethod {
    /// From the closed-form null vectors of a revolute chain (module docs): exact up to the
    /// rounding of a few operations on the DH constants.
    Structural,
    /// By least squares over the sampled regressor (the structural vectors did not account for
    /// every dependency).
    Numerical,
}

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
    /// How `grouping`'s coefficients were computed.
    pub method: GroupingMethod,
}

/// Deterministic pseudo-random numbers in [−1, 1] (splitmix64), so the grouping does not depend
/// on a random-number crate.
pub(crate) struct Unit(pub(crate) u64);

impl Unit {
    pub(crate) fn next(&mut self) -> f64 {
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
        if let Some(grouping) =
            structural_grouping(model, &y, &independent, &dependent, &unidentifiable, &scale)
        {
            return Ok(BaseParameters {
                layout,
                independent,
                grouping,
                unidentifiable,
                method: GroupingMethod::Structural,
            });
        }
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
            method: GroupingMethod::Numerical,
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
                let name = self.layout.name(d);
                if k.abs() == 1.0 {
                    out.push_str(&format!(" {sign} {name}"));
                } else {
                    out.push_str(&format!(" {sign} {:.12}·{name}", k.abs()));
                }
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

/// Link `j`'s ten standard parameters (m, h, I_O; frame j, about its origin) of the three unit
/// bodies invariant under rotation about the axis u through the point A (frame j
/// coordinates): a unit mass at A, a unit first moment along u at A, and the inertia 1 − u uᵀ
/// about A (tensor I_O = ∫ (|r|²·1 − r rᵀ) dm, so a mass at A has I_O = |A|²·1 − A Aᵀ and a first
/// moment u at A has I_O = 2(A·u)·1 − u Aᵀ − A uᵀ).
fn axial_bodies(a: [f64; 3], u: [f64; 3]) -> [[f64; LINK_PARAMETERS]; 3] {
    let dot = |x: [f64; 3], y: [f64; 3]| x[0] * y[0] + x[1] * y[1] + x[2] * y[2];
    let params = |m: f64, h: [f64; 3], i: [[f64; 3]; 3]| {
        [
            m, h[0], h[1], h[2], i[0][0], i[0][1], i[0][2], i[1][1], i[1][2], i[2][2],
        ]
    };
    let delta = |r: usize, s: usize| if r == s { 1.0 } else { 0.0 };
    let (aa, au) = (dot(a, a), dot(a, u));
    [
        params(
            1.0,
            a,
            std::array::from_fn(|r| std::array::from_fn(|s| aa * delta(r, s) - a[r] * a[s])),
        ),
        params(
            0.0,
            u,
            std::array::from_fn(|r| {
                std::array::from_fn(|s| 2.0 * au * delta(r, s) - u[r] * a[s] - a[r] * u[s])
            }),
        ),
        params(
            0.0,
            [0.0; 3],
            std::array::from_fn(|r| std::array::from_fn(|s| delta(r, s) - u[r] * u[s])),
        ),
    ]
}

/// The closed-form null vectors of Y (module docs), one column each: per joint j the three
/// axial bodies of joint j's axis in link j's parameters minus the same bodies in link j − 1's
/// (none for j = 1, whose parent is the fixed base). With drive terms also the armature of
/// joint 1 against link 1's inertia u₁u₁ᵀ about its axis (link 1 turns about u₁ alone, so both
/// add I·q̈₁ to τ₁ and nothing else), and the same for joint 2 when its axis is perpendicular
/// to joint 1's (then u₂·ω̇₂ = q̈₂ and the axial inertia of link 2 adds I·q̈₂ to τ₂ alone).
pub fn structural_null_vectors(model: &Model) -> DMatrix<f64> {
    let layout = ParameterLayout::of(model);
    let p = layout.len();
    let axis_in_parent = |j: usize| {
        let (st, ct) = model.joint_angle((), j, 0.0, 1.0);
        let r = model.rotation((), j, st, ct);
        let u = model.axis[j];
        std::array::from_fn::<f64, 3, _>(|k| r[k][0] * u[0] + r[k][1] * u[1] + r[k][2] * u[2])
    };
    let perpendicular = {
        let (u1, u2) = (model.axis[0], axis_in_parent(1));
        (u1[0] * u2[0] + u1[1] * u2[1] + u1[2] * u2[2]).abs() <= 1e-12
    };
    // joints whose armature is a link's axial inertia
    let armatures: Vec<usize> = if layout.drive {
        [0, 1]
            .into_iter()
            .filter(|&j| j == 0 || perpendicular)
            .collect()
    } else {
        Vec::new()
    };
    let mut n = DMatrix::zeros(p, 3 * DOF + armatures.len());
    for (c, &j) in armatures.iter().enumerate() {
        let col = 3 * DOF + c;
        let u = model.axis[j];
        let uu = |r: usize, s: usize| u[r] * u[s];
        let inertia = [uu(0, 0), uu(0, 1), uu(0, 2), uu(1, 1), uu(1, 2), uu(2, 2)];
        for (k, v) in inertia.into_iter().enumerate() {
            n[(LINK_PARAMETERS * j + 4 + k, col)] = v;
        }
        n[(DOF * LINK_PARAMETERS + JOINT_PARAMETERS * j, col)] = -1.0;
    }
    for j in 0..DOF {
        // joint j's axis in frame j: through A = −(axis point → origin), along u
        let o = model.axis_to_origin[j];
        let a = [-o[0], -o[1], -o[2]];
        let u = model.axis[j];
        let own = axial_bodies(a, u);
        // the same axis in frame j − 1, at any joint angle (the bodies are invariant): q_j = 0
        let (st, ct) = model.joint_angle((), j, 0.0, 1.0);
        let r = model.rotation((), j, st, ct);
        let origin = model.origin_in_parent((), j, &r);
        let rotate = |v: [f64; 3]| -> [f64; 3] {
            std::array::from_fn(|k| r[k][0] * v[0] + r[k][1] * v[1] + r[k][2] * v[2])
        };
        let ra = rotate(a);
        let a_parent = [ra[0] + origin[0], ra[1] + origin[1], ra[2] + origin[2]];
        let parent = axial_bodies(a_parent, rotate(u));
        for b in 0..3 {
            let col = 3 * j + b;
            for k in 0..LINK_PARAMETERS {
                n[(LINK_PARAMETERS * j + k, col)] += own[b][k];
                if j > 0 {
                    n[(LINK_PARAMETERS * (j - 1) + k, col)] -= parent[b][k];
                }
            }
        }
    }
    n
}

/// K from the structural null vectors (module docs), or `None` when they do not account for
/// every dependent and unidentifiable parameter or their K does not reproduce Y_D on the
/// stacked regressor `y` to 1e-9 of each column's size.
fn structural_grouping(
    model: &Model,
    y: &DMatrix<f64>,
    independent: &[usize],
    dependent: &[usize],
    unidentifiable: &[usize],
    scale: &[f64],
) -> Option<Vec<Vec<(usize, f64)>>> {
    let p = y.ncols();
    let mut rows = null_vectors(model, unidentifiable);
    // each vector's size before elimination: the scale of its rounding residue after it
    let sizes = vector_sizes(&rows);
    // Gauss–Jordan on the dependent and unidentifiable parameters, last parameter first
    let mut eliminated: Vec<usize> = dependent.iter().chain(unidentifiable).copied().collect();
    eliminated.sort_unstable_by(|a, b| b.cmp(a));
    let mut pivot_row = vec![usize::MAX; p];
    let Elimination { pivots, used } = eliminate(&mut rows, &sizes, &eliminated)?;
    for (d, r) in pivots {
        pivot_row[d] = r;
    }
    // what is left are combinations of the others; a leftover that is not zero would be a
    // dependency among the base columns, which the numerical rank test says do not have one
    let leftover = (0..rows.len())
        .filter(|&r| !used[r])
        .any(|r| rows[r].iter().any(|v| v.abs() > 1e-9 * sizes[r]));
    if leftover {
        return None;
    }
    let mut grouping = vec![Vec::new(); independent.len()];
    for &d in dependent {
        let row = &rows[pivot_row[d]];
        // Y_d = Y_I·k with k = −row_I: check it on the sampled states
        let mut residual = y.column(d).into_owned();
        for (b, &i) in independent.iter().enumerate() {
            let k = -row[i];
            residual -= y.column(i) * k;
            if k.abs() * scale[i] > GROUPING_ZERO * scale[d] {
                grouping[b].push((d, k));
            }
        }
        if residual.amax() > 1e-9 * scale[d] {
            return None;
        }
    }
    Some(grouping)
}

/// The null vectors of Y as rows of length P: the structural moves
/// ([`structural_null_vectors`]) and a unit vector per parameter in `unidentifiable`.
pub(crate) fn null_vectors(model: &Model, unidentifiable: &[usize]) -> Vec<Vec<f64>> {
    let rules = structural_null_vectors(model);
    let p = rules.nrows();
    let mut rows: Vec<Vec<f64>> = rules
        .column_iter()
        .map(|c| c.iter().copied().collect())
        .collect();
    rows.extend(unidentifiable.iter().map(|&z| {
        let mut e = vec![0.0; p];
        e[z] = 1.0;
        e
    }));
    rows
}

/// Each vector's largest entry: the scale of its rounding residue after elimination.
pub(crate) fn vector_sizes(rows: &[Vec<f64>]) -> Vec<f64> {
    rows.iter()
        .map(|r| r.iter().fold(0.0f64, |m, v| m.max(v.abs())))
        .collect()
}

/// What [`eliminate`] did: per eliminated parameter its pivot row, and which rows were used.
pub(crate) struct Elimination {
    /// (parameter, row) in elimination order.
    pub pivots: Vec<(usize, usize)>,
    /// Rows that became a pivot.
    pub used: Vec<bool>,
}

/// Gauss–Jordan elimination of the vectors `rows` on the parameters `set`, in that order, with
/// the largest remaining entry as pivot: afterwards each pivot row has 1 at its parameter and 0
/// at every other member of `set`. `None` if a pivot is lost in its vector's rounding (below
/// 1e-9 of its original size `sizes[r]`): the vectors do not reach that parameter.
pub(crate) fn eliminate(
    rows: &mut [Vec<f64>],
    sizes: &[f64],
    set: &[usize],
) -> Option<Elimination> {
    let mut used = vec![false; rows.len()];
    let mut pivots = Vec::with_capacity(set.len());
    for &d in set {
        let best = (0..rows.len())
            .filter(|&r| !used[r])
            .max_by(|&a, &b| rows[a][d].abs().total_cmp(&rows[b][d].abs()))?;
        if rows[best][d].abs() <= 1e-9 * sizes[best] {
            return None;
        }
        used[best] = true;
        let pivot = rows[best][d];
        let row: Vec<f64> = rows[best].iter().map(|v| v / pivot).collect();
        for (r, other) in rows.iter_mut().enumerate() {
            let f = other[d];
            if r != best && f != 0.0 {
                for (o, v) in other.iter_mut().zip(&row) {
                    *o -= f * v;
                }
                other[d] = 0.0;
            }
        }
        rows[best] = row;
        rows[best][d] = 1.0;
        pivots.push((d, best));
    }
    Some(Elimination { pivots, used })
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
