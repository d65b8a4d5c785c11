//! Delta-method predictions of the goal error's mean and variance for a
//! perturbation with covariance Sigma (and mean offset mu) around q*.
//!
//! With f(q* + d) ~ f + g.d + 1/2 d^T H d and d ~ (mu, Sigma):
//! mean shift = g.mu + 1/2 tr(H Sigma) + 1/2 mu^T H mu,
//! linear variance = g^T Sigma g,
//! second-order variance (Gaussian d, mu = 0) = g^T Sigma g + 1/2 tr((H Sigma)^2).

use crate::task::N_TASK;

type Mat = [[f64; N_TASK]; N_TASK];

fn mat_mul(a: &Mat, b: &Mat) -> Mat {
    let mut c = [[0.0; N_TASK]; N_TASK];
    for i in 0..N_TASK {
        for k in 0..N_TASK {
            for j in 0..N_TASK {
                c[i][j] += a[i][k] * b[k][j];
            }
        }
    }
    c
}

fn quad(v: &[f64; N_TASK], m: &Mat) -> f64 {
    (0..N_TASK)
        .map(|i| (0..N_TASK).map(|j| v[i] * m[i][j] * v[j]).sum::<f64>())
        .sum()
}

/// Linear prediction of the goal-error variance g^T Sigma g, m^2.
pub fn linear_variance(grad: &[f64; N_TASK], cov: &Mat) -> f64 {
    quad(grad, cov)
}

/// Second-order mean shift g.mu + 1/2 tr(H Sigma) + 1/2 mu^T H mu, m.
pub fn mean_shift(grad: &[f64; N_TASK], hess: &Mat, cov: &Mat, mu: &[f64; N_TASK]) -> f64 {
    let hs = mat_mul(hess, cov);
    let tr: f64 = (0..N_TASK).map(|i| hs[i][i]).sum();
    let g_mu: f64 = (0..N_TASK).map(|i| grad[i] * mu[i]).sum();
    g_mu + 0.5 * tr + 0.5 * quad(mu, hess)
}

/// Second-order variance for Gaussian noise: g^T Sigma g + 1/2 tr((H Sigma)^2), m^2.
pub fn second_order_variance(grad: &[f64; N_TASK], hess: &Mat, cov: &Mat) -> f64 {
    let hs = mat_mul(hess, cov);
    let hs2 = mat_mul(&hs, &hs);
    let tr: f64 = (0..N_TASK).map(|i| hs2[i][i]).sum();
    linear_variance(grad, cov) + 0.5 * tr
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
        let mut h = [[0.0; N_TASK]; N_TASK];
        h[2][2] = 2.0 * b;
        let mut cov = [[0.0; N_TASK]; N_TASK];
        cov[2][2] = s * s;
        let mu = [0.0; N_TASK];
        assert!((mean_shift(&g, &h, &cov, &mu) - b * s * s).abs() < 1e-15);
        let want = a * a * s * s + 2.0 * b * b * s.powi(4);
        assert!((second_order_variance(&g, &h, &cov) - want).abs() < 1e-15);
        assert!((linear_variance(&g, &cov) - a * a * s * s).abs() < 1e-15);
    }
}
