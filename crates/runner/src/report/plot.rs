//! Rendering one figure to both PNG (bitmap, bundled font) and SVG, and the
//! small drawing helpers the figures share.

use super::backend::Backend;
use super::error::ReportError;
use crate::store::confined::write_atomic;
use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::{FontStyle, RGBColor};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// Font family name the figures use; the bundled DejaVu Sans is registered
/// under it for the bitmap backend (SVG text names it for the viewer).
pub(crate) const FONT: &str = "sans-serif";

/// DejaVu Sans (Bitstream Vera license, see `assets/fonts/LICENSE-DejaVu.txt`).
static DEJAVU_SANS: &[u8] = include_bytes!("../../../../assets/fonts/DejaVuSans.ttf");

/// Register the bundled font once; later calls return the first outcome.
pub(crate) fn ensure_font() -> Result<(), ReportError> {
    static DONE: OnceLock<bool> = OnceLock::new();
    let ok = *DONE.get_or_init(|| {
        plotters::style::register_font(FONT, FontStyle::Normal, DEJAVU_SANS).is_ok()
    });
    if ok {
        Ok(())
    } else {
        Err(ReportError::Font)
    }
}

/// Result of drawing onto one backend.
pub(crate) type Drawn = Result<(), Box<dyn std::error::Error>>;

/// A figure that can draw itself onto any backend.
pub(crate) trait Figure {
    /// Basename of the PNG and SVG files.
    fn name(&self) -> &'static str;
    /// Size in pixels.
    fn size(&self) -> (u32, u32);
    /// Draw the whole figure onto `root`.
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Drawn
    where
        DB::ErrorType: 'static;
}

/// A figure written to disk.
pub(crate) struct Rendered {
    pub png: PathBuf,
    pub svg_path: PathBuf,
    pub svg: String,
    pub size: (u32, u32),
}

fn plot_err(name: &str, e: impl std::fmt::Display) -> ReportError {
    ReportError::Plot {
        figure: name.to_string(),
        message: e.to_string(),
    }
}

/// An 8-bit RGB image as PNG bytes (the `png` crate: plotters' own encoder
/// would pull in the whole `image` crate with its JPEG decoder).
fn encode_png(rgb: &[u8], (w, h): (u32, u32)) -> Result<Vec<u8>, png::EncodingError> {
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, w, h);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut writer = enc.write_header()?;
        writer.write_image_data(rgb)?;
    }
    Ok(out)
}

/// Height of the banner above a figure of partial data, px.
pub(crate) const BANNER: u32 = 30;

/// Draw `fig` on `root`, below a red `banner` line if one is given.
fn draw_with<F: Figure, DB: DrawingBackend>(
    fig: &F,
    root: &DrawingArea<DB, Shift>,
    banner: Option<&str>,
) -> Drawn
where
    DB::ErrorType: 'static,
{
    let Some(text) = banner else {
        return fig.draw(root);
    };
    let (top, body) = root.split_vertically(BANNER);
    top.fill(&RGBColor(255, 236, 230))?;
    let (w, h) = top.dim_in_pixel();
    let style = TextStyle::from((FONT, CAPTION).into_font())
        .color(&C_RED)
        .pos(plotters::style::text_anchor::Pos::new(
            plotters::style::text_anchor::HPos::Center,
            plotters::style::text_anchor::VPos::Center,
        ));
    top.draw(&Text::new(
        text.to_string(),
        (w as i32 / 2, h as i32 / 2),
        style,
    ))?;
    fig.draw(&body)
}

fn write_file(out: &Path, path: &Path, bytes: &[u8]) -> Result<(), ReportError> {
    write_atomic(out, path, bytes).map_err(|source| ReportError::Write {
        path: path.to_path_buf(),
        source,
    })
}

/// Draw `fig` as `dir/<name>.png` and `dir/<name>.svg` (each written
/// atomically, `dir` inside the results folder `out`), under `banner` if
/// one is given. Both go through
/// [`Backend`], so the figure's drawing code is instantiated once.
pub(crate) fn render<F: Figure>(
    fig: &F,
    out: &Path,
    dir: &Path,
    banner: Option<&str>,
) -> Result<Rendered, ReportError> {
    let name = fig.name();
    let (w, h) = fig.size();
    let size = (w, h + if banner.is_some() { BANNER } else { 0 });
    let png = dir.join(format!("{name}.png"));
    let mut rgb = vec![0u8; size.0 as usize * size.1 as usize * 3];
    {
        let root = Backend::Bitmap(BitMapBackend::with_buffer(&mut rgb, size)).into_drawing_area();
        draw_with(fig, &root, banner).map_err(|e| plot_err(name, e))?;
        root.present().map_err(|e| plot_err(name, e))?;
    }
    let bytes = encode_png(&rgb, size).map_err(|e| plot_err(name, e))?;
    write_file(out, &png, &bytes)?;
    let mut svg = String::new();
    {
        let root = Backend::Svg(SVGBackend::with_string(&mut svg, size)).into_drawing_area();
        draw_with(fig, &root, banner).map_err(|e| plot_err(name, e))?;
        root.present().map_err(|e| plot_err(name, e))?;
    }
    let svg_path = dir.join(format!("{name}.svg"));
    write_file(out, &svg_path, svg.as_bytes())?;
    Ok(Rendered {
        png,
        svg_path,
        svg,
        size,
    })
}

/// Series colours (colour-blind-friendly Okabe-Ito palette).
pub(crate) const C_BLUE: RGBColor = RGBColor(0, 114, 178);
pub(crate) const C_ORANGE: RGBColor = RGBColor(230, 159, 0);
pub(crate) const C_GREEN: RGBColor = RGBColor(0, 158, 115);
pub(crate) const C_RED: RGBColor = RGBColor(213, 94, 0);
pub(crate) const C_PURPLE: RGBColor = RGBColor(204, 121, 167);
pub(crate) const C_SKY: RGBColor = RGBColor(86, 180, 233);
pub(crate) const C_GREY: RGBColor = RGBColor(110, 110, 110);
/// The arm's links in Figure 3.
pub(crate) const C_ARM: RGBColor = RGBColor(90, 70, 50);

/// Black, for the series that matters most.
pub(crate) const BLACK_RGB: RGBColor = RGBColor(0, 0, 0);

/// A series colour.
pub(crate) type Rgb = RGBColor;

/// Nine distinct colours for plots with many series (Paul Tol's "muted"
/// scheme, colour-blind safe), used together with markers.
pub(crate) const MANY: [RGBColor; 9] = [
    RGBColor(204, 102, 119),
    RGBColor(51, 34, 136),
    RGBColor(221, 204, 119),
    RGBColor(17, 119, 51),
    RGBColor(136, 204, 238),
    RGBColor(136, 34, 85),
    RGBColor(68, 170, 153),
    RGBColor(153, 153, 51),
    RGBColor(170, 68, 153),
];

/// Space above a figure's title, px (it must not touch the image's edge).
pub(crate) const TITLE_MARGIN: u32 = 10;

/// Caption font size, px.
pub(crate) const CAPTION: u32 = 20;
/// Axis description font size, px.
pub(crate) const AXIS_DESC: u32 = 16;
/// Tick label font size, px.
pub(crate) const TICKS: u32 = 14;
/// Legend font size, px.
pub(crate) const LEGEND: u32 = 14;

/// A panel that only says why there is nothing to plot.
pub(crate) fn message_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    title: &str,
    lines: &[String],
) -> Drawn
where
    DB::ErrorType: 'static,
{
    let (w, h) = area.dim_in_pixel();
    area.draw(&Rectangle::new(
        [(1, 1), (w as i32 - 2, h as i32 - 2)],
        C_GREY.mix(0.6).stroke_width(1),
    ))?;
    let title_style = TextStyle::from((FONT, CAPTION).into_font())
        .color(&BLACK)
        .pos(plotters::style::text_anchor::Pos::new(
            plotters::style::text_anchor::HPos::Center,
            plotters::style::text_anchor::VPos::Top,
        ));
    area.draw(&Text::new(
        title.to_string(),
        (w as i32 / 2, 12),
        title_style,
    ))?;
    let style = TextStyle::from((FONT, AXIS_DESC).into_font())
        .color(&C_GREY)
        .pos(plotters::style::text_anchor::Pos::new(
            plotters::style::text_anchor::HPos::Center,
            plotters::style::text_anchor::VPos::Center,
        ));
    let n = lines.len() as i32;
    for (i, l) in lines.iter().enumerate() {
        let y = h as i32 / 2 + (i as i32 - n / 2) * (AXIS_DESC as i32 + 8);
        area.draw(&Text::new(l.clone(), (w as i32 / 2, y), style.clone()))?;
    }
    Ok(())
}

/// A short horizontal legend swatch for line series.
pub(crate) fn line_swatch(
    color: RGBColor,
    width: u32,
) -> impl Fn((i32, i32)) -> PathElement<(i32, i32)> {
    move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(width))
}

/// A dashed legend swatch.
pub(crate) fn dashed_swatch(
    color: RGBColor,
    width: u32,
) -> impl Fn((i32, i32)) -> DashedPathElement<std::vec::IntoIter<(i32, i32)>, i32> {
    move |(x, y)| DashedPathElement::new(vec![(x, y), (x + 20, y)], 5, 3, color.stroke_width(width))
}

/// Extend (lo, hi) x (lo, hi) so that one data unit has the same length on
/// both axes of a `pw` x `ph` pixel plotting area.
pub(crate) fn equal_aspect(
    (x0, x1): (f64, f64),
    (y0, y1): (f64, f64),
    pw: f64,
    ph: f64,
) -> ((f64, f64), (f64, f64)) {
    let (wx, wy) = (x1 - x0, y1 - y0);
    let per_px = (wx / pw).max(wy / ph);
    let (nx, ny) = (per_px * pw, per_px * ph);
    let (cx, cy) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
    (
        (cx - nx / 2.0, cx + nx / 2.0),
        (cy - ny / 2.0, cy + ny / 2.0),
    )
}

/// The marker of a hand-drawn legend entry.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Swatch {
    /// A filled rectangle.
    Fill,
    /// A filled dot of this radius.
    Dot(i32),
    /// A cross.
    Cross,
    /// A filled triangle.
    Triangle,
    /// A solid line of this width.
    Line(u32),
    /// A dashed line of this width.
    Dashed(u32),
}

/// The marker of a measured series.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Marker {
    /// A filled circle.
    Circle,
    /// A filled triangle.
    Triangle,
    /// A filled square.
    Square,
    /// A cross.
    Cross,
    /// A filled diamond.
    Diamond,
}

impl Marker {
    /// The markers in cycle order.
    pub const ALL: [Marker; 5] = [
        Marker::Circle,
        Marker::Triangle,
        Marker::Square,
        Marker::Cross,
        Marker::Diamond,
    ];
}

/// A [`Marker`] at one point (chart or pixel coordinates), drawn the same
/// in a series and in its legend entry.
pub(crate) struct MarkerElement<C> {
    at: C,
    marker: Marker,
    color: RGBColor,
    /// Half-size in pixels (4 for a circle's radius; the other shapes
    /// are scaled to look as large).
    size: i32,
}

impl<C> MarkerElement<C> {
    /// `marker` in `color` at `at`, of the sweep plots' size.
    pub(crate) fn new(at: C, marker: Marker, color: RGBColor) -> Self {
        MarkerElement {
            at,
            marker,
            color,
            size: 4,
        }
    }

    /// The same with half-size `size` px.
    pub(crate) fn sized(mut self, size: i32) -> Self {
        self.size = size;
        self
    }
}

impl<'a, C> plotters::element::PointCollection<'a, C> for &'a MarkerElement<C> {
    type Point = &'a C;
    type IntoIter = std::iter::Once<&'a C>;
    fn point_iter(self) -> Self::IntoIter {
        std::iter::once(&self.at)
    }
}

impl<C, DB: DrawingBackend> plotters::element::Drawable<DB> for MarkerElement<C> {
    fn draw<I: Iterator<Item = plotters_backend::BackendCoord>>(
        &self,
        mut points: I,
        backend: &mut DB,
        _: (u32, u32),
    ) -> Result<(), plotters_backend::DrawingErrorKind<DB::ErrorType>> {
        let Some((x, y)) = points.next() else {
            return Ok(());
        };
        let (s, fill) = (self.size, self.color.filled());
        let t = (f64::from(s) * 1.5).round() as i32;
        match self.marker {
            Marker::Circle => backend.draw_circle((x, y), s as u32, &fill, true),
            Marker::Square => backend.draw_rect((x - s, y - s), (x + s, y + s), &fill, true),
            // The triangle of plotters' TriangleMarker (size 1.5 s).
            Marker::Triangle => backend.fill_polygon(
                [-90.0f64, -210.0, -330.0].map(|deg| {
                    let r = deg.to_radians();
                    (
                        (r.cos() * f64::from(t) + f64::from(x)).ceil() as i32,
                        (r.sin() * f64::from(t) + f64::from(y)).ceil() as i32,
                    )
                }),
                &fill,
            ),
            Marker::Diamond => backend.fill_polygon(
                [(x, y - t), (x + s + 1, y), (x, y + t), (x - s - 1, y)],
                &fill,
            ),
            Marker::Cross => {
                let (q, style) = (s + 1, self.color.stroke_width(2));
                backend.draw_line((x - q, y - q), (x + q, y + q), &style)?;
                backend.draw_line((x - q, y + q), (x + q, y - q), &style)
            }
        }
    }
}

/// Height of one row of [`legend_box`], px.
pub(crate) const LEGEND_ROW: i32 = LEGEND as i32 + 8;

/// A legend drawn directly on `area` with its top-left corner at (x, y),
/// for charts (3-D views) whose own legend would cover the axes.
pub(crate) fn legend_box<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    (x, y): (i32, i32),
    entries: &[(Swatch, RGBColor, String)],
) -> Drawn
where
    DB::ErrorType: 'static,
{
    if entries.is_empty() {
        return Ok(());
    }
    let style = TextStyle::from((FONT, LEGEND).into_font()).color(&BLACK);
    let text_w = entries
        .iter()
        .map(|(_, _, t)| area.estimate_text_size(t, &style).map(|s| s.0 as i32))
        .collect::<Result<Vec<_>, _>>()?
        .into_iter()
        .max()
        .unwrap_or(0);
    let h = entries.len() as i32 * LEGEND_ROW + 8;
    area.draw(&Rectangle::new(
        [(x, y), (x + text_w + 48, y + h)],
        WHITE.mix(0.9).filled(),
    ))?;
    area.draw(&Rectangle::new(
        [(x, y), (x + text_w + 48, y + h)],
        BLACK.mix(0.5).stroke_width(1),
    ))?;
    for (i, (kind, color, text)) in entries.iter().enumerate() {
        let cy = y + 4 + i as i32 * LEGEND_ROW + LEGEND_ROW / 2;
        let cx = x + 18;
        match kind {
            Swatch::Fill => area.draw(&Rectangle::new(
                [(cx - 10, cy - 5), (cx + 10, cy + 5)],
                color.mix(0.5).filled(),
            ))?,
            Swatch::Dot(r) => area.draw(&Circle::new((cx, cy), *r, color.filled()))?,
            Swatch::Cross => area.draw(&Cross::new((cx, cy), 4, color.stroke_width(2)))?,
            Swatch::Triangle => area.draw(&TriangleMarker::new((cx, cy), 6, color.filled()))?,
            Swatch::Line(w) => area.draw(&PathElement::new(
                vec![(cx - 12, cy), (cx + 12, cy)],
                color.stroke_width(*w),
            ))?,
            Swatch::Dashed(w) => area.draw(&DashedPathElement::new(
                vec![(cx - 12, cy), (cx + 12, cy)],
                5,
                3,
                color.stroke_width(*w),
            ))?,
        }
        area.draw(&Text::new(
            text.clone(),
            (x + 36, cy - LEGEND as i32 / 2 - 1),
            style.clone(),
        ))?;
    }
    Ok(())
}

/// Draw a chart's series legend at `pos` in the report's common style.
pub(crate) fn draw_legend<'a, DB, CT>(
    chart: &mut ChartContext<'a, DB, CT>,
    pos: SeriesLabelPosition,
) -> Drawn
where
    DB: DrawingBackend + 'a,
    DB::ErrorType: 'static,
    CT: plotters::coord::CoordTranslate,
{
    chart
        .configure_series_labels()
        .position(pos)
        .label_font((FONT, LEGEND))
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK.mix(0.5))
        .draw()?;
    Ok(())
}
