//! `trials_series`: one sequence per controller against the trial index,
//! δ_P in the upper panel and the tangent coordinate t1 in the lower one.

use super::plot::*;
use super::util::{min_max, pad, tick, AxisScale};
use plotters::coord::Shift;
use plotters::prelude::*;

/// One controller's line: its name, colour and the points (trial index,
/// value) of each panel (`None`: no sequence 0 on disk).
#[derive(Clone, Debug)]
pub(crate) struct SeriesLine {
    /// Controller name.
    pub name: String,
    /// Its colour.
    pub colour: Rgb,
    /// (k, δ_P) of sequence 0.
    pub normal: Option<Vec<(f64, f64)>>,
    /// (k, t1) of sequence 0 (`None` also without a tangent coordinate).
    pub t1: Option<Vec<(f64, f64)>>,
}

/// The figure.
pub(crate) struct SeriesFigure {
    /// The figure's title.
    pub title: String,
    /// One line per controller, in manifest order.
    pub lines: Vec<SeriesLine>,
    /// Why the t1 panel is empty, when the GEM has no tangent direction.
    pub no_tangent: Option<String>,
}

fn panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    title: &str,
    y_name: &str,
    lines: &[(&SeriesLine, &Vec<(f64, f64)>)],
    legend: bool,
) -> Drawn
where
    DB::ErrorType: 'static,
{
    let all = || lines.iter().flat_map(|(_, p)| p.iter());
    let (Some((x0, x1)), Some((ya, yb))) =
        (min_max(all().map(|p| p.0)), min_max(all().map(|p| p.1)))
    else {
        return message_panel(
            area,
            title,
            &["no sequence on disk at this level".to_string()],
        );
    };
    let (ya, yb) = (ya.min(0.0), yb.max(0.0));
    let (y0, y1) = pad(ya, yb, 0.06, 1e-12);
    // Room above the data for the legend.
    let y1 = y1 + 0.12 * lines.len() as f64 * (y1 - y0);
    let sy = AxisScale::for_range(y0, y1);
    let (x0, x1) = (x0.min(0.0), x1.max(1.0));
    let mut chart = ChartBuilder::on(area)
        .caption(title, (FONT, CAPTION - 2))
        .margin(12)
        .margin_right(24)
        .x_label_area_size(46)
        .y_label_area_size(80)
        .build_cartesian_2d(x0..x1, sy.apply(y0)..sy.apply(y1))?;
    chart
        .configure_mesh()
        .light_line_style(BLACK.mix(0.035))
        .bold_line_style(BLACK.mix(0.14))
        .x_desc("trial index k")
        .y_desc(sy.label(y_name, ""))
        .axis_desc_style((FONT, AXIS_DESC))
        .label_style((FONT, TICKS))
        .x_label_formatter(&|v| format!("{}", v.round() as i64))
        .y_label_formatter(&|v| tick(*v))
        .draw()?;
    chart.draw_series(LineSeries::new(
        vec![(x0, 0.0), (x1, 0.0)],
        BLACK.mix(0.4).stroke_width(1),
    ))?;
    // Earlier controllers wider (3 px at most, so 1000 trials stay a
    // line), so identical series stay visible.
    let n = lines.len() as u32;
    for (i, (l, pts)) in lines.iter().enumerate() {
        let (c, w) = (l.colour, (n - i as u32).clamp(1, 3));
        chart
            .draw_series(LineSeries::new(
                pts.iter().map(|p| (p.0, sy.apply(p.1))),
                c.stroke_width(w),
            ))?
            .label(l.name.clone())
            .legend(line_swatch(c, w));
    }
    if legend {
        draw_legend(&mut chart, SeriesLabelPosition::UpperRight)?;
    }
    Ok(())
}

impl Figure for SeriesFigure {
    fn name(&self) -> &'static str {
        "trials_series"
    }
    fn size(&self) -> (u32, u32) {
        (1200, 860)
    }
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Drawn
    where
        DB::ErrorType: 'static,
    {
        root.fill(&WHITE)?;
        let root = root.titled(&self.title, (FONT, CAPTION + 2))?;
        let (top, bottom) = root.split_vertically(415);
        let normal: Vec<_> = self
            .lines
            .iter()
            .filter_map(|l| l.normal.as_ref().map(|p| (l, p)))
            .collect();
        panel(
            &top,
            "δ_P: the deviation normal to the GEM (the goal error / |g_s|)",
            "δ_P (scaled)",
            &normal,
            true,
        )?;
        let t_title = "t1: the first tangent coordinate (along the GEM)";
        if let Some(why) = &self.no_tangent {
            return message_panel(&bottom, t_title, std::slice::from_ref(why));
        }
        let t1: Vec<_> = self
            .lines
            .iter()
            .filter_map(|l| l.t1.as_ref().map(|p| (l, p)))
            .collect();
        panel(&bottom, t_title, "t1 (scaled)", &t1, true)
    }
}
