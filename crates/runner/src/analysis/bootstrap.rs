//! Deterministic block bootstrap, the one resampling machinery of every
//! summary (shot sweeps and, later, trial sequences).
//!
//! The units of a level (shots, sequences) are grouped into at most
//! [`MAX_BLOCKS`] consecutive blocks of equal size by unit index, fixed by the
//! plan alone, so the blocks, and therefore the intervals, do not depend on
//! how the data were split into files, threads, shards or resumes. Each block
//! keeps a mergeable accumulator, so memory is bounded by the block count.
//! Replicate r draws as many blocks as there are (non-empty ones) with
//! replacement from a ChaCha12 stream keyed by (seed, level, r), merges them,
//! and evaluates the statistics. The interval is Efron's BCa (bias-corrected
//! and accelerated) percentile interval: the bias correction comes from the
//! share of replicates below the estimate, the acceleration from the
//! leave-one-block-out jackknife (computed with prefix and suffix merges, so
//! it costs a few merges per block). BCa corrects the undercoverage of plain
//! percentiles for skewed statistics such as variances. Units within a level
//! are independent, so blocks of them are too, and the block bootstrap is the
//! ordinary bootstrap at a coarser grain.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha12Rng;
use rayon::prelude::*;

/// Bootstrap replicates per interval.
pub const REPLICATES: usize = 1000;
/// Most blocks per level.
pub const MAX_BLOCKS: u64 = 1000;

/// The grouping of a level's units into blocks.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Blocks {
    size: u64,
    count: u64,
}

impl Blocks {
    /// Blocks for `units` planned units (shots or sequences) of one level.
    pub fn new(units: u64) -> Blocks {
        let size = units.div_ceil(MAX_BLOCKS).max(1);
        Blocks {
            size,
            count: units.div_ceil(size),
        }
    }

    /// Number of blocks.
    pub fn count(&self) -> usize {
        self.count as usize
    }

    /// The block of unit `i`.
    pub fn of(&self, i: u64) -> usize {
        (i / self.size) as usize
    }
}

/// The random stream of replicate `r` of the bootstrap of `level`.
fn replicate_rng(seed: u64, level: u64, r: u64) -> ChaCha12Rng {
    let mut key = [0u8; 32];
    key[..8].copy_from_slice(&seed.to_le_bytes());
    key[8..16].copy_from_slice(&level.to_le_bytes());
    key[16..24].copy_from_slice(&r.to_le_bytes());
    key[24..].copy_from_slice(b"bootstrp");
    ChaCha12Rng::from_seed(key)
}

/// The `p`-quantile (0..=1) of sorted finite values, interpolating linearly.
pub fn quantile(sorted: &[f64], p: f64) -> Option<f64> {
    let n = sorted.len();
    if n == 0 {
        return None;
    }
    let h = p * (n - 1) as f64;
    let lo = h.floor() as usize;
    let hi = h.ceil().min((n - 1) as f64) as usize;
    Some(sorted[lo] + (h - lo as f64) * (sorted[hi] - sorted[lo]))
}

/// Standard normal CDF Φ(x) (|error| < 1.2e-7, from the Chebyshev fit of
/// erfc in Numerical Recipes §6.2).
pub fn normal_cdf(x: f64) -> f64 {
    let z = x.abs() / std::f64::consts::SQRT_2;
    let t = 1.0 / (1.0 + 0.5 * z);
    let poly = -z * z - 1.265_512_23
        + t * (1.000_023_68
            + t * (0.374_091_96
                + t * (0.096_784_18
                    + t * (-0.186_288_06
                        + t * (0.278_868_07
                            + t * (-1.135_203_98
                                + t * (1.488_515_87 + t * (-0.822_152_23 + t * 0.170_872_77))))))));
    let erfc = t * poly.exp();
    if x >= 0.0 {
        1.0 - 0.5 * erfc
    } else {
        0.5 * erfc
    }
}

/// Standard normal quantile Φ⁻¹(p) for 0 < p < 1 (Acklam's rational
/// approximation, relative error < 1.2e-9).
pub fn normal_quantile(p: f64) -> f64 {
    const A: [f64; 6] = [
        -3.969683028665376e1,
        2.209460984245205e2,
        -2.759285104469687e2,
        1.383_577_518_672_69e2,
        -3.066479806614716e1,
        2.506628277459239,
    ];
    const B: [f64; 5] = [
        -5.447609879822406e1,
        1.615858368580409e2,
        -1.556989798598866e2,
        6.680131188771972e1,
        -1.328068155288572e1,
    ];
    const C: [f64; 6] = [
        -7.784894002430293e-3,
        -3.223964580411365e-1,
        -2.400758277161838,
        -2.549732539343734,
        4.374664141464968,
        2.938163982698783,
    ];
    const D: [f64; 4] = [
        7.784695709041462e-3,
        3.224671290700398e-1,
        2.445134137142996,
        3.754408661907416,
    ];
    let tail = |q: f64| {
        (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    };
    if p < 0.02425 {
        tail((-2.0 * p.ln()).sqrt())
    } else if p > 1.0 - 0.02425 {
        -tail((-2.0 * (1.0 - p).ln()).sqrt())
    } else {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    }
}

/// The BCa quantile levels for a 95% interval, given the bias correction
/// z0 and the acceleration a; plain percentiles when they are not finite.
fn bca_levels(z0: f64, a: f64) -> (f64, f64) {
    let z = normal_quantile(0.975);
    let adj = |zq: f64| normal_cdf(z0 + (z0 + zq) / (1.0 - a * (z0 + zq)));
    let (lo, hi) = (adj(-z), adj(z));
    if lo.is_finite() && hi.is_finite() && lo < hi {
        (lo, hi)
    } else {
        (0.025, 0.975)
    }
}

/// 95% BCa intervals of `stats` over `replicates` bootstrap resamples of
/// the non-empty `blocks` (see the module docs). `stats` evaluates every
/// statistic of one merged accumulator; a statistic gets `None` when the
/// full data or fewer than 95% of the replicates do not define it, or when
/// there are fewer than two blocks.
pub fn intervals<A: Clone + Send + Sync>(
    blocks: &[A],
    is_empty: impl Fn(&A) -> bool + Sync,
    empty: impl Fn() -> A + Sync,
    merge: impl Fn(&mut A, &A) + Sync,
    stats: impl Fn(&A) -> Vec<Option<f64>> + Sync,
    (seed, level): (u64, u64),
    replicates: usize,
) -> Vec<Option<(f64, f64)>> {
    let full: Vec<&A> = blocks.iter().filter(|b| !is_empty(b)).collect();
    let m = full.len();
    let n_stats = stats(&empty()).len();
    if m < 2 {
        return vec![None; n_stats];
    }
    let merged = |parts: &[&A]| {
        let mut acc = empty();
        parts.iter().for_each(|p| merge(&mut acc, p));
        acc
    };
    let estimate = stats(&merged(&full));
    let values: Vec<Vec<Option<f64>>> = (0..replicates as u64)
        .into_par_iter()
        .map(|r| {
            let mut rng = replicate_rng(seed, level, r);
            let mut acc = empty();
            for _ in 0..m {
                merge(&mut acc, full[rng.random_range(0..m)]);
            }
            stats(&acc)
        })
        .collect();
    // Leave-one-block-out jackknife by prefix and suffix merges.
    let mut prefix = Vec::with_capacity(m);
    let mut acc = empty();
    for b in &full {
        prefix.push(acc.clone());
        merge(&mut acc, b);
    }
    let mut suffix = vec![empty(); m];
    let mut acc = empty();
    for i in (0..m).rev() {
        suffix[i] = acc.clone();
        merge(&mut acc, full[i]);
    }
    let jack: Vec<Vec<Option<f64>>> = (0..m)
        .into_par_iter()
        .map(|i| {
            let mut a = prefix[i].clone();
            merge(&mut a, &suffix[i]);
            stats(&a)
        })
        .collect();
    (0..n_stats)
        .map(|j| {
            let theta = estimate[j].filter(|x| x.is_finite())?;
            let mut v: Vec<f64> = values
                .iter()
                .filter_map(|s| s[j])
                .filter(|x| x.is_finite())
                .collect();
            if (v.len() as f64) < 0.95 * replicates as f64 {
                return None;
            }
            v.sort_by(f64::total_cmp);
            let below = v.iter().filter(|x| **x < theta).count() as f64;
            let equal = v.iter().filter(|x| **x == theta).count() as f64;
            let z0 = normal_quantile((below + 0.5 * equal) / v.len() as f64);
            let jv: Vec<f64> = jack
                .iter()
                .filter_map(|s| s[j])
                .filter(|x| x.is_finite())
                .collect();
            let a = if jv.len() == m {
                let mean = jv.iter().sum::<f64>() / m as f64;
                let s2: f64 = jv.iter().map(|x| (mean - x).powi(2)).sum();
                let s3: f64 = jv.iter().map(|x| (mean - x).powi(3)).sum();
                if s2 > 0.0 {
                    s3 / (6.0 * s2.powf(1.5))
                } else {
                    0.0
                }
            } else {
                0.0
            };
            let (plo, phi) = bca_levels(z0, a);
            Some((quantile(&v, plo)?, quantile(&v, phi)?))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn blocks_cover_the_units_with_at_most_max_blocks() {
        for units in [1, 7, 999, 1000, 1001, 123_457, 10_000_000] {
            let b = Blocks::new(units);
            assert!(b.count() as u64 <= MAX_BLOCKS, "{units}");
            assert_eq!(b.of(units - 1), b.count() - 1, "{units}");
            assert_eq!(b.of(0), 0);
        }
        assert_eq!(Blocks::new(500).count(), 500);
    }

    #[test]
    fn normal_cdf_and_quantile_invert_each_other_and_match_tables() {
        assert!((normal_cdf(1.959963984540054) - 0.975).abs() < 2e-7);
        assert!((normal_cdf(-1.0) - 0.158655253931457).abs() < 2e-7);
        assert!((normal_quantile(0.975) - 1.959963984540054).abs() < 1e-8);
        assert!((normal_quantile(0.001) + 3.090232306167813).abs() < 1e-8);
        for p in [0.001, 0.02, 0.3, 0.5, 0.8, 0.99] {
            assert!((normal_cdf(normal_quantile(p)) - p).abs() < 3e-7, "{p}");
        }
        assert_eq!(bca_levels(0.0, 0.0).0, normal_cdf(-normal_quantile(0.975)));
    }

    #[test]
    fn quantiles_interpolate() {
        let v = [1.0, 2.0, 3.0, 4.0];
        assert_eq!(quantile(&v, 0.0), Some(1.0));
        assert_eq!(quantile(&v, 1.0), Some(4.0));
        assert_eq!(quantile(&v, 0.5), Some(2.5));
        assert_eq!(quantile(&[], 0.5), None);
    }

    #[test]
    fn bootstrap_of_a_mean_is_deterministic_and_brackets_the_mean() {
        // Blocks are (count, sum) of units 0..200 with values i mod 10.
        let blocks: Vec<(f64, f64)> = (0..200).map(|i| (1.0, (i % 10) as f64)).collect();
        let run = || {
            intervals(
                &blocks,
                |b| b.0 == 0.0,
                || (0.0, 0.0),
                |a, b| {
                    a.0 += b.0;
                    a.1 += b.1;
                },
                |a| vec![(a.0 > 0.0).then(|| a.1 / a.0)],
                (7, 3),
                400,
            )
        };
        let a = run();
        assert_eq!(a, run());
        let (lo, hi) = a[0].unwrap();
        // Mean 4.5, std of the mean 2.87/sqrt(200) = 0.203: the interval is about ±0.4.
        assert!(
            lo < 4.5 && hi > 4.5 && hi - lo > 0.5 && hi - lo < 1.2,
            "{lo} {hi}"
        );
        let other = intervals(
            &blocks,
            |b| b.0 == 0.0,
            || (0.0, 0.0),
            |a, b| {
                a.0 += b.0;
                a.1 += b.1;
            },
            |a| vec![(a.0 > 0.0).then(|| a.1 / a.0)],
            (8, 3),
            400,
        );
        assert_ne!(a, other, "another seed gives other replicates");
    }
}
