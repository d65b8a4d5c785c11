//! The line task's 7-D task vector q = (kappa_o, c_o, kappa_a, c_a, theta_o0, theta_a0, y_p0):
//! the thesis's task, a puck on the y-axis struck along the line of impact, with
//! the 1-D goal y_final.
//!
//! Invariant: n = 7 and m = 1 in [`Component`]'s order, and every number,
//! name and message is the thesis task's as before tasks were values (the
//! line task's outputs are byte-identical to the previous release's).

use super::{ComponentSpec, Goal, GoalSpec, NominalScale, Task, TaskSpec, ARM_COMPONENTS};
use crate::error::ShotError;
use crate::goal::ShotConfig;
use crate::scalar::Scalar;
use std::fmt;
use std::str::FromStr;

/// The line task: the thesis's shot. The puck sits on the y-axis at the
/// distance r_P = y_p0 from the shoulder at which the mallet's path meets
/// it (the motion is rotated so that it does, README "The two models"), is
/// struck along the line of impact and slides along the y-axis to rest at
/// y_final. Both models ([`crate::model::ModelKind`]) run it. It has no
/// constants of its own; its target is y_T (m).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Line;

/// The line task's names: q = (kappa_o, c_o, kappa_a, c_a, theta_o0,
/// theta_a0, y_p0), goal y_final (m).
pub const SPEC: TaskSpec = TaskSpec {
    name: "line",
    components: &[
        ARM_COMPONENTS[0],
        ARM_COMPONENTS[1],
        ARM_COMPONENTS[2],
        ARM_COMPONENTS[3],
        ARM_COMPONENTS[4],
        ARM_COMPONENTS[5],
        ComponentSpec::new("y_p0", "yP0", "m", NominalScale::Magnitude),
    ],
    goals: &[GoalSpec {
        name: "y_final",
        unit: "m",
    }],
};

impl Task for Line {
    type Target = f64;
    const SPEC: &'static TaskSpec = &SPEC;
    fn default_target() -> f64 {
        7.0
    }
    fn target_values(target: &f64) -> Vec<f64> {
        vec![*target]
    }
    fn target_from(values: &[f64]) -> Option<f64> {
        match values {
            [y] => Some(*y),
            _ => None,
        }
    }
    fn default_q() -> Vec<f64> {
        TaskVector::TABLE3.0.to_vec()
    }
}

impl Goal<N_TASK, 1> for Line {
    fn goal<S: Scalar>(q: &[S; N_TASK], cfg: &ShotConfig) -> Result<[S; 1], ShotError> {
        Ok([crate::goal::shoot_generic(q, cfg)?.y_final])
    }
}

/// Number of task-vector components.
pub const N_TASK: usize = SPEC.n();

/// One component of the task vector, in the thesis's order (Table 2/3).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Component {
    /// Shoulder stiffness kappa_O, N m/rad.
    KappaO,
    /// Shoulder damping c_O, J s/rad (N m s/rad).
    CO,
    /// Elbow stiffness kappa_A, N m/rad.
    KappaA,
    /// Elbow damping c_A, J s/rad (N m s/rad).
    CA,
    /// Shoulder rest angle theta_O0 (absolute, clockwise from +y), rad.
    ThetaO0,
    /// Elbow rest angle theta_A0 (relative, th2 - th1), rad.
    ThetaA0,
    /// Initial puck position on the y-axis y_P0, m.
    YP0,
}

impl Component {
    /// All components in task-vector order.
    pub const ALL: [Component; N_TASK] = [
        Component::KappaO,
        Component::CO,
        Component::KappaA,
        Component::CA,
        Component::ThetaO0,
        Component::ThetaA0,
        Component::YP0,
    ];

    /// Position of this component in the task vector (0-based).
    pub fn index(self) -> usize {
        self as usize
    }

    /// Canonical name, as used for Parquet columns and JSON keys (e.g. `kappa_o`).
    pub fn name(self) -> &'static str {
        self.spec().name
    }

    /// The thesis's short name (e.g. `kO`), accepted as an alias on input.
    pub fn short_name(self) -> &'static str {
        self.spec().short
    }

    /// SI unit of the component.
    pub fn unit(self) -> &'static str {
        self.spec().unit
    }

    /// The component's entry in the line task's [`TaskSpec`].
    pub fn spec(self) -> &'static ComponentSpec {
        &SPEC.components[self.index()]
    }
}

impl fmt::Display for Component {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Error for a component name that is neither a canonical nor a short name.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("unknown task component '{0}' (expected one of kappa_o, c_o, kappa_a, c_a, theta_o0, theta_a0, y_p0 or kO, cO, kA, cA, thO0, thA0, yP0)")]
pub struct UnknownComponent(pub String);

impl FromStr for Component {
    type Err = UnknownComponent;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Component::ALL
            .into_iter()
            .find(|c| c.name() == s || c.short_name() == s)
            .ok_or_else(|| UnknownComponent(s.to_string()))
    }
}

/// Error for a task vector written as comma-separated numbers
/// ([`TaskVector::parse_csv`]).
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum TaskVectorError {
    /// Not seven numbers.
    #[error("expected 7 comma-separated numbers (kO,cO,kA,cA,thO0,thA0,yP0), got {0}")]
    Count(usize),
    /// A component that is not a number.
    #[error("component {component} ('{text}') is not a number")]
    NotANumber {
        /// The component.
        component: Component,
        /// What was written for it.
        text: String,
    },
}

/// A task vector q in SI units, indexed by [`Component::index`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TaskVector(pub [f64; N_TASK]);

impl TaskVector {
    /// Table 3 of the thesis: q* = (10, 5, 10, 5, 0.7227, -1.4454, 0.4466).
    pub const TABLE3: TaskVector = TaskVector([10.0, 5.0, 10.0, 5.0, 0.7227, -1.4454, 0.4466]);

    /// Value of one component.
    pub fn get(&self, c: Component) -> f64 {
        self.0[c.index()]
    }

    /// Set one component.
    pub fn set(&mut self, c: Component, value: f64) {
        self.0[c.index()] = value;
    }

    /// Shoulder stiffness kappa_O, N m/rad.
    pub fn kappa_o(&self) -> f64 {
        self.0[0]
    }
    /// Shoulder damping c_O, N m s/rad.
    pub fn c_o(&self) -> f64 {
        self.0[1]
    }
    /// Elbow stiffness kappa_A, N m/rad.
    pub fn kappa_a(&self) -> f64 {
        self.0[2]
    }
    /// Elbow damping c_A, N m s/rad.
    pub fn c_a(&self) -> f64 {
        self.0[3]
    }
    /// Shoulder rest angle, rad.
    pub fn theta_o0(&self) -> f64 {
        self.0[4]
    }
    /// Elbow rest angle (relative), rad.
    pub fn theta_a0(&self) -> f64 {
        self.0[5]
    }
    /// Initial puck position on the y-axis, m.
    pub fn y_p0(&self) -> f64 {
        self.0[6]
    }

    /// Parse `"kO,cO,kA,cA,thO0,thA0,yP0"` (seven comma-separated numbers).
    pub fn parse_csv(s: &str) -> Result<TaskVector, TaskVectorError> {
        let parts: Vec<&str> = s.split(',').map(str::trim).collect();
        if parts.len() != N_TASK {
            return Err(TaskVectorError::Count(parts.len()));
        }
        let mut q = [0.0; N_TASK];
        for (i, p) in parts.iter().enumerate() {
            q[i] = p.parse::<f64>().map_err(|_| TaskVectorError::NotANumber {
                component: Component::ALL[i],
                text: p.to_string(),
            })?;
        }
        Ok(TaskVector(q))
    }
}

impl Default for TaskVector {
    fn default() -> Self {
        TaskVector::TABLE3
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_both_forms() {
        for c in Component::ALL {
            assert_eq!(c.name().parse::<Component>().unwrap(), c);
            assert_eq!(c.short_name().parse::<Component>().unwrap(), c);
        }
        assert!("kappa".parse::<Component>().is_err());
    }

    #[test]
    fn parse_csv_checks_count_and_numbers() {
        let q = TaskVector::parse_csv("10,5,10,5,0.7227,-1.4454,0.4466").unwrap();
        assert_eq!(q, TaskVector::TABLE3);
        assert!(TaskVector::parse_csv("1,2,3").is_err());
        assert!(TaskVector::parse_csv("1,2,3,4,5,6,x").is_err());
    }
}
