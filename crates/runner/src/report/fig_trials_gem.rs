//! `trials_gem`: sequence 0 of each controller in the GEM view, coloured
//! by trial index, every panel on one scale. The line task: the executed
//! task vectors in the GEM view at q* (the tangent plane over three
//! components, or the tangent line of a 2-component subset), one panel per
//! controller, three to a row. A goal of m > 1 components: the trial walk
//! in the scaled coordinates, one row per pair of coordinates (the normal
//! space n1, n2 above the tangent space t1, t2), one column per
//! controller, on one scale for all, so a walk along the GEM looks as much
//! wider than the corrected normal cloud as it is.

use super::colour::{colour_bar, ColourScale, BAR_WIDTH};
use super::fig_gem::{footer, footer_lines, view_panel};
use super::fig_plane::{shot_marks, ViewShot};
use super::gem_view::GemView;
use super::plot::*;
use super::util::{pad, tick, AxisScale};
use plotters::coord::Shift;
use plotters::prelude::*;

/// Panels per row.
const COLUMNS: usize = 3;

/// One controller's panel.
#[derive(Clone, Debug)]
pub(crate) struct GemPanel {
    /// Panel title (controller and gains).
    pub title: String,
    /// Its trials (colour value: the trial index); empty when sequence 0
    /// is not on disk.
    pub trials: Vec<ViewShot>,
}

/// What the panels show.
#[derive(Clone, Debug)]
pub(crate) enum TrialView {
    /// The line task's GEM view of the executed q (a line or a plane).
    Task(GemView),
    /// Pairs of scaled coordinates, one row of panels per pair: its
    /// title and the x and y axis names (e.g. `normal space`, `n1`, `n2`);
    /// the panels hold (x, y) in `d[0]`, `d[1]`.
    Coordinates(Vec<[String; 3]>),
}

/// The figure.
pub(crate) struct TrialsGemFigure {
    /// The figure's title.
    pub title: String,
    /// What the panels show.
    pub view: TrialView,
    /// The trial-index colours.
    pub colours: ColourScale,
    /// One panel per controller (per row of coordinates and controller,
    /// row by row, for [`TrialView::Coordinates`]).
    pub panels: Vec<GemPanel>,
}

/// A coordinate panel's side, px, and the colour bar's strip at the right.
const SIDE: u32 = 520;
const STRIP: u32 = BAR_WIDTH as u32 + 50;
/// The room under the panels for the footer, px.
const FOOT: u32 = 34;

impl TrialsGemFigure {
    fn grid(&self) -> (usize, usize) {
        let n = self.panels.len().max(1);
        match &self.view {
            TrialView::Task(_) => (n.div_ceil(COLUMNS), n.min(COLUMNS)),
            TrialView::Coordinates(rows) => {
                let r = rows.len().max(1);
                (r, n.div_ceil(r))
            }
        }
    }

    /// The coordinate panels: one scale for all, a colour bar at the right.
    fn draw_coordinates<DB: DrawingBackend>(
        &self,
        titled: &DrawingArea<DB, Shift>,
        rows: &[[String; 3]],
    ) -> Drawn
    where
        DB::ErrorType: 'static,
    {
        let (w, h) = titled.dim_in_pixel();
        let (body, strip) = titled.split_horizontally(w.saturating_sub(STRIP));
        let cells = body.margin(10, FOOT, 0, 0).split_evenly(self.grid());
        let half = self
            .panels
            .iter()
            .flat_map(|p| &p.trials)
            .flat_map(|t| [t.d[0].abs(), t.d[1].abs()])
            .filter(|v| v.is_finite())
            .fold(0.0, f64::max);
        let cols = self.grid().1;
        for (i, (cell, p)) in cells.iter().zip(&self.panels).enumerate() {
            let axes = &rows[(i / cols).min(rows.len() - 1)];
            let title = format!("{}: {}", p.title, axes[0]);
            if p.trials.is_empty() {
                message_panel(
                    cell,
                    &title,
                    &["sequence 0 is not on disk at this level".to_string()],
                )?;
            } else {
                coordinate_panel(cell, &title, axes, &p.trials, half, &self.colours)?;
            }
        }
        colour_bar(&strip, (10, 60), (h as i32 / 2).max(60), &self.colours)?;
        footer(
            titled,
            &["points: the trials, coloured by trial index k and joined in order by the faint grey line; purple crosses: failed trials; red dot: q*; one scale in every panel".to_string()],
        )
    }
}

/// One panel of a trial walk in two scaled coordinates (`axes`: title, x
/// and y names) on axes ±`half` (padded): successive trials joined by a
/// faint line, each coloured by its trial index, failed ones as purple
/// crosses (on `colours`), q* (the origin) as the red dot.
fn coordinate_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    title: &str,
    axes: &[String; 3],
    trials: &[ViewShot],
    half: f64,
    colours: &ColourScale,
) -> Drawn
where
    DB::ErrorType: 'static,
{
    let (lo, hi) = pad(-half, half, 0.06, 1e-12);
    let s = AxisScale::for_range(lo, hi);
    let (lo, hi) = (s.apply(lo), s.apply(hi));
    let mut chart = ChartBuilder::on(area)
        .caption(title, (FONT, CAPTION - 2))
        .margin(12)
        .margin_right(20)
        .x_label_area_size(48)
        .y_label_area_size(76)
        .build_cartesian_2d(lo..hi, lo..hi)?;
    chart
        .configure_mesh()
        .light_line_style(BLACK.mix(0.035))
        .bold_line_style(BLACK.mix(0.14))
        .x_desc(s.label(&format!("{} (scaled)", axes[1]), ""))
        .y_desc(s.label(&format!("{} (scaled)", axes[2]), ""))
        .axis_desc_style((FONT, AXIS_DESC))
        .label_style((FONT, TICKS))
        .x_label_formatter(&|v| tick(*v))
        .y_label_formatter(&|v| tick(*v))
        .draw()?;
    let at = |p: &ViewShot| (s.apply(p.d[0]), s.apply(p.d[1]));
    chart.draw_series(LineSeries::new(
        trials.iter().map(at),
        C_GREY.mix(0.35).stroke_width(1),
    ))?;
    let (ok, failed) = shot_marks(trials, Some(colours), 3, at);
    chart.draw_series(ok)?;
    chart.draw_series(failed)?;
    chart.draw_series(std::iter::once(Circle::new((0.0, 0.0), 5, C_RED.filled())))?;
    Ok(())
}

impl Figure for TrialsGemFigure {
    fn name(&self) -> &'static str {
        "trials_gem"
    }
    fn size(&self) -> (u32, u32) {
        let (rows, cols) = self.grid();
        match self.view {
            TrialView::Task(_) => (640 * cols as u32, 70 + 600 * rows as u32),
            TrialView::Coordinates(_) => {
                (SIDE * cols as u32 + STRIP, 70 + FOOT + SIDE * rows as u32)
            }
        }
    }
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Drawn
    where
        DB::ErrorType: 'static,
    {
        root.fill(&WHITE)?;
        let titled = root
            .margin(TITLE_MARGIN, 0, 0, 0)
            .titled(&self.title, (FONT, CAPTION + 2))?;
        let view = match &self.view {
            TrialView::Task(v) => v,
            TrialView::Coordinates(rows) => return self.draw_coordinates(&titled, rows),
        };
        let body = titled.margin(10, 56, 0, 0);
        let cells = body.split_evenly(self.grid());
        // One scale for every panel: the axes hold the trials of all of
        // them, so a wide random walk looks wider than a tight cloud.
        let all: Vec<ViewShot> = self.panels.iter().flat_map(|p| p.trials.clone()).collect();
        for (cell, p) in cells.iter().zip(&self.panels) {
            // Room between a panel's bottom axis title and the next row's title.
            let cell = &cell.margin(0, 14, 0, 0);
            if p.trials.is_empty() {
                message_panel(
                    cell,
                    &p.title,
                    &["sequence 0 is not on disk at this level".to_string()],
                )?;
            } else {
                view_panel(cell, view, &p.title, (&p.trials, &all), Some(&self.colours))?;
            }
        }
        footer(&titled, &footer_lines(view))
    }
}
