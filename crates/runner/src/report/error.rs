//! The report's typed error: every failure is one of these, never a panic.

use std::path::PathBuf;

/// Why a report could not be produced.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    /// The requested level is not one of the run's levels.
    #[error("level {level} does not exist: the run has {count} level(s), numbered 0 to {last}", last = .count.saturating_sub(1))]
    NoSuchLevel {
        /// The requested level index.
        level: usize,
        /// How many levels the run has.
        count: usize,
    },
    /// A figure could not be drawn or encoded.
    #[error("cannot draw figure {figure}: {message}")]
    Plot {
        /// The figure's basename.
        figure: String,
        /// The plotting library's message.
        message: String,
    },
    /// An output file could not be written.
    #[error("cannot write {path}: {source}")]
    Write {
        /// The file or directory.
        path: PathBuf,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// A file of the previous report could not be read.
    #[error("cannot read {path}: {source}")]
    Read {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// The results folder cannot be opened or one of its files is not accepted.
    #[error(transparent)]
    Dataset(#[from] crate::store::DatasetError),
    /// The folder's experiment has no report in this release. Every shot
    /// and sequence experiment of the line and the plane task has one; this
    /// is left for a record whose task the report cannot read.
    #[error("an experiment of the {task} task has no report in this release (its summary.md and summary.parquet are written)")]
    Unsupported {
        /// The task's name.
        task: &'static str,
    },
    /// The folder's experiment runs a predictive or hybrid scheme, whose
    /// report this release does not draw.
    #[error("the {task} task has no report in this release (its summary.md and summary.parquet are written)")]
    UnsupportedScheme {
        /// The task's name (e.g. `line-predictive`).
        task: &'static str,
    },
    /// `airgem compare` cannot compare these folders (the reason).
    #[error("{0}")]
    Compare(String),
    /// The bundled font could not be registered with the plotting library.
    #[error("the bundled font assets/fonts/DejaVuSans.ttf could not be loaded")]
    Font,
}
