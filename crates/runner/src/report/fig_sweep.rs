//! The sweep plots: summary statistics against the noise multiplier, one
//! point per level (only drawn for runs with at least two levels). A figure
//! is one or more panels stacked vertically; a series may carry a 95%
//! interval band, and a panel may carry horizontal reference lines.

use super::plot::*;
use super::util::{log_tick, log_ticks, min_max, pad, tick};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::RGBColor;

pub(crate) use super::plot::Marker;

/// How a series is drawn.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Look {
    /// Monte-Carlo estimate: line and markers.
    Measured(Marker),
    /// A measured series that matters most, or one drawn under another
    /// it may coincide with: thick line and larger markers.
    Bold(Marker),
    /// A prediction: solid line.
    Line,
    /// A prediction: dashed line.
    Dashed,
}

/// One series of a sweep panel.
#[derive(Clone, Debug)]
pub(crate) struct SweepSeries {
    pub label: String,
    pub points: Vec<(f64, f64)>,
    /// 95% interval per x, drawn as a translucent band (may be empty).
    pub band: Vec<(f64, f64, f64)>,
    pub color: RGBColor,
    pub look: Look,
}

/// A horizontal reference line of a panel.
#[derive(Clone, Debug)]
pub(crate) struct RefLine {
    pub y: f64,
    pub label: String,
    pub color: RGBColor,
}

/// One panel of a sweep plot.
#[derive(Clone, Debug)]
pub(crate) struct SweepPanel {
    pub title: String,
    pub y_desc: String,
    pub log_y: bool,
    /// Values the y-axis must include (linear axes only).
    pub y_include: Vec<f64>,
    pub series: Vec<SweepSeries>,
    pub lines: Vec<RefLine>,
    /// Drawn instead of the chart when no series has a drawable point.
    pub empty: String,
}

/// A sweep plot.
#[derive(Clone, Debug)]
pub(crate) struct SweepFigure {
    pub name: &'static str,
    /// Panels from top to bottom, with their relative heights.
    pub panels: Vec<(SweepPanel, u32)>,
}

impl SweepPanel {
    fn ok(&self, x: f64, y: f64) -> bool {
        x.is_finite() && x > 0.0 && y.is_finite() && (!self.log_y || y > 0.0)
    }

    /// Drawable points of series `i` (x > 0; y > 0 on a log axis).
    fn drawable(&self, i: usize) -> Vec<(f64, f64)> {
        self.series[i]
            .points
            .iter()
            .copied()
            .filter(|(x, y)| self.ok(*x, *y))
            .collect()
    }

    /// Drawable band of series `i`.
    fn band(&self, i: usize) -> Vec<(f64, f64, f64)> {
        self.series[i]
            .band
            .iter()
            .copied()
            .filter(|(x, lo, hi)| self.ok(*x, *lo) && self.ok(*x, *hi))
            .collect()
    }

    fn dropped(&self) -> usize {
        (0..self.series.len())
            .map(|i| {
                let s = &self.series[i];
                s.points
                    .iter()
                    .filter(|p| p.0.is_finite() && p.1.is_finite())
                    .count()
                    - self.drawable(i).len()
            })
            .sum()
    }
}

impl SweepFigure {
    /// Points dropped because a log axis cannot show them.
    pub fn dropped(&self) -> usize {
        self.panels.iter().map(|(p, _)| p.dropped()).sum()
    }
}

fn marker<'a, DB: DrawingBackend + 'a, X, Y>(
    chart: &mut ChartContext<'a, DB, Cartesian2d<X, Y>>,
    pts: &[(f64, f64)],
    m: Marker,
    color: RGBColor,
    size: i32,
) -> Drawn
where
    DB::ErrorType: 'static,
    X: Ranged<ValueType = f64>,
    Y: Ranged<ValueType = f64>,
{
    chart.draw_series(
        pts.iter()
            .map(|p| MarkerElement::new(*p, m, color).sized(size)),
    )?;
    Ok(())
}

fn body<'a, DB: DrawingBackend + 'a, X, Y>(
    chart: &mut ChartContext<'a, DB, Cartesian2d<X, Y>>,
    p: &SweepPanel,
    (x0, x1): (f64, f64),
) -> Drawn
where
    DB::ErrorType: 'static,
    X: Ranged<ValueType = f64>,
    Y: Ranged<ValueType = f64>,
{
    for (i, s) in p.series.iter().enumerate() {
        let band = p.band(i);
        if band.len() >= 2 {
            let poly: Vec<(f64, f64)> = band
                .iter()
                .map(|b| (b.0, b.2))
                .chain(band.iter().rev().map(|b| (b.0, b.1)))
                .collect();
            chart.draw_series(std::iter::once(Polygon::new(
                poly,
                s.color.mix(0.15).filled(),
            )))?;
        }
    }
    for l in &p.lines {
        let color = l.color;
        chart
            .draw_series(DashedLineSeries::new(
                vec![(x0, l.y), (x1, l.y)],
                6,
                4,
                color.stroke_width(1),
            ))?
            .label(l.label.clone())
            .legend(dashed_swatch(color, 1));
    }
    for (i, s) in p.series.iter().enumerate() {
        let pts = p.drawable(i);
        if pts.is_empty() {
            continue;
        }
        let color = s.color;
        let band_note = if p.band(i).len() >= 2 {
            " (band: 95% CI)"
        } else {
            ""
        };
        let label = format!("{}{band_note}", s.label);
        match s.look {
            Look::Measured(m) | Look::Bold(m) => {
                let (width, size) = if matches!(s.look, Look::Bold(_)) {
                    (4, 6)
                } else {
                    (2, 4)
                };
                chart
                    .draw_series(LineSeries::new(pts.clone(), color.stroke_width(width)))?
                    .label(label)
                    .legend(move |(x, y)| {
                        EmptyElement::at((x + 10, y))
                            + PathElement::new(vec![(-10, 0), (10, 0)], color.stroke_width(width))
                            + MarkerElement::new((0, 0), m, color).sized(size)
                    });
                marker(chart, &pts, m, color, size)?;
            }
            Look::Line => {
                chart
                    .draw_series(LineSeries::new(pts.clone(), color.stroke_width(2)))?
                    .label(label)
                    .legend(line_swatch(color, 2));
            }
            Look::Dashed => {
                chart
                    .draw_series(DashedLineSeries::new(
                        pts.clone(),
                        8,
                        5,
                        color.stroke_width(2),
                    ))?
                    .label(label)
                    .legend(dashed_swatch(color, 2));
            }
        }
    }
    Ok(())
}

/// Mesh, series and legend of a built panel chart; `$fmt_y` formats the
/// y ticks (the x-axis over `$xr` is always logarithmic).
macro_rules! finish_panel {
    ($chart:ident, $p:expr, $xr:expr, $fmt_y:expr) => {{
        $chart
            .configure_mesh()
            .light_line_style(BLACK.mix(0.035))
            .bold_line_style(BLACK.mix(0.14))
            .x_desc("noise multiplier of the level (× σ of the manifest) [-]")
            .y_desc($p.y_desc.clone())
            .axis_desc_style((FONT, AXIS_DESC))
            .label_style((FONT, TICKS))
            .x_label_formatter(&|v| log_tick(*v, $xr))
            .y_label_formatter(&$fmt_y)
            .draw()?;
        body(&mut $chart, $p, $xr)?;
        draw_legend(&mut $chart, SeriesLabelPosition::UpperLeft)?;
    }};
}

fn draw_panel<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, p: &SweepPanel) -> Drawn
where
    DB::ErrorType: 'static,
{
    let mut xs = Vec::new();
    let mut ys = Vec::new();
    for i in 0..p.series.len() {
        for (x, y) in p.drawable(i) {
            xs.push(x);
            ys.push(y);
        }
        for (x, lo, hi) in p.band(i) {
            xs.push(x);
            ys.extend([lo, hi]);
        }
    }
    if xs.is_empty() {
        return message_panel(area, &p.title, std::slice::from_ref(&p.empty));
    }
    ys.extend(p.lines.iter().map(|l| l.y).filter(|y| !p.log_y || *y > 0.0));
    let (xa, xb) = min_max(xs.iter().copied()).unwrap_or((1.0, 10.0));
    let (x0, x1) = if xb > xa {
        let f = (xb / xa).powf(0.05);
        (xa / f, xb * f)
    } else {
        (xa / 2.0, xa * 2.0)
    };
    let mut cb = ChartBuilder::on(area);
    cb.caption(p.title.clone(), (FONT, CAPTION - 2))
        .margin(12)
        .x_label_area_size(46)
        .y_label_area_size(80);
    if p.log_y {
        let (ya, yb) = min_max(ys.iter().copied()).unwrap_or((1.0, 10.0));
        let (y0, y1) = if yb > ya {
            let f = (yb / ya).powf(0.08);
            (ya / f, yb * f * (yb / ya).powf(0.3))
        } else {
            (ya / 2.0, ya * 8.0)
        };
        let mut chart = cb.build_cartesian_2d(
            (x0..x1).log_scale().with_key_points(log_ticks(x0, x1)),
            (y0..y1).log_scale().with_key_points(log_ticks(y0, y1)),
        )?;
        finish_panel!(chart, p, (x0, x1), |v: &f64| log_tick(*v, (y0, y1)));
    } else {
        let (ya, yb) =
            min_max(ys.iter().copied().chain(p.y_include.iter().copied())).unwrap_or((0.0, 1.0));
        let (y0, y1) = pad(ya, yb, 0.08, 0.05);
        // Room above the data for the legend.
        let y1 = y1 + 0.45 * (y1 - y0);
        let mut chart = cb.build_cartesian_2d(
            (x0..x1).log_scale().with_key_points(log_ticks(x0, x1)),
            y0..y1,
        )?;
        finish_panel!(chart, p, (x0, x1), |v: &f64| tick(*v));
    }
    Ok(())
}

impl Figure for SweepFigure {
    fn name(&self) -> &'static str {
        self.name
    }
    fn size(&self) -> (u32, u32) {
        let weights: u32 = self.panels.iter().map(|(_, w)| *w).sum();
        (900, 120 + 120 * weights.max(4))
    }
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Drawn
    where
        DB::ErrorType: 'static,
    {
        root.fill(&WHITE)?;
        let total: u32 = self.panels.iter().map(|(_, w)| *w).sum::<u32>().max(1);
        let (_, h) = root.dim_in_pixel();
        let mut rest = root.clone();
        for (i, (p, w)) in self.panels.iter().enumerate() {
            if i + 1 == self.panels.len() {
                draw_panel(&rest, p)?;
            } else {
                let (top, bottom) = rest.split_vertically((h * w / total) as i32);
                draw_panel(&top, p)?;
                rest = bottom;
            }
        }
        Ok(())
    }
}
