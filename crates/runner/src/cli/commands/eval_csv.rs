//! `airgem eval`'s CSV input: a header line, then one record per line
//! (RFC 4180 quoting within a line: `"a,b"`, `""` for a quote).
//!
//! Invariant: a structural error (no header, a record with another number
//! of fields than the header, an unclosed quote) is an error naming the
//! line; a cell that is no number is a row's `None`, never an error.

use crate::cli::commands::eval_table::{ColumnUse, Table};
use rayon::prelude::*;
use std::borrow::Cow;

/// Lines parsed together by one thread.
const LINES: usize = 4096;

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

/// A cell's number: `None` if it is not one (an empty cell included).
pub fn number(cell: &str) -> Option<f64> {
    cell.trim().parse::<f64>().ok()
}

/// Read a CSV table from `text` (named `name` in messages), the header's
/// columns classified by `classify`.
pub fn read(text: &str, name: &str, classify: &mut Classify<'_>) -> Result<Table, String> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut all: Vec<&str> = text
        .split('\n')
        .map(|l| l.strip_suffix('\r').unwrap_or(l))
        .collect();
    // The file's final newline ends the last record.
    if all.len() > 1 && all.last() == Some(&"") {
        all.pop();
    }
    let header = match all.first() {
        Some(h) if !h.trim().is_empty() => *h,
        _ => {
            return Err(format!(
                "{name}: no header line (the first line names the columns)"
            ))
        }
    };
    let names: Vec<String> = fields(header)
        .ok_or_else(|| format!("{name}: line 1: a quoted field is not closed"))?
        .into_iter()
        .map(|(_, v)| v.trim().to_string())
        .collect();
    let uses = classify(&names)?;
    let width = names.len();
    let empty = Table::new(names, uses);
    // Records are lines, so blocks of lines parse in parallel (on the
    // caller's pool); the first error in line order is the one reported.
    let blocks: Vec<Result<Table, String>> = all[1..]
        .par_chunks(LINES)
        .enumerate()
        .map(|(b, lines)| {
            let mut t = empty.clone();
            for (j, line) in lines.iter().enumerate() {
                let n = 2 + b * LINES + j;
                let f = fields(line)
                    .ok_or_else(|| format!("{name}: line {n}: a quoted field is not closed"))?;
                if f.len() != width {
                    return Err(format!(
                        "{name}: line {n}: {} fields, the header has {width}",
                        f.len()
                    ));
                }
                t.push_row(f.iter().map(|(raw, value)| (*raw, value.as_ref())));
            }
            Ok(t)
        })
        .collect();
    let mut table = empty;
    for b in blocks {
        table.append(b?);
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
    }
}
