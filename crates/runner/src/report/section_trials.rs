//! The figures of a sequence experiment's report at one level, each with
//! its paragraph: `trials_series`, `trials_correction`, `trials_dfa` and
//! `trials_gem`.

use super::colour::ColourScale;
use super::data::RunInfo;
use super::fig_plane::ViewShot;
use super::fig_trials_dfa::{DfaCurve, DfaFigure, DfaPanel};
use super::fig_trials_gem::{GemPanel, TrialsGemFigure};
use super::fig_trials_series::{SeriesFigure, SeriesLine};
use super::fig_trials_stats::{CorrectionFigure, StatPanel};
use super::gem_view::GemView;
use super::trials::controller_colour;
use super::util::{fmt_g, min_max, render_rows};
use super::{Built, Canvas, ReportError};
use crate::analysis::trial_summary::{CoordinateStats, Stat, TrialSummary};
use crate::analysis::trial_tables::{prediction, stat_cell};
use airgem_core::task::N_TASK;

/// Sequence 0 of one controller at the report's level, trial by trial.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Sequence0 {
    /// Trial index k.
    pub trial: Vec<u64>,
    /// δ_P.
    pub normal: Vec<f64>,
    /// t1 (`None` without a tangent direction).
    pub t1: Option<Vec<f64>>,
    /// The executed task vector q_k, SI.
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

/// `mip (γ_P = 0.5, γ_T = 0)`.
pub(crate) fn controller_label(s: &TrialSummary) -> String {
    format!(
        "{} (γ_P = {}, γ_T = {})",
        s.name,
        fmt_g(s.normal_gain, 3),
        fmt_g(s.tangent_gain, 3)
    )
}

fn points(s: &Sequence0, v: &[f64]) -> Vec<(f64, f64)> {
    s.trial
        .iter()
        .zip(v)
        .map(|(k, y)| (*k as f64, *y))
        .collect()
}

/// The range of a series, `[a, b]`.
fn range(v: &[f64]) -> String {
    min_max(v.iter().copied()).map_or("—".to_string(), |(a, b)| {
        format!("[{}, {}]", fmt_g(a, 3), fmt_g(b, 3))
    })
}

fn series(
    canvas: &Canvas,
    level_label: &str,
    rows: &[&TrialSummary],
    first: &[Option<Sequence0>],
    has_tangent: bool,
) -> Result<Built, ReportError> {
    let lines: Vec<SeriesLine> = rows
        .iter()
        .zip(first)
        .enumerate()
        .map(|(i, (s, f))| SeriesLine {
            name: s.name.clone(),
            colour: controller_colour(i),
            normal: f.as_ref().map(|f| points(f, &f.normal)),
            t1: f.as_ref().and_then(|f| f.t1.as_ref().map(|t| points(f, t))),
        })
        .collect();
    let no_tangent = (!has_tangent).then(|| {
        "the GEM subset has one component: there is no direction along the GEM".to_string()
    });
    let fig = SeriesFigure {
        title: format!("Sequence 0 of each controller at {level_label}"),
        lines,
        no_tangent,
    };
    let per: Vec<String> = rows
        .iter()
        .zip(first)
        .filter_map(|(s, f)| {
            let f = f.as_ref()?;
            let t =
                f.t1.as_ref()
                    .map_or(String::new(), |t| format!(", t1 in {}", range(t)));
            Some(format!("{}: δ_P in {}{t}", s.name, range(&f.normal)))
        })
        .collect();
    let paragraph = format!(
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
    );
    let notes = rows
        .iter()
        .zip(first)
        .filter(|(_, f)| f.is_none())
        .map(|(s, _)| format!("sequence 0 of {} is not on disk: no line", s.name))
        .collect();
    canvas.build(&fig, None, fig.title.clone(), paragraph, notes)
}

fn stat_panel(
    title: &str,
    y_desc: &str,
    rows: &[&TrialSummary],
    pick: impl Fn(&TrialSummary) -> Option<Stat>,
    lines: Vec<f64>,
) -> StatPanel {
    StatPanel {
        title: title.to_string(),
        y_desc: y_desc.to_string(),
        stats: rows.iter().map(|s| pick(s)).collect(),
        lines,
        empty: "no tangent coordinate: the GEM subset has one component".to_string(),
    }
}

fn correction(
    canvas: &Canvas,
    level_label: &str,
    rows: &[&TrialSummary],
    has_tangent: bool,
) -> Result<Built, ReportError> {
    let t = |f: fn(&CoordinateStats) -> Stat| {
        move |s: &TrialSummary| has_tangent.then(|| f(&s.tangent_mean))
    };
    let panels = vec![
        stat_panel(
            "lag-1 autocorrelation of δ_P",
            "lag-1 ρ",
            rows,
            |s| Some(s.normal.lag1),
            vec![0.0, 1.0],
        ),
        stat_panel(
            "lag-1 autocorrelation of δ_T",
            "lag-1 ρ",
            rows,
            t(|c| c.lag1),
            vec![0.0, 1.0],
        ),
        stat_panel(
            "error-correction slope of δ_P",
            "slope of Δδ on δ",
            rows,
            |s| Some(s.normal.slope),
            vec![0.0, -1.0],
        ),
        stat_panel(
            "error-correction slope of δ_T",
            "slope of Δδ on δ",
            rows,
            t(|c| c.slope),
            vec![0.0, -1.0],
        ),
    ];
    let fig = CorrectionFigure {
        title: format!("Inter-trial error correction at {level_label}"),
        controllers: rows
            .iter()
            .enumerate()
            .map(|(i, s)| (s.name.clone(), controller_colour(i)))
            .collect(),
        panels,
    };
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

fn dfa(canvas: &Canvas, level_label: &str, rows: &[&TrialSummary]) -> Result<Built, ReportError> {
    let normal = DfaPanel {
        title: "DFA of δ_P".to_string(),
        curves: rows
            .iter()
            .enumerate()
            .map(|(i, s)| dfa_curve(i, s, &s.normal))
            .collect(),
        empty: "no fluctuation function at this level".to_string(),
    };
    let t1 = DfaPanel {
        title: "DFA of t1".to_string(),
        curves: rows
            .iter()
            .enumerate()
            .filter_map(|(i, s)| s.tangent.first().map(|c| dfa_curve(i, s, c)))
            .collect(),
        empty: "no tangent coordinate: the GEM subset has one component".to_string(),
    };
    let fig = DfaFigure {
        title: format!("Detrended fluctuation analysis at {level_label}"),
        panels: [normal, t1],
    };
    let windows = rows.first().map_or(String::new(), |s| {
        s.windows
            .iter()
            .map(|n| n.to_string())
            .collect::<Vec<_>>()
            .join(", ")
    });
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

/// A figure drawn, or why it was not (a note in the report).
enum Outcome {
    Drawn(Box<Built>),
    Skipped(String),
}

fn gem(
    run: &RunInfo,
    canvas: &Canvas,
    noise: f64,
    level_label: &str,
    rows: &[&TrialSummary],
    first: &[Option<Sequence0>],
) -> Result<Outcome, ReportError> {
    let view = GemView::of(run, noise);
    if let GemView::None(why) = &view {
        return Ok(Outcome::Skipped(format!("trials_gem skipped: {why}")));
    }
    let q0 = run.q_star.0;
    let trials = rows.first().map_or(1, |s| s.trials);
    let panels: Vec<GemPanel> = rows
        .iter()
        .zip(first)
        .map(|(s, f)| GemPanel {
            title: controller_label(s),
            trials: f.as_ref().map_or(Vec::new(), |f| {
                f.q.iter()
                    .zip(&f.trial)
                    .zip(&f.ok)
                    .filter(|((q, _), _)| q.iter().all(|v| v.is_finite()))
                    .map(|((q, k), ok)| {
                        let mut d = [0.0; 3];
                        for (j, a) in view.axes().iter().enumerate() {
                            d[j] = q[a.c.index()] - q0[a.c.index()];
                        }
                        ViewShot {
                            d,
                            goal: ok.then_some(*k as f64),
                        }
                    })
                    .collect()
            }),
        })
        .collect();
    let shape = match view {
        GemView::Line(_) => "tangent line",
        _ => "tangent plane",
    };
    let fig = TrialsGemFigure {
        title: format!(
            "Sequence 0 in the GEM view {} at {level_label}",
            view.components()
        ),
        view: view.clone(),
        colours: ColourScale::trials(trials),
        panels,
    };
    let drift: Vec<String> = rows
        .iter()
        .zip(first)
        .filter_map(|(s, f)| {
            let t = f.as_ref()?.t1.as_ref()?;
            let far = t.iter().map(|v| v.abs()).fold(0.0, f64::max);
            let sd = f.as_ref().map(|f| rms(&f.normal)).unwrap_or(0.0);
            Some(format!(
                "{}: largest |t1| {}, rms δ_P {}",
                s.name,
                fmt_g(far, 3),
                fmt_g(sd, 3)
            ))
        })
        .collect();
    let paragraph = format!(
        "Sequence 0's executed task vectors q_k − q* of each controller (one panel each) in the GEM view {comp} at q*, over the \
{shape} ∇f·Δq = 0 ({eq}), the other components held at q*; points are coloured by trial index k on viridis, from dark purple \
(k = 0) to yellow (k = {last}), failed trials as purple crosses, q* as the red dot. Points on the {shape} reach the goal to first \
order, so distance from it is goal error and movement along it is not. With γ_T = 0 (minimum intervention) the colours drift along \
the {shape}, later trials far from q*; with γ_T > 0 they stay in a cloud about q*, tighter the larger γ_T. Per controller, in the \
scaled coordinates: {}.{}",
        if drift.is_empty() { "no sequence 0 on disk".to_string() } else { drift.join("; ") },
        match view.why() {
            w if w.is_empty() => String::new(),
            w => format!(" {w}"),
        },
        comp = view.components(),
        eq = view.equation(),
        last = trials.saturating_sub(1),
    );
    let notes = rows
        .iter()
        .zip(first)
        .filter(|(_, f)| f.is_none())
        .map(|(s, _)| format!("sequence 0 of {} is not on disk: its panel says so", s.name))
        .collect();
    Ok(Outcome::Drawn(Box::new(canvas.build(
        &fig,
        None,
        fig.title.clone(),
        paragraph,
        notes,
    )?)))
}

/// Root mean square of `v` (0 when empty).
fn rms(v: &[f64]) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt()
}

/// Draw the four figures at one level (`rows`: its summary per
/// controller; `first`: sequence 0 of each).
pub(crate) fn figures(
    run: &RunInfo,
    canvas: &Canvas,
    noise: f64,
    level_label: &str,
    rows: &[&TrialSummary],
    first: &[Option<Sequence0>],
) -> Result<TrialFigures, ReportError> {
    let has_tangent = rows.iter().any(|s| !s.tangent.is_empty());
    let mut figures = vec![
        series(canvas, level_label, rows, first, has_tangent)?,
        correction(canvas, level_label, rows, has_tangent)?,
        dfa(canvas, level_label, rows)?,
    ];
    let mut skipped = Vec::new();
    match gem(run, canvas, noise, level_label, rows, first)? {
        Outcome::Drawn(b) => figures.push(*b),
        Outcome::Skipped(why) => skipped.push(why),
    }
    Ok(TrialFigures { figures, skipped })
}
