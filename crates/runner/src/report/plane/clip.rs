//! Clipping to the axes' box for `plane_arm` (Liang–Barsky): plotters
//! does not clip, so a point outside the axes would be drawn on their
//! edge. Also the clipped polylines and arrows drawn with it.

use crate::report::plot::*;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

/// The part of the segment a–b inside the box x0..x1 × y0..y1
/// (Liang–Barsky), if any.
fn clip_segment(
    a: (f64, f64),
    b: (f64, f64),
    (x0, x1, y0, y1): (f64, f64, f64, f64),
) -> Option<((f64, f64), (f64, f64))> {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (p, q) in [
        (-dx, a.0 - x0),
        (dx, x1 - a.0),
        (-dy, a.1 - y0),
        (dy, y1 - a.1),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let r = q / p;
            if p < 0.0 {
                t0 = t0.max(r);
            } else {
                t1 = t1.min(r);
            }
        }
    }
    (t0 <= t1).then_some((
        (a.0 + t0 * dx, a.1 + t0 * dy),
        (a.0 + t1 * dx, a.1 + t1 * dy),
    ))
}

/// The pieces of the polyline `pts` inside the box (plotters does not
/// clip: a point outside the axes would be drawn on their edge).
pub(crate) fn clip_polyline(pts: &[(f64, f64)], bx: (f64, f64, f64, f64)) -> Vec<Vec<(f64, f64)>> {
    let mut out: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut cur: Vec<(f64, f64)> = Vec::new();
    for w in pts.windows(2) {
        match clip_segment(w[0], w[1], bx) {
            Some((a, b)) => {
                if cur.last() != Some(&a) {
                    if cur.len() >= 2 {
                        out.push(std::mem::take(&mut cur));
                    }
                    cur.clear();
                    cur.push(a);
                }
                cur.push(b);
            }
            None => {
                if cur.len() >= 2 {
                    out.push(std::mem::take(&mut cur));
                }
                cur.clear();
            }
        }
    }
    if cur.len() >= 2 {
        out.push(cur);
    }
    out
}

/// The axes' box x0..x1 × y0..y1.
pub(crate) type Bx = (f64, f64, f64, f64);

/// Whether `p` lies inside the box `bx`.
pub(crate) fn inside(bx: Bx, p: &(f64, f64)) -> bool {
    bx.0 <= p.0 && p.0 <= bx.1 && bx.2 <= p.1 && p.1 <= bx.3
}

/// The chart of a panel.
pub(crate) type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// Draw the polyline `pts` (dashed if `dashed`), clipped to the box `bx`.
pub(crate) fn lines<'a, DB: DrawingBackend + 'a>(
    chart: &mut Chart<'a, DB>,
    pts: &[(f64, f64)],
    style: ShapeStyle,
    bx: (f64, f64, f64, f64),
    dashed: bool,
) -> Drawn
where
    DB::ErrorType: 'static,
{
    for piece in clip_polyline(pts, bx) {
        if dashed {
            chart.draw_series(DashedLineSeries::new(piece, 5, 3, style))?;
        } else {
            chart.draw_series(LineSeries::new(piece, style))?;
        }
    }
    Ok(())
}

/// An arrow from `from` along `d` (data units) with a head a quarter of
/// its length, drawn only if it lies inside the box `bx`.
pub(crate) fn arrow<'a, DB: DrawingBackend + 'a>(
    chart: &mut Chart<'a, DB>,
    from: [f64; 2],
    d: [f64; 2],
    c: Rgb,
    bx: (f64, f64, f64, f64),
) -> Drawn
where
    DB::ErrorType: 'static,
{
    let to = (from[0] + d[0], from[1] + d[1]);
    let head = 0.25;
    let (s, co) = (0.45f64).sin_cos();
    let back = [-d[0] * head, -d[1] * head];
    let rot = |sign: f64| {
        (
            to.0 + back[0] * co - sign * back[1] * s,
            to.1 + sign * back[0] * s + back[1] * co,
        )
    };
    let tip = [to, rot(1.0), rot(-1.0)];
    let inside = |p: &(f64, f64)| bx.0 <= p.0 && p.0 <= bx.1 && bx.2 <= p.1 && p.1 <= bx.3;
    if !(tip.iter().all(inside) && inside(&(from[0], from[1]))) {
        return Ok(());
    }
    chart.draw_series(LineSeries::new(
        vec![(from[0], from[1]), to],
        c.stroke_width(3),
    ))?;
    chart.draw_series(std::iter::once(Polygon::new(tip.to_vec(), c.filled())))?;
    Ok(())
}
