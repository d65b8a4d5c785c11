//! `plane_rest`: the rest points of one level's ok shots around the
//! target, with the measured 95% ellipse (about the sample mean) and the
//! linear and O(ε⁴) predicted ones (about the goal at q*, the latter
//! shifted by its predicted mean shift), on equal axis scales.

use super::scale::{ellipse_box, ellipse_points, Length};
use crate::report::plot::*;
use crate::report::util::{clipped_range, fmt_g, min_max, pad, tick, AxisScale};
use plotters::coord::Shift;
use plotters::prelude::*;

/// Points of each drawn ellipse.
const ELLIPSE_POINTS: usize = 240;

/// The figure's data: everything in m, relative to nothing (absolute).
pub(crate) struct RestFigure {
    /// E.g. `level 1 (noise ×0.003162)`.
    pub level_label: String,
    /// The target (x_T, y_T), m.
    pub target: [f64; 2],
    /// The goal at q*, m.
    pub goal_star: [f64; 2],
    /// The ok shots' rest points drawn, m.
    pub points: Vec<[f64; 2]>,
    /// The ok shots' mean rest point, m.
    pub mean: Option<[f64; 2]>,
    /// The measured 95% ellipse [major m, minor m, angle °].
    pub measured: Option<[f64; 3]>,
    /// The linear prediction's.
    pub linear: Option<[f64; 3]>,
    /// The O(ε⁴) prediction's.
    pub complete: Option<[f64; 3]>,
    /// The O(ε⁴) predicted mean shift, m.
    pub complete_shift: [f64; 2],
}

impl RestFigure {
    /// The figure's title.
    pub fn title(&self) -> String {
        format!(
            "Rest points of {} around the target ({}, {}) m",
            self.level_label,
            tick(self.target[0]),
            tick(self.target[1])
        )
    }

    /// Centres (relative to the target, m) and ellipses drawn:
    /// measured, linear, complete.
    fn ellipses(&self) -> [Option<([f64; 2], [f64; 3])>; 3] {
        let rel = |p: [f64; 2]| [p[0] - self.target[0], p[1] - self.target[1]];
        let star = rel(self.goal_star);
        let shifted = [
            star[0] + self.complete_shift[0],
            star[1] + self.complete_shift[1],
        ];
        [
            self.mean.zip(self.measured).map(|(m, e)| (rel(m), e)),
            self.linear.map(|e| (star, e)),
            self.complete.map(|e| (shifted, e)),
        ]
    }

    /// The axes' ranges (m, relative to the target) and the number of
    /// points outside them (a few far points do not stretch the axes).
    pub fn ranges(&self) -> ((f64, f64), (f64, f64), usize) {
        let rel: Vec<[f64; 2]> = self
            .points
            .iter()
            .map(|p| [p[0] - self.target[0], p[1] - self.target[1]])
            .collect();
        let mut fixed_x = vec![0.0];
        let mut fixed_y = vec![0.0];
        for (c, e) in self.ellipses().into_iter().flatten() {
            let b = ellipse_box(e);
            fixed_x.extend([c[0] - b[0], c[0] + b[0]]);
            fixed_y.extend([c[1] - b[1], c[1] + b[1]]);
        }
        let axis = |k: usize, fixed: &[f64]| {
            let mut v: Vec<f64> = rel.iter().map(|p| p[k]).filter(|x| x.is_finite()).collect();
            let full =
                min_max(v.iter().copied().chain(fixed.iter().copied())).unwrap_or((0.0, 0.0));
            let bulk = min_max(v.iter().copied())
                .and_then(|r| clipped_range(&mut v, r))
                .map_or(full, |(a, b)| {
                    min_max([a, b].into_iter().chain(fixed.iter().copied())).unwrap_or(full)
                });
            bulk
        };
        let (x, y) = (axis(0, &fixed_x), axis(1, &fixed_y));
        let outside = rel
            .iter()
            .filter(|p| !(x.0 <= p[0] && p[0] <= x.1 && y.0 <= p[1] && p[1] <= y.1))
            .count();
        (x, y, outside)
    }

    /// The legend's entries.
    fn legend(&self) -> Vec<(Swatch, Rgb, String)> {
        let mut legend = vec![(
            Swatch::Dot(3),
            C_BLUE,
            format!("rest points of the ok shots ({})", self.points.len()),
        )];
        let triple = |e: [f64; 3]| {
            let l = Length::for_extent(e[0]);
            format!(
                "{} × {} {}, {}°",
                fmt_g(l.of(e[0]), 3),
                fmt_g(l.of(e[1]), 3),
                l.unit,
                fmt_g(e[2], 3)
            )
        };
        if let Some(e) = self.measured {
            legend.push((
                Swatch::Line(2),
                BLACK_RGB,
                format!("measured: {}", triple(e)),
            ));
        }
        if let Some(e) = self.linear {
            legend.push((
                Swatch::Dashed(3),
                C_RED,
                format!("linear J Σ Jᵀ: {}", triple(e)),
            ));
        }
        if let Some(e) = self.complete {
            legend.push((Swatch::Dashed(3), C_GREEN, format!("O(ε⁴): {}", triple(e))));
        }
        if self.mean.is_some() {
            legend.push((Swatch::Cross, BLACK_RGB, "mean rest point".to_string()));
        }
        legend.push((
            Swatch::Dot(5),
            C_RED,
            format!(
                "target ({}, {}) m",
                tick(self.target[0]),
                tick(self.target[1])
            ),
        ));
        legend
    }
}

impl Figure for RestFigure {
    fn name(&self) -> &'static str {
        "plane_rest"
    }
    fn size(&self) -> (u32, u32) {
        (1150, 820)
    }
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Drawn
    where
        DB::ErrorType: 'static,
    {
        root.fill(&WHITE)?;
        let root = root.titled(&self.title(), (FONT, CAPTION))?;
        let (w, h) = root.dim_in_pixel();
        let legend_w = 360;
        let (left, right) = root.split_horizontally(w.saturating_sub(legend_w));
        let ((x0, x1), (y0, y1), _) = self.ranges();
        let extent = [x0, x1, y0, y1].iter().fold(0.0f64, |a, v| a.max(v.abs()));
        let len = Length::for_extent(extent);
        let (margin, xl, yl) = (14u32, 52u32, 84u32);
        let pw = (left.dim_in_pixel().0.saturating_sub(yl + 2 * margin)).max(50) as f64;
        let ph = (h.saturating_sub(xl + 2 * margin)).max(50) as f64;
        let fallback = if extent > 0.0 { 0.1 * extent } else { 1e-9 };
        let ((x0, x1), (y0, y1)) = equal_aspect(
            pad(len.of(x0), len.of(x1), 0.06, len.of(fallback)),
            pad(len.of(y0), len.of(y1), 0.06, len.of(fallback)),
            pw,
            ph,
        );
        let s = AxisScale::for_range(x0.min(y0), x1.max(y1));
        let mut chart = ChartBuilder::on(&left)
            .margin(margin)
            .x_label_area_size(xl)
            .y_label_area_size(yl)
            .build_cartesian_2d(s.apply(x0)..s.apply(x1), s.apply(y0)..s.apply(y1))?;
        chart
            .configure_mesh()
            .light_line_style(BLACK.mix(0.035))
            .bold_line_style(BLACK.mix(0.14))
            .x_desc(s.label("x_final − x_T", len.unit))
            .y_desc(s.label("y_final − y_T", len.unit))
            .axis_desc_style((FONT, AXIS_DESC))
            .label_style((FONT, TICKS))
            .x_label_formatter(&|v| tick(*v))
            .y_label_formatter(&|v| tick(*v))
            .draw()?;
        let at = |p: [f64; 2]| {
            (
                s.apply(len.of(p[0] - self.target[0])),
                s.apply(len.of(p[1] - self.target[1])),
            )
        };
        let (bx, by) = (s.apply(x0)..=s.apply(x1), s.apply(y0)..=s.apply(y1));
        chart.draw_series(
            self.points
                .iter()
                .map(|p| at(*p))
                .filter(|(x, y)| bx.contains(x) && by.contains(y))
                .map(|p| Circle::new(p, 2, C_BLUE.mix(0.35).filled())),
        )?;
        let axis = |(c, e): ([f64; 2], [f64; 3])| -> Vec<(f64, f64)> {
            ellipse_points(c, e, ELLIPSE_POINTS)
                .into_iter()
                .map(|(x, y)| (s.apply(len.of(x)), s.apply(len.of(y))))
                .collect()
        };
        let [measured, linear, complete] = self.ellipses();
        if let Some(e) = linear {
            chart.draw_series(DashedLineSeries::new(axis(e), 10, 6, C_RED.stroke_width(3)))?;
        }
        if let Some(e) = complete {
            chart.draw_series(DashedLineSeries::new(
                axis(e),
                3,
                5,
                C_GREEN.stroke_width(3),
            ))?;
        }
        if let Some(e) = measured {
            chart.draw_series(LineSeries::new(axis(e), BLACK.stroke_width(2)))?;
        }
        chart.draw_series(std::iter::once(Circle::new(
            (0.0, 0.0),
            7,
            C_RED.stroke_width(3),
        )))?;
        chart.draw_series(std::iter::once(Circle::new((0.0, 0.0), 2, C_RED.filled())))?;
        if let Some(m) = self.mean {
            chart.draw_series(std::iter::once(Cross::new(at(m), 7, BLACK.stroke_width(3))))?;
        }
        let legend = self.legend();
        legend_box(&right, (4, margin as i32), &legend)?;
        draw_notes(
            &right,
            margin as i32 + legend.len() as i32 * LEGEND_ROW + 24,
        )?;
        Ok(())
    }
}

/// The note under the legend, from `y` down.
fn draw_notes<DB: DrawingBackend>(right: &DrawingArea<DB, Shift>, y: i32) -> Drawn
where
    DB::ErrorType: 'static,
{
    let note = TextStyle::from((FONT, LEGEND - 1).into_font()).color(&C_GREY);
    for (i, line) in [
        "95% ellipses: semi-major × semi-minor,",
        "major axis's angle from +x; the measured",
        "one about the mean, the predicted ones",
        "about the goal at q* (O(ε⁴): shifted by",
        "its predicted mean shift)",
    ]
    .iter()
    .enumerate()
    {
        right.draw(&Text::new(
            line.to_string(),
            (8, y + i as i32 * (LEGEND as i32 + 4)),
            note.clone(),
        ))?;
    }
    Ok(())
}
