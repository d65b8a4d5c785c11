//! The text of a sequence experiment's report, for any task: its title,
//! the run and controller tables, the summary per controller and level,
//! and the figure sections. What a goal of m > 1 components says
//! differently (its run, its goal errors, each normal direction against
//! its AR(1) theory) is in [`super::text_trials_plane`].

use super::contents;
use super::data::RunInfo;
use super::document::Block;
use super::text_trials_plane as plane_text;
use super::trials_run::{TrialRun, TrialTask};
use super::util::{fmt_g, render_rows, Cell};
use super::{Built, Coverage, CAMERA};
use crate::analysis::trial_summary::{CoordinateStats, Stat, TrialSummary};
use crate::analysis::trial_tables::numbers::{column_power, power_label};
use crate::analysis::trial_tables::{
    mean_goal_note, prediction, scaled, stat_cell, Against, Tally, MM_PER_M,
};

/// What was drawn, for the report's text.
pub(crate) struct Drawn<'a> {
    /// The report's title ([`title`]).
    pub title: &'a str,
    /// Sequences on disk against sequences planned.
    pub coverage: &'a Coverage,
    /// The level of the figures.
    pub level: usize,
    /// E.g. `level 0 (noise ×0.001)`.
    pub level_label: &'a str,
    /// The figures, in report order.
    pub figures: &'a [Built],
    /// What was not drawn, and why.
    pub skipped: &'a [String],
}

/// Owned copies of `h`.
pub(crate) fn strings(h: &[&str]) -> Vec<String> {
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

/// The controllers with their gains: γ_P (one per normal direction,
/// γ_P,1 … for m > 1) and γ_T.
fn controller_table(rows: &[TrialSummary], m: usize) -> Block {
    let mut seen = Vec::new();
    let body = rows
        .iter()
        .filter(|s| {
            let new = !seen.contains(&s.controller);
            seen.push(s.controller);
            new
        })
        .map(|s| {
            let mut v = vec![s.name.clone(), s.law.clone()];
            if m == 1 {
                v.push(fmt_g(s.normal_gain, 6));
            } else {
                v.extend(s.normal_gains.iter().map(|g| fmt_g(*g, 6)));
            }
            v.push(fmt_g(s.tangent_gain, 6));
            v
        })
        .collect();
    let mut header = strings(&["controller", "law"]);
    if m == 1 {
        header.push("γ_P".to_string());
    } else {
        header.extend((1..=m).map(|i| format!("γ_P,{i}")));
    }
    header.push("γ_T".to_string());
    Block::Table { header, rows: body }
}

/// A table of `rows` under `header`, its numbers in one notation.
pub(crate) fn table(header: &[&str], rows: &[Vec<Cell>]) -> Block {
    Block::Table {
        header: strings(header),
        rows: render_rows(rows).1,
    }
}

/// `exp.` of `s` at the step of its estimate, with its mark, counted in
/// `tally`.
pub(crate) fn expected(tally: &mut Tally, s: &Stat, step: Option<i32>) -> Cell {
    let m = tally.mark(Against::Expected, s, s.expected);
    prediction(s.expected, step, m)
}

/// `theory ✓ / exp. ✓` of `s` at `step`, counted in `tally`.
fn both(tally: &mut Tally, s: &Stat, step: Option<i32>) -> Cell {
    let m = tally.mark(Against::Theory, s, s.theory);
    let mut c = prediction(s.theory, step, m).and(" / ");
    c.append(expected(tally, s, step));
    c
}

/// Lag-1, slope and α of one coordinate per controller and level, each
/// beside its expectation; with `variance` (a goal of m > 1 components)
/// also the variance, in units of one power of ten, and the lag-1 and the
/// variance beside the AR(1) theory's stationary value too.
fn coordinate_table(
    tally: &mut Tally,
    rows: &[TrialSummary],
    name: &str,
    pick: impl Fn(&TrialSummary) -> &CoordinateStats,
    variance: bool,
) -> Block {
    let p = column_power(rows.iter().filter_map(|s| pick(s).variance.estimate));
    let body: Vec<Vec<Cell>> = rows
        .iter()
        .map(|s| {
            let mut v = vec![Cell::text(&s.name), Cell::text(s.level.to_string())];
            let c = pick(s);
            for (i, st) in [&c.lag1, &c.slope, &c.dfa_alpha].into_iter().enumerate() {
                let (cell, step) = stat_cell(st);
                let beside = if variance && i == 0 {
                    both(tally, st, step)
                } else {
                    expected(tally, st, step)
                };
                v.extend([cell, beside]);
            }
            if variance {
                let var = scaled(&c.variance, 10f64.powi(-p));
                let (cell, step) = stat_cell(&var);
                v.extend([cell, both(tally, &var, step)]);
            }
            v
        })
        .collect();
    let h = |x: &str| format!("{name} {x}");
    let (l, sl, a) = (h("lag-1"), h("slope"), h("α"));
    let var = h(&format!("variance{}", power_label(p)));
    let mut head = vec!["controller", "level", &l];
    head.push(if variance { "theory / exp." } else { "exp." });
    head.extend([sl.as_str(), "exp.", &a, "exp."]);
    if variance {
        head.extend([var.as_str(), "theory / exp."]);
    }
    table(&head, &body)
}

/// The failure classes that occur in `s`, with their counts (`0` for none).
pub(crate) fn failed(s: &TrialSummary) -> String {
    let failed: Vec<String> = airgem_core::status::Status::FAILURES
        .iter()
        .zip(s.failures)
        .filter(|(_, c)| *c > 0)
        .map(|(n, c)| format!("{n} {c}"))
        .collect();
    if failed.is_empty() {
        "0".to_string()
    } else {
        failed.join(", ")
    }
}

/// The opening of the summary section (the line task's).
const SUMMARY_LINE: &str = "Computed from the verified trial parts when the report is drawn (the same code as `airgem summarize`). Estimates \
pool the sequences on disk; intervals are 95% block-bootstrap intervals over sequences; `exp.` is the linear model's expectation \
of the estimator for N trials from d_0 = 0, with ✓ where the interval holds it and ✗ where it does not; `pred.` is the linear \
model's mean goal error. δ_T is the mean over the tangent coordinates t_i. Goal-error statistics use the ok trials, in mm. An \
estimate and its interval are rounded to two significant digits of the estimate's distance to the nearer bound, so all three \
print differently.";

/// The opening of the summary section of a goal of m > 1 components.
const SUMMARY_GOAL: &str = "Computed from the verified trial parts when the report is drawn (the same code as `airgem summarize`, \
whose summary.md has the same numbers). Estimates pool the sequences on disk; intervals are 95% block-bootstrap intervals over \
sequences; `theory` is the linear model's stationary (N → ∞) value, `exp.` its expectation of the estimator for N trials from \
d_0 = 0, with ✓ where the interval holds it and ✗ where it does not; `pred.` is the linear model's mean goal error. The goal \
errors are those of the ok trials, in mm: the distance to the target (no prediction), then each goal component. The normal \
coordinates n1, n2, … are the scaled deviation's coordinates along the normal basis v_1, v_2, … (ordered by the \
sensitivities); δ_T is the mean over the tangent coordinates t_i. An estimate and its interval are rounded to two significant \
digits of the estimate's distance to the nearer bound, so all three print differently.";

fn summary_tables(run: &TrialRun, rows: &[TrialSummary], b: &mut Vec<Block>) {
    let m = run.m();
    b.push(Block::Para(
        if m == 1 { SUMMARY_LINE } else { SUMMARY_GOAL }.to_string(),
    ));
    // Each table with the count of its comparisons, said under it.
    let counted = |b: &mut Vec<Block>, t: Block, tally: Tally| {
        b.push(t);
        if tally.made() > 0 {
            b.push(Block::Para(tally.sentence()));
        }
    };
    if m == 1 {
        line_goal_table(rows, b);
    } else {
        plane_text::goal_tables(run, rows, b);
    }
    for i in 0..m {
        let mut tally = Tally::default();
        let t = coordinate_table(
            &mut tally,
            rows,
            &run.normal_name(i),
            |s| s.normals.get(i).unwrap_or(&s.normal),
            m > 1,
        );
        counted(b, t, tally);
    }
    let mut tally = Tally::default();
    let t = coordinate_table(&mut tally, rows, "δ_T", |s| &s.tangent_mean, m > 1);
    counted(b, t, tally);
}

/// The line task's goal-error table and its note on the mean.
fn line_goal_table(rows: &[TrialSummary], b: &mut Vec<Block>) {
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
            v.push(Cell::text(failed(s)));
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
    b.push(table(&head, &body));
    if tally.made() > 0 {
        b.push(Block::Para(tally.sentence()));
    }
    let note = mean_goal_note(rows);
    if !note.is_empty() {
        b.push(Block::Para(note));
    }
}

/// The report's blocks, in order.
pub(crate) fn blocks(run: &TrialRun, summary: &[TrialSummary], d: &Drawn) -> Vec<Block> {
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
    b.push(match &run.task {
        TrialTask::Line(line) => run_table(line, summary, d.level_label),
        TrialTask::Plane(p) => plane_text::run_table(p, summary, d.level_label),
    });
    b.push(Block::Section("Controllers".to_string()));
    b.push(Block::Para(
        if run.m() == 1 {
            "Each controller corrects the next trial by u = −γ_P (e/|g_s|) n − γ_T P_T d: γ_P on the goal error (normal to the \
GEM), γ_T on the deviation along it; an `lq` controller applies the gains of its one-step optimal law."
        } else {
            "Each controller corrects the next trial by u = −Σ_i γ_P,i v_i (u_iᵀe)/σ_i − γ_T P_T d, in the scaled coordinates: \
γ_P,i on the goal error's share along each normal direction v_i (the goal error e = (x_final − x_T, y_final − y_T) resolved \
along the left singular vectors u_i of the scaled Jacobian, whose singular values σ_i are the sensitivities), γ_T on the \
deviation along the GEM. A `gem` controller has one γ_P for every direction; an `lq` controller applies the gains of its \
one-step optimal law, which differ between the directions."
        }
        .to_string(),
    ));
    b.push(controller_table(summary, run.m()));
    b.push(Block::Section(
        "Summary per controller and level".to_string(),
    ));
    summary_tables(run, summary, &mut b);
    if run.m() > 1 {
        plane_text::direction_blocks(run, summary, d.level, &mut b);
    }
    b.push(Block::Section("Figures".to_string()));
    b.push(Block::Para(match run.line() {
        Some(_) => format!(
            "Each figure is in `figures/` as PNG and SVG with the same basename, and shows {}. The 3-D views use a fixed camera: \
pitch = {} rad, yaw = {} rad, scale = {} (plotters' projection).",
            d.level_label, CAMERA.pitch, CAMERA.yaw, CAMERA.scale
        ),
        None => format!(
            "Each figure is in `figures/` as PNG and SVG with the same basename, and shows {}.",
            d.level_label
        ),
    }));
    contents::figure_blocks(&mut b, d.figures, d.skipped);
    b
}
