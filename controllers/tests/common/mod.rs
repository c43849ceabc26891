//! Shared test fixtures: a coupled toy arm (test double for `Dynamics`) and a deterministic PRNG.
#![allow(dead_code)] // each test binary uses a different subset

use controllers::{DOF, Dynamics, spd_inverse};

/// A coupled 6-joint test double: `M(q)_ij = (1 + 0.2i)δ_ij + 0.1 cos(q_i − q_j)(1 − δ_ij)`
/// (diagonally dominant, hence SPD) and `h(q, q̇) = 9.81·sin(q) + 0.05·q̇⊙|q̇|`.
#[derive(Clone, Copy, Debug, Default)]
pub struct ToyArm;

impl Dynamics for ToyArm {
    fn mass_matrix_and_bias(&self, q: &[f64; DOF], qd: &[f64; DOF]) -> ([[f64; DOF]; DOF], [f64; DOF]) {
        let m = std::array::from_fn(|i| {
            std::array::from_fn(|j| if i == j { 1.0 + 0.2 * i as f64 } else { 0.1 * (q[i] - q[j]).cos() })
        });
        let h = std::array::from_fn(|i| 9.81 * q[i].sin() + 0.05 * qd[i] * qd[i].abs());
        (m, h)
    }
}

/// Plant acceleration `q̈ = M⁻¹(τ − h)` of any model.
pub fn forward_dynamics<D: Dynamics>(model: &D, q: &[f64; DOF], qd: &[f64; DOF], tau: &[f64; DOF]) -> [f64; DOF] {
    let (m, h) = model.mass_matrix_and_bias(q, qd);
    let inv = spd_inverse(&m).expect("test model is SPD");
    std::array::from_fn(|i| (0..DOF).map(|j| inv[i][j] * (tau[j] - h[j])).sum())
}

/// xorshift64* — deterministic pseudo-random numbers for property tests.
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Rng(seed.max(1))
    }
    /// Uniform in [lo, hi).
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let u = (self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 / (1u64 << 53) as f64;
        lo + (hi - lo) * u
    }
    pub fn vector(&mut self, lo: f64, hi: f64) -> [f64; DOF] {
        std::array::from_fn(|_| self.uniform(lo, hi))
    }
}
