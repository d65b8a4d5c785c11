//! Figures 4 and 5: the GEM view at q* (a 3-D tangent plane, a 2-D tangent
//! line, or a note that there is none), and the shots of one level in that
//! view beside their y_final.

use super::colour::ColourScale;
use super::fig_line::line_2d;
use super::fig_plane::{plane_3d, ViewShot};
use super::gem_view::GemView;
use super::plot::*;
use super::util::{clipped_range, fmt_g, min_max, pad, tick, AxisScale};
use super::{Camera, CAMERA};
use plotters::coord::Shift;
use plotters::prelude::*;

/// Grey footer `lines` at the bottom left of `root`.
pub(crate) fn footer<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, lines: &[String]) -> Drawn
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

/// The footer lines under a view: its equation and, for 3-D, the camera.
pub(crate) fn footer_lines(view: &GemView) -> Vec<String> {
    match view {
        GemView::None(_) => Vec::new(),
        GemView::Line(_) => vec![
            view.short_equation(),
            "axes are deviations from q*".to_string(),
        ],
        GemView::Plane { .. } => vec![view.short_equation(), camera_line(CAMERA)],
    }
}

/// Draw `view` with `shots` on `area` (a 3-D or 2-D view, or the reason
/// there is none), on axes that hold `extent` (`shots` for a figure of
/// one view; every panel's shots for panels that share one scale).
pub(crate) fn view_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    view: &GemView,
    title: &str,
    points: (&[ViewShot], &[ViewShot]),
    colours: Option<&ColourScale>,
) -> Drawn
where
    DB::ErrorType: 'static,
{
    match view {
        GemView::None(why) => message_panel(area, title, std::slice::from_ref(why)),
        GemView::Line(_) => line_2d(area, view, title, points, colours),
        GemView::Plane { .. } => plane_3d(area, view, title, points, colours, CAMERA),
    }
}

/// Figure 4: the GEM view at q* alone.
pub(crate) struct GemFigure {
    /// What is drawn.
    pub view: GemView,
    /// E.g. `level 5 (noise ×0.0003162)`.
    pub level_label: String,
}

impl GemFigure {
    /// The figure's title.
    pub fn title(&self) -> String {
        match &self.view {
            GemView::None(_) => "No GEM tangent plane: the GEM is the point q*".to_string(),
            GemView::Line(_) => format!(
                "GEM tangent line at q* in {}, ±3σ of {}",
                self.view.components(),
                self.level_label
            ),
            GemView::Plane { .. } => format!(
                "GEM tangent plane at q* in {}, ±3σ of {}",
                self.view.components(),
                self.level_label
            ),
        }
    }
}

impl Figure for GemFigure {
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
        // The title keeps clear of the image's top edge.
        let body = root.margin(TITLE_MARGIN, 48, 0, 0);
        view_panel(&body, &self.view, &self.title(), (&[], &[]), None)?;
        footer(root, &footer_lines(&self.view))
    }
}

/// Figure 5: one level's shots in the GEM view, and their y_final.
pub(crate) struct ShotsFigure {
    /// The view of Figure 4.
    pub view: GemView,
    /// E.g. `level 5 (noise ×0.0003162)`.
    pub level_label: String,
    /// The shots drawn in the view.
    pub shots: Vec<ViewShot>,
    /// The goal-error colours of the ok shots.
    pub colours: Option<ColourScale>,
    /// (shot index, y_final − f(q*) in m, goal error in m) of ok shots.
    pub strip: Vec<(f64, f64, f64)>,
    /// f(q*), m.
    pub y_star: f64,
    /// Linear-prediction std and predicted mean shift, m, if known.
    pub linear: Option<(f64, f64)>,
    /// How many shot rows the level has on disk.
    pub present: usize,
}

impl ShotsFigure {
    /// The figure's title.
    pub fn title(&self) -> String {
        match &self.view {
            GemView::None(_) => format!("Shots of {} at the target", self.level_label),
            _ => format!(
                "Shots of {} in the GEM view {} and at the target",
                self.level_label,
                self.view.components()
            ),
        }
    }

    /// The legend of [`Self::strip_panel`]: the ok shots (coloured by goal
    /// error or not), those beyond the axis, the linear band, the mean and
    /// f(q*).
    fn strip_legend(
        &self,
        coloured: bool,
        beyond: usize,
        banded: bool,
        mean: f64,
    ) -> Vec<(Swatch, Rgb, String)> {
        let mut legend = vec![if coloured {
            (
                Swatch::Dot(3),
                C_GREY,
                format!("ok shots ({}), coloured by goal error", self.strip.len()),
            )
        } else {
            (
                Swatch::Dot(3),
                C_ORANGE,
                format!("ok shots ({})", self.strip.len()),
            )
        }];
        if beyond > 0 {
            legend.push((
                Swatch::Triangle,
                C_RED,
                format!("{beyond} shot(s) beyond the axis, drawn at its edge"),
            ));
        }
        if banded {
            legend.push((
                Swatch::Dashed(1),
                C_GREY,
                "linear prediction mean ± 2σ_lin".to_string(),
            ));
        }
        legend.push((
            Swatch::Line(3),
            C_BLUE,
            format!(
                "mean = f(q*) {} {} m",
                if mean < 0.0 { "−" } else { "+" },
                tick(mean.abs())
            ),
        ));
        legend.push((
            Swatch::Dashed(2),
            C_RED,
            format!("f(q*) = {} m", fmt_g(self.y_star, 7)),
        ));
        legend
    }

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
        // A few far jumps (the thesis model's pieces of f) would squeeze
        // the rest into a line: clip the axis to the bulk, and draw the
        // shots beyond at its edge.
        let mut values: Vec<f64> = self.strip.iter().map(|p| p.1).collect();
        let full = min_max(values.iter().copied()).unwrap_or((0.0, 0.0));
        let (lo, hi) = clipped_range(&mut values, full).unwrap_or(full);
        let beyond = self
            .strip
            .iter()
            .filter(|p| !(lo..=hi).contains(&p.1))
            .count();
        let ys = [lo, hi, 0.0, mean]
            .into_iter()
            .chain(band.map_or(Vec::new(), |(a, b)| vec![a, b]));
        let (y0, y1) = min_max(ys).unwrap_or((-1.0, 1.0));
        let (y0, y1) = pad(y0, y1, 0.08, (self.y_star.abs() * 1e-9).max(1e-12));
        let (x0, x1) = min_max(self.strip.iter().map(|p| p.0)).unwrap_or((0.0, 1.0));
        let (x0, x1) = pad(x0, x1, 0.03, 1.0);
        let sy = AxisScale::for_range(y0, y1);

        // The colours follow the colour bar of the view; without a view
        // there is no bar, so no colours.
        let colours = self
            .colours
            .as_ref()
            .filter(|_| !matches!(self.view, GemView::None(_)));
        let legend = self.strip_legend(colours.is_some(), beyond, band.is_some(), mean);
        let legend_h = legend.len() as i32 * LEGEND_ROW + 8;
        let area = area.titled(title, (FONT, CAPTION))?;
        let mut chart = ChartBuilder::on(&area)
            .margin(12)
            .margin_top(legend_h as u32 + 16)
            .margin_right(24)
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
            // Shot indices are whole numbers: no exponent form, ever.
            .x_label_formatter(&|v| format!("{}", v.round() as i64))
            .y_label_formatter(&|v| tick(*v))
            .draw()?;
        chart.draw_series(
            self.strip
                .iter()
                .filter(|p| (lo..=hi).contains(&p.1))
                .map(|p| {
                    let c = colours.map_or(C_ORANGE, |s| s.colour(p.2));
                    Circle::new((p.0, sy.apply(p.1)), 2, c.mix(0.55).filled())
                }),
        )?;
        chart.draw_series(
            self.strip
                .iter()
                .filter(|p| !(lo..=hi).contains(&p.1))
                .map(|p| {
                    let edge = if p.1 > hi { y1 } else { y0 };
                    TriangleMarker::new((p.0, sy.apply(edge)), 6, C_RED.filled())
                }),
        )?;
        if let Some((a, b)) = band {
            for v in [a, b] {
                chart.draw_series(DashedLineSeries::new(
                    vec![(x0, sy.apply(v)), (x1, sy.apply(v))],
                    4,
                    4,
                    C_GREY.stroke_width(1),
                ))?;
            }
        }
        // The mean first, wide and solid; f(q*) dashed on top of it, so
        // both stay visible when they coincide.
        chart.draw_series(LineSeries::new(
            vec![(x0, sy.apply(mean)), (x1, sy.apply(mean))],
            C_BLUE.stroke_width(3),
        ))?;
        chart.draw_series(DashedLineSeries::new(
            vec![(x0, 0.0), (x1, 0.0)],
            8,
            6,
            C_RED.stroke_width(2),
        ))?;
        legend_box(&area, (80, 4), &legend)?;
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
        let root2 = root
            .margin(TITLE_MARGIN, 0, 0, 0)
            .titled(&self.title(), (FONT, CAPTION + 2))?;
        let (left, right) = root2.split_horizontally(760);
        let left_body = left.margin(0, 48, 0, 0);
        let panel_title = match &self.view {
            GemView::None(_) => "no GEM view".to_string(),
            GemView::Line(_) => {
                format!("shots in {} with the tangent line", self.view.components())
            }
            GemView::Plane { .. } => {
                format!("shots in {} over the tangent plane", self.view.components())
            }
        };
        if self.shots.is_empty() && !matches!(self.view, GemView::None(_)) {
            message_panel(
                &left_body,
                &panel_title,
                &["this level has no shots on disk".to_string()],
            )?;
        } else {
            view_panel(
                &left_body,
                &self.view,
                &panel_title,
                (&self.shots, &self.shots),
                self.colours.as_ref(),
            )?;
        }
        footer(&left, &footer_lines(&self.view))?;
        self.strip_panel(&right)
    }
}
