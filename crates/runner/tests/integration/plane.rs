//! The plane task through the whole data path: its manifests (field-path
//! errors, names from the task), its Parquet columns, verification, its
//! summary against a recomputation from the raw rows, its covariance
//! against J Σ Jᵀ at small noise, and bit identity across threads, shards,
//! growth, corruption and a killed run.

use airgem_runner::experiment::{Experiment, Manifest, Record};
use airgem_runner::store::Dataset;
use serde_json::{json, Value};
use std::fs;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};
use tempfile::TempDir;

use crate::common::*;

/// A small plane sweep: q* solved for an off-axis target by varying two
/// components, every component perturbed.
fn plane_manifest(shots: u64, levels: Value) -> Value {
    json!({
        "name": "plane-test",
        "goal": "plane",
        "solve": {"vary": ["kappa_a", "theta_o0"]},
        "target": [1.5, 5.0],
        "noise": {
            "sigma": {"kappa_o": 0.01, "c_o": 0.01, "kappa_a": 0.01, "c_a": 0.01,
                      "theta_o0": 0.01, "theta_a0": 0.01, "x_p0": 0.01, "y_p0": 0.01},
            "relative": true
        },
        "levels": levels,
        "shots": shots,
        "seed": 11,
        "chunk": 100
    })
}

fn parse_err(m: &Value) -> String {
    Manifest::parse(&m.to_string())
        .err()
        .unwrap_or_else(|| panic!("accepted: {m}"))
        .to_string()
}

fn plane_with(ptr: &str, v: Value) -> Value {
    set_field(plane_manifest(100, json!([1.0])), ptr, v)
}

#[test]
fn plane_manifests_name_the_field_and_the_tasks_components() {
    let cases: Vec<(Value, &str, &str)> = vec![
        (plane_with("/goal", json!("circle")), "manifest field 'goal'", "unknown goal 'circle'"),
        (plane_with("/target", json!(7.0)), "manifest field 'target'", "[x_T, y_T]"),
        (plane_with("/target", json!([1.0, 2.0, 3.0])), "manifest field 'target'", "[x_T, y_T]"),
        (
            plane_with("/solve", json!({"vary": "kappa_a"})),
            "manifest field 'solve.vary'",
            "2 component(s)",
        ),
        (
            plane_with("/solve", json!({"vary": ["kappa_a", "kA"]})),
            "manifest field 'solve.vary[1]'",
            "listed twice",
        ),
        (
            plane_with("/solve", json!({"vary": ["kappa_a", "z_p0"]})),
            "manifest field 'solve.vary[1]'",
            "x_p0",
        ),
        (plane_with("/plane/mallet_radius", json!(-1.0)), "manifest field 'plane.mallet_radius'", "> 0"),
        (
            plane_with("/plane/rails", json!({"x": [1.0, -1.0], "y_max": 6.0})),
            "manifest field 'plane.rails.x'",
            "below x_max",
        ),
        (
            plane_with("/plane/rails", json!({"x": [-1.0, 1.0], "y_max": 6.0, "restitution": 2.0})),
            "manifest field 'plane.rails.restitution'",
            "[0, 1]",
        ),
        (plane_with("/model", json!("thesis")), "manifest field 'model'", "lagrange model only"),
        (
            plane_with("/noise/sigma", json!({"kappa_o": 0.01})),
            "manifest field 'noise.sigma'",
            "at least 2 components",
        ),
        (
            plane_with("/noise/sigma/w_p0", json!(0.01)),
            "manifest field 'noise.sigma.w_p0'",
            "unknown field",
        ),
        (
            plane_with("/scale", json!([1, 1, 1, 1, 1, 1, 1])),
            "manifest field 'scale'",
            "needs 8 numbers",
        ),
        // The line task has no plane constants and no x_p0, and says so.
        (
            with_field("/plane", json!({"puck_radius": 0.03})),
            "manifest field 'plane'",
            "line task has no plane constants",
        ),
        (
            with_field("/q_star/x_p0", json!(0.1)),
            "manifest field 'q_star.x_p0'",
            "x_p0 is not a component of the line task (its components: kappa_o, c_o, kappa_a, c_a, theta_o0, theta_a0, y_p0)",
        ),
        (
            with_field("/noise/sigma/xP0", json!(0.1)),
            "manifest field 'noise.sigma.x_p0'",
            "not a component of the line task",
        ),
        (
            with_field("/subset", json!(["x_p0"])),
            "manifest field 'subset[0]'",
            "unknown task component 'x_p0'",
        ),
    ];
    for (m, path, what) in cases {
        let e = parse_err(&m);
        assert!(e.starts_with(path) && e.contains(what), "{m}\n -> {e}");
    }
    // The task is part of the experiment's identity and hash: a line and a
    // plane manifest that share every other field are different
    // experiments, and a plane manifest's canonical form is a fixed point.
    let plane = Manifest::parse(&plane_manifest(100, json!([1.0])).to_string()).unwrap();
    assert_eq!(plane.identity()["goal"], json!("plane"));
    assert!(plane.identity()["plane"].is_object());
    let again = Manifest::parse(&plane.canonical_text()).unwrap();
    assert_eq!(again, plane);
    assert_eq!(again.hash(), plane.hash());
    let mut other = plane_manifest(100, json!([1.0]));
    other["plane"] = json!({"contact_friction": 0.1});
    let other = Manifest::parse(&other.to_string()).unwrap();
    assert_ne!(other.identity_hash(), plane.identity_hash());
    // Short names mean the same experiment.
    let short = plane_manifest(100, json!([1.0]))
        .to_string()
        .replace("\"x_p0\"", "\"xP0\"");
    assert_eq!(Manifest::parse(&short).unwrap().hash(), plane.hash());
}

#[test]
fn a_bad_plane_manifest_exits_2_and_creates_nothing() {
    let tmp = TempDir::new().unwrap();
    let m = write_manifest(tmp.path(), "m.json", &plane_with("/target", json!([1.0])));
    let out = tmp.path().join("out");
    let o = run(&m, &out, &[]);
    assert_one_line_error(&o, "manifest field 'target'");
    assert!(!out.exists());
    // An unreachable target is refused before OUT exists, naming `solve`.
    let far = plane_with("/target", json!([40.0, 40.0]));
    let m = write_manifest(tmp.path(), "far.json", &far);
    let o = run(&m, &out, &[]);
    assert_one_line_error(&o, "manifest field 'solve'");
    assert!(!out.exists());
}

#[test]
fn a_plane_run_writes_the_tasks_columns_and_verifies() {
    let tmp = TempDir::new().unwrap();
    let m = write_manifest(
        tmp.path(),
        "m.json",
        &plane_manifest(300, json!([0.1, 1.0])),
    );
    let out = tmp.path().join("out");
    run_no_report_ok(&m, &out, &[]);
    let ds = Dataset::open(&out).unwrap();
    let k = ds.record().gem.tangent_basis.len();
    assert_eq!(k, 6, "8 perturbed components, a 2-D goal");
    let rows = level_rows(&out);
    let names = rows[0].schema().names();
    let mut want: Vec<String> = [
        "noise",
        "shot",
        "kappa_o",
        "c_o",
        "kappa_a",
        "c_a",
        "theta_o0",
        "theta_a0",
        "x_p0",
        "y_p0",
        "x_final",
        "y_final",
        "goal_error_x",
        "goal_error_y",
        "goal_error",
        "n1",
        "n2",
        "normal",
        "tangent",
    ]
    .map(String::from)
    .to_vec();
    want.extend((1..=6).map(|i| format!("t{i}")));
    want.extend(
        [
            "linear_error_x",
            "linear_error_y",
            "strike_time",
            "puck_speed",
            "stick",
            "bounces",
            "status",
        ]
        .map(String::from),
    );
    assert_eq!(names, want);
    // Each row's columns agree with each other: the distance is the norm of
    // the error, the error the rest point minus the target, `normal` the
    // norm of (n1, n2), and |u|² = n1² + n2² + Σ t_j² (an orthonormal
    // basis).
    let rec = ds.record();
    let gem = &rec.gem;
    for r in &rows {
        for i in 0..r.len() {
            assert!(r.is_ok(i), "row {i}: {:?}", r.status[i]);
            let (x, y) = (r.goal[0][i].unwrap(), r.goal[1][i].unwrap());
            let (ex, ey) = (
                r.goal_error_parts[0][i].unwrap(),
                r.goal_error_parts[1][i].unwrap(),
            );
            assert_eq!(ex, x - 1.5);
            assert_eq!(ey, y - 5.0);
            assert!(
                (r.goal_error[i].unwrap() - ex.hypot(ey)).abs() <= 1e-15 * (1.0 + ex.hypot(ey))
            );
            let (n1, n2) = (r.normal_coords[0][i], r.normal_coords[1][i]);
            assert!((r.normal[i] - n1.hypot(n2)).abs() <= 1e-15 * (1.0 + r.normal[i]));
            let u2: f64 = gem
                .subset
                .iter()
                .map(|&c| ((r.q[c][i] - gem.q_star[c]) / gem.scales[c]).powi(2))
                .sum();
            let parts: f64 =
                n1 * n1 + n2 * n2 + r.tangent_coords.iter().map(|t| t[i] * t[i]).sum::<f64>();
            assert!((u2 - parts).abs() <= 1e-12 * u2, "{u2} vs {parts}");
            assert!(r.stick[i].is_some_and(|s| s <= 1) && r.bounces[i] == Some(0));
        }
    }
    let v = airgem(&["verify", s(&out)]);
    assert!(v.status.success(), "{}", text(&v.stderr));
    let st = airgem(&["status", s(&out)]);
    assert!(
        text(&st.stdout).contains("summary: current"),
        "{}",
        text(&st.stdout)
    );
}

#[test]
fn the_plane_summary_equals_a_recomputation_from_its_rows() {
    let tmp = TempDir::new().unwrap();
    let m = write_manifest(
        tmp.path(),
        "m.json",
        &plane_manifest(400, json!([0.01, 1.0])),
    );
    let out = tmp.path().join("out");
    run_no_report_ok(&m, &out, &[]);
    let ds = Dataset::open(&out).unwrap();
    let levels = airgem_runner::analysis::summarize(&ds).unwrap();
    let rows = level_rows(&out);
    let close = |a: f64, b: f64, what: &str| {
        assert!(
            (a - b).abs() <= 1e-10 * b.abs().max(1e-300),
            "{what}: {a} vs {b}"
        );
    };
    for (l, r) in levels.iter().zip(&rows) {
        let g = l.goal.as_ref().unwrap();
        let n = r.len() as f64;
        let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
        let cov = |a: &[f64], b: &[f64]| {
            let (ma, mb) = (mean(a), mean(b));
            a.iter()
                .zip(b)
                .map(|(x, y)| (x - ma) * (y - mb))
                .sum::<f64>()
                / (a.len() as f64 - 1.0)
        };
        let ex: Vec<f64> = r.goal_error_parts[0].iter().map(|v| v.unwrap()).collect();
        let ey: Vec<f64> = r.goal_error_parts[1].iter().map(|v| v.unwrap()).collect();
        let x: Vec<f64> = r.goal[0].iter().map(|v| v.unwrap()).collect();
        let d: Vec<f64> = r.goal_error.iter().map(|v| v.unwrap()).collect();
        close(g.goal[0].mean.unwrap(), mean(&x), "mean x_final");
        close(g.error[1].mean.unwrap(), mean(&ey), "mean goal_error_y");
        close(g.goal[0].std.unwrap(), cov(&x, &x).sqrt(), "std x_final");
        let c = g.cov.unwrap();
        close(c[0], cov(&ex, &ex), "cov_xx");
        close(c[1], cov(&ex, &ey), "cov_xy");
        close(c[2], cov(&ey, &ey), "cov_yy");
        close(l.mean_goal_error.unwrap(), mean(&d), "mean distance");
        close(
            l.std_goal_error.unwrap(),
            cov(&d, &d).sqrt(),
            "std distance",
        );
        // The ellipse from the eigenvalues of the 2 x 2 covariance.
        let (a, b, e) = (c[0], c[1], c[2]);
        let disc = ((a - e) * (a - e) + 4.0 * b * b).sqrt();
        let l1 = 0.5 * (a + e + disc);
        let el = g.ellipse.unwrap();
        close(
            el[0],
            (airgem_runner::analysis::CHI2_2_95 * l1).sqrt(),
            "major axis",
        );
        // V_UCM, V_ORT, ΔV from the rows' n and t columns: the split of the
        // scaled deviation over an orthonormal basis.
        let k = r.tangent_coords.len() + 2;
        let s_ort = cov(&r.normal_coords[0], &r.normal_coords[0])
            + cov(&r.normal_coords[1], &r.normal_coords[1]);
        let s_ucm: f64 = r.tangent_coords.iter().map(|t| cov(t, t)).sum();
        let (vo, vu) = (s_ort / 2.0, s_ucm / (k as f64 - 2.0));
        let vt = (s_ort + s_ucm) / k as f64;
        close(l.v_ort.unwrap(), vo, "V_ORT");
        close(l.v_ucm.unwrap(), vu, "V_UCM");
        close(l.dv.unwrap(), (vu - vo) / vt, "dV");
        assert_eq!(
            l.dvz_baseline.unwrap(),
            0.5 * ((k as f64 - 2.0) / 2.0).ln(),
            "½ ln((k − m)/m)"
        );
        assert_eq!(l.ok as f64, n);
    }
    // summary.parquet carries the same numbers under the task's names.
    let text = fs::read_to_string(out.join("summary.md")).unwrap();
    assert!(text.contains("cov_xy") && text.contains("x_final") && text.contains("ellipse"));
    assert!(!text.contains("y_final only"));
}

#[test]
fn at_small_noise_the_rest_points_covariance_is_j_sigma_j_transpose() {
    let tmp = TempDir::new().unwrap();
    let m = write_manifest(
        tmp.path(),
        "m.json",
        &set_field(
            plane_manifest(2000, json!([1e-5, 1e-4, 1e-3])),
            "/chunk",
            json!(1000),
        ),
    );
    let out = tmp.path().join("out");
    run_no_report_ok(&m, &out, &[]);
    let ds = Dataset::open(&out).unwrap();
    // Each comparison's z-score, from its 95% interval's half-width: 15
    // comparisons (3 levels x 3 covariance entries and 2 axes), so each is
    // held to |z| < 3.4, the Bonferroni bound of a 99% family (a 95%
    // interval of each alone would miss one of them by chance in half the
    // seeds). The noise draws depend on the level's index, not its
    // multiplier, so the same seed gives the same z at any multiplier.
    let mut worst = 0.0f64;
    let z = |p: f64, est: f64, ci: (f64, f64)| (est - p) / ((ci.1 - ci.0) / (2.0 * 1.96));
    for l in airgem_runner::analysis::summarize(&ds).unwrap() {
        let g = l.goal.unwrap();
        let (cov, e, pe) = (
            g.cov.unwrap(),
            g.ellipse.unwrap(),
            g.linear_ellipse.unwrap(),
        );
        for (i, c) in cov.iter().enumerate() {
            let zi = z(g.linear_cov[i], *c, g.cov_ci[i].unwrap());
            worst = worst.max(zi.abs());
            assert!(zi.abs() < 3.4, "level {}: cov[{i}] z = {zi}", l.level);
            // The complete prediction agrees with the linear one to
            // O(ε²) relative at these levels.
            assert!((g.complete_cov[i] - g.linear_cov[i]).abs() <= 1e-3 * g.linear_cov[i].abs());
        }
        for i in 0..2 {
            let zi = z(pe[i], e[i], g.ellipse_ci[i].unwrap());
            worst = worst.max(zi.abs());
            assert!(zi.abs() < 3.4, "level {}: axis {i} z = {zi}", l.level);
        }
        // The orientation is well determined: within 2° of the prediction.
        assert!((e[2] - pe[2]).abs() < 2.0, "angle {} vs {}", e[2], pe[2]);
    }
    println!("largest |z| of Monte Carlo against J Σ Jᵀ: {worst:.2}");
}

#[test]
fn plane_runs_are_byte_identical_across_threads_shards_and_growth() {
    let tmp = TempDir::new().unwrap();
    let full = plane_manifest(300, json!([0.5, 1.0]));
    let m = write_manifest(tmp.path(), "m.json", &full);
    let (t1, t2, sh) = (
        tmp.path().join("t1"),
        tmp.path().join("t2"),
        tmp.path().join("sh"),
    );
    run_no_report_ok(&m, &t1, &["--threads", "1"]);
    run_no_report_ok(&m, &t2, &["--threads", "2"]);
    for k in 0..3 {
        run_no_report_ok(&m, &sh, &["--shard", &format!("{k}/3")]);
    }
    assert!(airgem(&["summarize", s(&sh)]).status.success());
    assert_same_dataset(&t1, &t2);
    assert_same_dataset(&t1, &sh);
    // Growth: fewer shots and one level, then the full manifest.
    let small = set_field(
        set_field(full.clone(), "/shots", json!(150)),
        "/levels",
        json!([0.5]),
    );
    let g = tmp.path().join("grown");
    run_no_report_ok(&write_manifest(tmp.path(), "small.json", &small), &g, &[]);
    run_no_report_ok(&m, &g, &[]);
    assert_same_dataset(&t1, &g);
}

#[test]
fn a_corrupt_plane_part_is_caught_and_redone() {
    let tmp = TempDir::new().unwrap();
    let m = write_manifest(tmp.path(), "m.json", &plane_manifest(200, json!([1.0])));
    let (a, b) = (tmp.path().join("a"), tmp.path().join("b"));
    run_no_report_ok(&m, &a, &[]);
    run_no_report_ok(&m, &b, &[]);
    let part = b.join("shots/level=0/part-00001.parquet");
    let mut bytes = fs::read(&part).unwrap();
    let mid = bytes.len() / 2;
    bytes[mid] ^= 0x40;
    fs::write(&part, bytes).unwrap();
    let v = airgem(&["verify", s(&b)]);
    assert!(!v.status.success(), "verify must fail on a flipped byte");
    let stdout = run_no_report_ok(&m, &b, &[]);
    assert!(says_redone(&stdout, 1), "{stdout}");
    assert_same_dataset(&a, &b);
}

#[test]
fn a_killed_plane_run_resumes_byte_identically() {
    let tmp = TempDir::new().unwrap();
    let m = write_manifest(
        tmp.path(),
        "m.json",
        &set_field(plane_manifest(60000, json!([1.0])), "/chunk", json!(1000)),
    );
    let (out, reference) = (tmp.path().join("killed"), tmp.path().join("reference"));
    let args = |o: &Path| -> Vec<String> {
        run_no_report_args(s(&m), s(o), &["--threads", "1"])
            .iter()
            .map(|x| x.to_string())
            .collect()
    };
    let mut child = Command::new(bin())
        .args(args(&out))
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    while count_parts(&out) < 3 {
        if child.try_wait().unwrap().is_some() {
            panic!("the run ended before 3 part files were seen: make it bigger");
        }
        assert!(t0.elapsed() < Duration::from_secs(120));
        std::thread::sleep(Duration::from_millis(2));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    assert!(count_parts(&out) < 60, "killed before the end");
    run_no_report_ok(&m, &out, &[]);
    run_no_report_ok(&m, &reference, &[]);
    assert_same_dataset(&out, &reference);
}

#[test]
fn the_plane_records_derived_section_is_keyed_by_its_names() {
    let exp = Experiment::prepare(
        Manifest::parse(&plane_manifest(100, json!([1.0])).to_string()).unwrap(),
    )
    .unwrap();
    let rec = Record::of(&exp);
    let again = Record::parse(&rec.to_text()).unwrap();
    assert_eq!(again, rec);
    let v: Value = serde_json::from_str(&rec.to_text()).unwrap();
    let d = &v["derived"];
    assert!(d["q_star"]["x_p0"].is_number());
    assert!(d["jacobian"]["x_final"]["y_p0"].is_number());
    assert_eq!(d["hessians"].as_array().unwrap().len(), 2);
    assert!(d["goal_star"]["y_final"].is_number());
    assert_eq!(d["normal_basis"].as_array().unwrap().len(), 2);
    assert!(d.get("gradient").is_none() && d.get("y_star").is_none());
    assert!(d["predictions"][0]["linear_covariance"]["x_final"]["y_final"].is_number());
    // The solve reached the target.
    let g = d["goal_star"].clone();
    assert!((g["x_final"].as_f64().unwrap() - 1.5).abs() < 1e-9);
    assert!((g["y_final"].as_f64().unwrap() - 5.0).abs() < 1e-9);
    // A record whose Jacobian lacks a component is refused naming it.
    let mut bad = v.clone();
    bad["derived"]["jacobian"]["y_final"]
        .as_object_mut()
        .unwrap()
        .remove("x_p0");
    let e = Record::parse(&bad.to_string()).unwrap_err().to_string();
    assert!(
        e.contains("derived.jacobian.y_final") && e.contains("x_p0"),
        "{e}"
    );
}

#[test]
fn damaged_and_foreign_plane_files_are_caught() {
    let tmp = TempDir::new().unwrap();
    let m = write_manifest(
        tmp.path(),
        "m.json",
        &plane_manifest(400, json!([0.5, 1.0])),
    );
    let other = write_manifest(
        tmp.path(),
        "other.json",
        &set_field(plane_manifest(400, json!([0.5, 1.0])), "/seed", json!(12)),
    );
    let line = write_manifest(
        tmp.path(),
        "line.json",
        &json!({"name": "line", "noise": {"sigma": {"kappa_o": 1e-3, "kappa_a": 1e-3}},
                "levels": [0.5, 1.0], "shots": 400, "seed": 11, "chunk": 100}),
    );
    let (reference, out) = (tmp.path().join("reference"), tmp.path().join("out"));
    let (foreign, line_out) = (tmp.path().join("foreign"), tmp.path().join("line"));
    run_no_report_ok(&m, &reference, &[]);
    run_no_report_ok(&m, &out, &[]);
    run_no_report_ok(&other, &foreign, &[]);
    run_no_report_ok(&line, &line_out, &[]);
    // A truncated part, a part of another plane experiment and a line-task
    // part, each with a valid digest file of its own: none is accepted.
    let truncated = out.join("shots/level=0/part-00001.parquet");
    let bytes = fs::read(&truncated).unwrap();
    fs::write(&truncated, &bytes[..bytes.len() / 2]).unwrap();
    for (src, k) in [(&foreign, 2), (&line_out, 3)] {
        let rel = format!("level=1/part-0000{k}.parquet");
        fs::copy(src.join("shots").join(&rel), out.join("shots").join(&rel)).unwrap();
        fs::copy(
            src.join("digests").join(format!("{rel}.sha256")),
            out.join("digests").join(format!("{rel}.sha256")),
        )
        .unwrap();
    }
    let v = airgem(&["verify", s(&out)]);
    assert!(!v.status.success());
    let said = text(&v.stdout) + &text(&v.stderr);
    for p in [
        "level=0/part-00001",
        "level=1/part-00002",
        "level=1/part-00003",
    ] {
        assert!(said.contains(p), "verify must name {p}: {said}");
    }
    let stdout = run_no_report_ok(&m, &out, &[]);
    assert!(says_redone(&stdout, 3), "{stdout}");
    assert_same_dataset(&out, &reference);
    // A changed byte of summary.parquet, at every 61st byte, is caught by
    // `status` and `verify`.
    let summary = out.join("summary.parquet");
    let good = fs::read(&summary).unwrap();
    for i in (0..good.len()).step_by(61) {
        let mut bad = good.clone();
        bad[i] ^= 0x01;
        fs::write(&summary, &bad).unwrap();
        assert_ne!(
            airgem(&["status", s(&out)]).status.code(),
            Some(0),
            "byte {i}"
        );
        assert!(!airgem(&["verify", s(&out)]).status.success(), "byte {i}");
    }
    fs::write(&summary, &good).unwrap();
    assert_eq!(airgem(&["status", s(&out)]).status.code(), Some(0));
    // A normal-basis entry of manifest.json edited by one ulp, with every
    // digest recomputed, is refused: it is no longer the basis the
    // Jacobian and the scales give.
    let path = out.join("manifest.json");
    let mut rec = Record::parse(&fs::read_to_string(&path).unwrap()).unwrap();
    let b = rec.derived.normal_basis.as_mut().unwrap();
    let v = &mut b[1].0[0].1;
    *v = f64::from_bits(v.to_bits() + 1);
    rec.derived_digest = rec.derived.digest();
    fs::write(&path, rec.to_text()).unwrap();
    let o = airgem(&["verify", s(&out)]);
    assert!(!o.status.success());
    let e = text(&o.stderr);
    assert!(e.contains("manifest.json"), "{e}");
}
