//! Lengths in the unit that reads best (m, mm or µm) and the one-sided
//! colour scale of the distance to the target.

use crate::report::colour::{draw_bar, viridis, BarText};
use crate::report::plot::Drawn;
use crate::report::util::{fmt_g, AxisScale};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::RGBColor;

/// A length unit: metres per unit and its name.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Length {
    /// Metres in one unit.
    pub metres: f64,
    /// The unit's name.
    pub unit: &'static str,
}

/// Millimetres, the unit of the report's tables.
pub(crate) const MM: Length = Length {
    metres: 1e-3,
    unit: "mm",
};

impl Length {
    /// The unit for lengths up to `extent` m: m from 1 m, mm from 1 mm, µm
    /// from 1 µm, else nm (so an axis's largest value is at least 1 in its
    /// unit).
    pub fn for_extent(extent: f64) -> Length {
        if !(extent.is_finite() && extent > 0.0) || extent >= 1.0 {
            Length {
                metres: 1.0,
                unit: "m",
            }
        } else if extent >= 1e-3 {
            MM
        } else if extent >= 1e-6 {
            Length {
                metres: 1e-6,
                unit: "µm",
            }
        } else {
            Length {
                metres: 1e-9,
                unit: "nm",
            }
        }
    }

    /// `v` m in this unit.
    pub fn of(&self, v: f64) -> f64 {
        v / self.metres
    }
}

/// Share of the shots whose colour does not saturate.
pub(crate) const DISTANCE_QUANTILE: f64 = 0.99;

/// The colour scale of distances from 0 to `top` m (beyond saturates).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct DistanceScale {
    /// The distance of the brightest colour, m (> 0).
    pub top: f64,
}

impl DistanceScale {
    /// The scale of `distances` (m): its top is their
    /// [`DISTANCE_QUANTILE`] (sorted, so deterministic), or `fallback`
    /// when that is not positive.
    pub fn of(distances: &[f64], fallback: f64) -> DistanceScale {
        let mut d: Vec<f64> = distances
            .iter()
            .copied()
            .filter(|v| v.is_finite())
            .collect();
        d.sort_by(f64::total_cmp);
        let q = if d.is_empty() {
            0.0
        } else {
            d[((d.len() - 1) as f64 * DISTANCE_QUANTILE).round() as usize]
        };
        let top = [q, fallback]
            .into_iter()
            .find(|v| *v > 0.0 && v.is_finite())
            .unwrap_or(1e-12);
        DistanceScale { top }
    }

    /// The colour of distance `d`, m.
    pub fn colour(&self, d: f64) -> RGBColor {
        let t = d / self.top;
        viridis(if t.is_nan() { 0.0 } else { t.clamp(0.0, 1.0) })
    }
}

/// Width of the distance colour bar with its labels, px.
pub(crate) const DISTANCE_BAR_WIDTH: i32 = 150;

/// Draw the colour bar of `scale` with its top-left corner at (x, y), the
/// bar `h` px tall: its label, ticks at 0, ½ and the top, and the note
/// that larger distances saturate.
pub(crate) fn distance_bar<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    (x, y): (i32, i32),
    h: i32,
    scale: &DistanceScale,
) -> Drawn
where
    DB::ErrorType: 'static,
{
    let len = Length::for_extent(scale.top);
    let s = AxisScale::for_range(0.0, len.of(scale.top));
    let bar = BarText {
        name: "distance to the target".to_string(),
        unit: s.label("", len.unit).trim().to_string(),
        ticks: [0.0, 0.5, 1.0]
            .into_iter()
            .map(|f| (f, fmt_g(s.apply(len.of((1.0 - f) * scale.top)), 3)))
            .collect(),
        notes: vec![
            format!(
                "saturates beyond {} {}",
                fmt_g(len.of(scale.top), 3),
                len.unit
            ),
            format!("({}th percentile)", (DISTANCE_QUANTILE * 100.0).round()),
        ],
    };
    draw_bar(area, (x, y), h, &bar)
}

/// The 95% ellipse [major, minor, angle_deg] about `c` as a closed
/// polyline of `n` points, in the ellipse's units.
pub(crate) fn ellipse_points(c: [f64; 2], e: [f64; 3], n: usize) -> Vec<(f64, f64)> {
    let (s, co) = e[2].to_radians().sin_cos();
    (0..=n)
        .map(|k| {
            let t = std::f64::consts::TAU * k as f64 / n as f64;
            let (a, b) = (e[0] * t.cos(), e[1] * t.sin());
            (c[0] + a * co - b * s, c[1] + a * s + b * co)
        })
        .collect()
}

/// Half-widths (x, y) of the box around a 95% ellipse.
pub(crate) fn ellipse_box(e: [f64; 3]) -> [f64; 2] {
    let (s, c) = e[2].to_radians().sin_cos();
    [
        ((e[0] * c).powi(2) + (e[1] * s).powi(2)).sqrt(),
        ((e[0] * s).powi(2) + (e[1] * c).powi(2)).sqrt(),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_unit_follows_the_extent_and_the_ellipse_box_holds_its_points() {
        assert_eq!(Length::for_extent(2.0).unit, "m");
        assert_eq!(Length::for_extent(0.01).unit, "mm");
        assert_eq!(Length::for_extent(1e-5).unit, "µm");
        assert_eq!(Length::for_extent(5e-7).unit, "nm");
        let e = [3.0, 1.0, 30.0];
        let b = ellipse_box(e);
        let pts = ellipse_points([0.0, 0.0], e, 720);
        let mx = pts.iter().map(|p| p.0.abs()).fold(0.0, f64::max);
        let my = pts.iter().map(|p| p.1.abs()).fold(0.0, f64::max);
        assert!((mx - b[0]).abs() < 1e-3 && (my - b[1]).abs() < 1e-3);
        let s = DistanceScale::of(&[0.0, 0.0], 0.5);
        assert_eq!(s.top, 0.5);
        assert_eq!(s.colour(10.0), viridis(1.0));
    }
}
