//! Unexpected loads through the whole data path: the manifest section and
//! its errors, the `disturbed` column, the task vectors unchanged by the
//! section, every disturbed row against the core's loaded shot of the same
//! q, the selected fraction, the summary's groups against a recomputation
//! from the rows, and bit identity across threads and resumes.

use airgem_core::goal::TaskConfig;
use airgem_core::task::{LineLoaded, LinePredictive, WithLoad};
use airgem_runner::analysis::summarize;
use airgem_runner::experiment::{Manifest, TaskModel};
use airgem_runner::store::Dataset;
use serde_json::{json, Value};
use tempfile::TempDir;

use crate::common::*;

const MASS: f64 = 0.5;
const FRACTION: f64 = 0.3;

/// An impedance line sweep with a load on 30% of the shots.
fn loaded(shots: u64) -> Value {
    json!({
        "name": "disturbed",
        "solve": {"target": 7.0, "vary": "kappa_a"},
        "noise": {"sigma": {"kappa_o": 1e-3, "kappa_a": 1e-3, "y_p0": 1e-3}},
        "levels": [1.0, 5.0],
        "shots": shots,
        "chunk": 150,
        "seed": 77,
        "disturbance": {"load": {"mass": MASS, "fraction": FRACTION}}
    })
}

fn without(m: &Value) -> Value {
    let mut m = m.clone();
    m.as_object_mut().unwrap().remove("disturbance");
    m
}

#[test]
fn disturbance_manifests_name_the_field() {
    let with = |ptr: &str, v: Value| set_field(loaded(100), ptr, v);
    let cases: Vec<(Value, &str, &str)> = vec![
        (
            with("/disturbance/load/mass", json!(0.0)),
            "disturbance.load.mass",
            "must be in (0, 100] kg",
        ),
        (
            with("/disturbance/load/mass", json!(1e3)),
            "disturbance.load.mass",
            "must be in (0, 100] kg",
        ),
        (
            with("/disturbance/load/fraction", json!(1.5)),
            "disturbance.load.fraction",
            "must be in (0, 1]",
        ),
        (
            with("/disturbance/load/fraction", json!(0.0)),
            "disturbance.load.fraction",
            "must be in (0, 1]",
        ),
        (
            with("/disturbance", json!({})),
            "disturbance",
            "names no disturbance",
        ),
        (
            with("/disturbance/wind", json!(1)),
            "",
            "unknown field `wind`",
        ),
        (
            with("/model", json!("thesis")),
            "disturbance.load",
            "lagrange model only",
        ),
    ];
    for (m, path, what) in cases {
        let e = Manifest::parse(&m.to_string())
            .err()
            .unwrap_or_else(|| panic!("accepted {m}"))
            .to_string();
        assert!(e.contains(path) && e.contains(what), "{m}\n -> {e}");
    }
    let seq = json!({
        "name": "s", "noise": {"sigma": {"kappa_o": 1e-3, "y_p0": 1e-3}}, "levels": [1.0], "seed": 1,
        "sequence": {"trials": 10, "sequences": 2, "controllers": [{"name": "c", "law": "gem", "normal_gain": 0.5, "tangent_gain": 0.0}]},
        "disturbance": {"load": {"mass": 1.0, "fraction": 0.5}}
    });
    let e = Manifest::parse(&seq.to_string())
        .err()
        .map(|e| e.to_string())
        .unwrap_or_default();
    assert!(
        e.contains("disturbance") && e.contains("only a shot experiment"),
        "{e}"
    );
    // The section is in the identity and the canonical form, and round-trips.
    let m = Manifest::parse(&loaded(100).to_string()).unwrap();
    assert_eq!(m.canonical()["disturbance"]["load"]["mass"], json!(MASS));
    let again = Manifest::parse(&m.canonical_text()).unwrap();
    assert_eq!((again.hash(), &again), (m.hash(), &m));
    let plain = Manifest::parse(&without(&loaded(100)).to_string()).unwrap();
    assert_ne!(plain.identity_hash(), m.identity_hash());
    assert_eq!(plain.canonical().get("disturbance"), None);
}

#[test]
fn a_loaded_run_keeps_its_task_vectors_and_every_disturbed_row_is_the_loaded_shot() {
    let tmp = TempDir::new().unwrap();
    let shots = 600;
    let (m, m0) = (loaded(shots), without(&loaded(shots)));
    let (out, out0) = (tmp.path().join("out"), tmp.path().join("out0"));
    run_no_report_ok(
        &write_manifest(tmp.path(), "m.json", &m),
        &out,
        &["--threads", "2"],
    );
    run_no_report_ok(&write_manifest(tmp.path(), "m0.json", &m0), &out0, &[]);
    assert_ok(&airgem(&["verify", s(&out)]), "verify");
    let (rows, rows0) = (level_rows(&out), level_rows(&out0));
    let names = rows[0].schema().names();
    assert_eq!(names[names.len() - 2..], ["disturbed", "status"]);
    assert!(!rows0[0].schema().names().contains(&"disturbed".to_string()));
    let ds = Dataset::open(&out).unwrap();
    let TaskModel::Line(cfg) = ds.record().manifest.task_model() else {
        panic!("the line task")
    };
    let lcfg: TaskConfig<LineLoaded> = cfg.with_task(WithLoad {
        goal: cfg.problem.task,
        load: MASS,
        pulse: None,
    });
    let mut disturbed = 0usize;
    for (r, r0) in rows.iter().zip(&rows0) {
        // The same task vectors, bit for bit, with and without the section.
        assert_eq!(r.q, r0.q);
        let d = r.disturbed.as_ref().unwrap();
        for (i, &di) in d.iter().enumerate() {
            if di == 1 {
                disturbed += 1;
                let q = airgem_core::task::TaskVector(r.q_at(i).try_into().unwrap());
                let shot = LineLoaded::shoot(&q, &lcfg).unwrap();
                assert_eq!(r.goal[0][i].unwrap().to_bits(), shot.y_final.to_bits());
                // The unknown load shortens the shot (by about 1.3 m here).
                assert!(shot.y_final < r0.goal[0][i].unwrap() - 1.0);
            } else {
                assert_eq!(r.goal[0][i], r0.goal[0][i]);
                assert_eq!(r.status[i], r0.status[i]);
            }
        }
    }
    // 1200 shots, fraction 0.3: within 4 binomial SEs (0.0132).
    let f = disturbed as f64 / (2 * shots) as f64;
    assert!((f - FRACTION).abs() < 4.0 * 0.0132, "{f}");
    // The summary's groups are the rows' own statistics.
    let levels = summarize(&ds).unwrap();
    for (l, r) in levels.iter().zip(&rows) {
        assert_eq!(l.groups.len(), 2);
        for (g, want) in l.groups.iter().zip([0u32, 1]) {
            let e: Vec<f64> = (0..r.len())
                .filter(|&i| r.disturbed.as_ref().unwrap()[i] == want)
                .filter_map(|i| r.goal_error[i])
                .collect();
            let n = e.len() as f64;
            let mean = e.iter().sum::<f64>() / n;
            let sd = (e.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
            assert_eq!(g.ok, e.len() as u64);
            assert!((g.mean_goal_error.unwrap() - mean).abs() <= 1e-12 * mean.abs().max(1.0));
            assert!((g.std_goal_error.unwrap() - sd).abs() <= 1e-9 * sd);
        }
        assert_eq!(l.groups[0].ok + l.groups[1].ok, l.ok);
    }
    let md = read_text(&out.join("summary.md"));
    assert!(md.contains("## Undisturbed and disturbed shots"), "{md}");
    let md0 = read_text(&out0.join("summary.md"));
    assert!(!md0.contains("Undisturbed and disturbed"));
    // One thread and an interrupted-then-resumed run give the same bytes.
    let out1 = tmp.path().join("out1");
    let mf = write_manifest(tmp.path(), "m.json", &m);
    run_no_report_ok(&mf, &out1, &["--threads", "1", "--shard", "1/2"]);
    run_no_report_ok(&mf, &out1, &["--threads", "1"]);
    assert_same_dataset(&out, &out1);
}

#[test]
fn a_predictive_run_with_a_load_is_the_cores_loaded_plan_shot() {
    let tmp = TempDir::new().unwrap();
    let m = json!({
        "name": "pred-load",
        "scheme": "predictive",
        "noise": {"sigma": {"theta_o_f": 1e-3, "t_f": 1e-3, "y_p0": 1e-3}, "relative": true},
        "levels": [1.0],
        "shots": 120,
        "chunk": 60,
        "seed": 5,
        "disturbance": {"load": {"mass": 0.3, "fraction": 0.5}}
    });
    let out = tmp.path().join("out");
    run_no_report_ok(&write_manifest(tmp.path(), "m.json", &m), &out, &[]);
    let ds = Dataset::open(&out).unwrap();
    let TaskModel::LinePredictive(cfg) = ds.record().manifest.task_model() else {
        panic!("line-predictive")
    };
    let mut lcfg = cfg;
    lcfg.problem.task.load = 0.3;
    let rows = level_rows(&out);
    let r = &rows[0];
    let d = r.disturbed.as_ref().unwrap();
    assert!(d.contains(&1) && d.contains(&0));
    for (i, &di) in d.iter().enumerate() {
        let q: [f64; 6] = r.q_at(i).try_into().unwrap();
        let c = if di == 1 { &lcfg } else { &cfg };
        let shot = LinePredictive::shoot(&q, c).unwrap();
        assert_eq!(r.goal[0][i].unwrap().to_bits(), shot.shot.y_final.to_bits());
        assert_eq!(r.effort[i].unwrap().to_bits(), shot.effort.to_bits());
    }
    let levels = summarize(&ds).unwrap();
    let g = &levels[0].groups;
    // Feed-forward moments do not know the load: the disturbed shots fall short.
    assert!(g[1].mean_goal_error.unwrap() < g[0].mean_goal_error.unwrap() - 0.1);
    assert!(g[0].mean_effort.is_some() && levels[0].mean_effort_ci.is_some());
}

#[test]
fn a_pulse_on_a_fraction_of_shots_is_the_cores_pulsed_shot_and_independent_of_the_load() {
    use airgem_core::pulse::Pulse;
    let tmp = TempDir::new().unwrap();
    let pulse = Pulse {
        force: [4.0, -1.0],
        onset: 0.05,
        duration: 0.1,
    };
    let mut m = loaded(200);
    m["disturbance"]["pulse"] = json!({"force": pulse.force, "onset": pulse.onset,
                                       "duration": pulse.duration, "fraction": 0.5});
    let out = tmp.path().join("out");
    run_no_report_ok(&write_manifest(tmp.path(), "m.json", &m), &out, &[]);
    let ds = Dataset::open(&out).unwrap();
    let rec = ds.record();
    let spec = rec.manifest.disturbance.unwrap();
    let TaskModel::Line(cfg) = rec.manifest.task_model() else {
        panic!("the line task")
    };
    let rows = level_rows(&out);
    let (mut pulsed, mut both) = (0, 0);
    for (level, r) in rows.iter().enumerate() {
        for i in 0..r.len() {
            let d = spec.of_shot(rec.manifest.seed, level as u64, r.shot[i]);
            assert_eq!(r.disturbed.as_ref().unwrap()[i], u32::from(d.any()));
            let lcfg: TaskConfig<LineLoaded> = cfg.with_task(WithLoad {
                goal: cfg.problem.task,
                load: d.load,
                pulse: d.pulse,
            });
            let q = airgem_core::task::TaskVector(r.q_at(i).try_into().unwrap());
            let want = LineLoaded::shoot(&q, &lcfg);
            assert_eq!(
                r.goal[0][i].map(f64::to_bits),
                want.as_ref().ok().map(|s| s.y_final.to_bits())
            );
            pulsed += usize::from(d.pulse.is_some());
            both += usize::from(d.pulse.is_some() && d.load > 0.0);
        }
    }
    // 400 shots: half pulsed, and the load's 30% selected independently.
    assert!(
        (pulsed as f64 / 400.0 - 0.5).abs() < 4.0 * 0.025,
        "{pulsed}"
    );
    assert!((both as f64 / 400.0 - 0.15).abs() < 4.0 * 0.018, "{both}");
    let e = Manifest::parse(
        &set_field(m.clone(), "/disturbance/pulse/duration", json!(0.0)).to_string(),
    )
    .err()
    .unwrap()
    .to_string();
    assert!(
        e.contains("disturbance.pulse.duration") && e.contains("(0, 10]"),
        "{e}"
    );
}
