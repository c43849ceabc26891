//! Sample construction: sample s = g·R + r is the base scenario with grid point g's values and
//! replicate r's Monte Carlo draws applied, seeded by (spec seed, r) only, so a sample is the
//! same whatever thread, shard or order runs it, and grid points share their replicates' draws
//! (common random numbers along every grid axis as well as across controllers).

use rand::{SeedableRng, rngs::Xoshiro256PlusPlus};
use rand_distr::{Distribution as _, LogNormal, Normal, Uniform};
use toml::Value;

use super::runs::ParamValue;
use super::spec::{Campaign, Distribution, OutsidePolicy, RandomAxis, Target, write_target};
use super::summary::mix_seed;
use super::toml_path::{ApplyMode, as_number, map_numbers};
use crate::SimError;
use crate::config::Scenario;

/// Salt of the Monte Carlo draw generator (distinct from the scenario noise seeds).
const DRAW_SALT: u64 = 0x6472_6177_7300_0001;
/// Salt of the scenario seed of a replicate.
const SEED_SALT: u64 = 0x7365_6564_0000_0002;

/// One sample, ready to simulate.
#[derive(Clone, Debug)]
pub struct SamplePlan {
    /// Sample index s.
    pub sample: u64,
    /// Grid point g.
    pub grid: u64,
    /// Replicate r.
    pub replicate: u64,
    /// Parameter cells, in the order of [`Campaign::param_columns`].
    pub params: Vec<ParamValue>,
    /// The validated scenario (controllers in `compare`).
    pub scenario: Scenario,
}

fn draw_one(d: &Distribution, rng: &mut Xoshiro256PlusPlus) -> Value {
    match d {
        Distribution::Uniform { low, high } if low == high => Value::Float(*low),
        Distribution::Uniform { low, high } => {
            Value::Float(Uniform::new_inclusive(*low, *high).map_or(*low, |u| u.sample(rng)))
        }
        Distribution::Normal { mean, std } => {
            Value::Float(Normal::new(*mean, *std).map_or(*mean, |n| n.sample(rng)))
        }
        Distribution::LogNormal { mu, sigma } => {
            Value::Float(LogNormal::new(*mu, *sigma).map_or(mu.exp(), |n| n.sample(rng)))
        }
        Distribution::Choice(values) => {
            let i = (rand::Rng::next_u64(rng) % values.len() as u64) as usize;
            values[i].clone()
        }
    }
}

/// One admissible draw of `axis` (bounds and outside policy applied).
fn admissible_draw(
    axis: &RandomAxis,
    rng: &mut Xoshiro256PlusPlus,
) -> Result<Value, (Value, String)> {
    let [lo, hi] = axis.bounds;
    let inside = |x: f64| lo.is_none_or(|l| x >= l) && hi.is_none_or(|h| x <= h);
    for _ in 0..super::spec::MAX_RESAMPLES {
        let v = draw_one(&axis.distribution, rng);
        let Some(x) = as_number(&v) else {
            return Ok(v);
        };
        if inside(x) {
            return Ok(v);
        }
        match axis.outside {
            OutsidePolicy::Error => {
                return Err((
                    v,
                    format!(
                        "the draw is outside the admissible range [{}, {}]; set `outside = \
                         \"clip\"` or `\"resample\"` to keep draws admissible",
                        lo.map_or("−∞".into(), |v| v.to_string()),
                        hi.map_or("∞".into(), |v| v.to_string())
                    ),
                ));
            }
            OutsidePolicy::Clip => {
                let c = x
                    .max(lo.unwrap_or(f64::NEG_INFINITY))
                    .min(hi.unwrap_or(f64::INFINITY));
                return Ok(Value::Float(c));
            }
            OutsidePolicy::Resample => {}
        }
    }
    Err((
        Value::String("…".into()),
        format!(
            "{} draws in a row fell outside the admissible range",
            super::spec::MAX_RESAMPLES
        ),
    ))
}

/// `current` with its i-th number combined with `draws[i]` by `mode`.
fn combine(current: &Value, draws: &[Value], mode: ApplyMode) -> Result<Value, String> {
    let mut it = draws.iter();
    let mut bad = false;
    let combined = map_numbers(current, &mut |x| {
        let d = it.next().and_then(as_number).unwrap_or_else(|| {
            bad = true;
            0.0
        });
        match mode {
            ApplyMode::Set => d,
            ApplyMode::Scale => x * d,
            ApplyMode::Add => x + d,
        }
    });
    if bad {
        return Err("elementwise draws must be numbers, one per number at the path".into());
    }
    combined.ok_or_else(|| format!("the path holds {current}, not numbers"))
}

impl Campaign {
    /// Builds and validates every sample in `samples` (in parallel on the current rayon pool),
    /// so no run starts from a campaign with an invalid sample.
    ///
    /// # Errors
    /// The first invalid sample's error (see [`Campaign::sample`]).
    pub fn check_samples(&self, samples: &[u64]) -> Result<(), SimError> {
        use rayon::prelude::*;
        samples
            .par_iter()
            .try_for_each(|&s| self.sample(s).map(|_| ()))
    }

    /// Sets up the base scenario's simulation and builds every controller once, so an error
    /// that would hit every sample (an unreadable `.fis` file, an unstable explicit substep
    /// count) is reported before anything runs; a set-up failure of a single drawn sample is
    /// recorded as that sample's result instead.
    ///
    /// # Errors
    /// The set-up error, naming the spec.
    pub fn check_setup(&self) -> Result<(), SimError> {
        let origin = format!("{} (base scenario with [set])", self.origin);
        let scenario = Scenario::from_toml_table_for(
            self.base.clone(),
            &origin,
            &self.info.name,
            self.base_dir.as_deref(),
            self.robot,
        )?;
        let sim = crate::simulate::Simulation::new(&scenario)?;
        for run in &scenario.compare {
            sim.build_controller(run)?;
        }
        Ok(())
    }

    /// Number of samples G·R.
    pub fn samples(&self) -> u64 {
        self.info.samples()
    }

    /// Builds and validates sample `s`.
    ///
    /// # Errors
    /// [`SimError::InvalidValue`] naming the spec, the sample, the axis and its values when the
    /// sample is not a valid scenario (for example a draw that makes a mass ≤ 0 without
    /// `min`/`outside` keeping it admissible).
    pub fn sample(&self, s: u64) -> Result<SamplePlan, SimError> {
        let r_count = self.info.replicates;
        let (g, r) = (s / r_count, s % r_count);
        let mut table = self.base.clone();
        let mut params = Vec::new();
        let mut applied: Vec<String> = Vec::new();
        let fail = |what: &str, value: String, reason: String| SimError::InvalidValue {
            file: self.origin.clone(),
            key: format!("{what} (sample {s}: grid point {g}, replicate {r})"),
            value,
            reason,
        };
        for (k, (axis, &i)) in self.grid.iter().zip(&self.info.grid_indices(g)).enumerate() {
            let v = &axis.values[i];
            for target in &axis.targets {
                write_target(&mut table, target, axis.mode, v).map_err(|e| {
                    fail(&format!("grid[{}] {}", k + 1, axis.name), v.to_string(), e)
                })?;
            }
            params.push(super::spec::param_value(v));
            applied.push(format!("{} = {v}", axis.name));
        }
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(mix_seed(self.info.seed ^ DRAW_SALT, r));
        for (k, axis) in self.random.iter().enumerate() {
            let what = format!("random[{}] {}", k + 1, axis.name);
            let mut draws = Vec::with_capacity(axis.draws);
            for _ in 0..axis.draws {
                draws.push(
                    admissible_draw(axis, &mut rng)
                        .map_err(|(v, reason)| fail(&what, v.to_string(), reason))?,
                );
            }
            let value = if axis.elementwise {
                // one draw per number at the path, in order, combined with each target's own
                // value (every controller table keeps its own gains)
                let targets: Vec<Target> = match &axis.target {
                    Target::Controller { path, labels } => labels
                        .iter()
                        .map(|l| Target::Controller {
                            path: path.clone(),
                            labels: vec![l.clone()],
                        })
                        .collect(),
                    t => vec![t.clone()],
                };
                let mut last = Value::Boolean(false);
                for target in &targets {
                    let current = super::spec::read_target(&table, target)
                        .cloned()
                        .ok_or_else(|| {
                            fail(&what, "(missing)".into(), "no value at the path".into())
                        })?;
                    let combined = combine(&current, &draws, axis.mode)
                        .map_err(|reason| fail(&what, format!("{draws:?}"), reason))?;
                    write_target(&mut table, target, ApplyMode::Set, &combined)
                        .map_err(|e| fail(&what, combined.to_string(), e))?;
                    last = combined;
                }
                last
            } else {
                let v = &draws[0];
                write_target(&mut table, &axis.target, axis.mode, v)
                    .map_err(|e| fail(&what, v.to_string(), e))?;
                v.clone()
            };
            params.extend(draws.iter().map(super::spec::param_value));
            applied.push(format!("{} = {value}", axis.name));
        }
        let seed = if r_count == 1 {
            self.base_seed << 1
        } else {
            mix_seed(self.info.seed ^ SEED_SALT, r)
        };
        // TOML integers are i64 and the scenario's seed is unsigned: keep 63 bits
        table.insert("seed".into(), Value::Integer((seed >> 1) as i64));
        let origin = format!("{} sample {s}", self.origin);
        let scenario = Scenario::from_toml_table_for(
            table,
            &origin,
            &self.info.name,
            self.base_dir.as_deref(),
            self.robot,
        )
        .map_err(|e| {
            fail(
                "sample",
                if applied.is_empty() {
                    "(no axes)".into()
                } else {
                    applied.join("; ")
                },
                e.to_string(),
            )
        })?;
        Ok(SamplePlan {
            sample: s,
            grid: g,
            replicate: r,
            params,
            scenario,
        })
    }
}
