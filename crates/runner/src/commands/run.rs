//! `airgem run`: execute a manifest into a results folder, resumably.

use crate::error::CliError;
use crate::experiment::{Experiment, ENGINE};
use crate::lock::Lock;
use crate::manifest::Manifest;
use crate::output::{is_complete, part_path, write_atomic, write_text_atomic};
use crate::progress::Progress;
use crate::shots::compute;
use clap::Args;
use rayon::prelude::*;
use std::fs;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The embedded default experiment (`experiments/sweep.json`).
pub const DEFAULT_MANIFEST: &str = include_str!("../../../../experiments/sweep.json");

/// `airgem run` arguments.
#[derive(Args, Debug)]
pub struct RunArgs {
    /// Manifest file (JSON); default: the embedded experiments/sweep.json.
    pub manifest: Option<PathBuf>,
    /// Output folder; default results/<name>.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Worker threads (default: all cores).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Run only chunks whose global index % N == K, given as K/N.
    #[arg(long, value_parser = parse_shard)]
    pub shard: Option<(u64, u64)>,
    /// No progress output.
    #[arg(long)]
    pub quiet: bool,
    /// Do not write figures and the report at the end.
    #[arg(long)]
    pub no_report: bool,
}

/// Parse `K/N` with 0 <= K < N.
pub fn parse_shard(s: &str) -> Result<(u64, u64), String> {
    let (k, n) = s.split_once('/').ok_or("expected K/N, e.g. 0/3")?;
    let k: u64 = k
        .trim()
        .parse()
        .map_err(|_| format!("shard index '{k}' is not a whole number"))?;
    let n: u64 = n
        .trim()
        .parse()
        .map_err(|_| format!("shard count '{n}' is not a whole number"))?;
    if n == 0 || k >= n {
        return Err(format!("need 0 <= K < N, got {k}/{n}"));
    }
    Ok((k, n))
}

/// One file to produce.
#[derive(Clone, Copy, Debug)]
struct Chunk {
    level: usize,
    k: u64,
    start: u64,
    end: u64,
}

/// What a run did.
#[derive(Debug)]
pub struct RunReport {
    /// The results folder.
    pub out: PathBuf,
    /// Files this run wrote.
    pub written: usize,
    /// Files already complete on disk.
    pub skipped: usize,
    /// Shots computed by this run.
    pub shots: u64,
    /// Wall time, s.
    pub seconds: f64,
}

/// Read a manifest file or the embedded default.
pub fn load_manifest(path: Option<&Path>) -> Result<Manifest, CliError> {
    let text = match path {
        Some(p) => fs::read_to_string(p)
            .map_err(|e| CliError::input(format!("cannot read manifest {}: {e}", p.display())))?,
        None => DEFAULT_MANIFEST.to_string(),
    };
    let where_ = path
        .map(|p| p.display().to_string())
        .unwrap_or_else(|| "embedded sweep.json".into());
    Manifest::parse(&text).map_err(|e| CliError::input(format!("{where_}: {e}")))
}

/// Check that `out` is empty, absent, or holds this very experiment.
fn check_out(out: &Path, exp: &Experiment) -> Result<(), CliError> {
    if !out.exists() {
        return Ok(());
    }
    if !out.is_dir() {
        return Err(CliError::input(format!(
            "{} exists and is not a folder",
            out.display()
        )));
    }
    // airgem's own leftovers (a stale lock, an interrupted temporary file)
    // do not make a folder someone else's.
    let empty = fs::read_dir(out)
        .map_err(|e| CliError::runtime(format!("cannot list {}: {e}", out.display())))?
        .flatten()
        .all(|e| {
            let name = e.file_name().to_string_lossy().into_owned();
            name == ".lock" || (name.starts_with('.') && name.ends_with(".tmp"))
        });
    if empty {
        return Ok(());
    }
    let rec_path = out.join("manifest.json");
    let text = fs::read_to_string(&rec_path).map_err(|_| {
        CliError::input(format!(
            "{} is not empty and holds no manifest.json: refusing to write an experiment into it",
            out.display()
        ))
    })?;
    let v: serde_json::Value = serde_json::from_str(&text).map_err(|e| {
        CliError::input(format!(
            "{}: unreadable ({e}); refusing to resume",
            rec_path.display()
        ))
    })?;
    let hash = v
        .get("manifest_hash")
        .and_then(|h| h.as_str())
        .unwrap_or("");
    if hash != exp.hash {
        let name = v
            .pointer("/manifest/name")
            .and_then(|n| n.as_str())
            .unwrap_or("?");
        return Err(CliError::input(format!(
            "{} holds a different experiment ('{name}', {hash}; this manifest is {}): use another --out or remove it",
            out.display(),
            exp.hash
        )));
    }
    let engine = v.get("engine").and_then(|h| h.as_str()).unwrap_or("");
    if engine != ENGINE {
        return Err(CliError::input(format!(
            "{} was written by {engine}, this is {ENGINE}: results would not be bit-identical; use another --out",
            out.display()
        )));
    }
    Ok(())
}

/// Run an experiment into `out`: only missing or unreadable chunks of the
/// selected shard are computed; the summary is rebuilt from disk at the end.
pub fn execute(
    exp: &Experiment,
    out: &Path,
    threads: Option<usize>,
    shard: Option<(u64, u64)>,
    quiet: bool,
) -> Result<RunReport, CliError> {
    let t0 = Instant::now();
    check_out(out, exp)?;
    fs::create_dir_all(out)
        .map_err(|e| CliError::runtime(format!("cannot create {}: {e}", out.display())))?;
    let _lock = Lock::acquire(out).map_err(|e| CliError::runtime(e.to_string()))?;
    // Re-check under the lock: another run may have claimed the folder
    // between the first check and taking the lock.
    check_out(out, exp)?;
    let rec_text = serde_json::to_string_pretty(&exp.record())
        .map_err(|e| CliError::runtime(e.to_string()))?
        + "\n";
    let rec_path = out.join("manifest.json");
    let _ = fs::remove_file(crate::output::temp_path(&rec_path));
    if fs::read_to_string(&rec_path).ok().as_deref() != Some(rec_text.as_str()) {
        write_text_atomic(&rec_path, &rec_text)
            .map_err(|e| CliError::runtime(format!("cannot write {}: {e}", rec_path.display())))?;
    }
    let shots_dir = out.join("shots");
    let m = &exp.manifest;
    let cpl = m.chunks_per_level();
    let mut pending = Vec::new();
    let mut skipped = 0usize;
    for level in 0..m.levels.len() {
        let dir = shots_dir.join(format!("level={level}"));
        // Leftovers of an interrupted write are never data: remove them.
        if let Ok(entries) = fs::read_dir(&dir) {
            for e in entries.flatten() {
                let name = e.file_name().to_string_lossy().into_owned();
                if name.starts_with('.') && name.ends_with(".tmp") {
                    let _ = fs::remove_file(e.path());
                }
            }
        }
        for k in 0..cpl {
            let g = level as u64 * cpl + k;
            if let Some((sk, sn)) = shard {
                if g % sn != sk {
                    continue;
                }
            }
            let start = k * m.chunk;
            let end = ((k + 1) * m.chunk).min(m.shots);
            if is_complete(&part_path(&shots_dir, level, k), start..end, &exp.hash) {
                skipped += 1;
            } else {
                pending.push(Chunk {
                    level,
                    k,
                    start,
                    end,
                });
            }
        }
    }
    let total: u64 = pending.iter().map(|c| c.end - c.start).sum();
    let progress = Progress::new(total, quiet);
    let meta = file_metadata(exp);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads.unwrap_or(0))
        .build()
        .map_err(|e| CliError::runtime(format!("cannot start worker threads: {e}")))?;
    pool.install(|| {
        pending.par_iter().try_for_each(|c| {
            let rows = compute(exp, c.level, c.start..c.end);
            let path = part_path(&shots_dir, c.level, c.k);
            let mut kv = meta.clone();
            kv.push(("airgem.level".into(), c.level.to_string()));
            kv.push(("airgem.chunk".into(), c.k.to_string()));
            write_atomic(&path, &rows, &kv)
                .map_err(|e| CliError::runtime(format!("cannot write {}: {e}", path.display())))?;
            progress.add(c.end - c.start);
            Ok::<(), CliError>(())
        })
    })?;
    progress.finish();
    let levels = crate::commands::summarize::summarize(out, true)?;
    if shard.is_none() {
        let missing: u64 = levels
            .iter()
            .map(|l| l.shots.saturating_sub(l.present))
            .sum();
        if missing > 0 {
            return Err(CliError::runtime(format!(
                "{missing} shots are still missing from {} after the run (files changed underneath it?); rerun to redo them",
                out.display()
            )));
        }
    }
    Ok(RunReport {
        out: out.to_path_buf(),
        written: pending.len(),
        skipped,
        shots: total,
        seconds: t0.elapsed().as_secs_f64(),
    })
}

/// Key-value metadata shared by every shot file of the experiment.
fn file_metadata(exp: &Experiment) -> Vec<(String, String)> {
    let d = exp.derived();
    let get = |k: &str| d.get(k).map(|v| v.to_string()).unwrap_or_default();
    vec![
        ("airgem.manifest".into(), exp.manifest.canonical_text()),
        ("airgem.manifest_hash".into(), exp.hash.clone()),
        ("airgem.engine".into(), ENGINE.into()),
        ("airgem.model".into(), exp.manifest.model.name().into()),
        ("airgem.q_star".into(), get("q_star")),
        ("airgem.gradient".into(), get("gradient")),
        ("airgem.normal".into(), get("normal")),
        ("airgem.scaling".into(), exp.scaling().to_string()),
        ("airgem.scales".into(), get("scales")),
        ("airgem.subset".into(), get("subset")),
    ]
}

/// The `airgem run` command.
pub fn run(a: &RunArgs) -> Result<String, CliError> {
    if a.threads == Some(0) {
        return Err(CliError::input("--threads must be >= 1"));
    }
    let manifest = load_manifest(a.manifest.as_deref())?;
    let where_ = a
        .manifest
        .as_ref()
        .map(|p| p.display().to_string())
        .unwrap_or_else(|| "embedded sweep.json".into());
    let exp =
        Experiment::prepare(manifest).map_err(|e| CliError::input(format!("{where_}: {e}")))?;
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| Path::new("results").join(&exp.manifest.name));
    let r = execute(&exp, &out, a.threads, a.shard, a.quiet)?;
    let mut text = format!(
        "{}: wrote {} files ({} shots) in {:.2} s ({:.0} shots/s), {} already complete; summary in {}\n",
        exp.manifest.name,
        r.written,
        r.shots,
        r.seconds,
        r.shots as f64 / r.seconds.max(1e-9),
        r.skipped,
        r.out.join("summary.md").display()
    );
    if !a.no_report && a.shard.is_none() {
        text += &crate::commands::report::write(&out, None)?;
    }
    Ok(text)
}
