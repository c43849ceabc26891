//! `sim sweep SPEC --slurm`: a Slurm job array whose tasks each run one shard of many samples
//! (never one simulation per task: scheduling costs tens of milliseconds to seconds per task),
//! and a merge job that starts when every task succeeded (`--dependency=afterok`).

use std::path::{Path, PathBuf};
use std::process::Command;

use super::output::prepare_sweep_dir;
use super::spec::Campaign;
use crate::SimError;

/// Slurm's default `MaxArraySize` (task ids 0 … 1000).
pub const DEFAULT_MAX_ARRAY_SIZE: u64 = 1001;
/// Default number of array tasks (capped by the samples and by `MaxArraySize`).
pub const DEFAULT_TASKS: u64 = 100;

/// Options of `--slurm`.
#[derive(Clone, Debug, Default)]
pub struct SlurmOptions {
    /// Array tasks (shards) N.
    pub tasks: Option<u64>,
    /// `--time` of each task (`[D-]HH:MM:SS` or minutes).
    pub time: Option<String>,
    /// `--partition`.
    pub partition: Option<String>,
    /// `--cpus-per-task` (threads of each shard).
    pub cpus_per_task: u32,
    /// Submit with `sbatch` after writing.
    pub submit: bool,
    /// Replace an output folder that holds something else (and remove old shards).
    pub force: bool,
    /// Draw the merged campaign's figures and report.
    pub plots: bool,
}

/// The scripts written.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SlurmPlan {
    /// Array tasks N.
    pub tasks: u64,
    /// Why N is smaller than asked, if it is.
    pub note: Option<String>,
    /// `slurm/array.sbatch`.
    pub array_script: PathBuf,
    /// `slurm/merge.sbatch`.
    pub merge_script: PathBuf,
    /// `slurm/submit.sh`.
    pub submit_script: PathBuf,
}

/// POSIX single-quoted `s`.
fn sh_quote(s: &str) -> String {
    format!("'{}'", s.replace('\'', r"'\''"))
}

fn invalid(key: &str, value: &str, reason: &str) -> SimError {
    SimError::InvalidValue {
        file: "command line".into(),
        key: key.into(),
        value: format!("{value:?}"),
        reason: reason.into(),
    }
}

/// `MaxArraySize` of the cluster (`scontrol show config`), or Slurm's default when that is
/// unavailable.
pub fn max_array_size() -> u64 {
    Command::new("scontrol")
        .args(["show", "config"])
        .output()
        .ok()
        .and_then(|o| String::from_utf8(o.stdout).ok())
        .and_then(|t| {
            t.lines()
                .find(|l| l.trim_start().starts_with("MaxArraySize"))
                .and_then(|l| l.split('=').nth(1))
                .and_then(|v| v.trim().parse().ok())
        })
        .unwrap_or(DEFAULT_MAX_ARRAY_SIZE)
}

/// Writes the job-array, merge and submit scripts for `campaign` into `dir/slurm/` (shards go
/// to `dir/shards/NNNNN/`, the merged outputs to `dir`), running `exe` (this program: it must
/// be on a file system the compute nodes share, as must `dir`).
///
/// # Errors
/// [`SimError::InvalidValue`] for a bad option; I/O errors.
pub fn write_slurm(
    campaign: &Campaign,
    dir: &Path,
    exe: &Path,
    opts: &SlurmOptions,
) -> Result<SlurmPlan, SimError> {
    if let Some(t) = &opts.time
        && (t.is_empty()
            || !t
                .chars()
                .all(|c| c.is_ascii_digit() || c == ':' || c == '-'))
    {
        return Err(invalid("--time", t, "expected minutes or [D-]HH:MM:SS"));
    }
    if let Some(p) = &opts.partition
        && (p.is_empty()
            || !p
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-' || c == ','))
    {
        return Err(invalid("--partition", p, "expected a partition name"));
    }
    let samples = campaign.samples();
    // every sample must be valid before anything is submitted
    campaign.check_samples(&(0..samples).collect::<Vec<_>>())?;
    let wanted = opts.tasks.unwrap_or(DEFAULT_TASKS.min(samples));
    if wanted == 0 {
        return Err(invalid("--tasks", "0", "expected at least one task"));
    }
    let max_array = max_array_size();
    let tasks = wanted.min(samples).min(max_array);
    let note = (tasks < wanted).then(|| {
        format!(
            "{tasks} tasks instead of {wanted}: the campaign has {samples} samples and the \
             cluster's MaxArraySize is {max_array}"
        )
    });
    let dir = std::path::absolute(dir).map_err(|source| SimError::Write {
        path: dir.to_path_buf(),
        source,
    })?;
    // `#SBATCH` lines are not shell: a space ends the value and `%` is a filename pattern
    for (key, path) in [("-o", &dir), ("program path", &exe.to_path_buf())] {
        let text = path.display().to_string();
        if text
            .chars()
            .any(|c| c.is_whitespace() || c.is_control() || "%'\"\\$`".contains(c))
        {
            return Err(invalid(
                key,
                &text,
                "a path in a Slurm script may not contain whitespace, control characters, \
                 quotes, backslashes, `$`, backticks or `%`",
            ));
        }
    }
    let shards_dir = dir.join("shards");
    if opts.force && shards_dir.is_dir() {
        std::fs::remove_dir_all(&shards_dir).map_err(|source| SimError::Write {
            path: shards_dir.clone(),
            source,
        })?;
    }
    check_old_shards(campaign, &shards_dir, tasks)?;
    let _lock = super::output::DirLock::take(&dir)?;
    prepare_sweep_dir(campaign, &dir, None, opts.force)?;
    let slurm = dir.join("slurm");
    let logs = slurm.join("logs");
    std::fs::create_dir_all(&logs).map_err(|source| SimError::Write {
        path: logs.clone(),
        source,
    })?;
    let exe_q = sh_quote(&exe.display().to_string());
    let spec_q = sh_quote(&campaign.source.argument());
    let dir_q = sh_quote(&dir.display().to_string());
    let robot = campaign.robot.map_or(String::new(), |r| {
        format!(" --robot {}", sh_quote(&r.name()))
    });
    let name = &campaign.info.name;
    let mut header = String::new();
    if let Some(t) = &opts.time {
        header.push_str(&format!("#SBATCH --time={t}\n"));
    }
    if let Some(p) = &opts.partition {
        header.push_str(&format!("#SBATCH --partition={p}\n"));
    }
    let cpus = opts.cpus_per_task.max(1);
    let array = format!(
        "#!/bin/bash\n\
         # Campaign `{name}`: {samples} samples in {tasks} shards, one array task per shard.\n\
         # Written by `sim sweep --slurm`; a task that is requeued resumes its shard.\n\
         #SBATCH --job-name=sweep-{name}\n\
         #SBATCH --array=0-{last}\n\
         #SBATCH --cpus-per-task={cpus}\n\
         #SBATCH --output={logs}/%A_%a.out\n\
         {header}\
         set -euo pipefail\n\
         i=$((SLURM_ARRAY_TASK_ID + 1))\n\
         exec {exe_q} sweep {spec_q}{robot} --shard \"$i/{tasks}\" \
         --threads \"${{SLURM_CPUS_PER_TASK:-1}}\" --no-plots --quiet \
         -o {dir_q}/shards/\"$(printf '%05d' \"$i\")\"\n",
        last = tasks - 1,
        logs = logs.display(),
    );
    let merge = format!(
        "#!/bin/bash\n\
         # Merges the {tasks} shards of campaign `{name}` into the folder above.\n\
         #SBATCH --job-name=merge-{name}\n\
         #SBATCH --cpus-per-task=1\n\
         #SBATCH --output={logs}/merge_%j.out\n\
         {header}\
         set -euo pipefail\n\
         exec {exe_q} sweep merge {dir_q}/shards/* -o {dir_q}{plots}\n",
        logs = logs.display(),
        plots = if opts.plots { "" } else { " --no-plots" },
    );
    let submit = format!(
        "#!/bin/bash\n\
         # Submits the array and its merge job (which runs only if every task succeeds).\n\
         set -euo pipefail\n\
         array=$(sbatch --parsable {array_q})\n\
         array=${{array%%;*}}\n\
         merge=$(sbatch --parsable --dependency=afterok:\"$array\" {merge_q})\n\
         echo \"array job $array, merge job $merge\"\n",
        array_q = sh_quote(&slurm.join("array.sbatch").display().to_string()),
        merge_q = sh_quote(&slurm.join("merge.sbatch").display().to_string()),
    );
    let plan = SlurmPlan {
        tasks,
        note,
        array_script: slurm.join("array.sbatch"),
        merge_script: slurm.join("merge.sbatch"),
        submit_script: slurm.join("submit.sh"),
    };
    for (path, text) in [
        (&plan.array_script, array),
        (&plan.merge_script, merge),
        (&plan.submit_script, submit),
    ] {
        std::fs::write(path, text).map_err(|source| SimError::Write {
            path: path.clone(),
            source,
        })?;
    }
    Ok(plan)
}

/// Refuses shard folders left by an earlier `--slurm` of another campaign or split (their
/// tasks would fail on them and merge would pick them up); `--force` removes them.
fn check_old_shards(campaign: &Campaign, shards: &Path, tasks: u64) -> Result<(), SimError> {
    let Ok(entries) = std::fs::read_dir(shards) else {
        return Ok(());
    };
    let fingerprint = campaign.fingerprint();
    for e in entries.flatten() {
        let info = e.path().join("campaign.json");
        let Ok(text) = std::fs::read_to_string(&info) else {
            continue;
        };
        let v: serde_json::Value = serde_json::from_str(&text).unwrap_or_default();
        let same = v.get("fingerprint").and_then(|f| f.as_str()) == Some(fingerprint.as_str())
            && v.get("shard")
                .and_then(|s| s.get(1))
                .and_then(|n| n.as_u64())
                == Some(tasks);
        if !same {
            return Err(SimError::OutputInUse {
                path: shards.to_path_buf(),
                reason: format!(
                    "{} holds a shard of another campaign or of another split than {tasks} \
                     tasks; pass --force to remove the old shards",
                    e.path().display()
                ),
            });
        }
    }
    Ok(())
}

/// Submits `plan` with `sbatch`: returns the array and merge job ids.
///
/// # Errors
/// [`SimError::Write`] when `sbatch` cannot be run or refuses (its message included).
pub fn submit(plan: &SlurmPlan) -> Result<(String, String), SimError> {
    let sbatch = |args: &[&str]| -> Result<String, SimError> {
        let out = Command::new("sbatch")
            .arg("--parsable")
            .args(args)
            .output()
            .map_err(|e| SimError::Write {
                path: PathBuf::from("sbatch"),
                source: std::io::Error::new(e.kind(), format!("cannot run sbatch: {e}")),
            })?;
        if !out.status.success() {
            return Err(SimError::Write {
                path: PathBuf::from("sbatch"),
                source: std::io::Error::other(format!(
                    "sbatch {} failed: {}",
                    args.join(" "),
                    String::from_utf8_lossy(&out.stderr).trim()
                )),
            });
        }
        let id = String::from_utf8_lossy(&out.stdout).trim().to_string();
        Ok(id.split(';').next().unwrap_or_default().to_string())
    };
    let array = sbatch(&[&plan.array_script.display().to_string()])?;
    let dep = format!("--dependency=afterok:{array}");
    let merge = sbatch(&[&dep, &plan.merge_script.display().to_string()])?;
    Ok((array, merge))
}
