//! Zero-order Takagi–Sugeno scheduler of K1: normalisation, inference and the per-joint gain range.

use super::fis::SugenoSystem;
use super::membership::{TERMS, UniformPartition};
use super::rules::RuleTable;
use crate::DOF;
use crate::gains::{self, GainError};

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

    /// Normalised gain `u(x, y) ∈ [0, 1]`, evaluating only the ≤ 4 rules that can fire.
    ///
    /// With `(k, [μ_k, μ_{k+1}])` the active pair of each input, the weighted average is
    /// `Σ_ab μ_a(x)μ_b(y)·z_ab / Σ_ab μ_a(x)μ_b(y)` over a ∈ {k_x, k_x+1}, b ∈ {k_y, k_y+1};
    /// the denominator `(μ_kx + μ_kx+1)(μ_ky + μ_ky+1)` is that sum (1 up to rounding).
    #[inline]
    pub fn eval(&self, x: f64, y: f64) -> f64 {
        let (ka, [a0, a1]) = UniformPartition::activation(x);
        let (kb, [b0, b1]) = UniformPartition::activation(y);
        let (r0, r1) = (&self.consequents[ka], &self.consequents[ka + 1]);
        let num = a0 * (b0 * r0[kb] + b1 * r0[kb + 1]) + a1 * (b0 * r1[kb] + b1 * r1[kb + 1]);
        let den = (a0 + a1) * (b0 + b1);
        // Σw = 1 analytically; the guard only protects against a degenerate future change.
        if den > 0.0 {
            (num / den).clamp(0.0, 1.0)
        } else {
            self.singletons[0]
        }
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
    /// Normalised gain in [0, 1] at normalised inputs `(x, y)`.
    #[inline]
    pub fn eval(&self, x: f64, y: f64) -> f64 {
        match self {
            GainSurface::Table(t) => t.eval(x, y),
            GainSurface::Fis(f) => f.eval2(x, y).clamp(0.0, 1.0),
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
    inv_s: [f64; DOF],
    inv_d: [f64; DOF],
    k1_min: [f64; DOF],
    k1_span: [f64; DOF],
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
        Ok(Self {
            surface,
            inv_s: gains::reciprocal(s_universe),
            inv_d: gains::reciprocal(s_dot_universe),
            k1_min: *k1_min,
            k1_span: std::array::from_fn(|i| k1_max[i] - k1_min[i]),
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
        let u = self.surface.eval(s * self.inv_s[i], s_dot * self.inv_d[i]);
        self.k1_min[i] + self.k1_span[i] * u
    }

    /// [`Self::k1`] for all joints at once (one dispatch on the surface kind).
    #[inline]
    pub fn k1_all(&self, s: &[f64; DOF], s_dot: &[f64; DOF]) -> [f64; DOF] {
        let x: [f64; DOF] = std::array::from_fn(|i| s[i] * self.inv_s[i]);
        let y: [f64; DOF] = std::array::from_fn(|i| s_dot[i] * self.inv_d[i]);
        let u: [f64; DOF] = match &self.surface {
            GainSurface::Table(t) => std::array::from_fn(|i| t.eval(x[i], y[i])),
            GainSurface::Fis(f) => std::array::from_fn(|i| f.eval2(x[i], y[i]).clamp(0.0, 1.0)),
        };
        std::array::from_fn(|i| self.k1_min[i] + self.k1_span[i] * u[i])
    }
}
