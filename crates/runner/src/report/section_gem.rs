//! The report's Figures 4 and 5: the GEM view of the experiment's subset at
//! q* and the shots of one level in it, with their text.

use super::colour::ColourScale;
use super::data::{LevelShots, RunInfo, ShotRow, SCATTER_MAX};
use super::fig_gem::{GemFigure, ShotsFigure};
use super::fig_plane::ViewShot;
use super::gem_view::{Axis, GemView, ZERO_SIGMA_HALF_WIDTH};
use super::symbols::symbol;
use super::util::{fmt_g, fmt_opt};
use super::{Built, Canvas, LevelPrediction, ReportError, CAMERA};

/// The notes of the view itself (shared by Figures 4 and 5).
fn view_notes(view: &GemView, run: &RunInfo, noise: f64) -> Vec<String> {
    let mut notes = Vec::new();
    match view {
        GemView::None(why) => notes.push(why.clone()),
        _ if !view.tangent_ok() => notes.push(match view {
            GemView::Plane { axes, .. } => format!(
                "∂f/∂{} = {} at q*: the tangent plane cannot be solved for it and is not drawn",
                symbol(axes[2].c),
                fmt_g(axes[2].g, 6)
            ),
            _ => "the gradient vanishes on the view: the tangent line is not drawn".to_string(),
        }),
        _ => {}
    }
    for a in view.axes() {
        if !Axis::perturbed(run, noise, a.c) {
            notes.push(format!(
                "{} is not perturbed at this level: the view spans ±{} {} in that direction",
                symbol(a.c),
                fmt_g(ZERO_SIGMA_HALF_WIDTH, 3),
                a.c.unit()
            ));
        }
    }
    notes
}

/// The view's shape and axes, one sentence for the paragraphs.
fn view_text(view: &GemView, level_label: &str) -> String {
    let qs = view
        .axes()
        .iter()
        .map(|a| format!("{}* = {} {}", symbol(a.c), fmt_g(a.q0, 6), a.c.unit()))
        .collect::<Vec<_>>()
        .join(", ");
    let span = format!(
        "the view spans ±3σ of {level_label} along each axis (±{} SI units where σ is zero)",
        fmt_g(ZERO_SIGMA_HALF_WIDTH, 3)
    );
    match view {
        GemView::None(_) => String::new(),
        GemView::Line(_) => format!(
            "The tangent line of the goal-equivalent manifold at q* in the 2-D task space {} of the GEM subset, the other components \
held at q*: {}. Axes are deviations from q* ({qs}; q* is the red dot at the origin), in SI units with the power of ten shown in each \
axis label; {span}. Every point of the line gives f(q) = f(q*) to first order.",
            view.components(),
            view.equation()
        ),
        GemView::Plane { .. } => format!(
            "The tangent plane of the goal-equivalent manifold at q* in the 3-D task space {}, the other components held at q*: {}. \
This is the thesis's eq (29) with its missing minus sign restored (docs/model.md, \"Errata in the thesis\"), so the plane is tilted the opposite way to the \
thesis's Figure 4; it is solved for the drawn component along which the noise moves f most (largest |∂f/∂q_i| σ_i). Axes are \
deviations from q* ({qs}; q* is the red dot at the origin), in SI units with the power of ten shown in each axis label; {span}. Every \
point of the plane gives f(q) = f(q*) to first order. {}Fixed camera: pitch = {} rad, yaw = {} rad, scale = {}.",
            view.components(),
            view.equation(),
            match view.why() {
                w if w.is_empty() => String::new(),
                w => format!("{w} "),
            },
            CAMERA.pitch,
            CAMERA.yaw,
            CAMERA.scale
        ),
    }
}

/// The deviations of row `r` along the view's axes (0 for missing axes).
fn view_shot(view: &GemView, r: &ShotRow, q_star: &[f64], target: f64) -> ViewShot {
    let mut d = [0.0; 3];
    for (k, a) in view.axes().iter().enumerate() {
        d[k] = r.q[a.c.index()] - q_star[a.c.index()];
    }
    ViewShot {
        d,
        goal: r.ok_y().map(|y| y - target),
    }
}

/// Draw Figures 4 and 5 for the level with multiplier `noise`.
pub(crate) fn figures(
    run: &RunInfo,
    canvas: &Canvas,
    noise: f64,
    level_label: &str,
    shots: &LevelShots,
    prediction: &LevelPrediction,
) -> Result<Vec<Built>, ReportError> {
    let view = GemView::of(run, noise);
    let notes = view_notes(&view, run, noise);
    let f4 = GemFigure {
        view: view.clone(),
        level_label: level_label.to_string(),
    };
    let p4 = match &view {
        GemView::None(why) => format!(
            "No GEM view: {why}. The GEM subset ({}) has one component, so the goal-equivalent manifold near q* is q* itself and \
there is no tangent line or plane to draw. Corresponds to thesis Figure 4.",
            run.subset.iter().map(|c| c.name()).collect::<Vec<_>>().join(", ")
        ),
        _ => format!("{} Corresponds to thesis Figure 4.", view_text(&view, level_label)),
    };
    let b4 = canvas.build(&f4, Some("Figure 4"), f4.title(), p4, notes.clone())?;

    let target = run.target;
    let q0 = run.q_star.0;
    let finite_q = |r: &&ShotRow| r.q.iter().all(|v| v.is_finite());
    let drawn: Vec<ViewShot> = match view {
        GemView::None(_) => Vec::new(),
        _ => shots
            .first
            .iter()
            .filter(finite_q)
            .map(|r| view_shot(&view, r, &q0, target))
            .collect(),
    };
    let strip: Vec<(f64, f64, f64)> = shots
        .first
        .iter()
        .filter_map(|r| {
            r.ok_y()
                .map(|y| (r.shot as f64, y - run.y_star, y - target))
        })
        .collect();
    let goals: Vec<f64> = strip.iter().map(|p| p.2).collect();
    let lin = prediction.linear_std.filter(|s| s.is_finite() && *s > 0.0);
    let colours = (!goals.is_empty()).then(|| {
        ColourScale::about(
            run.y_star - target,
            &goals,
            lin.unwrap_or(0.0),
            ("goal error y_final − y_T".to_string(), "m".to_string()),
        )
    });
    let n_failed = shots.present - shots.ok;
    let f5 = ShotsFigure {
        view: view.clone(),
        level_label: level_label.to_string(),
        shots: drawn,
        colours: colours.clone(),
        strip,
        y_star: run.y_star,
        linear: lin.map(|s| (s, prediction.mean_shift.unwrap_or(0.0))),
        present: shots.present as usize,
    };
    let mut notes5 = notes;
    if shots.present == 0 {
        notes5.push(format!("{level_label} has no shot files on disk"));
    } else if n_failed > 0 {
        notes5.push(format!(
            "{n_failed} of {} shots failed (status other than `ok`): drawn as crosses on the left, left out of y_final",
            shots.present
        ));
    }
    if shots.present as usize > SCATTER_MAX {
        notes5.push(format!(
            "the first {SCATTER_MAX} of the level's {} shots (by shot index) are drawn",
            shots.present
        ));
    }
    if shots.ok == 1 {
        notes5.push("only one ok shot: no spread of y_final".to_string());
    }
    let left = match &view {
        GemView::None(why) => format!("Left: no GEM view ({why})."),
        _ => format!(
            "Left: the {n} shots of {level_label} as points {} − q* in the view of Figure 4 ({nok} ok, {nf} failed), semi-transparent \
and coloured by their goal error y_final − y_T{scale}. Shots near the {what} land near f(q*); the spread normal to it is what reaches \
the target.",
            view.components(),
            n = shots.present,
            nok = shots.ok,
            nf = n_failed,
            what = if matches!(view, GemView::Line(_)) { "line" } else { "plane" },
            scale = colours.as_ref().map_or(String::new(), |c| format!(
                " on a viridis scale centred on the goal error of q* itself, f(q*) − y_T = {} m, and saturating beyond ±{} m (the {}th \
percentile of the shots' distance from it)",
                fmt_g(c.centre, 4),
                fmt_g(c.half, 3),
                (super::colour::QUANTILE * 100.0).round()
            )),
        ),
    };
    let p5 = format!(
        "{left} Right: y_final − f(q*) of every ok shot against its shot index (thesis: a strip of y_Pf values), in the same colours, \
with f(q*) = {ys} m dashed red, the mean of the ok shots ({mean} m, sample std {sd} m; the thesis marks it with a red star) solid blue \
beneath it, and the linear prediction's mean ± 2σ_lin (σ_lin = {ls} m) as grey dashed lines. Corresponds to thesis Figure 5.",
        ys = fmt_g(run.y_star, 7),
        mean = fmt_opt(shots.y.mean(), 7),
        sd = fmt_opt(shots.y.std(), 4),
        ls = fmt_opt(prediction.linear_std, 4),
    );
    let b5 = canvas.build(&f5, Some("Figure 5"), f5.title(), p5, notes5)?;
    Ok(vec![b4, b5])
}
