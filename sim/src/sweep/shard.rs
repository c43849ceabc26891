//! `sim sweep merge DIR…`: the shard outputs of one campaign merged into exactly the outputs an
//! unsharded run gives (the same sorted `runs.csv`, the same `summary.json`).

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use super::output::{finish_outputs, prepare_sweep_dir};
use super::runner::SweepOptions;
use super::runs::RunTable;
use super::spec::Campaign;
use super::summary::SweepSummary;
use crate::SimError;
use crate::config::RobotName;

/// What `campaign.json` of an output folder says.
struct ShardDir {
    dir: PathBuf,
    fingerprint: String,
    shard: Option<(u64, u64)>,
    spec: String,
    robot: Option<String>,
}

fn bad(dir: &Path, message: String) -> SimError {
    SimError::Parse {
        file: dir.join("campaign.json").display().to_string(),
        message,
    }
}

fn read_shard_dir(dir: &Path) -> Result<ShardDir, SimError> {
    let path = dir.join("campaign.json");
    let text = std::fs::read_to_string(&path).map_err(|source| SimError::Read {
        path: path.clone(),
        source,
    })?;
    let v: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| bad(dir, format!("not JSON: {e}")))?;
    let field = |k: &str| {
        v.get(k)
            .and_then(|x| x.as_str())
            .map(String::from)
            .ok_or_else(|| bad(dir, format!("no `{k}`")))
    };
    let shard = match v.get("shard") {
        None | Some(serde_json::Value::Null) => None,
        Some(serde_json::Value::Array(a))
            if a.len() == 2
                && a[0].as_u64().is_some_and(|i| i >= 1)
                && a[1].as_u64().is_some_and(|n| Some(n) >= a[0].as_u64()) =>
        {
            Some((a[0].as_u64().unwrap_or(1), a[1].as_u64().unwrap_or(1)))
        }
        Some(other) => {
            return Err(bad(
                dir,
                format!("`shard` is {other}; expected null or [I, N] with 1 ≤ I ≤ N"),
            ));
        }
    };
    Ok(ShardDir {
        dir: dir.to_path_buf(),
        fingerprint: field("fingerprint")?,
        shard,
        spec: field("spec")?,
        robot: v
            .get("robot_override")
            .and_then(|x| x.as_str())
            .map(String::from),
    })
}

/// Merges the shard folders `dirs` into `out`.
///
/// # Errors
/// [`SimError::Parse`] naming the folder when shards belong to different campaigns, repeat,
/// are missing or incomplete, or two hold the same run; I/O errors.
pub fn merge(
    dirs: &[PathBuf],
    out: &Path,
    plots: bool,
    force: bool,
) -> Result<SweepSummary, SimError> {
    let first = dirs.first().ok_or_else(|| SimError::InvalidValue {
        file: "command line".into(),
        key: "DIR".into(),
        value: "(none)".into(),
        reason: "name at least one shard folder".into(),
    })?;
    let shards: Vec<ShardDir> = dirs
        .iter()
        .map(|d| read_shard_dir(d))
        .collect::<Result<_, _>>()?;
    let head = read_shard_dir(first)?;
    let robot = match &head.robot {
        None => None,
        Some(name) => Some(
            RobotName::resolve(name, None)
                .map_err(|e| bad(first, format!("the recorded robot: {e}")))?,
        ),
    };
    let campaign = Campaign::load(&head.spec, robot).map_err(|e| {
        bad(
            first,
            format!(
                "the campaign's spec `{}` (recorded here) cannot be loaded: {e}",
                head.spec
            ),
        )
    })?;
    let fingerprint = campaign.fingerprint();
    let mut seen_shards = BTreeSet::new();
    let n_of = head.shard.map_or(1, |(_, n)| n);
    for s in &shards {
        if s.fingerprint != fingerprint {
            return Err(bad(
                &s.dir,
                format!(
                    "fingerprint {} is not that of campaign `{}` as its spec {} reads now \
                     ({fingerprint}): another campaign, spec version or program version",
                    s.fingerprint, campaign.info.name, head.spec
                ),
            ));
        }
        let (i, n) = s.shard.unwrap_or((1, 1));
        if n != n_of {
            return Err(bad(
                &s.dir,
                format!("shard {i}/{n} does not split like the others (/{n_of})"),
            ));
        }
        if !seen_shards.insert(i) {
            return Err(bad(&s.dir, format!("shard {i}/{n} is given twice")));
        }
    }
    let missing: Vec<u64> = (1..=n_of).filter(|i| !seen_shards.contains(i)).collect();
    if !missing.is_empty() {
        return Err(bad(
            first,
            format!("shards {missing:?} of {n_of} are missing; merge needs every shard"),
        ));
    }
    let params = campaign.param_columns();
    let mut table = RunTable {
        params: params.clone(),
        metrics: campaign.metric_columns.clone(),
        rows: Vec::new(),
    };
    let mut keys = BTreeSet::new();
    for s in &shards {
        let path = s.dir.join("runs.csv");
        let (t, _) = RunTable::read(&path, &params, &campaign.metric_columns)?;
        let row_error = |message: String| SimError::Parse {
            file: path.display().to_string(),
            message,
        };
        super::runner::check_rows(&t, &campaign, s.shard, &path)?;
        let expected = super::runner::shard_samples(campaign.samples(), s.shard).count()
            * campaign.info.controllers.len();
        if t.rows.len() != expected {
            return Err(row_error(format!(
                "the shard is incomplete: {} of {expected} runs (rerun its `sim sweep … \
                 --shard` command to resume it)",
                t.rows.len()
            )));
        }
        for row in t.rows {
            if !keys.insert(row.key()) {
                return Err(bad(
                    &s.dir,
                    format!(
                        "run (sample {}, `{}`) is in two shards",
                        row.sample, row.controller
                    ),
                ));
            }
            table.rows.push(row);
        }
    }
    let expected = campaign.samples() * campaign.info.controllers.len() as u64;
    let _lock = super::output::DirLock::take(out)?;
    prepare_sweep_dir(&campaign, out, None, force)?;
    let opts = SweepOptions {
        plots,
        ..SweepOptions::default()
    };
    finish_outputs(&campaign, out, table, expected, &opts, true)
}
