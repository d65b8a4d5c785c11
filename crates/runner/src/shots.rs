//! Computing the rows of one chunk: draw, shoot, split.

use crate::experiment::Experiment;
use airgem_core::goal::shoot;
use airgem_core::task::N_TASK;
use std::ops::Range;

/// The rows of one output file, column by column.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Rows {
    /// Noise multiplier of the level.
    pub noise: Vec<f64>,
    /// Shot index within the level.
    pub shot: Vec<u64>,
    /// Perturbed task vector, one column per component (task order).
    pub q: [Vec<f64>; N_TASK],
    /// Where the puck stops, m (None if failed).
    pub y_final: Vec<Option<f64>>,
    /// y_final - target, m.
    pub goal_error: Vec<Option<f64>>,
    /// Signed normal component (scaled).
    pub normal: Vec<f64>,
    /// Tangent magnitude (scaled).
    pub tangent: Vec<f64>,
    /// Linear prediction of the goal error, m.
    pub linear_error: Vec<f64>,
    /// Strike time, s.
    pub strike_time: Vec<Option<f64>>,
    /// Puck launch speed, m/s.
    pub puck_speed: Vec<Option<f64>>,
    /// `ok` or the failure class.
    pub status: Vec<String>,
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

    fn with_capacity(n: usize) -> Rows {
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

    /// Append all rows of `other`.
    pub fn extend(&mut self, other: Rows) {
        self.noise.extend(other.noise);
        self.shot.extend(other.shot);
        for (a, b) in self.q.iter_mut().zip(other.q) {
            a.extend(b);
        }
        self.y_final.extend(other.y_final);
        self.goal_error.extend(other.goal_error);
        self.normal.extend(other.normal);
        self.tangent.extend(other.tangent);
        self.linear_error.extend(other.linear_error);
        self.strike_time.extend(other.strike_time);
        self.puck_speed.extend(other.puck_speed);
        self.status.extend(other.status);
    }
}

/// Compute shots `range` of level `level` (each a pure function of the
/// manifest, the level and the shot index).
pub fn compute(exp: &Experiment, level: usize, range: Range<u64>) -> Rows {
    let mult = exp.manifest.levels[level];
    let mut rows = Rows::with_capacity((range.end - range.start) as usize);
    for j in range {
        let q = exp
            .noise
            .draw(&exp.q_star, mult, exp.manifest.seed, level as u64, j);
        let split = exp.geometry.split(&q);
        rows.noise.push(mult);
        rows.shot.push(j);
        for (col, v) in rows.q.iter_mut().zip(q.0) {
            col.push(v);
        }
        rows.normal.push(split.normal);
        rows.tangent.push(split.tangent);
        rows.linear_error.push(split.linear_error);
        match shoot(&q, &exp.cfg) {
            Ok(s) => {
                rows.y_final.push(Some(s.y_final));
                rows.goal_error.push(Some(s.goal_error));
                rows.strike_time.push(Some(s.strike_time));
                rows.puck_speed.push(Some(s.puck_speed));
                rows.status.push("ok".to_string());
            }
            Err(e) => {
                rows.y_final.push(None);
                rows.goal_error.push(None);
                rows.strike_time.push(None);
                rows.puck_speed.push(None);
                rows.status.push(e.status().to_string());
            }
        }
    }
    rows
}
