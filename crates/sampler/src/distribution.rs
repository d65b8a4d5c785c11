//! The shape of the per-component noise.
//!
//! Invariant: a distribution is serialised as its [`Distribution::name`], which
//! serde reads back to it; only [`Distribution::Gaussian`] takes a correlation.

use serde::{Deserialize, Serialize};

/// Distribution of the noise added to each perturbed task component.
///
/// Serialised as `"gaussian"`, `"uniform01"`, `"lognormal"` or `"truncated_gaussian"`
/// ([`Distribution::name`]). Only `Gaussian` takes a correlation; the others draw every
/// component independently. The exact moments of each, as the delta method needs them,
/// come from [`NoiseModel::moments`](crate::NoiseModel::moments).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Distribution {
    /// Zero-mean normal noise: q = q* + multiplier · L z with z iid standard normal and
    /// L L^T the covariance (sigma_i sigma_j rho_ij). Unbiased.
    #[serde(rename = "gaussian")]
    Gaussian,
    /// The thesis's Appendix C, which draws MATLAB `rand` (uniform on [0, 1)):
    /// q_i = q*_i + multiplier · sigma_i · U_i with U_i iid uniform on [0, 1).
    ///
    /// Here sigma_i is the *width* of the interval, not a standard deviation: the noise
    /// has mean sigma_i / 2 (biased by +sigma_i/2 by design, to reproduce the thesis) and
    /// variance sigma_i^2 / 12 (std sigma_i / sqrt 12). Components are independent;
    /// correlation is not supported.
    #[serde(rename = "uniform01")]
    Uniform01,
    /// Multiplicative noise that keeps each component's sign:
    /// q_i = q*_i · exp(multiplier · sigma_i · z_i), z_i iid standard normal.
    ///
    /// sigma_i is the (dimensionless) standard deviation of ln|q_i|, and q*_i is the
    /// median of q_i, not its mean: the noise has mean q*_i (exp(s^2/2) - 1) with
    /// s = multiplier · sigma_i. A positive q*_i gives positive draws only; q*_i = 0
    /// stays 0. Components are independent.
    #[serde(rename = "lognormal")]
    Lognormal,
    /// Normal noise truncated so that each component keeps the sign of q*_i:
    /// q_i = q*_i + multiplier · sigma_i · z_i, redrawn until q_i > 0 if q*_i >= 0
    /// (q_i < 0 if q*_i < 0). sigma_i (SI units) is the std of the normal *before*
    /// truncation; the truncation at 0 lies at z = -|q*_i| / (multiplier · sigma_i) <= 0,
    /// so at least half the proposals are kept, the noise has a positive mean (away from
    /// 0) and a std below multiplier · sigma_i. Components are independent.
    #[serde(rename = "truncated_gaussian")]
    TruncatedGaussian,
}

impl Distribution {
    /// Every distribution, in the order of the documentation (the manifest
    /// schema's list of names).
    pub const ALL: [Distribution; 4] = [
        Distribution::Gaussian,
        Distribution::Uniform01,
        Distribution::Lognormal,
        Distribution::TruncatedGaussian,
    ];

    /// Whether a correlation between components can be given (only
    /// `Gaussian`: the others draw every component independently).
    pub fn takes_correlation(self) -> bool {
        self == Distribution::Gaussian
    }

    /// The manifest name: `gaussian`, `uniform01`, `lognormal` or `truncated_gaussian`.
    pub fn name(self) -> &'static str {
        match self {
            Distribution::Gaussian => "gaussian",
            Distribution::Uniform01 => "uniform01",
            Distribution::Lognormal => "lognormal",
            Distribution::TruncatedGaussian => "truncated_gaussian",
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::NoiseModel;
    use airgem_core::task::N_TASK;

    /// `ALL` lists what serde reads, by the names `name` gives, and
    /// `takes_correlation` says what the noise model accepts.
    #[test]
    fn every_distribution_is_named_read_and_says_whether_it_takes_a_correlation() {
        for d in Distribution::ALL {
            let read: Distribution = serde_json::from_str(&format!("\"{}\"", d.name())).unwrap();
            assert_eq!(read, d);
            let mut sigma = [None; N_TASK];
            sigma[0] = Some(1e-3);
            let one = nalgebra::DMatrix::from_element(1, 1, 1.0);
            let accepted = NoiseModel::new(d, sigma, Some(one)).is_ok();
            assert_eq!(accepted, d.takes_correlation(), "{}", d.name());
        }
    }
}
