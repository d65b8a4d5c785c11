//! Numbers written so that an interval stays visible, in one notation per
//! table: `summary.md` of a sequence experiment and the report
//! (`report::util`) share these.

/// How a table writes its numbers.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Notation {
    /// `0.4965`.
    Fixed,
    /// `4.965e-1`.
    Scientific,
}

/// The most decimals fixed point shows; a table that needs more is
/// written in scientific notation throughout.
pub const MAX_DECIMALS: i32 = 6;
/// Magnitudes from this on need scientific notation.
const FIXED_BELOW: f64 = 1e6;

/// ⌊log₁₀ |x|⌋, exact at powers of ten; `None` for 0 and non-finite x.
pub fn exponent(x: f64) -> Option<i32> {
    if x == 0.0 || !x.is_finite() {
        return None;
    }
    let a = x.abs();
    let e = a.log10().floor() as i32;
    Some(if 10f64.powi(e) > a {
        e - 1
    } else if 10f64.powi(e + 1) <= a {
        e + 1
    } else {
        e
    })
}

/// The rounding step (a power of ten, as its exponent) of `v` with
/// `sig` significant digits.
pub fn sig_step(v: f64, sig: usize) -> Option<i32> {
    exponent(v).map(|e| e + 1 - sig.max(1) as i32)
}

/// How much finer than its interval's step an estimate is written so
/// that its bounds stay apart from the predictions beside them.
const REFINE: i32 = 2;

/// The rounding step of an estimate `v` with its interval: two
/// significant digits of the smallest of |v − lo|, |hi − v| and
/// hi − lo, so the estimate and both bounds print differently (values
/// a step apart never round alike); `sig` significant digits of `v`
/// without an interval or when it has no width. Finer, by up to
/// [`REFINE`] digits, where a bound lies closer than that to one of
/// `predictions` (so a bound that excludes 0 does not print as 0).
pub fn step(
    v: Option<f64>,
    ci: Option<(f64, f64)>,
    sig: usize,
    predictions: &[Option<f64>],
) -> Option<i32> {
    let two = |g: f64| exponent(g).map(|e| e - 1);
    let smallest = |g: Vec<f64>| {
        g.into_iter()
            .filter(|x| *x > 0.0 && x.is_finite())
            .min_by(f64::total_cmp)
    };
    let Some((a, b)) = ci else {
        return v.and_then(|v| sig_step(v, sig));
    };
    let mut gaps = vec![(b - a).abs()];
    if let Some(v) = v {
        gaps.extend([(v - a).abs(), (b - v).abs()]);
    }
    let Some(base) = smallest(gaps).and_then(two) else {
        return v.and_then(|v| sig_step(v, sig));
    };
    let near = predictions
        .iter()
        .flatten()
        .flat_map(|p| [(a - p).abs(), (b - p).abs()])
        .collect();
    Some(match smallest(near).and_then(two) {
        Some(s) if s < base => s.max(base - REFINE),
        _ => base,
    })
}

/// The step to write a prediction `v` at beside an estimate written at
/// `step`: that step, or finer (by up to [`REFINE`] digits) where it would
/// leave `v` fewer than `sig` significant digits; never finer for a `v`
/// that is 0 at `step` (it is 0 to rounding on the estimate's scale).
pub fn prediction_step(step: Option<i32>, v: Option<f64>, sig: usize) -> Option<i32> {
    let own = v.and_then(|v| sig_step(v, sig));
    match (step, own, v) {
        (Some(a), _, Some(v)) if rounds_to_zero(v, a) => Some(a),
        (Some(a), Some(b), _) => Some(a.min(b).max(a - REFINE)),
        (a, b, _) => a.or(b),
    }
}

/// Does `v` round to 0 at `step`?
fn rounds_to_zero(v: f64, step: i32) -> bool {
    (v / 10f64.powi(step)).round() == 0.0
}

/// `v` rounded to 10^`step` in notation `n`; `0` when it rounds to 0
/// (never `-0` nor `-2.019e-16`).
pub fn render(v: f64, step: i32, n: Notation) -> String {
    if v.is_nan() {
        return "NaN".to_string();
    }
    if v.is_infinite() {
        return if v > 0.0 { "inf" } else { "-inf" }.to_string();
    }
    if rounds_to_zero(v, step) {
        return "0".to_string();
    }
    match n {
        Notation::Fixed => format!("{:.*}", (-step).max(0) as usize, v),
        Notation::Scientific => {
            let q = 10f64.powi(step);
            let e = exponent((v / q).round() * q).unwrap_or(0);
            format!("{:.*e}", (e - step).max(0) as usize, v)
        }
    }
}

/// Fixed point when every (value, step) fits in it, else scientific.
pub fn notation(nums: impl IntoIterator<Item = (f64, i32)>) -> Notation {
    let fits = |(v, s): (f64, i32)| {
        !v.is_finite() || rounds_to_zero(v, s) || (s >= -MAX_DECIMALS && v.abs() < FIXED_BELOW)
    };
    if nums.into_iter().all(fits) {
        Notation::Fixed
    } else {
        Notation::Scientific
    }
}

/// A noise multiplier or other label-like value: always in scientific
/// notation, 4 significant digits, trailing zeros trimmed (`1e-4`,
/// `3.162e-6`).
pub fn multiplier(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let s = format!("{v:.3e}");
    let (m, e) = s.split_once('e').unwrap_or((&s, "0"));
    let m = m.trim_end_matches('0').trim_end_matches('.');
    format!("{m}e{e}")
}

/// Superscript digits and minus sign for an integer exponent.
pub fn superscript(n: i32) -> String {
    const DIGITS: [char; 10] = ['⁰', '¹', '²', '³', '⁴', '⁵', '⁶', '⁷', '⁸', '⁹'];
    n.to_string()
        .chars()
        .map(|c| match c {
            '-' => '⁻',
            d => d.to_digit(10).map_or(d, |i| DIGITS[i as usize]),
        })
        .collect()
}

/// The power of ten a column of `values` is written in units of: that
/// of its smallest magnitude when the column would otherwise need
/// many decimals or digits (below 10⁻² or from 10⁴ on), else 0.
pub fn column_power(values: impl IntoIterator<Item = f64>) -> i32 {
    let m: Vec<f64> = values
        .into_iter()
        .filter(|v| *v != 0.0 && v.is_finite())
        .map(f64::abs)
        .collect();
    let lo = m.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = m.iter().copied().fold(0.0, f64::max);
    match (exponent(lo), exponent(hi)) {
        (Some(a), Some(b)) if a < -2 || b > 3 => a,
        _ => 0,
    }
}

/// ` [×10ⁿ]` for a header of a column in units of 10ⁿ (empty for 0).
pub fn power_label(p: i32) -> String {
    if p == 0 {
        String::new()
    } else {
        format!(" [×10{}]", superscript(p))
    }
}

/// One piece of a table cell.
#[derive(Clone, Debug, PartialEq)]
enum Piece {
    Text(String),
    Num(f64, i32),
}

/// A table cell: text and numbers, the numbers written in the table's
/// notation at their own steps.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Cell(Vec<Piece>);

impl Cell {
    /// A cell of text.
    pub fn text(s: impl Into<String>) -> Cell {
        Cell(vec![Piece::Text(s.into())])
    }

    /// This cell followed by `s`.
    pub fn and(mut self, s: &str) -> Cell {
        if !s.is_empty() {
            self.0.push(Piece::Text(s.to_string()));
        }
        self
    }

    /// This cell followed by the pieces of `other`.
    pub fn append(&mut self, other: Cell) {
        self.0.extend(other.0);
    }

    /// This cell followed by `v` at `step` (4 significant digits
    /// without one); `—` for none.
    pub fn num(mut self, v: Option<f64>, step: Option<i32>) -> Cell {
        let p = match v {
            None => Piece::Text("—".to_string()),
            Some(v) => match step.or_else(|| sig_step(v, 4)) {
                Some(s) if v.is_finite() => Piece::Num(v, s),
                _ => Piece::Text(render(v, 0, Notation::Fixed)),
            },
        };
        self.0.push(p);
        self
    }

    fn nums(&self) -> impl Iterator<Item = (f64, i32)> + '_ {
        self.0.iter().filter_map(|p| match p {
            Piece::Num(v, s) => Some((*v, *s)),
            Piece::Text(_) => None,
        })
    }

    /// The cell's text in notation `n`.
    pub fn render(&self, n: Notation) -> String {
        self.0
            .iter()
            .map(|p| match p {
                Piece::Text(t) => t.clone(),
                Piece::Num(v, s) => render(*v, *s, n),
            })
            .collect()
    }

    /// The cell alone, in the notation its own numbers fit (running text).
    pub fn alone(&self) -> String {
        self.render(notation(self.nums()))
    }
}

/// `estimate [lo, hi]` at one step ([`step`] with `sig` and
/// `predictions`), and that step for the predictions written beside it;
/// `—` without an estimate.
pub fn interval(
    v: Option<f64>,
    ci: Option<(f64, f64)>,
    sig: usize,
    predictions: &[Option<f64>],
) -> (Cell, Option<i32>) {
    let st = step(v, ci, sig, predictions);
    let mut c = Cell::default().num(v, st);
    if let (Some((a, b)), Some(_)) = (ci, v) {
        c = c
            .and(" [")
            .num(Some(a), st)
            .and(", ")
            .num(Some(b), st)
            .and("]");
    }
    (c, st)
}

/// The rows of a table as text, in the one notation all their numbers
/// fit.
pub fn render_rows(rows: &[Vec<Cell>]) -> (Notation, Vec<Vec<String>>) {
    let n = notation(rows.iter().flatten().flat_map(Cell::nums));
    let text = rows
        .iter()
        .map(|r| r.iter().map(|c| c.render(n)).collect())
        .collect();
    (n, text)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The three numbers of `estimate [lo, hi]`.
    fn parts(s: &str) -> (String, String, String) {
        let (v, rest) = s.split_once(" [").unwrap();
        let (a, b) = rest.trim_end_matches(']').split_once(", ").unwrap();
        (v.to_string(), a.to_string(), b.to_string())
    }

    #[test]
    fn an_interval_prints_three_different_numbers() {
        // The inter-trial std(e) that summary.md printed as
        // `0.0014 [0.0014, 0.0014]`, a narrow lag-1, an interval reaching
        // across 0 and a variance.
        for (v, a, b) in [
            (0.0013690, 0.0013555, 0.0013825),
            (0.99514, 0.99457, 0.99565),
            (-0.0051, -0.0124, 0.0042),
            (4.8041e-6, 3.9328e-6, 5.9696e-6),
            (1.9958e-5, 1.9684e-5, 2.0237e-5),
            (2075.4, 2043.1, 2109.2),
        ] {
            let (c, step) = interval(Some(v), Some((a, b)), 4, &[]);
            let text = c.alone();
            let (x, lo, hi) = parts(&text);
            assert!(x != lo && x != hi && lo != hi, "{text}");
            // Each printed number is its value to within half a step.
            let q = 10f64.powi(step.unwrap());
            for (s, want) in [(x, v), (lo, a), (hi, b)] {
                let got: f64 = s.parse().unwrap();
                assert!(
                    (got - want).abs() <= 0.5 * q * (1.0 + 1e-9),
                    "{s} for {want} in {text}"
                );
            }
        }
        assert_eq!(
            interval(Some(0.0013690), Some((0.0013555, 0.0013825)), 4, &[])
                .0
                .alone(),
            "0.001369 [0.001355, 0.001383]"
        );
    }

    #[test]
    fn a_bound_near_a_prediction_gets_the_digits_to_tell_them_apart() {
        // A mean goal error whose interval excludes 0 by little: its lower
        // bound must not print as 0.
        let (c, _) = interval(Some(0.02402), Some((0.00046, 0.04850)), 4, &[Some(0.0)]);
        assert_eq!(c.alone(), "0.02402 [0.00046, 0.04850]");
        let (c, _) = interval(Some(0.02402), Some((0.00046, 0.04850)), 4, &[]);
        assert_eq!(c.alone(), "0.024 [0, 0.049]");
        // At most REFINE digits finer.
        assert_eq!(
            step(Some(0.5), Some((0.25, 0.75)), 4, &[Some(0.75 + 1e-12)]),
            Some(-2 - REFINE)
        );
    }

    #[test]
    fn a_value_that_is_zero_on_its_scale_prints_as_0() {
        assert_eq!(render(-2.019e-16, -3, Notation::Fixed), "0");
        assert_eq!(render(-2.019e-16, -3, Notation::Scientific), "0");
        assert_eq!(render(-0.00004, -4, Notation::Fixed), "0");
        assert_eq!(render(0.0, 5, Notation::Fixed), "0");
        // A prediction beside an estimate: 0 when it rounds to 0 there,
        // else up to REFINE digits finer to keep 3 significant ones.
        assert_eq!(prediction_step(Some(-1), Some(1.73e-9), 3), Some(-1));
        assert_eq!(prediction_step(Some(-5), Some(1.24e-4), 3), Some(-6));
        assert_eq!(prediction_step(Some(-1), Some(1.24e-4), 3), Some(-1));
        assert_eq!(prediction_step(None, Some(1.24e-4), 3), Some(-6));
    }

    #[test]
    fn a_table_is_in_one_notation() {
        let row = |v: f64, s: i32| vec![Cell::default().num(Some(v), Some(s))];
        let (n, t) = render_rows(&[row(0.4965, -4), row(1.3331, -4)]);
        assert_eq!(n, Notation::Fixed);
        assert_eq!(t, [["0.4965"], ["1.3331"]]);
        // One number needing more than MAX_DECIMALS decimals turns the
        // whole table scientific.
        let (n, t) = render_rows(&[row(0.4965, -4), row(1.3331e-8, -12)]);
        assert_eq!(n, Notation::Scientific);
        assert_eq!(t, [["4.965e-1"], ["1.3331e-8"]]);
        // A number that rounds to 0 does not.
        let (n, t) = render_rows(&[row(0.4965, -4), row(-2.019e-16, -3)]);
        assert_eq!((n, t[1][0].as_str()), (Notation::Fixed, "0"));
        assert_eq!(render(9.9996e-6, -8, Notation::Scientific), "1.000e-5");
        assert_eq!(render(2075.4, 0, Notation::Fixed), "2075");
    }

    #[test]
    fn helpers_are_exact_at_the_edges() {
        for e in -12..12 {
            assert_eq!(exponent(10f64.powi(e)), Some(e), "1e{e}");
            assert_eq!(exponent(-0.999_999 * 10f64.powi(e)), Some(e - 1));
        }
        assert_eq!(exponent(0.0), None);
        assert_eq!(multiplier(1e-4), "1e-4");
        assert_eq!(multiplier(3.1622776e-6), "3.162e-6");
        assert_eq!(multiplier(0.1), "1e-1");
        assert_eq!(superscript(-8), "⁻⁸");
        assert_eq!(column_power([1.3331e-8, 4.8e-6]), -8);
        assert_eq!(column_power([0.5, 12.0]), 0);
        assert_eq!(power_label(-8), " [×10⁻⁸]");
        assert_eq!(Cell::default().num(None, None).alone(), "—");
    }
}
