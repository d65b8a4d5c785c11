//! The shape of the per-component noise.

use serde::{Deserialize, Serialize};

/// Distribution of the standardised noise added to each perturbed task component.
///
/// Serialised as `"gaussian"` or `"uniform01"`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Distribution {
    /// Zero-mean normal noise: q = q* + multiplier · L z with z iid standard normal and
    /// L L^T the covariance (sigma_i sigma_j rho_ij). Unbiased.
    Gaussian,
    /// The thesis's Appendix C, which draws MATLAB `rand` (uniform on [0, 1)):
    /// q_i = q*_i + multiplier · sigma_i · U_i with U_i iid uniform on [0, 1).
    ///
    /// Here sigma_i is the *width* of the interval, not a standard deviation: the noise
    /// has mean sigma_i / 2 (biased by +sigma_i/2 by design, to reproduce the thesis) and
    /// variance sigma_i^2 / 12. Components are independent; correlation is not supported.
    Uniform01,
}
