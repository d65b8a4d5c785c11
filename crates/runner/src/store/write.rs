//! Encoding a part and writing it with its digest
//! ([`write_with_digest`]: each file atomically, never through a symbolic
//! link).
//!
//! A part is renamed into place before its digest, and its old digest (if
//! any) is removed before the new part is written, so after a crash at any
//! instant a part either has a digest of exactly its bytes or counts as
//! incomplete and is redone.

use crate::experiment::plan::Chunk;
use crate::store::digest::{sha256_hex, write_with_digest};
use crate::store::layout::Layout;
use crate::store::parquet_file::{encode, Values};
use crate::store::schema::PartRows;
use std::io;

/// What every part file records about its place and its inputs (footer
/// key-value metadata, keys `airgem.*`): engine, identity, rows digest,
/// (a trial part's controller,) level, part index, and its range of shots
/// (`airgem.shots`) or sequences (`airgem.sequences`).
#[derive(Clone, Debug, PartialEq)]
pub struct PartMeta {
    /// The engine.
    pub engine: String,
    /// The manifest's identity hash ([`crate::experiment::manifest::Manifest::identity_hash`]).
    pub identity: String,
    /// The digest of the derived quantities the rows were computed with
    /// ([`crate::experiment::derived::Derived::rows_digest`]).
    pub rows_digest: String,
    /// The controller names of a sequence experiment (empty for shots).
    pub controllers: Vec<String>,
}

impl PartMeta {
    /// The key-value pairs of part `c`.
    pub fn pairs(&self, c: &Chunk) -> Vec<(String, String)> {
        let mut v = vec![
            ("airgem.engine".into(), self.engine.clone()),
            ("airgem.identity".into(), self.identity.clone()),
            ("airgem.rows_digest".into(), self.rows_digest.clone()),
            ("airgem.level".into(), c.level.to_string()),
            ("airgem.chunk".into(), c.k.to_string()),
            ("airgem.shots".into(), format!("{}..{}", c.start, c.end)),
        ];
        if let Some(name) = self.controllers.get(c.controller) {
            // A trial part: its controller, and its units are sequences.
            v.insert(3, ("airgem.controller".into(), name.clone()));
            v[6] = ("airgem.sequences".into(), format!("{}..{}", c.start, c.end));
        }
        v
    }
}

/// A part ready to be written: its Parquet bytes and their SHA-256. Both
/// are computed by the thread that encodes the part, so that writing it is
/// I/O only and a run's CPU work stays on its compute threads.
#[derive(Clone, Debug)]
pub struct EncodedPart {
    /// The Parquet file.
    pub bytes: Vec<u8>,
    /// The lowercase hex SHA-256 of `bytes`.
    pub sha256: String,
}

/// The Parquet bytes of `rows` with the metadata of part `c` (snappy pages,
/// no dictionary, `created_by` the engine; see
/// [`parquet_file`](crate::store::parquet_file)), and their digest.
pub fn encode_part(rows: &impl PartRows, c: &Chunk, meta: &PartMeta) -> io::Result<EncodedPart> {
    let values = rows.rows().values();
    let columns: Vec<(&str, Values<'_>)> = values.iter().map(|(n, v)| (n.as_str(), *v)).collect();
    let bytes = encode(&columns, &meta.engine, meta.pairs(c)).map_err(to_io)?;
    let sha256 = sha256_hex(&bytes);
    Ok(EncodedPart { bytes, sha256 })
}

/// Write part `c` and then its digest.
pub fn write_part(layout: &Layout, c: &Chunk, part: &EncodedPart) -> io::Result<()> {
    write_with_digest(
        layout.root(),
        &layout.part(c),
        &layout.digest(c),
        &layout.part_rel(c),
        &part.bytes,
        &part.sha256,
    )
}

fn to_io(e: parquet::errors::ParquetError) -> io::Error {
    match e {
        parquet::errors::ParquetError::External(inner) => match inner.downcast::<io::Error>() {
            Ok(ioe) => *ioe,
            Err(other) => io::Error::other(other),
        },
        other => io::Error::other(other),
    }
}
