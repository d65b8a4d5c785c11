//! The summary's warnings: a thesis-model run whose shots fall on other
//! pieces of f says so; a smooth (lagrange) run says nothing.

use crate::common::*;
use airgem_runner::store::Dataset;
use std::path::Path;
use tempfile::TempDir;

/// Run `manifest` into `out` without a report; its `summary.md`.
fn run_summary(manifest: &Path, out: &Path) -> String {
    run_no_report_ok(manifest, out, &[]);
    read_text(&out.join("summary.md"))
}

/// Strike times of the ok shots of level 0, from the part files.
fn strike_times(out: &Path) -> Vec<f64> {
    let ds = Dataset::open(out).unwrap();
    let mut t = Vec::new();
    for c in ds.plan().level_chunks(0) {
        let rows = ds.read_part(&c).unwrap();
        t.extend(
            (0..rows.len())
                .filter(|&i| rows.is_ok(i))
                .map(|i| rows.strike_time[i].unwrap()),
        );
    }
    t
}

#[test]
fn thesis_model_shots_on_another_piece_of_f_are_warned_about() {
    let tmp = TempDir::new().unwrap();
    let out = tmp.path().join("thesis");
    let md = run_summary(&shipped_manifest("thesis-fig5.json"), &out);
    // Independently: the strike time that most shots share is q*'s piece
    // (noise 1e-4 keeps almost every shot on it); count the others.
    let t = strike_times(&out);
    let mode = t
        .iter()
        .copied()
        .max_by_key(|x| t.iter().filter(|y| *y == x).count())
        .unwrap();
    let off = t.iter().filter(|x| **x != mode).count();
    assert!(
        off >= 1,
        "the shipped thesis-fig5 run has a shot on another piece"
    );
    let line = format!(
        "level 0: {off} of {} ok shots struck at another grid sample than q* (t = {mode:.6} s)",
        t.len()
    );
    assert!(md.contains("## Warnings") && md.contains(&line), "{md}");
}

#[test]
fn a_smooth_model_run_has_no_warnings() {
    let tmp = TempDir::new().unwrap();
    let md = run_summary(
        &shipped_manifest("ci-small.json"),
        &tmp.path().join("small"),
    );
    assert!(!md.contains("## Warnings"), "{md}");
}
