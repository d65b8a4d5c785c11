//! The runner's integration tests in one test binary (one link of parquet,
//! plotters and clap instead of one per file): each file of this folder is
//! a module, so `cargo test -p airgem-runner --test integration lock::`
//! runs the tests of `lock.rs`. The fixture they share is `../common`.

#[path = "../common/mod.rs"]
mod common;

mod cli;
mod cli_plane;
mod coverage;
mod disturbance;
mod dynamic_dominance;
mod eval;
mod eval_parquet;
mod execute;
mod growth;
mod hardening;
mod hardening_core;
mod in_the_way;
mod integrity;
mod linearization;
mod lock;
mod manifest;
mod plane;
mod plane_report;
mod plane_sequence;
mod previous_release;
mod report;
mod report_numbers;
mod report_real_run;
mod report_trials;
mod run;
mod schema;
mod schemes;
mod sequence;
mod slurm;
mod warnings;
