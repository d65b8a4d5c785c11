//! `airgem compare DIR DIR… --out OUT`: finished shot experiments side by
//! side ([`crate::report::compare`]).

use crate::cli::error::CliError;
use crate::report::compare::compare;
use crate::report::ReportError;
use crate::store::lock::Claim;
use crate::store::Dataset;
use clap::Args;
use std::path::PathBuf;

/// `airgem compare` arguments.
#[derive(Args, Debug)]
pub struct CompareArgs {
    /// The results folders, in the order of the comparison (at least two).
    #[arg(required = true, num_args = 2..)]
    pub dirs: Vec<PathBuf>,
    /// Where compare.md, compare.parquet and figures/compare.{png,svg} go
    /// (created; not inside a compared folder).
    #[arg(long)]
    pub out: PathBuf,
}

/// Compare the folders and list what was written.
pub fn run(a: &CompareArgs) -> Result<String, CliError> {
    // Each folder read whole, never while a shard of it runs.
    let mut locks = Vec::with_capacity(a.dirs.len());
    for d in &a.dirs {
        let ds = Dataset::open(d)?;
        locks.push(ds.lock(Claim::All, "compare")?);
    }
    let c = compare(&a.dirs, &a.out).map_err(|e| match e {
        ReportError::Dataset(d) => CliError::from(d),
        ReportError::Compare(m) => CliError::input(format!("compare: {m}")),
        other => CliError::runtime(format!("compare: {other}")),
    })?;
    Ok(format!(
        "compare: {} folders into {}, {} and {}\n",
        a.dirs.len(),
        c.markdown.display(),
        c.parquet.display(),
        c.figure.display()
    ))
}
