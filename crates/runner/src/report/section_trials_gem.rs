//! `trials_gem` of a sequence experiment, with its paragraph: the line
//! task's executed q in its GEM view at q*, or for a goal of m > 1
//! components the trial walk in the normal and the tangent space.

use super::colour::ColourScale;
use super::data::RunInfo;
use super::fig_plane::ViewShot;
use super::fig_trials_gem::{GemPanel, TrialView, TrialsGemFigure};
use super::gem_view::GemView;
use super::section_trials::{controller_label, Level, Sequence0, Series};
use super::text_trials_plane as plane_text;
use super::trials_run::TrialRun;
use super::util::fmt_g;
use super::{Built, Canvas, ReportError};
use crate::analysis::trial_summary::TrialSummary;

/// A figure drawn, or why it was not (a note in the report).
pub(crate) enum Outcome {
    Drawn(Box<Built>),
    Skipped(String),
}

pub(crate) fn gem(canvas: &Canvas, lv: &Level) -> Result<Outcome, ReportError> {
    let Some(line) = lv.run.line() else {
        return coordinate_gem(lv.run, canvas, lv.label, lv.rows, lv.first);
    };
    line_gem(line, canvas, lv.noise, lv.label, lv.rows, lv.first)
}

/// `fig` drawn with `paragraph` and a note for each controller whose
/// sequence 0 is not on disk (`panel`: what says so in the figure).
fn drawn(
    canvas: &Canvas,
    fig: &TrialsGemFigure,
    paragraph: String,
    (rows, first): (&[&TrialSummary], &[Option<Sequence0>]),
    panel: &str,
) -> Result<Outcome, ReportError> {
    let notes = rows
        .iter()
        .zip(first)
        .filter(|(_, f)| f.is_none())
        .map(|(s, _)| format!("sequence 0 of {} is not on disk: {panel}", s.name))
        .collect();
    Ok(Outcome::Drawn(Box::new(canvas.build(
        fig,
        None,
        fig.title.clone(),
        paragraph,
        notes,
    )?)))
}

/// The pairs of coordinates of the GEM view of a goal of m > 1
/// components, one row of panels each: the normal space (n1, n2) and the
/// tangent space (t1, t2), or t1 against n1 with one tangent direction.
fn coordinate_rows(run: &TrialRun) -> Vec<([String; 3], [Series; 2])> {
    let mut v = vec![(
        [
            "normal space".to_string(),
            run.normal_name(0),
            run.normal_name(1),
        ],
        [Series::Normal(0), Series::Normal(1)],
    )];
    match run.tangent_dims {
        0 => {}
        1 => v.push((
            [
                "along the GEM".to_string(),
                "t1".to_string(),
                run.normal_name(0),
            ],
            [Series::Tangent(0), Series::Normal(0)],
        )),
        _ => v.push((
            [
                "tangent space".to_string(),
                "t1".to_string(),
                "t2".to_string(),
            ],
            [Series::Tangent(0), Series::Tangent(1)],
        )),
    }
    v
}

/// `trials_gem` of a goal of m > 1 components: sequence 0's walk in the
/// normal and the tangent space, every panel on one scale.
fn coordinate_gem(
    run: &TrialRun,
    canvas: &Canvas,
    level_label: &str,
    rows: &[&TrialSummary],
    first: &[Option<Sequence0>],
) -> Result<Outcome, ReportError> {
    let pairs = coordinate_rows(run);
    let trials = rows.first().map_or(1, |s| s.trials);
    let mut panels = Vec::new();
    for (_, [x, y]) in &pairs {
        for (s, f) in rows.iter().zip(first) {
            let walk = f.as_ref().and_then(|f| {
                let (xs, ys) = (x.of(f)?, y.of(f)?);
                Some(
                    xs.iter()
                        .zip(&ys)
                        .zip(&f.ok)
                        .map(|((a, b), ok)| ViewShot {
                            d: [a.1, b.1, 0.0],
                            goal: ok.then_some(a.0),
                        })
                        .collect(),
                )
            });
            panels.push(GemPanel {
                title: s.name.clone(),
                trials: walk.unwrap_or_default(),
            });
        }
    }
    let fig = TrialsGemFigure {
        title: match run.tangent_dims {
            0 => format!("Sequence 0 in the normal space at {level_label}"),
            _ => format!("Sequence 0 in the normal and the tangent space at {level_label}"),
        },
        view: TrialView::Coordinates(pairs.iter().map(|p| p.0.clone()).collect()),
        colours: ColourScale::trials(trials),
        panels,
    };
    let paragraph = plane_text::gem_paragraph(run, level_label, rows, first, trials);
    let on_disk = (rows, first);
    drawn(canvas, &fig, paragraph, on_disk, "its panels say so")
}

fn line_gem(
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
        view: TrialView::Task(view.clone()),
        colours: ColourScale::trials(trials),
        panels,
    };
    let drift: Vec<String> = rows
        .iter()
        .zip(first)
        .filter_map(|(s, f)| {
            let t = f.as_ref()?.tangents.first()?;
            let far = t.iter().map(|v| v.abs()).fold(0.0, f64::max);
            let sd = f.as_ref().map(|f| rms(&f.normals[0])).unwrap_or(0.0);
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
    let on_disk = (rows, first);
    drawn(canvas, &fig, paragraph, on_disk, "its panel says so")
}

/// Root mean square of `v` (0 when empty).
pub(crate) fn rms(v: &[f64]) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt()
}
