//! The sweep plots: summary statistics against the noise multiplier, one
//! point per level (only drawn for runs with at least two levels).

use super::plot::*;
use super::util::{log_tick, log_ticks, min_max, pad, tick};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::RGBColor;

/// How a series is drawn.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Look {
    /// Monte-Carlo estimate: line and markers.
    Measured,
    /// A prediction: solid line.
    Line,
    /// A prediction: dashed line.
    Dashed,
}

/// One series of a sweep plot.
#[derive(Clone, Debug)]
pub(crate) struct SweepSeries {
    pub label: String,
    pub points: Vec<(f64, f64)>,
    pub color: RGBColor,
    pub look: Look,
}

/// A sweep plot.
#[derive(Clone, Debug)]
pub(crate) struct SweepFigure {
    pub name: &'static str,
    pub title: String,
    pub y_desc: String,
    pub log_y: bool,
    /// Lower and upper bounds the y-axis must include (linear axes only).
    pub y_include: Vec<f64>,
    pub series: Vec<SweepSeries>,
}

impl SweepFigure {
    /// Points that can be drawn on the axes (x > 0; y > 0 on a log axis).
    fn drawable(&self) -> Vec<(usize, Vec<(f64, f64)>)> {
        self.series
            .iter()
            .enumerate()
            .map(|(i, s)| {
                let pts = s
                    .points
                    .iter()
                    .copied()
                    .filter(|(x, y)| {
                        x.is_finite() && *x > 0.0 && y.is_finite() && (!self.log_y || *y > 0.0)
                    })
                    .collect();
                (i, pts)
            })
            .collect()
    }

    /// Points dropped because a log axis cannot show them.
    pub fn dropped(&self) -> usize {
        let total: usize = self
            .series
            .iter()
            .map(|s| {
                s.points
                    .iter()
                    .filter(|p| p.0.is_finite() && p.1.is_finite())
                    .count()
            })
            .sum();
        total - self.drawable().iter().map(|(_, p)| p.len()).sum::<usize>()
    }
}

macro_rules! sweep_body {
    ($self:ident, $chart:ident, $drawable:ident, $fmt_y:expr) => {{
        $chart
            .configure_mesh()
            .light_line_style(BLACK.mix(0.035))
            .bold_line_style(BLACK.mix(0.14))
            .x_desc("noise multiplier of the level (× σ of the manifest) [-]")
            .y_desc($self.y_desc.clone())
            .axis_desc_style((FONT, AXIS_DESC))
            .label_style((FONT, TICKS))
            .x_label_formatter(&|v| log_tick(*v))
            .y_label_formatter(&$fmt_y)
            .draw()?;
        for (i, pts) in &$drawable {
            let s = &$self.series[*i];
            if pts.is_empty() {
                continue;
            }
            let color = s.color;
            match s.look {
                Look::Measured => {
                    $chart
                        .draw_series(LineSeries::new(pts.clone(), color.stroke_width(2)))?
                        .label(s.label.clone())
                        .legend(move |(x, y)| {
                            EmptyElement::at((x + 10, y))
                                + PathElement::new(vec![(-10, 0), (10, 0)], color.stroke_width(2))
                                + Circle::new((0, 0), 4, color.filled())
                        });
                    $chart.draw_series(pts.iter().map(|p| Circle::new(*p, 4, color.filled())))?;
                }
                Look::Line => {
                    $chart
                        .draw_series(LineSeries::new(pts.clone(), color.stroke_width(2)))?
                        .label(s.label.clone())
                        .legend(line_swatch(color, 2));
                }
                Look::Dashed => {
                    $chart
                        .draw_series(DashedLineSeries::new(
                            pts.clone(),
                            8,
                            5,
                            color.stroke_width(2),
                        ))?
                        .label(s.label.clone())
                        .legend(dashed_swatch(color, 2));
                }
            }
        }
        draw_legend(&mut $chart, SeriesLabelPosition::UpperLeft)?;
    }};
}

impl Figure for SweepFigure {
    fn name(&self) -> &'static str {
        self.name
    }
    fn size(&self) -> (u32, u32) {
        (900, 600)
    }
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Drawn
    where
        DB::ErrorType: 'static,
    {
        root.fill(&WHITE)?;
        let drawable = self.drawable();
        let all: Vec<(f64, f64)> = drawable
            .iter()
            .flat_map(|(_, p)| p.iter().copied())
            .collect();
        if all.is_empty() {
            return message_panel(
                root,
                &self.title,
                &["no level has a value to plot here".to_string()],
            );
        }
        let (xa, xb) = min_max(all.iter().map(|p| p.0)).unwrap_or((1.0, 10.0));
        let (x0, x1) = if xb > xa {
            let f = (xb / xa).powf(0.05);
            (xa / f, xb * f)
        } else {
            (xa / 2.0, xa * 2.0)
        };
        let builder = |c: &mut ChartBuilder<'_, '_, DB>| {
            c.caption(self.title.clone(), (FONT, CAPTION))
                .margin(15)
                .x_label_area_size(50)
                .y_label_area_size(80);
        };
        let mut cb = ChartBuilder::on(root);
        builder(&mut cb);
        if self.log_y {
            let (ya, yb) = min_max(all.iter().map(|p| p.1)).unwrap_or((1.0, 10.0));
            // Room above the data for the legend.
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
            sweep_body!(self, chart, drawable, |v: &f64| log_tick(*v));
        } else {
            let (ya, yb) = min_max(
                all.iter()
                    .map(|p| p.1)
                    .chain(self.y_include.iter().copied()),
            )
            .unwrap_or((0.0, 1.0));
            let (y0, y1) = pad(ya, yb, 0.08, 0.05);
            // Room above the data for the legend; a non-negative quantity
            // starts at 0.
            let y1 = y1 + 0.3 * (y1 - y0);
            let y0 = if ya >= 0.0 { 0.0 } else { y0 };
            let mut chart = cb.build_cartesian_2d(
                (x0..x1).log_scale().with_key_points(log_ticks(x0, x1)),
                y0..y1,
            )?;
            sweep_body!(self, chart, drawable, |v: &f64| tick(*v));
        }
        Ok(())
    }
}
