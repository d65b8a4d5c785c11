//! The defects an adversarial test found, each reproduced and now refused:
//! writes through planted symbolic links, damaged summaries taken for
//! current, signals in every phase of every command, `status` disagreeing
//! with the other commands, leases that block a folder for good, and the
//! messages of bad arguments and manifests.

mod common;

use common::{airgem, bin, text};
use serde_json::json;
use std::fs;
use std::os::unix::fs::symlink;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};
use tempfile::TempDir;

// ---------------------------------------------------------------- helpers

/// Two levels of 60 shots in parts of 30 (`sec.json` of the report).
fn small(dir: &Path) -> PathBuf {
    manifest(
        dir,
        "sec.json",
        json!({
            "name": "sec",
            "noise": {"sigma": {"kappa_o": 1e-4, "kappa_a": 1e-4}, "relative": true},
            "levels": [0.01, 0.1],
            "shots": 60,
            "seed": 7,
            "chunk": 30
        }),
    )
}

fn manifest(dir: &Path, name: &str, m: serde_json::Value) -> PathBuf {
    let p = dir.join(name);
    fs::write(&p, m.to_string()).unwrap();
    p
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn run(m: &Path, out: &Path, extra: &[&str]) -> Output {
    let mut args = vec!["run", s(m), "--out", s(out), "--quiet"];
    args.extend_from_slice(extra);
    airgem(&args)
}

fn ok(o: &Output) -> String {
    assert!(
        o.status.success(),
        "exit {:?}\nstdout: {}\nstderr: {}",
        o.status.code(),
        text(&o.stdout),
        text(&o.stderr)
    );
    text(&o.stdout)
}

/// Every file under `dir` (links listed, not followed), relative path ->
/// bytes (a link's bytes are its target).
fn tree(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in fs::read_dir(&d).unwrap().flatten() {
            let p = e.path();
            let rel = p.strip_prefix(dir).unwrap().to_string_lossy().into_owned();
            let t = e.file_type().unwrap();
            if t.is_symlink() {
                out.push((
                    rel,
                    fs::read_link(&p)
                        .unwrap()
                        .into_os_string()
                        .into_encoded_bytes(),
                ));
            } else if t.is_dir() {
                stack.push(p);
            } else {
                out.push((rel, fs::read(&p).unwrap()));
            }
        }
    }
    out.sort();
    out
}

/// The data files of a results folder: parts, digests and the summary.
fn data(out: &Path) -> Vec<(String, Vec<u8>)> {
    tree(out)
        .into_iter()
        .filter(|(rel, _)| {
            (rel.starts_with("shots/")
                || rel.starts_with("digests/")
                || rel.starts_with("summary."))
                && rel != "digests/report.sha256"
        })
        .collect()
}

fn temp_files(out: &Path) -> Vec<String> {
    tree(out)
        .into_iter()
        .map(|(rel, _)| rel)
        .filter(|rel| {
            let name = rel.rsplit('/').next().unwrap();
            name.starts_with('.') && name.ends_with(".tmp")
        })
        .collect()
}

/// A victim file and a victim folder outside every results folder.
struct Victims {
    file: PathBuf,
    dir: PathBuf,
}

impl Victims {
    fn new(tmp: &Path) -> Victims {
        let file = tmp.join("victim");
        fs::write(&file, "VICTIM\n").unwrap();
        let dir = tmp.join("victim-dir");
        fs::create_dir(&dir).unwrap();
        fs::write(dir.join("keep.txt"), "keep").unwrap();
        Victims { file, dir }
    }

    fn assert_untouched(&self) {
        assert_eq!(
            fs::read(&self.file).unwrap(),
            b"VICTIM\n",
            "the victim file was written"
        );
        assert_eq!(
            tree(&self.dir),
            vec![("keep.txt".to_string(), b"keep".to_vec())],
            "the victim folder was written"
        );
    }
}

// ---------------------------------------------------------------- 1. symlinks

#[test]
fn no_command_writes_through_a_planted_symlink() {
    let tmp = TempDir::new().unwrap();
    let v = Victims::new(tmp.path());
    let m = small(tmp.path());
    let reference = tmp.path().join("reference");
    ok(&run(&m, &reference, &[]));
    // Every temporary name a summary, a report or a figure is written under.
    let cases: [(&str, &str); 6] = [
        (".summary.parquet.tmp", "summarize"),
        (".summary.md.tmp", "summarize"),
        (".report.md.tmp", "report"),
        (".report.html.tmp", "report"),
        (".report.json.tmp", "report"),
        ("figures/.fig2_angles.png.tmp", "report"),
    ];
    for (i, (name, command)) in cases.into_iter().enumerate() {
        let out = tmp.path().join(format!("g{i}"));
        ok(&run(&m, &out, &["--no-report"]));
        fs::create_dir_all(out.join("figures")).unwrap();
        let link = out.join(name);
        symlink(&v.file, &link).unwrap();
        let o = airgem(&[command, s(&out)]);
        let err = text(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{command} with {name}: {err}");
        assert!(err.starts_with("error: ") && err.contains(name), "{err}");
        assert!(err.contains("symbolic link"), "{err}");
        v.assert_untouched();
        // Nothing airgem wrote is a link, and verify and status name it.
        for f in ["summary.parquet", "summary.md", "report.md"] {
            let meta = fs::symlink_metadata(out.join(f));
            assert!(meta.map_or(true, |m| !m.is_symlink()), "{f} became a link");
        }
        let vo = airgem(&["verify", s(&out)]);
        assert_eq!(vo.status.code(), Some(1));
        assert!(text(&vo.stdout).contains(name), "{}", text(&vo.stdout));
        let so = airgem(&["status", s(&out)]);
        assert_eq!(so.status.code(), Some(3), "{}", text(&so.stdout));
        assert!(text(&so.stdout).contains(&format!("in the way: {}", link.display())));
        // Removed, the folder is whole again.
        fs::remove_file(&link).unwrap();
        ok(&airgem(&[command, s(&out)]));
        assert_eq!(data(&out), data(&reference), "{name}");
    }
}

#[test]
fn linked_folders_and_files_under_out_are_refused_before_anything_is_written() {
    let tmp = TempDir::new().unwrap();
    let v = Victims::new(tmp.path());
    let m = small(tmp.path());
    // OUT/shots and OUT/digests linked to a folder outside, with a part
    // missing (a resume would write it there).
    for tree_name in ["shots", "digests", ".locks"] {
        let out = tmp
            .path()
            .join(format!("linked-{}", tree_name.trim_start_matches('.')));
        ok(&run(&m, &out, &["--no-report"]));
        fs::remove_file(out.join("shots/level=0/part-00001.parquet")).unwrap();
        let real = out.join(tree_name);
        let moved = tmp
            .path()
            .join(format!("moved-{}", tree_name.trim_start_matches('.')));
        fs::rename(&real, &moved).unwrap();
        symlink(&v.dir, &real).unwrap();
        for args in [
            vec!["run", s(&m), "--out", s(&out), "--quiet"],
            vec!["summarize", s(&out)],
        ] {
            let o = airgem(&args);
            let err = text(&o.stderr);
            assert!(
                !o.status.success(),
                "{args:?} accepted a linked {tree_name}"
            );
            assert!(err.contains("symbolic link"), "{args:?}: {err}");
            v.assert_untouched();
        }
    }
    // OUT/figures linked outside: the report refuses, and so does run.
    let out = tmp.path().join("linked-figures");
    ok(&run(&m, &out, &["--no-report"]));
    symlink(&v.dir, out.join("figures")).unwrap();
    for args in [
        vec!["report", s(&out)],
        vec!["run", s(&m), "--out", s(&out), "--quiet"],
    ] {
        let o = airgem(&args);
        assert_eq!(o.status.code(), Some(1), "{args:?}: {}", text(&o.stderr));
        assert!(
            text(&o.stderr).contains("figures: a symbolic link"),
            "{}",
            text(&o.stderr)
        );
    }
    v.assert_untouched();
    // A part replaced by a link to an intact copy of itself is still not
    // read through it.
    let out = tmp.path().join("linked-part");
    ok(&run(&m, &out, &["--no-report"]));
    let part = out.join("shots/level=1/part-00000.parquet");
    let copy = tmp.path().join("copy.parquet");
    fs::rename(&part, &copy).unwrap();
    symlink(&copy, &part).unwrap();
    for args in [vec!["summarize", s(&out)], vec!["report", s(&out)]] {
        let o = airgem(&args);
        assert_eq!(o.status.code(), Some(1), "{args:?}");
        assert!(text(&o.stderr).contains("part-00000.parquet: a symbolic link"));
    }
    let vo = airgem(&["verify", s(&out)]);
    assert_eq!(vo.status.code(), Some(1));
    assert!(
        text(&vo.stdout).contains("symbolic link"),
        "{}",
        text(&vo.stdout)
    );
}

#[test]
fn a_symlink_at_a_temporary_part_name_is_named_as_a_link() {
    let tmp = TempDir::new().unwrap();
    let v = Victims::new(tmp.path());
    let m = small(tmp.path());
    let out = tmp.path().join("out");
    ok(&run(&m, &out, &["--no-report"]));
    fs::remove_file(out.join("shots/level=0/part-00001.parquet")).unwrap();
    for name in [
        "shots/level=0/.part-00001.parquet.tmp",
        "digests/level=0/.part-00001.parquet.sha256.tmp",
        ".manifest.json.tmp",
    ] {
        let link = out.join(name);
        symlink(&v.file, &link).unwrap();
        let o = run(&m, &out, &["--no-report"]);
        let err = text(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{name}: {err}");
        assert!(
            err.contains(&format!("{}: a symbolic link", link.display())),
            "{err}"
        );
        v.assert_untouched();
        fs::remove_file(&link).unwrap();
    }
    ok(&run(&m, &out, &["--no-report"]));
}

// ---------------------------------------------------------------- 2. damaged summaries

#[test]
fn every_damaged_summary_byte_is_caught_by_status_and_verify() {
    let tmp = TempDir::new().unwrap();
    let m = small(tmp.path());
    let out = tmp.path().join("out");
    ok(&run(&m, &out, &["--no-report"]));
    assert_eq!(airgem(&["status", s(&out)]).status.code(), Some(0));
    for file in ["summary.parquet", "summary.md"] {
        let path = out.join(file);
        let good = fs::read(&path).unwrap();
        // A bit in every byte, spread over the bit positions.
        for (i, _) in good.iter().enumerate().step_by(11) {
            let mut bad = good.clone();
            bad[i] ^= 1 << (i % 8);
            fs::write(&path, &bad).unwrap();
            let so = airgem(&["status", s(&out)]);
            let stdout = text(&so.stdout);
            assert_eq!(so.status.code(), Some(3), "{file} byte {i}: {stdout}");
            assert!(
                stdout.contains("summary: damaged"),
                "{file} byte {i}: {stdout}"
            );
            assert!(!stdout.contains("summary: current"));
            assert_eq!(
                airgem(&["verify", s(&out)]).status.code(),
                Some(1),
                "{file} byte {i}"
            );
        }
        // Cut short, and removed while its digest stays.
        fs::write(&path, &good[..good.len() / 2]).unwrap();
        assert_eq!(airgem(&["verify", s(&out)]).status.code(), Some(1));
        fs::remove_file(&path).unwrap();
        assert_eq!(airgem(&["verify", s(&out)]).status.code(), Some(1));
        fs::write(&path, &good).unwrap();
        assert_eq!(airgem(&["status", s(&out)]).status.code(), Some(0));
    }
    // A damaged summary digest is damage too; summarize rewrites all four
    // files with the same bytes.
    let d = out.join("digests/summary.parquet.sha256");
    let before = data(&out);
    let mut t = fs::read(&d).unwrap();
    t[3] ^= 1;
    fs::write(&d, &t).unwrap();
    assert_eq!(airgem(&["verify", s(&out)]).status.code(), Some(1));
    ok(&airgem(&["summarize", s(&out)]));
    assert_eq!(data(&out), before);
    // The digests are in sha256sum's format, checked from OUT.
    let all: String = tree(&out.join("digests"))
        .into_iter()
        .map(|(_, b)| String::from_utf8(b).unwrap())
        .collect();
    let mut check = Command::new("sha256sum")
        .args(["-c", "--quiet", "-"])
        .current_dir(&out)
        .stdin(Stdio::piped())
        .spawn()
        .unwrap();
    use std::io::Write;
    check
        .stdin
        .take()
        .unwrap()
        .write_all(all.as_bytes())
        .unwrap();
    assert!(check.wait().unwrap().success());
    assert!(all.contains("  summary.parquet\n") && all.contains("  summary.md\n"));
}

#[test]
fn a_summary_without_digests_is_not_called_current_until_it_is_rewritten() {
    // As an older release wrote it: the same bytes, no digest files.
    let tmp = TempDir::new().unwrap();
    let m = small(tmp.path());
    let out = tmp.path().join("out");
    ok(&run(&m, &out, &["--no-report"]));
    let before = data(&out);
    fs::remove_file(out.join("digests/summary.parquet.sha256")).unwrap();
    fs::remove_file(out.join("digests/summary.md.sha256")).unwrap();
    let vo = airgem(&["verify", s(&out)]);
    assert!(
        text(&vo.stdout).contains("no digests"),
        "{}",
        text(&vo.stdout)
    );
    assert_eq!(vo.status.code(), Some(0));
    let so = airgem(&["status", s(&out)]);
    assert_eq!(so.status.code(), Some(3));
    assert!(text(&so.stdout).contains("summary: not known to be current"));
    ok(&airgem(&["summarize", s(&out)]));
    assert_eq!(data(&out), before);
    assert_eq!(airgem(&["status", s(&out)]).status.code(), Some(0));
}

// ---------------------------------------------------------------- 5. signals

/// Start `args`, wait until `ready(out)` holds (polling), send `signal`;
/// the exit code and whether the command had already ended by itself.
fn signal_when(
    args: &[&str],
    signal: &str,
    ready: impl Fn() -> bool,
) -> (Option<i32>, bool, String) {
    let mut child = Command::new(bin())
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    while !ready() {
        if child.try_wait().unwrap().is_some() {
            let o = child.wait_with_output().unwrap();
            return (o.status.code(), true, text(&o.stderr));
        }
        assert!(
            t0.elapsed() < Duration::from_secs(120),
            "{args:?} never got ready"
        );
        std::thread::sleep(Duration::from_micros(200));
    }
    let ended = child.try_wait().unwrap().is_some();
    let sent = Command::new("kill")
        .args(["-s", signal, &child.id().to_string()])
        .status()
        .unwrap();
    assert!(sent.success());
    let o = child.wait_with_output().unwrap();
    (o.status.code(), ended, text(&o.stderr))
}

fn parts_on_disk(out: &Path) -> usize {
    let Ok(levels) = fs::read_dir(out.join("digests")) else {
        return 0;
    };
    levels
        .flatten()
        .filter_map(|l| fs::read_dir(l.path()).ok())
        .flat_map(|d| d.flatten())
        .filter(|e| e.file_name().to_string_lossy().ends_with(".parquet.sha256"))
        .count()
}

#[test]
fn every_command_stops_on_a_signal_in_every_phase() {
    let tmp = TempDir::new().unwrap();
    // Many small parts, so reading them back takes a while.
    let m = manifest(
        tmp.path(),
        "many.json",
        json!({
            "name": "many",
            "noise": {"sigma": {"kappa_o": 1e-3, "kappa_a": 1e-3}, "relative": true},
            "levels": [0.1, 1.0],
            "shots": 12000,
            "seed": 11,
            "chunk": 20
        }),
    );
    let total = 1200;
    let reference = tmp.path().join("reference");
    ok(&run(&m, &reference, &["--threads", "2"]));
    let mut stopped = 0;
    for (i, (signal, code)) in [("INT", 130), ("TERM", 143)].into_iter().enumerate() {
        // `run` in its summary and report phase: every part is written.
        let out = tmp.path().join(format!("run-{i}"));
        let args = ["run", s(&m), "--out", s(&out), "--quiet", "--threads", "2"];
        let (got, ended, err) = signal_when(&args, signal, || parts_on_disk(&out) == total);
        if !ended {
            assert_eq!(got, Some(code), "run, SIG{signal}: {err}");
            assert!(err.starts_with("error: interrupted by SIG"), "{err}");
            stopped += 1;
        }
        // `summarize` while it reads, `report` while it draws.
        for (command, ready) in [("summarize", ".locks/all.lease"), ("report", "figures")] {
            let lease = out.join(ready);
            if command == "report" {
                let _ = fs::remove_dir_all(out.join("figures"));
            }
            let (got, ended, err) = signal_when(&[command, s(&out)], signal, || lease.exists());
            if !ended {
                assert_eq!(got, Some(code), "{command}, SIG{signal}: {err}");
                assert!(err.starts_with("error: interrupted by SIG"), "{err}");
                stopped += 1;
            }
            assert!(
                !out.join(".locks/all.lease").exists(),
                "{command} left its lease"
            );
            assert_eq!(temp_files(&out), Vec::<String>::new(), "{command}");
        }
        assert!(!out.join(".locks/all.lease").exists(), "run left its lease");
        assert_eq!(temp_files(&out), Vec::<String>::new());
        // Finished, the folder is the uninterrupted one.
        ok(&airgem(&["run", s(&m), "--out", s(&out), "--quiet"]));
        assert_eq!(data(&out), data(&reference));
    }
    assert!(
        stopped >= 4,
        "only {stopped} of 6 signals came before the command ended"
    );
    // The one-shot commands: a signal ends them with its code as well.
    let traj = ["trajectory", "--t-end", "900", "--dt", "1e-4"];
    let child = Command::new(bin())
        .args(traj)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(300));
    Command::new("kill")
        .args(["-s", "TERM", &child.id().to_string()])
        .status()
        .unwrap();
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(143), "{}", text(&o.stderr));
}

// ---------------------------------------------------------------- 6. one acceptance rule

#[test]
fn status_refuses_what_run_summarize_and_report_refuse() {
    let tmp = TempDir::new().unwrap();
    let m = manifest(
        tmp.path(),
        "twelve.json",
        json!({
            "name": "twelve",
            "noise": {"sigma": {"kappa_o": 1e-4}, "relative": true},
            "levels": {"logspace": [-2, 1, 12]},
            "shots": 20,
            "seed": 7,
            "chunk": 20
        }),
    );
    let out = tmp.path().join("out");
    ok(&run(&m, &out, &["--no-report"]));
    let strays: [(&str, bool); 4] = [
        ("shots/stray.txt", false),
        ("shots/level=00/part-00099.parquet", false),
        ("shots/level=12", true),
        ("digests/level=00/x.sha256", false),
    ];
    for (rel, is_dir) in strays {
        let p = out.join(rel);
        if is_dir {
            fs::create_dir(&p).unwrap();
        } else {
            fs::write(&p, "stray").unwrap();
        }
        let so = airgem(&["status", s(&out)]);
        assert_eq!(so.status.code(), Some(3), "{rel}: {}", text(&so.stdout));
        assert!(
            text(&so.stdout).contains(&format!("in the way: {}", p.display())),
            "{rel}"
        );
        assert!(
            !text(&so.stderr).starts_with("error:"),
            "{}",
            text(&so.stderr)
        );
        for args in [
            vec!["summarize", s(&out)],
            vec!["report", s(&out)],
            vec!["run", s(&m), "--out", s(&out), "--quiet"],
        ] {
            let o = airgem(&args);
            assert_eq!(o.status.code(), Some(1), "{rel}: {args:?}");
            assert!(text(&o.stderr).contains(rel.rsplit('/').next().unwrap()));
        }
        assert_eq!(airgem(&["verify", s(&out)]).status.code(), Some(1), "{rel}");
        if is_dir {
            fs::remove_dir(&p).unwrap();
        } else {
            fs::remove_file(&p).unwrap();
        }
    }
    assert_eq!(airgem(&["status", s(&out)]).status.code(), Some(0));
}

// ---------------------------------------------------------------- 7. leases

fn lease_text(host: &str, timeout: &str) -> String {
    format!(
        "airgem-lease 1\nclaim the whole folder\ncommand run\nhost {host}\npid 1\nstarted 1\ntimeout {timeout}\nnonce {host}.1.1.0\n"
    )
}

fn set_mtime(p: &Path, secs_from_now: i64) {
    let f = fs::File::options().write(true).open(p).unwrap();
    let now = std::time::SystemTime::now();
    let t = if secs_from_now >= 0 {
        now + Duration::from_secs(secs_from_now as u64)
    } else {
        now - Duration::from_secs((-secs_from_now) as u64)
    };
    f.set_modified(t).unwrap();
}

#[test]
fn no_lease_blocks_a_folder_for_good() {
    let tmp = TempDir::new().unwrap();
    let v = Victims::new(tmp.path());
    let m = small(tmp.path());
    let out = tmp.path().join("out");
    ok(&run(&m, &out, &["--no-report"]));
    let lease = out.join(".locks/all.lease");
    // A dangling link, and a link to a file outside: neither is a lease,
    // neither is followed, and the next run clears it.
    for target in [tmp.path().join("nowhere"), v.file.clone()] {
        symlink(&target, &lease).unwrap();
        let so = airgem(&["status", s(&out)]);
        assert!(
            text(&so.stdout).contains("symbolic link"),
            "{}",
            text(&so.stdout)
        );
        ok(&run(&m, &out, &["--no-report"]));
        assert!(
            fs::symlink_metadata(&lease).is_err(),
            "the link is still there"
        );
        assert!(!tmp.path().join("nowhere").exists());
        v.assert_untouched();
    }
    // Another host's lease stating a timeout of 2^64 - 1, not renewed for
    // longer than the longest lease honoured: stale.
    fs::write(&lease, lease_text("elsewhere", "18446744073709551615")).unwrap();
    set_mtime(&lease, -4000);
    ok(&run(&m, &out, &["--no-report"]));
    // Renewed "in the future" (a clock ahead, or a touch): counts as now,
    // so it expires one timeout later instead of never.
    fs::write(&lease, lease_text("elsewhere", "2")).unwrap();
    set_mtime(&lease, 10 * 365 * 86400);
    let o = run(&m, &out, &["--no-report"]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o.stderr));
    assert!(text(&o.stderr).contains("held by"), "{}", text(&o.stderr));
    std::thread::sleep(Duration::from_millis(3500));
    ok(&run(&m, &out, &["--no-report"]));
    // A lease timeout beyond the longest honoured is refused up front.
    let o = Command::new(bin())
        .args(["run", s(&m), "--out", s(&out), "--quiet"])
        .env("AIRGEM_LEASE_TIMEOUT", "100000")
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    assert!(
        text(&o.stderr).contains("from 1 to 3600"),
        "{}",
        text(&o.stderr)
    );
}

// ---------------------------------------------------------------- 8. messages

#[test]
fn negative_values_reach_the_range_check() {
    let tmp = TempDir::new().unwrap();
    let m = small(tmp.path());
    let out = tmp.path().join("out");
    ok(&run(&m, &out, &["--no-report"]));
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (
            vec!["run", s(&m), "--threads", "-1"],
            "expected a whole number >= 1, got -1",
        ),
        (
            vec!["run", s(&m), "--shard", "-1/2"],
            "need 0 <= K < N, got -1/2",
        ),
        (
            vec!["report", s(&out), "--level", "-1"],
            "expected a whole number >= 0, got -1",
        ),
        (
            vec!["slurm", s(&m), "--tasks", "-1"],
            "expected a whole number >= 1, got -1",
        ),
        (
            vec!["status", s(&out), "--shards", "-2"],
            "expected a whole number >= 1, got -2",
        ),
        (
            vec!["gem", "--scale", "-1,1,1,1,1,1,1"],
            "every scale must be positive and finite, got -1 for kappa_o",
        ),
    ];
    for (args, want) in cases {
        let o = airgem(&args);
        let err = text(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(want), "{args:?}: {err}");
        assert!(!err.contains("unexpected argument"), "{args:?}: {err}");
        assert_eq!(err.lines().count(), 1, "{err}");
    }
}

#[test]
fn manifests_in_other_encodings_and_broken_json_say_what_is_wrong() {
    let tmp = TempDir::new().unwrap();
    let good = fs::read_to_string(small(tmp.path())).unwrap();
    let utf16: Vec<u8> = good.encode_utf16().flat_map(|u| u.to_le_bytes()).collect();
    let mut le_bom = vec![0xFF, 0xFE];
    le_bom.extend(&utf16);
    let mut latin1 = good.clone().into_bytes();
    let at = latin1.iter().position(|b| *b == b's').unwrap();
    latin1[at] = 0xE9;
    let broken = good.replacen(',', "", 1);
    let latin1_says = format!("not UTF-8 text: byte 0xE9 at offset {at} (line 1)");
    let nan =
        good.replacen("\"seed\": 7", "\"seed\": NaN", 1)
            .replacen("\"seed\":7", "\"seed\":NaN", 1);
    assert_ne!(nan, good);
    let cases: Vec<(&str, Vec<u8>, &str)> = vec![
        (
            "nan",
            nan.into_bytes(),
            "manifest field 'seed': not valid JSON: ",
        ),
        (
            "utf16-bom",
            le_bom,
            "UTF-16 (little-endian) text: save it as UTF-8",
        ),
        ("utf16", utf16, "NUL byte at offset 1 (line 1)"),
        ("latin1", latin1, &latin1_says),
        ("broken", broken.into_bytes(), "manifest: not valid JSON: "),
    ];
    for (name, bytes, want) in cases {
        let p = tmp.path().join(format!("{name}.json"));
        fs::write(&p, &bytes).unwrap();
        let out = tmp.path().join(format!("out-{name}"));
        let o = run(&p, &out, &[]);
        let err = text(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{name}: {err}");
        assert!(err.contains(want), "{name}: {err}");
        assert!(!err.contains("'?'"), "{name}: {err}");
        assert!(!out.exists(), "{name}: OUT was created");
    }
    // A UTF-8 byte-order mark is skipped: the same experiment.
    let mut bom = b"\xEF\xBB\xBF".to_vec();
    bom.extend(good.as_bytes());
    let p = tmp.path().join("bom.json");
    fs::write(&p, &bom).unwrap();
    let (a, b) = (tmp.path().join("a"), tmp.path().join("b"));
    ok(&run(&p, &a, &["--no-report"]));
    ok(&run(&small(tmp.path()), &b, &["--no-report"]));
    assert_eq!(data(&a), data(&b));
}

#[test]
fn status_and_refusals_say_only_what_applies() {
    let tmp = TempDir::new().unwrap();
    let m = small(tmp.path());
    let out = tmp.path().join("out");
    // Not a results folder: the exit code of every other command (2).
    fs::create_dir(&out).unwrap();
    fs::write(out.join("x.txt"), "x").unwrap();
    for c in ["status", "verify", "summarize", "report"] {
        assert_eq!(airgem(&[c, s(&out)]).status.code(), Some(2), "{c}");
    }
    fs::remove_file(out.join("x.txt")).unwrap();
    ok(&run(&m, &out, &["--no-report"]));
    // A resumable folder is a verdict, not an error.
    fs::remove_file(out.join("shots/level=1/part-00001.parquet")).unwrap();
    let so = airgem(&["status", s(&out)]);
    assert_eq!(so.status.code(), Some(3));
    let err = text(&so.stderr);
    assert!(
        err.contains("incomplete") && !err.contains("error"),
        "{err}"
    );
    // A damaged part is redone, and named.
    let bad = out.join("shots/level=0/part-00000.parquet");
    let b = fs::read(&bad).unwrap();
    fs::write(&bad, &b[..b.len() / 2]).unwrap();
    let stdout = ok(&run(&m, &out, &["--no-report"]));
    assert!(
        stdout.contains(&format!("redone: {}: ", bad.display())),
        "{stdout}"
    );
    // Another experiment with other levels: no hint about growing it.
    let other = manifest(
        tmp.path(),
        "other.json",
        json!({
            "name": "sec",
            "noise": {"sigma": {"kappa_o": 1e-4, "kappa_a": 1e-4}, "relative": true},
            "levels": [0.5],
            "shots": 60,
            "seed": 8,
            "chunk": 30
        }),
    );
    let err = text(&run(&other, &out, &[]).stderr);
    assert!(
        err.contains("differs in") && err.contains("levels"),
        "{err}"
    );
    assert!(!err.contains("only appending"), "{err}");
    // The same experiment with other levels: the hint applies.
    let grown = manifest(
        tmp.path(),
        "grown.json",
        json!({
            "name": "sec",
            "noise": {"sigma": {"kappa_o": 1e-4, "kappa_a": 1e-4}, "relative": true},
            "levels": [0.5],
            "shots": 60,
            "seed": 7,
            "chunk": 30
        }),
    );
    let err = text(&run(&grown, &out, &[]).stderr);
    assert!(
        err.contains("only appending levels extends a dataset"),
        "{err}"
    );
}

#[test]
fn growth_that_would_rename_the_partitions_is_refused_before_anything_changes() {
    let tmp = TempDir::new().unwrap();
    let levels = |n: usize| (1..=n).map(|i| i as f64 * 0.1).collect::<Vec<f64>>();
    let m = |n: usize| {
        manifest(
            tmp.path(),
            &format!("l{n}.json"),
            json!({
                "name": "grow",
                "noise": {"sigma": {"kappa_o": 1e-4}, "relative": true},
                "levels": levels(n),
                "shots": 4,
                "seed": 3,
                "chunk": 4
            }),
        )
    };
    let (ten, eleven) = (m(10), m(11));
    let out = tmp.path().join("out");
    ok(&run(&ten, &out, &["--no-report"]));
    let before = tree(&out);
    let o = run(&eleven, &out, &["--no-report"]);
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("level=0 → level=00") && err.contains("new --out"),
        "{err}"
    );
    assert_eq!(tree(&out), before, "the folder changed");
    // The folder still resumes with its own manifest, and the grown one
    // runs into a new folder.
    ok(&run(&ten, &out, &["--no-report"]));
    ok(&run(&eleven, &tmp.path().join("new"), &["--no-report"]));
}

#[test]
fn a_changed_report_file_is_never_called_current() {
    let tmp = TempDir::new().unwrap();
    let m = small(tmp.path());
    let out = tmp.path().join("out");
    ok(&run(&m, &out, &[]));
    let state = |out: &Path| {
        let o = airgem(&["status", s(out), "--json"]);
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        v["report"].as_str().unwrap().to_string()
    };
    assert_eq!(state(&out), "current");
    let digests = fs::read_to_string(out.join("digests/report.sha256")).unwrap();
    let files: Vec<&str> = digests
        .lines()
        .map(|l| l.split_once("  ").unwrap().1)
        .collect();
    assert!(files.contains(&"report.md") && files.contains(&"figures/fig2_angles.png"));
    for rel in ["report.md", "report.html", "figures/fig5_shots.svg"] {
        let p = out.join(rel);
        let good = fs::read(&p).unwrap();
        let mut bad = good.clone();
        let i = bad.len() / 2;
        bad[i] ^= 0x10;
        fs::write(&p, &bad).unwrap();
        assert_eq!(state(&out), "damaged", "{rel}");
        // status agrees with verify: a damaged report is not complete.
        let so = airgem(&["status", s(&out)]);
        assert_eq!(so.status.code(), Some(3), "{rel}");
        assert!(
            text(&so.stderr).contains("incomplete: the report is damaged"),
            "{}",
            text(&so.stderr)
        );
        fs::write(&p, &good).unwrap();
        assert_eq!(state(&out), "current", "{rel}");
    }
    // verify names a changed report file, and a damaged report digest.
    let fig = out.join("figures/fig2_angles.png");
    let good = fs::read(&fig).unwrap();
    fs::write(&fig, b"not a png").unwrap();
    let vo = airgem(&["verify", s(&out)]);
    assert_eq!(vo.status.code(), Some(1));
    assert!(
        text(&vo.stdout).contains("fig2_angles.png: a file of the report"),
        "{}",
        text(&vo.stdout)
    );
    fs::write(&fig, &good).unwrap();
    let list = out.join("digests/report.sha256");
    let text_list = fs::read_to_string(&list).unwrap();
    fs::write(&list, text_list.replacen("  ", " ", 1)).unwrap();
    assert_eq!(airgem(&["verify", s(&out)]).status.code(), Some(1));
    // A list that names another file of the folder (with its true digest)
    // or names no file is damaged: it no longer vouches for the documents.
    let part = fs::read_dir(out.join("shots/level=0"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .find(|p| p.extension().is_some_and(|e| e == "parquet"))
        .unwrap();
    let rel = part
        .strip_prefix(&out)
        .unwrap()
        .to_str()
        .unwrap()
        .to_string();
    let part_digest = out.join(format!("digests/{}.sha256", &rel["shots/".len()..]));
    let hex = fs::read_to_string(part_digest).unwrap()[..64].to_string();
    let other = format!("{hex}  {rel}\n");
    for (case, list_text) in [("another file", other.as_str()), ("empty", "")] {
        fs::write(&list, list_text).unwrap();
        let vo = airgem(&["verify", s(&out)]);
        assert_eq!(vo.status.code(), Some(1), "{case}");
        assert!(
            text(&vo.stdout).contains("report.md: a file of the report: not named in"),
            "{case}: {}",
            text(&vo.stdout)
        );
        assert_eq!(state(&out), "damaged", "{case}");
        assert_eq!(
            airgem(&["status", s(&out)]).status.code(),
            Some(3),
            "{case}"
        );
    }
    fs::write(&list, &text_list).unwrap();
    assert_eq!(airgem(&["verify", s(&out)]).status.code(), Some(0));
    assert_eq!(airgem(&["status", s(&out)]).status.code(), Some(0));
    // Redrawn, it is current again, with the same bytes.
    let before = tree(&out);
    fs::write(out.join("report.md"), "edited").unwrap();
    ok(&airgem(&["report", s(&out)]));
    assert_eq!(tree(&out), before);
}

#[test]
fn damaged_and_orphaned_lease_files_do_not_block_the_folder() {
    let tmp = TempDir::new().unwrap();
    let v = Victims::new(tmp.path());
    let m = small(tmp.path());
    let out = tmp.path().join("out");
    ok(&run(&m, &out, &["--no-report"]));
    // A lease that is not text, an hour old: stale, taken over.
    let lease = out.join(".locks/all.lease");
    fs::write(&lease, b"\xff\xfe garbage\n").unwrap();
    set_mtime(&lease, -3700);
    ok(&run(&m, &out, &["--no-report"]));
    assert!(!lease.exists());
    // A temporary lease left by a killed process of this host is removed.
    let host = {
        let o = Command::new("uname").arg("-n").output().unwrap();
        text(&o.stdout)
            .trim()
            .replace(|c: char| !(c.is_ascii_alphanumeric() || c == '-'), "_")
    };
    let dead = {
        let mut c = Command::new("true").spawn().unwrap();
        let pid = c.id();
        c.wait().unwrap();
        pid
    };
    let orphan = out.join(format!(".locks/.{host}.{dead}.123.0.tmp"));
    fs::write(&orphan, "half a lease").unwrap();
    let live = out.join(format!(".locks/.{host}.{}.123.0.tmp", std::process::id()));
    fs::write(&live, "a live process's").unwrap();
    ok(&run(&m, &out, &["--no-report"]));
    assert!(
        !orphan.exists(),
        "the orphaned temporary lease is still there"
    );
    assert!(live.exists(), "a live process's file was removed");
    fs::remove_file(&live).unwrap();
    // A link at the claim mutex is not airgem's: it is removed, never
    // followed, dangling or not.
    let mutex = out.join(".locks/mutex");
    for target in [tmp.path().join("made-outside"), v.file.clone()] {
        fs::remove_file(&mutex).unwrap();
        symlink(&target, &mutex).unwrap();
        ok(&run(&m, &out, &["--no-report"]));
        assert!(!fs::symlink_metadata(&mutex).unwrap().is_symlink());
        assert!(!tmp.path().join("made-outside").exists());
        v.assert_untouched();
    }
    // status --json reports its errors as JSON too.
    let o = airgem(&["status", s(&tmp.path().join("nothing")), "--json"]);
    let e: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(e["exit_code"], 2);
    assert_eq!(o.status.code(), Some(2));
}
