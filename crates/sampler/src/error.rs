//! Errors raised when a noise model is rejected.
//!
//! Invariant: every error that concerns a component names it as a
//! component of the model's task ([`NamedComponent`]: the line task's
//! [`Component`] for [`NoiseModel::new`](crate::NoiseModel::new), a
//! [`TaskComponent`](crate::TaskComponent) for [`NoiseModel::for_task`](crate::NoiseModel::for_task)),
//! so its message gives the task's own name for it; a name the task does
//! not have is [`NoiseError::UnknownComponent`], naming the name and the
//! task's components. The line task's messages are the same either way.

use airgem_core::task::{Component, TaskSpec};

use crate::component::NamedComponent;

/// Why [`NoiseModel::new`](crate::NoiseModel::new) (`C` = [`Component`], the default) or
/// [`NoiseModel::for_task`](crate::NoiseModel::for_task) (`C` = [`TaskComponent`](crate::TaskComponent)) rejected
/// a noise specification.
///
/// Correlation-matrix entries are indexed `[row][col]` over the perturbed components in
/// task-vector order (0-based); the messages also name the components.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum NoiseError<C: NamedComponent = Component> {
    /// A sigma is negative, NaN or infinite.
    #[error("sigma for {component} is {value} {}: it must be finite and >= 0", component.task_component().unit())]
    InvalidSigma {
        /// The component whose sigma was rejected.
        component: C,
        /// The rejected value, in the component's SI unit.
        value: f64,
    },

    /// The sigma vector's length is not the task's n.
    #[error("{given} sigmas were given but the {task} task has {n} components ({})", .task.canonical_names())]
    TaskSize {
        /// The task.
        task: &'static TaskSpec,
        /// The task's n.
        n: usize,
        /// The number of sigmas given.
        given: usize,
    },

    /// A sigma was given for a name that is no component of the task.
    #[error("sigma given for '{name}', which is no component of the {task} task (expected one of {} or {})", .task.canonical_names(), .task.short_names())]
    UnknownComponent {
        /// The name given.
        name: String,
        /// The task.
        task: &'static TaskSpec,
    },

    /// Two sigmas were given for the same component (by its canonical and
    /// its short name, or twice by one).
    #[error("sigma given twice for {component} of the {} task", .component.task_component().task)]
    DuplicateSigma {
        /// The component.
        component: C,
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
        perturbed: Vec<C>,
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
        row_component: C,
        /// Component of the column.
        col_component: C,
        /// The offending entry.
        value: f64,
    },

    /// A diagonal entry differs from 1 by more than [`CORRELATION_TOLERANCE`](crate::CORRELATION_TOLERANCE).
    #[error("correlation[{index}][{index}] ({component}) = {value} but a correlation matrix has unit diagonal")]
    CorrelationDiagonal {
        /// Diagonal index.
        index: usize,
        /// Component of that row/column.
        component: C,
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
        row_component: C,
        /// Component of `col`.
        col_component: C,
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
        component: C,
        /// The pivot (dimensionless; 1 for a component uncorrelated with the earlier ones).
        pivot: f64,
    },
}

/// Comma-separated canonical component names.
fn names<C: NamedComponent>(components: &[C]) -> String {
    components
        .iter()
        .map(|c| c.task_component().name())
        .collect::<Vec<_>>()
        .join(", ")
}

impl<C: NamedComponent> NoiseError<C> {
    /// The same error with every component mapped by `f`.
    pub fn map_components<D: NamedComponent>(self, f: impl Fn(C) -> D) -> NoiseError<D> {
        use NoiseError::*;
        match self {
            InvalidSigma { component, value } => InvalidSigma {
                component: f(component),
                value,
            },
            TaskSize { task, n, given } => TaskSize { task, n, given },
            UnknownComponent { name, task } => UnknownComponent { name, task },
            DuplicateSigma { component } => DuplicateSigma {
                component: f(component),
            },
            NothingPerturbed => NothingPerturbed,
            CorrelationWithUniform => CorrelationWithUniform,
            CorrelationNotSupported { distribution } => CorrelationNotSupported { distribution },
            CorrelationDimension {
                rows,
                cols,
                perturbed,
            } => CorrelationDimension {
                rows,
                cols,
                perturbed: perturbed.into_iter().map(f).collect(),
            },
            CorrelationNotFinite {
                row,
                col,
                row_component,
                col_component,
                value,
            } => CorrelationNotFinite {
                row,
                col,
                row_component: f(row_component),
                col_component: f(col_component),
                value,
            },
            CorrelationDiagonal {
                index,
                component,
                value,
            } => CorrelationDiagonal {
                index,
                component: f(component),
                value,
            },
            CorrelationNotSymmetric {
                row,
                col,
                row_component,
                col_component,
                upper,
                lower,
            } => CorrelationNotSymmetric {
                row,
                col,
                row_component: f(row_component),
                col_component: f(col_component),
                upper,
                lower,
            },
            CorrelationNotPositiveDefinite {
                index,
                component,
                pivot,
            } => CorrelationNotPositiveDefinite {
                index,
                component: f(component),
                pivot,
            },
        }
    }
}
