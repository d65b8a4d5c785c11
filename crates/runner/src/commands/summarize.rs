//! `airgem summarize OUT`: rebuild the summary from whatever shot files are
//! on disk (after sharded or interrupted runs).

use crate::error::CliError;
use crate::output::{part_path, read_chunk};
use crate::record::Record;
use crate::shots::Rows;
use crate::summary::{markdown, summarize_level, write_parquet, LevelSummary};
use std::path::Path;

/// Rebuild `summary.parquet` and `summary.md` in `out`. Files that are
/// unreadable, incomplete or from another experiment are skipped with a
/// warning (unless `quiet`) and counted as missing.
pub fn summarize(out: &Path, quiet: bool) -> Result<Vec<LevelSummary>, CliError> {
    let rec = Record::load(out).map_err(CliError::input)?;
    let shots_dir = out.join("shots");
    let cpl = rec.chunks_per_level();
    let mut levels = Vec::with_capacity(rec.levels.len());
    for level in 0..rec.levels.len() {
        let mut rows = Rows::default();
        for k in 0..cpl {
            let path = part_path(&shots_dir, level, k);
            if !path.exists() {
                continue;
            }
            let expected = k * rec.chunk..((k + 1) * rec.chunk).min(rec.shots_per_level);
            match read_chunk(&path, expected, &rec.hash) {
                Some(r) => rows.extend(r),
                None => {
                    if !quiet {
                        eprintln!(
                            "warning: skipping {} (incomplete, unreadable or from another experiment)",
                            path.display()
                        );
                    }
                }
            }
        }
        levels.push(summarize_level(&rec, level, &rows));
    }
    let pq = out.join("summary.parquet");
    write_parquet(&pq, &rec, &levels)
        .map_err(|e| CliError::runtime(format!("cannot write {}: {e}", pq.display())))?;
    let md = out.join("summary.md");
    std::fs::write(&md, markdown(&rec, &levels))
        .map_err(|e| CliError::runtime(format!("cannot write {}: {e}", md.display())))?;
    Ok(levels)
}

/// The `airgem summarize` command.
pub fn run(out: &Path) -> Result<String, CliError> {
    let levels = summarize(out, false)?;
    let present: u64 = levels.iter().map(|l| l.present).sum();
    let planned: u64 = levels.iter().map(|l| l.shots).sum();
    Ok(format!(
        "{}: {present}/{planned} shots summarized into summary.parquet and summary.md\n",
        out.display()
    ))
}
