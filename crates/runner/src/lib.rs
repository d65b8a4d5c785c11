//! airgem-runner: experiment manifests, seeded sharded parallel runs with
//! Parquet output and resume, summaries, reports, and the `airgem` command
//! line.
//!
//! The modules follow the data (docs/architecture.md):
//! * [`experiment`]: the manifest, its validation, and the experiment it
//!   resolves to (derived quantities, the record, the chunk plan);
//! * [`store`]: the results folder: layout, Parquet, schema, atomic writes
//!   with digests, the one validating reader, claims and leases;
//! * [`exec`]: computing chunks into rows and running a whole experiment;
//! * [`analysis`]: the statistics and the summary tables;
//! * [`report`]: figures and the report, reading only through [`store`];
//! * [`cluster`]: where a run stands, per shard;
//! * [`interrupt`]: the process's stop on SIGINT/SIGTERM;
//! * [`cli`]: the thin command line over these libraries.

#![deny(missing_docs)]

pub mod analysis;
pub mod cli;
pub mod cluster;
pub mod exec;
pub mod experiment;
pub mod interrupt;
pub mod report;
pub mod store;
