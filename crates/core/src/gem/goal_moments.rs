//! Delta-method predictions of the mean and the m x m covariance of a
//! vector goal g(q* + d) for a perturbation d of the task vector: the
//! [`super::moments`] predictions generalised from one goal component to
//! m.
//!
//! Write g_k, H_k, T_k for the derivatives of goal component k, e = d - mu
//! with d = mu + L z as in [`super::moments`] (sources l_m of skewness
//! gamma_m and excess kurtosis kappa_m). Then:
//!
//! * linear: Cov(g_k, g_l) = g_k^T Sigma g_l;
//! * the quadratic models g_k(q*) + g_k.d + 1/2 d^T H_k d, exactly: with
//!   a_k = g_k + H_k mu and h_k,m = H_k[l_m, l_m],
//!
//!   ```text
//!   Cov_kl = a_k^T Sigma a_l + 1/2 tr(H_k Sigma H_l Sigma)
//!          + 1/2 sum_m gamma_m ((a_k.l_m) h_l,m + (a_l.l_m) h_k,m)
//!          + 1/4 sum_m kappa_m h_k,m h_l,m
//!   ```
//!
//!   since E[(a.e)(e^T H e)] = sum_m gamma_m (a.l_m) H[l_m, l_m] and
//!   Cov(e^T H_k e, e^T H_l e) = 2 tr(H_k Sigma H_l Sigma) + sum_m kappa_m
//!   h_k,m h_l,m; the mean shift of each component is 1/2 tr(H_k Sigma) +
//!   g_k.mu + 1/2 mu^T H_k mu;
//! * complete to O(eps^4), expanded at q* + mu: the quadratic terms with
//!   a_k = g_k, plus the third-derivative terms, t_k = T_k(Sigma),
//!
//!   ```text
//!   + 1/2 (g_k^T Sigma t_l + g_l^T Sigma t_k)
//!   + 1/6 sum_m kappa_m ((g_k.l_m) T_l[l_m^3] + (g_l.l_m) T_k[l_m^3])
//!   ```
//!
//!   (Cov(g_k.e, T_l[e, e, e]/6) = 1/2 g_k^T Sigma t_l + 1/6 sum_m kappa_m
//!   (g_k.l_m) T_l[l_m^3] by the Gaussian and the fourth-cumulant parts of
//!   E[e (x) e (x) e (x) e]); each component's mean shift is
//!   [`super::moments::Expansion::moments`]' complete one.
//!
//! Invariant: the diagonal of every covariance is the one-component
//! prediction of [`super::moments`] for that goal component, bit for bit
//! (it is computed by those functions), so for m = 1 every number is the
//! line task's.

use super::jacobian::hessians;
use super::moments::{
    dot, expand_with, mat_mul, mat_vec, quad, quadratic_moments, trace, Expansion, Mat,
    NoiseMoments, RELATIVE_STEP,
};
use crate::error::ShotError;
use crate::goal::TaskConfig;
use crate::task::Goal;
use std::collections::HashMap;

/// Mean shift and covariance of a vector goal.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GoalMoments<const M: usize> {
    /// E g(q* + d) - g(q*) per goal component, in the goal's units.
    pub mean_shift: [f64; M],
    /// Cov(g_k, g_l), the goal's units squared.
    pub covariance: [[f64; M]; M],
}

/// The linear prediction J Sigma J^T (m x m).
pub fn linear_goal_covariance<const N: usize, const M: usize>(
    jacobian: &[[f64; N]; M],
    cov: &Mat<N>,
) -> [[f64; M]; M] {
    std::array::from_fn(|k| std::array::from_fn(|l| dot(&jacobian[k], &mat_vec(cov, &jacobian[l]))))
}

/// The column m of the noise factor.
fn column<const N: usize>(noise: &NoiseMoments<N>, m: usize) -> [f64; N] {
    std::array::from_fn(|i| noise.factor[i][m])
}

/// The exact mean shift and covariance of the quadratic models of every
/// goal component (module documentation).
pub fn quadratic_goal_moments<const N: usize, const M: usize>(
    jacobian: &[[f64; N]; M],
    hessians: &[Mat<N>; M],
    noise: &NoiseMoments<N>,
) -> GoalMoments<M> {
    let one: [_; M] = std::array::from_fn(|k| quadratic_moments(&jacobian[k], &hessians[k], noise));
    let cov = noise.covariance();
    let mu = &noise.mean;
    let a: [[f64; N]; M] = std::array::from_fn(|k| {
        let h_mu = mat_vec(&hessians[k], mu);
        std::array::from_fn(|i| jacobian[k][i] + h_mu[i])
    });
    let hs: [Mat<N>; M] = std::array::from_fn(|k| mat_mul(&hessians[k], &cov));
    let mut covariance = [[0.0; M]; M];
    for k in 0..M {
        for l in 0..M {
            if k == l {
                covariance[k][k] = one[k].variance;
                continue;
            }
            let mut c = dot(&a[k], &mat_vec(&cov, &a[l])) + 0.5 * trace(&mat_mul(&hs[k], &hs[l]));
            for m in 0..N {
                let lm = column(noise, m);
                let (hk, hl) = (quad(&lm, &hessians[k]), quad(&lm, &hessians[l]));
                c += 0.5 * noise.skewness[m] * (dot(&a[k], &lm) * hl + dot(&a[l], &lm) * hk)
                    + 0.25 * noise.excess_kurtosis[m] * hk * hl;
            }
            covariance[k][l] = c;
        }
    }
    GoalMoments {
        mean_shift: one.map(|m| m.mean_shift),
        covariance,
    }
}

/// The expansion of every goal component of task `T` at q* + mu for
/// `noise` ([`super::moments::expand`] per component), from 1 + 2k nested
/// dual solves (k sources): each solve gives every component's Hessian.
pub fn expand_goal<T: Goal<N, M>, const N: usize, const M: usize>(
    q_star: &[f64; N],
    cfg: &TaskConfig<T>,
    noise: &NoiseMoments<N>,
) -> Result<[Expansion<N>; M], ShotError> {
    let mut memo: HashMap<[u64; N], super::jacobian::Hessians<N, M>> = HashMap::new();
    let mut at = |q: &[f64; N]| -> Result<super::jacobian::Hessians<N, M>, ShotError> {
        let key = q.map(f64::to_bits);
        if let Some(h) = memo.get(&key) {
            return Ok(*h);
        }
        let h = hessians(q, cfg)?;
        memo.insert(key, h);
        Ok(h)
    };
    let mut out = Vec::with_capacity(M);
    for k in 0..M {
        out.push(expand_with(
            |q: &[f64; N]| at(q).map(|h| (h.value[k], h.jacobian[k], h.hessians[k])),
            q_star,
            noise,
            RELATIVE_STEP,
        )?);
    }
    Ok(out.try_into().expect("M expansions"))
}

/// The mean shift and covariance complete to O(eps^4) (module
/// documentation), given g(q*) (the mean shift is relative to it).
pub fn complete_goal_moments<const N: usize, const M: usize>(
    expansions: &[Expansion<N>; M],
    g_star: &[f64; M],
) -> GoalMoments<M> {
    let one: [_; M] = std::array::from_fn(|k| expansions[k].moments(g_star[k]).moments);
    let noise = &expansions[0].noise;
    let cov = noise.covariance();
    let hs: [Mat<N>; M] = std::array::from_fn(|k| mat_mul(&expansions[k].hessian, &cov));
    // t_k = T_k[Sigma] = sum_m T_k[l_m, l_m, .].
    let t: [[f64; N]; M] = std::array::from_fn(|k| {
        let mut t = [0.0; N];
        for m in 0..N {
            let tl = mat_vec(&expansions[k].third[m], &column(noise, m));
            for (ti, v) in t.iter_mut().zip(tl) {
                *ti += v;
            }
        }
        t
    });
    let mut covariance = [[0.0; M]; M];
    for k in 0..M {
        for l in 0..M {
            if k == l {
                covariance[k][k] = one[k].variance;
                continue;
            }
            let (ek, el) = (&expansions[k], &expansions[l]);
            let (gk, gl) = (&ek.grad, &el.grad);
            let mut c = dot(gk, &mat_vec(&cov, gl))
                + 0.5 * trace(&mat_mul(&hs[k], &hs[l]))
                + 0.5 * (dot(gk, &mat_vec(&cov, &t[l])) + dot(gl, &mat_vec(&cov, &t[k])));
            for m in 0..N {
                let lm = column(noise, m);
                let (hk, hl) = (quad(&lm, &ek.hessian), quad(&lm, &el.hessian));
                let tk = dot(&lm, &mat_vec(&ek.third[m], &lm));
                let tl = dot(&lm, &mat_vec(&el.third[m], &lm));
                let (gam, kap) = (noise.skewness[m], noise.excess_kurtosis[m]);
                let (gkl, gll) = (dot(gk, &lm), dot(gl, &lm));
                c += 0.5 * gam * (gkl * hl + gll * hk)
                    + 0.25 * kap * hk * hl
                    + kap * (gkl * tl + gll * tk) / 6.0;
            }
            covariance[k][l] = c;
        }
    }
    GoalMoments {
        mean_shift: one.map(|m| m.mean_shift),
        covariance,
    }
}
