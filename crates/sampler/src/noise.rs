//! The noise model: which task components are perturbed, by how much, and how they
//! co-vary; and the per-shot draw q = q* + multiplier · noise.

use airgem_core::gem::NoiseMoments;
use airgem_core::task::{Component, TaskVector, N_TASK};
use nalgebra::{DMatrix, SMatrix};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha12Rng;
use rand_distr::StandardNormal;

use crate::error::NoiseError;
use crate::shapes;
use crate::stream::shot_rng;
use crate::Distribution;

/// Tolerance (dimensionless) of the correlation-matrix checks in [`NoiseModel::new`]:
/// maximum `|correlation[i][i] - 1|`, maximum `|correlation[i][j] - correlation[j][i]|`, and
/// the value every Cholesky pivot must exceed to count as positive definite.
pub const CORRELATION_TOLERANCE: f64 = 1e-12;

/// A 7 x 7 matrix over the task vector (or, for the factor, over the perturbed components).
type Matrix7 = SMatrix<f64, N_TASK, N_TASK>;

/// A validated noise specification for the task vector.
///
/// Perturbed components are those given a sigma; their order is always task-vector order
/// ([`Component::ALL`]). For [`Distribution::Gaussian`] the k-th standard-normal draw of a
/// shot's stream feeds the k-th perturbed component, so a shot's noise is reproducible from
/// (seed, level, shot) and the set of perturbed components alone.
#[derive(Clone, Debug, PartialEq)]
pub struct NoiseModel {
    distribution: Distribution,
    /// Sigma per component in SI units, 0 for unperturbed components.
    sigma: [f64; N_TASK],
    /// Perturbed components in task order; only the first `n_perturbed` are meaningful.
    perturbed: [Component; N_TASK],
    n_perturbed: usize,
    /// Lower-triangular L = diag(sigma_perturbed) · cholesky(correlation), indexed by the
    /// position among the perturbed components, zero-padded to 7 x 7 (Gaussian only;
    /// unused and zero for Uniform01).
    scale_tril: Matrix7,
    /// Covariance of the noise at multiplier 1, indexed by task component.
    covariance: Matrix7,
    /// Mean of the noise at multiplier 1, indexed by task component.
    mean_offset: [f64; N_TASK],
}

impl NoiseModel {
    /// Validate and build a noise model.
    ///
    /// * `distribution`: shape of the noise (see [`Distribution`]).
    /// * `sigma`: per component, indexed by [`Component::index`]: `Some(s)` perturbs the
    ///   component with scale `s`, `None` leaves it at q*. `s` is, in the component's SI
    ///   unit ([`Component::unit`]), the standard deviation for Gaussian, the interval
    ///   width for Uniform01 and the std before truncation for TruncatedGaussian; for
    ///   Lognormal it is the dimensionless std of ln|q_i|. `s` must be finite and >= 0;
    ///   0 is allowed (the component still consumes its draw, so other components' draws
    ///   are unaffected).
    /// * `correlation`: optional correlation matrix (dimensionless) over the perturbed
    ///   components in task order; `None` means independent components. It must be n x n
    ///   for n perturbed components, finite, symmetric and with unit diagonal within
    ///   [`CORRELATION_TOLERANCE`], and positive definite (every Cholesky pivot above
    ///   [`CORRELATION_TOLERANCE`]). Only allowed with [`Distribution::Gaussian`].
    ///
    /// At least one component must be perturbed. The checks run in that order (sigmas,
    /// at least one perturbed, distribution, dimension, finiteness, diagonal, symmetry,
    /// definiteness) and the first failure is returned.
    pub fn new(
        distribution: Distribution,
        sigma: [Option<f64>; N_TASK],
        correlation: Option<DMatrix<f64>>,
    ) -> Result<NoiseModel, NoiseError> {
        let mut sigma_full = [0.0; N_TASK];
        let mut perturbed = [Component::KappaO; N_TASK];
        let mut n = 0;
        for (component, s) in Component::ALL.into_iter().zip(sigma) {
            let Some(value) = s else { continue };
            if !value.is_finite() || value < 0.0 {
                return Err(NoiseError::InvalidSigma { component, value });
            }
            sigma_full[component.index()] = value;
            perturbed[n] = component;
            n += 1;
        }
        if n == 0 {
            return Err(NoiseError::NothingPerturbed);
        }
        let perturbed_slice = &perturbed[..n];

        let mut covariance = Matrix7::zeros();
        let mut mean_offset = [0.0; N_TASK];
        let mut scale_tril = Matrix7::zeros();
        match distribution {
            Distribution::Uniform01 => {
                if correlation.is_some() {
                    return Err(NoiseError::CorrelationWithUniform);
                }
                for &c in perturbed_slice {
                    let s = sigma_full[c.index()];
                    covariance[(c.index(), c.index())] = s * s / 12.0;
                    mean_offset[c.index()] = s / 2.0;
                }
            }
            Distribution::Lognormal | Distribution::TruncatedGaussian => {
                if correlation.is_some() {
                    return Err(NoiseError::CorrelationNotSupported { distribution });
                }
                // The moments depend on q* and, non-linearly, on the multiplier: no fixed
                // matrix exists (see `covariance`).
                for &c in perturbed_slice {
                    covariance[(c.index(), c.index())] = f64::NAN;
                    mean_offset[c.index()] = f64::NAN;
                }
            }
            Distribution::Gaussian => {
                let rho = match correlation {
                    Some(m) => validate_correlation(&m, perturbed_slice)?,
                    None => Matrix7::identity(),
                };
                let chol = cholesky(&rho, perturbed_slice)?;
                for (i, &ci) in perturbed_slice.iter().enumerate() {
                    let si = sigma_full[ci.index()];
                    for (j, &cj) in perturbed_slice.iter().enumerate() {
                        let sj = sigma_full[cj.index()];
                        covariance[(ci.index(), cj.index())] = si * sj * rho[(i, j)];
                    }
                    for j in 0..=i {
                        scale_tril[(i, j)] = si * chol[(i, j)];
                    }
                }
            }
        }

        Ok(NoiseModel {
            distribution,
            sigma: sigma_full,
            perturbed,
            n_perturbed: n,
            scale_tril,
            covariance,
            mean_offset,
        })
    }

    /// The noise distribution.
    pub fn distribution(&self) -> Distribution {
        self.distribution
    }

    /// The perturbed components, in task-vector order.
    pub fn perturbed(&self) -> &[Component] {
        &self.perturbed[..self.n_perturbed]
    }

    /// Sigma per component (indexed by [`Component::index`]) as given, 0 for unperturbed
    /// components: the standard deviation (SI) for Gaussian, the interval width (SI) for
    /// Uniform01, the std before truncation (SI) for TruncatedGaussian, the std of
    /// ln|q_i| (dimensionless) for Lognormal. It is a standard deviation of q_i only for
    /// Gaussian; [`NoiseModel::moments`]`(..).std()` gives the std of every shape.
    pub fn sigma(&self) -> [f64; N_TASK] {
        self.sigma
    }

    /// Full 7 x 7 covariance of the noise q - q* at multiplier 1, indexed by
    /// [`Component::index`], in products of the components' SI units. Rows and columns of
    /// unperturbed components are zero. Gaussian: sigma_i sigma_j rho_ij. Uniform01:
    /// diagonal sigma_i^2 / 12 (the covariance of sigma · U). At multiplier m it scales
    /// by m^2. Lognormal and TruncatedGaussian have no such fixed matrix (their moments
    /// depend on q* and not as m^2 on the multiplier): their perturbed diagonal entries
    /// are NaN; use [`NoiseModel::moments`].
    pub fn covariance(&self) -> SMatrix<f64, N_TASK, N_TASK> {
        self.covariance
    }

    /// Mean of the noise q - q* at multiplier 1, per component in SI units: 0 for
    /// Gaussian, sigma_i / 2 for Uniform01 (the thesis's bias). At multiplier m it scales
    /// by m. NaN on the perturbed components of Lognormal and TruncatedGaussian (see
    /// [`NoiseModel::covariance`]); use [`NoiseModel::moments`].
    pub fn mean_offset(&self) -> [f64; N_TASK] {
        self.mean_offset
    }

    /// The exact mean, covariance factor, skewness and excess kurtosis of the noise
    /// d = q - q* at `multiplier` around `q_star` (SI units), for every distribution: the
    /// input of the delta method ([`airgem_core::gem::moments`]).
    ///
    /// * Gaussian: mean 0, factor multiplier · L (L the scaled Cholesky factor, its
    ///   column j in the column of the j-th perturbed component), no skewness or excess
    ///   kurtosis; `q_star` is not used.
    /// * Uniform01: mean m sigma_i / 2, std m sigma_i / sqrt 12, excess kurtosis -6/5.
    /// * Lognormal: with s = m sigma_i and x = exp(s^2) - 1: mean q*_i (exp(s^2/2) - 1),
    ///   std |q*_i| sqrt(x (1 + x)), skewness sign(q*_i) (3 + x) sqrt(x), excess
    ///   kurtosis exp(4s^2) + 2 exp(3s^2) + 3 exp(2s^2) - 6.
    /// * TruncatedGaussian: the normal q*_i + m sigma_i Z truncated at 0 (alpha =
    ///   -|q*_i| / (m sigma_i), lambda = phi(alpha) / (1 - Phi(alpha))): mean
    ///   sign(q*_i) m sigma_i lambda, variance (m sigma_i)^2 (1 + alpha lambda -
    ///   lambda^2), and the third and fourth central moments from the raw moments
    ///   m_k = (k - 1) m_{k-2} + alpha^{k-1} lambda of the truncated standard normal.
    ///
    /// The non-Gaussian shapes are independent per component, so their factor is the
    /// diagonal of the stds. A component that does not move (sigma 0, or q*_i = 0 for
    /// Lognormal) has std 0 and zero skewness and kurtosis.
    pub fn moments(&self, q_star: &TaskVector, multiplier: f64) -> NoiseMoments {
        let mut out = NoiseMoments::gaussian([[0.0; N_TASK]; N_TASK]);
        let per_component = |shape: fn(f64, f64) -> shapes::Shape, out: &mut NoiseMoments| {
            for c in self.perturbed() {
                let i = c.index();
                let sh = shape(q_star.0[i], multiplier * self.sigma[i]);
                out.mean[i] = sh.mean;
                out.factor[i][i] = sh.std;
                out.skewness[i] = sh.skewness;
                out.excess_kurtosis[i] = sh.excess_kurtosis;
            }
        };
        match self.distribution {
            Distribution::Gaussian => {
                let perturbed = self.perturbed();
                for (i, ci) in perturbed.iter().enumerate() {
                    for (j, cj) in perturbed.iter().enumerate().take(i + 1) {
                        out.factor[ci.index()][cj.index()] = multiplier * self.scale_tril[(i, j)];
                    }
                }
            }
            Distribution::Uniform01 => {
                per_component(|_, width| shapes::uniform(width), &mut out);
            }
            Distribution::Lognormal => per_component(shapes::lognormal, &mut out),
            Distribution::TruncatedGaussian => {
                per_component(shapes::truncated_gaussian, &mut out);
            }
        }
        out
    }

    /// The task vector of one shot, a pure function of (q*, multiplier, seed, level, shot).
    ///
    /// * `q_star`: nominal task vector, SI units.
    /// * `multiplier`: dimensionless noise level scaling every sigma (normally finite and
    ///   >= 0; 0 returns q*).
    /// * `seed`, `level`, `shot`: select the random stream, see [`shot_rng`].
    ///
    /// Gaussian: q = q* + multiplier · (L z), with z the first n standard-normal draws of
    /// the shot's stream (one per perturbed component, in task order) and
    /// L = diag(sigma_perturbed) · cholesky(correlation). Uniform01:
    /// q_i = q*_i + (multiplier · sigma_i) · U_i, with U_i the first n standard uniform
    /// draws on [0, 1) (`rand`'s 53-bit `StandardUniform`). Unperturbed components are
    /// returned exactly as in q*. Does not allocate.
    ///
    /// Lognormal: q_i = q*_i · exp(multiplier · sigma_i · z_i) with z_i the first n
    /// standard-normal draws. TruncatedGaussian: for each perturbed component in task
    /// order, a 32-byte key drawn from the shot's stream seeds a ChaCha12 stream on which
    /// q*_i + multiplier · sigma_i · z is proposed until it has the sign of q*_i (> 0 for
    /// q*_i >= 0); one key per component whatever the number of proposals.
    ///
    /// Normals come from `rand_distr`'s ziggurat [`StandardNormal`], whose algorithm is not
    /// guaranteed value-stable across `rand_distr` releases; the crate's pinned-stream tests
    /// fail if an upgrade changes the draws.
    pub fn draw(
        &self,
        q_star: &TaskVector,
        multiplier: f64,
        seed: u64,
        level: u64,
        shot: u64,
    ) -> TaskVector {
        self.draw_from(q_star, multiplier, &mut shot_rng(seed, level, shot))
    }

    /// [`NoiseModel::draw`] from the stream `rng` (positioned at its start:
    /// [`shot_rng`] for a shot, [`crate::trial_rng`] for a trial of a
    /// sequence).
    pub fn draw_from(
        &self,
        q_star: &TaskVector,
        multiplier: f64,
        rng: &mut ChaCha12Rng,
    ) -> TaskVector {
        let mut q = *q_star;
        match self.distribution {
            Distribution::Gaussian => {
                let mut z = [0.0; N_TASK];
                for zk in &mut z[..self.n_perturbed] {
                    *zk = rng.sample(StandardNormal);
                }
                for (i, c) in self.perturbed().iter().enumerate() {
                    let delta: f64 = (0..=i).map(|j| self.scale_tril[(i, j)] * z[j]).sum();
                    q.0[c.index()] += multiplier * delta;
                }
            }
            Distribution::Uniform01 => {
                for c in self.perturbed() {
                    let u: f64 = rng.random();
                    q.0[c.index()] += multiplier * self.sigma[c.index()] * u;
                }
            }
            Distribution::Lognormal => {
                for c in self.perturbed() {
                    let z: f64 = rng.sample(StandardNormal);
                    q.0[c.index()] *= (multiplier * self.sigma[c.index()] * z).exp();
                }
            }
            Distribution::TruncatedGaussian => {
                for c in self.perturbed() {
                    // Each component takes one 256-bit key from the shot's stream and
                    // rejects on its own ChaCha12 stream, so the variable number of
                    // proposals never shifts another component's draws.
                    let key: [u8; 32] = rng.random();
                    let mut own = ChaCha12Rng::from_seed(key);
                    let (center, scale) = (q_star.0[c.index()], multiplier * self.sigma[c.index()]);
                    q.0[c.index()] = truncated_draw(center, scale, &mut own);
                }
            }
        }
        q
    }
}

/// One draw of center + scale · z truncated to the sign of `center` (> 0 if center >= 0,
/// < 0 otherwise), by rejection: at least half the proposals are kept, since the cut lies
/// on the far side of the mean. A scale that is not finite and positive (0, or a NaN or
/// infinite multiplier) takes one proposal as is, as the Gaussian would.
fn truncated_draw(center: f64, scale: f64, rng: &mut ChaCha12Rng) -> f64 {
    loop {
        let z: f64 = rng.sample(StandardNormal);
        let x = center + scale * z;
        let kept = if center >= 0.0 { x > 0.0 } else { x < 0.0 };
        if kept || !(scale > 0.0 && scale.is_finite()) {
            return x;
        }
    }
}

/// Check a user correlation matrix over `perturbed` and return it padded to 7 x 7 with the
/// identity, symmetrised and with an exact unit diagonal.
fn validate_correlation(m: &DMatrix<f64>, perturbed: &[Component]) -> Result<Matrix7, NoiseError> {
    let n = perturbed.len();
    if m.nrows() != n || m.ncols() != n {
        return Err(NoiseError::CorrelationDimension {
            rows: m.nrows(),
            cols: m.ncols(),
            perturbed: perturbed.to_vec(),
        });
    }
    for row in 0..n {
        for col in 0..n {
            let value = m[(row, col)];
            if !value.is_finite() {
                return Err(NoiseError::CorrelationNotFinite {
                    row,
                    col,
                    row_component: perturbed[row],
                    col_component: perturbed[col],
                    value,
                });
            }
        }
    }
    for (index, &component) in perturbed.iter().enumerate() {
        let value = m[(index, index)];
        if (value - 1.0).abs() > CORRELATION_TOLERANCE {
            return Err(NoiseError::CorrelationDiagonal {
                index,
                component,
                value,
            });
        }
    }
    let mut rho = Matrix7::identity();
    for row in 0..n {
        for col in (row + 1)..n {
            let (upper, lower) = (m[(row, col)], m[(col, row)]);
            if (upper - lower).abs() > CORRELATION_TOLERANCE {
                return Err(NoiseError::CorrelationNotSymmetric {
                    row,
                    col,
                    row_component: perturbed[row],
                    col_component: perturbed[col],
                    upper,
                    lower,
                });
            }
            let mean = 0.5 * (upper + lower);
            rho[(row, col)] = mean;
            rho[(col, row)] = mean;
        }
    }
    Ok(rho)
}

/// Lower Cholesky factor of the leading n x n block of `rho` (n = `perturbed.len()`),
/// zero-padded; fails if any pivot is not above [`CORRELATION_TOLERANCE`].
fn cholesky(rho: &Matrix7, perturbed: &[Component]) -> Result<Matrix7, NoiseError> {
    let mut l = Matrix7::zeros();
    for i in 0..perturbed.len() {
        for j in 0..=i {
            let s = rho[(i, j)] - (0..j).map(|k| l[(i, k)] * l[(j, k)]).sum::<f64>();
            if i == j {
                if s.is_nan() || s <= CORRELATION_TOLERANCE {
                    return Err(NoiseError::CorrelationNotPositiveDefinite {
                        index: i,
                        component: perturbed[i],
                        pivot: s,
                    });
                }
                l[(i, i)] = s.sqrt();
            } else {
                l[(i, j)] = s / l[(j, j)];
            }
        }
    }
    Ok(l)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The factor reproduces the correlation matrix and is lower triangular.
    #[test]
    fn cholesky_factor_reproduces_correlation() {
        let perturbed = [
            Component::KappaO,
            Component::CO,
            Component::KappaA,
            Component::YP0,
        ];
        let mut rho = Matrix7::identity();
        for (i, j, v) in [
            (0, 1, 0.4),
            (0, 2, -0.2),
            (1, 2, 0.3),
            (1, 3, 0.1),
            (2, 3, -0.5),
        ] {
            rho[(i, j)] = v;
            rho[(j, i)] = v;
        }
        let l = cholesky(&rho, &perturbed).expect("positive definite");
        let llt = l * l.transpose();
        for i in 0..4 {
            for j in 0..4 {
                assert!((llt[(i, j)] - rho[(i, j)]).abs() < 1e-15, "({i},{j})");
                if j > i {
                    assert_eq!(l[(i, j)], 0.0);
                }
            }
        }
        // Padding outside the perturbed block stays zero.
        assert!(l.rows(4, 3).iter().all(|&x| x == 0.0));
    }
}
