//! Reading `OUT/manifest.json` back: what `summarize` (and resume) need.

use airgem_core::gem::Geometry;
use airgem_core::task::{Component, TaskVector, N_TASK};
use serde_json::Value;
use std::path::Path;

/// The parts of `OUT/manifest.json` that summaries are computed from.
#[derive(Clone, Debug)]
pub struct Record {
    /// The whole document.
    pub json: Value,
    /// Manifest hash.
    pub hash: String,
    /// Engine that wrote it.
    pub engine: String,
    /// Noise multipliers per level.
    pub levels: Vec<f64>,
    /// Planned shots per level.
    pub shots_per_level: u64,
    /// Shots per file.
    pub chunk: u64,
    /// Target y_T, m.
    pub target: f64,
    /// GEM geometry at q*.
    pub geometry: Geometry,
    /// Hessian at q*, SI.
    pub hessian: [[f64; N_TASK]; N_TASK],
    /// Noise covariance at multiplier 1, SI^2.
    pub covariance: [[f64; N_TASK]; N_TASK],
    /// Noise mean at multiplier 1, SI.
    pub mean_offset: [f64; N_TASK],
    /// f(q*), m.
    pub y_star: f64,
}

fn vec7(v: &Value, what: &str) -> Result<[f64; N_TASK], String> {
    let mut out = [0.0; N_TASK];
    for c in Component::ALL {
        out[c.index()] = v.get(c.name()).and_then(Value::as_f64).ok_or_else(|| {
            format!(
                "manifest.json: derived.{what}.{} is missing or not a number",
                c.name()
            )
        })?;
    }
    Ok(out)
}

fn mat7(v: &Value, what: &str) -> Result<[[f64; N_TASK]; N_TASK], String> {
    let mut out = [[0.0; N_TASK]; N_TASK];
    for c in Component::ALL {
        let row = v
            .get(c.name())
            .ok_or_else(|| format!("manifest.json: derived.{what}.{} is missing", c.name()))?;
        out[c.index()] = vec7(row, what)?;
    }
    Ok(out)
}

impl Record {
    /// Read and interpret `OUT/manifest.json`.
    pub fn load(out: &Path) -> Result<Record, String> {
        let path = out.join("manifest.json");
        let text = std::fs::read_to_string(&path)
            .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
        let json: Value = serde_json::from_str(&text)
            .map_err(|e| format!("{}: not valid JSON: {e}", path.display()))?;
        Record::from_json(json)
    }

    /// Interpret a parsed `manifest.json` document.
    pub fn from_json(json: Value) -> Result<Record, String> {
        let d = json
            .get("derived")
            .ok_or("manifest.json: no 'derived' section")?;
        let s = |k: &str| {
            json.get(k)
                .and_then(Value::as_str)
                .map(str::to_string)
                .ok_or(format!("manifest.json: '{k}' missing"))
        };
        let u = |k: &str| {
            d.get(k)
                .and_then(Value::as_u64)
                .ok_or(format!("manifest.json: derived.{k} missing"))
        };
        let levels: Vec<f64> = d
            .get("levels")
            .and_then(Value::as_array)
            .map(|a| a.iter().filter_map(Value::as_f64).collect())
            .ok_or("manifest.json: derived.levels missing")?;
        let subset: Vec<Component> = d
            .get("subset")
            .and_then(Value::as_array)
            .ok_or("manifest.json: derived.subset missing")?
            .iter()
            .map(|v| {
                v.as_str()
                    .unwrap_or("")
                    .parse::<Component>()
                    .map_err(|e| e.to_string())
            })
            .collect::<Result<_, _>>()?;
        let field = |k: &str| {
            d.get(k)
                .ok_or(format!("manifest.json: derived.{k} missing"))
        };
        let q_star = TaskVector(vec7(field("q_star")?, "q_star")?);
        let gradient = vec7(field("gradient")?, "gradient")?;
        let scales = vec7(field("scales")?, "scales")?;
        let geometry = Geometry::new(q_star, gradient, scales, &subset)
            .map_err(|e| format!("manifest.json: {e}"))?;
        let target = json
            .get("manifest")
            .and_then(|m| m.get("target"))
            .and_then(Value::as_f64)
            .ok_or("manifest.json: manifest.target missing")?;
        Ok(Record {
            hash: s("manifest_hash")?,
            engine: s("engine")?,
            levels,
            shots_per_level: u("shots_per_level")?,
            chunk: u("chunk")?,
            target,
            geometry,
            hessian: mat7(field("hessian")?, "hessian")?,
            covariance: mat7(field("covariance")?, "covariance")?,
            mean_offset: vec7(field("mean_offset")?, "mean_offset")?,
            y_star: field("y_star")?
                .as_f64()
                .ok_or("manifest.json: derived.y_star is not a number")?,
            json,
        })
    }

    /// Files per level.
    pub fn chunks_per_level(&self) -> u64 {
        self.shots_per_level.div_ceil(self.chunk)
    }
}
