//! The report's typed error: every failure is one of these, never a panic.

use std::path::PathBuf;

/// Why a report could not be produced.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    /// The results directory itself does not exist or is not a directory.
    #[error("{path}: not a directory (expected an airgem results directory)")]
    NotADirectory {
        /// The path given.
        path: PathBuf,
    },
    /// `OUT/manifest.json` is missing.
    #[error("{path}: missing manifest.json: not an airgem results directory (run `airgem run MANIFEST` first)")]
    MissingManifest {
        /// The path of the missing file.
        path: PathBuf,
    },
    /// A file or directory could not be read.
    #[error("cannot read {path}: {source}")]
    Read {
        /// The file or directory.
        path: PathBuf,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// `manifest.json` is not valid JSON.
    #[error("{path}: invalid JSON: {source}")]
    ManifestJson {
        /// The manifest's path.
        path: PathBuf,
        /// The parse error.
        #[source]
        source: serde_json::Error,
    },
    /// A required field of `manifest.json` is missing or has the wrong type.
    #[error("manifest.json: `{field}` {reason}")]
    ManifestField {
        /// Dotted path of the field (e.g. `derived.q_star.kappa_o`).
        field: String,
        /// What is wrong with it.
        reason: String,
    },
    /// A Parquet file could not be opened or decoded.
    #[error("{path}: unreadable Parquet: {message}")]
    Parquet {
        /// The Parquet file.
        path: PathBuf,
        /// The decoder's message.
        message: String,
    },
    /// A Parquet file lacks a required column or has one of the wrong type.
    #[error("{path}: column `{column}` {reason}")]
    Column {
        /// The Parquet file.
        path: PathBuf,
        /// The column name.
        column: String,
        /// What is wrong with it.
        reason: String,
    },
    /// The requested level is not one of the run's levels.
    #[error("level {level} does not exist: the run has {count} level(s) (0..{count})")]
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
    /// The bundled font could not be registered with the plotting library.
    #[error("the bundled font assets/fonts/DejaVuSans.ttf could not be loaded")]
    Font,
}
