//! The trial-file schema of a sequence experiment: the columns of a part
//! `trials/controller=C/level=LL/part-K.parquet`, which holds whole
//! sequences, trial by trial, and their conversion to and from Parquet
//! columns. The controller and level live in the path (and the footer)
//! only.

use crate::experiment::plan::Chunk;
use crate::store::parquet_file::{Column, Kind, Values};
use crate::store::schema::{ColumnCursor, PartRows, TANGENT_COLUMNS};
use airgem_core::task::{Component, N_TASK};

/// The rows of one trial part file, column by column, sequence-major.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TrialRows {
    /// Sequence index within the controller and level.
    pub sequence: Vec<u64>,
    /// Trial index k within the sequence (0-based).
    pub trial: Vec<u64>,
    /// The executed task vector q_k, one column per component (task order, SI).
    pub q: [Vec<f64>; N_TASK],
    /// Where the puck stops, m (None if the shot failed).
    pub y_final: Vec<Option<f64>>,
    /// e_k = y_final − target, m (None if the shot failed).
    pub goal_error: Vec<Option<f64>>,
    /// δ_P = n · d_k, the signed normal component of the executed scaled
    /// deviation d_k = S⁻¹(q_k − q*) (dimensionless).
    pub normal: Vec<f64>,
    /// |P_T d_k|, the tangent magnitude (dimensionless).
    pub tangent: Vec<f64>,
    /// Signed tangent coordinates b_i · d_k, one column `t{i}` per tangent
    /// basis vector (dimensionless).
    pub tangent_coords: Vec<Vec<f64>>,
    /// Linear prediction of the goal error, ∇f · (q_k − q*), m.
    pub linear_error: Vec<f64>,
    /// |u_k|, the size of the correction applied after trial k in scaled
    /// coordinates (dimensionless; 0 after a failed trial).
    pub correction: Vec<f64>,
    /// `ok` or the failure class of the trial's shot.
    pub status: Vec<&'static str>,
}

impl TrialRows {
    /// Empty rows with room for `n`, with `tangent_dims` tangent columns.
    pub fn with_capacity(n: usize, tangent_dims: usize) -> TrialRows {
        TrialRows {
            sequence: Vec::with_capacity(n),
            trial: Vec::with_capacity(n),
            q: std::array::from_fn(|_| Vec::with_capacity(n)),
            y_final: Vec::with_capacity(n),
            goal_error: Vec::with_capacity(n),
            normal: Vec::with_capacity(n),
            tangent: Vec::with_capacity(n),
            tangent_coords: (0..tangent_dims).map(|_| Vec::with_capacity(n)).collect(),
            linear_error: Vec::with_capacity(n),
            correction: Vec::with_capacity(n),
            status: Vec::with_capacity(n),
        }
    }

    /// Number of rows.
    pub fn len(&self) -> usize {
        self.trial.len()
    }

    /// True if there are no rows.
    pub fn is_empty(&self) -> bool {
        self.trial.is_empty()
    }

    /// Move the rows of `other` (with as many tangent columns) to the end
    /// of these.
    pub fn append(&mut self, mut other: TrialRows) {
        self.sequence.append(&mut other.sequence);
        self.trial.append(&mut other.trial);
        for (a, b) in self.q.iter_mut().zip(other.q.iter_mut()) {
            a.append(b);
        }
        self.y_final.append(&mut other.y_final);
        self.goal_error.append(&mut other.goal_error);
        self.normal.append(&mut other.normal);
        self.tangent.append(&mut other.tangent);
        for (a, b) in self
            .tangent_coords
            .iter_mut()
            .zip(other.tangent_coords.iter_mut())
        {
            a.append(b);
        }
        self.linear_error.append(&mut other.linear_error);
        self.correction.append(&mut other.correction);
        self.status.append(&mut other.status);
    }

    /// The executed task vector of row `i` (SI).
    pub fn q_at(&self, i: usize) -> [f64; N_TASK] {
        std::array::from_fn(|c| self.q[c][i])
    }
}

impl PartRows for TrialRows {
    fn columns(tangent_dims: usize) -> Vec<(&'static str, Kind)> {
        let mut v = vec![("sequence", Kind::U64), ("trial", Kind::U64)];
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
            ("correction", Kind::F64),
            ("status", Kind::Utf8),
        ]);
        v
    }

    fn values(&self) -> Vec<(&'static str, Values<'_>)> {
        let mut v = vec![
            ("sequence", Values::U64(&self.sequence)),
            ("trial", Values::U64(&self.trial)),
        ];
        v.extend(
            Component::ALL
                .iter()
                .zip(&self.q)
                .map(|(c, q)| (c.name(), Values::F64(q))),
        );
        v.extend([
            ("y_final", Values::OptionalF64(&self.y_final)),
            ("goal_error", Values::OptionalF64(&self.goal_error)),
            ("normal", Values::F64(&self.normal)),
            ("tangent", Values::F64(&self.tangent)),
        ]);
        v.extend(
            TANGENT_COLUMNS
                .iter()
                .zip(&self.tangent_coords)
                .map(|(n, t)| (*n, Values::F64(t))),
        );
        v.extend([
            ("linear_error", Values::F64(&self.linear_error)),
            ("correction", Values::F64(&self.correction)),
            ("status", Values::Utf8(&self.status)),
        ]);
        v
    }

    fn from_columns(columns: Vec<Column>, tangent_dims: usize) -> Result<TrialRows, String> {
        let mut c = ColumnCursor::of::<TrialRows>(tangent_dims, columns);
        let sequence = c.u64s()?;
        let trial = c.u64s()?;
        let q = c.task()?;
        let y_final = c.optional_f64s()?;
        let goal_error = c.optional_f64s()?;
        let normal = c.f64s()?;
        let tangent = c.f64s()?;
        let tangent_coords = c.f64_columns(tangent_dims)?;
        let linear_error = c.f64s()?;
        let correction = c.f64s()?;
        let status = c.statuses()?;
        Ok(TrialRows {
            sequence,
            trial,
            q,
            y_final,
            goal_error,
            normal,
            tangent,
            tangent_coords,
            linear_error,
            correction,
            status,
        })
    }

    fn check(&self, c: &Chunk, trials: u64, _noise: f64) -> Result<(), String> {
        let expected = c.shots().flat_map(|s| (0..trials).map(move |k| (s, k)));
        if !self
            .sequence
            .iter()
            .copied()
            .zip(self.trial.iter().copied())
            .eq(expected)
        {
            return Err(format!(
                "(sequence, trial) indices are not sequences {}..{} of {trials} trials each",
                c.start, c.end
            ));
        }
        Ok(())
    }
}
