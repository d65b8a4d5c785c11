//! `airgem slurm MANIFEST --tasks N [--out DIR] [...] [--submit]` and
//! `airgem slurm --resubmit DIR`: the arguments, over
//! [`cluster::slurm`](crate::cluster::slurm).

use crate::cli::commands::run::load_manifest;
use crate::cli::error::CliError;
use crate::cluster::slurm::{self, JobOptions, SlurmError};
use crate::experiment::Experiment;
use clap::Args;
use std::num::{NonZeroU32, NonZeroU64};
use std::path::{Path, PathBuf};

/// `airgem slurm` arguments.
#[derive(Args, Debug)]
#[command(allow_negative_numbers = true)]
pub struct SlurmArgs {
    /// Manifest file (JSON).
    #[arg(required_unless_present = "resubmit")]
    pub manifest: Option<PathBuf>,
    /// Number of array tasks N: task K runs shard K/N.
    #[arg(long, required_unless_present = "resubmit", value_parser = crate::cli::parse::count_u64)]
    pub tasks: Option<NonZeroU64>,
    /// Output folder; default results/<name>.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Slurm partition (sbatch --partition).
    #[arg(long)]
    pub partition: Option<String>,
    /// Time limit per job (sbatch --time), e.g. 2:00:00.
    #[arg(long)]
    pub time: Option<String>,
    /// CPUs per task, also the task's --threads (default 1).
    #[arg(long, default_value = "1", value_parser = crate::cli::parse::count_u32)]
    pub cpus_per_task: NonZeroU32,
    /// Memory per node (sbatch --mem), e.g. 4G.
    #[arg(long)]
    pub mem: Option<String>,
    /// Account to charge (sbatch --account).
    #[arg(long)]
    pub account: Option<String>,
    /// Submit the array and the dependent job with sbatch.
    #[arg(long)]
    pub submit: bool,
    /// Submit only the shards of DIR that `airgem status` reports missing,
    /// and a new dependent job.
    #[arg(long, value_name = "DIR", conflicts_with_all = ["manifest", "tasks", "out", "partition", "time", "mem", "account", "submit"])]
    pub resubmit: Option<PathBuf>,
}

/// The `airgem slurm` command.
pub fn run(a: &SlurmArgs) -> Result<String, CliError> {
    match (&a.resubmit, &a.manifest, a.tasks) {
        (Some(dir), _, _) => slurm::resubmit(dir).map_err(cli_error),
        (None, Some(m), Some(n)) => generate(a, m, n),
        _ => Err(CliError::input(
            "give MANIFEST and --tasks N, or --resubmit DIR",
        )),
    }
}

fn cli_error(e: SlurmError) -> CliError {
    match e {
        SlurmError::Dataset(d) => CliError::from(d),
        e if e.is_input() => CliError::input(e.to_string()),
        e => CliError::runtime(e.to_string()),
    }
}

fn generate(a: &SlurmArgs, manifest: &Path, n: NonZeroU64) -> Result<String, CliError> {
    let m = load_manifest(Some(manifest))?;
    let exp = Experiment::prepare(m)
        .map_err(|e| CliError::input(format!("{}: {e}", manifest.display())))?;
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| Path::new("results").join(&exp.manifest.name));
    let opts = JobOptions {
        cpus_per_task: a.cpus_per_task,
        partition: a.partition.clone(),
        time: a.time.clone(),
        mem: a.mem.clone(),
        account: a.account.clone(),
    };
    slurm::generate(&exp, &out, n, &opts, a.submit).map_err(cli_error)
}
