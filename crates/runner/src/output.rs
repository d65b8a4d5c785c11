//! The Parquet shot files: schema, atomic writes, validation, reading.

use crate::shots::Rows;
use airgem_core::task::{Component, N_TASK};
use arrow::array::{Array, ArrayRef, Float64Array, StringArray, UInt64Array};
use arrow::datatypes::{DataType, Field, Schema};
use arrow::record_batch::RecordBatch;
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use parquet::arrow::ArrowWriter;
use parquet::basic::Compression;
use parquet::file::metadata::KeyValue;
use parquet::file::properties::WriterProperties;
use std::fs::{self, File};
use std::io;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Column names in file order.
pub fn column_names() -> Vec<&'static str> {
    let mut v = vec!["noise", "shot"];
    v.extend(Component::ALL.iter().map(|c| c.name()));
    v.extend([
        "y_final",
        "goal_error",
        "normal",
        "tangent",
        "linear_error",
        "strike_time",
        "puck_speed",
        "status",
    ]);
    v
}

/// The Arrow schema of a shot file.
pub fn schema() -> Arc<Schema> {
    let f = |n: &str, nullable: bool| Field::new(n, DataType::Float64, nullable);
    let mut fields = vec![
        f("noise", false),
        Field::new("shot", DataType::UInt64, false),
    ];
    fields.extend(Component::ALL.iter().map(|c| f(c.name(), false)));
    fields.extend([
        f("y_final", true),
        f("goal_error", true),
        f("normal", false),
        f("tangent", false),
        f("linear_error", false),
        f("strike_time", true),
        f("puck_speed", true),
        Field::new("status", DataType::Utf8, false),
    ]);
    Arc::new(Schema::new(fields))
}

fn batch(rows: &Rows) -> Result<RecordBatch, arrow::error::ArrowError> {
    let f = |v: &Vec<f64>| Arc::new(Float64Array::from(v.clone())) as ArrayRef;
    let o = |v: &Vec<Option<f64>>| Arc::new(Float64Array::from(v.clone())) as ArrayRef;
    let mut cols: Vec<ArrayRef> = vec![
        f(&rows.noise),
        Arc::new(UInt64Array::from(rows.shot.clone())),
    ];
    cols.extend(rows.q.iter().map(f));
    cols.extend([
        o(&rows.y_final),
        o(&rows.goal_error),
        f(&rows.normal),
        f(&rows.tangent),
        f(&rows.linear_error),
        o(&rows.strike_time),
        o(&rows.puck_speed),
        Arc::new(StringArray::from(
            rows.status.iter().map(String::as_str).collect::<Vec<_>>(),
        )),
    ]);
    RecordBatch::try_new(schema(), cols)
}

/// Path of chunk `k` of level `level` under `OUT/shots`.
pub fn part_path(shots_dir: &Path, level: usize, k: u64) -> PathBuf {
    shots_dir
        .join(format!("level={level}"))
        .join(format!("part-{k:05}.parquet"))
}

/// The temporary name a chunk is written under before its rename.
pub fn temp_path(final_path: &Path) -> PathBuf {
    let name = final_path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    final_path.with_file_name(format!(".{name}.tmp"))
}

/// Write `rows` to `path` atomically: a temporary file in the same folder,
/// fsynced, renamed into place, folder fsynced. On error nothing is left at
/// `path` and the temporary file is removed.
pub fn write_atomic(path: &Path, rows: &Rows, metadata: &[(String, String)]) -> io::Result<()> {
    let dir = path.parent().unwrap_or(Path::new("."));
    fs::create_dir_all(dir)?;
    let tmp = temp_path(path);
    let result = (|| -> io::Result<()> {
        let file = File::create(&tmp)?;
        let props = WriterProperties::builder()
            .set_compression(Compression::SNAPPY)
            .set_created_by(crate::experiment::ENGINE.to_string())
            .set_key_value_metadata(Some(
                metadata
                    .iter()
                    .map(|(k, v)| KeyValue::new(k.clone(), v.clone()))
                    .collect(),
            ))
            .build();
        let b = batch(rows).map_err(io::Error::other)?;
        let mut w =
            ArrowWriter::try_new(file, b.schema(), Some(props)).map_err(io::Error::other)?;
        w.write(&b).map_err(to_io)?;
        let file = w.into_inner().map_err(to_io)?;
        file.sync_all()?;
        drop(file);
        fs::rename(&tmp, path)?;
        File::open(dir)?.sync_all()
    })();
    if result.is_err() {
        let _ = fs::remove_file(&tmp);
    }
    result
}

/// Write a text file atomically (temporary file, fsync, rename); the
/// temporary file is removed on error.
pub fn write_text_atomic(path: &Path, text: &str) -> io::Result<()> {
    let tmp = temp_path(path);
    let result = (|| {
        fs::write(&tmp, text)?;
        File::open(&tmp)?.sync_all()?;
        fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = fs::remove_file(&tmp);
    }
    result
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

/// The rows of `path` if it is a complete shot file of this experiment
/// holding exactly shots `shots` in order: the manifest hash in the footer
/// metadata, the schema and the row count are checked, then every page is
/// decoded (a corrupt data page behind an intact footer fails) and the shot
/// indices and status strings are checked. `None` otherwise.
pub fn read_chunk(path: &Path, shots: std::ops::Range<u64>, hash: &str) -> Option<Rows> {
    let file = File::open(path).ok()?;
    let builder = ParquetRecordBatchReaderBuilder::try_new(file).ok()?;
    let meta = builder.metadata().file_metadata();
    let hash_ok = meta
        .key_value_metadata()
        .and_then(|kv| kv.iter().find(|k| k.key == "airgem.manifest_hash"))
        .and_then(|k| k.value.as_deref())
        == Some(hash);
    if !hash_ok
        || meta.num_rows() as u64 != shots.end - shots.start
        || builder.schema().fields() != schema().fields()
    {
        return None;
    }
    let rows = read_rows(path).ok()?;
    let statuses_ok = rows
        .status
        .iter()
        .all(|s| s == "ok" || airgem_core::error::ShotError::STATUSES.contains(&s.as_str()));
    (rows.shot.iter().copied().eq(shots) && statuses_ok).then_some(rows)
}

/// Is `path` a complete shot file of this experiment (see [`read_chunk`])?
pub fn is_complete(path: &Path, shots: std::ops::Range<u64>, hash: &str) -> bool {
    read_chunk(path, shots, hash).is_some()
}

/// An unreadable or foreign shot file.
#[derive(Debug, thiserror::Error)]
#[error("{path}: {message}")]
pub struct ReadError {
    /// The file.
    pub path: String,
    /// What is wrong.
    pub message: String,
}

/// Read one shot file back into rows.
pub fn read_rows(path: &Path) -> Result<Rows, ReadError> {
    let e = |m: String| ReadError {
        path: path.display().to_string(),
        message: m,
    };
    let file = File::open(path).map_err(|x| e(x.to_string()))?;
    let reader = ParquetRecordBatchReaderBuilder::try_new(file)
        .map_err(|x| e(x.to_string()))?
        .build()
        .map_err(|x| e(x.to_string()))?;
    let mut rows = Rows::default();
    for b in reader {
        let b = b.map_err(|x| e(x.to_string()))?;
        let col = |name: &str| {
            b.column_by_name(name)
                .ok_or_else(|| e(format!("missing column {name}")))
        };
        let f64s = |name: &str| -> Result<&Float64Array, ReadError> {
            col(name)?
                .as_any()
                .downcast_ref::<Float64Array>()
                .ok_or_else(|| e(format!("column {name} is not f64")))
        };
        let vals = |name: &str| f64s(name).map(|a| a.values().to_vec());
        let opts = |name: &str| {
            f64s(name).map(|a| {
                (0..a.len())
                    .map(|i| if a.is_null(i) { None } else { Some(a.value(i)) })
                    .collect::<Vec<_>>()
            })
        };
        let shot = col("shot")?
            .as_any()
            .downcast_ref::<UInt64Array>()
            .ok_or_else(|| e("column shot is not u64".into()))?;
        let status = col("status")?
            .as_any()
            .downcast_ref::<StringArray>()
            .ok_or_else(|| e("column status is not utf8".into()))?;
        let mut q: [Vec<f64>; N_TASK] = Default::default();
        for (c, v) in Component::ALL.iter().zip(q.iter_mut()) {
            *v = vals(c.name())?;
        }
        rows.extend(Rows {
            noise: vals("noise")?,
            shot: shot.values().to_vec(),
            q,
            y_final: opts("y_final")?,
            goal_error: opts("goal_error")?,
            normal: vals("normal")?,
            tangent: vals("tangent")?,
            linear_error: vals("linear_error")?,
            strike_time: opts("strike_time")?,
            puck_speed: opts("puck_speed")?,
            status: (0..status.len())
                .map(|i| status.value(i).to_string())
                .collect(),
        });
    }
    Ok(rows)
}
