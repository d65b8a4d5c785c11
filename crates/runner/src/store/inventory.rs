//! What is in a results folder besides what the plan names, and the one
//! acceptance rule of every command: the folders the layout needs (never a
//! file or a link where one belongs), airgem's own temporary files (removed
//! by the claim that owns them), stray files and symbolic links (refused by
//! `run`, `summarize` and `report`, listed by `verify` and `status`), and
//! the check of every planned part.

use crate::store::confined;
use crate::store::digest::{check_digest_list, FileCheck};
use crate::store::layout::{
    is_report_file, is_temp_name, REPORT_DIGESTS, REPORT_DOCUMENTS, TOP_DIGESTS,
};
use crate::store::lock::Claim;
use crate::store::parts_digest;
use crate::store::{Dataset, DatasetError, Finding};
use std::fs;
use std::io;
use std::path::{Path, PathBuf};

impl Dataset {
    /// Every partition (controller, level) with its folder under `tree`.
    pub(crate) fn partition_dirs<'a>(
        &'a self,
        tree: &'a Path,
    ) -> impl Iterator<Item = (usize, usize, PathBuf)> + 'a {
        (0..self.plan.controllers()).flat_map(move |ci| {
            (0..self.plan.levels()).map(move |l| (ci, l, tree.join(self.layout.partition(ci, l))))
        })
    }

    /// The data tree (`shots/` or `trials/`) and `digests/`.
    pub(crate) fn trees(&self) -> [PathBuf; 2] {
        [self.layout.data_dir(), self.layout.digests_dir()]
    }

    /// Refuse a file where the layout needs a folder (`shots/` or
    /// `trials/`, `digests/`, a controller's folder or a partition), before
    /// any part is computed.
    pub(crate) fn check_folders(&self) -> Result<(), DatasetError> {
        let trees = self.trees();
        let controllers = trees.iter().flat_map(|t| {
            (0..self.layout.controllers().len())
                .map(move |ci| t.join(self.layout.controller_name(ci)))
        });
        let partitions = trees
            .iter()
            .flat_map(|t| self.partition_dirs(t).map(|(_, _, d)| d));
        for dir in trees.iter().cloned().chain(controllers).chain(partitions) {
            match fs::symlink_metadata(&dir) {
                Ok(m) if m.is_symlink() => return Err(DatasetError::Symlink { path: dir }),
                Ok(m) if !m.is_dir() => {
                    return Err(DatasetError::InTheWay {
                        path: dir,
                        what: "a file where a folder belongs",
                    })
                }
                Ok(_) => {}
                Err(e) if e.kind() == io::ErrorKind::NotFound => {}
                Err(e) => return Err(DatasetError::io(&dir)(e)),
            }
        }
        Ok(())
    }

    /// Remove airgem's own temporary files (left by an interrupted write)
    /// that belong to `claim`: all of them for the whole folder, only those
    /// of its own parts for a shard (other shards may be writing theirs).
    pub(crate) fn remove_temp_files(&self, claim: Claim) -> Result<(), DatasetError> {
        let shard = match claim {
            Claim::All => None,
            Claim::Shard { k, n } => Some((k, n)),
        };
        let trees = self.trees();
        let mut tops: Vec<PathBuf> = Vec::new();
        if shard.is_none() {
            tops.push(self.layout.root().to_path_buf());
            tops.extend(trees.iter().cloned());
        }
        let dirs = tops.into_iter().map(|d| (None, d)).chain(
            trees
                .iter()
                .flat_map(|t| self.partition_dirs(t).map(|(ci, l, d)| (Some((ci, l)), d))),
        );
        for (partition, dir) in dirs {
            let Ok(entries) = fs::read_dir(&dir) else {
                continue;
            };
            for e in entries.flatten() {
                let name = e.file_name().to_string_lossy().into_owned();
                if !is_temp_name(&name) {
                    continue;
                }
                match e.file_type() {
                    Ok(t) if t.is_file() => {}
                    Ok(t) if t.is_symlink() => return Err(DatasetError::Symlink { path: e.path() }),
                    Ok(t) if t.is_dir() => {
                        return Err(DatasetError::InTheWay {
                            path: e.path(),
                            what: "a folder named like airgem's temporary files",
                        })
                    }
                    _ => {
                        return Err(DatasetError::InTheWay {
                            path: e.path(),
                            what: "something that is not a regular file, named like airgem's temporary files,",
                        })
                    }
                }
                let owned = match (shard, partition) {
                    (None, _) => true,
                    (Some(_), None) => false,
                    (Some(sh), Some((ci, l))) => temp_part_index(&name).is_some_and(|k| {
                        self.plan.in_shard(&self.plan.chunk_of(ci, l, k), Some(sh))
                    }),
                };
                if owned {
                    fs::remove_file(e.path()).map_err(DatasetError::io(e.path()))?;
                }
            }
        }
        Ok(())
    }

    /// Files under the data tree (`shots/` or `trials/`) and `digests/`
    /// that the plan does not name (hidden files, which readers skip,
    /// excepted).
    pub fn strays(&self) -> Result<Vec<PathBuf>, DatasetError> {
        let mut out = Vec::new();
        let [data, digests] = self.trees();
        for (tree, suffix) in [(data, ""), (digests, ".sha256")] {
            // The summary's and the report's digests sit at the top of digests/.
            let top_digest = |name: &str, is_dir: bool| {
                !is_dir && suffix == ".sha256" && TOP_DIGESTS.contains(&name)
            };
            // A sequence experiment's tree holds controller folders first.
            let mut partitions: Vec<PathBuf> = Vec::new();
            if self.layout.controllers().is_empty() {
                partitions.push(tree.clone());
            } else {
                for (name, path, is_dir) in list(&tree)? {
                    if top_digest(&name, is_dir) {
                        continue;
                    }
                    let known = (0..self.layout.controllers().len())
                        .any(|ci| self.layout.controller_name(ci) == name);
                    if known && is_dir {
                        partitions.push(path);
                    } else {
                        out.push(path);
                    }
                }
            }
            let top = tree.clone();
            for dir in partitions {
                for (name, path, is_dir) in list(&dir)? {
                    if dir == top && top_digest(&name, is_dir) {
                        continue;
                    }
                    let level =
                        (0..self.plan.levels()).find(|l| self.layout.level_name(*l) == name);
                    match level {
                        Some(_) if is_dir => {
                            for (file, p, _) in list(&path)? {
                                if !self.is_part_file(&file, suffix) {
                                    out.push(p);
                                }
                            }
                        }
                        _ => out.push(path),
                    }
                }
            }
        }
        out.sort();
        Ok(out)
    }

    /// Is `file` the name of a planned part (with `suffix`: `""` for the
    /// part, `".sha256"` for its digest)?
    fn is_part_file(&self, file: &str, suffix: &str) -> bool {
        file.strip_suffix(suffix)
            .and_then(|f| f.strip_prefix("part-"))
            .and_then(|f| f.strip_suffix(".parquet"))
            .and_then(|k| k.parse::<u64>().ok())
            .is_some_and(|k| {
                k < self.plan.chunks_per_level()
                    && format!("{}{suffix}", self.layout.part_name(k)) == file
            })
    }

    /// Every symbolic link under OUT (see [`confined`]): airgem never reads
    /// or writes through one, so a folder holding one is not accepted.
    pub fn symlinks(&self) -> Result<Vec<PathBuf>, DatasetError> {
        let root = self.layout.root();
        confined::symlinks_under(root).map_err(DatasetError::io(root))
    }

    /// Fail on the first symbolic link under OUT ([`Dataset::symlinks`]),
    /// then on the first stray file ([`Dataset::strays`]): readers of
    /// `shots/` would pick a stray up, so no summary is made beside one.
    /// The one acceptance rule of `run`, `summarize`, `report` and
    /// `status`.
    pub fn refuse_strays(&self) -> Result<(), DatasetError> {
        if let Some(path) = self.symlinks()?.into_iter().next() {
            return Err(DatasetError::Symlink { path });
        }
        match self.strays()?.into_iter().next() {
            Some(path) => Err(DatasetError::Stray { path }),
            None => Ok(()),
        }
    }

    /// Check every planned part and look for stray files: one finding per
    /// missing, damaged or foreign file, in path order.
    pub fn verify(&self) -> Result<Vec<Finding>, DatasetError> {
        use rayon::prelude::*;
        let mut findings: Vec<Finding> = (0..self.plan.total_chunks())
            .into_par_iter()
            .filter_map(|g| {
                // After a signal the remaining parts are skipped quickly.
                if crate::interrupt::signalled().is_some() {
                    return None;
                }
                let c = self.plan.chunk_at(g);
                self.check_part(&c).err().map(|p| Finding {
                    path: self.layout.part(&c),
                    problem: p.to_string(),
                })
            })
            .collect();
        crate::interrupt::check()?;
        findings.extend(self.strays()?.into_iter().map(|path| Finding {
            path,
            problem: "not a file of this experiment".to_string(),
        }));
        findings.extend(self.symlinks()?.into_iter().map(|path| Finding {
            path,
            problem: SYMLINK_PROBLEM.to_string(),
        }));
        for (path, check) in parts_digest::check_summary_files(&self.layout)? {
            if let FileCheck::Damaged(why) = check {
                findings.push(Finding { path, problem: why });
            }
        }
        let root = self.layout.root();
        let report = root.join(REPORT_DIGESTS);
        let damaged = check_digest_list(root, &report, is_report_file, &REPORT_DOCUMENTS)
            .map_err(DatasetError::io(&report))?;
        findings.extend(damaged.into_iter().flatten().map(|(path, why)| Finding {
            path,
            problem: format!("a file of the report: {why} (`airgem report` draws it again)"),
        }));
        findings.sort_by(|a, b| a.path.cmp(&b.path));
        Ok(findings)
    }
}

/// What `verify` and `status` say of a symbolic link under OUT.
pub const SYMLINK_PROBLEM: &str =
    "a symbolic link: airgem never reads or writes through one (it could point outside the results folder); remove it";

/// The entries of `dir` that are not hidden (name, path, is a folder);
/// nothing if `dir` does not exist.
fn list(dir: &Path) -> Result<Vec<(String, PathBuf, bool)>, DatasetError> {
    let entries = match fs::read_dir(dir) {
        Ok(e) => e,
        Err(e) if e.kind() == io::ErrorKind::NotFound => return Ok(Vec::new()),
        Err(e) => return Err(DatasetError::io(dir)(e)),
    };
    let mut out = Vec::new();
    for e in entries {
        let e = e.map_err(DatasetError::io(dir))?;
        let name = e.file_name().to_string_lossy().into_owned();
        if name.starts_with('.') || name.starts_with('_') {
            continue;
        }
        let is_dir = e.file_type().is_ok_and(|t| t.is_dir());
        out.push((name, e.path(), is_dir));
    }
    out.sort();
    Ok(out)
}

/// The part index named by a temporary file of a part or of its digest
/// (`.part-K.parquet.tmp`, `.part-K.parquet.sha256.tmp`).
fn temp_part_index(name: &str) -> Option<u64> {
    let k = name.strip_prefix(".part-")?;
    let k = k
        .strip_suffix(".parquet.tmp")
        .or_else(|| k.strip_suffix(".parquet.sha256.tmp"))?;
    k.parse().ok()
}
