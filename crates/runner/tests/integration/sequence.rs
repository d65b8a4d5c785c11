//! Sequence experiments end to end: manifest rules, byte-identical trial
//! datasets across threads, shards, growth and a SIGKILL plus resume,
//! failed trials counted, and the linear theory of inter-trial error
//! correction against the estimates (lag-1, slopes, Var δ_P, std(e)),
//! execution-noise bias included.

use crate::common::*;
use airgem_runner::analysis::{summarize_trials, Stat, TrialSummary};
use airgem_runner::experiment::Manifest;
use airgem_runner::store::Dataset;
use airgem_runner::store::TrialRows;
use serde_json::{json, Value};
use std::fs;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};
use tempfile::TempDir;

/// A small sequence manifest: 2 controllers, 2 levels, 6 sequences of 60
/// trials in parts of 2 sequences.
fn small_sequence() -> Value {
    json!({
        "name": "seq",
        "q_star": {"kappa_o": 10.0, "c_o": 5.0, "kappa_a": 10.0, "c_a": 5.0,
                    "theta_o0": 0.7227, "theta_a0": -1.4454, "y_p0": 0.4466},
        "solve": {"target": 7.0, "vary": "kappa_a"},
        "noise": {"sigma": {"kappa_o": 1, "kappa_a": 1, "y_p0": 1}, "relative": true},
        "levels": [1e-4, 1e-3],
        "sequence": {
            "trials": 60,
            "sequences": 6,
            "controllers": [
                {"name": "mip", "law": "gem", "normal_gain": 0.5, "tangent_gain": 0.0},
                {"name": "opt", "law": "lq", "alpha": 1.0, "beta": 50.0, "lambda": 5.0}
            ]
        },
        "seed": 11,
        "chunk": 2
    })
}

/// The two folders hold the same trial parts, digests, summary and record.
fn assert_same(a: &Path, b: &Path) {
    let (fa, fb) = (files_except(a, LEASES), files_except(b, LEASES));
    let parts = fa.keys().filter(|k| k.starts_with("trials/")).count();
    assert!(parts > 0, "no trial parts in {}", a.display());
    assert_same_files(&fa, &fb, &format!("{} and {}", a.display(), b.display()));
}

fn rows_of(out: &Path, controller: usize, level: usize) -> TrialRows {
    let ds = Dataset::open(out).unwrap();
    let mut all = TrialRows::default();
    for c in ds.plan().partition_chunks(controller, level) {
        let r: TrialRows = ds.read_part_as(&c).unwrap();
        if all.is_empty() {
            all = TrialRows::with_capacity(
                <airgem_core::task::Line as airgem_core::task::Task>::SPEC,
                0,
                r.tangent_coords.len(),
            );
        }
        all.append(r);
    }
    all
}

#[test]
fn threads_shards_and_growth_give_byte_identical_trial_datasets() {
    let tmp = TempDir::new().unwrap();
    let m = write_manifest(tmp.path(), "m.json", &small_sequence());
    let (t1, t2, sh) = (
        tmp.path().join("t1"),
        tmp.path().join("t2"),
        tmp.path().join("sh"),
    );
    let stdout = run_no_report_ok(&m, &t1, &["--threads", "1"]);
    assert!(stdout.contains("(1440 trials)"), "{stdout}");
    // The lq controller's gains, printed as the manifest implies them.
    let g = Dataset::open(&t1).unwrap().record().line().sensitivity;
    let a = g * g;
    let line = format!(
        "controller opt (lq): implied gains gamma_P = {:.6}, gamma_T = {:.6}",
        (a + 5.0) / (a + 50.0 + 5.0),
        5.0 / 55.0
    );
    assert!(stdout.contains(&line), "{stdout}");
    run_no_report_ok(&m, &t2, &["--threads", "2"]);
    for k in 0..3 {
        run_no_report_ok(&m, &sh, &["--threads", "1", "--shard", &format!("{k}/3")]);
    }
    let o = airgem(&["summarize", sh.to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    assert!(
        text(&o.stdout).contains("24/24 sequences"),
        "{}",
        text(&o.stdout)
    );
    assert_same(&t1, &t2);
    assert_same(&t1, &sh);
    // 2 controllers x 2 levels x 3 parts, under controller=<name>/level=<i>.
    let f = files_except(&t1, LEASES);
    assert_eq!(f.keys().filter(|k| k.starts_with("trials/")).count(), 12);
    assert!(f.contains_key("trials/controller=opt/level=1/part-00002.parquet"));
    assert!(f.contains_key("digests/controller=opt/level=1/part-00002.parquet.sha256"));
    // Sequence-major rows with their indices.
    let r = rows_of(&t1, 1, 1);
    assert_eq!(r.len(), 6 * 60);
    assert_eq!(r.sequence[60 * 4 + 7], 4);
    assert_eq!(r.trial[60 * 4 + 7], 7);
    // Trial 0 executes q* itself (d_0 = 0), every later trial has moved.
    let q_star = Dataset::open(&t1).unwrap().record().line().q_star;
    assert_eq!(r.q_at(0), q_star.0.to_vec());
    assert_ne!(r.q_at(1), q_star.0);

    // More sequences extend the dataset: the last partial part is redone,
    // and the result is the fresh run of the larger manifest.
    let mut bigger = small_sequence();
    bigger["sequence"]["sequences"] = json!(7);
    let mb = write_manifest(tmp.path(), "b.json", &bigger);
    let grown = tmp.path().join("t1");
    let stdout = run_no_report_ok(&mb, &grown, &[]);
    assert!(stdout.contains("wrote 4 files"), "{stdout}");
    let fresh = tmp.path().join("fresh");
    run_no_report_ok(&mb, &fresh, &[]);
    assert_same(&grown, &fresh);
}

#[test]
fn every_controller_sees_the_same_noise_and_the_law_is_applied() {
    let tmp = TempDir::new().unwrap();
    let mut m = small_sequence();
    m["levels"] = json!([1e-3]);
    m["sequence"]["controllers"] = json!([
        {"name": "walk", "law": "none"},
        {"name": "reset", "law": "gem", "normal_gain": 1.0, "tangent_gain": 1.0}
    ]);
    let mp = write_manifest(tmp.path(), "m.json", &m);
    let out = tmp.path().join("o");
    run_no_report_ok(&mp, &out, &[]);
    let ds = Dataset::open(&out).unwrap();
    let geo = ds.record().line().clone();
    let (walk, reset) = (rows_of(&out, 0, 0), rows_of(&out, 1, 0));
    let scaled = |r: &TrialRows, i: usize| {
        geo.scaled_deviation(&airgem_core::task::TaskVector(
            r.q_at(i).try_into().unwrap(),
        ))
    };
    for s in 0..6 {
        for t in 1..60 {
            let i = s * 60 + t;
            // The random walk's step is w_{t-1}; after the reset controller's
            // correction, up to its linearisation error, d_t = w_{t-1} too.
            let step: Vec<f64> = scaled(&walk, i)
                .iter()
                .zip(scaled(&walk, i - 1))
                .map(|(a, b)| a - b)
                .collect();
            let d = scaled(&reset, i);
            let size = step.iter().map(|x| x * x).sum::<f64>().sqrt();
            let off = step
                .iter()
                .zip(&d)
                .map(|(a, b)| (a - b).powi(2))
                .sum::<f64>()
                .sqrt();
            assert!(off < 1e-2 * size, "sequence {s} trial {t}: {off} vs {size}");
            assert_eq!(walk.correction[i], 0.0);
            assert!(reset.correction[i] > 0.0);
        }
    }
}

#[test]
fn sigkill_then_resume_of_a_sequence_run_is_byte_identical() {
    let tmp = TempDir::new().unwrap();
    let mut m = small_sequence();
    m["levels"] = json!([1e-4]);
    m["sequence"]["sequences"] = json!(60);
    m["sequence"]["trials"] = json!(400);
    m["chunk"] = json!(1);
    let mp = write_manifest(tmp.path(), "m.json", &m);
    let (out, reference) = (tmp.path().join("killed"), tmp.path().join("ref"));
    // Digest files written so far (each part's digest follows the part).
    let count = |o: &Path| {
        fs::read_dir(o.join("digests"))
            .into_iter()
            .flatten()
            .flatten()
            .flat_map(|c| fs::read_dir(c.path()).into_iter().flatten().flatten())
            .flat_map(|l| fs::read_dir(l.path()).into_iter().flatten().flatten())
            .filter(|f| !f.file_name().to_string_lossy().starts_with('.'))
            .count()
    };
    let mut child = Command::new(bin())
        .args([
            "run",
            mp.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--threads",
            "1",
            "--quiet",
            "--no-report",
        ])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    while count(&out) < 3 {
        if let Some(s) = child.try_wait().unwrap() {
            panic!("the run ended ({s}) before 3 parts were written: make it bigger");
        }
        assert!(
            t0.elapsed() < Duration::from_secs(300),
            "no 3 parts after 300 s"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let at_kill = count(&out);
    assert!((3..120).contains(&at_kill), "{at_kill} parts at the kill");
    run_no_report_ok(&mp, &out, &["--threads", "2"]);
    run_no_report_ok(&mp, &reference, &["--threads", "2"]);
    assert_same(&out, &reference);
}

#[test]
fn failed_trials_are_counted_and_get_no_correction() {
    let tmp = TempDir::new().unwrap();
    let mut m = small_sequence();
    // y_p0 ~ q* ± 70 %: some trials put the puck behind the mallet or at
    // y_p0 <= 0 (the shot fails); the run completes regardless.
    m["noise"] =
        json!({"sigma": {"kappa_o": 0.01, "kappa_a": 0.01, "y_p0": 0.7}, "relative": true});
    m["levels"] = json!([1.0]);
    m["sequence"]["controllers"] =
        json!([{"name": "c", "law": "gem", "normal_gain": 0.5, "tangent_gain": 0.5}]);
    let mp = write_manifest(tmp.path(), "m.json", &m);
    let out = tmp.path().join("o");
    run_no_report_ok(&mp, &out, &[]);
    let r = rows_of(&out, 0, 0);
    let failed: Vec<usize> = (0..r.len()).filter(|i| r.status[*i] != "ok").collect();
    assert!(failed.len() > 5, "only {} failed trials", failed.len());
    for &i in &failed {
        assert_eq!(r.goal_error[i], None);
        assert_eq!(r.correction[i], 0.0, "a failed trial gets no correction");
    }
    let s = &summarize_trials(&Dataset::open(&out).unwrap()).unwrap()[0];
    assert_eq!(s.ok + s.failures.iter().sum::<u64>(), 360);
    assert_eq!(s.ok as usize, r.len() - failed.len());
    let pq = fs::read(out.join("summary.md")).unwrap();
    assert!(String::from_utf8(pq)
        .unwrap()
        .contains(&format!("| {} |", s.ok)));
}

/// The summary of a sequence run of `m` in `dir`.
fn summary_of(dir: &Path, m: &Value) -> Vec<TrialSummary> {
    let mp = write_manifest(dir, "m.json", m);
    let out = dir.join("o");
    run_no_report_ok(&mp, &out, &[]);
    summarize_trials(&Dataset::open(&out).unwrap()).unwrap()
}

/// `want` lies within the interval of `s` widened to twice its half-widths
/// (about four standard errors), or `s` has no interval.
fn agrees(s: &Stat, want: Option<f64>) -> bool {
    match (s.estimate, s.ci, want) {
        (Some(e), Some((lo, hi)), Some(w)) => {
            let (a, b) = (e - 2.0 * (e - lo), e + 2.0 * (hi - e));
            a <= w && w <= b
        }
        _ => false,
    }
}

#[test]
fn at_small_noise_the_estimates_follow_the_linear_theory() {
    let tmp = TempDir::new().unwrap();
    let mut m = small_sequence();
    m["levels"] = json!([1e-4]);
    m["sequence"] = json!({
        "trials": 400,
        "sequences": 12,
        "controllers": [
            {"name": "mip", "law": "gem", "normal_gain": 0.5, "tangent_gain": 0.0},
            {"name": "fast", "law": "gem", "normal_gain": 1.5, "tangent_gain": 0.3},
            {"name": "opt", "law": "lq", "alpha": 1.0, "beta": 50.0, "lambda": 5.0}
        ]
    });
    m["chunk"] = json!(4);
    for t in summary_of(tmp.path(), &m) {
        let name = &t.name;
        for (what, s) in [
            ("normal lag-1", &t.normal.lag1),
            ("normal slope", &t.normal.slope),
            ("normal variance", &t.normal.variance),
            ("tangent lag-1", &t.tangent_mean.lag1),
            ("tangent slope", &t.tangent_mean.slope),
            ("std goal error", &t.std_goal_error),
        ] {
            assert!(agrees(s, s.expected), "{name}: {what} {s:?}");
        }
        // The stationary theory: lag-1 1 − γ_P of δ_P, and its slope −γ_P.
        assert!(
            agrees(&t.normal.lag1, Some(1.0 - t.normal_gain)),
            "{name}: {:?}",
            t.normal.lag1
        );
        assert!(
            agrees(&t.normal.slope, Some(-t.normal_gain)),
            "{name}: {:?}",
            t.normal.slope
        );
    }
}

#[test]
fn independent_trials_match_an_iid_sweep_at_the_same_level() {
    let tmp = TempDir::new().unwrap();
    let mut m = small_sequence();
    m["levels"] = json!([1e-3]);
    m["sequence"] = json!({
        "trials": 300,
        "sequences": 8,
        "controllers": [{"name": "reset", "law": "gem", "normal_gain": 1.0, "tangent_gain": 1.0}]
    });
    let t = &summary_of(tmp.path(), &m)[0];
    let mut sweep = small_sequence();
    sweep.as_object_mut().unwrap().remove("sequence");
    sweep.as_object_mut().unwrap().remove("chunk");
    sweep["name"] = json!("sweep");
    sweep["levels"] = json!([1e-3]);
    sweep["shots"] = json!(2400);
    let sd = tmp.path().join("sweep");
    fs::create_dir(&sd).unwrap();
    let mp = write_manifest(&sd, "m.json", &sweep);
    run_no_report_ok(&mp, &sd.join("o"), &[]);
    let ds = Dataset::open(&sd.join("o")).unwrap();
    let shots = airgem_runner::analysis::summarize(&ds).unwrap();
    let iid = shots[0].std_goal_error.unwrap();
    let (lo, hi) = t.std_goal_error.ci.unwrap();
    assert!(
        lo <= iid && iid <= hi,
        "iid std {iid} outside the trials' interval [{lo}, {hi}]"
    );
    let (a, b) = shots[0].std_goal_error_ci.unwrap();
    let e = t.std_goal_error.estimate.unwrap();
    assert!(
        a <= e && e <= b,
        "trials' std {e} outside the sweep's interval [{a}, {b}]"
    );
    // And δ_P is uncorrelated from trial to trial.
    assert!(agrees(&t.normal.lag1, Some(0.0)), "{:?}", t.normal.lag1);
}

#[test]
fn execution_noise_biases_the_estimates_as_predicted() {
    let tmp = TempDir::new().unwrap();
    let mut m = small_sequence();
    m["levels"] = json!([1e-4]);
    m["execution_noise"] =
        json!({"sigma": {"kappa_o": 1, "kappa_a": 1, "y_p0": 1}, "relative": true});
    m["sequence"] = json!({
        "trials": 400,
        "sequences": 12,
        "controllers": [{"name": "c", "law": "gem", "normal_gain": 0.5, "tangent_gain": 0.2}]
    });
    let t = &summary_of(tmp.path(), &m)[0];
    // With σ_η = σ_w and γ = 0.5: ρ = (φ Var x − γσ²)/(Var x + σ²) with
    // Var x = (1 + γ²)σ²/(γ(2 − γ)), i.e. (0.5·5/3 − 0.5)/(5/3 + 1) = 0.125.
    let rho = t.normal.lag1.theory.unwrap();
    assert!((rho - 0.125).abs() < 1e-12, "{rho}");
    assert!(
        agrees(&t.normal.lag1, t.normal.lag1.expected),
        "{:?}",
        t.normal.lag1
    );
    assert!(
        agrees(&t.normal.slope, t.normal.slope.expected),
        "{:?}",
        t.normal.slope
    );
    assert!(
        agrees(&t.tangent_mean.lag1, t.tangent_mean.lag1.expected),
        "{:?}",
        t.tangent_mean.lag1
    );
    // The naive estimate of the gain, −slope, is biased: the true 0.5 lies
    // outside the interval.
    let (lo, hi) = t.normal.slope.ci.unwrap();
    assert!(
        !(lo <= -0.5 && -0.5 <= hi),
        "slope interval [{lo}, {hi}] holds −γ_P"
    );
    // summary.md reports that bias against the true gain.
    let md = fs::read_to_string(tmp.path().join("o/summary.md")).unwrap();
    let gain = -t.normal.slope.estimate.unwrap();
    assert!(
        md.contains("## Gain estimates against the true gains"),
        "{md}"
    );
    // −slope and its bias, each printed to the step of its interval: the
    // printed values are the estimates to within half their last digit.
    let row = md
        .lines()
        .find(|l| l.starts_with("| c | 0 | 0.500000 | "))
        .unwrap_or_else(|| panic!("no gain row in {md}"));
    let cells: Vec<&str> = row.split(" | ").collect();
    let close = |s: &str, want: f64| {
        let last = s.split_once('.').map_or(0, |(_, d)| d.len()) as i32;
        let got: f64 = s.parse().unwrap();
        (got - want).abs() <= 0.5 * 10f64.powi(-last) + 1e-12
    };
    assert!(close(cells[3], gain), "{row}: −slope {gain}");
    let bias = cells[4].split_once(" [").unwrap().0;
    assert!(close(bias, gain - 0.5), "{row}: bias {}", gain - 0.5);
}

#[test]
fn a_damaged_trial_part_is_found_and_redone() {
    let tmp = TempDir::new().unwrap();
    let mp = write_manifest(tmp.path(), "m.json", &small_sequence());
    let out = tmp.path().join("o");
    run_no_report_ok(&mp, &out, &[]);
    let before = files_except(&out, LEASES);
    let p = out.join("trials/controller=mip/level=0/part-00001.parquet");
    let mut b = fs::read(&p).unwrap();
    b[100] ^= 0xff;
    fs::write(&p, b).unwrap();
    let o = airgem(&["verify", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o.stdout));
    assert!(
        text(&o.stdout).contains("controller=mip/level=0/part-00001.parquet"),
        "{}",
        text(&o.stdout)
    );
    // A stray file in the trial tree is found too.
    fs::write(out.join("trials/controller=mip/stray.parquet"), b"x").unwrap();
    let o = airgem(&["verify", out.to_str().unwrap()]);
    assert!(
        text(&o.stdout).contains("stray.parquet"),
        "{}",
        text(&o.stdout)
    );
    fs::remove_file(out.join("trials/controller=mip/stray.parquet")).unwrap();
    let stdout = run_no_report_ok(&mp, &out, &[]);
    assert!(stdout.contains("wrote 1 files"), "{stdout}");
    assert!(
        files_except(&out, LEASES) == before,
        "the redone part differs"
    );
}

/// `small_sequence()` with `edit` applied: the manifest error's field path.
fn error_path(edit: impl FnOnce(&mut Value)) -> String {
    let mut m = small_sequence();
    edit(&mut m);
    match Manifest::parse(&m.to_string()) {
        Ok(_) => "accepted".into(),
        Err(e) => e.path,
    }
}

#[test]
fn every_sequence_rule_names_its_field() {
    let c = |v: Value| move |m: &mut Value| m["sequence"]["controllers"][0] = v;
    type Edit = Box<dyn FnOnce(&mut Value)>;
    let cases: Vec<(Edit, &str)> = vec![
        (Box::new(|m: &mut Value| m["shots"] = json!(10)), "sequence"),
        (
            Box::new(|m: &mut Value| {
                m.as_object_mut().unwrap().remove("sequence");
            }),
            "shots",
        ),
        (
            Box::new(|m: &mut Value| m["sequence"]["trials"] = json!(1)),
            "sequence.trials",
        ),
        (
            Box::new(|m: &mut Value| m["sequence"]["sequences"] = json!(0)),
            "sequence.sequences",
        ),
        (
            Box::new(|m: &mut Value| m["sequence"]["controllers"] = json!([])),
            "sequence.controllers",
        ),
        (
            Box::new(c(
                json!({"name": "a", "law": "gem", "normal_gain": 2.0, "tangent_gain": 0.0}),
            )),
            "sequence.controllers[0].normal_gain",
        ),
        (
            Box::new(c(
                json!({"name": "a", "law": "gem", "normal_gain": 0.5, "tangent_gain": -0.1}),
            )),
            "sequence.controllers[0].tangent_gain",
        ),
        (
            Box::new(c(json!({"name": "a", "law": "gem", "normal_gain": 0.5}))),
            "sequence.controllers[0].tangent_gain",
        ),
        (
            Box::new(c(
                json!({"name": "a", "law": "gem", "normal_gain": 0.5, "tangent_gain": 0.0, "beta": 1.0}),
            )),
            "sequence.controllers[0].beta",
        ),
        (
            Box::new(c(json!({"name": "a", "law": "pid"}))),
            "sequence.controllers[0].law",
        ),
        (
            Box::new(c(json!({"name": "a b", "law": "none"}))),
            "sequence.controllers[0].name",
        ),
        (
            Box::new(c(
                json!({"name": "a", "law": "lq", "alpha": 1.0, "beta": 0.0, "lambda": 0.0}),
            )),
            "sequence.controllers[0].lambda",
        ),
        (
            Box::new(c(
                json!({"name": "a", "law": "lq", "alpha": -1.0, "beta": 1.0, "lambda": 0.0}),
            )),
            "sequence.controllers[0].alpha",
        ),
        (
            Box::new(c(json!({"name": "opt", "law": "none"}))),
            "sequence.controllers[1].name",
        ),
        (Box::new(|m: &mut Value| m["chunk"] = json!(20000)), "chunk"),
        (
            Box::new(|m: &mut Value| m["subset"] = json!(["kappa_o", "kappa_a"])),
            "noise.sigma.y_p0",
        ),
        (
            Box::new(|m: &mut Value| m["linearization"] = json!("sample_mean")),
            "linearization",
        ),
        (
            Box::new(|m: &mut Value| m["execution_noise"] = json!({"sigma": {"c_o": 1e-3}})),
            "execution_noise.sigma.c_o",
        ),
        (
            Box::new(|m: &mut Value| m["execution_noise"] = json!({"sigma": {"kappa_o": -1.0}})),
            "execution_noise.sigma.kappa_o",
        ),
    ];
    for (edit, path) in cases {
        assert_eq!(error_path(edit), path);
    }
    // Execution noise belongs to sequence experiments only.
    let mut shots = small_sequence();
    shots.as_object_mut().unwrap().remove("sequence");
    shots["shots"] = json!(10);
    shots["execution_noise"] = json!({"sigma": {"kappa_o": 1e-3}});
    assert_eq!(
        Manifest::parse(&shots.to_string()).unwrap_err().path,
        "execution_noise"
    );
    // Through the binary: exit 2, the field named, no folder made.
    let tmp = TempDir::new().unwrap();
    let mut bad = small_sequence();
    bad["sequence"]["controllers"][0]["normal_gain"] = json!(2.5);
    let mp = write_manifest(tmp.path(), "m.json", &bad);
    let o = run_no_report(&mp, &tmp.path().join("o"), &[]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        text(&o.stderr).contains("sequence.controllers[0].normal_gain"),
        "{}",
        text(&o.stderr)
    );
    assert!(!tmp.path().join("o").exists());
}

#[test]
fn the_canonical_form_is_a_fixed_point_and_more_sequences_keep_the_identity() {
    let m = Manifest::parse(&small_sequence().to_string()).unwrap();
    let again = Manifest::parse(&m.canonical_text()).unwrap();
    assert_eq!(m, again);
    assert_eq!(m.hash(), again.hash());
    assert_eq!(m.chunk, 2);
    let mut more = small_sequence();
    more["sequence"]["sequences"] = json!(60);
    let more = Manifest::parse(&more.to_string()).unwrap();
    assert_eq!(m.identity_hash(), more.identity_hash());
    assert!(m.extension_to(&more).is_ok());
    assert!(more.extension_to(&m).is_err());
    let mut other = small_sequence();
    other["sequence"]["trials"] = json!(61);
    let other = Manifest::parse(&other.to_string()).unwrap();
    assert_ne!(m.identity_hash(), other.identity_hash());
    // The default chunk: whole sequences worth up to 16000 trials.
    let mut d = small_sequence();
    d.as_object_mut().unwrap().remove("chunk");
    d["sequence"]["trials"] = json!(1000);
    d["sequence"]["sequences"] = json!(40);
    assert_eq!(Manifest::parse(&d.to_string()).unwrap().chunk, 16);
}
