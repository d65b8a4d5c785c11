//! Executing an experiment into a results folder: every chunk of the
//! selected shard that is not already on disk and verified is computed and
//! encoded on the rayon pool, and written atomically by a writer thread;
//! an unsharded run then writes the summary. Chunks are taken from the plan
//! by index, never listed, so memory does not grow with their number.
//!
//! The compute threads never wait for the disk: a finished chunk's Parquet
//! bytes and their SHA-256 (computed on the compute thread, so that a run's
//! CPU work stays on the `--threads` it was given) go into a bounded queue
//! ([`QUEUED_PER_WORKER`] per compute thread, so memory stays flat), from
//! which writer threads ([`WRITERS_PER_WORKER`] per compute thread) store
//! each part and then its digest, each atomically (fsync, rename, fsync of
//! the folder), after checking that the run still holds its lease. After
//! the first failed write (a full disk, a lost lease) nothing more is
//! written: the chunks still queued are dropped, no new chunk starts, and
//! the run returns that error. On a stop request no new chunk starts, and
//! every chunk already computed is written before the run returns
//! [`DatasetError::Interrupted`].

use crate::analysis::summary::{summarize_dataset, write_dataset_summary, Summary};
use crate::exec::compute::compute_part;
use crate::experiment::plan::Chunk;
use crate::experiment::Experiment;
use crate::interrupt::Stop;
use crate::store::lock::{Claim, Lock};
use crate::store::read::PartProblem;
use crate::store::write::EncodedPart;
use crate::store::{Dataset, DatasetError};
use rayon::prelude::*;
use std::panic::AssertUnwindSafe;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::mpsc::{sync_channel, Receiver};
use std::sync::{Mutex, PoisonError};
use std::time::Instant;

/// Writer threads per compute thread. A writer does I/O only and spends
/// most of its time waiting for fsync (4 per part: the part, its digest and
/// their folders); one writer for two compute threads was the bottleneck on
/// 2 cores (docs/performance.md).
pub const WRITERS_PER_WORKER: usize = 1;

/// Encoded parts (about 100 bytes per shot) that may wait for a writer, per
/// compute thread: enough to ride out an fsync that takes tens of
/// milliseconds. When the queue is full a compute thread waits before
/// handing over its next part, so at most 1 + 4 + 1 chunks per compute
/// thread are in memory at once (its rows, the queued parts, the part its
/// writer stores).
pub const QUEUED_PER_WORKER: usize = 4;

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
    /// Encoding or writing failed; the error is in [`Writers::error`].
    Failed,
    /// A stop was requested by this signal.
    Stopped(i32),
}

/// A part ready to be written: its chunk, its Parquet bytes and digest.
type Encoded = (Chunk, EncodedPart);

/// What the writer threads share.
struct Writers<'a> {
    ds: &'a Dataset,
    lock: &'a Lock,
    queue: Mutex<Receiver<Encoded>>,
    /// Set by the first failure: from then on nothing is written.
    failed: AtomicBool,
    /// The first failure.
    error: Mutex<Option<DatasetError>>,
    /// Parts written, and their rows (shots or trials).
    written: AtomicU64,
    shots: AtomicU64,
    /// Rows per unit of the plan: 1 for a shot, the trials of a sequence.
    rows_per_unit: u64,
    progress: &'a (dyn Fn(Done) + Sync),
}

impl Writers<'_> {
    /// Record `e` unless an earlier failure was recorded, and stop writing.
    fn fail(&self, e: DatasetError) {
        let mut first = self.error.lock().unwrap_or_else(PoisonError::into_inner);
        if first.is_none() {
            *first = Some(e);
        }
        self.failed.store(true, Ordering::SeqCst);
    }

    /// Has anything failed?
    fn has_failed(&self) -> bool {
        self.failed.load(Ordering::SeqCst)
    }

    /// One writer thread: store every queued part until the queue closes
    /// (after a failure, take and drop them, so no compute thread waits on
    /// a full queue).
    fn run(&self) {
        loop {
            let next = self
                .queue
                .lock()
                .unwrap_or_else(PoisonError::into_inner)
                .recv();
            let Ok((c, part)) = next else { return };
            if self.has_failed() {
                continue;
            }
            // A run whose lease was taken over stops writing. A panic is
            // caught and recorded as a failure, so that this thread keeps
            // draining the queue and no compute thread waits forever.
            let stored = std::panic::catch_unwind(AssertUnwindSafe(|| {
                self.lock
                    .check()
                    .map_err(DatasetError::from)
                    .and_then(|()| self.ds.store_part(&c, &part))
            }))
            .unwrap_or_else(|_| {
                Err(DatasetError::Io {
                    path: self.ds.layout().part(&c),
                    source: std::io::Error::other("the writer thread panicked"),
                })
            });
            match stored {
                Ok(()) => {
                    self.written.fetch_add(1, Ordering::Relaxed);
                    let rows = c.len() * self.rows_per_unit;
                    self.shots.fetch_add(rows, Ordering::Relaxed);
                    (self.progress)(Done::Computed(rows));
                }
                Err(e) => self.fail(e),
            }
        }
    }
}

/// What a run did.
#[derive(Debug)]
pub struct RunReport {
    /// The results folder.
    pub out: PathBuf,
    /// Part files this run wrote.
    pub written: u64,
    /// Of those, files that were on disk but damaged, unreadable or
    /// foreign, and redone.
    pub redone: u64,
    /// The first [`REDONE_LISTED`] of them, in no particular order, with
    /// what was wrong.
    pub redone_parts: Vec<(PathBuf, String)>,
    /// Part files already complete and verified on disk.
    pub skipped: u64,
    /// Rows (shots, or trials) computed by this run.
    pub shots: u64,
    /// Wall time of computing and writing the parts, s.
    pub seconds: f64,
    /// Wall time of the summary (reading every part back, bootstrap), s.
    pub summary_seconds: f64,
    /// The summary (unsharded runs only: a shard sees part of the data).
    pub summary: Option<Summary>,
    /// The run's claim, still held: the caller drops it when it is done
    /// with the folder (after drawing the report), so no other run or
    /// summary starts in between.
    pub lock: Lock,
}

/// Compute every chunk of the shard that is not complete on disk on the
/// pool, and write each with the writer threads (see the module docs);
/// returns once every chunk is computed and queued and the writers have
/// stored what is queued, or at the first failure or stop request.
fn run_chunks(
    pool: &rayon::ThreadPool,
    exp: &Experiment,
    ds: &Dataset,
    opts: &RunOptions,
    writers: &Writers<'_>,
    tx: std::sync::mpsc::SyncSender<Encoded>,
    found: &Found,
) -> Result<(), Halt> {
    let Found {
        skipped,
        redone,
        redone_parts,
    } = found;
    let out = ds.layout().root();
    let plan = *ds.plan();
    let rows_per_unit = exp.manifest.rows_per_unit();
    let progress = writers.progress;
    let workers = pool.current_num_threads();
    std::thread::scope(|s| {
        for i in 0..workers * WRITERS_PER_WORKER {
            let spawned = std::thread::Builder::new()
                .name(format!("airgem-writer-{i}"))
                .spawn_scoped(s, || writers.run());
            if let Err(e) = spawned {
                writers.fail(DatasetError::Io {
                    path: out.to_path_buf(),
                    source: std::io::Error::other(format!("cannot start a writer thread: {e}")),
                });
            }
        }
        // Returns once every chunk is computed and queued; the queue's
        // senders are dropped then, and the writers end after storing
        // what is queued.
        pool.install(|| {
            (0..plan.total_chunks())
                .into_par_iter()
                .try_for_each_with(tx, |tx, g| {
                    let c = plan.chunk_at(g);
                    if !plan.in_shard(&c, opts.shard) {
                        return Ok(());
                    }
                    if writers.has_failed() {
                        return Err(Halt::Failed);
                    }
                    if let Some(signal) = opts.stop.requested() {
                        return Err(Halt::Stopped(signal));
                    }
                    match ds.check_part(&c) {
                        Ok(()) => {
                            skipped.fetch_add(1, Ordering::Relaxed);
                            progress(Done::Found(c.len() * rows_per_unit));
                        }
                        Err(problem) => {
                            if problem != PartProblem::Missing && problem != PartProblem::NoDigest {
                                redone.fetch_add(1, Ordering::Relaxed);
                                let mut listed =
                                    redone_parts.lock().unwrap_or_else(PoisonError::into_inner);
                                if listed.len() < REDONE_LISTED {
                                    listed.push((ds.layout().part(&c), problem.to_string()));
                                }
                            }
                            match compute_part(exp, ds, &c) {
                                Ok(part) => tx.send((c, part)).map_err(|_| {
                                    // Not expected: the receiver outlives
                                    // every sender.
                                    writers.fail(DatasetError::Io {
                                        path: out.to_path_buf(),
                                        source: std::io::Error::other("the writer queue closed"),
                                    });
                                    Halt::Failed
                                })?,
                                Err(e) => {
                                    writers.fail(e);
                                    return Err(Halt::Failed);
                                }
                            }
                        }
                    }
                    Ok::<(), Halt>(())
                })
        })
    })
}

/// Rows (shots, or trials) in the chunks that `shard` owns.
pub fn planned_shots(exp: &Experiment, shard: Option<(u64, u64)>) -> u64 {
    let plan = exp.manifest.plan();
    (0..plan.total_chunks())
        .map(|g| plan.chunk_at(g))
        .filter(|c| plan.in_shard(c, shard))
        .map(|c| c.len())
        .sum::<u64>()
        * exp.manifest.rows_per_unit()
}

/// Part files in the chunks that `shard` owns.
fn planned_parts(plan: &crate::experiment::plan::Plan, shard: Option<(u64, u64)>) -> u64 {
    let total = plan.total_chunks();
    match shard {
        None => total,
        // Global indices g < total with g mod n = k.
        Some((k, n)) => (total + n - 1 - k) / n,
    }
}

/// What a run found on disk: parts complete already, and parts it redid
/// (the first [`REDONE_LISTED`] of them with what was wrong).
#[derive(Default)]
struct Found {
    skipped: AtomicU64,
    redone: AtomicU64,
    redone_parts: Mutex<Vec<(PathBuf, String)>>,
}

/// How many redone parts a [`RunReport`] names.
pub const REDONE_LISTED: usize = 20;

/// Rows of the shard that are done, as reported to a run's progress.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Done {
    /// This many rows were computed and written.
    Computed(u64),
    /// This many rows were found complete on disk (a resume).
    Found(u64),
}

/// Run `exp` into `out`, calling `progress` as rows of the shard are done
/// (computed, or found complete).
pub fn execute(
    exp: &Experiment,
    out: &Path,
    opts: RunOptions,
    progress: &(dyn Fn(Done) + Sync),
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
    let found = Found::default();
    let plan = *ds.plan();
    let rows_per_unit = exp.manifest.rows_per_unit();
    let workers = pool.current_num_threads();
    let (tx, rx) = sync_channel::<Encoded>(workers * QUEUED_PER_WORKER);
    let writers = Writers {
        ds: &ds,
        lock: &lock,
        queue: Mutex::new(rx),
        failed: AtomicBool::new(false),
        error: Mutex::new(None),
        written: AtomicU64::new(0),
        shots: AtomicU64::new(0),
        rows_per_unit,
        progress,
    };
    let halted = run_chunks(&pool, exp, &ds, &opts, &writers, tx, &found);
    let Found {
        skipped,
        redone,
        redone_parts,
    } = found;
    let Writers {
        error,
        written,
        shots,
        ..
    } = writers;
    // A failure outranks a stop request that came at the same time.
    match (
        error.into_inner().unwrap_or_else(PoisonError::into_inner),
        halted,
    ) {
        (Some(e), _) => return Err(e),
        (None, Err(Halt::Stopped(signal))) => {
            return Err(DatasetError::Interrupted {
                signal,
                done: written.into_inner() + skipped.into_inner(),
                total: planned_parts(&plan, opts.shard),
            })
        }
        (None, Err(Halt::Failed)) => unreachable!("every failure records its error"),
        (None, Ok(())) => {}
    }
    let seconds = t0.elapsed().as_secs_f64();
    let t1 = Instant::now();
    // A stop that came as the last part was written: no summary.
    if let Some(signal) = opts.stop.requested() {
        return Err(DatasetError::Interrupted {
            signal,
            done: written.into_inner() + skipped.into_inner(),
            total: planned_parts(&plan, opts.shard),
        });
    }
    let summary = if opts.shard.is_none() {
        let summary = pool.install(|| summarize_dataset(&ds))?;
        write_dataset_summary(&ds, &summary)?;
        Some(summary)
    } else {
        None
    };
    Ok(RunReport {
        out: out.to_path_buf(),
        written: written.into_inner(),
        redone: redone.into_inner(),
        redone_parts: redone_parts
            .into_inner()
            .unwrap_or_else(PoisonError::into_inner),
        skipped: skipped.into_inner(),
        shots: shots.into_inner(),
        seconds,
        summary_seconds: t1.elapsed().as_secs_f64(),
        summary,
        lock,
    })
}
