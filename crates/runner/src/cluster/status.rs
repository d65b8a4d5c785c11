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

use crate::store::lease::Lease;
use crate::store::lock::{self, Claim};
use crate::store::parts_digest::{digest_text, hex, summary_state, SummaryState, WINDOW};
use crate::store::read::PartProblem;
use crate::store::{Dataset, DatasetError};
use rayon::prelude::*;
use serde::Serialize;
use sha2::{Digest, Sha256};
use std::num::NonZeroU64;
use std::path::{Path, PathBuf};

/// How many bad parts a [`Status`] lists by name.
pub const BAD_LISTED: usize = 20;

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

/// The status of the results folder `out`; per shard for a split into
/// `shards` (if None: the N recorded by the last sharded run, if any).
pub fn status(out: &Path, shards: Option<NonZeroU64>) -> Result<Status, DatasetError> {
    let ds = Dataset::open(out)?;
    let plan = *ds.plan();
    let layout = ds.layout();
    let split = match shards {
        Some(n) => Some((n.get(), ShardSource::Given)),
        None => crate::store::shards::recorded_shards(out)?.map(|n| (n, ShardSource::Recorded)),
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
