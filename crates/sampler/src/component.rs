//! The components a noise model and its errors name: any task's
//! [`TaskComponent`] (the task and a position in its vector), and the line
//! task's own [`Component`] enum, both through [`NamedComponent`].
//!
//! Invariant: a component's name and unit are always its task's
//! [`TaskSpec`] entry, so a [`Component`] and the line task's
//! [`TaskComponent`] at the same position are equal (`==` either way) and
//! display, name and unit alike.

use airgem_core::task::{Component, ComponentSpec, Line, Task, TaskSpec};
use std::fmt;

/// One component of a task's vector: the task and the position in it.
/// Displays as the component's canonical name.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TaskComponent {
    /// The task.
    pub task: &'static TaskSpec,
    /// Position in the task vector (0-based).
    pub index: usize,
}

impl TaskComponent {
    /// The component's entry in its task's [`TaskSpec`].
    pub fn spec(self) -> &'static ComponentSpec {
        &self.task.components[self.index]
    }

    /// Canonical name (e.g. `kappa_o`).
    pub fn name(self) -> &'static str {
        self.spec().name
    }

    /// Short alias (e.g. `kO`).
    pub fn short_name(self) -> &'static str {
        self.spec().short
    }

    /// SI unit.
    pub fn unit(self) -> &'static str {
        self.spec().unit
    }

    /// The line task's [`Component`] at this position, if the task is the
    /// line task.
    pub fn line(self) -> Option<Component> {
        (*self.task == *Line::SPEC).then(|| Component::ALL[self.index])
    }
}

impl From<Component> for TaskComponent {
    /// The line task's component.
    fn from(c: Component) -> TaskComponent {
        TaskComponent {
            task: Line::SPEC,
            index: c.index(),
        }
    }
}

impl PartialEq<Component> for TaskComponent {
    /// The line task's component at the same position.
    fn eq(&self, c: &Component) -> bool {
        *self == TaskComponent::from(*c)
    }
}

impl PartialEq<TaskComponent> for Component {
    /// The line task's component at the same position.
    fn eq(&self, c: &TaskComponent) -> bool {
        *c == *self
    }
}

impl fmt::Display for TaskComponent {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A component as a [`NoiseError`](crate::NoiseError) names it: the line
/// task's [`Component`] (the errors of [`NoiseModel::new`](crate::NoiseModel::new))
/// or any task's [`TaskComponent`] (those of
/// [`NoiseModel::for_task`](crate::NoiseModel::for_task)).
pub trait NamedComponent: Copy + fmt::Debug + fmt::Display + PartialEq + 'static {
    /// The component as a task and a position.
    fn task_component(self) -> TaskComponent;
}

impl NamedComponent for TaskComponent {
    fn task_component(self) -> TaskComponent {
        self
    }
}

impl NamedComponent for Component {
    fn task_component(self) -> TaskComponent {
        self.into()
    }
}
