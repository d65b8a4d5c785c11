//! Figures 2 and 3: the arm's deterministic motion at q*, re-simulated from
//! the manifest's model (the only thing the report computes anew).

use super::plot::*;
use super::util::{min_max, pad, tick};
use airgem_core::goal::{shoot, ShotConfig};
use airgem_core::model::ModelKind;
use airgem_core::task::TaskVector;
use airgem_core::trajectory::{trajectory, Sample};
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;

/// Figure 2's time span, s.
pub(crate) const FIG2_T_END: f64 = 3.0;
/// Figure 2's sampling interval, s.
pub(crate) const FIG2_DT: f64 = 1e-3;
/// Figure 3's path length, in multiples of the strike time.
pub(crate) const FIG3_STRIKE_FACTOR: f64 = 1.5;
/// Figure 3's sampling interval, s.
pub(crate) const FIG3_DT: f64 = 5e-4;

/// Figure 2: th1(t), th2(t) from Table 1's initial state.
pub(crate) struct AnglesFigure {
    pub model: ModelKind,
    pub samples: Result<Vec<Sample>, String>,
    /// Rest angles thO0 and thO0 + thA0, rad.
    pub rest: (f64, f64),
}

/// Figure 3: the mallet's path before and after the -beta rotation.
pub(crate) struct PathFigure {
    pub model: ModelKind,
    pub r_p: f64,
    /// Strike time and beta, or why the shot failed.
    pub strike: Result<(f64, f64), String>,
    pub t_end: f64,
    pub unrotated: Result<Vec<Sample>, String>,
    pub rotated: Result<Vec<Sample>, String>,
    /// The arm at the strike, unrotated and rotated: shoulder O, elbow A
    /// and mallet B, m (None without a strike).
    pub links: [Option<[[f64; 2]; 3]>; 2],
}

/// Samples per strike time used to find the arm at the strike.
const STRIKE_STEPS: f64 = 1000.0;

/// O, A and B at the end of the motion up to the strike time `t`.
fn arm_at(q: &TaskVector, cfg: &ShotConfig, t: f64, rotate: bool) -> Option<[[f64; 2]; 3]> {
    let s = trajectory(q, cfg, t, t / STRIKE_STEPS, rotate).ok()?;
    let last = s.last()?;
    let l = cfg.problem.arm.length;
    let (s1, c1) = last.state[0].sin_cos();
    Some([[0.0, 0.0], [l * s1, l * c1], last.mallet])
}

/// Simulate what Figures 2 and 3 need, with the run's integrator
/// tolerances (validated with the manifest).
pub(crate) fn prepare(
    model: ModelKind,
    q: &TaskVector,
    (rtol, atol): (f64, f64),
) -> (AnglesFigure, PathFigure) {
    let mut cfg = ShotConfig::for_model(model);
    cfg.solver.ode.rtol = rtol;
    cfg.solver.ode.atol = atol;
    let samples = trajectory(q, &cfg, FIG2_T_END, FIG2_DT, false).map_err(|e| e.to_string());
    let fig2 = AnglesFigure {
        model,
        samples,
        rest: (q.theta_o0(), q.theta_o0() + q.theta_a0()),
    };
    let strike = shoot(q, &cfg)
        .map(|s| (s.strike_time, s.beta))
        .map_err(|e| e.to_string());
    let t_end = match &strike {
        Ok((t, _)) if t.is_finite() && *t > 0.0 => FIG3_STRIKE_FACTOR * t,
        _ => FIG2_T_END,
    };
    let unrotated = trajectory(q, &cfg, t_end, FIG3_DT, false).map_err(|e| e.to_string());
    let rotated = match &strike {
        Ok(_) => trajectory(q, &cfg, t_end, FIG3_DT, true).map_err(|e| e.to_string()),
        Err(e) => Err(format!("no strike to rotate to: {e}")),
    };
    let links = match &strike {
        Ok((t, _)) if t.is_finite() && *t > 0.0 => {
            [arm_at(q, &cfg, *t, false), arm_at(q, &cfg, *t, true)]
        }
        _ => [None, None],
    };
    let fig3 = PathFigure {
        model,
        r_p: q.y_p0(),
        strike,
        t_end,
        unrotated,
        rotated,
        links,
    };
    (fig2, fig3)
}

impl Figure for AnglesFigure {
    fn name(&self) -> &'static str {
        "fig2_angles"
    }
    fn size(&self) -> (u32, u32) {
        (900, 600)
    }
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Drawn
    where
        DB::ErrorType: 'static,
    {
        root.fill(&WHITE)?;
        let title = format!(
            "Joint angles from Table 1's initial state over {} s ({} model)",
            tick(FIG2_T_END),
            self.model
        );
        let samples = match &self.samples {
            Ok(s) if !s.is_empty() => s,
            Ok(_) => return message_panel(root, &title, &["no samples".to_string()]),
            Err(e) => {
                return message_panel(
                    root,
                    &title,
                    &[
                        "the trajectory could not be computed:".to_string(),
                        e.clone(),
                    ],
                )
            }
        };
        let (ylo, yhi) = min_max(
            samples
                .iter()
                .flat_map(|s| [s.state[0], s.state[2]])
                .chain([self.rest.0, self.rest.1]),
        )
        .unwrap_or((-1.0, 1.0));
        let (ylo, yhi) = pad(ylo, yhi, 0.06, 0.1);
        let t_end = samples.last().map_or(FIG2_T_END, |s| s.t).max(1e-9);
        let mut chart = ChartBuilder::on(root)
            .caption(title, (FONT, CAPTION))
            .margin(15)
            .x_label_area_size(50)
            .y_label_area_size(70)
            .build_cartesian_2d(0f64..t_end, ylo..yhi)?;
        chart
            .configure_mesh()
            .light_line_style(BLACK.mix(0.035))
            .bold_line_style(BLACK.mix(0.14))
            .x_desc("time t [s]")
            .y_desc("absolute link angle [rad], clockwise from +y")
            .axis_desc_style((FONT, AXIS_DESC))
            .label_style((FONT, TICKS))
            .x_label_formatter(&|v| tick(*v))
            .y_label_formatter(&|v| tick(*v))
            .draw()?;
        let specs = [
            (0usize, C_BLUE, "θ₁(t), upper arm"),
            (2usize, C_RED, "θ₂(t), forearm"),
        ];
        for (k, color, label) in specs {
            chart
                .draw_series(LineSeries::new(
                    samples.iter().map(|s| (s.t, s.state[k])),
                    color.stroke_width(2),
                ))?
                .label(label)
                .legend(line_swatch(color, 2));
        }
        let rests = [
            (
                self.rest.0,
                C_BLUE,
                format!("rest θ_O0 = {} rad", tick(self.rest.0)),
            ),
            (
                self.rest.1,
                C_RED,
                format!("rest θ_O0 + θ_A0 = {} rad", tick(self.rest.1)),
            ),
        ];
        for (v, color, label) in rests {
            chart
                .draw_series(DashedLineSeries::new(
                    vec![(0.0, v), (t_end, v)],
                    10,
                    6,
                    color.mix(0.8).stroke_width(2),
                ))?
                .label(label)
                .legend(dashed_swatch(color, 2));
        }
        draw_legend(&mut chart, SeriesLabelPosition::MiddleRight)?;
        Ok(())
    }
}

impl PathFigure {
    /// The legend of one panel.
    fn legend(&self, rotated: bool, links: bool) -> Vec<(Swatch, Rgb, String)> {
        let r = self.r_p;
        let mut l = Vec::new();
        if rotated {
            l.push((
                Swatch::Line(1),
                C_GREY,
                "line of impact (y-axis)".to_string(),
            ));
        }
        l.push((
            Swatch::Dashed(2),
            C_GREY,
            format!("|r_B| = r_P = y_P0 = {} m", tick(r)),
        ));
        l.push((
            Swatch::Line(2),
            C_BLUE,
            format!("mallet path B(t), 0 to {} s", tick(self.t_end)),
        ));
        if links {
            l.push((
                Swatch::Line(4),
                C_ARM,
                "the arm at the strike: O–A upper arm, A–B forearm".to_string(),
            ));
        }
        l.push((
            Swatch::Dot(5),
            BLACK_RGB,
            format!("puck at (0, y_P0) = (0, {}) m", tick(r)),
        ));
        if let Ok((t, _)) = &self.strike {
            l.push((
                Swatch::Cross,
                C_RED,
                format!("strike point (t = {} s)", tick(*t)),
            ));
        }
        l
    }

    fn panel<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>, rotated: bool) -> Drawn
    where
        DB::ErrorType: 'static,
    {
        let beta = self.strike.as_ref().ok().map(|s| s.1);
        let title = match (rotated, beta) {
            (false, Some(b)) => format!("before rotation (strike at β = {:.2}°)", b.to_degrees()),
            (false, None) => "before rotation".to_string(),
            (true, Some(b)) => format!("after the −β rotation (β = {:.2}°)", b.to_degrees()),
            (true, None) => "after the −β rotation".to_string(),
        };
        let samples = match if rotated {
            &self.rotated
        } else {
            &self.unrotated
        } {
            Ok(s) if !s.is_empty() => s,
            Ok(_) => return message_panel(area, &title, &["no samples".to_string()]),
            Err(e) => {
                return message_panel(area, &title, &["not available:".to_string(), e.clone()])
            }
        };
        let links = self.links[usize::from(rotated)];
        let r = self.r_p;
        let strike_pt = beta.map(|b| {
            if rotated {
                (0.0, r)
            } else {
                (r * b.sin(), r * b.cos())
            }
        });
        // Fit the axes to what is drawn: the path, the circle, the arm.
        let arm_pts = links.map_or(Vec::new(), |l| l.to_vec());
        let xs = samples
            .iter()
            .map(|s| s.mallet[0])
            .chain(arm_pts.iter().map(|p| p[0]))
            .chain([-r, r, 0.0]);
        let ys = samples
            .iter()
            .map(|s| s.mallet[1])
            .chain(arm_pts.iter().map(|p| p[1]))
            .chain([-r, r, 0.0]);
        let (x0, x1) = min_max(xs).unwrap_or((-1.0, 1.0));
        let (y0, y1) = min_max(ys).unwrap_or((-1.0, 1.0));
        // The legend goes below the chart, never over the data.
        let legend = self.legend(rotated, links.is_some());
        // Both panels reserve the rows of the longer legend, so their
        // charts line up.
        let rows = self.legend(true, links.is_some()).len() as i32;
        let (chart_area, legend_area) = split_legend(area, rows);
        let (mut chart, (_, _, y0, y1)) = table_chart(
            area,
            &chart_area,
            &title,
            rows,
            (pad(x0, x1, 0.05, 0.1), pad(y0, y1, 0.05, 0.1)),
            ("x_B [m]", "y_B [m]"),
        )?;
        if rotated {
            chart.draw_series(LineSeries::new(
                vec![(0.0, y0), (0.0, y1)],
                C_GREY.mix(0.5).stroke_width(1),
            ))?;
        }
        let circle: Vec<(f64, f64)> = (0..=360)
            .map(|k| {
                let a = (k as f64).to_radians();
                (r * a.sin(), r * a.cos())
            })
            .collect();
        chart.draw_series(DashedLineSeries::new(circle, 6, 4, C_GREY.stroke_width(2)))?;
        if let Some(l) = links {
            let pts: Vec<(f64, f64)> = l.iter().map(|p| (p[0], p[1])).collect();
            draw_links(
                &mut chart,
                &pts,
                5,
                true,
                |_| true,
                |c, p| {
                    c.draw_series(LineSeries::new(p.to_vec(), C_ARM.stroke_width(4)))?;
                    Ok(())
                },
            )?;
        }
        chart.draw_series(LineSeries::new(
            samples.iter().map(|s| (s.mallet[0], s.mallet[1])),
            C_BLUE.stroke_width(2),
        ))?;
        draw_shoulder(&mut chart)?;
        chart.draw_series(std::iter::once(Circle::new((0.0, r), 7, BLACK.filled())))?;
        if let Some(p) = strike_pt {
            chart.draw_series(std::iter::once(Cross::new(p, 9, C_RED.stroke_width(3))))?;
        }
        legend_box(&legend_area, LEGEND_AT, &legend)?;
        Ok(())
    }
}

impl Figure for PathFigure {
    fn name(&self) -> &'static str {
        "fig3_mallet_path"
    }
    fn size(&self) -> (u32, u32) {
        (1200, 720)
    }
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Drawn
    where
        DB::ErrorType: 'static,
    {
        root.fill(&WHITE)?;
        let root = root.titled(
            &format!(
                "Mallet path at q* and the puck circle ({} model)",
                self.model
            ),
            (FONT, CAPTION + 2),
        )?;
        let (w, _) = root.dim_in_pixel();
        let (left, right) = root.split_horizontally(w / 2);
        self.panel(&left, false)?;
        self.panel(&right, true)?;
        Ok(())
    }
}

/// A table view's chart: x and y in m on one scale, in
/// [`split_legend`]'s upper part.
pub(crate) type TableChart<'a, DB> =
    ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// The box a table view's chart shows: x0, x1, y0, y1, m.
pub(crate) type TableBox = (f64, f64, f64, f64);

/// A table view's margin, x-label and y-label area sizes, px.
const TABLE_MARGIN: u32 = 12;
const TABLE_XL: u32 = 45;
const TABLE_YL: u32 = 60;

/// Where a table view's legend starts in its legend area.
pub(crate) const LEGEND_AT: (i32, i32) = ((TABLE_YL + TABLE_MARGIN) as i32, 4);

/// `area` split into a chart above and a legend of `rows` rows below it,
/// so the legend never covers the data.
pub(crate) fn split_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    rows: i32,
) -> (DrawingArea<DB, Shift>, DrawingArea<DB, Shift>) {
    let (_, h) = area.dim_in_pixel();
    area.split_vertically(h as i32 - (rows * LEGEND_ROW + 8) - 12)
}

/// The chart of a table seen from above on `chart_area` (the upper part
/// of `area` by [`split_legend`] with a legend of `rows` rows): the
/// padded ranges `(x, y)` widened to one scale on both axes, labelled
/// `desc`; with the box it shows.
pub(crate) fn table_chart<'a, DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    chart_area: &'a DrawingArea<DB, Shift>,
    title: &str,
    rows: i32,
    (x, y): ((f64, f64), (f64, f64)),
    desc: (&str, &str),
) -> Result<(TableChart<'a, DB>, TableBox), Box<dyn std::error::Error>>
where
    DB::ErrorType: 'static,
{
    let legend_h = rows * LEGEND_ROW + 8;
    let (w, h) = area.dim_in_pixel();
    let (margin, xl, yl, cap) = (TABLE_MARGIN, TABLE_XL, TABLE_YL, CAPTION + 18);
    let ch = h.saturating_sub(legend_h as u32 + 12);
    let pw = (w.saturating_sub(yl + 2 * margin)).max(50) as f64;
    let ph = (ch.saturating_sub(xl + 2 * margin + cap)).max(50) as f64;
    let ((x0, x1), (y0, y1)) = equal_aspect(x, y, pw, ph);
    let mut chart = ChartBuilder::on(chart_area)
        .caption(title, (FONT, CAPTION - 2))
        .margin(margin)
        .x_label_area_size(xl)
        .y_label_area_size(yl)
        .build_cartesian_2d(x0..x1, y0..y1)?;
    chart
        .configure_mesh()
        .light_line_style(BLACK.mix(0.035))
        .bold_line_style(BLACK.mix(0.14))
        .x_desc(desc.0)
        .y_desc(desc.1)
        .axis_desc_style((FONT, AXIS_DESC))
        .label_style((FONT, TICKS))
        .x_label_formatter(&|v| tick(*v))
        .y_label_formatter(&|v| tick(*v))
        .draw()?;
    Ok((chart, (x0, x1, y0, y1)))
}

/// The arm O–A–B: its links (drawn by `link`), the joints A and B as dots
/// of radius `joint` where `shown`, and the elbow's label `A` if `label`.
pub(crate) fn draw_links<'a, DB: DrawingBackend + 'a>(
    chart: &mut TableChart<'a, DB>,
    pts: &[(f64, f64)],
    joint: i32,
    label: bool,
    shown: impl Fn(&(f64, f64)) -> bool,
    link: impl FnOnce(&mut TableChart<'a, DB>, &[(f64, f64)]) -> Drawn,
) -> Drawn
where
    DB::ErrorType: 'static,
{
    link(chart, pts)?;
    chart.draw_series(
        pts.iter()
            .skip(1)
            .filter(|p| shown(p))
            .map(|p| Circle::new(*p, joint, C_ARM.filled())),
    )?;
    if label {
        chart.draw_series(std::iter::once(
            EmptyElement::at(pts[1])
                + Text::new("A", (8, -16), (FONT, LEGEND).into_font().color(&C_ARM)),
        ))?;
    }
    Ok(())
}

/// The shoulder O at the origin: a black dot and its label.
pub(crate) fn draw_shoulder<'a, DB: DrawingBackend + 'a>(chart: &mut TableChart<'a, DB>) -> Drawn
where
    DB::ErrorType: 'static,
{
    chart.draw_series(std::iter::once(Circle::new((0.0, 0.0), 4, BLACK.filled())))?;
    chart.draw_series(std::iter::once(
        EmptyElement::at((0.0, 0.0))
            + Text::new("O", (6, 2), (FONT, LEGEND).into_font().color(&BLACK)),
    ))?;
    Ok(())
}
