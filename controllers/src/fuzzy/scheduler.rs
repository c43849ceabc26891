//! Zero-order Takagi–Sugeno scheduler of K1: normalisation, inference and the per-joint gain range.

use super::fis::SugenoSystem;
use super::membership::{TERMS, UniformPartition};
use super::rules::RuleTable;
use crate::DOF;
use crate::gains::{self, GainError};
use crate::lane::{AllJoints, Joints, Lane, OneJoint, Spread, joint_array, joints};

/// Default output singletons (VS, S, ME, L, VL) as fractions of `[k1_min, k1_max]`.
pub const DEFAULT_SINGLETONS: [f64; TERMS] = [0.0, 0.25, 0.5, 0.75, 1.0];

/// The built-in scheduler surface: five uniform triangles per normalised input, a 5×5 rule
/// table, product t-norm and weighted-average defuzzification (docs/controllers.md §3).
///
/// ```text
/// w_ab = μ_a(x)·μ_b(y),   u(x, y) = Σ w_ab z[R[a][b]] / Σ w_ab ∈ [0, 1]
/// ```
///
/// with `x, y` the normalised inputs (clamped to [−1, 1]) and `z` the singletons as fractions of
/// the gain range. The result is continuous and piecewise bilinear; at most 4 rules fire.
#[derive(Clone, Debug, PartialEq)]
pub struct TableScheduler {
    rules: RuleTable,
    singletons: [f64; TERMS],
    /// `z[R[a][b]]` flattened, so inference is a table look-up.
    consequents: [[f64; TERMS]; TERMS],
}

impl Default for TableScheduler {
    fn default() -> Self {
        Self::new(RuleTable::default(), DEFAULT_SINGLETONS).expect("default singletons are valid")
    }
}

impl TableScheduler {
    /// Builds the surface; every singleton must be a finite fraction in [0, 1].
    pub fn new(rules: RuleTable, singletons: [f64; TERMS]) -> Result<Self, GainError> {
        for &z in &singletons {
            if !(0.0..=1.0).contains(&z) {
                return Err(GainError::OutOfRange {
                    field: "singletons",
                    value: z,
                    expected: "a fraction of [k1-min, k1-max] in [0, 1]",
                });
            }
        }
        let consequents =
            std::array::from_fn(|a| std::array::from_fn(|b| singletons[rules.0[a][b].index()]));
        Ok(Self {
            rules,
            singletons,
            consequents,
        })
    }

    /// The rule table.
    pub fn rules(&self) -> &RuleTable {
        &self.rules
    }

    /// The output singletons (fractions of the gain range, VS … VL).
    pub fn singletons(&self) -> &[f64; TERMS] {
        &self.singletons
    }

    /// All 25 firing strengths `w_ab = μ_a(x)·μ_b(y)` (dense; for inspection and tests).
    pub fn firing_strengths(&self, x: f64, y: f64) -> [[f64; TERMS]; TERMS] {
        let (mx, my) = (
            UniformPartition::memberships(x),
            UniformPartition::memberships(y),
        );
        std::array::from_fn(|a| std::array::from_fn(|b| mx[a] * my[b]))
    }

    /// Normalised gain `u(x, y) ∈ [0, 1]`: the weighted average
    /// `Σ_ab μ_a(x)μ_b(y)·z_ab / Σ_ab μ_a(x)μ_b(y)` over all 25 rules, lane-wise and branch-free.
    ///
    /// At most two terms of each input are non-zero ([`UniformPartition::memberships_lanes`]);
    /// the others contribute exact zeros, so this is the ≤ 4-rule sum evaluated densely (no
    /// index depends on the data). The denominator `(Σμ_a)(Σμ_b)` is 1 up to rounding.
    #[inline]
    pub fn eval<T: Lane>(&self, x: T, y: T) -> T {
        let mx = UniformPartition::memberships_lanes(x);
        let my = UniformPartition::memberships_lanes(y);
        let zero = T::lit(0.0);
        let mut num = zero;
        for (ma, row) in mx.iter().zip(&self.consequents) {
            let mut inner = zero;
            for (mb, &z) in my.iter().zip(row) {
                inner = inner + *mb * T::lit(z);
            }
            num = num + *ma * inner;
        }
        let sum = |m: &[T; TERMS]| m.iter().fold(zero, |acc, &v| acc + v);
        let den = sum(&mx) * sum(&my);
        let u = T::lit(1.0).min(zero.max(num / den));
        // Σw > 0 analytically; the select only guards a degenerate future change.
        T::select(den.gt(zero), u, T::lit(self.singletons[0]))
    }

    /// The same surface as a MATLAB zero-order Sugeno system (inputs `s`, `sdot` on [−1, 1],
    /// output `k1` as a fraction on [0, 1]), e.g. to open it in MATLAB's Fuzzy Logic Designer.
    pub fn to_sugeno_system(&self) -> SugenoSystem {
        SugenoSystem::from_table(&self.rules, &self.singletons)
    }
}

/// Where the normalised gain surface `u(x, y)` comes from.
#[derive(Clone, Debug, PartialEq)]
pub enum GainSurface {
    /// The built-in 5×5 table.
    Table(TableScheduler),
    /// A two-input zero-order Sugeno system read from a MATLAB `.fis` file. It receives the
    /// normalised inputs `x = s/S`, `y = ṡ/D` (clamped to the ranges the file declares) and its
    /// constant outputs are fractions of the gain range in [0, 1].
    Fis(SugenoSystem),
}

impl GainSurface {
    /// Normalised gain in [0, 1] at normalised inputs `(x, y)`, lane-wise: the table densely
    /// over lanes; a `.fis` system (general membership shapes and rule bases) lane by lane.
    #[inline]
    pub fn eval<T: Lane>(&self, x: T, y: T) -> T {
        match self {
            GainSurface::Table(t) => t.eval(x, y),
            GainSurface::Fis(f) => T::from_lanes(|k| f.eval2(x.lane(k), y.lane(k)).clamp(0.0, 1.0)),
        }
    }
}

/// The per-joint K1 scheduler `k1_i = F(s_i, ṡ_i; S_i, D_i) ∈ [k1_min,i, k1_max,i]`.
///
/// ```text
/// x = sat(s/S),  y = sat(ṡ/D),  k1 = k1_min + (k1_max − k1_min)·u(x, y)
/// ```
/// (for a `.fis` surface the clamp is the file's declared input range).
#[derive(Clone, Debug, PartialEq)]
pub struct FuzzyGainScheduler {
    surface: GainSurface,
    /// 1/S, 1/D, k1_min and k1_max − k1_min per joint.
    per_joint: SchedulerConstants<[f64; DOF]>,
    /// The same, all joints in lanes.
    joints: SchedulerConstants<Joints>,
}

impl FuzzyGainScheduler {
    /// Builds the scheduler. `s_universe` = S (rad, > 0), `s_dot_universe` = D (rad/s, > 0),
    /// `0 ≤ k1_min ≤ k1_max` (rad/s²). A `.fis` surface must have 2 inputs and outputs in [0, 1].
    pub fn new(
        surface: GainSurface,
        s_universe: &[f64; DOF],
        s_dot_universe: &[f64; DOF],
        k1_min: &[f64; DOF],
        k1_max: &[f64; DOF],
    ) -> Result<Self, GainError> {
        gains::positive("s-universe", s_universe)?;
        gains::positive("s-dot-universe", s_dot_universe)?;
        gains::nonnegative("k1-min", k1_min)?;
        gains::nonnegative("k1-max", k1_max)?;
        for i in 0..DOF {
            if k1_min[i] > k1_max[i] {
                return Err(GainError::K1RangeInverted {
                    joint: i + 1,
                    k1_min: k1_min[i],
                    k1_max: k1_max[i],
                });
            }
        }
        if let GainSurface::Fis(fis) = &surface {
            fis.check_normalized_scheduler(&format!("fis '{}'", fis.name))?;
        }
        let per_joint = SchedulerConstants {
            inv_s: gains::reciprocal(s_universe),
            inv_d: gains::reciprocal(s_dot_universe),
            k1_min: *k1_min,
            k1_span: std::array::from_fn(|i| k1_max[i] - k1_min[i]),
        };
        Ok(Self {
            surface,
            joints: per_joint.spread(&AllJoints),
            per_joint,
        })
    }

    /// The normalised surface.
    pub fn surface(&self) -> &GainSurface {
        &self.surface
    }

    /// Scheduled `k1` (rad/s²) of joint `i` (0-based) for `s` (rad) and measured `ṡ` (rad/s).
    /// Always in `[k1_min,i, k1_max,i]`.
    #[inline]
    pub fn k1(&self, i: usize, s: f64, s_dot: f64) -> f64 {
        self.k1_lanes(&self.constants(&OneJoint(i)), s, s_dot)
    }

    /// [`Self::k1`] for all joints at once (in lanes, one dispatch on the surface kind).
    #[inline]
    pub fn k1_all(&self, s: &[f64; DOF], s_dot: &[f64; DOF]) -> [f64; DOF] {
        joint_array(self.k1_lanes(&self.joints, joints(s), joints(s_dot)))
    }

    /// The constants of all joints in lanes.
    pub(crate) fn joint_constants(&self) -> &SchedulerConstants<Joints> {
        &self.joints
    }

    /// The per-joint constants spread over lanes as `how` says.
    pub(crate) fn constants<T, S: Spread<T>>(&self, how: &S) -> SchedulerConstants<T> {
        self.per_joint.spread(how)
    }

    /// `k1 = k1_min + (k1_max − k1_min)·u(s/S, ṡ/D)` lane-wise, with the constants `c` of the
    /// joint (or joints) each lane holds.
    #[inline(always)]
    pub(crate) fn k1_lanes<T: Lane>(&self, c: &SchedulerConstants<T>, s: T, s_dot: T) -> T {
        let u = self.surface.eval(s * c.inv_s, s_dot * c.inv_d);
        c.k1_min + c.k1_span * u
    }
}

impl SchedulerConstants<[f64; DOF]> {
    /// The per-joint constants spread over lanes as `how` says.
    fn spread<T, S: Spread<T>>(&self, how: &S) -> SchedulerConstants<T> {
        SchedulerConstants {
            inv_s: how.spread(&self.inv_s),
            inv_d: how.spread(&self.inv_d),
            k1_min: how.spread(&self.k1_min),
            k1_span: how.spread(&self.k1_span),
        }
    }
}

/// The scheduler's per-joint constants over lanes (see [`FuzzyGainScheduler::constants`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct SchedulerConstants<T> {
    inv_s: T,
    inv_d: T,
    k1_min: T,
    k1_span: T,
}
