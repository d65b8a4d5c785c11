//! SHA-256 digests of part files, kept beside them in `OUT/digests/` as one
//! small `sha256sum`-format file per part (`<64 hex>  shots/level=LL/part-K.parquet`),
//! so `cd OUT && cat digests/*/*.sha256 | sha256sum -c` checks a dataset with
//! standard tools. One file per part means concurrent shards never append to
//! a shared file.

use sha2::{Digest, Sha256};

/// The lowercase hex SHA-256 of `bytes`.
pub fn sha256_hex(bytes: &[u8]) -> String {
    let d = Sha256::digest(bytes);
    let mut s = String::with_capacity(64);
    for b in d {
        s.push(char::from_digit(u32::from(b >> 4), 16).unwrap_or('0'));
        s.push(char::from_digit(u32::from(b & 15), 16).unwrap_or('0'));
    }
    s
}

/// The digest line of a file with digest `hex` at `rel` (relative to OUT).
pub fn digest_line(hex: &str, rel: &str) -> String {
    format!("{hex}  {rel}\n")
}

/// The digest recorded in a digest file's text for the file at `rel`, or why
/// the text is not a digest line for it.
pub fn parse_digest_line(text: &str, rel: &str) -> Result<String, String> {
    let line = text
        .strip_suffix('\n')
        .ok_or("the digest file does not end with a newline (cut short?)")?;
    let (hex, name) = line
        .split_once("  ")
        .ok_or("the digest file is not in sha256sum format")?;
    if hex.len() != 64
        || !hex
            .bytes()
            .all(|b| b.is_ascii_digit() || (b'a'..=b'f').contains(&b))
    {
        return Err("the digest file does not hold a SHA-256 hex digest".into());
    }
    if name != rel {
        return Err(format!(
            "the digest file names '{}', not {rel}",
            name.escape_debug()
        ));
    }
    Ok(hex.to_string())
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
}
