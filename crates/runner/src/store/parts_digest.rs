//! The parts digest of a results folder, and whether its summary describes
//! exactly the parts on disk.
//!
//! The parts digest is the SHA-256 of the digest files of the accepted
//! parts, concatenated in plan order. `summary.parquet` records the digest
//! of the parts it was computed from under the footer key
//! [`PARTS_DIGEST_KEY`] (and `report.json` the one of the parts a report was
//! drawn from). The summary is current if that digest is the one of the
//! parts accepted now and both summary files match their own digests in
//! `digests/`.

use crate::experiment::plan::Chunk;
use crate::store::digest::{check_with_digest, FileCheck};
use crate::store::layout::Layout;
use crate::store::parquet_file::ParquetFile;
use crate::store::{Dataset, DatasetError};
use bytes::Bytes;
use rayon::prelude::*;
use serde::Serialize;
use sha2::{Digest, Sha256};
use std::fs;
use std::io;
use std::path::{Path, PathBuf};

/// Parts read at once (bounded memory).
pub(crate) const WINDOW: u64 = 256;

/// Footer key of `summary.parquet` holding the parts digest it was
/// computed from.
pub const PARTS_DIGEST_KEY: &str = "airgem.parts_digest";

/// Whether `summary.parquet` and `summary.md` describe the parts on disk.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum SummaryState {
    /// Written from exactly the parts accepted now.
    Current,
    /// Written from other parts, or `summary.md` is missing, or a part is
    /// bad now.
    Stale,
    /// Not written.
    Absent,
    /// Written without a parts digest or without its own digest files (an
    /// older release, or a summary interrupted before its digests), or
    /// unreadable: cannot be told.
    Unrecorded,
    /// `summary.parquet` or `summary.md` does not match its digest in
    /// `digests/`: damaged since it was written.
    Damaged,
}

impl SummaryState {
    /// A phrase for messages.
    pub fn describe(&self) -> &'static str {
        match self {
            SummaryState::Current => "current (computed from exactly the parts on disk)",
            SummaryState::Stale => "not current (computed from other parts than those on disk)",
            SummaryState::Absent => "not written",
            SummaryState::Unrecorded => {
                "not known to be current (it records no parts digest or has no digest of its own, or cannot be read): `airgem summarize` rewrites it"
            }
            SummaryState::Damaged => {
                "damaged (its bytes do not match its digest in digests/): `airgem summarize` rewrites it"
            }
        }
    }
}

pub(crate) fn digest_text(layout: &Layout, c: &Chunk) -> Result<Option<String>, DatasetError> {
    let path = layout.digest(c);
    match fs::read_to_string(&path) {
        Ok(t) => Ok(Some(t)),
        Err(e) if e.kind() == io::ErrorKind::NotFound => Ok(None),
        Err(e) => Err(DatasetError::io(&path)(e)),
    }
}

/// The parts digest of the parts a summary of `ds` is computed from: every
/// part on disk, each of which the summary has just read and verified.
pub fn summarized_parts_digest(ds: &Dataset) -> Result<String, DatasetError> {
    let plan = *ds.plan();
    let layout = ds.layout();
    let mut h = Sha256::new();
    let mut g0 = 0;
    while g0 < plan.total_chunks() {
        crate::interrupt::check()?;
        let g1 = (g0 + WINDOW).min(plan.total_chunks());
        let texts: Vec<Option<String>> = (g0..g1)
            .into_par_iter()
            .map(|g| {
                let c = plan.chunk_at(g);
                if !layout.part(&c).is_file() {
                    return Ok(None);
                }
                digest_text(layout, &c)
            })
            .collect::<Result<_, DatasetError>>()?;
        for t in texts.into_iter().flatten() {
            h.update(t.as_bytes());
        }
        g0 = g1;
    }
    Ok(hex(&h.finalize()))
}

pub(crate) fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// The parts digest recorded in `summary.parquet`: None if it is absent,
/// Some(None) if it records none or cannot be read.
fn recorded_parts_digest(path: &Path) -> Result<Option<Option<String>>, DatasetError> {
    let bytes = match crate::store::confined::read_nofollow(path) {
        Ok(b) => b,
        Err(e) if e.kind() == io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(DatasetError::io(path)(e)),
    };
    let Ok(file) = ParquetFile::parse(Bytes::from(bytes)) else {
        return Ok(Some(None));
    };
    let value = file
        .key_values()
        .into_iter()
        .find(|(k, _)| *k == PARTS_DIGEST_KEY)
        .and_then(|(_, v)| v.map(String::from));
    Ok(Some(value))
}

/// The summary files' integrity: each checked against its digest; a
/// damaged one named with its problem.
pub fn check_summary_files(layout: &Layout) -> Result<Vec<(PathBuf, FileCheck)>, DatasetError> {
    layout
        .summary_files()
        .into_iter()
        .map(|(path, digest, rel)| {
            let check = check_with_digest(&path, &digest, rel).map_err(DatasetError::io(&path))?;
            Ok((path, check))
        })
        .collect()
}

/// Whether the summary describes the parts accepted now, whose parts
/// digest is `now` (with `bad` parts on disk that are not accepted).
pub(crate) fn summary_state(
    layout: &Layout,
    now: &str,
    bad: u64,
) -> Result<(SummaryState, Option<String>), DatasetError> {
    let files = check_summary_files(layout)?;
    if let Some((path, FileCheck::Damaged(why))) = files
        .iter()
        .find(|(_, c)| matches!(c, FileCheck::Damaged(_)))
    {
        return Ok((
            SummaryState::Damaged,
            Some(format!("{}: {why}", path.display())),
        ));
    }
    if files[0].1 == FileCheck::Absent {
        return Ok((SummaryState::Absent, None));
    }
    if files.iter().any(|(_, c)| *c != FileCheck::Intact) {
        return Ok((SummaryState::Unrecorded, None));
    }
    Ok(match recorded_parts_digest(&layout.summary_parquet())? {
        None => (SummaryState::Absent, None),
        Some(None) => (SummaryState::Unrecorded, None),
        Some(Some(d)) if d == now && bad == 0 => (SummaryState::Current, None),
        Some(Some(_)) => (SummaryState::Stale, None),
    })
}
