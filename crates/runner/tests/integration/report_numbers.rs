//! How the report and a sequence experiment's `summary.md` write their
//! numbers (issue 22, item 6): every interval's estimate and bounds print
//! differently, each table keeps one notation, a value that is zero on
//! its scale prints as 0, ✓/✗ tables count their comparisons; and, on
//! real runs of shipped manifests, the shot report's text of a run
//! without failures and with two noisy components.

use crate::common::*;
use std::path::Path;

/// One Markdown table: its header cells and its rows of cells.
pub(crate) type Table = (Vec<String>, Vec<Vec<String>>);

/// The cells of one table line (`\|` is a literal bar).
fn cells(line: &str) -> Vec<String> {
    let l = line.trim().trim_start_matches('|').trim_end_matches('|');
    l.replace("\\|", "\u{1}")
        .split('|')
        .map(|c| c.trim().replace('\u{1}', "|"))
        .collect()
}

/// Every table of a Markdown text, with the paragraph that follows it
/// (empty when another block follows).
pub(crate) fn tables(md: &str) -> Vec<(Table, String)> {
    let lines: Vec<&str> = md.lines().collect();
    let mut out = Vec::new();
    let mut i = 0;
    while i < lines.len() {
        if !(lines[i].starts_with('|') && lines.get(i + 1).is_some_and(|l| l.starts_with("|---"))) {
            i += 1;
            continue;
        }
        let header = cells(lines[i]);
        let mut rows = Vec::new();
        i += 2;
        while i < lines.len() && lines[i].starts_with('|') {
            rows.push(cells(lines[i]));
            i += 1;
        }
        let after = lines[i..]
            .iter()
            .find(|l| !l.trim().is_empty())
            .map_or(String::new(), |l| l.to_string());
        out.push(((header, rows), after));
    }
    out
}

/// The numbers written in `s`: `-?digits[.digits][e-?digits]`, not part
/// of a word (`t1`, `θ_O0`, a hash).
pub(crate) fn numbers(s: &str) -> Vec<String> {
    let c: Vec<char> = s.chars().collect();
    let mut out = Vec::new();
    let mut i = 0;
    while i < c.len() {
        let starts = c[i].is_ascii_digit()
            || (c[i] == '-' && c.get(i + 1).is_some_and(|d| d.is_ascii_digit()));
        let inside_word =
            i > 0 && (c[i - 1].is_alphanumeric() || c[i - 1] == '_' || c[i - 1] == '.');
        if !starts || inside_word {
            i += 1;
            continue;
        }
        let mut j = i + 1;
        while j < c.len()
            && (c[j].is_ascii_digit()
                || (c[j] == '.' && c.get(j + 1).is_some_and(|d| d.is_ascii_digit()))
                || (c[j] == 'e'
                    && c.get(j + 1)
                        .is_some_and(|d| d.is_ascii_digit() || *d == '-')))
        {
            if c[j] == 'e' && c[j + 1] == '-' {
                j += 1;
            }
            j += 1;
        }
        out.push(c[i..j].iter().collect());
        i = j;
    }
    out
}

fn value(s: &str) -> f64 {
    s.parse()
        .unwrap_or_else(|e| panic!("{s:?} is not a number: {e}"))
}

/// The three numbers of an interval cell `x [a, b]`, if it is one.
fn interval(cell: &str) -> Option<[String; 3]> {
    let (x, rest) = cell.split_once(" [")?;
    let (a, b) = rest.strip_suffix(']')?.split_once(", ")?;
    let one = |s: &str| {
        let n = numbers(s);
        (n.len() == 1 && n[0] == s.trim()).then(|| n[0].clone())
    };
    Some([one(x)?, one(a)?, one(b)?])
}

/// Check every numeric table of `md` (not the Run table of items and
/// values): one notation per table (no fixed-point number beside one in
/// scientific notation); every `x [a, b]` and every estimate beside its
/// `[a, b]` cell prints three different numbers; a value `p ± s` is 0 or
/// not a rounding residue of 0 (|p| ≥ 10⁻³ s); no ✓/✗ table without its
/// count of comparisons. Returns how many intervals it checked.
pub(crate) fn check_tables(md: &str, what: &str) -> usize {
    let mut checked = 0;
    for ((header, rows), after) in tables(md) {
        if header == ["item", "value"] {
            continue;
        }
        let all: Vec<String> = rows.iter().flatten().flat_map(|c| numbers(c)).collect();
        let sci = all.iter().filter(|n| n.contains('e')).count();
        let fixed = all
            .iter()
            .filter(|n| n.contains('.') && !n.contains('e'))
            .count();
        assert!(
            sci == 0 || fixed == 0,
            "{what}: a table mixes {fixed} fixed-point and {sci} scientific numbers: {header:?}\n{rows:#?}"
        );
        for r in &rows {
            for (j, c) in r.iter().enumerate() {
                if let Some([x, a, b]) = interval(c) {
                    assert!(x != a && x != b && a != b, "{what}: {c:?} in {header:?}");
                    checked += 1;
                }
                if let Some(ci) = c.strip_prefix('[').and_then(|c| c.strip_suffix(']')) {
                    let ab: Vec<&str> = ci.split(", ").collect();
                    let x = &r[j - 1];
                    assert!(
                        ab.len() == 2 && ab[0] != ab[1] && (x == "—" || (x != ab[0] && x != ab[1])),
                        "{what}: {x} {c} in {header:?}"
                    );
                    checked += 1;
                }
                if let Some((p, s)) = c.split_once(" ± ") {
                    assert!(
                        p == "0" || value(p).abs() >= 1e-3 * value(s).abs(),
                        "{what}: {c:?} is a rounding residue of 0"
                    );
                }
            }
        }
        let marks: usize = rows
            .iter()
            .flatten()
            .map(|c| c.matches('✓').count() + c.matches('✗').count())
            .sum();
        if marks > 0 {
            let misses: usize = rows.iter().flatten().map(|c| c.matches('✗').count()).sum();
            let want = format!("K = {marks} (");
            assert!(
                after.starts_with("Comparisons in this table") && after.contains(&want),
                "{what}: {marks} marks, but the text after {header:?} says: {after}"
            );
            assert!(
                after.contains(&format!("; {misses} miss.")),
                "{what}: {after}"
            );
            let chance = format!(
                "about 0.05 × {marks} = {:.1} are expected",
                0.05 * marks as f64
            );
            assert!(after.contains(&chance), "{what}: {after}");
        }
    }
    checked
}

#[test]
fn the_checks_catch_what_the_new_user_found() {
    let md = |t: &str| format!("| a | b |\n|---|---|\n{t}\n\nnext\n");
    // The inter-trial std(e) of the previous release.
    let vanished = md("| mip | 0.0014 [0.0014, 0.0014] |");
    assert!(std::panic::catch_unwind(|| check_tables(&vanished, "old")).is_err());
    let residue = md("| 0 | -2.019e-16 ± 0.0153 |");
    assert!(std::panic::catch_unwind(|| check_tables(&residue, "old")).is_err());
    let mixed = md("| 5.0652e-8 | 0.00020152 |");
    assert!(std::panic::catch_unwind(|| check_tables(&mixed, "old")).is_err());
    let uncounted = md("| 0.50 [0.48, 0.51] | 0.50 ✓ |");
    assert!(std::panic::catch_unwind(|| check_tables(&uncounted, "old")).is_err());
    let fine = md("| 0.4965 [0.4884, 0.5041] | 0 ± 0.0153 |");
    assert_eq!(check_tables(&fine, "new"), 1);
    assert_eq!(
        numbers("t1 θ_O0 -0.5 [1e-4, 2.5e3] `a1b2`"),
        ["-0.5", "1e-4", "2.5e3"]
    );
}

/// Run the shipped manifest `name` into `dir/out` (with its report).
fn run_shipped(dir: &Path, name: &str) -> std::path::PathBuf {
    let out = dir.join("out");
    run_ok(
        &write_manifest(dir, "manifest.json", &shipped_json(name)),
        &out,
        &[],
    );
    out
}

#[test]
fn a_shot_report_of_two_noisy_components_without_failures_reads_consistently() {
    // ci-levels: 12 levels, noise on kappa_o and kappa_a only (k = 2), no
    // shot fails.
    let dir = tempfile::tempdir().unwrap();
    let out = run_shipped(dir.path(), "ci-levels.json");
    let md = read_text(&out.join("report.md"));
    assert!(check_tables(&md, "ci-levels report.md") >= 12 * 6);
    // dVz's no-synergy value is 0 with two components: the text says so
    // and never that 0 is not it.
    assert!(md.contains("which is 0 here (k = 2)"), "{md}");
    assert!(!md.contains("not 0, means no synergy"), "{md}");
    assert!(!md.contains("½ ln(k − 1), not 0"), "{md}");
    // No failure: no empty sweep_failures frame, and the text says why.
    assert!(!out.join("figures/sweep_failures.png").exists());
    assert!(!out.join("figures/sweep_failures.svg").exists());
    assert!(md.contains("No shot failed at any level: all 720 shots on disk have status ok."));
    assert!(md.contains("- sweep_failures not drawn: no shot failed at any level"));
    assert!(!md.contains("figures/sweep_failures"));
    let html = read_text(&out.join("report.html"));
    assert!(!html.contains("id=\"sweep_failures\""));
    assert!(html.contains("white-space:nowrap"));
    // The report is current and its digests hold (no figure missing).
    let o = airgem(&["status", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o.stdout));
    assert!(
        text(&o.stdout).contains("report: current"),
        "{}",
        text(&o.stdout)
    );
}

#[test]
fn a_shot_report_of_three_levels_keeps_one_notation_per_table() {
    let dir = tempfile::tempdir().unwrap();
    let out = run_shipped(dir.path(), "ci-small.json");
    let md = read_text(&out.join("report.md"));
    assert!(check_tables(&md, "ci-small report.md") >= 3 * 6);
    // The goal errors of this run (σ 0.3 mm to 32 mm) read in mm.
    assert!(md.contains("| level | mean goal error [mm] |"), "{md}");
}
