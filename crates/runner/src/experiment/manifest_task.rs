//! The task a manifest asks for: its goal under its scheme, as names
//! ([`Manifest::spec`]) and as the typed configuration the data path
//! shoots ([`Manifest::task_model`]).

use crate::experiment::manifest::Manifest;
use crate::experiment::task::{driven, TaskModel};
use airgem_core::goal::TaskConfig;
use airgem_core::scheme::Scheme;
use airgem_core::task::plane::Plane;
use airgem_core::task::{Component, TaskKind, TaskSpec, TaskVector};

impl Manifest {
    /// The line task's shot configuration: model, target and integrator
    /// tolerances (for a plane manifest, the line task's with its model and
    /// tolerances: callers of line-only code check the task first).
    pub fn shot_config(&self) -> airgem_core::goal::ShotConfig {
        let mut cfg = airgem_core::goal::ShotConfig::for_model(self.model);
        cfg.problem.target = self.target[0];
        cfg.solver.ode.rtol = self.rtol;
        cfg.solver.ode.atol = self.atol;
        cfg
    }

    /// The task's shot configuration: model, the task's constants, target
    /// and integrator tolerances.
    pub fn task_model(&self) -> TaskModel {
        let line = self.shot_config();
        let plane = || {
            let mut cfg = TaskConfig::<Plane>::for_model(self.model);
            cfg.problem.task = self.plane;
            cfg.problem.target = [self.target[0], self.target[1]];
            cfg.solver.ode.rtol = self.rtol;
            cfg.solver.ode.atol = self.atol;
            cfg
        };
        match (self.task, self.scheme) {
            (TaskKind::Line, Scheme::Impedance) => TaskModel::Line(line),
            (TaskKind::Plane, Scheme::Impedance) => TaskModel::Plane(plane()),
            (TaskKind::Line, Scheme::Predictive) => TaskModel::LinePredictive(driven(&line, 0.0)),
            (TaskKind::Line, Scheme::Hybrid) => TaskModel::LineHybrid(driven(&line, 0.0)),
            (TaskKind::Plane, Scheme::Predictive) => {
                TaskModel::PlanePredictive(driven(&plane(), 0.0))
            }
            (TaskKind::Plane, Scheme::Hybrid) => TaskModel::PlaneHybrid(driven(&plane(), 0.0)),
        }
    }

    /// The task's names: the goal's under the scheme.
    pub fn spec(&self) -> &'static TaskSpec {
        self.task.spec_for(self.scheme)
    }

    /// Is this the line task under the impedance scheme, the task of the
    /// thesis, whose own geometry, model choice and one-shot commands the
    /// line-only code serves?
    pub fn is_thesis_task(&self) -> bool {
        self.task == TaskKind::Line && self.scheme == Scheme::Impedance
    }

    /// The GEM subset as the line task's components (empty for another
    /// task: for line-only code, which checks the task first).
    pub fn line_subset(&self) -> Vec<Component> {
        if self.is_thesis_task() {
            self.subset.iter().map(|&i| Component::ALL[i]).collect()
        } else {
            Vec::new()
        }
    }

    /// q* as the line task's vector (for line-only code).
    pub fn line_q_star(&self) -> TaskVector {
        TaskVector(std::array::from_fn(|i| {
            self.q_star.get(i).copied().unwrap_or(0.0)
        }))
    }
}
