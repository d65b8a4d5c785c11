//! A results folder's parts and digests: by name (cheap, for polling), by
//! bytes, or through the dataset's verifying reader; leases; the
//! byte-for-byte comparison of two datasets.

use super::files::{all_files, assert_same_files, dataset_files, read, Files};
use airgem_runner::store::{Dataset, Rows};
use std::fs;
use std::path::Path;

/// Is `rel` a part file, `shots/level=*/part-*.parquet`?
pub fn is_part(rel: &str) -> bool {
    let name = rel.rsplit('/').next().unwrap_or("");
    rel.starts_with("shots/level=") && name.starts_with("part-") && name.ends_with(".parquet")
}

/// Is `rel` a part's digest file, `digests/level=*/part-*.parquet.sha256`?
pub fn is_digest(rel: &str) -> bool {
    rel.starts_with("digests/level=") && rel.ends_with(".parquet.sha256")
}

/// The part files of `dir`, relative path -> bytes.
pub fn parts(dir: &Path) -> Files {
    all_files(dir)
        .into_iter()
        .filter(|(rel, _)| is_part(rel))
        .collect()
}

/// The parts' digest files of `dir`, relative path -> bytes.
pub fn digests(dir: &Path) -> Files {
    all_files(dir)
        .into_iter()
        .filter(|(rel, _)| is_digest(rel))
        .collect()
}

/// Every file in a level folder of `shots/` or `digests/` (parts, their
/// digests and anything else there; not the summary's or the report's
/// digests), relative path -> bytes.
pub fn level_files(out: &Path) -> Files {
    for tree in ["shots", "digests"] {
        assert!(out.join(tree).is_dir(), "{} has no {tree}/", out.display());
    }
    all_files(out)
        .into_iter()
        .filter(|(rel, _)| {
            let mut it = rel.split('/');
            matches!(it.next(), Some("shots" | "digests")) && it.count() == 2
        })
        .collect()
}

/// Files named `prefix*suffix` in the level folders of `OUT/tree` (by name,
/// cheap: for polling a running command).
fn count_in_levels(out: &Path, tree: &str, prefix: &str, suffix: &str) -> usize {
    let Ok(levels) = fs::read_dir(out.join(tree)) else {
        return 0;
    };
    levels
        .flatten()
        .filter_map(|l| fs::read_dir(l.path()).ok())
        .flat_map(|d| d.flatten())
        .filter(|e| {
            let n = e.file_name().to_string_lossy().into_owned();
            n.starts_with(prefix) && n.ends_with(suffix)
        })
        .count()
}

/// Number of `part-*.parquet` files under `OUT/shots` (cheap, for polling).
pub fn count_parts(out: &Path) -> usize {
    count_in_levels(out, "shots", "part-", ".parquet")
}

/// Number of `*.parquet.sha256` files under `OUT/digests`' level folders:
/// parts written completely (cheap, for polling).
pub fn count_digests(out: &Path) -> usize {
    count_in_levels(out, "digests", "", ".parquet.sha256")
}

/// Parts that are complete and verified by the dataset's reader, and parts
/// present at all.
pub fn verified_parts(out: &Path) -> (u64, u64) {
    let ds = Dataset::open(out).unwrap();
    let plan = *ds.plan();
    let (mut complete, mut present) = (0, 0);
    for g in 0..plan.total_chunks() {
        let c = plan.chunk_at(g);
        present += u64::from(ds.layout().part(&c).exists());
        complete += u64::from(ds.read_part(&c).is_ok());
    }
    (complete, present)
}

/// The two results folders hold the same dataset, byte for byte: the same
/// part files and part digest files (at least one, one digest per part),
/// `summary.parquet`, `summary.md` and `manifest.json` (both must have
/// them). Other digests (the report's) may differ: see
/// [`assert_same_dataset_files`].
pub fn assert_same_dataset(a: &Path, b: &Path) {
    let what = format!("{} and {}", a.display(), b.display());
    let (pa, da) = (parts(a), digests(a));
    assert!(!pa.is_empty(), "{} holds no part files", a.display());
    assert!(!da.is_empty(), "{} holds no digest files", a.display());
    assert_same_files(&pa, &parts(b), &format!("part files of {what}"));
    assert_same_files(&da, &digests(b), &format!("digest files of {what}"));
    assert_eq!(pa.len(), da.len(), "one digest per part");
    for f in ["summary.parquet", "summary.md", "manifest.json"] {
        let (x, y) = (fs::read(a.join(f)).unwrap(), fs::read(b.join(f)).unwrap());
        assert!(x == y, "{f} differs between {what}");
    }
}

/// The two results folders hold the same [`dataset_files`], byte for byte:
/// every file under `shots/` and `digests/` (the summary's and the
/// report's digests too), `summary.*` and `manifest.json`; `shots/` holds
/// some.
pub fn assert_same_dataset_files(a: &Path, b: &Path) {
    let x = dataset_files(a);
    assert!(x.keys().any(|k| k.starts_with("shots/")));
    let what = format!("{} and {}", a.display(), b.display());
    assert_same_files(&x, &dataset_files(b), &what);
}

/// A lease file's text.
pub fn lease_text(host: &str, pid: u32, claim: &str, started: u64, timeout: &str) -> String {
    format!(
        "airgem-lease 1\nclaim {claim}\ncommand run\nhost {host}\npid {pid}\nstarted {started}\ntimeout {timeout}\nnonce {host}.{pid}.{started}.0\n"
    )
}

/// `report.md`, `report.html`, `report.json` and every SVG of the report
/// of `out`, drawn by the library now, by file name.
pub fn report_outputs(out: &Path) -> Vec<(String, Vec<u8>)> {
    let r = airgem_runner::report::report(out).unwrap_or_else(|e| panic!("{e}"));
    let mut v = vec![
        ("report.md".to_string(), read(&r.markdown)),
        ("report.html".to_string(), read(&r.html)),
        ("report.json".to_string(), read(&r.record)),
    ];
    for f in &r.figures {
        v.push((format!("{}.svg", f.name), read(&f.svg)));
    }
    v
}

/// Every shot row of `out`, level by level, through the dataset's
/// validating reader (one `Rows` per level, its parts in order).
pub fn level_rows(out: &Path) -> Vec<Rows> {
    let ds = Dataset::open(out).unwrap();
    let plan = *ds.plan();
    (0..ds.record().levels().len())
        .map(|level| {
            let mut rows: Option<Rows> = None;
            for k in 0..plan.chunks_per_level() {
                let r = ds.read_part(&plan.chunk(level, k)).unwrap();
                match &mut rows {
                    None => rows = Some(r),
                    Some(a) => a.append(r),
                }
            }
            rows.unwrap()
        })
        .collect()
}
