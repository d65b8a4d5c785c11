//! `airgem report OUT`: figures and the one-page report from a results folder.

use crate::cli::error::CliError;
use crate::report::{report_with, ReportError, ReportOptions};
use std::fmt::Write;
use std::path::Path;

/// Write `OUT/figures/*`, `OUT/report.md` and `OUT/report.html`; returns a
/// listing of what was written.
pub fn write(out: &Path, level: Option<usize>) -> Result<String, CliError> {
    let r = report_with(out, &ReportOptions { level }).map_err(|e| match e {
        ReportError::Dataset(d) => CliError::from(d),
        ReportError::NoSuchLevel { .. } => CliError::input(format!("report: {e}")),
        other => CliError::runtime(format!("report: {other}")),
    })?;
    let mut s = String::new();
    for f in &r.figures {
        let thesis = f.thesis.as_deref().unwrap_or("sweep plot");
        let _ = writeln!(s, "  {} (.png, .svg): {thesis}", f.name);
    }
    for k in &r.skipped {
        let _ = writeln!(s, "  skipped: {k}");
    }
    let _ = writeln!(
        s,
        "report: {} and {}",
        out.join("report.md").display(),
        out.join("report.html").display()
    );
    Ok(s)
}

/// The `airgem report` command.
pub fn run(out: &Path, level: Option<usize>) -> Result<String, CliError> {
    write(out, level)
}
