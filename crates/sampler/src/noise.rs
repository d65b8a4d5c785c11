//! The noise model: which task components are perturbed, by how much, and how they
//! co-vary; and the per-shot draw q = q* + multiplier · noise.
//!
//! Invariant: a [`NoiseModel<N>`] belongs to one task of size n = N (its
//! [`TaskSpec`], checked when it is built) and draws the same numbers for
//! any n: the k-th draw of a shot's stream feeds the k-th perturbed
//! component in task order, and nothing else of the task enters the draw,
//! so a shot's noise depends only on (seed, level, shot), the sigmas and
//! the correlation. `NoiseModel` (N = 7) is the line task's, whose
//! [`TaskVector`] methods ([`NoiseModel::new`], [`NoiseModel::draw`],
//! [`NoiseModel::moments`]) are the generic ones at n = 7, bit for bit.

use airgem_core::gem::NoiseMoments;
use airgem_core::task::{Component, Line, Task, TaskSpec, TaskVector, N_TASK};
use nalgebra::{DMatrix, SMatrix};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha12Rng;
use rand_distr::StandardNormal;

use crate::component::TaskComponent;
use crate::correlation::{cholesky, validate_correlation, Matrix};
use crate::error::NoiseError;
use crate::shapes;
use crate::stream::shot_rng;
use crate::Distribution;

/// A validated noise specification for the task vector of a task of size
/// n = `N` (default: the line task's 7).
///
/// Perturbed components are those given a sigma; their order is always task-vector order.
/// For [`Distribution::Gaussian`] the k-th standard-normal draw of a shot's stream feeds the
/// k-th perturbed component, so a shot's noise is reproducible from (seed, level, shot) and
/// the set of perturbed components alone.
#[derive(Clone, Debug, PartialEq)]
pub struct NoiseModel<const N: usize = N_TASK> {
    distribution: Distribution,
    /// Sigma per component in SI units, 0 for unperturbed components.
    sigma: [f64; N],
    /// Perturbed components in task order; only the first `n_perturbed` are meaningful.
    perturbed: [TaskComponent; N],
    n_perturbed: usize,
    /// Lower-triangular L = diag(sigma_perturbed) · cholesky(correlation), indexed by the
    /// position among the perturbed components, zero-padded to n x n (Gaussian only;
    /// unused and zero for the others).
    scale_tril: Matrix<N>,
    /// Covariance of the noise at multiplier 1, indexed by task component.
    covariance: Matrix<N>,
    /// Mean of the noise at multiplier 1, indexed by task component.
    mean_offset: [f64; N],
}

impl NoiseModel<N_TASK> {
    /// The line task's noise model: [`NoiseModel::for_task`] with the line
    /// task, `sigma` indexed by [`Component::index`], its errors naming the
    /// line task's [`Component`]s.
    pub fn new(
        distribution: Distribution,
        sigma: [Option<f64>; N_TASK],
        correlation: Option<DMatrix<f64>>,
    ) -> Result<NoiseModel, NoiseError> {
        NoiseModel::for_task(Line::SPEC, distribution, sigma, correlation)
            .map_err(|e| e.map_components(|c| Component::ALL[c.index]))
    }

    /// [`NoiseModel::moments_of`] at a line task vector.
    pub fn moments(&self, q_star: &TaskVector, multiplier: f64) -> NoiseMoments {
        self.moments_of(&q_star.0, multiplier)
    }

    /// [`NoiseModel::perturb`] of a line task vector.
    pub fn draw(
        &self,
        q_star: &TaskVector,
        multiplier: f64,
        seed: u64,
        level: u64,
        shot: u64,
    ) -> TaskVector {
        TaskVector(self.perturb(&q_star.0, multiplier, seed, level, shot))
    }

    /// [`NoiseModel::perturb_from`] of a line task vector.
    pub fn draw_from(
        &self,
        q_star: &TaskVector,
        multiplier: f64,
        rng: &mut ChaCha12Rng,
    ) -> TaskVector {
        TaskVector(self.perturb_from(&q_star.0, multiplier, rng))
    }
}

impl<const N: usize> NoiseModel<N> {
    /// Validate and build a noise model for `task`, of size n = `N`.
    ///
    /// * `task`: the task whose vector is perturbed; its n must be `N`
    ///   ([`NoiseError::TaskSize`] otherwise).
    /// * `distribution`: shape of the noise (see [`Distribution`]).
    /// * `sigma`: per component, in task-vector order: `Some(s)` perturbs the
    ///   component with scale `s`, `None` leaves it at q*. `s` is, in the component's SI
    ///   unit, the standard deviation for Gaussian, the interval
    ///   width for Uniform01 and the std before truncation for TruncatedGaussian; for
    ///   Lognormal it is the dimensionless std of ln|q_i|. `s` must be finite and >= 0;
    ///   0 is allowed (the component still consumes its draw, so other components' draws
    ///   are unaffected).
    /// * `correlation`: optional correlation matrix (dimensionless) over the perturbed
    ///   components in task order; `None` means independent components. It must be k x k
    ///   for k perturbed components, finite, symmetric and with unit diagonal within
    ///   [`CORRELATION_TOLERANCE`](crate::CORRELATION_TOLERANCE), and positive definite
    ///   (every Cholesky pivot above it). Only allowed with [`Distribution::Gaussian`].
    ///
    /// At least one component must be perturbed. The checks run in that order (task size,
    /// sigmas, at least one perturbed, distribution, dimension, finiteness, diagonal,
    /// symmetry, definiteness) and the first failure is returned.
    pub fn for_task(
        task: &'static TaskSpec,
        distribution: Distribution,
        sigma: [Option<f64>; N],
        correlation: Option<DMatrix<f64>>,
    ) -> Result<NoiseModel<N>, NoiseError<TaskComponent>> {
        if task.n() != N {
            return Err(NoiseError::TaskSize {
                task,
                n: task.n(),
                given: N,
            });
        }
        let mut sigma_full = [0.0; N];
        let mut perturbed = [TaskComponent { task, index: 0 }; N];
        let mut n = 0;
        for (index, s) in sigma.into_iter().enumerate() {
            let Some(value) = s else { continue };
            let component = TaskComponent { task, index };
            if !value.is_finite() || value < 0.0 {
                return Err(NoiseError::InvalidSigma { component, value });
            }
            sigma_full[index] = value;
            perturbed[n] = component;
            n += 1;
        }
        if n == 0 {
            return Err(NoiseError::NothingPerturbed);
        }
        let perturbed_slice = &perturbed[..n];

        let mut covariance = Matrix::<N>::zeros();
        let mut mean_offset = [0.0; N];
        let mut scale_tril = Matrix::<N>::zeros();
        match distribution {
            Distribution::Uniform01 => {
                if correlation.is_some() {
                    return Err(NoiseError::CorrelationWithUniform);
                }
                for c in perturbed_slice {
                    let s = sigma_full[c.index];
                    covariance[(c.index, c.index)] = s * s / 12.0;
                    mean_offset[c.index] = s / 2.0;
                }
            }
            Distribution::Lognormal | Distribution::TruncatedGaussian => {
                if correlation.is_some() {
                    return Err(NoiseError::CorrelationNotSupported { distribution });
                }
                // The moments depend on q* and, non-linearly, on the multiplier: no fixed
                // matrix exists (see `covariance`).
                for c in perturbed_slice {
                    covariance[(c.index, c.index)] = f64::NAN;
                    mean_offset[c.index] = f64::NAN;
                }
            }
            Distribution::Gaussian => {
                let rho = match correlation {
                    Some(m) => validate_correlation::<N>(&m, perturbed_slice)?,
                    None => Matrix::<N>::identity(),
                };
                let chol = cholesky(&rho, perturbed_slice)?;
                for (i, ci) in perturbed_slice.iter().enumerate() {
                    let si = sigma_full[ci.index];
                    for (j, cj) in perturbed_slice.iter().enumerate() {
                        let sj = sigma_full[cj.index];
                        covariance[(ci.index, cj.index)] = si * sj * rho[(i, j)];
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

    /// [`NoiseModel::for_task`] with the sigmas given by component name
    /// (canonical or short alias of the task's [`TaskSpec`], in any order);
    /// components not named are not perturbed. A task whose n is not `N` is
    /// [`NoiseError::TaskSize`], a name the task does not have
    /// [`NoiseError::UnknownComponent`], a component given twice (by either
    /// name) [`NoiseError::DuplicateSigma`]; these are checked in that order,
    /// before the values and the correlation ([`NoiseModel::for_task`]).
    pub fn from_names(
        task: &'static TaskSpec,
        distribution: Distribution,
        sigmas: &[(&str, f64)],
        correlation: Option<DMatrix<f64>>,
    ) -> Result<NoiseModel<N>, NoiseError<TaskComponent>> {
        if task.n() != N {
            return Err(NoiseError::TaskSize {
                task,
                n: task.n(),
                given: N,
            });
        }
        let mut sigma = [None; N];
        for &(name, value) in sigmas {
            let index = task
                .index(name)
                .map_err(|e| NoiseError::UnknownComponent { name: e.name, task })?;
            if sigma[index].is_some() {
                return Err(NoiseError::DuplicateSigma {
                    component: TaskComponent { task, index },
                });
            }
            sigma[index] = Some(value);
        }
        NoiseModel::for_task(task, distribution, sigma, correlation)
    }

    /// The task whose vector the model perturbs.
    pub fn task(&self) -> &'static TaskSpec {
        self.perturbed[0].task
    }

    /// The noise distribution.
    pub fn distribution(&self) -> Distribution {
        self.distribution
    }

    /// The perturbed components, in task-vector order.
    pub fn perturbed(&self) -> &[TaskComponent] {
        &self.perturbed[..self.n_perturbed]
    }

    /// Sigma per component (in task-vector order) as given, 0 for unperturbed
    /// components: the standard deviation (SI) for Gaussian, the interval width (SI) for
    /// Uniform01, the std before truncation (SI) for TruncatedGaussian, the std of
    /// ln|q_i| (dimensionless) for Lognormal. It is a standard deviation of q_i only for
    /// Gaussian; [`NoiseModel::moments_of`]`(..).std()` gives the std of every shape.
    pub fn sigma(&self) -> [f64; N] {
        self.sigma
    }

    /// Full n x n covariance of the noise q - q* at multiplier 1, in task-vector order,
    /// in products of the components' SI units. Rows and columns of
    /// unperturbed components are zero. Gaussian: sigma_i sigma_j rho_ij. Uniform01:
    /// diagonal sigma_i^2 / 12 (the covariance of sigma · U). At multiplier m it scales
    /// by m^2. Lognormal and TruncatedGaussian have no such fixed matrix (their moments
    /// depend on q* and not as m^2 on the multiplier): their perturbed diagonal entries
    /// are NaN; use [`NoiseModel::moments_of`].
    pub fn covariance(&self) -> SMatrix<f64, N, N> {
        self.covariance
    }

    /// Mean of the noise q - q* at multiplier 1, per component in SI units: 0 for
    /// Gaussian, sigma_i / 2 for Uniform01 (the thesis's bias). At multiplier m it scales
    /// by m. NaN on the perturbed components of Lognormal and TruncatedGaussian (see
    /// [`NoiseModel::covariance`]); use [`NoiseModel::moments_of`].
    pub fn mean_offset(&self) -> [f64; N] {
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
    pub fn moments_of(&self, q_star: &[f64; N], multiplier: f64) -> NoiseMoments<N> {
        let mut out = NoiseMoments::gaussian([[0.0; N]; N]);
        let per_component = |shape: fn(f64, f64) -> shapes::Shape, out: &mut NoiseMoments<N>| {
            for c in self.perturbed() {
                let i = c.index;
                let sh = shape(q_star[i], multiplier * self.sigma[i]);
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
                        out.factor[ci.index][cj.index] = multiplier * self.scale_tril[(i, j)];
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
    /// Gaussian: q = q* + multiplier · (L z), with z the first k standard-normal draws of
    /// the shot's stream (one per perturbed component, in task order) and
    /// L = diag(sigma_perturbed) · cholesky(correlation). Uniform01:
    /// q_i = q*_i + (multiplier · sigma_i) · U_i, with U_i the first k standard uniform
    /// draws on [0, 1) (`rand`'s 53-bit `StandardUniform`). Unperturbed components are
    /// returned exactly as in q*. Does not allocate.
    ///
    /// Lognormal: q_i = q*_i · exp(multiplier · sigma_i · z_i) with z_i the first k
    /// standard-normal draws. TruncatedGaussian: for each perturbed component in task
    /// order, a 32-byte key drawn from the shot's stream seeds a ChaCha12 stream on which
    /// q*_i + multiplier · sigma_i · z is proposed until it has the sign of q*_i (> 0 for
    /// q*_i >= 0); one key per component whatever the number of proposals.
    ///
    /// Normals come from `rand_distr`'s ziggurat [`StandardNormal`], whose algorithm is not
    /// guaranteed value-stable across `rand_distr` releases; the crate's pinned-stream tests
    /// fail if an upgrade changes the draws.
    pub fn perturb(
        &self,
        q_star: &[f64; N],
        multiplier: f64,
        seed: u64,
        level: u64,
        shot: u64,
    ) -> [f64; N] {
        self.perturb_from(q_star, multiplier, &mut shot_rng(seed, level, shot))
    }

    /// [`NoiseModel::perturb`] from the stream `rng` (positioned at its start:
    /// [`shot_rng`] for a shot, [`crate::trial_rng`] for a trial of a
    /// sequence).
    pub fn perturb_from(
        &self,
        q_star: &[f64; N],
        multiplier: f64,
        rng: &mut ChaCha12Rng,
    ) -> [f64; N] {
        let mut q = *q_star;
        match self.distribution {
            Distribution::Gaussian => {
                let mut z = [0.0; N];
                for zk in &mut z[..self.n_perturbed] {
                    *zk = rng.sample(StandardNormal);
                }
                for (i, c) in self.perturbed().iter().enumerate() {
                    let delta: f64 = (0..=i).map(|j| self.scale_tril[(i, j)] * z[j]).sum();
                    q[c.index] += multiplier * delta;
                }
            }
            Distribution::Uniform01 => {
                for c in self.perturbed() {
                    let u: f64 = rng.random();
                    q[c.index] += multiplier * self.sigma[c.index] * u;
                }
            }
            Distribution::Lognormal => {
                for c in self.perturbed() {
                    let z: f64 = rng.sample(StandardNormal);
                    q[c.index] *= (multiplier * self.sigma[c.index] * z).exp();
                }
            }
            Distribution::TruncatedGaussian => {
                for c in self.perturbed() {
                    // Each component takes one 256-bit key from the shot's stream and
                    // rejects on its own ChaCha12 stream, so the variable number of
                    // proposals never shifts another component's draws.
                    let key: [u8; 32] = rng.random();
                    let mut own = ChaCha12Rng::from_seed(key);
                    let (center, scale) = (q_star[c.index], multiplier * self.sigma[c.index]);
                    q[c.index] = truncated_draw(center, scale, &mut own);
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
