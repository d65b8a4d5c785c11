//! The only reader of part files. A part is accepted only if its digest
//! file matches its bytes, its footer names this experiment (engine,
//! manifest hash, derived digest) and its own place (level, part, shot
//! range), and every page decodes to rows of the schema with exactly the
//! expected shot indices, noise multiplier and known statuses.

use crate::experiment::plan::Chunk;
use crate::store::confined::read_nofollow;
use crate::store::digest::{parse_digest_line, sha256_hex};
use crate::store::layout::Layout;
use crate::store::parquet_file::Kind;
use crate::store::parquet_file::{ParquetFile, ReadError};
use crate::store::schema::{PartRows, Rows, RowsError, Schema};
use crate::store::write::PartMeta;
use bytes::Bytes;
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
    /// The task whose columns the part has.
    pub spec: &'static airgem_core::task::TaskSpec,
    /// Number of tangent-coordinate columns (k - m for a k-component subset).
    pub tangent_dims: usize,
    /// Rows per unit: 1 for a shot, the trials of a sequence.
    pub rows_per_unit: u64,
    /// Has the part the `disturbed` column?
    pub disturbed: bool,
}

/// Read, verify and decode part `e.chunk`.
pub fn read_part<R: PartRows>(layout: &Layout, e: &Expect<'_>) -> Result<R, PartProblem> {
    let c = e.chunk;
    let bytes = match read_nofollow(&layout.part(&c)) {
        Ok(b) => b,
        Err(err) if err.kind() == io::ErrorKind::NotFound => return Err(PartProblem::Missing),
        Err(err) => return Err(PartProblem::Unreadable(err.to_string())),
    };
    let digest_text = match read_nofollow(&layout.digest(&c)) {
        Ok(t) => {
            String::from_utf8(t).map_err(|_| PartProblem::BadDigestFile("not UTF-8 text".into()))?
        }
        Err(err) if err.kind() == io::ErrorKind::NotFound => return Err(PartProblem::NoDigest),
        Err(err) => return Err(PartProblem::BadDigestFile(err.to_string())),
    };
    let want = parse_digest_line(&digest_text, &layout.part_rel(&c))
        .map_err(|e| PartProblem::BadDigestFile(e.to_string()))?;
    if sha256_hex(&bytes) != want {
        return Err(PartProblem::DigestMismatch);
    }
    decode_part(Bytes::from(bytes), e)
}

/// Decode verified bytes of part `e.chunk` and check them against `e`.
pub fn decode_part<R: PartRows>(bytes: Bytes, e: &Expect<'_>) -> Result<R, PartProblem> {
    let c = e.chunk;
    let problem = |r: ReadError| match r {
        ReadError::Undecodable(m) => PartProblem::Unreadable(m),
        ReadError::Unexpected(m) => PartProblem::BadRows(m),
    };
    let file = ParquetFile::parse(bytes).map_err(problem)?;
    let kv: Vec<(String, String)> = file
        .key_values()
        .into_iter()
        .filter(|(k, _)| k.starts_with("airgem."))
        .map(|(k, v)| (k.to_string(), v.unwrap_or_default().to_string()))
        .collect();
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
    let want_rows = c.len() * e.rows_per_unit;
    if file.num_rows() != want_rows as i64 {
        return Err(PartProblem::BadRows(format!(
            "{} rows, expected {want_rows}",
            file.num_rows(),
        )));
    }
    let schema = Schema::new(R::LAYOUT, e.spec, e.tangent_dims).with_disturbed(e.disturbed);
    let columns = schema.columns();
    let columns: Vec<(&str, Kind)> = columns.iter().map(|(n, k)| (n.as_str(), *k)).collect();
    let cols = file.read(&columns, want_rows as usize).map_err(problem)?;
    let bad = |e: RowsError| PartProblem::BadRows(e.to_string());
    let rows = Rows::from_columns(&schema, cols).map_err(bad)?;
    rows.check(&c, e.rows_per_unit, e.noise).map_err(bad)?;
    Ok(R::from_rows(rows))
}

#[cfg(test)]
mod tests {
    use airgem_core::task::Task;
    const LINE: &airgem_core::task::TaskSpec = <airgem_core::task::Line as Task>::SPEC;
    use super::*;
    use crate::experiment::plan::Plan;
    use crate::store::parquet_file::DECODER_PANIC;
    use crate::store::schema::Rows;
    use crate::store::write::encode_part;
    use airgem_core::status::Status;

    fn part() -> (Vec<u8>, PartMeta, Chunk) {
        let c = Plan::new(1, 1, 40, 40).chunk(0, 0);
        let meta = PartMeta {
            engine: "test engine".into(),
            identity: "fnv1a64:0000000000000000".into(),
            rows_digest: "sha256:00".into(),
            controllers: Vec::new(),
        };
        let mut r = Rows::with_capacity(LINE, 40, 2);
        for j in 0..40u64 {
            let x = j as f64;
            let ok = j % 7 != 3;
            r.noise.push(0.5);
            r.shot.push(j);
            for (i, q) in r.q.iter_mut().enumerate() {
                q.push(1.0 + 1e-3 * x * (i as f64 + 1.0));
            }
            let some = |v: f64| ok.then_some(v);
            r.goal[0].push(some(7.0 + 1e-4 * x));
            r.goal_error.push(some(1e-4 * x));
            r.normal.push(0.1 * x);
            r.tangent.push(0.5 * x);
            r.tangent_coords[0].push(0.3 * x);
            r.tangent_coords[1].push(-0.4 * x);
            r.linear_errors[0].push(1e-4 * x);
            r.strike_time.push(some(0.16));
            r.puck_speed.push(some(5.0));
            r.status
                .push(if ok { Status::Ok } else { Status::NoStrike });
        }
        (encode_part(&r, &c, &meta).unwrap().bytes, meta, c)
    }

    #[test]
    fn an_intact_part_decodes_to_its_rows_and_a_relabelled_one_is_refused() {
        let (bytes, meta, c) = part();
        let e = Expect {
            meta: &meta,
            chunk: c,
            noise: 0.5,
            spec: LINE,
            tangent_dims: 2,
            rows_per_unit: 1,
            disturbed: false,
        };
        let rows = decode_part::<Rows>(Bytes::from(bytes.clone()), &e).unwrap();
        assert_eq!(rows.len(), 40);
        assert_eq!(rows.status[3], "no_strike");
        assert_eq!(rows.y_final()[3], None);
        assert_eq!(rows.y_final()[4], Some(7.0 + 4e-4));
        assert_eq!(rows.tangent_coords[1][5], -0.4 * 5.0);
        let other = Expect {
            noise: 0.25,
            ..e.clone()
        };
        assert!(matches!(
            decode_part::<Rows>(Bytes::from(bytes.clone()), &other),
            Err(PartProblem::BadRows(_))
        ));
        // A part of a subset with another number of tangent coordinates.
        for dims in [0, 1, 3] {
            let other = Expect {
                spec: LINE,
                tangent_dims: dims,
                ..e.clone()
            };
            assert!(matches!(
                decode_part::<Rows>(Bytes::from(bytes.clone()), &other),
                Err(PartProblem::BadRows(_))
            ));
        }
        let foreign = PartMeta {
            engine: "another engine".into(),
            ..meta.clone()
        };
        let e = Expect {
            meta: &foreign,
            ..e
        };
        assert!(matches!(
            decode_part::<Rows>(Bytes::from(bytes), &e),
            Err(PartProblem::Foreign(m)) if m.contains("airgem.engine")
        ));
    }

    /// Bytes that reach the decoder are digest-checked, but a foreign file
    /// with its own digest can still be anything: corrupted parts must give
    /// a [`PartProblem`] (or, if the damage is invisible to Parquet, rows),
    /// never a panic, not even one the reader catches. (Without the byte
    /// range check, about 1 in 700 of these corruptions made the parquet
    /// crate panic on a negative column offset.)
    #[test]
    fn corrupted_bytes_never_panic_the_decoder() {
        let (bytes, meta, c) = part();
        let e = Expect {
            meta: &meta,
            chunk: c,
            noise: 0.5,
            spec: LINE,
            tangent_dims: 2,
            rows_per_unit: 1,
            disturbed: false,
        };
        let mut state = 0x9E37_79B9_7F4A_7C15u64;
        let mut next = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        let (mut refused, mut decoded) = (0, 0);
        for round in 0..3000 {
            let mut b = bytes.clone();
            let n = 1 + (next() % 8) as usize;
            for _ in 0..n {
                let at = (next() % b.len() as u64) as usize;
                b[at] ^= 1 + (next() % 255) as u8;
            }
            if round % 10 == 0 {
                b.truncate((next() % b.len() as u64) as usize);
            }
            match decode_part::<Rows>(Bytes::from(b), &e) {
                Ok(_) => decoded += 1,
                Err(PartProblem::Unreadable(m)) if m.starts_with(DECODER_PANIC) => {
                    panic!("round {round}: the decoder panicked: {m}")
                }
                Err(_) => refused += 1,
            }
        }
        assert!(refused > 1000, "{refused} refused, {decoded} decoded");
    }
}
