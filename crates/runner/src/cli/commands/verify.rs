//! `airgem verify OUT`: check every planned part file against its digest,
//! its footer and its rows, and look for files that do not belong.

use crate::cli::error::{CliError, EXIT_RUNTIME};
use crate::store::digest::FileCheck;
use crate::store::Dataset;
use std::fmt::Write;
use std::path::Path;

/// The `airgem verify` command: exit 0 if every part is present and intact,
/// otherwise exit 1 after one line per bad file on standard output.
pub fn run(out: &Path) -> Result<String, CliError> {
    let ds = Dataset::open(out)?;
    let findings = ds.verify()?;
    let total = ds.plan().total_chunks();
    if findings.is_empty() {
        let summary = match crate::store::parts_digest::check_summary_files(ds.layout())?[0].1 {
            FileCheck::Intact => "; the summary matches its digests",
            FileCheck::NoDigest => {
                "; the summary has no digests (written by an older release): `airgem summarize` adds them"
            }
            _ => "",
        };
        return Ok(format!(
            "{}: all {total} part files verified (SHA-256, footer, rows){summary}\n",
            out.display()
        ));
    }
    let mut lines = String::new();
    for f in &findings {
        let _ = writeln!(lines, "{}: {}", f.path.display(), f.problem);
    }
    Err(CliError {
        code: EXIT_RUNTIME,
        message: format!(
            "{}: {} problem(s) in {total} part files, the summary, strays and symbolic links",
            out.display(),
            findings.len()
        ),
        stdout: lines,
    })
}
