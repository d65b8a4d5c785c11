//! Figures 4-6: the GEM tangent plane in (kappa_o, kappa_a, y_p0), the shots
//! of one level over it, and the per-component and goal densities.

use super::data::Sample;
use super::plot::*;
use super::util::{min_max, normal_pdf, pad, tick, AxisScale};
use super::{Camera, CAMERA};
use airgem_core::task::{Component, N_TASK};
use plotters::coord::Shift;
use plotters::prelude::*;

/// Half-width of the plane mesh (SI units) when a component's sigma is zero.
pub(crate) const ZERO_SIGMA_HALF_WIDTH: f64 = 1e-3;
/// Mesh half-width in multiples of the level's sigma.
pub(crate) const MESH_SIGMAS: f64 = 3.0;
/// Grid lines of the plane mesh per direction.
const MESH_LINES: usize = 11;

/// The thesis's display name of a component.
pub(crate) fn symbol(c: Component) -> &'static str {
    match c {
        Component::KappaO => "κ_O",
        Component::CO => "c_O",
        Component::KappaA => "κ_A",
        Component::CA => "c_A",
        Component::ThetaO0 => "θ_O0",
        Component::ThetaA0 => "θ_A0",
        Component::YP0 => "y_P0",
    }
}

/// What the tangent-plane view needs: gradient entries and q* for
/// (kappa_o, kappa_a, y_p0), and the mesh half-widths.
#[derive(Clone, Debug)]
pub(crate) struct GemView {
    /// df/dkO, df/dkA, df/dyP0 at q*.
    pub g: [f64; 3],
    /// kO*, kA*, yP0*.
    pub q0: [f64; 3],
    /// Mesh half-widths for kO and kA, SI.
    pub half: [f64; 2],
}

impl GemView {
    /// Whether the plane can be solved for dyP0.
    pub fn plane_ok(&self) -> bool {
        self.g.iter().all(|v| v.is_finite()) && self.g[2] != 0.0
    }

    /// The corrected eq (29): dyP0 = -(g_kO dkO + g_kA dkA) / g_yP0.
    pub fn plane(&self, dko: f64, dka: f64) -> f64 {
        -(self.g[0] * dko + self.g[1] * dka) / self.g[2]
    }
}

/// Deviations (dkO, dyP0, dkA) in SI, in plotters' (x, y-up, z) order.
type Dev3 = (f64, f64, f64);

fn lin(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|k| lo + (hi - lo) * k as f64 / (n - 1) as f64)
        .collect()
}

/// Draw the plane mesh (and optional shots) in the fixed camera.
fn gem_3d<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    view: &GemView,
    title: &str,
    ok: &[Dev3],
    failed: &[Dev3],
    camera: Camera,
) -> Drawn
where
    DB::ErrorType: 'static,
{
    if !view.plane_ok() && ok.is_empty() && failed.is_empty() {
        return message_panel(
            area,
            title,
            &[format!(
                "df/dy_P0 = {} at q*: the plane cannot be solved for y_P0",
                tick(view.g[2])
            )],
        );
    }
    let pts = ok.iter().chain(failed);
    let hx = pts.clone().map(|p| p.0.abs()).fold(view.half[0], f64::max);
    let hz = pts.clone().map(|p| p.2.abs()).fold(view.half[1], f64::max);
    let corners = [(-hx, -hz), (-hx, hz), (hx, -hz), (hx, hz)];
    let plane_ys: Vec<f64> = if view.plane_ok() {
        corners.iter().map(|(x, z)| view.plane(*x, *z)).collect()
    } else {
        Vec::new()
    };
    let (y0, y1) = min_max(
        plane_ys
            .iter()
            .copied()
            .chain(pts.map(|p| p.1))
            .chain([0.0]),
    )
    .unwrap_or((-1.0, 1.0));
    let (y0, y1) = pad(y0, y1, 0.05, hx.max(hz).max(1e-12));
    let sx = AxisScale::for_range(-hx, hx);
    let sy = AxisScale::for_range(y0, y1);
    let sz = AxisScale::for_range(-hz, hz);
    let (ax, ay, az) = (sx.apply(hx), (sy.apply(y0), sy.apply(y1)), sz.apply(hz));

    let mut legend = Vec::new();
    if view.plane_ok() {
        legend.push((
            Swatch::Fill,
            C_SKY,
            "GEM tangent plane, ∇f·Δq = 0".to_string(),
        ));
    }
    if !ok.is_empty() {
        legend.push((Swatch::Dot(3), C_ORANGE, format!("ok shots ({})", ok.len())));
    }
    if !failed.is_empty() {
        legend.push((
            Swatch::Cross,
            C_PURPLE,
            format!("failed shots ({})", failed.len()),
        ));
    }
    legend.push((
        Swatch::Dot(5),
        C_RED,
        format!(
            "q*: κ_O = {}, κ_A = {}, y_P0 = {}",
            tick(view.q0[0]),
            tick(view.q0[1]),
            tick(view.q0[2])
        ),
    ));
    let legend_h = legend.len() as i32 * LEGEND_ROW + 8;

    let area = &area.titled(title, (FONT, CAPTION))?;
    let mut chart = ChartBuilder::on(area)
        .margin(12)
        .margin_top(12 + legend_h as u32)
        .margin_right(150)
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
    // With this camera the x (Δκ_O) ticks run along the front-left base
    // edge z = +az and the z (Δκ_A) ticks along the front-right edge x = +ax.
    let labels = [
        (
            sx.label("Δκ_O", "N m/rad"),
            (-0.5 * ax, ay.0 - 0.1 * (ay.1 - ay.0), 1.5 * az),
        ),
        (
            sy.label("Δy_P0", "m"),
            (-ax, ay.1 + 0.06 * (ay.1 - ay.0), -az),
        ),
        (sz.label("Δκ_A", "N m/rad"), (1.3 * ax, ay.0, -0.1 * az)),
    ];
    chart.draw_series(
        labels
            .into_iter()
            .map(|(t, p)| Text::new(t, p, axis_style.clone())),
    )?;

    if view.plane_ok() {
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
    let to_axes = |p: &Dev3| (sx.apply(p.0), sy.apply(p.1), sz.apply(p.2));
    chart.draw_series(
        ok.iter()
            .map(|p| Circle::new(to_axes(p), 2, C_ORANGE.mix(0.8).filled())),
    )?;
    chart.draw_series(
        failed
            .iter()
            .map(|p| Cross::new(to_axes(p), 4, C_PURPLE.stroke_width(2))),
    )?;
    chart.draw_series(std::iter::once(Circle::new(
        (0.0, 0.0, 0.0),
        6,
        C_RED.filled(),
    )))?;
    legend_box(area, (14, 6), &legend)?;
    Ok(())
}

fn footer<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, lines: &[String]) -> Drawn
where
    DB::ErrorType: 'static,
{
    let (_, h) = root.dim_in_pixel();
    let style = (FONT, LEGEND).into_font().color(&C_GREY);
    let n = lines.len() as i32;
    for (i, l) in lines.iter().enumerate() {
        let y = h as i32 - 8 - (n - i as i32) * (LEGEND as i32 + 4);
        root.draw(&Text::new(l.clone(), (12, y), style.clone()))?;
    }
    Ok(())
}

fn camera_line(c: Camera) -> String {
    format!(
        "camera: pitch = {} rad, yaw = {} rad, scale = {}; axes are deviations from q*",
        c.pitch, c.yaw, c.scale
    )
}

fn plane_line(v: &GemView) -> String {
    format!(
        "plane: Δy_P0 = −(g_κO Δκ_O + g_κA Δκ_A) / g_yP0, g = ({}, {}, {})",
        super::util::fmt_g(v.g[0], 6),
        super::util::fmt_g(v.g[1], 6),
        super::util::fmt_g(v.g[2], 6)
    )
}

/// Figure 4: the tangent plane alone.
pub(crate) struct PlaneFigure {
    pub view: GemView,
    pub level_label: String,
}

impl Figure for PlaneFigure {
    fn name(&self) -> &'static str {
        "fig4_gem_plane"
    }
    fn size(&self) -> (u32, u32) {
        (900, 700)
    }
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Drawn
    where
        DB::ErrorType: 'static,
    {
        root.fill(&WHITE)?;
        let body = root.margin(0, 48, 0, 0);
        gem_3d(
            &body,
            &self.view,
            &format!(
                "GEM tangent plane at q* in (κ_O, κ_A, y_P0), ±3σ of {}",
                self.level_label
            ),
            &[],
            &[],
            CAMERA,
        )?;
        footer(root, &[plane_line(&self.view), camera_line(CAMERA)])
    }
}

/// Figure 5: one level's shots over the plane, and their y_final.
pub(crate) struct ShotsFigure {
    pub view: GemView,
    pub level_label: String,
    pub ok: Vec<Dev3>,
    pub failed: Vec<Dev3>,
    /// (shot index, y_final - f(q*)) of ok shots.
    pub strip: Vec<(f64, f64)>,
    pub y_star: f64,
    /// Linear-prediction std and predicted mean shift, m, if known.
    pub linear: Option<(f64, f64)>,
    /// How many shot rows the level has on disk.
    pub present: usize,
}

impl ShotsFigure {
    fn strip_panel<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Drawn
    where
        DB::ErrorType: 'static,
    {
        let title = "y_final of the ok shots";
        if self.strip.is_empty() {
            let why = if self.present == 0 {
                "this level has no shots on disk".to_string()
            } else {
                format!("all {} shots of this level failed", self.present)
            };
            return message_panel(area, title, &[why]);
        }
        let mean = self.strip.iter().map(|p| p.1).sum::<f64>() / self.strip.len() as f64;
        let band = self.linear.map(|(s, m)| (m - 2.0 * s, m + 2.0 * s));
        let ys = self
            .strip
            .iter()
            .map(|p| p.1)
            .chain([0.0, mean])
            .chain(band.map_or(Vec::new(), |(a, b)| vec![a, b]));
        let (y0, y1) = min_max(ys).unwrap_or((-1.0, 1.0));
        let (y0, y1) = pad(y0, y1, 0.08, (self.y_star.abs() * 1e-9).max(1e-12));
        let (x0, x1) = min_max(self.strip.iter().map(|p| p.0)).unwrap_or((0.0, 1.0));
        let (x0, x1) = pad(x0, x1, 0.03, 1.0);
        let sy = AxisScale::for_range(y0, y1);
        let mut chart = ChartBuilder::on(area)
            .caption(title, (FONT, CAPTION))
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(70)
            .build_cartesian_2d(x0..x1, sy.apply(y0)..sy.apply(y1))?;
        chart
            .configure_mesh()
            .light_line_style(BLACK.mix(0.035))
            .bold_line_style(BLACK.mix(0.14))
            .x_desc("shot index")
            .y_desc(sy.label("y_final − f(q*)", "m"))
            .axis_desc_style((FONT, AXIS_DESC))
            .label_style((FONT, TICKS))
            .x_label_formatter(&|v| tick(*v))
            .y_label_formatter(&|v| tick(*v))
            .draw()?;
        chart
            .draw_series(
                self.strip
                    .iter()
                    .map(|p| Circle::new((p.0, sy.apply(p.1)), 2, C_ORANGE.mix(0.8).filled())),
            )?
            .label(format!("ok shots ({})", self.strip.len()))
            .legend(|(x, y)| Circle::new((x + 10, y), 3, C_ORANGE.filled()));
        chart
            .draw_series(DashedLineSeries::new(
                vec![(x0, 0.0), (x1, 0.0)],
                8,
                5,
                C_RED.stroke_width(2),
            ))?
            .label(format!("f(q*) = {} m", super::util::fmt_g(self.y_star, 7)))
            .legend(dashed_swatch(C_RED, 2));
        chart
            .draw_series(LineSeries::new(
                vec![(x0, sy.apply(mean)), (x1, sy.apply(mean))],
                C_BLUE.stroke_width(2),
            ))?
            .label(format!(
                "mean = f(q*) {} {} m",
                if mean < 0.0 { "−" } else { "+" },
                tick(mean.abs())
            ))
            .legend(line_swatch(C_BLUE, 2));
        if let Some((a, b)) = band {
            for (i, v) in [a, b].into_iter().enumerate() {
                let s = chart.draw_series(DashedLineSeries::new(
                    vec![(x0, sy.apply(v)), (x1, sy.apply(v))],
                    4,
                    4,
                    C_GREY.stroke_width(1),
                ))?;
                if i == 0 {
                    s.label("linear prediction ±2σ")
                        .legend(dashed_swatch(C_GREY, 1));
                }
            }
        }
        draw_legend(&mut chart, SeriesLabelPosition::UpperRight)?;
        Ok(())
    }
}

impl Figure for ShotsFigure {
    fn name(&self) -> &'static str {
        "fig5_shots"
    }
    fn size(&self) -> (u32, u32) {
        (1300, 650)
    }
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Drawn
    where
        DB::ErrorType: 'static,
    {
        root.fill(&WHITE)?;
        let root2 = root.titled(
            &format!(
                "Shots of {} in the GEM view and at the target",
                self.level_label
            ),
            (FONT, CAPTION + 2),
        )?;
        let (left, right) = root2.split_horizontally(760);
        let left_body = left.margin(0, 48, 0, 0);
        if self.ok.is_empty() && self.failed.is_empty() {
            message_panel(
                &left_body,
                "shots in (κ_O, κ_A, y_P0)",
                &["this level has no shots on disk".to_string()],
            )?;
        } else {
            gem_3d(
                &left_body,
                &self.view,
                "shots in (κ_O, κ_A, y_P0) over the tangent plane",
                &self.ok,
                &self.failed,
                CAMERA,
            )?;
        }
        footer(&left, &[plane_line(&self.view), camera_line(CAMERA)])?;
        self.strip_panel(&right)
    }
}

/// One density panel of Figure 6.
pub(crate) struct DensityPanel {
    pub title: String,
    /// Axis name and SI unit of the deviation.
    pub axis: (String, String),
    /// Count, range and histogram of the deviations from the reference value, SI.
    pub values: Sample,
    /// Label of the dashed reference line at 0 (q*_i or f(q*)).
    pub reference: String,
    /// Normal density (mean, std) of the deviation to overlay, with its label.
    pub normal: Option<(f64, f64, String)>,
    /// Half-width of the x-axis (SI) when the values have no spread.
    pub width_hint: f64,
}

/// Figure 6: densities of the perturbed components and of y_final.
pub(crate) struct DensityFigure {
    pub level_label: String,
    pub panels: Vec<DensityPanel>,
}

impl DensityFigure {
    /// (columns, rows) of the panel grid.
    fn grid(&self) -> (usize, usize) {
        let n = self.panels.len().max(1);
        let cols = (n as f64).sqrt().ceil() as usize;
        let rows = n.div_ceil(cols);
        (cols, rows)
    }
}

fn density_panel<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, p: &DensityPanel) -> Drawn
where
    DB::ErrorType: 'static,
{
    let n = p.values.count;
    if n == 0 {
        return message_panel(area, &p.title, &["no values to show".to_string()]);
    }
    let hist = p.values.hist.clone();
    let (v0, v1) = p.values.range.unwrap_or((0.0, 0.0));
    let (mut x0, mut x1) = (v0.min(0.0), v1.max(0.0));
    if let Some((m, s, _)) = &p.normal {
        if s.is_finite() && *s > 0.0 {
            x0 = x0.min(m - 3.5 * s);
            x1 = x1.max(m + 3.5 * s);
        }
    }
    let (x0, x1) = pad(x0, x1, 0.04, p.width_hint);
    let pdf_max = hist
        .as_ref()
        .map_or(0.0, |h| h.density.iter().copied().fold(0.0, f64::max));
    let normal_max = p
        .normal
        .as_ref()
        .filter(|(_, s, _)| s.is_finite() && *s > 0.0)
        .map_or(0.0, |(m, s, _)| normal_pdf(*m, *m, *s));
    let ymax = pdf_max.max(normal_max);
    let ymax = if ymax > 0.0 && ymax.is_finite() {
        ymax * 1.4
    } else {
        1.0
    };
    let sx = AxisScale::for_range(x0, x1);
    let sy = AxisScale::for_range(0.0, ymax);
    let mut chart = ChartBuilder::on(area)
        .caption(&p.title, (FONT, CAPTION - 3))
        .margin(10)
        .x_label_area_size(42)
        .y_label_area_size(62)
        .build_cartesian_2d(sx.apply(x0)..sx.apply(x1), 0.0..sy.apply(ymax))?;
    let unit_inv = if p.axis.1.contains(' ') {
        format!("1/({})", p.axis.1)
    } else {
        format!("1/{}", p.axis.1)
    };
    chart
        .configure_mesh()
        .light_line_style(BLACK.mix(0.035))
        .bold_line_style(BLACK.mix(0.14))
        .x_desc(sx.label(&p.axis.0, &p.axis.1))
        .y_desc(sy.label("pdf", &unit_inv))
        .axis_desc_style((FONT, AXIS_DESC - 2))
        .label_style((FONT, TICKS - 1))
        .x_labels(6)
        .y_labels(5)
        .x_label_formatter(&|v| tick(*v))
        .y_label_formatter(&|v| tick(*v))
        .draw()?;
    match &hist {
        Some(h) => {
            chart
                .draw_series(h.density.iter().enumerate().map(|(k, d)| {
                    Rectangle::new(
                        [
                            (sx.apply(h.edges[k]), 0.0),
                            (sx.apply(h.edges[k + 1]), sy.apply(*d)),
                        ],
                        C_SKY.mix(0.6).filled(),
                    )
                }))?
                .label(format!("empirical pdf ({n} values)"))
                .legend(|(x, y)| {
                    Rectangle::new([(x, y - 5), (x + 20, y + 5)], C_SKY.mix(0.6).filled())
                });
        }
        None => {
            let label = if n == 1 {
                "one value: no density".to_string()
            } else {
                format!("{n} equal values: no spread")
            };
            chart
                .draw_series(LineSeries::new(
                    vec![(sx.apply(v0), 0.0), (sx.apply(v0), sy.apply(ymax * 0.9))],
                    C_SKY.stroke_width(4),
                ))?
                .label(label)
                .legend(line_swatch(C_SKY, 4));
        }
    }
    if let Some((m, s, label)) = &p.normal {
        if s.is_finite() && *s > 0.0 {
            let n = 200;
            chart
                .draw_series(LineSeries::new(
                    (0..=n).map(|k| {
                        let x = x0 + (x1 - x0) * k as f64 / n as f64;
                        (sx.apply(x), sy.apply(normal_pdf(x, *m, *s)))
                    }),
                    C_GREEN.stroke_width(2),
                ))?
                .label(label.clone())
                .legend(line_swatch(C_GREEN, 2));
        }
    }
    chart
        .draw_series(DashedLineSeries::new(
            vec![(0.0, 0.0), (0.0, sy.apply(ymax))],
            8,
            5,
            C_RED.stroke_width(2),
        ))?
        .label(p.reference.clone())
        .legend(dashed_swatch(C_RED, 2));
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .label_font((FONT, LEGEND - 2))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK.mix(0.5))
        .draw()?;
    Ok(())
}

impl Figure for DensityFigure {
    fn name(&self) -> &'static str {
        "fig6_histograms"
    }
    fn size(&self) -> (u32, u32) {
        let (cols, rows) = self.grid();
        (
            (cols as u32 * 520).max(900),
            (rows as u32 * 360).max(600) + 40,
        )
    }
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Drawn
    where
        DB::ErrorType: 'static,
    {
        root.fill(&WHITE)?;
        let root = root.titled(
            &format!(
                "Empirical densities of the perturbed components and of y_final, {}",
                self.level_label
            ),
            (FONT, CAPTION + 2),
        )?;
        if self.panels.is_empty() {
            return message_panel(&root, "no panels", &["nothing to show".to_string()]);
        }
        let (cols, rows) = self.grid();
        let areas = root.split_evenly((rows, cols));
        for (area, p) in areas.iter().zip(&self.panels) {
            density_panel(area, p)?;
        }
        Ok(())
    }
}

/// Deviation of component `c` of a task vector from q*, SI.
pub(crate) fn dev(q: &[f64; N_TASK], q_star: &[f64; N_TASK], c: Component) -> f64 {
    q[c.index()] - q_star[c.index()]
}
