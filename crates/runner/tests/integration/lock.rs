//! Concurrency of runs on one results folder (`dataset::lock`): shards of
//! one manifest run at the same time and give the single-process dataset;
//! the same shard twice, conflicting splits, a whole-folder run and
//! summarize are refused while a shard runs; two processes racing for one
//! lease 200 times never both hold it; leases from another host are judged
//! by their renewal time; a holder renews its lease and stops when it has
//! lost it.

use airgem_runner::store::{Claim, Lock, LockError};
use serde_json::{json, Value};
use std::fs;
use std::io::{ErrorKind, Read};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};
use tempfile::TempDir;

use crate::common::*;

/// Long enough (many parts) that a run is still at work while the test
/// starts others.
fn slow() -> Value {
    json!({
        "name": "lock-slow",
        "noise": {"sigma": {"kappa_o": 1e-3, "kappa_a": 1e-3, "y_p0": 1e-3}},
        "levels": [1.0, 2.0],
        "shots": 40000,
        "seed": 8,
        "chunk": 100
    })
}

fn wait_for(what: &str, limit: Duration, mut ok: impl FnMut() -> bool) {
    let t0 = Instant::now();
    while !ok() {
        assert!(t0.elapsed() < limit, "timed out waiting for {what}");
        std::thread::sleep(Duration::from_millis(20));
    }
}

fn leases(out: &Path) -> Vec<String> {
    let Ok(d) = fs::read_dir(out.join(".locks")) else {
        return Vec::new();
    };
    let mut v: Vec<String> = d
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".lease"))
        .collect();
    v.sort();
    v
}

struct Killer(Child);

impl Drop for Killer {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

#[test]
fn shards_started_at_once_on_one_host_give_the_single_process_dataset() {
    let tmp = TempDir::new().unwrap();
    let m = write_manifest_one_line(tmp.path(), "m.json", &sixteen_parts("lock-small", 7));
    let ms = m.to_str().unwrap();
    let single = tmp.path().join("single");
    let sharded = tmp.path().join("sharded");
    let (ss, sh) = (single.to_str().unwrap(), sharded.to_str().unwrap());
    assert_ok(
        &airgem(&run_no_report_args(ms, ss, &["--threads", "2"])),
        "single run",
    );
    // Four shards into one fresh folder at the same instant, as array tasks.
    let specs: Vec<String> = (0..4).map(|k| format!("{k}/4")).collect();
    let children: Vec<Child> = specs
        .iter()
        .map(|s| {
            spawn(&run_no_report_args(
                ms,
                sh,
                &["--shard", s, "--threads", "1"],
            ))
        })
        .collect();
    for (k, c) in children.into_iter().enumerate() {
        let o = c.wait_with_output().unwrap();
        let stdout = assert_ok(&o, &format!("shard {k}/4"));
        assert!(stdout.contains("wrote 4 files"), "{stdout}");
    }
    assert!(!sharded.join("summary.parquet").exists());
    assert_eq!(
        leases(&sharded),
        Vec::<String>::new(),
        "a shard left its lease"
    );
    assert_eq!(
        fs::read_to_string(sharded.join(".locks/shards")).unwrap(),
        "4\n"
    );
    assert_ok(&airgem(&["summarize", sh]), "summarize");
    assert_same_dataset_files(&single, &sharded);
}

#[test]
fn while_a_shard_runs_the_same_shard_other_splits_whole_runs_and_summarize_are_refused() {
    a_running_shard_holds_its_lease(&slow());
}

#[test]
fn a_running_plane_shard_holds_its_lease_against_every_other_writer() {
    a_running_shard_holds_its_lease(&as_plane(slow()));
}

/// While shard 0/2 of `manifest` runs: the same shard, another split, a
/// whole-folder run, `summarize`, `report` and another manifest are
/// refused; shard 1/2 runs beside it; after a SIGKILL the shard is taken
/// over at once, and the folder verifies.
fn a_running_shard_holds_its_lease(manifest: &Value) {
    let tmp = TempDir::new().unwrap();
    let m = write_manifest_one_line(tmp.path(), "m.json", manifest);
    let other = tmp.path().join("other.json");
    fs::write(&other, sixteen_parts("lock-small", 7).to_string()).unwrap();
    let ms = m.to_str().unwrap();
    let out = tmp.path().join("out");
    let os = out.to_str().unwrap();
    let mut first = Killer(spawn(&run_no_report_args(
        ms,
        os,
        &["--shard", "0/2", "--threads", "1"],
    )));
    let pid = first.0.id();
    let lease = out.join(".locks/shard-0-of-2.lease");
    wait_for("the first shard's lease", Duration::from_secs(60), || {
        lease.exists() && out.join("manifest.json").exists()
    });
    let lease_text = fs::read_to_string(&lease).unwrap();
    assert!(
        lease_text.contains(&format!("\npid {pid}\n")),
        "{lease_text}"
    );

    let refused = |extra: &[&str], what: &str, why: &str| {
        let o = airgem(&run_no_report_args(ms, os, extra));
        let err = text(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{what}: {err}");
        assert!(err.contains(&format!("pid {pid} on host")), "{what}: {err}");
        assert!(err.contains(why), "{what}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{what}: {err}");
    };
    refused(&["--shard", "0/2"], "same shard", "never runs twice");
    refused(&["--shard", "1/3"], "other split", "the same N");
    refused(&[], "whole-folder run", "waits until no shard runs");
    let o = airgem(&["summarize", os]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o.stderr));
    assert!(text(&o.stderr).contains("waits until no shard runs"));
    assert!(!out.join("summary.parquet").exists());
    let o = airgem(&["report", os]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o.stderr));
    assert!(text(&o.stderr).contains("waits until no shard runs"));
    assert!(!out.join("report.md").exists() && !out.join("figures").exists());
    // A different manifest into the same folder is refused too.
    let o = airgem(&run_no_report_args(
        other.to_str().unwrap(),
        os,
        &["--shard", "1/2"],
    ));
    assert_eq!(o.status.code(), Some(2), "{}", text(&o.stderr));
    assert!(text(&o.stderr).contains("different experiment"));
    // The other shard of the split runs alongside.
    assert!(
        first.0.try_wait().unwrap().is_none(),
        "the first shard ended too soon"
    );
    let second = spawn(&run_no_report_args(
        ms,
        os,
        &["--shard", "1/2", "--threads", "1"],
    ));
    wait_for("the second shard's lease", Duration::from_secs(60), || {
        out.join(".locks/shard-1-of-2.lease").exists()
    });
    assert!(
        first.0.try_wait().unwrap().is_none(),
        "the shards did not overlap"
    );
    // SIGKILL the first: its lease stays, but nothing holds its flock, so
    // a new run of the shard takes it over at once.
    first.0.kill().unwrap();
    first.0.wait().unwrap();
    assert!(lease.exists());
    let o = airgem(&run_no_report_args(
        ms,
        os,
        &["--shard", "0/2", "--threads", "1"],
    ));
    assert_ok(&o, "shard 0/2 after the kill");
    assert_ok(&second.wait_with_output().unwrap(), "shard 1/2");
    assert_eq!(leases(&out), Vec::<String>::new());
    assert_ok(&airgem(&["verify", os]), "verify");
}

/// Child side of the race test: take the whole-folder lease on
/// `AIRGEM_RACE_DIR` at the instant `AIRGEM_RACE_AT` (Unix ns), hold it
/// briefly while checking that nobody else is inside, and print the outcome.
#[test]
fn race_child() {
    let (Ok(dir), Ok(at)) = (
        std::env::var("AIRGEM_RACE_DIR"),
        std::env::var("AIRGEM_RACE_AT"),
    ) else {
        return;
    };
    let at: u128 = at.parse().unwrap();
    loop {
        let now = SystemTime::now()
            .duration_since(UNIX_EPOCH)
            .unwrap()
            .as_nanos();
        if now >= at {
            break;
        }
        std::thread::sleep(Duration::from_nanos((at - now).min(1_000_000) as u64));
    }
    let dir = PathBuf::from(dir);
    match Lock::acquire(&dir, Claim::All, "run") {
        Ok(lock) => {
            let inside = dir.join("inside");
            match fs::File::options()
                .write(true)
                .create_new(true)
                .open(&inside)
            {
                Ok(_) => {
                    std::thread::sleep(Duration::from_millis(3));
                    fs::remove_file(&inside).unwrap();
                    println!("RACE:acquired");
                }
                Err(e) if e.kind() == ErrorKind::AlreadyExists => println!("RACE:violation"),
                Err(e) => println!("RACE:error {e}"),
            }
            drop(lock);
        }
        Err(LockError::Held { .. }) => println!("RACE:held"),
        Err(e) => println!("RACE:error {e}"),
    }
}

#[test]
fn two_processes_racing_for_one_lease_200_times_never_both_hold_it() {
    let tmp = TempDir::new().unwrap();
    let me = std::env::current_exe().unwrap();
    let t0 = Instant::now();
    let (mut held, mut both) = (0, 0);
    for round in 0..200 {
        let dir = tmp.path().join(format!("r{round}"));
        fs::create_dir(&dir).unwrap();
        let at = SystemTime::now()
            .duration_since(UNIX_EPOCH)
            .unwrap()
            .as_nanos()
            + 40_000_000;
        let children: Vec<Child> = (0..2)
            .map(|_| {
                Command::new(&me)
                    .args([
                        "--exact",
                        "lock::race_child",
                        "--nocapture",
                        "--test-threads",
                        "1",
                    ])
                    .env("AIRGEM_RACE_DIR", &dir)
                    .env("AIRGEM_RACE_AT", at.to_string())
                    .stdout(Stdio::piped())
                    .stderr(Stdio::null())
                    .spawn()
                    .unwrap()
            })
            .collect();
        let outcomes: Vec<String> = children
            .into_iter()
            .map(|c| {
                let o = c.wait_with_output().unwrap();
                text(&o.stdout)
                    .lines()
                    .find_map(|l| l.split_once("RACE:").map(|(_, o)| o.trim().to_string()))
                    .unwrap_or_else(|| "no outcome".into())
            })
            .collect();
        for o in &outcomes {
            assert!(
                o == "acquired" || o == "held",
                "round {round}: {outcomes:?}"
            );
        }
        let acquired = outcomes.iter().filter(|o| *o == "acquired").count();
        assert!(
            acquired >= 1,
            "round {round}: nobody got the lease: {outcomes:?}"
        );
        if acquired == 1 {
            held += 1;
        } else {
            both += 1;
        }
        assert_eq!(leases(&dir), Vec::<String>::new(), "round {round}");
    }
    eprintln!(
        "lease race: 200 rounds in {:.1} s; {held} with one refused, {both} one after the other",
        t0.elapsed().as_secs_f64()
    );
    assert!(held > 0, "the two processes never overlapped");
}

#[test]
fn a_lease_from_another_host_is_judged_by_its_renewal_and_a_dead_local_one_is_taken_over() {
    let tmp = TempDir::new().unwrap();
    let m = write_manifest_one_line(tmp.path(), "m.json", &sixteen_parts("lock-small", 7));
    let ms = m.to_str().unwrap();
    let out = tmp.path().join("out");
    let os = out.to_str().unwrap();
    fs::create_dir_all(out.join(".locks")).unwrap();
    let lease = out.join(".locks/shard-1-of-2.lease");
    // Renewed just now on another host: live, whatever its pid.
    fs::write(&lease, lease_text("node-b17", 31337, "shard 1/2", 0, "60")).unwrap();
    let o = airgem(&run_no_report_args(ms, os, &["--shard", "1/2"]));
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("pid 31337 on host node-b17"), "{err}");
    assert!(err.contains("s ago, lease 60 s"), "{err}");
    assert!(err.contains("expires in"), "{err}");
    // Its other shard is no conflict.
    assert_ok(
        &airgem(&run_no_report_args(ms, os, &["--shard", "0/2"])),
        "shard 0/2",
    );
    // Renewed 55 s ago: still live. 61 s ago: stale, taken over.
    set_mtime(&lease, -55);
    assert_eq!(
        airgem(&run_no_report_args(ms, os, &["--shard", "1/2"]))
            .status
            .code(),
        Some(1)
    );
    set_mtime(&lease, -61);
    let stdout = assert_ok(
        &airgem(&run_no_report_args(ms, os, &["--shard", "1/2"])),
        "takeover",
    );
    assert!(stdout.contains("wrote 8 files"), "{stdout}");
    assert!(!lease.exists());

    // A lease of this host naming a live but unrelated pid (1, as a reused
    // pid would), fresh, whose flock nobody holds: its holder is gone.
    let host = airgem_runner::store::host_name();
    let all = out.join(".locks/all.lease");
    fs::write(&all, lease_text(&host, 1, "the whole folder", 0, "60")).unwrap();
    // And an old-style `.lock` holding a pid: ignored.
    fs::write(out.join(".lock"), "1\n").unwrap();
    let stdout = assert_ok(
        &airgem(&run_no_report_args(ms, os, &[])),
        "whole run over a dead lease",
    );
    assert!(stdout.contains("16 already complete"), "{stdout}");
    assert!(!all.exists());
    assert!(out.join("summary.parquet").exists());
}

#[test]
fn a_holder_renews_its_lease_and_stops_when_it_has_lost_it() {
    let tmp = TempDir::new().unwrap();
    let m = write_manifest_one_line(tmp.path(), "m.json", &slow());
    let out = tmp.path().join("out");
    let args = run_no_report_args(
        m.to_str().unwrap(),
        out.to_str().unwrap(),
        &["--threads", "1"],
    );
    let mut child = Killer(
        Command::new(bin())
            .args(&args)
            .env("AIRGEM_LEASE_TIMEOUT", "2")
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap(),
    );
    let lease = out.join(".locks/all.lease");
    wait_for("the lease", Duration::from_secs(60), || lease.exists());
    let t_lease = fs::metadata(&lease).unwrap().modified().unwrap();
    assert!(fs::read_to_string(&lease)
        .unwrap()
        .contains("\ntimeout 2\n"));
    // Renewed every timeout/4 = 0.5 s.
    wait_for("a renewal", Duration::from_secs(5), || {
        fs::metadata(&lease).unwrap().modified().unwrap() > t_lease
    });
    // Another run takes the lease over (as one would after it expired).
    fs::rename(&lease, out.join("moved")).unwrap();
    fs::write(
        &lease,
        lease_text("node-c3", 77, "the whole folder", 0, "60"),
    )
    .unwrap();
    let t0 = Instant::now();
    let mut status = None;
    wait_for("the run to stop", Duration::from_secs(30), || {
        status = child.0.try_wait().unwrap();
        status.is_some()
    });
    eprintln!(
        "lost lease: the run stopped {:.2} s after the takeover",
        t0.elapsed().as_secs_f64()
    );
    let mut err = String::new();
    child
        .0
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut err)
        .unwrap();
    assert_eq!(status.unwrap().code(), Some(1), "{err}");
    assert!(err.contains("lease was taken over"), "{err}");
    // It left the new holder's lease alone.
    assert!(fs::read_to_string(&lease).unwrap().contains("host node-c3"));
}
