//! `trials_correction`: per controller, an estimate with its 95% interval
//! against the linear theory's predictions: the lag-1 autocorrelation in
//! the upper row and the error-correction slope in the lower one, one
//! column per coordinate (δ_P and δ_T; n1 … nm and δ_T).

use super::plot::*;
use super::util::{min_max, pad, tick};
use crate::analysis::trial_summary::Stat;
use plotters::coord::Shift;
use plotters::prelude::*;

/// One panel: a statistic of every controller.
#[derive(Clone, Debug)]
pub(crate) struct StatPanel {
    /// Panel title.
    pub title: String,
    /// y-axis description.
    pub y_desc: String,
    /// The statistic per controller, in [`CorrectionFigure::controllers`]
    /// order (`None`: not defined, e.g. δ_T of a 1-component subset).
    pub stats: Vec<Option<Stat>>,
    /// Values marked by grey dashed horizontal lines.
    pub lines: Vec<f64>,
    /// Shown instead of the chart when no controller has the statistic.
    pub empty: String,
}

/// The figure (also the side-by-side comparison of experiments, with its
/// own name and legend: one column per experiment instead of controller).
pub(crate) struct CorrectionFigure {
    /// Basename of its files.
    pub name: &'static str,
    /// The legend row's entries.
    pub legend: Vec<(Swatch, Rgb, String)>,
    /// The figure's title.
    pub title: String,
    /// Controller names and colours.
    pub controllers: Vec<(String, Rgb)>,
    /// Panels in reading order, `columns` per row.
    pub panels: Vec<StatPanel>,
    /// Panels per row (one per coordinate: two for the line task's δ_P
    /// and δ_T).
    pub columns: usize,
}

/// The sequence figure's legend: the estimate with its interval, the
/// linear expectation for N trials and the stationary value.
pub(crate) fn correction_legend() -> Vec<(Swatch, Rgb, String)> {
    vec![
        (
            Swatch::Dot(5),
            C_GREY,
            "estimate ± 95% bootstrap CI (colour: controller)".to_string(),
        ),
        (
            Swatch::Triangle,
            BLACK,
            "linear expectation for N trials".to_string(),
        ),
        (
            Swatch::Cross,
            C_RED,
            "linear stationary value (N → ∞)".to_string(),
        ),
    ]
}

/// Offsets along x of the estimate and of the predictions.
const EST_DX: f64 = -0.12;
const PRED_DX: f64 = 0.14;

fn panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    p: &StatPanel,
    controllers: &[(String, Rgb)],
) -> Drawn
where
    DB::ErrorType: 'static,
{
    if p.stats.iter().all(Option::is_none) {
        return message_panel(area, &p.title, std::slice::from_ref(&p.empty));
    }
    let values = p.stats.iter().flatten().flat_map(|s| {
        let ci = s.ci.map_or([None, None], |(a, b)| [Some(a), Some(b)]);
        [s.estimate, s.expected, s.theory, ci[0], ci[1]]
            .into_iter()
            .flatten()
    });
    let Some((ya, yb)) = min_max(values.chain(p.lines.iter().copied())) else {
        return message_panel(area, &p.title, &["no estimate at this level".to_string()]);
    };
    let (y0, y1) = pad(ya, yb, 0.1, 0.1);
    let n = controllers.len().max(1);
    let names: Vec<String> = controllers.iter().map(|c| c.0.clone()).collect();
    let mut chart = ChartBuilder::on(area)
        .caption(p.title.clone(), (FONT, CAPTION - 2))
        .margin(12)
        .margin_right(20)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(-0.5..(n as f64 - 0.5), y0..y1)?;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .light_line_style(BLACK.mix(0.035))
        .bold_line_style(BLACK.mix(0.14))
        .y_desc(p.y_desc.clone())
        .axis_desc_style((FONT, AXIS_DESC))
        .label_style((FONT, TICKS))
        .x_labels(n)
        .x_label_formatter(&|v| {
            let i = v.round();
            if (v - i).abs() < 1e-6 && i >= 0.0 {
                names.get(i as usize).cloned().unwrap_or_default()
            } else {
                String::new()
            }
        })
        .y_label_formatter(&|v| tick(*v))
        .draw()?;
    for y in &p.lines {
        chart.draw_series(DashedLineSeries::new(
            vec![(-0.5, *y), (n as f64 - 0.5, *y)],
            6,
            4,
            C_GREY.stroke_width(1),
        ))?;
    }
    for (i, (s, (_, colour))) in p.stats.iter().zip(controllers).enumerate() {
        let Some(s) = s else { continue };
        let x = i as f64;
        if let (Some(_), Some((lo, hi))) = (s.estimate, s.ci) {
            let x = x + EST_DX;
            chart.draw_series(std::iter::once(PathElement::new(
                vec![(x, lo), (x, hi)],
                colour.stroke_width(2),
            )))?;
            chart.draw_series([lo, hi].into_iter().map(|y| {
                EmptyElement::at((x, y))
                    + PathElement::new(vec![(-6, 0), (6, 0)], colour.stroke_width(2))
            }))?;
        }
        if let Some(e) = s.estimate {
            chart.draw_series(std::iter::once(Circle::new(
                (x + EST_DX, e),
                5,
                colour.filled(),
            )))?;
        }
        if let Some(e) = s.expected {
            chart.draw_series(std::iter::once(TriangleMarker::new(
                (x + PRED_DX, e),
                7,
                BLACK.mix(0.75).filled(),
            )))?;
        }
        if let Some(t) = s.theory {
            chart.draw_series(std::iter::once(Cross::new(
                (x + PRED_DX, t),
                6,
                C_RED.stroke_width(2),
            )))?;
        }
    }
    Ok(())
}

impl CorrectionFigure {
    fn grid(&self) -> (usize, usize) {
        let cols = self.columns.max(1);
        (self.panels.len().div_ceil(cols).max(1), cols)
    }
}

impl Figure for CorrectionFigure {
    fn name(&self) -> &'static str {
        self.name
    }
    fn size(&self) -> (u32, u32) {
        let (rows, cols) = self.grid();
        (600 * cols as u32, 130 + 360 * rows as u32)
    }
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Drawn
    where
        DB::ErrorType: 'static,
    {
        root.fill(&WHITE)?;
        let root = root.titled(&self.title, (FONT, CAPTION + 2))?;
        let (legend, body) = root.split_vertically(LEGEND_ROW + 24);
        legend_row(&legend, &self.legend)?;
        let cells = body.split_evenly(self.grid());
        for (cell, p) in cells.iter().zip(&self.panels) {
            panel(cell, p, &self.controllers)?;
        }
        Ok(())
    }
}

/// The legend entries side by side in one row, centred.
fn legend_row<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[(Swatch, Rgb, String)],
) -> Drawn
where
    DB::ErrorType: 'static,
{
    let (w, _) = area.dim_in_pixel();
    let slot = w as i32 / entries.len().max(1) as i32;
    for (i, e) in entries.iter().enumerate() {
        legend_box(area, (i as i32 * slot + 20, 6), std::slice::from_ref(e))?;
    }
    Ok(())
}
