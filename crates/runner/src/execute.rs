//! Executing an experiment into a results folder: every chunk of the
//! selected shard that is not already on disk and verified is computed on
//! the rayon pool and written atomically; an unsharded run then writes the
//! summary. Chunks are taken from the plan by index, never listed, so memory
//! does not grow with their number.

use crate::compute::compute;
use crate::dataset::experiment::Experiment;
use crate::dataset::level::LevelSummary;
use crate::dataset::lock::Claim;
use crate::dataset::read::PartProblem;
use crate::dataset::summary::{summarize, write_summary};
use crate::dataset::{Dataset, DatasetError};
use crate::interrupt::Stop;
use rayon::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

/// How to run.
#[derive(Clone, Debug, Default)]
pub struct RunOptions {
    /// Worker threads (None: all cores).
    pub threads: Option<usize>,
    /// Run only the chunks with global index mod N = K, given as (K, N).
    pub shard: Option<(u64, u64)>,
    /// When requested, no new chunk starts and the run returns
    /// [`DatasetError::Interrupted`] once the chunks in flight are written.
    pub stop: Stop,
}

/// Why the loop over chunks ended early.
enum Halt {
    Failed(DatasetError),
    Stopped(i32),
}

impl From<DatasetError> for Halt {
    fn from(e: DatasetError) -> Halt {
        Halt::Failed(e)
    }
}

/// What a run did.
#[derive(Debug)]
pub struct RunReport {
    /// The results folder.
    pub out: PathBuf,
    /// Part files this run wrote.
    pub written: u64,
    /// Of those, files that were on disk but damaged or foreign, and redone.
    pub redone: u64,
    /// Part files already complete and verified on disk.
    pub skipped: u64,
    /// Shots computed by this run.
    pub shots: u64,
    /// Wall time of computing and writing the parts, s.
    pub seconds: f64,
    /// Wall time of the summary (reading every part back, bootstrap), s.
    pub summary_seconds: f64,
    /// The summary (unsharded runs only: a shard sees part of the data).
    pub summary: Option<Vec<LevelSummary>>,
}

/// Shots in the chunks that `shard` owns.
pub fn planned_shots(exp: &Experiment, shard: Option<(u64, u64)>) -> u64 {
    let m = &exp.manifest;
    let plan = crate::dataset::plan::Plan::new(m.levels.len(), m.shots, m.chunk);
    (0..plan.total_chunks())
        .map(|g| plan.chunk_at(g))
        .filter(|c| plan.in_shard(c, shard))
        .map(|c| c.len())
        .sum()
}

/// Part files in the chunks that `shard` owns.
fn planned_parts(plan: &crate::dataset::plan::Plan, shard: Option<(u64, u64)>) -> u64 {
    let total = plan.total_chunks();
    match shard {
        None => total,
        // Global indices g < total with g mod n = k.
        Some((k, n)) => (total + n - 1 - k) / n,
    }
}

/// Run `exp` into `out`, calling `progress(n)` as n more shots of the
/// shard are done (computed, or found complete).
pub fn execute(
    exp: &Experiment,
    out: &Path,
    opts: RunOptions,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<RunReport, DatasetError> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(opts.threads.unwrap_or(0))
        .build()
        .map_err(|e| DatasetError::Io {
            path: out.to_path_buf(),
            source: std::io::Error::other(format!("cannot start worker threads: {e}")),
        })?;
    let (ds, lock) = Dataset::create_for(out, exp, Claim::of(opts.shard))?;
    ds.refuse_strays()?;
    let t0 = Instant::now();
    let (written, redone, skipped, shots) = (
        AtomicU64::new(0),
        AtomicU64::new(0),
        AtomicU64::new(0),
        AtomicU64::new(0),
    );
    let plan = *ds.plan();
    let halted = pool.install(|| {
        (0..plan.total_chunks()).into_par_iter().try_for_each(|g| {
            let c = plan.chunk_at(g);
            if !plan.in_shard(&c, opts.shard) {
                return Ok(());
            }
            if let Some(signal) = opts.stop.requested() {
                return Err(Halt::Stopped(signal));
            }
            match ds.read_part(&c) {
                Ok(_) => {
                    skipped.fetch_add(1, Ordering::Relaxed);
                }
                Err(problem) => {
                    if problem != PartProblem::Missing && problem != PartProblem::NoDigest {
                        redone.fetch_add(1, Ordering::Relaxed);
                    }
                    let rows = compute(exp, c.level, c.shots());
                    // A run whose lease was taken over stops writing.
                    lock.check().map_err(DatasetError::from)?;
                    ds.write_part(&c, &rows)?;
                    written.fetch_add(1, Ordering::Relaxed);
                    shots.fetch_add(c.len(), Ordering::Relaxed);
                }
            }
            progress(c.len());
            Ok::<(), Halt>(())
        })
    });
    match halted {
        Ok(()) => {}
        Err(Halt::Failed(e)) => return Err(e),
        Err(Halt::Stopped(signal)) => {
            return Err(DatasetError::Interrupted {
                signal,
                done: written.into_inner() + skipped.into_inner(),
                total: planned_parts(&plan, opts.shard),
            })
        }
    }
    let seconds = t0.elapsed().as_secs_f64();
    let t1 = Instant::now();
    let summary = if opts.shard.is_none() {
        let levels = pool.install(|| summarize(&ds))?;
        write_summary(&ds, &levels)?;
        Some(levels)
    } else {
        None
    };
    Ok(RunReport {
        out: out.to_path_buf(),
        written: written.into_inner(),
        redone: redone.into_inner(),
        skipped: skipped.into_inner(),
        shots: shots.into_inner(),
        seconds,
        summary_seconds: t1.elapsed().as_secs_f64(),
        summary,
    })
}
