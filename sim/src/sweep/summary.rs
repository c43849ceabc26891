//! The campaign summary: per controller and grid point the statistics of every metric and the
//! failure rate, and the paired differences of the headline metrics with bootstrap intervals;
//! computed from the rows of `runs.csv` alone, so a resumed, merged or sharded campaign gives
//! the same `summary.json` as one uninterrupted run.

use std::collections::BTreeMap;

use serde::{Serialize, Serializer};

use super::columns::HEADLINE_METRICS;
use super::runs::{ParamValue, RunRow, RunStatus, RunTable};
use super::stats::{PairedDifference, Stats};

impl Serialize for ParamValue {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            ParamValue::Number(v) => s.serialize_f64(*v),
            ParamValue::Text(t) => s.serialize_str(t),
        }
    }
}

/// A grid axis as the outputs describe it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct GridAxisInfo {
    /// Column name.
    pub name: String,
    /// Scenario key path it sets.
    pub path: String,
    /// `set`, `scale` or `add`.
    pub mode: String,
    /// Its values, in order.
    pub values: Vec<ParamValue>,
}

/// A Monte Carlo axis as the outputs describe it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RandomAxisInfo {
    /// Name (column stem).
    pub name: String,
    /// Scenario key path it sets.
    pub path: String,
    /// The distribution, e.g. `uniform(0.8, 1.2)`, with mode and bounds.
    pub distribution: String,
    /// Its columns in `runs.csv` (one per drawn number).
    pub columns: Vec<String>,
}

/// A compared controller.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ControllerInfo {
    /// Label (CSV `controller` cell).
    pub label: String,
    /// Law name.
    pub law: String,
}

/// What a campaign is: everything the outputs say about the spec.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CampaignInfo {
    /// Campaign name.
    pub name: String,
    /// One-line description.
    pub description: String,
    /// Base scenario (origin).
    pub scenario: String,
    /// Robot name.
    pub robot: String,
    /// Simulated duration of every run (s).
    pub duration_s: f64,
    /// Spec seed.
    pub seed: u64,
    /// Replicates per grid point R.
    pub replicates: u64,
    /// Grid axes (their product is the grid).
    pub grid: Vec<GridAxisInfo>,
    /// Monte Carlo axes.
    pub random: Vec<RandomAxisInfo>,
    /// Controllers in order.
    pub controllers: Vec<ControllerInfo>,
    /// Paired differences `[a, b]` (a − b) by label.
    pub pairs: Vec<[String; 2]>,
    /// Bootstrap resamples.
    pub bootstrap: usize,
}

impl CampaignInfo {
    /// Number of grid points G (1 without grid axes).
    pub fn grid_points(&self) -> u64 {
        self.grid.iter().map(|a| a.values.len() as u64).product()
    }

    /// Number of samples G·R.
    pub fn samples(&self) -> u64 {
        self.grid_points() * self.replicates
    }

    /// Per-axis value indices of grid point `g` (row-major: the first axis varies slowest).
    pub fn grid_indices(&self, g: u64) -> Vec<usize> {
        let mut rest = g;
        let mut out = vec![0; self.grid.len()];
        for (k, axis) in self.grid.iter().enumerate().rev() {
            let n = axis.values.len() as u64;
            out[k] = (rest % n) as usize;
            rest /= n;
        }
        out
    }

    /// The grid axes' values at grid point `g`.
    pub fn grid_values(&self, g: u64) -> Vec<ParamValue> {
        self.grid_indices(g)
            .iter()
            .zip(&self.grid)
            .map(|(&i, a)| a.values[i].clone())
            .collect()
    }
}

/// One controller's statistics in a group of runs.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ControllerGroup {
    /// Label.
    pub label: String,
    /// Law.
    pub law: String,
    /// Runs in the group.
    pub runs: usize,
    /// Runs that did not complete (diverged or integrator failure).
    pub failures: usize,
    /// failures / runs; `None` if there are no runs.
    pub failure_rate: Option<f64>,
    /// Runs per status.
    pub statuses: BTreeMap<String, usize>,
    /// Statistics of every metric over the completed runs.
    pub metrics: BTreeMap<String, Stats>,
}

/// A paired comparison a − b in a group of runs.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PairGroup {
    /// Label a.
    pub a: String,
    /// Label b.
    pub b: String,
    /// Per headline metric, the difference over replicates where both completed.
    pub metrics: BTreeMap<String, PairedDifference>,
}

/// The statistics of one grid point (or of all of them pooled).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct GridGroup {
    /// Grid point index; `None` for the pool of all grid points.
    pub grid: Option<u64>,
    /// The grid axes' values (empty for the pool).
    pub values: Vec<ParamValue>,
    /// Per controller, in campaign order.
    pub controllers: Vec<ControllerGroup>,
    /// Paired differences, in campaign order.
    pub pairs: Vec<PairGroup>,
}

impl GridGroup {
    /// The group of controller `label`.
    pub fn controller(&self, label: &str) -> Option<&ControllerGroup> {
        self.controllers.iter().find(|c| c.label == label)
    }
}

/// `summary.json`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SweepSummary {
    /// Which program wrote it.
    pub written_by: String,
    /// The campaign.
    pub campaign: CampaignInfo,
    /// Runs the campaign (or this shard) consists of.
    pub runs_expected: u64,
    /// Runs present in `runs.csv`.
    pub runs_present: u64,
    /// Whether every expected run is present.
    pub complete: bool,
    /// Shard `[i, n]` (1-based) if this is one shard's output.
    pub shard: Option<[u64; 2]>,
    /// One group per grid point.
    pub groups: Vec<GridGroup>,
    /// All grid points pooled (only when there is more than one).
    pub pooled: Option<GridGroup>,
}

/// A stable 64-bit mix (splitmix64 finaliser) for deriving seeds from indices.
pub fn mix_seed(a: u64, b: u64) -> u64 {
    let mut z = a ^ b
        .wrapping_mul(0x9E37_79B9_7F4A_7C15)
        .wrapping_add(0x6A09_E667_F3BC_C909);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The statistics of `rows` (those of grid point `grid`, or all of them for `None`).
fn group(
    info: &CampaignInfo,
    table: &RunTable,
    rows: &[&RunRow],
    grid: Option<u64>,
    salt: u64,
) -> GridGroup {
    let controllers = info
        .controllers
        .iter()
        .map(|c| {
            let mine: Vec<_> = rows.iter().filter(|r| r.controller == c.label).collect();
            let completed: Vec<_> = mine
                .iter()
                .filter(|r| r.status == RunStatus::Completed)
                .collect();
            let mut statuses = BTreeMap::new();
            for r in &mine {
                *statuses.entry(r.status.name().to_string()).or_insert(0) += 1;
            }
            let metrics = table
                .metrics
                .iter()
                .enumerate()
                .map(|(k, name)| {
                    let v: Vec<f64> = completed.iter().filter_map(|r| r.metrics[k]).collect();
                    (name.clone(), Stats::of(&v))
                })
                .collect();
            let failures = mine.len() - completed.len();
            ControllerGroup {
                label: c.label.clone(),
                law: c.law.clone(),
                runs: mine.len(),
                failures,
                failure_rate: (!mine.is_empty()).then(|| failures as f64 / mine.len() as f64),
                statuses,
                metrics,
            }
        })
        .collect();
    let pairs = info
        .pairs
        .iter()
        .enumerate()
        .map(|(p, [a, b])| {
            // pair by sample: the same plant, disturbance and noise for both controllers
            let value = |label: &str, k: usize| -> BTreeMap<u64, f64> {
                rows.iter()
                    .filter(|r| r.controller == label && r.status == RunStatus::Completed)
                    .filter_map(|r| r.metrics[k].map(|v| (r.sample, v)))
                    .collect()
            };
            let metrics = HEADLINE_METRICS
                .iter()
                .filter_map(|(name, _)| table.metrics.iter().position(|m| m == name))
                .map(|k| {
                    let va = value(a, k);
                    let vb = value(b, k);
                    let d: Vec<f64> = va
                        .iter()
                        .filter_map(|(s, x)| vb.get(s).map(|y| x - y))
                        .collect();
                    let seed = mix_seed(mix_seed(info.seed, salt), mix_seed(p as u64, k as u64));
                    (
                        table.metrics[k].clone(),
                        PairedDifference::of(&d, info.bootstrap, seed),
                    )
                })
                .collect();
            PairGroup {
                a: a.clone(),
                b: b.clone(),
                metrics,
            }
        })
        .collect();
    GridGroup {
        grid,
        values: grid.map_or_else(Vec::new, |g| info.grid_values(g)),
        controllers,
        pairs,
    }
}

/// The summary of `table` (sorted or not: every statistic is order-independent given the
/// sample keys) for `info`; `expected` runs make it complete.
pub fn summarise(
    info: &CampaignInfo,
    table: &RunTable,
    expected: u64,
    shard: Option<[u64; 2]>,
) -> SweepSummary {
    let mut sorted = table.clone();
    let order: Vec<String> = info.controllers.iter().map(|c| c.label.clone()).collect();
    sorted.sort(&order);
    let g = info.grid_points();
    // rows bucketed by grid point once (not one pass over every row per grid point)
    let mut by_grid: BTreeMap<u64, Vec<&RunRow>> = BTreeMap::new();
    for r in &sorted.rows {
        by_grid.entry(r.grid).or_default().push(r);
    }
    let groups = (0..g)
        .map(|i| {
            let rows = by_grid.get(&i).map_or(&[][..], Vec::as_slice);
            group(info, &sorted, rows, Some(i), i)
        })
        .collect();
    let all: Vec<&RunRow> = sorted.rows.iter().collect();
    let pooled = (g > 1).then(|| group(info, &sorted, &all, None, u64::MAX));
    SweepSummary {
        written_by: concat!("sim ", env!("CARGO_PKG_VERSION")).into(),
        campaign: info.clone(),
        runs_expected: expected,
        runs_present: table.rows.len() as u64,
        complete: table.rows.len() as u64 == expected,
        shard,
        groups,
        pooled,
    }
}

/// Compact number for tables (`output::fmt_num`), the missing mark for `None`.
fn fmt(v: Option<f64>) -> String {
    v.map_or_else(
        || crate::output::MISSING.to_string(),
        crate::output::fmt_num,
    )
}

/// `metrics.md`: per grid point, the headline metrics per controller (median [5 %, 95 %]) and
/// the failure rate, and the paired differences with their 95 % bootstrap intervals.
pub fn summary_markdown(s: &SweepSummary) -> String {
    let c = &s.campaign;
    let mut out = format!(
        "# Campaign `{}`\n\n{}\n\nBase scenario {}, robot `{}`, {} grid point(s) × {} \
         replicate(s) × {} controller(s) = {} runs ({} present{}). Cells: median [5 %, 95 %] \
         over completed runs; failure = diverged or integrator failure; paired differences \
         a − b over the samples where both completed, mean [95 % bootstrap interval], \
         `a<b` = share of samples where a is lower.\n",
        c.name,
        c.description,
        c.scenario,
        c.robot,
        c.grid_points(),
        c.replicates,
        c.controllers.len(),
        s.runs_expected,
        s.runs_present,
        if s.complete { "" } else { ", INCOMPLETE" },
    );
    for axis in &c.random {
        out.push_str(&format!(
            "\n- random `{}`: {}",
            axis.path, axis.distribution
        ));
    }
    if !c.random.is_empty() {
        out.push('\n');
    }
    let headline: Vec<&(&str, &str)> = HEADLINE_METRICS.iter().collect();
    let mut groups: Vec<&GridGroup> = s.groups.iter().collect();
    if let Some(p) = &s.pooled {
        groups.push(p);
    }
    for g in groups {
        let title = match g.grid {
            None => "All grid points pooled".to_string(),
            Some(_) => {
                let v: Vec<String> = c
                    .grid
                    .iter()
                    .zip(&g.values)
                    .map(|(a, v)| format!("{} = {v}", a.name))
                    .collect();
                if v.is_empty() {
                    "Results".to_string()
                } else {
                    v.join(", ")
                }
            }
        };
        out.push_str(&format!("\n## {title}\n\n"));
        let mut head = vec!["controller".to_string(), "runs".into(), "failure".into()];
        head.extend(headline.iter().map(|(_, label)| label.to_string()));
        out.push_str(&format!("| {} |\n", head.join(" | ")));
        out.push_str(&format!("|{}\n", "---|".repeat(head.len())));
        for cg in &g.controllers {
            let mut cells = vec![
                cg.label.clone(),
                cg.runs.to_string(),
                cg.failure_rate.map_or(crate::output::MISSING.into(), |f| {
                    format!("{:.1} %", 100.0 * f)
                }),
            ];
            for (name, _) in &headline {
                cells.push(match cg.metrics.get(*name) {
                    Some(st) if st.n > 1 => {
                        format!("{} [{}, {}]", fmt(st.q50), fmt(st.q05), fmt(st.q95))
                    }
                    Some(st) => fmt(st.q50),
                    None => crate::output::MISSING.into(),
                });
            }
            out.push_str(&format!("| {} |\n", cells.join(" | ")));
        }
        for pg in &g.pairs {
            out.push_str(&format!(
                "\n`{}` − `{}`:\n\n| metric | n | mean [95 % CI] | median | a<b |\n|---|---|---|---|---|\n",
                pg.a, pg.b
            ));
            for (name, label) in &headline {
                if let Some(d) = pg.metrics.get(*name) {
                    let ci = match (d.ci_low, d.ci_high) {
                        (Some(lo), Some(hi)) => format!(" [{}, {}]", fmt(Some(lo)), fmt(Some(hi))),
                        _ => String::new(),
                    };
                    out.push_str(&format!(
                        "| {label} | {} | {}{ci} | {} | {} |\n",
                        d.n,
                        fmt(d.mean),
                        fmt(d.median),
                        d.a_lower_fraction
                            .map_or(crate::output::MISSING.into(), |f| format!(
                                "{:.0} %",
                                100.0 * f
                            )),
                    ));
                }
            }
        }
    }
    out
}
