//! The results folder `OUT` and everything about it: the manifest and the
//! experiment it resolves to, the chunk plan, the shot-file schema, atomic
//! writes with SHA-256 digests, the one validating reader, the lock, and the
//! streaming summary. `run`, `summarize`, `report` and `verify` all go
//! through [`Dataset`], so each check lives in one place.
//!
//! Layout: see [`layout`]. Guarantees:
//! * a part is accepted only if its digest, its footer (engine, manifest
//!   hash, derived digest, level, part, shot range) and its rows check out;
//! * nothing about an accepted manifest can fail once OUT exists (every
//!   derived quantity is computed and checked before the first write);
//! * memory does not grow with the number of shots or chunks.

pub(crate) mod confined;
pub(crate) mod digest;
pub(crate) mod error;
pub(crate) mod inventory;
pub(crate) mod layout;
pub(crate) mod lease;
pub(crate) mod lock;
pub(crate) mod parquet_file;
pub(crate) mod parts_digest;
pub(crate) mod read;
pub(crate) mod rows;
pub(crate) mod schema;
pub(crate) mod shards;
pub(crate) mod write;

pub use layout::is_temp_name;
pub use lock::{host_name, Claim, Lock, LockError};
pub use parts_digest::summarized_parts_digest;
pub use read::PartProblem;
pub use schema::{column_names, RowLayout, Rows, Schema, TrialRows};

pub use error::DatasetError;
pub use inventory::SYMLINK_PROBLEM;

use crate::experiment::plan::{Chunk, Plan};
use crate::experiment::record::Record;
use crate::experiment::{Experiment, ENGINE};
use crate::store::confined::write_atomic;
use crate::store::layout::{Layout, MANIFEST_FILE};
use crate::store::read::{read_part, Expect};
use crate::store::schema::PartRows;
use crate::store::write::{encode_part, write_part, EncodedPart, PartMeta};
use std::fs;
use std::io;
use std::path::{Path, PathBuf};

/// An opened results folder with a validated experiment record.
#[derive(Clone, Debug)]
pub struct Dataset {
    layout: Layout,
    record: Record,
    plan: Plan,
    meta: PartMeta,
}

/// One problem found by [`Dataset::verify`].
#[derive(Debug)]
pub struct Finding {
    /// The file at fault.
    pub path: PathBuf,
    /// What is wrong (a [`PartProblem`] or a stray file).
    pub problem: String,
}

impl Dataset {
    fn from_record(root: &Path, record: Record) -> Dataset {
        let m = &record.manifest;
        let plan = m.plan();
        let controllers: Vec<String> = m.controllers().iter().map(|c| c.name.clone()).collect();
        let layout = if m.sequence().is_some() {
            Layout::for_trials(
                root,
                controllers.clone(),
                m.levels.len(),
                plan.chunks_per_level(),
            )
        } else {
            Layout::new(root, m.levels.len(), plan.chunks_per_level())
        };
        let meta = PartMeta {
            engine: record.engine.clone(),
            identity: record.manifest.identity_hash(),
            rows_digest: record.derived.rows_digest(),
            controllers,
        };
        Dataset {
            layout,
            record,
            plan,
            meta,
        }
    }

    /// Open an existing results folder for reading: `manifest.json` is read
    /// back through the validating parsers and cross-checked.
    pub fn open(out: &Path) -> Result<Dataset, DatasetError> {
        if !out.exists() {
            return Err(DatasetError::NoSuchFolder {
                path: out.to_path_buf(),
            });
        }
        if !out.is_dir() {
            return Err(DatasetError::NotAFolder {
                path: out.to_path_buf(),
            });
        }
        let record = load_record(out)?;
        Ok(Dataset::from_record(out, record))
    }

    /// [`Dataset::create_for`] taking the whole folder.
    pub fn create(out: &Path, exp: &Experiment) -> Result<(Dataset, Lock), DatasetError> {
        Dataset::create_for(out, exp, Claim::All)
    }

    /// Create `out` for `exp`, or resume it if it already holds `exp` or an
    /// experiment that `exp` extends (more shots per level, levels appended;
    /// see [`manifest::Manifest::extension_to`]), and take `claim` on it
    /// ([`lock`]). Refuses a folder that holds anything else, another
    /// engine's output, or derived quantities that differ from this binary's,
    /// naming the difference. Runs of one experiment with distinct shards may
    /// create the folder at the same time.
    pub fn create_for(
        out: &Path,
        exp: &Experiment,
        claim: Claim,
    ) -> Result<(Dataset, Lock), DatasetError> {
        let fresh = Record::of(exp);
        check_resumable(out, &fresh)?;
        fs::create_dir_all(out).map_err(DatasetError::io(out))?;
        let lock = Lock::acquire(out, claim, "run")?;
        // Re-check under the lock: another run may have claimed the folder
        // between the first check and taking the lock.
        check_resumable(out, &fresh)?;
        let ds = Dataset::from_record(out, fresh);
        ds.publish_record()?;
        ds.check_folders()?;
        ds.remove_temp_files(claim)?;
        Ok((ds, lock))
    }

    /// Take `claim` on this folder for `airgem command` (e.g. `summarize`
    /// takes [`Claim::All`], so it never runs while a shard does).
    pub fn lock(&self, claim: Claim, command: &str) -> Result<Lock, DatasetError> {
        Ok(Lock::acquire(self.layout.root(), claim, command)?)
    }

    /// Write `manifest.json` unless it already holds this record's text.
    /// A new record is published by hard-linking a uniquely named temporary
    /// file, which fails if the name exists (atomically, on NFS too): of
    /// two runs of different experiments creating one folder at the same
    /// time, exactly one wins and the other is refused.
    fn publish_record(&self) -> Result<(), DatasetError> {
        let path = self.layout.manifest();
        let text = self.record.to_text();
        if confined::read_nofollow(&path).ok().as_deref() == Some(text.as_bytes()) {
            return Ok(());
        }
        let tmp = path.with_file_name(format!(
            ".{MANIFEST_FILE}.{}.{}.tmp",
            lock::host_name(),
            std::process::id()
        ));
        let result = (|| -> io::Result<()> {
            write_atomic(self.layout.root(), &tmp, text.as_bytes())?;
            match fs::hard_link(&tmp, &path) {
                Ok(()) => Ok(()),
                // A record of the same experiment in another layout of its
                // text (check_resumable compared hashes): rewrite it.
                Err(e) if e.kind() == io::ErrorKind::AlreadyExists => {
                    if fs::symlink_metadata(&path)?.is_symlink() {
                        return Err(confined::symlink_error(&path));
                    }
                    fs::rename(&tmp, &path)
                }
                Err(e) => Err(e),
            }
        })();
        let _ = fs::remove_file(&tmp);
        result.map_err(DatasetError::io(&path))?;
        // Another run may have published its record first.
        check_resumable(self.layout.root(), &self.record)?;
        fs::File::open(self.layout.root())
            .and_then(|d| d.sync_all())
            .map_err(DatasetError::io(self.layout.root()))
    }
    /// The folder's paths.
    pub fn layout(&self) -> &Layout {
        &self.layout
    }

    /// The experiment record.
    pub fn record(&self) -> &Record {
        &self.record
    }

    /// The chunk plan.
    pub fn plan(&self) -> &Plan {
        &self.plan
    }

    fn expect(&self, c: &Chunk) -> Expect<'_> {
        Expect {
            meta: &self.meta,
            chunk: *c,
            noise: self.record.levels()[c.level],
            spec: self.record.gem.spec,
            tangent_dims: self.record.gem.tangent_basis.len(),
            rows_per_unit: self.record.manifest.rows_per_unit(),
            disturbed: self.record.manifest.disturbance.is_some(),
        }
    }

    /// Is this a sequence experiment (trial parts rather than shot parts)?
    pub fn is_sequence(&self) -> bool {
        self.record.manifest.sequence().is_some()
    }

    /// Read and verify shot part `c`.
    pub fn read_part(&self, c: &Chunk) -> Result<Rows, PartProblem> {
        self.read_part_as(c)
    }

    /// Read and verify part `c` as rows of kind `R` ([`Rows`] of a shot
    /// experiment, [`TrialRows`] of a sequence experiment).
    pub fn read_part_as<R: PartRows>(&self, c: &Chunk) -> Result<R, PartProblem> {
        read_part(&self.layout, &self.expect(c))
    }

    /// Verify part `c`, whatever the experiment's kind.
    pub fn check_part(&self, c: &Chunk) -> Result<(), PartProblem> {
        if self.is_sequence() {
            self.read_part_as::<TrialRows>(c).map(drop)
        } else {
            self.read_part_as::<Rows>(c).map(drop)
        }
    }

    /// Read part `c` as a summary or report must: `Ok(None)` if it is
    /// missing (an incomplete run), an error if it is present but not
    /// accepted.
    pub fn read_present_part<R: PartRows>(&self, c: &Chunk) -> Result<Option<R>, DatasetError> {
        match self.read_part_as(c) {
            Ok(rows) => Ok(Some(rows)),
            Err(PartProblem::Missing) => Ok(None),
            Err(problem) => Err(DatasetError::BadPart {
                path: self.layout.part(c),
                problem,
            }),
        }
    }

    /// Fold the present parts of the partition (`controller`, `level`) in
    /// part order: each part's rows are reduced by `part`, and the results
    /// are merged into `acc` in part order by `merge`. Parts are read and
    /// reduced in parallel windows of bounded size, so memory stays bounded
    /// and the result does not depend on the thread count. Fails on the
    /// first part that is present but not accepted.
    pub fn fold_partition<R: PartRows, P: Send, A>(
        &self,
        controller: usize,
        level: usize,
        mut acc: A,
        part: impl Fn(&R) -> P + Sync,
        mut merge: impl FnMut(&mut A, P),
    ) -> Result<A, DatasetError> {
        use rayon::prelude::*;
        const WINDOW: u64 = 64;
        let cpl = self.plan.chunks_per_level();
        let mut k0 = 0;
        while k0 < cpl {
            crate::interrupt::check()?;
            let k1 = (k0 + WINDOW).min(cpl);
            let states: Vec<Option<P>> = (k0..k1)
                .into_par_iter()
                .map(|k| {
                    let c = self.plan.chunk_of(controller, level, k);
                    Ok(self.read_present_part(&c)?.map(|rows| part(&rows)))
                })
                .collect::<Result<_, DatasetError>>()?;
            for p in states.into_iter().flatten() {
                merge(&mut acc, p);
            }
            k0 = k1;
        }
        Ok(acc)
    }

    /// Encode and atomically write part `c` with its digest
    /// ([`Dataset::encode_part`], then [`Dataset::store_part`]).
    pub fn write_part(&self, c: &Chunk, rows: &impl PartRows) -> Result<(), DatasetError> {
        self.store_part(c, &self.encode_part(c, rows)?)
    }

    /// The Parquet bytes of part `c` (rows and footer metadata) and their
    /// digest: CPU work only, nothing is written.
    pub fn encode_part(
        &self,
        c: &Chunk,
        rows: &impl PartRows,
    ) -> Result<EncodedPart, DatasetError> {
        encode_part(rows, c, &self.meta).map_err(DatasetError::io(self.layout.part(c)))
    }

    /// Atomically write part `c`, already encoded by
    /// [`Dataset::encode_part`], and then its digest: I/O only.
    pub fn store_part(&self, c: &Chunk, part: &EncodedPart) -> Result<(), DatasetError> {
        write_part(&self.layout, c, part).map_err(DatasetError::io(self.layout.part(c)))
    }
}

fn load_record(out: &Path) -> Result<Record, DatasetError> {
    let path = out.join(MANIFEST_FILE);
    let text = match confined::read_nofollow(&path).and_then(|b| {
        String::from_utf8(b)
            .map_err(|_| io::Error::new(io::ErrorKind::InvalidData, "not UTF-8 text"))
    }) {
        Ok(t) => t,
        Err(e) if e.kind() == io::ErrorKind::NotFound => {
            return Err(DatasetError::MissingRecord { path })
        }
        Err(e) => return Err(DatasetError::io(&path)(e)),
    };
    Record::parse(&text).map_err(|e| {
        let message = e.to_string();
        let engine = serde_json::from_str::<serde_json::Value>(&text)
            .ok()
            .and_then(|v| v.get("engine").and_then(|e| e.as_str()).map(String::from));
        match engine {
            Some(e) if e != ENGINE => DatasetError::OtherEngine {
                path: out.to_path_buf(),
                stored: e,
                this: ENGINE,
            },
            _ => DatasetError::BadRecord { path, message },
        }
    })
}

/// Is `out` absent, empty (but for airgem's own leftovers), or a folder of
/// exactly this experiment, engine and derived quantities?
fn check_resumable(out: &Path, fresh: &Record) -> Result<(), DatasetError> {
    if !out.exists() {
        return Ok(());
    }
    if !out.is_dir() {
        return Err(DatasetError::NotAFolder {
            path: out.to_path_buf(),
        });
    }
    let leftovers_only = fs::read_dir(out)
        .map_err(DatasetError::io(out))?
        .flatten()
        .all(|e| {
            let name = e.file_name().to_string_lossy().into_owned();
            name == ".lock" || name == lock::LOCKS_DIR || is_temp_name(&name)
        });
    if leftovers_only {
        return Ok(());
    }
    if !out.join(MANIFEST_FILE).exists() {
        return Err(DatasetError::NotResults {
            path: out.to_path_buf(),
        });
    }
    let stored = match load_record(out) {
        Ok(r) => r,
        Err(DatasetError::BadRecord { path, message }) => {
            return Err(DatasetError::BadRecord {
                path,
                message: format!("{message}; refusing to resume"),
            })
        }
        Err(e) => return Err(e),
    };
    if let Err(fields) = stored.manifest.extension_to(&fresh.manifest) {
        return Err(DatasetError::DifferentExperiment {
            path: out.to_path_buf(),
            name: stored.manifest.name.clone(),
            fields: fields.join(", "),
        });
    }
    if stored.engine != fresh.engine {
        return Err(DatasetError::OtherEngine {
            path: out.to_path_buf(),
            stored: stored.engine,
            this: ENGINE,
        });
    }
    if let Some(what) = stored.derived.first_difference(&fresh.derived) {
        return Err(DatasetError::DerivedDiffers {
            path: out.to_path_buf(),
            what,
        });
    }
    // Growing may not rename what is on disk: the partition and part names
    // are padded to the widest index, so crossing 10, 100, ... levels (or
    // 10^5, ... parts per level) would orphan every existing part.
    let (was, now) = (
        Dataset::from_record(out, stored).layout,
        Dataset::from_record(out, fresh.clone()).layout,
    );
    for (a, b) in [
        (was.level_name(0), now.level_name(0)),
        (was.part_name(0), now.part_name(0)),
    ] {
        if a != b {
            return Err(DatasetError::Renames {
                path: out.to_path_buf(),
                from: a,
                to: b,
            });
        }
    }
    Ok(())
}
