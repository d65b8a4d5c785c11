//! The report on results directories written by the real `airgem run`
//! (single run, two shards, and a resumed run), to keep the reader in step
//! with the writer's format.

use airgem_runner::cli::commands::run::{run, RunArgs};
use airgem_runner::report::{report, SWEEP_FIGURES, THESIS_FIGURES};
use std::path::{Path, PathBuf};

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

fn fresh_dir(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("report-real-run")
        .join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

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

/// report.md, report.html and every SVG of a report, by file name.
fn outputs(out: &Path) -> Vec<(String, Vec<u8>)> {
    let r = report(out).unwrap();
    let mut v = vec![
        ("report.md".to_string(), std::fs::read(&r.markdown).unwrap()),
        ("report.html".to_string(), std::fs::read(&r.html).unwrap()),
    ];
    for f in &r.figures {
        v.push((format!("{}.svg", f.name), std::fs::read(&f.svg).unwrap()));
    }
    v
}

#[test]
fn real_runs_give_identical_reports_however_written() {
    let base = fresh_dir("base");
    let manifest = base.join("manifest-in.json");
    std::fs::write(&manifest, MANIFEST).unwrap();

    let single = base.join("single");
    airgem_run(&manifest, &single, None);
    let r = report(&single).unwrap();
    assert_eq!(r.levels, 3);
    assert_eq!(r.level, 1, "median of three levels");
    let names: Vec<&str> = r.figures.iter().map(|f| f.name.as_str()).collect();
    let expected: Vec<&str> = THESIS_FIGURES
        .iter()
        .chain(&SWEEP_FIGURES)
        .copied()
        .collect();
    assert_eq!(names, expected);
    let md = std::fs::read_to_string(&r.markdown).unwrap();
    assert!(md.contains("report-real-run") && md.contains("| model | thesis |"));
    let reference = outputs(&single);

    // Two shards into one directory, in reverse order.
    let sharded = base.join("sharded");
    airgem_run(&manifest, &sharded, Some((1, 2)));
    airgem_run(&manifest, &sharded, Some((0, 2)));
    // Shards write no summary.parquet: the report computes its summary
    // table from the verified parts itself.
    assert!(!sharded.join("summary.parquet").exists());
    assert_eq!(outputs(&sharded), reference, "sharded run");

    // A run that lost a chunk and was resumed.
    let resumed = base.join("resumed");
    airgem_run(&manifest, &resumed, None);
    std::fs::remove_file(resumed.join("shots/level=1/part-00001.parquet")).unwrap();
    airgem_run(&manifest, &resumed, None);
    assert_eq!(outputs(&resumed), reference, "resumed run");
}

/// `airgem run experiments/thesis-fig5.json` (the binary, with its default
/// report step) writes every thesis figure as a non-blank PNG and an SVG of
/// the same stated size, and the report that names them.
#[test]
fn thesis_fig5_run_writes_every_figure() {
    let out = fresh_dir("thesis-fig5").join("out");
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
    // One level only: the sweep plots are skipped, not drawn blank.
    for name in SWEEP_FIGURES {
        assert!(!out.join("figures").join(format!("{name}.png")).exists());
    }
}
