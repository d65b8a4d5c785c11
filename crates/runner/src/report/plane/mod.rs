//! The report of a plane-task shot experiment (`"goal": "plane"`): the
//! rest points of one level around the target with the measured and
//! predicted 95% ellipses (`plane_rest`), the shot at q* on the table
//! (`plane_arm`), the level's shots in the GEM's 2-D normal space and in
//! its tangent space (`plane_gem_normal`, `plane_gem_tangent`), and for
//! runs of two or more levels the sweep plots of each rest-point
//! component and of the distance ([`PLANE_SWEEP_FIGURES`]); the
//! stick/slide and bounce shares per level (`plane_regimes`) where they
//! vary. The text speaks of the rest point, its covariance and ellipses
//! and the 2-D normal space, from the same [`LevelSummary`]s as
//! `summary.md`.
//!
//! It goes the way of every report (parts digest, summary, figures,
//! document, [`finish`]); only the dataset's record and rows are read, never
//! the line task's geometry. A plane *sequence* experiment has the report
//! of every sequence experiment ([`super::trials`]).

mod clip;
mod fig_arm;
mod fig_gem;
mod fig_rest;
mod info;
mod rows;
mod scale;
mod sweep;
mod text;

pub(crate) use info::PlaneRun;
pub use sweep::{PLANE_REGIMES_FIGURE, PLANE_SWEEP_FIGURES};
pub(crate) use text::plane_run_table;

use super::util::{fmt_g, fmt_opt};
use super::{
    contents, default_level, figures_dir, finish, plot, state, Built, Canvas, Coverage, Drawing,
    Report, ReportError, ReportOptions,
};
use crate::analysis::level::LevelSummary;
use crate::analysis::summary::{summarize, warnings};
use crate::report::data::SCATTER_MAX;
use crate::store::parts_digest::summarized_parts_digest;
use crate::store::Dataset;
use fig_gem::{GemFigure, GemPoint, Space};
use fig_rest::RestFigure;
use rows::{level_rows, PlaneRows, Regimes};
use scale::{DistanceScale, Length};
use std::path::Path;

/// Basenames of the per-level figures of the plane task, in report order
/// (`plane_gem_tangent` needs two tangent directions).
pub const PLANE_FIGURES: [&str; 4] = [
    "plane_rest",
    "plane_arm",
    "plane_gem_normal",
    "plane_gem_tangent",
];

/// Draw the plane report of the shot experiment `ds` in `out`.
pub(super) fn report(
    ds: &Dataset,
    out: &Path,
    opts: &ReportOptions,
) -> Result<Report, ReportError> {
    let rec = ds.record();
    let task = rec.manifest.task;
    let run = PlaneRun::of(rec).ok_or(ReportError::Unsupported { task: task.name() })?;
    let n_levels = run.levels.len();
    let level = opts.level.unwrap_or_else(|| default_level(n_levels));
    if level >= n_levels {
        return Err(ReportError::NoSuchLevel {
            level,
            count: n_levels,
        });
    }
    let parts_digest = summarized_parts_digest(ds)?;
    let summary = summarize(ds)?;
    plot::ensure_font()?;
    state::forget(out)?;
    let coverage = Coverage {
        present: summary.iter().map(|l| l.present).sum(),
        planned: summary.iter().map(|l| l.shots).sum(),
        unit: "shots",
    };
    let (shown, regimes) = all_level_rows(ds, n_levels, level)?;
    let level_label = format!("level {level} (noise ×{})", fmt_g(run.levels[level], 4));
    let title = contents::title(&run.name, &coverage);
    let fig_dir = figures_dir(out)?;
    let canvas = Canvas {
        out,
        dir: &fig_dir,
        banner: coverage.label(),
    };
    let mut built = Vec::new();
    let mut skipped = Vec::new();
    built.push(rest_figure(
        &run,
        &canvas,
        &summary[level],
        &shown,
        &level_label,
    )?);
    built.push(arm_figure(&run, &canvas)?);
    built.push(gem_figure(
        &run,
        &canvas,
        Space::Normal,
        &shown,
        &summary[level],
        &level_label,
    )?);
    if run.tangent_dims >= 2 {
        built.push(gem_figure(
            &run,
            &canvas,
            Space::Tangent,
            &shown,
            &summary[level],
            &level_label,
        )?);
    } else {
        skipped.push(format!(
            "plane_gem_tangent skipped: the GEM subset ({}) has {} tangent direction(s); the view needs 2",
            run.subset_names(),
            run.tangent_dims
        ));
    }
    if n_levels < 2 {
        skipped.push(format!(
            "sweep plots ({}) skipped: the run has only {n_levels} level; they need at least 2",
            PLANE_SWEEP_FIGURES.join(", ")
        ));
    } else {
        let names = [run.spec.goals[0].name, run.spec.goals[1].name];
        for (fig, title, paragraph) in sweep::figures(names, &summary) {
            built.push(canvas.build(&fig, None, title, paragraph, dropped(&fig))?);
        }
    }
    if sweep::regimes_vary(&regimes) {
        let (fig, title, paragraph) = sweep::regimes_figure(&summary, &regimes);
        built.push(canvas.build(&fig, None, title, paragraph, Vec::new())?);
    }
    let warnings = warnings(rec, &summary);
    let blocks = text::blocks(
        &run,
        &summary,
        &text::Drawn {
            title: &title,
            coverage: &coverage,
            level,
            level_label: &level_label,
            figures: &built,
            skipped: &skipped,
            warnings: &warnings,
            regimes: &regimes,
        },
    );
    finish(
        ds,
        out,
        &blocks,
        &title,
        Drawing {
            level,
            levels: n_levels,
            coverage,
            parts_digest,
            figures: built,
            skipped,
        },
    )
}

/// Every level's rows: those of the shown `level` in full, and every
/// level's regimes.
fn all_level_rows(
    ds: &Dataset,
    n_levels: usize,
    level: usize,
) -> Result<(PlaneRows, Vec<Regimes>), ReportError> {
    let mut shown = PlaneRows::default();
    let mut regimes = Vec::with_capacity(n_levels);
    for l in 0..n_levels {
        let r = level_rows(ds, l, l == level)?;
        regimes.push(r.regimes.clone());
        if l == level {
            shown = r;
        }
    }
    Ok((shown, regimes))
}

/// The note of a sweep figure whose log axes cannot show some values.
fn dropped(fig: &super::fig_sweep::SweepFigure) -> Vec<String> {
    match fig.dropped() {
        0 => Vec::new(),
        n => vec![format!(
            "{n} value(s) that are not positive cannot be shown on the logarithmic axes"
        )],
    }
}

/// The notes every per-level figure carries about its sample.
fn sample_notes(shown: &PlaneRows, level_label: &str) -> Vec<String> {
    let mut notes = Vec::new();
    if shown.present == 0 {
        notes.push(format!("{level_label} has no shot files on disk"));
    } else if shown.present > shown.ok {
        notes.push(format!(
            "{} of {} shots failed (status other than `ok`): they have no rest point",
            shown.present - shown.ok,
            shown.present
        ));
    }
    if shown.present as usize > SCATTER_MAX {
        notes.push(format!(
            "the first {SCATTER_MAX} of the level's {} shots (by shot index) are drawn",
            shown.present
        ));
    }
    notes
}

/// A length in the unit that reads best, with `sig` digits.
fn length(v: f64, sig: usize) -> String {
    let l = Length::for_extent(v.abs());
    format!("{} {}", fmt_g(l.of(v), sig), l.unit)
}

fn rest_figure(
    run: &PlaneRun,
    canvas: &Canvas,
    l: &LevelSummary,
    shown: &PlaneRows,
    level_label: &str,
) -> Result<Built, ReportError> {
    let g = l.goal.as_ref();
    let mean = g.and_then(|g| g.goal[0].mean.zip(g.goal[1].mean).map(|(x, y)| [x, y]));
    let fig = RestFigure {
        level_label: level_label.to_string(),
        target: run.target,
        goal_star: run.goal_star,
        points: shown.first.iter().filter_map(|p| p.rest).collect(),
        mean,
        measured: g.and_then(|g| g.ellipse),
        linear: g.and_then(|g| g.linear_ellipse),
        complete: g.and_then(|g| g.complete_ellipse),
        complete_shift: g.map_or([0.0; 2], |g| g.complete_mean_shift),
    };
    let mut notes = sample_notes(shown, level_label);
    let (_, _, outside) = fig.ranges();
    if outside > 0 {
        notes.push(format!(
            "{outside} rest point(s) far from the bulk lie beyond the axes (they are in the statistics)"
        ));
    }
    if g.and_then(|g| g.ellipse).is_none() {
        notes.push("fewer than two ok shots, or no spread: no measured ellipse".to_string());
    }
    let e = |x: Option<[f64; 3]>| {
        x.map_or("—".to_string(), |e| {
            let l = Length::for_extent(e[0]);
            format!(
                "{} × {} {} at {}°",
                fmt_g(l.of(e[0]), 4),
                fmt_g(l.of(e[1]), 4),
                l.unit,
                fmt_g(e[2], 4)
            )
        })
    };
    let paragraph = format!(
        "The rest points (x_final, y_final) of the {ok} ok shots of {level_label} (blue dots), as their offset from the target \
({tx}, {ty}) m (red ring), on equal axis scales. The black ellipse is the measured 95% error ellipse about the shots' mean rest \
point (black cross), semi-axes × angle of the major axis from +x: {me}. The red dashed ellipse is the linear prediction's (J Σ Jᵀ, \
about the rest point at q*): {le}; the green dotted one the O(ε⁴) prediction's, about the rest point at q* shifted by the predicted \
mean shift: {ce}. Where the ellipses coincide, the rest point is linear in the noise at this level; a measured ellipse wider than \
the predicted ones means the curvature of the rest point (or a change of regime) matters.",
        ok = shown.first.iter().filter(|p| p.rest.is_some()).count(),
        tx = fmt_g(run.target[0], 6),
        ty = fmt_g(run.target[1], 6),
        me = e(fig.measured),
        le = e(fig.linear),
        ce = e(fig.complete),
    );
    let title = fig.title();
    canvas.build(&fig, None, title, paragraph, notes)
}

fn arm_figure(run: &PlaneRun, canvas: &Canvas) -> Result<Built, ReportError> {
    let fig = fig_arm::prepare(run);
    let mut notes = fig.problems.clone();
    let paragraph = match &fig.shot {
        Ok(s) => {
            notes.extend((s.bounces > 0).then(|| {
                format!(
                    "the puck's path has {} off the rails (grey dots)",
                    fig_arm::bounces(s.bounces)
                )
            }));
            format!(
                "Left: the table seen from above, with the shoulder O at the origin. The arm swings from its initial state with \
the stiffness, damping and rest angles of q* ({model} model): its pose at {poses} (faded) and at the contact (t = {t} s, bold), and \
the mallet's path B(t) up to the contact (blue). The puck rests at P0 = ({px}, {py}) m (black dot) until the mallet's disc reaches \
it; it then slides along the orange path to rest at ({rx}, {ry}) m (orange cross){rails}; the red ring is the target ({tx}, {ty}) m. \
Right: the contact zoomed: the mallet's disc (r_m = {rm} m) touching the puck's (r_p = {rp} m) at the black dot, the line of \
centres n (dashed), the mallet's velocity (purple, {vb} m/s) and the puck's launch velocity (orange, {vp} m/s), both to one \
scale. The contact {stick}. Only this shot is re-simulated for the report.",
                model = run.model,
                poses = fig
                    .poses
                    .iter()
                    .map(|p| format!("{} s", fmt_g(p.0, 3)))
                    .collect::<Vec<_>>()
                    .join(", "),
                t = fmt_g(s.contact_time, 5),
                px = fmt_g(fig.p0[0], 6),
                py = fmt_g(fig.p0[1], 6),
                rx = fmt_g(s.rest[0], 7),
                ry = fmt_g(s.rest[1], 7),
                rails = match fig.rails {
                    Some(_) => format!(
                        " between the rails (grey), with {}",
                        fig_arm::bounces(s.bounces)
                    ),
                    None => " (the table has no rails)".to_string(),
                },
                tx = fmt_g(run.target[0], 6),
                ty = fmt_g(run.target[1], 6),
                rm = fmt_g(fig.radii.0, 5),
                rp = fmt_g(fig.radii.1, 5),
                vb = fmt_g(s.v_mallet[0].hypot(s.v_mallet[1]), 4),
                vp = fmt_g(s.v_puck[0].hypot(s.v_puck[1]), 4),
                stick = match (s.stick, run.cfg.problem.task.contact_friction > 0.0) {
                    (true, _) => "stuck (friction μ_c stopped the sliding between the discs): the puck leaves rolling on the mallet, \
turned from the line of centres",
                    (false, true) => "slid: the contact's friction μ_c turns the puck's launch from the line of centres",
                    (false, false) => "slid without friction (μ_c = 0): the puck leaves along the line of centres",
                },
            )
        }
        Err(e) => {
            notes.push(format!("the shot at q* failed: {e}"));
            format!(
                "The arm's motion at q* ({} model) and the puck at P0 = ({}, {}) m. The shot at q* did not reach a rest point \
(see the note), so the contact and the puck's path cannot be shown.",
                run.model,
                fmt_g(fig.p0[0], 6),
                fmt_g(fig.p0[1], 6)
            )
        }
    };
    canvas.build(
        &fig,
        None,
        "The shot at q*: the arm, the contact and the puck's path".to_string(),
        paragraph,
        notes,
    )
}

fn gem_figure(
    run: &PlaneRun,
    canvas: &Canvas,
    space: Space,
    shown: &PlaneRows,
    l: &LevelSummary,
    level_label: &str,
) -> Result<Built, ReportError> {
    let points: Vec<GemPoint> = shown
        .first
        .iter()
        .filter_map(|p| {
            let u = match space {
                Space::Normal => Some(p.n),
                Space::Tangent => p.t,
            }?;
            Some(GemPoint {
                u,
                distance: p.distance,
            })
        })
        .collect();
    let distances: Vec<f64> = points.iter().filter_map(|p| p.distance).collect();
    let fallback = l.std_goal_error.unwrap_or(0.0);
    let scale = DistanceScale::of(&distances, fallback);
    let s = |i: usize| run.sensitivities.get(i).copied().unwrap_or(f64::NAN);
    let fig = GemFigure {
        space,
        level_label: level_label.to_string(),
        points,
        scale,
        normal_to_goal: run.normal_to_goal(),
        sensitivities: [s(0), s(1)],
    };
    let notes = sample_notes(shown, level_label);
    let common = format!(
        "in the scaled coordinates u = (q − q*)/s over the GEM subset ({}; `{}` scaling), coloured by the distance of the \
rest point from the target on a viridis scale from 0 to {} (the {}th percentile of the shots', beyond which it saturates); failed \
shots are purple crosses.",
        run.subset_names(),
        run.scaling,
        length(scale.top, 3),
        (scale::DISTANCE_QUANTILE * 100.0).round()
    );
    let paragraph = match space {
        Space::Normal => format!(
            "The {n} shots of {level_label} in the GEM's 2-D normal space: each shot's coordinates n1 = u·v1 and n2 = u·v2 along \
the normal basis (the columns `n1`, `n2`), {common} To first order the rest point's error is J_s(n1 v1 + n2 v2), which moves \
{s1} m per unit of n1 and {s2} m per unit of n2, so the colour grows outward from q* (red) and the dashed curves, where that \
linear distance is half and all of the colour scale's top, follow the colours. The spread here is what reaches the rest point; \
its per-dimension variance is V_ORT = {vort}.",
            n = fig.points.len(),
            s1 = fmt_g(s(0), 4),
            s2 = fmt_g(s(1), 4),
            vort = fmt_opt(l.v_ort, 4),
        ),
        Space::Tangent => format!(
            "The {n} shots of {level_label} in the first two of the GEM's {dims} tangent directions: t1 = u·b1 and t2 = u·b2 \
(the columns `t1`, `t2`), {common} Along the tangent space the rest point does not move to first order, so the colours show no \
pattern here (unlike the normal space's); the spread is goal-equivalent, with per-dimension variance V_UCM = {vucm} over all {dims} \
tangent directions.",
            n = fig.points.len(),
            dims = run.tangent_dims,
            vucm = fmt_opt(l.v_ucm, 4),
        ),
    };
    let title = fig.title();
    canvas.build(&fig, None, title, paragraph, notes)
}
