//! airgem-runner: experiment manifests, seeded sharded parallel runs with
//! Parquet output and resume, summaries, and the `airgem` command line.

#![warn(missing_docs)]

pub mod cli;
pub mod commands;
pub mod error;
pub mod experiment;
pub mod lock;
pub mod manifest;
pub mod names;
pub mod output;
pub mod progress;
pub mod record;
pub mod report;
pub mod shots;
pub mod summary;
