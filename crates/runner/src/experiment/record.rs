//! `OUT/manifest.json`: the experiment record every reader starts from. It
//! holds the engine, the canonical manifest and its hash, and the
//! [`Derived`] section with its digest. It is read back through the same
//! validating manifest parser as a manifest file, and every cross-check
//! (hash, digest, plan, geometry) is made here, once.

use crate::experiment::derived::{Derived, SubsetVector};
use crate::experiment::manifest::Manifest;
use crate::experiment::{Experiment, ENGINE};
use airgem_core::gem::Geometry;
use airgem_core::task::{TaskVector, N_TASK};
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
    /// A recorded subset component that is not a component.
    #[error(transparent)]
    Subset(#[from] airgem_core::task::UnknownComponent),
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
    /// The GEM geometry rebuilt from the derived quantities.
    pub geometry: Geometry,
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
            geometry: exp.geometry.clone(),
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
        let plan_ok = d.levels == manifest.levels
            && d.predictions.len() == d.levels.len()
            && d.shots_per_level == manifest.units()
            && d.chunk == manifest.chunk
            && d.chunks_per_level == manifest.chunks_per_level()
            && d.scaling == manifest.scale.to_string();
        if !plan_ok {
            return Err(RecordError::Disagrees(
                "derived levels, shots, chunk or scaling disagree with the recorded manifest",
            ));
        }
        let subset = d.subset_components()?;
        if subset != manifest.subset {
            return Err(RecordError::Disagrees(
                "derived.subset disagrees with the recorded manifest",
            ));
        }
        let geometry = Geometry::new(
            TaskVector(d.q_star.into()),
            d.gradient.into(),
            d.scales.into(),
            &subset,
        )
        .map_err(|e| RecordError::Geometry(e.to_string()))?;
        if geometry.normal != d.normal || geometry.sensitivity != d.sensitivity {
            return Err(RecordError::Disagrees(
                "derived.normal or derived.sensitivity disagrees with the gradient and scales",
            ));
        }
        let basis: Vec<SubsetVector> = geometry
            .tangent_basis
            .iter()
            .map(|b| SubsetVector::of(&geometry.subset, b))
            .collect();
        if basis != d.tangent_basis {
            return Err(RecordError::Disagrees(
                "derived.tangent_basis disagrees with the basis built from the normal",
            ));
        }
        Ok(Record {
            engine: file.engine,
            hash: file.manifest_hash,
            derived_digest: file.derived_digest,
            manifest,
            derived: d,
            geometry,
        })
    }

    /// Noise multipliers, one per level.
    pub fn levels(&self) -> &[f64] {
        &self.derived.levels
    }

    /// Target y_T, m.
    pub fn target(&self) -> f64 {
        self.manifest.target
    }

    /// f(q*), m.
    pub fn y_star(&self) -> f64 {
        self.derived.y_star
    }

    /// Hessian of f at q*, SI.
    pub fn hessian(&self) -> [[f64; N_TASK]; N_TASK] {
        self.derived.hessian.into()
    }

    /// Noise covariance at multiplier 1, SI².
    pub fn covariance(&self) -> [[f64; N_TASK]; N_TASK] {
        self.derived.covariance.into()
    }

    /// Noise mean at multiplier 1, SI.
    pub fn mean_offset(&self) -> [f64; N_TASK] {
        self.derived.mean_offset.into()
    }

    /// Noise scale per component at multiplier 1, SI.
    pub fn sigma(&self) -> [f64; N_TASK] {
        self.derived.sigma.into()
    }
}
