//! Two coordinates of the same linearised loop, for statistics of a linear
//! combination of them (a goal component's error, e_j ≈ Σ_i σ_i u_i[j] y_i
//! over the normal coordinates y_i of a goal with m > 1 components).
//!
//! Coordinates a and b follow [`LinearModel`]s with gains γ_a, γ_b (φ = 1 −
//! γ) driven by noises whose cross-covariances are c_w = Cov(w_a, w_b) and
//! c_η = Cov(η_a, η_b) (process and execution noise independent of each
//! other and over trials). The innovations ξ = w − γη then have
//! Cov(ξ_a, ξ_b) = c_w + γ_aγ_b c_η =: c, and from x_0 = 0:
//!
//! * C_t := Cov(x_a,t, x_b,t) = φ_aφ_b C_{t−1} + c, C_0 = 0;
//! * for i < j: Cov(y_a,i, y_b,j) = φ_b^{j−i} C_i − γ_b φ_b^{j−1−i} c_η (x_a,i
//!   is independent of η_b,j for j ≥ i, and x_b,j holds −γ_b φ_b^{j−1−i} η_b,i),
//!   for i = j it is C_i + c_η, and symmetrically for i > j;
//! * stationary (both gains in (0, 2)): Cov(y_a, y_b) = c/(1 − φ_aφ_b) + c_η,
//!   1 − φ_aφ_b = γ_a + γ_b − γ_aγ_b.
//!
//! For a = b (the same model, c_w = σ_w², c_η = σ_η²) every number is the
//! one coordinate's of [`LinearModel::covariance`] and
//! [`LinearModel::stationary_variance`].

use super::LinearModel;

/// Two coordinates of one linearised loop and their noises'
/// cross-covariances (the coordinates' units multiplied).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CrossModel {
    /// Coordinate a (its gain and own variances).
    pub a: LinearModel,
    /// Coordinate b.
    pub b: LinearModel,
    /// c_w = Cov(w_a, w_b).
    pub process_cov: f64,
    /// c_η = Cov(η_a, η_b).
    pub execution_cov: f64,
}

impl CrossModel {
    /// c = c_w + γ_aγ_b c_η, the innovations' cross-covariance.
    fn innovation_cov(&self) -> f64 {
        self.process_cov + self.a.gain * self.b.gain * self.execution_cov
    }

    /// Stationary Cov(y_a, y_b); `None` when either coordinate has no
    /// stationary law ([`LinearModel::stationary_variance`]).
    pub fn stationary_covariance(&self) -> Option<f64> {
        self.a.stationary_variance()?;
        self.b.stationary_variance()?;
        let (ga, gb) = (self.a.gain, self.b.gain);
        let den = ga + gb - ga * gb;
        // den = 0 only for γ_a = γ_b = 0, where both have no process noise
        // (else no stationary law): x_a = x_b = 0.
        let cx = if den > 0.0 {
            self.innovation_cov() / den
        } else {
            0.0
        };
        Some(cx + self.execution_cov)
    }

    /// The exact n×n Cov(y_a,i, y_b,j) from x_0 = 0, row-major (row i of
    /// coordinate a, column j of b); any real gains (the summary needs only
    /// its trace and sum, [`CrossModel::trace_and_total`]).
    #[cfg(test)]
    pub fn covariance(&self, n: usize) -> Vec<f64> {
        let t = Terms::of(self, n);
        (0..n)
            .flat_map(|i| (0..n).map(move |j| (i, j)))
            .map(|(i, j)| t.at(i, j))
            .collect()
    }

    /// Σ_i Cov(y_a,i, y_b,i) and Σ_ij Cov(y_a,i, y_b,j) over n trials, in
    /// O(n) memory.
    fn trace_and_total(&self, n: usize) -> (f64, f64) {
        let t = Terms::of(self, n);
        let trace = (0..n).map(|i| t.at(i, i)).sum();
        let total = (0..n)
            .map(|i| (0..n).map(|j| t.at(i, j)).sum::<f64>())
            .sum();
        (trace, total)
    }
}

/// The powers of φ_a, φ_b and C_t for n trials, from which every entry of
/// the cross-covariance follows.
struct Terms {
    pa: Vec<f64>,
    pb: Vec<f64>,
    cx: Vec<f64>,
    ga: f64,
    gb: f64,
    e: f64,
}

impl Terms {
    fn of(x: &CrossModel, n: usize) -> Terms {
        let (fa, fb) = (1.0 - x.a.gain, 1.0 - x.b.gain);
        let powers = |phi: f64| -> Vec<f64> {
            std::iter::successors(Some(1.0), |p| Some(p * phi))
                .take(n)
                .collect()
        };
        let c = x.innovation_cov();
        Terms {
            pa: powers(fa),
            pb: powers(fb),
            cx: std::iter::successors(Some(0.0), |v| Some(fa * fb * v + c))
                .take(n)
                .collect(),
            ga: x.a.gain,
            gb: x.b.gain,
            e: x.execution_cov,
        }
    }

    /// Cov(y_a,i, y_b,j).
    fn at(&self, i: usize, j: usize) -> f64 {
        match i.cmp(&j) {
            std::cmp::Ordering::Equal => self.cx[i] + self.e,
            std::cmp::Ordering::Less => {
                self.pb[j - i] * self.cx[i] - self.gb * self.e * self.pb[j - 1 - i]
            }
            std::cmp::Ordering::Greater => {
                self.pa[i - j] * self.cx[j] - self.ga * self.e * self.pa[i - 1 - j]
            }
        }
    }
}

/// Statistics of z = Σ_a c_a y_a over coordinates of one loop, given the
/// model of every pair (`pairs[a][b]`, with `pairs[a][a]` the coordinate a
/// against itself).
pub struct Combination<'a> {
    /// The pair models, m x m.
    pub pairs: &'a [Vec<CrossModel>],
    /// The coefficients c_a (m).
    pub coefficients: &'a [f64],
}

impl Combination<'_> {
    /// Stationary Var z = Σ_ab c_a c_b Cov(y_a, y_b); `None` without a
    /// stationary law.
    pub fn stationary_variance(&self) -> Option<f64> {
        let mut v = 0.0;
        for (row, ca) in self.pairs.iter().zip(self.coefficients) {
            for (p, cb) in row.iter().zip(self.coefficients) {
                v += ca * cb * p.stationary_covariance()?;
            }
        }
        Some(v)
    }

    /// The exact expectation of the variance of z over all points of
    /// `sequences` series of `n` points (n − 1 denominator), the formula of
    /// [`LinearModel::expected`]'s variance, (S·tr Γ − 1ᵀΓ1/N)/(S·N − 1),
    /// with Γ = Σ_ab c_a c_b Γ_ab; `None` below two points.
    pub fn expected_variance(&self, n: usize, sequences: u64) -> Option<f64> {
        let points = sequences as f64 * n as f64;
        if points < 2.0 {
            return None;
        }
        let (mut trace, mut total) = (0.0, 0.0);
        for (row, ca) in self.pairs.iter().zip(self.coefficients) {
            for (p, cb) in row.iter().zip(self.coefficients) {
                let (t, s) = p.trace_and_total(n);
                trace += ca * cb * t;
                total += ca * cb * s;
            }
        }
        Some((sequences as f64 * trace - total / n as f64) / (points - 1.0))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn model(gain: f64, process_var: f64, execution_var: f64) -> LinearModel {
        LinearModel {
            gain,
            process_var,
            execution_var,
        }
    }

    #[test]
    fn a_coordinate_against_itself_is_the_one_coordinate_model() {
        for gain in [0.0, 0.5, 1.5] {
            for e in [0.0, 0.3] {
                let m = model(gain, 0.7, e);
                let x = CrossModel {
                    a: m,
                    b: m,
                    process_cov: 0.7,
                    execution_cov: e,
                };
                for (a, b) in x.covariance(9).iter().zip(m.covariance(9)) {
                    assert!((a - b).abs() < 1e-14, "{gain} {e}: {a} vs {b}");
                }
                match (x.stationary_covariance(), m.stationary_variance()) {
                    (Some(a), Some(b)) => assert!((a - b).abs() < 1e-14),
                    (a, b) => assert_eq!(a, b),
                }
            }
        }
    }

    /// The two coordinates' y over n trials as linear maps of 4n unit
    /// noises: w_a = z1, w_b = ρ_w z1 + √(1 − ρ_w²) z2 (scaled), and the
    /// execution noises alike from z3, z4.
    fn responses(ga: f64, gb: f64, rw: f64, re: f64, n: usize) -> [Vec<Vec<f64>>; 2] {
        let (sw, se) = ([1.0, 0.8], [0.6, 0.4]);
        let w = [[sw[0], 0.0], [sw[1] * rw, sw[1] * (1.0 - rw * rw).sqrt()]];
        let h = [[se[0], 0.0], [se[1] * re, se[1] * (1.0 - re * re).sqrt()]];
        let gains = [ga, gb];
        let mut out: [Vec<Vec<f64>>; 2] = [Vec::new(), Vec::new()];
        for (c, o) in out.iter_mut().enumerate() {
            // x as a row of 4n noise loadings: [z1, z2, z3, z4] per trial.
            let mut x = vec![0.0; 4 * n];
            for k in 0..n {
                let mut y = x.clone();
                y[4 * k + 2] += h[c][0];
                y[4 * k + 3] += h[c][1];
                for (xi, yi) in x.iter_mut().zip(&y) {
                    *xi -= gains[c] * yi;
                }
                x[4 * k] += w[c][0];
                x[4 * k + 1] += w[c][1];
                o.push(y);
            }
        }
        out
    }

    #[test]
    fn the_cross_covariance_matches_the_noise_expansion() {
        let n = 8;
        for (ga, gb) in [(0.5, 1.2), (1.5, 0.3), (0.0, 0.7)] {
            for (rw, re) in [(0.6, 0.0), (-0.4, 0.5)] {
                let [ya, yb] = responses(ga, gb, rw, re, n);
                let x = CrossModel {
                    a: model(ga, 1.0, 0.36),
                    b: model(gb, 0.64, 0.16),
                    process_cov: 0.8 * rw,
                    execution_cov: 0.24 * re,
                };
                let g = x.covariance(n);
                for i in 0..n {
                    for j in 0..n {
                        let want: f64 = ya[i].iter().zip(&yb[j]).map(|(p, q)| p * q).sum();
                        let got = g[i * n + j];
                        assert!(
                            (got - want).abs() < 1e-13,
                            "{ga} {gb} [{i},{j}]: {got} vs {want}"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn the_stationary_cross_covariance_is_the_limit_of_the_exact_one() {
        let x = CrossModel {
            a: model(0.5, 1.0, 0.36),
            b: model(1.2, 0.64, 0.16),
            process_cov: 0.3,
            execution_cov: -0.1,
        };
        let n = 120;
        let g = x.covariance(n);
        let s = x.stationary_covariance().unwrap();
        assert!((g[n * n - 1] - s).abs() < 1e-12, "{} vs {s}", g[n * n - 1]);
        // c/(γ_a + γ_b − γ_aγ_b) + c_η by hand: (0.3 − 0.06)/1.1 − 0.1.
        assert!((s - (0.24 / 1.1 - 0.1)).abs() < 1e-15);
        // A random walk has none.
        let walk = CrossModel {
            a: model(0.0, 1.0, 0.0),
            ..x
        };
        assert_eq!(walk.stationary_covariance(), None);
    }

    #[test]
    fn a_combination_of_one_coordinate_is_that_coordinates_variance() {
        let m = model(0.5, 0.7, 0.3);
        let x = CrossModel {
            a: m,
            b: m,
            process_cov: 0.7,
            execution_cov: 0.3,
        };
        let pairs = vec![vec![x]];
        let z = Combination {
            pairs: &pairs,
            coefficients: &[2.0],
        };
        let ex = m.expected(50, 4, &[]).variance.unwrap();
        assert!((z.expected_variance(50, 4).unwrap() - 4.0 * ex).abs() < 1e-12);
        let st = m.stationary_variance().unwrap();
        assert!((z.stationary_variance().unwrap() - 4.0 * st).abs() < 1e-12);
        assert_eq!(z.expected_variance(50, 0), None);
    }

    #[test]
    fn a_combination_of_two_coordinates_pools_the_summed_covariance() {
        let (a, b) = (model(0.5, 1.0, 0.36), model(1.2, 0.64, 0.16));
        let ab = CrossModel {
            a,
            b,
            process_cov: 0.3,
            execution_cov: -0.1,
        };
        let ba = CrossModel { a: b, b: a, ..ab };
        let own = |m: LinearModel| CrossModel {
            a: m,
            b: m,
            process_cov: m.process_var,
            execution_cov: m.execution_var,
        };
        let pairs = vec![vec![own(a), ab], vec![ba, own(b)]];
        let c = [0.7, -1.3];
        let z = Combination {
            pairs: &pairs,
            coefficients: &c,
        };
        let n = 30;
        let mut g = vec![0.0; n * n];
        for (row, ca) in pairs.iter().zip(&c) {
            for (p, cb) in row.iter().zip(&c) {
                for (x, y) in g.iter_mut().zip(p.covariance(n)) {
                    *x += ca * cb * y;
                }
            }
        }
        let want = super::super::expected_variance(&g, n, 5).unwrap();
        assert!((z.expected_variance(n, 5).unwrap() - want).abs() < 1e-12);
        // Γ_ba is Γ_ab transposed.
        let (gab, gba) = (ab.covariance(n), ba.covariance(n));
        for i in 0..n {
            for j in 0..n {
                assert!((gab[i * n + j] - gba[j * n + i]).abs() < 1e-15);
            }
        }
    }
}
