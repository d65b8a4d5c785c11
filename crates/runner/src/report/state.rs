//! What a report records about the data it was drawn from, and whether
//! that is still the data on disk.
//!
//! Every report ends by writing `OUT/report.json` (atomically, after every
//! figure, `report.md` and `report.html`; it is removed before drawing
//! starts, so an interrupted report is never taken for a current one):
//!
//! ```json
//! {
//!   "engine": "airgem 0.2.0 (dataset 2)",
//!   "parts_digest": "<64 hex digits>",
//!   "level": 5,
//!   "partial": false,
//!   "shots_present": 110000,
//!   "shots_planned": 110000
//! }
//! ```
//!
//! `parts_digest` is [`summarized_parts_digest`] of the folder when the
//! report read it: the SHA-256 of the digest files of the parts on disk,
//! in plan order, the digest `summary.parquet` records under
//! [`PARTS_DIGEST_KEY`](crate::store::parts_digest::PARTS_DIGEST_KEY). `level`
//! is the level of Figures 4-6; `partial` is whether fewer shots than
//! planned were on disk (`shots_present` of `shots_planned`). For a
//! sequence experiment the counts are whole sequences (controllers ×
//! levels × sequences planned) and `level` is the level of the
//! per-sequence figures.
//!
//! Before `report.json`, the report writes `digests/report.sha256`: the
//! SHA-256 of `report.md`, `report.html` and every figure file, one
//! `sha256sum` line each (paths relative to OUT).
//!
//! [`report_state`] compares the recorded digest with the parts on disk
//! now, and the report's files with their digests: a report whose files
//! were changed since it was drawn is never current. Like the summary's
//! check it looks at the parts' digest files, not their bytes: a part
//! damaged in place is found by `airgem verify` and `airgem status`, and
//! `airgem report` refuses it.

use super::error::ReportError;
use crate::store::confined::{self, write_atomic};
use crate::store::digest::{check_digest_list, digest_line, sha256_hex};
use crate::store::layout::{is_report_file, REPORT_DIGESTS, REPORT_DOCUMENTS};
use crate::store::parts_digest::summarized_parts_digest;
use crate::store::Dataset;
use serde::{Deserialize, Serialize};
use std::fs;
use std::io;
use std::path::{Path, PathBuf};

/// File name of the report's record in OUT.
pub const REPORT_RECORD: &str = "report.json";

/// The content of `OUT/report.json`.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReportRecord {
    /// The engine that drew the report.
    pub engine: String,
    /// The parts digest of the data the report was drawn from (64 hex digits).
    pub parts_digest: String,
    /// The level of Figures 4-6 (of the per-sequence figures of a
    /// sequence experiment).
    pub level: usize,
    /// Whether fewer shots (sequences) than planned were on disk.
    pub partial: bool,
    /// Shots on disk and accepted when the report was drawn; for a
    /// sequence experiment, whole sequences.
    pub shots_present: u64,
    /// Shots the plan has (levels × shots per level); for a sequence
    /// experiment, sequences (controllers × levels × sequences).
    pub shots_planned: u64,
}

impl ReportRecord {
    /// The JSON text written (pretty, with a final newline).
    pub fn to_text(&self) -> String {
        serde_json::to_string_pretty(self).unwrap_or_default() + "\n"
    }

    /// Write the record to `OUT/report.json` atomically.
    pub(crate) fn write(&self, out: &Path) -> Result<PathBuf, ReportError> {
        let path = out.join(REPORT_RECORD);
        write_atomic(out, &path, self.to_text().as_bytes()).map_err(|source| {
            ReportError::Write {
                path: path.clone(),
                source,
            }
        })?;
        Ok(path)
    }
}

/// Remove `OUT/report.json` and the report's digests (before a report is
/// drawn).
pub(crate) fn forget(out: &Path) -> Result<(), ReportError> {
    for rel in [REPORT_RECORD, REPORT_DIGESTS] {
        let path = out.join(rel);
        confined::remove_file(out, &path).map_err(|source| ReportError::Write { path, source })?;
    }
    Ok(())
}

/// Write `digests/report.sha256`: the digest of each of `files` (inside
/// `out`), in path order.
pub(crate) fn write_digests(out: &Path, files: &[PathBuf]) -> Result<(), ReportError> {
    let mut files = files.to_vec();
    files.sort();
    let mut text = String::new();
    for f in &files {
        let bytes = confined::read_nofollow(f).map_err(|source| ReportError::Read {
            path: f.clone(),
            source,
        })?;
        let rel = f
            .strip_prefix(out)
            .unwrap_or(f)
            .to_string_lossy()
            .into_owned();
        text += &digest_line(&sha256_hex(&bytes), &rel);
    }
    let path = out.join(REPORT_DIGESTS);
    write_atomic(out, &path, text.as_bytes()).map_err(|source| ReportError::Write { path, source })
}

/// Do the report's files match `digests/report.sha256`? `None` without
/// the digest file (a report of an older release).
fn files_intact(out: &Path) -> Result<Option<bool>, ReportError> {
    let path = out.join(REPORT_DIGESTS);
    check_digest_list(out, &path, is_report_file, &REPORT_DOCUMENTS)
        .map(|bad| bad.map(|b| b.is_empty()))
        .map_err(|source| ReportError::Read { path, source })
}

/// Whether the report in a results folder describes the parts on disk
/// (mirrors [`SummaryState`](crate::store::parts_digest::SummaryState)).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum ReportState {
    /// Drawn from exactly the parts on disk now.
    Current,
    /// Drawn from other parts, by another engine, or its `report.md` or
    /// `report.html` is gone.
    Stale,
    /// No report.
    Absent,
    /// `report.md` exists without a readable `report.json` or without its
    /// digests (an older engine, or a report interrupted while drawing):
    /// cannot be told.
    Unrecorded,
    /// A file of the report does not match its digest: changed since it
    /// was drawn.
    Damaged,
}

impl ReportState {
    /// A phrase for messages.
    pub fn describe(&self) -> &'static str {
        match self {
            ReportState::Current => "current (drawn from exactly the parts on disk)",
            ReportState::Stale => "not current (drawn from other parts than those on disk)",
            ReportState::Absent => "not written",
            ReportState::Unrecorded => {
                "not known to be current (it records no parts digest or no digests of its files, or cannot be read)"
            }
            ReportState::Damaged => {
                "damaged (a file of it does not match digests/report.sha256): draw it again with `airgem report`"
            }
        }
    }
}

/// The recorded report of `out`: `Ok(None)` without `report.json`,
/// `Ok(Some(None))` if it cannot be parsed.
fn recorded(out: &Path) -> Result<Option<Option<ReportRecord>>, ReportError> {
    let path = out.join(REPORT_RECORD);
    match fs::read_to_string(&path) {
        Ok(text) => Ok(Some(serde_json::from_str(&text).ok())),
        Err(e) if e.kind() == io::ErrorKind::NotFound => Ok(None),
        Err(e) if e.kind() == io::ErrorKind::InvalidData => Ok(Some(None)),
        Err(source) => Err(ReportError::Read { path, source }),
    }
}

/// Whether the report of the results folder `out` was drawn from exactly
/// the parts on disk now (see the module docs).
pub fn report_state(out: &Path) -> Result<ReportState, ReportError> {
    let ds = Dataset::open(out)?;
    let drawn = out.join("report.md").is_file();
    let rec = match recorded(out)? {
        None if drawn => return Ok(ReportState::Unrecorded),
        None => return Ok(ReportState::Absent),
        Some(None) => return Ok(ReportState::Unrecorded),
        Some(Some(r)) => r,
    };
    if !drawn || !out.join("report.html").is_file() || rec.engine != ds.record().engine {
        return Ok(ReportState::Stale);
    }
    match files_intact(out)? {
        None => return Ok(ReportState::Unrecorded),
        Some(false) => return Ok(ReportState::Damaged),
        Some(true) => {}
    }
    Ok(if rec.parts_digest == summarized_parts_digest(&ds)? {
        ReportState::Current
    } else {
        ReportState::Stale
    })
}
