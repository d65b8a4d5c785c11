//! The `derived` section of `OUT/manifest.json`: every quantity a run
//! computes from its manifest before the first shot (the solved q*, the
//! gradient, Hessian and GEM geometry at q*, the noise moments, the plan).
//!
//! It is a typed serde structure, written and read by the same code, and
//! every part file records [`Derived::digest`] of the values it was computed
//! with, so a part can never be combined with derived quantities that differ
//! from its own.

use crate::experiment::sequence::SequenceSpec;
use crate::experiment::task::NoiseSummary;
use airgem_core::gem::Manifold;
use airgem_core::task::TaskSpec;
use serde::ser::SerializeMap;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

/// Numbers keyed by name (a task's components, or its goal components),
/// in the task's order, SI: a JSON object whose keys are written in that
/// order and read back in the order found (the record's reader checks the
/// names against the task).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Named(pub Vec<(String, f64)>);

impl Named {
    /// `values[i]` under `names[i]`.
    pub fn of<'a>(names: impl IntoIterator<Item = &'a str>, values: &[f64]) -> Named {
        Named(
            names
                .into_iter()
                .zip(values)
                .map(|(n, v)| (n.to_string(), *v))
                .collect(),
        )
    }

    /// `values[i]` under the task's component names.
    pub fn components(spec: &TaskSpec, values: &[f64]) -> Named {
        Named::of(spec.components.iter().map(|c| c.name), values)
    }

    /// The values, in order.
    pub fn values(&self) -> Vec<f64> {
        self.0.iter().map(|(_, v)| *v).collect()
    }

    /// The names, in order.
    pub fn names(&self) -> Vec<&str> {
        self.0.iter().map(|(n, _)| n.as_str()).collect()
    }
}

impl Serialize for Named {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut m = s.serialize_map(Some(self.0.len()))?;
        for (k, v) in &self.0 {
            m.serialize_entry(k, v)?;
        }
        m.end()
    }
}

impl<'de> Deserialize<'de> for Named {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Named, D::Error> {
        Ok(Named(ordered_map::<D, f64>(d)?))
    }
}

/// A JSON object read in the order of its keys, refusing a repeated key.
fn ordered_map<'de, D: serde::Deserializer<'de>, V: Deserialize<'de>>(
    d: D,
) -> Result<Vec<(String, V)>, D::Error> {
    struct Visit<V>(std::marker::PhantomData<V>);
    impl<'de, V: Deserialize<'de>> serde::de::Visitor<'de> for Visit<V> {
        type Value = Vec<(String, V)>;
        fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
            f.write_str("an object keyed by name")
        }
        fn visit_map<A: serde::de::MapAccess<'de>>(
            self,
            mut a: A,
        ) -> Result<Self::Value, A::Error> {
            let mut out: Vec<(String, V)> = Vec::new();
            while let Some((k, v)) = a.next_entry::<String, V>()? {
                if out.iter().any(|(n, _)| *n == k) {
                    return Err(serde::de::Error::custom(format!("'{k}' is given twice")));
                }
                out.push((k, v));
            }
            Ok(out)
        }
    }
    d.deserialize_map(Visit(std::marker::PhantomData))
}

/// A vector over the GEM subset keyed by component name: exactly the
/// subset's components are present (in task order). Dimensionless (scaled
/// coordinates u).
pub type SubsetVector = Named;

/// The vector with entry `v[j]` for component `subset[j]` (positions in q)
/// of `spec`'s task.
pub fn subset_vector(spec: &TaskSpec, subset: &[usize], v: &[f64]) -> SubsetVector {
    Named::of(subset.iter().map(|&i| spec.components[i].name), v)
}

/// A matrix as rows keyed by name, each a [`Named`].
#[derive(Clone, Debug, Default, PartialEq)]
pub struct NamedMatrix(pub Vec<(String, Named)>);

impl NamedMatrix {
    /// Row `i` of `m` under `rows[i]`, its columns under `cols`.
    pub fn of<'a>(
        rows: impl IntoIterator<Item = &'a str>,
        cols: &[&str],
        m: &[Vec<f64>],
    ) -> NamedMatrix {
        NamedMatrix(
            rows.into_iter()
                .zip(m)
                .map(|(r, row)| (r.to_string(), Named::of(cols.iter().copied(), row)))
                .collect(),
        )
    }

    /// An n x n matrix over the task's components.
    pub fn components(spec: &TaskSpec, m: &[Vec<f64>]) -> NamedMatrix {
        let names: Vec<&str> = spec.components.iter().map(|c| c.name).collect();
        NamedMatrix::of(names.iter().copied(), &names, m)
    }

    /// The rows' values.
    pub fn values(&self) -> Vec<Vec<f64>> {
        self.0.iter().map(|(_, r)| r.values()).collect()
    }

    /// Is it square over exactly the names `names`, rows and columns?
    pub fn is_over(&self, names: &[&str]) -> bool {
        self.0.len() == names.len()
            && self
                .0
                .iter()
                .zip(names)
                .all(|((r, row), n)| r == n && row.names() == names)
    }
}

impl Serialize for NamedMatrix {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut m = s.serialize_map(Some(self.0.len()))?;
        for (k, v) in &self.0 {
            m.serialize_entry(k, v)?;
        }
        m.end()
    }
}

impl<'de> Deserialize<'de> for NamedMatrix {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<NamedMatrix, D::Error> {
        Ok(NamedMatrix(ordered_map::<D, Named>(d)?))
    }
}

/// What the delta method and the injected noise predict for one level of
/// a task with a goal of m > 1 components (the goals' units).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GoalPrediction {
    /// The linear covariance J Σ Jᵀ, rows and columns keyed by goal.
    pub linear_covariance: NamedMatrix,
    /// The quadratic model's mean shift (noise mean included), by goal.
    pub quadratic_mean_shift: Named,
    /// The quadratic model's covariance.
    pub quadratic_covariance: NamedMatrix,
    /// The mean shift complete to O(ε⁴), by goal.
    pub complete_mean_shift: Named,
    /// The covariance complete to O(ε⁴).
    pub complete_covariance: NamedMatrix,
    /// ΔV of the injected noise itself, when the subset has a tangent space.
    pub dv_population: Option<f64>,
    /// Standard deviation of the sample ΔV over the level's shots.
    pub dv_sd: Option<f64>,
}

/// One level's predictions: the line task's scalars, or the m-D goal's.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum LevelPrediction {
    /// m = 1 (the line task), as every earlier release wrote it.
    Line(Prediction),
    /// m > 1.
    Goal(GoalPrediction),
}

impl LevelPrediction {
    /// The line task's prediction.
    pub fn line(&self) -> Option<&Prediction> {
        match self {
            LevelPrediction::Line(p) => Some(p),
            LevelPrediction::Goal(_) => None,
        }
    }

    /// The m-D goal's prediction.
    pub fn goal(&self) -> Option<&GoalPrediction> {
        match self {
            LevelPrediction::Line(_) => None,
            LevelPrediction::Goal(p) => Some(p),
        }
    }
}

/// What the delta method and the injected noise predict for one level.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Prediction {
    /// Linear prediction of the goal-error std, sqrt(gᵀΣg), m.
    pub linear_std: f64,
    /// Mean shift of the quadratic model f + gᵀd + ½dᵀHd (with the noise mean), m.
    pub quadratic_mean_shift: f64,
    /// Variance of the quadratic model (with the noise mean, skewness and kurtosis), m².
    pub quadratic_variance: f64,
    /// Mean shift complete to O(ε⁴) (third and fourth derivatives), m.
    pub complete_mean_shift: f64,
    /// Variance complete to O(ε⁴), m².
    pub complete_variance: f64,
    /// ΔV of the injected noise itself (exact from Σ and n), when k ≥ 2.
    pub dv_population: Option<f64>,
    /// Standard deviation of the sample ΔV over the level's shots, when k ≥ 2.
    pub dv_sd: Option<f64>,
}

/// Everything a run derives from its manifest (see the module docs).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Derived {
    /// Operating point after the optional solve, SI.
    pub q_star: Named,
    /// f(q*), m (the line task).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub y_star: Option<f64>,
    /// The goal at q*, by goal component (a task with m > 1).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub goal_star: Option<Named>,
    /// Gradient of f at q*, m per SI unit of each component (the line task).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gradient: Option<Named>,
    /// The Jacobian at q*, rows keyed by goal component (m > 1).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub jacobian: Option<NamedMatrix>,
    /// Hessian of f at q*, m per SI unit squared (the line task).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hessian: Option<NamedMatrix>,
    /// Each goal component's Hessian at q* (m > 1), in goal order.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hessians: Option<Vec<NamedMatrix>>,
    /// Axis scales s (SI per unit of the scaled coordinate u).
    pub scales: Named,
    /// Name of the scaling rule (`nominal`, `sigma`, `unit`, `explicit`).
    pub scaling: String,
    /// Components of the GEM split, in task order.
    pub subset: Vec<String>,
    /// Unit normal of the GEM over the subset, in subset order
    /// (dimensionless; the line task).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub normal: Option<Vec<f64>>,
    /// The normal basis v_1..v_m over the subset, in the order of the
    /// sensitivities (m > 1; column `n{i}` of a shot is v_i . u).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub normal_basis: Option<Vec<SubsetVector>>,
    /// Orthonormal basis b_1..b_{k-1} of the GEM's tangent space over the
    /// subset, orthogonal to `normal` (dimensionless, scaled coordinates):
    /// entry i is b_{i+1}, the direction of the shot column `t{i+1}` =
    /// b_{i+1} . u. Columns 2..k of the Householder reflection
    /// I - 2 v v^T / (v^T v), v = n + sign(n_1) e_1 (see
    /// [`airgem_core::gem::Geometry::tangent_basis`]); empty for a
    /// one-component subset.
    pub tangent_basis: Vec<SubsetVector>,
    /// Sensitivity |S grad f| over the subset, m per unit of u (the line
    /// task).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sensitivity: Option<f64>,
    /// The singular values of the scaled Jacobian over the subset, largest
    /// first, the goal's units per unit of u (m > 1).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sensitivities: Option<Vec<f64>>,
    /// Noise multiplier of each level (dimensionless).
    pub levels: Vec<f64>,
    /// The predictions of each level.
    pub predictions: Vec<LevelPrediction>,
    /// Absolute noise parameter per component at multiplier 1, SI (the std
    /// for Gaussian noise, the interval width for `uniform01`, the std before
    /// truncation for `truncated_gaussian`; dimensionless for `lognormal`, the
    /// std of ln|q|).
    pub sigma: Named,
    /// Noise covariance at multiplier 1, SI².
    pub covariance: NamedMatrix,
    /// Noise mean at multiplier 1, SI.
    pub mean_offset: Named,
    /// Planned shots per level.
    pub shots_per_level: u64,
    /// Shots per part file.
    pub chunk: u64,
    /// Part files per level.
    pub chunks_per_level: u64,
    /// A sequence experiment's own quantities (absent for shots).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sequence: Option<SequenceDerived>,
}

/// The gains one controller applies between trials.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerGains {
    /// The controller's name.
    pub controller: String,
    /// Its law (`gem`, `lq` or `none`).
    pub law: String,
    /// γ_P, the gain on the goal error (dimensionless); for a goal of
    /// m > 1 components the gain along the first normal direction v_1.
    pub normal_gain: f64,
    /// γ_T, the gain along the GEM (dimensionless).
    pub tangent_gain: f64,
    /// The gain γ_P,i along each normal direction v_1..v_m, in the order of
    /// `normal_basis` (m > 1 only; the first is `normal_gain`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub normal_gains: Option<Vec<f64>>,
}

impl ControllerGains {
    /// The gain along each of the `m` normal directions: `normal_gains`
    /// when it has m entries, else `normal_gain` for every direction (for
    /// m = 1, `[normal_gain]`).
    pub fn direction_gains(&self, m: usize) -> Vec<f64> {
        match &self.normal_gains {
            Some(g) if g.len() == m => g.clone(),
            _ => vec![self.normal_gain; m],
        }
    }
}

/// What a sequence experiment derives beyond a shot experiment: the gains
/// of every controller (an `lq` controller's implied by its weights and
/// the sensitivity, per normal direction for m > 1) and the execution
/// noise's moments.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SequenceDerived {
    /// The gains, in manifest order.
    pub gains: Vec<ControllerGains>,
    /// The execution noise's absolute parameter per component at
    /// multiplier 1, SI (as `sigma`); absent without execution noise.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub execution_sigma: Option<Named>,
    /// The execution noise's covariance at multiplier 1, SI².
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub execution_covariance: Option<NamedMatrix>,
    /// The execution noise's mean at multiplier 1, SI.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub execution_mean_offset: Option<Named>,
}

impl SequenceDerived {
    /// The quantities of sequence section `q` over geometry `geo`, with the
    /// execution noise's absolute parameters and moments at multiplier 1.
    pub fn of(
        q: &SequenceSpec,
        gem: &Manifold,
        execution: Option<(&[f64], &NoiseSummary)>,
    ) -> SequenceDerived {
        let spec = gem.spec;
        SequenceDerived {
            gains: q
                .controllers
                .iter()
                .map(|c| {
                    let (normal_gain, tangent_gain) = c.law.gains(gem.sensitivities[0]);
                    ControllerGains {
                        controller: c.name.clone(),
                        law: c.law.name().to_string(),
                        normal_gain,
                        tangent_gain,
                        normal_gains: (gem.m() > 1).then(|| c.law.normal_gains(&gem.sensitivities)),
                    }
                })
                .collect(),
            execution_sigma: execution.map(|(s, _)| Named::components(spec, s)),
            execution_covariance: execution
                .map(|(_, m)| NamedMatrix::components(spec, &m.covariance)),
            execution_mean_offset: execution.map(|(_, m)| Named::components(spec, &m.mean)),
        }
    }
}

impl Derived {
    /// The compact JSON text the digest is taken of.
    pub fn canonical_text(&self) -> String {
        serde_json::to_string(self).unwrap_or_default()
    }

    /// `sha256:<hex>` of [`Derived::canonical_text`].
    pub fn digest(&self) -> String {
        format!(
            "sha256:{:x}",
            Sha256::digest(self.canonical_text().as_bytes())
        )
    }

    /// The quantities the rows depend on: everything but the plan's extent
    /// (`levels`, `shots_per_level`, `chunks_per_level`) and the per-level
    /// `predictions`, as JSON.
    fn row_inputs(&self) -> serde_json::Value {
        let mut v = serde_json::to_value(self).unwrap_or_default();
        if let Some(m) = v.as_object_mut() {
            for k in [
                "levels",
                "predictions",
                "shots_per_level",
                "chunks_per_level",
            ] {
                m.remove(k);
            }
        }
        v
    }

    /// `sha256:<hex>` of the quantities the rows depend on; every part
    /// records it, and it does not change when a dataset grows.
    pub fn rows_digest(&self) -> String {
        format!(
            "sha256:{:x}",
            Sha256::digest(self.row_inputs().to_string().as_bytes())
        )
    }

    /// The first quantity the rows depend on that differs between `self`
    /// (stored) and `other` (computed), as `field: stored X, computed Y`;
    /// `None` if they agree to the bit.
    pub fn first_difference(&self, other: &Derived) -> Option<String> {
        diff("derived", &self.row_inputs(), &other.row_inputs())
    }

    /// Every number in the section, with its field path, for finiteness checks.
    pub fn numbers(&self) -> Vec<(String, f64)> {
        let mut out = Vec::new();
        let v = serde_json::to_value(self).unwrap_or_default();
        collect_numbers("derived", &v, &mut out);
        out
    }

    /// The subset as positions in `spec`'s task vector.
    pub(crate) fn subset_positions(
        &self,
        spec: &'static TaskSpec,
    ) -> Result<Vec<usize>, airgem_core::task::UnknownName> {
        self.subset.iter().map(|n| spec.index(n)).collect()
    }
}

fn diff(path: &str, a: &serde_json::Value, b: &serde_json::Value) -> Option<String> {
    use serde_json::Value;
    match (a, b) {
        (Value::Object(x), Value::Object(y)) => {
            for (k, va) in x {
                let p = format!("{path}.{k}");
                match y.get(k) {
                    Some(vb) => {
                        if let Some(d) = diff(&p, va, vb) {
                            return Some(d);
                        }
                    }
                    None => return Some(format!("{p}: stored {va}, computed nothing")),
                }
            }
            None
        }
        (Value::Array(x), Value::Array(y)) if x.len() == y.len() => x
            .iter()
            .zip(y)
            .enumerate()
            .find_map(|(i, (va, vb))| diff(&format!("{path}[{i}]"), va, vb)),
        _ if a == b => None,
        _ => Some(format!("{path}: stored {a}, computed {b}")),
    }
}

fn collect_numbers(path: &str, v: &serde_json::Value, out: &mut Vec<(String, f64)>) {
    use serde_json::Value;
    match v {
        Value::Object(m) => m
            .iter()
            .for_each(|(k, x)| collect_numbers(&format!("{path}.{k}"), x, out)),
        Value::Array(a) => a
            .iter()
            .enumerate()
            .for_each(|(i, x)| collect_numbers(&format!("{path}[{i}]"), x, out)),
        Value::Number(n) => out.push((path.to_string(), n.as_f64().unwrap_or(f64::NAN))),
        // serde_json writes non-finite floats as null; the optional fields
        // (`predictions[i].dv_population`, `.dv_sd`) are null when absent.
        Value::Null if !(path.ends_with(".dv_population") || path.ends_with(".dv_sd")) => {
            out.push((path.to_string(), f64::NAN))
        }
        _ => {}
    }
}
