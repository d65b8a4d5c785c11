//! Growing a dataset: more shots per level, or levels appended, extend an
//! existing folder; only the missing parts are computed and the folder ends
//! byte-identical to a fresh run of the larger manifest. Any other change to
//! what a row holds is refused, naming the field; `description` may change.

mod common;

use common::{airgem, text};
use serde_json::{json, Value};
use std::collections::BTreeMap;
use std::fs;
use std::path::Path;
use tempfile::TempDir;

fn base() -> Value {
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

fn run(dir: &Path, m: &Value, out: &Path) -> std::process::Output {
    let p = dir.join("m.json");
    fs::write(&p, m.to_string()).unwrap();
    airgem(&[
        "run",
        p.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
        "--threads",
        "2",
    ])
}

fn run_ok(dir: &Path, m: &Value, out: &Path) -> String {
    let o = run(dir, m, out);
    assert!(o.status.success(), "{}", text(&o.stderr));
    text(&o.stdout)
}

/// Every file under `dir` (the report too) but the leases, by relative path.
fn files(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    let mut out = BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            let rel = p.strip_prefix(dir).unwrap().to_str().unwrap().to_string();
            if rel.starts_with(".locks") {
                continue;
            }
            if p.is_dir() {
                stack.push(p);
            } else {
                out.insert(rel, fs::read(&p).unwrap());
            }
        }
    }
    out
}

#[test]
fn more_shots_and_appended_levels_extend_a_folder_byte_identically() {
    let tmp = TempDir::new().unwrap();
    let grown = tmp.path().join("grown");
    run_ok(tmp.path(), &base(), &grown);
    // More shots per level: 250 -> 420 (the partial last part 2 is redone,
    // parts 3 and 4 are new), and a description edit.
    let mut more = base();
    more["shots"] = json!(420);
    more["description"] = json!("second");
    let out = run_ok(tmp.path(), &more, &grown);
    assert!(out.contains("wrote 6 files"), "{out}");
    // A level appended at the end.
    let mut wider = more.clone();
    wider["levels"] = json!([0.5, 1.0, 2.0]);
    let out = run_ok(tmp.path(), &wider, &grown);
    assert!(
        out.contains("wrote 5 files") && out.contains("10 already complete"),
        "{out}"
    );
    let fresh = tmp.path().join("fresh");
    run_ok(tmp.path(), &wider, &fresh);
    let (a, b) = (files(&grown), files(&fresh));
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
    run_ok(tmp.path(), &base(), &out);
    let before = files(&out);
    for (ptr, v, field) in [
        ("/seed", json!(12), "seed"),
        ("/levels", json!([1.0, 0.5]), "levels"),
        ("/levels", json!([0.5]), "levels"),
        ("/chunk", json!(50), "chunk"),
        ("/noise/sigma/kappa_o", json!(2e-3), "noise"),
    ] {
        let mut m = base();
        *m.pointer_mut(ptr).unwrap() = v;
        let o = run(tmp.path(), &m, &out);
        let err = text(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{ptr}: {err}");
        assert!(
            err.contains("differs in") && err.contains(field),
            "{ptr}: {err}"
        );
        assert_eq!(files(&out), before, "{ptr}: the folder was touched");
    }
}

#[test]
fn status_and_run_say_when_the_report_is_stale() {
    let tmp = TempDir::new().unwrap();
    let out = tmp.path().join("out");
    let os = out.to_str().unwrap();
    run_ok(tmp.path(), &base(), &out);
    let o = airgem(&["status", os]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    assert!(
        text(&o.stdout).contains("report: current"),
        "{}",
        text(&o.stdout)
    );
    // Grown without a report: the old report no longer describes the data.
    let mut more = base();
    more["shots"] = json!(300);
    let p = tmp.path().join("more.json");
    fs::write(&p, more.to_string()).unwrap();
    let o = airgem(&[
        "run",
        p.to_str().unwrap(),
        "--out",
        os,
        "--quiet",
        "--no-report",
    ]);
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
