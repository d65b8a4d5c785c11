//! Tests of `airgem_runner::report` on synthetic results folders. The
//! fixtures are built through the dataset library (Manifest::parse ->
//! Experiment::prepare -> Dataset::create -> write_part with synthetic rows),
//! so every part carries a valid digest and footer; only the rows are made
//! up (Gaussian deviations around Table 3's q* and a made-up goal model).

use airgem_core::task::TaskVector;
use airgem_runner::dataset::experiment::Experiment;
use airgem_runner::dataset::manifest::Manifest;
use airgem_runner::dataset::plan::Chunk;
use airgem_runner::dataset::read::PartProblem;
use airgem_runner::dataset::schema::Rows;
use airgem_runner::dataset::summary::{summarize, write_summary};
use airgem_runner::dataset::{Dataset, DatasetError};
use airgem_runner::report::{
    report, report_with, ReportError, ReportOptions, SWEEP_FIGURES, THESIS_FIGURES,
};
use serde_json::json;
use std::fs::File;
use std::path::{Path, PathBuf};

const NAMES: [&str; 7] = [
    "kappa_o", "c_o", "kappa_a", "c_a", "theta_o0", "theta_a0", "y_p0",
];
/// Table 3's q*.
const Q_STAR: [f64; 7] = [10.0, 5.0, 10.0, 5.0, 0.7227, -1.4454, 0.4466];
const TARGET: f64 = 7.0;
/// Perturbed components and their sigma at multiplier 1.
const SIGMA: [f64; 7] = [1e-4, 0.0, 1e-4, 0.0, 0.0, 0.0, 1e-4];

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
    /// Also write summary.parquet/summary.md (the report does not read them).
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

/// The fixture's experiment, prepared by the library (thesis model at
/// Table 3's q*, so derived quantities are the real ones).
fn experiment(fx: &Fixture) -> Experiment {
    let q: serde_json::Map<String, serde_json::Value> = NAMES
        .iter()
        .zip(Q_STAR)
        .map(|(k, v)| (k.to_string(), json!(v)))
        .collect();
    let m = json!({
        "name": "table3-thesis",
        "model": "thesis",
        "seed": 20220501u64,
        "shots": fx.shots,
        "chunk": fx.chunk,
        "levels": fx.levels,
        "target": TARGET,
        "noise": {"distribution": "gaussian", "sigma": {"kappa_o": 1e-4, "kappa_a": 1e-4, "y_p0": 1e-4}},
        "q_star": q,
        "subset": ["kappa_o", "kappa_a", "y_p0"],
    });
    let m = Manifest::parse(&m.to_string()).unwrap_or_else(|e| panic!("{e}"));
    Experiment::prepare(m).unwrap_or_else(|e| panic!("{e}"))
}

/// All synthetic rows of one level, in shot order.
fn make_rows(fx: &Fixture, exp: &Experiment, level: usize) -> Rows {
    let m = fx.levels[level];
    let mut rng = Rng(0xA11CE ^ (level as u64) << 32);
    let geo = &exp.geometry;
    let grad = geo.gradient;
    let qs = exp.q_star.0;
    let mut r = Rows::default();
    for shot in 0..fx.shots {
        let mut q = qs;
        if fx.kind != Shots::AllAtQStar {
            for i in 0..7 {
                q[i] += m * SIGMA[i] * rng.normal();
            }
        }
        let lin: f64 = (0..7).map(|i| grad[i] * (q[i] - qs[i])).sum();
        let curv = 40.0 * (q[0] - qs[0]) * (q[6] - qs[6]);
        let failed = match fx.kind {
            Shots::AllFailed => true,
            Shots::Normal => shot % 29 == 7,
            Shots::AllAtQStar => false,
        };
        let split = geo.split(&TaskVector(q));
        let y = (!failed).then_some(exp.y_star + lin + curv);
        r.noise.push(m);
        r.shot.push(shot);
        for (c, v) in r.q.iter_mut().zip(q) {
            c.push(v);
        }
        r.y_final.push(y);
        r.goal_error.push(y.map(|y| y - TARGET));
        assert_eq!(split.linear_error, lin);
        r.push_split(&split);
        r.strike_time.push(y.map(|_| 0.163001630016));
        r.puck_speed.push(y.map(|_| 5.069783824));
        r.status.push(if failed { "no_strike" } else { "ok" });
    }
    r
}

/// The rows of chunk `c` out of a level's rows.
fn chunk_rows(all: &Rows, c: &Chunk) -> Rows {
    let (a, b) = (c.start as usize, c.end as usize);
    Rows {
        noise: all.noise[a..b].to_vec(),
        shot: all.shot[a..b].to_vec(),
        q: std::array::from_fn(|i| all.q[i][a..b].to_vec()),
        y_final: all.y_final[a..b].to_vec(),
        goal_error: all.goal_error[a..b].to_vec(),
        normal: all.normal[a..b].to_vec(),
        tangent: all.tangent[a..b].to_vec(),
        tangent_coords: all
            .tangent_coords
            .iter()
            .map(|t| t[a..b].to_vec())
            .collect(),
        linear_error: all.linear_error[a..b].to_vec(),
        strike_time: all.strike_time[a..b].to_vec(),
        puck_speed: all.puck_speed[a..b].to_vec(),
        status: all.status[a..b].to_vec(),
    }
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

/// Write the chunks `which` of the fixture into `out` in one session (as one
/// run or one shard would), through the library, and release the lock.
fn write_chunks(out: &Path, fx: &Fixture, exp: &Experiment, which: &[Chunk]) {
    let (ds, lock) = Dataset::create(out, exp).unwrap_or_else(|e| panic!("{e}"));
    let all: Vec<Rows> = (0..fx.levels.len())
        .map(|l| make_rows(fx, exp, l))
        .collect();
    for c in which {
        ds.write_part(c, &chunk_rows(&all[c.level], c))
            .unwrap_or_else(|e| panic!("{e}"));
    }
    drop(lock);
}

/// Every chunk of the plan, in plan order.
fn all_chunks(exp: &Experiment) -> Vec<Chunk> {
    let m = &exp.manifest;
    let plan = airgem_runner::dataset::plan::Plan::new(m.levels.len(), m.shots, m.chunk);
    (0..plan.total_chunks()).map(|g| plan.chunk_at(g)).collect()
}

/// Build a complete results folder for `fx` through the library.
fn build_out(name: &str, fx: &Fixture) -> PathBuf {
    let out = fresh_dir(name);
    let exp = experiment(fx);
    write_chunks(&out, fx, &exp, &all_chunks(&exp));
    for level in 0..fx.levels.len() {
        // An in-progress write (hidden temporary file) that readers must ignore.
        let ds = Dataset::open(&out).unwrap();
        let dir = ds.layout().part(level, 0);
        std::fs::write(
            dir.with_file_name(".part-99999.parquet.tmp"),
            b"not parquet",
        )
        .unwrap();
    }
    if fx.summary {
        let ds = Dataset::open(&out).unwrap();
        write_summary(&ds, &summarize(&ds).unwrap()).unwrap();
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
        "0.240039",
        "-1.7342",
        "5.51383",
        "std goal error [m]",
        "pitch = 0.35 rad, yaw = 0.6 rad, scale = 0.85",
    ] {
        assert!(md.contains(s), "report.md lacks {s:?}");
    }
    // No absolute paths.
    let abs = out.to_string_lossy().to_string();
    assert!(!md.contains(&abs) && !html.contains(&abs));
}

/// report.md, report.html and every SVG of the report of `out`.
fn outputs(out: &Path) -> Vec<(String, Vec<u8>)> {
    let r = report(out).unwrap_or_else(|e| panic!("{e}"));
    let mut v = vec![
        ("report.md".to_string(), read(&r.markdown)),
        ("report.html".to_string(), read(&r.html)),
    ];
    for f in &r.figures {
        v.push((format!("{}.svg", f.name), read(&f.svg)));
    }
    v
}

#[test]
fn report_is_byte_identical_when_rerun_and_when_resharded() {
    let fx = Fixture::two_levels();
    let a = build_out("determinism-a", &fx);
    let reference = outputs(&a);
    assert_eq!(outputs(&a), reference, "rerun");
    // The same parts written in another order, by two sessions (as two
    // shards would), each writing its half in reverse part order, and
    // without summary.parquet: identical report.
    let c = fresh_dir("determinism-c");
    let exp = experiment(&fx);
    let chunks = all_chunks(&exp);
    for shard in [1, 0] {
        let mine: Vec<Chunk> = chunks
            .iter()
            .enumerate()
            .filter(|(g, _)| g % 2 == shard)
            .map(|(_, c)| *c)
            .rev()
            .collect();
        write_chunks(&c, &fx, &exp, &mine);
    }
    assert!(!c.join("summary.parquet").exists());
    assert_eq!(outputs(&c), reference, "resharded");
    // The report never reads summary.parquet: a stale or damaged one
    // changes nothing (it computes its table from the verified parts).
    std::fs::write(a.join("summary.parquet"), b"stale").unwrap();
    std::fs::write(a.join("summary.md"), b"stale").unwrap();
    assert_eq!(outputs(&a), reference, "with a damaged summary.parquet");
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
        matches!(
            err,
            ReportError::Dataset(DatasetError::MissingRecord { .. })
        ),
        "{err:?}"
    );
    assert!(err.to_string().contains("manifest.json"), "{err}");
    let err = report(&out.join("does-not-exist")).unwrap_err();
    assert!(
        matches!(err, ReportError::Dataset(DatasetError::NoSuchFolder { .. })),
        "{err:?}"
    );
}

#[test]
fn bad_inputs_are_typed_errors() {
    let small = Fixture {
        levels: vec![1.0],
        shots: 20,
        chunk: 20,
        ..Fixture::two_levels()
    };
    // A damaged part is refused (it used to be skipped or read as is).
    let out = build_out("bad-parquet", &small);
    std::fs::write(out.join("shots/level=0/part-00000.parquet"), b"garbage").unwrap();
    let err = report(&out).unwrap_err();
    assert!(
        matches!(
            &err,
            ReportError::Dataset(DatasetError::BadPart {
                problem: PartProblem::DigestMismatch,
                ..
            })
        ),
        "{err:?}"
    );
    assert!(err.to_string().contains("part-00000.parquet"), "{err}");

    // A part without its digest file (an interrupted write) is not read.
    let out = build_out("no-digest", &small);
    std::fs::remove_file(out.join("digests/level=0/part-00000.parquet.sha256")).unwrap();
    let err = report(&out).unwrap_err();
    assert!(
        matches!(
            &err,
            ReportError::Dataset(DatasetError::BadPart {
                problem: PartProblem::NoDigest,
                ..
            })
        ),
        "{err:?}"
    );

    // A part of level 1 copied into level 0 with a digest file naming its
    // new place: its footer gives it away.
    let out = build_out("foreign-level", &Fixture::two_levels());
    std::fs::copy(
        out.join("shots/level=1/part-00000.parquet"),
        out.join("shots/level=0/part-00000.parquet"),
    )
    .unwrap();
    let line = std::fs::read_to_string(out.join("digests/level=1/part-00000.parquet.sha256"))
        .unwrap()
        .replace("level=1", "level=0");
    std::fs::write(out.join("digests/level=0/part-00000.parquet.sha256"), line).unwrap();
    let err = report(&out).unwrap_err();
    assert!(
        matches!(
            &err,
            ReportError::Dataset(DatasetError::BadPart {
                problem: PartProblem::Foreign(m),
                ..
            }) if m.contains("airgem.level")
        ),
        "{err:?}"
    );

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
        ReportError::Dataset(DatasetError::BadRecord { .. })
    ));

    // A missing derived field is named (manifest.json is read back through
    // the typed, validating record parser).
    let good = build_out("bad-field", &small);
    let mut m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(good.join("manifest.json")).unwrap())
            .unwrap();
    m["derived"]["gradient"]
        .as_object_mut()
        .unwrap()
        .remove("y_p0");
    std::fs::write(good.join("manifest.json"), m.to_string()).unwrap();
    let err = report(&good).unwrap_err();
    assert!(
        matches!(&err, ReportError::Dataset(DatasetError::BadRecord { message, .. })
            if message.contains("derived.gradient") && message.contains("y_p0")),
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
    // The report computes the per-level summary from the parts itself, so
    // a folder without summary.parquet still gets its sweep plots (it used
    // to skip them: "summary.parquet is missing").
    assert!(!out.join("summary.parquet").exists());
    assert_eq!(r.figures.len(), THESIS_FIGURES.len() + SWEEP_FIGURES.len());
    assert!(
        !r.skipped.iter().any(|s| s.contains("summary.parquet")),
        "{:?}",
        r.skipped
    );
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
