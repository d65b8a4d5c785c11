//! The 3-D GEM view: the tangent plane at q* over two horizontal components
//! and solved for the vertical one, with the shots of a level, in a fixed
//! camera.

use super::colour::{right_colour_bar, ColourScale, ScaleKind, BAR_WIDTH};
use super::gem_view::{Axis, GemView};
use super::plot::*;
use super::symbols::symbol;
use super::util::{min_max, pad, tick, AxisScale};
use super::Camera;
use plotters::coord::Shift;
use plotters::prelude::*;

/// Grid lines of the plane mesh per direction.
const MESH_LINES: usize = 11;

/// One shot (or trial) in the GEM view: its deviations from q* along the
/// view's axes (SI, in [`GemView::axes`] order; unused axes 0) and the
/// value its colour shows: the goal error y_final − y_T in m of a shot, the
/// trial index of a trial (`None`: the shot or trial failed).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct ViewShot {
    /// Deviations from q*, SI.
    pub d: [f64; 3],
    /// Goal error, m, or trial index; `None` for a failed shot or trial.
    pub goal: Option<f64>,
}

/// The marks of `shots` in a GEM view, each at `at(shot)` in the chart's
/// coordinates: ok shots as translucent filled circles of `radius` pixels,
/// coloured by goal error with `colours` (orange without), and failed shots
/// as purple crosses. Drawn in that order, the crosses stay visible.
pub(crate) fn shot_marks<'a, C: 'a>(
    shots: &'a [ViewShot],
    colours: Option<&'a ColourScale>,
    radius: i32,
    at: impl Fn(&ViewShot) -> C + Copy + 'a,
) -> (
    impl Iterator<Item = Circle<C, i32>> + 'a,
    impl Iterator<Item = Cross<C, i32>> + 'a,
) {
    let ok = shots.iter().filter_map(move |p| {
        let g = p.goal?;
        let c = colours.map_or(C_ORANGE, |s| s.colour(g));
        Some(Circle::new(at(p), radius, c.mix(0.55).filled()))
    });
    let failed = shots
        .iter()
        .filter(|p| p.goal.is_none())
        .map(move |p| Cross::new(at(p), 4, C_PURPLE.stroke_width(2)));
    (ok, failed)
}

fn lin(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|k| lo + (hi - lo) * k as f64 / (n - 1) as f64)
        .collect()
}

/// The legend entries shared by the 2-D and 3-D views (the points are
/// trials when `colours` shows trial indices, else shots).
pub(crate) fn view_legend(
    view: &GemView,
    shots: &[ViewShot],
    colours: Option<&ColourScale>,
) -> Vec<(Swatch, Rgb, String)> {
    let trials = colours.is_some_and(|c| c.kind == ScaleKind::Trial);
    let ok = shots.iter().filter(|s| s.goal.is_some()).count();
    let failed = shots.len() - ok;
    let mut legend = Vec::new();
    if view.tangent_ok() {
        legend.push(match view {
            GemView::Line(_) => (
                Swatch::Line(3),
                C_BLUE,
                "GEM tangent line, ∇f·Δq = 0".to_string(),
            ),
            _ => (
                Swatch::Fill,
                C_SKY,
                "GEM tangent plane, ∇f·Δq = 0".to_string(),
            ),
        });
    }
    if ok > 0 {
        legend.push((
            Swatch::Dot(3),
            C_GREY,
            if trials {
                format!("ok trials ({ok}), coloured by trial index")
            } else {
                format!("ok shots ({ok}), coloured by goal error")
            },
        ));
    }
    if failed > 0 {
        let what = if trials { "trials" } else { "shots" };
        legend.push((Swatch::Cross, C_PURPLE, format!("failed {what} ({failed})")));
    }
    let q = view
        .axes()
        .iter()
        .map(|a| format!("{} = {}", symbol(a.c), tick(a.q0)))
        .collect::<Vec<_>>()
        .join(", ");
    legend.push((Swatch::Dot(5), C_RED, format!("q*: {q}")));
    legend
}

/// The label of a deviation axis.
pub(crate) fn axis_label(s: &AxisScale, a: &Axis) -> String {
    s.label(&format!("Δ{}", symbol(a.c)), a.c.unit())
}

/// The scales of the x, y and z axes of a 3-D view, and the axes'
/// half-widths in scaled units (x, (y0, y1), z).
type PlaneAxes = (AxisScale, AxisScale, AxisScale, (f64, (f64, f64), f64));

/// The axes of the 3-D view of `view` holding `shots` (the points of
/// every panel that shares these axes): wide enough for them, the
/// plane's corners and the view's own half-widths.
fn plane_axes(
    view: &GemView,
    shots: &[ViewShot],
    ax_x: &Axis,
    ax_z: &Axis,
    ax_y: &Axis,
) -> PlaneAxes {
    let hx = shots.iter().map(|p| p.d[0].abs()).fold(ax_x.half, f64::max);
    let hz = shots.iter().map(|p| p.d[1].abs()).fold(ax_z.half, f64::max);
    let corners = [(-hx, -hz), (-hx, hz), (hx, -hz), (hx, hz)];
    let plane_ys: Vec<f64> = if view.tangent_ok() {
        corners.iter().map(|(x, z)| view.plane(*x, *z)).collect()
    } else {
        Vec::new()
    };
    let (y0, y1) = min_max(
        plane_ys
            .iter()
            .copied()
            .chain(shots.iter().map(|p| p.d[2]))
            .chain([0.0, -ax_y.half, ax_y.half]),
    )
    .unwrap_or((-1.0, 1.0));
    let (y0, y1) = pad(y0, y1, 0.05, hx.max(hz).max(1e-12));
    let sx = AxisScale::for_range(-hx, hx);
    let sy = AxisScale::for_range(y0, y1);
    let sz = AxisScale::for_range(-hz, hz);
    let (ax, ay, az) = (sx.apply(hx), (sy.apply(y0), sy.apply(y1)), sz.apply(hz));
    (sx, sy, sz, (ax, ay, az))
}

/// Space between a view's legend and the title of its vertical axis, px.
const LEGEND_GAP: u32 = 30;

/// Draw the plane mesh and the shots of a [`GemView::Plane`] in `camera`,
/// on axes that hold `extent` (the shots of every panel drawn alike, so
/// that panels side by side share one scale); with `colours`, ok shots
/// are coloured by goal error and the colour bar is drawn at the right.
pub(crate) fn plane_3d<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    view: &GemView,
    title: &str,
    (shots, extent): (&[ViewShot], &[ViewShot]),
    colours: Option<&ColourScale>,
    camera: Camera,
) -> Drawn
where
    DB::ErrorType: 'static,
{
    let GemView::Plane { axes, .. } = view else {
        return message_panel(area, title, &["not a 3-D view".to_string()]);
    };
    let [ax_x, ax_z, ax_y] = axes;
    if !view.tangent_ok() && shots.is_empty() {
        return message_panel(
            area,
            title,
            &[format!(
                "∂f/∂{} = {} at q*: the plane cannot be solved for {}",
                symbol(ax_y.c),
                tick(ax_y.g),
                symbol(ax_y.c)
            )],
        );
    }
    let (sx, sy, sz, (ax, ay, az)) = plane_axes(view, extent, ax_x, ax_z, ax_y);

    let legend = view_legend(view, shots, colours);
    let legend_h = legend.len() as i32 * LEGEND_ROW + 8;
    let area = &area.titled(title, (FONT, CAPTION))?;
    let right = if colours.is_some() {
        BAR_WIDTH as u32 + 40
    } else {
        150
    };
    let mut chart = ChartBuilder::on(area)
        .margin(12)
        .margin_top(12 + LEGEND_GAP + legend_h as u32)
        .margin_right(right)
        .build_cartesian_3d(-ax..ax, ay.0..ay.1, -az..az)?;
    chart.with_projection(|mut p| {
        p.pitch = camera.pitch;
        p.yaw = camera.yaw;
        p.scale = camera.scale;
        p.into_matrix()
    });
    chart
        .configure_axes()
        .label_style((FONT, TICKS - 1))
        .light_grid_style(BLACK.mix(0.06))
        .bold_grid_style(BLACK.mix(0.12))
        .max_light_lines(2)
        .x_labels(5)
        .y_labels(5)
        .z_labels(5)
        .x_formatter(&|v| tick(*v))
        .y_formatter(&|v| tick(*v))
        .z_formatter(&|v| tick(*v))
        .draw()?;

    let axis_style = (FONT, AXIS_DESC).into_font().color(&BLACK);
    // With this camera the x ticks run along the front-left base edge
    // z = +az and the z ticks along the front-right edge x = +ax.
    let labels = [
        (
            axis_label(&sx, ax_x),
            (-0.5 * ax, ay.0 - 0.1 * (ay.1 - ay.0), 1.5 * az),
        ),
        (
            axis_label(&sy, ax_y),
            (-ax, ay.1 + 0.06 * (ay.1 - ay.0), -az),
        ),
        (axis_label(&sz, ax_z), (1.3 * ax, ay.0, -0.1 * az)),
    ];
    chart.draw_series(
        labels
            .into_iter()
            .map(|(t, p)| Text::new(t, p, axis_style.clone())),
    )?;

    if view.tangent_ok() {
        let fy = |x: f64, z: f64| sy.apply(view.plane(x * sx.factor(), z * sz.factor()));
        let xs = lin(-ax, ax, MESH_LINES);
        let zs = lin(-az, az, MESH_LINES);
        chart.draw_series(
            SurfaceSeries::xoz(xs.iter().copied(), zs.iter().copied(), fy)
                .style(C_SKY.mix(0.25).filled()),
        )?;
        for x in &xs {
            chart.draw_series(LineSeries::new(
                zs.iter().map(|z| (*x, fy(*x, *z), *z)),
                C_BLUE.mix(0.55).stroke_width(1),
            ))?;
        }
        for z in &zs {
            chart.draw_series(LineSeries::new(
                xs.iter().map(|x| (*x, fy(*x, *z), *z)),
                C_BLUE.mix(0.55).stroke_width(1),
            ))?;
        }
    }
    let to_axes = |p: &ViewShot| (sx.apply(p.d[0]), sy.apply(p.d[2]), sz.apply(p.d[1]));
    let (ok, failed) = shot_marks(shots, colours, 2, to_axes);
    chart.draw_series(ok)?;
    chart.draw_series(failed)?;
    chart.draw_series(std::iter::once(Circle::new(
        (0.0, 0.0, 0.0),
        6,
        C_RED.filled(),
    )))?;
    legend_box(area, (14, 6), &legend)?;
    right_colour_bar(area, colours, legend_h)
}
