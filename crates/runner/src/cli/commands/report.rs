//! `airgem report OUT`: figures and the one-page report from a results folder.

use crate::cli::error::CliError;
use crate::report::{report_state, report_with, ReportError, ReportOptions, ReportState};
use crate::store::lock::Claim;
use crate::store::Dataset;
use std::fmt::Write;
use std::path::Path;

fn cli_error(e: ReportError) -> CliError {
    match e {
        ReportError::Dataset(d) => CliError::from(d),
        ReportError::NoSuchLevel { .. }
        | ReportError::Unsupported { .. }
        | ReportError::UnsupportedScheme { .. } => CliError::input(format!("report: {e}")),
        other => CliError::runtime(format!("report: {other}")),
    }
}

/// Write `OUT/figures/*`, `OUT/report.md`, `OUT/report.html` and
/// `OUT/report.json`; returns a listing of what was written, which starts
/// with a line saying so when the previous report was stale.
pub fn write(out: &Path, level: Option<usize>) -> Result<String, CliError> {
    let before = report_state(out).map_err(cli_error)?;
    let r = report_with(out, &ReportOptions { level }).map_err(cli_error)?;
    let mut s = String::new();
    if before == ReportState::Stale {
        let _ = writeln!(
            s,
            "report: the previous report was drawn from other parts than those on disk now; redrawn from the current ones"
        );
    }
    for f in &r.figures {
        let kind = if f.name.starts_with("trials_") {
            "sequence figure"
        } else if f.name.starts_with("plane_") {
            "plane figure"
        } else {
            "sweep plot"
        };
        let thesis = f.thesis.as_deref().unwrap_or(kind);
        let _ = writeln!(s, "  {} (.png, .svg): {thesis}", f.name);
    }
    for k in &r.skipped {
        let _ = writeln!(s, "  skipped: {k}");
    }
    if let Some(label) = r.coverage.label() {
        let _ = writeln!(
            s,
            "report: {label}: drawn from the shots on disk; finish the run and draw it again"
        );
    }
    let _ = writeln!(
        s,
        "report: {} and {}",
        out.join("report.md").display(),
        out.join("report.html").display()
    );
    Ok(s)
}

/// The `airgem report` command: refused while a run or a summary holds the
/// folder (it would draw data that is still being written).
pub fn run(out: &Path, level: Option<usize>) -> Result<String, CliError> {
    let ds = Dataset::open(out)?;
    let _lock = ds.lock(Claim::All, "report")?;
    write(out, level)
}
