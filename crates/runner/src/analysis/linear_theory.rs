//! Predictions of the linear inter-trial error-correction model for the
//! estimators of [`crate::analysis::series`]: stationary (N → ∞) formulas,
//! and exact expectations for finite sequences.
//!
//! **The model** of one coordinate: x_0 = 0; y_k = x_k + η_k is executed
//! and observed; x_{k+1} = x_k − γ·y_k + w_k, with w_k and η_k independent,
//! zero-mean, of variances σ_w² (process) and σ_η² (execution, may be 0),
//! independent over k. γ is the correction gain in [0, 2). The estimators
//! are applied to y.
//!
//! **Stationary law.** With φ = 1 − γ, x is AR(1):
//! x_{k+1} = φ x_k + (w_k − γ η_k), innovation variance s² = σ_w² + γ²σ_η².
//! For 0 < γ < 2: Var x = s²/(1 − φ²) = s²/(γ(2 − γ)); Var y = Var x + σ_η²;
//! Cov(y_{k+1}, y_k) = φ Var x − γ σ_η²; the lag-1 autocorrelation is
//! ρ = Cov/Var y and the slope of Δy on y is ρ − 1. Without execution noise
//! ρ = 1 − γ, the slope is −γ and Var y = σ_w²/(γ(2 − γ)). For γ = 0, x is a
//! random walk without a stationary law; its pooled lag-1 estimate tends
//! to 1 (slope 0) as N → ∞, whatever the execution noise, since the walk's
//! growing variance swamps it (if also σ_w² = 0, y = η is white: ρ = 0).
//!
//! **Finite N, exact.** From x_0 = 0:
//! Cov(x_i, x_j) = φ^{|i−j|} s² Σ_{m=0}^{min(i,j)−1} φ^{2m};
//! Cov(x_i, η_j) = −γ σ_η² φ^{i−1−j} for i > j, else 0;
//! Cov(y_i, y_j) = Cov(x_i, x_j) + Cov(x_i, η_j) + Cov(η_i, x_j) + [i = j] σ_η².
//! This holds for every real γ (φ = 1 and φ < 0 included); it is computed
//! by the recursion Var x_{i+1} = φ² Var x_i + s² and powers of φ.
//!
//! **Expected estimates.** Each estimator is a ratio of two quadratic forms
//! yᵀAy / yᵀBy per series (centring on the series mean, the intercepts and
//! the DFA detrending are linear maps), pooled over S independent series as
//! Σ yᵀAy / Σ yᵀBy. [`LinearModel::expected`] gives E\[num\]/E\[den\] with
//! E\[yᵀAy\] = tr(AΓ), accurate to O(1/(S·N)). The pooled variance over all
//! S·N points is a quadratic form over a constant, so its expectation is
//! exact: (S·tr Γ − 1ᵀΓ1/N)/(S·N − 1) (cross-series covariances vanish).
//! DFA1: the detrended residual of a window's profile is (I − H)·C·y_w, with
//! C the n×n lower-triangular matrix of ones and H the hat matrix of the
//! columns [1, j]; the series-mean term and the profile's starting value
//! are linear in j and removed by the detrending. So
//! E\[F²_w(n)\] = tr(Q Γ_w)/n with Q = Cᵀ(I − H)C, Γ_w the block of Γ of the
//! window (not stationary, as x_0 = 0), averaged over the window positions;
//! the expected F(n) is sqrt(E\[F²\]) and the expected α is the same fit of
//! ln F on ln n as the estimator's. Cost: O(N²) for Γ and the ratios, and
//! O(N·n) per window size n.

use crate::analysis::series::log_log_slope;

mod cross;
pub use cross::{Combination, CrossModel};

/// One coordinate's linear model: correction gain γ (dimensionless) and the
/// process and execution noise variances σ_w², σ_η² (the coordinate's units
/// squared).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LinearModel {
    /// Correction gain γ, dimensionless, in [0, 2) for a stable model.
    pub gain: f64,
    /// Process noise variance σ_w² (units squared).
    pub process_var: f64,
    /// Execution noise variance σ_η² (units squared), may be 0.
    pub execution_var: f64,
}

/// Expected values of the [`crate::analysis::series::SeriesStats`]
/// estimators for `sequences` series of `n` points of a [`LinearModel`]:
/// each a ratio of the exact expectations of its numerator and denominator,
/// accurate to O(1/(S·N)). `None` where the estimator is undefined.
#[derive(Clone, Debug, PartialEq)]
pub struct Expected {
    /// Pooled lag-1 autocorrelation of y (dimensionless).
    pub lag1: Option<f64>,
    /// Pooled error-correction slope of Δy on y (dimensionless).
    pub slope: Option<f64>,
    /// Variance of y over all points, with n − 1 (units squared; exact).
    pub variance: Option<f64>,
    /// DFA1 F(n) = sqrt(E\[F²(n)\]) per window size (units; E\[F²\] exact).
    pub fluctuation: Vec<Option<f64>>,
    /// DFA1 α fitted to `fluctuation` (dimensionless).
    pub dfa_alpha: Option<f64>,
}

impl Expected {
    /// Every estimate undefined, for `windows` DFA window sizes.
    fn undefined(windows: usize) -> Expected {
        Expected {
            lag1: None,
            slope: None,
            variance: None,
            fluctuation: vec![None; windows],
            dfa_alpha: None,
        }
    }
}

impl LinearModel {
    /// φ = 1 − γ, the AR(1) coefficient of x (dimensionless).
    fn phi(&self) -> f64 {
        1.0 - self.gain
    }

    /// Innovation variance s² = σ_w² + γ²σ_η² of x (units squared).
    fn innovation_var(&self) -> f64 {
        self.process_var + self.gain * self.gain * self.execution_var
    }

    /// Stationary Var x (units squared): s²/(γ(2 − γ)) for 0 < γ < 2, 0 for
    /// γ = 0 without process noise, `None` otherwise.
    fn stationary_x_var(&self) -> Option<f64> {
        let g = self.gain;
        if g > 0.0 && g < 2.0 {
            Some(self.innovation_var() / (g * (2.0 - g)))
        } else if g == 0.0 && self.process_var == 0.0 {
            Some(0.0)
        } else {
            None
        }
    }

    /// lim N → ∞ of the pooled lag-1 autocorrelation of y (dimensionless):
    /// ρ = (φ Var x − γσ_η²)/Var y for 0 < γ < 2; 1 for the random walk
    /// γ = 0 with process noise; `None` for γ outside [0, 2) or without any
    /// noise.
    pub fn stationary_lag1(&self) -> Option<f64> {
        if !(0.0..2.0).contains(&self.gain) {
            return None;
        }
        let Some(vx) = self.stationary_x_var() else {
            return Some(1.0);
        };
        let vy = vx + self.execution_var;
        (vy > 0.0).then(|| (self.phi() * vx - self.gain * self.execution_var) / vy)
    }

    /// lim N → ∞ of the error-correction slope of Δy on y (dimensionless):
    /// [`LinearModel::stationary_lag1`] − 1.
    pub fn stationary_slope(&self) -> Option<f64> {
        self.stationary_lag1().map(|r| r - 1.0)
    }

    /// Stationary Var y = Var x + σ_η² (units squared); `None` without a
    /// stationary law (γ = 0 with process noise, or γ outside [0, 2)).
    pub fn stationary_variance(&self) -> Option<f64> {
        self.stationary_x_var().map(|v| v + self.execution_var)
    }

    /// The exact n×n covariance of y_0..y_{n−1} from x_0 = 0, row-major
    /// (units squared); any real gain.
    pub fn covariance(&self, n: usize) -> Vec<f64> {
        let (phi, e, gain) = (self.phi(), self.execution_var, self.gain);
        let pw: Vec<f64> = std::iter::successors(Some(1.0), |p| Some(p * phi))
            .take(n)
            .collect();
        let vx: Vec<f64> =
            std::iter::successors(Some(0.0), |v| Some(phi * phi * v + self.innovation_var()))
                .take(n)
                .collect();
        let mut g = Vec::with_capacity(n * n);
        for i in 0..n {
            for j in 0..n {
                let (a, b) = (i.min(j), i.max(j));
                // Cov(x_a, x_b) + Cov(η_a, x_b); Cov(x_a, η_b) = 0 for a < b.
                g.push(if a == b {
                    vx[a] + e
                } else {
                    pw[b - a] * vx[a] - gain * e * pw[b - 1 - a]
                });
            }
        }
        g
    }

    /// Expected [`crate::analysis::series::SeriesStats`] estimates for
    /// `sequences` series of `n` points of this model, with DFA window
    /// sizes `windows` (numbers of points, at least 3 as for
    /// [`crate::analysis::series::SeriesStats::new`]). All `None` without
    /// sequences or points.
    pub fn expected(&self, n: usize, sequences: u64, windows: &[usize]) -> Expected {
        assert!(
            windows.iter().all(|w| *w >= 3),
            "DFA window sizes must be at least 3, got {windows:?}"
        );
        if sequences == 0 || n == 0 {
            return Expected::undefined(windows.len());
        }
        let g = self.covariance(n);
        let fluctuation: Vec<Option<f64>> = windows
            .iter()
            .map(|w| expected_f2(&g, n, *w).map(f64::sqrt))
            .collect();
        Expected {
            lag1: expected_lag1(&g, n),
            slope: expected_slope(&g, n),
            variance: expected_variance(&g, n, sequences),
            dfa_alpha: log_log_slope(windows, &fluctuation),
            fluctuation,
        }
    }
}

/// num/den, `None` when the denominator is not positive.
fn ratio(num: f64, den: f64) -> Option<f64> {
    (den > 0.0).then(|| num / den)
}

/// E\[Σ (y_k − m)(y_{k+1} − m)\] / E\[Σ (y_k − m)²\] with m the series mean:
/// the centred covariance is Γ_ij − r_i − r_j + r̄ with r the row means.
fn expected_lag1(g: &[f64], n: usize) -> Option<f64> {
    let r: Vec<f64> = g
        .chunks(n)
        .map(|row| row.iter().sum::<f64>() / n as f64)
        .collect();
    let rm = r.iter().sum::<f64>() / n as f64;
    let den: f64 = (0..n).map(|k| g[k * n + k] - 2.0 * r[k] + rm).sum();
    let num: f64 = (1..n)
        .map(|k| g[(k - 1) * n + k] - r[k - 1] - r[k] + rm)
        .sum();
    ratio(num, den)
}

/// The slope's expected numerator and denominator over k = 0..M−1,
/// M = n − 1: Σ Cov(y_k, Δ_k) − (1/M) Σ_{k,l} Cov(y_k, Δ_l), where the
/// double sum telescopes to Σ_k (Γ_{k,M} − Γ_{k,0}), over
/// Σ Var y_k − (1/M) Σ_{k,l} Γ_kl.
fn expected_slope(g: &[f64], n: usize) -> Option<f64> {
    let m = n.checked_sub(1).filter(|m| *m > 0)?;
    let mf = m as f64;
    let cross: f64 = (0..m).map(|k| g[k * n + m] - g[k * n]).sum();
    let num = (0..m).map(|k| g[k * n + k + 1] - g[k * n + k]).sum::<f64>() - cross / mf;
    let block: f64 = (0..m)
        .map(|k| g[k * n..k * n + m].iter().sum::<f64>())
        .sum();
    let den = (0..m).map(|k| g[k * n + k]).sum::<f64>() - block / mf;
    ratio(num, den)
}

/// (S·tr Γ − 1ᵀΓ1/N)/(S·N − 1), `None` below two points.
fn expected_variance(g: &[f64], n: usize, sequences: u64) -> Option<f64> {
    let points = sequences as f64 * n as f64;
    let trace: f64 = (0..n).map(|k| g[k * n + k]).sum();
    let total: f64 = g.iter().sum();
    (points >= 2.0).then(|| (sequences as f64 * trace - total / n as f64) / (points - 1.0))
}

/// Q = Cᵀ(I − H)C for windows of `w` points, row-major:
/// Q_ij = (w − max(i, j)) − a_i a_j − b_i b_j, where a and b are the suffix
/// sums of the orthonormal basis 1/√w, (t − t̄)/√Stt of the fitted lines.
fn detrend_form(w: usize) -> Vec<f64> {
    let wf = w as f64;
    let tc = (wf - 1.0) / 2.0;
    let stt = wf * (wf * wf - 1.0) / 12.0;
    let mut a = vec![0.0; w];
    let mut b = vec![0.0; w];
    let (mut sa, mut sb) = (0.0, 0.0);
    for t in (0..w).rev() {
        sa += 1.0 / wf.sqrt();
        sb += (t as f64 - tc) / stt.sqrt();
        a[t] = sa;
        b[t] = sb;
    }
    let mut q = vec![0.0; w * w];
    for i in 0..w {
        for j in 0..w {
            q[i * w + j] = (w - i.max(j)) as f64 - a[i] * a[j] - b[i] * b[j];
        }
    }
    q
}

/// E\[F²(w)\] averaged over the ⌊n/w⌋ windows: tr(Q Γ_w)/w per window
/// (`None` without a window).
fn expected_f2(g: &[f64], n: usize, w: usize) -> Option<f64> {
    let count = n / w;
    if count == 0 {
        return None;
    }
    let q = detrend_form(w);
    let mut sum = 0.0;
    for t0 in (0..count).map(|p| p * w) {
        for (i, qrow) in q.chunks(w).enumerate() {
            let grow = &g[(t0 + i) * n + t0..(t0 + i) * n + t0 + w];
            sum += qrow.iter().zip(grow).map(|(a, b)| a * b).sum::<f64>();
        }
    }
    Some(sum / (count * w) as f64)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::series::tests::Normal;
    use crate::analysis::series::{dfa_windows, SeriesStats};

    fn model(gain: f64, execution_var: f64) -> LinearModel {
        LinearModel {
            gain,
            process_var: 0.7,
            execution_var,
        }
    }

    /// Γ = Σ_c (√var_c M e_c)(√var_c M e_c)ᵀ, the covariance of y = M z.
    fn covariance_by_expansion(m: &LinearModel, n: usize) -> Vec<f64> {
        let cols = noise_columns(m, n);
        let mut g = vec![0.0; n * n];
        for i in 0..n {
            for j in 0..n {
                g[i * n + j] = cols.iter().map(|c| c[i] * c[j]).sum();
            }
        }
        g
    }

    #[test]
    fn covariance_matches_the_noise_expansion() {
        for gain in [0.0, 0.5, 1.5] {
            for e in [0.0, 0.3] {
                let m = model(gain, e);
                let (got, want) = (m.covariance(7), covariance_by_expansion(&m, 7));
                for (a, b) in got.iter().zip(&want) {
                    assert!((a - b).abs() < 1e-12, "gain {gain} e {e}: {a} vs {b}");
                }
            }
        }
    }

    /// The columns √var_c · M e_c of y = M z: E\[yᵀAy\] = Σ_c var_c (M e_c)ᵀA(M e_c).
    fn noise_columns(m: &LinearModel, n: usize) -> Vec<Vec<f64>> {
        let (sw, se) = (m.process_var.sqrt(), m.execution_var.sqrt());
        let mut x = vec![0.0; 2 * n];
        let mut rows = Vec::new();
        for k in 0..n {
            let mut y = x.clone();
            y[n + k] += 1.0;
            for (xi, yi) in x.iter_mut().zip(&y) {
                *xi -= m.gain * yi;
            }
            x[k] += 1.0;
            rows.push(y);
        }
        (0..2 * n)
            .map(|c| {
                let s = if c < n { sw } else { se };
                rows.iter().map(|r| s * r[c]).collect()
            })
            .collect()
    }

    #[test]
    fn expected_ratios_are_the_estimators_on_the_noise_columns() {
        // Pooling the estimator's sums over the columns gives exactly the
        // expected numerators and denominators (F² divided by the 2n columns).
        let (n, w) = (60, [4, 5, 8, 15, 60, 61]);
        for gain in [0.0, 0.5, 1.5] {
            for e in [0.0, 0.3] {
                let m = model(gain, e);
                let cols = noise_columns(&m, n);
                let mut st = SeriesStats::new(&w);
                cols.iter().for_each(|c| st.push_series(c));
                let ex = m.expected(n, 5, &w);
                let close =
                    |a: Option<f64>, b: Option<f64>| (a.unwrap() - b.unwrap()).abs() < 1e-12;
                assert!(close(ex.lag1, st.lag1()), "{gain} {e}: {ex:?}");
                assert!(close(ex.slope, st.slope()), "{gain} {e}: {ex:?}");
                let scale = ((2 * n) as f64).sqrt();
                for (a, b) in ex.fluctuation.iter().zip(st.fluctuation()) {
                    assert_eq!(a.is_some(), b.is_some());
                    if let (Some(a), Some(b)) = (a, b) {
                        assert!((a / (b * scale) - 1.0).abs() < 1e-10, "{gain} {e}: {a} {b}");
                    }
                }
            }
        }
    }

    #[test]
    fn expected_variance_is_exact_over_all_points() {
        // S series stacked: E[variance] = Σ over the noise columns of the
        // S·n-point vectors (one series' block filled) of their variance.
        let (n, s) = (6, 3);
        for gain in [0.0, 0.5, 1.5] {
            for e in [0.0, 0.3] {
                let m = model(gain, e);
                let mut want = 0.0;
                for col in noise_columns(&m, n) {
                    for block in 0..s {
                        let mut v = vec![0.0; n * s];
                        v[block * n..(block + 1) * n].copy_from_slice(&col);
                        let mut mo = crate::analysis::moments::Moments::default();
                        v.iter().for_each(|x| mo.push(*x));
                        want += mo.variance().unwrap();
                    }
                }
                let got = m.expected(n, s as u64, &[]).variance.unwrap();
                assert!((got - want).abs() < 1e-12, "{gain} {e}: {got} vs {want}");
            }
        }
    }

    #[test]
    fn stationary_formulas() {
        let m = LinearModel {
            gain: 0.5,
            process_var: 1.5,
            execution_var: 0.0,
        };
        assert!((m.stationary_lag1().unwrap() - 0.5).abs() < 1e-15);
        assert!((m.stationary_slope().unwrap() + 0.5).abs() < 1e-15);
        assert!((m.stationary_variance().unwrap() - 2.0).abs() < 1e-15);
        let rw = model(0.0, 0.3);
        assert_eq!(
            (
                rw.stationary_lag1(),
                rw.stationary_slope(),
                rw.stationary_variance()
            ),
            (Some(1.0), Some(0.0), None)
        );
        assert_eq!(model(2.0, 0.3).stationary_lag1(), None);
        // The exact covariance settles to the stationary one.
        for gain in [0.5, 1.0, 1.5] {
            let m = model(gain, 0.3);
            let n = 200;
            let g = m.covariance(n);
            let (v, c) = (g[n * n - 1], g[n * n - 2]);
            assert!((v - m.stationary_variance().unwrap()).abs() < 1e-12);
            assert!((c / v - m.stationary_lag1().unwrap()).abs() < 1e-12);
        }
    }

    #[test]
    fn expected_tends_to_the_stationary_values() {
        let n = 2000;
        for gain in [0.5, 1.0, 1.5] {
            for e in [0.0, 0.5] {
                let m = model(gain, e);
                let ex = m.expected(n, 10, &[]);
                let (r, b) = (ex.lag1.unwrap(), ex.slope.unwrap());
                let tol = 3.0 / n as f64;
                assert!(
                    (r - m.stationary_lag1().unwrap()).abs() < tol,
                    "{gain} {e}: {r}"
                );
                assert!(
                    (b - m.stationary_slope().unwrap()).abs() < tol,
                    "{gain} {e}: {b}"
                );
            }
        }
    }

    #[test]
    fn expected_dfa_alpha_of_random_walk_and_white_noise() {
        let w = dfa_windows(1000);
        let rw = model(0.0, 0.0).expected(1000, 40, &w).dfa_alpha.unwrap();
        assert!((rw - 1.5).abs() < 0.05, "random walk alpha {rw}");
        let white = model(1.0, 0.0).expected(1000, 40, &w).dfa_alpha.unwrap();
        assert!((white - 0.5).abs() < 0.05, "white alpha {white}");
    }

    #[test]
    fn expected_without_data_is_none() {
        let none = Expected::undefined(2);
        assert_eq!(none.fluctuation, vec![None, None]);
        assert_eq!(model(0.5, 0.3).expected(100, 0, &[4, 8]), none);
        assert_eq!(model(0.5, 0.3).expected(0, 3, &[4, 8]), none);
        let one = model(0.5, 0.3).expected(1, 1, &[4]);
        assert_eq!((one.lag1, one.slope, one.variance), (None, None, None));
        assert_eq!(one.fluctuation, vec![None]);
    }

    /// One simulated series of `n` observed y.
    fn simulate(m: &LinearModel, n: usize, g: &mut Normal) -> Vec<f64> {
        let (sw, se) = (m.process_var.sqrt(), m.execution_var.sqrt());
        let mut x = 0.0;
        (0..n)
            .map(|_| {
                let y = x + se * g.draw();
                x = x - m.gain * y + sw * g.draw();
                y
            })
            .collect()
    }

    /// The estimates compared with theory: lag-1, slope, variance, F(n).
    fn estimates(st: &SeriesStats) -> Vec<f64> {
        let mut v = vec![
            st.lag1().unwrap(),
            st.slope().unwrap(),
            st.variance().unwrap(),
        ];
        v.extend(st.fluctuation().iter().map(|f| f.unwrap()));
        v
    }

    #[test]
    fn expected_matches_a_monte_carlo_of_the_model() {
        let (n, groups, per) = (200, 20, 100);
        let w = dfa_windows(n);
        let mut g = Normal::new(11);
        for gain in [0.05, 0.5, 1.0, 1.5] {
            for e in [0.0, 0.5] {
                let m = LinearModel {
                    gain,
                    process_var: 1.0,
                    execution_var: e,
                };
                let mut all = SeriesStats::new(&w);
                let mut per_group = Vec::new();
                for _ in 0..groups {
                    let mut st = SeriesStats::new(&w);
                    (0..per).for_each(|_| st.push_series(&simulate(&m, n, &mut g)));
                    all.merge(&st);
                    per_group.push(estimates(&st));
                }
                let ex = m.expected(n, all.series(), &w);
                let mut want = vec![ex.lag1.unwrap(), ex.slope.unwrap(), ex.variance.unwrap()];
                want.extend(ex.fluctuation.iter().map(|f| f.unwrap()));
                for (i, (mc, th)) in estimates(&all).iter().zip(&want).enumerate() {
                    let vals: Vec<f64> = per_group.iter().map(|v| v[i]).collect();
                    let mean = vals.iter().sum::<f64>() / groups as f64;
                    let sd = (vals.iter().map(|v| (v - mean).powi(2)).sum::<f64>()
                        / (groups - 1) as f64)
                        .sqrt();
                    let se = sd / (groups as f64).sqrt();
                    assert!(
                        (mc - th).abs() < 4.0 * se,
                        "gain {gain} e {e} estimate {i}: MC {mc} ± {se}, theory {th}"
                    );
                }
            }
        }
    }

    /// Timing of the brief's reference case; run with
    /// `cargo test --release -p airgem-runner --lib expected_timing -- --ignored --nocapture`.
    #[test]
    #[ignore]
    fn expected_timing() {
        let w = dfa_windows(1000);
        let t = std::time::Instant::now();
        let ex = model(0.5, 0.3).expected(1000, 40, &w);
        println!(
            "expected(1000, 40, {} windows): {:?}, alpha {:?}",
            w.len(),
            t.elapsed(),
            ex.dfa_alpha
        );
    }
}
