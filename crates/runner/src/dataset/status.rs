//! Where a run stands: every planned part read and verified exactly as a
//! resume reads it, counted per level and (for a split into N shards) per
//! shard; the leases of the runs at work; and whether the summary is
//! current. Used by `airgem status` and `airgem slurm --resubmit`.
//!
//! The summary is current if `summary.parquet` records, under the footer
//! key [`PARTS_DIGEST_KEY`], the [`parts digest`](summarized_parts_digest)
//! of exactly the parts that are accepted now, and `summary.md` exists.
//! The parts digest is the SHA-256 of the digest files of the accepted
//! parts, concatenated in plan order.

use crate::dataset::digest::{check_with_digest, FileCheck};
use crate::dataset::layout::Layout;
use crate::dataset::lock::{self, Claim, Lease};
use crate::dataset::parquet_file::ParquetFile;
use crate::dataset::plan::Chunk;
use crate::dataset::read::PartProblem;
use crate::dataset::{Dataset, DatasetError};
use bytes::Bytes;
use rayon::prelude::*;
use serde::Serialize;
use sha2::{Digest, Sha256};
use std::fs;
use std::io;
use std::num::NonZeroU64;
use std::path::{Path, PathBuf};

/// Footer key of `summary.parquet` holding the parts digest it was
/// computed from.
pub const PARTS_DIGEST_KEY: &str = "airgem.parts_digest";

/// How many bad parts a [`Status`] lists by name.
pub const BAD_LISTED: usize = 20;

/// Parts read at once (bounded memory).
const WINDOW: u64 = 256;

/// Counts of parts and shots.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct Counts {
    /// Planned parts.
    pub parts: u64,
    /// Parts present and accepted.
    pub complete: u64,
    /// Parts not on disk, or without a digest (an interrupted write).
    pub missing: u64,
    /// Parts on disk but damaged or foreign (a resume redoes them).
    pub bad: u64,
    /// Shots in the complete parts.
    pub shots_done: u64,
    /// Shots planned.
    pub shots_planned: u64,
}

impl Counts {
    /// Every planned part is complete.
    pub fn is_complete(&self) -> bool {
        self.complete == self.parts
    }

    fn add(&mut self, state: &State, shots: u64) {
        self.parts += 1;
        self.shots_planned += shots;
        match state {
            State::Complete(_) => {
                self.complete += 1;
                self.shots_done += shots;
            }
            State::Missing => self.missing += 1,
            State::Bad(_) => self.bad += 1,
        }
    }
}

/// One level's counts.
#[derive(Clone, Debug, Serialize)]
pub struct LevelStatus {
    /// Level index.
    pub level: usize,
    /// Noise multiplier.
    pub noise: f64,
    /// Its parts and shots.
    #[serde(flatten)]
    pub counts: Counts,
}

/// A lease, as reported.
#[derive(Clone, Debug, Serialize)]
pub struct LeaseView {
    /// The lease file.
    pub file: PathBuf,
    /// What it claims ("shard 2/4", "the whole folder").
    pub claim: String,
    /// The airgem command holding it.
    pub command: Option<String>,
    /// Host of the holder.
    pub host: Option<String>,
    /// Pid of the holder on its host.
    pub pid: Option<u32>,
    /// Seconds since its last renewal.
    pub age: u64,
    /// Live (its run is at work) or stale (its run is gone).
    pub live: bool,
    /// Why live or stale.
    pub reason: String,
}

impl From<&Lease> for LeaseView {
    fn from(l: &Lease) -> LeaseView {
        LeaseView {
            file: l.path.clone(),
            claim: l.claim.to_string(),
            command: l.holder.as_ref().map(|h| h.command.clone()),
            host: l.holder.as_ref().map(|h| h.host.clone()),
            pid: l.holder.as_ref().map(|h| h.pid),
            age: l.age,
            live: l.live,
            reason: l.reason.clone(),
        }
    }
}

/// One shard's counts and lease.
#[derive(Clone, Debug, Serialize)]
pub struct ShardStatus {
    /// Shard index K of K/N.
    pub shard: u64,
    /// Its parts and shots.
    #[serde(flatten)]
    pub counts: Counts,
    /// Its lease, if a run of it is at work or left one behind.
    pub lease: Option<LeaseView>,
}

/// Where the shard count N came from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum ShardSource {
    /// Given by the caller (`--shards N`).
    Given,
    /// Recorded in `OUT/.locks/shards` by the last sharded run.
    Recorded,
}

/// Progress per shard of a split into N.
#[derive(Clone, Debug, Serialize)]
pub struct ShardsStatus {
    /// N.
    pub n: u64,
    /// Where N came from.
    pub source: ShardSource,
    /// Every shard that owns at least one part, in index order (shards
    /// with an index >= the number of parts own none and are complete).
    pub shards: Vec<ShardStatus>,
    /// Shards with a live lease (at work now).
    pub running: Vec<u64>,
    /// Incomplete shards without a live lease: the ones to resubmit.
    pub resubmit: Vec<u64>,
}

/// Whether `summary.parquet` and `summary.md` describe the parts on disk.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum SummaryState {
    /// Written from exactly the parts accepted now.
    Current,
    /// Written from other parts, or `summary.md` is missing, or a part is
    /// bad now.
    Stale,
    /// Not written.
    Absent,
    /// Written without a parts digest or without its own digest files (an
    /// older release, or a summary interrupted before its digests), or
    /// unreadable: cannot be told.
    Unrecorded,
    /// `summary.parquet` or `summary.md` does not match its digest in
    /// `digests/`: damaged since it was written.
    Damaged,
}

impl SummaryState {
    /// A phrase for messages.
    pub fn describe(&self) -> &'static str {
        match self {
            SummaryState::Current => "current (computed from exactly the parts on disk)",
            SummaryState::Stale => "not current (computed from other parts than those on disk)",
            SummaryState::Absent => "not written",
            SummaryState::Unrecorded => {
                "not known to be current (it records no parts digest or has no digest of its own, or cannot be read): `airgem summarize` rewrites it"
            }
            SummaryState::Damaged => {
                "damaged (its bytes do not match its digest in digests/): `airgem summarize` rewrites it"
            }
        }
    }
}

/// A part that is on disk but not accepted.
#[derive(Clone, Debug, Serialize)]
pub struct BadPart {
    /// The part file.
    pub path: PathBuf,
    /// What is wrong with it.
    pub problem: String,
}

/// The state of a results folder.
#[derive(Clone, Debug, Serialize)]
pub struct Status {
    /// The folder.
    pub out: PathBuf,
    /// The experiment's name.
    pub name: String,
    /// The manifest hash.
    pub manifest_hash: String,
    /// What the counts of units are: `shots`, or `sequences` (a sequence
    /// experiment's levels count the sequences of every controller).
    pub unit: &'static str,
    /// Per level.
    pub levels: Vec<LevelStatus>,
    /// All levels together.
    pub total: Counts,
    /// Per shard, if N is known.
    pub shards: Option<ShardsStatus>,
    /// The summary.
    pub summary: SummaryState,
    /// What is wrong with a damaged summary (its file and why).
    pub summary_problem: Option<String>,
    /// The first [`BAD_LISTED`] bad parts, in plan order.
    pub bad: Vec<BadPart>,
    /// Files under the data tree or `digests/` that the plan does not name:
    /// `run`, `summarize` and `report` refuse the folder while one is there.
    pub strays: Vec<PathBuf>,
    /// Symbolic links anywhere under OUT: refused the same way.
    pub symlinks: Vec<PathBuf>,
    /// Every lease in the folder.
    pub leases: Vec<LeaseView>,
}

impl Status {
    /// Every part complete, the summary current, and nothing in the way:
    /// exactly when `run` would have nothing to do and `summarize` and
    /// `report` accept the folder.
    pub fn is_complete(&self) -> bool {
        self.total.is_complete()
            && self.summary == SummaryState::Current
            && self.strays.is_empty()
            && self.symlinks.is_empty()
    }

    /// A run holds a live lease on the folder.
    pub fn is_running(&self) -> bool {
        self.leases.iter().any(|l| l.live)
    }
}

/// `1,3-5,9` for the sorted indices `[1, 3, 4, 5, 9]` (the form of
/// `sbatch --array=`).
pub fn array_list(indices: &[u64]) -> String {
    let mut out: Vec<String> = Vec::new();
    let mut i = 0;
    while i < indices.len() {
        let mut j = i;
        while j + 1 < indices.len() && indices[j + 1] == indices[j] + 1 {
            j += 1;
        }
        out.push(if j > i {
            format!("{}-{}", indices[i], indices[j])
        } else {
            indices[i].to_string()
        });
        i = j + 1;
    }
    out.join(",")
}

enum State {
    /// Accepted, with the text of its digest file.
    Complete(String),
    Missing,
    Bad(PartProblem),
}

fn digest_text(layout: &Layout, c: &Chunk) -> Result<Option<String>, DatasetError> {
    let path = layout.digest(c);
    match fs::read_to_string(&path) {
        Ok(t) => Ok(Some(t)),
        Err(e) if e.kind() == io::ErrorKind::NotFound => Ok(None),
        Err(e) => Err(DatasetError::io(&path)(e)),
    }
}

/// The parts digest of the parts a summary of `ds` is computed from: every
/// part on disk, each of which the summary has just read and verified.
pub fn summarized_parts_digest(ds: &Dataset) -> Result<String, DatasetError> {
    let plan = *ds.plan();
    let layout = ds.layout();
    let mut h = Sha256::new();
    let mut g0 = 0;
    while g0 < plan.total_chunks() {
        crate::interrupt::check()?;
        let g1 = (g0 + WINDOW).min(plan.total_chunks());
        let texts: Vec<Option<String>> = (g0..g1)
            .into_par_iter()
            .map(|g| {
                let c = plan.chunk_at(g);
                if !layout.part(&c).is_file() {
                    return Ok(None);
                }
                digest_text(layout, &c)
            })
            .collect::<Result<_, DatasetError>>()?;
        for t in texts.into_iter().flatten() {
            h.update(t.as_bytes());
        }
        g0 = g1;
    }
    Ok(hex(&h.finalize()))
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// The parts digest recorded in `summary.parquet`: None if it is absent,
/// Some(None) if it records none or cannot be read.
fn recorded_parts_digest(path: &Path) -> Result<Option<Option<String>>, DatasetError> {
    let bytes = match crate::dataset::confined::read_nofollow(path) {
        Ok(b) => b,
        Err(e) if e.kind() == io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(DatasetError::io(path)(e)),
    };
    let Ok(file) = ParquetFile::parse(Bytes::from(bytes)) else {
        return Ok(Some(None));
    };
    let value = file
        .key_values()
        .into_iter()
        .find(|(k, _)| *k == PARTS_DIGEST_KEY)
        .and_then(|(_, v)| v.map(String::from));
    Ok(Some(value))
}

/// The status of the results folder `out`; per shard for a split into
/// `shards` (if None: the N recorded by the last sharded run, if any).
pub fn status(out: &Path, shards: Option<NonZeroU64>) -> Result<Status, DatasetError> {
    let ds = Dataset::open(out)?;
    let plan = *ds.plan();
    let layout = ds.layout();
    let split = match shards {
        Some(n) => Some((n.get(), ShardSource::Given)),
        None => lock::recorded_shards(out)?.map(|n| (n, ShardSource::Recorded)),
    };
    let leases = lock::leases(out)?;
    let rec = ds.record();
    let mut levels: Vec<LevelStatus> = rec
        .levels()
        .iter()
        .enumerate()
        .map(|(level, noise)| LevelStatus {
            level,
            noise: *noise,
            counts: Counts::default(),
        })
        .collect();
    let owning = split.map_or(0, |(n, _)| n.min(plan.total_chunks()));
    let mut per_shard = vec![Counts::default(); owning as usize];
    let mut total = Counts::default();
    let mut bad = Vec::new();
    let mut h = Sha256::new();
    let mut g0 = 0;
    while g0 < plan.total_chunks() {
        crate::interrupt::check()?;
        let g1 = (g0 + WINDOW).min(plan.total_chunks());
        let states: Vec<State> = (g0..g1)
            .into_par_iter()
            .map(|g| {
                let c = plan.chunk_at(g);
                Ok(match ds.check_part(&c) {
                    Ok(()) => match digest_text(layout, &c)? {
                        Some(t) => State::Complete(t),
                        // Removed since it was verified.
                        None => State::Missing,
                    },
                    Err(PartProblem::Missing | PartProblem::NoDigest) => State::Missing,
                    Err(p) => State::Bad(p),
                })
            })
            .collect::<Result<_, DatasetError>>()?;
        for (g, state) in (g0..g1).zip(states) {
            let c = plan.chunk_at(g);
            levels[c.level].counts.add(&state, c.len());
            total.add(&state, c.len());
            if let Some((n, _)) = split {
                per_shard[(g % n) as usize].add(&state, c.len());
            }
            match state {
                State::Complete(t) => h.update(t.as_bytes()),
                State::Bad(p) if bad.len() < BAD_LISTED => bad.push(BadPart {
                    path: layout.part(&c),
                    problem: p.to_string(),
                }),
                _ => {}
            }
        }
        g0 = g1;
    }
    let now = hex(&h.finalize());
    let (summary, summary_problem) = summary_state(layout, &now, total.bad)?;
    let strays = ds.strays()?;
    let symlinks = ds.symlinks()?;
    let shards = split.map(|(n, source)| {
        let lease_of = |k: u64| {
            leases
                .iter()
                .find(|l| l.claim == Claim::Shard { k, n })
                .map(LeaseView::from)
        };
        let shards: Vec<ShardStatus> = per_shard
            .iter()
            .enumerate()
            .map(|(k, counts)| ShardStatus {
                shard: k as u64,
                counts: *counts,
                lease: lease_of(k as u64),
            })
            .collect();
        let running: Vec<u64> = shards
            .iter()
            .filter(|s| s.lease.as_ref().is_some_and(|l| l.live))
            .map(|s| s.shard)
            .collect();
        let resubmit = shards
            .iter()
            .filter(|s| !s.counts.is_complete() && !running.contains(&s.shard))
            .map(|s| s.shard)
            .collect();
        ShardsStatus {
            n,
            source,
            shards,
            running,
            resubmit,
        }
    });
    Ok(Status {
        out: out.to_path_buf(),
        name: rec.manifest.name.clone(),
        manifest_hash: rec.hash.clone(),
        unit: if ds.is_sequence() {
            "sequences"
        } else {
            "shots"
        },
        levels,
        total,
        shards,
        summary,
        summary_problem,
        bad,
        strays,
        symlinks,
        leases: leases.iter().map(LeaseView::from).collect(),
    })
}

/// The summary files' integrity: each checked against its digest; a
/// damaged one named with its problem.
pub fn check_summary_files(layout: &Layout) -> Result<Vec<(PathBuf, FileCheck)>, DatasetError> {
    layout
        .summary_files()
        .into_iter()
        .map(|(path, digest, rel)| {
            let check = check_with_digest(&path, &digest, rel).map_err(DatasetError::io(&path))?;
            Ok((path, check))
        })
        .collect()
}

/// Whether the summary describes the parts accepted now, whose parts
/// digest is `now` (with `bad` parts on disk that are not accepted).
fn summary_state(
    layout: &Layout,
    now: &str,
    bad: u64,
) -> Result<(SummaryState, Option<String>), DatasetError> {
    let files = check_summary_files(layout)?;
    if let Some((path, FileCheck::Damaged(why))) = files
        .iter()
        .find(|(_, c)| matches!(c, FileCheck::Damaged(_)))
    {
        return Ok((
            SummaryState::Damaged,
            Some(format!("{}: {why}", path.display())),
        ));
    }
    if files[0].1 == FileCheck::Absent {
        return Ok((SummaryState::Absent, None));
    }
    if files.iter().any(|(_, c)| *c != FileCheck::Intact) {
        return Ok((SummaryState::Unrecorded, None));
    }
    Ok(match recorded_parts_digest(&layout.summary_parquet())? {
        None => (SummaryState::Absent, None),
        Some(None) => (SummaryState::Unrecorded, None),
        Some(Some(d)) if d == now && bad == 0 => (SummaryState::Current, None),
        Some(Some(_)) => (SummaryState::Stale, None),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn array_lists_compress_runs_of_indices() {
        assert_eq!(array_list(&[]), "");
        assert_eq!(array_list(&[2]), "2");
        assert_eq!(array_list(&[0, 1, 2, 3]), "0-3");
        assert_eq!(array_list(&[1, 3, 4, 5, 9]), "1,3-5,9");
        assert_eq!(array_list(&[0, 2, 4]), "0,2,4");
    }
}
