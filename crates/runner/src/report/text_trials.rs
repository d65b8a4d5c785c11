//! The text of a sequence experiment's report: its title, the run and
//! controller tables, the summary per controller and level, and the
//! figure sections.

use super::contents;
use super::data::RunInfo;
use super::document::Block;
use super::section_trials::fmt_stat;
use super::util::{fmt_g, fmt_opt};
use super::{Built, Coverage, CAMERA};
use crate::analysis::trial_summary::TrialSummary;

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

/// `airgem report: NAME`, with `PARTIAL: N of M sequences` when fewer
/// sequences than planned are on disk.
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

fn summary_tables(rows: &[TrialSummary], b: &mut Vec<Block>) {
    b.push(Block::Para(
        "Computed from the verified trial parts when the report is drawn (the same code as `airgem summarize`). Estimates \
pool the sequences on disk; intervals are 95% block-bootstrap intervals over sequences; `exp.` is the linear model's expectation \
of the estimator for N trials from d_0 = 0. δ_T is the mean over the tangent coordinates t_i. Goal-error statistics use the ok trials."
            .to_string(),
    ));
    let mut head = strings(&["controller", "level", "sequences", "ok trials"]);
    head.extend(
        airgem_core::status::Status::FAILURES
            .iter()
            .map(|s| s.to_string()),
    );
    head.extend(strings(&[
        "mean goal error [m]",
        "std goal error [m]",
        "exp.",
    ]));
    b.push(Block::Table {
        header: head,
        rows: rows
            .iter()
            .map(|s| {
                let mut v = vec![
                    s.name.clone(),
                    s.level.to_string(),
                    format!("{} of {}", s.present, s.sequences),
                    s.ok.to_string(),
                ];
                v.extend(s.failures.iter().map(u64::to_string));
                v.push(fmt_stat(&s.mean_goal_error));
                v.push(fmt_stat(&s.std_goal_error));
                v.push(fmt_opt(s.std_goal_error.expected, 3));
                v
            })
            .collect(),
    });
    b.push(Block::Table {
        header: strings(&[
            "controller",
            "level",
            "δ_P lag-1",
            "exp.",
            "δ_P slope",
            "δ_P α",
            "exp.",
            "δ_T lag-1",
            "exp.",
            "δ_T slope",
            "δ_T α",
            "exp.",
        ]),
        rows: rows
            .iter()
            .map(|s| {
                let (n, t) = (&s.normal, &s.tangent_mean);
                vec![
                    s.name.clone(),
                    s.level.to_string(),
                    fmt_stat(&n.lag1),
                    fmt_opt(n.lag1.expected, 3),
                    fmt_stat(&n.slope),
                    fmt_stat(&n.dfa_alpha),
                    fmt_opt(n.dfa_alpha.expected, 3),
                    fmt_stat(&t.lag1),
                    fmt_opt(t.lag1.expected, 3),
                    fmt_stat(&t.slope),
                    fmt_stat(&t.dfa_alpha),
                    fmt_opt(t.dfa_alpha.expected, 3),
                ]
            })
            .collect(),
    });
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
