//! `airgem summarize OUT`: rebuild the summary from the verified part files
//! on disk (after sharded or interrupted runs).

use crate::analysis::summary::{summarize_dataset, write_dataset_summary};
use crate::cli::error::CliError;
use crate::store::lock::Claim;
use crate::store::Dataset;
use std::path::Path;

/// The `airgem summarize` command.
pub fn run(out: &Path) -> Result<String, CliError> {
    let ds = Dataset::open(out)?;
    // The whole folder: never while a shard runs, never two summaries.
    let _lock = ds.lock(Claim::All, "summarize")?;
    let summary = summarize_dataset(&ds)?;
    write_dataset_summary(&ds, &summary)?;
    let (present, planned) = summary.counts();
    Ok(format!(
        "{}: {present}/{planned} {} summarized into summary.parquet and summary.md\n",
        out.display(),
        summary.unit()
    ))
}
