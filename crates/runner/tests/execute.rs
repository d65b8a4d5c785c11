//! `airgem_runner::exec` with its writer threads, through the library:
//! a stop request on several compute threads writes every chunk already
//! computed (and nothing half), and resuming gives the bytes of an
//! uninterrupted run; a write that fails on a writer thread surfaces as the
//! run's `DatasetError` and leaves no temporary file and no damaged part.

use airgem_runner::exec::{execute, RunOptions};
use airgem_runner::experiment::Experiment;
use airgem_runner::experiment::Manifest;
use airgem_runner::interrupt::Stop;
use airgem_runner::store::is_temp_name;
use airgem_runner::store::{Dataset, DatasetError};
use serde_json::json;
use std::collections::BTreeMap;
use std::fs;
use std::path::Path;
use std::sync::atomic::{AtomicU64, Ordering};
use tempfile::TempDir;

/// 1 level x 40,000 shots in 80 parts of 500.
fn experiment() -> Experiment {
    let m = json!({
        "name": "writer",
        "noise": {"sigma": {"kappa_o": 1e-3, "kappa_a": 1e-3, "y_p0": 1e-3}},
        "levels": [1.0],
        "shots": 40000,
        "seed": 11,
        "chunk": 500
    });
    Experiment::prepare(Manifest::parse(&m.to_string()).unwrap()).unwrap()
}

const PARTS: u64 = 80;

fn options(threads: usize, stop: &Stop) -> RunOptions {
    RunOptions {
        threads: Some(threads),
        shard: None,
        stop: stop.clone(),
    }
}

/// Every file under `dir` but the leases (relative path -> bytes).
fn files(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    fn walk(root: &Path, dir: &Path, out: &mut BTreeMap<String, Vec<u8>>) {
        for e in fs::read_dir(dir).unwrap().flatten() {
            let p = e.path();
            let rel = p.strip_prefix(root).unwrap().to_string_lossy().into_owned();
            if rel.starts_with(".lock") {
                continue;
            }
            if p.is_dir() {
                walk(root, &p, out);
            } else {
                out.insert(rel, fs::read(&p).unwrap());
            }
        }
    }
    let mut out = BTreeMap::new();
    walk(dir, dir, &mut out);
    out
}

fn temp_files(dir: &Path) -> Vec<String> {
    files(dir)
        .into_keys()
        .filter(|rel| is_temp_name(rel.rsplit('/').next().unwrap()))
        .collect()
}

/// Parts that are complete and verified, and parts present at all.
fn parts_on_disk(out: &Path) -> (u64, u64) {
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

#[test]
fn a_stop_on_two_threads_writes_every_computed_chunk_and_resumes_byte_identically() {
    let tmp = TempDir::new().unwrap();
    let exp = experiment();
    let reference = tmp.path().join("reference");
    execute(&exp, &reference, options(1, &Stop::never()), &|_| {}).unwrap();

    let out = tmp.path().join("out");
    let stop = Stop::never();
    let seen = AtomicU64::new(0);
    // Stop as soon as the first part is reported written: chunks being
    // computed and chunks queued for the writer are still to come.
    let r = execute(&exp, &out, options(2, &stop), &|_| {
        if seen.fetch_add(1, Ordering::SeqCst) == 0 {
            stop.request(15);
        }
    });
    let (complete, present) = parts_on_disk(&out);
    match r {
        Err(DatasetError::Interrupted {
            signal,
            done,
            total,
        }) => {
            assert_eq!((signal, total), (15, PARTS));
            assert_eq!(done, complete, "the count must be the parts on disk");
        }
        other => panic!("expected Interrupted, got {other:?}"),
    }
    eprintln!("stopped after {complete} of {PARTS} parts");
    assert_eq!(complete, present, "a part on disk is not complete");
    assert!((1..PARTS).contains(&complete), "{complete} parts");
    assert_eq!(temp_files(&out), Vec::<String>::new());
    assert!(!out.join(".locks/all.lease").exists(), "lease not released");

    let r = execute(&exp, &out, options(2, &Stop::never()), &|_| {}).unwrap();
    assert_eq!((r.skipped, r.written), (complete, PARTS - complete));
    assert!(files(&out) == files(&reference), "resumed bytes differ");
}

#[test]
fn a_failed_write_on_the_writer_thread_is_the_runs_error_and_leaves_nothing_damaged() {
    let tmp = TempDir::new().unwrap();
    let exp = experiment();
    let out = tmp.path().join("out");
    // A first run creates the layout; then part 7 of level 0 is replaced by
    // a non-empty folder, which no rename can replace.
    execute(&exp, &out, options(2, &Stop::never()), &|_| {}).unwrap();
    let ds = Dataset::open(&out).unwrap();
    let blocked = ds.layout().part(&ds.plan().chunk(0, 7));
    fs::remove_file(&blocked).unwrap();
    fs::create_dir_all(blocked.join("in-the-way")).unwrap();
    for k in 20..PARTS {
        fs::remove_file(ds.layout().part(&ds.plan().chunk(0, k))).unwrap();
    }

    let r = execute(&exp, &out, options(2, &Stop::never()), &|_| {});
    match r {
        Err(DatasetError::Io { path, .. }) => assert_eq!(path, blocked),
        other => panic!("expected the write error, got {other:?}"),
    }
    assert_eq!(temp_files(&out), Vec::<String>::new());
    assert!(!out.join(".locks/all.lease").exists(), "lease not released");
    // Every part file on disk is complete (the blocked one is a folder).
    let plan = *ds.plan();
    for g in 0..plan.total_chunks() {
        let c = plan.chunk_at(g);
        let p = ds.layout().part(&c);
        if p.is_file() {
            assert!(ds.read_part(&c).is_ok(), "{} is damaged", p.display());
        }
    }

    // Out of the way again: the run completes.
    fs::remove_dir_all(&blocked).unwrap();
    let r = execute(&exp, &out, options(2, &Stop::never()), &|_| {}).unwrap();
    assert_eq!(r.skipped + r.written, PARTS);
    assert_eq!(parts_on_disk(&out), (PARTS, PARTS));
}
