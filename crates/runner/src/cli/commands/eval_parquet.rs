//! `airgem eval`'s Parquet input: the flat files pandas, polars and
//! pyarrow write (any number of row groups; float64, float32, int64, int32
//! and other integer columns, nullable or not; an index column such as
//! `__index_level_0__` passed through with `--keep`), read with the
//! parquet crate's record API (no Arrow, docs/dependencies.md).
//!
//! Invariant: a file that does not decode is an error naming the file,
//! never a panic (every column chunk's byte range is checked first, as
//! `store::parquet_file` does, and a panic inside the decoder is caught);
//! a null or non-numeric cell of a component is its row's `None`.

use crate::cli::commands::eval_csv::Classify;
use crate::cli::commands::eval_table::{Cells, Table};
use crate::store::parquet_file::chunk_outside;
use bytes::Bytes;
use parquet::file::reader::{FileReader, SerializedFileReader};
use parquet::record::Field;

/// The magic bytes at the start (and end) of every Parquet file.
pub const MAGIC: &[u8; 4] = b"PAR1";

/// A component's number: integers and floats (float32 widened exactly).
fn number(f: &Field) -> Option<f64> {
    Some(match f {
        Field::Double(x) => *x,
        Field::Float(x) => f64::from(*x),
        Field::Float16(x) => f64::from(*x),
        Field::Byte(x) => f64::from(*x),
        Field::Short(x) => f64::from(*x),
        Field::Int(x) => f64::from(*x),
        Field::Long(x) => *x as f64,
        Field::UByte(x) => f64::from(*x),
        Field::UShort(x) => f64::from(*x),
        Field::UInt(x) => f64::from(*x),
        Field::ULong(x) => *x as f64,
        _ => return None,
    })
}

/// A kept cell as CSV text: empty for null, floats exactly, strings as
/// they are (quoted if they need it).
fn text(f: &Field) -> String {
    let s = match f {
        Field::Null => String::new(),
        Field::Double(x) => airgem_core::numfmt::exact(*x),
        Field::Float(x) => format!("{x:?}"),
        Field::Str(s) => s.clone(),
        other => other.to_string(),
    };
    crate::cli::commands::eval::csv_field(&s)
}

/// Every column chunk of the file lies inside it (the decoder asserts,
/// that is panics, on a chunk that does not).
fn check_ranges(reader: &SerializedFileReader<Bytes>, len: u64) -> Result<(), String> {
    let meta = reader.metadata();
    for g in 0..meta.num_row_groups() {
        if let Some(j) = chunk_outside(meta, g, len) {
            return Err(format!(
                "column chunk {j} of row group {g} lies outside the file"
            ));
        }
    }
    Ok(())
}

fn read_unguarded(
    bytes: Vec<u8>,
    name: &str,
    classify: &mut Classify<'_>,
) -> Result<Table, String> {
    let len = bytes.len() as u64;
    let bad = |e: &dyn std::fmt::Display| format!("{name}: not a readable Parquet file: {e}");
    let reader = SerializedFileReader::new(Bytes::from(bytes)).map_err(|e| bad(&e))?;
    check_ranges(&reader, len).map_err(|e| bad(&e))?;
    let schema = reader.metadata().file_metadata().schema();
    let names: Vec<String> = schema
        .get_fields()
        .iter()
        .map(|f| f.name().to_string())
        .collect();
    let uses = classify(&names)?;
    let mut table = Table::new(names, uses);
    let rows = reader.get_row_iter(None).map_err(|e| bad(&e))?;
    for (k, row) in rows.enumerate() {
        let row = row.map_err(|e| bad(&format!("row {k}: {e}")))?;
        let fields: Vec<&Field> = row.get_column_iter().map(|(_, f)| f).collect();
        if fields.len() != table.cells.len() {
            return Err(bad(&format!("row {k} has {} columns", fields.len())));
        }
        for (cells, f) in table.cells.iter_mut().zip(fields) {
            match cells {
                Cells::Numbers(v) => v.push(number(f)),
                Cells::Text(v) => v.push(text(f)),
            }
        }
        table.rows += 1;
    }
    Ok(table)
}

/// Read a Parquet table from `bytes` (named `name` in messages), the
/// schema's top-level columns classified by `classify`.
pub fn read(bytes: Vec<u8>, name: &str, classify: &mut Classify<'_>) -> Result<Table, String> {
    // The decoder's panic is this command's error, not a second message.
    let hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(|_| {}));
    let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        read_unguarded(bytes, name, classify)
    }));
    std::panic::set_hook(hook);
    result.unwrap_or_else(|payload| {
        let what = payload
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| payload.downcast_ref::<String>().cloned())
            .unwrap_or_default();
        Err(format!(
            "{name}: not a readable Parquet file: the decoder failed: {what}"
        ))
    })
}
