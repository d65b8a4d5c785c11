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

use crate::experiment::task::scheme_of;
pub use crate::store::error::RowsError;
use crate::store::parquet_file::Kind;
pub use crate::store::rows::Rows;
use airgem_core::scheme::Scheme;
use airgem_core::status::Status;
use airgem_core::task::{Line, Task, TaskSpec};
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
    /// Goal component `j` (`y_final`; `x_final`, `y_final`).
    Goal(usize),
    /// The goal error: goal − target for m = 1, the distance from the
    /// target for m > 1 (`goal_error`).
    GoalError,
    /// Goal component `j` − its target (`goal_error_x`, …; m > 1 only).
    GoalErrorPart(usize),
    /// The scaled deviation's coordinate along normal basis vector `j`
    /// (`n1`, …; m > 1 only).
    NormalCoord(usize),
    /// The signed normal component (m = 1), or the normal part's norm.
    Normal,
    /// Its tangent magnitude.
    Tangent,
    /// Tangent coordinate `i` (`t{i+1}`).
    TangentCoord(usize),
    /// The linear prediction of goal component `j`'s error
    /// (`linear_error`; `linear_error_x`, …).
    LinearError(usize),
    /// The strike time (shots).
    StrikeTime,
    /// The puck's launch speed (shots).
    PuckSpeed,
    /// Did the contact stick, 1, or slide, 0 (shots, m > 1: the plane task).
    Stick,
    /// Rail bounces (shots, m > 1: the plane task).
    Bounces,
    /// The joint moments' effort up to the strike (shots of the predictive
    /// and hybrid schemes).
    Effort,
    /// The largest joint moment up to the strike (shots of the predictive
    /// and hybrid schemes).
    PeakMoment,
    /// 1 if the shot was disturbed (a manifest with `disturbance`), else 0.
    Disturbed,
    /// The size of the correction after the trial (trials).
    Correction,
    /// `ok` or the failure class.
    Status,
}

/// The columns of a part file: a layout, the task's names and the number
/// of tangent coordinates, as runtime values.
#[derive(Clone, Debug, PartialEq)]
pub struct Schema {
    layout: RowLayout,
    spec: &'static TaskSpec,
    fields: Vec<Field>,
}

/// The suffix of goal component `j`'s columns (`x` of `x_final`), for a
/// goal of m > 1 components.
fn goal_suffix(spec: &TaskSpec, j: usize) -> &'static str {
    let name = spec.goals[j].name;
    name.split('_').next().unwrap_or(name)
}

impl Schema {
    /// The schema of `layout` for `spec`'s task with `tangent_dims` tangent
    /// coordinates (k − m for a k-component subset): the layout's index
    /// columns, the task vector, the goal and its errors, the GEM split,
    /// the linear errors, the layout's own outcome columns, the status. For
    /// m = 1 (the line task) the goal error is signed and there are no
    /// per-component error or normal-coordinate columns.
    pub fn new(layout: RowLayout, spec: &'static TaskSpec, tangent_dims: usize) -> Schema {
        let (n, m) = (spec.n(), spec.m());
        let mut fields = match layout {
            RowLayout::Shots => vec![Field::Noise, Field::Shot],
            RowLayout::Trials => vec![Field::Sequence, Field::Trial],
        };
        fields.extend((0..n).map(Field::Component));
        fields.extend((0..m).map(Field::Goal));
        if m > 1 {
            fields.extend((0..m).map(Field::GoalErrorPart));
        }
        fields.push(Field::GoalError);
        if m > 1 {
            fields.extend((0..m).map(Field::NormalCoord));
        }
        fields.extend([Field::Normal, Field::Tangent]);
        fields.extend((0..tangent_dims).map(Field::TangentCoord));
        fields.extend((0..m).map(Field::LinearError));
        match layout {
            RowLayout::Shots => {
                fields.extend([Field::StrikeTime, Field::PuckSpeed]);
                if m > 1 {
                    fields.extend([Field::Stick, Field::Bounces]);
                }
                if scheme_of(spec) != Scheme::Impedance {
                    fields.extend([Field::Effort, Field::PeakMoment]);
                }
            }
            RowLayout::Trials => fields.push(Field::Correction),
        }
        fields.push(Field::Status);
        Schema {
            layout,
            spec,
            fields,
        }
    }

    /// This schema with the `disturbed` column (before `status`) when
    /// `disturbed` is true: the shots of a manifest with a `disturbance`.
    pub fn with_disturbed(mut self, disturbed: bool) -> Schema {
        if disturbed && !self.has_disturbed() {
            let at = self.fields.len() - 1;
            self.fields.insert(at, Field::Disturbed);
        }
        self
    }

    /// Does the schema have the `disturbed` column?
    pub fn has_disturbed(&self) -> bool {
        self.fields.contains(&Field::Disturbed)
    }

    /// The layout.
    pub fn layout(&self) -> RowLayout {
        self.layout
    }

    /// The task.
    pub fn spec(&self) -> &'static TaskSpec {
        self.spec
    }

    /// The fields in file order.
    pub fn fields(&self) -> &[Field] {
        &self.fields
    }

    /// The column name of `f`.
    pub fn name(&self, f: Field) -> String {
        let m = self.spec.m();
        match f {
            Field::Noise => "noise".into(),
            Field::Shot => "shot".into(),
            Field::Sequence => "sequence".into(),
            Field::Trial => "trial".into(),
            Field::Component(i) => self.spec.components[i].name.into(),
            Field::Goal(j) => self.spec.goals[j].name.into(),
            Field::GoalError => "goal_error".into(),
            Field::GoalErrorPart(j) => format!("goal_error_{}", goal_suffix(self.spec, j)),
            Field::NormalCoord(j) => format!("n{}", j + 1),
            Field::Normal => "normal".into(),
            Field::Tangent => "tangent".into(),
            Field::TangentCoord(i) => format!("t{}", i + 1),
            Field::LinearError(_) if m == 1 => "linear_error".into(),
            Field::LinearError(j) => format!("linear_error_{}", goal_suffix(self.spec, j)),
            Field::StrikeTime => "strike_time".into(),
            Field::PuckSpeed => "puck_speed".into(),
            Field::Stick => "stick".into(),
            Field::Bounces => "bounces".into(),
            Field::Effort => "effort".into(),
            Field::PeakMoment => "peak_moment".into(),
            Field::Disturbed => "disturbed".into(),
            Field::Correction => "correction".into(),
            Field::Status => "status".into(),
        }
    }

    /// The kind of `f`: indices are u64, the status a string, the outcomes
    /// of a shot nullable (floats, and the plane's counts as nullable u32),
    /// every other column a float that is never null.
    pub fn kind(f: Field) -> Kind {
        match f {
            Field::Shot | Field::Sequence | Field::Trial => Kind::U64,
            Field::Goal(_)
            | Field::GoalError
            | Field::GoalErrorPart(_)
            | Field::StrikeTime
            | Field::PuckSpeed
            | Field::Effort
            | Field::PeakMoment => Kind::OptionalF64,
            Field::Stick | Field::Bounces => Kind::OptionalU32,
            Field::Disturbed => Kind::U32,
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

/// Column names of a shot part of `spec`'s task in file order, for
/// `tangent_dims` tangent coordinates.
pub fn column_names(spec: &'static TaskSpec, tangent_dims: usize) -> Vec<String> {
    Schema::new(RowLayout::Shots, spec, tangent_dims).names()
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
    /// Empty trial rows of `spec`'s task with room for `n`, with
    /// `tangent_dims` tangent columns.
    pub fn with_capacity(spec: &'static TaskSpec, n: usize, tangent_dims: usize) -> TrialRows {
        TrialRows(Rows::of_layout(RowLayout::Trials, spec, n, tangent_dims))
    }

    /// Move the rows of `other` to the end of these.
    pub fn append(&mut self, other: TrialRows) {
        self.0.append(other.0);
    }
}

impl Default for TrialRows {
    fn default() -> TrialRows {
        TrialRows::with_capacity(Line::SPEC, 0, 0)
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
        let shots = Schema::new(RowLayout::Shots, Line::SPEC, 2).names();
        let trials = Schema::new(RowLayout::Trials, Line::SPEC, 2).names();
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
        assert_eq!(
            Schema::new(RowLayout::Trials, Line::SPEC, 2).tangent_dims(),
            2
        );
    }

    #[test]
    fn the_plane_tasks_columns_come_from_its_names() {
        use airgem_core::task::plane::Plane;
        let shots = Schema::new(RowLayout::Shots, Plane::SPEC, 4).names();
        let want = [
            "noise",
            "shot",
            "kappa_o",
            "c_o",
            "kappa_a",
            "c_a",
            "theta_o0",
            "theta_a0",
            "x_p0",
            "y_p0",
            "x_final",
            "y_final",
            "goal_error_x",
            "goal_error_y",
            "goal_error",
            "n1",
            "n2",
            "normal",
            "tangent",
            "t1",
            "t2",
            "t3",
            "t4",
            "linear_error_x",
            "linear_error_y",
            "strike_time",
            "puck_speed",
            "stick",
            "bounces",
            "status",
        ];
        assert_eq!(shots, want);
        let trials = Schema::new(RowLayout::Trials, Plane::SPEC, 1).names();
        assert_eq!(&trials[..2], ["sequence", "trial"]);
        assert_eq!(&trials[trials.len() - 2..], ["correction", "status"]);
        assert!(!trials.iter().any(|c| c == "stick" || c == "strike_time"));
    }
}
