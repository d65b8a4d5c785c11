//! The rows of one part file, column by column ([`Rows`]): built by the
//! compute step in the order of the [`Schema`](crate::store::schema::Schema)'s
//! fields and decoded from them by the one validating reader.
//!
//! Invariant: [`Rows::values`] and [`Rows::from_columns`] walk the same
//! schema's fields in its order, so what is written is what is read.

use crate::experiment::plan::Chunk;
use crate::experiment::task::scheme_of;
use crate::store::parquet_file::{Column, Kind, Values};
use crate::store::schema::{known_status, Field, RowLayout, RowsError, Schema};
use airgem_core::gem::ManifoldSplit;
use airgem_core::scheme::Scheme;
use airgem_core::status::Status;
use airgem_core::task::{Line, Task, TaskSpec};

/// The rows of one part file, column by column: one value for either
/// layout. Columns of the other layout, and those the task does not have,
/// are empty.
#[derive(Clone, Debug, PartialEq)]
pub struct Rows {
    /// The layout these rows are of.
    pub layout: RowLayout,
    /// The task whose rows these are.
    pub spec: &'static TaskSpec,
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
    pub q: Vec<Vec<f64>>,
    /// The goal, one column per goal component (None if the shot failed).
    pub goal: Vec<Vec<Option<f64>>>,
    /// The goal error (None if the shot failed): goal − target for m = 1,
    /// the distance from the target for m > 1.
    pub goal_error: Vec<Option<f64>>,
    /// Each goal component − its target (m > 1 only).
    pub goal_error_parts: Vec<Vec<Option<f64>>>,
    /// The scaled deviation's coordinates along the normal basis (m > 1
    /// only; dimensionless).
    pub normal_coords: Vec<Vec<f64>>,
    /// Signed normal component of the scaled deviation u = S⁻¹(q − q*)
    /// for m = 1 (δ_P of a trial), the normal part's norm for m > 1
    /// (dimensionless).
    pub normal: Vec<f64>,
    /// Tangent magnitude of the scaled deviation (dimensionless).
    pub tangent: Vec<f64>,
    /// Signed tangent coordinates, one column per tangent basis vector:
    /// `tangent_coords[i][r]` = b_{i+1} . u of row r (column `t{i+1}`,
    /// dimensionless; k − m columns for a k-component subset).
    pub tangent_coords: Vec<Vec<f64>>,
    /// Linear prediction of each goal component's error, J (q − q*).
    pub linear_errors: Vec<Vec<f64>>,
    /// Shots: strike time, s (None if the shot failed).
    pub strike_time: Vec<Option<f64>>,
    /// Shots: puck launch speed, m/s (None if the shot failed).
    pub puck_speed: Vec<Option<f64>>,
    /// Shots of a task with m > 1: 1 if the contact stuck, 0 if it slid.
    pub stick: Vec<Option<u32>>,
    /// Shots of a task with m > 1: rail bounces.
    pub bounces: Vec<Option<u32>>,
    /// Shots of a predictive or hybrid task: ∫ (M_O² + M_A²) dt up to the
    /// strike, N² m² s (None if the shot failed).
    pub effort: Vec<Option<f64>>,
    /// Shots of a predictive or hybrid task: the largest |M_O| or |M_A| up
    /// to the strike, N m (None if the shot failed).
    pub peak_moment: Vec<Option<f64>>,
    /// Shots of a manifest with a `disturbance`: 1 if the shot was
    /// disturbed, else 0 (`None`: the experiment has no disturbance, and
    /// the rows no such column).
    pub disturbed: Option<Vec<u32>>,
    /// Trials: |u_k|, the size of the correction applied after trial k in
    /// scaled coordinates (dimensionless; 0 after a failed trial).
    pub correction: Vec<f64>,
    /// `ok` or the failure class.
    pub status: Vec<Status>,
}

impl Default for Rows {
    fn default() -> Rows {
        Rows::of_layout(RowLayout::Shots, Line::SPEC, 0, 0)
    }
}

impl Rows {
    /// Empty shot rows of `spec`'s task with room for `n`, with
    /// `tangent_dims` tangent-coordinate columns (k − m for a k-component
    /// subset).
    pub fn with_capacity(spec: &'static TaskSpec, n: usize, tangent_dims: usize) -> Rows {
        Rows::of_layout(RowLayout::Shots, spec, n, tangent_dims)
    }

    /// Empty rows of `layout` with room for `n`.
    pub fn of_layout(
        layout: RowLayout,
        spec: &'static TaskSpec,
        n: usize,
        tangent_dims: usize,
    ) -> Rows {
        let (shots, trials) = match layout {
            RowLayout::Shots => (n, 0),
            RowLayout::Trials => (0, n),
        };
        let m = spec.m();
        let extra = if m > 1 { m } else { 0 };
        let plane_shots = if m > 1 { shots } else { 0 };
        let driven_shots = if scheme_of(spec) == Scheme::Impedance {
            0
        } else {
            shots
        };
        fn cols<T>(k: usize, cap: usize) -> Vec<Vec<T>> {
            (0..k).map(|_| Vec::with_capacity(cap)).collect()
        }
        Rows {
            layout,
            spec,
            noise: Vec::with_capacity(shots),
            shot: Vec::with_capacity(shots),
            sequence: Vec::with_capacity(trials),
            trial: Vec::with_capacity(trials),
            q: cols(spec.n(), n),
            goal: cols(m, n),
            goal_error: Vec::with_capacity(n),
            goal_error_parts: cols(extra, n),
            normal_coords: cols(extra, n),
            normal: Vec::with_capacity(n),
            tangent: Vec::with_capacity(n),
            tangent_coords: cols(tangent_dims, n),
            linear_errors: cols(m, n),
            strike_time: Vec::with_capacity(shots),
            puck_speed: Vec::with_capacity(shots),
            stick: Vec::with_capacity(plane_shots),
            bounces: Vec::with_capacity(plane_shots),
            effort: Vec::with_capacity(driven_shots),
            peak_moment: Vec::with_capacity(driven_shots),
            disturbed: None,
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
        Schema::new(self.layout, self.spec, self.tangent_coords.len())
            .with_disturbed(self.disturbed.is_some())
    }

    /// The line task's goal column, y_final (the last goal component of any
    /// task).
    pub fn y_final(&self) -> &[Option<f64>] {
        self.goal.last().map_or(&[], Vec::as_slice)
    }

    /// The first goal component's linear error (the line task's
    /// `linear_error`).
    pub fn linear_error(&self) -> &[f64] {
        self.linear_errors.first().map_or(&[], Vec::as_slice)
    }

    /// Append the split of one row's deviation: its normal coordinates (m >
    /// 1), `normal`, `tangent`, tangent coordinates and linear errors. The
    /// tangent-coordinate columns are created by the first push into rows
    /// without any.
    pub fn push_split(&mut self, s: &ManifoldSplit) {
        if self.spec.m() > 1 {
            for (col, v) in self.normal_coords.iter_mut().zip(&s.normal_coordinates) {
                col.push(*v);
            }
        }
        self.normal.push(s.normal);
        self.tangent.push(s.tangent);
        if self.tangent_coords.is_empty() {
            self.tangent_coords = vec![Vec::new(); s.tangent_coordinates.len()];
        }
        for (col, t) in self.tangent_coords.iter_mut().zip(&s.tangent_coordinates) {
            col.push(*t);
        }
        for (col, v) in self.linear_errors.iter_mut().zip(&s.linear_errors) {
            col.push(*v);
        }
    }

    /// Append one row's outcome: its goal and goal errors, or nulls for a
    /// failed shot (`None`); the strike columns of a shot row.
    pub fn push_outcome(&mut self, o: Option<&crate::experiment::task::Outcome>) {
        let m = self.spec.m();
        let shots = self.layout == RowLayout::Shots;
        match o {
            Some(o) => {
                for (j, col) in self.goal.iter_mut().enumerate() {
                    col.push(Some(o.goal[j]));
                }
                if m > 1 {
                    for (j, col) in self.goal_error_parts.iter_mut().enumerate() {
                        col.push(Some(o.goal_error[j]));
                    }
                    let d = o.goal_error[..m].iter().map(|e| e * e).sum::<f64>().sqrt();
                    self.goal_error.push(Some(d));
                } else {
                    self.goal_error.push(Some(o.goal_error[0]));
                }
                if shots {
                    self.strike_time.push(Some(o.strike_time));
                    self.puck_speed.push(Some(o.puck_speed));
                    if m > 1 {
                        self.stick.push(Some(u32::from(o.stick)));
                        self.bounces
                            .push(Some(u32::try_from(o.bounces).unwrap_or(u32::MAX)));
                    }
                    if let Some(e) = o.effort {
                        self.effort.push(Some(e.effort));
                        self.peak_moment.push(Some(e.peak_moment));
                    }
                }
            }
            None => {
                for col in self.goal.iter_mut() {
                    col.push(None);
                }
                for col in self.goal_error_parts.iter_mut() {
                    col.push(None);
                }
                self.goal_error.push(None);
                if shots {
                    self.strike_time.push(None);
                    self.puck_speed.push(None);
                    if m > 1 {
                        self.stick.push(None);
                        self.bounces.push(None);
                    }
                    if scheme_of(self.spec) != Scheme::Impedance {
                        self.effort.push(None);
                        self.peak_moment.push(None);
                    }
                }
            }
        }
    }

    /// The task vector of row `i` (SI).
    pub fn q_at(&self, i: usize) -> Vec<f64> {
        self.q.iter().map(|c| c[i]).collect()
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

    /// Move the rows of `other` (of the same layout, task and as many
    /// tangent columns) to the end of these.
    pub fn append(&mut self, mut other: Rows) {
        fn join<T>(a: &mut Vec<T>, b: &mut Vec<T>) {
            a.append(b);
        }
        fn join_cols<T>(a: &mut [Vec<T>], b: &mut [Vec<T>]) {
            for (x, y) in a.iter_mut().zip(b.iter_mut()) {
                x.append(y);
            }
        }
        join(&mut self.noise, &mut other.noise);
        join(&mut self.shot, &mut other.shot);
        join(&mut self.sequence, &mut other.sequence);
        join(&mut self.trial, &mut other.trial);
        join_cols(&mut self.q, &mut other.q);
        join_cols(&mut self.goal, &mut other.goal);
        join(&mut self.goal_error, &mut other.goal_error);
        join_cols(&mut self.goal_error_parts, &mut other.goal_error_parts);
        join_cols(&mut self.normal_coords, &mut other.normal_coords);
        join(&mut self.normal, &mut other.normal);
        join(&mut self.tangent, &mut other.tangent);
        if self.tangent_coords.is_empty() {
            self.tangent_coords = vec![Vec::new(); other.tangent_coords.len()];
        }
        join_cols(&mut self.tangent_coords, &mut other.tangent_coords);
        join_cols(&mut self.linear_errors, &mut other.linear_errors);
        join(&mut self.strike_time, &mut other.strike_time);
        join(&mut self.puck_speed, &mut other.puck_speed);
        join(&mut self.stick, &mut other.stick);
        join(&mut self.bounces, &mut other.bounces);
        join(&mut self.effort, &mut other.effort);
        join(&mut self.peak_moment, &mut other.peak_moment);
        match (&mut self.disturbed, &mut other.disturbed) {
            (Some(a), Some(b)) => a.append(b),
            (a @ None, b @ Some(_)) if self.status.is_empty() => *a = b.take(),
            _ => {}
        }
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
                    Field::Goal(j) => Values::OptionalF64(&self.goal[j]),
                    Field::GoalError => Values::OptionalF64(&self.goal_error),
                    Field::GoalErrorPart(j) => Values::OptionalF64(&self.goal_error_parts[j]),
                    Field::NormalCoord(j) => Values::F64(&self.normal_coords[j]),
                    Field::Normal => Values::F64(&self.normal),
                    Field::Tangent => Values::F64(&self.tangent),
                    Field::TangentCoord(i) => Values::F64(&self.tangent_coords[i]),
                    Field::LinearError(j) => Values::F64(&self.linear_errors[j]),
                    Field::StrikeTime => Values::OptionalF64(&self.strike_time),
                    Field::PuckSpeed => Values::OptionalF64(&self.puck_speed),
                    Field::Stick => Values::OptionalU32(&self.stick),
                    Field::Bounces => Values::OptionalU32(&self.bounces),
                    Field::Effort => Values::OptionalF64(&self.effort),
                    Field::PeakMoment => Values::OptionalF64(&self.peak_moment),
                    Field::Disturbed => Values::U32(self.disturbed.as_deref().unwrap_or(&[])),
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
        let mut rows = Rows::of_layout(schema.layout(), schema.spec(), 0, schema.tangent_dims());
        let mut columns = columns.into_iter();
        for f in schema.fields() {
            let name = schema.name(*f);
            let col = columns.next().ok_or(RowsError::TooFewColumns)?;
            let wrong = |expected: &'static str| RowsError::Kind {
                column: name.clone(),
                expected,
            };
            match (Schema::kind(*f), *f, col) {
                (Kind::U64, f, Column::U64(v)) => match f {
                    Field::Shot => rows.shot = v,
                    Field::Sequence => rows.sequence = v,
                    _ => rows.trial = v,
                },
                (Kind::U64, _, _) => return Err(wrong("u64")),
                (Kind::OptionalF64, f, Column::OptionalF64(v)) => match f {
                    Field::Goal(j) => rows.goal[j] = v,
                    Field::GoalError => rows.goal_error = v,
                    Field::GoalErrorPart(j) => rows.goal_error_parts[j] = v,
                    Field::StrikeTime => rows.strike_time = v,
                    Field::Effort => rows.effort = v,
                    Field::PeakMoment => rows.peak_moment = v,
                    _ => rows.puck_speed = v,
                },
                (Kind::OptionalF64, _, _) => return Err(wrong("a nullable float column")),
                (Kind::OptionalU32, f, Column::OptionalU32(v)) => match f {
                    Field::Stick => rows.stick = v,
                    _ => rows.bounces = v,
                },
                (Kind::OptionalU32, _, _) => return Err(wrong("a nullable u32 column")),
                (Kind::U32, _, Column::U32(v)) => {
                    if let Some(bad) = v.iter().find(|&&d| d > 1) {
                        return Err(RowsError::Disturbed(*bad));
                    }
                    rows.disturbed = Some(v)
                }
                (Kind::U32, _, _) => return Err(wrong("u32")),
                (Kind::Utf8, _, Column::Utf8(v)) => {
                    rows.status = v
                        .iter()
                        .map(|s| known_status(s.data()))
                        .collect::<Result<_, _>>()?
                }
                (Kind::Utf8, _, _) => return Err(wrong("utf8")),
                (_, f, Column::F64(v)) => match f {
                    Field::Noise => rows.noise = v,
                    Field::Component(i) => rows.q[i] = v,
                    Field::NormalCoord(j) => rows.normal_coords[j] = v,
                    Field::Normal => rows.normal = v,
                    Field::Tangent => rows.tangent = v,
                    Field::TangentCoord(i) => rows.tangent_coords[i] = v,
                    Field::LinearError(j) => rows.linear_errors[j] = v,
                    _ => rows.correction = v,
                },
                (_, _, _) => return Err(wrong("a float column")),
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
