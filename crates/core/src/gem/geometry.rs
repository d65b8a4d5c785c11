//! GEM geometry at q*: sensitivity, unit normal, tangent basis, and the
//! per-shot split of a deviation into normal and tangent parts.
//!
//! In scaled coordinates u = S^-1 (q - q*) restricted to a subset of the
//! components, the goal function's Jacobian is the 1 x k row
//! g = (s_i df/dq_i)_i. Its one singular value |g| is the sensitivity, the
//! unit normal is n = g/|g|, and the tangent space of the GEM is n's
//! orthogonal complement.

use crate::task::{Component, TaskVector, N_TASK};

/// The GEM's linear geometry at q* over a subset of the task components.
#[derive(Clone, Debug, PartialEq)]
pub struct Geometry {
    /// Components spanned, in task order.
    pub subset: Vec<Component>,
    /// The operating point q*.
    pub q_star: TaskVector,
    /// Full gradient df/dq in SI units (all 7 components).
    pub gradient: [f64; N_TASK],
    /// Scale vector s (SI units per unit of u).
    pub scales: [f64; N_TASK],
    /// Scaled gradient over the subset, g_i = s_i df/dq_i (m).
    pub scaled_gradient: Vec<f64>,
    /// Sensitivity |g|, m per unit of u.
    pub sensitivity: f64,
    /// Unit normal n = g / |g| over the subset.
    pub normal: Vec<f64>,
    /// Orthonormal basis b_1..b_{k-1} of the (k-1)-dimensional tangent
    /// space, each vector over the subset (dimensionless): columns 2..k of
    /// the Householder reflection H = I - 2 v v^T / (v^T v),
    /// v = n + sign(n_1) e_1, which maps e_1 to -sign(n_1) n. Empty for a
    /// one-component subset.
    pub tangent_basis: Vec<Vec<f64>>,
}

/// A deviation split into its goal-relevant and goal-equivalent parts.
#[derive(Clone, Debug, PartialEq)]
pub struct Split {
    /// Signed normal component u . n (dimensionless).
    pub normal: f64,
    /// Tangent magnitude |u - (u . n) n| (dimensionless).
    pub tangent: f64,
    /// Tangent vector u - (u . n) n over the subset (dimensionless).
    pub tangent_vector: Vec<f64>,
    /// Signed tangent coordinates t_i = b_i . u of u in
    /// [`Geometry::tangent_basis`] (k - 1 numbers, dimensionless), so that
    /// sum_i t_i b_i = u - (u . n) n and sum_i t_i^2 = tangent^2.
    pub tangent_coordinates: Vec<f64>,
    /// Linear prediction of the goal error, grad f . (q - q*) over all 7
    /// components, m.
    pub linear_error: f64,
}

/// Why a geometry cannot be built.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum GeometryError {
    /// The subset is empty or repeats a component.
    #[error("the GEM subset must name at least one component, each once")]
    BadSubset,
    /// A scale on the subset is zero or non-finite.
    #[error("every scale on the GEM subset must be finite and non-zero")]
    BadScale,
    /// The gradient vanishes on the subset: no normal direction.
    #[error("the scaled gradient vanishes on the subset: the GEM normal is undefined")]
    ZeroGradient,
}

impl Geometry {
    /// Build the geometry from the gradient at q* and the scales.
    pub fn new(
        q_star: TaskVector,
        gradient: [f64; N_TASK],
        scales: [f64; N_TASK],
        subset: &[Component],
    ) -> Result<Geometry, GeometryError> {
        let mut sub: Vec<Component> = subset.to_vec();
        sub.sort();
        sub.dedup();
        if sub.is_empty() || sub.len() != subset.len() {
            return Err(GeometryError::BadSubset);
        }
        let g: Vec<f64> = sub
            .iter()
            .map(|c| scales[c.index()] * gradient[c.index()])
            .collect();
        let sensitivity = g.iter().map(|v| v * v).sum::<f64>().sqrt();
        if !(sensitivity > 0.0 && sensitivity.is_finite()) {
            return Err(GeometryError::ZeroGradient);
        }
        let normal: Vec<f64> = g.iter().map(|v| v / sensitivity).collect();
        let tangent_basis = complement(&normal);
        Ok(Geometry {
            subset: sub,
            q_star,
            gradient,
            scales,
            scaled_gradient: g,
            sensitivity,
            normal,
            tangent_basis,
        })
    }

    /// Scaled deviation u of `q` over the subset.
    pub fn scaled_deviation(&self, q: &TaskVector) -> Vec<f64> {
        self.subset
            .iter()
            .map(|c| (q.get(*c) - self.q_star.get(*c)) / self.scales[c.index()])
            .collect()
    }

    /// Split the deviation q - q* into normal and tangent parts.
    pub fn split(&self, q: &TaskVector) -> Split {
        let u = self.scaled_deviation(q);
        let normal: f64 = u.iter().zip(&self.normal).map(|(a, b)| a * b).sum();
        let tangent_vector: Vec<f64> = u
            .iter()
            .zip(&self.normal)
            .map(|(a, n)| a - normal * n)
            .collect();
        let tangent = tangent_vector.iter().map(|v| v * v).sum::<f64>().sqrt();
        let tangent_coordinates = self
            .tangent_basis
            .iter()
            .map(|b| b.iter().zip(&u).map(|(x, y)| x * y).sum())
            .collect();
        let linear_error = (0..N_TASK)
            .map(|i| self.gradient[i] * (q.0[i] - self.q_star.0[i]))
            .sum();
        Split {
            normal,
            tangent,
            tangent_vector,
            tangent_coordinates,
            linear_error,
        }
    }

    /// The tangent plane solved for one component of the subset, in SI units:
    /// dq_c = -(df/dq_c)^-1 sum_{i != c} df/dq_i dq_i over the subset (the
    /// thesis's eq 29 with its missing minus sign restored). `deltas` gives
    /// dq_i for the other subset components in subset order (skipping c).
    /// Returns `None` if c is not in the subset, the count is wrong, or
    /// df/dq_c = 0.
    pub fn plane_solve(&self, c: Component, deltas: &[f64]) -> Option<f64> {
        let pos = self.subset.iter().position(|x| *x == c)?;
        if deltas.len() + 1 != self.subset.len() || self.gradient[c.index()] == 0.0 {
            return None;
        }
        let others = self
            .subset
            .iter()
            .enumerate()
            .filter(|(i, _)| *i != pos)
            .map(|(_, x)| *x);
        let s: f64 = others
            .zip(deltas)
            .map(|(x, d)| self.gradient[x.index()] * d)
            .sum();
        Some(-s / self.gradient[c.index()])
    }
}

/// The population values of the UCM variance split that the summary
/// estimates from the shots, for noise of covariance Sigma: with
/// Sigma_u = S^-1 Sigma S^-1 restricted to the subset (k components),
/// V_ORT = n^T Sigma_u n, V_TOT = tr(Sigma_u) / k,
/// V_UCM = (tr(Sigma_u) - V_ORT) / (k - 1), dV = (V_UCM - V_ORT) / V_TOT and
/// dVz = 1/2 ln((k + dV) / (k/(k-1) - dV)). They depend only on the injected
/// noise and the normal, never on the simulated outcomes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PopulationUcm {
    /// V_UCM per tangent DOF (dimensionless, scaled coordinates).
    pub v_ucm: f64,
    /// V_ORT, the variance along the normal (dimensionless).
    pub v_ort: f64,
    /// V_TOT per DOF (dimensionless).
    pub v_tot: f64,
    /// dV = (V_UCM - V_ORT) / V_TOT; k/(k-1) (1 - k V_ORT / tr Sigma_u).
    pub dv: f64,
    /// dVz of `dv`.
    pub dvz: f64,
    /// dVz at dV = 0, 1/2 ln(k - 1): the value of "no synergy".
    pub dvz_baseline: f64,
    /// Standard deviation of the sample dV over `shots` Gaussian shots (delta
    /// method on the Wishart sample covariance): with a = n^T S n and
    /// b = tr S, dV = k/(k-1) - k^2/(k-1) a/b and
    /// Var(tr(A S), tr(B S)) = 2 tr(A Sigma_u B Sigma_u) / (N - 1). For
    /// isotropic Sigma_u it is sqrt(2k / ((k-1)(N-1))). For other shapes the
    /// fourth cumulant adds to it.
    pub dv_sd: f64,
}

impl Geometry {
    /// The population UCM split for noise covariance `cov` (7 x 7, products
    /// of SI units, indexed by [`Component::index`]) and `shots` shots per
    /// level. `None` for a one-component subset (no tangent space) or a
    /// covariance with no variance on the subset.
    pub fn population_ucm(
        &self,
        cov: &[[f64; N_TASK]; N_TASK],
        shots: u64,
    ) -> Option<PopulationUcm> {
        let k = self.subset.len();
        if k < 2 || shots < 2 {
            return None;
        }
        let idx: Vec<usize> = self.subset.iter().map(|c| c.index()).collect();
        let su: Vec<Vec<f64>> = idx
            .iter()
            .map(|&i| {
                idx.iter()
                    .map(|&j| cov[i][j] / (self.scales[i] * self.scales[j]))
                    .collect()
            })
            .collect();
        let n = &self.normal;
        let mat_vec = |m: &[Vec<f64>], v: &[f64]| -> Vec<f64> {
            m.iter()
                .map(|row| row.iter().zip(v).map(|(a, b)| a * b).sum())
                .collect()
        };
        let dot = |a: &[f64], b: &[f64]| -> f64 { a.iter().zip(b).map(|(x, y)| x * y).sum() };
        let sn = mat_vec(&su, n);
        let a = dot(n, &sn);
        let b: f64 = (0..k).map(|i| su[i][i]).sum();
        if b.is_nan() || b <= 0.0 {
            return None;
        }
        let kf = k as f64;
        let v_tot = b / kf;
        let v_ucm = (b - a) / (kf - 1.0);
        let dv = (v_ucm - a) / v_tot;
        let dvz = 0.5 * ((kf + dv) / (kf / (kf - 1.0) - dv)).ln();
        // tr(A S A S) = a^2, tr(A S I S) = |S n|^2, tr(S S) = |S|_F^2.
        let dof = shots as f64 - 1.0;
        let var_a = 2.0 * a * a / dof;
        let cov_ab = 2.0 * dot(&sn, &sn) / dof;
        let var_b = 2.0 * su.iter().flatten().map(|v| v * v).sum::<f64>() / dof;
        let r = a / b;
        let var_ratio = (var_a - 2.0 * r * cov_ab + r * r * var_b) / (b * b);
        Some(PopulationUcm {
            v_ucm,
            v_ort: a,
            v_tot,
            dv,
            dvz,
            dvz_baseline: 0.5 * (kf - 1.0).ln(),
            // A rounding-level negative is 0; a NaN stays NaN.
            dv_sd: kf * kf / (kf - 1.0)
                * if var_ratio < 0.0 {
                    0.0
                } else {
                    var_ratio.sqrt()
                },
        })
    }
}

/// An orthonormal basis of the complement of unit vector n (length k): the
/// columns 2..k of the Householder reflection that maps e1 to n.
fn complement(n: &[f64]) -> Vec<Vec<f64>> {
    let k = n.len();
    // v = n - sign * e1 with the sign that avoids cancellation; H = I - 2 v v^T / v^T v
    // maps e1 to +-n and its other columns span n's orthogonal complement.
    let sign = if n[0] >= 0.0 { 1.0 } else { -1.0 };
    let mut v = n.to_vec();
    v[0] += sign;
    let vv: f64 = v.iter().map(|x| x * x).sum();
    (1..k)
        .map(|j| {
            (0..k)
                .map(|i| f64::from(u8::from(i == j)) - 2.0 * v[i] * v[j] / vv)
                .collect()
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dot(a: &[f64], b: &[f64]) -> f64 {
        a.iter().zip(b).map(|(x, y)| x * y).sum()
    }

    #[test]
    fn complement_is_orthonormal_and_orthogonal_to_n() {
        for n in [
            vec![1.0],
            vec![0.6, -0.8],
            vec![-0.2, 0.3, 0.5, -0.1, 0.7, 0.2, 0.26],
        ] {
            let norm = dot(&n, &n).sqrt();
            let n: Vec<f64> = n.iter().map(|x| x / norm).collect();
            let b = complement(&n);
            assert_eq!(b.len(), n.len() - 1);
            for (i, bi) in b.iter().enumerate() {
                assert!(dot(bi, &n).abs() < 1e-15);
                for (j, bj) in b.iter().enumerate() {
                    let want = if i == j { 1.0 } else { 0.0 };
                    assert!((dot(bi, bj) - want).abs() < 1e-15);
                }
            }
        }
    }
}
