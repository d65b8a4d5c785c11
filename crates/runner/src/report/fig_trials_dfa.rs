//! `trials_dfa`: the DFA1 fluctuation functions F(n) against the window
//! size n on log-log axes, δ_P and t1 side by side, one curve per
//! controller with the linear theory's expected F(n) dashed.

use super::plot::*;
use super::util::{log_tick, log_ticks, min_max};
use plotters::coord::Shift;
use plotters::prelude::*;

/// One controller's curve.
#[derive(Clone, Debug)]
pub(crate) struct DfaCurve {
    /// Legend text (name and fitted α).
    pub label: String,
    /// Its colour.
    pub colour: Rgb,
    /// (n, F(n)) measured.
    pub measured: Vec<(f64, f64)>,
    /// (n, F(n)) the linear theory expects.
    pub expected: Vec<(f64, f64)>,
}

/// One panel: a coordinate's curves.
#[derive(Clone, Debug)]
pub(crate) struct DfaPanel {
    /// Panel title.
    pub title: String,
    /// The curves, in controller order.
    pub curves: Vec<DfaCurve>,
    /// Shown instead of the chart when no curve has a point.
    pub empty: String,
}

/// The figure.
pub(crate) struct DfaFigure {
    /// The figure's title.
    pub title: String,
    /// The δ_P and the t1 panel.
    pub panels: [DfaPanel; 2],
}

/// Points that a log-log axis can show.
fn positive(p: &[(f64, f64)]) -> Vec<(f64, f64)> {
    p.iter()
        .copied()
        .filter(|(x, y)| *x > 0.0 && *y > 0.0 && x.is_finite() && y.is_finite())
        .collect()
}

fn panel<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, p: &DfaPanel) -> Drawn
where
    DB::ErrorType: 'static,
{
    let pts: Vec<(f64, f64)> = p
        .curves
        .iter()
        .flat_map(|c| {
            positive(&c.measured)
                .into_iter()
                .chain(positive(&c.expected))
        })
        .collect();
    let (Some((xa, xb)), Some((ya, yb))) = (
        min_max(pts.iter().map(|p| p.0)),
        min_max(pts.iter().map(|p| p.1)),
    ) else {
        return message_panel(area, &p.title, std::slice::from_ref(&p.empty));
    };
    let (x0, x1) = (xa / 1.15, xb * 1.15);
    let (y0, y1) = if yb > ya {
        let f = (yb / ya).powf(0.06);
        // Room above the curves for the legend.
        (
            ya / f,
            yb * f * (yb / ya).powf(0.45 + 0.05 * p.curves.len() as f64),
        )
    } else {
        (ya / 2.0, ya * 8.0)
    };
    let mut chart = ChartBuilder::on(area)
        .caption(p.title.clone(), (FONT, CAPTION - 2))
        .margin(12)
        .margin_right(20)
        .x_label_area_size(46)
        .y_label_area_size(80)
        .build_cartesian_2d(
            (x0..x1).log_scale().with_key_points(log_ticks(x0, x1)),
            (y0..y1).log_scale().with_key_points(log_ticks(y0, y1)),
        )?;
    chart
        .configure_mesh()
        .light_line_style(BLACK.mix(0.035))
        .bold_line_style(BLACK.mix(0.14))
        .x_desc("window size n [trials]")
        .y_desc("F(n) (scaled units)")
        .axis_desc_style((FONT, AXIS_DESC))
        .label_style((FONT, TICKS))
        .x_label_formatter(&|v| log_tick(*v, (x0, x1)))
        .y_label_formatter(&|v| log_tick(*v, (y0, y1)))
        .draw()?;
    // Earlier controllers wider, so identical curves stay visible.
    let n = p.curves.len() as u32;
    for (i, c) in p.curves.iter().enumerate() {
        let (colour, w) = (c.colour, (n - i as u32 + 1).min(6));
        let exp = positive(&c.expected);
        if exp.len() >= 2 {
            chart.draw_series(DashedLineSeries::new(exp, 7, 5, colour.stroke_width(2)))?;
        }
        let m = positive(&c.measured);
        if m.is_empty() {
            continue;
        }
        chart
            .draw_series(LineSeries::new(m.clone(), colour.stroke_width(w)))?
            .label(c.label.clone())
            .legend(move |(x, y)| {
                EmptyElement::at((x + 10, y))
                    + PathElement::new(vec![(-10, 0), (10, 0)], colour.stroke_width(w))
                    + Circle::new((0, 0), 3, colour.filled())
            });
        chart.draw_series(m.iter().map(|q| Circle::new(*q, 3, colour.filled())))?;
    }
    chart
        .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())?
        .label("dashed: linear expectation of F(n)")
        .legend(dashed_swatch(C_GREY, 2));
    draw_legend(&mut chart, SeriesLabelPosition::UpperLeft)
}

impl Figure for DfaFigure {
    fn name(&self) -> &'static str {
        "trials_dfa"
    }
    fn size(&self) -> (u32, u32) {
        (1300, 640)
    }
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Drawn
    where
        DB::ErrorType: 'static,
    {
        root.fill(&WHITE)?;
        let root = root.titled(&self.title, (FONT, CAPTION + 2))?;
        let (left, right) = root.split_horizontally(650);
        panel(&left, &self.panels[0])?;
        panel(&right, &self.panels[1])
    }
}
