//! The correlation matrix of a Gaussian noise model: its checks and its
//! Cholesky factor, over the perturbed components of a task of size n.
//!
//! Invariant: a matrix is accepted only if it is k x k for the k perturbed
//! components, finite, of unit diagonal and symmetric within
//! [`CORRELATION_TOLERANCE`], and positive definite (every Cholesky pivot
//! above it); the first failed check is returned, naming the task's
//! components. The arithmetic does not depend on n (padding is never read).

use nalgebra::{DMatrix, SMatrix};

use crate::component::TaskComponent;
use crate::error::NoiseError;

/// Tolerance (dimensionless) of the correlation-matrix checks in [`NoiseModel::new`](crate::NoiseModel::new):
/// maximum `|correlation[i][i] - 1|`, maximum `|correlation[i][j] - correlation[j][i]|`, and
/// the value every Cholesky pivot must exceed to count as positive definite.
pub const CORRELATION_TOLERANCE: f64 = 1e-12;

/// An n x n matrix over the task vector (or, for the factor, over the perturbed components).
pub(crate) type Matrix<const N: usize> = SMatrix<f64, N, N>;

/// Check a user correlation matrix over `perturbed` and return it padded to n x n with the
/// identity, symmetrised and with an exact unit diagonal.
pub(crate) fn validate_correlation<const N: usize>(
    m: &DMatrix<f64>,
    perturbed: &[TaskComponent],
) -> Result<Matrix<N>, NoiseError<TaskComponent>> {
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
    let mut rho = Matrix::<N>::identity();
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

/// Lower Cholesky factor of the leading k x k block of `rho` (k = `perturbed.len()`),
/// zero-padded; fails if any pivot is not above [`CORRELATION_TOLERANCE`].
pub(crate) fn cholesky<const N: usize>(
    rho: &Matrix<N>,
    perturbed: &[TaskComponent],
) -> Result<Matrix<N>, NoiseError<TaskComponent>> {
    let mut l = Matrix::<N>::zeros();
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
    use airgem_core::task::{Component, Plane, Task};

    /// The factor reproduces the correlation matrix and is lower triangular,
    /// for the line task's n = 7 and the plane task's n = 8.
    #[test]
    fn cholesky_factor_reproduces_correlation() {
        fn check<const N: usize>(perturbed: &[TaskComponent]) {
            let mut rho = Matrix::<N>::identity();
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
            let l = cholesky(&rho, perturbed).expect("positive definite");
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
            assert!(l.rows(4, N - 4).iter().all(|&x| x == 0.0));
        }
        check::<7>(&[
            Component::KappaO.into(),
            Component::CO.into(),
            Component::KappaA.into(),
            Component::YP0.into(),
        ]);
        let plane = |index| TaskComponent {
            task: Plane::SPEC,
            index,
        };
        check::<8>(&[plane(0), plane(2), plane(6), plane(7)]);
    }
}
