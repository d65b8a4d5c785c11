//! SHA-256 digests of part files and of the summary, kept in `OUT/digests/`
//! as one small `sha256sum`-format file per file
//! (`<64 hex>  shots/level=LL/part-K.parquet`, `<64 hex>  summary.parquet`),
//! so `cd OUT && find digests -name '*.sha256' -exec cat {} + | sha256sum -c`
//! checks a dataset with standard tools. One file per file means concurrent
//! shards never append to a shared file.
//!
//! Invariant: a file written by [`write_with_digest`] either has a digest
//! file of exactly its bytes or no digest file at all (its old digest is
//! removed before it is replaced, and the new one is written after it), so
//! after a crash at any instant it is never taken for intact when it is not.

use crate::store::confined::{read_nofollow, remove_file, write_atomic};
use sha2::{Digest, Sha256};
use std::io;
use std::path::{Path, PathBuf};

/// The lowercase hex SHA-256 of `bytes`.
pub fn sha256_hex(bytes: &[u8]) -> String {
    format!("{:x}", Sha256::digest(bytes))
}

/// The digest line of a file with digest `hex` at `rel` (relative to OUT).
pub fn digest_line(hex: &str, rel: &str) -> String {
    format!("{hex}  {rel}\n")
}

/// Why a digest file's text is not the digest line of its file.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum DigestLineError {
    /// No final newline.
    #[error("the digest file does not end with a newline (cut short?)")]
    CutShort,
    /// No two-space separator.
    #[error("the digest file is not in sha256sum format")]
    NotSha256sum,
    /// The digest is not 64 lowercase hex digits.
    #[error("the digest file does not hold a SHA-256 hex digest")]
    NotHex,
    /// The line names another file.
    #[error("the digest file names '{found}', not {expected}")]
    OtherFile {
        /// The name on the line (escaped).
        found: String,
        /// The file it should name.
        expected: String,
    },
}

/// The digest recorded in a digest file's text for the file at `rel`, or why
/// the text is not a digest line for it.
pub fn parse_digest_line(text: &str, rel: &str) -> Result<String, DigestLineError> {
    let line = text.strip_suffix('\n').ok_or(DigestLineError::CutShort)?;
    let (hex, name) = line.split_once("  ").ok_or(DigestLineError::NotSha256sum)?;
    if hex.len() != 64
        || !hex
            .bytes()
            .all(|b| b.is_ascii_digit() || (b'a'..=b'f').contains(&b))
    {
        return Err(DigestLineError::NotHex);
    }
    if name != rel {
        return Err(DigestLineError::OtherFile {
            found: name.escape_debug().to_string(),
            expected: rel.to_string(),
        });
    }
    Ok(hex.to_string())
}

/// Write `bytes` (whose SHA-256 is `sha256`) to `path` and then its digest
/// line, naming it `rel` (relative to `root`, the results folder), to
/// `digest`; both atomically, inside `root` (see the module docs).
pub fn write_with_digest(
    root: &Path,
    path: &Path,
    digest: &Path,
    rel: &str,
    bytes: &[u8],
    sha256: &str,
) -> io::Result<()> {
    remove_file(root, digest)?;
    write_atomic(root, path, bytes)?;
    write_atomic(root, digest, digest_line(sha256, rel).as_bytes())
}

/// What [`check_with_digest`] found.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum FileCheck {
    /// Neither the file nor its digest is there.
    Absent,
    /// The file is there without a digest (written by an older release, or
    /// interrupted before its digest).
    NoDigest,
    /// The file's bytes match its digest.
    Intact,
    /// The file does not match its digest, or the digest is damaged, or
    /// the file is gone: why.
    Damaged(String),
}

/// Check the file at `path`, named `rel` in its digest file `digest`.
pub fn check_with_digest(path: &Path, digest: &Path, rel: &str) -> io::Result<FileCheck> {
    let read = |p: &Path| match read_nofollow(p) {
        Ok(b) => Ok(Some(b)),
        Err(e) if e.kind() == io::ErrorKind::NotFound => Ok(None),
        Err(e) => Err(e),
    };
    Ok(match (read(path)?, read(digest)?) {
        (None, None) => FileCheck::Absent,
        (Some(_), None) => FileCheck::NoDigest,
        (None, Some(_)) => FileCheck::Damaged("missing, though its digest file is there".into()),
        (Some(bytes), Some(text)) => {
            let text = String::from_utf8(text).unwrap_or_default();
            match parse_digest_line(&text, rel) {
                Err(m) => FileCheck::Damaged(format!("damaged digest file: {m}")),
                Ok(want) if want == sha256_hex(&bytes) => FileCheck::Intact,
                Ok(_) => FileCheck::Damaged(
                    "SHA-256 of the file does not match its digest: the file is corrupt".into(),
                ),
            }
        }
    })
}

/// Check every file named in the multi-line digest file `list` (one
/// `sha256sum` line per file, paths relative to `root`): `None` if `list`
/// is not there, else the files that do not match (or cannot be read), with
/// why. A line that is not a digest line, or names a file for which
/// `belongs` is false, is a problem of `list` itself; each of `required`
/// that `list` does not name is a problem of that file.
pub fn check_digest_list(
    root: &Path,
    list: &Path,
    belongs: impl Fn(&str) -> bool,
    required: &[&str],
) -> io::Result<Option<Vec<(PathBuf, String)>>> {
    let text = match read_nofollow(list) {
        Ok(b) => String::from_utf8_lossy(&b).into_owned(),
        Err(e) if e.kind() == io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(e),
    };
    let mut bad = Vec::new();
    if text.is_empty() || !text.ends_with('\n') {
        bad.push((list.to_path_buf(), DigestLineError::CutShort.to_string()));
    }
    let mut named = Vec::new();
    for line in text.lines() {
        let Some((_, rel)) = line.split_once("  ") else {
            bad.push((
                list.to_path_buf(),
                DigestLineError::NotSha256sum.to_string(),
            ));
            continue;
        };
        if !belongs(rel) {
            bad.push((
                list.to_path_buf(),
                format!("names {rel:?}, which is not one of the files it is the digest of"),
            ));
            continue;
        }
        named.push(rel);
        let path = root.join(rel);
        let problem = match parse_digest_line(&format!("{line}\n"), rel) {
            Err(e) => Some(format!("{}: {e}", list.display())),
            Ok(want) => match read_nofollow(&path) {
                Ok(bytes) if sha256_hex(&bytes) == want => None,
                Ok(_) => Some(
                    "SHA-256 of the file does not match its digest: the file is corrupt".into(),
                ),
                Err(e) => Some(format!("cannot be read: {e}")),
            },
        };
        if let Some(p) = problem {
            bad.push((path, p));
        }
    }
    for rel in required.iter().filter(|r| !named.contains(r)) {
        bad.push((root.join(rel), format!("not named in {}", list.display())));
    }
    Ok(Some(bad))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sha256_matches_the_standard_test_vectors() {
        assert_eq!(
            sha256_hex(b""),
            "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855"
        );
        assert_eq!(
            sha256_hex(b"abc"),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"
        );
    }

    #[test]
    fn digest_lines_round_trip_and_reject_damage() {
        let rel = "shots/level=0/part-00000.parquet";
        let h = sha256_hex(b"x");
        let line = digest_line(&h, rel);
        assert_eq!(parse_digest_line(&line, rel).unwrap(), h);
        assert!(parse_digest_line(&line[..line.len() - 1], rel).is_err());
        assert!(parse_digest_line(&line, "shots/level=1/part-00000.parquet").is_err());
        assert!(parse_digest_line(&format!("g{}", &line[1..]), rel).is_err());
        assert!(parse_digest_line(&format!("{}  {rel}\n", &h[1..]), rel).is_err());
    }

    #[test]
    fn a_file_with_its_digest_is_intact_until_one_bit_changes() {
        let t = tempfile::tempdir().unwrap();
        let root = t.path();
        let (path, digest) = (root.join("s.bin"), root.join("digests/s.bin.sha256"));
        let check = || check_with_digest(&path, &digest, "s.bin").unwrap();
        assert_eq!(check(), FileCheck::Absent);
        let bytes = b"some summary bytes".to_vec();
        write_with_digest(root, &path, &digest, "s.bin", &bytes, &sha256_hex(&bytes)).unwrap();
        assert_eq!(check(), FileCheck::Intact);
        for bit in 0..bytes.len() * 8 {
            let mut b = bytes.clone();
            b[bit / 8] ^= 1 << (bit % 8);
            std::fs::write(&path, &b).unwrap();
            assert!(matches!(check(), FileCheck::Damaged(_)), "bit {bit}");
        }
        std::fs::remove_file(&path).unwrap();
        assert!(matches!(check(), FileCheck::Damaged(_)));
        std::fs::write(&path, &bytes).unwrap();
        std::fs::remove_file(&digest).unwrap();
        assert_eq!(check(), FileCheck::NoDigest);
    }
}
