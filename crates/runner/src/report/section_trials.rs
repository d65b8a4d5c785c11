//! The figures of a sequence experiment's report at one level, each with
//! its paragraph: `trials_series`, `trials_correction`, `trials_dfa` and
//! `trials_gem`, for any task: one panel per coordinate the task has
//! (δ_P, or n1 … nm; t1; for m > 1 each goal component's error and the
//! distance), named from its [`TaskSpec`](airgem_core::task::TaskSpec).
//! The paragraphs of a goal of m > 1 components are in
//! [`super::text_trials_plane`].

use super::fig_trials_dfa::{DfaCurve, DfaFigure, DfaPanel};
use super::fig_trials_series::{SeriesFigure, SeriesLine, SeriesPanel};
use super::fig_trials_stats::{correction_legend, CorrectionFigure, StatPanel};
use super::section_trials_gem;
use super::text_trials_plane as plane_text;
use super::trials::controller_colour;
use super::trials_run::TrialRun;
use super::util::{fmt_g, min_max, render_rows};
use super::{Built, Canvas, ReportError};
use crate::analysis::trial_summary::{CoordinateStats, Stat, TrialSummary};
use crate::analysis::trial_tables::{prediction, stat_cell, MM_PER_M};
use airgem_core::task::N_TASK;

/// Sequence 0 of one controller at the report's level, trial by trial.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Sequence0 {
    /// Trial index k.
    pub trial: Vec<u64>,
    /// Each normal coordinate: δ_P (m = 1), or n1 .. nm.
    pub normals: Vec<Vec<f64>>,
    /// Each tangent coordinate t1, t2, ….
    pub tangents: Vec<Vec<f64>>,
    /// For m > 1: each goal component's error, then the distance to the
    /// target, m (`None` where the trial failed); empty for m = 1.
    pub errors: Vec<Vec<Option<f64>>>,
    /// The executed task vector q_k, SI (the line task's; empty otherwise).
    pub q: Vec<[f64; N_TASK]>,
    /// Whether the trial's shot is `ok`.
    pub ok: Vec<bool>,
}

/// The figures drawn and those skipped, with the reason.
pub(crate) struct TrialFigures {
    /// In report order.
    pub figures: Vec<Built>,
    /// E.g. `trials_gem` of a one-component subset.
    pub skipped: Vec<String>,
}

/// `0.4965 [0.4884, 0.5041]`: an estimate and its interval, rounded so
/// that all three print differently (`trial_tables::stat_cell`).
pub(crate) fn fmt_stat(s: &Stat) -> String {
    stat_cell(s).0.alone()
}

/// `v` (a prediction of `s`, or its estimate alone) at the step and in
/// the notation [`fmt_stat`] writes `s` in.
pub(crate) fn fmt_beside(s: &Stat, v: Option<f64>) -> String {
    let (c, step) = stat_cell(s);
    let row = [c, prediction(v, step, "")];
    render_rows(std::slice::from_ref(&row.to_vec())).1[0][1].clone()
}

/// `mip (γ_P = 0.5, γ_T = 0)`; with a gain per normal direction
/// `lq (γ_P,1 = 0.925, γ_P,2 = 0.469, γ_T = 0.0909)`.
pub(crate) fn controller_label(s: &TrialSummary) -> String {
    let normal = if s.normal_gains.len() > 1 {
        s.normal_gains
            .iter()
            .enumerate()
            .map(|(i, g)| format!("γ_P,{} = {}", i + 1, fmt_g(*g, 3)))
            .collect::<Vec<_>>()
            .join(", ")
    } else {
        format!("γ_P = {}", fmt_g(s.normal_gain, 3))
    };
    format!("{} ({normal}, γ_T = {})", s.name, fmt_g(s.tangent_gain, 3))
}

fn points(s: &Sequence0, v: &[f64]) -> Vec<(f64, f64)> {
    s.trial
        .iter()
        .zip(v)
        .map(|(k, y)| (*k as f64, *y))
        .collect()
}

/// The range of a series, `[a, b]`.
pub(crate) fn range(v: &[f64]) -> String {
    min_max(v.iter().copied()).map_or("—".to_string(), |(a, b)| {
        format!("[{}, {}]", fmt_g(a, 3), fmt_g(b, 3))
    })
}

/// What a panel of `trials_series` shows of a sequence 0.
#[derive(Clone, Copy)]
pub(crate) enum Series {
    /// Normal coordinate i.
    Normal(usize),
    /// Tangent coordinate i.
    Tangent(usize),
    /// Goal component j's error (j = m: the distance), in mm.
    Error(usize),
}

impl Series {
    pub(crate) fn of(self, f: &Sequence0) -> Option<Vec<(f64, f64)>> {
        match self {
            Series::Normal(i) => f.normals.get(i).map(|v| points(f, v)),
            Series::Tangent(i) => f.tangents.get(i).map(|v| points(f, v)),
            Series::Error(j) => f.errors.get(j).map(|v| {
                f.trial
                    .iter()
                    .zip(v)
                    .filter_map(|(k, e)| e.map(|e| (*k as f64, e * MM_PER_M)))
                    .collect()
            }),
        }
    }
}

/// The panels of `trials_series` and what each shows: δ_P above t1 for a
/// goal of one component; for m > 1 each goal component's error, each
/// normal coordinate, the distance and t1, m to a row.
fn series_panels(run: &TrialRun, has_tangent: bool) -> (Vec<(SeriesPanel, Series)>, usize) {
    // The line task's two panels each carry the legend; a grid only its
    // first panel.
    let m = run.m();
    let panel = |title: String, y_name: String, unit: &str| SeriesPanel {
        title,
        y_name,
        unit: unit.to_string(),
        missing: None,
        legend: m == 1,
    };
    let mut t1 = panel(
        "t1: the first tangent coordinate (along the GEM)".to_string(),
        "t1 (scaled)".to_string(),
        "",
    );
    t1.missing = (!has_tangent).then(|| no_tangent(run));
    if m == 1 {
        let normal = panel(
            "δ_P: the deviation normal to the GEM (the goal error / |g_s|)".to_string(),
            "δ_P (scaled)".to_string(),
            "",
        );
        return (
            vec![(normal, Series::Normal(0)), (t1, Series::Tangent(0))],
            1,
        );
    }
    let mut v = Vec::new();
    for j in 0..m {
        let (name, target) = plane_text::error_names(run, j);
        v.push((
            panel(
                format!(
                    "{name} − {target}: the goal error along {}",
                    run.goal_axis(j)
                ),
                format!("{name} − {target}"),
                "mm",
            ),
            Series::Error(j),
        ));
    }
    for i in 0..m {
        let n = run.normal_name(i);
        v.push((
            panel(
                format!("{n}: the coordinate along the normal direction v_{}", i + 1),
                format!("{n} (scaled)"),
                "",
            ),
            Series::Normal(i),
        ));
    }
    v.push((
        panel(
            "the distance to the target".to_string(),
            "distance".to_string(),
            "mm",
        ),
        Series::Error(m),
    ));
    v.push((t1, Series::Tangent(0)));
    v[0].0.legend = true;
    (v, m)
}

fn series(
    run: &TrialRun,
    canvas: &Canvas,
    level_label: &str,
    rows: &[&TrialSummary],
    first: &[Option<Sequence0>],
    has_tangent: bool,
) -> Result<Built, ReportError> {
    let (panels, columns) = series_panels(run, has_tangent);
    let lines: Vec<SeriesLine> = rows
        .iter()
        .zip(first)
        .enumerate()
        .map(|(i, (s, f))| SeriesLine {
            name: s.name.clone(),
            colour: controller_colour(i),
            points: panels
                .iter()
                .map(|(_, what)| f.as_ref().and_then(|f| what.of(f)))
                .collect(),
        })
        .collect();
    let fig = SeriesFigure {
        title: format!("Sequence 0 of each controller at {level_label}"),
        panels: panels.into_iter().map(|(p, _)| p).collect(),
        columns,
        lines,
    };
    let paragraph = if run.m() == 1 {
        line_series_paragraph(level_label, rows, first)
    } else {
        plane_text::series_paragraph(run, level_label, rows, first)
    };
    let notes = rows
        .iter()
        .zip(first)
        .filter(|(_, f)| f.is_none())
        .map(|(s, _)| format!("sequence 0 of {} is not on disk: no line", s.name))
        .collect();
    canvas.build(&fig, None, fig.title.clone(), paragraph, notes)
}

fn line_series_paragraph(
    level_label: &str,
    rows: &[&TrialSummary],
    first: &[Option<Sequence0>],
) -> String {
    let per: Vec<String> = rows
        .iter()
        .zip(first)
        .filter_map(|(s, f)| {
            let f = f.as_ref()?;
            let t = f
                .tangents
                .first()
                .map_or(String::new(), |t| format!(", t1 in {}", range(t)));
            Some(format!("{}: δ_P in {}{t}", s.name, range(&f.normals[0])))
        })
        .collect();
    format!(
        "Sequence 0 of each controller at {level_label}, trial by trial, in the scaled coordinates d = S⁻¹(q − q*) of the \
executed task vector: above δ_P = n·d, the deviation normal to the GEM (the goal error is |g_s| δ_P to first order), below t1, \
the first coordinate along the GEM, which leaves the goal unchanged. Read the upper panel for the correction of the goal error: \
the linear loop keeps a share 1 − γ_P of δ_P from one trial to the next, so δ_P stays about 0 and changes sign often. Read the \
lower panel for the deviation along the GEM: with γ_T = 0 (minimum intervention) nothing pulls it back and it wanders like a \
random walk; with γ_T > 0 it is pulled back towards 0. Controllers with the same γ_P see the same noise, so their δ_P lines nearly \
coincide (earlier controllers are drawn wider). Ranges over the sequence: {}.",
        if per.is_empty() {
            "no sequence 0 on disk".to_string()
        } else {
            per.join("; ")
        }
    )
}

fn stat_panel(
    (title, y_desc, empty): (&str, &str, String),
    rows: &[&TrialSummary],
    pick: impl Fn(&TrialSummary) -> Option<Stat>,
    lines: Vec<f64>,
) -> StatPanel {
    StatPanel {
        title: title.to_string(),
        y_desc: y_desc.to_string(),
        stats: rows.iter().map(|s| pick(s)).collect(),
        lines,
        empty,
    }
}

/// What a panel of a tangent coordinate says when there is none.
fn empty_tangent(run: &TrialRun) -> String {
    if run.m() == 1 {
        "no tangent coordinate: the GEM subset has one component".to_string()
    } else {
        format!("no tangent coordinate: {}", no_tangent(run))
    }
}

fn correction(
    run: &TrialRun,
    canvas: &Canvas,
    level_label: &str,
    rows: &[&TrialSummary],
    has_tangent: bool,
) -> Result<Built, ReportError> {
    // One column per coordinate: each normal one, then δ_T.
    let m = run.m();
    let coordinate = |k: usize, s: &TrialSummary| -> Option<CoordinateStats> {
        if k < m {
            s.normals.get(k).cloned()
        } else {
            has_tangent.then(|| s.tangent_mean.clone())
        }
    };
    let name = |k: usize| {
        if k < m {
            run.normal_name(k)
        } else {
            "δ_T".to_string()
        }
    };
    let mut panels = Vec::new();
    for (what, y_desc, lines, pick) in [
        (
            "lag-1 autocorrelation",
            "lag-1 ρ",
            vec![0.0, 1.0],
            (|c: &CoordinateStats| c.lag1) as fn(&CoordinateStats) -> Stat,
        ),
        (
            "error-correction slope",
            "slope of Δδ on δ",
            vec![0.0, -1.0],
            |c: &CoordinateStats| c.slope,
        ),
    ] {
        for k in 0..=m {
            panels.push(stat_panel(
                (
                    &format!("{what} of {}", name(k)),
                    y_desc,
                    empty_tangent(run),
                ),
                rows,
                |s| coordinate(k, s).map(|c| pick(&c)),
                lines.clone(),
            ));
        }
    }
    let fig = CorrectionFigure {
        name: "trials_correction",
        legend: correction_legend(),
        title: format!("Inter-trial error correction at {level_label}"),
        controllers: rows
            .iter()
            .enumerate()
            .map(|(i, s)| (s.name.clone(), controller_colour(i)))
            .collect(),
        panels,
        columns: m + 1,
    };
    if m > 1 {
        let paragraph = plane_text::correction_paragraph(run, level_label, rows, has_tangent);
        return canvas.build(&fig, None, fig.title.clone(), paragraph, Vec::new());
    }
    let per: Vec<String> = rows
        .iter()
        .map(|s| {
            let mut x = format!(
                "{}: δ_P lag-1 {} (expected {}, 1 − γ_P = {}), slope {} (expected {})",
                controller_label(s),
                fmt_stat(&s.normal.lag1),
                fmt_beside(&s.normal.lag1, s.normal.lag1.expected),
                fmt_g(1.0 - s.normal_gain, 3),
                fmt_stat(&s.normal.slope),
                fmt_beside(&s.normal.slope, s.normal.slope.expected),
            );
            if has_tangent {
                x += &format!(
                    "; δ_T lag-1 {} (expected {}), slope {} (expected {})",
                    fmt_stat(&s.tangent_mean.lag1),
                    fmt_beside(&s.tangent_mean.lag1, s.tangent_mean.lag1.expected),
                    fmt_stat(&s.tangent_mean.slope),
                    fmt_beside(&s.tangent_mean.slope, s.tangent_mean.slope.expected),
                );
            }
            x
        })
        .collect();
    let paragraph = format!(
        "For each controller at {level_label}: the lag-1 autocorrelation ρ and the error-correction slope (the least-squares slope \
of Δδ_k = δ_(k+1) − δ_k on δ_k) of δ_P and of δ_T (averaged over the tangent coordinates t_i), pooled over the sequences on disk, \
with 95% bootstrap intervals over sequences as error bars. Black triangles: the linear model's expectation of the same estimator for \
N trials from d_0 = 0; red crosses: its stationary value (ρ = 1 − γ, slope = −γ without execution noise; none where there is no \
stationary law). Grey dashed lines mark ρ = 0, 1 and slopes 0, −1. A coordinate that is corrected completely has ρ ≈ 0 and slope ≈ −1; \
one left alone has ρ ≈ 1 and slope ≈ 0. Here: {}.{}",
        per.join("; "),
        mip_sentence(rows, has_tangent)
    );
    canvas.build(&fig, None, fig.title.clone(), paragraph, Vec::new())
}

/// What minimum intervention (γ_T = 0, γ_P > 0) shows, one sentence per
/// such controller (empty without one).
fn mip_sentence(rows: &[&TrialSummary], has_tangent: bool) -> String {
    if !has_tangent {
        return String::new();
    }
    rows.iter()
        .filter(|s| s.tangent_gain == 0.0 && s.normal_gain > 0.0)
        .map(|s| {
            format!(
                " Minimum intervention ({}): δ_T wanders (α = {}, lag-1 = {}) while δ_P is corrected (lag-1 = {}, near 1 − γ_P = {}).",
                s.name,
                fmt_beside(&s.tangent_mean.dfa_alpha, s.tangent_mean.dfa_alpha.estimate),
                fmt_beside(&s.tangent_mean.lag1, s.tangent_mean.lag1.estimate),
                fmt_beside(&s.normal.lag1, s.normal.lag1.estimate),
                fmt_g(1.0 - s.normal_gain, 3)
            )
        })
        .collect()
}

fn dfa_curve(i: usize, s: &TrialSummary, c: &CoordinateStats) -> DfaCurve {
    let pts = |v: &[Option<f64>]| -> Vec<(f64, f64)> {
        s.windows
            .iter()
            .zip(v)
            .filter_map(|(n, f)| f.map(|f| (*n as f64, f)))
            .collect()
    };
    DfaCurve {
        label: format!(
            "{}: α = {} (exp. {})",
            s.name,
            fmt_stat(&c.dfa_alpha),
            fmt_beside(&c.dfa_alpha, c.dfa_alpha.expected)
        ),
        colour: controller_colour(i),
        measured: pts(&c.fluctuation),
        expected: pts(&c.fluctuation_expected),
    }
}

fn dfa(
    run: &TrialRun,
    canvas: &Canvas,
    level_label: &str,
    rows: &[&TrialSummary],
) -> Result<Built, ReportError> {
    // One panel per normal coordinate, then t1.
    let mut panels: Vec<DfaPanel> = (0..run.m())
        .map(|k| DfaPanel {
            title: format!("DFA of {}", run.normal_name(k)),
            curves: rows
                .iter()
                .enumerate()
                .filter_map(|(i, s)| s.normals.get(k).map(|c| dfa_curve(i, s, c)))
                .collect(),
            empty: "no fluctuation function at this level".to_string(),
        })
        .collect();
    panels.push(DfaPanel {
        title: "DFA of t1".to_string(),
        curves: rows
            .iter()
            .enumerate()
            .filter_map(|(i, s)| s.tangent.first().map(|c| dfa_curve(i, s, c)))
            .collect(),
        empty: empty_tangent(run),
    });
    let fig = DfaFigure {
        title: format!("Detrended fluctuation analysis at {level_label}"),
        panels,
    };
    if run.m() > 1 {
        let paragraph = plane_text::dfa_paragraph(run, level_label, rows);
        return canvas.build(&fig, None, fig.title.clone(), paragraph, Vec::new());
    }
    let windows = windows(rows);
    let per: Vec<String> = rows
        .iter()
        .map(|s| {
            let t = s.tangent.first().map_or(String::new(), |c| {
                format!(
                    ", t1 α = {} (expected {})",
                    fmt_stat(&c.dfa_alpha),
                    fmt_beside(&c.dfa_alpha, c.dfa_alpha.expected)
                )
            });
            format!(
                "{}: δ_P α = {} (expected {}){t}",
                s.name,
                fmt_stat(&s.normal.dfa_alpha),
                fmt_beside(&s.normal.dfa_alpha, s.normal.dfa_alpha.expected)
            )
        })
        .collect();
    let paragraph = format!(
        "DFA1 of δ_P (left) and t1 (right) at {level_label}: F(n) is the root-mean-square deviation of the integrated, \
mean-removed series from its least-squares line in windows of n trials, pooled over the sequences on disk (windows n = {windows}), \
on log-log axes; solid lines with dots are measured, dashed lines in the same colour are the linear model's expectation. The DFA \
exponent α is the slope of log F(n) against log n (the fitted value is in the legend with the expected one): α ≈ 0.5 means \
uncorrelated fluctuations (every deviation corrected at once), α ≈ 1.5 a random walk (nothing corrected), and values in between a \
persistent series, corrected slowly. Here, with 95% bootstrap intervals: {}.",
        per.join("; ")
    );
    canvas.build(&fig, None, fig.title.clone(), paragraph, Vec::new())
}

/// The level the figures are drawn at: its run, noise multiplier and
/// label, its summary per controller and sequence 0 of each.
pub(crate) struct Level<'a> {
    pub run: &'a TrialRun,
    pub noise: f64,
    pub label: &'a str,
    pub rows: &'a [&'a TrialSummary],
    pub first: &'a [Option<Sequence0>],
}

/// Draw the four figures at one level.
pub(crate) fn figures(canvas: &Canvas, lv: &Level) -> Result<TrialFigures, ReportError> {
    let (run, level_label, rows, first) = (lv.run, lv.label, lv.rows, lv.first);
    let has_tangent = rows.iter().any(|s| !s.tangent.is_empty());
    let mut figures = vec![
        series(run, canvas, level_label, rows, first, has_tangent)?,
        correction(run, canvas, level_label, rows, has_tangent)?,
        dfa(run, canvas, level_label, rows)?,
    ];
    let mut skipped = Vec::new();
    match section_trials_gem::gem(canvas, lv)? {
        section_trials_gem::Outcome::Drawn(b) => figures.push(*b),
        section_trials_gem::Outcome::Skipped(why) => skipped.push(why),
    }
    Ok(TrialFigures { figures, skipped })
}

/// `4, 5, 6, …`: the DFA windows of `rows`.
pub(crate) fn windows(rows: &[&TrialSummary]) -> String {
    rows.first().map_or(String::new(), |s| {
        s.windows
            .iter()
            .map(|n| n.to_string())
            .collect::<Vec<_>>()
            .join(", ")
    })
}

/// Why a panel of the tangent coordinates is empty.
pub(crate) fn no_tangent(run: &TrialRun) -> String {
    if run.m() == 1 {
        "the GEM subset has one component: there is no direction along the GEM".to_string()
    } else {
        format!(
            "the GEM subset has {} components, as many as the goal: there is no direction along the GEM",
            run.m()
        )
    }
}
