//! JSON shapes shared by the commands: task vectors and gradients as objects
//! keyed by component name (the Parquet column names), for any task.

use airgem_core::task::{Component, TaskSpec, N_TASK};
use serde_json::{Map, Value};

/// A line-task 7-vector as `{"kappa_o": .., ..., "y_p0": ..}`.
pub fn by_name(v: &[f64; N_TASK]) -> Value {
    Value::Object(
        Component::ALL
            .iter()
            .map(|c| (c.name().to_string(), Value::from(v[c.index()])))
            .collect(),
    )
}

/// A vector over all components of the task `spec`, keyed by name.
pub fn task_by_name(spec: &TaskSpec, v: &[f64]) -> Value {
    Value::Object(
        spec.components
            .iter()
            .zip(v)
            .map(|(c, x)| (c.name.to_string(), Value::from(*x)))
            .collect(),
    )
}

/// A vector over a subset as an object keyed by the subset's names.
pub fn subset_by_name(subset: &[Component], v: &[f64]) -> Value {
    Value::Object(
        subset
            .iter()
            .zip(v)
            .map(|(c, x)| (c.name().to_string(), Value::from(*x)))
            .collect::<Map<_, _>>(),
    )
}

/// A vector over a subset (positions in q) of the task `spec`, keyed by
/// the components' names.
pub fn positions_by_name(spec: &TaskSpec, subset: &[usize], v: &[f64]) -> Value {
    Value::Object(
        subset
            .iter()
            .zip(v)
            .map(|(&i, x)| (spec.components[i].name.to_string(), Value::from(*x)))
            .collect::<Map<_, _>>(),
    )
}

/// A vector over the goal components of `spec`, keyed by their names.
pub fn goals_by_name(spec: &TaskSpec, v: &[f64]) -> Value {
    Value::Object(
        spec.goals
            .iter()
            .zip(v)
            .map(|(g, x)| (g.name.to_string(), Value::from(*x)))
            .collect(),
    )
}

/// A 7x7 matrix as an object of objects keyed by component name.
pub fn matrix_by_name(m: &[[f64; N_TASK]; N_TASK]) -> Value {
    Value::Object(
        Component::ALL
            .iter()
            .map(|r| (r.name().to_string(), by_name(&m[r.index()])))
            .collect(),
    )
}

/// An n x n matrix over the task `spec` as an object of objects keyed by
/// component name.
pub fn task_matrix_by_name(spec: &TaskSpec, m: &[Vec<f64>]) -> Value {
    Value::Object(
        spec.components
            .iter()
            .zip(m)
            .map(|(c, row)| (c.name.to_string(), task_by_name(spec, row)))
            .collect(),
    )
}

/// Parse a comma-separated list of component names (canonical or short).
pub fn parse_subset(s: &str) -> Result<Vec<Component>, String> {
    s.split(',')
        .map(|p| p.trim().parse::<Component>().map_err(|e| e.to_string()))
        .collect()
}
