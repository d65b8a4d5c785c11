//! Where everything lives in a results folder `OUT`:
//!
//! ```text
//! OUT/manifest.json                               the experiment (canonical manifest + derived quantities)
//! OUT/shots/level=LL/part-KKKKK.parquet           the shot rows of chunk K of level L
//! OUT/trials/controller=C/level=LL/part-KKKKK.parquet
//!                                                 a sequence experiment's trial rows (whole sequences)
//! OUT/digests/<partition>/part-KKKKK.parquet.sha256
//!                                                 SHA-256 of that part (`sha256sum -c` format)
//! OUT/summary.parquet, OUT/summary.md             per-partition statistics
//! OUT/digests/summary.parquet.sha256, OUT/digests/summary.md.sha256
//!                                                 their SHA-256
//! OUT/.locks/                                    leases of the runs at work (see [`crate::store::lock`])
//! ```
//!
//! A partition is `level=LL` in a shot experiment and
//! `controller=C/level=LL` in a sequence experiment (C the controller's
//! name); its digests live under the same partition path in `digests/`.
//! `LL` is zero-padded to the width of the largest level index, so every
//! reader sorts partitions in level order; `KKKKK` to at least five digits.

use crate::experiment::plan::Chunk;
use std::path::{Path, PathBuf};

/// The paths of one results folder.
#[derive(Clone, Debug, PartialEq)]
pub struct Layout {
    root: PathBuf,
    /// `shots` or `trials`.
    tree: &'static str,
    /// Controller names of a sequence experiment (empty for shots).
    controllers: Vec<String>,
    level_width: usize,
    part_width: usize,
}

fn digits(n: u64) -> usize {
    n.max(1).ilog10() as usize + 1
}

impl Layout {
    /// The layout of a shot experiment in `root`: `levels` levels of
    /// `chunks_per_level` parts.
    pub fn new(root: &Path, levels: usize, chunks_per_level: u64) -> Layout {
        Layout {
            root: root.to_path_buf(),
            tree: SHOTS_DIR,
            controllers: Vec::new(),
            level_width: digits(levels.saturating_sub(1) as u64),
            part_width: digits(chunks_per_level.saturating_sub(1)).max(5),
        }
    }

    /// The layout of a sequence experiment in `root`: the controllers
    /// named `controllers`, each with `levels` levels of `chunks_per_level`
    /// parts.
    pub fn for_trials(
        root: &Path,
        controllers: Vec<String>,
        levels: usize,
        chunks_per_level: u64,
    ) -> Layout {
        Layout {
            tree: TRIALS_DIR,
            controllers,
            ..Layout::new(root, levels, chunks_per_level)
        }
    }

    /// The folder itself.
    pub fn root(&self) -> &Path {
        &self.root
    }

    /// `OUT/manifest.json`.
    pub fn manifest(&self) -> PathBuf {
        self.root.join(MANIFEST_FILE)
    }

    /// `OUT/summary.parquet`.
    pub fn summary_parquet(&self) -> PathBuf {
        self.root.join("summary.parquet")
    }

    /// `OUT/summary.md`.
    pub fn summary_md(&self) -> PathBuf {
        self.root.join("summary.md")
    }

    /// `OUT/digests/NAME.sha256`: the digest file of the top-level file
    /// `NAME` (one of [`SUMMARY_FILES`]).
    pub fn file_digest(&self, name: &str) -> PathBuf {
        self.digests_dir().join(format!("{name}.sha256"))
    }

    /// The summary's files, each with its digest file and the name its
    /// digest line records: `summary.parquet`, `summary.md`.
    pub fn summary_files(&self) -> [(PathBuf, PathBuf, &'static str); 2] {
        SUMMARY_FILES.map(|name| (self.root.join(name), self.file_digest(name), name))
    }

    /// The name of the data tree: `shots` or `trials`.
    pub fn tree(&self) -> &'static str {
        self.tree
    }

    /// `OUT/shots` (or `OUT/trials` for a sequence experiment).
    pub fn data_dir(&self) -> PathBuf {
        self.root.join(self.tree)
    }

    /// `OUT/digests`.
    pub fn digests_dir(&self) -> PathBuf {
        self.root.join(DIGESTS_DIR)
    }

    /// The controller names (empty for a shot experiment).
    pub fn controllers(&self) -> &[String] {
        &self.controllers
    }

    /// The folder name of controller `i`, e.g. `controller=mip`.
    pub fn controller_name(&self, i: usize) -> String {
        format!("controller={}", self.controllers[i])
    }

    /// The partition folder name of `level`, e.g. `level=03`.
    pub fn level_name(&self, level: usize) -> String {
        format!("level={level:0w$}", w = self.level_width)
    }

    /// The partition of (`controller`, `level`) relative to its tree, with
    /// `/` separators: `level=03`, or `controller=mip/level=03`.
    pub fn partition(&self, controller: usize, level: usize) -> String {
        if self.controllers.is_empty() {
            self.level_name(level)
        } else {
            format!(
                "{}/{}",
                self.controller_name(controller),
                self.level_name(level)
            )
        }
    }

    /// The file name of part `k`, e.g. `part-00012.parquet`.
    pub fn part_name(&self, k: u64) -> String {
        format!("part-{k:0w$}.parquet", w = self.part_width)
    }

    /// Path of part `c` relative to OUT, with `/` separators (as written in
    /// digest files).
    pub fn part_rel(&self, c: &Chunk) -> String {
        format!(
            "{}/{}/{}",
            self.tree,
            self.partition(c.controller, c.level),
            self.part_name(c.k)
        )
    }

    /// Path of part `c`.
    pub fn part(&self, c: &Chunk) -> PathBuf {
        self.data_dir()
            .join(self.partition(c.controller, c.level))
            .join(self.part_name(c.k))
    }

    /// Path of the digest file of part `c`.
    pub fn digest(&self, c: &Chunk) -> PathBuf {
        self.digests_dir()
            .join(self.partition(c.controller, c.level))
            .join(format!("{}.sha256", self.part_name(c.k)))
    }
}

/// The summary's files in OUT, in the order they are written.
pub const SUMMARY_FILES: [&str; 2] = ["summary.parquet", "summary.md"];
/// The report's digest file, relative to OUT: every file of the report,
/// one `sha256sum` line each.
pub const REPORT_DIGESTS: &str = "digests/report.sha256";
/// The report's documents, relative to OUT: every report has both, and
/// [`REPORT_DIGESTS`] names them.
pub const REPORT_DOCUMENTS: [&str; 2] = ["report.md", "report.html"];

/// Is `rel` (relative to OUT) a file a report writes: one of
/// [`REPORT_DOCUMENTS`] or a figure `figures/NAME.png` or `figures/NAME.svg`?
/// The lines of [`REPORT_DIGESTS`] may name only these.
pub fn is_report_file(rel: &str) -> bool {
    if REPORT_DOCUMENTS.contains(&rel) {
        return true;
    }
    let Some(name) = rel.strip_prefix("figures/") else {
        return false;
    };
    let stem = name
        .strip_suffix(".png")
        .or_else(|| name.strip_suffix(".svg"));
    stem.is_some_and(|s| !s.is_empty() && !s.starts_with('.') && !s.contains(['/', '\\']))
}

/// The digest files at the top of `OUT/digests`: the summary's two and the
/// report's one (`digests/report.sha256`, every file of the report).
pub const TOP_DIGESTS: [&str; 3] = [
    "summary.parquet.sha256",
    "summary.md.sha256",
    "report.sha256",
];
/// Name of the experiment record in OUT.
pub const MANIFEST_FILE: &str = "manifest.json";
/// Name of the shot-file tree in OUT.
pub const SHOTS_DIR: &str = "shots";
/// Name of the trial-file tree in OUT (a sequence experiment).
pub const TRIALS_DIR: &str = "trials";
/// Name of the digest tree in OUT.
pub const DIGESTS_DIR: &str = "digests";

/// Is `name` one of airgem's temporary files?
pub fn is_temp_name(name: &str) -> bool {
    name.starts_with('.') && name.ends_with(".tmp")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn report_files_are_the_documents_and_figures_only() {
        for rel in [
            "report.md",
            "report.html",
            "figures/sweep_dv.png",
            "figures/fig5_shots.svg",
        ] {
            assert!(is_report_file(rel), "{rel}");
        }
        for rel in [
            "report.json",
            "summary.md",
            "shots/level=0/part-00000.parquet",
            "figures/.png",
            "figures/.x.png",
            "figures/../summary.png",
            "figures/a/b.svg",
            "figures/sweep_dv.pdf",
            "../report.md",
        ] {
            assert!(!is_report_file(rel), "{rel}");
        }
    }

    #[test]
    fn partitions_are_padded_to_sort_in_level_order() {
        let l = Layout::new(Path::new("o"), 11, 3);
        assert_eq!(l.level_name(0), "level=00");
        assert_eq!(l.level_name(10), "level=10");
        let c = crate::experiment::plan::Plan::new(1, 11, 3, 1).chunk(2, 1);
        assert_eq!(l.part_rel(&c), "shots/level=02/part-00001.parquet");
        let t = Layout::for_trials(Path::new("o"), vec!["mip".into(), "lq".into()], 11, 3);
        let c = crate::experiment::plan::Plan::new(2, 11, 3, 1).chunk_of(1, 2, 1);
        assert_eq!(
            t.part_rel(&c),
            "trials/controller=lq/level=02/part-00001.parquet"
        );
        assert_eq!(
            t.digest(&c),
            Path::new("o/digests/controller=lq/level=02/part-00001.parquet.sha256")
        );
        let one = Layout::new(Path::new("o"), 1, 1);
        assert_eq!(one.level_name(0), "level=0");
        let many = Layout::new(Path::new("o"), 100, 1_000_000);
        assert_eq!(many.level_name(7), "level=07");
        assert_eq!(many.part_name(12), "part-000012.parquet");
        let mut names: Vec<String> = (0..11).map(|i| l.level_name(i)).collect();
        names.sort();
        assert_eq!(names, (0..11).map(|i| l.level_name(i)).collect::<Vec<_>>());
    }
}
