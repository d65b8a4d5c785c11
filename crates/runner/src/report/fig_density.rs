//! Figure 6: the density of each perturbed component, of y_final and of
//! the shots' normal component u·n, as fixed-bin histograms.

use super::data::Sample;
use super::plot::*;
use super::util::{normal_pdf, pad, tick, AxisScale};
use plotters::coord::Shift;
use plotters::prelude::*;

/// One density panel of Figure 6.
pub(crate) struct DensityPanel {
    /// The panel's caption.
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

/// Figure 6: densities of the perturbed components, of y_final and of the
/// normal component.
pub(crate) struct DensityFigure {
    /// E.g. `level 5 (noise ×0.0003162)`.
    pub level_label: String,
    /// The panels, in grid order (row by row).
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

/// The x range and the top of the y axis of `p`: the histogram (or the
/// values), 0 and ±3.5 σ of the normal overlay, with room above the peak.
fn extent(p: &DensityPanel) -> (f64, f64, f64) {
    let hist = &p.values.hist;
    let (v0, v1) = p.values.range.unwrap_or((0.0, 0.0));
    // A clipped histogram spans less than the full range.
    let (a, b) = hist
        .as_ref()
        .and_then(|h| Some((*h.edges.first()?, *h.edges.last()?)))
        .unwrap_or((v0, v1));
    let (mut x0, mut x1) = (a.min(0.0), b.max(0.0));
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
    (x0, x1, ymax)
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
    let v0 = p.values.range.map_or(0.0, |r| r.0);
    let (x0, x1, ymax) = extent(p);
    let sx = AxisScale::for_range(x0, x1);
    let sy = AxisScale::for_range(0.0, ymax);
    let mut chart = ChartBuilder::on(area)
        .caption(&p.title, (FONT, CAPTION - 3))
        .margin(10)
        // Room for the last x tick label, which is centred on the edge.
        .margin_right(28)
        .x_label_area_size(42)
        .y_label_area_size(62)
        .build_cartesian_2d(sx.apply(x0)..sx.apply(x1), 0.0..sy.apply(ymax))?;
    let unit_inv = if p.axis.1.is_empty() {
        String::new()
    } else if p.axis.1.contains(' ') {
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
                .label(match p.values.beyond {
                    0 => format!("empirical pdf ({n} values)"),
                    k => format!("empirical pdf ({n} values, {k} beyond the axis)"),
                })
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
                "Empirical densities of the perturbed components, of y_final and of u·n, {}",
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
