//! A results folder written by the previous release, airgem 0.3.0 (commit
//! 374d295): `tests/fixtures/release-0.3.0`, from
//! `tests/fixtures/release-0.3.0.json`. This engine must verify it, resume
//! it without changing a byte, redo a lost part with the same bytes, and
//! summarize it to the same summary bytes; the only files it adds are the
//! summary's digests, which that release did not write.

mod common;

use common::{airgem, text};
use std::collections::BTreeMap;
use std::fs;
use std::path::{Path, PathBuf};
use tempfile::TempDir;

fn fixture(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures")
        .join(rel)
}

/// Every file under `dir` but the claim folder, by relative path.
fn files(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    let mut out = BTreeMap::new();
    let mut todo = vec![dir.to_path_buf()];
    while let Some(d) = todo.pop() {
        for e in fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            let rel = p.strip_prefix(dir).unwrap().to_string_lossy().into_owned();
            if rel.starts_with(".locks") {
                continue;
            }
            if p.is_dir() {
                todo.push(p);
            } else {
                out.insert(rel, fs::read(&p).unwrap());
            }
        }
    }
    out
}

fn copy(src: &Path, dst: &Path) {
    for (rel, bytes) in files(src) {
        let p = dst.join(rel);
        fs::create_dir_all(p.parent().unwrap()).unwrap();
        fs::write(p, bytes).unwrap();
    }
}

fn ok(args: &[&str]) -> String {
    let o = airgem(args);
    assert_eq!(o.status.code(), Some(0), "{args:?}: {}", text(&o.stderr));
    text(&o.stdout) + &text(&o.stderr)
}

/// What `out` holds beyond the fixture, and that everything the fixture
/// holds is there with its bytes.
fn added_to_the_fixture(out: &Path) -> Vec<String> {
    let fixture = files(&fixture("release-0.3.0"));
    let now = files(out);
    for (rel, bytes) in &fixture {
        assert!(now.get(rel) == Some(bytes), "{rel} changed");
    }
    now.keys()
        .filter(|k| !fixture.contains_key(*k))
        .cloned()
        .collect()
}

#[test]
fn a_folder_of_the_previous_release_verifies_resumes_and_summarizes_to_the_same_bytes() {
    let tmp = TempDir::new().unwrap();
    let out = tmp.path().join("out");
    copy(&fixture("release-0.3.0"), &out);
    let os = out.to_str().unwrap();
    let m = fixture("release-0.3.0.json");
    let ms = m.to_str().unwrap();
    let summary_digests = vec![
        "digests/summary.md.sha256".to_string(),
        "digests/summary.parquet.sha256".to_string(),
    ];

    // Every part verifies; the summary is not yet vouched for by a digest.
    let v = ok(&["verify", os]);
    assert!(v.contains("all 4 part files verified"), "{v}");
    let o = airgem(&["status", os]);
    assert_eq!(o.status.code(), Some(3), "{}", text(&o.stderr));

    // A resume computes nothing and rewrites the summary to the same bytes,
    // adding its digests; status is then complete.
    let r = ok(&["run", ms, "--out", os, "--no-report"]);
    assert!(r.contains("wrote 0 files (0 shots)"), "{r}");
    assert_eq!(added_to_the_fixture(&out), summary_digests);
    ok(&["status", os]);

    // A lost part is redone with the previous release's bytes.
    fs::remove_file(out.join("shots/level=1/part-00001.parquet")).unwrap();
    fs::remove_file(out.join("digests/level=1/part-00001.parquet.sha256")).unwrap();
    let r = ok(&["run", ms, "--out", os, "--no-report"]);
    assert!(r.contains("wrote 1 files (20 shots)"), "{r}");
    assert_eq!(added_to_the_fixture(&out), summary_digests);

    // summarize from the parts alone gives the previous release's summary.
    fs::remove_file(out.join("summary.parquet")).unwrap();
    fs::remove_file(out.join("summary.md")).unwrap();
    ok(&["summarize", os]);
    assert_eq!(added_to_the_fixture(&out), summary_digests);
    ok(&["verify", os]);
}
