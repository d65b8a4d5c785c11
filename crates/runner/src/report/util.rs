//! Number formatting, axis scaling and small statistics shared by the figures
//! and the report text. Everything is deterministic (no locale, no clock).

/// Format like C's `%.{sig}g`: `sig` significant digits, exponent form for
/// very small or large magnitudes, trailing zeros trimmed.
pub(crate) fn fmt_g(x: f64, sig: usize) -> String {
    if x == 0.0 {
        return "0".to_string();
    }
    if x.is_nan() {
        return "NaN".to_string();
    }
    if x.is_infinite() {
        return if x > 0.0 { "inf" } else { "-inf" }.to_string();
    }
    let sig = sig.max(1);
    // Round first, then decide the form from the rounded exponent.
    let s = format!("{:.*e}", sig - 1, x);
    let (mant, exp) = s.split_once('e').unwrap_or((&s, "0"));
    let exp: i32 = exp.parse().unwrap_or(0);
    if exp < -4 || exp >= sig as i32 {
        format!("{}e{}", trim_zeros(mant), exp)
    } else {
        let dec = (sig as i32 - 1 - exp).max(0) as usize;
        trim_zeros(&format!("{:.*}", dec, x))
    }
}

fn trim_zeros(s: &str) -> String {
    if s.contains('.') {
        let t = s.trim_end_matches('0').trim_end_matches('.');
        t.to_string()
    } else {
        s.to_string()
    }
}

/// `fmt_g` for an optional value; `—` for none.
pub(crate) fn fmt_opt(x: Option<f64>, sig: usize) -> String {
    x.map_or_else(|| "—".to_string(), |v| fmt_g(v, sig))
}

pub(crate) use crate::analysis::trial_tables::numbers::{
    interval, multiplier, render_rows, sig_step, superscript, Cell, Notation,
};

/// A power-of-ten factor pulled out of an axis so its tick labels are short:
/// the axis shows v / 10^exp and its label says `×10^exp`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct AxisScale {
    pub exp: i32,
}

impl AxisScale {
    /// Choose the exponent from the largest magnitude on the axis: every
    /// axis states its power of ten unless its largest magnitude lies in
    /// [1, 1000), so axes side by side are labelled alike and tick labels
    /// stay short (at most 4 significant digits, no leading zeros).
    pub fn for_range(lo: f64, hi: f64) -> AxisScale {
        let m = lo.abs().max(hi.abs());
        if !(m.is_finite() && m > 0.0) {
            return AxisScale { exp: 0 };
        }
        let e = m.log10().floor() as i32;
        if (0..=2).contains(&e) {
            AxisScale { exp: 0 }
        } else {
            AxisScale { exp: e }
        }
    }

    /// The factor 10^exp.
    pub fn factor(&self) -> f64 {
        10f64.powi(self.exp)
    }

    /// Value in axis units.
    pub fn apply(&self, v: f64) -> f64 {
        v / self.factor()
    }

    /// Axis label `name [×10^e unit]` (or `name [unit]`).
    pub fn label(&self, name: &str, unit: &str) -> String {
        match (self.exp, unit.is_empty()) {
            (0, true) => name.to_string(),
            (0, false) => format!("{name} [{unit}]"),
            (e, true) => format!("{name} [×10{}]", superscript(e)),
            (e, false) => format!("{name} [×10{} {unit}]", superscript(e)),
        }
    }
}

/// Tick label: up to 4 significant digits, no `-0`.
pub(crate) fn tick(v: f64) -> String {
    // Every axis the report draws spans values of order 1e-2 or more (an
    // AxisScale'd axis, or a physical range of order 1), so anything this
    // small is a rounding residue of zero.
    if v.abs() < 1e-9 {
        return "0".to_string();
    }
    let s = fmt_g(v, 4);
    if s.parse::<f64>() == Ok(0.0) {
        "0".to_string()
    } else {
        s
    }
}

/// Tick label for a logarithmic axis over [lo, hi]. When the axis reaches
/// beyond 10⁻³..10⁴, where plain numbers would give way to exponent forms
/// part of the way along, every tick is written in powers of ten (10ⁿ, or
/// m·10ⁿ between them), so an axis never mixes `0.001` with `1e-5`, nor
/// `10⁻³` with `0.002`; otherwise plain numbers.
pub(crate) fn log_tick(v: f64, (lo, hi): (f64, f64)) -> String {
    if !(v > 0.0 && v.is_finite()) || !(lo < 1e-3 || hi >= 1e4) {
        // Up to 4 digits: 100 and 200 as such, not as 1e2 and 2e2.
        return fmt_g(v, 4);
    }
    let mut e = v.log10().floor();
    let mut m = v / 10f64.powf(e);
    if m >= 10.0 - 1e-9 {
        e += 1.0;
        m /= 10.0;
    }
    let power = format!("10{}", superscript(e as i32));
    if (m - 1.0).abs() < 1e-9 {
        power
    } else {
        format!("{}·{power}", fmt_g(m, 2))
    }
}

/// Tick positions for a logarithmic axis over [lo, hi] (both > 0): the
/// 1-2-5 sequence, or 1..9 per decade when that gives fewer than three, or
/// powers of ten only when there are many decades.
pub(crate) fn log_ticks(lo: f64, hi: f64) -> Vec<f64> {
    if !(lo > 0.0 && hi > lo && lo.is_finite() && hi.is_finite()) {
        return Vec::new();
    }
    let (e0, e1) = (lo.log10().floor() as i32, hi.log10().ceil() as i32);
    let pick = |ms: &[f64]| -> Vec<f64> {
        (e0..=e1)
            .flat_map(|e| ms.iter().map(move |m| m * 10f64.powi(e)))
            .filter(|v| *v >= lo * (1.0 - 1e-12) && *v <= hi * (1.0 + 1e-12))
            .collect()
    };
    let t = pick(&[1.0, 2.0, 5.0]);
    if t.len() < 3 {
        return pick(&[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0]);
    }
    if t.len() > 12 {
        let p = pick(&[1.0]);
        let step = p.len().div_ceil(10).max(1);
        return p.into_iter().step_by(step).collect();
    }
    t
}

/// (min, max) of the finite values, if any.
pub(crate) fn min_max(values: impl IntoIterator<Item = f64>) -> Option<(f64, f64)> {
    let mut r: Option<(f64, f64)> = None;
    for v in values {
        if !v.is_finite() {
            continue;
        }
        r = Some(match r {
            None => (v, v),
            Some((a, b)) => (a.min(v), b.max(v)),
        });
    }
    r
}

/// Widen (lo, hi) by `frac` of its width on each side; a zero-width range
/// becomes +-`fallback` around its value (or +-1 when that is zero too).
pub(crate) fn pad(lo: f64, hi: f64, frac: f64, fallback: f64) -> (f64, f64) {
    let w = hi - lo;
    if w > 0.0 && w.is_finite() {
        (lo - frac * w, hi + frac * w)
    } else {
        let h = if fallback > 0.0 {
            fallback
        } else if lo != 0.0 {
            lo.abs() * 1e-3
        } else {
            1.0
        };
        (lo - h, hi + h)
    }
}

/// Share of a sample on each side that may fall beyond a clipped axis.
const TAIL: f64 = 0.005;
/// An axis is clipped when the full range is this many times wider than
/// the central 1 − 2·[`TAIL`] of the sample.
const CLIP_RATIO: f64 = 4.0;

/// The axis range for a sample whose full range `(lo, hi)` is stretched by
/// a few far outliers (the thesis model's jumps of f, say): the central
/// 99% of `sample` widened by half its width on each side, when the full
/// range is more than [`CLIP_RATIO`] times wider than that central part;
/// `None` when the full range is fine. Sorts `sample`.
pub(crate) fn clipped_range(sample: &mut [f64], (lo, hi): (f64, f64)) -> Option<(f64, f64)> {
    sample.sort_by(f64::total_cmp);
    let n = sample.len();
    if n < 20 {
        return None;
    }
    let at = |q: f64| sample[((n - 1) as f64 * q).round() as usize];
    let (a, b) = (at(TAIL), at(1.0 - TAIL));
    let w = b - a;
    (w > 0.0 && w.is_finite() && hi - lo > CLIP_RATIO * w)
        .then(|| ((a - 0.5 * w).max(lo), (b + 0.5 * w).min(hi)))
}

/// A histogram normalized to a probability density.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Density {
    /// Bin edges, `bins + 1` of them.
    pub edges: Vec<f64>,
    /// Density per bin (integrates to 1).
    pub density: Vec<f64>,
}

/// Normal density N(mean, std^2) at x.
pub(crate) fn normal_pdf(x: f64, mean: f64, std: f64) -> f64 {
    let z = (x - mean) / std;
    (-0.5 * z * z).exp() / (std * (2.0 * std::f64::consts::PI).sqrt())
}

/// Escape text for HTML.
pub(crate) fn html_escape(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => o.push_str("&amp;"),
            '<' => o.push_str("&lt;"),
            '>' => o.push_str("&gt;"),
            '"' => o.push_str("&quot;"),
            '\'' => o.push_str("&#39;"),
            c => o.push(c),
        }
    }
    o
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fmt_g_matches_printf() {
        assert_eq!(fmt_g(6.996729465733, 7), "6.996729");
        assert_eq!(fmt_g(1e-4, 3), "0.0001");
        assert_eq!(fmt_g(1e-5, 3), "1e-5");
        assert_eq!(fmt_g(0.00012345, 3), "0.000123");
        assert_eq!(fmt_g(0.000012345, 3), "1.23e-5");
        assert_eq!(fmt_g(123456.0, 3), "1.23e5");
        assert_eq!(fmt_g(0.5, 3), "0.5");
        assert_eq!(fmt_g(-1.4454, 5), "-1.4454");
        assert_eq!(fmt_g(9.9999, 3), "10");
        assert_eq!(fmt_g(0.0, 3), "0");
    }

    #[test]
    fn axis_scale_pulls_out_powers() {
        let s = AxisScale::for_range(-3e-4, 2e-4);
        assert_eq!(s.exp, -4);
        assert_eq!(s.label("Δκ_O", "N m/rad"), "Δκ_O [×10⁻⁴ N m/rad]");
        assert_eq!(AxisScale::for_range(-1.0, 3.0).exp, 0);
        assert_eq!(AxisScale::for_range(-999.0, 3.0).exp, 0);
        // Small axes state their factor too (fig4 used to show κ_A's raw
        // 0.01 beside κ_O's ×10⁻³).
        assert_eq!(AxisScale::for_range(-0.0108, 0.0108).exp, -2);
        assert_eq!(AxisScale::for_range(-0.0095, 0.0095).exp, -3);
        assert_eq!(AxisScale::for_range(0.0, 4000.0).exp, 3);
        assert_eq!(AxisScale::for_range(0.0, 0.0).exp, 0);
    }

    #[test]
    fn far_outliers_clip_the_axis_and_a_normal_sample_does_not() {
        let mut v: Vec<f64> = (0..1000)
            .map(|i| ((i as f64 + 0.5) / 1000.0) - 0.5)
            .collect();
        assert_eq!(clipped_range(&mut v.clone(), (-0.5, 0.5)), None);
        v.push(30.0);
        // The bulk ±0.495 widened by half its width, within the full range.
        let (a, b) = clipped_range(&mut v, (-0.5, 30.0)).unwrap();
        assert_eq!(a, -0.5);
        assert!((0.98..1.0).contains(&b), "{b}");
        assert_eq!(clipped_range(&mut [1.0; 5], (1.0, 1.0)), None);
    }

    #[test]
    fn log_tick_labels_keep_one_form_per_axis() {
        let wide = (1e-6, 0.2);
        let labels: Vec<String> = [1e-6, 1e-4, 0.001, 0.1]
            .iter()
            .map(|v| log_tick(*v, wide))
            .collect();
        assert_eq!(labels, ["10⁻⁶", "10⁻⁴", "10⁻³", "10⁻¹"]);
        assert_eq!(log_tick(100.0, (1e-5, 200.0)), "10²");
        assert_eq!(log_tick(1.0, (1e-5, 200.0)), "10⁰");
        let narrow = (0.9, 11.0);
        assert_eq!(log_tick(1.0, narrow), "1");
        assert_eq!(log_tick(10.0, narrow), "10");
        assert_eq!(log_tick(5.0, narrow), "5");
        assert_eq!(log_tick(0.01, (0.005, 12.0)), "0.01");
        // An axis padded just below 10⁻³ writes its 2 and 5 ticks in the
        // same form as its powers of ten.
        let padded = (9e-4, 0.011);
        let labels: Vec<String> = [0.001, 0.002, 0.005, 0.01]
            .iter()
            .map(|v| log_tick(*v, padded))
            .collect();
        assert_eq!(labels, ["10⁻³", "2·10⁻³", "5·10⁻³", "10⁻²"]);
    }

    #[test]
    fn log_ticks_pick_readable_values() {
        assert_eq!(log_ticks(0.9, 11.0), vec![1.0, 2.0, 5.0, 10.0]);
        assert_eq!(log_ticks(1.5, 4.5), vec![2.0, 3.0, 4.0]);
        assert!(log_ticks(1e-12, 1.0).len() <= 13);
        assert!(log_ticks(0.0, 1.0).is_empty());
    }
}
