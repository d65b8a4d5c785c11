//! The only reader of part files. A part is accepted only if its digest
//! file matches its bytes, its footer names this experiment (engine,
//! manifest hash, derived digest) and its own place (level, part, shot
//! range), and every page decodes to rows of the schema with exactly the
//! expected shot indices, noise multiplier and known statuses.

use crate::dataset::digest::{parse_digest_line, sha256_hex};
use crate::dataset::layout::Layout;
use crate::dataset::plan::Chunk;
use crate::dataset::schema::{append_batch, Rows};
use crate::dataset::write::PartMeta;
use bytes::Bytes;
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use std::fmt;
use std::io;

/// Why a part file is not accepted.
#[derive(Clone, Debug, PartialEq)]
pub enum PartProblem {
    /// The part file does not exist.
    Missing,
    /// The part exists but has no digest file (an interrupted write).
    NoDigest,
    /// The digest file is damaged.
    BadDigestFile(String),
    /// The part's bytes do not match its digest.
    DigestMismatch,
    /// The file cannot be read or decoded as Parquet.
    Unreadable(String),
    /// The footer names another experiment, engine or place.
    Foreign(String),
    /// The rows are not the expected ones.
    BadRows(String),
}

impl fmt::Display for PartProblem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            PartProblem::Missing => f.write_str("missing"),
            PartProblem::NoDigest => {
                f.write_str("no digest file (an interrupted write): incomplete")
            }
            PartProblem::BadDigestFile(m) => write!(f, "damaged digest file: {m}"),
            PartProblem::DigestMismatch => {
                f.write_str("SHA-256 of the file does not match its digest: the file is corrupt")
            }
            PartProblem::Unreadable(m) => write!(f, "not readable as Parquet: {m}"),
            PartProblem::Foreign(m) => write!(f, "not this part of this experiment: {m}"),
            PartProblem::BadRows(m) => write!(f, "unexpected rows: {m}"),
        }
    }
}

/// What part `chunk` must be.
#[derive(Clone, Debug)]
pub struct Expect<'a> {
    /// Engine, manifest hash and derived digest it must record.
    pub meta: &'a PartMeta,
    /// Its place.
    pub chunk: Chunk,
    /// The level's noise multiplier.
    pub noise: f64,
}

/// Read, verify and decode part `e.chunk`.
pub fn read_part(layout: &Layout, e: &Expect<'_>) -> Result<Rows, PartProblem> {
    let c = e.chunk;
    let bytes = match std::fs::read(layout.part(c.level, c.k)) {
        Ok(b) => b,
        Err(err) if err.kind() == io::ErrorKind::NotFound => return Err(PartProblem::Missing),
        Err(err) => return Err(PartProblem::Unreadable(err.to_string())),
    };
    let digest_text = match std::fs::read(layout.digest(c.level, c.k)) {
        Ok(t) => {
            String::from_utf8(t).map_err(|_| PartProblem::BadDigestFile("not UTF-8 text".into()))?
        }
        Err(err) if err.kind() == io::ErrorKind::NotFound => return Err(PartProblem::NoDigest),
        Err(err) => return Err(PartProblem::BadDigestFile(err.to_string())),
    };
    let want = parse_digest_line(&digest_text, &layout.part_rel(c.level, c.k))
        .map_err(PartProblem::BadDigestFile)?;
    if sha256_hex(&bytes) != want {
        return Err(PartProblem::DigestMismatch);
    }
    decode_part(Bytes::from(bytes), e)
}

/// Decode verified bytes of part `e.chunk` and check them against `e`.
pub fn decode_part(bytes: Bytes, e: &Expect<'_>) -> Result<Rows, PartProblem> {
    let c = e.chunk;
    let unreadable = |m: String| PartProblem::Unreadable(m);
    let builder =
        ParquetRecordBatchReaderBuilder::try_new(bytes).map_err(|x| unreadable(x.to_string()))?;
    let meta = builder.metadata().file_metadata();
    let kv: Vec<(String, String)> = meta
        .key_value_metadata()
        .map(|kv| {
            kv.iter()
                .filter(|k| k.key.starts_with("airgem."))
                .map(|k| (k.key.clone(), k.value.clone().unwrap_or_default()))
                .collect()
        })
        .unwrap_or_default();
    let expected = e.meta.pairs(&c);
    if kv != expected {
        let what = expected
            .iter()
            .find(|p| !kv.contains(p))
            .map(|(k, v)| {
                let found = kv
                    .iter()
                    .find(|(fk, _)| fk == k)
                    .map_or("nothing".to_string(), |(_, fv)| {
                        format!("'{}'", fv.escape_debug())
                    });
                format!("{k} is {found}, expected '{v}'")
            })
            .unwrap_or_else(|| "unexpected airgem.* metadata".to_string());
        return Err(PartProblem::Foreign(what));
    }
    if meta.num_rows() != c.len() as i64 {
        return Err(PartProblem::BadRows(format!(
            "{} rows, expected {}",
            meta.num_rows(),
            c.len()
        )));
    }
    let reader = builder.build().map_err(|x| unreadable(x.to_string()))?;
    let mut rows = Rows::with_capacity(c.len() as usize);
    for b in reader {
        let b = b.map_err(|x| unreadable(x.to_string()))?;
        append_batch(&mut rows, &b).map_err(PartProblem::BadRows)?;
    }
    if !rows.shot.iter().copied().eq(c.shots()) {
        return Err(PartProblem::BadRows(format!(
            "shot indices are not {}..{}",
            c.start, c.end
        )));
    }
    if rows.noise.iter().any(|n| n.to_bits() != e.noise.to_bits()) {
        return Err(PartProblem::BadRows(format!(
            "noise column is not the level's multiplier {}",
            e.noise
        )));
    }
    Ok(rows)
}
