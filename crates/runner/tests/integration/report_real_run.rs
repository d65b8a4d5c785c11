//! The report on results directories written by the real `airgem run`
//! (single run, two shards, and a resumed run), to keep the reader in step
//! with the writer's format.

use airgem_runner::cli::{run_command as run, RunArgs};
use airgem_runner::report::{report, SWEEP_FIGURES, THESIS_FIGURES};
use std::path::Path;

use crate::common::{fresh_dir, level_files, read_text, report_outputs};

/// The folder of this file's results folders, under cargo's temporary one.
const TMP: &str = "report-real-run";

const MANIFEST: &str = r#"{
  "name": "report-real-run",
  "model": "thesis",
  "q_star": {"kappa_o": 10.0, "c_o": 5.0, "kappa_a": 10.0, "c_a": 5.0, "theta_o0": 0.7227, "theta_a0": -1.4454, "y_p0": 0.4466},
  "noise": {"distribution": "gaussian", "sigma": {"kappa_o": 1e-4, "kappa_a": 1e-4, "y_p0": 1e-4}},
  "levels": [1.0, 10.0, 100.0],
  "shots": 60,
  "seed": 4,
  "scale": "unit",
  "subset": ["kappa_o", "kappa_a", "y_p0"],
  "chunk": 20
}"#;

fn airgem_run(manifest: &Path, out: &Path, shard: Option<(u64, u64)>) {
    run(&RunArgs {
        manifest: Some(manifest.to_path_buf()),
        out: Some(out.to_path_buf()),
        threads: Some(1),
        shard,
        quiet: true,
        no_report: true,
    })
    .unwrap_or_else(|e| panic!("airgem run failed: {e}"));
}

#[test]
fn real_runs_give_identical_reports_however_written() {
    let base = fresh_dir(TMP, "base");
    let manifest = base.join("manifest-in.json");
    std::fs::write(&manifest, MANIFEST).unwrap();

    let single = base.join("single");
    airgem_run(&manifest, &single, None);
    let r = report(&single).unwrap();
    assert_eq!(r.levels, 3);
    assert_eq!(r.level, 1, "median of three levels");
    let names: Vec<&str> = r.figures.iter().map(|f| f.name.as_str()).collect();
    // No shot of this run fails: `sweep_failures` would be an empty
    // frame, so it is not drawn and the report says why.
    let expected: Vec<&str> = THESIS_FIGURES
        .iter()
        .chain(&SWEEP_FIGURES)
        .copied()
        .filter(|n| *n != "sweep_failures")
        .collect();
    assert_eq!(names, expected);
    let md = std::fs::read_to_string(&r.markdown).unwrap();
    assert!(
        md.contains("- sweep_failures not drawn: no shot failed at any level (all 180 shots on disk have status ok)"),
        "{md}"
    );
    assert!(md.contains("report-real-run") && md.contains("| model | thesis |"));
    let reference = report_outputs(&single);

    // Two shards into one directory, in reverse order.
    let sharded = base.join("sharded");
    airgem_run(&manifest, &sharded, Some((1, 2)));
    airgem_run(&manifest, &sharded, Some((0, 2)));
    // Shards write no summary.parquet: the report computes its summary
    // table from the verified parts itself.
    assert!(!sharded.join("summary.parquet").exists());
    assert_eq!(report_outputs(&sharded), reference, "sharded run");

    // A run that lost a chunk and was resumed.
    let resumed = base.join("resumed");
    airgem_run(&manifest, &resumed, None);
    std::fs::remove_file(resumed.join("shots/level=1/part-00001.parquet")).unwrap();
    airgem_run(&manifest, &resumed, None);
    assert_eq!(report_outputs(&resumed), reference, "resumed run");
}

/// `airgem run experiments/thesis-fig5.json` (the binary, with its default
/// report step) writes every thesis figure as a non-blank PNG and an SVG of
/// the same stated size, and the report that names them.
#[test]
fn thesis_fig5_run_writes_every_figure() {
    let out = fresh_dir(TMP, "thesis-fig5").join("out");
    let manifest = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../experiments/thesis-fig5.json");
    let status = std::process::Command::new(env!("CARGO_BIN_EXE_airgem"))
        .arg("run")
        .arg(&manifest)
        .arg("--out")
        .arg(&out)
        .arg("--quiet")
        .output()
        .unwrap();
    assert!(
        status.status.success(),
        "{}",
        String::from_utf8_lossy(&status.stderr)
    );
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    for name in THESIS_FIGURES {
        let png_path = out.join("figures").join(format!("{name}.png"));
        let decoder = png::Decoder::new(std::fs::File::open(&png_path).unwrap());
        let mut reader = decoder.read_info().unwrap();
        let mut buf = vec![0; reader.output_buffer_size()];
        let info = reader.next_frame(&mut buf).unwrap();
        let data = &buf[..info.buffer_size()];
        let n = data.len() as f64;
        let mean = data.iter().map(|b| f64::from(*b)).sum::<f64>() / n;
        let var = data
            .iter()
            .map(|b| (f64::from(*b) - mean).powi(2))
            .sum::<f64>()
            / n;
        assert!(var > 50.0, "{name}.png looks blank (variance {var})");
        let svg = std::fs::read_to_string(out.join("figures").join(format!("{name}.svg"))).unwrap();
        let doc = roxmltree::Document::parse(&svg).unwrap();
        let root = doc.root_element();
        assert_eq!(root.tag_name().name(), "svg");
        assert_eq!(
            root.attribute("width"),
            Some(info.width.to_string().as_str()),
            "{name}"
        );
        assert_eq!(
            root.attribute("height"),
            Some(info.height.to_string().as_str()),
            "{name}"
        );
        assert!(
            md.contains(name) && html.contains(name),
            "{name} not in the report"
        );
    }
    // The summary's warnings (a shot on another piece of the thesis
    // model's f) are in the report too, under their own heading.
    let summary = std::fs::read_to_string(out.join("summary.md")).unwrap();
    let warned: Vec<&str> = summary
        .lines()
        .filter_map(|l| l.strip_prefix("* level "))
        .collect();
    assert!(!warned.is_empty(), "{summary}");
    assert!(md.contains("## Warnings") && html.contains("<h2>Warnings</h2>"));
    for w in warned {
        assert!(md.contains(&format!("- level {w}")), "{w}");
    }
    // That shot's jump (0.028 m, some 200 σ) no longer squeezes the rest:
    // the y_final axes of Figures 5 and 6 show the bulk and say so.
    assert!(
        read_text(&out.join("figures/fig5_shots.svg")).contains("1 shot(s) beyond the axis"),
        "fig5"
    );
    assert!(md.contains("values lie beyond the axis"), "fig6 note");
    // One level only: the sweep plots are skipped, not drawn blank.
    for name in SWEEP_FIGURES {
        assert!(!out.join("figures").join(format!("{name}.png")).exists());
    }
}

/// A thesis-model run with four components in the GEM subset, and
/// optionally a `report` section.
fn four_component_manifest(report: Option<serde_json::Value>) -> String {
    let mut m = serde_json::json!({
        "name": "gem-view",
        "model": "thesis",
        "noise": {"sigma": {"kappa_o": 1e-4, "c_o": 1e-4, "kappa_a": 1e-4, "y_p0": 1e-4}},
        "levels": [1.0],
        "shots": 40,
        "seed": 5,
        "scale": "unit",
        "chunk": 20
    });
    if let Some(r) = report {
        m["report"] = r;
    }
    m.to_string()
}

/// The per-level summary section of report.md.
fn summary_section(md: &str) -> &str {
    let a = md.find("## Summary per level").unwrap();
    let b = md.find("## Figures").unwrap();
    &md[a..b]
}

/// `report.gem_view` is presentation: adding it to the manifest of an
/// existing folder resumes it without recomputing a part, and the report
/// then draws the named components from the same data.
#[test]
fn changing_the_gem_view_resumes_and_reports_the_same_data() {
    let base = fresh_dir(TMP, "gem-view");
    let out = base.join("out");
    let plain = base.join("plain.json");
    std::fs::write(&plain, four_component_manifest(None)).unwrap();
    airgem_run(&plain, &out, None);
    let before = level_files(&out);
    let r = report(&out).unwrap();
    let md_before = std::fs::read_to_string(&r.markdown).unwrap();
    let fig4 = r
        .figures
        .iter()
        .find(|f| f.name == "fig4_gem_plane")
        .unwrap();
    // Of four components, the three of largest scaled sensitivity; not
    // the three named below.
    assert!(fig4.title.contains("GEM tangent plane"), "{}", fig4.title);
    assert!(!fig4.title.contains("(κ_O, c_O, y_P0)"), "{}", fig4.title);

    let named = base.join("named.json");
    let view = serde_json::json!({"gem_view": ["kappa_o", "c_o", "y_p0"]});
    std::fs::write(&named, four_component_manifest(Some(view))).unwrap();
    let text = run(&RunArgs {
        manifest: Some(named.clone()),
        out: Some(out.clone()),
        threads: Some(1),
        shard: None,
        quiet: true,
        no_report: true,
    })
    .unwrap();
    assert!(text.contains("wrote 0 files"), "{text}");
    assert_eq!(level_files(&out), before, "the parts changed");
    let stored = std::fs::read_to_string(out.join("manifest.json")).unwrap();
    assert!(stored.contains("gem_view"), "the record keeps the new view");
    let r2 = report(&out).unwrap();
    let fig4 = r2
        .figures
        .iter()
        .find(|f| f.name == "fig4_gem_plane")
        .unwrap();
    assert!(fig4.title.contains("(κ_O, c_O, y_P0)"), "{}", fig4.title);
    assert_eq!(r2.parts_digest, r.parts_digest);
    let md_after = std::fs::read_to_string(&r2.markdown).unwrap();
    assert_eq!(summary_section(&md_after), summary_section(&md_before));
    assert!(md_after.contains("`report.gem_view` names these three"));
}

/// A bad `report.gem_view` is a manifest error: one line naming the field,
/// exit code 2, nothing written.
#[test]
fn a_bad_gem_view_is_refused_with_exit_code_2() {
    let base = fresh_dir(TMP, "bad-gem-view");
    let manifest = base.join("bad.json");
    let view = serde_json::json!({"gem_view": ["kappa_o", "c_a", "y_p0"]});
    std::fs::write(&manifest, four_component_manifest(Some(view))).unwrap();
    let out = base.join("out");
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_airgem"))
        .arg("run")
        .arg(&manifest)
        .arg("--out")
        .arg(&out)
        .arg("--quiet")
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("manifest field 'report.gem_view[1]'")
            && stderr.contains("not in the subset"),
        "{stderr}"
    );
    assert_eq!(stderr.trim().lines().count(), 1, "{stderr}");
    assert!(!out.exists());
}
