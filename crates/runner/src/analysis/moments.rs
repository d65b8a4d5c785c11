//! Mergeable one-pass accumulators: counts, mean and sum of squared
//! deviations by Welford's update, and Chan et al.'s pairwise merge, for
//! scalars and for vectors (co-moments). Merging in a fixed order gives
//! the same bits however the data were split, as long as the split is the
//! same; summaries therefore always merge part by part in part order.

/// Count, mean and the sums of 2nd, 3rd and 4th powers of deviations of a
/// stream of numbers (Pébay's one-pass formulas, which also merge).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Moments {
    n: u64,
    mean: f64,
    m2: f64,
    m3: f64,
    m4: f64,
}

impl Moments {
    /// Add one value.
    pub fn push(&mut self, x: f64) {
        let n1 = self.n as f64;
        self.n += 1;
        let n = self.n as f64;
        let d = x - self.mean;
        let dn = d / n;
        let dn2 = dn * dn;
        let t = d * dn * n1;
        self.mean += dn;
        self.m4 += t * dn2 * (n * n - 3.0 * n + 3.0) + 6.0 * dn2 * self.m2 - 4.0 * dn * self.m3;
        self.m3 += t * dn * (n - 2.0) - 3.0 * dn * self.m2;
        self.m2 += t;
    }

    /// Merge another accumulator into this one.
    pub fn merge(&mut self, o: &Moments) {
        if o.n == 0 {
            return;
        }
        if self.n == 0 {
            *self = *o;
            return;
        }
        let (na, nb) = (self.n as f64, o.n as f64);
        let n = na + nb;
        let d = o.mean - self.mean;
        let d2 = d * d;
        let m4 = self.m4
            + o.m4
            + d2 * d2 * na * nb * (na * na - na * nb + nb * nb) / (n * n * n)
            + 6.0 * d2 * (na * na * o.m2 + nb * nb * self.m2) / (n * n)
            + 4.0 * d * (na * o.m3 - nb * self.m3) / n;
        let m3 = self.m3
            + o.m3
            + d2 * d * na * nb * (na - nb) / (n * n)
            + 3.0 * d * (na * o.m2 - nb * self.m2) / n;
        self.m2 += o.m2 + d2 * (na * nb / n);
        self.m3 = m3;
        self.m4 = m4;
        self.mean += d * (nb / n);
        self.n += o.n;
    }

    /// Number of values.
    pub fn count(&self) -> u64 {
        self.n
    }

    /// Sample mean (`None` without values).
    pub fn mean(&self) -> Option<f64> {
        (self.n > 0).then_some(self.mean)
    }

    /// Sample variance with n − 1 (`None` below two values).
    pub fn variance(&self) -> Option<f64> {
        (self.n > 1).then(|| self.m2 / (self.n - 1) as f64)
    }

    /// Sample standard deviation with n − 1 (`None` below two values).
    pub fn std(&self) -> Option<f64> {
        self.variance().map(f64::sqrt)
    }

    /// Fourth central moment m4/n (`None` without values).
    pub fn central4(&self) -> Option<f64> {
        (self.n > 0).then(|| self.m4 / self.n as f64)
    }

    /// Large-sample `z`-interval of the mean, x̄ ± z s/√n (`None` below two
    /// values).
    pub fn mean_interval(&self, z: f64) -> Option<(f64, f64)> {
        let (m, v) = (self.mean()?, self.variance()?);
        let h = z * (v / self.count() as f64).sqrt();
        Some((m - h, m + h))
    }

    /// Large-sample `z`-interval of the variance from the fourth moment, on
    /// the log scale (where a sample variance is nearly symmetric):
    /// s² · exp(±z·se/s²) with se² = (m̂4 − s⁴(n−3)/(n−1))/n (`None` below
    /// four values or without spread).
    pub fn variance_interval(&self, z: f64) -> Option<(f64, f64)> {
        if self.n < 4 {
            return None;
        }
        let n = self.n as f64;
        let s2 = self.variance().filter(|v| *v > 0.0)?;
        let se = ((self.central4()? - s2 * s2 * (n - 3.0) / (n - 1.0)) / n)
            .max(0.0)
            .sqrt();
        let h = (z * se / s2).exp();
        Some((s2 / h, s2 * h))
    }

    /// The same interval for the standard deviation (square roots of the
    /// variance interval's ends).
    pub fn std_interval(&self, z: f64) -> Option<(f64, f64)> {
        self.variance_interval(z).map(|(a, b)| (a.sqrt(), b.sqrt()))
    }
}

/// Count, mean vector and co-moment matrix (sum of outer products of
/// deviations from the mean) of a stream of k-vectors.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct CoMoments {
    n: u64,
    mean: Vec<f64>,
    /// Row-major k x k.
    c: Vec<f64>,
}

impl CoMoments {
    /// An empty accumulator of k-vectors.
    pub fn new(k: usize) -> CoMoments {
        CoMoments {
            n: 0,
            mean: vec![0.0; k],
            c: vec![0.0; k * k],
        }
    }

    /// Dimension k.
    pub fn dim(&self) -> usize {
        self.mean.len()
    }

    /// Add one vector (of length k).
    pub fn push(&mut self, x: &[f64]) {
        let k = self.dim();
        self.n += 1;
        let nf = self.n as f64;
        let d: Vec<f64> = x.iter().zip(&self.mean).map(|(a, m)| a - m).collect();
        for (m, di) in self.mean.iter_mut().zip(&d) {
            *m += di / nf;
        }
        // C += d (x - mean_new)^T, the symmetric Welford update.
        for (row, di) in self.c.chunks_mut(k).zip(&d) {
            for ((c, xj), mj) in row.iter_mut().zip(x).zip(&self.mean) {
                *c += di * (xj - mj);
            }
        }
    }

    /// Merge another accumulator of the same dimension into this one.
    pub fn merge(&mut self, o: &CoMoments) {
        if o.n == 0 {
            return;
        }
        if self.n == 0 {
            *self = o.clone();
            return;
        }
        let k = self.dim();
        let (na, nb) = (self.n as f64, o.n as f64);
        let n = na + nb;
        let d: Vec<f64> = o.mean.iter().zip(&self.mean).map(|(b, a)| b - a).collect();
        let w = na * nb / n;
        for i in 0..k {
            for j in 0..k {
                self.c[i * k + j] += o.c[i * k + j] + d[i] * d[j] * w;
            }
        }
        for (m, di) in self.mean.iter_mut().zip(&d) {
            *m += di * (nb / n);
        }
        self.n += o.n;
    }

    /// Number of vectors.
    pub fn count(&self) -> u64 {
        self.n
    }

    /// The mean vector (zeros without vectors).
    pub fn mean(&self) -> &[f64] {
        &self.mean
    }

    /// Co-moment entry (i, j): the sum over vectors of (x_i − mean_i)(x_j − mean_j).
    pub fn comoment(&self, i: usize, j: usize) -> f64 {
        self.c[i * self.dim() + j]
    }

    /// vᵀ C v for the co-moment matrix C.
    pub fn quadratic_form(&self, v: &[f64]) -> f64 {
        let k = self.dim();
        let mut s = 0.0;
        for i in 0..k {
            for j in 0..k {
                s += v[i] * self.c[i * k + j] * v[j];
            }
        }
        s
    }

    /// Trace of the co-moment matrix.
    pub fn trace(&self) -> f64 {
        (0..self.dim()).map(|i| self.comoment(i, i)).sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn data() -> Vec<f64> {
        (0..1000)
            .map(|i| 1e6 + ((i * 7919) % 1009) as f64 * 1e-3)
            .collect()
    }

    #[test]
    fn welford_matches_two_pass_and_merges_in_any_split() {
        let v = data();
        let n = v.len() as f64;
        let mean = v.iter().sum::<f64>() / n;
        let var = v.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / (n - 1.0);
        let mut all = Moments::default();
        v.iter().for_each(|x| all.push(*x));
        assert!((all.mean().unwrap() - mean).abs() <= 1e-15 * mean);
        assert!((all.variance().unwrap() - var).abs() <= 1e-10 * var);
        for split in [1, 17, 500, 999] {
            let (a, b) = v.split_at(split);
            let mut ma = Moments::default();
            let mut mb = Moments::default();
            a.iter().for_each(|x| ma.push(*x));
            b.iter().for_each(|x| mb.push(*x));
            ma.merge(&mb);
            assert_eq!(ma.count(), 1000);
            assert!(
                (ma.variance().unwrap() - var).abs() <= 1e-10 * var,
                "split {split}"
            );
        }
        assert_eq!(Moments::default().std(), None);
    }

    #[test]
    fn fourth_moment_matches_two_pass_and_merges() {
        let v = data();
        let n = v.len() as f64;
        let mean = v.iter().sum::<f64>() / n;
        let m3 = v.iter().map(|x| (x - mean).powi(3)).sum::<f64>() / n;
        let m4 = v.iter().map(|x| (x - mean).powi(4)).sum::<f64>() / n;
        let (mut a, mut b) = (Moments::default(), Moments::default());
        v[..333].iter().for_each(|x| a.push(*x));
        v[333..].iter().for_each(|x| b.push(*x));
        a.merge(&b);
        assert!((a.central4().unwrap() - m4).abs() <= 1e-8 * m4);
        assert!((a.m3 / n - m3).abs() <= 1e-6 * m4.sqrt() * m4.sqrt().sqrt());
        // A symmetric two-point distribution has kurtosis 1, so Var(s²) is
        // nearly zero; a uniform one has Var(s²) = (9/5 − 1)σ⁴/n.
        let mut two = Moments::default();
        (0..1000).for_each(|i| two.push(if i % 2 == 0 { 1.0 } else { -1.0 }));
        let s2 = two.variance().unwrap();
        let (lo, hi) = two.variance_interval(1.96).unwrap();
        assert!(lo <= s2 && s2 <= hi && hi - lo < 1e-3 * s2);
        let mut uni = Moments::default();
        (0..10_000).for_each(|i| uni.push(((i * 7919) % 10_000) as f64 / 10_000.0));
        let s2 = uni.variance().unwrap();
        let (lo, hi) = uni.variance_interval(1.96).unwrap();
        let want = 2.0 * 1.96 * (0.8f64 / 10_000.0).sqrt();
        assert!(
            ((hi / lo).ln() - want).abs() < 0.02 * want,
            "{lo} {hi} {s2}"
        );
    }

    #[test]
    fn comoments_match_the_sample_covariance() {
        let xs: Vec<[f64; 2]> = (0..500)
            .map(|i| {
                let a = ((i * 37) % 101) as f64;
                [a, 2.0 * a + ((i * 13) % 7) as f64]
            })
            .collect();
        let n = xs.len() as f64;
        let m0 = xs.iter().map(|x| x[0]).sum::<f64>() / n;
        let m1 = xs.iter().map(|x| x[1]).sum::<f64>() / n;
        let c01: f64 = xs.iter().map(|x| (x[0] - m0) * (x[1] - m1)).sum();
        let mut a = CoMoments::new(2);
        let mut b = CoMoments::new(2);
        xs[..123].iter().for_each(|x| a.push(x));
        xs[123..].iter().for_each(|x| b.push(x));
        a.merge(&b);
        assert!((a.comoment(0, 1) - c01).abs() <= 1e-9 * c01.abs());
        assert!((a.comoment(1, 0) - c01).abs() <= 1e-9 * c01.abs());
        let q = a.quadratic_form(&[1.0, -1.0]);
        let direct: f64 = xs.iter().map(|x| ((x[0] - m0) - (x[1] - m1)).powi(2)).sum();
        assert!((q - direct).abs() <= 1e-9 * direct);
    }
}
