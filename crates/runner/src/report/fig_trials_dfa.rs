//! `trials_dfa`: the DFA1 fluctuation functions F(n) against the window
//! size n on log-log axes, each normal coordinate (δ_P; n1 … nm) and t1
//! side by side, one curve per
//! controller (its own colour and marker, thin solid line) with the
//! linear theory's expected F(n) dashed over it; curves that coincide
//! (controllers with the same γ_P see the same noise) take turns with
//! their markers and dashes, so each stays visible.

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
    /// One panel per coordinate: each normal coordinate, then t1.
    pub panels: Vec<DfaPanel>,
}

/// Points that a log-log axis can show.
fn positive(p: &[(f64, f64)]) -> Vec<(f64, f64)> {
    p.iter()
        .copied()
        .filter(|(x, y)| *x > 0.0 && *y > 0.0 && x.is_finite() && y.is_finite())
        .collect()
}

/// Curves closer than this (relative difference of F at every window)
/// look like one line on the chart.
const COINCIDE: f64 = 0.02;

/// Each curve's place in its group of coinciding curves: (index in the
/// group, group size). Curves coincide when they have the same windows
/// and F differs by less than [`COINCIDE`] at each; groups are closed
/// under that relation.
pub(crate) fn coinciding(curves: &[Vec<(f64, f64)>]) -> Vec<(usize, usize)> {
    let close = |a: &[(f64, f64)], b: &[(f64, f64)]| {
        !a.is_empty()
            && a.len() == b.len()
            && a.iter().zip(b).all(|(p, q)| {
                p.0 == q.0 && (p.1 - q.1).abs() <= COINCIDE * p.1.abs().max(q.1.abs())
            })
    };
    let n = curves.len();
    let mut group: Vec<usize> = (0..n).collect();
    for i in 0..n {
        for j in 0..i {
            if close(&curves[i], &curves[j]) {
                let (gi, gj) = (group[i], group[j]);
                for g in group.iter_mut() {
                    if *g == gi {
                        *g = gj;
                    }
                }
            }
        }
    }
    (0..n)
        .map(|i| {
            let members: Vec<usize> = (0..n).filter(|&j| group[j] == group[i]).collect();
            (
                members.iter().position(|&j| j == i).unwrap_or(0),
                members.len(),
            )
        })
        .collect()
}

/// The dashes of a polyline `px` (pixels): the runs of length `on` of a
/// pattern of `period`, shifted by `phase` along the line, so that the
/// dashes of coinciding lines can take turns.
pub(crate) fn dashes(px: &[(f64, f64)], on: f64, period: f64, phase: f64) -> Vec<Vec<(i32, i32)>> {
    let mut runs = Vec::new();
    let mut cur: Vec<(f64, f64)> = Vec::new();
    let mut d = phase;
    for w in px.windows(2) {
        let (a, b) = (w[0], w[1]);
        let len = (b.0 - a.0).hypot(b.1 - a.1);
        let at = |t: f64| (a.0 + (b.0 - a.0) * t / len, a.1 + (b.1 - a.1) * t / len);
        let mut t = 0.0;
        while len > 0.0 && t < len {
            let pos = d.rem_euclid(period);
            let (inside, edge) = if pos < on {
                (true, on - pos)
            } else {
                (false, period - pos)
            };
            let step = edge.min(len - t).max(1e-9);
            if inside {
                if cur.is_empty() {
                    cur.push(at(t));
                }
                cur.push(at(t + step));
            } else if !cur.is_empty() {
                runs.push(std::mem::take(&mut cur));
            }
            t += step;
            d += step;
        }
    }
    if cur.len() >= 2 {
        runs.push(cur);
    }
    runs.into_iter()
        .map(|r| {
            r.iter()
                .map(|p| (p.0.round() as i32, p.1.round() as i32))
                .collect()
        })
        .collect()
}

/// Dash length of the expectations, px.
const DASH: f64 = 9.0;

fn panel<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, p: &DfaPanel) -> Drawn
where
    DB::ErrorType: 'static,
{
    let measured: Vec<Vec<(f64, f64)>> = p.curves.iter().map(|c| positive(&c.measured)).collect();
    let expected: Vec<Vec<(f64, f64)>> = p.curves.iter().map(|c| positive(&c.expected)).collect();
    let pts: Vec<(f64, f64)> = measured
        .iter()
        .chain(&expected)
        .flatten()
        .copied()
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
            yb * f * (yb / ya).powf(0.5 + 0.07 * p.curves.len() as f64),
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
    // Thin solid measured lines first, the thicker dashed expectations over
    // them, the markers on top; coinciding curves take turns with their
    // markers (every g-th window) and their dashes (every g-th dash).
    for (c, m) in p.curves.iter().zip(&measured) {
        if m.len() >= 2 {
            chart.draw_series(LineSeries::new(m.clone(), c.colour.stroke_width(1)))?;
        }
    }
    let base = area.get_base_pixel();
    let to_px = |q: &(f64, f64)| {
        let (x, y) = chart.backend_coord(q);
        (f64::from(x - base.0), f64::from(y - base.1))
    };
    for ((c, e), (j, g)) in p.curves.iter().zip(&expected).zip(coinciding(&expected)) {
        let px: Vec<(f64, f64)> = e.iter().map(to_px).collect();
        let (on, period) = if g > 1 {
            (DASH, DASH * g as f64)
        } else {
            (DASH, DASH * 1.6)
        };
        for run in dashes(&px, on, period, -(j as f64) * DASH) {
            area.draw(&PathElement::new(run, c.colour.stroke_width(3)))?;
        }
    }
    let groups = coinciding(&measured);
    for (i, ((c, m), (j, g))) in p.curves.iter().zip(&measured).zip(&groups).enumerate() {
        if m.is_empty() {
            continue;
        }
        let (colour, shape) = (c.colour, Marker::ALL[i % Marker::ALL.len()]);
        chart.draw_series(
            m.iter()
                .enumerate()
                .filter(|(k, _)| k % g == *j)
                .map(|(_, q)| MarkerElement::new(*q, shape, colour)),
        )?;
        chart
            .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())?
            .label(c.label.clone())
            .legend(move |(x, y)| {
                EmptyElement::at((x + 10, y))
                    + PathElement::new(vec![(-10, 0), (10, 0)], colour.stroke_width(1))
                    + MarkerElement::new((0, 0), shape, colour)
            });
    }
    chart
        .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())?
        .label("dashed, same colour: linear expectation of F(n)")
        .legend(dashed_swatch(C_GREY, 3));
    if groups.iter().any(|(_, g)| *g > 1) {
        chart
            .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())?
            .label("curves that coincide take turns with their markers and dashes")
            .legend(|(x, y)| EmptyElement::at((x, y)));
    }
    draw_legend(&mut chart, SeriesLabelPosition::UpperLeft)
}

impl Figure for DfaFigure {
    fn name(&self) -> &'static str {
        "trials_dfa"
    }
    fn size(&self) -> (u32, u32) {
        (650 * self.panels.len().max(1) as u32, 640)
    }
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Drawn
    where
        DB::ErrorType: 'static,
    {
        root.fill(&WHITE)?;
        let root = root
            .margin(TITLE_MARGIN, 0, 0, 0)
            .titled(&self.title, (FONT, CAPTION + 2))?;
        let cells = root.split_evenly((1, self.panels.len().max(1)));
        for (cell, p) in cells.iter().zip(&self.panels) {
            panel(cell, p)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn identical_and_close_curves_form_one_group() {
        let a = vec![(4.0, 1.0), (8.0, 2.0)];
        let b = vec![(4.0, 1.01), (8.0, 2.01)];
        let c = vec![(4.0, 1.0), (8.0, 3.0)];
        // a and b coincide (1%), c does not; an empty curve is alone.
        assert_eq!(
            coinciding(&[a.clone(), c.clone(), b.clone(), Vec::new()]),
            vec![(0, 2), (0, 1), (1, 2), (0, 1)]
        );
        // Three identical curves (the δ_P of three controllers with one γ_P).
        assert_eq!(
            coinciding(&[a.clone(), a.clone(), a]),
            vec![(0, 3), (1, 3), (2, 3)]
        );
    }

    #[test]
    fn coinciding_dashes_take_turns_and_cover_the_line_together() {
        let line = [(0.0, 0.0), (90.0, 0.0)];
        let runs: Vec<Vec<Vec<(i32, i32)>>> = (0..3)
            .map(|j| dashes(&line, 10.0, 30.0, -(j as f64) * 10.0))
            .collect();
        // Each line draws its own third: dashes [0, 10), [10, 20), [20, 30) of
        // every 30 px, so together they leave no gap and never overlap.
        let mut covered = [0u8; 90];
        for r in runs.iter().flatten() {
            let (a, b) = (r[0].0, r[r.len() - 1].0);
            assert_eq!(b - a, 10, "{r:?}");
            for x in a..b {
                covered[x as usize] += 1;
            }
        }
        assert!(covered.iter().all(|c| *c == 1), "{covered:?}");
        // Along a bent line too: a dash follows the corner.
        let bent = dashes(&[(0.0, 0.0), (6.0, 0.0), (6.0, 8.0)], 10.0, 16.0, 0.0);
        assert_eq!(bent[0], vec![(0, 0), (6, 0), (6, 4)]);
    }
}
