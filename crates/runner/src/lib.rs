//! airgem-runner: experiment manifests, seeded sharded parallel runs with
//! Parquet output and resume, summaries, reports, and the `airgem` command
//! line.
//!
//! * [`dataset`] owns the results folder: manifest, experiment, plan,
//!   schema, atomic writes with digests, the one validating reader, the
//!   lock and the streaming summary.
//! * [`compute`] turns one chunk of the plan into rows ([`sequence`] the
//!   chunks of a sequence experiment); [`execute`] runs a
//!   whole experiment into a dataset; [`interrupt`] stops it cleanly on a
//!   signal.
//! * [`report`] draws figures and the report, reading only through
//!   [`dataset`].
//! * [`cli`] is the thin command line over these libraries.

#![warn(missing_docs)]

pub mod cli;
pub mod compute;
pub mod dataset;
pub mod execute;
pub mod interrupt;
pub mod names;
pub mod report;
pub mod sequence;
