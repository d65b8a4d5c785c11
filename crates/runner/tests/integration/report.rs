//! Tests of `airgem_runner::report` on synthetic results folders. The
//! fixtures are built through the dataset library (Manifest::parse ->
//! Experiment::prepare -> Dataset::create -> write_part with synthetic rows),
//! so every part carries a valid digest and footer; only the rows are made
//! up (Gaussian deviations around Table 3's q* and a made-up goal model).

use airgem_core::status::Status;
use airgem_runner::analysis::{summarize_dataset, write_dataset_summary};
use airgem_runner::experiment::Chunk;
use airgem_runner::experiment::Experiment;
use airgem_runner::experiment::Manifest;
use airgem_runner::report::{
    report, report_state, report_with, FigureFile, ReportError, ReportOptions, ReportRecord,
    ReportState, REPORT_RECORD, SWEEP_FIGURES, THESIS_FIGURES,
};
use airgem_runner::store::PartProblem;
use airgem_runner::store::Rows;
use airgem_runner::store::{Dataset, DatasetError};
use serde_json::json;
use std::fs::File;
use std::path::{Path, PathBuf};

use crate::common::{fresh_dir, read, read_text, report_outputs, SplitMix64};

/// The folder of this file's results folders, under cargo's temporary one.
const TMP: &str = "report-tests";

const NAMES: [&str; 7] = [
    "kappa_o", "c_o", "kappa_a", "c_a", "theta_o0", "theta_a0", "y_p0",
];
/// Table 3's q*.
const Q_STAR: [f64; 7] = [10.0, 5.0, 10.0, 5.0, 0.7227, -1.4454, 0.4466];
const TARGET: f64 = 7.0;
/// Perturbed components and their sigma at multiplier 1 (the thesis run's).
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
    /// Gaussian noise; no shot fails.
    AllOk,
}

#[derive(Clone, Debug)]
struct Fixture {
    levels: Vec<f64>,
    shots: u64,
    chunk: u64,
    kind: Shots,
    /// Also write summary.parquet/summary.md (the report does not read them).
    summary: bool,
    /// Noise std per component at multiplier 1 (0: not perturbed).
    sigma: [f64; 7],
    /// The GEM subset (None: the perturbed components).
    subset: Option<Vec<&'static str>>,
    /// The manifest's `report` section.
    report: Option<serde_json::Value>,
}

impl Fixture {
    fn two_levels() -> Fixture {
        Fixture {
            levels: vec![1.0, 10.0],
            shots: 150,
            chunk: 60,
            kind: Shots::Normal,
            summary: true,
            sigma: SIGMA,
            subset: Some(vec!["kappa_o", "kappa_a", "y_p0"]),
            report: None,
        }
    }

    /// One level of `shots` shots with noise `sigma` on the components
    /// of the GEM subset `subset` (None: the perturbed ones).
    fn with_noise(sigma: [f64; 7], subset: Option<Vec<&'static str>>) -> Fixture {
        Fixture {
            levels: vec![1.0],
            shots: 150,
            chunk: 50,
            sigma,
            subset,
            ..Fixture::two_levels()
        }
    }
}

/// The fixture's experiment, prepared by the library (thesis model at
/// Table 3's q*, so derived quantities are the real ones).
fn fixture_experiment(fx: &Fixture) -> Experiment {
    let q: serde_json::Map<String, serde_json::Value> = NAMES
        .iter()
        .zip(Q_STAR)
        .map(|(k, v)| (k.to_string(), json!(v)))
        .collect();
    let sigma: serde_json::Map<String, serde_json::Value> = NAMES
        .iter()
        .zip(fx.sigma)
        .filter(|(_, s)| *s != 0.0)
        .map(|(k, s)| (k.to_string(), json!(s)))
        .collect();
    let mut m = json!({
        "name": "table3-thesis",
        "model": "thesis",
        "seed": 20220501u64,
        "shots": fx.shots,
        "chunk": fx.chunk,
        "levels": fx.levels,
        "target": TARGET,
        "noise": {"distribution": "gaussian", "sigma": sigma},
        "q_star": q,
    });
    if let Some(subset) = &fx.subset {
        m["subset"] = json!(subset);
    }
    if let Some(r) = &fx.report {
        m["report"] = r.clone();
    }
    let m = Manifest::parse(&m.to_string()).unwrap_or_else(|e| panic!("{e}"));
    Experiment::prepare(m).unwrap_or_else(|e| panic!("{e}"))
}

/// All synthetic rows of one level, in shot order.
fn make_rows(fx: &Fixture, exp: &Experiment, level: usize) -> Rows {
    let m = fx.levels[level];
    let mut rng = SplitMix64(0xA11CE ^ (level as u64) << 32);
    let geo = exp.line();
    let grad = geo.gradient;
    let qs = exp.line().q_star.0;
    // Every synthetic shot strikes where q* does (on q*'s piece of the
    // thesis model's f).
    let t_strike = airgem_core::goal::shoot(&exp.line().q_star, &exp.manifest.shot_config())
        .unwrap()
        .strike_time;
    let mut r = Rows::default();
    for shot in 0..fx.shots {
        let mut q = qs;
        if fx.kind != Shots::AllAtQStar {
            for (v, s) in q.iter_mut().zip(fx.sigma) {
                *v += m * s * rng.normal();
            }
        }
        let lin: f64 = (0..7).map(|i| grad[i] * (q[i] - qs[i])).sum();
        let curv = 40.0 * (q[0] - qs[0]) * (q[6] - qs[6]);
        let failed = match fx.kind {
            Shots::AllFailed => true,
            Shots::Normal => shot % 29 == 7,
            Shots::AllAtQStar | Shots::AllOk => false,
        };
        let split = exp.gem.split(&q);
        let y = (!failed).then_some(exp.y_star() + lin + curv);
        r.noise.push(m);
        r.shot.push(shot);
        for (c, v) in r.q.iter_mut().zip(q) {
            c.push(v);
        }
        r.goal[0].push(y);
        r.goal_error.push(y.map(|y| y - TARGET));
        assert_eq!(split.linear_errors, vec![lin]);
        r.push_split(&split);
        r.strike_time.push(y.map(|_| t_strike));
        r.puck_speed.push(y.map(|_| 5.069783824));
        r.status
            .push(if failed { Status::NoStrike } else { Status::Ok });
    }
    r
}

/// The rows of chunk `c` out of a level's rows.
fn chunk_rows(all: &Rows, c: &Chunk) -> Rows {
    let (a, b) = (c.start as usize, c.end as usize);
    Rows {
        noise: all.noise[a..b].to_vec(),
        shot: all.shot[a..b].to_vec(),
        q: all.q.iter().map(|c| c[a..b].to_vec()).collect(),
        goal: vec![all.y_final()[a..b].to_vec()],
        goal_error: all.goal_error[a..b].to_vec(),
        normal: all.normal[a..b].to_vec(),
        tangent: all.tangent[a..b].to_vec(),
        tangent_coords: all
            .tangent_coords
            .iter()
            .map(|t| t[a..b].to_vec())
            .collect(),
        linear_errors: vec![all.linear_error()[a..b].to_vec()],
        strike_time: all.strike_time[a..b].to_vec(),
        puck_speed: all.puck_speed[a..b].to_vec(),
        status: all.status[a..b].to_vec(),
        ..Rows::default()
    }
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
    let plan = m.plan();
    (0..plan.total_chunks()).map(|g| plan.chunk_at(g)).collect()
}

/// Build a complete results folder for `fx` through the library.
fn build_out(name: &str, fx: &Fixture) -> PathBuf {
    let out = fresh_dir(TMP, name);
    let exp = fixture_experiment(fx);
    write_chunks(&out, fx, &exp, &all_chunks(&exp));
    for level in 0..fx.levels.len() {
        // An in-progress write (hidden temporary file) that readers must ignore.
        let ds = Dataset::open(&out).unwrap();
        let dir = ds.layout().part(&ds.plan().chunk(level, 0));
        std::fs::write(
            dir.with_file_name(".part-99999.parquet.tmp"),
            b"not parquet",
        )
        .unwrap();
    }
    if fx.summary {
        let ds = Dataset::open(&out).unwrap();
        write_dataset_summary(&ds, &summarize_dataset(&ds).unwrap()).unwrap();
    }
    out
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
        "std goal error [mm]",
        "pitch = 0.35 rad, yaw = 0.6 rad, scale = 0.85",
    ] {
        assert!(md.contains(s), "report.md lacks {s:?}");
    }
    // Every synthetic shot strikes on q*'s grid sample: nothing to warn about.
    assert!(!md.contains("## Warnings"));
    // No absolute paths.
    let abs = out.to_string_lossy().to_string();
    assert!(!md.contains(&abs) && !html.contains(&abs));
}

#[test]
fn report_is_byte_identical_when_rerun_and_when_resharded() {
    let fx = Fixture::two_levels();
    let a = build_out("determinism-a", &fx);
    let reference = report_outputs(&a);
    assert_eq!(report_outputs(&a), reference, "rerun");
    // The same parts written in another order, by two sessions (as two
    // shards would), each writing its half in reverse part order, and
    // without summary.parquet: identical report.
    let c = fresh_dir(TMP, "determinism-c");
    let exp = fixture_experiment(&fx);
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
    assert_eq!(report_outputs(&c), reference, "resharded");
    // The report never reads summary.parquet: a stale or damaged one
    // changes nothing (it computes its table from the verified parts).
    std::fs::write(a.join("summary.parquet"), b"stale").unwrap();
    std::fs::write(a.join("summary.md"), b"stale").unwrap();
    assert_eq!(
        report_outputs(&a),
        reference,
        "with a damaged summary.parquet"
    );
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
    let out = fresh_dir(TMP, "no-manifest");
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

    let out = fresh_dir(TMP, "bad-json");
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
    // No shot fails, so there is no sweep_failures (it would be empty).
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
    assert_eq!(
        r.figures.len(),
        THESIS_FIGURES.len() + SWEEP_FIGURES.len() - 1
    );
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
    // Shot 0 of level 0 is ok: nothing failed, no sweep_failures.
    assert_eq!(
        r.figures.len(),
        THESIS_FIGURES.len() + SWEEP_FIGURES.len() - 1
    );
    let r = report_with(&out, &ReportOptions { level: Some(1) }).unwrap();
    let fig5 = r.figures.iter().find(|f| f.name == "fig5_shots").unwrap();
    assert!(
        fig5.notes.iter().any(|n| n.contains("no shot files")),
        "{:?}",
        fig5.notes
    );
}

/// One `<text>` of an SVG: x, font size, anchor and its text.
struct SvgText {
    x: f64,
    size: f64,
    anchor: String,
    text: String,
}

fn svg_texts(p: &Path) -> Vec<SvgText> {
    let text = read_text(p);
    let doc = roxmltree::Document::parse(&text).unwrap();
    doc.descendants()
        .filter(|n| n.tag_name().name() == "text")
        .map(|n| SvgText {
            x: n.attribute("x").and_then(|v| v.parse().ok()).unwrap_or(0.0),
            size: n
                .attribute("font-size")
                .and_then(|v| v.parse().ok())
                .unwrap_or(0.0),
            anchor: n.attribute("text-anchor").unwrap_or("start").to_string(),
            text: n.text().unwrap_or("").trim().to_string(),
        })
        .collect()
}

/// A `<polyline>` of an SVG: its index among them, stroke and points.
type Polyline = (usize, String, Vec<(f64, f64)>);

/// Every `<circle>` of an SVG: (cx, cy, r, fill, opacity).
fn svg_circles(p: &Path) -> Vec<(f64, f64, f64, String, f64)> {
    let text = read_text(p);
    let doc = roxmltree::Document::parse(&text).unwrap();
    let num = |n: &roxmltree::Node, a: &str| n.attribute(a).and_then(|v| v.parse().ok());
    doc.descendants()
        .filter(|n| n.tag_name().name() == "circle")
        .map(|n| {
            (
                num(&n, "cx").unwrap_or(0.0),
                num(&n, "cy").unwrap_or(0.0),
                num(&n, "r").unwrap_or(0.0),
                n.attribute("fill").unwrap_or("").to_string(),
                num(&n, "opacity").unwrap_or(1.0),
            )
        })
        .collect()
}

fn figure<'a>(r: &'a airgem_runner::report::Report, name: &str) -> &'a FigureFile {
    r.figures.iter().find(|f| f.name == name).unwrap()
}

fn spread(v: &[f64]) -> f64 {
    let m = v.iter().sum::<f64>() / v.len() as f64;
    (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / v.len() as f64).sqrt()
}

/// Shots drawn in fig5's left panel (x < 760 px): circles of radius `r`
/// that are not legend swatches (grey) or q* (radius 6).
fn left_shots(svg: &Path, r: f64) -> Vec<(f64, f64, String, f64)> {
    svg_circles(svg)
        .into_iter()
        .filter(|c| c.0 < 760.0 && c.2 == r && c.3 != "#6E6E6E")
        .map(|c| (c.0, c.1, c.3, c.4))
        .collect()
}

/// Noise on c_o and c_a only, subset ["c_o", "c_a"]: a 2-D view with the
/// tangent line, and the shots spread over it (they used to pile on the q*
/// dot of a (kappa_o, kappa_a, y_p0) view).
#[test]
fn a_two_component_subset_draws_a_2d_view_with_the_shots_spread() {
    let mut sigma = [0.0; 7];
    sigma[1] = 1e-3;
    sigma[3] = 1e-3;
    let fx = Fixture::with_noise(sigma, Some(vec!["c_o", "c_a"]));
    let out = build_out("subset-2", &fx);
    let r = report(&out).unwrap();
    let f4 = figure(&r, "fig4_gem_plane");
    let f5 = figure(&r, "fig5_shots");
    assert!(
        f4.title.contains("tangent line") && f4.title.contains("(c_O, c_A)"),
        "{}",
        f4.title
    );
    assert!(f5.title.contains("(c_O, c_A)"), "{}", f5.title);
    let texts: Vec<String> = svg_texts(&f5.svg).into_iter().map(|t| t.text).collect();
    assert!(texts.iter().any(|t| t.contains("Δc_O")) && texts.iter().any(|t| t.contains("Δc_A")));
    assert!(
        !texts
            .iter()
            .any(|t| t.contains("Δκ_O") || t.contains("Δy_P0")),
        "{texts:?}"
    );
    let pts = left_shots(&f5.svg, 3.0);
    assert!(pts.len() >= 140, "{} shots drawn", pts.len());
    let xs: Vec<f64> = pts.iter().map(|p| p.0).collect();
    let ys: Vec<f64> = pts.iter().map(|p| p.1).collect();
    assert!(
        spread(&xs) > 20.0 && spread(&ys) > 20.0,
        "the shots pile up: {} {}",
        spread(&xs),
        spread(&ys)
    );
    let md = String::from_utf8(read(&r.markdown)).unwrap();
    assert!(
        md.contains("tangent line of the goal-equivalent manifold"),
        "report.md"
    );
}

#[test]
fn a_one_component_subset_draws_no_plane_and_says_why() {
    let mut sigma = [0.0; 7];
    sigma[0] = 1e-4;
    let fx = Fixture::with_noise(sigma, None);
    let out = build_out("subset-1", &fx);
    let r = report(&out).unwrap();
    let why = "one perturbed component: the GEM is the point q*, there is no plane";
    for name in ["fig4_gem_plane", "fig5_shots"] {
        let f = figure(&r, name);
        assert!(
            f.notes.iter().any(|n| n.contains(why)),
            "{name}: {:?}",
            f.notes
        );
        let texts: Vec<String> = svg_texts(&f.svg).into_iter().map(|t| t.text).collect();
        assert!(texts.iter().any(|t| t.contains(why)), "{name}: {texts:?}");
    }
    // The strip of y_final is still drawn.
    assert!(left_shots(&figure(&r, "fig5_shots").svg, 2.0).is_empty());
    let strip = svg_circles(&figure(&r, "fig5_shots").svg)
        .into_iter()
        .filter(|c| c.0 > 760.0 && c.2 == 2.0)
        .count();
    assert!(strip >= 140, "{strip}");
    let md = String::from_utf8(read(&r.markdown)).unwrap();
    assert!(md.contains(why));
}

/// The three components of largest |g_s,i| in task order, computed from
/// the experiment's own geometry.
fn most_sensitive(exp: &Experiment) -> Vec<&'static str> {
    let g = exp.line();
    let mut idx: Vec<usize> = (0..g.subset.len()).collect();
    idx.sort_by(|&a, &b| {
        g.scaled_gradient[b]
            .abs()
            .total_cmp(&g.scaled_gradient[a].abs())
    });
    let mut top: Vec<_> = idx[..3].iter().map(|&i| g.subset[i]).collect();
    top.sort();
    top.iter().map(|c| c.name()).collect()
}

fn symbols(names: &[&str]) -> String {
    let sym = |n: &str| match n {
        "kappa_o" => "κ_O",
        "c_o" => "c_O",
        "kappa_a" => "κ_A",
        "c_a" => "c_A",
        "theta_o0" => "θ_O0",
        "theta_a0" => "θ_A0",
        _ => "y_P0",
    };
    format!(
        "({})",
        names.iter().map(|n| sym(n)).collect::<Vec<_>>().join(", ")
    )
}

/// Every x-axis tick label of fig6 lies inside its own panel (kappa_a's
/// "0.015" used to be cut at the panel's right edge).
fn assert_ticks_inside_panels(svg: &Path, width: f64, cols: f64) {
    let pw = width / cols;
    for t in svg_texts(svg) {
        if t.anchor != "middle" || t.text.is_empty() || t.text.parse::<f64>().is_err() {
            continue;
        }
        // DejaVu Sans digits are 0.64 em wide.
        let half = 0.32 * t.size * t.text.chars().count() as f64;
        let (a, b) = ((t.x - half) / pw, (t.x + half) / pw);
        assert_eq!(
            a.floor(),
            b.floor(),
            "tick {:?} at x = {} crosses a panel edge",
            t.text,
            t.x
        );
    }
}

#[test]
fn a_larger_subset_draws_the_most_sensitive_three_or_the_named_ones() {
    // Sigmas of 5e-3 make the stiffness axes span ±0.015 (3σ).
    let fx = Fixture::with_noise([5e-3, 5e-3, 5e-3, 5e-3, 5e-3, 5e-3, 5e-3], None);
    let out = build_out("subset-7", &fx);
    let exp = fixture_experiment(&fx);
    let top = most_sensitive(&exp);
    let r = report(&out).unwrap();
    let f4 = figure(&r, "fig4_gem_plane");
    assert!(f4.title.contains(&symbols(&top)), "{} vs {top:?}", f4.title);
    let md = String::from_utf8(read(&r.markdown)).unwrap();
    assert!(md.contains("three of largest scaled sensitivity"));
    // Figure 6: 7 components, y_final and u·n fill the 3 x 3 grid, and no
    // tick label is cut.
    let f6 = figure(&r, "fig6_histograms");
    let texts: Vec<String> = svg_texts(&f6.svg).into_iter().map(|t| t.text).collect();
    assert!(
        texts
            .iter()
            .any(|t| t.contains("u·n, the shots' normal component")),
        "{texts:?}"
    );
    assert!(texts.iter().any(|t| t.contains("injected noise")));
    assert_ticks_inside_panels(&f6.svg, f6.width as f64, 3.0);

    // report.gem_view names three others (given out of task order).
    let mut named: Vec<&str> = NAMES
        .iter()
        .copied()
        .filter(|n| !top.contains(n))
        .take(3)
        .collect();
    let in_task_order = symbols(&named);
    named.reverse();
    let fx = Fixture {
        report: Some(json!({"gem_view": named})),
        ..fx
    };
    let out = build_out("subset-7-named", &fx);
    let r = report(&out).unwrap();
    let f4 = figure(&r, "fig4_gem_plane");
    assert!(
        f4.title.contains(&in_task_order),
        "{} vs {in_task_order}",
        f4.title
    );
    let md = String::from_utf8(read(&r.markdown)).unwrap();
    assert!(md.contains("`report.gem_view` names these three"));
}

fn manifest_with(report: serde_json::Value) -> Result<Manifest, String> {
    let m = json!({
        "name": "v",
        "noise": {"sigma": {"kappa_o": 1e-4, "c_o": 1e-4, "kappa_a": 1e-4, "y_p0": 1e-4}},
        "levels": [1.0],
        "shots": 10,
        "seed": 1,
        "subset": ["kappa_o", "c_o", "kappa_a", "y_p0"],
        "report": report,
    });
    Manifest::parse(&m.to_string()).map_err(|e| e.to_string())
}

#[test]
fn gem_view_is_validated_and_not_part_of_the_identity() {
    for (report, path, what) in [
        (
            json!({"gem_view": ["kappa_o", "c_o"]}),
            "report.gem_view",
            "exactly 3",
        ),
        (
            json!({"gem_view": ["kappa_o", "c_o", "kappa_a", "y_p0"]}),
            "report.gem_view",
            "got 4",
        ),
        (
            json!({"gem_view": ["kappa_o", "nope", "y_p0"]}),
            "report.gem_view[1]",
            "nope",
        ),
        (
            json!({"gem_view": ["kappa_o", "c_o", "kO"]}),
            "report.gem_view[2]",
            "listed twice",
        ),
        (
            json!({"gem_view": ["c_a", "c_o", "kappa_a"]}),
            "report.gem_view[0]",
            "not in the subset",
        ),
        (
            json!({"gem_view": "kappa_o"}),
            "report.gem_view",
            "sequence",
        ),
        (json!({"view": ["kappa_o"]}), "report.view", "unknown field"),
    ] {
        let e = manifest_with(report.clone()).unwrap_err();
        assert!(
            e.contains(&format!("manifest field '{path}'")) && e.contains(what),
            "{report}: {e}"
        );
    }
    let plain = manifest_with(json!({})).unwrap();
    let named = manifest_with(json!({"gem_view": ["y_p0", "kappa_o", "c_o"]})).unwrap();
    use airgem_core::task::Component::*;
    assert_eq!(
        named.report.gem_view,
        Some([KappaO.index(), CO.index(), YP0.index()]),
        "task order"
    );
    assert_eq!(plain.report.gem_view, None);
    assert_eq!(named.identity_hash(), plain.identity_hash());
    assert_eq!(named.hash(), plain.hash());
    assert_ne!(named.canonical_text(), plain.canonical_text());
    assert!(
        !plain.canonical_text().contains("report"),
        "no section when unset"
    );
    assert_eq!(Manifest::parse(&named.canonical_text()).unwrap(), named);
    assert!(plain.extension_to(&named).is_ok());
}

/// Every SVG of a report and report.md, as text.
fn report_texts(r: &airgem_runner::report::Report) -> Vec<(String, String)> {
    let mut v = vec![(
        "report.md".to_string(),
        String::from_utf8(read(&r.markdown)).unwrap(),
    )];
    for f in &r.figures {
        let texts: Vec<String> = svg_texts(&f.svg).into_iter().map(|t| t.text).collect();
        v.push((f.name.clone(), texts.join("\n")));
    }
    v
}

#[test]
fn partial_data_is_labelled_in_the_title_and_on_every_figure() {
    let out = build_out("partial", &Fixture::two_levels());
    let complete = report(&out).unwrap();
    assert!(!complete.coverage.is_partial());
    for (name, text) in report_texts(&complete) {
        assert!(!text.contains("PARTIAL"), "{name}");
    }
    let json: serde_json::Value = serde_json::from_slice(&read(&complete.record)).unwrap();
    assert_eq!(json["partial"], json!(false));

    // 150 shots per level in parts of 60, 60, 30: one part of level 1 gone.
    std::fs::remove_file(out.join("shots/level=1/part-00001.parquet")).unwrap();
    let r = report(&out).unwrap();
    assert!(r.coverage.is_partial());
    assert_eq!((r.coverage.present, r.coverage.planned), (240, 300));
    let md = String::from_utf8(read(&r.markdown)).unwrap();
    assert!(
        md.starts_with("# airgem report: table3-thesis (PARTIAL: 240 of 300 shots)"),
        "{}",
        &md[..100]
    );
    let html = String::from_utf8(read(&r.html)).unwrap();
    assert!(
        html.contains("<title>airgem report: table3-thesis (PARTIAL: 240 of 300 shots)</title>")
    );
    assert_eq!(r.figures.len(), THESIS_FIGURES.len() + SWEEP_FIGURES.len());
    for (name, text) in report_texts(&r).into_iter().skip(1) {
        assert!(
            text.contains("PARTIAL (240 of 300 shots)"),
            "{name} has no PARTIAL label"
        );
    }
    for f in &r.figures {
        let (_, h, _) = png_stats(&f.png);
        assert_eq!(h, f.height, "{}", f.name);
    }
    let json: serde_json::Value = serde_json::from_slice(&read(&r.record)).unwrap();
    assert_eq!(json["partial"], json!(true));
    assert_eq!(json["shots_present"], json!(240));
}

#[test]
fn report_state_follows_the_parts_on_disk() {
    let fx = Fixture::two_levels();
    let exp = fixture_experiment(&fx);
    let chunks = all_chunks(&exp);
    let out = fresh_dir(TMP, "state");
    // Every part but the last, as an interrupted run leaves it.
    write_chunks(&out, &fx, &exp, &chunks[..chunks.len() - 1]);
    assert_eq!(report_state(&out).unwrap(), ReportState::Absent);
    let r = report(&out).unwrap();
    assert!(r.coverage.is_partial());
    assert_eq!(report_state(&out).unwrap(), ReportState::Current);
    let rec: ReportRecord = serde_json::from_slice(&read(&r.record)).unwrap();
    assert_eq!(rec.parts_digest, r.parts_digest);
    let ds = Dataset::open(&out).unwrap();
    assert_eq!(
        rec.parts_digest,
        airgem_runner::store::summarized_parts_digest(&ds).unwrap()
    );

    // The run is resumed and adds the last part.
    write_chunks(&out, &fx, &exp, &chunks[chunks.len() - 1..]);
    assert_eq!(report_state(&out).unwrap(), ReportState::Stale);
    let text = airgem_runner::cli::write_report(&out, None).unwrap();
    assert!(
        text.starts_with("report: the previous report was drawn from other parts"),
        "{text}"
    );
    assert_eq!(report_state(&out).unwrap(), ReportState::Current);
    let text = airgem_runner::cli::write_report(&out, None).unwrap();
    assert!(!text.contains("previous report"), "{text}");

    // A part is deleted.
    std::fs::remove_file(out.join("shots/level=0/part-00002.parquet")).unwrap();
    assert_eq!(report_state(&out).unwrap(), ReportState::Stale);
    report(&out).unwrap();
    assert_eq!(report_state(&out).unwrap(), ReportState::Current);

    // A report without its record (an older engine, or interrupted).
    std::fs::remove_file(out.join(REPORT_RECORD)).unwrap();
    assert_eq!(report_state(&out).unwrap(), ReportState::Unrecorded);
    std::fs::write(out.join(REPORT_RECORD), "{").unwrap();
    assert_eq!(report_state(&out).unwrap(), ReportState::Unrecorded);
    report(&out).unwrap();
    std::fs::remove_file(out.join("report.html")).unwrap();
    assert_eq!(report_state(&out).unwrap(), ReportState::Stale);
}

#[test]
fn figure_fixes_are_in_the_drawings() {
    let out = build_out("fixes", &Fixture::two_levels());
    let r = report(&out).unwrap();

    // fig2 names its time span; it does not claim to reach rest.
    let f2: Vec<String> = svg_texts(&figure(&r, "fig2_angles").svg)
        .into_iter()
        .map(|t| t.text)
        .collect();
    assert!(f2.iter().any(|t| t.contains("over 3 s")), "{f2:?}");
    assert!(!f2.iter().any(|t| t.contains("to rest")));

    // fig3: axes fitted to the circle of r_P = 0.4466 m, the path and the
    // arm (they used to run to -1 m); the arm's links are drawn.
    let f3 = svg_texts(&figure(&r, "fig3_mallet_path").svg);
    let ticks: Vec<f64> = f3
        .iter()
        .filter_map(|t| t.text.parse::<f64>().ok())
        .collect();
    let low = ticks.iter().copied().fold(f64::INFINITY, f64::min);
    assert!(low > -0.65, "fig3's axes reach {low} m");
    assert!(f3.iter().any(|t| t.text.contains("the arm at the strike")));

    // fig5: translucent shots in several goal-error colours, with a colour
    // bar; the f(q*) line drawn over the mean line.
    let f5 = &figure(&r, "fig5_shots").svg;
    let pts = left_shots(f5, 2.0);
    assert!(pts.len() > 100);
    assert!(pts.iter().all(|p| p.3 < 1.0), "opaque shots");
    let mut fills: Vec<&str> = pts.iter().map(|p| p.2.as_str()).collect();
    fills.sort();
    fills.dedup();
    assert!(fills.len() >= 10, "{} colours", fills.len());
    let texts: Vec<String> = svg_texts(f5).into_iter().map(|t| t.text).collect();
    assert!(
        texts.iter().any(|t| t.contains("goal error y_final − y_T")),
        "no colour bar"
    );
    let doc_text = read_text(f5);
    let doc = roxmltree::Document::parse(&doc_text).unwrap();
    let lines: Vec<Polyline> = doc
        .descendants()
        .filter(|n| n.tag_name().name() == "polyline")
        .enumerate()
        .map(|(i, n)| {
            let pts = n
                .attribute("points")
                .unwrap_or("")
                .split_whitespace()
                .filter_map(|p| {
                    let (x, y) = p.split_once(',')?;
                    Some((x.parse().ok()?, y.parse().ok()?))
                })
                .collect();
            (i, n.attribute("stroke").unwrap_or("").to_string(), pts)
        })
        .collect();
    let (i_mean, _, mean_pts) = lines
        .iter()
        .find(|(_, c, p)| {
            c == "#0072B2" && p.len() == 2 && p[0].0 > 800.0 && (p[1].0 - p[0].0).abs() > 300.0
        })
        .expect("the mean line");
    let y_mean = mean_pts[0].1;
    assert!(
        lines.iter().any(|(i, c, p)| i > i_mean
            && c == "#D55E00"
            && p.iter().all(|q| q.0 > 800.0 && (q.1 - y_mean).abs() < 40.0)),
        "the dashed f(q*) line is not drawn over the mean line"
    );
}

#[test]
fn shot_index_ticks_are_whole_numbers() {
    let fx = Fixture {
        levels: vec![1.0],
        shots: 10_001,
        chunk: 10_001,
        ..Fixture::two_levels()
    };
    let out = build_out("ticks", &fx);
    let r = report(&out).unwrap();
    let texts: Vec<String> = svg_texts(&figure(&r, "fig5_shots").svg)
        .into_iter()
        .map(|t| t.text)
        .collect();
    assert!(texts.iter().any(|t| t == "10000"), "{texts:?}");
    assert!(!texts.iter().any(|t| t == "1e4"), "{texts:?}");
}

#[test]
fn sweep_failures_is_drawn_only_when_a_shot_failed_and_the_text_says_so() {
    // With failures (every 29th shot): drawn, with its paragraph.
    let with = build_out("failures-drawn", &Fixture::two_levels());
    let r = report(&with).unwrap();
    assert!(r.figures.iter().any(|f| f.name == "sweep_failures"));
    let md = read_text(&r.markdown);
    assert!(!md.contains("No shot failed"));
    check_svg_has_text(
        &with.join("figures/sweep_failures.svg"),
        "no_strike / shots on disk",
    );

    // Without: not drawn, the text says why, and the figure an earlier
    // report left in the folder is removed (it would look current).
    let without = build_out(
        "failures-absent",
        &Fixture {
            kind: Shots::AllOk,
            ..Fixture::two_levels()
        },
    );
    std::fs::create_dir_all(without.join("figures")).unwrap();
    for ext in ["png", "svg"] {
        std::fs::copy(
            with.join(format!("figures/sweep_failures.{ext}")),
            without.join(format!("figures/sweep_failures.{ext}")),
        )
        .unwrap();
    }
    let r = report(&without).unwrap();
    assert!(!r.figures.iter().any(|f| f.name == "sweep_failures"));
    for ext in ["png", "svg"] {
        assert!(!without
            .join(format!("figures/sweep_failures.{ext}"))
            .exists());
    }
    assert_eq!(
        r.skipped,
        ["sweep_failures not drawn: no shot failed at any level (all 300 shots on disk have status ok), so every failed fraction is 0"]
    );
    let md = read_text(&r.markdown);
    assert!(md.contains("No shot failed at any level: all 300 shots on disk have status ok."));
    assert!(
        md.contains("## Not drawn\n\n- sweep_failures not drawn"),
        "{md}"
    );
    assert!(!md.contains("figures/sweep_failures"));
    assert_eq!(report_state(&without).unwrap(), ReportState::Current);
    // Both reports keep one notation per table and visible intervals.
    crate::report_numbers::check_tables(&md, "no failures");
    crate::report_numbers::check_tables(&read_text(&with.join("report.md")), "failures");
}

fn check_svg_has_text(p: &Path, want: &str) {
    let t: Vec<String> = svg_texts(p).into_iter().map(|t| t.text).collect();
    assert!(t.iter().any(|x| x.contains(want)), "{}: {t:?}", p.display());
}

#[test]
fn two_noisy_components_say_once_what_dvz_of_no_synergy_is() {
    // k = 2: ½ ln(k − 1) = 0, and the text must not also say "not 0".
    let mut sigma = [0.0; 7];
    sigma[0] = 1e-4;
    sigma[2] = 1e-4;
    let fx = Fixture {
        levels: vec![1.0, 10.0],
        ..Fixture::with_noise(sigma, Some(vec!["kappa_o", "kappa_a"]))
    };
    let r = report(&build_out("two-noisy", &fx)).unwrap();
    let md = read_text(&r.markdown);
    // The UCM paragraph and the sweep_dv paragraph.
    assert_eq!(md.matches("which is 0 here (k = 2)").count(), 2, "{md}");
    assert!(!md.contains("not 0"), "{md}");
    // Three components: the no-synergy value is ½ ln 2, not 0.
    let r = report(&build_out("three-noisy", &Fixture::two_levels())).unwrap();
    let md = read_text(&r.markdown);
    assert_eq!(
        md.matches("½ ln(k − 1) = 0.3466 here (k = 3), so that value, not 0, means no synergy")
            .count(),
        2,
        "{md}"
    );
}
