//! A results folder written by the previous release, airgem 0.3.0 (commit
//! 374d295): `tests/fixtures/release-0.3.0`, from
//! `tests/fixtures/release-0.3.0.json`. This engine must verify it, resume
//! it without changing a byte, redo a lost part with the same bytes, and
//! summarize it to the same summary bytes; the only files it adds are the
//! summary's digests, which that release did not write.

use crate::common::{airgem, assert_ok, copy_files, files_except, fixture, text, Files};
use std::fs;
use std::path::Path;
use tempfile::TempDir;

/// Every file under `dir` but the claim folder, by relative path.
fn files(dir: &Path) -> Files {
    files_except(dir, &[".locks"])
}

/// `airgem ARGS` succeeded; its stdout and stderr.
fn ok(args: &[&str]) -> String {
    let o = airgem(args);
    assert_ok(&o, &format!("airgem {args:?}"));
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
    copy_files(&fixture("release-0.3.0"), &out);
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
