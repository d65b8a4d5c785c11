//! The predictive and hybrid schemes through the whole data path: their
//! manifests (the scheme's components by name, field-path errors, the
//! scheme in the identity only when it is not impedance), their Parquet
//! rows (the plan components, `effort` and `peak_moment`), each row against
//! the core's one-shot result, the summary against a recomputation from the
//! rows and against the linear prediction from the exact Jacobian through
//! the plan, a solve for a plane target, bit identity across threads and
//! shards, and the report they do not have yet.

use airgem_core::task::{LineHybrid, LinePredictive, PlaneHybrid, Task};
use airgem_runner::analysis::summarize;
use airgem_runner::experiment::{Manifest, TaskModel};
use airgem_runner::store::Dataset;
use serde_json::{json, Value};
use tempfile::TempDir;

use crate::common::*;

/// A predictive line sweep: the plan's end and the puck perturbed.
fn predictive(shots: u64) -> Value {
    json!({
        "name": "scheme-predictive",
        "scheme": "predictive",
        "noise": {"sigma": {"theta_o_f": 1e-3, "omega_o_f": 1e-3, "t_f": 1e-3, "y_p0": 1e-3},
                  "relative": true},
        "levels": [1.0, 3.0],
        "shots": shots,
        "chunk": 100,
        "seed": 24
    })
}

/// A hybrid plane sweep solved for an off-axis target by varying the plan.
fn hybrid_plane(shots: u64) -> Value {
    json!({
        "name": "scheme-hybrid-plane",
        "scheme": "hybrid",
        "goal": "plane",
        "target": [1.5, 5.0],
        "solve": {"vary": ["omega_o_f", "theta_a_f"]},
        "noise": {"sigma": {"theta_o_f": 1e-3, "omega_o_f": 1e-3, "t_f": 1e-3, "kappa_o": 1e-2,
                            "c_a": 1e-2, "x_p0": 1e-3, "y_p0": 1e-3},
                  "relative": true},
        "levels": [1.0],
        "shots": shots,
        "chunk": 100,
        "seed": 25
    })
}

fn parse_err(m: &Value) -> String {
    Manifest::parse(&m.to_string())
        .err()
        .unwrap_or_else(|| panic!("accepted: {m}"))
        .to_string()
}

#[test]
fn scheme_manifests_name_the_field_and_the_schemes_components() {
    let with = |ptr: &str, v: Value| set_field(predictive(100), ptr, v);
    let cases: Vec<(Value, &str, &str)> = vec![
        (with("/scheme", json!("feedforward")), "manifest field 'scheme'", "unknown scheme 'feedforward' (expected 'impedance', 'predictive' or 'hybrid')"),
        (with("/model", json!("thesis")), "manifest field 'model'", "the predictive scheme runs the lagrange model only"),
        (
            with("/noise/sigma/kappa_o", json!(1e-3)),
            "manifest field 'noise.sigma.kappa_o'",
            "kappa_o is not a component of the line-predictive task (its components: theta_o_f, theta_a_f, omega_o_f, omega_a_f, t_f, y_p0)",
        ),
        (
            with("/q_star/theta_o0", json!(0.1)),
            "manifest field 'q_star.theta_o0'",
            "not a component of the line-predictive task",
        ),
        (
            with("/solve", json!({"vary": "kappa_a"})),
            "manifest field 'solve.vary'",
            "unknown task component 'kappa_a'",
        ),
        // The impedance task has no plan components, and says so.
        (
            with_field("/noise/sigma/t_f", json!(1e-3)),
            "manifest field 'noise.sigma.t_f'",
            "t_f is not a component of the line task",
        ),
    ];
    for (m, path, what) in cases {
        let e = parse_err(&m);
        assert!(e.starts_with(path) && e.contains(what), "{m}\n -> {e}");
    }
    // Short names mean the same components.
    let short = predictive(100)
        .to_string()
        .replace("\"theta_o_f\"", "\"thOf\"")
        .replace("\"t_f\"", "\"tf\"");
    let m = Manifest::parse(&predictive(100).to_string()).unwrap();
    assert_eq!(Manifest::parse(&short).unwrap().hash(), m.hash());
    // The scheme is part of the identity, and written only when it is not
    // impedance: an explicit "impedance" is the manifest without it.
    assert_eq!(m.identity()["scheme"], json!("predictive"));
    let again = Manifest::parse(&m.canonical_text()).unwrap();
    assert_eq!((again.hash(), &again), (m.hash(), &m));
    let plain = Manifest::parse(&minimal_manifest().to_string()).unwrap();
    let explicit =
        Manifest::parse(&set_field(minimal_manifest(), "/scheme", json!("impedance")).to_string())
            .unwrap();
    assert_eq!(plain.identity()["scheme"], Value::Null);
    assert_eq!(explicit.canonical_text(), plain.canonical_text());
    let hybrid =
        Manifest::parse(&set_field(predictive(100), "/scheme", json!("hybrid")).to_string())
            .unwrap();
    assert_ne!(hybrid.identity_hash(), m.identity_hash());
}

#[test]
fn a_bad_scheme_manifest_exits_2_and_creates_nothing() {
    let tmp = TempDir::new().unwrap();
    let out = tmp.path().join("out");
    for (i, bad) in [
        set_field(predictive(100), "/scheme", json!("feedforward")),
        set_field(predictive(100), "/noise/sigma/kappa_o", json!(1e-3)),
        // A plan the arm cannot follow to any strike: t_f <= 0.
        set_field(predictive(100), "/q_star", json!({"t_f": -0.1})),
    ]
    .iter()
    .enumerate()
    {
        let m = write_manifest(tmp.path(), &format!("m{i}.json"), bad);
        let o = run(&m, &out, &[]);
        assert_eq!(o.status.code(), Some(2), "{}", text(&o.stderr));
        assert_one_line_error(&o, "manifest field");
        assert!(!out.exists(), "case {i} created OUT");
    }
}

#[test]
fn a_predictive_run_writes_its_columns_and_every_row_is_the_one_shot_result() {
    let tmp = TempDir::new().unwrap();
    let m = write_manifest(tmp.path(), "m.json", &predictive(400));
    let out = tmp.path().join("out");
    let stdout = run_ok(&m, &out, &["--threads", "2"]);
    assert!(
        stdout.contains("report: not drawn: the line-predictive task has no report"),
        "{stdout}"
    );
    let o = airgem(&["report", s(&out)]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o.stderr));
    assert_ok(&airgem(&["verify", s(&out)]), "verify");
    let rows = level_rows(&out);
    let names = rows[0].schema().names();
    let want = [
        "noise",
        "shot",
        "theta_o_f",
        "theta_a_f",
        "omega_o_f",
        "omega_a_f",
        "t_f",
        "y_p0",
        "y_final",
        "goal_error",
        "normal",
        "tangent",
        "t1",
        "t2",
        "t3",
        "linear_error",
        "strike_time",
        "puck_speed",
        "effort",
        "peak_moment",
        "status",
    ];
    assert_eq!(names, want.map(String::from).to_vec());
    let ds = Dataset::open(&out).unwrap();
    let rec = ds.record();
    let TaskModel::LinePredictive(cfg) = rec.manifest.task_model() else {
        panic!("a line-predictive task")
    };
    let mut ok = 0;
    for r in &rows {
        for i in 0..r.len() {
            let q: [f64; 6] = r.q_at(i).try_into().unwrap();
            match LinePredictive::shoot(&q, &cfg) {
                Ok(shot) => {
                    ok += 1;
                    assert!(r.is_ok(i));
                    assert_eq!(r.goal[0][i].unwrap().to_bits(), shot.shot.y_final.to_bits());
                    assert_eq!(r.effort[i].unwrap().to_bits(), shot.effort.to_bits());
                    assert_eq!(
                        r.peak_moment[i].unwrap().to_bits(),
                        shot.peak_moment.to_bits()
                    );
                    assert_eq!(
                        r.strike_time[i].unwrap().to_bits(),
                        shot.shot.strike_time.to_bits()
                    );
                    assert!(shot.effort > 0.0 && shot.peak_moment > 0.0);
                }
                Err(e) => {
                    assert_eq!(r.status[i], e.status());
                    assert_eq!((r.effort[i], r.peak_moment[i]), (None, None));
                }
            }
        }
    }
    assert_eq!(ok, 800, "the small plan noise leaves every shot ok");
    // The summary is the rows' statistics, and at this noise the Monte
    // Carlo std is the linear prediction from the exact Jacobian through
    // the plan and its inverse dynamics, within its interval.
    let sum = summarize(&ds).unwrap();
    for (level, (l, r)) in sum.iter().zip(&rows).enumerate() {
        let e: Vec<f64> = r.goal_error.iter().map(|v| v.unwrap()).collect();
        let n = e.len() as f64;
        let mean = e.iter().sum::<f64>() / n;
        let sd = (e.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
        let (m, s_) = (l.mean_goal_error.unwrap(), l.std_goal_error.unwrap());
        assert!(
            (m - mean).abs() <= 1e-12 * mean.abs(),
            "level {level}: mean {m} vs {mean}"
        );
        assert!(
            (s_ - sd).abs() <= 1e-10 * sd,
            "level {level}: std {s_} vs {sd}"
        );
        let (lo, hi) = l.mc_over_linear_ci.unwrap();
        assert!(
            lo <= 1.0 && 1.0 <= hi,
            "level {level}: MC/linear interval [{lo}, {hi}]"
        );
        assert!(l.linear_std > 0.0);
    }
}

#[test]
fn a_predictive_dataset_is_identical_across_threads_and_shards() {
    let tmp = TempDir::new().unwrap();
    let m = write_manifest(tmp.path(), "m.json", &predictive(300));
    let one = tmp.path().join("one");
    let two = tmp.path().join("two");
    let sharded = tmp.path().join("sharded");
    run_no_report_ok(&m, &one, &["--threads", "1"]);
    run_no_report_ok(&m, &two, &["--threads", "2"]);
    assert_same_dataset(&one, &two);
    for k in 0..3 {
        let spec = format!("{k}/3");
        run_no_report_ok(&m, &sharded, &["--shard", &spec, "--threads", "1"]);
    }
    assert_ok(&airgem(&["summarize", s(&sharded)]), "summarize");
    assert_same_dataset_files(&one, &sharded);
}

#[test]
fn a_hybrid_plane_run_is_solved_for_its_target_and_its_rows_are_the_one_shot_results() {
    let tmp = TempDir::new().unwrap();
    let m = write_manifest(tmp.path(), "m.json", &hybrid_plane(300));
    let out = tmp.path().join("out");
    run_no_report_ok(&m, &out, &[]);
    let ds = Dataset::open(&out).unwrap();
    let rec = ds.record();
    let goal_star = rec.derived.goal_star.as_ref().unwrap().values();
    assert!(
        (goal_star[0] - 1.5).hypot(goal_star[1] - 5.0) < 1e-6,
        "f(q*) = {goal_star:?}"
    );
    let TaskModel::PlaneHybrid(cfg) = rec.manifest.task_model() else {
        panic!("a plane-hybrid task")
    };
    let rows = level_rows(&out);
    let r = &rows[0];
    let names = r.schema().names();
    for c in [
        "theta_o_f",
        "t_f",
        "kappa_o",
        "c_a",
        "x_p0",
        "x_final",
        "n1",
        "n2",
        "stick",
        "effort",
        "peak_moment",
    ] {
        assert!(names.iter().any(|n| n == c), "{c} in {names:?}");
    }
    let mut ok = 0;
    for i in 0..r.len() {
        let q: [f64; 11] = r.q_at(i).try_into().unwrap();
        if let Ok(shot) = PlaneHybrid::shoot(&q, &cfg) {
            ok += 1;
            assert_eq!(r.goal[0][i].unwrap().to_bits(), shot.shot.rest[0].to_bits());
            assert_eq!(r.goal[1][i].unwrap().to_bits(), shot.shot.rest[1].to_bits());
            assert_eq!(r.effort[i].unwrap().to_bits(), shot.effort.to_bits());
        }
    }
    assert!(ok > 250, "{ok} of 300 ok");
    // The summary's covariance of the goal error is the rows'.
    let sum = summarize(&ds).unwrap();
    let g = sum[0].goal.as_ref().unwrap();
    let pts: Vec<(f64, f64)> = (0..r.len())
        .filter(|&i| r.is_ok(i))
        .map(|i| (r.goal[0][i].unwrap(), r.goal[1][i].unwrap()))
        .collect();
    let n = pts.len() as f64;
    let (mx, my) = (
        pts.iter().map(|p| p.0).sum::<f64>() / n,
        pts.iter().map(|p| p.1).sum::<f64>() / n,
    );
    let cxy = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum::<f64>() / (n - 1.0);
    let got = g.cov.unwrap()[1];
    assert!(
        (got - cxy).abs() <= 1e-9 * cxy.abs().max(1e-12),
        "cov_xy {got} vs {cxy}"
    );
}

#[test]
fn a_hybrid_line_tasks_jacobian_through_the_plan_predicts_its_monte_carlo_spread() {
    // Every hybrid component perturbed: the plan, the gains about it and
    // the puck; the summary's MC/linear ratio (exact Jacobian by dual
    // numbers through the plan, the inverse dynamics and the feedback)
    // covers 1, and the core's one-shot results are the rows.
    let tmp = TempDir::new().unwrap();
    let man = json!({
        "name": "scheme-hybrid-line",
        "scheme": "hybrid",
        "noise": {"sigma": {"theta_o_f": 1e-3, "theta_a_f": 1e-3, "omega_o_f": 1e-3, "omega_a_f": 1e-3,
                            "t_f": 1e-3, "kappa_o": 1e-3, "c_o": 1e-3, "kappa_a": 1e-3, "c_a": 1e-3,
                            "y_p0": 1e-3},
                  "relative": true},
        "levels": [1.0],
        "shots": 1000,
        "chunk": 250,
        "seed": 26
    });
    let m = write_manifest(tmp.path(), "m.json", &man);
    let out = tmp.path().join("out");
    run_no_report_ok(&m, &out, &[]);
    let ds = Dataset::open(&out).unwrap();
    let TaskModel::LineHybrid(cfg) = ds.record().manifest.task_model() else {
        panic!("a line-hybrid task")
    };
    let sum = summarize(&ds).unwrap();
    assert_eq!(sum[0].ok, 1000);
    let (lo, hi) = sum[0].mc_over_linear_ci.unwrap();
    assert!(lo <= 1.0 && 1.0 <= hi, "MC/linear interval [{lo}, {hi}]");
    let r = &level_rows(&out)[0];
    for i in (0..r.len()).step_by(97) {
        let q: [f64; 10] = r.q_at(i).try_into().unwrap();
        let shot = LineHybrid::shoot(&q, &cfg).unwrap();
        assert_eq!(r.goal[0][i].unwrap().to_bits(), shot.shot.y_final.to_bits());
    }
}

// ------------------------------------------------------- the one-shot commands

/// `airgem shot --scheme predictive --json` is the core's one-shot result:
/// the goal, the strike, the effort and peak moment bit for bit; the torque
/// series starts at rest (zero moments at t = 0, where the plan's
/// acceleration vanishes), ends at the strike, and its trapezoid integral of
/// M_O² + M_A² is the effort to the accuracy of a 1 ms sampling.
#[test]
fn shot_with_a_scheme_is_the_cores_shot_with_its_effort_and_torque_series() {
    use airgem_core::task::driven::driven_config;
    use airgem_core::task::{Driven, Line};
    let v = json(&airgem(&["shot", "--scheme", "predictive", "--json"]));
    let q: [f64; 6] = LinePredictive::default_q().try_into().unwrap();
    let cfg = airgem_core::goal::TaskConfig::<LinePredictive>::default();
    let shot = LinePredictive::shoot(&q, &cfg).unwrap();
    let bits = |k: &str| {
        v[k].as_f64()
            .unwrap_or_else(|| panic!("{k}: {v}"))
            .to_bits()
    };
    assert_eq!(v["task"], "line-predictive");
    assert_eq!(bits("y_final"), shot.shot.y_final.to_bits());
    assert_eq!(bits("strike_time"), shot.shot.strike_time.to_bits());
    assert_eq!(bits("effort"), shot.effort.to_bits());
    assert_eq!(bits("peak_moment"), shot.peak_moment.to_bits());
    let col = |k: &str| -> Vec<f64> {
        v["torque"][k]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect()
    };
    let (t, mo, ma) = (col("t"), col("m_o"), col("m_a"));
    assert!(t.len() > 100 && mo.len() == t.len() && ma.len() == t.len());
    assert_eq!((t[0], mo[0].abs(), ma[0].abs()), (0.0, 0.0, 0.0));
    assert!((t[t.len() - 1] - shot.shot.strike_time).abs() < 1e-12);
    let trapezoid: f64 = (1..t.len())
        .map(|i| {
            let f = |j: usize| mo[j] * mo[j] + ma[j] * ma[j];
            0.5 * (f(i) + f(i - 1)) * (t[i] - t[i - 1])
        })
        .sum();
    assert!(
        (trapezoid - shot.effort).abs() < 1e-3 * shot.effort,
        "trapezoid {trapezoid} vs effort {}",
        shot.effort
    );
    // The peak over the integrator's step ends and quadrature nodes, and
    // over the 1 ms samples: the same maximum to 1e-4 (neither samples
    // the continuous maximum exactly).
    let peak = mo.iter().chain(&ma).fold(0.0f64, |a, x| a.max(x.abs()));
    assert!(
        (peak - shot.peak_moment).abs() < 1e-4 * shot.peak_moment,
        "series peak {peak} vs peak_moment {}",
        shot.peak_moment
    );
    // A hidden load at the mallet: the core's shot with the same load.
    let v = json(&airgem(&[
        "shot", "--scheme", "hybrid", "--load", "0.5", "--json",
    ]));
    let q: [f64; 10] = LineHybrid::default_q().try_into().unwrap();
    let hybrid = Driven::<Line, airgem_core::scheme::Hybrid> {
        load: 0.5,
        ..Default::default()
    };
    let cfg = driven_config(&airgem_core::goal::ShotConfig::default(), hybrid);
    let loaded = LineHybrid::shoot(&q, &cfg).unwrap();
    let unloaded = LineHybrid::shoot(&q, &Default::default()).unwrap();
    assert_eq!(v["load"], 0.5);
    assert_eq!(
        v["y_final"].as_f64().unwrap().to_bits(),
        loaded.shot.y_final.to_bits()
    );
    assert!((loaded.shot.y_final - unloaded.shot.y_final).abs() > 1e-3);
}

/// `airgem eval --scheme hybrid --goal plane` gives each row's goal as
/// `shot` does, and with `--jacobian` the exact Jacobian of the run's task,
/// one column per goal component and scheme component.
#[test]
fn eval_with_a_scheme_is_shot_row_by_row_with_the_tasks_jacobian() {
    let d = TempDir::new().unwrap();
    let spec = airgem_core::task::TaskKind::Plane.spec_for(airgem_core::scheme::Scheme::Hybrid);
    let q0 = PlaneHybrid::default_q();
    let names: Vec<&str> = spec.components.iter().map(|c| c.name).collect();
    let mut csv = names.join(",") + "\n";
    for k in 0..3 {
        let row: Vec<String> = q0
            .iter()
            .enumerate()
            .map(|(i, x)| format!("{}", x * (1.0 + 1e-3 * (k as f64) * ((i % 3) as f64 - 1.0))))
            .collect();
        csv += &(row.join(",") + "\n");
    }
    let input = d.path().join("in.csv");
    std::fs::write(&input, &csv).unwrap();
    let out = assert_ok(
        &airgem(&[
            "eval",
            "--in",
            s(&input),
            "--scheme",
            "hybrid",
            "--goal",
            "plane",
            "--jacobian",
        ]),
        "eval",
    );
    let mut lines = out.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert!(header.contains(&"d_x_final__d_theta_o_f") && header.contains(&"d_y_final__d_t_f"));
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let cfg = airgem_core::goal::TaskConfig::<PlaneHybrid>::default();
    for (line, row) in lines.zip(csv.lines().skip(1)) {
        let cells: Vec<&str> = line.split(',').collect();
        let q: Vec<f64> = row.split(',').map(|x| x.parse().unwrap()).collect();
        let qa: [f64; 11] = q.clone().try_into().unwrap();
        let shot = PlaneHybrid::shoot(&qa, &cfg).unwrap();
        assert_eq!(cells[col("status")], "ok");
        let x: f64 = cells[col("x_final")].parse().unwrap();
        assert_eq!(x.to_bits(), shot.shot.rest[0].to_bits());
        let j = airgem_core::gem::jacobian::<PlaneHybrid, 11, 2>(&qa, &cfg).unwrap();
        let dj: f64 = cells[col("d_y_final__d_t_f")].parse().unwrap();
        assert_eq!(dj.to_bits(), j.jacobian[1][4].to_bits());
    }
}

#[test]
fn the_one_shot_commands_without_a_scheme_say_so() {
    for (args, what) in [
        (
            vec!["gem", "--scheme", "predictive"],
            "`airgem gem` runs the impedance scheme only",
        ),
        (
            vec!["solve", "--scheme", "hybrid", "--vary", "t_f"],
            "`airgem solve` runs the impedance scheme only",
        ),
        (
            vec!["trajectory", "--scheme", "predictive"],
            "`airgem trajectory` runs the impedance scheme only",
        ),
        (
            vec!["eval", "--load", "0.2", "--in", "-"],
            "--load on the impedance arm is taken by shot only",
        ),
        (vec!["shot", "--load", "-0.2"], "must be finite and >= 0 kg"),
        (
            vec!["shot", "--scheme", "predictive", "--q", "1,2,3"],
            "expected 6 comma-separated numbers (thOf,thAf,wOf,wAf,tf,yP0)",
        ),
        (
            vec!["shot", "--scheme", "predictive", "--model", "thesis"],
            "lagrange model only",
        ),
        (
            vec!["shot", "--scheme", "predictive", "--from", "."],
            "--from reads a results folder",
        ),
    ] {
        let o = airgem(&args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", text(&o.stderr));
        assert!(
            text(&o.stderr).contains(what),
            "{args:?}: {}",
            text(&o.stderr)
        );
    }
}
