//! Mergeable estimators of the temporal structure of trial sequences.
//!
//! A level of an inter-trial experiment holds S independent sequences
//! (series) of trials; in each, a scalar coordinate x_k, k = 0..N−1, is
//! observed (in the coordinate's own units). [`SeriesStats`] keeps, per
//! estimator, sums over whole series, so that series merge by addition and
//! a bootstrap over sequences resamples them. Series of different lengths
//! are accepted: each contributes the terms it has. With m_s the mean of
//! series s over all its points:
//!
//! * **lag-1 autocorrelation**, pooled over series, each centred on its own
//!   mean: r = Σ_s Σ_{k=0}^{N−2} (x_k − m_s)(x_{k+1} − m_s) /
//!   Σ_s Σ_{k=0}^{N−1} (x_k − m_s)² (dimensionless).
//! * **error-correction slope**: the pooled within-series least-squares
//!   slope of Δ_k = x_{k+1} − x_k on x_k, k = 0..N−2, each series with its
//!   own intercept: b = Σ_s Σ_k (x_k − a_s)(Δ_k − c_s) / Σ_s Σ_k (x_k − a_s)²,
//!   with a_s and c_s the series' means of x_k and Δ_k over k = 0..N−2
//!   (dimensionless; −1 for white noise, 0 for a random walk).
//! * **mean and variance** over all points of all series (variance with
//!   n − 1), through [`Moments`].
//! * **DFA1** (detrended fluctuation analysis, Peng et al. 1994): the profile
//!   Y_j = Σ_{i≤j} (x_i − m_s) is cut, for each window size n, into the
//!   ⌊N/n⌋ non-overlapping windows from the start; in each a least-squares
//!   line in the index is fitted to Y and F²_w(n) is the mean squared
//!   residual. Σ_w F²_w(n) and the window count are kept per n, and
//!   F(n) = sqrt(Σ F² / count) (units of x). The exponent α is the ordinary
//!   least-squares slope of ln F(n) on ln n over the window sizes whose F is
//!   defined and positive (0.5 for white noise, 1.5 for a random walk).
//!   Series shorter than a window size contribute no window to it.
//!
//! Every estimator is `None` when undefined (no data, zero denominator).
//! Merging adds the per-series sums in merge order (the moments merge by
//! Chan et al.'s rule), and [`SeriesStats::push_series`] is a merge of the
//! series' own accumulator, so the same series merged in the same order
//! give the same bits however they were grouped.

use crate::analysis::moments::Moments;

/// DFA1 window sizes (numbers of points) for series of `n` points:
/// log-spaced at quarter-octave steps (4 · 2^(j/4), rounded to the nearest
/// integer, duplicates removed) from 4 up to ⌊n/4⌋ inclusive; empty if
/// n < 16.
pub fn dfa_windows(n: usize) -> Vec<usize> {
    let mut out: Vec<usize> = (0..)
        .map(|j| (4.0 * 2f64.powf(j as f64 / 4.0)).round() as usize)
        .take_while(|w| *w <= n / 4)
        .collect();
    out.dedup();
    out
}

/// Numerator and denominator sums of a pooled ratio estimator.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct Ratio {
    num: f64,
    den: f64,
}

impl Ratio {
    fn add(&mut self, o: &Ratio) {
        self.num += o.num;
        self.den += o.den;
    }

    /// num/den, `None` when the denominator (a sum of squares) is zero.
    fn value(&self) -> Option<f64> {
        (self.den > 0.0).then(|| self.num / self.den)
    }
}

/// Sums of the estimators over whole series (sequences), merged by
/// addition, so a bootstrap over sequences resamples them. See the module
/// documentation for the definitions.
#[derive(Clone, Debug, PartialEq)]
pub struct SeriesStats {
    windows: Vec<usize>,
    series: u64,
    moments: Moments,
    lag: Ratio,
    slope: Ratio,
    /// Σ_w F²_w(n) per window size, in units of x squared.
    f2_sum: Vec<f64>,
    /// Number of windows per window size.
    f2_count: Vec<u64>,
}

impl SeriesStats {
    /// An empty accumulator for these DFA window sizes (numbers of points,
    /// e.g. [`dfa_windows`]). Panics on a window size below 3, whose line
    /// fit leaves no residual.
    pub fn new(windows: &[usize]) -> SeriesStats {
        assert!(
            windows.iter().all(|w| *w >= 3),
            "DFA window sizes must be at least 3, got {windows:?}"
        );
        SeriesStats {
            windows: windows.to_vec(),
            series: 0,
            moments: Moments::default(),
            lag: Ratio::default(),
            slope: Ratio::default(),
            f2_sum: vec![0.0; windows.len()],
            f2_count: vec![0; windows.len()],
        }
    }

    /// Add one whole sequence of observations (any length, an empty one
    /// counts as a series without data).
    pub fn push_series(&mut self, x: &[f64]) {
        let mut one = SeriesStats::new(&self.windows);
        one.series = 1;
        x.iter().for_each(|v| one.moments.push(*v));
        let m = one.moments.mean().unwrap_or(0.0);
        one.lag = lag_sums(x, m);
        one.slope = slope_sums(x);
        let profile = profile(x, m);
        for (i, w) in self.windows.iter().enumerate() {
            for win in profile.chunks_exact(*w) {
                one.f2_sum[i] += line_residual_ms(win);
                one.f2_count[i] += 1;
            }
        }
        self.merge(&one);
    }

    /// Merge another accumulator into this one. Panics if its window sizes
    /// differ.
    pub fn merge(&mut self, o: &SeriesStats) {
        assert_eq!(self.windows, o.windows, "merging different DFA windows");
        self.series += o.series;
        self.moments.merge(&o.moments);
        self.lag.add(&o.lag);
        self.slope.add(&o.slope);
        for (s, v) in self.f2_sum.iter_mut().zip(&o.f2_sum) {
            *s += v;
        }
        for (c, v) in self.f2_count.iter_mut().zip(&o.f2_count) {
            *c += v;
        }
    }

    /// Whether no series was pushed.
    #[cfg(test)]
    pub fn is_empty(&self) -> bool {
        self.series == 0
    }

    /// Number of series pushed.
    #[cfg(test)]
    pub fn series(&self) -> u64 {
        self.series
    }

    /// Pooled lag-1 autocorrelation r (dimensionless).
    pub fn lag1(&self) -> Option<f64> {
        self.lag.value()
    }

    /// Pooled within-series error-correction slope b of Δx on x
    /// (dimensionless).
    pub fn slope(&self) -> Option<f64> {
        self.slope.value()
    }

    /// Mean over all points of all series (units of x).
    #[cfg(test)]
    pub fn mean(&self) -> Option<f64> {
        self.moments.mean()
    }

    /// Variance over all points of all series with n − 1 (units of x
    /// squared).
    pub fn variance(&self) -> Option<f64> {
        self.moments.variance()
    }

    /// The DFA window sizes (numbers of points).
    #[cfg(test)]
    pub fn windows(&self) -> &[usize] {
        &self.windows
    }

    /// The DFA1 fluctuation F(n) per window size, in the order of
    /// [`SeriesStats::windows`] (units of x; `None` without a window).
    pub fn fluctuation(&self) -> Vec<Option<f64>> {
        self.f2_sum
            .iter()
            .zip(&self.f2_count)
            .map(|(s, c)| (*c > 0).then(|| (s / *c as f64).sqrt()))
            .collect()
    }

    /// The DFA1 exponent α (dimensionless).
    pub fn dfa_alpha(&self) -> Option<f64> {
        log_log_slope(&self.windows, &self.fluctuation())
    }
}

/// Lag-1 numerator and denominator of one series centred on `m`.
fn lag_sums(x: &[f64], m: f64) -> Ratio {
    let num = x.windows(2).map(|p| (p[0] - m) * (p[1] - m)).sum();
    let den = x.iter().map(|v| (v - m) * (v - m)).sum();
    Ratio { num, den }
}

/// Slope numerator and denominator of one series (zero below 2 points).
fn slope_sums(x: &[f64]) -> Ratio {
    if x.len() < 2 {
        return Ratio::default();
    }
    let m = (x.len() - 1) as f64;
    let a = x[..x.len() - 1].iter().sum::<f64>() / m;
    let c = x.windows(2).map(|p| p[1] - p[0]).sum::<f64>() / m;
    let mut r = Ratio::default();
    for p in x.windows(2) {
        let u = p[0] - a;
        r.num += u * (p[1] - p[0] - c);
        r.den += u * u;
    }
    r
}

/// The DFA profile Y_j = Σ_{i≤j} (x_i − m).
fn profile(x: &[f64], m: f64) -> Vec<f64> {
    x.iter()
        .scan(0.0, |y, v| {
            *y += v - m;
            Some(*y)
        })
        .collect()
}

/// Mean squared residual of the least-squares line through (t, y_t),
/// t = 0..len−1, from centred sums (len ≥ 3).
fn line_residual_ms(y: &[f64]) -> f64 {
    let n = y.len() as f64;
    let tc = (n - 1.0) / 2.0;
    let ym = y.iter().sum::<f64>() / n;
    let stt = n * (n * n - 1.0) / 12.0;
    let sty: f64 = y
        .iter()
        .enumerate()
        .map(|(t, v)| (t as f64 - tc) * (v - ym))
        .sum();
    let b = sty / stt;
    let rss: f64 = y
        .iter()
        .enumerate()
        .map(|(t, v)| {
            let r = v - ym - b * (t as f64 - tc);
            r * r
        })
        .sum();
    rss / n
}

/// The DFA exponent: the least-squares slope of ln F on ln n over the
/// window sizes whose F is defined and positive (`None` with fewer than 2
/// of them, or without spread in n).
pub(crate) fn log_log_slope(windows: &[usize], f: &[Option<f64>]) -> Option<f64> {
    let pts: Vec<(f64, f64)> = windows
        .iter()
        .zip(f)
        .filter_map(|(w, f)| f.filter(|f| *f > 0.0).map(|f| ((*w as f64).ln(), f.ln())))
        .collect();
    if pts.len() < 2 {
        return None;
    }
    let k = pts.len() as f64;
    let mx = pts.iter().map(|p| p.0).sum::<f64>() / k;
    let my = pts.iter().map(|p| p.1).sum::<f64>() / k;
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx) * (p.0 - mx)).sum();
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    (sxx > 0.0).then(|| sxy / sxx)
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha12Rng;

    /// Standard normal draws by Box–Muller from a seeded ChaCha12 stream.
    pub(crate) struct Normal(ChaCha12Rng);

    impl Normal {
        pub(crate) fn new(seed: u64) -> Normal {
            Normal(ChaCha12Rng::seed_from_u64(seed))
        }

        pub(crate) fn draw(&mut self) -> f64 {
            let u1 = 1.0 - self.0.random::<f64>();
            let u2 = self.0.random::<f64>();
            (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
        }
    }

    /// `s` series of `n` points: x_0 = x0 · z, x_{k+1} = φ x_k + z_k.
    fn ar1(seed: u64, s: usize, n: usize, phi: f64, x0: f64) -> SeriesStats {
        let mut g = Normal::new(seed);
        let mut st = SeriesStats::new(&dfa_windows(n));
        for _ in 0..s {
            let mut x = x0 * g.draw();
            let v: Vec<f64> = (0..n)
                .map(|_| {
                    let cur = x;
                    x = phi * x + g.draw();
                    cur
                })
                .collect();
            st.push_series(&v);
        }
        st
    }

    #[test]
    fn white_noise_has_alpha_one_half_and_no_memory() {
        let st = ar1(1, 40, 1000, 0.0, 1.0);
        let a = st.dfa_alpha().unwrap();
        assert!((a - 0.5).abs() < 0.05, "alpha {a}");
        let r = st.lag1().unwrap();
        assert!(r.abs() < 0.02, "lag1 {r}");
        let b = st.slope().unwrap();
        assert!((b + 1.0).abs() < 0.03, "slope {b}");
        assert_eq!(st.series(), 40);
    }

    #[test]
    fn random_walk_has_alpha_three_halves() {
        let st = ar1(2, 40, 1000, 1.0, 0.0);
        let a = st.dfa_alpha().unwrap();
        assert!((a - 1.5).abs() < 0.07, "alpha {a}");
        let r = st.lag1().unwrap();
        assert!(r > 0.98, "lag1 {r}");
    }

    #[test]
    fn stationary_ar1_recovers_phi_and_variance() {
        for (seed, phi) in [(3, 0.5), (4, -0.3)] {
            let var = 1.0 / (1.0 - phi * phi);
            let st = ar1(seed, 40, 1000, phi, var.sqrt());
            let r = st.lag1().unwrap();
            assert!((r - phi).abs() < 0.02, "phi {phi}: lag1 {r}");
            let b = st.slope().unwrap();
            assert!((b - (phi - 1.0)).abs() < 0.02, "phi {phi}: slope {b}");
            let v = st.variance().unwrap();
            assert!((v / var - 1.0).abs() < 0.05, "phi {phi}: var {v}");
        }
    }

    /// Direct two-pass sums over `xs`, straight from the definitions.
    fn direct(xs: &[Vec<f64>], w: usize) -> (f64, f64, f64) {
        let (mut ln, mut ld, mut sn, mut sd, mut f2, mut cnt) = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
        for x in xs {
            let n = x.len();
            let m = x.iter().sum::<f64>() / n as f64;
            ln += (0..n - 1).map(|k| (x[k] - m) * (x[k + 1] - m)).sum::<f64>();
            ld += x.iter().map(|v| (v - m).powi(2)).sum::<f64>();
            let a = x[..n - 1].iter().sum::<f64>() / (n - 1) as f64;
            let c = (0..n - 1).map(|k| x[k + 1] - x[k]).sum::<f64>() / (n - 1) as f64;
            sn += (0..n - 1)
                .map(|k| (x[k] - a) * (x[k + 1] - x[k] - c))
                .sum::<f64>();
            sd += x[..n - 1].iter().map(|v| (v - a).powi(2)).sum::<f64>();
            let y: Vec<f64> = (0..n)
                .map(|j| x[..=j].iter().sum::<f64>() - (j + 1) as f64 * m)
                .collect();
            for win in y.chunks_exact(w) {
                // Normal equations of the line fit in raw sums.
                let t: Vec<f64> = (0..w).map(|t| t as f64).collect();
                let (st, stt) = (t.iter().sum::<f64>(), t.iter().map(|t| t * t).sum::<f64>());
                let sy = win.iter().sum::<f64>();
                let sty = t.iter().zip(win).map(|(t, y)| t * y).sum::<f64>();
                let wf = w as f64;
                let b = (wf * sty - st * sy) / (wf * stt - st * st);
                let a0 = (sy - b * st) / wf;
                f2 += t
                    .iter()
                    .zip(win)
                    .map(|(t, y)| (y - a0 - b * t).powi(2))
                    .sum::<f64>()
                    / wf;
                cnt += 1.0;
            }
        }
        (ln / ld, sn / sd, (f2 / cnt).sqrt())
    }

    #[test]
    fn sums_match_the_definitions_for_unequal_lengths() {
        let mut g = Normal::new(5);
        let xs: Vec<Vec<f64>> = [7, 30, 3, 52]
            .iter()
            .map(|n| (0..*n).map(|k| 10.0 + 0.1 * k as f64 + g.draw()).collect())
            .collect();
        let mut st = SeriesStats::new(&[5, 8]);
        xs.iter().for_each(|x| st.push_series(x));
        let (lag, slope, f5) = direct(&xs, 5);
        let (.., f8) = direct(&xs, 8);
        assert!((st.lag1().unwrap() - lag).abs() < 1e-12);
        assert!((st.slope().unwrap() - slope).abs() < 1e-12);
        let f = st.fluctuation();
        assert!((f[0].unwrap() / f5 - 1.0).abs() < 1e-9, "{f:?} {f5}");
        assert!((f[1].unwrap() / f8 - 1.0).abs() < 1e-9, "{f:?} {f8}");
        assert_eq!(st.f2_count, vec![1 + 6 + 10, 3 + 6]);
        let all: Vec<f64> = xs.concat();
        let m = all.iter().sum::<f64>() / all.len() as f64;
        let v = all.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (all.len() - 1) as f64;
        assert!((st.mean().unwrap() - m).abs() < 1e-12);
        assert!((st.variance().unwrap() - v).abs() < 1e-12);
    }

    #[test]
    fn undefined_estimators_are_none() {
        let mut st = SeriesStats::new(&dfa_windows(64));
        assert!(st.is_empty());
        assert_eq!(
            (
                st.lag1(),
                st.slope(),
                st.mean(),
                st.variance(),
                st.dfa_alpha()
            ),
            (None, None, None, None, None)
        );
        st.push_series(&[]);
        st.push_series(&[2.0]);
        assert!(!st.is_empty());
        assert_eq!(st.series(), 2);
        assert_eq!((st.lag1(), st.slope(), st.mean()), (None, None, Some(2.0)));
        assert!(st.fluctuation().iter().all(Option::is_none));
        // A constant series has no spread: still undefined.
        st.push_series(&[2.0; 20]);
        assert_eq!((st.lag1(), st.slope(), st.dfa_alpha()), (None, None, None));
        assert_eq!(st.variance(), Some(0.0));
    }

    #[test]
    fn merging_per_series_accumulators_is_bit_identical_to_pushing() {
        let mut g = Normal::new(6);
        let w = dfa_windows(300);
        let xs: Vec<Vec<f64>> = [300, 1, 0, 17, 299, 64, 2]
            .iter()
            .map(|n| (0..*n).map(|_| 3.0 + g.draw()).collect())
            .collect();
        let mut pushed = SeriesStats::new(&w);
        let mut merged = SeriesStats::new(&w);
        for x in &xs {
            pushed.push_series(x);
            let mut one = SeriesStats::new(&w);
            one.push_series(x);
            merged.merge(&one);
        }
        assert_eq!(pushed, merged);
        assert_eq!(format!("{pushed:?}"), format!("{merged:?}"));
        assert_eq!(pushed.windows(), &w[..]);
    }

    #[test]
    fn dfa_windows_are_quarter_octaves_from_4_to_n_over_4() {
        let w = dfa_windows(1000);
        assert_eq!(w[..5], [4, 5, 6, 7, 8]);
        assert!(*w.last().unwrap() <= 250);
        assert!(w.windows(2).all(|p| p[0] < p[1]));
        assert_eq!(w.len(), 24);
        assert!(dfa_windows(15).is_empty());
        assert_eq!(dfa_windows(16), [4]);
    }
}
