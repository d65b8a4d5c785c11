//! The `derived` section of `OUT/manifest.json`: every quantity a run
//! computes from its manifest before the first shot (the solved q*, the
//! gradient, Hessian and GEM geometry at q*, the noise moments, the plan).
//!
//! It is a typed serde structure, written and read by the same code, and
//! every part file records [`Derived::digest`] of the values it was computed
//! with, so a part can never be combined with derived quantities that differ
//! from its own.

use crate::experiment::sequence::SequenceSpec;
use airgem_core::gem::{Geometry, NoiseMoments};
use airgem_core::task::{Component, N_TASK};
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

/// Seven numbers keyed by component name (the Parquet column names), in SI.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Named {
    /// Shoulder stiffness component.
    pub kappa_o: f64,
    /// Shoulder damping component.
    pub c_o: f64,
    /// Elbow stiffness component.
    pub kappa_a: f64,
    /// Elbow damping component.
    pub c_a: f64,
    /// Shoulder rest-angle component.
    pub theta_o0: f64,
    /// Elbow rest-angle component.
    pub theta_a0: f64,
    /// Puck-position component.
    pub y_p0: f64,
}

impl From<[f64; N_TASK]> for Named {
    fn from(v: [f64; N_TASK]) -> Named {
        Named {
            kappa_o: v[0],
            c_o: v[1],
            kappa_a: v[2],
            c_a: v[3],
            theta_o0: v[4],
            theta_a0: v[5],
            y_p0: v[6],
        }
    }
}

impl From<Named> for [f64; N_TASK] {
    fn from(n: Named) -> [f64; N_TASK] {
        [
            n.kappa_o, n.c_o, n.kappa_a, n.c_a, n.theta_o0, n.theta_a0, n.y_p0,
        ]
    }
}

/// A vector over the GEM subset keyed by component name: exactly the
/// subset's components are present (in task order), the others absent.
/// Dimensionless (scaled coordinates u).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SubsetVector {
    /// Shoulder stiffness component.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kappa_o: Option<f64>,
    /// Shoulder damping component.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub c_o: Option<f64>,
    /// Elbow stiffness component.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kappa_a: Option<f64>,
    /// Elbow damping component.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub c_a: Option<f64>,
    /// Shoulder rest-angle component.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub theta_o0: Option<f64>,
    /// Elbow rest-angle component.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub theta_a0: Option<f64>,
    /// Puck-position component.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub y_p0: Option<f64>,
}

impl SubsetVector {
    /// The vector with entry `v[j]` for component `subset[j]`.
    pub fn of(subset: &[Component], v: &[f64]) -> SubsetVector {
        let mut out = SubsetVector::default();
        for (c, x) in subset.iter().zip(v) {
            let slot = match c {
                Component::KappaO => &mut out.kappa_o,
                Component::CO => &mut out.c_o,
                Component::KappaA => &mut out.kappa_a,
                Component::CA => &mut out.c_a,
                Component::ThetaO0 => &mut out.theta_o0,
                Component::ThetaA0 => &mut out.theta_a0,
                Component::YP0 => &mut out.y_p0,
            };
            *slot = Some(*x);
        }
        out
    }
}

/// A 7 x 7 matrix as rows keyed by component name, each a [`Named`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NamedMatrix {
    /// Row of the shoulder stiffness.
    pub kappa_o: Named,
    /// Row of the shoulder damping.
    pub c_o: Named,
    /// Row of the elbow stiffness.
    pub kappa_a: Named,
    /// Row of the elbow damping.
    pub c_a: Named,
    /// Row of the shoulder rest angle.
    pub theta_o0: Named,
    /// Row of the elbow rest angle.
    pub theta_a0: Named,
    /// Row of the puck position.
    pub y_p0: Named,
}

impl From<[[f64; N_TASK]; N_TASK]> for NamedMatrix {
    fn from(m: [[f64; N_TASK]; N_TASK]) -> NamedMatrix {
        NamedMatrix {
            kappa_o: m[0].into(),
            c_o: m[1].into(),
            kappa_a: m[2].into(),
            c_a: m[3].into(),
            theta_o0: m[4].into(),
            theta_a0: m[5].into(),
            y_p0: m[6].into(),
        }
    }
}

impl From<NamedMatrix> for [[f64; N_TASK]; N_TASK] {
    fn from(m: NamedMatrix) -> [[f64; N_TASK]; N_TASK] {
        [
            m.kappa_o.into(),
            m.c_o.into(),
            m.kappa_a.into(),
            m.c_a.into(),
            m.theta_o0.into(),
            m.theta_a0.into(),
            m.y_p0.into(),
        ]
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
    /// f(q*), m.
    pub y_star: f64,
    /// Gradient of f at q*, m per SI unit of each component.
    pub gradient: Named,
    /// Hessian of f at q*, m per SI unit squared.
    pub hessian: NamedMatrix,
    /// Axis scales s (SI per unit of the scaled coordinate u).
    pub scales: Named,
    /// Name of the scaling rule (`nominal`, `sigma`, `unit`, `explicit`).
    pub scaling: String,
    /// Components of the GEM split, in task order.
    pub subset: Vec<String>,
    /// Unit normal of the GEM over the subset, in subset order (dimensionless).
    pub normal: Vec<f64>,
    /// Orthonormal basis b_1..b_{k-1} of the GEM's tangent space over the
    /// subset, orthogonal to `normal` (dimensionless, scaled coordinates):
    /// entry i is b_{i+1}, the direction of the shot column `t{i+1}` =
    /// b_{i+1} . u. Columns 2..k of the Householder reflection
    /// I - 2 v v^T / (v^T v), v = n + sign(n_1) e_1 (see
    /// [`airgem_core::gem::Geometry::tangent_basis`]); empty for a
    /// one-component subset.
    pub tangent_basis: Vec<SubsetVector>,
    /// Sensitivity |S grad f| over the subset, m per unit of u.
    pub sensitivity: f64,
    /// Noise multiplier of each level (dimensionless).
    pub levels: Vec<f64>,
    /// The predictions of each level.
    pub predictions: Vec<Prediction>,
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
    /// γ_P, the gain on the goal error (dimensionless).
    pub normal_gain: f64,
    /// γ_T, the gain along the GEM (dimensionless).
    pub tangent_gain: f64,
}

/// What a sequence experiment derives beyond a shot experiment: the gains
/// of every controller (an `lq` controller's implied by its weights and
/// the sensitivity) and the execution noise's moments.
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
        geo: &Geometry,
        execution: Option<(&[f64; N_TASK], NoiseMoments)>,
    ) -> SequenceDerived {
        SequenceDerived {
            gains: q
                .controllers
                .iter()
                .map(|c| {
                    let (normal_gain, tangent_gain) = c.law.gains(geo.sensitivity);
                    ControllerGains {
                        controller: c.name.clone(),
                        law: c.law.name().to_string(),
                        normal_gain,
                        tangent_gain,
                    }
                })
                .collect(),
            execution_sigma: execution.as_ref().map(|(s, _)| (**s).into()),
            execution_covariance: execution.as_ref().map(|(_, m)| m.covariance().into()),
            execution_mean_offset: execution.as_ref().map(|(_, m)| m.mean.into()),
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

    /// The subset as components (names were validated when written).
    pub(crate) fn subset_components(
        &self,
    ) -> Result<Vec<Component>, airgem_core::task::UnknownComponent> {
        self.subset.iter().map(|n| n.parse::<Component>()).collect()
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
