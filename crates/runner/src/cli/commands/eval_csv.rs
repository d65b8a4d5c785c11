//! `airgem eval`'s CSV input: a header line, then one record per line
//! (RFC 4180 quoting within a line: `"a,b"`, `""` for a quote).
//!
//! Invariant: a structural error (no header, a record with another number
//! of fields than the header, an unclosed quote) is an error naming the
//! line; a cell that is no number is a row's `None`, never an error.

use crate::cli::commands::eval_table::{ColumnUse, Table};
use rayon::prelude::*;
use std::borrow::Cow;

/// Bytes of lines parsed together by one thread.
const BLOCK_BYTES: usize = 1 << 18;

/// What each header column is, or the error of an unknown one.
pub type Classify<'a> = dyn FnMut(&[String]) -> Result<Vec<ColumnUse>, String> + 'a;

/// The fields of one CSV line, each as written (quotes kept) and as its
/// value (quotes removed); `None` if a quote is not closed on the line.
fn fields(line: &str) -> Option<Vec<(&str, Cow<'_, str>)>> {
    let mut out = Vec::new();
    let bytes = line.as_bytes();
    let mut start = 0;
    loop {
        let mut i = start;
        if bytes.get(i) == Some(&b'"') {
            let mut value = String::new();
            i += 1;
            loop {
                let rest = &line[i..];
                let q = rest.find('"')?;
                value.push_str(&rest[..q]);
                i += q + 1;
                if bytes.get(i) == Some(&b'"') {
                    value.push('"');
                    i += 1;
                } else {
                    break;
                }
            }
            // Text after the closing quote up to the comma is kept as is.
            let rest = &line[i..];
            let end = rest.find(',').map_or(line.len(), |c| i + c);
            value.push_str(&line[i..end]);
            i = end;
            out.push((&line[start..i], Cow::Owned(value)));
        } else {
            let rest = &line[i..];
            i = rest.find(',').map_or(line.len(), |c| i + c);
            out.push((&line[start..i], Cow::Borrowed(&line[start..i])));
        }
        if i >= line.len() {
            return Some(out);
        }
        start = i + 1;
    }
}

/// A field's value: its text without the CSV quoting.
pub fn unquote(raw: &str) -> String {
    fields(raw)
        .and_then(|f| f.into_iter().next())
        .map_or_else(|| raw.to_string(), |(_, v)| v.into_owned())
}

/// A cell's number: `None` if it is not one (an empty cell included).
pub fn number(cell: &str) -> Option<f64> {
    cell.trim().parse::<f64>().ok()
}

/// `body` cut into blocks of about `size` bytes, each ending at a line's
/// end.
fn blocks_of(body: &str, size: usize) -> Vec<&str> {
    let mut out = Vec::new();
    let mut rest = body;
    while !rest.is_empty() {
        let cut = match rest.as_bytes().get(size..) {
            None => rest.len(),
            Some(tail) => tail
                .iter()
                .position(|&b| b == b'\n')
                .map_or(rest.len(), |i| size + i + 1),
        };
        out.push(&rest[..cut]);
        rest = &rest[cut..];
    }
    out
}

/// The rows of one block of lines, or the first error and the index of
/// its line within the block.
fn parse_block(block: &str, empty: &Table) -> Result<Table, (usize, String)> {
    let width = empty.names.len();
    let mut t = empty.clone();
    for (j, line) in block.split_terminator('\n').enumerate() {
        let line = line.strip_suffix('\r').unwrap_or(line);
        let f = fields(line).ok_or((j, "a quoted field is not closed".to_string()))?;
        if f.len() != width {
            return Err((j, format!("{} fields, the header has {width}", f.len())));
        }
        t.push_row(f.iter().map(|(raw, value)| (*raw, value.as_ref())));
    }
    Ok(t)
}

/// Read a CSV table from `text` (named `name` in messages), the header's
/// columns classified by `classify`.
pub fn read(text: &str, name: &str, classify: &mut Classify<'_>) -> Result<Table, String> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let (header, body) = match text.find('\n') {
        Some(i) => (&text[..i], &text[i + 1..]),
        None => (text, ""),
    };
    let header = header.strip_suffix('\r').unwrap_or(header);
    if header.trim().is_empty() {
        return Err(format!(
            "{name}: no header line (the first line names the columns)"
        ));
    }
    let names: Vec<String> = fields(header)
        .ok_or_else(|| format!("{name}: line 1: a quoted field is not closed"))?
        .into_iter()
        .map(|(_, v)| v.trim().to_string())
        .collect();
    let uses = classify(&names)?;
    let empty = Table::new(names, uses);
    // Records are lines, so blocks of lines parse in parallel (on the
    // caller's pool); the first error in line order is the one reported.
    let blocks = blocks_of(body, BLOCK_BYTES);
    let parsed: Vec<Result<Table, (usize, String)>> =
        blocks.par_iter().map(|b| parse_block(b, &empty)).collect();
    let mut table = empty;
    for b in parsed {
        match b {
            Ok(t) => table.append(t),
            Err((j, what)) => return Err(format!("{name}: line {}: {what}", 2 + table.rows + j)),
        }
    }
    Ok(table)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quoted_fields_keep_their_text_and_give_their_value() {
        let f = fields(r#"1,"a,b","say ""hi""",,x"#).unwrap();
        let values: Vec<&str> = f.iter().map(|(_, v)| v.as_ref()).collect();
        assert_eq!(values, ["1", "a,b", r#"say "hi""#, "", "x"]);
        assert_eq!(f[1].0, r#""a,b""#);
        assert!(fields(r#"1,"open"#).is_none());
        // At least `size` bytes, then on to the end of that line (the
        // 2-byte é is never cut).
        let b = blocks_of("ab\ncd\né\n\nx", 1);
        assert_eq!(b, ["ab\n", "cd\n", "é\n", "\nx"]);
        assert_eq!(blocks_of("ab\ncd\né\n", 4), ["ab\ncd\n", "é\n"]);
        assert_eq!(blocks_of("ab\ncd\n", 100), ["ab\ncd\n"]);
    }
}
