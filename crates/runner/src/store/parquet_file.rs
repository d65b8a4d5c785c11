//! Flat Parquet files written and read column by column with the parquet
//! crate's low-level API (no Arrow in between): one message schema of
//! primitive columns, one row group, typed column writers and readers.
//!
//! The column types are the ones readers (pandas, polars, DuckDB) see:
//!
//! | [`Kind`] | physical type | logical type | repetition |
//! |---|---|---|---|
//! | `F64` | DOUBLE | none | REQUIRED |
//! | `OptionalF64` | DOUBLE | none | OPTIONAL (definition levels: 0 = null) |
//! | `U64` | INT64 | Integer(64, unsigned) | REQUIRED |
//! | `U32` | INT32 | Integer(32, unsigned) | REQUIRED |
//! | `OptionalU32` | INT32 | Integer(32, unsigned) | OPTIONAL (definition levels: 0 = null) |
//! | `Utf8` | BYTE_ARRAY | String | REQUIRED |
//!
//! Every file is written with the same [`WriterProperties`]: snappy pages,
//! no dictionary pages (measured floats never repeat), the engine as
//! `created_by`, and the caller's key-value metadata. The encoder has no
//! clock and no randomness, so the same columns give the same bytes.
//!
//! Reading is defensive: a file that does not decode, or whose schema is not
//! exactly the expected one, is a [`ReadError`], never a panic. The number of
//! rows read is bounded by the caller's expectation, not by what the file
//! claims. Every column chunk's byte range is checked against the file
//! before it is read (the parquet crate asserts, that is panics, on a
//! negative one), and as a last resort a panic inside the decoder is caught
//! and reported as [`ReadError::Undecodable`].

use airgem_core::status::Status;
use bytes::Bytes;
use parquet::basic::{Compression, LogicalType, Repetition, Type as PhysicalType};
use parquet::column::reader::ColumnReader;
use parquet::data_type::{ByteArray, ByteArrayType, DataType, DoubleType, Int32Type, Int64Type};
use parquet::errors::ParquetError;
use parquet::file::metadata::{KeyValue, ParquetMetaData};
use parquet::file::properties::WriterProperties;
use parquet::file::reader::{FileReader, SerializedFileReader};
use parquet::file::writer::SerializedFileWriter;
use parquet::schema::types::{Type, TypePtr};
use std::sync::Arc;

/// The type of a column (see the module docs for its Parquet types).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// A float, never null.
    F64,
    /// A float or null.
    OptionalF64,
    /// An unsigned 64-bit integer.
    U64,
    /// An unsigned 32-bit integer.
    U32,
    /// An unsigned 32-bit integer or null.
    OptionalU32,
    /// A UTF-8 string.
    Utf8,
}

/// The values of one column to write, borrowed from the caller.
#[derive(Clone, Copy, Debug)]
pub enum Values<'a> {
    /// [`Kind::F64`].
    F64(&'a [f64]),
    /// [`Kind::OptionalF64`] (`None` is written as null).
    OptionalF64(&'a [Option<f64>]),
    /// [`Kind::U64`].
    U64(&'a [u64]),
    /// [`Kind::U32`].
    U32(&'a [u32]),
    /// [`Kind::OptionalU32`] (`None` is written as null).
    OptionalU32(&'a [Option<u32>]),
    /// [`Kind::Utf8`].
    Utf8(&'a [&'a str]),
    /// [`Kind::Utf8`]: shot statuses, written as their strings.
    Status(&'a [Status]),
}

impl Values<'_> {
    /// The column's kind.
    fn kind(&self) -> Kind {
        match self {
            Values::F64(_) => Kind::F64,
            Values::OptionalF64(_) => Kind::OptionalF64,
            Values::OptionalU32(_) => Kind::OptionalU32,
            Values::U64(_) => Kind::U64,
            Values::U32(_) => Kind::U32,
            Values::Utf8(_) | Values::Status(_) => Kind::Utf8,
        }
    }

    /// Number of rows.
    fn len(&self) -> usize {
        match self {
            Values::F64(v) => v.len(),
            Values::OptionalF64(v) => v.len(),
            Values::OptionalU32(v) => v.len(),
            Values::U64(v) => v.len(),
            Values::U32(v) => v.len(),
            Values::Utf8(v) => v.len(),
            Values::Status(v) => v.len(),
        }
    }
}

/// The values of one column as read.
#[derive(Clone, Debug, PartialEq)]
pub enum Column {
    /// [`Kind::F64`].
    F64(Vec<f64>),
    /// [`Kind::OptionalF64`].
    OptionalF64(Vec<Option<f64>>),
    /// [`Kind::U64`].
    U64(Vec<u64>),
    /// [`Kind::U32`].
    U32(Vec<u32>),
    /// [`Kind::OptionalU32`].
    OptionalU32(Vec<Option<u32>>),
    /// [`Kind::Utf8`], as the raw bytes of each value (the caller decides
    /// which strings it accepts).
    Utf8(Vec<ByteArray>),
}

/// The primitive type of column `name` of `kind`.
fn field(name: &str, kind: Kind) -> Result<TypePtr, ParquetError> {
    let (physical, logical, repetition) = match kind {
        Kind::F64 => (PhysicalType::DOUBLE, None, Repetition::REQUIRED),
        Kind::OptionalF64 => (PhysicalType::DOUBLE, None, Repetition::OPTIONAL),
        Kind::U64 => (
            PhysicalType::INT64,
            Some(LogicalType::integer(64, false)),
            Repetition::REQUIRED,
        ),
        Kind::U32 => (
            PhysicalType::INT32,
            Some(LogicalType::integer(32, false)),
            Repetition::REQUIRED,
        ),
        Kind::OptionalU32 => (
            PhysicalType::INT32,
            Some(LogicalType::integer(32, false)),
            Repetition::OPTIONAL,
        ),
        Kind::Utf8 => (
            PhysicalType::BYTE_ARRAY,
            Some(LogicalType::String),
            Repetition::REQUIRED,
        ),
    };
    Ok(Arc::new(
        Type::primitive_type_builder(name, physical)
            .with_repetition(repetition)
            .with_logical_type(logical)
            .build()?,
    ))
}

/// The message schema of `columns` (name and kind, in file order).
fn message_type(columns: &[(&str, Kind)]) -> Result<Type, ParquetError> {
    let fields = columns
        .iter()
        .map(|(n, k)| field(n, *k))
        .collect::<Result<Vec<_>, _>>()?;
    Type::group_type_builder("schema")
        .with_fields(fields)
        .build()
}

/// The bytes of a Parquet file holding `columns` (name and values, in file
/// order, all of one length) as one row group, with `created_by` and the
/// key-value metadata `key_values`.
pub fn encode(
    columns: &[(&str, Values<'_>)],
    created_by: &str,
    key_values: Vec<(String, String)>,
) -> Result<Vec<u8>, ParquetError> {
    let rows = columns.first().map_or(0, |(_, v)| v.len());
    if let Some((name, v)) = columns.iter().find(|(_, v)| v.len() != rows) {
        return Err(ParquetError::General(format!(
            "column {name} has {} values, the first column {rows}",
            v.len()
        )));
    }
    let kinds: Vec<(&str, Kind)> = columns.iter().map(|(n, v)| (*n, v.kind())).collect();
    let schema = Arc::new(message_type(&kinds)?);
    let props = WriterProperties::builder()
        .set_compression(Compression::SNAPPY)
        // Measured floats never repeat: dictionary pages would only cost time.
        .set_dictionary_enabled(false)
        .set_created_by(created_by.to_string())
        .set_key_value_metadata(Some(
            key_values
                .into_iter()
                .map(|(k, v)| KeyValue::new(k, v))
                .collect(),
        ))
        .build();
    let mut buf = Vec::with_capacity(8 * rows * columns.len() + 4096);
    let mut w = SerializedFileWriter::new(&mut buf, schema, Arc::new(props))?;
    let mut rg = w.next_row_group()?;
    for (name, values) in columns {
        let mut col = rg
            .next_column()?
            .ok_or_else(|| ParquetError::General(format!("no column {name} in the schema")))?;
        match values {
            Values::F64(v) => {
                col.typed::<DoubleType>().write_batch(v, None, None)?;
            }
            Values::OptionalF64(v) => {
                let present: Vec<f64> = v.iter().flatten().copied().collect();
                let defs: Vec<i16> = v.iter().map(|x| i16::from(x.is_some())).collect();
                col.typed::<DoubleType>()
                    .write_batch(&present, Some(&defs), None)?;
            }
            Values::U64(v) => {
                // The bits of the u64; the logical type tells readers so.
                let bits: Vec<i64> = v.iter().map(|x| *x as i64).collect();
                col.typed::<Int64Type>().write_batch(&bits, None, None)?;
            }
            Values::U32(v) => {
                let bits: Vec<i32> = v.iter().map(|x| *x as i32).collect();
                col.typed::<Int32Type>().write_batch(&bits, None, None)?;
            }
            Values::OptionalU32(v) => {
                let bits: Vec<i32> = v.iter().flatten().map(|x| *x as i32).collect();
                let defs: Vec<i16> = v.iter().map(|x| i16::from(x.is_some())).collect();
                col.typed::<Int32Type>()
                    .write_batch(&bits, Some(&defs), None)?;
            }
            Values::Utf8(v) => {
                let bytes: Vec<ByteArray> = v.iter().map(|s| ByteArray::from(*s)).collect();
                col.typed::<ByteArrayType>()
                    .write_batch(&bytes, None, None)?;
            }
            Values::Status(v) => {
                let bytes: Vec<ByteArray> = v.iter().map(|s| ByteArray::from(s.as_str())).collect();
                col.typed::<ByteArrayType>()
                    .write_batch(&bytes, None, None)?;
            }
        }
        col.close()?;
    }
    rg.close()?;
    w.close()?;
    Ok(buf)
}

/// Why a file could not be read as the expected columns.
#[derive(Clone, Debug, PartialEq)]
pub enum ReadError {
    /// The bytes do not decode as Parquet (message of the decoder).
    Undecodable(String),
    /// The file decodes, but its columns or row count are not the
    /// expected ones.
    Unexpected(String),
}

/// Prefix of the [`ReadError::Undecodable`] message of a panic caught in
/// the decoder.
pub const DECODER_PANIC: &str = "the Parquet decoder failed";

/// Run `f`, turning a panic inside it into [`ReadError::Undecodable`].
fn guarded<T>(f: impl FnOnce() -> Result<T, ReadError>) -> Result<T, ReadError> {
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)).unwrap_or_else(|payload| {
        let what = payload
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| payload.downcast_ref::<String>().cloned())
            .unwrap_or_default();
        Err(ReadError::Undecodable(format!("{DECODER_PANIC}: {what}")))
    })
}

/// A Parquet file whose footer has been decoded.
pub struct ParquetFile {
    reader: SerializedFileReader<Bytes>,
    len: u64,
}

impl ParquetFile {
    /// Decode the footer of the file `bytes`.
    pub fn parse(bytes: Bytes) -> Result<ParquetFile, ReadError> {
        let len = bytes.len() as u64;
        guarded(|| {
            SerializedFileReader::new(bytes)
                .map(|reader| ParquetFile { reader, len })
                .map_err(|e| ReadError::Undecodable(e.to_string()))
        })
    }

    /// The footer's key-value metadata (key, value if any), in file order.
    pub fn key_values(&self) -> Vec<(&str, Option<&str>)> {
        self.reader
            .metadata()
            .file_metadata()
            .key_value_metadata()
            .map(|kv| {
                kv.iter()
                    .map(|k| (k.key.as_str(), k.value.as_deref()))
                    .collect()
            })
            .unwrap_or_default()
    }

    /// The number of rows the footer records.
    pub fn num_rows(&self) -> i64 {
        self.reader.metadata().file_metadata().num_rows()
    }

    /// Read every column, after checking that the schema is exactly
    /// `expected` (names, order, types, repetition) and that the file holds
    /// `rows` rows.
    pub fn read(&self, expected: &[(&str, Kind)], rows: usize) -> Result<Vec<Column>, ReadError> {
        guarded(|| self.read_unguarded(expected, rows))
    }

    fn read_unguarded(
        &self,
        expected: &[(&str, Kind)],
        rows: usize,
    ) -> Result<Vec<Column>, ReadError> {
        let bad = ReadError::Unexpected;
        let want = message_type(expected).map_err(|e| bad(e.to_string()))?;
        let got = self.reader.metadata().file_metadata().schema();
        if !got.is_group() {
            return Err(bad("the schema's root is not a group".into()));
        }
        let (got, want) = (got.get_fields(), want.get_fields());
        if got.len() != want.len() {
            return Err(bad(format!(
                "{} columns, expected {}",
                got.len(),
                want.len()
            )));
        }
        if let Some((g, w)) = got.iter().zip(want).find(|(g, w)| g != w) {
            return Err(bad(format!(
                "column {} where {} was expected",
                describe(g),
                describe(w)
            )));
        }
        if self.num_rows() != rows as i64 {
            return Err(bad(format!("{} rows, expected {rows}", self.num_rows())));
        }
        let mut columns: Vec<Column> = expected
            .iter()
            .map(|(_, k)| match k {
                Kind::F64 => Column::F64(Vec::with_capacity(rows)),
                Kind::OptionalF64 => Column::OptionalF64(Vec::with_capacity(rows)),
                Kind::U64 => Column::U64(Vec::with_capacity(rows)),
                Kind::U32 => Column::U32(Vec::with_capacity(rows)),
                Kind::OptionalU32 => Column::OptionalU32(Vec::with_capacity(rows)),
                Kind::Utf8 => Column::Utf8(Vec::with_capacity(rows)),
            })
            .collect();
        let undecodable = |e: ParquetError| ReadError::Undecodable(e.to_string());
        let mut left = rows;
        for g in 0..self.reader.num_row_groups() {
            self.check_byte_ranges(g)?;
            let rg = self.reader.get_row_group(g).map_err(undecodable)?;
            let group_rows = usize::try_from(rg.metadata().num_rows())
                .ok()
                .filter(|n| *n <= left)
                .ok_or_else(|| bad("row groups hold more rows than the file".into()))?;
            left -= group_rows;
            for (j, col) in columns.iter_mut().enumerate() {
                let chunk = rg.metadata().column(j);
                if chunk.num_values() != group_rows as i64 {
                    return Err(bad(format!(
                        "column {} of row group {g} holds {} values for {group_rows} rows",
                        expected[j].0,
                        chunk.num_values()
                    )));
                }
                let reader = rg.get_column_reader(j).map_err(undecodable)?;
                read_column(reader, col, group_rows).map_err(|e| match e {
                    ColumnError::Decode(e) => undecodable(e),
                    ColumnError::Short(n) => bad(format!(
                        "column {} of row group {g} holds {n} of its {group_rows} rows",
                        expected[j].0
                    )),
                })?;
            }
        }
        if left != 0 {
            return Err(bad(format!("row groups hold {} rows", rows - left)));
        }
        Ok(columns)
    }
}

impl ParquetFile {
    /// Every column chunk of row group `g` lies inside the file.
    fn check_byte_ranges(&self, g: usize) -> Result<(), ReadError> {
        match chunk_outside(self.reader.metadata(), g, self.len) {
            Some(j) => Err(ReadError::Undecodable(format!(
                "column chunk {j} of row group {g} lies outside the file"
            ))),
            None => Ok(()),
        }
    }
}

/// The first column chunk of row group `g` that does not lie inside a file
/// of `len` bytes, if any (the parquet decoder asserts, that is panics, on
/// such a chunk, so every reader checks this first).
pub(crate) fn chunk_outside(meta: &ParquetMetaData, g: usize, len: u64) -> Option<usize> {
    meta.row_group(g).columns().iter().position(|c| {
        let start = c.dictionary_page_offset().unwrap_or(c.data_page_offset());
        let inside = [start, c.data_page_offset(), c.compressed_size()]
            .iter()
            .all(|v| *v >= 0)
            && (start as u64)
                .checked_add(c.compressed_size() as u64)
                .is_some_and(|end| end <= len);
        !inside
    })
}

/// A column's name, physical and logical type and repetition, for messages.
fn describe(t: &Type) -> String {
    let info = t.get_basic_info();
    let physical = if t.is_primitive() {
        t.get_physical_type().to_string()
    } else {
        "group".to_string()
    };
    let logical = info
        .logical_type_ref()
        .map_or(String::new(), |l| format!(" {l:?}"));
    let repetition = if info.has_repetition() {
        info.repetition().to_string()
    } else {
        "no repetition".to_string()
    };
    format!(
        "'{}' ({physical}{logical}, {repetition})",
        t.name().escape_debug()
    )
}

enum ColumnError {
    Decode(ParquetError),
    /// Only this many rows could be read.
    Short(usize),
}

impl From<ParquetError> for ColumnError {
    fn from(e: ParquetError) -> ColumnError {
        ColumnError::Decode(e)
    }
}

/// Append exactly `rows` rows of the column chunk `reader` to `out`, whose
/// kind the schema check has matched to the chunk's physical type.
fn read_column(reader: ColumnReader, out: &mut Column, rows: usize) -> Result<(), ColumnError> {
    let mismatch = || ParquetError::General("column reader of another physical type".into());
    match out {
        Column::F64(v) => {
            let r = DoubleType::get_column_reader(reader).ok_or_else(mismatch)?;
            read_required(r, v, rows)
        }
        Column::U64(v) => {
            let r = Int64Type::get_column_reader(reader).ok_or_else(mismatch)?;
            let mut bits = Vec::with_capacity(rows);
            read_required(r, &mut bits, rows)?;
            v.extend(bits.into_iter().map(|x| x as u64));
            Ok(())
        }
        Column::U32(v) => {
            let r = Int32Type::get_column_reader(reader).ok_or_else(mismatch)?;
            let mut bits = Vec::with_capacity(rows);
            read_required(r, &mut bits, rows)?;
            v.extend(bits.into_iter().map(|x| x as u32));
            Ok(())
        }
        Column::Utf8(v) => {
            let r = ByteArrayType::get_column_reader(reader).ok_or_else(mismatch)?;
            read_required(r, v, rows)
        }
        Column::OptionalF64(v) => {
            let r = DoubleType::get_column_reader(reader).ok_or_else(mismatch)?;
            read_optional(r, v, rows)
        }
        Column::OptionalU32(v) => {
            let r = Int32Type::get_column_reader(reader).ok_or_else(mismatch)?;
            let mut bits = Vec::with_capacity(rows);
            read_optional(r, &mut bits, rows)?;
            v.extend(bits.into_iter().map(|x| x.map(|x| x as u32)));
            Ok(())
        }
    }
}

/// Append exactly `rows` values of an OPTIONAL column to `out` (`None`
/// for a null), checking its definition levels against its values.
fn read_optional<T: DataType>(
    mut r: parquet::column::reader::ColumnReaderImpl<T>,
    out: &mut Vec<Option<T::T>>,
    rows: usize,
) -> Result<(), ColumnError> {
    let (mut defs, mut present) = (Vec::with_capacity(rows), Vec::with_capacity(rows));
    let (records, values, levels) = r.read_records(rows, Some(&mut defs), None, &mut present)?;
    if records != rows || levels != rows || defs.len() != rows {
        return Err(ColumnError::Short(records.min(levels)));
    }
    if values != present.len() || defs.iter().filter(|d| **d == 1).count() != values {
        return Err(ColumnError::Decode(ParquetError::General(
            "definition levels disagree with the values".into(),
        )));
    }
    let mut present = present.into_iter();
    out.extend(defs.iter().map(|d| match d {
        1 => present.next(),
        _ => None,
    }));
    Ok(())
}

/// Append exactly `rows` values of a REQUIRED column to `out`.
fn read_required<T: DataType>(
    mut r: parquet::column::reader::ColumnReaderImpl<T>,
    out: &mut Vec<T::T>,
    rows: usize,
) -> Result<(), ColumnError> {
    let before = out.len();
    let (records, values, _) = r.read_records(rows, None, None, out)?;
    if records != rows || values != rows || out.len() - before != rows {
        return Err(ColumnError::Short(records.min(values)));
    }
    Ok(())
}

#[cfg(test)]
#[path = "parquet_file_tests.rs"]
mod tests;
