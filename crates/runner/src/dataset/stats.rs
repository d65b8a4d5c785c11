//! Mergeable one-pass accumulators: counts, mean and sum of squared
//! deviations by Welford's update, and Chan et al.'s pairwise merge, for
//! scalars and for vectors (co-moments). Merging in a fixed order gives
//! the same bits however the data were split, as long as the split is the
//! same; summaries therefore always merge part by part in part order.

/// Count, mean and sum of squared deviations of a stream of numbers.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Moments {
    n: u64,
    mean: f64,
    m2: f64,
}

impl Moments {
    /// Add one value.
    pub fn push(&mut self, x: f64) {
        self.n += 1;
        let d = x - self.mean;
        self.mean += d / self.n as f64;
        self.m2 += d * (x - self.mean);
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
        self.mean += d * (nb / n);
        self.m2 += o.m2 + d * d * (na * nb / n);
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
        for i in 0..k {
            for j in 0..k {
                self.c[i * k + j] += d[i] * (x[j] - self.mean[j]);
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
            assert!((ma.variance().unwrap() - var).abs() <= 1e-10 * var, "split {split}");
        }
        assert_eq!(Moments::default().std(), None);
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
