//! Delta-method predictions of the mean and variance of the goal error for a
//! perturbation d = q - q* of the task vector.
//!
//! # The noise
//!
//! [`NoiseMoments`] describes d as d = mu + L z: mu is the mean of d, the
//! columns l_m of L are the displacements of independent *sources* z_m with
//! E z_m = 0, E z_m^2 = 1, skewness gamma_m = E z_m^3 and excess kurtosis
//! kappa_m = E z_m^4 - 3. So Sigma = L L^T, the third cumulant tensor of d is
//! sum_m gamma_m l_m (x) l_m (x) l_m and the fourth is
//! sum_m kappa_m l_m (x) l_m (x) l_m (x) l_m. Gaussian noise (any correlation)
//! has gamma = kappa = 0; every other shape is drawn independently per
//! component, so L is diagonal.
//!
//! # Two predictions
//!
//! Write g, H, T, Q for the first four derivatives of f and e = d - mu.
//!
//! * [`quadratic_moments`]: the exact mean and variance of the quadratic
//!   Taylor model f(q*) + g.d + 1/2 d^T H d at q*, for the given noise. The
//!   skewness term is O(eps^3), the last two O(eps^4). It leaves out the
//!   third-derivative terms of the same order O(eps^4), so it is the
//!   *quadratic-model* variance, not a consistent O(eps^4) one:
//!
//!   ```text
//!   mean shift = g.mu + 1/2 tr(H Sigma) + 1/2 mu^T H mu
//!   variance   = a^T Sigma a + sum_m gamma_m (a.l_m) H[l_m, l_m]
//!              + 1/2 tr((H Sigma)^2) + 1/4 sum_m kappa_m H[l_m, l_m]^2,   a = g + H mu
//!   ```
//!
//! * [`Expansion::moments`]: complete to O(eps^4) (every term of order <= 4 in
//!   the noise size eps). f is expanded at the noise mean q* + mu, so mu enters
//!   exactly and only the centred e is expanded; all derivatives are taken at
//!   q* + mu, and t = T[Sigma] = grad tr(H Sigma). The Gaussian isotropic case
//!   of the Q term is eps^4/8 Laplacian^2 f:
//!
//!   ```text
//!   variance   = g^T Sigma g + sum_m gamma_m (g.l_m) H[l_m, l_m]
//!              + 1/2 tr((H Sigma)^2) + 1/4 sum_m kappa_m H[l_m, l_m]^2
//!              + g^T Sigma t + 1/3 sum_m kappa_m (g.l_m) T[l_m, l_m, l_m]
//!   mean shift = f(q* + mu) - f(q*) + 1/2 tr(H Sigma)
//!              + 1/6 sum_m gamma_m T[l_m, l_m, l_m]
//!              + 1/24 (3 Q[Sigma, Sigma] + sum_m kappa_m Q[l_m, l_m, l_m, l_m])
//!   ```
//!
//! # Third and fourth derivatives
//!
//! They are taken by central differences of the *exact* (nested-dual)
//! Hessian along the source directions: with H+- = H(q +- h l_m),
//! T[l_m, ., .] = (H+ - H-) / (2h) and Q[l_m, l_m, ., .] = (H+ - 2 H + H-) / h^2.
//! One set of 2k Hessians (k sources) gives both contractions the formulas
//! need. Nested duals could give T exactly, but Q would need a fourth level
//! of nesting, whose strike-time correction needs a third Newton step (the
//! goal function applies two, exact to third order), and every nesting level
//! is another full instantiation of the integrator. The differences have an
//! O(h^2) truncation error and amplify the Hessian's own error by 1/h and
//! 1/h^2; [`RELATIVE_STEP`] balances the two (see its documentation).

use super::derivative::hessian;
use crate::error::ShotError;
use crate::goal::ShotConfig;
use crate::task::{TaskVector, N_TASK};

/// An n x n matrix over a task's components, in task order (n = 7, the
/// line task's, unless named).
pub type Mat<const N: usize = N_TASK> = [[f64; N]; N];

pub(crate) fn zero<const N: usize>() -> Mat<N> {
    [[0.0; N]; N]
}

pub(crate) fn mat_mul<const N: usize>(a: &Mat<N>, b: &Mat<N>) -> Mat<N> {
    let mut c = zero();
    for i in 0..N {
        for k in 0..N {
            for j in 0..N {
                c[i][j] += a[i][k] * b[k][j];
            }
        }
    }
    c
}

pub(crate) fn mat_vec<const N: usize>(m: &Mat<N>, v: &[f64; N]) -> [f64; N] {
    std::array::from_fn(|i| dot(&m[i], v))
}

pub(crate) fn dot<const N: usize>(a: &[f64; N], b: &[f64; N]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

pub(crate) fn quad<const N: usize>(v: &[f64; N], m: &Mat<N>) -> f64 {
    dot(v, &mat_vec(m, v))
}

pub(crate) fn trace<const N: usize>(m: &Mat<N>) -> f64 {
    (0..N).map(|i| m[i][i]).sum()
}

/// The first four moments of the perturbation d = q - q* = mu + L z of one
/// noise level (see the module documentation).
#[derive(Clone, Debug, PartialEq)]
pub struct NoiseMoments<const N: usize = N_TASK> {
    /// mu = E d per component, SI units of the component.
    pub mean: [f64; N],
    /// L: column m is the displacement l_m of source z_m, SI units of each
    /// row's component; Sigma = L L^T. Zero columns are unused sources.
    pub factor: Mat<N>,
    /// gamma_m = E z_m^3 of each source (dimensionless; 0 for symmetric noise).
    pub skewness: [f64; N],
    /// kappa_m = E z_m^4 - 3 of each source (dimensionless; 0 for Gaussian,
    /// -1.2 for uniform).
    pub excess_kurtosis: [f64; N],
}

impl<const N: usize> NoiseMoments<N> {
    /// Zero-mean Gaussian noise with factor `factor` (Sigma = L L^T).
    pub fn gaussian(factor: Mat<N>) -> NoiseMoments<N> {
        NoiseMoments {
            mean: [0.0; N],
            factor,
            skewness: [0.0; N],
            excess_kurtosis: [0.0; N],
        }
    }

    /// Sigma = L L^T, products of the components' SI units.
    pub fn covariance(&self) -> Mat<N> {
        let l = &self.factor;
        std::array::from_fn(|i| std::array::from_fn(|j| (0..N).map(|m| l[i][m] * l[j][m]).sum()))
    }

    /// Standard deviation of each component of d, sqrt(Sigma_ii), SI units.
    pub fn std(&self) -> [f64; N] {
        let c = self.covariance();
        std::array::from_fn(|i| c[i][i].sqrt())
    }

    /// Source direction l_m (column m of L), SI units.
    fn column(&self, m: usize) -> [f64; N] {
        std::array::from_fn(|i| self.factor[i][m])
    }
}

/// Mean and variance of the goal error f(q* + d) - y_T relative to f(q*).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Moments {
    /// E f(q* + d) - f(q*), m.
    pub mean_shift: f64,
    /// Var f(q* + d), m^2. Not clamped: a negative value (possible only when
    /// the expansion is used far outside its range) stays negative, and its
    /// square root NaN.
    pub variance: f64,
}

/// Linear prediction of the goal-error variance g^T Sigma g, m^2.
pub fn linear_variance<const N: usize>(grad: &[f64; N], cov: &Mat<N>) -> f64 {
    quad(grad, cov)
}

/// Mean of the quadratic model, g.mu + 1/2 tr(H Sigma) + 1/2 mu^T H mu, m
/// (the same as [`quadratic_moments`]' `mean_shift`, which holds for any
/// noise shape).
pub fn mean_shift<const N: usize>(
    grad: &[f64; N],
    hess: &Mat<N>,
    cov: &Mat<N>,
    mu: &[f64; N],
) -> f64 {
    let g_mu = dot(grad, mu);
    g_mu + 0.5 * trace(&mat_mul(hess, cov)) + 0.5 * quad(mu, hess)
}

/// Variance of the quadratic model for *zero-mean Gaussian* noise only:
/// g^T Sigma g + 1/2 tr((H Sigma)^2), m^2. It has no noise mean, skewness or
/// kurtosis; for any other noise use [`quadratic_moments`] (which equals this
/// for zero-mean Gaussian noise) or [`Expansion::moments`].
pub fn second_order_variance<const N: usize>(grad: &[f64; N], hess: &Mat<N>, cov: &Mat<N>) -> f64 {
    let hs = mat_mul(hess, cov);
    linear_variance(grad, cov) + 0.5 * trace(&mat_mul(&hs, &hs))
}

/// Exact mean and variance of the quadratic Taylor model at q*,
/// f(q*) + g.d + 1/2 d^T H d, for the noise `noise` (module documentation).
///
/// `grad` is df/dq at q* (m per SI unit), `hess` d2f/dq2 at q* (m per
/// product of SI units). Cheap: no evaluation of f.
pub fn quadratic_moments<const N: usize>(
    grad: &[f64; N],
    hess: &Mat<N>,
    noise: &NoiseMoments<N>,
) -> Moments {
    let mu = &noise.mean;
    let cov = noise.covariance();
    let h_mu = mat_vec(hess, mu);
    let a: [f64; N] = std::array::from_fn(|i| grad[i] + h_mu[i]);
    let hs = mat_mul(hess, &cov);
    let mut variance = quad(&a, &cov) + 0.5 * trace(&mat_mul(&hs, &hs));
    for m in 0..N {
        let l = noise.column(m);
        let hll = quad(&l, hess);
        variance +=
            noise.skewness[m] * dot(&a, &l) * hll + 0.25 * noise.excess_kurtosis[m] * hll * hll;
    }
    Moments {
        mean_shift: mean_shift(grad, hess, &cov, mu),
        variance,
    }
}

/// Default relative finite-difference step of [`expand`]: the step along a
/// source direction moves the component that moves most (relative to its
/// |q_i|, or to 1 SI unit where q_i = 0) by this fraction. It balances the
/// O(h^2) truncation error of the differences against the exact Hessian's
/// own error (about the integrator tolerance) amplified by 1/h (third
/// derivatives) and 1/h^2 (fourth). Measured at the sweep's operating point:
/// steps of 1e-3 and 9e-3 change the third-derivative variance term by
/// 6e-6 and 5e-5 of itself and the higher-order mean term by 4e-7 and 7e-6
/// (`crates/sampler/tests/delta.rs`).
pub const RELATIVE_STEP: f64 = 3e-3;

/// Derivatives of f at the noise mean q* + mu, up to the contractions of the
/// third and fourth derivatives along the noise sources that
/// [`Expansion::moments`] needs.
#[derive(Clone, Debug, PartialEq)]
pub struct Expansion<const N: usize = N_TASK> {
    /// The noise these derivatives were taken for.
    pub noise: NoiseMoments<N>,
    /// The expansion point q* + mu, SI.
    pub point: [f64; N],
    /// f(q* + mu), m.
    pub value: f64,
    /// df/dq at q* + mu, m per SI unit.
    pub grad: [f64; N],
    /// d2f/dq2 at q* + mu, m per product of SI units.
    pub hessian: Mat<N>,
    /// T[l_m, ., .] = sum_i T_ijk l_mi for each source m (zero for an unused
    /// source), m per product of the SI units of j and k.
    pub third: [Mat<N>; N],
    /// Q[l_m, l_m, ., .] for each source m, m per product of the SI units of
    /// j and k.
    pub fourth: [Mat<N>; N],
}

/// The expansion of the goal function at q* + mu for `noise`, from
/// 1 + 2k exact Hessians (k sources) at [`RELATIVE_STEP`].
pub fn expand(
    q_star: &TaskVector,
    cfg: &ShotConfig,
    noise: &NoiseMoments,
) -> Result<Expansion, ShotError> {
    expand_with(
        |q| hessian(&TaskVector(*q), cfg).map(|h| (h.value, h.grad, h.hessian)),
        &q_star.0,
        noise,
        RELATIVE_STEP,
    )
}

/// [`expand`] for any goal function given by `hessian_at(q)` = (f(q), df/dq,
/// d2f/dq2), with relative step `relative_step` (see [`RELATIVE_STEP`]).
pub fn expand_with<E, const N: usize>(
    mut hessian_at: impl FnMut(&[f64; N]) -> Result<(f64, [f64; N], Mat<N>), E>,
    q_star: &[f64; N],
    noise: &NoiseMoments<N>,
    relative_step: f64,
) -> Result<Expansion<N>, E> {
    let point: [f64; N] = std::array::from_fn(|i| q_star[i] + noise.mean[i]);
    let (value, grad, hess) = hessian_at(&point)?;
    let mut third = [zero(); N];
    let mut fourth = [zero(); N];
    for m in 0..N {
        let l = noise.column(m);
        let reach = (0..N)
            .map(|i| {
                let typical = if point[i] != 0.0 { point[i].abs() } else { 1.0 };
                l[i].abs() / typical
            })
            .fold(0.0, f64::max);
        if reach == 0.0 {
            continue;
        }
        let h = relative_step / reach;
        let at = |sign: f64| -> [f64; N] { std::array::from_fn(|i| point[i] + sign * h * l[i]) };
        let (_, _, hp) = hessian_at(&at(1.0))?;
        let (_, _, hm) = hessian_at(&at(-1.0))?;
        for j in 0..N {
            for k in 0..N {
                third[m][j][k] = (hp[j][k] - hm[j][k]) / (2.0 * h);
                fourth[m][j][k] = (hp[j][k] - 2.0 * hess[j][k] + hm[j][k]) / (h * h);
            }
        }
    }
    Ok(Expansion {
        noise: noise.clone(),
        point,
        value,
        grad,
        hessian: hess,
        third,
        fourth,
    })
}

/// The parts of [`Expansion::moments`] that the quadratic model lacks.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CompleteMoments {
    /// The complete O(eps^4) mean shift and variance.
    pub moments: Moments,
    /// The variance's third-derivative terms
    /// g^T Sigma grad tr(H Sigma) + 1/3 sum_m kappa_m (g.l_m) T[l_m, l_m, l_m], m^2.
    pub third_derivative_variance: f64,
    /// The mean's third- and fourth-derivative terms
    /// 1/6 sum_m gamma_m T[l_m^3] + 1/24 (3 Q[Sigma, Sigma] + sum_m kappa_m Q[l_m^4]), m.
    pub higher_order_mean: f64,
}

impl<const N: usize> Expansion<N> {
    /// Mean and variance complete to O(eps^4) (module documentation), given
    /// `f_star` = f(q*) in m (the mean shift is relative to it).
    pub fn moments(&self, f_star: f64) -> CompleteMoments {
        let noise = &self.noise;
        let (g, h) = (&self.grad, &self.hessian);
        let cov = noise.covariance();
        let hs = mat_mul(h, &cov);
        // t = T[Sigma] = sum_m T[l_m, l_m, .].
        let mut t = [0.0; N];
        let mut variance = quad(g, &cov) + 0.5 * trace(&mat_mul(&hs, &hs));
        let mut third_var = 0.0;
        let mut q_sigma_sigma = 0.0;
        let mut mean_higher = 0.0;
        for m in 0..N {
            let l = noise.column(m);
            let (gamma, kappa) = (noise.skewness[m], noise.excess_kurtosis[m]);
            let (gl, hll) = (dot(g, &l), quad(&l, h));
            let t_l = mat_vec(&self.third[m], &l);
            for (ti, v) in t.iter_mut().zip(t_l) {
                *ti += v;
            }
            let tlll = dot(&l, &t_l);
            let qllll = quad(&l, &self.fourth[m]);
            variance += gamma * gl * hll + 0.25 * kappa * hll * hll;
            third_var += kappa * gl * tlll / 3.0;
            q_sigma_sigma += trace(&mat_mul(&self.fourth[m], &cov));
            mean_higher += gamma * tlll / 6.0 + kappa * qllll / 24.0;
        }
        third_var += dot(g, &mat_vec(&cov, &t));
        mean_higher += 3.0 * q_sigma_sigma / 24.0;
        CompleteMoments {
            moments: Moments {
                mean_shift: self.value - f_star + 0.5 * trace(&hs) + mean_higher,
                variance: variance + third_var,
            },
            third_derivative_variance: third_var,
            higher_order_mean: mean_higher,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quadratic_in_one_variable_matches_closed_form() {
        // f = a x + b x^2 with x ~ N(0, s^2): mean b s^2, variance a^2 s^2 + 2 b^2 s^4.
        let (a, b, s) = (3.0, 0.7, 0.1);
        let mut g = [0.0; N_TASK];
        g[2] = a;
        let mut h = zero::<N_TASK>();
        h[2][2] = 2.0 * b;
        let mut l = zero::<N_TASK>();
        l[2][2] = s;
        let noise = NoiseMoments::gaussian(l);
        let cov = noise.covariance();
        let mu = [0.0; N_TASK];
        assert!((mean_shift(&g, &h, &cov, &mu) - b * s * s).abs() < 1e-15);
        let want = a * a * s * s + 2.0 * b * b * s.powi(4);
        assert!((second_order_variance(&g, &h, &cov) - want).abs() < 1e-15);
        assert!((linear_variance(&g, &cov) - a * a * s * s).abs() < 1e-15);
        let qm = quadratic_moments(&g, &h, &noise);
        assert!((qm.variance - want).abs() < 1e-15);
        assert!((qm.mean_shift - b * s * s).abs() < 1e-15);
    }

    #[test]
    fn quadratic_in_one_variable_with_skewed_shifted_noise() {
        // x = mu + s z with E z^3 = gamma, E z^4 - 3 = kappa, f = a x + b x^2:
        // Var f = Var((a + 2 b mu) s z + b s^2 z^2)
        //       = (a + 2 b mu)^2 s^2 + 2 (a + 2 b mu) b s^3 gamma + b^2 s^4 (2 + kappa).
        let (a, b, mu, s, gamma, kappa) = (3.0, 0.7, 0.2, 0.1, 0.8, 1.5);
        let mut g = [0.0; N_TASK];
        g[0] = a;
        let mut h = zero::<N_TASK>();
        h[0][0] = 2.0 * b;
        let mut noise = NoiseMoments::gaussian(zero::<N_TASK>());
        noise.factor[0][0] = s;
        noise.mean[0] = mu;
        noise.skewness[0] = gamma;
        noise.excess_kurtosis[0] = kappa;
        let am = a + 2.0 * b * mu;
        let want =
            am * am * s * s + 2.0 * am * b * s.powi(3) * gamma + b * b * s.powi(4) * (2.0 + kappa);
        let qm = quadratic_moments(&g, &h, &noise);
        assert!(
            (qm.variance - want).abs() < 1e-14,
            "{} vs {want}",
            qm.variance
        );
        assert!((qm.mean_shift - (a * mu + b * (mu * mu + s * s))).abs() < 1e-15);
    }
}
