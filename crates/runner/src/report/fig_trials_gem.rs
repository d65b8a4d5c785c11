//! `trials_gem`: sequence 0's executed task vectors of each controller in
//! the GEM view at q* (the tangent plane over three components, or the
//! tangent line of a 2-component subset), coloured by trial index; one
//! panel per controller, three to a row.

use super::colour::ColourScale;
use super::fig_gem::{footer, footer_lines, view_panel};
use super::fig_plane::ViewShot;
use super::gem_view::GemView;
use super::plot::*;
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

/// The figure.
pub(crate) struct TrialsGemFigure {
    /// The figure's title.
    pub title: String,
    /// The GEM view (a line or a plane).
    pub view: GemView,
    /// The trial-index colours.
    pub colours: ColourScale,
    /// One panel per controller.
    pub panels: Vec<GemPanel>,
}

impl TrialsGemFigure {
    fn grid(&self) -> (usize, usize) {
        let n = self.panels.len().max(1);
        (n.div_ceil(COLUMNS), n.min(COLUMNS))
    }
}

impl Figure for TrialsGemFigure {
    fn name(&self) -> &'static str {
        "trials_gem"
    }
    fn size(&self) -> (u32, u32) {
        let (rows, cols) = self.grid();
        (640 * cols as u32, 70 + 600 * rows as u32)
    }
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Drawn
    where
        DB::ErrorType: 'static,
    {
        root.fill(&WHITE)?;
        let titled = root
            .margin(TITLE_MARGIN, 0, 0, 0)
            .titled(&self.title, (FONT, CAPTION + 2))?;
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
                view_panel(
                    cell,
                    &self.view,
                    &p.title,
                    (&p.trials, &all),
                    Some(&self.colours),
                )?;
            }
        }
        footer(&titled, &footer_lines(&self.view))
    }
}
