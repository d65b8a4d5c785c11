//! Statistics over the rows of a dataset: one-pass mergeable moments, the
//! deterministic block bootstrap, the per-level shot statistics, the
//! per-sequence trial statistics with their linear theory, and the summary
//! tables written from them.

pub mod bootstrap;
pub mod level;
pub mod linear_theory;
pub mod moments;
pub mod reduce;
pub mod series;
pub mod summary;
pub mod table;
pub mod trial_summary;
pub mod trial_tables;
