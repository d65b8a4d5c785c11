//! Errors raised when a noise model is rejected.

use airgem_core::task::Component;

/// Why [`NoiseModel::new`](crate::NoiseModel::new) rejected a noise specification.
///
/// Correlation-matrix entries are indexed `[row][col]` over the perturbed components in
/// task-vector order (0-based); the messages also name the components.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum NoiseError {
    /// A sigma is negative, NaN or infinite.
    #[error("sigma for {component} is {value} {}: it must be finite and >= 0", component.unit())]
    InvalidSigma {
        /// The component whose sigma was rejected.
        component: Component,
        /// The rejected value, in the component's SI unit.
        value: f64,
    },

    /// Every sigma is `None`.
    #[error("no task component is perturbed: give a sigma for at least one component")]
    NothingPerturbed,

    /// A correlation matrix was supplied together with [`Distribution::Uniform01`](crate::Distribution::Uniform01).
    #[error("a correlation matrix was given with the uniform01 distribution, which draws every component independently; correlation is only supported for gaussian")]
    CorrelationWithUniform,

    /// A correlation matrix was supplied with a distribution other than Gaussian and
    /// Uniform01 (which has its own variant): Lognormal and TruncatedGaussian draw every
    /// component independently.
    #[error("a correlation matrix was given with the {} distribution, which draws every component independently; correlation is only supported for gaussian", .distribution.name())]
    CorrelationNotSupported {
        /// The distribution.
        distribution: crate::Distribution,
    },

    /// The correlation matrix is not n x n for n perturbed components.
    #[error("correlation matrix is {rows}x{cols} but {} components are perturbed ({}): it must be {0}x{0}", .perturbed.len(), names(.perturbed))]
    CorrelationDimension {
        /// Number of rows supplied.
        rows: usize,
        /// Number of columns supplied.
        cols: usize,
        /// The perturbed components, in task order, that the matrix must cover.
        perturbed: Vec<Component>,
    },

    /// A correlation entry is NaN or infinite.
    #[error(
        "correlation[{row}][{col}] ({row_component}, {col_component}) = {value} is not finite"
    )]
    CorrelationNotFinite {
        /// Row index.
        row: usize,
        /// Column index.
        col: usize,
        /// Component of the row.
        row_component: Component,
        /// Component of the column.
        col_component: Component,
        /// The offending entry.
        value: f64,
    },

    /// A diagonal entry differs from 1 by more than [`CORRELATION_TOLERANCE`](crate::CORRELATION_TOLERANCE).
    #[error("correlation[{index}][{index}] ({component}) = {value} but a correlation matrix has unit diagonal")]
    CorrelationDiagonal {
        /// Diagonal index.
        index: usize,
        /// Component of that row/column.
        component: Component,
        /// The offending entry.
        value: f64,
    },

    /// `correlation[row][col]` and `correlation[col][row]` differ by more than
    /// [`CORRELATION_TOLERANCE`](crate::CORRELATION_TOLERANCE).
    #[error("correlation[{row}][{col}] = {upper} but correlation[{col}][{row}] = {lower}: not symmetric ({row_component}, {col_component})")]
    CorrelationNotSymmetric {
        /// Row index of the first entry.
        row: usize,
        /// Column index of the first entry.
        col: usize,
        /// Component of `row`.
        row_component: Component,
        /// Component of `col`.
        col_component: Component,
        /// Value of `correlation[row][col]`.
        upper: f64,
        /// Value of `correlation[col][row]`.
        lower: f64,
    },

    /// Cholesky factorisation failed: a pivot (the variance of a standardised component
    /// conditional on the earlier ones) is not above [`CORRELATION_TOLERANCE`](crate::CORRELATION_TOLERANCE).
    #[error("correlation matrix is not positive definite: Cholesky pivot {pivot:e} at row {index} ({component}) is not > {tol:e}", tol = crate::CORRELATION_TOLERANCE)]
    CorrelationNotPositiveDefinite {
        /// Row at which the factorisation failed.
        index: usize,
        /// Component of that row.
        component: Component,
        /// The pivot (dimensionless; 1 for a component uncorrelated with the earlier ones).
        pivot: f64,
    },
}

/// Comma-separated canonical component names.
fn names(components: &[Component]) -> String {
    components
        .iter()
        .map(|c| c.name())
        .collect::<Vec<_>>()
        .join(", ")
}
