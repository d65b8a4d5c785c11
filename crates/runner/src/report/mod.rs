//! Figures and a one-page report from a results directory `OUT`
//! (`docs/output-format.md`).
//!
//! [`report`] reads `OUT/manifest.json`, the shot files of one level and
//! `OUT/summary.parquet`, draws the thesis's Figures 2-6 and, for runs with
//! two or more levels, four sweep plots into `OUT/figures/` (each as PNG and
//! SVG with the same basename), and writes `OUT/report.md` and
//! `OUT/report.html` (the HTML embeds the SVGs inline, so it works offline).
//!
//! The report depends on OUT's content alone: Figures 2-3 re-simulate the
//! deterministic motion at q* with the manifest's model; everything else is
//! read. There are no timestamps or absolute paths in the output, shot files
//! are read in (level, part) order and rows sorted by shot index, so the same
//! content gives byte-identical `report.md`, `report.html` and SVGs, however
//! the run was sharded or resumed.
//!
//! PNG text uses DejaVu Sans, bundled from `assets/fonts/` (license in
//! `assets/fonts/LICENSE-DejaVu.txt`), so no system font library is needed.

mod contents;
mod data;
mod document;
mod error;
mod fig_arm;
mod fig_gem;
mod fig_sweep;
mod plot;
mod sweep;
mod util;

pub use error::ReportError;

use crate::dataset::level::LevelSummary;
use crate::dataset::summary::summarize;
use crate::dataset::Dataset;
use airgem_core::task::Component;
use data::{RunInfo, ShotRow, SCATTER_MAX};
use document::DocFigure;
use fig_gem::{dev, symbol, DensityPanel, GemView};
use plot::{render, Figure};
use std::path::{Path, PathBuf};
use util::{fmt_g, fmt_opt};

/// The fixed 3-D camera of Figures 4 and 5 (plotters' projection
/// parameters: rotations in rad about the horizontal and vertical screen
/// axes, and the zoom factor).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    /// Tilt of the view, rad.
    pub pitch: f64,
    /// Turn of the view about the vertical axis, rad.
    pub yaw: f64,
    /// Zoom factor (1 = the whole drawing area).
    pub scale: f64,
}

/// The camera used for the 3-D views: pitch 0.35 rad, yaw 0.6 rad, scale 0.85.
pub const CAMERA: Camera = Camera {
    pitch: 0.35,
    yaw: 0.6,
    scale: 0.85,
};

/// Options of [`report_with`].
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct ReportOptions {
    /// Level index for Figures 4-6; `None` means [`default_level`].
    pub level: Option<usize>,
}

/// One figure written by the report.
#[derive(Clone, Debug, PartialEq)]
pub struct FigureFile {
    /// Basename of both files (e.g. `fig2_angles`).
    pub name: String,
    /// The thesis figure it corresponds to (e.g. `Figure 2`), if any.
    pub thesis: Option<String>,
    /// What the figure shows, one line.
    pub title: String,
    /// Width in pixels (PNG) and SVG user units.
    pub width: u32,
    /// Height in pixels (PNG) and SVG user units.
    pub height: u32,
    /// `OUT/figures/<name>.png`.
    pub png: PathBuf,
    /// `OUT/figures/<name>.svg`.
    pub svg: PathBuf,
    /// What could not be drawn or is worth knowing (also in the report).
    pub notes: Vec<String>,
}

/// What [`report`] produced.
#[derive(Clone, Debug, PartialEq)]
pub struct Report {
    /// The level shown in Figures 4-6.
    pub level: usize,
    /// Number of levels of the run.
    pub levels: usize,
    /// The figures written, in report order.
    pub figures: Vec<FigureFile>,
    /// Figures not drawn, with the reason (e.g. sweep plots of a one-level run).
    pub skipped: Vec<String>,
    /// `OUT/report.md`.
    pub markdown: PathBuf,
    /// `OUT/report.html`.
    pub html: PathBuf,
}

/// Basenames of the sweep plots (drawn only for runs with >= 2 levels).
pub const SWEEP_FIGURES: [&str; 4] = [
    "sweep_goal_std",
    "sweep_normal_tangent",
    "sweep_dv",
    "sweep_failures",
];

/// Basenames of the thesis figures, always drawn.
pub const THESIS_FIGURES: [&str; 5] = [
    "fig2_angles",
    "fig3_mallet_path",
    "fig4_gem_plane",
    "fig5_shots",
    "fig6_histograms",
];

/// The level Figures 4-6 show by default: the median level, (n - 1) / 2 for
/// n levels (level 0 for a single-level run).
pub fn default_level(levels: usize) -> usize {
    levels.saturating_sub(1) / 2
}

/// Draw every figure and write the report for results directory `out`,
/// showing the default level ([`default_level`]) in Figures 4-6.
pub fn report(out: &Path) -> Result<Report, ReportError> {
    report_with(out, &ReportOptions::default())
}

fn component_description(c: Component) -> &'static str {
    match c {
        Component::KappaO => "shoulder stiffness",
        Component::CO => "shoulder damping",
        Component::KappaA => "elbow stiffness",
        Component::CA => "elbow damping",
        Component::ThetaO0 => "shoulder rest angle",
        Component::ThetaA0 => "elbow rest angle",
        Component::YP0 => "initial puck position",
    }
}

/// Linear-prediction std and predicted mean shift of the goal at one level.
struct LevelPrediction {
    linear_std: Option<f64>,
    mean_shift: Option<f64>,
}

impl LevelPrediction {
    fn of(l: &LevelSummary) -> LevelPrediction {
        LevelPrediction {
            linear_std: Some(l.linear_std),
            mean_shift: Some(l.complete_mean_shift),
        }
    }
}

pub(crate) struct Built {
    file: FigureFile,
    pub(crate) doc: DocFigure,
}

fn build<F: Figure>(
    fig: &F,
    dir: &Path,
    thesis: Option<&str>,
    title: String,
    paragraph: String,
    notes: Vec<String>,
) -> Result<Built, ReportError> {
    let r = render(fig, dir)?;
    let heading = match thesis {
        Some(t) => format!("{title} (`{}`, thesis {t})", fig.name()),
        None => format!("{title} (`{}`)", fig.name()),
    };
    Ok(Built {
        file: FigureFile {
            name: fig.name().to_string(),
            thesis: thesis.map(str::to_string),
            title: title.clone(),
            width: r.size.0,
            height: r.size.1,
            png: r.png,
            svg: r.svg_path,
            notes: notes.clone(),
        },
        doc: DocFigure {
            heading,
            name: fig.name().to_string(),
            alt: title,
            paragraph,
            notes,
            svg: r.svg,
        },
    })
}

/// [`report`] with options (which level Figures 4-6 show).
pub fn report_with(out: &Path, opts: &ReportOptions) -> Result<Report, ReportError> {
    let ds = Dataset::open(out)?;
    let run = RunInfo::of(&ds);
    let summary = summarize(&ds)?;
    plot::ensure_font()?;
    let n_levels = run.levels.len();
    let level = opts.level.unwrap_or_else(|| default_level(n_levels));
    if level >= n_levels {
        return Err(ReportError::NoSuchLevel {
            level,
            count: n_levels,
        });
    }
    let noise = run.levels[level];
    let perturbed: Vec<Component> = Component::ALL
        .into_iter()
        .filter(|c| run.sigma[c.index()] != 0.0 && run.sigma[c.index()].is_finite())
        .collect();
    let shots = data::level_shots(&ds, level, &perturbed, &run.q_star, run.y_star)?;
    let prediction = LevelPrediction::of(&summary[level]);

    let fig_dir = out.join("figures");
    std::fs::create_dir_all(&fig_dir).map_err(|source| ReportError::Write {
        path: fig_dir.clone(),
        source,
    })?;

    let mut built = Vec::new();
    let mut skipped = Vec::new();
    let level_label = format!("level {level} (noise ×{})", fmt_g(noise, 4));
    let q = run.q_star;

    // Figures 2 and 3.
    let (f2, f3) = fig_arm::prepare(run.model, &q, run.tolerances);
    let mut notes = Vec::new();
    if let Err(e) = &f2.samples {
        notes.push(format!("the trajectory could not be computed: {e}"));
    }
    let final_angles = f2
        .samples
        .as_ref()
        .ok()
        .and_then(|s| s.last())
        .map(|s| (s.state[0], s.state[2]));
    let p2 = format!(
        "The link angles θ₁(t) (upper arm) and θ₂(t) (forearm), absolute and clockwise from +y, from Table 1's initial state \
(θ₁ = π/2, θ₂ = −π/2, at rest) over 0–{t} s sampled every {dt} ms, with the {model} model and the stiffness and damping of q* \
(κ_O = {ko}, c_O = {co}, κ_A = {ka}, c_A = {ca}). The dashed lines are the rest angles θ_O0 = {r1} rad and θ_O0 + θ_A0 = {r2} rad \
the arm must settle to (eqs 15-16); {end} Corresponds to thesis Figure 2. No puck or strike is involved.",
        t = fmt_g(fig_arm::FIG2_T_END, 3),
        dt = fmt_g(fig_arm::FIG2_DT * 1e3, 3),
        model = run.model,
        ko = fmt_g(q.kappa_o(), 6),
        co = fmt_g(q.c_o(), 6),
        ka = fmt_g(q.kappa_a(), 6),
        ca = fmt_g(q.c_a(), 6),
        r1 = fmt_g(f2.rest.0, 5),
        r2 = fmt_g(f2.rest.1, 5),
        end = match final_angles {
            Some((a, b)) => format!(
                "at t = {} s the angles are θ₁ = {} rad and θ₂ = {} rad.",
                fmt_g(fig_arm::FIG2_T_END, 3),
                fmt_g(a, 5),
                fmt_g(b, 5)
            ),
            None => "the motion could not be computed (see the note).".to_string(),
        }
    );
    built.push(build(
        &f2,
        &fig_dir,
        Some("Figure 2"),
        "Joint angles settling to the rest angles".to_string(),
        p2,
        notes,
    )?);

    let mut notes = Vec::new();
    if let Err(e) = &f3.strike {
        notes.push(format!(
            "the shot at q* failed, so there is no strike point and no rotated path: {e}"
        ));
    }
    if let Err(e) = &f3.unrotated {
        notes.push(format!("the unrotated path could not be computed: {e}"));
    }
    let p3 = match &f3.strike {
        Ok((t, beta)) => format!(
            "Left: the path of the mallet B from Table 1's initial state with q* ({model} model), 0 to {te} s (1.5 × the strike time), \
and the circle |r_B| = r_P = y_P0 = {rp} m; the mallet first reaches that circle at t = {t} s, at the angle β = {b} rad ({bd}°) clockwise \
from +y (cross), so it misses the puck at (0, y_P0). Right: the same motion after rotating the initial angles and θ_O0 by −β (eq 18, \
with θ_A0 left unrotated as in Appendix B): the path now strikes the puck with the y-axis as the line of impact. Corresponds to thesis \
Figure 3 (which used a puck at 1.2 m; here the puck is at q*'s y_P0).",
            model = run.model,
            te = fmt_g(f3.t_end, 4),
            rp = fmt_g(f3.r_p, 5),
            t = fmt_g(*t, 5),
            b = fmt_g(*beta, 5),
            bd = fmt_g(beta.to_degrees(), 4),
        ),
        Err(_) => format!(
            "The path of the mallet B from Table 1's initial state with q* ({} model) and the circle |r_B| = r_P = y_P0 = {} m. \
The shot at q* did not strike (see the note), so the −β rotation of thesis Figure 3 cannot be shown.",
            run.model,
            fmt_g(f3.r_p, 5)
        ),
    };
    built.push(build(
        &f3,
        &fig_dir,
        Some("Figure 3"),
        "Mallet path before and after the −β rotation".to_string(),
        p3,
        notes,
    )?);

    // Figures 4-6.
    let ko = Component::KappaO.index();
    let ka = Component::KappaA.index();
    let yp = Component::YP0.index();
    let half = |i: usize| {
        let s = run.sigma[i] * noise;
        if s.is_finite() && s != 0.0 {
            fig_gem::MESH_SIGMAS * s.abs()
        } else {
            fig_gem::ZERO_SIGMA_HALF_WIDTH
        }
    };
    let view = GemView {
        g: [run.gradient[ko], run.gradient[ka], run.gradient[yp]],
        q0: [q.0[ko], q.0[ka], q.0[yp]],
        half: [half(ko), half(ka)],
    };
    let mut gem_notes = Vec::new();
    if !view.plane_ok() {
        gem_notes.push(format!(
            "df/dy_P0 = {} at q*: the tangent plane cannot be solved for y_P0 and is not drawn",
            fmt_g(view.g[2], 6)
        ));
    }
    for (i, c) in [(ko, Component::KappaO), (ka, Component::KappaA)] {
        if !(run.sigma[i] * noise != 0.0 && (run.sigma[i] * noise).is_finite()) {
            gem_notes.push(format!(
                "{} is not perturbed at this level: the mesh spans ±{} {} in that direction",
                symbol(c),
                fmt_g(fig_gem::ZERO_SIGMA_HALF_WIDTH, 3),
                c.unit()
            ));
        }
    }
    let plane_text = format!(
        "Δy_P0 = −(∂f/∂κ_O Δκ_O + ∂f/∂κ_A Δκ_A) / (∂f/∂y_P0) with ∂f/∂κ_O = {}, ∂f/∂κ_A = {}, ∂f/∂y_P0 = {} (SI, from `derived.gradient`)",
        fmt_g(view.g[0], 6),
        fmt_g(view.g[1], 6),
        fmt_g(view.g[2], 6)
    );
    let camera_text = format!(
        "pitch = {} rad, yaw = {} rad, scale = {}",
        CAMERA.pitch, CAMERA.yaw, CAMERA.scale
    );
    let f4 = fig_gem::PlaneFigure {
        view: view.clone(),
        level_label: level_label.clone(),
    };
    let p4 = format!(
        "The tangent plane of the goal-equivalent manifold at q* in the 3-D task space (κ_O, κ_A, y_P0), the other four components \
held at q*: {plane_text}. This is the thesis's eq (29) with its missing minus sign restored (README, \"Errata\"), so the plane is tilted the \
opposite way to the thesis's Figure 4. Axes are deviations from q* (κ_O* = {k0}, κ_A* = {k1} N m/rad, y_P0* = {y0} m; q* is the red \
dot at the origin), in SI units with the power of ten shown in each axis label; the mesh spans ±3σ of {level_label} in κ_O and κ_A (±{z} \
where σ is zero). Every point of the plane gives f(q) = f(q*) to first order. Fixed camera: {camera_text}. Corresponds to thesis Figure 4.",
        k0 = fmt_g(view.q0[0], 6),
        k1 = fmt_g(view.q0[1], 6),
        y0 = fmt_g(view.q0[2], 6),
        z = fmt_g(fig_gem::ZERO_SIGMA_HALF_WIDTH, 3),
    );
    built.push(build(
        &f4,
        &fig_dir,
        Some("Figure 4"),
        "GEM tangent plane at q* (sign corrected)".to_string(),
        p4,
        gem_notes.clone(),
    )?);

    let finite_q = |r: &ShotRow| r.q.iter().all(|v| v.is_finite());
    let to_dev = |r: &ShotRow| {
        (
            dev(&r.q, &q.0, Component::KappaO),
            dev(&r.q, &q.0, Component::YP0),
            dev(&r.q, &q.0, Component::KappaA),
        )
    };
    let ok_rows: Vec<&ShotRow> = shots.first.iter().filter(|r| r.ok_y().is_some()).collect();
    let failed_rows: Vec<&ShotRow> = shots.first.iter().filter(|r| r.ok_y().is_none()).collect();
    let (y_mean, y_std) = (shots.y.mean(), shots.y.std());
    let n_failed = shots.present - shots.ok;
    let f5 = fig_gem::ShotsFigure {
        view: view.clone(),
        level_label: level_label.clone(),
        ok: ok_rows
            .iter()
            .copied()
            .filter(|r| finite_q(r))
            .map(to_dev)
            .collect(),
        failed: failed_rows
            .iter()
            .copied()
            .filter(|r| finite_q(r))
            .map(to_dev)
            .collect(),
        strip: ok_rows
            .iter()
            .filter_map(|r| r.ok_y().map(|y| (r.shot as f64, y - run.y_star)))
            .collect(),
        y_star: run.y_star,
        linear: prediction
            .linear_std
            .filter(|s| s.is_finite() && *s > 0.0)
            .map(|s| (s, prediction.mean_shift.unwrap_or(0.0))),
        present: shots.present as usize,
    };
    let mut notes5 = gem_notes.clone();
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
    let p5 = format!(
        "Left: the {n} shots of {level_label} as points (κ_O, κ_A, y_P0) − q* in the view and camera of Figure 4, over the same tangent \
plane ({nok} ok, {nf} failed). Shots near the plane land near f(q*); the spread normal to it is what reaches the target. Right: y_final − f(q*) \
of every ok shot against its shot index (thesis: a strip of y_Pf values), with f(q*) = {ys} m dashed, the mean of the ok shots ({mean} m, \
sample std {sd} m; the thesis marks it with a red star) solid blue, and the linear prediction's mean ± 2σ_lin (σ_lin = {ls} m) as grey dashed \
lines. Corresponds to thesis Figure 5.",
        n = shots.present,
        nok = shots.ok,
        nf = n_failed,
        ys = fmt_g(run.y_star, 7),
        mean = fmt_opt(y_mean, 7),
        sd = fmt_opt(y_std, 4),
        ls = fmt_opt(prediction.linear_std, 4),
    );
    built.push(build(
        &f5,
        &fig_dir,
        Some("Figure 5"),
        format!("Shots of {level_label} in the GEM view and at the target"),
        p5,
        notes5,
    )?);

    let mut panels: Vec<DensityPanel> = perturbed
        .iter()
        .zip(&shots.deviations)
        .map(|(c, values)| DensityPanel {
            title: format!("{}, {}", symbol(*c), component_description(*c)),
            axis: (
                format!("{} − {}*", symbol(*c), symbol(*c)),
                c.unit().to_string(),
            ),
            values: values.clone(),
            reference: format!("q*: {} = {} {}", symbol(*c), fmt_g(q.get(*c), 6), c.unit()),
            normal: None,
            width_hint: {
                let s = (run.sigma[c.index()] * noise).abs();
                if s.is_finite() && s > 0.0 {
                    fig_gem::MESH_SIGMAS * s
                } else {
                    1e-6 * q.get(*c).abs().max(1.0)
                }
            },
        })
        .collect();
    let normal_label = "linear prediction N(f(q*) + shift, σ_lin²)".to_string();
    panels.push(DensityPanel {
        title: "y_final, where the puck stops (ok shots)".to_string(),
        axis: ("y_final − f(q*)".to_string(), "m".to_string()),
        values: shots.y_dev.clone(),
        reference: format!("f(q*) = {} m", fmt_g(run.y_star, 7)),
        normal: prediction
            .linear_std
            .filter(|s| s.is_finite() && *s > 0.0)
            .map(|s| (prediction.mean_shift.unwrap_or(0.0), s, normal_label)),
        width_hint: prediction
            .linear_std
            .filter(|s| s.is_finite() && *s > 0.0)
            .map_or(1e-6, |s| fig_gem::MESH_SIGMAS * s),
    });
    let mut notes6 = Vec::new();
    for p in &panels {
        let n = p.values.count;
        if n == 0 {
            notes6.push(format!("{}: no values", p.title));
        } else if p.values.hist.is_none() {
            notes6.push(format!(
                "{}: {} value(s) without spread, so no density; the value is drawn as a bar",
                p.title, n
            ));
        }
    }
    if prediction
        .linear_std
        .is_none_or(|s| !(s.is_finite() && s > 0.0))
    {
        notes6.push(
            "no positive linear-prediction std for this level: the normal density is not drawn"
                .to_string(),
        );
    }
    let comp_list = perturbed
        .iter()
        .map(|c| symbol(*c))
        .collect::<Vec<_>>()
        .join(", ");
    let f6 = fig_gem::DensityFigure {
        level_label: level_label.clone(),
        panels,
    };
    let p6 = format!(
        "Empirical probability densities (histograms normalized to unit area) of {level_label}: one panel for each perturbed component \
({comps}; all {n} shots, since q is drawn before the shot is evaluated) as deviations from q*, and one for y_final − f(q*) over the {nok} ok \
shots. The red dashed line is the component's value in q* (or f(q*) = {ys} m). On y_final the green curve is the linear-prediction \
density N(f(q*) + shift, σ_lin²) with shift = {shift} m (`second_order_mean_shift`) and σ_lin = {ls} m (`linear_std`, √(gᵀΣg)). \
Corresponds to thesis Figure 6.",
        comps = if comp_list.is_empty() { "none".to_string() } else { comp_list },
        n = shots.present,
        nok = shots.ok,
        ys = fmt_g(run.y_star, 7),
        shift = fmt_opt(prediction.mean_shift, 4),
        ls = fmt_opt(prediction.linear_std, 4),
    );
    built.push(build(
        &f6,
        &fig_dir,
        Some("Figure 6"),
        format!("Densities of the perturbed components and of y_final, {level_label}"),
        p6,
        notes6,
    )?);

    // Sweep plots.
    if n_levels < 2 {
        skipped.push(format!(
            "sweep plots ({}) skipped: the run has only {n_levels} level; they need at least 2",
            SWEEP_FIGURES.join(", ")
        ));
    } else {
        for (fig, title, paragraph) in sweep::figures(&run, &summary) {
            let mut notes = Vec::new();
            let dropped = fig.dropped();
            if dropped > 0 {
                notes.push(format!(
                    "{dropped} value(s) that are not positive cannot be shown on the logarithmic axes"
                ));
            }
            built.push(build(&fig, &fig_dir, None, title, paragraph, notes)?);
        }
    }

    let blocks = contents::blocks(&run, &summary, level, &level_label, &built, &skipped);
    let title = format!(
        "airgem report: {}",
        run.name.as_deref().unwrap_or("unnamed run")
    );
    let md_path = out.join("report.md");
    let html_path = out.join("report.html");
    write(&md_path, &document::markdown(&blocks))?;
    write(&html_path, &document::html(&blocks, &title))?;

    Ok(Report {
        level,
        levels: n_levels,
        figures: built.into_iter().map(|b| b.file).collect(),
        skipped,
        markdown: md_path,
        html: html_path,
    })
}

fn write(path: &Path, text: &str) -> Result<(), ReportError> {
    std::fs::write(path, text).map_err(|source| ReportError::Write {
        path: path.to_path_buf(),
        source,
    })
}
