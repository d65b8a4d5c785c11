//! The 2-D GEM view of a two-component subset: the tangent line
//! g_x Δx + g_y Δy = 0 through q* and the shots of a level, in SI
//! deviations from q* (as the 3-D view's axes).

use super::colour::{right_colour_bar, ColourScale, BAR_WIDTH};
use super::fig_plane::{axis_label, shot_marks, view_legend, ViewShot};
use super::gem_view::GemView;
use super::plot::*;
use super::util::{pad, tick, AxisScale};
use plotters::coord::Shift;
use plotters::prelude::*;

/// The part of the line through the origin along (ux, uy) inside the box
/// [−hx, hx] × [−hy, hy]: its two end points, or `None` for a zero
/// direction.
pub(crate) fn clip_line(ux: f64, uy: f64, hx: f64, hy: f64) -> Option<[(f64, f64); 2]> {
    let t = [(ux, hx), (uy, hy)]
        .iter()
        .filter(|(u, _)| *u != 0.0)
        .map(|(u, h)| h / u.abs())
        .fold(f64::INFINITY, f64::min);
    (t.is_finite() && t > 0.0).then(|| [(-t * ux, -t * uy), (t * ux, t * uy)])
}

/// Draw a [`GemView::Line`] with `shots` on axes that hold `extent` (the
/// shots of every panel drawn alike); with `colours`, ok shots are
/// coloured by goal error and the colour bar is drawn at the right.
pub(crate) fn line_2d<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    view: &GemView,
    title: &str,
    (shots, extent): (&[ViewShot], &[ViewShot]),
    colours: Option<&ColourScale>,
) -> Drawn
where
    DB::ErrorType: 'static,
{
    let GemView::Line([ax_x, ax_y]) = view else {
        return message_panel(area, title, &["not a 2-D view".to_string()]);
    };
    let hx = extent
        .iter()
        .map(|p| p.d[0].abs())
        .fold(ax_x.half, f64::max);
    let hy = extent
        .iter()
        .map(|p| p.d[1].abs())
        .fold(ax_y.half, f64::max);
    let (x0, x1) = pad(-hx, hx, 0.06, 1e-12);
    let (y0, y1) = pad(-hy, hy, 0.06, 1e-12);
    let sx = AxisScale::for_range(x0, x1);
    let sy = AxisScale::for_range(y0, y1);
    let legend = view_legend(view, shots, colours);
    let legend_h = legend.len() as i32 * LEGEND_ROW + 8;
    let area = &area.titled(title, (FONT, CAPTION))?;
    let right = if colours.is_some() {
        BAR_WIDTH as u32 + 30
    } else {
        20
    };
    let mut chart = ChartBuilder::on(area)
        .margin(12)
        .margin_top(16 + legend_h as u32)
        .margin_right(right)
        .x_label_area_size(48)
        .y_label_area_size(70)
        .build_cartesian_2d(sx.apply(x0)..sx.apply(x1), sy.apply(y0)..sy.apply(y1))?;
    chart
        .configure_mesh()
        .light_line_style(BLACK.mix(0.035))
        .bold_line_style(BLACK.mix(0.14))
        .x_desc(axis_label(&sx, ax_x))
        .y_desc(axis_label(&sy, ax_y))
        .axis_desc_style((FONT, AXIS_DESC))
        .label_style((FONT, TICKS))
        .x_label_formatter(&|v| tick(*v))
        .y_label_formatter(&|v| tick(*v))
        .draw()?;
    if view.tangent_ok() {
        // Along the line, in axis units: direction (−g_y, g_x) in SI.
        let (ux, uy) = (-ax_y.g * sx.factor().recip(), ax_x.g * sy.factor().recip());
        if let Some([a, b]) = clip_line(ux, uy, sx.apply(x1), sy.apply(y1)) {
            chart.draw_series(LineSeries::new(vec![a, b], C_BLUE.stroke_width(3)))?;
        }
    }
    let at = |p: &ViewShot| (sx.apply(p.d[0]), sy.apply(p.d[1]));
    let (ok, failed) = shot_marks(shots, colours, 3, at);
    chart.draw_series(ok)?;
    chart.draw_series(failed)?;
    chart.draw_series(std::iter::once(Circle::new((0.0, 0.0), 6, C_RED.filled())))?;
    legend_box(area, (14, 6), &legend)?;
    right_colour_bar(area, colours, legend_h)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_line_is_clipped_to_the_box() {
        let [a, b] = clip_line(1.0, 2.0, 4.0, 1.0).unwrap();
        assert_eq!((a, b), ((-0.5, -1.0), (0.5, 1.0)));
        let [a, b] = clip_line(0.0, -3.0, 4.0, 2.0).unwrap();
        assert_eq!((a, b), ((0.0, 2.0), (0.0, -2.0)));
        assert!(clip_line(0.0, 0.0, 1.0, 1.0).is_none());
    }
}
