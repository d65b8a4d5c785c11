//! Slurm: a manifest as a job array of N shards and a dependent job that
//! summarizes and reports once the array has succeeded (`airgem slurm`),
//! and the resubmission of what is missing (`airgem slurm --resubmit`).
//!
//! Files written (all paths in the scripts are absolute):
//! * `DIR/manifest.json`: the experiment record (as `airgem run` writes it);
//! * `DIR/slurm/manifest.json`: the canonical manifest every task runs, so
//!   that editing the original file later cannot split the run;
//! * `DIR/slurm/array.sbatch`: task K runs `airgem run DIR/slurm/manifest.json
//!   --out DIR --shard K/N --threads $SLURM_CPUS_PER_TASK` (N is written in
//!   the script: on a resubmission of some indices SLURM_ARRAY_TASK_COUNT is
//!   not N);
//! * `DIR/slurm/finish.sbatch`: `airgem summarize DIR`, `airgem report DIR`,
//!   `airgem status DIR`, submitted with `--dependency=afterok:<array>`;
//! * `DIR/slurm/logs/`: the jobs' output; `DIR/slurm/jobs`: the submitted
//!   job ids, one `array ID INDICES` or `finish ID` line each.

use crate::cluster::status::{array_list, status};
use crate::experiment::manifest::Manifest;
use crate::experiment::Experiment;
use crate::store::confined::{open_dir, write_atomic};
use crate::store::shards::record_shards;
use crate::store::{Dataset, DatasetError};
use std::fmt::Write as _;
use std::fs;
use std::io;
use std::num::{NonZeroU32, NonZeroU64};
use std::os::unix::fs::PermissionsExt;
use std::path::{Path, PathBuf};
use std::process::Command;

/// The `#SBATCH` resources of both jobs.
#[derive(Clone, Debug)]
pub struct JobOptions {
    /// CPUs per task (`--cpus-per-task`), also each task's `--threads`.
    pub cpus_per_task: NonZeroU32,
    /// `--partition`.
    pub partition: Option<String>,
    /// `--time`.
    pub time: Option<String>,
    /// `--mem`.
    pub mem: Option<String>,
    /// `--account`.
    pub account: Option<String>,
}

/// Why a job array could not be written, submitted or resubmitted.
#[derive(Debug, thiserror::Error)]
pub enum SlurmError {
    /// `sbatch` is not on PATH.
    #[error("sbatch is not on PATH: Slurm is not available on this machine (run on a cluster login node, or without --submit to only write the scripts)")]
    NoSbatch,
    /// More tasks than part files.
    #[error("--tasks {n} is more than the {parts} part files of '{name}': tasks beyond {parts} would have nothing to do")]
    TooManyTasks {
        /// Tasks asked for.
        n: u64,
        /// Part files planned.
        parts: u64,
        /// The experiment.
        name: String,
    },
    /// The path of this binary cannot be found.
    #[error("cannot find the airgem binary: {0}")]
    Binary(io::Error),
    /// The pinned manifest would not hash like the original.
    #[error("the canonical manifest does not hash like the original (a bug)")]
    Canonical,
    /// `sbatch` could not be started.
    #[error("cannot run {}: {source}", path.display())]
    Spawn {
        /// The sbatch binary.
        path: PathBuf,
        /// Why.
        source: io::Error,
    },
    /// `sbatch` refused or gave no job id.
    #[error("sbatch {args} failed ({status}): {output}")]
    Sbatch {
        /// Its arguments.
        args: String,
        /// Its exit status.
        status: String,
        /// What it printed.
        output: String,
    },
    /// `--resubmit` of a folder without the scripts.
    #[error("{}: {source}: not a folder prepared by `airgem slurm MANIFEST --tasks N --out {}`", path.display(), out.display())]
    NotPrepared {
        /// The array script's path.
        path: PathBuf,
        /// The folder.
        out: PathBuf,
        /// Why it cannot be read.
        source: io::Error,
    },
    /// The array script names no shard count.
    #[error("{}: no line N=<shards>", path.display())]
    NoShardCount {
        /// The array script's path.
        path: PathBuf,
    },
    /// Array jobs of the folder are still in the queue.
    #[error("{}: array jobs of this folder are still queued or running ({jobs}): wait for them or scancel them, then resubmit", out.display())]
    Queued {
        /// The folder.
        out: PathBuf,
        /// `ID STATE` of each.
        jobs: String,
    },
    /// The results folder.
    #[error(transparent)]
    Dataset(#[from] DatasetError),
}

impl SlurmError {
    /// Is this an error in what the user asked for (exit 2), as opposed to
    /// a failure of the environment or of Slurm (exit 1)?
    pub fn is_input(&self) -> bool {
        match self {
            SlurmError::NoSbatch
            | SlurmError::TooManyTasks { .. }
            | SlurmError::NotPrepared { .. }
            | SlurmError::NoShardCount { .. } => true,
            SlurmError::Dataset(d) => d.is_input(),
            _ => false,
        }
    }
}

/// Quote `s` for a POSIX shell.
fn sh(s: &str) -> String {
    format!("'{}'", s.replace('\'', r"'\''"))
}

/// Find `name` on PATH.
fn on_path(name: &str) -> Option<PathBuf> {
    let path = std::env::var_os("PATH")?;
    std::env::split_paths(&path)
        .map(|d| d.join(name))
        .find(|p| fs::metadata(p).is_ok_and(|m| m.is_file() && m.permissions().mode() & 0o111 != 0))
}

fn need_sbatch() -> Result<PathBuf, SlurmError> {
    on_path("sbatch").ok_or(SlurmError::NoSbatch)
}

fn io_err(path: &Path) -> impl FnOnce(io::Error) -> SlurmError + '_ {
    move |e| SlurmError::Dataset(DatasetError::io(path)(e))
}

fn slurm_dir(out: &Path) -> PathBuf {
    out.join("slurm")
}

/// `#SBATCH` lines shared by both jobs.
fn common_options(a: &JobOptions) -> String {
    let mut s = format!("#SBATCH --cpus-per-task={}\n", a.cpus_per_task);
    for (opt, v) in [
        ("partition", &a.partition),
        ("time", &a.time),
        ("mem", &a.mem),
        ("account", &a.account),
    ] {
        if let Some(v) = v {
            let _ = writeln!(s, "#SBATCH --{opt}={v}");
        }
    }
    s
}

fn job_name(name: &str) -> String {
    name.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || "-_.".contains(c) {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// The array script.
fn array_script(a: &JobOptions, exp: &Experiment, bin: &str, out: &str, n: u64) -> String {
    let dir = format!("{out}/slurm");
    format!(
        "#!/bin/bash\n\
         # Written by `airgem slurm`: experiment '{name}' ({hash}) as {n} shards into\n\
         # {out}, one array task per shard. Check with `airgem status {out}`;\n\
         # resubmit what is missing with `airgem slurm --resubmit {out}`.\n\
         #SBATCH --job-name={job}\n\
         #SBATCH --array=0-{last}\n\
         {common}\
         #SBATCH --output={dir}/logs/array-%A_%a.out\n\
         set -euo pipefail\n\
         # The shard count, fixed: on a resubmission of some indices,\n\
         # SLURM_ARRAY_TASK_COUNT is not N.\n\
         N={n}\n\
         exec {bin} run {manifest} --out {outq} \\\n  \
         --shard \"${{SLURM_ARRAY_TASK_ID}}/${{N}}\" --threads \"${{SLURM_CPUS_PER_TASK}}\" --quiet\n",
        name = exp.manifest.name,
        hash = exp.hash,
        job = job_name(&exp.manifest.name),
        last = n - 1,
        common = common_options(a),
        bin = sh(bin),
        manifest = sh(&format!("{dir}/manifest.json")),
        outq = sh(out),
    )
}

/// The dependent summarize-and-report script.
fn finish_script(a: &JobOptions, exp: &Experiment, bin: &str, out: &str) -> String {
    format!(
        "#!/bin/bash\n\
         # Written by `airgem slurm`: after every array task of '{name}' has\n\
         # succeeded (--dependency=afterok), summarize and report {out}.\n\
         #SBATCH --job-name={job}-finish\n\
         {common}\
         #SBATCH --output={out}/slurm/logs/finish-%j.out\n\
         set -euo pipefail\n\
         {bin} summarize {outq}\n\
         {bin} report {outq}\n\
         {bin} status {outq}\n",
        name = exp.manifest.name,
        job = job_name(&exp.manifest.name),
        common = common_options(a),
        bin = sh(bin),
        outq = sh(out),
    )
}

fn write_script(out: &Path, path: &Path, text: &str) -> Result<(), SlurmError> {
    write_atomic(out, path, text.as_bytes()).map_err(io_err(path))?;
    fs::set_permissions(path, fs::Permissions::from_mode(0o755)).map_err(io_err(path))
}

/// Write the job array of `n` shards of `exp` into `out` (created or
/// checked now, so a bad folder fails here and not in N tasks), and with
/// `submit` submit it and its dependent finish job. Returns a listing of
/// the scripts and what was submitted.
pub fn generate(
    exp: &Experiment,
    out: &Path,
    n: NonZeroU64,
    a: &JobOptions,
    submit_now: bool,
) -> Result<String, SlurmError> {
    let sbatch = if submit_now {
        Some(need_sbatch()?)
    } else {
        None
    };
    let n = n.get();
    let mm = &exp.manifest;
    let parts = mm.plan().total_chunks();
    if n > parts {
        return Err(SlurmError::TooManyTasks {
            n,
            parts,
            name: mm.name.clone(),
        });
    }
    drop(Dataset::create(out, exp)?);
    let out = out.canonicalize().map_err(io_err(out))?;
    let bin = std::env::current_exe()
        .and_then(|p| p.canonicalize())
        .map_err(SlurmError::Binary)?;
    let dir = slurm_dir(&out);
    open_dir(&out, Path::new("slurm/logs"), true).map_err(io_err(&dir))?;
    // The pinned manifest: the canonical form, which hashes the same.
    let text = serde_json::to_string_pretty(&mm.canonical()).unwrap_or_default() + "\n";
    if Manifest::parse(&text).map(|p| p.hash()).ok().as_deref() != Some(exp.hash.as_str()) {
        return Err(SlurmError::Canonical);
    }
    let pinned = dir.join("manifest.json");
    write_atomic(&out, &pinned, text.as_bytes()).map_err(io_err(&pinned))?;
    record_shards(&out, n).map_err(DatasetError::from)?;
    let (bin, outs) = (bin.to_string_lossy(), out.to_string_lossy());
    let array = array_script(a, exp, &bin, &outs, n);
    let finish = finish_script(a, exp, &bin, &outs);
    let (array_path, finish_path) = (dir.join("array.sbatch"), dir.join("finish.sbatch"));
    write_script(&out, &array_path, &array)?;
    write_script(&out, &finish_path, &finish)?;

    let mut o = format!(
        "# {}\n{array}\n# {}\n{finish}\n",
        array_path.display(),
        finish_path.display()
    );
    match sbatch {
        None => {
            let _ = writeln!(
                o,
                "submit with:\n  id=$(sbatch --parsable {})\n  sbatch --dependency=afterok:$id {}\n(or rerun with --submit)",
                array_path.display(),
                finish_path.display()
            );
        }
        Some(sbatch) => {
            let list = format!("0-{}", n - 1);
            o += &submit(&sbatch, &out, &list, n)?;
        }
    }
    Ok(o)
}

/// Submit the array (indices `list`) and its dependent finish job; record
/// and describe them.
fn submit(sbatch: &Path, out: &Path, list: &str, n: u64) -> Result<String, SlurmError> {
    let dir = slurm_dir(out);
    let array = sbatch_parsable(
        sbatch,
        &[
            &format!("--array={list}"),
            &dir.join("array.sbatch").to_string_lossy(),
        ],
    )?;
    record_job(out, &format!("array {array} {list}"))?;
    let finish = sbatch_parsable(
        sbatch,
        &[
            &format!("--dependency=afterok:{array}"),
            &dir.join("finish.sbatch").to_string_lossy(),
        ],
    )?;
    record_job(out, &format!("finish {finish}"))?;
    Ok(format!(
        "submitted array job {array} (shards {list} of {n}) and finish job {finish} (runs after every task succeeds: --dependency=afterok:{array})\n"
    ))
}

fn sbatch_parsable(sbatch: &Path, args: &[&str]) -> Result<String, SlurmError> {
    let o = Command::new(sbatch)
        .arg("--parsable")
        .args(args)
        .output()
        .map_err(|source| SlurmError::Spawn {
            path: sbatch.to_path_buf(),
            source,
        })?;
    let stdout = String::from_utf8_lossy(&o.stdout);
    let id = stdout.trim().split(';').next().unwrap_or("").to_string();
    if !o.status.success() || id.is_empty() || !id.bytes().all(|b| b.is_ascii_digit()) {
        return Err(SlurmError::Sbatch {
            args: args.join(" "),
            status: o.status.to_string(),
            output: format!(
                "{}{}",
                String::from_utf8_lossy(&o.stderr).trim(),
                stdout.trim()
            ),
        });
    }
    Ok(id)
}

fn jobs_file(out: &Path) -> PathBuf {
    slurm_dir(out).join("jobs")
}

fn record_job(out: &Path, line: &str) -> Result<(), SlurmError> {
    let path = jobs_file(out);
    let mut text = fs::read_to_string(&path).unwrap_or_default();
    text += line;
    text += "\n";
    write_atomic(out, &path, text.as_bytes()).map_err(io_err(&path))
}

/// The recorded job ids of `kind` (`array` or `finish`).
fn recorded_jobs(out: &Path, kind: &str) -> Vec<String> {
    fs::read_to_string(jobs_file(out))
        .unwrap_or_default()
        .lines()
        .filter_map(|l| {
            let mut w = l.split_whitespace();
            (w.next() == Some(kind)).then(|| w.next().map(String::from))?
        })
        .collect()
}

/// Jobs among `ids` that Slurm still lists (pending or running), one
/// `ID STATE` line each; none if squeue is not available. (Without
/// accounting, ended jobs soon vanish from Slurm: progress is judged from
/// the folder, never from here.)
fn queued(ids: &[String]) -> Vec<String> {
    let Some(squeue) = on_path("squeue") else {
        return Vec::new();
    };
    // One query per id: squeue fails the whole query on a purged id.
    ids.iter()
        .flat_map(|id| {
            Command::new(&squeue)
                .args(["-h", "-o", "%i %T", "-j", id])
                .output()
                .map(|o| {
                    String::from_utf8_lossy(&o.stdout)
                        .lines()
                        .map(|l| l.trim().to_string())
                        .filter(|l| !l.is_empty())
                        .collect::<Vec<_>>()
                })
                .unwrap_or_default()
        })
        .collect()
}

/// N as written in `DIR/slurm/array.sbatch` (the line `N=...`).
fn script_tasks(out: &Path) -> Result<u64, SlurmError> {
    let path = slurm_dir(out).join("array.sbatch");
    let text = fs::read_to_string(&path).map_err(|source| SlurmError::NotPrepared {
        path: path.clone(),
        out: out.to_path_buf(),
        source,
    })?;
    text.lines()
        .find_map(|l| l.strip_prefix("N=")?.trim().parse::<u64>().ok())
        .filter(|n| *n >= 1)
        .ok_or(SlurmError::NoShardCount { path })
}

/// Submit what `status` reports missing in the prepared folder `out`
/// (its shards, or only the finish job), after cancelling finish jobs that
/// wait for an array that did not succeed.
pub fn resubmit(out: &Path) -> Result<String, SlurmError> {
    let n = script_tasks(out)?;
    let sbatch = need_sbatch()?;
    let out = out.canonicalize().map_err(io_err(out))?;
    let arrays = recorded_jobs(&out, "array");
    let waiting: Vec<String> = queued(&arrays);
    if !waiting.is_empty() {
        return Err(SlurmError::Queued {
            out: out.clone(),
            jobs: waiting.join("; "),
        });
    }
    let nz = NonZeroU64::new(n).unwrap_or(NonZeroU64::MIN);
    let st = status(&out, Some(nz))?;
    if st.is_complete() {
        return Ok(format!(
            "{}: complete; nothing to resubmit\n",
            out.display()
        ));
    }
    let shards = st
        .shards
        .as_ref()
        .map(|s| s.resubmit.clone())
        .unwrap_or_default();
    let running = st
        .shards
        .as_ref()
        .map(|s| s.running.clone())
        .unwrap_or_default();
    // Earlier finish jobs wait for an array that did not succeed: they
    // can never run.
    let mut o = String::new();
    let stale: Vec<String> = queued(&recorded_jobs(&out, "finish"))
        .iter()
        .filter_map(|l| l.split_whitespace().next().map(String::from))
        .collect();
    if !stale.is_empty() {
        if let Some(scancel) = on_path("scancel") {
            let _ = Command::new(scancel).args(&stale).status();
            let _ = writeln!(
                o,
                "cancelled finish job(s) {} (their array did not succeed)",
                stale.join(", ")
            );
        }
    }
    if shards.is_empty() {
        if !running.is_empty() {
            let _ = writeln!(
                o,
                "{}: shards {} are running (not from a queued array of this folder); nothing resubmitted",
                out.display(),
                array_list(&running)
            );
            return Ok(o);
        }
        // Every part is there: only the summary and report are missing.
        let finish = sbatch_parsable(
            &sbatch,
            &[&slurm_dir(&out).join("finish.sbatch").to_string_lossy()],
        )?;
        record_job(&out, &format!("finish {finish}"))?;
        let _ = writeln!(o, "every part is complete: submitted finish job {finish}");
        return Ok(o);
    }
    let list = array_list(&shards);
    let _ = writeln!(
        o,
        "{}: {} of {} parts missing or bad; resubmitting --array={list}",
        out.display(),
        st.total.missing + st.total.bad,
        st.total.parts
    );
    o += &submit(&sbatch, &out, &list, n)?;
    Ok(o)
}
