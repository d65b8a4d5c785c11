//! The shot-file schema: the columns of a part file, the in-memory rows of
//! one chunk, and their conversion to and from Parquet columns
//! ([`parquet_file`](crate::store::parquet_file)); and [`PartRows`], what
//! every kind of part file (shots, or [trials](crate::store::trial_schema))
//! provides to the one writer and the one validating reader.

use crate::experiment::plan::Chunk;
use crate::store::parquet_file::{Column, Kind, Values};
use airgem_core::error::ShotError;
use airgem_core::gem::Split;
use airgem_core::task::{Component, N_TASK};

/// Names of the signed tangent-coordinate columns `t1`..`t6`: a subset of
/// k components has the first k - 1 of them.
pub const TANGENT_COLUMNS: [&str; N_TASK - 1] = ["t1", "t2", "t3", "t4", "t5", "t6"];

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
    /// Signed tangent coordinates, one column per tangent basis vector:
    /// `tangent_coords[i][r]` = b_{i+1} . u of row r (column `t{i+1}`,
    /// dimensionless; k - 1 columns for a k-component subset).
    pub tangent_coords: Vec<Vec<f64>>,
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

    /// Empty rows with room for `n`, with `tangent_dims` tangent-coordinate
    /// columns (k - 1 for a k-component subset).
    pub fn with_capacity(n: usize, tangent_dims: usize) -> Rows {
        Rows {
            noise: Vec::with_capacity(n),
            shot: Vec::with_capacity(n),
            q: std::array::from_fn(|_| Vec::with_capacity(n)),
            y_final: Vec::with_capacity(n),
            goal_error: Vec::with_capacity(n),
            normal: Vec::with_capacity(n),
            tangent: Vec::with_capacity(n),
            tangent_coords: (0..tangent_dims).map(|_| Vec::with_capacity(n)).collect(),
            linear_error: Vec::with_capacity(n),
            strike_time: Vec::with_capacity(n),
            puck_speed: Vec::with_capacity(n),
            status: Vec::with_capacity(n),
        }
    }

    /// Append the split of one row's deviation: its `normal`, `tangent`,
    /// tangent coordinates and `linear_error`. The tangent-coordinate
    /// columns are created by the first push into rows without any.
    pub fn push_split(&mut self, s: &Split) {
        self.normal.push(s.normal);
        self.tangent.push(s.tangent);
        if self.tangent_coords.is_empty() {
            self.tangent_coords = vec![Vec::new(); s.tangent_coordinates.len()];
        }
        for (col, t) in self.tangent_coords.iter_mut().zip(&s.tangent_coordinates) {
            col.push(*t);
        }
        self.linear_error.push(s.linear_error);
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

/// What a kind of part file provides to the writer and the validating
/// reader ([`crate::store::read`]): its columns, its values, its decoding,
/// and the check of its rows' own indices against their chunk.
pub trait PartRows: Sized {
    /// The columns in file order (name and kind) with `tangent_dims`
    /// tangent-coordinate columns.
    fn columns(tangent_dims: usize) -> Vec<(&'static str, Kind)>;
    /// The rows as those columns, in file order.
    fn values(&self) -> Vec<(&'static str, Values<'_>)>;
    /// Decode the columns read as [`PartRows::columns`]; a message when a
    /// column is not of its kind or a value is not allowed.
    fn from_columns(columns: Vec<Column>, tangent_dims: usize) -> Result<Self, String>;
    /// Check the rows' indices against chunk `c` (and a shot file's noise
    /// column against the level's multiplier `noise`).
    fn check(&self, c: &Chunk, rows_per_unit: u64, noise: f64) -> Result<(), String>;
}

impl PartRows for Rows {
    fn columns(tangent_dims: usize) -> Vec<(&'static str, Kind)> {
        columns(tangent_dims)
    }

    fn values(&self) -> Vec<(&'static str, Values<'_>)> {
        values(self)
    }

    fn from_columns(cols: Vec<Column>, tangent_dims: usize) -> Result<Rows, String> {
        from_columns(cols, tangent_dims)
    }

    fn check(&self, c: &Chunk, _rows_per_unit: u64, noise: f64) -> Result<(), String> {
        if !self.shot.iter().copied().eq(c.shots()) {
            return Err(format!("shot indices are not {}..{}", c.start, c.end));
        }
        if self.noise.iter().any(|n| n.to_bits() != noise.to_bits()) {
            return Err(format!(
                "noise column is not the level's multiplier {noise}"
            ));
        }
        Ok(())
    }
}

/// The status of a row as read: `ok` or a known failure class.
pub fn known_status(s: &[u8]) -> Result<&'static str, String> {
    std::iter::once("ok")
        .chain(ShotError::STATUSES)
        .find(|k| k.as_bytes() == s)
        .ok_or_else(|| {
            format!(
                "unknown status '{}'",
                String::from_utf8_lossy(s).escape_debug()
            )
        })
}

/// Column names in file order, for `tangent_dims` tangent coordinates.
pub fn column_names(tangent_dims: usize) -> Vec<&'static str> {
    columns(tangent_dims).into_iter().map(|(n, _)| n).collect()
}

/// The columns of a part file in file order: name and kind (`shot` is a
/// u64, `status` a string, the outcomes of a shot nullable floats, every
/// other column a float that is never null), with the tangent coordinates
/// `t1..t{tangent_dims}` after `tangent`.
pub fn columns(tangent_dims: usize) -> Vec<(&'static str, Kind)> {
    let mut v = vec![("noise", Kind::F64), ("shot", Kind::U64)];
    v.extend(Component::ALL.iter().map(|c| (c.name(), Kind::F64)));
    v.extend([
        ("y_final", Kind::OptionalF64),
        ("goal_error", Kind::OptionalF64),
        ("normal", Kind::F64),
        ("tangent", Kind::F64),
    ]);
    v.extend(
        TANGENT_COLUMNS[..tangent_dims]
            .iter()
            .map(|n| (*n, Kind::F64)),
    );
    v.extend([
        ("linear_error", Kind::F64),
        ("strike_time", Kind::OptionalF64),
        ("puck_speed", Kind::OptionalF64),
        ("status", Kind::Utf8),
    ]);
    v
}

/// The rows as the columns of [`columns`]`(rows.tangent_coords.len())`, in
/// file order.
pub fn values(rows: &Rows) -> Vec<(&'static str, Values<'_>)> {
    let mut v = vec![
        ("noise", Values::F64(&rows.noise)),
        ("shot", Values::U64(&rows.shot)),
    ];
    v.extend(
        Component::ALL
            .iter()
            .zip(&rows.q)
            .map(|(c, q)| (c.name(), Values::F64(q))),
    );
    v.extend([
        ("y_final", Values::OptionalF64(&rows.y_final)),
        ("goal_error", Values::OptionalF64(&rows.goal_error)),
        ("normal", Values::F64(&rows.normal)),
        ("tangent", Values::F64(&rows.tangent)),
    ]);
    v.extend(
        TANGENT_COLUMNS
            .iter()
            .zip(&rows.tangent_coords)
            .map(|(n, t)| (*n, Values::F64(t))),
    );
    v.extend([
        ("linear_error", Values::F64(&rows.linear_error)),
        ("strike_time", Values::OptionalF64(&rows.strike_time)),
        ("puck_speed", Values::OptionalF64(&rows.puck_speed)),
        ("status", Values::Utf8(&rows.status)),
    ]);
    v
}

/// The columns of a part file in file order, taken one at a time as the
/// kind the schema expects; each error names the column.
pub struct ColumnCursor {
    columns: std::iter::Zip<std::vec::IntoIter<&'static str>, std::vec::IntoIter<Column>>,
}

impl ColumnCursor {
    /// The `columns` read from a part of rows `R` with `tangent_dims`
    /// tangent coordinates, named as [`PartRows::columns`] names them.
    pub fn of<R: PartRows>(tangent_dims: usize, columns: Vec<Column>) -> ColumnCursor {
        let names: Vec<&'static str> = R::columns(tangent_dims)
            .into_iter()
            .map(|(n, _)| n)
            .collect();
        ColumnCursor {
            columns: names.into_iter().zip(columns),
        }
    }

    fn next(&mut self) -> Result<(&'static str, Column), String> {
        self.columns
            .next()
            .ok_or_else(|| "too few columns".to_string())
    }

    /// The next column, a float column.
    pub fn f64s(&mut self) -> Result<Vec<f64>, String> {
        match self.next()? {
            (_, Column::F64(v)) => Ok(v),
            (name, _) => Err(format!("column {name} is not a float column")),
        }
    }

    /// The next column, a nullable float column.
    pub fn optional_f64s(&mut self) -> Result<Vec<Option<f64>>, String> {
        match self.next()? {
            (_, Column::OptionalF64(v)) => Ok(v),
            (name, _) => Err(format!("column {name} is not a nullable float column")),
        }
    }

    /// The next column, a u64 column.
    pub fn u64s(&mut self) -> Result<Vec<u64>, String> {
        match self.next()? {
            (_, Column::U64(v)) => Ok(v),
            (name, _) => Err(format!("column {name} is not u64")),
        }
    }

    /// The next seven columns, the task vector's in task order.
    pub fn task(&mut self) -> Result<[Vec<f64>; N_TASK], String> {
        let mut q: [Vec<f64>; N_TASK] = Default::default();
        for col in &mut q {
            *col = self.f64s()?;
        }
        Ok(q)
    }

    /// The next `n` float columns (the tangent coordinates).
    pub fn f64_columns(&mut self, n: usize) -> Result<Vec<Vec<f64>>, String> {
        (0..n).map(|_| self.f64s()).collect()
    }

    /// The next column, the status: each value `ok` or a known class.
    pub fn statuses(&mut self) -> Result<Vec<&'static str>, String> {
        match self.next()? {
            (_, Column::Utf8(v)) => v.iter().map(|s| known_status(s.data())).collect(),
            (name, _) => Err(format!("column {name} is not utf8")),
        }
    }
}

/// The rows of the columns of a part file, read as
/// [`columns`]`(tangent_dims)` in file order. Fails with a message when a
/// column is not of its kind or a status is not a known class.
pub fn from_columns(columns: Vec<Column>, tangent_dims: usize) -> Result<Rows, String> {
    let mut c = ColumnCursor::of::<Rows>(tangent_dims, columns);
    let noise = c.f64s()?;
    let shot = c.u64s()?;
    let q = c.task()?;
    let y_final = c.optional_f64s()?;
    let goal_error = c.optional_f64s()?;
    let normal = c.f64s()?;
    let tangent = c.f64s()?;
    let tangent_coords = c.f64_columns(tangent_dims)?;
    let linear_error = c.f64s()?;
    let strike_time = c.optional_f64s()?;
    let puck_speed = c.optional_f64s()?;
    let status = c.statuses()?;
    Ok(Rows {
        noise,
        shot,
        q,
        y_final,
        goal_error,
        normal,
        tangent,
        tangent_coords,
        linear_error,
        strike_time,
        puck_speed,
        status,
    })
}
