//! Descriptive statistics of a sample and the percentile-bootstrap confidence interval of a
//! mean: what the campaign summary reports per controller, grid point and metric.

use rand::{RngExt, SeedableRng, rngs::Xoshiro256PlusPlus};
use serde::Serialize;

/// Mean, standard deviation and quantiles of the present values of one metric.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Stats {
    /// Number of values (runs where the metric was computed).
    pub n: usize,
    /// Arithmetic mean; `None` if n = 0.
    pub mean: Option<f64>,
    /// Sample standard deviation (divisor n − 1); `None` if n < 2.
    pub std: Option<f64>,
    /// Smallest value.
    pub min: Option<f64>,
    /// 5 % quantile (linear interpolation between order statistics, Hyndman–Fan type 7).
    pub q05: Option<f64>,
    /// Median.
    pub q50: Option<f64>,
    /// 95 % quantile.
    pub q95: Option<f64>,
    /// Largest value.
    pub max: Option<f64>,
}

/// The p-quantile (0 ≤ p ≤ 1) of ascending `sorted` values by linear interpolation between order
/// statistics: h = (n − 1)·p, Q = x⌊h⌋ + (h − ⌊h⌋)(x⌊h⌋+1 − x⌊h⌋) (numpy's default, R's type 7).
pub fn quantile(sorted: &[f64], p: f64) -> Option<f64> {
    if sorted.is_empty() {
        return None;
    }
    let h = (sorted.len() - 1) as f64 * p.clamp(0.0, 1.0);
    let lo = h.floor() as usize;
    let hi = (lo + 1).min(sorted.len() - 1);
    let frac = h - lo as f64;
    // exact order statistics need no interpolation (and 0 × ∞ must not make a NaN)
    if frac == 0.0 || sorted[lo] == sorted[hi] {
        return Some(sorted[lo]);
    }
    Some(sorted[lo] + frac * (sorted[hi] - sorted[lo]))
}

impl Stats {
    /// Statistics of `values` (NaN-free; the caller drops missing values).
    pub fn of(values: &[f64]) -> Stats {
        let n = values.len();
        let mut sorted = values.to_vec();
        sorted.sort_by(f64::total_cmp);
        let mean = (n > 0).then(|| mean(values));
        let std = (n > 1).then(|| {
            let m = mean.unwrap_or(0.0);
            (values.iter().map(|v| (v - m) * (v - m)).sum::<f64>() / (n - 1) as f64).sqrt()
        });
        Stats {
            n,
            mean,
            std,
            min: sorted.first().copied(),
            q05: quantile(&sorted, 0.05),
            q50: quantile(&sorted, 0.5),
            q95: quantile(&sorted, 0.95),
            max: sorted.last().copied(),
        }
    }
}

fn mean(values: &[f64]) -> f64 {
    values.iter().sum::<f64>() / values.len() as f64
}

/// A paired difference d_r = a_r − b_r over the replicates where both runs have the metric.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PairedDifference {
    /// Number of pairs.
    pub n: usize,
    /// Mean difference; `None` if n = 0.
    pub mean: Option<f64>,
    /// Median difference.
    pub median: Option<f64>,
    /// Lower end of the 95 % percentile-bootstrap interval of the mean; `None` if n < 2.
    pub ci_low: Option<f64>,
    /// Upper end of that interval.
    pub ci_high: Option<f64>,
    /// Fraction of pairs with a < b (for error and chattering metrics: "a is better").
    pub a_lower_fraction: Option<f64>,
}

/// Number of bootstrap resamples of the mean.
pub const DEFAULT_BOOTSTRAP_RESAMPLES: usize = 2000;

impl PairedDifference {
    /// The paired difference of `d` (already a − b), with `resamples` bootstrap resamples drawn
    /// from a generator seeded by `seed` (deterministic for a given input order).
    pub fn of(d: &[f64], resamples: usize, seed: u64) -> PairedDifference {
        let n = d.len();
        let mut sorted = d.to_vec();
        sorted.sort_by(f64::total_cmp);
        let (ci_low, ci_high) = if n > 1 && resamples > 0 {
            let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
            let mut means: Vec<f64> = (0..resamples)
                .map(|_| (0..n).map(|_| d[rng.random_range(0..n)]).sum::<f64>() / n as f64)
                .collect();
            means.sort_by(f64::total_cmp);
            (quantile(&means, 0.025), quantile(&means, 0.975))
        } else {
            (None, None)
        };
        PairedDifference {
            n,
            mean: (n > 0).then(|| mean(d)),
            median: quantile(&sorted, 0.5),
            ci_low,
            ci_high,
            a_lower_fraction: (n > 0)
                .then(|| d.iter().filter(|&&x| x < 0.0).count() as f64 / n as f64),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand_distr::{Distribution, Normal};

    #[test]
    fn stats_of_an_arithmetic_sequence_match_the_closed_form() {
        // 0, 1, …, 100: mean 50, sample variance n(n+1)/12 with n = 101, type-7 quantiles 5/50/95
        let v: Vec<f64> = (0..=100).rev().map(f64::from).collect();
        let s = Stats::of(&v);
        assert_eq!(s.n, 101);
        assert_eq!(s.mean, Some(50.0));
        assert!((s.std.unwrap() - (101.0f64 * 102.0 / 12.0).sqrt()).abs() < 1e-12);
        assert_eq!((s.q05, s.q50, s.q95), (Some(5.0), Some(50.0), Some(95.0)));
        assert_eq!((s.min, s.max), (Some(0.0), Some(100.0)));
        // an infinite value next to the quantile does not make it NaN
        assert_eq!(quantile(&[0.5, 1.0, f64::INFINITY], 0.5), Some(1.0));
        // interpolation: [1, 2, 3, 4] at p = 0.05 is 1 + 0.15
        assert!((quantile(&[1.0, 2.0, 3.0, 4.0], 0.05).unwrap() - 1.15).abs() < 1e-15);
    }

    #[test]
    fn degenerate_samples_give_missing_not_zero() {
        let s = Stats::of(&[]);
        assert_eq!((s.n, s.mean, s.std, s.q50), (0, None, None, None));
        let one = Stats::of(&[3.0]);
        assert_eq!((one.mean, one.std, one.q05), (Some(3.0), None, Some(3.0)));
        let d = PairedDifference::of(&[0.5], 100, 1);
        assert_eq!((d.ci_low, d.ci_high), (None, None));
    }

    #[test]
    fn bootstrap_interval_matches_the_normal_theory_interval() {
        // d ~ N(μ = −0.3, σ = 2), n = 4000: the 95 % interval of the mean is μ̂ ± 1.96 σ̂/√n;
        // the percentile bootstrap must agree to a few per cent of its width.
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(7);
        let normal = Normal::new(-0.3, 2.0).unwrap();
        let d: Vec<f64> = (0..4000).map(|_| normal.sample(&mut rng)).collect();
        let p = PairedDifference::of(&d, 4000, 11);
        let s = Stats::of(&d);
        let half = 1.96 * s.std.unwrap() / (d.len() as f64).sqrt();
        let (lo, hi) = (p.ci_low.unwrap(), p.ci_high.unwrap());
        assert!(
            (lo - (s.mean.unwrap() - half)).abs() < 0.05 * 2.0 * half,
            "{lo}"
        );
        assert!(
            (hi - (s.mean.unwrap() + half)).abs() < 0.05 * 2.0 * half,
            "{hi}"
        );
        assert!(lo < -0.3 + 3.0 * half && hi > -0.3 - 3.0 * half);
        // the a < b share of N(−0.3, 2) is Φ(0.15) ≈ 0.5596
        assert!((p.a_lower_fraction.unwrap() - 0.5596).abs() < 0.03);
        // deterministic for a seed
        assert_eq!(p, PairedDifference::of(&d, 4000, 11));
    }
}
