//! The sums behind a level's UCM split and its bootstrap: the split from
//! the total and normal sums of squares, ΔVz, and the raw per-block sums
//! (count, Σx, Σxxᵀ) that the bootstrap merges by plain addition.
//!
//! Invariant: for m = 1 every formula is the line task's, operation for
//! operation (k − m, m·(N − 1) with m = 1.0 exactly), so its bits do not
//! change.

use crate::analysis::goal_stats::Cov2;
use crate::analysis::moments::CoMoments;

/// (V_UCM, V_ORT, ΔV, ΔVz) from the total and normal sums of squares over
/// `rows` rows, k subset components and m normal directions.
pub(crate) fn split(s_tot: f64, s_ort: f64, k: usize, m: usize, rows: f64) -> [Option<f64>; 4] {
    let (kf, mf, nf) = (k as f64, m as f64, rows);
    let vu = (s_tot - s_ort) / ((kf - mf) * (nf - 1.0));
    let vo = s_ort / (mf * (nf - 1.0));
    let vt = s_tot / (kf * (nf - 1.0));
    let d = (vu - vo) / vt;
    [Some(vu), Some(vo), Some(d), dvz_of(d, k, m)]
}

/// ΔVz of ΔV for k components (`None` outside ΔV's range), m = 1.
pub fn dvz(dv: f64, k: usize) -> Option<f64> {
    dvz_of(dv, k, 1)
}

/// ΔVz of ΔV for k components and m normal directions (`None` outside ΔV's
/// range [−k/m, k/(k−m)]).
pub fn dvz_of(dv: f64, k: usize, m: usize) -> Option<f64> {
    let (kf, mf) = (k as f64, m as f64);
    let z = 0.5 * ((kf / mf + dv) / (kf / (kf - mf) - dv)).ln();
    z.is_finite().then_some(z)
}

/// Raw sums (count, Σu, Σuuᵀ) of a block's scaled deviations: what the
/// bootstrap of the UCM split needs, merged by plain addition, so a
/// replicate costs k² additions per block drawn.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct RawSums {
    pub(crate) n: f64,
    s: Vec<f64>,
    ss: Vec<f64>,
}

impl RawSums {
    pub(crate) fn zero(k: usize) -> RawSums {
        RawSums {
            n: 0.0,
            s: vec![0.0; k],
            ss: vec![0.0; k * k],
        }
    }

    pub(crate) fn of(u: &CoMoments) -> RawSums {
        let k = u.dim();
        let n = u.count() as f64;
        let m = u.mean();
        RawSums {
            n,
            s: m.iter().map(|x| n * x).collect(),
            ss: (0..k * k)
                .map(|ij| u.comoment(ij / k, ij % k) + n * m[ij / k] * m[ij % k])
                .collect(),
        }
    }

    fn merge(&mut self, o: &RawSums) {
        self.n += o.n;
        self.s.iter_mut().zip(&o.s).for_each(|(a, b)| *a += b);
        self.ss.iter_mut().zip(&o.ss).for_each(|(a, b)| *a += b);
    }

    /// The centred co-moment of entries i and j.
    fn c(&self, i: usize, j: usize) -> f64 {
        let k = self.s.len();
        self.ss[i * k + j] - self.s[i] * self.s[j] / self.n
    }

    /// (V_UCM, V_ORT, ΔV, ΔVz) over the orthonormal normal basis `basis`.
    pub(crate) fn ucm(&self, basis: &[Vec<f64>]) -> [Option<f64>; 4] {
        let m = basis.len();
        let k = self.s.len();
        if self.n < 2.0 || k <= m {
            return [None; 4];
        }
        let s_tot: f64 = (0..k).map(|i| self.c(i, i)).sum();
        if s_tot <= 0.0 {
            return [None; 4];
        }
        let s_ort = basis
            .iter()
            .map(|nrm| {
                (0..k)
                    .map(|i| (0..k).map(|j| nrm[i] * self.c(i, j) * nrm[j]).sum::<f64>())
                    .sum::<f64>()
            })
            .fold(0.0, |a, b| a + b);
        split(s_tot, s_ort, k, m, self.n)
    }

    /// The covariance (xx, xy, yy) of a 2-vector's sums.
    pub(crate) fn cov2(&self) -> Option<Cov2> {
        if self.s.len() != 2 || self.n < 2.0 {
            return None;
        }
        let d = self.n - 1.0;
        Some([self.c(0, 0) / d, self.c(0, 1) / d, self.c(1, 1) / d])
    }
}

/// One bootstrap block's sums: the scaled deviations' and, for a goal of
/// m > 1 components, the ok shots' goal errors'.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct BlockSums {
    pub(crate) u: RawSums,
    pub(crate) e: RawSums,
}

impl BlockSums {
    pub(crate) fn merge(&mut self, o: &BlockSums) {
        self.u.merge(&o.u);
        self.e.merge(&o.e);
    }
}
