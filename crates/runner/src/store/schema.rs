//! The one schema of part files, built at run time from the task's
//! component names, and its two layouts: shot parts
//! (`shots/level=LL/part-K.parquet`) and trial parts of a sequence
//! experiment (`trials/controller=C/level=LL/part-K.parquet`, whole
//! sequences, trial by trial). The rows of either layout are one [`Rows`]
//! value; [`TrialRows`] names the trial layout in typed code.
//!
//! Invariant: the columns a part is written with ([`Rows::values`]) and
//! read back with ([`Rows::from_columns`]) are the [`Schema`]'s fields in
//! its order, so the writer and the one validating reader
//! ([`read`](crate::store::read)) cannot disagree. Shared columns come
//! first in both layouts' middle, in the same order: the task vector, the
//! outcome, the GEM split, the status.

use crate::experiment::plan::Chunk;
pub use crate::store::error::RowsError;
use crate::store::parquet_file::{Column, Kind, Values};
use airgem_core::gem::Split;
use airgem_core::status::Status;
use airgem_core::task::{Component, N_TASK};
use std::ops::{Deref, DerefMut};

/// Which rows a part holds.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum RowLayout {
    /// One row per shot of a noise level.
    #[default]
    Shots,
    /// One row per trial of whole closed-loop sequences.
    Trials,
}

/// One column of a part file.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Field {
    /// The level's noise multiplier (shots).
    Noise,
    /// The shot index within the level (shots).
    Shot,
    /// The sequence index within the controller and level (trials).
    Sequence,
    /// The trial index within the sequence (trials).
    Trial,
    /// Task component `i`, by the task's name for it.
    Component(usize),
    /// Where the puck stops.
    YFinal,
    /// y_final − target.
    GoalError,
    /// The signed normal component of the scaled deviation.
    Normal,
    /// Its tangent magnitude.
    Tangent,
    /// Tangent coordinate `i` (`t{i+1}`).
    TangentCoord(usize),
    /// The linear prediction of the goal error.
    LinearError,
    /// The strike time (shots).
    StrikeTime,
    /// The puck's launch speed (shots).
    PuckSpeed,
    /// The size of the correction after the trial (trials).
    Correction,
    /// `ok` or the failure class.
    Status,
}

/// The columns of a part file: a layout, the task's component names and
/// the number of tangent coordinates, as runtime values.
#[derive(Clone, Debug, PartialEq)]
pub struct Schema {
    layout: RowLayout,
    components: Vec<&'static str>,
    fields: Vec<Field>,
}

/// The names of the task vector's components, in task order.
fn task_names() -> Vec<&'static str> {
    Component::ALL.iter().map(|c| c.name()).collect()
}

impl Schema {
    /// The schema of `layout` with `tangent_dims` tangent coordinates (k − 1
    /// for a k-component subset): the layout's index columns, the task
    /// vector, the outcome and the GEM split, the layout's own outcome
    /// columns, the status.
    pub fn new(layout: RowLayout, tangent_dims: usize) -> Schema {
        let components = task_names();
        let mut fields = match layout {
            RowLayout::Shots => vec![Field::Noise, Field::Shot],
            RowLayout::Trials => vec![Field::Sequence, Field::Trial],
        };
        fields.extend((0..components.len()).map(Field::Component));
        fields.extend([
            Field::YFinal,
            Field::GoalError,
            Field::Normal,
            Field::Tangent,
        ]);
        fields.extend((0..tangent_dims).map(Field::TangentCoord));
        fields.push(Field::LinearError);
        match layout {
            RowLayout::Shots => fields.extend([Field::StrikeTime, Field::PuckSpeed]),
            RowLayout::Trials => fields.push(Field::Correction),
        }
        fields.push(Field::Status);
        Schema {
            layout,
            components,
            fields,
        }
    }

    /// The layout.
    pub fn layout(&self) -> RowLayout {
        self.layout
    }

    /// The fields in file order.
    pub fn fields(&self) -> &[Field] {
        &self.fields
    }

    /// The column name of `f`.
    pub fn name(&self, f: Field) -> String {
        match f {
            Field::Noise => "noise".into(),
            Field::Shot => "shot".into(),
            Field::Sequence => "sequence".into(),
            Field::Trial => "trial".into(),
            Field::Component(i) => self.components[i].into(),
            Field::YFinal => "y_final".into(),
            Field::GoalError => "goal_error".into(),
            Field::Normal => "normal".into(),
            Field::Tangent => "tangent".into(),
            Field::TangentCoord(i) => format!("t{}", i + 1),
            Field::LinearError => "linear_error".into(),
            Field::StrikeTime => "strike_time".into(),
            Field::PuckSpeed => "puck_speed".into(),
            Field::Correction => "correction".into(),
            Field::Status => "status".into(),
        }
    }

    /// The kind of `f`: indices are u64, the status a string, the outcomes
    /// of a shot nullable floats, every other column a float that is never
    /// null.
    pub fn kind(f: Field) -> Kind {
        match f {
            Field::Shot | Field::Sequence | Field::Trial => Kind::U64,
            Field::YFinal | Field::GoalError | Field::StrikeTime | Field::PuckSpeed => {
                Kind::OptionalF64
            }
            Field::Status => Kind::Utf8,
            _ => Kind::F64,
        }
    }

    /// Column names and kinds in file order.
    pub fn columns(&self) -> Vec<(String, Kind)> {
        self.fields
            .iter()
            .map(|f| (self.name(*f), Schema::kind(*f)))
            .collect()
    }

    /// Column names in file order.
    pub fn names(&self) -> Vec<String> {
        self.fields.iter().map(|f| self.name(*f)).collect()
    }
}

/// Column names of a shot part in file order, for `tangent_dims` tangent
/// coordinates.
pub fn column_names(tangent_dims: usize) -> Vec<String> {
    Schema::new(RowLayout::Shots, tangent_dims).names()
}

/// The rows of one part file, column by column: one value for either
/// layout. Columns of the other layout are empty.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Rows {
    /// The layout these rows are of.
    pub layout: RowLayout,
    /// Shots: the noise multiplier of the level (dimensionless).
    pub noise: Vec<f64>,
    /// Shots: the shot index within the level.
    pub shot: Vec<u64>,
    /// Trials: the sequence index within the controller and level.
    pub sequence: Vec<u64>,
    /// Trials: the trial index k within the sequence (0-based).
    pub trial: Vec<u64>,
    /// The (perturbed, or executed) task vector, one column per component
    /// (task order, SI).
    pub q: [Vec<f64>; N_TASK],
    /// Where the puck stops, m (None if the shot failed).
    pub y_final: Vec<Option<f64>>,
    /// y_final − target, m (None if the shot failed).
    pub goal_error: Vec<Option<f64>>,
    /// Signed normal component of the scaled deviation u = S⁻¹(q − q*)
    /// (dimensionless; δ_P of a trial).
    pub normal: Vec<f64>,
    /// Tangent magnitude of the scaled deviation (dimensionless).
    pub tangent: Vec<f64>,
    /// Signed tangent coordinates, one column per tangent basis vector:
    /// `tangent_coords[i][r]` = b_{i+1} . u of row r (column `t{i+1}`,
    /// dimensionless; k - 1 columns for a k-component subset).
    pub tangent_coords: Vec<Vec<f64>>,
    /// Linear prediction of the goal error, ∇f · (q − q*), m.
    pub linear_error: Vec<f64>,
    /// Shots: strike time, s (None if the shot failed).
    pub strike_time: Vec<Option<f64>>,
    /// Shots: puck launch speed, m/s (None if the shot failed).
    pub puck_speed: Vec<Option<f64>>,
    /// Trials: |u_k|, the size of the correction applied after trial k in
    /// scaled coordinates (dimensionless; 0 after a failed trial).
    pub correction: Vec<f64>,
    /// `ok` or the failure class.
    pub status: Vec<Status>,
}

impl Rows {
    /// Empty shot rows with room for `n`, with `tangent_dims`
    /// tangent-coordinate columns (k - 1 for a k-component subset).
    pub fn with_capacity(n: usize, tangent_dims: usize) -> Rows {
        Rows::of_layout(RowLayout::Shots, n, tangent_dims)
    }

    /// Empty rows of `layout` with room for `n`.
    pub fn of_layout(layout: RowLayout, n: usize, tangent_dims: usize) -> Rows {
        let (shots, trials) = match layout {
            RowLayout::Shots => (n, 0),
            RowLayout::Trials => (0, n),
        };
        Rows {
            layout,
            noise: Vec::with_capacity(shots),
            shot: Vec::with_capacity(shots),
            sequence: Vec::with_capacity(trials),
            trial: Vec::with_capacity(trials),
            q: std::array::from_fn(|_| Vec::with_capacity(n)),
            y_final: Vec::with_capacity(n),
            goal_error: Vec::with_capacity(n),
            normal: Vec::with_capacity(n),
            tangent: Vec::with_capacity(n),
            tangent_coords: (0..tangent_dims).map(|_| Vec::with_capacity(n)).collect(),
            linear_error: Vec::with_capacity(n),
            strike_time: Vec::with_capacity(shots),
            puck_speed: Vec::with_capacity(shots),
            correction: Vec::with_capacity(trials),
            status: Vec::with_capacity(n),
        }
    }

    /// Number of rows.
    pub fn len(&self) -> usize {
        self.status.len()
    }

    /// True if there are no rows.
    pub fn is_empty(&self) -> bool {
        self.status.is_empty()
    }

    /// The schema these rows are written with.
    pub fn schema(&self) -> Schema {
        Schema::new(self.layout, self.tangent_coords.len())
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

    /// The unit row `i` belongs to: its shot (shots), or its sequence
    /// (trials), within the partition.
    pub fn unit(&self, i: usize) -> u64 {
        match self.layout {
            RowLayout::Shots => self.shot[i],
            RowLayout::Trials => self.sequence[i],
        }
    }

    /// Is row `i` an `ok` shot?
    pub fn is_ok(&self, i: usize) -> bool {
        self.status[i].is_ok()
    }

    /// Move the rows of `other` (of the same layout and as many tangent
    /// columns) to the end of these.
    pub fn append(&mut self, mut other: Rows) {
        fn join<T>(a: &mut Vec<T>, b: &mut Vec<T>) {
            a.append(b);
        }
        join(&mut self.noise, &mut other.noise);
        join(&mut self.shot, &mut other.shot);
        join(&mut self.sequence, &mut other.sequence);
        join(&mut self.trial, &mut other.trial);
        for (a, b) in self.q.iter_mut().zip(other.q.iter_mut()) {
            join(a, b);
        }
        join(&mut self.y_final, &mut other.y_final);
        join(&mut self.goal_error, &mut other.goal_error);
        join(&mut self.normal, &mut other.normal);
        join(&mut self.tangent, &mut other.tangent);
        for (a, b) in self
            .tangent_coords
            .iter_mut()
            .zip(other.tangent_coords.iter_mut())
        {
            join(a, b);
        }
        join(&mut self.linear_error, &mut other.linear_error);
        join(&mut self.strike_time, &mut other.strike_time);
        join(&mut self.puck_speed, &mut other.puck_speed);
        join(&mut self.correction, &mut other.correction);
        join(&mut self.status, &mut other.status);
    }

    /// The rows as the columns of their [`Schema`], in file order.
    pub fn values(&self) -> Vec<(String, Values<'_>)> {
        let schema = self.schema();
        schema
            .fields()
            .iter()
            .map(|f| {
                let v = match *f {
                    Field::Noise => Values::F64(&self.noise),
                    Field::Shot => Values::U64(&self.shot),
                    Field::Sequence => Values::U64(&self.sequence),
                    Field::Trial => Values::U64(&self.trial),
                    Field::Component(i) => Values::F64(&self.q[i]),
                    Field::YFinal => Values::OptionalF64(&self.y_final),
                    Field::GoalError => Values::OptionalF64(&self.goal_error),
                    Field::Normal => Values::F64(&self.normal),
                    Field::Tangent => Values::F64(&self.tangent),
                    Field::TangentCoord(i) => Values::F64(&self.tangent_coords[i]),
                    Field::LinearError => Values::F64(&self.linear_error),
                    Field::StrikeTime => Values::OptionalF64(&self.strike_time),
                    Field::PuckSpeed => Values::OptionalF64(&self.puck_speed),
                    Field::Correction => Values::F64(&self.correction),
                    Field::Status => Values::Status(&self.status),
                };
                (schema.name(*f), v)
            })
            .collect()
    }

    /// Decode the columns of a part of `schema`, read in its order; a
    /// message naming the column when one is not of its kind or a status is
    /// not a known class.
    pub fn from_columns(schema: &Schema, columns: Vec<Column>) -> Result<Rows, RowsError> {
        let mut rows = Rows {
            layout: schema.layout(),
            tangent_coords: vec![Vec::new(); schema.tangent_dims()],
            ..Rows::default()
        };
        let mut columns = columns.into_iter();
        for f in schema.fields() {
            let name = schema.name(*f);
            let col = columns.next().ok_or(RowsError::TooFewColumns)?;
            let wrong = |expected: &'static str| RowsError::Kind {
                column: name.clone(),
                expected,
            };
            match (*f, col) {
                (Field::Shot, Column::U64(v)) => rows.shot = v,
                (Field::Sequence, Column::U64(v)) => rows.sequence = v,
                (Field::Trial, Column::U64(v)) => rows.trial = v,
                (Field::Shot | Field::Sequence | Field::Trial, _) => return Err(wrong("u64")),
                (Field::YFinal, Column::OptionalF64(v)) => rows.y_final = v,
                (Field::GoalError, Column::OptionalF64(v)) => rows.goal_error = v,
                (Field::StrikeTime, Column::OptionalF64(v)) => rows.strike_time = v,
                (Field::PuckSpeed, Column::OptionalF64(v)) => rows.puck_speed = v,
                (Field::YFinal | Field::GoalError | Field::StrikeTime | Field::PuckSpeed, _) => {
                    return Err(wrong("a nullable float column"))
                }
                (Field::Status, Column::Utf8(v)) => {
                    rows.status = v
                        .iter()
                        .map(|s| known_status(s.data()))
                        .collect::<Result<_, _>>()?
                }
                (Field::Status, _) => return Err(wrong("utf8")),
                (f, Column::F64(v)) => match f {
                    Field::Noise => rows.noise = v,
                    Field::Component(i) => rows.q[i] = v,
                    Field::Normal => rows.normal = v,
                    Field::Tangent => rows.tangent = v,
                    Field::TangentCoord(i) => rows.tangent_coords[i] = v,
                    Field::LinearError => rows.linear_error = v,
                    _ => rows.correction = v,
                },
                (_, _) => return Err(wrong("a float column")),
            }
        }
        Ok(rows)
    }

    /// Check the rows' own indices against chunk `c` (of units of
    /// `rows_per_unit` rows each), and a shot part's noise column against
    /// the level's multiplier `noise`.
    pub fn check(&self, c: &Chunk, rows_per_unit: u64, noise: f64) -> Result<(), RowsError> {
        match self.layout {
            RowLayout::Shots => {
                if !self.shot.iter().copied().eq(c.shots()) {
                    return Err(RowsError::ShotIndices {
                        start: c.start,
                        end: c.end,
                    });
                }
                if self.noise.iter().any(|n| n.to_bits() != noise.to_bits()) {
                    return Err(RowsError::Noise(noise));
                }
            }
            RowLayout::Trials => {
                let trials = rows_per_unit;
                let expected = c.shots().flat_map(|s| (0..trials).map(move |k| (s, k)));
                if !self
                    .sequence
                    .iter()
                    .copied()
                    .zip(self.trial.iter().copied())
                    .eq(expected)
                {
                    return Err(RowsError::TrialIndices {
                        start: c.start,
                        end: c.end,
                        trials,
                    });
                }
            }
        }
        Ok(())
    }
}

impl Schema {
    /// The number of tangent-coordinate columns.
    pub fn tangent_dims(&self) -> usize {
        self.fields
            .iter()
            .filter(|f| matches!(f, Field::TangentCoord(_)))
            .count()
    }
}

/// The status of a row as read: `ok` or a known failure class.
pub fn known_status(s: &[u8]) -> Result<Status, RowsError> {
    Status::parse(s).ok_or_else(|| {
        RowsError::UnknownStatus(String::from_utf8_lossy(s).escape_debug().to_string())
    })
}

/// The rows of a trial part (the [`RowLayout::Trials`] layout of
/// [`Rows`]), for code that reads or builds sequences.
#[derive(Clone, Debug, PartialEq)]
pub struct TrialRows(pub Rows);

impl TrialRows {
    /// Empty trial rows with room for `n`, with `tangent_dims` tangent
    /// columns.
    pub fn with_capacity(n: usize, tangent_dims: usize) -> TrialRows {
        TrialRows(Rows::of_layout(RowLayout::Trials, n, tangent_dims))
    }

    /// Move the rows of `other` to the end of these.
    pub fn append(&mut self, other: TrialRows) {
        self.0.append(other.0);
    }
}

impl Default for TrialRows {
    fn default() -> TrialRows {
        TrialRows::with_capacity(0, 0)
    }
}

impl Deref for TrialRows {
    type Target = Rows;
    fn deref(&self) -> &Rows {
        &self.0
    }
}

impl DerefMut for TrialRows {
    fn deref_mut(&mut self) -> &mut Rows {
        &mut self.0
    }
}

/// The rows of one layout, as the writer and the validating reader
/// ([`crate::store::read`]) take them: shot parts as [`Rows`], trial parts
/// as [`TrialRows`].
pub trait PartRows: Sized {
    /// The layout of these rows.
    const LAYOUT: RowLayout;
    /// The rows.
    fn rows(&self) -> &Rows;
    /// These rows, from decoded rows of [`PartRows::LAYOUT`].
    fn from_rows(rows: Rows) -> Self;
}

impl PartRows for Rows {
    const LAYOUT: RowLayout = RowLayout::Shots;
    fn rows(&self) -> &Rows {
        self
    }
    fn from_rows(rows: Rows) -> Rows {
        rows
    }
}

impl PartRows for TrialRows {
    const LAYOUT: RowLayout = RowLayout::Trials;
    fn rows(&self) -> &Rows {
        &self.0
    }
    fn from_rows(rows: Rows) -> TrialRows {
        TrialRows(rows)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn both_layouts_share_the_middle_columns_in_one_order() {
        let shots = Schema::new(RowLayout::Shots, 2).names();
        let trials = Schema::new(RowLayout::Trials, 2).names();
        let middle = [
            "kappa_o",
            "c_o",
            "kappa_a",
            "c_a",
            "theta_o0",
            "theta_a0",
            "y_p0",
            "y_final",
            "goal_error",
            "normal",
            "tangent",
            "t1",
            "t2",
            "linear_error",
        ];
        assert_eq!(&shots[..2], ["noise", "shot"]);
        assert_eq!(&trials[..2], ["sequence", "trial"]);
        assert_eq!(&shots[2..16], middle);
        assert_eq!(&trials[2..16], middle);
        assert_eq!(&shots[16..], ["strike_time", "puck_speed", "status"]);
        assert_eq!(&trials[16..], ["correction", "status"]);
        assert_eq!(Schema::new(RowLayout::Trials, 2).tangent_dims(), 2);
    }
}
