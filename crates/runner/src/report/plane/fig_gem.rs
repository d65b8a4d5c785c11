//! `plane_gem_normal` and `plane_gem_tangent`: a level's shots in the
//! GEM's 2-D normal space (n1, n2) and in its first two tangent
//! coordinates (t1, t2), scaled coordinates u = (q − q*)/s, coloured by the
//! distance of the rest point from the target. In the normal space the
//! linear prediction's curves of equal distance |J_s (n1 v1 + n2 v2)| are
//! drawn at the colour bar's ticks.

use super::scale::{distance_bar, DistanceScale, Length, DISTANCE_BAR_WIDTH};
use crate::report::plot::*;
use crate::report::util::{fmt_g, min_max, pad, tick, AxisScale};
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::ops::RangeInclusive;

/// Which view.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Space {
    /// (n1, n2).
    Normal,
    /// (t1, t2).
    Tangent,
}

/// One shot in the view.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct GemPoint {
    /// Its two coordinates, dimensionless.
    pub u: [f64; 2],
    /// Its distance from the target, m (`None`: it failed).
    pub distance: Option<f64>,
}

/// The figure.
pub(crate) struct GemFigure {
    /// Which view.
    pub space: Space,
    /// E.g. `level 1 (noise ×0.003162)`.
    pub level_label: String,
    /// The shots drawn.
    pub points: Vec<GemPoint>,
    /// The colour scale.
    pub scale: DistanceScale,
    /// The normal view: e ≈ M n (m per unit of u), for the curves of equal
    /// linear distance.
    pub normal_to_goal: Option<[[f64; 2]; 2]>,
    /// The normal view: the sensitivities s1, s2 (m per unit of u).
    pub sensitivities: [f64; 2],
}

/// The points n with |M n| = d, a closed curve (an ellipse), or `None` if
/// M is singular.
pub(crate) fn equal_distance(m: [[f64; 2]; 2], d: f64, k: usize) -> Option<Vec<(f64, f64)>> {
    let det = m[0][0] * m[1][1] - m[0][1] * m[1][0];
    if !(det.is_finite() && det != 0.0) {
        return None;
    }
    let inv = [
        [m[1][1] / det, -m[0][1] / det],
        [-m[1][0] / det, m[0][0] / det],
    ];
    Some(
        (0..=k)
            .map(|i| {
                let a = std::f64::consts::TAU * i as f64 / k as f64;
                let e = [d * a.cos(), d * a.sin()];
                (
                    inv[0][0] * e[0] + inv[0][1] * e[1],
                    inv[1][0] * e[0] + inv[1][1] * e[1],
                )
            })
            .collect(),
    )
}

impl GemFigure {
    /// The figure's basename.
    pub fn basename(space: Space) -> &'static str {
        match space {
            Space::Normal => "plane_gem_normal",
            Space::Tangent => "plane_gem_tangent",
        }
    }

    /// The figure's title.
    pub fn title(&self) -> String {
        match self.space {
            Space::Normal => format!(
                "Shots of {} in the GEM's normal space (n1, n2)",
                self.level_label
            ),
            Space::Tangent => format!(
                "Shots of {} in the GEM's first two tangent directions (t1, t2)",
                self.level_label
            ),
        }
    }

    fn axes(&self) -> [&'static str; 2] {
        match self.space {
            Space::Normal => ["n1 = u·v1", "n2 = u·v2"],
            Space::Tangent => ["t1 = u·b1", "t2 = u·b2"],
        }
    }

    /// The normal view's curves of equal linear distance, at half and the
    /// whole of the colour bar's top.
    fn curves(&self) -> Vec<(f64, Vec<(f64, f64)>)> {
        match (self.space, self.normal_to_goal) {
            (Space::Normal, Some(m)) => [0.5, 1.0]
                .iter()
                .filter_map(|f| equal_distance(m, f * self.scale.top, 240).map(|c| (*f, c)))
                .collect::<Vec<_>>(),
            _ => Vec::new(),
        }
    }

    /// The legend's entries.
    fn legend(&self, finite: &[&GemPoint], has_curves: bool) -> Vec<(Swatch, Rgb, String)> {
        let ok = finite.iter().filter(|p| p.distance.is_some()).count();
        let failed = finite.len() - ok;
        let mut legend = vec![(
            Swatch::Dot(3),
            C_GREY,
            format!("ok shots ({ok}), coloured by distance to the target"),
        )];
        if failed > 0 {
            legend.push((Swatch::Cross, C_PURPLE, format!("failed shots ({failed})")));
        }
        if has_curves {
            let len = Length::for_extent(self.scale.top);
            legend.push((
                Swatch::Dashed(2),
                BLACK_RGB,
                format!(
                    "linear |J_s(n1 v1 + n2 v2)| = {} and {} {}",
                    fmt_g(len.of(0.5 * self.scale.top), 3),
                    fmt_g(len.of(self.scale.top), 3),
                    len.unit
                ),
            ));
        }
        legend.push((Swatch::Dot(5), C_RED, "q* (origin)".to_string()));
        legend
    }

    /// The note under the colour bar, from `y` down.
    fn draw_notes<DB: DrawingBackend>(&self, bar: &DrawingArea<DB, Shift>, y: i32) -> Drawn
    where
        DB::ErrorType: 'static,
    {
        let note = TextStyle::from((FONT, LEGEND - 2).into_font()).color(&C_GREY);
        let lines = match self.space {
            Space::Normal => vec![
                "u = (q − q*)/s".to_string(),
                "sensitivities (m per unit of u):".to_string(),
                format!(
                    "s1 = {}, s2 = {}",
                    fmt_g(self.sensitivities[0], 4),
                    fmt_g(self.sensitivities[1], 4)
                ),
            ],
            Space::Tangent => vec![
                "u = (q − q*)/s".to_string(),
                "b1, b2: the first two".to_string(),
                "tangent basis vectors".to_string(),
                "(goal-equivalent to".to_string(),
                "first order)".to_string(),
            ],
        };
        for (i, l) in lines.iter().enumerate() {
            bar.draw(&Text::new(
                l.clone(),
                (10, y + i as i32 * (LEGEND as i32 + 2)),
                note.clone(),
            ))?;
        }
        Ok(())
    }
}

impl Figure for GemFigure {
    fn name(&self) -> &'static str {
        GemFigure::basename(self.space)
    }
    fn size(&self) -> (u32, u32) {
        (1000, 820)
    }
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Drawn
    where
        DB::ErrorType: 'static,
    {
        root.fill(&WHITE)?;
        let title = self.title();
        let finite: Vec<&GemPoint> = self
            .points
            .iter()
            .filter(|p| p.u.iter().all(|v| v.is_finite()))
            .collect();
        if finite.is_empty() {
            return message_panel(
                root,
                &title,
                &["no shots to draw at this level".to_string()],
            );
        }
        let root = root.titled(&title, (FONT, CAPTION))?;
        let (w, h) = root.dim_in_pixel();
        let right = DISTANCE_BAR_WIDTH as u32 + 50;
        let (left, bar) = root.split_horizontally(w.saturating_sub(right));
        let curves = self.curves();
        let legend = self.legend(&finite, !curves.is_empty());
        let legend_h = legend.len() as i32 * LEGEND_ROW + 8;
        let ((x0, x1), (y0, y1), reach) = bounds(&finite, &curves);
        let (margin, xl, yl) = (14u32, 52u32, 84u32);
        let top = 16 + legend_h as u32;
        let pw = (left.dim_in_pixel().0.saturating_sub(yl + 2 * margin)).max(50) as f64;
        let ph = (h.saturating_sub(xl + margin + top)).max(50) as f64;
        let fallback = if reach > 0.0 { 0.1 * reach } else { 1e-12 };
        let ((x0, x1), (y0, y1)) = equal_aspect(
            pad(x0, x1, 0.05, fallback),
            pad(y0, y1, 0.05, fallback),
            pw,
            ph,
        );
        let s = AxisScale::for_range(x0.min(y0), x1.max(y1));
        let mut chart = ChartBuilder::on(&left)
            .margin(margin)
            .margin_top(top)
            .x_label_area_size(xl)
            .y_label_area_size(yl)
            .build_cartesian_2d(s.apply(x0)..s.apply(x1), s.apply(y0)..s.apply(y1))?;
        let [ax, ay] = self.axes();
        chart
            .configure_mesh()
            .light_line_style(BLACK.mix(0.035))
            .bold_line_style(BLACK.mix(0.14))
            .x_desc(s.label(ax, ""))
            .y_desc(s.label(ay, ""))
            .axis_desc_style((FONT, AXIS_DESC))
            .label_style((FONT, TICKS))
            .x_label_formatter(&|v| tick(*v))
            .y_label_formatter(&|v| tick(*v))
            .draw()?;
        let at = |u: [f64; 2]| (s.apply(u[0]), s.apply(u[1]));
        chart.draw_series(finite.iter().filter_map(|p| {
            let d = p.distance?;
            Some(Circle::new(
                at(p.u),
                3,
                self.scale.colour(d).mix(0.7).filled(),
            ))
        }))?;
        chart.draw_series(
            finite
                .iter()
                .filter(|p| p.distance.is_none())
                .map(|p| Cross::new(at(p.u), 4, C_PURPLE.stroke_width(2))),
        )?;
        let (bx, by) = (s.apply(x0)..=s.apply(x1), s.apply(y0)..=s.apply(y1));
        draw_curves(&mut chart, &curves, s, (bx, by))?;
        chart.draw_series(std::iter::once(Circle::new((0.0, 0.0), 6, C_RED.filled())))?;
        legend_box(&left, (yl as i32 + margin as i32, 8), &legend)?;
        distance_bar(
            &bar,
            (10, legend_h + 40),
            (h as i32 / 2).max(60),
            &self.scale,
        )?;
        self.draw_notes(&bar, legend_h + 40 + (h as i32 / 2).max(60) + 100)?;
        Ok(())
    }
}

/// The axes' ranges before padding: the shots, the origin and the curves'
/// points within twice the shots' extent (`reach`, also returned).
fn bounds(
    finite: &[&GemPoint],
    curves: &[(f64, Vec<(f64, f64)>)],
) -> ((f64, f64), (f64, f64), f64) {
    let mut xs: Vec<f64> = finite.iter().map(|p| p.u[0]).collect();
    let mut ys: Vec<f64> = finite.iter().map(|p| p.u[1]).collect();
    // The outer curve stays in view, but does not stretch the axes
    // beyond twice the shots' extent.
    let (sx0, sx1) = min_max(xs.iter().copied()).unwrap_or((-1.0, 1.0));
    let (sy0, sy1) = min_max(ys.iter().copied()).unwrap_or((-1.0, 1.0));
    let reach = [sx0, sx1, sy0, sy1]
        .iter()
        .fold(0.0f64, |a, v| a.max(v.abs()));
    for (_, c) in curves {
        for (x, y) in c {
            if x.abs() <= 2.0 * reach && y.abs() <= 2.0 * reach {
                xs.push(*x);
                ys.push(*y);
            }
        }
    }
    xs.push(0.0);
    ys.push(0.0);
    (
        min_max(xs).unwrap_or((-1.0, 1.0)),
        min_max(ys).unwrap_or((-1.0, 1.0)),
        reach,
    )
}

/// Draw the curves of equal linear distance, only the pieces inside the
/// axes' ranges `(bx, by)`.
fn draw_curves<'a, DB: DrawingBackend + 'a>(
    chart: &mut ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>,
    curves: &[(f64, Vec<(f64, f64)>)],
    s: AxisScale,
    (bx, by): (RangeInclusive<f64>, RangeInclusive<f64>),
) -> Drawn
where
    DB::ErrorType: 'static,
{
    for (_, c) in curves {
        let pts: Vec<(f64, f64)> = c.iter().map(|(x, y)| (s.apply(*x), s.apply(*y))).collect();
        // Draw only the pieces inside the axes.
        for piece in pts.split(|p| !(bx.contains(&p.0) && by.contains(&p.1))) {
            if piece.len() >= 2 {
                chart.draw_series(DashedLineSeries::new(
                    piece.to_vec(),
                    7,
                    5,
                    BLACK.mix(0.8).stroke_width(2),
                ))?;
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_curve_of_equal_distance_maps_to_a_circle() {
        let m = [[2.0, 0.5], [-0.3, 1.0]];
        let c = equal_distance(m, 3.0, 64).unwrap();
        for (x, y) in c {
            let e = [m[0][0] * x + m[0][1] * y, m[1][0] * x + m[1][1] * y];
            assert!((e[0].hypot(e[1]) - 3.0).abs() < 1e-12);
        }
        assert!(equal_distance([[1.0, 2.0], [2.0, 4.0]], 1.0, 8).is_none());
    }
}
