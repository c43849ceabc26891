//! Validation of per-joint gain vectors, and the error that names the offending field and joint.

use crate::DOF;

/// A gain configuration that cannot be used. Joint numbers are 1-based (joint 1 = base).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum GainError {
    /// A value is NaN or infinite.
    #[error("`{field}` of joint {joint} is {value}, expected a finite number")]
    NotFinite {
        /// Config key (kebab-case, as in TOML).
        field: &'static str,
        /// 1-based joint number.
        joint: usize,
        /// The rejected value.
        value: f64,
    },
    /// A gain that must be ≥ 0 is negative.
    #[error("`{field}` of joint {joint} is {value}, expected a gain ≥ 0")]
    Negative {
        /// Config key.
        field: &'static str,
        /// 1-based joint number.
        joint: usize,
        /// The rejected value.
        value: f64,
    },
    /// A quantity that must be > 0 (boundary width, universe, β, Λ, …) is ≤ 0.
    #[error("`{field}` of joint {joint} is {value}, expected a value > 0")]
    NotPositive {
        /// Config key.
        field: &'static str,
        /// 1-based joint number.
        joint: usize,
        /// The rejected value.
        value: f64,
    },
    /// The NTSM exponent γ is outside the open interval (1, 2).
    #[error(
        "`gamma` of joint {joint} is {value}, expected 1 < γ < 2 (γ ≤ 1 loses finite-time \
         sliding, γ ≥ 2 makes the equivalent control singular)"
    )]
    GammaOutOfRange {
        /// 1-based joint number.
        joint: usize,
        /// The rejected value.
        value: f64,
    },
    /// The fuzzy gain range is empty.
    #[error("joint {joint}: `k1-min` = {k1_min} exceeds `k1-max` = {k1_max}")]
    K1RangeInverted {
        /// 1-based joint number.
        joint: usize,
        /// Lower end of the scheduled range (rad/s²).
        k1_min: f64,
        /// Upper end of the scheduled range (rad/s²).
        k1_max: f64,
    },
    /// A fuzzy system read from a `.fis` file cannot serve as the K1 scheduler.
    #[error("fuzzy scheduler: {0}")]
    Fis(#[from] crate::fuzzy::FisError),
    /// A scalar parameter is outside its admissible interval.
    #[error("`{field}` is {value}, expected {expected}")]
    OutOfRange {
        /// Config key.
        field: &'static str,
        /// The rejected value.
        value: f64,
        /// Human-readable admissible range.
        expected: &'static str,
    },
}

/// Rejects NaN/∞ in any joint.
pub(crate) fn finite(field: &'static str, v: &[f64; DOF]) -> Result<(), GainError> {
    for (i, &x) in v.iter().enumerate() {
        if !x.is_finite() {
            return Err(GainError::NotFinite {
                field,
                joint: i + 1,
                value: x,
            });
        }
    }
    Ok(())
}

/// Requires every joint finite and ≥ 0.
pub(crate) fn nonnegative(field: &'static str, v: &[f64; DOF]) -> Result<(), GainError> {
    finite(field, v)?;
    for (i, &x) in v.iter().enumerate() {
        if x < 0.0 {
            return Err(GainError::Negative {
                field,
                joint: i + 1,
                value: x,
            });
        }
    }
    Ok(())
}

/// Requires every joint finite and > 0.
pub(crate) fn positive(field: &'static str, v: &[f64; DOF]) -> Result<(), GainError> {
    finite(field, v)?;
    for (i, &x) in v.iter().enumerate() {
        if x <= 0.0 {
            return Err(GainError::NotPositive {
                field,
                joint: i + 1,
                value: x,
            });
        }
    }
    Ok(())
}

/// Requires every γ_i ∈ (1, 2).
pub(crate) fn gamma_in_range(v: &[f64; DOF]) -> Result<(), GainError> {
    finite("gamma", v)?;
    for (i, &x) in v.iter().enumerate() {
        if !(x > 1.0 && x < 2.0) {
            return Err(GainError::GammaOutOfRange {
                joint: i + 1,
                value: x,
            });
        }
    }
    Ok(())
}

/// Requires a finite scalar inside `(lo, hi)` (open) — used for ρ, T and τ_f.
pub(crate) fn scalar_in_open(
    field: &'static str,
    value: f64,
    lo: f64,
    hi: f64,
    expected: &'static str,
) -> Result<(), GainError> {
    if value.is_finite() && value > lo && value < hi {
        Ok(())
    } else {
        Err(GainError::OutOfRange {
            field,
            value,
            expected,
        })
    }
}

/// Validates the switching function and, if it uses it, the per-joint width φ.
pub(crate) fn switching(sw: crate::Switching, phi: &[f64; DOF]) -> Result<(), GainError> {
    if let crate::Switching::Pow(rho) = sw {
        scalar_in_open("switching.pow", rho, 0.0, 1.0, "0 < ρ < 1")?;
    }
    if sw.uses_width() {
        positive("phi", phi)
    } else {
        finite("phi", phi)
    }
}

/// Elementwise reciprocal (for precomputed `1/φ`, `1/(βγ)`); 0 stays 0 (never used then).
pub(crate) fn reciprocal(v: &[f64; DOF]) -> [f64; DOF] {
    v.map(|x| if x == 0.0 { 0.0 } else { 1.0 / x })
}
