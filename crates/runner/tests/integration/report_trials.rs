//! The report of a sequence experiment, end to end through the `airgem`
//! binary: small runs of a copy of `experiments/inter-trial.json` (3
//! controllers, 2 levels, 4 sequences of 120 trials, parts of 2 sequences)
//! and `airgem report` on them.

use crate::common::*;
use airgem_runner::report::{ReportRecord, TRIAL_FIGURES};
use std::path::{Path, PathBuf};

/// Sequences on disk in a complete small run: 3 controllers × 2 levels × 4.
const PLANNED: u64 = 24;

/// The small manifest, with noise `sigma` (the GEM subset follows it).
fn inter_trial_manifest(name: &str, sigma: serde_json::Value) -> serde_json::Value {
    let mut m = shipped_json("inter-trial.json");
    m["name"] = name.into();
    m["levels"] = serde_json::json!([1e-3, 2e-3]);
    m["noise"]["sigma"] = sigma;
    m["chunk"] = 2.into();
    let seq = &mut m["sequence"];
    seq["trials"] = 120.into();
    seq["sequences"] = 4.into();
    let three: Vec<serde_json::Value> = seq["controllers"].as_array().unwrap()[..3].to_vec();
    seq["controllers"] = three.into();
    m
}

fn default_sigma() -> serde_json::Value {
    serde_json::json!({"kappa_o": 1, "kappa_a": 1, "y_p0": 1})
}

/// Write `m` into a fresh directory and run it into `<dir>/out` with
/// `extra` arguments; panics if the run fails.
fn run_into_out(dir: &Path, m: &serde_json::Value, extra: &[&str]) -> PathBuf {
    let out = dir.join("out");
    run_ok(&write_manifest(dir, "manifest.json", m), &out, extra);
    out
}

/// `airgem report OUT`; panics if it fails. Returns its standard output.
fn report(out: &Path) -> String {
    let o = airgem(&["report", out.to_str().unwrap()]);
    assert!(o.status.success(), "report failed: {}", text(&o.stderr));
    text(&o.stdout)
}

fn record(out: &Path) -> ReportRecord {
    serde_json::from_slice(&read(&out.join("report.json"))).unwrap()
}

/// Every file of the report on disk (`figures/` and the documents), by
/// relative path, in name order.
fn report_files_on_disk(out: &Path) -> Vec<(String, Vec<u8>)> {
    let mut v: Vec<(String, Vec<u8>)> = std::fs::read_dir(out.join("figures"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .map(|p| {
            let name = format!("figures/{}", p.file_name().unwrap().to_string_lossy());
            (name, read(&p))
        })
        .collect();
    for f in ["report.md", "report.html", "report.json"] {
        v.push((f.to_string(), read(&out.join(f))));
    }
    v.sort();
    v
}

fn check_png(p: &Path) {
    let bytes = read(p);
    assert!(
        bytes.starts_with(b"\x89PNG\r\n\x1a\n"),
        "{} is not a PNG",
        p.display()
    );
    assert!(
        bytes.len() > 20_000,
        "{} is only {} bytes",
        p.display(),
        bytes.len()
    );
}

fn tmp() -> tempfile::TempDir {
    tempfile::tempdir().unwrap()
}

#[test]
fn a_sequence_run_reports_every_figure_with_its_paragraph() {
    let dir = tmp();
    let out = run_into_out(
        dir.path(),
        &inter_trial_manifest("seq-small", default_sigma()),
        &["--no-report", "--threads", "1"],
    );
    assert!(!out.join("report.md").exists());
    let listing = report(&out);
    let md = String::from_utf8(read(&out.join("report.md"))).unwrap();
    assert!(
        md.starts_with("# airgem report: seq-small\n"),
        "{}",
        &md[..80]
    );
    // The paragraph that opens each figure's text.
    let opening = [
        "Sequence 0 of each controller at level 0",
        "the lag-1 autocorrelation ρ and the error-correction slope",
        "DFA1 of δ_P (left) and t1 (right) at level 0",
        "Sequence 0's executed task vectors q_k − q*",
    ];
    for (name, para) in TRIAL_FIGURES.iter().zip(opening) {
        assert!(listing.contains(name), "{name} not listed:\n{listing}");
        check_png(&out.join(format!("figures/{name}.png")));
        let t = svg_text(&out.join(format!("figures/{name}.svg")));
        assert!(t.contains("level 0"), "{name}: {t}");
        assert!(
            md.contains(&format!("(figures/{name}.svg)")),
            "{name} not in report.md"
        );
        assert!(md.contains(para), "{name}: no paragraph");
    }
    // The controllers' table and the minimum-intervention reading.
    assert!(md.contains("| controller | law | γ_P | γ_T |"));
    assert!(md.contains("| mip | gem | 0.5 | 0 |"));
    assert!(md.contains("Minimum intervention (mip): δ_T wanders (α = "));
    assert!(!md.contains("PARTIAL"));
    let html = String::from_utf8(read(&out.join("report.html"))).unwrap();
    assert_eq!(html.matches("<svg").count(), TRIAL_FIGURES.len());
    let rec = record(&out);
    assert_eq!(
        (rec.shots_present, rec.shots_planned, rec.partial),
        (PLANNED, PLANNED, false)
    );
    assert_eq!(rec.level, 0);
    // Another level, and one that does not exist.
    let o = airgem(&["report", out.to_str().unwrap(), "--level", "1"]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    assert_eq!(record(&out).level, 1);
    let md = String::from_utf8(read(&out.join("report.md"))).unwrap();
    assert!(md.contains("Sequence 0 of each controller at level 1 (noise ×0.002)"));
    let o = airgem(&["report", out.to_str().unwrap(), "--level", "2"]);
    assert!(!o.status.success());
    assert!(
        text(&o.stderr).contains("level 2 does not exist"),
        "{}",
        text(&o.stderr)
    );
}

#[test]
fn the_report_is_byte_identical_redrawn_and_across_thread_counts() {
    let dir = tmp();
    let m = inter_trial_manifest("seq-identical", default_sigma());
    let one = run_into_out(&dir.path().join("one"), &m, &["--threads", "1"]);
    let first = report_files_on_disk(&one);
    report(&one);
    assert_eq!(
        report_files_on_disk(&one),
        first,
        "redrawing changed the report"
    );
    let two = run_into_out(&dir.path().join("two"), &m, &["--threads", "2"]);
    let second = report_files_on_disk(&two);
    assert_eq!(
        first.iter().map(|f| &f.0).collect::<Vec<_>>(),
        second.iter().map(|f| &f.0).collect::<Vec<_>>()
    );
    for (a, b) in first.iter().zip(&second) {
        assert!(a.1 == b.1, "{} differs between 1 and 2 threads", a.0);
    }
}

#[test]
fn a_missing_trial_part_makes_the_report_partial_on_every_figure() {
    let dir = tmp();
    let out = run_into_out(
        dir.path(),
        &inter_trial_manifest("seq-partial", default_sigma()),
        &["--threads", "1"],
    );
    assert!(!record(&out).partial);
    // Sequences 2 and 3 of controller mip at level 1.
    std::fs::remove_file(out.join("trials/controller=mip/level=1/part-00001.parquet")).unwrap();
    report(&out);
    let md = String::from_utf8(read(&out.join("report.md"))).unwrap();
    assert!(
        md.starts_with("# airgem report: seq-partial (PARTIAL: 22 of 24 sequences)"),
        "{}",
        &md[..100]
    );
    let html = String::from_utf8(read(&out.join("report.html"))).unwrap();
    assert!(
        html.contains("<title>airgem report: seq-partial (PARTIAL: 22 of 24 sequences)</title>")
    );
    for name in TRIAL_FIGURES {
        let t = svg_text(&out.join(format!("figures/{name}.svg")));
        assert!(
            t.contains("PARTIAL (22 of 24 sequences)"),
            "{name} has no banner"
        );
    }
    let rec = record(&out);
    assert_eq!(
        (rec.shots_present, rec.shots_planned, rec.partial),
        (22, PLANNED, true)
    );
}

#[test]
fn a_one_component_subset_gets_a_note_instead_of_the_gem_figure() {
    let dir = tmp();
    let out = run_into_out(
        dir.path(),
        &inter_trial_manifest("seq-point", serde_json::json!({"kappa_a": 1})),
        &["--threads", "1"],
    );
    let md = String::from_utf8(read(&out.join("report.md"))).unwrap();
    assert!(md.contains("## Not drawn"), "{md}");
    assert!(md.contains("- trials_gem skipped: one perturbed component: the GEM is the point q*"));
    assert!(!out.join("figures/trials_gem.png").exists());
    assert!(!out.join("figures/trials_gem.svg").exists());
    for name in &TRIAL_FIGURES[..3] {
        check_png(&out.join(format!("figures/{name}.png")));
    }
    let t = svg_text(&out.join("figures/trials_series.svg"));
    assert!(t.contains("there is no direction along the GEM"), "{t}");
}

#[test]
fn airgem_run_of_a_sequence_manifest_writes_the_report() {
    let dir = tmp();
    let out = run_into_out(
        dir.path(),
        &inter_trial_manifest("seq-run", default_sigma()),
        &["--threads", "1"],
    );
    for name in TRIAL_FIGURES {
        assert!(out.join(format!("figures/{name}.svg")).is_file(), "{name}");
    }
    assert!(out.join("report.md").is_file());
    assert!(out.join("report.html").is_file());
    assert_eq!(
        airgem_runner::report::report_state(&out).unwrap(),
        airgem_runner::report::ReportState::Current
    );
}

#[test]
fn sequence_tables_print_visible_intervals_and_count_their_comparisons() {
    use crate::report_numbers::{check_tables, tables};
    let dir = tmp();
    let out = run_into_out(
        dir.path(),
        &inter_trial_manifest("seq-numbers", default_sigma()),
        &["--threads", "1"],
    );
    let summary = read_text(&out.join("summary.md"));
    // 3 controllers × 2 levels: the goal error's 2 intervals, 4 in each
    // of the 4 coordinate tables (δ_P, δ_T, t1, t2), 2 gain biases.
    let n = check_tables(&summary, "summary.md");
    assert!(n >= 6 * (2 + 4 * 4 + 2), "{n} intervals");
    assert!(
        summary.contains("| mean goal error (mm) [95% CI] | predicted (mm) | std goal error (mm) [95% CI] | theory / expected (mm) |"),
        "{summary}"
    );
    // The file's total: every mark of every table.
    let marks = |rows: &[Vec<String>], m: char| -> usize {
        rows.iter().flatten().map(|c| c.matches(m).count()).sum()
    };
    let all = tables(&summary);
    let k: usize = all
        .iter()
        .map(|((_, r), _)| marks(r, '✓') + marks(r, '✗'))
        .sum();
    let x: usize = all.iter().map(|((_, r), _)| marks(r, '✗')).sum();
    assert!(
        summary.contains(&format!(
            "this file makes K = {k} ✓/✗ comparisons, {x} of them ✗; at 95%, about 0.05 × {k} = {:.1} would miss",
            0.05 * k as f64
        )),
        "{summary}"
    );
    // The mean goal error's note agrees with its ✗ (every controller
    // here has γ_P = 0.5 > 0).
    let ((header, rows), _) = all
        .iter()
        .find(|((h, _), _)| h.iter().any(|c| c == "predicted (mm)"))
        .unwrap();
    let col = header.iter().position(|c| c == "predicted (mm)").unwrap();
    let missed = rows.iter().filter(|r| r[col].ends_with('✗')).count();
    if missed > 0 {
        assert!(summary.contains(&format!("yet {missed} of 6 intervals exclude 0")));
        assert!(summary.contains("every controller draws the same noise"));
    } else {
        assert!(summary.contains("all 6 intervals hold it."), "{summary}");
    }
    // The report's tables, likewise, with the same note.
    let md = read_text(&out.join("report.md"));
    assert!(check_tables(&md, "report.md") >= 6 * 8, "report.md");
    assert!(md.contains("| mean goal error [mm] | pred. | std goal error [mm] | exp. |"));
    let note = summary
        .lines()
        .find(|l| l.starts_with("Mean goal error: "))
        .unwrap();
    assert!(md.contains(note), "{note}");
}

/// The filled marker centres of one colour in an SVG, left of `x_max`.
fn marker_centres(svg: &str, fill: &str, x_max: f64) -> Vec<(f64, f64)> {
    let doc = roxmltree::Document::parse(svg).unwrap();
    let num = |n: &roxmltree::Node, a: &str| -> f64 { n.attribute(a).unwrap().parse().unwrap() };
    doc.descendants()
        .filter(|n| n.attribute("fill") == Some(fill))
        .filter_map(|n| match n.tag_name().name() {
            "circle" => Some((num(&n, "cx"), num(&n, "cy"))),
            "rect" if n.attribute("width") == Some("8") => {
                Some((num(&n, "x") + 4.0, num(&n, "y") + 4.0))
            }
            "polygon" => {
                let p: Vec<(f64, f64)> = n
                    .attribute("points")
                    .unwrap()
                    .split_whitespace()
                    .map(|xy| {
                        let (x, y) = xy.split_once(',').unwrap();
                        (x.parse().unwrap(), y.parse().unwrap())
                    })
                    .collect();
                let k = p.len() as f64;
                Some((
                    p.iter().map(|q| q.0).sum::<f64>() / k,
                    p.iter().map(|q| q.1).sum::<f64>() / k,
                ))
            }
            _ => None,
        })
        .filter(|(x, _)| *x < x_max)
        .collect()
}

#[test]
fn coinciding_dfa_curves_and_gem_panels_stay_readable() {
    let dir = tmp();
    let out = run_into_out(
        dir.path(),
        &inter_trial_manifest("seq-figures", default_sigma()),
        &["--threads", "1"],
    );
    // trials_dfa: the three controllers share γ_P = 0.5, so their δ_P
    // curves (left panel) coincide; each must still show its own markers,
    // never one on top of another's.
    let svg = read_text(&out.join("figures/trials_dfa.svg"));
    let colours = ["#0072B2", "#E69F00", "#009E73"];
    let centres: Vec<Vec<(f64, f64)>> = colours
        .iter()
        .map(|c| marker_centres(&svg, c, 650.0))
        .collect();
    for (c, m) in colours.iter().zip(&centres) {
        assert!(m.len() >= 3, "{c}: {} markers", m.len());
    }
    for i in 0..3 {
        for j in 0..i {
            for p in &centres[i] {
                assert!(
                    centres[j]
                        .iter()
                        .all(|q| (p.0 - q.0).abs() + (p.1 - q.1).abs() > 1.0),
                    "{} and {} markers at {p:?}",
                    colours[i],
                    colours[j]
                );
            }
        }
    }
    // trials_gem: every panel on one scale, so each axis has one label
    // (with its power of ten) in all three panels.
    let t = svg_text(&out.join("figures/trials_gem.svg"));
    let labels: Vec<&str> = t.lines().filter(|l| l.starts_with('Δ')).collect();
    assert_eq!(labels.len(), 9, "{labels:?}");
    let mut distinct = labels.clone();
    distinct.sort();
    distinct.dedup();
    assert_eq!(distinct.len(), 3, "{distinct:?}");
}
