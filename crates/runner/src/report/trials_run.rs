//! What the report of a sequence experiment needs from `manifest.json`,
//! for any task: the line task's run (its geometry, for the 3-D GEM view
//! and the line's text) or the plane task's, and the names the figures
//! and the text use, from the task's [`TaskSpec`]: the normal coordinates
//! (δ_P for a goal of one component, `n1` … `nm` otherwise), the tangent
//! coordinates `t1` … and the goal components (`x_final`, …).

use super::data::RunInfo;
use super::plane::PlaneRun;
use super::ReportError;
use crate::store::Dataset;
use airgem_core::task::{TaskKind, TaskSpec};

/// The run of a sequence experiment, by task.
#[derive(Clone, Debug)]
pub(crate) enum TrialTask {
    /// The line task (a goal of one component).
    Line(Box<RunInfo>),
    /// The plane task (the goal (x_final, y_final)).
    Plane(Box<PlaneRun>),
}

/// The run of a sequence experiment, with the task's names.
#[derive(Clone, Debug)]
pub(crate) struct TrialRun {
    /// The task's run.
    pub task: TrialTask,
    /// The task's names.
    pub spec: &'static TaskSpec,
    /// Noise multipliers, one per level.
    pub levels: Vec<f64>,
    /// Tangent coordinates (k − m).
    pub tangent_dims: usize,
}

impl TrialRun {
    /// The run of the sequence experiment `ds`.
    pub fn of(ds: &Dataset) -> Result<TrialRun, ReportError> {
        let rec = ds.record();
        let kind = rec.manifest.task;
        let task = match kind {
            TaskKind::Line => TrialTask::Line(Box::new(RunInfo::of(ds))),
            TaskKind::Plane => TrialTask::Plane(Box::new(
                PlaneRun::of(rec).ok_or(ReportError::Unsupported { task: kind.name() })?,
            )),
        };
        Ok(TrialRun {
            task,
            spec: kind.spec(),
            levels: rec.levels().to_vec(),
            tangent_dims: rec.gem.tangent_basis.len(),
        })
    }

    /// The goal's dimension m.
    pub fn m(&self) -> usize {
        self.spec.m()
    }

    /// The line task's run, if this is one.
    pub fn line(&self) -> Option<&RunInfo> {
        match &self.task {
            TrialTask::Line(r) => Some(r),
            TrialTask::Plane(_) => None,
        }
    }

    /// The name of normal coordinate `i`: δ_P for a goal of one component,
    /// `n1`, `n2`, … (the trial parts' columns) otherwise.
    pub fn normal_name(&self, i: usize) -> String {
        if self.m() == 1 {
            "δ_P".to_string()
        } else {
            format!("n{}", i + 1)
        }
    }

    /// The name of goal component `j` (`x_final`, …).
    pub fn goal_name(&self, j: usize) -> &'static str {
        self.spec.goals.get(j).map_or("?", |g| g.name)
    }

    /// The axis of goal component `j`: `x` of `x_final`.
    pub fn goal_axis(&self, j: usize) -> &'static str {
        let name = self.goal_name(j);
        name.split('_').next().unwrap_or(name)
    }
}
