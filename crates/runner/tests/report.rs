//! Tests of `airgem_runner::report` on synthetic results directories built
//! exactly per docs/output-format.md (manifest.json, Hive-partitioned shot
//! files, summary.parquet), written with the arrow/parquet crates.

use airgem_runner::report::{
    report, report_with, ReportError, ReportOptions, SWEEP_FIGURES, THESIS_FIGURES,
};
use arrow::array::{ArrayRef, Float64Array, RecordBatch, StringArray, UInt32Array, UInt64Array};
use arrow::datatypes::{DataType, Field, Schema};
use parquet::arrow::ArrowWriter;
use parquet::file::metadata::KeyValue;
use parquet::file::properties::WriterProperties;
use serde_json::{json, Value};
use std::fs::File;
use std::path::{Path, PathBuf};
use std::sync::Arc;

const NAMES: [&str; 7] = [
    "kappa_o", "c_o", "kappa_a", "c_a", "theta_o0", "theta_a0", "y_p0",
];
/// Table 3's q*.
const Q_STAR: [f64; 7] = [10.0, 5.0, 10.0, 5.0, 0.7227, -1.4454, 0.4466];
/// df/dq at q* (thesis model), SI.
const GRAD: [f64; 7] = [0.24004, -0.28030, 0.68467, -1.73420, -3.26860, 5.51383, 1.0];
const Y_STAR: f64 = 6.996729465733;
const TARGET: f64 = 7.0;
/// Perturbed components and their sigma at multiplier 1.
const SIGMA: [f64; 7] = [1e-4, 0.0, 1e-4, 0.0, 0.0, 0.0, 1e-4];
const SUBSET: [usize; 3] = [0, 2, 6];

/// How the synthetic shots of a fixture look.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Shots {
    /// Gaussian noise; every 29th shot fails with `no_strike`.
    Normal,
    /// Every shot fails.
    AllFailed,
    /// Every shot sits exactly at q* (zero variance).
    AllAtQStar,
}

#[derive(Clone, Debug)]
struct Fixture {
    levels: Vec<f64>,
    shots: u64,
    chunk: u64,
    kind: Shots,
    summary: bool,
}

impl Fixture {
    fn two_levels() -> Fixture {
        Fixture {
            levels: vec![1.0, 10.0],
            shots: 150,
            chunk: 60,
            kind: Shots::Normal,
            summary: true,
        }
    }
}

/// splitmix64, for reproducible synthetic noise without extra dependencies.
struct Rng(u64);

impl Rng {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    fn uniform(&mut self) -> f64 {
        ((self.next_u64() >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    fn normal(&mut self) -> f64 {
        let (u1, u2) = (self.uniform(), self.uniform());
        (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    }
}

/// One synthetic shot row.
#[derive(Clone, Debug)]
struct Row {
    noise: f64,
    shot: u64,
    q: [f64; 7],
    y_final: Option<f64>,
    normal: f64,
    tangent: f64,
    tangent_vec: [f64; 3],
    linear_error: f64,
    status: &'static str,
}

fn scaled_normal() -> [f64; 3] {
    let g: Vec<f64> = SUBSET.iter().map(|&i| GRAD[i] * Q_STAR[i]).collect();
    let n = g.iter().map(|v| v * v).sum::<f64>().sqrt();
    [g[0] / n, g[1] / n, g[2] / n]
}

fn make_rows(fx: &Fixture, level: usize) -> Vec<Row> {
    let m = fx.levels[level];
    let mut rng = Rng(0xA11CE ^ (level as u64) << 32);
    let n = scaled_normal();
    (0..fx.shots)
        .map(|shot| {
            let mut q = Q_STAR;
            if fx.kind != Shots::AllAtQStar {
                for i in 0..7 {
                    q[i] += m * SIGMA[i] * rng.normal();
                }
            }
            let lin: f64 = (0..7).map(|i| GRAD[i] * (q[i] - Q_STAR[i])).sum();
            let curv = 40.0 * (q[0] - Q_STAR[0]) * (q[6] - Q_STAR[6]);
            let failed = match fx.kind {
                Shots::AllFailed => true,
                Shots::Normal => shot % 29 == 7,
                Shots::AllAtQStar => false,
            };
            let u: Vec<f64> = SUBSET
                .iter()
                .map(|&i| (q[i] - Q_STAR[i]) / Q_STAR[i])
                .collect();
            let un: f64 = (0..3).map(|k| u[k] * n[k]).sum();
            let tv = [u[0] - un * n[0], u[1] - un * n[1], u[2] - un * n[2]];
            Row {
                noise: m,
                shot,
                q,
                y_final: (!failed).then_some(Y_STAR + lin + curv),
                normal: un,
                tangent: tv.iter().map(|v| v * v).sum::<f64>().sqrt(),
                tangent_vec: tv,
                linear_error: lin,
                status: if failed { "no_strike" } else { "ok" },
            }
        })
        .collect()
}

fn manifest_value(fx: &Fixture) -> Value {
    let comp = |v: [f64; 7]| {
        let mut o = serde_json::Map::new();
        for (k, x) in NAMES.iter().zip(v) {
            o.insert(k.to_string(), json!(x));
        }
        Value::Object(o)
    };
    let mut cov = serde_json::Map::new();
    let mut hess = serde_json::Map::new();
    for (i, r) in NAMES.iter().enumerate() {
        let mut crow = [0.0; 7];
        crow[i] = SIGMA[i] * SIGMA[i];
        cov.insert(r.to_string(), comp(crow));
        let mut hrow = [0.0; 7];
        if i == 0 {
            hrow[6] = 40.0;
        }
        if i == 6 {
            hrow[0] = 40.0;
        }
        hess.insert(r.to_string(), comp(hrow));
    }
    let n = scaled_normal();
    let chunks = fx.shots.div_ceil(fx.chunk);
    json!({
        "engine": "airgem 0.1.0",
        "manifest_hash": "fnv1a64:0123456789abcdef",
        "manifest": {
            "name": "table3-thesis",
            "model": "thesis",
            "seed": 20220501u64,
            "shots": fx.shots,
            "levels": fx.levels,
            "target": TARGET,
            "noise": {"distribution": "gaussian", "sigma": {"kappa_o": 1e-4, "kappa_a": 1e-4, "y_p0": 1e-4}},
            "q_star": comp(Q_STAR),
        },
        "derived": {
            "q_star": comp(Q_STAR),
            "y_star": Y_STAR,
            "gradient": comp(GRAD),
            "hessian": Value::Object(hess),
            "scales": comp(Q_STAR.map(f64::abs)),
            "scaling": "nominal",
            "subset": ["kappa_o", "kappa_a", "y_p0"],
            "normal": {"kappa_o": n[0], "kappa_a": n[1], "y_p0": n[2]},
            "sensitivity": 0.9,
            "levels": fx.levels,
            "sigma": comp(SIGMA),
            "covariance": Value::Object(cov),
            "mean_offset": comp([0.0; 7]),
            "shots_per_level": fx.shots,
            "chunk": fx.chunk,
            "chunks_per_level": chunks,
        }
    })
}

fn f64s(v: impl IntoIterator<Item = f64>) -> ArrayRef {
    Arc::new(Float64Array::from_iter_values(v))
}
fn opt_f64s(v: impl IntoIterator<Item = Option<f64>>) -> ArrayRef {
    Arc::new(Float64Array::from_iter(v))
}

fn write_parquet(path: &Path, batch: &RecordBatch, meta: Vec<KeyValue>) {
    let props = WriterProperties::builder()
        .set_key_value_metadata(Some(meta))
        .build();
    let file = File::create(path).unwrap();
    let mut w = ArrowWriter::try_new(file, batch.schema(), Some(props)).unwrap();
    w.write(batch).unwrap();
    w.close().unwrap();
}

fn write_shot_file(path: &Path, rows: &[Row], manifest: &Value, level: usize, chunk: u64) {
    let mut fields = vec![
        Field::new("noise", DataType::Float64, false),
        Field::new("shot", DataType::UInt64, false),
    ];
    for n in NAMES {
        fields.push(Field::new(n, DataType::Float64, false));
    }
    for (n, nullable) in [
        ("y_final", true),
        ("goal_error", true),
        ("normal", false),
        ("tangent", false),
        ("linear_error", false),
        ("strike_time", true),
        ("puck_speed", true),
    ] {
        fields.push(Field::new(n, DataType::Float64, nullable));
    }
    fields.push(Field::new("status", DataType::Utf8, false));
    let mut cols: Vec<ArrayRef> = vec![
        f64s(rows.iter().map(|r| r.noise)),
        Arc::new(UInt64Array::from_iter_values(rows.iter().map(|r| r.shot))),
    ];
    for i in 0..7 {
        cols.push(f64s(rows.iter().map(|r| r.q[i])));
    }
    cols.push(opt_f64s(rows.iter().map(|r| r.y_final)));
    cols.push(opt_f64s(rows.iter().map(|r| r.y_final.map(|y| y - TARGET))));
    cols.push(f64s(rows.iter().map(|r| r.normal)));
    cols.push(f64s(rows.iter().map(|r| r.tangent)));
    cols.push(f64s(rows.iter().map(|r| r.linear_error)));
    cols.push(opt_f64s(
        rows.iter().map(|r| r.y_final.map(|_| 0.163001630016)),
    ));
    cols.push(opt_f64s(
        rows.iter().map(|r| r.y_final.map(|_| 5.069783824)),
    ));
    cols.push(Arc::new(StringArray::from_iter_values(
        rows.iter().map(|r| r.status),
    )));
    let batch = RecordBatch::try_new(Arc::new(Schema::new(fields)), cols).unwrap();
    let d = &manifest["derived"];
    let meta = vec![
        KeyValue::new("airgem.manifest".into(), manifest["manifest"].to_string()),
        KeyValue::new(
            "airgem.manifest_hash".into(),
            manifest["manifest_hash"].as_str().unwrap().to_string(),
        ),
        KeyValue::new("airgem.engine".into(), "airgem 0.1.0".to_string()),
        KeyValue::new("airgem.model".into(), "thesis".to_string()),
        KeyValue::new("airgem.q_star".into(), d["q_star"].to_string()),
        KeyValue::new("airgem.gradient".into(), d["gradient"].to_string()),
        KeyValue::new("airgem.normal".into(), d["normal"].to_string()),
        KeyValue::new("airgem.scaling".into(), "\"nominal\"".to_string()),
        KeyValue::new("airgem.scales".into(), d["scales"].to_string()),
        KeyValue::new("airgem.subset".into(), d["subset"].to_string()),
        KeyValue::new("airgem.level".into(), level.to_string()),
        KeyValue::new("airgem.chunk".into(), chunk.to_string()),
    ];
    write_parquet(path, &batch, meta);
}

fn mean_std(v: &[f64]) -> (Option<f64>, Option<f64>) {
    if v.is_empty() {
        return (None, None);
    }
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    if v.len() < 2 {
        return (Some(m), None);
    }
    let var = v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (n - 1.0);
    (Some(m), Some(var.sqrt()))
}

fn write_summary(path: &Path, fx: &Fixture, all: &[Vec<Row>]) {
    let lin1: f64 = (0..7)
        .map(|i| GRAD[i] * GRAD[i] * SIGMA[i] * SIGMA[i])
        .sum::<f64>()
        .sqrt();
    let names = [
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
        "mean_y_final",
        "std_normal",
        "tangent_var_kappa_o",
        "tangent_var_kappa_a",
        "tangent_var_y_p0",
        "linear_std",
        "linear_ratio",
        "second_order_mean_shift",
        "second_order_std",
        "v_ucm",
        "v_ort",
        "dv",
        "dvz",
    ];
    let mut fields = Vec::new();
    for (k, n) in names.iter().enumerate() {
        let t = match k {
            0 => DataType::UInt32,
            2..=8 => DataType::UInt64,
            _ => DataType::Float64,
        };
        fields.push(Field::new(*n, t, k > 8));
    }
    let mut stats: Vec<Vec<Option<f64>>> = vec![Vec::new(); names.len() - 9];
    let mut counts: Vec<[u64; 7]> = Vec::new();
    for (l, rows) in all.iter().enumerate() {
        let m = fx.levels[l];
        let ok: Vec<&Row> = rows.iter().filter(|r| r.status == "ok").collect();
        let ge: Vec<f64> = ok.iter().map(|r| r.y_final.unwrap() - TARGET).collect();
        let yf: Vec<f64> = ok.iter().map(|r| r.y_final.unwrap()).collect();
        let nn: Vec<f64> = rows.iter().map(|r| r.normal).collect();
        let (mge, sge) = mean_std(&ge);
        let (_, sn) = mean_std(&nn);
        let tv: Vec<Option<f64>> = (0..3)
            .map(|k| {
                let v: Vec<f64> = rows.iter().map(|r| r.tangent_vec[k]).collect();
                mean_std(&v).1.map(|s| s * s)
            })
            .collect();
        let ls = m * lin1;
        let v_ucm = tv.iter().flatten().sum::<f64>() / 2.0;
        let v_ort = sn.map(|s| s * s);
        let dv = v_ort
            .map(|o| (v_ucm - o) / ((2.0 * v_ucm + o) / 3.0))
            .filter(|x| x.is_finite());
        let vals = vec![
            mge,
            sge,
            mean_std(&yf).0,
            sn,
            tv[0],
            tv[1],
            tv[2],
            Some(ls),
            sge.map(|s| ls / s),
            Some(0.5 * m * m * 0.0),
            Some(ls * (1.0 + 1e-4 * m * m)),
            Some(v_ucm),
            v_ort,
            dv,
            None,
        ];
        for (k, v) in vals.into_iter().enumerate() {
            stats[k].push(v);
        }
        let nfail = rows.len() as u64 - ok.len() as u64;
        counts.push([fx.shots, rows.len() as u64, ok.len() as u64, 0, nfail, 0, 0]);
    }
    let mut cols: Vec<ArrayRef> = vec![
        Arc::new(UInt32Array::from_iter_values(0..fx.levels.len() as u32)),
        f64s(fx.levels.iter().copied()),
    ];
    for k in 0..7 {
        cols.push(Arc::new(UInt64Array::from_iter_values(
            counts.iter().map(|c| c[k]),
        )));
    }
    for s in stats {
        cols.push(opt_f64s(s));
    }
    let batch = RecordBatch::try_new(Arc::new(Schema::new(fields)), cols).unwrap();
    write_parquet(path, &batch, Vec::new());
}

/// A fresh, empty directory under cargo's per-target temporary directory.
fn fresh_dir(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("report-tests")
        .join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Build a results directory per docs/output-format.md.
fn build_out(name: &str, fx: &Fixture) -> PathBuf {
    let out = fresh_dir(name);
    let manifest = manifest_value(fx);
    std::fs::write(
        out.join("manifest.json"),
        serde_json::to_string_pretty(&manifest).unwrap(),
    )
    .unwrap();
    let mut all = Vec::new();
    for level in 0..fx.levels.len() {
        let rows = make_rows(fx, level);
        let dir = out.join("shots").join(format!("level={level}"));
        std::fs::create_dir_all(&dir).unwrap();
        for (k, part) in rows.chunks(fx.chunk as usize).enumerate() {
            write_shot_file(
                &dir.join(format!("part-{k:05}.parquet")),
                part,
                &manifest,
                level,
                fx.chunk,
            );
        }
        // An in-progress chunk that readers must ignore.
        std::fs::write(dir.join(".part-99999.parquet.tmp"), b"not parquet").unwrap();
        all.push(rows);
    }
    if fx.summary {
        write_summary(&out.join("summary.parquet"), fx, &all);
    }
    out
}

fn read(p: &Path) -> Vec<u8> {
    std::fs::read(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// Decode a PNG and return (width, height, variance of the 8-bit samples).
fn png_stats(p: &Path) -> (u32, u32, f64) {
    let decoder = png::Decoder::new(File::open(p).unwrap());
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!(info.bit_depth, png::BitDepth::Eight, "{}", p.display());
    let data = &buf[..info.buffer_size()];
    let n = data.len() as f64;
    let mean = data.iter().map(|b| *b as f64).sum::<f64>() / n;
    let var = data.iter().map(|b| (*b as f64 - mean).powi(2)).sum::<f64>() / n;
    (info.width, info.height, var)
}

fn check_svg(p: &Path, w: u32, h: u32) {
    let text = String::from_utf8(read(p)).unwrap();
    let doc = roxmltree::Document::parse(&text)
        .unwrap_or_else(|e| panic!("{} is not XML: {e}", p.display()));
    let root = doc.root_element();
    assert_eq!(root.tag_name().name(), "svg", "{}", p.display());
    assert_eq!(root.attribute("width"), Some(w.to_string().as_str()));
    assert_eq!(root.attribute("height"), Some(h.to_string().as_str()));
    assert!(
        root.descendants().any(|n| n.tag_name().name() == "text"),
        "{} has no text",
        p.display()
    );
}

#[test]
fn two_level_run_produces_every_figure() {
    let out = build_out("two-levels", &Fixture::two_levels());
    let r = report(&out).unwrap();
    assert_eq!(r.levels, 2);
    assert_eq!(r.level, 0, "median of two levels is the lower one");
    assert!(r.skipped.is_empty(), "{:?}", r.skipped);
    let names: Vec<&str> = r.figures.iter().map(|f| f.name.as_str()).collect();
    let expected: Vec<&str> = THESIS_FIGURES
        .iter()
        .chain(&SWEEP_FIGURES)
        .copied()
        .collect();
    assert_eq!(names, expected);
    let md = String::from_utf8(read(&r.markdown)).unwrap();
    let html = String::from_utf8(read(&r.html)).unwrap();
    for f in &r.figures {
        assert_eq!(f.png, out.join("figures").join(format!("{}.png", f.name)));
        assert_eq!(f.svg, out.join("figures").join(format!("{}.svg", f.name)));
        let (w, h, var) = png_stats(&f.png);
        assert_eq!((w, h), (f.width, f.height), "{}", f.name);
        assert!(w >= 900 && h >= 600, "{} is {w}x{h}", f.name);
        assert!(var > 50.0, "{} looks blank (variance {var})", f.name);
        check_svg(&f.svg, f.width, f.height);
        assert!(
            md.contains(&format!("figures/{}.svg", f.name)),
            "{} not in report.md",
            f.name
        );
        assert!(md.contains(&format!("figures/{}.png", f.name)));
        assert!(
            html.contains(&format!("id=\"{}\"", f.name)),
            "{} not in report.html",
            f.name
        );
    }
    for t in ["Figure 2", "Figure 3", "Figure 4", "Figure 5", "Figure 6"] {
        assert!(md.contains(t), "report.md does not mention thesis {t}");
    }
    // The HTML embeds every SVG and links no image files it would need.
    assert_eq!(html.matches("<svg").count(), r.figures.len());
    assert!(!html.contains("<img"));
    // Report content: manifest in brief, q*, f(q*), gradient, summary table, camera.
    for s in [
        "table3-thesis",
        "thesis",
        "20220501",
        "gaussian",
        "6.99672947",
        "0.24004",
        "-1.7342",
        "5.51383",
        "std_goal_error",
        "pitch = 0.35 rad, yaw = 0.6 rad, scale = 0.85",
    ] {
        assert!(md.contains(s), "report.md lacks {s:?}");
    }
    // No absolute paths.
    let abs = out.to_string_lossy().to_string();
    assert!(!md.contains(&abs) && !html.contains(&abs));
}

#[test]
fn report_is_byte_identical_when_rerun_and_when_resharded() {
    let fx = Fixture::two_levels();
    let a = build_out("determinism-a", &fx);
    let ra = report(&a).unwrap();
    let md1 = read(&ra.markdown);
    let html1 = read(&ra.html);
    let svgs1: Vec<Vec<u8>> = ra.figures.iter().map(|f| read(&f.svg)).collect();
    let rb = report(&a).unwrap();
    assert_eq!(md1, read(&rb.markdown));
    assert_eq!(html1, read(&rb.html));
    for (f, s) in rb.figures.iter().zip(&svgs1) {
        assert_eq!(&read(&f.svg), s, "{} changed on rerun", f.name);
    }
    // The same shots split into different part files: identical report
    // (the fixture's manifest carries the chunk size, so use the same one
    // and split the first level's files differently by hand).
    let c = build_out("determinism-c", &fx);
    let dir = c.join("shots").join("level=0");
    for e in std::fs::read_dir(&dir).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "parquet") {
            std::fs::remove_file(p).unwrap();
        }
    }
    let manifest = manifest_value(&fx);
    let rows = make_rows(&fx, 0);
    // Parts written in an order and with sizes unlike the original sharding.
    let cuts = [(0usize, 10usize), (10, 100), (100, 150)];
    for (k, (s, e)) in cuts.iter().enumerate().rev() {
        write_shot_file(
            &dir.join(format!("part-{k:05}.parquet")),
            &rows[*s..*e],
            &manifest,
            0,
            fx.chunk,
        );
    }
    let rc = report(&c).unwrap();
    assert_eq!(md1, read(&rc.markdown));
    assert_eq!(html1, read(&rc.html));
    for (f, s) in rc.figures.iter().zip(&svgs1) {
        assert_eq!(&read(&f.svg), s, "{} differs after resharding", f.name);
    }
}

#[test]
fn single_level_run_skips_sweep_plots() {
    let fx = Fixture {
        levels: vec![1.0],
        shots: 80,
        chunk: 80,
        ..Fixture::two_levels()
    };
    let out = build_out("single-level", &fx);
    let r = report(&out).unwrap();
    assert_eq!(r.level, 0);
    let names: Vec<&str> = r.figures.iter().map(|f| f.name.as_str()).collect();
    assert_eq!(names, THESIS_FIGURES.to_vec());
    assert_eq!(r.skipped.len(), 1);
    assert!(r.skipped[0].contains("only 1 level"), "{}", r.skipped[0]);
    for s in SWEEP_FIGURES {
        assert!(!out.join("figures").join(format!("{s}.png")).exists());
    }
    let md = String::from_utf8(read(&r.markdown)).unwrap();
    assert!(md.contains("sweep plots") && md.contains("skipped"));
}

#[test]
fn missing_manifest_is_a_typed_error() {
    let out = fresh_dir("no-manifest");
    let err = report(&out).unwrap_err();
    assert!(
        matches!(err, ReportError::MissingManifest { .. }),
        "{err:?}"
    );
    assert!(err.to_string().contains("manifest.json"), "{err}");
    let err = report(&out.join("does-not-exist")).unwrap_err();
    assert!(matches!(err, ReportError::NotADirectory { .. }), "{err:?}");
}

#[test]
fn bad_inputs_are_typed_errors() {
    let out = build_out(
        "bad-parquet",
        &Fixture {
            levels: vec![1.0],
            shots: 20,
            chunk: 20,
            ..Fixture::two_levels()
        },
    );
    std::fs::write(out.join("shots/level=0/part-00000.parquet"), b"garbage").unwrap();
    let err = report(&out).unwrap_err();
    assert!(matches!(err, ReportError::Parquet { .. }), "{err:?}");
    assert!(err.to_string().contains("part-00000.parquet"), "{err}");

    let out = build_out("bad-level", &Fixture::two_levels());
    let err = report_with(&out, &ReportOptions { level: Some(2) }).unwrap_err();
    assert!(
        matches!(err, ReportError::NoSuchLevel { level: 2, count: 2 }),
        "{err:?}"
    );

    let out = fresh_dir("bad-json");
    std::fs::write(out.join("manifest.json"), "{ not json").unwrap();
    assert!(matches!(
        report(&out).unwrap_err(),
        ReportError::ManifestJson { .. }
    ));

    let mut m = manifest_value(&Fixture::two_levels());
    m["derived"]["gradient"]
        .as_object_mut()
        .unwrap()
        .remove("y_p0");
    std::fs::write(out.join("manifest.json"), m.to_string()).unwrap();
    let err = report(&out).unwrap_err();
    assert!(
        matches!(&err, ReportError::ManifestField { field, .. } if field == "derived.gradient.y_p0"),
        "{err:?}"
    );
}

#[test]
fn degenerate_levels_are_drawn_without_panicking() {
    // All shots failed, and no summary.parquet.
    let out = build_out(
        "all-failed",
        &Fixture {
            kind: Shots::AllFailed,
            summary: false,
            shots: 30,
            chunk: 30,
            ..Fixture::two_levels()
        },
    );
    let r = report(&out).unwrap();
    assert_eq!(r.figures.len(), THESIS_FIGURES.len());
    assert!(r
        .skipped
        .iter()
        .any(|s| s.contains("summary.parquet is missing")));
    let fig5 = r.figures.iter().find(|f| f.name == "fig5_shots").unwrap();
    assert!(
        fig5.notes
            .iter()
            .any(|n| n.contains("30 of 30 shots failed")),
        "{:?}",
        fig5.notes
    );

    // Every shot at q*: zero variance everywhere; sweeps with zero stds.
    let out = build_out(
        "zero-variance",
        &Fixture {
            kind: Shots::AllAtQStar,
            shots: 12,
            chunk: 5,
            ..Fixture::two_levels()
        },
    );
    let r = report(&out).unwrap();
    assert_eq!(r.figures.len(), THESIS_FIGURES.len() + SWEEP_FIGURES.len());
    let fig6 = r
        .figures
        .iter()
        .find(|f| f.name == "fig6_histograms")
        .unwrap();
    assert!(
        fig6.notes.iter().any(|n| n.contains("without spread")),
        "{:?}",
        fig6.notes
    );
    for f in &r.figures {
        let (_, _, var) = png_stats(&f.png);
        assert!(var > 20.0, "{} looks blank", f.name);
    }

    // A single shot per level, and a level that has no shot files at all.
    let out = build_out(
        "single-shot",
        &Fixture {
            shots: 1,
            chunk: 1,
            ..Fixture::two_levels()
        },
    );
    std::fs::remove_dir_all(out.join("shots/level=1")).unwrap();
    let r = report(&out).unwrap();
    assert_eq!(r.figures.len(), THESIS_FIGURES.len() + SWEEP_FIGURES.len());
    let r = report_with(&out, &ReportOptions { level: Some(1) }).unwrap();
    let fig5 = r.figures.iter().find(|f| f.name == "fig5_shots").unwrap();
    assert!(
        fig5.notes.iter().any(|n| n.contains("no shot files")),
        "{:?}",
        fig5.notes
    );
}
