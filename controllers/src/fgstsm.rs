//! Fuzzy gain-scheduled terminal sliding-mode control (FGSTSM): NTSM whose K1 is scheduled per joint (docs/controllers.md §3).
//!
//! ```text
//! s   = e + B ⊙ sig(ė, Γ)                                  (rad)
//! ṡ_f = a·ṡ_f[k−1] + (1−a)·(s[k] − s[k−1])/T,  a = e^{−T/τ_f}   (measured, rad/s)
//! k1_i = F(s_i, ṡ_f,i; S_i, D_i) ∈ [k1_min,i, k1_max,i]
//! τ   = M̂(q)·[q̈_d + (BΓ)⁻¹ ⊙ sig(ė, 2−Γ) + k1 ⊙ sw(s; φ) + K2 ⊙ s] + ĥ(q, q̇)
//! ```
//!
//! ṡ is measured (filtered backward difference of the computed s), not the model prediction
//! `−ψ(K1 sw + K2 s)`, which always has `s·ṡ ≤ 0` and would never fire the "moving away →
//! large gain" rules. k1 enters only as a multiplier of sw(s), so every NTSM conclusion holds
//! whenever `k1_min,i > d̄_i`.

use std::path::PathBuf;

use serde::{Deserialize, Serialize};

use crate::fuzzy::{
    FuzzyGainScheduler, GainSurface, RuleTable, SchedulerConstants, TERMS, TableScheduler,
};
use crate::gains::{self, GainError};
use crate::lane::{AllJoints, Joints, Lane, Spread, joint_array, joints};
use crate::linearizing::linearizing_torque;
use crate::ntsm::{
    DEFAULT_SAMPLE_PERIOD, PAPER_BETA, PAPER_GAMMA, PAPER_K1_REF, PAPER_K2, Regularization,
    SurfaceConstants, TerminalSurface, tuned_phi, validate_terminal,
};
use crate::smc::TUNED_K1;
use crate::{Controller, ControllerSignals, DOF, Dynamics, JointState, Reference, Switching};

/// Default time constant τ_f of the ṡ filter (s).
pub const DEFAULT_S_DOT_TIME_CONSTANT: f64 = 5e-3;

/// Filtered backward difference of the sliding variable, per joint (docs/controllers.md §3 "Source of ṡ").
///
/// `ṡ_f[k] = a·ṡ_f[k−1] + (1−a)·(s[k] − s[k−1])/T` with `a = exp(−T/τ_f)`; the first sample
/// gives `ṡ_f[0] = 0` (`s[−1] = s[0]`). This is controller state: [`Self::reset`] it per run.
#[derive(Clone, Debug, PartialEq)]
pub struct SDotFilter<T = f64> {
    a: f64,
    inv_t: f64,
    previous: [T; DOF],
    value: [T; DOF],
    primed: bool,
}

impl<T: Lane> SDotFilter<T> {
    /// Filter for sample period `sample_period` = T (s) and time constant `time_constant` = τ_f
    /// (s); both must be > 0 (validated by the controller configs). Over lanes, every lane is
    /// one run's filter (all primed by the same first sample).
    pub fn new(sample_period: f64, time_constant: f64) -> Self {
        Self {
            a: (-sample_period / time_constant).exp(),
            inv_t: 1.0 / sample_period,
            previous: [T::lit(0.0); DOF],
            value: [T::lit(0.0); DOF],
            primed: false,
        }
    }

    /// Feeds `s[k]` and returns `ṡ_f[k]` (units of s per second).
    #[inline]
    pub fn update(&mut self, s: &[T; DOF]) -> &[T; DOF] {
        if !self.primed {
            self.previous = *s;
            self.primed = true;
        }
        let (a, b, inv_t) = (T::lit(self.a), T::lit(1.0 - self.a), T::lit(self.inv_t));
        for ((v, &si), &prev) in self.value.iter_mut().zip(s).zip(&self.previous) {
            *v = a * *v + b * (si - prev) * inv_t;
        }
        self.previous = *s;
        &self.value
    }

    /// The latest estimate.
    pub fn value(&self) -> &[T; DOF] {
        &self.value
    }

    /// Forgets the history (ṡ_f = 0, next sample primes s[−1]).
    pub fn reset(&mut self) {
        self.previous = [T::lit(0.0); DOF];
        self.value = [T::lit(0.0); DOF];
        self.primed = false;
    }
}

fn default_s_universe() -> [f64; DOF] {
    [0.05; DOF]
}
fn default_s_dot_universe() -> [f64; DOF] {
    [0.5; DOF]
}
fn default_time_constant() -> f64 {
    DEFAULT_S_DOT_TIME_CONSTANT
}
fn default_sample_period() -> f64 {
    DEFAULT_SAMPLE_PERIOD
}
fn default_singletons() -> [f64; TERMS] {
    crate::fuzzy::DEFAULT_SINGLETONS
}

/// Gains of the FGSTSM law. TOML keys (kebab-case): `beta`, `gamma`, `k2`, `switching`, `phi`,
/// `regularization` (default `"off"`), `sample-period` (default 0.001 s), `k1-min`, `k1-max`,
/// `s-universe` (default 0.05 rad), `s-dot-universe` (default 0.5 rad/s),
/// `s-dot-time-constant` (default 0.005 s), `rules` (default: docs/controllers.md's table), `singletons`
/// (default `[0, 0.25, 0.5, 0.75, 1]`) and `fis-file` (optional; replaces `rules`/`singletons`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case", deny_unknown_fields)]
pub struct FgstsmGains {
    /// Surface coefficient β per joint (rad^{1−γ}·s^γ, > 0).
    pub beta: [f64; DOF],
    /// Surface exponent γ per joint (1 < γ < 2).
    pub gamma: [f64; DOF],
    /// Proportional reaching gain K2 per joint (1/s², ≥ 0).
    pub k2: [f64; DOF],
    /// Switching function `sw`.
    pub switching: Switching,
    /// Width φ of `sw` per joint (rad, > 0 unless `sgn`).
    pub phi: [f64; DOF],
    /// Regularisation of `sig(ė, 2−γ)` near ė = 0.
    #[serde(default)]
    pub regularization: Regularization,
    /// Controller sample period T (s, > 0): the ṡ difference quotient and `Regularization::Auto`.
    #[serde(default = "default_sample_period")]
    pub sample_period: f64,
    /// Lower end of the scheduled K1 per joint (rad/s², ≥ 0).
    pub k1_min: [f64; DOF],
    /// Upper end of the scheduled K1 per joint (rad/s², ≥ `k1_min`).
    pub k1_max: [f64; DOF],
    /// Universe S of s per joint (rad, > 0): the scheduler sees `sat(s/S)`.
    #[serde(default = "default_s_universe")]
    pub s_universe: [f64; DOF],
    /// Universe D of ṡ per joint (rad/s, > 0): the scheduler sees `sat(ṡ/D)`.
    #[serde(default = "default_s_dot_universe")]
    pub s_dot_universe: [f64; DOF],
    /// Time constant τ_f of the ṡ filter (s, > 0).
    #[serde(default = "default_time_constant")]
    pub s_dot_time_constant: f64,
    /// Rule table (rows s, columns ṡ, terms NB … PB).
    #[serde(default)]
    pub rules: RuleTable,
    /// Output singletons VS … VL as fractions of `[k1_min, k1_max]` (each in [0, 1]).
    #[serde(default = "default_singletons")]
    pub singletons: [f64; TERMS],
    /// Optional MATLAB `.fis` file (2 inputs `s/S`, `ṡ/D`; constant outputs in [0, 1]) that
    /// replaces `rules` and `singletons`. Relative paths are resolved by the caller (see
    /// `ControllerConfig::resolve_paths`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fis_file: Option<PathBuf>,
}

impl FgstsmGains {
    /// The paper's FGSTSM (reproduction): β, γ, K2 of docs/controllers.md §4, `tanh(S)` (φ = 1 rad), no
    /// regularisation; paper-like gain range `k1_min = 0.25·k1_ref`, `k1_max = k1_ref` with
    /// k1_ref = (19, 16, 18, 18, 18, 18) rad/s², so the scheduler never has more authority than
    /// the SMC. Guaranteed tolerance only `d̄ < k1_min ≈ 4–4.75 rad/s²` (docs/controllers.md §3).
    /// Scheduler defaults: S = 0.05 rad, D = 0.5 rad/s, τ_f = 5 ms, docs/controllers.md's table.
    pub fn paper() -> Self {
        Self {
            beta: PAPER_BETA,
            gamma: PAPER_GAMMA,
            k2: PAPER_K2,
            switching: Switching::Tanh,
            phi: [1.0; DOF],
            regularization: Regularization::Off,
            sample_period: DEFAULT_SAMPLE_PERIOD,
            k1_min: PAPER_K1_REF.map(|k| 0.25 * k),
            k1_max: PAPER_K1_REF,
            s_universe: default_s_universe(),
            s_dot_universe: default_s_dot_universe(),
            s_dot_time_constant: DEFAULT_S_DOT_TIME_CONSTANT,
            rules: RuleTable::default(),
            singletons: default_singletons(),
            fis_file: None,
        }
    }

    /// Corrected FGSTSM with the same maximum authority as `NtsmGains::tuned`.
    ///
    /// * Surface, φ, ε and K2 as `NtsmGains::tuned` (φ = 0.01 rad on joints 1–3, ε auto).
    /// * `k1_max = 1.25·d̄` for τ̄ = (2.5, 2.5, 2.5, 0.25, 0.25, 0.25) N·m ([`crate::TUNED_K1`]):
    ///   docs/controllers.md's robust range `k1_max = 3·k1_min` (§3) with `k1_min = 1.25·d̄(τ̄/3)`. Scaling
    ///   k1_min up to 1.25·d̄(τ̄) instead would triple the peak switching torque past the UR5
    ///   limits on the N1 start. Every NTSM guarantee thus holds at all times for τ̄/3 and, while
    ///   the scheduler is at k1_max, for τ̄.
    /// * Universes scaled to the layer as in docs/controllers.md §3: `S_i = 5φ_i`, `D_i = S_i/0.1 s`.
    ///
    /// Fair comparison (docs/controllers.md §5): fixed-gain `NtsmGains::tuned` is FGSTSM at k1 = k1_max.
    pub fn tuned() -> Self {
        Self::tuned_for(&TUNED_K1)
    }

    /// [`Self::tuned`] designed for another model: `k1_max` = 1.25·d̄ of that model (rad/s²);
    /// k1_min, φ and the universes follow from it by the same rules.
    pub fn tuned_for(k1_max: &[f64; DOF]) -> Self {
        let phi = tuned_phi(k1_max);
        Self {
            switching: Switching::Tanh,
            phi,
            regularization: Regularization::Auto,
            k1_min: k1_max.map(|k| k / 3.0),
            k1_max: *k1_max,
            s_universe: phi.map(|p| 5.0 * p),
            s_dot_universe: phi.map(|p| 50.0 * p),
            ..Self::paper()
        }
    }

    /// Robust range from a disturbance bound: `k1_min = margin·d̄`, `k1_max = ratio·k1_min`
    /// (docs/controllers.md §3: margin 1.25, ratio 3). `d_bar` in rad/s², e.g. from
    /// [`crate::acceleration_bound`].
    pub fn with_robust_range(mut self, d_bar: &[f64; DOF], margin: f64, ratio: f64) -> Self {
        self.k1_min = d_bar.map(|d| margin * d);
        self.k1_max = self.k1_min.map(|k| ratio * k);
        self
    }

    /// Checks every field (β > 0, γ ∈ (1, 2), K2 ≥ 0, φ > 0, 0 ≤ k1_min ≤ k1_max, S, D > 0,
    /// τ_f > 0, T > 0, singletons in [0, 1]); does not read `fis-file`.
    pub fn validate(&self) -> Result<(), GainError> {
        validate_terminal(
            &self.beta,
            &self.gamma,
            &self.k2,
            self.switching,
            &self.phi,
            &self.regularization,
            self.sample_period,
        )?;
        gains::scalar_in_open(
            "s-dot-time-constant",
            self.s_dot_time_constant,
            0.0,
            f64::INFINITY,
            "τ_f > 0 (s)",
        )?;
        let table = TableScheduler::new(self.rules, self.singletons)?;
        FuzzyGainScheduler::new(
            GainSurface::Table(table),
            &self.s_universe,
            &self.s_dot_universe,
            &self.k1_min,
            &self.k1_max,
        )?;
        Ok(())
    }

    /// The scheduler these gains describe, with the given surface (use
    /// [`Self::table_surface`] for the built-in table).
    pub fn scheduler(&self, surface: GainSurface) -> Result<FuzzyGainScheduler, GainError> {
        FuzzyGainScheduler::new(
            surface,
            &self.s_universe,
            &self.s_dot_universe,
            &self.k1_min,
            &self.k1_max,
        )
    }

    /// The built-in table surface from `rules` and `singletons`.
    pub fn table_surface(&self) -> Result<GainSurface, GainError> {
        Ok(GainSurface::Table(TableScheduler::new(
            self.rules,
            self.singletons,
        )?))
    }
}

/// FGSTSM controller over the believed model `M`.
#[derive(Clone, Debug)]
pub struct Fgstsm<M> {
    model: M,
    gains: FgstsmGains,
    surface: TerminalSurface,
    scheduler: FuzzyGainScheduler,
    filter: SDotFilter,
    joints: FgstsmConstants<Joints>,
    signals: ControllerSignals,
}

impl<M: Dynamics> Fgstsm<M> {
    /// Builds the controller with the built-in rule table (`gains.fis_file` must be `None`; use
    /// [`Self::with_surface`] for a `.fis` scheduler, or `ControllerConfig::build`, which reads
    /// the file).
    pub fn new(model: M, gains: FgstsmGains) -> Result<Self, GainError> {
        let surface = gains.table_surface()?;
        Self::with_surface(model, gains, surface)
    }

    /// Builds the controller with an explicit normalised gain surface (e.g. a `.fis` system).
    pub fn with_surface(
        model: M,
        gains: FgstsmGains,
        surface: GainSurface,
    ) -> Result<Self, GainError> {
        gains.validate()?;
        let scheduler = gains.scheduler(surface)?;
        let terminal = TerminalSurface::new(
            &gains.beta,
            &gains.gamma,
            &gains.regularization,
            gains.sample_period,
        );
        let filter = SDotFilter::new(gains.sample_period, gains.s_dot_time_constant);
        let joints = FgstsmConstants::new(&gains, &terminal).spread(&AllJoints);
        Ok(Self {
            model,
            joints,
            gains,
            surface: terminal,
            scheduler,
            filter,
            signals: ControllerSignals::default(),
        })
    }

    /// The gains in use.
    pub fn gains(&self) -> &FgstsmGains {
        &self.gains
    }

    /// The K1 scheduler.
    pub fn scheduler(&self) -> &FuzzyGainScheduler {
        &self.scheduler
    }

    /// Regularisation thresholds ε in use (rad/s; 0 where off).
    pub fn epsilon(&self) -> &[f64; DOF] {
        self.surface.epsilon()
    }
}

impl<M: Dynamics> Fgstsm<M> {
    /// s (rad) and the equivalent acceleration `q̈_d + (BΓ)⁻¹ sig(ė, 2−Γ)` (rad/s²), all
    /// joints at once in lanes.
    fn surface_and_equivalent(
        &self,
        state: &JointState,
        reference: &Reference,
    ) -> ([f64; DOF], [f64; DOF]) {
        let e: [f64; DOF] = std::array::from_fn(|i| reference.q[i] - state.q[i]);
        let ed: [f64; DOF] = std::array::from_fn(|i| reference.qd[i] - state.qd[i]);
        let (s, v_eq) =
            self.joints
                .surface_and_equivalent(joints(&e), joints(&ed), joints(&reference.qdd));
        (joint_array(s), joint_array(v_eq))
    }

    /// The scheduled k1 and the switching acceleration `k1 ⊙ sw(s) + K2 ⊙ s` (rad/s²) from (s, ṡ).
    fn switching(&self, s: &[f64; DOF], s_dot: &[f64; DOF]) -> ([f64; DOF], [f64; DOF]) {
        let (k1, v_sw) = self.joints.switching_acceleration(
            &self.scheduler,
            self.scheduler.joint_constants(),
            self.gains.switching,
            joints(s),
            joints(s_dot),
        );
        (joint_array(k1), joint_array(v_sw))
    }

    /// Schedules k1 from (s, ṡ) and returns τ = M̂(v_eq + k1 sw(s) + K2 s) + ĥ, writing the
    /// step's signals.
    fn finish(
        &self,
        state: &JointState,
        s: &[f64; DOF],
        s_dot: &[f64; DOF],
        v_eq: &[f64; DOF],
        signals: &mut ControllerSignals,
    ) -> [f64; DOF] {
        let (k1, v_sw) = self.switching(s, s_dot);
        (signals.k1, signals.s, signals.s_dot) = (k1, *s, *s_dot);
        linearizing_torque(&self.model, state, v_eq, &v_sw, signals)
    }
}

/// The FGSTSM law's constants of one joint or of all joints in lanes (the scheduler's own
/// constants are spread by the scheduler).
#[derive(Clone, Copy, Debug)]
pub(crate) struct FgstsmConstants<T> {
    surface: SurfaceConstants<T>,
    k2: T,
    inv_phi: T,
}

impl FgstsmConstants<[f64; DOF]> {
    /// The law's constants of `gains` (validated) over their `surface`.
    pub(crate) fn new(gains: &FgstsmGains, surface: &TerminalSurface) -> Self {
        Self {
            surface: *surface.per_joint(),
            k2: gains.k2,
            inv_phi: gains::reciprocal(&gains.phi),
        }
    }

    /// The per-joint constants spread over lanes as `how` says.
    pub(crate) fn spread<T, S: Spread<T>>(&self, how: &S) -> FgstsmConstants<T> {
        FgstsmConstants {
            surface: self.surface.spread(how),
            k2: how.spread(&self.k2),
            inv_phi: how.spread(&self.inv_phi),
        }
    }
}

impl<T: Lane> FgstsmConstants<T> {
    /// `(s, v_eq)`: the surface (rad) and `q̈_d + (βγ)⁻¹ sig_ε(ė, 2−γ)` (rad/s²).
    #[inline(always)]
    pub(crate) fn surface_and_equivalent(&self, e: T, ed: T, qdd: T) -> (T, T) {
        let (s, a) = self.surface.evaluate(e, ed);
        (s, qdd + a)
    }

    /// `(k1, v_sw)`: the scheduled gain `k1(s, ṡ)` and `k1·sw(s; φ) + k2·s` (rad/s²).
    #[inline(always)]
    pub(crate) fn switching_acceleration(
        &self,
        scheduler: &FuzzyGainScheduler,
        constants: &SchedulerConstants<T>,
        switching: Switching,
        s: T,
        s_dot: T,
    ) -> (T, T) {
        let k1 = scheduler.k1_lanes(constants, s, s_dot);
        (k1, k1 * switching.eval(s, self.inv_phi) + self.k2 * s)
    }
}

impl<M: Dynamics> Controller for Fgstsm<M> {
    fn name(&self) -> &str {
        "fgstsm"
    }

    /// One FGSTSM step. Signals: `s` (rad), `s_dot` (filtered, rad/s), `k1` (scheduled),
    /// `tau_equivalent = M̂(q̈_d + (BΓ)⁻¹ sig(ė, 2−Γ)) + ĥ`, `tau_switching = M̂(k1 sw(s) + K2 s)`.
    fn torque(&mut self, _t: f64, state: &JointState, reference: &Reference) -> [f64; DOF] {
        let (s, v_eq) = self.surface_and_equivalent(state, reference);
        let s_dot = *self.filter.update(&s);
        // `finish` with the signals written in place (no copy of them in and out)
        let (k1, v_sw) = self.switching(&s, &s_dot);
        let signals = &mut self.signals;
        (signals.k1, signals.s, signals.s_dot) = (k1, s, s_dot);
        linearizing_torque(&self.model, state, &v_eq, &v_sw, &mut self.signals)
    }

    /// Continuous-time form: the ṡ filter is the state `z` of a first-order low-pass of s,
    /// `ż = (s − z)/τ_f`, and `ṡ_f = (s − z)/τ_f` is the derivative of the low-passed s (the
    /// continuous counterpart of the filtered backward difference; docs/controllers.md §3).
    fn torque_continuous(
        &self,
        _t: f64,
        state: &JointState,
        reference: &Reference,
        z: &[f64; DOF],
        z_dot: &mut [f64; DOF],
        signals: &mut ControllerSignals,
    ) -> [f64; DOF] {
        let (s, v_eq) = self.surface_and_equivalent(state, reference);
        let inv_tf = 1.0 / self.gains.s_dot_time_constant;
        let s_dot: [f64; DOF] = std::array::from_fn(|i| (s[i] - z[i]) * inv_tf);
        *z_dot = s_dot;
        self.finish(state, &s, &s_dot, &v_eq, signals)
    }

    fn initial_continuous_state(&self, state: &JointState, reference: &Reference) -> [f64; DOF] {
        self.surface_and_equivalent(state, reference).0
    }

    fn signals(&self) -> &ControllerSignals {
        &self.signals
    }

    fn reset(&mut self) {
        self.filter.reset();
        self.signals = ControllerSignals::default();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn filter_starts_at_zero_and_converges_to_the_slope() {
        let (t, tau) = (1e-3, 5e-3);
        let mut f = SDotFilter::new(t, tau);
        assert_eq!(f.update(&[0.3; DOF]), &[0.0; DOF]);
        // A ramp s = 0.3 + 2t: after 10 τ_f the estimate is within e^{-10} of 2.
        let mut last = [0.0; DOF];
        for k in 1..=50 {
            last = *f.update(&[0.3 + 2.0 * k as f64 * t; DOF]);
        }
        assert!(last.iter().all(|&v| (v - 2.0).abs() < 2.0 * 1e-4));
        f.reset();
        assert_eq!(f.update(&[5.0; DOF]), &[0.0; DOF]);
    }
}
