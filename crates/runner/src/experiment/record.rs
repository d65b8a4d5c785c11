//! `OUT/manifest.json`: the experiment record every reader starts from. It
//! holds the engine, the canonical manifest and its hash, and the
//! [`Derived`] section with its digest. It is read back through the same
//! validating manifest parser as a manifest file, and every cross-check
//! (hash, digest, plan, geometry) is made here, once.

use crate::experiment::derived::{subset_vector, Derived, Named, NamedMatrix, SubsetVector};
use crate::experiment::manifest::Manifest;
use crate::experiment::{Experiment, ENGINE};
use airgem_core::gem::{Geometry, Manifold};
use airgem_core::task::{Component, Task, TaskVector, N_TASK};
use serde::{Deserialize, Serialize};

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct RecordFile {
    engine: String,
    manifest_hash: String,
    /// What every part's `airgem.identity` holds.
    identity: String,
    derived_digest: String,
    /// What every part's `airgem.rows_digest` holds.
    rows_digest: String,
    manifest: serde_json::Value,
    derived: Derived,
}

/// Why the text of `manifest.json` is not a valid experiment record: the
/// field at fault and what is wrong with it.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum RecordError {
    /// A field that does not read as the record's type.
    #[error("field '{path}': {message}")]
    Field {
        /// The field's path (`derived.levels[2]`).
        path: String,
        /// What serde said of it.
        message: String,
    },
    /// More than one JSON value.
    #[error("unexpected text after the record: {0}")]
    TrailingText(String),
    /// The recorded manifest does not parse or validate.
    #[error("the recorded manifest is not valid: {0}")]
    Manifest(String),
    /// A recorded digest or hash that is not what its content gives.
    #[error("{field} is {recorded}, but {computes} {computed}")]
    Mismatch {
        /// The field.
        field: &'static str,
        /// Its value.
        recorded: String,
        /// What was computed ("the recorded manifest hashes to").
        computes: &'static str,
        /// The computed value.
        computed: String,
    },
    /// A derived number that is NaN or infinite.
    #[error("{path} = {value} is not a finite number")]
    NotFinite {
        /// The number's path.
        path: String,
        /// Its value.
        value: f64,
    },
    /// A recorded subset component that is not a component of the task.
    #[error(transparent)]
    Subset(#[from] airgem_core::task::UnknownName),
    /// The recorded gradient and scales give no geometry.
    #[error("derived geometry: {0}")]
    Geometry(String),
    /// Two parts of the record disagree (what, and with what).
    #[error("{0}")]
    Disagrees(&'static str),
}

/// A validated experiment record.
#[derive(Clone, Debug, PartialEq)]
pub struct Record {
    /// The engine that wrote the folder.
    pub engine: String,
    /// The manifest's hash ([`Manifest::hash`]).
    pub hash: String,
    /// The derived section's digest ([`Derived::digest`]).
    pub derived_digest: String,
    /// The canonical manifest.
    pub manifest: Manifest,
    /// The derived quantities.
    pub derived: Derived,
    /// The GEM rebuilt from the derived quantities.
    pub gem: Manifold,
    /// The line task's GEM geometry (the same numbers as `gem`), for the
    /// code that draws only the line task; `None` for another task.
    pub geometry: Option<Geometry>,
}

impl Record {
    /// The record of a prepared experiment, as this engine writes it.
    pub fn of(exp: &Experiment) -> Record {
        Record {
            engine: ENGINE.to_string(),
            hash: exp.hash.clone(),
            derived_digest: exp.derived.digest(),
            manifest: exp.manifest.clone(),
            derived: exp.derived.clone(),
            gem: exp.gem.clone(),
            geometry: line_geometry(&exp.gem),
        }
    }

    /// The text of `manifest.json` (pretty JSON and a final newline).
    pub fn to_text(&self) -> String {
        let file = RecordFile {
            engine: self.engine.clone(),
            manifest_hash: self.hash.clone(),
            identity: self.manifest.identity_hash(),
            derived_digest: self.derived_digest.clone(),
            rows_digest: self.derived.rows_digest(),
            manifest: self.manifest.canonical(),
            derived: self.derived.clone(),
        };
        serde_json::to_string_pretty(&file).unwrap_or_default() + "\n"
    }

    /// Parse and cross-check the text of `manifest.json`. The message of an
    /// error names the field at fault.
    pub fn parse(text: &str) -> Result<Record, RecordError> {
        Record::parse_text(text)
    }

    fn parse_text(text: &str) -> Result<Record, RecordError> {
        let de = &mut serde_json::Deserializer::from_str(text);
        let file: RecordFile =
            serde_path_to_error::deserialize(&mut *de).map_err(|e| RecordError::Field {
                path: e.path().to_string(),
                message: e.inner().to_string(),
            })?;
        de.end()
            .map_err(|e| RecordError::TrailingText(e.to_string()))?;
        let manifest = Manifest::parse(&file.manifest.to_string())
            .map_err(|e| RecordError::Manifest(e.to_string()))?;
        let mut file = file;
        check_keys(&mut file.derived, manifest.spec())?;
        if manifest.hash() != file.manifest_hash {
            return Err(RecordError::Mismatch {
                field: "manifest_hash",
                recorded: file.manifest_hash,
                computes: "the recorded manifest hashes to",
                computed: manifest.hash(),
            });
        }
        if manifest.identity_hash() != file.identity {
            return Err(RecordError::Mismatch {
                field: "identity",
                recorded: file.identity,
                computes: "the recorded manifest's identity hashes to",
                computed: manifest.identity_hash(),
            });
        }
        let d = file.derived;
        if d.digest() != file.derived_digest {
            return Err(RecordError::Mismatch {
                field: "derived_digest",
                recorded: file.derived_digest,
                computes: "the derived section digests to",
                computed: d.digest(),
            });
        }
        if d.rows_digest() != file.rows_digest {
            return Err(RecordError::Mismatch {
                field: "rows_digest",
                recorded: file.rows_digest,
                computes: "the derived row inputs digest to",
                computed: d.rows_digest(),
            });
        }
        if let Some((path, v)) = d.numbers().into_iter().find(|(_, v)| !v.is_finite()) {
            return Err(RecordError::NotFinite {
                path: path.to_string(),
                value: v,
            });
        }
        let gem = cross_check(&d, &manifest)?;
        let geometry = line_geometry(&gem);
        Ok(Record {
            engine: file.engine,
            hash: file.manifest_hash,
            derived_digest: file.derived_digest,
            manifest,
            derived: d,
            gem,
            geometry,
        })
    }

    /// The line task's geometry, for code that runs on line-task records
    /// only (the line task's summaries and report): every caller checks the
    /// task first (the sequence code reads the GEM for any task, and
    /// `report` and `gem --from` refuse another task's folder).
    pub fn line(&self) -> &Geometry {
        self.geometry
            .as_ref()
            .expect("line-only code is reached only for line-task records")
    }

    /// The goal's largest sensitivity, m per unit of u: the line task's
    /// |g_s| from its geometry (as every earlier release computed it),
    /// another task's largest singular value of the scaled Jacobian.
    pub fn sensitivity(&self) -> f64 {
        self.geometry
            .as_ref()
            .map_or(self.gem.sensitivities[0], |g| g.sensitivity)
    }

    /// The names of the GEM subset's components, in q order.
    pub fn subset_names(&self) -> Vec<&'static str> {
        self.gem
            .subset
            .iter()
            .map(|&i| self.gem.spec.components[i].name)
            .collect()
    }

    /// Noise multipliers, one per level.
    pub fn levels(&self) -> &[f64] {
        &self.derived.levels
    }

    /// The target, the goal's units (m numbers).
    pub fn target(&self) -> &[f64] {
        &self.manifest.target
    }

    /// The line task's target y_T, m (the last goal component's target).
    pub fn line_target(&self) -> f64 {
        self.manifest.target.last().copied().unwrap_or(f64::NAN)
    }

    /// f(q*), m (the line task; NaN for another).
    pub fn y_star(&self) -> f64 {
        self.derived.y_star.unwrap_or(f64::NAN)
    }

    /// Hessian of the line task's f at q*, SI (zeros for another task).
    pub fn hessian(&self) -> [[f64; N_TASK]; N_TASK] {
        self.derived
            .hessian
            .as_ref()
            .map_or([[0.0; N_TASK]; N_TASK], |h| matrix7(&h.values()))
    }

    /// Noise covariance at multiplier 1, SI², over the line task's
    /// components.
    pub fn covariance(&self) -> [[f64; N_TASK]; N_TASK] {
        matrix7(&self.derived.covariance.values())
    }

    /// Noise mean at multiplier 1, SI (the first 7 components).
    pub fn mean_offset(&self) -> [f64; N_TASK] {
        vector7(&self.derived.mean_offset.values())
    }

    /// Noise scale per component at multiplier 1, SI (the first 7).
    pub fn sigma(&self) -> [f64; N_TASK] {
        vector7(&self.derived.sigma.values())
    }
}

/// The derived quantities' cross-checks against the recorded manifest: the
/// plan, the subset, the task's names, the GEM rebuilt from the Jacobian
/// and the scales (its normal and tangent bases, bit for bit); the GEM.
fn cross_check(d: &Derived, manifest: &Manifest) -> Result<Manifold, RecordError> {
    let plan_ok = d.levels == manifest.levels
        && d.predictions.len() == d.levels.len()
        && d.shots_per_level == manifest.units()
        && d.chunk == manifest.chunk
        && d.chunks_per_level == manifest.chunks_per_level()
        && d.scaling == manifest.scale_name();
    if !plan_ok {
        return Err(RecordError::Disagrees(
            "derived levels, shots, chunk or scaling disagree with the recorded manifest",
        ));
    }
    let spec = manifest.spec();
    let subset = d.subset_positions(spec)?;
    if subset != manifest.subset {
        return Err(RecordError::Disagrees(
            "derived.subset disagrees with the recorded manifest",
        ));
    }
    let names: Vec<&str> = spec.components.iter().map(|c| c.name).collect();
    let goals: Vec<&str> = spec.goals.iter().map(|g| g.name).collect();
    let line = spec.m() == 1;
    let named_ok = [&d.q_star, &d.scales, &d.sigma, &d.mean_offset]
        .iter()
        .all(|v| v.names() == names)
        && d.covariance.is_over(&names)
        && line == d.y_star.is_some()
        && line == d.gradient.is_some()
        && line == d.hessian.is_some()
        && line == d.normal.is_some()
        && line == d.sensitivity.is_some()
        && line == d.goal_star.is_none()
        && line == d.jacobian.is_none()
        && line == d.hessians.is_none()
        && line == d.normal_basis.is_none()
        && line == d.sensitivities.is_none()
        && d.gradient.as_ref().is_none_or(|g| g.names() == names)
        && d.hessian.as_ref().is_none_or(|h| h.is_over(&names))
        && d.goal_star.as_ref().is_none_or(|g| g.names() == goals)
        && d.jacobian.as_ref().is_none_or(|j| {
            j.0.len() == goals.len()
                && j.0
                    .iter()
                    .zip(&goals)
                    .all(|((r, row), g)| r == g && row.names() == names)
        })
        && d.hessians
            .as_ref()
            .is_none_or(|h| h.len() == goals.len() && h.iter().all(|m| m.is_over(&names)))
        && d.predictions.iter().all(|p| p.line().is_some() == line);
    if !named_ok {
        return Err(RecordError::Disagrees(
            "the derived quantities are not keyed by the recorded task's components and goals",
        ));
    }
    let jacobian: Vec<Vec<f64>> = match (&d.gradient, &d.jacobian) {
        (Some(g), _) => vec![g.values()],
        (None, Some(j)) => j.0.iter().map(|(_, r)| r.values()).collect(),
        (None, None) => Vec::new(),
    };
    let gem = Manifold::new(
        spec,
        &d.q_star.values(),
        &jacobian,
        &d.scales.values(),
        &subset,
    )
    .map_err(|e| RecordError::Geometry(e.to_string()))?;
    let normal_ok = match (&d.normal, &d.normal_basis) {
        (Some(n), _) => *n == gem.normal_basis[0] && d.sensitivity == Some(gem.sensitivities[0]),
        (None, Some(b)) => {
            b.iter().map(Named::values).collect::<Vec<_>>() == gem.normal_basis
                && d.sensitivities.as_ref() == Some(&gem.sensitivities)
        }
        (None, None) => false,
    };
    if !normal_ok {
        return Err(RecordError::Disagrees(
            "derived.normal or derived.sensitivity disagrees with the gradient and scales",
        ));
    }
    let basis: Vec<SubsetVector> = gem
        .tangent_basis
        .iter()
        .map(|b| subset_vector(spec, &gem.subset, b))
        .collect();
    if basis != d.tangent_basis {
        return Err(RecordError::Disagrees(
            "derived.tangent_basis disagrees with the basis built from the normal",
        ));
    }
    Ok(gem)
}

/// Every name-keyed derived quantity has exactly the task's names (in any
/// order: they are put in the task's, as a JSON tool that sorts keys may
/// have left them): a missing or unknown name is an error naming the field
/// and the name, before any digest is compared.
fn check_keys(
    d: &mut Derived,
    spec: &'static airgem_core::task::TaskSpec,
) -> Result<(), RecordError> {
    let names: Vec<&str> = spec.components.iter().map(|c| c.name).collect();
    let goals: Vec<&str> = spec.goals.iter().map(|g| g.name).collect();
    fn vector(path: &str, v: &mut Named, want: &[&str]) -> Result<(), RecordError> {
        let got: Vec<String> = v.names().iter().map(|n| n.to_string()).collect();
        let field = |message: String| RecordError::Field {
            path: path.to_string(),
            message,
        };
        if let Some(m) = want.iter().find(|w| !got.iter().any(|g| g == *w)) {
            return Err(field(format!("missing field `{m}`")));
        }
        if let Some(u) = got.iter().find(|g| !want.contains(&g.as_str())) {
            return Err(field(format!(
                "unknown field `{u}`, expected one of {}",
                want.join(", ")
            )));
        }
        v.0.sort_by_key(|(n, _)| want.iter().position(|w| w == n));
        Ok(())
    }
    fn matrix(
        path: &str,
        m: &mut NamedMatrix,
        rows: &[&str],
        cols: &[&str],
    ) -> Result<(), RecordError> {
        let mut as_named = Named(m.0.iter().map(|(r, _)| (r.clone(), 0.0)).collect());
        vector(path, &mut as_named, rows)?;
        m.0.sort_by_key(|(n, _)| rows.iter().position(|w| w == n));
        for (r, row) in m.0.iter_mut() {
            vector(&format!("{path}.{r}"), row, cols)?;
        }
        Ok(())
    }
    vector("derived.q_star", &mut d.q_star, &names)?;
    vector("derived.scales", &mut d.scales, &names)?;
    vector("derived.sigma", &mut d.sigma, &names)?;
    vector("derived.mean_offset", &mut d.mean_offset, &names)?;
    matrix("derived.covariance", &mut d.covariance, &names, &names)?;
    if let Some(g) = &mut d.gradient {
        vector("derived.gradient", g, &names)?;
    }
    if let Some(h) = &mut d.hessian {
        matrix("derived.hessian", h, &names, &names)?;
    }
    if let Some(g) = &mut d.goal_star {
        vector("derived.goal_star", g, &goals)?;
    }
    if let Some(j) = &mut d.jacobian {
        matrix("derived.jacobian", j, &goals, &names)?;
    }
    for (i, h) in d.hessians.iter_mut().flatten().enumerate() {
        matrix(&format!("derived.hessians[{i}]"), h, &names, &names)?;
    }
    if let Some(q) = &mut d.sequence {
        if let Some(s) = &mut q.execution_sigma {
            vector("derived.sequence.execution_sigma", s, &names)?;
        }
        if let Some(s) = &mut q.execution_mean_offset {
            vector("derived.sequence.execution_mean_offset", s, &names)?;
        }
        if let Some(c) = &mut q.execution_covariance {
            matrix("derived.sequence.execution_covariance", c, &names, &names)?;
        }
    }
    Ok(())
}

/// The line task's geometry of a GEM of m = 1 over the line task (the same
/// numbers, bit for bit: the core's tests show it); `None` otherwise.
pub fn line_geometry(gem: &Manifold) -> Option<Geometry> {
    if gem.spec.name != airgem_core::task::Line::SPEC.name {
        return None;
    }
    let subset: Vec<Component> = gem.subset.iter().map(|&i| Component::ALL[i]).collect();
    Geometry::new(
        TaskVector(vector7(&gem.q_star)),
        vector7(&gem.jacobian[0]),
        vector7(&gem.scales),
        &subset,
    )
    .ok()
}

/// The first 7 numbers of `v` (zeros past its end).
pub(crate) fn vector7(v: &[f64]) -> [f64; N_TASK] {
    std::array::from_fn(|i| v.get(i).copied().unwrap_or(0.0))
}

/// The first 7 x 7 block of `m` (zeros past its end).
pub(crate) fn matrix7(m: &[Vec<f64>]) -> [[f64; N_TASK]; N_TASK] {
    std::array::from_fn(|i| m.get(i).map_or([0.0; N_TASK], |r| vector7(r)))
}
