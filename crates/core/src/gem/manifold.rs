//! The GEM of a goal with m >= 1 components: its normal and tangent spaces
//! at q*, their bases and projectors, and the population UCM split of a
//! noise covariance over them.
//!
//! In scaled coordinates u = S^-1 (q - q*) over a subset of k components,
//! the goal's Jacobian is the m x k matrix J_s = (s_i dg_j/dq_i). The
//! normal space of the GEM is J_s's row space (the directions that move
//! the goal), the tangent space its null space (the goal-equivalent
//! directions), of dimensions m and k - m. With the singular value
//! decomposition J_s = U diag(sigma) V^T:
//!
//! * the sensitivities are the singular values sigma_1 >= .. >= sigma_m
//!   (goal units per unit of u): sigma_1 is the largest goal change per
//!   unit of scaled deviation, sigma_m the smallest over the normal space;
//! * the normal basis is V's columns v_1..v_m in that order, each paired
//!   with its goal direction u_i (J_s v_i = sigma_i u_i); the sign makes
//!   u_i's largest component positive (for m = 1, u = 1 and v = J_s/|J_s|,
//!   the line task's unit normal);
//! * the tangent basis is the last k - m columns of the Householder QR
//!   factor of [v_1 .. v_m] (for m = 1 the line task's Householder
//!   construction, column for column);
//! * P_N = sum_i v_i v_i^T and P_T = I - P_N project on the two spaces.
//!
//! The SVD is Hestenes' one-sided Jacobi method on the rows of J_s (plane
//! rotations between pairs of rows until they are orthogonal; their norms
//! are then the singular values), which is accurate to rounding in every
//! singular value; for m = 1 it is the row's norm and no rotation.
//!
//! # The UCM split
//!
//! For noise covariance Sigma (SI), Sigma_s = S^-1 Sigma S^-1 over the
//! subset (Scholz & Schoener 1999), per degree of freedom:
//! V_UCM = tr(P_T Sigma_s) / (k - m), V_ORT = tr(P_N Sigma_s) / m,
//! V_TOT = tr(Sigma_s) / k, dV = (V_UCM - V_ORT) / V_TOT, and
//! dVz = 1/2 ln((k/m + dV) / (k/(k - m) - dV)). With a = tr(P_N Sigma_s) /
//! tr(Sigma_s), the normal share of the variance, dV = k ((1 - a)/(k - m) -
//! a/m), which runs from -k/m (a = 1) to k/(k - m) (a = 0); then
//! k/m + dV = k^2 (1 - a) / (m (k - m)) and k/(k - m) - dV =
//! k^2 a / (m (k - m)), so dVz = 1/2 ln((1 - a)/a): half the log-odds of
//! the tangent share, which maps dV's range onto the real line. Isotropic
//! noise has a = m/k (each of the k directions carries 1/k), dV = 0 and
//! dVz = 1/2 ln((k - m)/m), the baseline of "no synergy" (1/2 ln(k - 1) for
//! m = 1). By construction (k - m) V_UCM + m V_ORT = tr(Sigma_s).
//!
//! Invariant: the normal and tangent bases together are an orthonormal
//! basis of the subset's scaled space, P_N + P_T = I, and for m = 1 every
//! number is the line task's [`super::Geometry`]'s, bit for bit.

use crate::task::TaskSpec;

/// Why a GEM cannot be built.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ManifoldError {
    /// The subset is empty, repeats a component or names none of the task.
    #[error("the GEM subset must name at least one component of the task, each once")]
    BadSubset,
    /// The subset has fewer components than the goal: the scaled Jacobian
    /// cannot have rank m.
    #[error("the GEM subset has {k} components but the goal {m}: it needs at least as many components as goal components")]
    TooSmall {
        /// Subset size.
        k: usize,
        /// Goal dimension.
        m: usize,
    },
    /// A scale on the subset is zero or not finite.
    #[error("every scale on the GEM subset must be finite and non-zero")]
    BadScale,
    /// The scaled Jacobian does not have full rank m on the subset.
    #[error("the scaled Jacobian has rank below {m} on the subset (singular values {singular:?}): the GEM's normal space is undefined")]
    RankDeficient {
        /// Goal dimension.
        m: usize,
        /// The singular values found.
        singular: Vec<f64>,
    },
}

/// The GEM's linear geometry at q* over a subset of a task's components.
#[derive(Clone, Debug, PartialEq)]
pub struct Manifold {
    /// The task.
    pub spec: &'static TaskSpec,
    /// Components spanned (positions in q), in task order.
    pub subset: Vec<usize>,
    /// The operating point q* (n, SI).
    pub q_star: Vec<f64>,
    /// The Jacobian dg_j/dq_i at q* (m rows of n, SI).
    pub jacobian: Vec<Vec<f64>>,
    /// Scale vector s (n, SI per unit of u).
    pub scales: Vec<f64>,
    /// The scaled Jacobian J_s over the subset (m rows of k).
    pub scaled_jacobian: Vec<Vec<f64>>,
    /// The singular values of J_s, largest first (goal units per unit of u).
    pub sensitivities: Vec<f64>,
    /// The normal basis v_1..v_m over the subset, in the order of the
    /// sensitivities.
    pub normal_basis: Vec<Vec<f64>>,
    /// The goal direction u_i of each normal direction (m each).
    pub goal_directions: Vec<Vec<f64>>,
    /// The tangent basis b_1..b_{k-m} over the subset.
    pub tangent_basis: Vec<Vec<f64>>,
}

/// One deviation split over the GEM ([`Manifold::split`]).
#[derive(Clone, Debug, PartialEq)]
pub struct ManifoldSplit {
    /// u's coordinate along each normal basis vector v_i (dimensionless).
    pub normal_coordinates: Vec<f64>,
    /// For m = 1 the signed coordinate u.n; for m > 1 the normal part's
    /// norm (dimensionless).
    pub normal: f64,
    /// The norm of u's tangent part (dimensionless).
    pub tangent: f64,
    /// u's tangent part over the subset (dimensionless).
    pub tangent_vector: Vec<f64>,
    /// u's coordinate along each tangent basis vector (dimensionless).
    pub tangent_coordinates: Vec<f64>,
    /// The linear prediction of each goal component's error, J (q - q*),
    /// the goal's units.
    pub linear_errors: Vec<f64>,
}

/// The population UCM split of a noise covariance (module documentation).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UcmSplit {
    /// V_UCM per tangent degree of freedom.
    pub v_ucm: f64,
    /// V_ORT per normal degree of freedom.
    pub v_ort: f64,
    /// V_TOT per degree of freedom.
    pub v_tot: f64,
    /// dV = (V_UCM - V_ORT) / V_TOT.
    pub dv: f64,
    /// dVz of `dv`.
    pub dvz: f64,
    /// dVz at dV = 0, 1/2 ln((k - m)/m).
    pub dvz_baseline: f64,
    /// The standard deviation of the sample dV over `shots` Gaussian shots
    /// (delta method on the Wishart sample covariance, as the line task's
    /// [`super::PopulationUcm::dv_sd`]).
    pub dv_sd: f64,
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// One-sided Jacobi SVD of the rows of `a` (m rows of k): the singular
/// values, the unit right vectors and the left vectors (columns of U, each
/// m long), unsorted.
fn row_svd(a: &[Vec<f64>]) -> (Vec<f64>, Vec<Vec<f64>>, Vec<Vec<f64>>) {
    let m = a.len();
    let mut r: Vec<Vec<f64>> = a.to_vec();
    // U^T accumulated: r = R a, so a = R^T r and U = R^T's columns... kept
    // as rows of R.
    let mut rot: Vec<Vec<f64>> = (0..m)
        .map(|i| (0..m).map(|j| f64::from(u8::from(i == j))).collect())
        .collect();
    for _sweep in 0..60 {
        let mut rotated = false;
        for i in 0..m {
            for j in i + 1..m {
                let (alpha, beta, gamma) =
                    (dot(&r[i], &r[i]), dot(&r[j], &r[j]), dot(&r[i], &r[j]));
                if gamma == 0.0 || gamma.abs() <= 1e-15 * (alpha * beta).sqrt() {
                    continue;
                }
                rotated = true;
                let zeta = (beta - alpha) / (2.0 * gamma);
                let t = zeta.signum() / (zeta.abs() + (1.0 + zeta * zeta).sqrt());
                let c = 1.0 / (1.0 + t * t).sqrt();
                let s = c * t;
                for row in [&mut r, &mut rot] {
                    let (ri, rj) = (row[i].clone(), row[j].clone());
                    for (x, (a, b)) in row[i].iter_mut().zip(ri.iter().zip(&rj)) {
                        *x = c * a - s * b;
                    }
                    for (x, (a, b)) in row[j].iter_mut().zip(ri.iter().zip(&rj)) {
                        *x = s * a + c * b;
                    }
                }
            }
        }
        if !rotated {
            break;
        }
    }
    let sigma: Vec<f64> = r
        .iter()
        .map(|v| v.iter().map(|x| x * x).sum::<f64>().sqrt())
        .collect();
    let right: Vec<Vec<f64>> = r
        .iter()
        .zip(&sigma)
        .map(|(v, s)| v.iter().map(|x| x / s).collect())
        .collect();
    // a = R^T r: the left vector of row i is column i of R^T, row i of R.
    let left: Vec<Vec<f64>> = (0..m).map(|i| rot[i].clone()).collect();
    (sigma, right, left)
}

/// An orthonormal basis of the complement of the orthonormal vectors `n`
/// (each k long): the last k - m columns of the Householder QR factor of
/// [n_1 .. n_m]. For m = 1, the columns 2..k of the reflection
/// I - 2 v v^T / v^T v, v = n + sign(n_1) e_1.
fn complement(n: &[Vec<f64>]) -> Vec<Vec<f64>> {
    let m = n.len();
    let k = n[0].len();
    // The reflections' vectors, each acting on components j..k.
    let mut reflections: Vec<(usize, Vec<f64>, f64)> = Vec::with_capacity(m);
    let mut cols: Vec<Vec<f64>> = n.to_vec();
    for j in 0..m {
        // Column j after the reflections so far; its part from j on is a
        // unit vector (the columns are orthonormal and the reflections keep
        // them so), so the reflection's vector is x + sign(x_j) e_j.
        let x = &cols[j];
        let sign = if x[j] >= 0.0 { 1.0 } else { -1.0 };
        let mut v = vec![0.0; k];
        v[j..].copy_from_slice(&x[j..]);
        v[j] += sign;
        let vv: f64 = v[j..].iter().map(|x| x * x).sum();
        for col in cols.iter_mut().skip(j) {
            let d: f64 = (j..k).map(|i| v[i] * col[i]).sum();
            for i in j..k {
                col[i] -= 2.0 * v[i] * d / vv;
            }
        }
        reflections.push((j, v, vv));
    }
    // Q e_c = H_1 .. H_m e_c for the columns c = m..k-1.
    (m..k)
        .map(|c| {
            let mut e: Vec<f64> = (0..k).map(|i| f64::from(u8::from(i == c))).collect();
            for (j, v, vv) in reflections.iter().rev() {
                let d: f64 = (*j..k).map(|i| v[i] * e[i]).sum();
                for i in *j..k {
                    e[i] -= 2.0 * v[i] * d / vv;
                }
            }
            e
        })
        .collect()
}

impl Manifold {
    /// Build the GEM from the Jacobian at q* (m rows of n, SI), the scales
    /// (n) and the subset (positions in q).
    pub fn new(
        spec: &'static TaskSpec,
        q_star: &[f64],
        jacobian: &[Vec<f64>],
        scales: &[f64],
        subset: &[usize],
    ) -> Result<Manifold, ManifoldError> {
        let (n, m) = (spec.n(), spec.m());
        let mut sub = subset.to_vec();
        sub.sort_unstable();
        sub.dedup();
        if sub.is_empty() || sub.len() != subset.len() || sub.iter().any(|&i| i >= n) {
            return Err(ManifoldError::BadSubset);
        }
        let k = sub.len();
        if k < m {
            return Err(ManifoldError::TooSmall { k, m });
        }
        if sub
            .iter()
            .any(|&i| !(scales[i].is_finite() && scales[i] != 0.0))
        {
            return Err(ManifoldError::BadScale);
        }
        let scaled: Vec<Vec<f64>> = jacobian
            .iter()
            .map(|row| sub.iter().map(|&i| scales[i] * row[i]).collect())
            .collect();
        let (sigma, right, left) = row_svd(&scaled);
        let mut order: Vec<usize> = (0..m).collect();
        order.sort_by(|&a, &b| sigma[b].total_cmp(&sigma[a]));
        let mut sensitivities = Vec::with_capacity(m);
        let mut normal_basis = Vec::with_capacity(m);
        let mut goal_directions = Vec::with_capacity(m);
        for &i in &order {
            let u = &left[i];
            // The sign that makes u's largest component positive.
            let big = u
                .iter()
                .copied()
                .fold(0.0_f64, |a, x| if x.abs() > a.abs() { x } else { a });
            let flip = if big < 0.0 { -1.0 } else { 1.0 };
            sensitivities.push(sigma[i]);
            if flip < 0.0 {
                normal_basis.push(right[i].iter().map(|x| -x).collect());
                goal_directions.push(u.iter().map(|x| -x).collect());
            } else {
                normal_basis.push(right[i].clone());
                goal_directions.push(u.clone());
            }
        }
        let largest = sensitivities[0];
        let smallest = sensitivities[m - 1];
        if !(largest.is_finite() && smallest > 1e-13 * largest && smallest > 0.0) {
            return Err(ManifoldError::RankDeficient {
                m,
                singular: sensitivities,
            });
        }
        let tangent_basis = complement(&normal_basis);
        Ok(Manifold {
            spec,
            subset: sub,
            q_star: q_star.to_vec(),
            jacobian: jacobian.to_vec(),
            scales: scales.to_vec(),
            scaled_jacobian: scaled,
            sensitivities,
            normal_basis,
            goal_directions,
            tangent_basis,
        })
    }

    /// The subset's size k.
    pub fn k(&self) -> usize {
        self.subset.len()
    }

    /// The goal dimension m.
    pub fn m(&self) -> usize {
        self.normal_basis.len()
    }

    /// P_N = sum_i v_i v_i^T over the subset (k x k).
    pub fn normal_projector(&self) -> Vec<Vec<f64>> {
        let k = self.k();
        (0..k)
            .map(|a| {
                (0..k)
                    .map(|b| self.normal_basis.iter().map(|v| v[a] * v[b]).sum())
                    .collect()
            })
            .collect()
    }

    /// P_T = I - P_N over the subset (k x k).
    pub fn tangent_projector(&self) -> Vec<Vec<f64>> {
        let pn = self.normal_projector();
        pn.iter()
            .enumerate()
            .map(|(a, row)| {
                row.iter()
                    .enumerate()
                    .map(|(b, x)| f64::from(u8::from(a == b)) - x)
                    .collect()
            })
            .collect()
    }

    /// The scaled deviation u of `q` over the subset.
    pub fn scaled_deviation(&self, q: &[f64]) -> Vec<f64> {
        self.subset
            .iter()
            .map(|&i| (q[i] - self.q_star[i]) / self.scales[i])
            .collect()
    }

    /// Split the deviation of `q` (n, SI) from q*: its scaled deviation u
    /// over the subset, u's coordinates along the normal basis (`n1 .. nm`,
    /// in the order of the sensitivities) and their norm, the norm of u's
    /// tangent part and its coordinates along the tangent basis (`t1 ..`),
    /// and the linear prediction J (q - q*) of each goal component (SI, over
    /// all n components).
    ///
    /// For m = 1 every number is [`super::Geometry::split`]'s, bit for bit:
    /// the same sums in the same order (the tangent part is u - (u.n) n, not
    /// P_T u by the basis).
    pub fn split(&self, q: &[f64]) -> ManifoldSplit {
        let u = self.scaled_deviation(q);
        let normal_coordinates: Vec<f64> = self
            .normal_basis
            .iter()
            .map(|v| u.iter().zip(v).map(|(a, b)| a * b).sum())
            .collect();
        let mut tangent_vector = u.clone();
        for (v, c) in self.normal_basis.iter().zip(&normal_coordinates) {
            for (t, x) in tangent_vector.iter_mut().zip(v) {
                *t -= c * x;
            }
        }
        let tangent = tangent_vector.iter().map(|v| v * v).sum::<f64>().sqrt();
        let tangent_coordinates = self
            .tangent_basis
            .iter()
            .map(|b| b.iter().zip(&u).map(|(x, y)| x * y).sum())
            .collect();
        let linear_errors = self
            .jacobian
            .iter()
            .map(|row| {
                (0..row.len())
                    .map(|i| row[i] * (q[i] - self.q_star[i]))
                    .sum()
            })
            .collect();
        let normal_norm = if normal_coordinates.len() == 1 {
            normal_coordinates[0]
        } else {
            normal_coordinates.iter().map(|v| v * v).sum::<f64>().sqrt()
        };
        ManifoldSplit {
            normal_coordinates,
            normal: normal_norm,
            tangent,
            tangent_vector,
            tangent_coordinates,
            linear_errors,
        }
    }

    /// The covariance (n x n, SI) restricted to the subset and scaled,
    /// Sigma_s = S^-1 Sigma S^-1 (k x k).
    pub fn scaled_covariance(&self, cov: &[Vec<f64>]) -> Vec<Vec<f64>> {
        self.subset
            .iter()
            .map(|&i| {
                self.subset
                    .iter()
                    .map(|&j| cov[i][j] / (self.scales[i] * self.scales[j]))
                    .collect()
            })
            .collect()
    }

    /// The linear prediction of the goal's covariance J Sigma J^T (m x m,
    /// the goal's units squared) for noise covariance `cov` (n x n, SI)
    /// over all n components.
    pub fn linear_goal_covariance(&self, cov: &[Vec<f64>]) -> Vec<Vec<f64>> {
        let js: Vec<Vec<f64>> = self
            .jacobian
            .iter()
            .map(|row| {
                (0..row.len())
                    .map(|j| (0..row.len()).map(|i| row[i] * cov[i][j]).sum())
                    .collect()
            })
            .collect();
        js.iter()
            .map(|a| self.jacobian.iter().map(|b| dot(a, b)).collect())
            .collect()
    }

    /// The population UCM split for noise covariance `cov` (n x n, SI) and
    /// `shots` shots (module documentation). `None` without variance on
    /// the subset or with fewer than 2 shots.
    pub fn population_ucm(&self, cov: &[Vec<f64>], shots: u64) -> Option<UcmSplit> {
        let (k, m) = (self.k(), self.m());
        if shots < 2 || k == m {
            return None;
        }
        let su = self.scaled_covariance(cov);
        let mat_vec = |v: &[f64]| -> Vec<f64> { su.iter().map(|row| dot(row, v)).collect() };
        let sv: Vec<Vec<f64>> = self.normal_basis.iter().map(|v| mat_vec(v)).collect();
        // a = tr(P_N Sigma_s) = sum_i v_i^T Sigma_s v_i.
        let a: f64 = self
            .normal_basis
            .iter()
            .zip(&sv)
            .map(|(v, s)| dot(v, s))
            .sum();
        let b: f64 = (0..k).map(|i| su[i][i]).sum();
        if b.is_nan() || b <= 0.0 {
            return None;
        }
        let (kf, mf) = (k as f64, m as f64);
        let v_tot = b / kf;
        let v_ucm = (b - a) / (kf - mf);
        let v_ort = a / mf;
        let dv = (v_ucm - v_ort) / v_tot;
        let dvz = 0.5 * ((kf / mf + dv) / (kf / (kf - mf) - dv)).ln();
        // Var tr(P_N S) = 2 tr(P_N Sigma P_N Sigma) / (N - 1) = 2 sum_ij
        // (v_i^T Sigma v_j)^2 / (N - 1); Cov(tr P_N S, tr S) = 2 tr(P_N
        // Sigma^2) / (N - 1) = 2 sum_i |Sigma v_i|^2 / (N - 1).
        let dof = shots as f64 - 1.0;
        let pp: f64 = self
            .normal_basis
            .iter()
            .flat_map(|v| sv.iter().map(move |s| dot(v, s)))
            .map(|c| c * c)
            .sum();
        let var_a = 2.0 * pp / dof;
        let cov_ab = 2.0 * sv.iter().map(|s| dot(s, s)).sum::<f64>() / dof;
        let var_b = 2.0 * su.iter().flatten().map(|v| v * v).sum::<f64>() / dof;
        let r = a / b;
        let var_ratio = (var_a - 2.0 * r * cov_ab + r * r * var_b) / (b * b);
        Some(UcmSplit {
            v_ucm,
            v_ort,
            v_tot,
            dv,
            dvz,
            dvz_baseline: 0.5 * ((kf - mf) / mf).ln(),
            dv_sd: kf * kf / (mf * (kf - mf))
                * if var_ratio < 0.0 {
                    0.0
                } else {
                    var_ratio.sqrt()
                },
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_complement_of_two_orthonormal_vectors_is_orthonormal_and_orthogonal() {
        let a = [0.3, -0.5, 0.2, 0.7, 0.1];
        let b = [0.4, 0.4, -0.6, 0.1, 0.3];
        let na = dot(&a, &a).sqrt();
        let v1: Vec<f64> = a.iter().map(|x| x / na).collect();
        let p = dot(&b, &v1);
        let w: Vec<f64> = b.iter().zip(&v1).map(|(x, y)| x - p * y).collect();
        let nw = dot(&w, &w).sqrt();
        let v2: Vec<f64> = w.iter().map(|x| x / nw).collect();
        let t = complement(&[v1.clone(), v2.clone()]);
        assert_eq!(t.len(), 3);
        for (i, ti) in t.iter().enumerate() {
            assert!(dot(ti, &v1).abs() < 1e-15 && dot(ti, &v2).abs() < 1e-15);
            for (j, tj) in t.iter().enumerate() {
                let want = f64::from(u8::from(i == j));
                assert!((dot(ti, tj) - want).abs() < 1e-15);
            }
        }
    }

    #[test]
    fn the_row_svd_reconstructs_the_matrix() {
        let a = vec![vec![1.0, 2.0, -0.5, 0.3], vec![0.7, -1.1, 2.2, 0.9]];
        let (s, v, u) = row_svd(&a);
        for r in 0..2 {
            for c in 0..4 {
                let x: f64 = (0..2).map(|i| u[i][r] * s[i] * v[i][c]).sum();
                assert!((x - a[r][c]).abs() < 1e-14, "{r},{c}");
            }
        }
        assert!(dot(&v[0], &v[1]).abs() < 1e-15);
    }
}
