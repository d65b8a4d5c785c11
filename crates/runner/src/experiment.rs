//! A manifest resolved into everything a run needs: the shot configuration,
//! the (solved) operating point, the noise model and the GEM geometry.

use crate::manifest::Manifest;
use crate::names::{by_name, matrix_by_name, subset_by_name};
use airgem_core::gem::{hessian, solve_for_target, Geometry, Scaling};
use airgem_core::goal::ShotConfig;
use airgem_core::task::{TaskVector, N_TASK};
use airgem_sampler::{NoiseError, NoiseModel};
use serde_json::{json, Value};

/// The engine's name and version, recorded with every output.
pub const ENGINE: &str = concat!("airgem ", env!("CARGO_PKG_VERSION"));

/// A manifest resolved for execution.
#[derive(Clone, Debug)]
pub struct Experiment {
    /// The validated manifest.
    pub manifest: Manifest,
    /// Its hash.
    pub hash: String,
    /// Shot configuration (model, tolerances, target).
    pub cfg: ShotConfig,
    /// Operating point after the optional solve.
    pub q_star: TaskVector,
    /// f(q*), m.
    pub y_star: f64,
    /// Absolute noise std (or uniform width) per component at multiplier 1.
    pub sigma: [f64; N_TASK],
    /// The noise model.
    pub noise: NoiseModel,
    /// GEM geometry at q* over the subset.
    pub geometry: Geometry,
    /// Hessian of f at q*, SI.
    pub hessian: [[f64; N_TASK]; N_TASK],
}

/// Why a manifest cannot be prepared (all are input errors).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("manifest field '{path}': {message}")]
pub struct PrepareError {
    /// The manifest field responsible.
    pub path: &'static str,
    /// What went wrong.
    pub message: String,
}

impl Experiment {
    /// Resolve the manifest: solve for q*, build the noise model, compute
    /// the gradient, Hessian and GEM geometry at q*.
    pub fn prepare(manifest: Manifest) -> Result<Experiment, PrepareError> {
        let fail = |path: &'static str| move |e: String| PrepareError { path, message: e };
        let mut cfg = ShotConfig::for_model(manifest.model);
        cfg.target = manifest.target;
        cfg.solver.rtol = manifest.rtol;
        cfg.solver.atol = manifest.atol;
        let mut q_star = manifest.q_star;
        if let Some(s) = manifest.solve {
            let solved = solve_for_target(&q_star, &cfg, s.target, s.vary, None, 1e-10)
                .map_err(|e| fail("solve")(e.to_string()))?;
            q_star = solved.q_star;
        }
        let sigma_given = manifest.sigma;
        let sigma_opt: [Option<f64>; N_TASK] = std::array::from_fn(|i| {
            sigma_given[i].map(|s| {
                if manifest.relative {
                    s * q_star.0[i].abs()
                } else {
                    s
                }
            })
        });
        let sigma = sigma_opt.map(|s| s.unwrap_or(0.0));
        let correlation = manifest.correlation.as_ref().map(|rows| {
            let n = rows.len();
            let m = rows.iter().map(Vec::len).max().unwrap_or(0);
            nalgebra::DMatrix::from_fn(n, m, |i, j| rows[i].get(j).copied().unwrap_or(f64::NAN))
        });
        if let Some(rows) = &manifest.correlation {
            if rows.iter().any(|r| r.len() != rows.len()) {
                return Err(fail("noise.correlation")(
                    "must be a square matrix (every row as long as the number of rows)".into(),
                ));
            }
        }
        let noise =
            NoiseModel::new(manifest.distribution, sigma_opt, correlation).map_err(|e| {
                let path = match e {
                    NoiseError::InvalidSigma { .. } | NoiseError::NothingPerturbed => "noise.sigma",
                    _ => "noise.correlation",
                };
                fail(path)(e.to_string())
            })?;
        let h = hessian(&q_star, &cfg).map_err(|e| {
            fail("q_star")(format!(
                "the operating point cannot be evaluated: {e} ({})",
                e.status()
            ))
        })?;
        let scales = manifest
            .scale
            .resolve(&q_star.0, &sigma, &manifest.subset)
            .map_err(|e| fail("scale")(e.to_string()))?;
        let geometry = Geometry::new(q_star, h.grad, scales, &manifest.subset)
            .map_err(|e| fail("subset")(e.to_string()))?;
        let hash = manifest.hash();
        Ok(Experiment {
            manifest,
            hash,
            cfg,
            q_star,
            y_star: h.value,
            sigma,
            noise,
            geometry,
            hessian: h.hessian,
        })
    }

    /// The scaling in force.
    pub fn scaling(&self) -> Scaling {
        self.manifest.scale
    }

    /// The `derived` section of `OUT/manifest.json`.
    pub fn derived(&self) -> Value {
        let g = &self.geometry;
        let cov = self.noise.covariance();
        let cov_arr: [[f64; N_TASK]; N_TASK] =
            std::array::from_fn(|i| std::array::from_fn(|j| cov[(i, j)]));
        json!({
            "q_star": by_name(&self.q_star.0),
            "y_star": self.y_star,
            "gradient": by_name(&g.gradient),
            "hessian": matrix_by_name(&self.hessian),
            "scales": by_name(&g.scales),
            "scaling": self.scaling().to_string(),
            "subset": g.subset.iter().map(|c| c.name()).collect::<Vec<_>>(),
            "normal": subset_by_name(&g.subset, &g.normal),
            "sensitivity": g.sensitivity,
            "levels": self.manifest.levels,
            "sigma": by_name(&self.sigma),
            "covariance": matrix_by_name(&cov_arr),
            "mean_offset": by_name(&self.noise.mean_offset()),
            "shots_per_level": self.manifest.shots,
            "chunk": self.manifest.chunk,
            "chunks_per_level": self.manifest.chunks_per_level(),
        })
    }

    /// The whole `OUT/manifest.json` document.
    pub fn record(&self) -> Value {
        json!({
            "engine": ENGINE,
            "manifest_hash": self.hash,
            "manifest": self.manifest.canonical(),
            "derived": self.derived(),
        })
    }
}
