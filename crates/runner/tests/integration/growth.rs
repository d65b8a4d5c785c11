//! Growing a dataset: more shots per level, or levels appended, extend an
//! existing folder; only the missing parts are computed and the folder ends
//! byte-identical to a fresh run of the larger manifest. Any other change to
//! what a row holds is refused, naming the field; `description` may change.

use crate::common::*;
use serde_json::{json, Value};
use std::fs;
use std::path::Path;
use tempfile::TempDir;

fn grow_base() -> Value {
    json!({
        "name": "grow",
        "description": "first",
        "noise": {"sigma": {"kappa_o": 1e-3, "y_p0": 1e-3}},
        "levels": [0.5, 1.0],
        "shots": 250,
        "chunk": 100,
        "seed": 11
    })
}

/// Write `m` to `dir/m.json` and run it into `out` on 2 threads.
fn run_manifest(dir: &Path, m: &Value, out: &Path) -> std::process::Output {
    run(
        &write_manifest_one_line(dir, "m.json", m),
        out,
        &["--threads", "2"],
    )
}

#[test]
fn more_shots_and_appended_levels_extend_a_folder_byte_identically() {
    let tmp = TempDir::new().unwrap();
    let grown = tmp.path().join("grown");
    assert_ok(
        &run_manifest(tmp.path(), &grow_base(), &grown),
        "airgem run",
    );
    // More shots per level: 250 -> 420 (the partial last part 2 is redone,
    // parts 3 and 4 are new), and a description edit.
    let mut more = grow_base();
    more["shots"] = json!(420);
    more["description"] = json!("second");
    let out = assert_ok(&run_manifest(tmp.path(), &more, &grown), "airgem run");
    assert!(out.contains("wrote 6 files"), "{out}");
    // A level appended at the end.
    let mut wider = more.clone();
    wider["levels"] = json!([0.5, 1.0, 2.0]);
    let out = assert_ok(&run_manifest(tmp.path(), &wider, &grown), "airgem run");
    assert!(
        out.contains("wrote 5 files") && out.contains("10 already complete"),
        "{out}"
    );
    let fresh = tmp.path().join("fresh");
    assert_ok(&run_manifest(tmp.path(), &wider, &fresh), "airgem run");
    let (a, b) = (
        files_except(&grown, &[".locks"]),
        files_except(&fresh, &[".locks"]),
    );
    assert_eq!(a.keys().collect::<Vec<_>>(), b.keys().collect::<Vec<_>>());
    for (k, v) in &a {
        assert!(
            v == &b[k],
            "{k} differs from a fresh run of the larger manifest"
        );
    }
}

#[test]
fn changes_that_alter_rows_are_refused_naming_the_field() {
    let tmp = TempDir::new().unwrap();
    let out = tmp.path().join("out");
    assert_ok(&run_manifest(tmp.path(), &grow_base(), &out), "airgem run");
    let before = files_except(&out, &[".locks"]);
    for (ptr, v, field) in [
        ("/seed", json!(12), "seed"),
        ("/levels", json!([1.0, 0.5]), "levels"),
        ("/levels", json!([0.5]), "levels"),
        ("/chunk", json!(50), "chunk"),
        ("/noise/sigma/kappa_o", json!(2e-3), "noise"),
    ] {
        let mut m = grow_base();
        *m.pointer_mut(ptr).unwrap() = v;
        let o = run_manifest(tmp.path(), &m, &out);
        let err = text(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{ptr}: {err}");
        assert!(
            err.contains("differs in") && err.contains(field),
            "{ptr}: {err}"
        );
        assert_eq!(
            files_except(&out, &[".locks"]),
            before,
            "{ptr}: the folder was touched"
        );
    }
}

#[test]
fn status_and_run_say_when_the_report_is_stale() {
    let tmp = TempDir::new().unwrap();
    let out = tmp.path().join("out");
    let os = out.to_str().unwrap();
    assert_ok(&run_manifest(tmp.path(), &grow_base(), &out), "airgem run");
    let o = airgem(&["status", os]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    assert!(
        text(&o.stdout).contains("report: current"),
        "{}",
        text(&o.stdout)
    );
    // Grown without a report: the old report no longer describes the data.
    let mut more = grow_base();
    more["shots"] = json!(300);
    let p = tmp.path().join("more.json");
    fs::write(&p, more.to_string()).unwrap();
    let o = run_no_report(&p, &out, &[]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    assert!(
        text(&o.stdout).contains("the report is not current")
            && text(&o.stdout).contains(&format!("airgem report {os}")),
        "{}",
        text(&o.stdout)
    );
    let o = airgem(&["status", os, "--json"]);
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["report"], "stale");
    assert_eq!(v["summary"], "current");
    let o = airgem(&["report", os]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    assert!(text(&o.stdout).contains("the previous report was drawn from other parts"));
    let o = airgem(&["status", os]);
    assert!(
        text(&o.stdout).contains("report: current"),
        "{}",
        text(&o.stdout)
    );
}
