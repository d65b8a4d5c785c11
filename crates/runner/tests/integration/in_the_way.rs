//! Things in the way of the results folder's layout: a clear one-line error
//! naming the path, exit 1, and nothing computed; once moved away, the run
//! resumes.

use crate::common::*;
use std::fs;
use std::path::{Path, PathBuf};
use tempfile::TempDir;

fn way_manifest(dir: &Path) -> PathBuf {
    let m = serde_json::json!({
        "name": "way",
        "noise": {"sigma": {"kappa_o": 1e-3}},
        "levels": [1.0, 2.0],
        "shots": 40,
        "chunk": 10,
        "seed": 3
    });
    write_manifest_one_line(dir, "m.json", &m)
}

fn assert_in_the_way(o: &std::process::Output, path: &Path, what: &str) {
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert_eq!(
        err.trim_end(),
        format!(
            "error: {}: {what} is in the way: move it out of the results folder",
            path.display()
        )
    );
}

#[test]
fn a_file_where_a_level_partition_belongs_is_named() {
    let tmp = TempDir::new().unwrap();
    let m = way_manifest(tmp.path());
    let out = tmp.path().join("out");
    let first = run_no_report(&m, &out, &[]);
    assert!(first.status.success(), "{}", text(&first.stderr));
    let level = out.join("shots/level=1");
    fs::remove_dir_all(&level).unwrap();
    fs::write(&level, b"not a folder").unwrap();
    let o = run_no_report(&m, &out, &[]);
    assert_in_the_way(&o, &level, "a file where a folder belongs");
    fs::remove_file(&level).unwrap();
    let o = run_no_report(&m, &out, &[]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    assert!(
        text(&o.stdout).contains("wrote 4 files"),
        "{}",
        text(&o.stdout)
    );
}

#[test]
fn a_folder_named_like_a_temporary_part_file_is_named() {
    let tmp = TempDir::new().unwrap();
    let m = way_manifest(tmp.path());
    let out = tmp.path().join("out");
    assert!(run_no_report(&m, &out, &[]).status.success());
    fs::remove_file(out.join("shots/level=0/part-00002.parquet")).unwrap();
    let blocker = out.join("shots/level=0/.part-00002.parquet.tmp");
    fs::create_dir(&blocker).unwrap();
    let o = run_no_report(&m, &out, &[]);
    assert_in_the_way(&o, &blocker, "a folder named like airgem's temporary files");
    fs::remove_dir(&blocker).unwrap();
    let o = run_no_report(&m, &out, &[]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    assert!(
        text(&o.stdout).contains("wrote 1 files"),
        "{}",
        text(&o.stdout)
    );
}
