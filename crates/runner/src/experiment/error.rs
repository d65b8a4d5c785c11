//! Manifest errors: every one names the offending field's path (or the
//! text itself, for its encoding and JSON syntax) and is one line.

use serde_json::Value;

/// A manifest error: the offending field's path and what is wrong.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{}", if path.is_empty() { format!("manifest: {message}") } else { format!("manifest field '{path}': {message}") })]
pub struct ManifestError {
    /// Path of the field, e.g. `noise.sigma.kappa_o` or `levels[2]`;
    /// empty for an error of the text itself (its encoding, its JSON
    /// syntax).
    pub path: String,
    /// What is wrong with it.
    pub message: String,
}

/// The text of a manifest file (see [`Manifest::parse_bytes`]).
pub(crate) fn decode_text(bytes: &[u8]) -> Result<&str, ManifestError> {
    const BOMS: [(&[u8], &str); 4] = [
        (&[0x00, 0x00, 0xFE, 0xFF], "UTF-32 (big-endian)"),
        (&[0xFF, 0xFE, 0x00, 0x00], "UTF-32 (little-endian)"),
        (&[0xFE, 0xFF], "UTF-16 (big-endian)"),
        (&[0xFF, 0xFE], "UTF-16 (little-endian)"),
    ];
    let bytes = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes);
    if let Some((_, name)) = BOMS.iter().find(|(bom, _)| bytes.starts_with(bom)) {
        return Err(err(
            "",
            format!("the file is {name} text: save it as UTF-8"),
        ));
    }
    let line = |at: usize| 1 + bytes[..at].iter().filter(|b| **b == b'\n').count();
    if let Some(at) = bytes.iter().position(|b| *b == 0) {
        return Err(err(
            "",
            format!(
                "the file holds a NUL byte at offset {at} (line {}): it looks like UTF-16 or binary, not UTF-8 text",
                line(at)
            ),
        ));
    }
    std::str::from_utf8(bytes).map_err(|e| {
        let at = e.valid_up_to();
        err(
            "",
            format!(
                "the file is not UTF-8 text: byte 0x{:02X} at offset {at} (line {})",
                bytes[at],
                line(at)
            ),
        )
    })
}

pub(crate) fn err(path: impl Into<String>, message: impl Into<String>) -> ManifestError {
    ManifestError {
        path: one_line(&path.into()),
        message: one_line(&message.into()),
    }
}

/// `s` with control characters (a newline inside a manifest string, say)
/// escaped, so every error stays on one line.
fn one_line(s: &str) -> String {
    s.chars()
        .map(|c| {
            if c.is_control() {
                c.escape_default().to_string()
            } else {
                c.to_string()
            }
        })
        .collect()
}

pub(crate) fn require_object(v: &Value, path: &str) -> Result<(), ManifestError> {
    if v.is_object() {
        Ok(())
    } else {
        Err(err(
            path,
            format!("expected a JSON object, found {}", kind(v)),
        ))
    }
}

fn kind(v: &Value) -> &'static str {
    match v {
        Value::Null => "null",
        Value::Bool(_) => "a boolean",
        Value::Number(_) => "a number",
        Value::String(_) => "a string",
        Value::Array(_) => "an array",
        Value::Object(_) => "an object",
    }
}

pub(crate) fn finite(path: &str, v: f64) -> Result<f64, ManifestError> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(err(path, format!("{v} is not a finite number")))
    }
}
