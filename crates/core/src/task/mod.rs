//! Tasks: what one shot is asked to do.
//!
//! A task names its components (the task vector q: name, short alias, SI
//! unit and how the nominal scalings scale it), its goal components (name,
//! unit) and how one shot is computed. Its size n and goal dimension m are
//! the task's, never constants of the engine:
//!
//! * [`line`](mod@line) (the default, n = 7, m = 1): the thesis's task, a puck on the
//!   y-axis at the distance r_P the mallet strikes it at, launched along the
//!   line of impact; goal y_final;
//! * [`plane`] (n = 8, m = 2): a puck at a point of the plane, struck
//!   obliquely by the mallet's disc; goal the rest point (x_final, y_final).
//!
//! Those two are the impedance scheme's ([`crate::scheme`]). The same goals
//! under the predictive and hybrid schemes are the tasks of [`driven`]
//! ([`LinePredictive`] n = 6, [`LineHybrid`] n = 10, [`PlanePredictive`]
//! n = 7, [`PlaneHybrid`] n = 11; [`TaskKind::spec_for`]), and the
//! impedance tasks with an unexpected load at the mallet are [`loaded`]'s
//! ([`LineLoaded`], [`PlaneLoaded`]: the goal's names and vector).
//!
//! Invariant: a task's [`TaskSpec`] lists its components in the order of
//! its task vector and its goal components in the order of its goal, and
//! every name it gives (columns, JSON keys, labels) comes from there.
//!
//! Each task is a type. [`Task`] is what a [`crate::goal::Problem`] needs
//! of it (its names, its target); [`Goal`] is its goal function g: R^n ->
//! R^m in any [`Scalar`], through which the plain, the dual-number and the
//! SIMD-lane paths ([`crate::batch::Batched`]) compute the same numbers.

pub mod driven;
pub mod line;
pub mod loaded;
pub mod noisy;
pub mod plane;

pub use driven::{Driven, LineHybrid, LinePredictive, PlaneHybrid, PlanePredictive};
pub use line::{Component, Line, TaskVector, TaskVectorError, UnknownComponent, N_TASK};
pub use loaded::{LineLoaded, PlaneLoaded, WithLoad};
pub use noisy::{shoot_batch_noisy, shoot_batch_noisy_width, Keyed, Motor, Noisy};
pub use plane::Plane;

use crate::error::ShotError;
use crate::goal::TaskConfig;
use crate::scalar::Scalar;
use crate::scheme::Scheme;
use std::fmt;
use std::str::FromStr;

/// How the `nominal` scalings ([`crate::gem::Scaling`]) scale a component.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NominalScale {
    /// |q*_i| under `nominal` and `nominal_angles_rad` (stiffness, damping,
    /// a distance).
    Magnitude,
    /// |q*_i| under `nominal`, 1 rad under `nominal_angles_rad` (an angle,
    /// whose zero is a choice of reference direction).
    Angle,
    /// The puck's distance from the shoulder |P0| under both, for both
    /// coordinates of the puck: a coordinate's own |q*_i| depends on where
    /// the axes point and vanishes on an axis, the distance does not.
    PuckDistance,
}

/// One component of a task vector.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ComponentSpec {
    /// Canonical name: the Parquet column and JSON key (e.g. `kappa_o`).
    pub name: &'static str,
    /// Short alias accepted on input (e.g. `kO`).
    pub short: &'static str,
    /// SI unit.
    pub unit: &'static str,
    /// How the nominal scalings scale it.
    pub scale: NominalScale,
}

impl ComponentSpec {
    /// A component's names, unit and scaling.
    pub const fn new(
        name: &'static str,
        short: &'static str,
        unit: &'static str,
        scale: NominalScale,
    ) -> ComponentSpec {
        ComponentSpec {
            name,
            short,
            unit,
            scale,
        }
    }
}

/// The arm's six impedance components, the first six of every task's vector
/// (the stiffness and damping of shoulder and elbow, and their rest angles).
pub(crate) const ARM_COMPONENTS: [ComponentSpec; 6] = [
    ComponentSpec::new("kappa_o", "kO", "N m/rad", NominalScale::Magnitude),
    ComponentSpec::new("c_o", "cO", "N m s/rad", NominalScale::Magnitude),
    ComponentSpec::new("kappa_a", "kA", "N m/rad", NominalScale::Magnitude),
    ComponentSpec::new("c_a", "cA", "N m s/rad", NominalScale::Magnitude),
    ComponentSpec::new("theta_o0", "thO0", "rad", NominalScale::Angle),
    ComponentSpec::new("theta_a0", "thA0", "rad", NominalScale::Angle),
];

/// One component of a task's goal.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct GoalSpec {
    /// Name (e.g. `y_final`): the column and JSON key.
    pub name: &'static str,
    /// SI unit.
    pub unit: &'static str,
}

/// The names of a task: its components and its goal components, in order.
#[derive(Debug, PartialEq, Eq)]
pub struct TaskSpec {
    /// The task's name (`line`, `plane`).
    pub name: &'static str,
    /// The components of q, in task-vector order.
    pub components: &'static [ComponentSpec],
    /// The goal components, in goal order.
    pub goals: &'static [GoalSpec],
}

/// A name that is no component of a task.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("unknown task component '{name}' (expected one of {} or {})", spec.canonical_names(), spec.short_names())]
pub struct UnknownName {
    /// The name given.
    pub name: String,
    /// The task asked.
    pub spec: &'static TaskSpec,
}

impl TaskSpec {
    /// The task's size n.
    pub const fn n(&self) -> usize {
        self.components.len()
    }

    /// The task's goal dimension m.
    pub const fn m(&self) -> usize {
        self.goals.len()
    }

    /// The component called `name` (canonical or short), by position.
    pub fn index(&'static self, name: &str) -> Result<usize, UnknownName> {
        self.components
            .iter()
            .position(|c| c.name == name || c.short == name)
            .ok_or_else(|| UnknownName {
                name: name.to_string(),
                spec: self,
            })
    }

    /// A comma-separated list of component names (canonical or short), by
    /// position, in the order given.
    pub fn indices(&'static self, list: &str) -> Result<Vec<usize>, UnknownName> {
        list.split(',').map(|p| self.index(p.trim())).collect()
    }

    /// The canonical names, comma-separated.
    pub fn canonical_names(&self) -> String {
        let v: Vec<&str> = self.components.iter().map(|c| c.name).collect();
        v.join(", ")
    }

    /// The short names, comma-separated.
    pub fn short_names(&self) -> String {
        let v: Vec<&str> = self.components.iter().map(|c| c.short).collect();
        v.join(", ")
    }

    /// Parse n comma-separated numbers in task order (`--q`).
    pub fn parse_vector(&self, s: &str) -> Result<Vec<f64>, String> {
        let parts: Vec<&str> = s.split(',').map(str::trim).collect();
        if parts.len() != self.n() {
            let shorts: Vec<&str> = self.components.iter().map(|c| c.short).collect();
            return Err(format!(
                "expected {} comma-separated numbers ({}), got {}",
                self.n(),
                shorts.join(","),
                parts.len()
            ));
        }
        parts
            .iter()
            .zip(self.components)
            .map(|(p, c)| {
                p.parse::<f64>()
                    .map_err(|_| format!("component {} ('{}') is not a number", c.name, p))
            })
            .collect()
    }

    /// The nominal scales of the components at `q` (SI): |q_i|, or 1 rad
    /// for an angle when `angles_rad`, or |P0| for a puck coordinate
    /// ([`NominalScale`]).
    pub fn nominal_scales(&self, q: &[f64], angles_rad: bool) -> Vec<f64> {
        let puck = self
            .components
            .iter()
            .zip(q)
            .filter(|(c, _)| c.scale == NominalScale::PuckDistance)
            .map(|(_, v)| v * v)
            .sum::<f64>()
            .sqrt();
        self.components
            .iter()
            .zip(q)
            .map(|(c, v)| match c.scale {
                NominalScale::Magnitude => v.abs(),
                NominalScale::Angle if angles_rad => 1.0,
                NominalScale::Angle => v.abs(),
                NominalScale::PuckDistance => puck,
            })
            .collect()
    }
}

impl fmt::Display for TaskSpec {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name)
    }
}

/// A task as part of a [`crate::goal::Problem`]: its names and its target.
/// The task value holds the task's own physical constants (none for the
/// line task; the radii, the contact friction and the rails for the plane
/// task).
pub trait Task: Copy + fmt::Debug + PartialEq + Default + Send + Sync + 'static {
    /// The goal's target, in the goal's units: y_T for the line task,
    /// (x_T, y_T) for the plane task.
    type Target: Copy + fmt::Debug + PartialEq + Send + Sync;
    /// The task's names.
    const SPEC: &'static TaskSpec;
    /// The default target.
    fn default_target() -> Self::Target;
    /// The target's values, in goal order (m numbers, the goals' units).
    fn target_values(target: &Self::Target) -> Vec<f64>;
    /// The target from m values in goal order (`None` for another count).
    fn target_from(values: &[f64]) -> Option<Self::Target>;
    /// The default task vector (the thesis's Table 3 for the line task).
    fn default_q() -> Vec<f64>;
}

/// A task's goal function g(q): n components in, m goal components out, in
/// any scalar type (duals for derivatives).
pub trait Goal<const N: usize, const M: usize>: Task {
    /// g(q), in the goal's units. Inputs are validated on their real parts
    /// first; every failure is a typed [`ShotError`].
    fn goal<S: Scalar>(q: &[S; N], cfg: &TaskConfig<Self>) -> Result<[S; M], ShotError>;
}

/// The tasks, by name (`--goal`, the manifest's `goal`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum TaskKind {
    /// [`Line`], the default.
    #[default]
    Line,
    /// [`Plane`].
    Plane,
}

impl TaskKind {
    /// Every task, the default first.
    pub const ALL: [TaskKind; 2] = [TaskKind::Line, TaskKind::Plane];

    /// The task's names (the impedance scheme's: [`TaskKind::spec_for`]
    /// with [`Scheme::Impedance`]).
    pub fn spec(self) -> &'static TaskSpec {
        match self {
            TaskKind::Line => Line::SPEC,
            TaskKind::Plane => Plane::SPEC,
        }
    }

    /// The names of this goal's task under `scheme`: the impedance tasks
    /// ([`Line`], [`Plane`]) or the plan tasks ([`driven`]).
    pub fn spec_for(self, scheme: Scheme) -> &'static TaskSpec {
        match (self, scheme) {
            (t, Scheme::Impedance) => t.spec(),
            (TaskKind::Line, Scheme::Predictive) => LinePredictive::SPEC,
            (TaskKind::Line, Scheme::Hybrid) => LineHybrid::SPEC,
            (TaskKind::Plane, Scheme::Predictive) => PlanePredictive::SPEC,
            (TaskKind::Plane, Scheme::Hybrid) => PlaneHybrid::SPEC,
        }
    }

    /// The default task vector of this goal under `scheme`.
    pub fn default_q_for(self, scheme: Scheme) -> Vec<f64> {
        match (self, scheme) {
            (TaskKind::Line, Scheme::Impedance) => Line::default_q(),
            (TaskKind::Plane, Scheme::Impedance) => Plane::default_q(),
            (TaskKind::Line, Scheme::Predictive) => LinePredictive::default_q(),
            (TaskKind::Line, Scheme::Hybrid) => LineHybrid::default_q(),
            (TaskKind::Plane, Scheme::Predictive) => PlanePredictive::default_q(),
            (TaskKind::Plane, Scheme::Hybrid) => PlaneHybrid::default_q(),
        }
    }

    /// The task's name.
    pub fn name(self) -> &'static str {
        self.spec().name
    }
}

impl fmt::Display for TaskKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for TaskKind {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        TaskKind::ALL
            .into_iter()
            .find(|t| t.name() == s)
            .ok_or_else(|| format!("unknown goal '{s}' (expected 'line' or 'plane')"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn specs_name_every_component_once_in_order() {
        for t in TaskKind::ALL {
            let s = t.spec();
            assert_eq!(t.name().parse::<TaskKind>(), Ok(t));
            for (i, c) in s.components.iter().enumerate() {
                assert_eq!(s.index(c.name).unwrap(), i);
                assert_eq!(s.index(c.short).unwrap(), i);
            }
            let mut names: Vec<&str> = s.components.iter().map(|c| c.name).collect();
            names.sort();
            names.dedup();
            assert_eq!(names.len(), s.n());
            let q = match t {
                TaskKind::Line => Line::default_q(),
                TaskKind::Plane => Plane::default_q(),
            };
            assert_eq!(q.len(), s.n());
        }
        assert_eq!((Line::SPEC.n(), Line::SPEC.m()), (7, 1));
        assert_eq!((Plane::SPEC.n(), Plane::SPEC.m()), (8, 2));
        assert!("circle".parse::<TaskKind>().is_err());
    }

    #[test]
    fn the_line_tasks_unknown_name_message_is_the_generic_one() {
        let generic = Line::SPEC.index("kappa").unwrap_err().to_string();
        let line = "kappa".parse::<Component>().unwrap_err().to_string();
        assert_eq!(generic, line);
    }

    #[test]
    fn nominal_scales_follow_the_spec() {
        let q = Plane::default_q();
        let s = Plane::SPEC.nominal_scales(&q, false);
        let d = (q[6] * q[6] + q[7] * q[7]).sqrt();
        assert_eq!((s[0], s[4], s[6], s[7]), (q[0].abs(), q[4].abs(), d, d));
        let r = Plane::SPEC.nominal_scales(&q, true);
        assert_eq!((r[4], r[5]), (1.0, 1.0));
        let line = Line::SPEC.nominal_scales(&TaskVector::TABLE3.0, true);
        assert_eq!(line[6], 0.4466);
    }
}
