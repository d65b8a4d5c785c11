//! The text of a sequence experiment's report: its title, the run and
//! controller tables, the summary per controller and level, and the
//! figure sections.

use super::contents;
use super::data::RunInfo;
use super::document::Block;
use super::util::{fmt_g, render_rows, Cell};
use super::{Built, Coverage, CAMERA};
use crate::analysis::trial_summary::{CoordinateStats, Stat, TrialSummary};
use crate::analysis::trial_tables::{
    mean_goal_note, prediction, scaled, stat_cell, Against, Tally, MM_PER_M,
};

/// What was drawn, for the report's text.
pub(crate) struct Drawn<'a> {
    /// The report's title ([`title`]).
    pub title: &'a str,
    /// Sequences on disk against sequences planned.
    pub coverage: &'a Coverage,
    /// E.g. `level 0 (noise ×0.001)`.
    pub level_label: &'a str,
    /// The figures, in report order.
    pub figures: &'a [Built],
    /// What was not drawn, and why.
    pub skipped: &'a [String],
}

/// Owned copies of `h`.
fn strings(h: &[&str]) -> Vec<String> {
    h.iter().map(|s| s.to_string()).collect()
}

fn run_table(run: &RunInfo, rows: &[TrialSummary], level_label: &str) -> Block {
    let first = rows.first();
    let row = |item: &str, value: String| vec![item.to_string(), value];
    contents::run_table(
        run,
        vec![
            row(
                "trials per sequence N",
                first.map_or("—".to_string(), |s| s.trials.to_string()),
            ),
            row(
                "sequences per controller and level S",
                run.shots_per_level.to_string(),
            ),
        ],
        vec![row(
            "f(q*), |g_s|",
            format!(
                "{} m, {} m",
                fmt_g(run.y_star, 9),
                fmt_g(run.sensitivity, 6)
            ),
        )],
        row("level of the figures", level_label.to_string()),
    )
}

fn controller_table(rows: &[TrialSummary]) -> Block {
    let mut seen = Vec::new();
    let body = rows
        .iter()
        .filter(|s| {
            let new = !seen.contains(&s.controller);
            seen.push(s.controller);
            new
        })
        .map(|s| {
            vec![
                s.name.clone(),
                s.law.clone(),
                fmt_g(s.normal_gain, 6),
                fmt_g(s.tangent_gain, 6),
            ]
        })
        .collect();
    Block::Table {
        header: strings(&["controller", "law", "γ_P", "γ_T"]),
        rows: body,
    }
}

/// A table of `rows` under `header`, its numbers in one notation.
fn table(header: &[&str], rows: &[Vec<Cell>]) -> Block {
    Block::Table {
        header: strings(header),
        rows: render_rows(rows).1,
    }
}

/// `exp.` of `s` at the step of its estimate, with its mark, counted in
/// `tally`.
fn expected(tally: &mut Tally, s: &Stat, step: Option<i32>) -> Cell {
    let m = tally.mark(Against::Expected, s, s.expected);
    prediction(s.expected, step, m)
}

/// Lag-1, slope and α of one coordinate per controller and level, each
/// beside its expectation.
fn coordinate_table(
    tally: &mut Tally,
    rows: &[TrialSummary],
    name: &str,
    pick: impl Fn(&TrialSummary) -> &CoordinateStats,
) -> Block {
    let body: Vec<Vec<Cell>> = rows
        .iter()
        .map(|s| {
            let mut v = vec![Cell::text(&s.name), Cell::text(s.level.to_string())];
            let c = pick(s);
            for st in [&c.lag1, &c.slope, &c.dfa_alpha] {
                let (cell, step) = stat_cell(st);
                v.extend([cell, expected(tally, st, step)]);
            }
            v
        })
        .collect();
    let h = |x: &str| format!("{name} {x}");
    let (l, sl, a) = (h("lag-1"), h("slope"), h("α"));
    table(
        &["controller", "level", &l, "exp.", &sl, "exp.", &a, "exp."],
        &body,
    )
}

fn summary_tables(rows: &[TrialSummary], b: &mut Vec<Block>) {
    b.push(Block::Para(
        "Computed from the verified trial parts when the report is drawn (the same code as `airgem summarize`). Estimates \
pool the sequences on disk; intervals are 95% block-bootstrap intervals over sequences; `exp.` is the linear model's expectation \
of the estimator for N trials from d_0 = 0, with ✓ where the interval holds it and ✗ where it does not; `pred.` is the linear \
model's mean goal error. δ_T is the mean over the tangent coordinates t_i. Goal-error statistics use the ok trials, in mm. An \
estimate and its interval are rounded to two significant digits of the estimate's distance to the nearer bound, so all three \
print differently."
            .to_string(),
    ));
    let mut tally = Tally::default();
    let head = [
        "controller",
        "level",
        "sequences",
        "ok trials",
        "failed trials",
        "mean goal error [mm]",
        "pred.",
        "std goal error [mm]",
        "exp.",
    ];
    let body: Vec<Vec<Cell>> = rows
        .iter()
        .map(|s| {
            let mut v = vec![
                Cell::text(&s.name),
                Cell::text(s.level.to_string()),
                Cell::text(format!("{} of {}", s.present, s.sequences)),
                Cell::text(s.ok.to_string()),
            ];
            // The failure classes that occur, with their counts.
            let failed: Vec<String> = airgem_core::status::Status::FAILURES
                .iter()
                .zip(s.failures)
                .filter(|(_, c)| *c > 0)
                .map(|(n, c)| format!("{n} {c}"))
                .collect();
            v.push(Cell::text(if failed.is_empty() {
                "0".to_string()
            } else {
                failed.join(", ")
            }));
            let mean = scaled(&s.mean_goal_error, MM_PER_M);
            let (cell, step) = stat_cell(&mean);
            let m = tally.mark(Against::Theory, &mean, mean.theory);
            v.extend([cell, prediction(mean.theory, step, m)]);
            let std = scaled(&s.std_goal_error, MM_PER_M);
            let (cell, step) = stat_cell(&std);
            v.extend([cell, expected(&mut tally, &std, step)]);
            v
        })
        .collect();
    // Each table with the count of its comparisons, said under it; the
    // mean goal error's reading under the first.
    let counted = |b: &mut Vec<Block>, t: Block, tally: Tally| {
        b.push(t);
        if tally.made() > 0 {
            b.push(Block::Para(tally.sentence()));
        }
    };
    counted(b, table(&head, &body), tally);
    let note = mean_goal_note(rows);
    if !note.is_empty() {
        b.push(Block::Para(note));
    }
    for (name, pick) in [
        (
            "δ_P",
            (|s: &TrialSummary| &s.normal) as fn(&TrialSummary) -> &CoordinateStats,
        ),
        ("δ_T", |s: &TrialSummary| &s.tangent_mean),
    ] {
        let mut tally = Tally::default();
        let t = coordinate_table(&mut tally, rows, name, pick);
        counted(b, t, tally);
    }
}

/// The report's blocks, in order.
pub(crate) fn blocks(run: &RunInfo, summary: &[TrialSummary], d: &Drawn) -> Vec<Block> {
    let mut b = vec![Block::Title(d.title.to_string())];
    if d.coverage.is_partial() {
        b.push(Block::Para(format!(
            "PARTIAL: {} of {} planned sequences are on disk. The run is interrupted, still running, or sharded with shards \
left to run: every statistic and figure here describes only the sequences on disk (each figure says so in a red banner). Finish \
the run (rerun the same command, or the missing shards), then draw the report again.",
            d.coverage.present, d.coverage.planned
        )));
    }
    b.push(Block::Para(
        "A sequence experiment: under each controller, S sequences of N closed-loop trials, trial k + 1 starting from what trial \
k executed, corrected by the controller's law (docs/statistics.md, §7 \"Inter-trial error correction\"). Generated from this results directory \
alone (`manifest.json`, `trials/`); nothing is re-simulated. Regenerating it from the same content gives the same files; \
`report.json` records the digest of the parts it was drawn from."
            .to_string(),
    ));
    b.push(Block::Section("Run".to_string()));
    b.push(run_table(run, summary, d.level_label));
    b.push(Block::Section("Controllers".to_string()));
    b.push(Block::Para(
        "Each controller corrects the next trial by u = −γ_P (e/|g_s|) n − γ_T P_T d: γ_P on the goal error (normal to the \
GEM), γ_T on the deviation along it; an `lq` controller applies the gains of its one-step optimal law."
            .to_string(),
    ));
    b.push(controller_table(summary));
    b.push(Block::Section(
        "Summary per controller and level".to_string(),
    ));
    summary_tables(summary, &mut b);
    b.push(Block::Section("Figures".to_string()));
    b.push(Block::Para(format!(
        "Each figure is in `figures/` as PNG and SVG with the same basename, and shows {}. The 3-D views use a fixed camera: \
pitch = {} rad, yaw = {} rad, scale = {} (plotters' projection).",
        d.level_label, CAMERA.pitch, CAMERA.yaw, CAMERA.scale
    )));
    contents::figure_blocks(&mut b, d.figures, d.skipped);
    b
}
