//! Figures and a one-page report from a results directory `OUT`
//! (`docs/output-format.md`).
//!
//! [`report`] reads `OUT/manifest.json` and the verified shot files (the
//! per-level summary is computed from them, never read from
//! `summary.parquet`), draws the thesis's Figures 2-6 and, for runs with two
//! or more levels, four sweep plots into `OUT/figures/` (each as PNG and SVG
//! with the same basename), and writes `OUT/report.md`, `OUT/report.html`
//! (the HTML embeds the SVGs inline, so it works offline) and, last,
//! `OUT/report.json`, which records the data the report was drawn from
//! ([`ReportRecord`]; [`report_state`] tells whether it is still current).
//!
//! * **GEM view.** Figures 4-5 draw the experiment's GEM subset
//!   ([`gem_view`]): three components in 3-D with the tangent plane, two in
//!   2-D with the tangent line, one not at all (its GEM is the point q*);
//!   of a larger subset the three of largest scaled sensitivity, or the
//!   three the manifest's `report.gem_view` names.
//! * **Warnings.** What `summary.md` warns about (e.g. thesis-model shots
//!   on another piece of f) is printed under a "Warnings" heading.
//! * **Partial data.** When fewer shots than planned are on disk, the
//!   report's title says `PARTIAL: N of M shots` and every figure carries a
//!   red `PARTIAL (N of M shots)` banner above its title ([`Coverage`]).
//! * **The plane task.** A shot experiment of the plane task gets its own
//!   report ([`PLANE_FIGURES`], [`PLANE_SWEEP_FIGURES`]): the rest points
//!   with their measured and predicted 95% ellipses, the shot at q* on the
//!   table, the 2-D normal and the tangent space, the sweep of each
//!   rest-point component and of the distance.
//! * **Sequence experiments.** A results folder of closed-loop trial
//!   sequences of any task gets its own report ([`TRIAL_FIGURES`]):
//!   sequence 0 of each controller against the trial index (each normal
//!   coordinate, t1 and, for a goal of m > 1 components, each goal
//!   component's error and the distance), the lag-1 autocorrelations and
//!   error-correction slopes against the linear theory, the DFA
//!   fluctuation functions, and sequence 0 in the GEM view, coloured by
//!   trial index (the line task's executed q; the plane task's normal and
//!   tangent coordinates). Names come from the task. Its coverage counts
//!   whole sequences.
//! * **Deterministic.** The report depends on OUT's content alone: Figures
//!   2-3 re-simulate the deterministic motion at q* with the manifest's
//!   model; everything else is read. There are no timestamps or absolute
//!   paths in the output, shot files are read in (level, part) order and
//!   rows sorted by shot index, so the same content gives byte-identical
//!   files, however the run was sharded or resumed.
//!
//! PNG text uses DejaVu Sans, bundled from `assets/fonts/` (license in
//! `assets/fonts/LICENSE-DejaVu.txt`), so no system font library is needed.

mod backend;
mod colour;
pub mod compare;
mod contents;
mod data;
mod document;
mod error;
mod fig_arm;
mod fig_density;
mod fig_gem;
mod fig_line;
mod fig_plane;
mod fig_sweep;
mod fig_trials_dfa;
mod fig_trials_gem;
mod fig_trials_series;
mod fig_trials_stats;
mod gem_view;
mod plane;
mod plot;
mod section_arm;
mod section_density;
mod section_gem;
mod section_trials;
mod section_trials_gem;
mod state;
mod sweep;
mod symbols;
mod text_trials;
mod text_trials_plane;
mod trials;
mod trials_run;
mod util;

pub use error::ReportError;
pub use plane::{PLANE_FIGURES, PLANE_REGIMES_FIGURE, PLANE_SWEEP_FIGURES};
pub use state::{report_state, ReportRecord, ReportState, REPORT_RECORD};

use crate::analysis::level::LevelSummary;
use crate::analysis::summary::{summarize_dataset, warnings, Summary};
use crate::store::confined::write_atomic;
use crate::store::parts_digest::summarized_parts_digest;
use crate::store::Dataset;
use airgem_core::task::Component;
use data::RunInfo;
use document::DocFigure;
use plot::{render, Figure};
use std::path::{Path, PathBuf};
use util::fmt_g;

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
    /// Level index for Figures 4-6; `None` means [`default_level`]. For a
    /// sequence experiment, the level of the per-sequence figures; `None`
    /// means level 0.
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

/// How much of the planned data a report was drawn from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Coverage {
    /// Units (shots, or whole sequences) on disk in accepted parts.
    pub present: u64,
    /// Units the plan has (levels × shots per level, or controllers ×
    /// levels × sequences).
    pub planned: u64,
    /// What is counted: `shots`, or `sequences` for a sequence experiment.
    pub unit: &'static str,
}

impl Coverage {
    /// Fewer units than planned are on disk.
    pub fn is_partial(&self) -> bool {
        self.present < self.planned
    }

    /// `PARTIAL (N of M shots)` (or `sequences`) for partial data (every
    /// figure's banner).
    pub fn label(&self) -> Option<String> {
        self.is_partial().then(|| {
            format!(
                "PARTIAL ({} of {} {})",
                self.present, self.planned, self.unit
            )
        })
    }
}

/// What [`report`] produced.
#[derive(Clone, Debug, PartialEq)]
pub struct Report {
    /// The level shown in Figures 4-6 (in the per-sequence figures of a
    /// sequence experiment).
    pub level: usize,
    /// Number of levels of the run.
    pub levels: usize,
    /// Shots (or sequences) on disk against those planned; partial data is
    /// labelled.
    pub coverage: Coverage,
    /// The parts digest of the data drawn (as recorded in `report.json`).
    pub parts_digest: String,
    /// The figures written, in report order.
    pub figures: Vec<FigureFile>,
    /// Figures not drawn, with the reason (e.g. sweep plots of a one-level run).
    pub skipped: Vec<String>,
    /// `OUT/report.md`.
    pub markdown: PathBuf,
    /// `OUT/report.html`.
    pub html: PathBuf,
    /// `OUT/report.json`.
    pub record: PathBuf,
}

/// Basenames of the sweep plots (drawn only for runs with >= 2 levels;
/// `sweep_failures` only when some shot failed).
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

/// Basenames of the figures of a sequence experiment, in report order
/// (`trials_gem` is not drawn for a one-component GEM subset).
pub const TRIAL_FIGURES: [&str; 4] = [
    "trials_series",
    "trials_correction",
    "trials_dfa",
    "trials_gem",
];

/// The level Figures 4-6 show by default: the median level, (n - 1) / 2 for
/// n levels (level 0 for a single-level run).
pub fn default_level(levels: usize) -> usize {
    levels.saturating_sub(1) / 2
}

/// Does this release draw a report of `rec`'s experiment? Every shot and
/// sequence experiment of the impedance tasks: `Err` names what has none
/// (a task of the predictive or hybrid scheme).
pub fn draws(rec: &crate::experiment::Record) -> Result<(), ReportError> {
    if rec.manifest.scheme != airgem_core::scheme::Scheme::Impedance {
        return Err(ReportError::UnsupportedScheme {
            task: rec.manifest.spec().name,
        });
    }
    Ok(())
}

/// Draw every figure and write the report for results directory `out`,
/// showing the default level ([`default_level`]) in Figures 4-6.
pub fn report(out: &Path) -> Result<Report, ReportError> {
    report_with(out, &ReportOptions::default())
}

/// Linear-prediction std and predicted mean shift of the goal at one
/// level, m.
pub(crate) struct LevelPrediction {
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

/// A drawn figure: its file entry and its block of the report.
pub(crate) struct Built {
    file: FigureFile,
    pub(crate) doc: DocFigure,
}

/// Where the figures of one report go, and the banner they carry.
pub(crate) struct Canvas<'a> {
    out: &'a Path,
    dir: &'a Path,
    banner: Option<String>,
}

impl Canvas<'_> {
    /// Render `fig` and describe it for the report.
    pub(crate) fn build<F: Figure>(
        &self,
        fig: &F,
        thesis: Option<&str>,
        title: String,
        paragraph: String,
        notes: Vec<String>,
    ) -> Result<Built, ReportError> {
        crate::interrupt::check().map_err(crate::store::DatasetError::from)?;
        let r = render(fig, self.out, self.dir, self.banner.as_deref())?;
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
}

/// [`report`] with options (which level the per-level figures show).
///
/// Every report goes the same way: the parts digest first (if parts change
/// while the report reads them, the recorded digest no longer matches the
/// folder and the report is stale), then the summary of the experiment's
/// kind, then the figures and the document of its sections, and last
/// [`finish`].
pub fn report_with(out: &Path, opts: &ReportOptions) -> Result<Report, ReportError> {
    let ds = Dataset::open(out)?;
    draws(ds.record())?;
    if ds.record().manifest.task == airgem_core::task::TaskKind::Plane && !ds.is_sequence() {
        // The plane task's shot experiments have their own report.
        return plane::report(&ds, out, opts);
    }
    let n_levels = ds.record().levels().len();
    let level = opts.level.unwrap_or_else(|| {
        if ds.is_sequence() {
            0
        } else {
            default_level(n_levels)
        }
    });
    if level >= n_levels {
        return Err(ReportError::NoSuchLevel {
            level,
            count: n_levels,
        });
    }
    let parts_digest = summarized_parts_digest(&ds)?;
    let summary = summarize_dataset(&ds)?;
    plot::ensure_font()?;
    state::forget(out)?;
    let (present, planned) = summary.counts();
    let coverage = Coverage {
        present,
        planned,
        unit: summary.unit(),
    };
    let rec = ds.record();
    let at = At {
        ds: &ds,
        level,
        level_label: format!("level {level} (noise ×{})", fmt_g(rec.levels()[level], 4)),
        title: contents::title(&rec.manifest.name, &coverage),
        coverage: &coverage,
    };
    let drawn = match &summary {
        Summary::Shots(levels) => sweep_report(&at, &RunInfo::of(&ds), levels)?,
        Summary::Trials(rows) => trials::report_trials(&at, &trials_run::TrialRun::of(&ds)?, rows)?,
    };
    let title = at.title.clone();
    finish(
        &ds,
        out,
        &drawn.blocks,
        &title,
        Drawing {
            level,
            levels: n_levels,
            coverage,
            parts_digest,
            figures: drawn.figures,
            skipped: drawn.skipped,
        },
    )
}

/// What every section of a report is drawn at.
pub(crate) struct At<'a> {
    pub(crate) ds: &'a Dataset,
    /// The level of the per-level figures.
    pub(crate) level: usize,
    /// Its label, e.g. `level 5 (noise ×0.0003162)`.
    pub(crate) level_label: String,
    /// The report's title.
    pub(crate) title: String,
    /// Units on disk against units planned.
    pub(crate) coverage: &'a Coverage,
}

impl At<'_> {
    /// The canvas of the figures, in `OUT/figures`.
    pub(crate) fn canvas(&self) -> Result<(std::path::PathBuf, Option<String>), ReportError> {
        Ok((figures_dir(self.ds.layout().root())?, self.coverage.label()))
    }
}

/// The document and figures of one kind of report.
pub(crate) struct Drawn {
    /// The document, in order.
    pub(crate) blocks: Vec<document::Block>,
    /// The figures written.
    pub(crate) figures: Vec<Built>,
    /// What was not drawn, and why.
    pub(crate) skipped: Vec<String>,
}

/// The sections of a shot experiment's report: the arm (Figures 2-3), the
/// GEM (4-5), the densities (6), the sweep across levels.
fn sweep_report(at: &At, run: &RunInfo, summary: &[LevelSummary]) -> Result<Drawn, ReportError> {
    let (level, n_levels) = (at.level, run.levels.len());
    let noise = run.levels[level];
    let perturbed: Vec<Component> = Component::ALL
        .into_iter()
        .filter(|c| run.sigma[c.index()] != 0.0 && run.sigma[c.index()].is_finite())
        .collect();
    let shots = data::level_shots(at.ds, level, &perturbed, &run.q_star, run.y_star)?;
    let prediction = LevelPrediction::of(&summary[level]);
    let (fig_dir, banner) = at.canvas()?;
    let canvas = Canvas {
        out: at.ds.layout().root(),
        dir: &fig_dir,
        banner,
    };
    let level_label = &at.level_label;
    let mut built = section_arm::figures(run, &canvas)?;
    built.extend(section_gem::figures(
        run,
        &canvas,
        noise,
        level_label,
        &shots,
        &prediction,
    )?);
    built.push(section_density::figure(
        run,
        &canvas,
        noise,
        level_label,
        &perturbed,
        &shots,
        &prediction,
    )?);
    let mut skipped = Vec::new();
    if n_levels < 2 {
        skipped.push(format!(
            "sweep plots ({}) skipped: the run has only {n_levels} level; they need at least 2",
            SWEEP_FIGURES.join(", ")
        ));
    } else {
        let (figures, not_drawn) = sweep::figures(run, summary);
        if !not_drawn.is_empty() {
            // A figure of an earlier report of this folder must not stay
            // behind as if it were current.
            for ext in ["png", "svg"] {
                let path = fig_dir.join(format!("{}.{ext}", sweep::FAILURES));
                crate::store::confined::remove_file(at.ds.layout().root(), &path)
                    .map_err(|source| ReportError::Write { path, source })?;
            }
        }
        skipped.extend(not_drawn);
        for (fig, title, paragraph) in figures {
            let mut notes = Vec::new();
            let dropped = fig.dropped();
            if dropped > 0 {
                notes.push(format!(
                    "{dropped} value(s) that are not positive cannot be shown on the logarithmic axes"
                ));
            }
            built.push(canvas.build(&fig, None, title, paragraph, notes)?);
        }
    }
    let warnings = warnings(at.ds.record(), summary);
    let blocks = contents::blocks(
        run,
        summary,
        &contents::Drawn {
            title: &at.title,
            coverage: at.coverage,
            level,
            level_label,
            figures: &built,
            skipped: &skipped,
            warnings: &warnings,
        },
    );
    Ok(Drawn {
        blocks,
        figures: built,
        skipped,
    })
}

/// What a report drew, before its documents are written.
pub(crate) struct Drawing {
    /// The level of the per-level figures.
    pub(crate) level: usize,
    /// Levels in the run.
    pub(crate) levels: usize,
    /// How much of the plan it was drawn from.
    pub(crate) coverage: Coverage,
    /// The parts digest it was drawn from.
    pub(crate) parts_digest: String,
    /// The figures written.
    pub(crate) figures: Vec<Built>,
    /// What was not drawn, and why.
    pub(crate) skipped: Vec<String>,
}

/// Write `report.md` and `report.html` from `blocks`, then, last,
/// `report.json`: the end of every report, of shots or of sequences.
pub(crate) fn finish(
    ds: &Dataset,
    out: &Path,
    blocks: &[document::Block],
    title: &str,
    d: Drawing,
) -> Result<Report, ReportError> {
    let md_path = out.join("report.md");
    let html_path = out.join("report.html");
    write(out, &md_path, &document::markdown(blocks))?;
    write(out, &html_path, &document::html(blocks, title))?;
    let mut files = vec![md_path.clone(), html_path.clone()];
    for f in &d.figures {
        files.extend([f.file.png.clone(), f.file.svg.clone()]);
    }
    state::write_digests(out, &files)?;
    let record = ReportRecord {
        engine: ds.record().engine.clone(),
        parts_digest: d.parts_digest.clone(),
        level: d.level,
        partial: d.coverage.is_partial(),
        shots_present: d.coverage.present,
        shots_planned: d.coverage.planned,
    }
    .write(out)?;
    Ok(Report {
        level: d.level,
        levels: d.levels,
        coverage: d.coverage,
        parts_digest: d.parts_digest,
        figures: d.figures.into_iter().map(|b| b.file).collect(),
        skipped: d.skipped,
        markdown: md_path,
        html: html_path,
        record,
    })
}

/// `OUT/figures`, created if missing and checked to be a real folder.
pub(crate) fn figures_dir(out: &Path) -> Result<std::path::PathBuf, ReportError> {
    let dir = out.join("figures");
    crate::store::confined::open_dir(out, Path::new("figures"), true).map_err(|source| {
        ReportError::Write {
            path: dir.clone(),
            source,
        }
    })?;
    Ok(dir)
}

fn write(out: &Path, path: &Path, text: &str) -> Result<(), ReportError> {
    write_atomic(out, path, text.as_bytes()).map_err(|source| ReportError::Write {
        path: path.to_path_buf(),
        source,
    })
}
