//! Sequence experiments of the plane task (a goal of m = 2 components):
//! the controllers act in the two-dimensional normal space, each normal
//! coordinate follows its own linear AR(1) theory, the datasets are
//! byte-identical across threads and verify, the shipped
//! `experiments/inter-trial-plane.json` runs to its summary and its report,
//! the report speaks of the plane's quantities with the summary's numbers,
//! and the line task's sequence outputs keep the previous engine's bytes.
//!
//! Every prediction a test compares with is recomputed here from
//! `manifest.json` (the Jacobian, scales, noise covariance and normal basis
//! it records), not taken from the summary.

use crate::common::*;
use airgem_runner::analysis::{summarize_trials, Stat, TrialSummary};
use airgem_runner::report::{report_state, ReportState, TRIAL_FIGURES};
use airgem_runner::store::{Dataset, TrialRows};
use parquet::file::reader::{FileReader, SerializedFileReader};
use serde_json::{json, Value};
use sha2::{Digest, Sha256};
use std::fs;
use std::path::Path;
use tempfile::TempDir;

/// A copy of the shipped plane manifest with `sequences` of `trials` under
/// `controllers`, in parts of `chunk` sequences.
fn plane(controllers: Value, sequences: u64, trials: u64, chunk: u64) -> Value {
    let mut m = shipped_json("inter-trial-plane.json");
    m["name"] = json!("plane-seq");
    m["sequence"] = json!({"trials": trials, "sequences": sequences, "controllers": controllers});
    m["chunk"] = json!(chunk);
    m
}

/// `manifest.json` of `out`.
fn record(out: &Path) -> Value {
    serde_json::from_str(&fs::read_to_string(out.join("manifest.json")).unwrap()).unwrap()
}

/// The numbers of a name-keyed object, in the order of `names`.
fn keyed(v: &Value, names: &[String]) -> Vec<f64> {
    names.iter().map(|n| v[n].as_f64().unwrap()).collect()
}

/// The plane task's components, in task order (the trial rows' q columns).
const PLANE_COMPONENTS: [&str; 8] = [
    "kappa_o", "c_o", "kappa_a", "c_a", "theta_o0", "theta_a0", "x_p0", "y_p0",
];

/// What the tests recompute from `manifest.json`: the subset, the scaled
/// Jacobian J_s (2 x k), the normal basis v_i, the sensitivities σ_i, the
/// scaled noise covariance at multiplier 1 over the subset, q* and the
/// scales.
struct Geometry {
    subset: Vec<String>,
    js: Vec<Vec<f64>>,
    normal_basis: Vec<Vec<f64>>,
    sensitivities: Vec<f64>,
    cov: Vec<Vec<f64>>,
    q_star: Vec<f64>,
    scales: Vec<f64>,
    components: Vec<String>,
}

impl Geometry {
    fn of(out: &Path) -> Geometry {
        let d = &record(out)["derived"];
        let subset: Vec<String> = d["subset"]
            .as_array()
            .unwrap()
            .iter()
            .map(|s| s.as_str().unwrap().to_string())
            .collect();
        let components: Vec<String> = PLANE_COMPONENTS.iter().map(|c| c.to_string()).collect();
        let scales_by = keyed(&d["scales"], &subset);
        let js = ["x_final", "y_final"]
            .iter()
            .map(|g| {
                keyed(&d["jacobian"][g], &subset)
                    .iter()
                    .zip(&scales_by)
                    .map(|(j, s)| j * s)
                    .collect()
            })
            .collect();
        let cov = subset
            .iter()
            .zip(&scales_by)
            .map(|(a, sa)| {
                subset
                    .iter()
                    .zip(&scales_by)
                    .map(|(b, sb)| d["covariance"][a][b].as_f64().unwrap() / (sa * sb))
                    .collect()
            })
            .collect();
        Geometry {
            normal_basis: d["normal_basis"]
                .as_array()
                .unwrap()
                .iter()
                .map(|v| keyed(v, &subset))
                .collect(),
            sensitivities: d["sensitivities"]
                .as_array()
                .unwrap()
                .iter()
                .map(|v| v.as_f64().unwrap())
                .collect(),
            q_star: keyed(&d["q_star"], &components),
            scales: keyed(&d["scales"], &components),
            js,
            cov,
            subset,
            components,
        }
    }

    /// The scaled deviation over the subset of row `i` of `r`.
    fn scaled(&self, r: &TrialRows, i: usize) -> Vec<f64> {
        self.subset
            .iter()
            .map(|c| {
                let j = self.components.iter().position(|n| n == c).unwrap();
                (r.q[j][i] - self.q_star[j]) / self.scales[j]
            })
            .collect()
    }

    /// J_s⁺ e = J_sᵀ (J_s J_sᵀ)⁻¹ e.
    fn pseudo_inverse(&self, e: [f64; 2]) -> Vec<f64> {
        let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
        let (a, b, c) = (
            dot(&self.js[0], &self.js[0]),
            dot(&self.js[0], &self.js[1]),
            dot(&self.js[1], &self.js[1]),
        );
        let det = a * c - b * b;
        let y = [(c * e[0] - b * e[1]) / det, (a * e[1] - b * e[0]) / det];
        (0..self.subset.len())
            .map(|j| self.js[0][j] * y[0] + self.js[1][j] * y[1])
            .collect()
    }

    /// vᵀ Σ_s v at noise multiplier `mult`.
    fn variance_along(&self, v: &[f64], mult: f64) -> f64 {
        let sv: Vec<f64> = self
            .cov
            .iter()
            .map(|row| row.iter().zip(v).map(|(a, b)| a * b).sum())
            .collect();
        v.iter().zip(&sv).map(|(a, b)| a * b).sum::<f64>() * mult * mult
    }
}

/// The rows of partition (`controller`, `level`) of `out`, in part order.
fn rows_of(out: &Path, controller: usize, level: usize) -> TrialRows {
    let ds = Dataset::open(out).unwrap();
    let spec = ds.record().manifest.task.spec();
    let mut all: Option<TrialRows> = None;
    for c in ds.plan().partition_chunks(controller, level) {
        let r: TrialRows = ds.read_part_as(&c).unwrap();
        match &mut all {
            None => {
                let mut a = TrialRows::with_capacity(spec, 0, r.tangent_coords.len());
                a.append(r);
                all = Some(a);
            }
            Some(a) => a.append(r),
        }
    }
    all.unwrap()
}

/// Does the 95% interval of `s` hold `want`?
fn inside(s: &Stat, want: Option<f64>) -> bool {
    match (s.ci, want) {
        (Some((lo, hi)), Some(w)) => lo <= w && w <= hi,
        _ => false,
    }
}

/// `want` lies within the interval of `s` widened to twice its half-widths
/// (about four standard errors), as in `sequence.rs`.
fn agrees(s: &Stat, want: Option<f64>) -> bool {
    match (s.estimate, s.ci, want) {
        (Some(e), Some((lo, hi)), Some(w)) => {
            let (a, b) = (e - 2.0 * (e - lo), e + 2.0 * (hi - e));
            a <= w && w <= b
        }
        _ => false,
    }
}

/// Run `m` in `dir` (no report) and summarize it.
fn summary_of(dir: &Path, m: &Value) -> (std::path::PathBuf, Vec<TrialSummary>) {
    let mp = write_manifest(dir, "m.json", m);
    let out = dir.join("o");
    run_no_report_ok(&mp, &out, &[]);
    let s = summarize_trials(&Dataset::open(&out).unwrap()).unwrap();
    (out, s)
}

#[test]
fn a_gem_controlled_plane_sequence_matches_its_linear_theory_per_normal_direction() {
    let tmp = TempDir::new().unwrap();
    let m = plane(
        json!([
            {"name": "gem", "law": "gem", "normal_gain": 0.5, "tangent_gain": 0.2},
            {"name": "opt", "law": "lq", "alpha": 0.01, "beta": 1.0, "lambda": 0.1}
        ]),
        16,
        300,
        4,
    );
    let (out, rows) = summary_of(tmp.path(), &m);
    let geo = Geometry::of(&out);
    let mult = 1e-4;
    let gem = &rows[0];
    assert_eq!((gem.name.as_str(), gem.normals.len()), ("gem", 2));
    for (i, (n, v)) in gem.normals.iter().zip(&geo.normal_basis).enumerate() {
        // The stationary theory of n_i: lag-1 1 − γ_P, variance
        // v_iᵀΣ_w v_i/(γ_P(2 − γ_P)), recomputed from manifest.json.
        assert_eq!(n.lag1.theory, Some(0.5), "n{}", i + 1);
        let var = geo.variance_along(v, mult) / 0.75;
        let theory = n.variance.theory.unwrap();
        assert!(
            (theory / var - 1.0).abs() < 1e-12,
            "n{}: {theory} vs {var}",
            i + 1
        );
        // The acceptance criterion: lag-1 and variance of each normal
        // coordinate within their 95% intervals of the linear theory's
        // expectation for N = 300 (and the stationary values within about
        // four standard errors).
        assert!(
            inside(&n.lag1, n.lag1.expected),
            "n{} lag-1 {:?}",
            i + 1,
            n.lag1
        );
        assert!(
            inside(&n.variance, n.variance.expected),
            "n{} variance {:?}",
            i + 1,
            n.variance
        );
        assert!(
            agrees(&n.lag1, n.lag1.theory),
            "n{} lag-1 {:?}",
            i + 1,
            n.lag1
        );
        assert!(
            agrees(&n.variance, n.variance.theory),
            "n{} variance {:?}",
            i + 1,
            n.variance
        );
        assert!(
            agrees(&n.slope, Some(-0.5)),
            "n{} slope {:?}",
            i + 1,
            n.slope
        );
    }
    // The two directions' variances differ (σ_1 ≫ σ_2 under nominal
    // scaling), so each coordinate is checked against its own prediction.
    let (v1, v2) = (
        gem.normals[0].variance.theory.unwrap(),
        gem.normals[1].variance.theory.unwrap(),
    );
    assert!(v2 > 3.0 * v1, "{v1} {v2}");
    assert!(
        agrees(&gem.tangent_mean.lag1, gem.tangent_mean.lag1.expected),
        "{:?}",
        gem.tangent_mean.lag1
    );
    // Each goal component's std: linearised e = J_s d, so Var e_j sums the
    // normal coordinates' covariances.
    for (j, c) in gem.goal_components.iter().enumerate() {
        assert!(agrees(&c.std, c.std.expected), "component {j}: {:?}", c.std);
        assert!(agrees(&c.mean, Some(0.0)), "component {j}: {:?}", c.mean);
    }

    // The lq controller: each normal direction's gain from its own σ_i,
    // (ασ_i² + λ)/(ασ_i² + β + λ), and each coordinate's lag-1 near 1 − γ_i.
    let opt = &rows[1];
    let want: Vec<f64> = geo
        .sensitivities
        .iter()
        .map(|s| (0.01 * s * s + 0.1) / (0.01 * s * s + 1.1))
        .collect();
    for (g, w) in opt.normal_gains.iter().zip(&want) {
        assert!((g - w).abs() < 1e-15, "{g} vs {w}");
    }
    assert!(want[0] - want[1] > 0.3, "{want:?}");
    for (i, n) in opt.normals.iter().enumerate() {
        assert!(
            agrees(&n.lag1, Some(1.0 - want[i])),
            "n{}: {:?}",
            i + 1,
            n.lag1
        );
        assert!(
            agrees(&n.variance, n.variance.expected),
            "n{}: {:?}",
            i + 1,
            n.variance
        );
    }
    // The data tell the directions apart: n2's interval excludes n1's gain.
    let (lo, hi) = opt.normals[1].lag1.ci.unwrap();
    assert!(!(lo..=hi).contains(&(1.0 - want[0])), "[{lo}, {hi}]");
    // manifest.json records the per-direction gains.
    let gains = &record(&out)["derived"]["sequence"]["gains"];
    assert_eq!(
        gains[1]["normal_gains"][1].as_f64(),
        Some(opt.normal_gains[1])
    );
    assert_eq!(gains[0]["normal_gains"], json!([0.5, 0.5]));
}

#[test]
fn the_correction_is_the_pseudo_inverse_of_the_goal_error_and_leaves_the_gem_alone() {
    let tmp = TempDir::new().unwrap();
    let m = plane(
        json!([
            {"name": "walk", "law": "none"},
            {"name": "mip", "law": "gem", "normal_gain": 0.5, "tangent_gain": 0.0},
            {"name": "reset", "law": "gem", "normal_gain": 1.0, "tangent_gain": 1.0}
        ]),
        3,
        40,
        3,
    );
    let mp = write_manifest(tmp.path(), "m.json", &m);
    let out = tmp.path().join("o");
    run_no_report_ok(&mp, &out, &[]);
    let geo = Geometry::of(&out);
    let (walk, mip, reset) = (
        rows_of(&out, 0, 0),
        rows_of(&out, 1, 0),
        rows_of(&out, 2, 0),
    );
    let norm = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
    let diff = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x - y).collect::<Vec<_>>();
    let mut worst = 0.0_f64;
    for s in 0..3 {
        // From trial 2: trial 0 executes q* itself, whose goal error (the
        // solve's residual, about 1e-15 m) gives a correction at rounding
        // level.
        for t in 2..40 {
            let i = s * 40 + t;
            // Every controller sees the same process noise w_{t-1}: the
            // walk's step. The mip step minus it is the correction u_{t-1},
            // which must be −γ_P J_s⁺ e_{t-1} (γ_T = 0: nothing along the GEM).
            let w = diff(&geo.scaled(&walk, i), &geo.scaled(&walk, i - 1));
            let u = diff(&diff(&geo.scaled(&mip, i), &geo.scaled(&mip, i - 1)), &w);
            let e = [
                mip.goal_error_parts[0][i - 1].unwrap(),
                mip.goal_error_parts[1][i - 1].unwrap(),
            ];
            let want: Vec<f64> = geo.pseudo_inverse(e).iter().map(|x| -0.5 * x).collect();
            let off = norm(&diff(&u, &want)) / norm(&want);
            worst = worst.max(off);
            assert!(off < 1e-6, "sequence {s} trial {t}: {u:?} vs {want:?}");
            assert!((mip.correction[i - 1] / norm(&want) - 1.0).abs() < 1e-6);
            // The mip correction has no tangent part: its tangent
            // coordinates step exactly as the walk's.
            for (a, b) in mip.tangent_coords.iter().zip(&walk.tangent_coords) {
                let (da, db) = (a[i] - a[i - 1], b[i] - b[i - 1]);
                assert!(
                    (da - db).abs() <= 1e-9 * db.abs().max(1e-12),
                    "{da} vs {db}"
                );
            }
            // Gains (1, 1) cancel the whole deviation, up to the
            // linearisation: d_t = w_{t-1}.
            let d = geo.scaled(&reset, i);
            assert!(norm(&diff(&d, &w)) < 1e-2 * norm(&w), "reset {s} {t}");
        }
    }
    assert!(worst > 0.0);
}

#[test]
fn plane_trial_datasets_are_byte_identical_across_threads_and_verify() {
    let tmp = TempDir::new().unwrap();
    let m = plane(
        json!([
            {"name": "mip", "law": "gem", "normal_gain": 0.5, "tangent_gain": 0.0},
            {"name": "opt", "law": "lq", "alpha": 0.01, "beta": 1.0, "lambda": 0.1}
        ]),
        6,
        60,
        2,
    );
    let mp = write_manifest(tmp.path(), "m.json", &m);
    let (t1, t2) = (tmp.path().join("t1"), tmp.path().join("t2"));
    let stdout = run_no_report_ok(&mp, &t1, &["--threads", "1"]);
    assert!(stdout.contains("(720 trials)"), "{stdout}");
    run_no_report_ok(&mp, &t2, &["--threads", "2"]);
    let (a, b) = (files_except(&t1, LEASES), files_except(&t2, LEASES));
    assert_eq!(a.keys().filter(|k| k.starts_with("trials/")).count(), 6);
    assert_same_files(&a, &b, "plane trials with 1 and 2 threads");
    let v = airgem(&["verify", s(&t1)]);
    assert_ok(&v, "airgem verify");
    assert!(
        text(&v.stdout).contains("all 6 part files verified"),
        "{}",
        text(&v.stdout)
    );
    // A trial part's columns: the plane's goal, errors and n1, n2.
    let part = fs::File::open(t1.join("trials/controller=mip/level=0/part-00000.parquet")).unwrap();
    let names = column_names_of(part);
    let mut want: Vec<&str> = vec!["sequence", "trial"];
    want.extend(PLANE_COMPONENTS);
    want.extend([
        "x_final",
        "y_final",
        "goal_error_x",
        "goal_error_y",
        "goal_error",
    ]);
    want.extend(["n1", "n2", "normal", "tangent", "t1", "t2"]);
    want.extend(["linear_error_x", "linear_error_y", "correction", "status"]);
    assert_eq!(names, want);
    // summary.parquet names each normal direction's statistics.
    let names = column_names_of(fs::File::open(t1.join("summary.parquet")).unwrap());
    for c in [
        "n1_gain",
        "n2_gain",
        "tangent_gain",
        "n1_lag1",
        "n1_lag1_expected",
        "n2_lag1",
        "n2_variance_theory",
        "n2_dfa_alpha",
        "tangent_slope",
        "t2_lag1",
        "mean_goal_error_x",
        "std_goal_error_y_expected",
        "std_goal_error",
        "n2_body_goal_sensitivity",
    ] {
        assert!(names.iter().any(|n| n == c), "{c} not in {names:?}");
    }
    assert!(!names.iter().any(|n| n.starts_with("normal_")), "{names:?}");
    let md = fs::read_to_string(t1.join("summary.md")).unwrap();
    assert!(md.contains("## n2, along the normal direction v_2"), "{md}");
}

/// The column names of a Parquet file.
fn column_names_of(f: fs::File) -> Vec<String> {
    SerializedFileReader::new(f)
        .unwrap()
        .metadata()
        .file_metadata()
        .schema_descr()
        .columns()
        .iter()
        .map(|c| c.name().to_string())
        .collect()
}

#[test]
fn the_shipped_plane_manifest_runs_to_its_summary_and_its_report() {
    let tmp = TempDir::new().unwrap();
    let mut m = shipped_json("inter-trial-plane.json");
    m["sequence"]["sequences"] = json!(3);
    m["sequence"]["trials"] = json!(50);
    let mp = write_manifest(tmp.path(), "m.json", &m);
    let out = tmp.path().join("o");
    // With the report: the run writes its parts, its summary and the
    // sequence report of the plane task.
    let o = run(&mp, &out, &[]);
    let (stdout, err) = (text(&o.stdout), text(&o.stderr));
    assert!(o.status.success(), "{:?}: {err}", o.status);
    assert!(!stdout.contains("not drawn"), "{stdout}");
    for f in [
        "summary.md",
        "summary.parquet",
        "manifest.json",
        "report.md",
    ] {
        assert!(out.join(f).is_file(), "{f}");
    }
    for name in TRIAL_FIGURES {
        assert!(stdout.contains(name), "{name} not listed:\n{stdout}");
    }
    assert_eq!(report_state(&out).unwrap(), ReportState::Current);
    let v = airgem(&["verify", s(&out)]);
    assert_ok(&v, "airgem verify");
    assert!(
        text(&v.stdout).contains("all 4 part files verified"),
        "{}",
        text(&v.stdout)
    );
    let st = airgem(&["status", s(&out)]);
    assert_eq!(st.status.code(), Some(0), "{}", text(&st.stdout));
    assert!(text(&st.stdout).contains("12/12"), "{}", text(&st.stdout));
}

/// The rows (cells) of the Markdown table under the heading `heading`.
fn table_under(md: &str, heading: &str) -> (Vec<String>, Vec<Vec<String>>) {
    let cells = |l: &str| -> Vec<String> {
        l.trim()
            .trim_matches('|')
            .split('|')
            .map(|c| c.trim().to_string())
            .collect()
    };
    let mut lines = md
        .lines()
        .skip_while(|l| l.trim() != heading)
        .skip_while(|l| !l.starts_with('|'));
    let header = cells(
        lines
            .next()
            .unwrap_or_else(|| panic!("no table under {heading}")),
    );
    let rows = lines
        .skip(1)
        .take_while(|l| l.starts_with('|'))
        .map(cells)
        .collect();
    (header, rows)
}

#[test]
fn a_plane_sequence_report_draws_every_figure_in_the_planes_quantities() {
    let tmp = TempDir::new().unwrap();
    let m = plane(
        json!([
            {"name": "mip", "law": "gem", "normal_gain": 0.5, "tangent_gain": 0.0},
            {"name": "opt", "law": "lq", "alpha": 0.01, "beta": 1.0, "lambda": 0.1}
        ]),
        6,
        120,
        3,
    );
    let (out, _) = summary_of(tmp.path(), &m);
    assert!(!out.join("report.md").exists());
    // `airgem report` draws the plane sequence report (it refused before).
    let o = airgem(&["report", s(&out)]);
    assert_ok(&o, "airgem report");
    for name in TRIAL_FIGURES {
        let png = fs::read(out.join(format!("figures/{name}.png"))).unwrap();
        assert!(png.starts_with(b"\x89PNG\r\n\x1a\n"), "{name}.png");
        assert!(png.len() > 20_000, "{name}.png: {} bytes", png.len());
        let t = svg_text(&out.join(format!("figures/{name}.svg")));
        assert!(t.contains("level 0"), "{name}: {t}");
    }
    // The figures name the plane's coordinates and goal components.
    let series = svg_text(&out.join("figures/trials_series.svg"));
    for want in [
        "x_final − x_T",
        "y_final − y_T",
        "n1 (scaled)",
        "n2 (scaled)",
        "distance [mm]",
    ] {
        assert!(
            series.contains(want),
            "trials_series: no {want:?}: {series}"
        );
    }
    let dfa = svg_text(&out.join("figures/trials_dfa.svg"));
    for want in ["DFA of n1", "DFA of n2", "DFA of t1"] {
        assert!(dfa.contains(want), "trials_dfa: no {want:?}");
    }
    let correction = svg_text(&out.join("figures/trials_correction.svg"));
    assert!(
        correction.contains("lag-1 autocorrelation of n2"),
        "{correction}"
    );
    let gem = svg_text(&out.join("figures/trials_gem.svg"));
    assert!(gem.contains("mip: normal space") && gem.contains("opt: tangent space"));
    let md = fs::read_to_string(out.join("report.md")).unwrap();
    let html = fs::read_to_string(out.join("report.html")).unwrap();
    assert_eq!(html.matches("<svg").count(), TRIAL_FIGURES.len());
    for want in ["n1", "n2", "x_final", "y_final", "| γ_P,1 | γ_P,2 |"] {
        assert!(md.contains(want), "report.md does not name {want}");
    }
    assert!(
        !md.contains("|g_s|"),
        "the line task's sensitivity in a plane report"
    );
    // Each normal direction's lag-1 and variance: the numbers of
    // summary.md's tables, in the text about the AR(1) theory.
    let summary = fs::read_to_string(out.join("summary.md")).unwrap();
    for i in 1..=2 {
        let (header, rows) = table_under(
            &summary,
            &format!("## n{i}, along the normal direction v_{i}"),
        );
        let var = header[8].trim_end_matches(" [95% CI]");
        assert!(var.starts_with("variance"), "{header:?}");
        let para = md
            .lines()
            .find(|l| l.starts_with(&format!("n{i} (along the normal direction v_{i}")))
            .unwrap_or_else(|| panic!("no paragraph of n{i}"));
        assert_eq!(rows.len(), 2, "{rows:?}");
        for r in &rows {
            let lag = format!("lag-1 {} against theory", r[2]);
            let variance = format!("{var} {} against theory", r[8]);
            assert!(para.contains(&lag), "{lag} not in {para}");
            assert!(para.contains(&variance), "{variance} not in {para}");
            // The report's own table of n_i holds the same cells.
            assert!(
                md.contains(&format!("| {} | {} | {} |", r[0], r[1], r[2])),
                "{r:?}"
            );
        }
    }
    let rec: airgem_runner::report::ReportRecord =
        serde_json::from_str(&fs::read_to_string(out.join("report.json")).unwrap()).unwrap();
    assert_eq!(
        (rec.shots_present, rec.shots_planned, rec.partial),
        (12, 12, false)
    );
    // Redrawn, the report keeps its bytes.
    let before = files_except(&out, LEASES);
    assert_ok(&airgem(&["report", s(&out)]), "airgem report again");
    assert_same_files(
        &before,
        &files_except(&out, LEASES),
        "a redrawn plane report",
    );
}

/// SHA-256 of every file of a small line-task sequence run (3 controllers,
/// execution noise, 4 sequences of 40 trials in parts of 2), as the
/// previous engine (airgem 0.3.0, dataset 3, before m-D goals) wrote them.
const LINE_DIGESTS: [(&str, &str); 17] = [
    (
        "digests/controller=mip/level=0/part-00000.parquet.sha256",
        "49f1021e2c08e7be4b545d123b492b4d884ebb91a136327ac96dc524c979ef5c",
    ),
    (
        "digests/controller=mip/level=0/part-00001.parquet.sha256",
        "245d518a4aeb7f953e768a36a3caf922de3f7cb6b0f02bbdcb0da70a5ce33999",
    ),
    (
        "digests/controller=opt/level=0/part-00000.parquet.sha256",
        "3625211975baaea0dddb1efb25fe8ba030c0d5e998b89e4e43f0f633bc714ee2",
    ),
    (
        "digests/controller=opt/level=0/part-00001.parquet.sha256",
        "e2811069fceb7d49b38f4015f1b5ad827cd69e251d28a308f648203cd4cb6ccd",
    ),
    (
        "digests/controller=walk/level=0/part-00000.parquet.sha256",
        "f9852fd3621c2b54a0c7a680e0e34fe44d76e9d3c85bff27dda2ba56442a53f3",
    ),
    (
        "digests/controller=walk/level=0/part-00001.parquet.sha256",
        "9c763accabfaa44eb15d22c84020003c7381f02f3191f912f411bb03107480db",
    ),
    (
        "digests/summary.md.sha256",
        "407781c82d7b15e89f5ef2cf9d0bb5610eeeb84394f34bcf399e190d00b63f3f",
    ),
    (
        "digests/summary.parquet.sha256",
        "b0efbd5a7750b71b75e9859cc8bfbc4d45113bc6bf7cce207cbee31debe6a08d",
    ),
    (
        "manifest.json",
        "7ea57deace99848f5bff5e0203da647b20bc0929adc4a618d3e09ff97d7adc44",
    ),
    (
        "summary.md",
        "f931e45eef5e25609ae1a3d4e1bb91180fdeba55a8664599c2a8b608239e9bee",
    ),
    (
        "summary.parquet",
        "9dbc0f3e23ec77897e9582b5ad58481ac8c89322b34693325c1a18b7715fc3a6",
    ),
    (
        "trials/controller=mip/level=0/part-00000.parquet",
        "f0321178f9a38f8d4e0f294046a1da8f385b5e96e7e20ed2919b08f3455bd333",
    ),
    (
        "trials/controller=mip/level=0/part-00001.parquet",
        "2cc44eae4f3869919ecd3f9d46aa6adfbfbceef502300d59ad7fe99094d49c66",
    ),
    (
        "trials/controller=opt/level=0/part-00000.parquet",
        "a2132e9de420c2563a1537b1718b9c1f854adbc60ca68ad30918465bd20881d1",
    ),
    (
        "trials/controller=opt/level=0/part-00001.parquet",
        "c364aa354756303849bc3d0fd077e6d6c5e9ebb5a5b51cffbaa69c2b4cf4654a",
    ),
    (
        "trials/controller=walk/level=0/part-00000.parquet",
        "e92e2e57345e1f615cc2493177294651b7190e3a487b035df105dc358bc9225e",
    ),
    (
        "trials/controller=walk/level=0/part-00001.parquet",
        "36cc998ed049b1e43cb7e0bfa4c2790a9fc3446250200c98578241d62b3daaf9",
    ),
];

#[test]
fn the_line_tasks_sequence_outputs_keep_the_previous_engines_bytes() {
    let tmp = TempDir::new().unwrap();
    let m = json!({
        "name": "line-seq",
        "q_star": {"kappa_o": 10.0, "c_o": 5.0, "kappa_a": 10.0, "c_a": 5.0,
                    "theta_o0": 0.7227, "theta_a0": -1.4454, "y_p0": 0.4466},
        "solve": {"target": 7.0, "vary": "kappa_a"},
        "noise": {"sigma": {"kappa_o": 1, "kappa_a": 1, "y_p0": 1}, "relative": true},
        "execution_noise": {"sigma": {"kappa_o": 0.5, "kappa_a": 0.5, "y_p0": 0.5}, "relative": true},
        "levels": [1e-4],
        "sequence": {
            "trials": 40,
            "sequences": 4,
            "controllers": [
                {"name": "mip", "law": "gem", "normal_gain": 0.5, "tangent_gain": 0.0},
                {"name": "opt", "law": "lq", "alpha": 1.0, "beta": 50.0, "lambda": 5.0},
                {"name": "walk", "law": "none"}
            ]
        },
        "seed": 13,
        "chunk": 2
    });
    let mp = write_manifest(tmp.path(), "m.json", &m);
    let out = tmp.path().join("o");
    run_no_report_ok(&mp, &out, &["--threads", "1"]);
    let files = files_except(&out, LEASES);
    // summary.md (and its digest) is text whose number formatting this
    // release changed on purpose (visible intervals, issue 22 item 6):
    // every other file keeps the previous engine's bytes.
    let text = |k: &str| k == "summary.md" || k == "digests/summary.md.sha256";
    let got: Vec<(String, String)> = files
        .iter()
        .filter(|(k, _)| !text(k))
        .map(|(k, v)| (k.clone(), format!("{:x}", Sha256::digest(v))))
        .collect();
    let want: Vec<(String, String)> = LINE_DIGESTS
        .iter()
        .filter(|(k, _)| !text(k))
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect();
    assert!(files.contains_key("summary.md"));
    assert_eq!(got, want);
}
