//! Acceptance tests of `airgem run` / `airgem summarize` through the binary:
//! bit-identical output whatever the thread count or sharding, resume after
//! SIGKILL, detection of truncated / corrupt / foreign part files, refusals
//! (other experiment, foreign folder, held lock), failed shots recorded as
//! rows, a full disk, and the summary statistics recomputed from the rows.

use airgem_runner::experiment::Manifest;
use airgem_runner::store::column_names;
use airgem_runner::store::Dataset;
use airgem_runner::store::PartProblem;
use airgem_runner::store::Rows;
use parquet::basic::{LogicalType, Repetition, Type as PhysicalType};
use parquet::file::reader::{FileReader, SerializedFileReader};
use parquet::record::Field;
use serde_json::{json, Value};
use std::collections::BTreeMap;
use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant, SystemTime};
use tempfile::TempDir;

use crate::common::*;

// ---------------------------------------------------------------- helpers

/// Every file under `dir` with its bytes and modification time.
fn snapshot(dir: &Path) -> BTreeMap<String, (Vec<u8>, SystemTime)> {
    all_files(dir)
        .into_iter()
        .map(|(rel, bytes)| {
            let t = fs::metadata(dir.join(&rel)).unwrap().modified().unwrap();
            (rel, (bytes, t))
        })
        .collect()
}

/// Part `k` of `level` of the results folder `out`, read and verified by
/// the dataset's reader (digest, footer, rows).
fn try_part(out: &Path, level: usize, k: u64) -> Result<Rows, PartProblem> {
    let ds = Dataset::open(out).unwrap_or_else(|e| panic!("{e}"));
    ds.read_part(&ds.plan().chunk(level, k))
}

fn read_part(out: &Path, level: usize, k: u64) -> Rows {
    try_part(out, level, k)
        .unwrap_or_else(|e| panic!("{}: level {level} part {k}: {e}", out.display()))
}

/// (level, part) of a relative path `shots/level=L/part-K.parquet`.
fn place(rel: &str) -> (usize, u64) {
    let level = rel
        .strip_prefix("shots/level=")
        .and_then(|r| r.split('/').next())
        .and_then(|l| l.parse().ok())
        .unwrap_or_else(|| panic!("not a part file: {rel}"));
    let k = rel
        .rsplit("part-")
        .next()
        .and_then(|s| s.strip_suffix(".parquet"))
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| panic!("not a part file: {rel}"));
    (level, k)
}

/// Append `b`'s rows to `a`.
fn extend_rows(a: &mut Rows, b: Rows) {
    a.noise.extend(b.noise);
    a.shot.extend(b.shot);
    for (x, y) in a.q.iter_mut().zip(b.q) {
        x.extend(y);
    }
    a.goal[0].extend(b.goal.into_iter().next().unwrap_or_default());
    a.goal_error.extend(b.goal_error);
    a.normal.extend(b.normal);
    a.tangent.extend(b.tangent);
    if a.tangent_coords.is_empty() {
        a.tangent_coords = vec![Vec::new(); b.tangent_coords.len()];
    }
    for (x, y) in a.tangent_coords.iter_mut().zip(b.tangent_coords) {
        x.extend(y);
    }
    a.linear_errors[0].extend(b.linear_errors.into_iter().next().unwrap_or_default());
    a.strike_time.extend(b.strike_time);
    a.puck_speed.extend(b.puck_speed);
    a.status.extend(b.status);
}

/// The columns of `summary.parquet`: f64 (nulls as None) or u64 values.
#[derive(Debug, Default)]
struct SummaryTable {
    names: Vec<String>,
    f64s: BTreeMap<String, Vec<Option<f64>>>,
    u64s: BTreeMap<String, Vec<u64>>,
}

/// `summary.parquet` read by the parquet crate's row reader, which maps
/// each column by its Parquet logical type (as pandas or DuckDB do): floats
/// must be DOUBLE, counts unsigned integers.
fn read_summary(out: &Path) -> SummaryTable {
    let file = fs::File::open(out.join("summary.parquet")).unwrap();
    let reader = SerializedFileReader::new(file).unwrap();
    let mut t = SummaryTable {
        names: reader
            .metadata()
            .file_metadata()
            .schema_descr()
            .columns()
            .iter()
            .map(|c| c.name().to_string())
            .collect(),
        ..SummaryTable::default()
    };
    for row in reader.get_row_iter(None).unwrap() {
        for (name, field) in row.unwrap().get_column_iter() {
            let name = name.clone();
            match field {
                Field::Double(v) => t.f64s.entry(name).or_default().push(Some(*v)),
                Field::Null => t.f64s.entry(name).or_default().push(None),
                Field::ULong(v) => t.u64s.entry(name).or_default().push(*v),
                Field::UInt(v) => t.u64s.entry(name).or_default().push(u64::from(*v)),
                other => panic!("summary column {name} holds {other:?}"),
            }
        }
    }
    t
}

/// All rows of one level, read back part by part through the dataset's
/// verifying reader; they must come out in shot order.
fn level_rows(out: &Path, level: usize) -> Rows {
    let ds = Dataset::open(out).unwrap_or_else(|e| panic!("{e}"));
    let mut rows = Rows::default();
    for c in ds.plan().level_chunks(level) {
        extend_rows(
            &mut rows,
            ds.read_part(&c)
                .unwrap_or_else(|e| panic!("level {level} part {}: {e}", c.k)),
        );
    }
    assert!(
        rows.shot.iter().copied().eq(0..rows.len() as u64),
        "rows of level {level} are not in shot order across part-00000, part-00001, ..."
    );
    rows
}

/// Sample mean and (n-1) std, two-pass.
fn mean_std(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    let s = (v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (n - 1.0)).sqrt();
    (m, s)
}

fn rel_close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * a.abs().max(b.abs())
}

// ---------------------------------------------------------------- manifests

/// 3 levels x 650 shots in chunks of 100: 7 files per level, the last one
/// of 50 shots; four perturbed components, two pairs correlated.
fn small_manifest() -> Value {
    json!({
        "name": "bit-identity",
        "model": "lagrange",
        "noise": {
            "distribution": "gaussian",
            "sigma": {"kappa_o": 1e-3, "c_o": 5e-4, "kappa_a": 1e-3, "y_p0": 1e-3},
            "correlation": [
                [1.0, 0.0, 0.4, 0.0],
                [0.0, 1.0, 0.0, 0.0],
                [0.4, 0.0, 1.0, 0.2],
                [0.0, 0.0, 0.2, 1.0]
            ]
        },
        "levels": [0.5, 1.0, 2.0],
        "shots": 650,
        "seed": 11,
        "chunk": 100
    })
}

/// 2 levels x 1000 shots in chunks of 200 (5 files per level).
fn resume_manifest(seed: u64) -> Value {
    json!({
        "name": "resume",
        "noise": {"sigma": {"kappa_o": 1e-3, "kappa_a": 1e-3, "y_p0": 1e-3}},
        "levels": [1.0, 3.0],
        "shots": 1000,
        "seed": seed,
        "chunk": 200
    })
}

// ---------------------------------------------------------------- 1. bit identity

#[test]
fn threads_and_shards_give_byte_identical_datasets() {
    let tmp = TempDir::new().unwrap();
    let m = write_manifest(tmp.path(), "m.json", &small_manifest());
    let t1 = tmp.path().join("t1");
    let t2 = tmp.path().join("t2");
    let sh = tmp.path().join("sharded");
    run_ok(&m, &t1, &["--threads", "1"]);
    run_ok(&m, &t2, &["--threads", "2"]);
    for k in 0..3 {
        let s = format!("{k}/3");
        let stdout = run_ok(&m, &sh, &["--threads", "1", "--shard", &s]);
        assert!(stdout.contains("airgem summarize"), "{stdout}");
        // A shard sees part of the data: it writes no summary.
        assert!(!sh.join("summary.parquet").exists() && !sh.join("summary.md").exists());
    }
    let o = airgem(&["summarize", sh.to_str().unwrap()]);
    assert!(o.status.success(), "summarize failed: {}", text(&o.stderr));
    assert!(
        text(&o.stdout).contains("1950/1950 shots"),
        "{}",
        text(&o.stdout)
    );

    assert_eq!(parts(&t1).len(), 21, "3 levels x 7 chunks");
    assert_same_dataset(&t1, &t2);
    assert_same_dataset(&t1, &sh);

    // The last chunk of a level is the short one.
    assert!(t1.join("shots/level=2/part-00006.parquet").is_file());
    let last = read_part(&t1, 2, 6);
    assert_eq!(last.shot, (600..650).collect::<Vec<u64>>());
    let first = read_part(&t1, 0, 0);
    assert_eq!(first.shot, (0..100).collect::<Vec<u64>>());
    assert!(first.noise.iter().all(|x| *x == 0.5));
}

#[test]
fn a_shard_alone_writes_exactly_its_chunks() {
    let tmp = TempDir::new().unwrap();
    let m = write_manifest(tmp.path(), "m.json", &small_manifest());
    let out = tmp.path().join("shard1");
    run_ok(&m, &out, &["--threads", "2", "--shard", "1/3"]);
    let cpl = 7u64;
    let mut expected = Vec::new();
    let mut rows_per_level = [0u64; 3];
    for level in 0..3u64 {
        for k in 0..cpl {
            if (level * cpl + k) % 3 == 1 {
                expected.push(format!("shots/level={level}/part-{k:05}.parquet"));
                rows_per_level[level as usize] += if k == 6 { 50 } else { 100 };
            }
        }
    }
    let got: Vec<String> = parts(&out).into_keys().collect();
    expected.sort();
    assert_eq!(got, expected);
    // Each file holds exactly its chunk's shots.
    for rel in &got {
        let (level, k) = place(rel);
        let r = read_part(&out, level, k);
        assert_eq!(
            r.shot,
            (k * 100..((k + 1) * 100).min(650)).collect::<Vec<_>>()
        );
    }
    let got_digests: Vec<String> = digests(&out).into_keys().collect();
    let expected_digests: Vec<String> = expected
        .iter()
        .map(|p| format!("{}.sha256", p.replacen("shots/", "digests/", 1)))
        .collect();
    assert_eq!(got_digests, expected_digests);
    // A shard sees part of the data, so it writes no summary (it used to
    // write a partial one); `airgem summarize` writes the partial summary.
    assert!(!out.join("summary.parquet").exists());
    assert!(!out.join("summary.md").exists());
    let o = airgem(&["summarize", out.to_str().unwrap()]);
    assert!(o.status.success(), "summarize failed: {}", text(&o.stderr));
    let present: u64 = rows_per_level.iter().sum();
    assert!(
        text(&o.stdout).contains(&format!("{present}/1950 shots")),
        "{}",
        text(&o.stdout)
    );
    // verify names every missing part (exit 1).
    let o = airgem(&["verify", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o.stderr));
    assert_eq!(
        text(&o.stdout)
            .lines()
            .filter(|l| l.ends_with(": missing"))
            .count(),
        21 - got.len()
    );
    // The partial summary says what is there.
    let s = read_summary(&out);
    assert_eq!(s.u64s["present"], rows_per_level.to_vec());
    assert_eq!(s.u64s["shots"], vec![650; 3]);
    let md = fs::read_to_string(out.join("summary.md")).unwrap();
    assert!(md.contains("Incomplete"), "{md}");
}

// ---------------------------------------------------------------- 2. kill -9 and resume

#[test]
fn sigkill_then_resume_is_byte_identical_to_an_uninterrupted_run() {
    let tmp = TempDir::new().unwrap();
    // ~3 s at one thread on the reference machine (70k shots/s), 100 files.
    let manifest = json!({
        "name": "kill",
        "noise": {"sigma": {"kappa_o": 1e-3, "kappa_a": 1e-3, "y_p0": 1e-3}},
        "levels": [1.0],
        "shots": 200000,
        "seed": 5,
        "chunk": 2000
    });
    let total = 100usize;
    let m = write_manifest(tmp.path(), "m.json", &manifest);
    let out = tmp.path().join("killed");
    let reference = tmp.path().join("reference");
    let args = |o: &Path| {
        vec![
            "run".to_string(),
            m.to_str().unwrap().to_string(),
            "--out".into(),
            o.to_str().unwrap().to_string(),
            "--threads".into(),
            "1".into(),
            "--quiet".into(),
        ]
    };
    // The uninterrupted reference runs meanwhile on the other core.
    let mut ref_child = Command::new(bin())
        .args(args(&reference))
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut child = Command::new(bin())
        .args(args(&out))
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let pid = child.id();
    let t0 = Instant::now();
    loop {
        if count_parts(&out) >= 3 {
            break;
        }
        if let Some(status) = child.try_wait().unwrap() {
            panic!("the run ended ({status}) before 3 part files were seen: make it bigger");
        }
        assert!(
            t0.elapsed() < Duration::from_secs(120),
            "no 3 part files after 120 s"
        );
        std::thread::sleep(Duration::from_millis(2));
    }
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap(); // reap it, or /proc/<pid> would stay (zombie)
    let at_kill = count_parts(&out);
    let tmps_at_kill = temp_files(&out).len();
    eprintln!(
        "killed pid {pid} after {:.3} s with {at_kill}/{total} part files and {tmps_at_kill} temporary files",
        t0.elapsed().as_secs_f64()
    );
    assert!(at_kill >= 3 && at_kill < total, "{at_kill} files at kill");
    // Every part present at the kill is complete (atomic rename) and
    // either verified by its digest or, if the kill fell between the part's
    // rename and its digest's, without a digest (incomplete, to be redone).
    let mut complete = 0;
    for rel in parts(&out).keys() {
        let (level, k) = place(rel);
        match try_part(&out, level, k) {
            Ok(rows) => {
                assert_eq!(rows.shot, (k * 2000..(k + 1) * 2000).collect::<Vec<_>>());
                complete += 1;
            }
            Err(PartProblem::NoDigest) => {}
            Err(e) => panic!("{rel} is damaged after the kill: {e}"),
        }
    }
    // No digest without its part: the part is renamed into place first.
    for rel in digests(&out).keys() {
        let part = rel
            .replacen("digests/", "shots/", 1)
            .trim_end_matches(".sha256")
            .to_string();
        assert!(out.join(&part).is_file(), "{rel} without {part}");
    }
    // SIGKILL ran no destructor: the lease names the dead process.
    let lease = fs::read_to_string(out.join(".locks/all.lease")).expect("no lease left");
    assert!(lease.contains(&format!("\npid {pid}\n")), "{lease}");
    // A leftover of an interrupted write (as a kill mid-write leaves) must go.
    fs::write(out.join("shots/level=0/.part-00099.parquet.tmp"), b"half").unwrap();

    let stdout = run_ok(&m, &out, &["--threads", "1"]);
    assert!(
        stdout.contains(&format!("wrote {} files", total - complete))
            && stdout.contains(&format!("{complete} already complete")),
        "resume did not redo exactly the missing files: {stdout}"
    );
    let status = ref_child.wait().unwrap();
    assert!(status.success(), "reference run failed");
    assert_same_dataset(&out, &reference);
    assert_eq!(temp_files(&out), Vec::<String>::new());
    assert!(
        !out.join(".locks/all.lease").exists(),
        "the resumed run left its lease"
    );
}

/// 100 parts of 2000 shots: long enough to be interrupted.
fn signal_manifest() -> serde_json::Value {
    json!({
        "name": "signal",
        "noise": {"sigma": {"kappa_o": 1e-3, "kappa_a": 1e-3, "y_p0": 1e-3}},
        "levels": [1.0],
        "shots": 200000,
        "seed": 6,
        "chunk": 2000
    })
}

#[test]
fn sigint_and_sigterm_stop_cleanly_and_resume_byte_identically() {
    signals_stop_cleanly(&signal_manifest());
}

#[test]
fn sigint_and_sigterm_stop_a_plane_run_cleanly_and_it_resumes_byte_identically() {
    signals_stop_cleanly(&as_plane(signal_manifest()));
}

/// SIGINT and SIGTERM in the middle of `manifest`'s run (100 parts): exit
/// 130 and 143, every part on disk complete, no temporary file, no lease,
/// and the rerun gives the uninterrupted run's dataset.
fn signals_stop_cleanly(manifest: &serde_json::Value) {
    let tmp = TempDir::new().unwrap();
    let total = 100usize;
    let m = write_manifest(tmp.path(), "m.json", manifest);
    let reference = tmp.path().join("reference");
    run_ok(&m, &reference, &["--threads", "1"]);
    for (signal, code) in [("INT", 130), ("TERM", 143)] {
        let out = tmp.path().join(signal);
        let mut child = Command::new(bin())
            .args(["run", m.to_str().unwrap(), "--out", out.to_str().unwrap()])
            .args(["--threads", "1", "--quiet"])
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let t0 = Instant::now();
        while count_parts(&out) < 3 {
            if let Some(status) = child.try_wait().unwrap() {
                panic!("the run ended ({status}) before 3 part files were seen: make it bigger");
            }
            assert!(
                t0.elapsed() < Duration::from_secs(120),
                "no 3 part files after 120 s"
            );
            std::thread::sleep(Duration::from_millis(2));
        }
        let sent = Command::new("kill")
            .args(["-s", signal, &child.id().to_string()])
            .status()
            .unwrap();
        assert!(sent.success());
        let done = child.wait_with_output().unwrap();
        let stderr = text(&done.stderr);
        assert_eq!(done.status.code(), Some(code), "SIG{signal}: {stderr}");
        // Every part on disk is complete, with its digest: the chunk in
        // flight was finished, none was left half-written.
        let on_disk = count_parts(&out);
        assert!(on_disk >= 3 && on_disk < total, "{on_disk} files");
        for rel in parts(&out).keys() {
            let (level, k) = place(rel);
            assert!(try_part(&out, level, k).is_ok(), "{rel} is not complete");
        }
        assert_eq!(
            stderr.trim_end(),
            format!(
                "error: interrupted by SIG{signal} after {on_disk} of {total} files; rerun the same command to resume"
            )
        );
        assert_eq!(temp_files(&out), Vec::<String>::new());
        assert!(
            !out.join(".locks/all.lease").exists(),
            "the lease was not released"
        );
        let stdout = run_ok(&m, &out, &["--threads", "1"]);
        assert!(
            stdout.contains(&format!("{on_disk} already complete")),
            "{stdout}"
        );
        assert_same_dataset(&out, &reference);
    }
}

// ---------------------------------------------------------------- 3. bad part files

#[test]
fn truncated_garbage_and_foreign_part_files_are_redone() {
    let tmp = TempDir::new().unwrap();
    let m = write_manifest(tmp.path(), "m.json", &resume_manifest(21));
    let other = write_manifest(tmp.path(), "other.json", &resume_manifest(22));
    let reference = tmp.path().join("reference");
    let out = tmp.path().join("out");
    let foreign = tmp.path().join("foreign");
    run_ok(&m, &reference, &["--threads", "2"]);
    run_ok(&m, &out, &["--threads", "2"]);
    run_ok(&other, &foreign, &["--threads", "2"]);

    let truncated = out.join("shots/level=0/part-00001.parquet");
    let garbage = out.join("shots/level=1/part-00003.parquet");
    let alien = out.join("shots/level=0/part-00004.parquet");
    let bytes = fs::read(&truncated).unwrap();
    fs::write(&truncated, &bytes[..bytes.len() / 2]).unwrap();
    let n = fs::metadata(&garbage).unwrap().len() as usize;
    let mut x: u64 = 0x9E37_79B9_7F4A_7C15;
    let junk: Vec<u8> = (0..n)
        .map(|_| {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            x as u8
        })
        .collect();
    fs::write(&garbage, junk).unwrap();
    // The foreign part comes with its own (valid) digest file, so only its
    // footer (another manifest hash) gives it away.
    fs::copy(foreign.join("shots/level=0/part-00004.parquet"), &alien).unwrap();
    fs::copy(
        foreign.join("digests/level=0/part-00004.parquet.sha256"),
        out.join("digests/level=0/part-00004.parquet.sha256"),
    )
    .unwrap();
    assert_eq!(
        read_part(&foreign, 0, 4).len(),
        200,
        "the foreign file is a well-formed chunk of the right size"
    );
    let bad = [
        "shots/level=0/part-00001.parquet",
        "shots/level=0/part-00004.parquet",
        "shots/level=1/part-00003.parquet",
    ];
    assert!(matches!(try_part(&out, 0, 4), Err(PartProblem::Foreign(m))
            if m.contains("manifest_hash") || m.contains("identity")));

    // verify names exactly the three, one line each (in path order).
    let o = airgem(&["verify", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o.stderr));
    let lines: Vec<String> = text(&o.stdout).lines().map(String::from).collect();
    assert_eq!(lines.len(), 3, "{lines:?}");
    for (line, rel) in lines.iter().zip(bad) {
        assert!(
            line.starts_with(&out.join(rel).display().to_string()),
            "{line} vs {rel}"
        );
    }
    assert!(
        text(&o.stderr).starts_with("error: "),
        "{}",
        text(&o.stderr)
    );

    // summarize and report refuse (they used to skip bad parts with a
    // warning and fold the rest): exit 1, naming a bad part, summary untouched.
    let summary_before = fs::read(out.join("summary.parquet")).unwrap();
    for cmd in ["summarize", "report"] {
        let o = airgem(&[cmd, out.to_str().unwrap()]);
        let err = text(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{cmd}: {err}");
        assert!(
            bad.iter()
                .any(|rel| err.contains(&out.join(rel).display().to_string())),
            "{cmd} does not name a bad part: {err}"
        );
        assert_eq!(err.trim().lines().count(), 1, "{cmd}: {err}");
        assert!(!err.contains("panicked"), "{err}");
    }
    assert_eq!(
        fs::read(out.join("summary.parquet")).unwrap(),
        summary_before
    );

    let before = snapshot(&out);
    std::thread::sleep(Duration::from_millis(20));
    let stdout = run_ok(&m, &out, &["--threads", "2"]);
    assert!(
        stdout.contains("wrote 3 files (600 shots)")
            && stdout.contains("7 already complete")
            && says_redone(&stdout, 3),
        "{stdout}"
    );
    let o = airgem(&["verify", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}{}", text(&o.stdout), text(&o.stderr));
    assert_same_dataset(&out, &reference);
    // The good files were not rewritten.
    let after = snapshot(&out);
    for (rel, (_, t)) in &before {
        let redone = bad
            .iter()
            .any(|b| rel == b || *rel == format!("{}.sha256", b.replacen("shots/", "digests/", 1)));
        if (is_part(rel) || is_digest(rel)) && !redone {
            assert_eq!(after[rel].1, *t, "{rel} was rewritten");
        }
    }
}

#[test]
fn a_part_file_with_corrupt_data_pages_is_redone() {
    let tmp = TempDir::new().unwrap();
    let m = write_manifest(tmp.path(), "m.json", &resume_manifest(21));
    let reference = tmp.path().join("reference");
    let out = tmp.path().join("out");
    run_ok(&m, &reference, &["--threads", "2"]);
    run_ok(&m, &out, &["--threads", "2"]);
    let p = out.join("shots/level=0/part-00001.parquet");
    let mut bytes = fs::read(&p).unwrap();
    // Bytes 2000..6000 are column data, far from the footer at the end.
    assert!(bytes.len() > 12_000);
    for b in &mut bytes[2000..6000] {
        *b = 0x5a;
    }
    fs::write(&p, bytes).unwrap();
    assert_eq!(try_part(&out, 0, 1), Err(PartProblem::DigestMismatch));
    let stdout = run_ok(&m, &out, &["--threads", "2"]);
    assert!(stdout.contains("wrote 1 files"), "{stdout}");
    assert_same_dataset(&out, &reference);
}

// ---------------------------------------------------------------- 4. refusals

#[test]
fn a_different_experiment_is_refused_and_nothing_is_touched() {
    let tmp = TempDir::new().unwrap();
    let mut a = resume_manifest(21);
    a["name"] = json!("refuse-a");
    let mut b = resume_manifest(22);
    b["name"] = json!("refuse-b");
    let ma = write_manifest(tmp.path(), "a.json", &a);
    let mb = write_manifest(tmp.path(), "b.json", &b);
    let out = tmp.path().join("out");
    run_ok(&ma, &out, &["--threads", "2"]);
    let before = snapshot(&out);
    std::thread::sleep(Duration::from_millis(20));

    let o = run(&mb, &out, &["--threads", "2"]);
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    let (ha, hb) = (hash_of(&a), hash_of(&b));
    assert_ne!(ha, hb);
    // The message names both hashes, or (for a dataset that can be
    // extended) the fields that differ.
    assert!(
        (err.contains(&ha) && err.contains(&hb)) || err.contains("seed"),
        "{err}"
    );
    assert!(err.contains("refuse-a"), "{err}");
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(
        before == snapshot(&out),
        "the refused run changed {}",
        out.display()
    );

    // The same experiment again is a no-op that rewrites no shot file.
    let stdout = run_ok(&ma, &out, &["--threads", "2"]);
    assert!(stdout.contains("wrote 0 files") && stdout.contains("10 already complete"));
    let after = snapshot(&out);
    for (rel, v) in &before {
        if is_part(rel) || rel == "manifest.json" {
            assert!(after[rel] == *v, "{rel} was rewritten by a no-op resume");
        }
    }
}

/// A copy of `tests/fixtures/old-engine-0.2.0`, the folder that airgem
/// 0.2.0 (dataset 2, Arrow-written parts) wrote for
/// `tests/fixtures/old-engine.json`.
fn old_engine_folder(tmp: &Path) -> PathBuf {
    let out = tmp.join("old");
    copy_files(&fixture("old-engine-0.2.0"), &out);
    out
}

#[test]
fn a_folder_of_the_previous_engine_is_refused_and_nothing_is_touched() {
    let tmp = TempDir::new().unwrap();
    let out = old_engine_folder(tmp.path());
    let m = fixture("old-engine.json");
    let before = snapshot(&out);
    let o = run(&m, &out, &[]);
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    let this = airgem_runner::experiment::ENGINE;
    assert_ne!(this, "airgem 0.2.0 (dataset 2)");
    assert!(
        err.contains(&format!(
            "was written by airgem 0.2.0 (dataset 2), this is {this}"
        )),
        "{err}"
    );
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    // Its manifest.json has no derived.tangent_basis, so no reader opens it
    // either: each names the engine (an input error, exit 2, `status`
    // included: it follows the same table of exit codes).
    for (cmd, code) in [
        ("verify", 2),
        ("summarize", 2),
        ("report", 2),
        ("status", 2),
    ] {
        let o = airgem(&[cmd, out.to_str().unwrap()]);
        let err = text(&o.stderr);
        assert_eq!(o.status.code(), Some(code), "{cmd}: {err}");
        assert!(
            err.contains("was written by airgem 0.2.0 (dataset 2)"),
            "{cmd}: {err}"
        );
    }
    assert!(
        before == snapshot(&out),
        "a refused command changed the folder"
    );
}

#[test]
fn a_non_empty_folder_without_manifest_json_is_refused() {
    let tmp = TempDir::new().unwrap();
    let m = write_manifest(tmp.path(), "m.json", &resume_manifest(21));
    let out = tmp.path().join("thesis-draft");
    fs::create_dir(&out).unwrap();
    fs::write(out.join("notes.txt"), b"my notes").unwrap();
    let before = snapshot(&out);
    let o = run(&m, &out, &[]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o.stderr));
    assert!(text(&o.stderr).contains("manifest.json"));
    assert!(before == snapshot(&out));
    // A plain file in place of OUT is refused too.
    let file = tmp.path().join("a-file");
    fs::write(&file, b"x").unwrap();
    let o = run(&m, &file, &[]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o.stderr));
    assert_eq!(fs::read(&file).unwrap(), b"x");
}

#[test]
fn a_held_lease_refuses_with_exit_1_and_a_stale_one_is_taken_over() {
    let tmp = TempDir::new().unwrap();
    let m = write_manifest(tmp.path(), "m.json", &resume_manifest(21));
    let out = tmp.path().join("out");
    run_ok(&m, &out, &["--threads", "2"]);
    // Remove one file so that the run has work to do.
    fs::remove_file(out.join("shots/level=1/part-00002.parquet")).unwrap();
    // A live run on another host (renewed just now) holds the folder.
    let lease = out.join(".locks/all.lease");
    fs::write(
        &lease,
        "airgem-lease 1\nclaim the whole folder\ncommand run\nhost far-node\npid 4242\nstarted 0\ntimeout 60\nnonce far-node.4242.0.0\n",
    )
    .unwrap();
    let before = snapshot(&out);

    let o = run(&m, &out, &[]);
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("pid 4242 on host far-node"), "{err}");
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(before == snapshot(&out), "a refused run touched the folder");

    // Not renewed for longer than its lease: stale, taken over.
    let old = SystemTime::now() - Duration::from_secs(600);
    let file = fs::File::options().write(true).open(&lease).unwrap();
    file.set_modified(old).unwrap();
    let stdout = run_ok(&m, &out, &[]);
    assert!(stdout.contains("wrote 1 files"), "{stdout}");
    assert!(!lease.exists());
    assert_eq!(count_parts(&out), 10);
}

#[test]
fn a_folder_with_only_a_stale_lock_is_resumed() {
    let tmp = TempDir::new().unwrap();
    let m = write_manifest(tmp.path(), "m.json", &resume_manifest(21));
    let out = tmp.path().join("out");
    fs::create_dir(&out).unwrap();
    let mut dead = Command::new("true").spawn().unwrap();
    let pid = dead.id();
    dead.wait().unwrap();
    fs::write(out.join(".lock"), format!("{pid}\n")).unwrap();
    let o = run(&m, &out, &[]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    assert_eq!(count_parts(&out), 10);
}

#[test]
fn bad_command_line_options_are_input_errors() {
    let tmp = TempDir::new().unwrap();
    let m = write_manifest(tmp.path(), "m.json", &resume_manifest(21));
    for extra in [
        &["--threads", "0"][..],
        &["--shard", "3/3"],
        &["--shard", "1/0"],
        &["--shard", "x"],
    ] {
        let out = tmp.path().join("never");
        let o = run(&m, &out, extra);
        assert_eq!(o.status.code(), Some(2), "{extra:?}: {}", text(&o.stderr));
        assert!(!out.exists(), "{extra:?} created the output folder");
    }
    let o = airgem(&["summarize", tmp.path().join("nothing").to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o.stderr));
}

#[test]
fn default_output_folder_is_results_slash_name() {
    let tmp = TempDir::new().unwrap();
    let mut man = resume_manifest(21);
    man["shots"] = json!(50);
    man["chunk"] = json!(25);
    let m = write_manifest(tmp.path(), "m.json", &man);
    let o = Command::new(bin())
        .args(["run", m.to_str().unwrap(), "--quiet"])
        .current_dir(tmp.path())
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o.stderr));
    let out = tmp.path().join("results/resume");
    assert!(out.join("manifest.json").is_file());
    assert_eq!(count_parts(&out), 4);
}

// ---------------------------------------------------------------- 5. failed shots

#[test]
fn failed_shots_are_rows_with_null_outcomes_and_counted() {
    let tmp = TempDir::new().unwrap();
    // y_p0 ~ N(0.4466, 0.3): ~7 % of the draws are <= 0 (invalid_input);
    // theta_a0 ~ N(-1.4454, 0.5): some arms settle short of the puck (no_strike).
    let manifest = json!({
        "name": "failures",
        "noise": {"sigma": {"theta_a0": 0.5, "y_p0": 0.3}},
        "levels": [1.0, 0.0],
        "shots": 1000,
        "seed": 3,
        "chunk": 250
    });
    let m = write_manifest(tmp.path(), "m.json", &manifest);
    let out = tmp.path().join("out");
    run_ok(&m, &out, &["--threads", "2"]);
    let s = read_summary(&out);
    for level in 0..2 {
        let r = level_rows(&out, level);
        assert_eq!(r.len(), 1000, "every planned shot is a row");
        assert_eq!(r.shot, (0..1000).collect::<Vec<u64>>());
        let mut counts: BTreeMap<&str, u64> = BTreeMap::new();
        for i in 0..r.len() {
            let st = r.status[i].as_str();
            *counts.entry(st).or_default() += 1;
            let outcome = [
                r.y_final()[i],
                r.goal_error[i],
                r.strike_time[i],
                r.puck_speed[i],
            ];
            if st == "ok" {
                assert!(
                    outcome.iter().all(|v| v.is_some_and(f64::is_finite)),
                    "row {i}"
                );
                assert!(r.q[6][i] > 0.0 && r.q[6][i] < 2.0);
                let ge = r.goal_error[i].unwrap() - (r.y_final()[i].unwrap() - 7.0);
                assert!(ge.abs() < 1e-12);
            } else {
                assert!(
                    ["invalid_input", "no_strike", "diverged", "solver_failure"].contains(&st),
                    "unknown status {st}"
                );
                assert!(
                    outcome.iter().all(Option::is_none),
                    "row {i} ({st}) has outcomes"
                );
            }
            if st == "invalid_input" {
                let y = r.q[6][i];
                assert!(y <= 0.0 || y >= 2.0, "invalid_input with y_p0 = {y}");
            }
            // Geometry columns depend only on q: filled for failures too.
            assert!(r.normal[i].is_finite() && r.tangent[i].is_finite());
            assert!(r.linear_error()[i].is_finite());
        }
        let c = |k: &str| counts.get(k).copied().unwrap_or(0);
        if level == 0 {
            assert!(c("invalid_input") > 20, "{counts:?}");
            assert!(c("no_strike") > 5, "{counts:?}");
            assert!(c("ok") > 800, "{counts:?}");
        } else {
            assert_eq!(c("ok"), 1000, "multiplier 0 shoots q* every time");
        }
        for k in [
            "ok",
            "invalid_input",
            "no_strike",
            "diverged",
            "solver_failure",
        ] {
            assert_eq!(s.u64s[k][level], c(k), "summary count {k} of level {level}");
        }
        assert_eq!(s.u64s["present"][level], 1000);
        eprintln!("level {level}: {counts:?}");
    }
    let md = fs::read_to_string(out.join("summary.md")).unwrap();
    assert!(
        md.contains("invalid_input") && md.contains("no_strike"),
        "{md}"
    );
}

// ---------------------------------------------------------------- 6. full disk

struct Mount(PathBuf);

impl Drop for Mount {
    fn drop(&mut self) {
        let _ = Command::new("umount").arg(&self.0).status();
    }
}

#[test]
fn a_full_disk_fails_cleanly_with_exit_1_and_resumes_once_there_is_room() {
    let tmp = TempDir::new().unwrap();
    let mnt = tmp.path().join("mnt");
    fs::create_dir(&mnt).unwrap();
    let mounted = Command::new("mount")
        .args(["-t", "tmpfs", "-o", "size=200k", "tmpfs"])
        .arg(&mnt)
        .stderr(Stdio::piped())
        .output();
    let ok = matches!(&mounted, Ok(o) if o.status.success());
    if !ok {
        eprintln!(
            "\n!!!!! SKIPPED a_full_disk_fails_cleanly...: cannot mount a tmpfs here ({:?}); \
             run the tests as root to cover the full-disk case !!!!!\n",
            mounted.map(|o| text(&o.stderr))
        );
        return;
    }
    let guard = Mount(mnt.clone());
    // 2 levels x 5000 shots in 40 files of ~30 KB: 1.2 MB into 200 KB.
    let manifest = json!({
        "name": "disk",
        "noise": {"sigma": {"kappa_o": 1e-3, "kappa_a": 1e-3, "y_p0": 1e-3}},
        "levels": [1.0, 2.0],
        "shots": 5000,
        "seed": 7,
        "chunk": 250
    });
    let m = write_manifest(tmp.path(), "m.json", &manifest);
    let out = mnt.join("out");
    let o = run(&m, &out, &["--threads", "2"]);
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    assert_eq!(err.trim().lines().count(), 1, "not one line: {err}");
    assert!(
        err.contains("No space left") || err.contains(out.to_str().unwrap()),
        "{err}"
    );
    let present = parts(&out);
    assert!(present.len() < 40);
    // Every part on disk is a complete chunk with its digest, or (when the
    // disk filled up between the part and its digest) a part without one,
    // which counts as incomplete.
    let mut verified = 0;
    for rel in present.keys() {
        let (level, k) = place(rel);
        match try_part(&out, level, k) {
            Ok(rows) => {
                assert_eq!(rows.len(), 250, "{rel}");
                verified += 1;
            }
            Err(PartProblem::NoDigest) => {}
            Err(e) => panic!("{rel} is not a complete chunk: {e}"),
        }
    }
    eprintln!("full disk: {verified} parts verified");
    assert!(
        !out.join(".locks/all.lease").exists(),
        "the failed run left its lease"
    );
    eprintln!(
        "full disk: {} of 40 part files written before ENOSPC: {err}",
        present.len()
    );

    // Room again: the same command completes the dataset bit-identically.
    let st = Command::new("mount")
        .args(["-o", "remount,size=8m"])
        .arg(&mnt)
        .status()
        .unwrap();
    assert!(st.success());
    run_ok(&m, &out, &["--threads", "2"]);
    let reference = tmp.path().join("reference");
    run_ok(&m, &reference, &["--threads", "2"]);
    assert_same_dataset(&out, &reference);
    assert_eq!(temp_files(&out), Vec::<String>::new());
    drop(guard);
}

#[test]
fn no_room_even_for_manifest_json_fails_cleanly_and_resumes() {
    let tmp = TempDir::new().unwrap();
    let mnt = tmp.path().join("mnt");
    fs::create_dir(&mnt).unwrap();
    let mounted = Command::new("mount")
        .args(["-t", "tmpfs", "-o", "size=8k", "tmpfs"])
        .arg(&mnt)
        .status();
    if !matches!(mounted, Ok(s) if s.success()) {
        eprintln!("\n!!!!! SKIPPED: cannot mount a tmpfs here !!!!!\n");
        return;
    }
    let _guard = Mount(mnt.clone());
    let m = write_manifest(tmp.path(), "m.json", &resume_manifest(21));
    let out = mnt.join("out");
    let o = run(&m, &out, &[]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o.stderr));
    assert_eq!(
        temp_files(&out),
        Vec::<String>::new(),
        "temporary files left"
    );
    let st = Command::new("mount")
        .args(["-o", "remount,size=8m"])
        .arg(&mnt)
        .status()
        .unwrap();
    assert!(st.success());
    let o = run(&m, &out, &[]);
    assert!(o.status.success(), "{}", text(&o.stderr));
}

#[test]
fn a_one_component_subset_has_no_tangent_coordinate_columns() {
    let tmp = TempDir::new().unwrap();
    let m = write_manifest(
        tmp.path(),
        "one.json",
        &json!({
            "name": "one",
            "noise": {"sigma": {"kappa_o": 1e-3}},
            "levels": [1.0],
            "shots": 40,
            "seed": 3,
            "chunk": 20
        }),
    );
    let out = tmp.path().join("out");
    run_ok(&m, &out, &["--no-report"]);
    let rec: Value =
        serde_json::from_str(&fs::read_to_string(out.join("manifest.json")).unwrap()).unwrap();
    assert_eq!(rec["derived"]["subset"], json!(["kappa_o"]));
    assert_eq!(rec["derived"]["tangent_basis"], json!([]));
    let f = fs::File::open(out.join("shots/level=0/part-00001.parquet")).unwrap();
    let names: Vec<String> = SerializedFileReader::new(f)
        .unwrap()
        .metadata()
        .file_metadata()
        .schema_descr()
        .columns()
        .iter()
        .map(|c| c.name().to_string())
        .collect();
    assert_eq!(
        names,
        column_names(
            <airgem_core::task::Line as airgem_core::task::Task>::SPEC,
            0
        )
    );
    assert!(!names
        .iter()
        .any(|n| n.len() == 2 && n.starts_with('t') && n[1..].parse::<u8>().is_ok()));
    let rows = level_rows(&out, 0);
    assert!(rows.tangent_coords.is_empty());
    // The deviation is all normal: no tangent part.
    assert!(rows.tangent.iter().all(|t| *t == 0.0), "{:?}", rows.tangent);
    let o = airgem(&["verify", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o.stderr));
}

// ---------------------------------------------------------------- 7. summary values

#[test]
fn summary_statistics_match_the_rows_on_disk() {
    let tmp = TempDir::new().unwrap();
    let manifest = json!({
        "name": "stats",
        "noise": {"sigma": {"kappa_o": 2e-3, "kappa_a": 2e-3, "y_p0": 1e-3}},
        "levels": [1.0],
        "shots": 3000,
        "seed": 99,
        "chunk": 1000
    });
    let m = write_manifest(tmp.path(), "m.json", &manifest);
    let out = tmp.path().join("out");
    run_ok(&m, &out, &["--threads", "2"]);
    let s = read_summary(&out);
    let r = level_rows(&out, 0);
    let ok: Vec<usize> = (0..r.len()).filter(|&i| r.status[i] == "ok").collect();
    let goal: Vec<f64> = ok.iter().map(|&i| r.goal_error[i].unwrap()).collect();
    let yf: Vec<f64> = ok.iter().map(|&i| r.y_final()[i].unwrap()).collect();
    let (mg, sg) = mean_std(&goal);
    let (my, _) = mean_std(&yf);
    let get = |k: &str| s.f64s[k][0].unwrap_or_else(|| panic!("{k} is null"));
    assert!(
        rel_close(get("std_goal_error"), sg, 1e-12),
        "{} vs {sg}",
        get("std_goal_error")
    );
    assert!(
        rel_close(get("mean_goal_error"), mg, 1e-12),
        "{} vs {mg}",
        get("mean_goal_error")
    );
    assert!(rel_close(get("mean_y_final"), my, 1e-12));
    assert_eq!(s.u64s["present"], vec![3000]);
    assert_eq!(s.u64s["ok"], vec![ok.len() as u64]);
    assert_eq!(s.u64s["shots"], vec![3000]);
    assert_eq!(s.u64s["level"], vec![0]);
    assert_eq!(s.f64s["noise"], vec![Some(1.0)]);
    let (_, sn) = mean_std(&r.normal);
    assert!(rel_close(get("std_normal"), sn, 1e-12));

    // summary.parquet columns, as documented: every statistic with a 95%
    // interval is followed by `<name>_lo` and `<name>_hi`.
    let mut expected: Vec<String> = [
        "level",
        "noise",
        "shots",
        "present",
        "ok",
        "invalid_input",
        "no_strike",
        "diverged",
        "solver_failure",
        "mean_goal_error",
        "std_goal_error",
        "std_goal_error_lo",
        "std_goal_error_hi",
        "mean_y_final",
        "std_normal",
        "std_normal_lo",
        "std_normal_hi",
        "tangent_var_kappa_o",
        "tangent_var_kappa_o_lo",
        "tangent_var_kappa_o_hi",
        "tangent_var_kappa_a",
        "tangent_var_kappa_a_lo",
        "tangent_var_kappa_a_hi",
        "tangent_var_y_p0",
        "tangent_var_y_p0_lo",
        "tangent_var_y_p0_hi",
        "linear_std",
        "mc_over_linear",
        "mc_over_linear_lo",
        "mc_over_linear_hi",
        "quadratic_mean_shift",
        "quadratic_std",
        "complete_mean_shift",
        "complete_std",
        "mc_over_complete",
        "mc_over_complete_lo",
        "mc_over_complete_hi",
        "v_ucm",
        "v_ucm_lo",
        "v_ucm_hi",
        "v_ort",
        "v_ort_lo",
        "v_ort_hi",
        "dv",
        "dv_lo",
        "dv_hi",
        "dv_population",
        "dv_sd",
        "dvz",
        "dvz_lo",
        "dvz_hi",
        "dvz_baseline",
    ]
    .map(String::from)
    .to_vec();
    // The documented columns, in this order (the schema is still growing:
    // columns added since are allowed between and after them).
    let mut rest = s.names.iter();
    for want in &expected {
        assert!(
            rest.any(|n| n == want),
            "summary column {want} missing or out of order: {:?}",
            s.names
        );
    }
    let extra: Vec<&String> = s.names.iter().filter(|n| !expected.contains(n)).collect();
    eprintln!("summary columns not checked by name: {extra:?}");

    // The GEM split recomputed from q and manifest.json's derived section.
    let rec: Value =
        serde_json::from_str(&fs::read_to_string(out.join("manifest.json")).unwrap()).unwrap();
    let d = &rec["derived"];
    let subset = ["kappa_o", "kappa_a", "y_p0"];
    let qi = [0usize, 2, 6];
    // derived.normal is a list in subset order.
    assert_eq!(d["subset"], json!(subset));
    let n: Vec<f64> = (0..3).map(|j| d["normal"][j].as_f64().unwrap()).collect();
    let qs: Vec<f64> = subset
        .iter()
        .map(|c| d["q_star"][c].as_f64().unwrap())
        .collect();
    let sc: Vec<f64> = subset
        .iter()
        .map(|c| d["scales"][c].as_f64().unwrap())
        .collect();
    let all = [
        "kappa_o", "c_o", "kappa_a", "c_a", "theta_o0", "theta_a0", "y_p0",
    ];
    let g: Vec<f64> = all
        .iter()
        .map(|c| d["gradient"][c].as_f64().unwrap())
        .collect();
    let qstar_all: Vec<f64> = all
        .iter()
        .map(|c| d["q_star"][c].as_f64().unwrap())
        .collect();
    let us: Vec<Vec<f64>> = (0..r.len())
        .map(|i| (0..3).map(|j| (r.q[qi[j]][i] - qs[j]) / sc[j]).collect())
        .collect();
    // derived.tangent_basis: k - 1 = 2 vectors keyed by the subset's
    // components, orthonormal and orthogonal to the normal.
    let basis: Vec<Vec<f64>> = d["tangent_basis"]
        .as_array()
        .unwrap()
        .iter()
        .map(|b| {
            let b = b.as_object().unwrap();
            assert_eq!(b.keys().map(String::as_str).collect::<Vec<_>>(), {
                let mut k = subset.to_vec();
                k.sort();
                k
            });
            subset.iter().map(|c| b[*c].as_f64().unwrap()).collect()
        })
        .collect();
    assert_eq!(basis.len(), 2);
    let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
    for (a, ba) in basis.iter().enumerate() {
        assert!(dot(ba, &n).abs() < 1e-15);
        for (b, bb) in basis.iter().enumerate() {
            assert!((dot(ba, bb) - f64::from(u8::from(a == b))).abs() < 1e-15);
        }
    }
    assert_eq!(r.tangent_coords.len(), 2);
    for (i, u) in us.iter().enumerate() {
        // t_j = b_j . u; the t's hold the whole tangent part:
        // sum t_j^2 = tangent^2 and sum t_j b_j = u - (u . n) n.
        let t: Vec<f64> = (0..2).map(|j| r.tangent_coords[j][i]).collect();
        for (j, b) in basis.iter().enumerate() {
            let want = dot(b, u);
            assert!(
                (t[j] - want).abs() <= 1e-12 * want.abs().max(1e-3),
                "row {i}"
            );
        }
        let tt = dot(&t, &t);
        let tan2 = r.tangent[i] * r.tangent[i];
        assert!((tt - tan2).abs() <= 1e-12 * tan2, "row {i}: {tt} vs {tan2}");
        let un = dot(u, &n);
        for c in 0..3 {
            let rebuilt: f64 = (0..2).map(|j| t[j] * basis[j][c]).sum();
            let want = u[c] - un * n[c];
            assert!((rebuilt - want).abs() <= 1e-12 * r.tangent[i], "row {i}");
        }
    }
    for (i, u) in us.iter().enumerate() {
        let un: f64 = u.iter().zip(&n).map(|(a, b)| a * b).sum();
        let t = u
            .iter()
            .zip(&n)
            .map(|(a, b)| (a - un * b).powi(2))
            .sum::<f64>()
            .sqrt();
        let lin: f64 = (0..7).map(|c| g[c] * (r.q[c][i] - qstar_all[c])).sum();
        assert!(
            (r.normal[i] - un).abs() <= 1e-12 * un.abs().max(1e-3),
            "row {i}"
        );
        assert!((r.tangent[i] - t).abs() <= 1e-12 * t.max(1e-3), "row {i}");
        assert!(
            (r.linear_error()[i] - lin).abs() <= 1e-12 * lin.abs().max(1e-6),
            "row {i}"
        );
    }
    let nf = us.len() as f64;
    let mean_u: Vec<f64> = (0..3)
        .map(|j| us.iter().map(|u| u[j]).sum::<f64>() / nf)
        .collect();
    let (mut s_par, mut s_ort, mut s_tot) = (0.0, 0.0, 0.0);
    for u in &us {
        let e: Vec<f64> = (0..3).map(|j| u[j] - mean_u[j]).collect();
        let en: f64 = e.iter().zip(&n).map(|(a, b)| a * b).sum();
        let ee: f64 = e.iter().map(|a| a * a).sum();
        s_ort += en * en;
        s_par += ee - en * en;
        s_tot += ee;
    }
    let v_ucm = s_par / (2.0 * (nf - 1.0));
    let v_ort = s_ort / (nf - 1.0);
    let dv = (v_ucm - v_ort) / (s_tot / (3.0 * (nf - 1.0)));
    assert!(
        rel_close(get("v_ucm"), v_ucm, 1e-9),
        "{} vs {v_ucm}",
        get("v_ucm")
    );
    assert!(
        rel_close(get("v_ort"), v_ort, 1e-9),
        "{} vs {v_ort}",
        get("v_ort")
    );
    assert!(rel_close(get("dv"), dv, 1e-9), "{} vs {dv}", get("dv"));
    // Every 95% interval brackets its estimate.
    for name in s.names.iter().filter(|n| n.ends_with("_lo")) {
        let base = name.trim_end_matches("_lo");
        let (lo, hi) = (get(name), get(&format!("{base}_hi")));
        let v = get(base);
        assert!(lo <= v && v <= hi, "{base} = {v} outside [{lo}, {hi}]");
    }
    assert!(rel_close(get("dvz_baseline"), 0.5 * 2f64.ln(), 1e-15));
    // Linear prediction sqrt(g' Sigma g) from the recorded covariance.
    let cov = |a: &str, b: &str| d["covariance"][a][b].as_f64().unwrap();
    let mut var = 0.0;
    for (i, a) in all.iter().enumerate() {
        for (j, b) in all.iter().enumerate() {
            var += g[i] * cov(a, b) * g[j];
        }
    }
    assert!(rel_close(get("linear_std"), var.sqrt(), 1e-12));
    // mc_over_linear = std_goal_error / linear_std (it was linear_ratio,
    // the inverse).
    assert!(rel_close(get("mc_over_linear"), sg / var.sqrt(), 1e-12));
    // The linear prediction is good at this noise level.
    assert!(
        (get("mc_over_linear") - 1.0).abs() < 0.1,
        "{}",
        get("mc_over_linear")
    );

    // Shot files: exactly the documented columns, no `level`, and the metadata.
    let f = fs::File::open(out.join("shots/level=0/part-00002.parquet")).unwrap();
    let b = SerializedFileReader::new(f).unwrap();
    let schema = b.metadata().file_metadata().schema_descr();
    let names: Vec<String> = schema
        .columns()
        .iter()
        .map(|c| c.name().to_string())
        .collect();
    expected = [
        "noise",
        "shot",
        "kappa_o",
        "c_o",
        "kappa_a",
        "c_a",
        "theta_o0",
        "theta_a0",
        "y_p0",
        "y_final",
        "goal_error",
        "normal",
        "tangent",
        "t1",
        "t2",
        "linear_error",
        "strike_time",
        "puck_speed",
        "status",
    ]
    .map(String::from)
    .to_vec();
    assert_eq!(names, expected);
    assert_eq!(
        column_names(
            <airgem_core::task::Line as airgem_core::task::Task>::SPEC,
            2
        ),
        expected.iter().map(String::as_str).collect::<Vec<_>>()
    );
    // The types readers see: shot an unsigned INT64, status a UTF-8
    // string, every other column a DOUBLE; only a shot's outcomes nullable.
    let outcomes = ["y_final", "goal_error", "strike_time", "puck_speed"];
    for c in schema.columns() {
        let (physical, logical) = match c.name() {
            "shot" => (PhysicalType::INT64, Some(LogicalType::integer(64, false))),
            "status" => (PhysicalType::BYTE_ARRAY, Some(LogicalType::String)),
            _ => (PhysicalType::DOUBLE, None),
        };
        assert_eq!(c.physical_type(), physical, "{}", c.name());
        assert_eq!(c.logical_type_ref(), logical.as_ref(), "{}", c.name());
        let repetition = if outcomes.contains(&c.name()) {
            Repetition::OPTIONAL
        } else {
            Repetition::REQUIRED
        };
        assert_eq!(
            c.self_type().get_basic_info().repetition(),
            repetition,
            "{}",
            c.name()
        );
    }
    let kv: BTreeMap<String, String> = b
        .metadata()
        .file_metadata()
        .key_value_metadata()
        .unwrap()
        .iter()
        .map(|k| (k.key.clone(), k.value.clone().unwrap_or_default()))
        .collect();
    // The footer carries the part's coordinates and the experiment's hashes
    // only (no embedded manifest any more: that lives in manifest.json).
    let airgem_keys: Vec<&str> = kv
        .keys()
        .filter(|k| k.starts_with("airgem."))
        .map(String::as_str)
        .collect();
    // Six keys: the part's place (level, chunk, shot range), the engine,
    // and two hashes: the experiment's (airgem.manifest_hash; an extensible
    // dataset may call it airgem.identity) and the derived quantities' the
    // rows were computed with (airgem.derived_digest or airgem.rows_digest).
    assert_eq!(airgem_keys.len(), 6, "{airgem_keys:?}");
    for k in [
        "airgem.engine",
        "airgem.level",
        "airgem.chunk",
        "airgem.shots",
    ] {
        assert!(airgem_keys.contains(&k), "{k} missing: {airgem_keys:?}");
    }
    let hashes: Vec<&str> = airgem_keys
        .iter()
        .copied()
        .filter(|k| {
            ![
                "airgem.engine",
                "airgem.level",
                "airgem.chunk",
                "airgem.shots",
            ]
            .contains(k)
        })
        .collect();
    assert!(hashes.iter().any(|k| k.contains("digest")), "{hashes:?}");
    for k in &hashes {
        let v = &kv[*k];
        assert!(
            (v.starts_with("fnv1a64:") && v.len() == 24)
                || (v.starts_with("sha256:") && v.len() == 71),
            "{k} = {v} is not a hash"
        );
    }
    if airgem_keys.contains(&"airgem.manifest_hash") {
        assert_eq!(kv["airgem.manifest_hash"], hash_of(&manifest));
        assert_eq!(
            kv["airgem.manifest_hash"],
            rec["manifest_hash"].as_str().unwrap()
        );
        assert_eq!(
            kv["airgem.derived_digest"],
            rec["derived_digest"].as_str().unwrap()
        );
    }
    // No footer value embeds the manifest (it used to: airgem.manifest).
    assert!(!kv.values().any(|v| v.contains("\"seed\"")), "{kv:?}");
    assert_eq!(kv["airgem.engine"], rec["engine"].as_str().unwrap());
    assert_eq!(kv["airgem.level"], "0");
    assert_eq!(kv["airgem.chunk"], "2");
    assert_eq!(kv["airgem.shots"], "2000..3000");
    // manifest.json holds the canonical manifest, which hashes to its hash.
    let stored = Manifest::parse(&rec["manifest"].to_string()).unwrap();
    assert_eq!(stored.hash(), hash_of(&manifest));
    assert_eq!(stored.model.name(), "lagrange");
    // The digest file is in `sha256sum -c` format, relative to OUT.
    let line = fs::read_to_string(out.join("digests/level=0/part-00002.parquet.sha256")).unwrap();
    let (hex, rel) = line.trim_end_matches('\n').split_once("  ").unwrap();
    assert_eq!(rel, "shots/level=0/part-00002.parquet");
    assert_eq!(hex.len(), 64);
    assert!(line.ends_with('\n') && line.lines().count() == 1);
    assert_eq!(rec["derived"]["chunks_per_level"], json!(3));
}
