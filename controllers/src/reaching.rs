//! The per-joint reaching band Δ_i of a sliding-mode law: the smallest |s_i| outside which the
//! reaching terms dominate the lumped uncertainty (docs/controllers.md §1–§3, docs/metrics.md).
//!
//! With `|δ_i| ≤ d̄_i` the closed loop of every law here has `s_i ṡ_i < 0` whenever
//! `k1_i·sw(|s_i|; φ_i) + k2_i·|s_i| > d̄_i`, so `|s_i|` enters and keeps the band
//! `|s_i| ≤ Δ_i`, where Δ_i solves `k1_i·sw(Δ_i; φ_i) + k2_i·Δ_i = d̄_i` (for `sat` inside the
//! layer this is `Δ_i = d̄_i/(k1_i/φ_i + k2_i)`). In a sampled loop the surface is only kept
//! to within the change one sample of switching causes, so Δ_i is floored at that: `k1_i·T`
//! for SMC (s in rad/s) and `β_i·(k1_i·T)^{γ_i}` for NTSM/FGSTSM (s in rad). FGSTSM uses its
//! guaranteed gain k1_min. Δ_i is in the units of that law's s.

use crate::{ControllerConfig, DOF, Switching};

/// Why a law has no finite reaching band on a joint.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NoBand {
    /// The law has no sliding variable (computed torque, the open-loop laws).
    NoSlidingVariable,
    /// `k1_i ≤ d̄_i` and `k2_i = 0`: the reaching terms never dominate the bound.
    GainsBelowBound,
}

/// Δ_i per joint (units of the law's s), or why there is none. `d_bar` in rad/s², `sample_period`
/// T in s.
pub fn reaching_band(
    config: &ControllerConfig,
    d_bar: &[f64; DOF],
    sample_period: f64,
) -> [Result<f64, NoBand>; DOF] {
    let (k1, k2, switching, phi, floor): (
        [f64; DOF],
        [f64; DOF],
        Switching,
        [f64; DOF],
        [f64; DOF],
    ) = match config {
        ControllerConfig::ComputedTorque(_)
        | ControllerConfig::ZeroTorque(_)
        | ControllerConfig::GravityCompensation(_) => {
            return [Err(NoBand::NoSlidingVariable); DOF];
        }
        ControllerConfig::Smc(g) => (
            g.k1,
            g.k2,
            g.switching,
            g.phi,
            g.k1.map(|k| k * sample_period),
        ),
        ControllerConfig::Ntsm(g) => (
            g.k1,
            g.k2,
            g.switching,
            g.phi,
            std::array::from_fn(|i| g.beta[i] * (g.k1[i] * sample_period).powf(g.gamma[i])),
        ),
        ControllerConfig::Fgstsm(g) => (
            g.k1_min,
            g.k2,
            g.switching,
            g.phi,
            std::array::from_fn(|i| g.beta[i] * (g.k1_min[i] * sample_period).powf(g.gamma[i])),
        ),
    };
    std::array::from_fn(|i| {
        solve_band(k1[i], k2[i], switching, phi[i], d_bar[i]).map(|b| b.max(floor[i]))
    })
}

/// Solves `k1·sw(Δ; φ) + k2·Δ = d̄` for Δ ≥ 0 by bisection (the left side is nondecreasing).
fn solve_band(k1: f64, k2: f64, switching: Switching, phi: f64, d_bar: f64) -> Result<f64, NoBand> {
    let inv_phi = if switching.uses_width() {
        1.0 / phi
    } else {
        0.0
    };
    let reach = |delta: f64| k1 * switching.eval(delta, inv_phi) + k2 * delta;
    if d_bar <= 0.0 {
        return Ok(0.0);
    }
    if k2 <= 0.0 && k1 <= d_bar {
        return Err(NoBand::GainsBelowBound);
    }
    // Bracket: grow hi until the reaching terms exceed d̄.
    let mut hi = if switching.uses_width() { phi } else { 1.0 };
    let mut guard = 0;
    while reach(hi) < d_bar && guard < 2000 {
        hi *= 2.0;
        guard += 1;
    }
    if reach(hi) < d_bar {
        return Err(NoBand::GainsBelowBound);
    }
    let mut lo = 0.0;
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if reach(mid) < d_bar {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Ok(hi)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Law, Preset, SmcGains};

    #[test]
    fn sat_band_inside_the_layer_is_the_closed_form() {
        // k1/φ + k2 = 405 s⁻¹ (the tuned SMC), d̄ small enough to stay inside the layer.
        let mut g = SmcGains::tuned();
        g.k1 = [40.0; DOF];
        g.phi = [0.1; DOF];
        g.k2 = [5.0; DOF];
        let cfg = ControllerConfig::Smc(g);
        let band = reaching_band(&cfg, &[4.05; DOF], 1e-6);
        for b in band {
            assert!((b.unwrap() - 4.05 / 405.0).abs() < 1e-12);
        }
    }

    #[test]
    fn sgn_band_is_the_sample_floor_when_k1_dominates_and_grows_past_it() {
        let cfg = ControllerConfig::preset(Law::Smc, Preset::Paper); // sgn, k1 = 19…, k2 = 7…
        let band = reaching_band(&cfg, &[1.0; DOF], 1e-3);
        assert!((band[0].unwrap() - 19.0e-3).abs() < 1e-15);
        // d̄ above k1: k1 + k2 Δ = d̄ ⇒ Δ = (d̄ − k1)/k2 = (40 − 19)/7 = 3.
        let band = reaching_band(&cfg, &[40.0; DOF], 1e-3);
        assert!((band[0].unwrap() - 3.0).abs() < 1e-9);
    }

    #[test]
    fn computed_torque_has_no_band_and_weak_gains_without_k2_have_none() {
        let cfg = ControllerConfig::preset(Law::ComputedTorque, Preset::Paper);
        assert!(
            reaching_band(&cfg, &[1.0; DOF], 1e-3)
                .iter()
                .all(|b| *b == Err(NoBand::NoSlidingVariable))
        );
        let mut g = SmcGains::paper();
        g.k2 = [0.0; DOF];
        let band = reaching_band(&ControllerConfig::Smc(g), &[100.0; DOF], 1e-3);
        assert_eq!(band[0], Err(NoBand::GainsBelowBound));
    }
}
