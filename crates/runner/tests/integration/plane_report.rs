//! The plane task's report on folders written by the real `airgem run`:
//! every figure it lists is on disk (PNG and SVG, embedded in the HTML),
//! its numbers are the summary's to the digits it prints, `status` tells
//! a current report from a changed one, `--level` picks the level and
//! refuses one out of range, and the text speaks of the plane's
//! quantities, not the line task's.

use airgem_runner::analysis::{summarize_dataset, LevelSummary, Summary};
use airgem_runner::report::{
    report, report_state, report_with, ReportError, ReportOptions, ReportState, PLANE_FIGURES,
    PLANE_REGIMES_FIGURE, PLANE_SWEEP_FIGURES,
};
use airgem_runner::store::Dataset;
use serde_json::{json, Value};
use std::path::{Path, PathBuf};

use crate::common::{
    airgem, assert_ok, fresh_dir, read, read_text, report_outputs, run_ok, s, svg_text,
    write_manifest,
};

/// The folder of this file's results folders, under cargo's temporary one.
const TMP: &str = "plane-report";

/// A plane sweep of three levels, 200 shots each, every component
/// perturbed, with `plane` constants.
fn manifest(name: &str, levels: Value, plane: Option<Value>) -> Value {
    let mut m = json!({
        "name": name,
        "goal": "plane",
        "solve": {"vary": ["kappa_a", "theta_o0"]},
        "target": [1.5, 5.0],
        "noise": {"sigma": {"kappa_o": 0.01, "c_o": 0.01, "kappa_a": 0.01, "c_a": 0.01,
                            "theta_o0": 0.01, "theta_a0": 0.01, "x_p0": 0.01, "y_p0": 0.01},
                  "relative": true},
        "levels": levels,
        "shots": 200,
        "seed": 11
    });
    if let Some(p) = plane {
        m["plane"] = p;
    }
    m
}

/// A side rail just beyond the target and contact friction: at q* the puck
/// bounces once and the contact sticks; at the largest level some shots
/// miss the rail, so the bounce count varies.
fn rails() -> Value {
    json!({"rails": {"x": [-0.6, 1.56], "y_max": 5.2}, "contact_friction": 0.3})
}

/// `airgem run` of `m` (with its report) into a fresh folder; the folder
/// and the run's standard output.
fn run_plane(dir: &str, m: &Value) -> (PathBuf, String) {
    let base = fresh_dir(TMP, dir);
    let path = write_manifest(&base, "plane.json", m);
    let out = base.join("out");
    let stdout = run_ok(&path, &out, &[]);
    (out, stdout)
}

fn levels_of(out: &Path) -> Vec<LevelSummary> {
    let ds = Dataset::open(out).unwrap();
    match summarize_dataset(&ds).unwrap() {
        Summary::Shots(l) => l,
        Summary::Trials(_) => panic!("a shot experiment"),
    }
}

/// The rows of the Markdown table whose header contains `header`, split
/// into cells.
fn table_rows(md: &str, header: &str) -> Vec<Vec<String>> {
    let mut lines = md
        .lines()
        .skip_while(|l| !(l.starts_with('|') && l.contains(header)));
    assert!(lines.next().is_some(), "no table with {header:?}");
    lines
        .skip(1)
        .take_while(|l| l.starts_with('|'))
        .map(|l| {
            l.trim_matches('|')
                .split('|')
                .map(|c| c.trim().to_string())
                .collect()
        })
        .collect()
}

/// `printed` is `value` to the `sig` significant digits it shows.
fn same_to_printed_digits(printed: &str, value: f64, sig: i32) {
    let p: f64 = printed
        .parse()
        .unwrap_or_else(|_| panic!("{printed:?} is not a number"));
    let e = value.abs().log10().floor() as i32;
    let half_ulp = 0.5 * 10f64.powi(e - sig + 1);
    assert!(
        (p - value).abs() <= half_ulp * (1.0 + 1e-9),
        "printed {printed}, summary {value}"
    );
}

#[test]
fn a_plane_run_draws_every_listed_figure_and_the_plane_text() {
    let (out, stdout) = run_plane(
        "rails",
        &manifest("plane-rails", json!([0.001, 0.05, 0.2]), Some(rails())),
    );
    let r = report(&out).unwrap();
    assert_eq!((r.levels, r.level), (3, 1), "the median level by default");
    let names: Vec<&str> = r.figures.iter().map(|f| f.name.as_str()).collect();
    let mut expected: Vec<&str> = PLANE_FIGURES.to_vec();
    expected.extend(PLANE_SWEEP_FIGURES);
    expected.push(PLANE_REGIMES_FIGURE);
    assert_eq!(
        names, expected,
        "the bounce count varies, so plane_regimes is drawn"
    );
    assert!(r.skipped.is_empty(), "{:?}", r.skipped);
    let html = read_text(&r.html);
    let md = read_text(&r.markdown);
    for f in &r.figures {
        assert!(
            stdout.contains(&format!("  {} (.png, .svg)", f.name)),
            "{stdout}"
        );
        let png = read(&f.png);
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n", "{}", f.png.display());
        assert!(!svg_text(&f.svg).is_empty(), "{} has text", f.svg.display());
        assert!(html.contains(&format!("<figure id=\"{}\">", f.name)));
        assert!(md.contains(&format!("](figures/{}.svg)", f.name)));
    }
    // The text is the plane's: the rest point, its covariance, ellipses and
    // the 2-D normal space; nothing of the line task's report.
    for phrase in [
        "rest point (x_final, y_final)",
        "95% error ellipse",
        "linear prediction J Σ Jᵀ",
        "2-D normal space",
        "| rails | x = -0.6 m and x = 1.56 m, y = 5.2 m",
    ] {
        assert!(md.contains(phrase), "{phrase:?} missing");
    }
    for phrase in [
        "thesis",
        "Figure 2",
        "fig2_",
        "sensitivity |g|",
        "f(q*)",
        "y_T, m",
    ] {
        assert!(!md.contains(phrase), "line-task wording {phrase:?}");
    }
    // The regimes are counted per level; the largest level's mix is shown.
    let regimes = table_rows(&md, "| stuck | slid |");
    let levels = levels_of(&out);
    for (row, l) in regimes.iter().zip(&levels) {
        assert_eq!(row[1], l.ok.to_string());
    }
    assert!(regimes.iter().any(|r| r[4].contains(", ")), "{regimes:?}");
    // The same content draws the same files.
    let first = report_outputs(&out);
    assert_eq!(first, report_outputs(&out));
}

#[test]
fn the_reports_numbers_are_the_summarys_to_the_printed_digits() {
    let (out, _) = run_plane(
        "numbers",
        &manifest("plane-numbers", json!([1e-4, 0.01]), None),
    );
    let md = read_text(&out.join("report.md"));
    let levels = levels_of(&out);
    let ellipses = table_rows(&md, "semi-major [mm]");
    assert_eq!(ellipses.len(), levels.len());
    for (row, l) in ellipses.iter().zip(&levels) {
        let g = l.goal.as_ref().expect("a 2-D goal");
        let e = g.ellipse.expect("a measured ellipse");
        assert_eq!(row[0], l.level.to_string());
        same_to_printed_digits(&row[1], e[0] * 1e3, 5);
        same_to_printed_digits(&row[3], e[1] * 1e3, 5);
        same_to_printed_digits(&row[5], e[2], 4);
        let lin = g.linear_ellipse.unwrap();
        let printed: Vec<&str> = row[7]
            .split([',', ';', ' ', '°'])
            .filter(|t| !t.is_empty() && *t != "mm")
            .collect();
        same_to_printed_digits(printed[0], lin[0] * 1e3, 5);
        same_to_printed_digits(printed[1], lin[1] * 1e3, 5);
        same_to_printed_digits(printed[2], lin[2], 4);
    }
    let cov = table_rows(&md, "| entry | Monte Carlo [mm²]");
    assert_eq!(cov.len(), 3 * levels.len());
    for (k, row) in cov.iter().enumerate() {
        let g = levels[k / 3].goal.as_ref().unwrap();
        let i = k % 3;
        assert_eq!(row[1], ["cov_xx", "cov_xy", "cov_yy"][i]);
        same_to_printed_digits(&row[2], g.cov.unwrap()[i] * 1e6, 5);
        same_to_printed_digits(&row[4], g.linear_cov[i] * 1e6, 5);
        same_to_printed_digits(&row[5], g.mc_over_linear[i].unwrap(), 4);
    }
    let rest = table_rows(&md, "mean x_final − x_T [mm]");
    for (row, l) in rest.iter().zip(&levels) {
        let g = l.goal.as_ref().unwrap();
        same_to_printed_digits(&row[1], g.error[0].mean.unwrap() * 1e3, 5);
        same_to_printed_digits(&row[3], g.error[1].mean.unwrap() * 1e3, 5);
        same_to_printed_digits(&row[7], l.std_goal_error.unwrap() * 1e3, 5);
    }
    // The measured ellipse the figure's legend prints is the summary's too
    // (3 digits; level 0 of two is drawn, its ellipse in µm).
    let legend = svg_text(&out.join("figures/plane_rest.svg"));
    let e = levels[0].goal.as_ref().unwrap().ellipse.unwrap();
    let line = legend
        .lines()
        .find_map(|l| l.strip_prefix("measured: "))
        .unwrap_or_else(|| panic!("no measured ellipse in {legend}"));
    let (major, rest) = line.split_once(" × ").unwrap();
    assert!(rest.contains(" µm, "), "{line}");
    same_to_printed_digits(major, e[0] * 1e6, 3);
    // No rails and no contact friction: nothing varies, and the text says so.
    assert!(md.contains("The regime does not vary: all 400 ok shots slid at the contact"));
    assert!(!out
        .join("figures")
        .join(format!("{PLANE_REGIMES_FIGURE}.svg"))
        .exists());
}

#[test]
fn status_tells_a_current_plane_report_from_a_changed_one() {
    let (out, _) = run_plane(
        "status",
        &manifest("plane-status", json!([0.001, 0.01]), None),
    );
    assert_eq!(report_state(&out).unwrap(), ReportState::Current);
    let st = assert_ok(&airgem(&["status", s(&out)]), "status");
    assert!(st.contains("report: current"), "{st}");
    let svg = out.join("figures/plane_gem_normal.svg");
    let mut bytes = read(&svg);
    bytes.extend_from_slice(b"<!-- edited -->");
    std::fs::write(&svg, bytes).unwrap();
    assert_eq!(report_state(&out).unwrap(), ReportState::Damaged);
    let o = airgem(&["status", s(&out)]);
    assert_eq!(o.status.code(), Some(3), "a damaged report is incomplete");
    assert!(String::from_utf8_lossy(&o.stdout).contains("report: damaged"));
    // Drawn again, it is current.
    assert_ok(&airgem(&["report", s(&out)]), "report");
    assert_eq!(report_state(&out).unwrap(), ReportState::Current);
}

#[test]
fn report_level_picks_a_level_and_refuses_one_out_of_range() {
    let (out, _) = run_plane(
        "level",
        &manifest("plane-level", json!([0.001, 0.01]), None),
    );
    let before = read(&out.join("report.md"));
    let o = airgem(&["report", s(&out), "--level", "2"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&o.stderr)
            .contains("level 2 does not exist: the run has 2 level(s), numbered 0 to 1"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(matches!(
        report_with(&out, &ReportOptions { level: Some(7) }),
        Err(ReportError::NoSuchLevel { level: 7, count: 2 })
    ));
    assert_eq!(
        read(&out.join("report.md")),
        before,
        "a refused level leaves the report"
    );
    assert_eq!(report_state(&out).unwrap(), ReportState::Current);
    let r = report_with(&out, &ReportOptions { level: Some(1) }).unwrap();
    assert_eq!(r.level, 1);
    let record: Value = serde_json::from_str(&read_text(&r.record)).unwrap();
    assert_eq!(record["level"], 1);
    assert!(svg_text(&out.join("figures/plane_rest.svg")).contains("level 1 (noise ×0.01)"));
}

#[test]
fn a_one_level_plane_run_skips_the_sweep_plots_and_says_why() {
    let (out, _) = run_plane("one-level", &manifest("plane-one", json!([0.001]), None));
    let r = report(&out).unwrap();
    let names: Vec<&str> = r.figures.iter().map(|f| f.name.as_str()).collect();
    assert_eq!(names, PLANE_FIGURES);
    assert_eq!(r.skipped.len(), 1);
    assert!(r.skipped[0].contains("sweep_goal_x, sweep_goal_y, sweep_distance"));
    assert!(read_text(&r.markdown).contains("## Not drawn"));
}
