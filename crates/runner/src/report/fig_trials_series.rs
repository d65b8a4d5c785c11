//! `trials_series`: one sequence per controller against the trial index,
//! one panel per series: for the line task δ_P above the tangent
//! coordinate t1; for a goal of m > 1 components each goal component's
//! error, each normal coordinate, the distance and t1, on a grid.

use super::plot::*;
use super::util::{min_max, pad, tick, AxisScale};
use plotters::coord::Shift;
use plotters::prelude::*;

/// One controller's line: its name, colour and the points (trial index,
/// value) of each panel (`None`: no sequence 0 on disk, or no such
/// coordinate).
#[derive(Clone, Debug)]
pub(crate) struct SeriesLine {
    /// Controller name.
    pub name: String,
    /// Its colour.
    pub colour: Rgb,
    /// (k, value) of sequence 0, per panel in [`SeriesFigure::panels`] order.
    pub points: Vec<Option<Vec<(f64, f64)>>>,
}

/// One panel: a series of every controller.
#[derive(Clone, Debug)]
pub(crate) struct SeriesPanel {
    /// Panel title.
    pub title: String,
    /// The quantity on the y axis, e.g. `δ_P (scaled)`.
    pub y_name: String,
    /// Its unit (empty: dimensionless).
    pub unit: String,
    /// Why the panel is empty, when its coordinate does not exist.
    pub missing: Option<String>,
    /// Whether the panel carries the controllers' legend (above the data).
    pub legend: bool,
}

/// The figure.
pub(crate) struct SeriesFigure {
    /// The figure's title.
    pub title: String,
    /// The panels, in reading order.
    pub panels: Vec<SeriesPanel>,
    /// Panels per row.
    pub columns: usize,
    /// One line per controller, in manifest order.
    pub lines: Vec<SeriesLine>,
}

fn panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    p: &SeriesPanel,
    lines: &[(&SeriesLine, &Vec<(f64, f64)>)],
) -> Drawn
where
    DB::ErrorType: 'static,
{
    let all = || lines.iter().flat_map(|(_, p)| p.iter());
    let (Some((x0, x1)), Some((ya, yb))) =
        (min_max(all().map(|p| p.0)), min_max(all().map(|p| p.1)))
    else {
        return message_panel(
            area,
            &p.title,
            &["no sequence on disk at this level".to_string()],
        );
    };
    let (ya, yb) = (ya.min(0.0), yb.max(0.0));
    let (y0, y1) = pad(ya, yb, 0.06, 1e-12);
    // Room above the data for the legend.
    let y1 = if p.legend {
        y1 + 0.12 * lines.len() as f64 * (y1 - y0)
    } else {
        y1
    };
    let sy = AxisScale::for_range(y0, y1);
    let (x0, x1) = (x0.min(0.0), x1.max(1.0));
    let mut chart = ChartBuilder::on(area)
        .caption(&p.title, (FONT, CAPTION - 2))
        .margin(12)
        .margin_right(24)
        .x_label_area_size(46)
        .y_label_area_size(80)
        .build_cartesian_2d(x0..x1, sy.apply(y0)..sy.apply(y1))?;
    chart
        .configure_mesh()
        .light_line_style(BLACK.mix(0.035))
        .bold_line_style(BLACK.mix(0.14))
        .x_desc("trial index k")
        .y_desc(sy.label(&p.y_name, &p.unit))
        .axis_desc_style((FONT, AXIS_DESC))
        .label_style((FONT, TICKS))
        .x_label_formatter(&|v| format!("{}", v.round() as i64))
        .y_label_formatter(&|v| tick(*v))
        .draw()?;
    chart.draw_series(LineSeries::new(
        vec![(x0, 0.0), (x1, 0.0)],
        BLACK.mix(0.4).stroke_width(1),
    ))?;
    // The first three controllers wider, 3, 2 and 1 px (3 px at most, so
    // 1000 trials stay a line), so identical series stay visible.
    for (i, (l, pts)) in lines.iter().enumerate() {
        let (c, w) = (l.colour, 3u32.saturating_sub(i as u32).max(1));
        chart
            .draw_series(LineSeries::new(
                pts.iter().map(|p| (p.0, sy.apply(p.1))),
                c.stroke_width(w),
            ))?
            .label(l.name.clone())
            .legend(line_swatch(c, w));
    }
    if p.legend {
        draw_legend(&mut chart, SeriesLabelPosition::UpperRight)?;
    }
    Ok(())
}

impl SeriesFigure {
    fn grid(&self) -> (usize, usize) {
        let cols = self.columns.max(1);
        (self.panels.len().div_ceil(cols).max(1), cols)
    }

    /// Panel `i` on `area`: its lines, or why it has none.
    fn draw_panel<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>, i: usize) -> Drawn
    where
        DB::ErrorType: 'static,
    {
        let p = &self.panels[i];
        if let Some(why) = &p.missing {
            return message_panel(area, &p.title, std::slice::from_ref(why));
        }
        let lines: Vec<_> = self
            .lines
            .iter()
            .filter_map(|l| l.points.get(i)?.as_ref().map(|p| (l, p)))
            .collect();
        panel(area, p, &lines)
    }
}

impl Figure for SeriesFigure {
    fn name(&self) -> &'static str {
        "trials_series"
    }
    fn size(&self) -> (u32, u32) {
        let (rows, cols) = self.grid();
        if cols == 1 {
            (1200, 430 * rows as u32)
        } else {
            (700 * cols as u32, 60 + 380 * rows as u32)
        }
    }
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Drawn
    where
        DB::ErrorType: 'static,
    {
        root.fill(&WHITE)?;
        let root = root.titled(&self.title, (FONT, CAPTION + 2))?;
        if self.grid() == (2, 1) {
            // The line task's two panels, one above the other.
            let (top, bottom) = root.split_vertically(415);
            self.draw_panel(&top, 0)?;
            return self.draw_panel(&bottom, 1);
        }
        for (i, cell) in root.split_evenly(self.grid()).iter().enumerate() {
            if i < self.panels.len() {
                self.draw_panel(cell, i)?;
            }
        }
        Ok(())
    }
}
