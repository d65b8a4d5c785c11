//! `airgem status` and `airgem slurm`, locally and on a real single-node
//! Slurm cluster started by `scripts/slurm/start.sh` (root, Debian's
//! slurmctld/slurmd/slurm-client/munge, no systemd or cgroups):
//! * a manifest run as a 4-task array equals the single-process run, byte
//!   for byte, file for file, and the dependent summarize/report job starts
//!   only after every array task has ended successfully;
//! * one task cancelled mid-run: `airgem status` names its shard and prints
//!   the `--array=` list, the dependent job never runs, and
//!   `airgem slurm --resubmit` completes the dataset identically.
//!
//! The cluster tests skip with a message where Slurm cannot be started;
//! with `AIRGEM_REQUIRE_SLURM=1` (as in `.ci/run`) they fail instead.

use serde_json::{json, Value};
use std::fs;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::{Mutex, OnceLock};
use std::time::{Duration, Instant};
use tempfile::TempDir;

use crate::common::*;

/// What airgem leaves besides the data when it runs on a cluster.
const CLUSTER_BOOKKEEPING: &[&str] = &["slurm", ".locks"];

/// `a` and `b` hold the same files with the same bytes, airgem's cluster
/// bookkeeping (`slurm/`, `.locks/`) aside.
fn assert_same_cluster_files(a: &Path, b: &Path) {
    let (x, y) = (
        files_except(a, CLUSTER_BOOKKEEPING),
        files_except(b, CLUSTER_BOOKKEEPING),
    );
    assert!(x.contains_key("summary.parquet") && x.contains_key("report.html"));
    assert_same_files(&x, &y, &format!("{} and {}", a.display(), b.display()));
}

fn status_json(out: &Path, extra: &[&str]) -> (Option<i32>, Value) {
    let mut args = vec!["status", out.to_str().unwrap(), "--json"];
    args.extend_from_slice(extra);
    let o = airgem(&args);
    let v = serde_json::from_slice(&o.stdout)
        .unwrap_or_else(|e| panic!("status --json: {e}: {}", text(&o.stderr)));
    (o.status.code(), v)
}

// ---------------------------------------------------------------- local

#[test]
fn status_counts_levels_and_shards_lists_the_array_and_exits_0_or_3() {
    let tmp = TempDir::new().unwrap();
    let m = write_manifest(tmp.path(), "m.json", &sixteen_parts("status-small", 3));
    let out = tmp.path().join("out");
    let (ms, os) = (m.to_str().unwrap(), out.to_str().unwrap());
    let run = |shard: &str| {
        let o = airgem(&["run", ms, "--out", os, "--quiet", "--shard", shard]);
        assert_ok(&o, shard);
    };
    run("0/4");
    run("2/4");
    let o = airgem(&["status", os]);
    let stdout = text(&o.stdout);
    assert_eq!(o.status.code(), Some(3), "{stdout}{}", text(&o.stderr));
    assert!(
        stdout.contains("N = 4 (recorded by the last sharded run)"),
        "{stdout}"
    );
    assert!(stdout.contains("--array=1,3"), "{stdout}");
    assert!(stdout.contains("\n1/4 "), "{stdout}");
    assert!(
        !stdout.contains("\n0/4 "),
        "complete shards are not listed: {stdout}"
    );
    assert!(stdout.contains("summary: not written"), "{stdout}");
    assert!(text(&o.stderr).contains("resubmit --array=1,3"));

    let (code, v) = status_json(&out, &[]);
    assert_eq!(code, Some(3));
    assert_eq!(v["total"]["parts"], 16);
    assert_eq!(v["total"]["complete"], 8);
    assert_eq!(v["total"]["shots_done"], 1200);
    assert_eq!(v["levels"][1]["missing"], 4);
    assert_eq!(v["shards"]["n"], 4);
    assert_eq!(v["shards"]["resubmit"], json!([1, 3]));
    assert_eq!(v["array"], "1,3");
    assert_eq!(v["complete"], false);
    assert_eq!(v["shards"]["shards"][2]["complete"], 4);
    assert_eq!(v["summary"], "absent");
    // Another split on request.
    let (_, v) = status_json(&out, &["--shards", "2"]);
    assert_eq!(v["shards"]["source"], "given");
    assert_eq!(v["shards"]["resubmit"], json!([1]));

    // A damaged part is bad, and its shard is resubmitted.
    let part = out.join("shots/level=0/part-00004.parquet");
    let mut bytes = fs::read(&part).unwrap();
    bytes[100] ^= 0xff;
    fs::write(&part, bytes).unwrap();
    let (_, v) = status_json(&out, &[]);
    assert_eq!(v["total"]["bad"], 1);
    assert_eq!(v["bad"][0]["path"], part.to_str().unwrap());
    assert_eq!(v["shards"]["resubmit"], json!([0, 1, 3]));

    for s in ["0/4", "1/4", "3/4"] {
        run(s);
    }
    let o = airgem(&["status", os]);
    assert_eq!(o.status.code(), Some(3));
    assert!(
        text(&o.stdout).contains("run `airgem summarize"),
        "{}",
        text(&o.stdout)
    );
    assert_ok(&airgem(&["summarize", os]), "summarize");
    let stdout = assert_ok(&airgem(&["status", os]), "status");
    assert!(stdout.contains("summary: current"), "{stdout}");
    assert!(stdout.trim_end().ends_with("complete"), "{stdout}");

    // A part removed after the summary: missing, and the summary is stale.
    fs::remove_file(out.join("shots/level=1/part-00007.parquet")).unwrap();
    let (code, v) = status_json(&out, &[]);
    assert_eq!(code, Some(3));
    assert_eq!(v["summary"], "stale");
    assert_eq!(v["shards"]["resubmit"], json!([3]));
    // A folder that does not exist is bad input, as for every command.
    let o = airgem(&["status", tmp.path().join("nothing").to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o.stderr));
}

#[test]
fn slurm_writes_scripts_that_pin_the_manifest_and_needs_sbatch_to_submit() {
    let tmp = TempDir::new().unwrap();
    let m = write_manifest(tmp.path(), "m.json", &sixteen_parts("status-small", 3));
    let out = tmp.path().join("out");
    let (ms, os) = (m.to_str().unwrap(), out.to_str().unwrap());
    let o = airgem(&[
        "slurm",
        ms,
        "--tasks",
        "3",
        "--out",
        os,
        "--partition",
        "short",
        "--time",
        "0:30:00",
        "--cpus-per-task",
        "4",
        "--mem",
        "2G",
        "--account",
        "proj7",
    ]);
    let stdout = assert_ok(&o, "airgem slurm");
    let array = fs::read_to_string(out.join("slurm/array.sbatch")).unwrap();
    let finish = fs::read_to_string(out.join("slurm/finish.sbatch")).unwrap();
    assert!(
        stdout.contains(&array) && stdout.contains(&finish),
        "it prints the scripts"
    );
    let out_abs = out.canonicalize().unwrap();
    let oa = out_abs.to_str().unwrap();
    for line in [
        "#SBATCH --array=0-2",
        "#SBATCH --cpus-per-task=4",
        "#SBATCH --partition=short",
        "#SBATCH --time=0:30:00",
        "#SBATCH --mem=2G",
        "#SBATCH --account=proj7",
        "N=3",
        &format!("#SBATCH --output={oa}/slurm/logs/array-%A_%a.out"),
        &format!("run '{oa}/slurm/manifest.json' --out '{oa}'"),
        "--shard \"${SLURM_ARRAY_TASK_ID}/${N}\" --threads \"${SLURM_CPUS_PER_TASK}\"",
    ] {
        assert!(array.contains(line), "array.sbatch lacks {line}:\n{array}");
    }
    for line in [
        &format!("summarize '{oa}'"),
        &format!("report '{oa}'"),
        &format!("status '{oa}'"),
    ] {
        assert!(
            finish.contains(line.as_str()),
            "finish.sbatch lacks {line}:\n{finish}"
        );
    }
    assert!(stdout.contains("--dependency=afterok:$id"), "{stdout}");
    assert!(out.join("slurm/logs").is_dir());
    // The pinned manifest is canonical and hashes like the original; the
    // folder's record is written; N is recorded for `airgem status`.
    let pinned = fs::read_to_string(out.join("slurm/manifest.json")).unwrap();
    let hash =
        airgem_runner::experiment::Manifest::parse(&sixteen_parts("status-small", 3).to_string())
            .unwrap()
            .hash();
    assert_eq!(
        airgem_runner::experiment::Manifest::parse(&pinned)
            .unwrap()
            .hash(),
        hash
    );
    assert!(fs::read_to_string(out.join("manifest.json"))
        .unwrap()
        .contains(&hash));
    assert_eq!(
        fs::read_to_string(out.join(".locks/shards")).unwrap(),
        "3\n"
    );
    // Editing the original later changes nothing a task runs.
    fs::write(&m, "{}").unwrap();
    assert_eq!(
        fs::read_to_string(out.join("slurm/manifest.json")).unwrap(),
        pinned
    );

    // No Slurm on PATH: --submit and --resubmit say so, exit 2.
    let no_slurm = [("PATH", "/nonexistent")];
    let d2 = tmp.path().join("x");
    fs::create_dir_all(&d2).unwrap();
    let m2 = write_manifest(&d2, "m.json", &sixteen_parts("status-small", 3));
    let o = airgem_env(
        &[
            "slurm",
            m2.to_str().unwrap(),
            "--tasks",
            "2",
            "--out",
            os,
            "--submit",
        ],
        &no_slurm,
    );
    assert_eq!(o.status.code(), Some(2), "{}", text(&o.stderr));
    assert!(
        text(&o.stderr).contains("sbatch is not on PATH"),
        "{}",
        text(&o.stderr)
    );
    let o = airgem_env(&["slurm", "--resubmit", os], &no_slurm);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o.stderr));
    assert!(text(&o.stderr).contains("sbatch is not on PATH"));
    // More tasks than parts, or --resubmit of a folder without scripts.
    let o = airgem(&["slurm", m2.to_str().unwrap(), "--tasks", "17", "--out", os]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o.stderr));
    let o = airgem(&["slurm", "--resubmit", tmp.path().to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o.stderr));
}

// ---------------------------------------------------------------- cluster

/// A single-node Slurm cluster under a temporary folder, stopped on drop.
struct Cluster {
    dir: TempDir,
    conf: String,
}

fn free_port() -> u16 {
    std::net::TcpListener::bind("0.0.0.0:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

impl Cluster {
    /// Start one, or None (with a message) where Slurm cannot be started.
    fn start() -> Option<Cluster> {
        let dir = TempDir::new().unwrap();
        let (p1, p2) = (free_port(), free_port());
        let t0 = Instant::now();
        let o = Command::new(repo().join("scripts/slurm/start.sh"))
            .arg(dir.path())
            .env("SLURMCTLD_PORT", p1.to_string())
            .env("SLURMD_PORT", p2.to_string())
            .output()
            .expect("cannot run scripts/slurm/start.sh");
        if !o.status.success() {
            let _ = Command::new(repo().join("scripts/slurm/stop.sh"))
                .arg(dir.path())
                .status();
            let why = text(&o.stderr);
            if std::env::var("AIRGEM_REQUIRE_SLURM").as_deref() == Ok("1") {
                panic!("AIRGEM_REQUIRE_SLURM=1 but Slurm cannot be started:\n{why}");
            }
            eprintln!(
                "SKIPPED: Slurm cannot be started here (needs root and scripts/slurm/install.sh):\n{}",
                why.lines().next().unwrap_or("")
            );
            return None;
        }
        eprintln!("cluster started in {:.1} s", t0.elapsed().as_secs_f64());
        let conf = dir.path().join("slurm.conf").to_string_lossy().into_owned();
        Some(Cluster { dir, conf })
    }

    fn env(&self) -> [(&str, &str); 1] {
        [("SLURM_CONF", self.conf.as_str())]
    }

    fn cmd(&self, prog: &str, args: &[&str]) -> String {
        let o = Command::new(prog)
            .args(args)
            .env("SLURM_CONF", &self.conf)
            .output()
            .unwrap_or_else(|e| panic!("{prog}: {e}"));
        text(&o.stdout)
    }

    /// `scontrol show job ID`'s `Key=value` for the job's (first) record.
    fn job_field(&self, id: &str, key: &str) -> Option<String> {
        let out = self.cmd("scontrol", &["-o", "show", "job", id]);
        out.lines()
            .next()?
            .split_whitespace()
            .find_map(|kv| kv.strip_prefix(key)?.strip_prefix('=').map(String::from))
    }
}

impl Drop for Cluster {
    fn drop(&mut self) {
        let _ = Command::new(repo().join("scripts/slurm/stop.sh"))
            .arg(self.dir.path())
            .status();
    }
}

/// One cluster at a time (ports, and 2 cores).
fn serial() -> std::sync::MutexGuard<'static, ()> {
    static M: Mutex<()> = Mutex::new(());
    M.lock().unwrap_or_else(|e| e.into_inner())
}

/// 4 levels x 6000 shots in chunks of 500: 48 parts, 12 per task of 4.
fn cluster_manifest() -> Value {
    json!({
        "name": "slurm-array",
        "noise": {"sigma": {"kappa_o": 1e-3, "kappa_a": 1e-3, "y_p0": 1e-3}},
        "levels": [0.5, 1.0, 2.0, 4.0],
        "shots": 60000,
        "seed": 2026,
        "chunk": 500
    })
}

/// The single-process run of [`cluster_manifest`] (once per test binary),
/// and its wall time.
fn reference() -> &'static (PathBuf, f64) {
    static REF: OnceLock<(PathBuf, f64)> = OnceLock::new();
    REF.get_or_init(|| {
        let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("slurm-reference");
        let _ = fs::remove_dir_all(&dir);
        fs::create_dir_all(&dir).unwrap();
        let m = write_manifest(&dir, "m.json", &cluster_manifest());
        let out = dir.join("single");
        let t0 = Instant::now();
        let o = run(&m, &out, &[]);
        let secs = t0.elapsed().as_secs_f64();
        assert_ok(&o, "single-process run");
        (out, secs)
    })
}

/// The job ids in `airgem slurm --submit`'s "submitted array job A (...)
/// and finish job F" line.
fn job_ids(stdout: &str) -> (String, String) {
    let line = stdout
        .lines()
        .find(|l| l.starts_with("submitted array job"))
        .unwrap_or_else(|| panic!("no job ids in: {stdout}"));
    let words: Vec<&str> = line.split_whitespace().collect();
    let after = |w: &str| {
        let i = words.iter().position(|x| *x == w).unwrap();
        words[i + 2].to_string()
    };
    (words[3].to_string(), after("finish"))
}

/// Wait (at most `limit`) until the finish job's log ends with
/// `airgem status`'s "complete".
fn wait_finished(out: &Path, finish: &str, limit: Duration) -> f64 {
    let log = out.join(format!("slurm/logs/finish-{finish}.out"));
    let t0 = Instant::now();
    loop {
        let t = fs::read_to_string(&log).unwrap_or_default();
        if t.trim_end().ends_with("\ncomplete") {
            return t0.elapsed().as_secs_f64();
        }
        assert!(
            t0.elapsed() < limit,
            "the finish job {finish} did not complete in {limit:?}; log:\n{t}"
        );
        std::thread::sleep(Duration::from_millis(100));
    }
}

/// Parts of shard `k` of `n` on disk (by name, cheap).
/// Parts per level of [`cluster_manifest`] (60,000 shots in chunks of 500).
const PARTS_PER_LEVEL: u64 = 120;

/// The pid in a lease file, if it is there and names one.
fn lease_pid(lease: &Path) -> Option<u32> {
    let text = fs::read_to_string(lease).ok()?;
    text.lines()
        .find_map(|l| l.strip_prefix("pid "))
        .and_then(|p| p.trim().parse().ok())
}

/// Send `signal` (a name for kill(1): STOP, CONT) to `pid`; a process that
/// is gone is not an error.
fn kill(pid: u32, signal: &str) {
    let _ = std::process::Command::new("kill")
        .args([format!("-{signal}"), pid.to_string()])
        .output();
}

/// SIGTERM is pending for `pid` (bit 15 of SigPnd or ShdPnd in
/// /proc/PID/status), or the process is no longer stopped or gone.
fn sigterm_pending_or_gone(pid: u32) -> bool {
    let Ok(status) = fs::read_to_string(format!("/proc/{pid}/status")) else {
        return true;
    };
    let field = |name: &str| {
        status
            .lines()
            .find_map(|l| l.strip_prefix(name))
            .map(str::trim)
            .map(str::to_owned)
    };
    let pending = ["SigPnd:", "ShdPnd:"].iter().any(|f| {
        field(f)
            .and_then(|m| u64::from_str_radix(&m, 16).ok())
            .is_some_and(|m| m & (1 << 14) != 0)
    });
    let stopped = field("State:").is_some_and(|s| s.starts_with('T'));
    pending || !stopped
}

fn parts_of_shard(out: &Path, k: u64, n: u64, per_level: u64) -> u64 {
    let mut found = 0;
    for (l, level) in ["level=0", "level=1", "level=2", "level=3"]
        .iter()
        .enumerate()
    {
        for p in 0..per_level {
            let g = l as u64 * per_level + p;
            if g % n == k
                && out
                    .join(format!("digests/{level}/part-{p:05}.parquet.sha256"))
                    .exists()
            {
                found += 1;
            }
        }
    }
    found
}

#[test]
fn cluster_array_of_4_equals_the_single_process_run_and_finishes_after_it() {
    let _g = serial();
    let Some(c) = Cluster::start() else { return };
    let (single, single_secs) = reference();
    let tmp = TempDir::new().unwrap();
    let m = write_manifest(tmp.path(), "m.json", &cluster_manifest());
    let out = tmp.path().join("array");
    let t0 = Instant::now();
    let o = airgem_env(
        &[
            "slurm",
            m.to_str().unwrap(),
            "--tasks",
            "4",
            "--out",
            out.to_str().unwrap(),
            "--submit",
        ],
        &c.env(),
    );
    let stdout = assert_ok(&o, "airgem slurm --submit");
    let (array, finish) = job_ids(&stdout);
    // The finish job waits for the array.
    let state = c.cmd("squeue", &["-h", "-j", &finish, "-o", "%T %r"]);
    assert!(
        state.starts_with("PENDING Dependency"),
        "finish job: {state}"
    );
    wait_finished(&out, &finish, Duration::from_secs(600));
    let array_secs = t0.elapsed().as_secs_f64();
    eprintln!(
        "wall time: 4-task array (1 CPU each, 2-core node) {array_secs:.1} s from submit to finished report, single-process run (--threads all) {single_secs:.1} s"
    );
    // It started only after every task had ended, each successfully.
    let start = c.job_field(&finish, "StartTime").unwrap();
    for k in 0..4 {
        let id = format!("{array}_{k}");
        assert_eq!(
            c.job_field(&id, "JobState").as_deref(),
            Some("COMPLETED"),
            "{id}"
        );
        assert_eq!(c.job_field(&id, "ExitCode").as_deref(), Some("0:0"), "{id}");
        let end = c.job_field(&id, "EndTime").unwrap();
        assert!(
            start >= end,
            "finish started {start}, before task {k} ended {end}"
        );
    }
    assert_same_cluster_files(single, &out);
    assert_ok(&airgem(&["status", out.to_str().unwrap()]), "status");
}

#[test]
fn cluster_cancelled_task_is_named_by_status_and_resubmit_completes_identically() {
    let _g = serial();
    let Some(c) = Cluster::start() else { return };
    let (single, _) = reference();
    let tmp = TempDir::new().unwrap();
    let m = write_manifest(tmp.path(), "m.json", &cluster_manifest());
    let out = tmp.path().join("array");
    let os = out.to_str().unwrap();
    let o = airgem_env(
        &[
            "slurm",
            m.to_str().unwrap(),
            "--tasks",
            "4",
            "--out",
            os,
            "--submit",
        ],
        &c.env(),
    );
    let (array, finish) = job_ids(&assert_ok(&o, "airgem slurm --submit"));
    // Cancel task 1 once it has written some of its 120 parts. A task
    // takes about a second, less than scancel may take to reach it, so the
    // test holds it (SIGSTOP) once it has written two parts, cancels it, and
    // lets it go on (SIGCONT) once the SIGTERM is pending: the cancel lands
    // mid-run whatever the machine's speed.
    let t0 = Instant::now();
    let pid = loop {
        let written = parts_of_shard(&out, 1, 4, PARTS_PER_LEVEL);
        assert!(
            written < 4 * PARTS_PER_LEVEL / 4,
            "task 1 finished before the test could hold it"
        );
        if written >= 2 {
            if let Some(pid) = lease_pid(&out.join(".locks/shard-1-of-4.lease")) {
                kill(pid, "STOP");
                break pid;
            }
        }
        assert!(
            t0.elapsed() < Duration::from_secs(300),
            "task 1 wrote nothing"
        );
        std::thread::sleep(Duration::from_millis(5));
    };
    let victim = format!("{array}_1");
    c.cmd("scancel", &[&victim]);
    let t0 = Instant::now();
    while !sigterm_pending_or_gone(pid) {
        assert!(
            t0.elapsed() < Duration::from_secs(60),
            "scancel sent no SIGTERM to task 1 (pid {pid})"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
    kill(pid, "CONT");
    // The other tasks finish; find that from the outputs.
    let t0 = Instant::now();
    loop {
        let (_, v) = status_json(&out, &[]);
        let done: Vec<bool> = (0..4)
            .map(|k| v["shards"]["shards"][k]["missing"] == 0)
            .collect();
        let live = v["leases"]
            .as_array()
            .unwrap()
            .iter()
            .any(|l| l["live"] == true);
        if done == [true, false, true, true] && !live {
            break;
        }
        assert!(
            t0.elapsed() < Duration::from_secs(600),
            "tasks did not finish: {v}"
        );
        std::thread::sleep(Duration::from_millis(200));
    }
    let o = airgem(&["status", os]);
    let report = text(&o.stdout);
    eprintln!(
        "status after scancel of {victim}:\n{report}{}",
        text(&o.stderr)
    );
    assert_eq!(o.status.code(), Some(3));
    assert!(report.contains("\n1/4 "), "{report}");
    // scancel sends SIGTERM: the task finished the parts in flight, released
    // its lease (no stale lease is left) and said so in its log.
    assert!(!report.contains("stale"), "{report}");
    let log = std::fs::read_to_string(out.join(format!("slurm/logs/array-{array}_1.out")))
        .unwrap_or_default()
        + &std::fs::read_to_string(out.join(format!("slurm/logs/array-{array}_1.err")))
            .unwrap_or_default();
    assert!(
        log.contains("interrupted by SIGTERM after") && log.contains("of 120 files"),
        "{log}"
    );
    assert!(report.contains("--array=1\n"), "{report}");
    let (_, v) = status_json(&out, &[]);
    assert_eq!(v["shards"]["resubmit"], json!([1]));
    // The dependent job never ran: no summary, and it waits forever.
    assert!(!out.join("summary.parquet").exists());
    assert!(!out.join(format!("slurm/logs/finish-{finish}.out")).exists());
    // slurmctld marks the dependency as never satisfiable on its next
    // scheduling pass; until then the reason reads "Dependency".
    let t1 = Instant::now();
    let state = loop {
        let state = c.cmd("squeue", &["-h", "-j", &finish, "-o", "%T %r"]);
        if !state.starts_with("PENDING Dependency\n") && state.trim() != "PENDING Dependency"
            || t1.elapsed() > Duration::from_secs(60)
        {
            break state;
        }
        std::thread::sleep(Duration::from_millis(500));
    };
    assert!(
        state.starts_with("PENDING DependencyNeverSatisfied"),
        "{state}"
    );

    let o = airgem_env(&["slurm", "--resubmit", os], &c.env());
    let stdout = assert_ok(&o, "airgem slurm --resubmit");
    eprintln!("resubmit:\n{stdout}");
    assert!(stdout.contains("resubmitting --array=1"), "{stdout}");
    assert!(
        stdout.contains(&format!("cancelled finish job(s) {finish}")),
        "{stdout}"
    );
    let (array2, finish2) = job_ids(&stdout);
    assert_ne!(array2, array);
    let secs = wait_finished(&out, &finish2, Duration::from_secs(600));
    eprintln!("resubmitted shard 1 and finished in {secs:.1} s");
    assert_same_cluster_files(single, &out);
    let o = airgem_env(&["slurm", "--resubmit", os], &c.env());
    assert!(assert_ok(&o, "second resubmit").contains("nothing to resubmit"));
}

/// A plane-task experiment as a 2-task array equals its single-process run
/// (parts, summary, report), file for file: the cluster path takes its
/// columns and statistics from the task as the local one does.
#[test]
fn a_plane_array_of_2_equals_the_single_process_run() {
    let _g = serial();
    let Some(c) = Cluster::start() else { return };
    let tmp = TempDir::new().unwrap();
    let manifest = json!({
        "name": "slurm-plane",
        "goal": "plane",
        "solve": {"vary": ["kappa_a", "theta_o0"]},
        "target": [1.5, 5.0],
        "noise": {"sigma": {"kappa_o": 1e-3, "kappa_a": 1e-3, "x_p0": 1e-3, "y_p0": 1e-3},
                  "relative": true},
        "levels": [0.5, 1.0],
        "shots": 4000,
        "seed": 2026,
        "chunk": 500
    });
    let m = write_manifest(tmp.path(), "m.json", &manifest);
    let single = tmp.path().join("single");
    assert_ok(&run(&m, &single, &[]), "single-process plane run");
    let out = tmp.path().join("array");
    let o = airgem_env(
        &["slurm", s(&m), "--tasks", "2", "--out", s(&out), "--submit"],
        &c.env(),
    );
    let stdout = assert_ok(&o, "airgem slurm --submit (plane)");
    let (_, finish) = job_ids(&stdout);
    wait_finished(&out, &finish, Duration::from_secs(600));
    assert_same_cluster_files(&single, &out);
    assert!(out.join("figures/plane_rest.png").is_file());
}
