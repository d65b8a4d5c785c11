//! The colour scales of the GEM views, mapped onto viridis (perceptually
//! uniform, readable in grey and by colour-blind readers), and their colour
//! bar: Figure 5's shots by goal error, symmetric about the goal error of
//! q* itself, and a sequence's trials by trial index.

use super::plot::{Drawn, FONT, LEGEND};
use super::util::{fmt_g, AxisScale};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::RGBColor;

/// Viridis at 9 evenly spaced stops, cut at 0.92 so the brightest yellow,
/// which vanishes on white, is never used.
const STOPS: [(f64, f64, f64); 9] = [
    (68.0, 1.0, 84.0),
    (71.0, 44.0, 122.0),
    (59.0, 81.0, 139.0),
    (44.0, 113.0, 142.0),
    (33.0, 144.0, 141.0),
    (39.0, 173.0, 129.0),
    (92.0, 200.0, 99.0),
    (170.0, 220.0, 50.0),
    (253.0, 231.0, 37.0),
];
const TOP: f64 = 0.92;

/// Share of the shots whose colour is not saturated: the scale's half-width
/// is this quantile of |goal error − centre|.
pub(crate) const QUANTILE: f64 = 0.99;

/// What a colour scale shows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum ScaleKind {
    /// Shots' goal errors about the goal error of q* (saturating beyond).
    Goal,
    /// The trial index of a sequence (whole numbers, nothing saturates).
    Trial,
}

/// A linear colour scale over [centre − half, centre + half] (values
/// outside saturate).
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct ColourScale {
    /// Value at the middle colour: the goal error of q*, f(q*) − y_T, m
    /// (or the middle trial index).
    pub centre: f64,
    /// Half-width of the scale, in the value's unit (> 0).
    pub half: f64,
    /// Axis name and unit of the value (for the bar's label).
    pub label: (String, String),
    /// What the scale shows.
    pub kind: ScaleKind,
}

impl ColourScale {
    /// The scale for `values` about `centre`: half-width the [`QUANTILE`]
    /// of |v − centre| over the finite values (sorted, so deterministic),
    /// or `fallback` (if positive, else 1e-12 m) when that is 0.
    pub fn about(centre: f64, values: &[f64], fallback: f64, label: (String, String)) -> Self {
        let mut d: Vec<f64> = values
            .iter()
            .map(|v| (v - centre).abs())
            .filter(|v| v.is_finite())
            .collect();
        d.sort_by(f64::total_cmp);
        let q = if d.is_empty() {
            0.0
        } else {
            d[((d.len() - 1) as f64 * QUANTILE).round() as usize]
        };
        let half = if q > 0.0 && q.is_finite() {
            q
        } else if fallback > 0.0 && fallback.is_finite() {
            fallback
        } else {
            1e-12
        };
        ColourScale {
            centre,
            half,
            label,
            kind: ScaleKind::Goal,
        }
    }

    /// The scale of trial indices 0..trials (the first trial darkest).
    pub fn trials(trials: u64) -> Self {
        let half = 0.5 * trials.saturating_sub(1) as f64;
        ColourScale {
            centre: half,
            half: if half > 0.0 { half } else { 0.5 },
            label: ("trial index k".to_string(), String::new()),
            kind: ScaleKind::Trial,
        }
    }

    /// Position of `v` on the scale, 0 to 1 (clamped; NaN maps to 0.5).
    pub fn position(&self, v: f64) -> f64 {
        let t = 0.5 + 0.5 * (v - self.centre) / self.half;
        if t.is_nan() {
            0.5
        } else {
            t.clamp(0.0, 1.0)
        }
    }

    /// The colour of `v`.
    pub fn colour(&self, v: f64) -> RGBColor {
        viridis(self.position(v))
    }
}

/// Viridis at `t` in [0, 1] (scaled into [0, 0.92]).
pub(crate) fn viridis(t: f64) -> RGBColor {
    let x = t.clamp(0.0, 1.0) * TOP * (STOPS.len() - 1) as f64;
    let i = (x.floor() as usize).min(STOPS.len() - 2);
    let f = x - i as f64;
    let (a, b) = (STOPS[i], STOPS[i + 1]);
    let mix = |p: f64, q: f64| (p + (q - p) * f).round().clamp(0.0, 255.0) as u8;
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// Width of a colour bar with its tick labels, px.
pub(crate) const BAR_WIDTH: i32 = 120;

/// Draw the colour bar of `scale` on `area` with its top-left corner at
/// (x, y) and the bar `h` px tall: the label above, ticks at both ends, the
/// centre (marked as q*) and halfway.
pub(crate) fn colour_bar<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    (x, y): (i32, i32),
    h: i32,
    scale: &ColourScale,
) -> Drawn
where
    DB::ErrorType: 'static,
{
    let lo = scale.centre - scale.half;
    let hi = scale.centre + scale.half;
    let s = match scale.kind {
        ScaleKind::Goal => AxisScale::for_range(lo, hi),
        ScaleKind::Trial => AxisScale { exp: 0 },
    };
    let sig = tick_digits(lo, hi, scale.half);
    let (name, unit) = &scale.label;
    let centre_mark = match scale.kind {
        ScaleKind::Goal => " (q*)",
        ScaleKind::Trial => "",
    };
    let ticks = [
        (hi, 0.0, String::new()),
        (scale.centre + 0.5 * scale.half, 0.25, String::new()),
        (scale.centre, 0.5, centre_mark.to_string()),
        (scale.centre - 0.5 * scale.half, 0.75, String::new()),
        (lo, 1.0, String::new()),
    ]
    .into_iter()
    .filter(|(_, f, _)| scale.kind == ScaleKind::Goal || *f == 0.0 || *f == 1.0 || *f == 0.5)
    .map(|(v, f, extra)| {
        // The centre may be a solver residue (f(q*) − y_T ~ 1e-11 m).
        let v = if v.abs() < 1e-6 * scale.half { 0.0 } else { v };
        let text = match scale.kind {
            ScaleKind::Goal => fmt_g(s.apply(v), sig),
            ScaleKind::Trial => format!("{}", v.round() as i64),
        };
        (f, format!("{text}{extra}"))
    })
    .collect();
    let notes = match scale.kind {
        ScaleKind::Goal => vec![format!(
            "clipped beyond q* ± {} {unit}",
            fmt_g(scale.half, 3)
        )],
        ScaleKind::Trial => Vec::new(),
    };
    let bar = BarText {
        name: name.clone(),
        unit: s.label("", unit).trim().to_string(),
        ticks,
        notes,
    };
    draw_bar(area, (x, y), h, &bar)
}

/// What a colour bar says: its name and unit (two lines above it), its
/// ticks (the position from the top, 0 to 1, and the label) and the notes
/// under it.
pub(crate) struct BarText {
    /// The first line above the bar.
    pub name: String,
    /// The second line above the bar (the unit).
    pub unit: String,
    /// (position from the top in [0, 1], label).
    pub ticks: Vec<(f64, String)>,
    /// Lines under the bar, smaller and grey.
    pub notes: Vec<String>,
}

/// Draw a viridis colour bar with its top-left corner at (x, y), the bar
/// `h` px tall, and its text `t`.
pub(crate) fn draw_bar<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    (x, y): (i32, i32),
    h: i32,
    t: &BarText,
) -> Drawn
where
    DB::ErrorType: 'static,
{
    let style = TextStyle::from((FONT, LEGEND - 1).into_font()).color(&BLACK);
    area.draw(&Text::new(t.name.clone(), (x, y), style.clone()))?;
    area.draw(&Text::new(
        t.unit.clone(),
        (x, y + LEGEND as i32 + 2),
        style.clone(),
    ))?;
    let top = y + 2 * LEGEND as i32 + 10;
    let w = 16;
    let steps = h.max(2);
    for k in 0..steps {
        let t = 1.0 - k as f64 / (steps - 1) as f64;
        area.draw(&Rectangle::new(
            [(x, top + k), (x + w, top + k + 1)],
            viridis(t).filled(),
        ))?;
    }
    area.draw(&Rectangle::new(
        [(x, top), (x + w, top + steps)],
        BLACK.mix(0.6).stroke_width(1),
    ))?;
    for (f, text) in &t.ticks {
        let ty = top + (f * (steps - 1) as f64).round() as i32;
        area.draw(&PathElement::new(
            vec![(x + w, ty), (x + w + 4, ty)],
            BLACK.stroke_width(1),
        ))?;
        area.draw(&Text::new(
            text.clone(),
            (x + w + 7, ty - LEGEND as i32 / 2),
            style.clone(),
        ))?;
    }
    let grey = BLACK.mix(0.7);
    let small = TextStyle::from((FONT, LEGEND - 3).into_font()).color(&grey);
    for (i, note) in t.notes.iter().enumerate() {
        area.draw(&Text::new(
            note.clone(),
            (x, top + steps + 8 + i as i32 * LEGEND as i32),
            small.clone(),
        ))?;
    }
    Ok(())
}

/// Significant digits that tell ticks a quarter of the scale apart on an
/// axis from `lo` to `hi` (at least 3, at most 15).
fn tick_digits(lo: f64, hi: f64, half: f64) -> usize {
    let m = lo.abs().max(hi.abs());
    let step = 0.5 * half;
    if !(m > 0.0 && step > 0.0 && m.is_finite() && step.is_finite()) {
        return 3;
    }
    ((m / step).log10().ceil() as i64 + 2).clamp(3, 15) as usize
}

/// The colour bar of a view at the right of `area`, below its legend of
/// height `legend_h`.
pub(crate) fn right_colour_bar<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    colours: Option<&ColourScale>,
    legend_h: i32,
) -> Drawn
where
    DB::ErrorType: 'static,
{
    if let Some(s) = colours {
        let (w, h) = area.dim_in_pixel();
        colour_bar(
            area,
            (w as i32 - BAR_WIDTH - 10, legend_h + 30),
            (h as i32 / 2).max(60),
            s,
        )?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scale_is_symmetric_about_the_centre_and_saturates() {
        let mut values: Vec<f64> = (0..=100).map(|i| 1.0 + (i as f64 - 50.0) * 0.01).collect();
        // One outlier does not stretch the scale.
        values.push(100.0);
        let s = ColourScale::about(1.0, &values, 0.0, ("e".into(), "m".into()));
        assert!((s.half - 0.5).abs() < 1e-12, "{}", s.half);
        assert_eq!(s.position(1.0), 0.5);
        assert_eq!(s.position(100.0), 1.0);
        assert_eq!(s.position(-100.0), 0.0);
        assert_eq!(s.position(f64::NAN), 0.5);
        // No spread: the fallback.
        let flat = ColourScale::about(2.0, &[2.0, 2.0], 0.3, ("e".into(), "m".into()));
        assert_eq!(flat.half, 0.3);
        assert_eq!(viridis(0.0), RGBColor(68, 1, 84));
        assert_ne!(
            viridis(1.0),
            RGBColor(253, 231, 37),
            "the brightest yellow is cut"
        );
        // Ticks 2.6e-4 apart at -1.352 need 6 digits to differ.
        let d = tick_digits(-1.3523, -1.3513, 5.25e-4);
        assert_eq!(d, 6);
        assert_ne!(fmt_g(-1.3518, d), fmt_g(-1.35154, d));
        assert_eq!(tick_digits(-1.0, 1.0, 1.0), 3);
    }
}
