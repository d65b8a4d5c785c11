//! The shot-file schema: the columns of a part file, the in-memory rows of
//! one chunk, and their conversion to and from Arrow record batches.

use airgem_core::error::ShotError;
use airgem_core::task::{Component, N_TASK};
use arrow_array::{Array, ArrayRef, Float64Array, RecordBatch, StringArray, UInt64Array};
use arrow_schema::{DataType, Field, Schema};
use std::sync::Arc;

/// The rows of one part file, column by column.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Rows {
    /// Noise multiplier of the level (dimensionless).
    pub noise: Vec<f64>,
    /// Shot index within the level.
    pub shot: Vec<u64>,
    /// Perturbed task vector, one column per component (task order, SI).
    pub q: [Vec<f64>; N_TASK],
    /// Where the puck stops, m (None if the shot failed).
    pub y_final: Vec<Option<f64>>,
    /// y_final − target, m (None if the shot failed).
    pub goal_error: Vec<Option<f64>>,
    /// Signed normal component of the scaled deviation (dimensionless).
    pub normal: Vec<f64>,
    /// Tangent magnitude of the scaled deviation (dimensionless).
    pub tangent: Vec<f64>,
    /// Linear prediction of the goal error, m.
    pub linear_error: Vec<f64>,
    /// Strike time, s (None if the shot failed).
    pub strike_time: Vec<Option<f64>>,
    /// Puck launch speed, m/s (None if the shot failed).
    pub puck_speed: Vec<Option<f64>>,
    /// `ok` or the failure class ([`ShotError::STATUSES`]).
    pub status: Vec<&'static str>,
}

impl Rows {
    /// Number of rows.
    pub fn len(&self) -> usize {
        self.shot.len()
    }

    /// True if there are no rows.
    pub fn is_empty(&self) -> bool {
        self.shot.is_empty()
    }

    /// Empty rows with room for `n`.
    pub fn with_capacity(n: usize) -> Rows {
        Rows {
            noise: Vec::with_capacity(n),
            shot: Vec::with_capacity(n),
            q: std::array::from_fn(|_| Vec::with_capacity(n)),
            y_final: Vec::with_capacity(n),
            goal_error: Vec::with_capacity(n),
            normal: Vec::with_capacity(n),
            tangent: Vec::with_capacity(n),
            linear_error: Vec::with_capacity(n),
            strike_time: Vec::with_capacity(n),
            puck_speed: Vec::with_capacity(n),
            status: Vec::with_capacity(n),
        }
    }

    /// The task vector of row `i` (SI).
    pub fn q_at(&self, i: usize) -> [f64; N_TASK] {
        std::array::from_fn(|c| self.q[c][i])
    }

    /// Is row `i` an `ok` shot?
    pub fn is_ok(&self, i: usize) -> bool {
        self.status[i] == "ok"
    }
}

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

/// The Arrow schema of a part file.
pub fn schema() -> Arc<Schema> {
    let nullable = ["y_final", "goal_error", "strike_time", "puck_speed"];
    let fields: Vec<Field> = column_names()
        .into_iter()
        .map(|n| match n {
            "shot" => Field::new(n, DataType::UInt64, false),
            "status" => Field::new(n, DataType::Utf8, false),
            _ => Field::new(n, DataType::Float64, nullable.contains(&n)),
        })
        .collect();
    Arc::new(Schema::new(fields))
}

/// The rows as one record batch of [`schema`].
pub fn to_batch(rows: &Rows) -> Result<RecordBatch, arrow_schema::ArrowError> {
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
        Arc::new(StringArray::from(rows.status.clone())),
    ]);
    RecordBatch::try_new(schema(), cols)
}

/// Append the rows of a record batch of [`schema`] to `rows`. Fails with a
/// message when a column is missing, has the wrong type, holds a null where
/// the schema forbids one, or a status that is not a known class.
pub fn append_batch(rows: &mut Rows, b: &RecordBatch) -> Result<(), String> {
    if b.schema().fields() != schema().fields() {
        return Err("the columns differ from the shot-file schema".into());
    }
    let col = |name: &str| {
        b.column_by_name(name)
            .ok_or_else(|| format!("missing column {name}"))
    };
    let f64s = |name: &str| -> Result<&Float64Array, String> {
        col(name)?
            .as_any()
            .downcast_ref::<Float64Array>()
            .ok_or_else(|| format!("column {name} is not f64"))
    };
    let vals = |name: &str| -> Result<Vec<f64>, String> {
        let a = f64s(name)?;
        if a.null_count() > 0 {
            return Err(format!("column {name} holds nulls"));
        }
        Ok(a.values().to_vec())
    };
    let opts = |name: &str| f64s(name).map(|a| a.iter().collect::<Vec<_>>());
    let shot = col("shot")?
        .as_any()
        .downcast_ref::<UInt64Array>()
        .ok_or("column shot is not u64")?;
    let status = col("status")?
        .as_any()
        .downcast_ref::<StringArray>()
        .ok_or("column status is not utf8")?;
    if shot.null_count() > 0 || status.null_count() > 0 {
        return Err("column shot or status holds nulls".into());
    }
    rows.noise.extend(vals("noise")?);
    rows.shot.extend(shot.values().iter().copied());
    for (c, v) in Component::ALL.iter().zip(rows.q.iter_mut()) {
        v.extend(vals(c.name())?);
    }
    rows.y_final.extend(opts("y_final")?);
    rows.goal_error.extend(opts("goal_error")?);
    rows.normal.extend(vals("normal")?);
    rows.tangent.extend(vals("tangent")?);
    rows.linear_error.extend(vals("linear_error")?);
    rows.strike_time.extend(opts("strike_time")?);
    rows.puck_speed.extend(opts("puck_speed")?);
    for i in 0..status.len() {
        let s = status.value(i);
        let known = std::iter::once("ok")
            .chain(ShotError::STATUSES)
            .find(|k| *k == s)
            .ok_or_else(|| format!("unknown status '{}'", s.escape_debug()))?;
        rows.status.push(known);
    }
    Ok(())
}
