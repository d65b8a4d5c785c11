//! A manifest resolved into everything a run needs: the shot configuration,
//! the (solved) operating point, the noise model and the GEM geometry.

pub(crate) mod derived;
pub(crate) mod error;
pub(crate) mod manifest;
pub(crate) mod noise;
pub(crate) mod plan;
mod raw;
pub(crate) mod record;
pub(crate) mod schema;
pub(crate) mod sequence;
mod validate;

pub use manifest::{Manifest, ManifestError};
pub use plan::{Chunk, Plan};
pub use record::Record;
pub use schema::{manifest_schema, manifest_schema_text, NAME_PATTERN, SHIPPED_SCHEMA_PATH};

use crate::experiment::derived::{Derived, Prediction, SequenceDerived, SubsetVector};
use airgem_core::error::ShotError;
use airgem_core::gem::moments::{
    expand_with, linear_variance, quadratic_moments, NoiseMoments, RELATIVE_STEP,
};
use airgem_core::gem::{default_tolerance, hessian, solve_for_target, Geometry, Scaling};
use airgem_core::goal::{validate, ShotConfig};
use airgem_core::ranges::validate_components;
use airgem_core::task::{Component, TaskVector, N_TASK};
use airgem_sampler::NoiseModel;
use std::collections::HashMap;

/// The engine's name and version, recorded with every output. Part files
/// written by another engine are never mixed with this one's.
pub const ENGINE: &str = concat!("airgem ", env!("CARGO_PKG_VERSION"), " (dataset 3)");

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
    /// The noise model (of each shot, or the process noise w of each trial).
    pub noise: NoiseModel,
    /// A sequence experiment's execution noise η, if any.
    pub execution: Option<NoiseModel>,
    /// GEM geometry at q* over the subset.
    pub geometry: Geometry,
    /// Hessian of f at q*, SI.
    pub hessian: [[f64; N_TASK]; N_TASK],
    /// The derived quantities as recorded in `OUT/manifest.json`.
    pub derived: Derived,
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
    /// Resolve the manifest: check q* and the solver settings against the
    /// core's accepted ranges ([`airgem_core::ranges`]) before anything is
    /// computed, solve for q*, build the noise model, compute the gradient,
    /// Hessian and GEM geometry at q*, and check that every derived quantity
    /// is finite at every level, so nothing about an accepted manifest can
    /// fail once its output folder exists.
    pub fn prepare(manifest: Manifest) -> Result<Experiment, PrepareError> {
        let fail = |path: &'static str| move |e: String| PrepareError { path, message: e };
        let cfg = manifest.shot_config();
        let mut q_star = manifest.q_star;
        check_inputs(&q_star, &cfg, "q_star")?;
        if let Some(s) = manifest.solve {
            let solved = solve_for_target(
                &q_star,
                &cfg,
                s.target,
                s.vary,
                None,
                default_tolerance(&cfg, s.target),
            )
            .map_err(|e| fail("solve")(e.to_string()))?;
            q_star = solved.q_star;
            check_inputs(&q_star, &cfg, "solve")?;
        }
        let (noise, sigma) = manifest.noise.resolve(&q_star.0, "noise")?;
        check_levels(&manifest, &sigma, "noise.sigma")?;
        let execution = match &manifest.execution_noise {
            None => None,
            Some(e) => {
                let (model, s) = e.resolve(&q_star.0, "execution_noise")?;
                check_levels(&manifest, &s, "execution_noise.sigma")?;
                Some((model, s))
            }
        };
        let h = hessian(&q_star, &cfg).map_err(|e| {
            fail("q_star")(format!(
                "the operating point cannot be evaluated: {e} ({})",
                e.status()
            ))
        })?;
        // `sigma` scaling uses the noise's standard deviation at multiplier 1
        // (the width / sqrt 12 for uniform01).
        let at_one = noise.moments(&q_star, 1.0);
        let scales = manifest
            .scale
            .resolve(&q_star.0, &at_one.std(), &manifest.subset)
            .map_err(|e| fail("scale")(e.to_string()))?;
        let geometry = Geometry::new(q_star, h.grad, scales, &manifest.subset)
            .map_err(|e| fail("subset")(e.to_string()))?;
        let hash = manifest.hash();
        let predictions = predict(&manifest, &cfg, &q_star, &h, &geometry, &noise)
            .map_err(|e| fail("q_star")(e))?;
        let mut derived = derive(
            &manifest,
            &q_star,
            h.value,
            &geometry,
            &h.hessian,
            &sigma,
            &at_one,
            predictions,
        );
        derived.sequence = manifest.sequence().map(|q| {
            SequenceDerived::of(
                q,
                &geometry,
                execution
                    .as_ref()
                    .map(|(model, s)| (s, model.moments(&q_star, 1.0))),
            )
        });
        if let Some((path, v)) = derived.numbers().into_iter().find(|(_, v)| !v.is_finite()) {
            return Err(fail(blame(&path))(format!(
                "{path} = {v} is not finite: the noise or operating point is out of range"
            )));
        }
        Ok(Experiment {
            manifest,
            hash,
            cfg,
            q_star,
            y_star: h.value,
            sigma,
            noise,
            execution: execution.map(|(model, _)| model),
            geometry,
            hessian: h.hessian,
            derived,
        })
    }

    /// The scaling in force.
    pub fn scaling(&self) -> Scaling {
        self.manifest.scale
    }
}

/// Reject an operating point `q` or a solver setting of `cfg` outside the
/// core's accepted ranges ([`airgem_core::ranges`]), in microseconds, with
/// one line that names the range. A component of the manifest's q* out of
/// its own range is blamed on `q_star.<component>` (e.g. `q_star.c_o`); one
/// that does not fit the arm (a puck beyond the reach), or a solved point,
/// on `whole` (`q_star` or `solve`); a solver setting or the target on its
/// own field.
fn check_inputs(q: &TaskVector, cfg: &ShotConfig, whole: &'static str) -> Result<(), PrepareError> {
    let error = |path: &'static str, e: ShotError| PrepareError {
        path,
        message: e.to_string(),
    };
    validate_components(q).map_err(|e| {
        let path = match &e {
            ShotError::InvalidInput { field, .. } => component_path(whole, field),
            _ => whole,
        };
        error(path, e)
    })?;
    validate(q, cfg).map_err(|e| {
        let path = match &e {
            ShotError::InvalidInput { field, .. }
                if Component::ALL.iter().all(|c| c.name() != *field) =>
            {
                field
            }
            _ => whole,
        };
        error(path, e)
    })
}

/// `q_star.<component>` for a component of the manifest's q* (`whole`
/// itself otherwise, e.g. for the solved point).
fn component_path(whole: &'static str, field: &str) -> &'static str {
    const Q_STAR: [&str; N_TASK] = [
        "q_star.kappa_o",
        "q_star.c_o",
        "q_star.kappa_a",
        "q_star.c_a",
        "q_star.theta_o0",
        "q_star.theta_a0",
        "q_star.y_p0",
    ];
    match Component::ALL.iter().position(|c| c.name() == field) {
        Some(i) if whole == "q_star" => Q_STAR[i],
        _ => whole,
    }
}

/// The manifest field to blame for a non-finite derived quantity.
fn blame(derived_path: &str) -> &'static str {
    if derived_path.starts_with("derived.sigma")
        || derived_path.starts_with("derived.covariance")
        || derived_path.starts_with("derived.mean_offset")
    {
        "noise.sigma"
    } else if derived_path.starts_with("derived.scales") {
        "scale"
    } else {
        "q_star"
    }
}

/// Reject a perturbed component whose noise variance overflows at
/// multiplier 1 (`noise.sigma`), or at a level, where it must also not
/// underflow to zero or a subnormal number (`levels`).
fn check_levels(
    m: &Manifest,
    sigma: &[f64; N_TASK],
    sigma_path: &'static str,
) -> Result<(), PrepareError> {
    for c in Component::ALL {
        let s = sigma[c.index()];
        if s != 0.0 && !(s * s).is_finite() {
            return Err(PrepareError {
                path: sigma_path,
                message: format!("{c} has a noise scale of {s:e} whose square overflows"),
            });
        }
    }
    for (i, &level) in m.levels.iter().enumerate() {
        for c in Component::ALL {
            let s = sigma[c.index()];
            if s == 0.0 || level == 0.0 {
                continue;
            }
            let sl = s * level;
            let var = sl * sl;
            if !var.is_normal() {
                return Err(PrepareError {
                    path: "levels",
                    message: format!(
                        "levels[{i}] = {level} gives {c} a noise scale of {sl:e} whose square {var:e} {}",
                        if var.is_finite() { "underflows" } else { "overflows" }
                    ),
                });
            }
        }
    }
    Ok(())
}

/// The delta-method and population predictions of every level. The
/// complete O(ε⁴) moments need Hessians at points near q* + μ; their
/// finite-difference points do not depend on the level when μ = 0, so the
/// Hessians are computed once per distinct point.
fn predict(
    m: &Manifest,
    cfg: &ShotConfig,
    q_star: &TaskVector,
    h: &airgem_core::gem::Hessian,
    geo: &Geometry,
    noise: &NoiseModel,
) -> Result<Vec<Prediction>, String> {
    type Hess = (f64, [f64; N_TASK], [[f64; N_TASK]; N_TASK]);
    let mut memo: HashMap<[u64; N_TASK], Hess> = HashMap::new();
    m.levels
        .iter()
        .enumerate()
        .map(|(i, &level)| {
            let nm = noise.moments(q_star, level);
            let cov = nm.covariance();
            let quad = quadratic_moments(&h.grad, &h.hessian, &nm);
            let expansion = expand_with(
                |q: &[f64; N_TASK]| {
                    let key = q.map(f64::to_bits);
                    if let Some(v) = memo.get(&key) {
                        return Ok(*v);
                    }
                    let r = hessian(&TaskVector(*q), cfg)?;
                    let v = (r.value, r.grad, r.hessian);
                    memo.insert(key, v);
                    Ok(v)
                },
                &q_star.0,
                &nm,
                RELATIVE_STEP,
            )
            .map_err(|e: airgem_core::error::ShotError| {
                format!(
                    "the derivatives near q* + mean noise of levels[{i}] cannot be evaluated: {e} ({})",
                    e.status()
                )
            })?;
            let complete = expansion.moments(h.value).moments;
            let pop = geo.population_ucm(&cov, m.units());
            Ok(Prediction {
                linear_std: linear_variance(&h.grad, &cov).sqrt(),
                quadratic_mean_shift: quad.mean_shift,
                quadratic_variance: quad.variance,
                complete_mean_shift: complete.mean_shift,
                complete_variance: complete.variance,
                dv_population: pop.map(|p| p.dv).filter(|v| v.is_finite()),
                dv_sd: pop.map(|p| p.dv_sd).filter(|v| v.is_finite()),
            })
        })
        .collect()
}

#[allow(clippy::too_many_arguments)]
fn derive(
    m: &Manifest,
    q_star: &TaskVector,
    y_star: f64,
    g: &Geometry,
    hessian: &[[f64; N_TASK]; N_TASK],
    sigma: &[f64; N_TASK],
    at_one: &NoiseMoments,
    predictions: Vec<Prediction>,
) -> Derived {
    Derived {
        q_star: q_star.0.into(),
        y_star,
        gradient: g.gradient.into(),
        hessian: (*hessian).into(),
        scales: g.scales.into(),
        scaling: m.scale.to_string(),
        subset: g.subset.iter().map(|c| c.name().to_string()).collect(),
        normal: g.normal.clone(),
        tangent_basis: g
            .tangent_basis
            .iter()
            .map(|b| SubsetVector::of(&g.subset, b))
            .collect(),
        sensitivity: g.sensitivity,
        levels: m.levels.clone(),
        predictions,
        sigma: (*sigma).into(),
        covariance: at_one.covariance().into(),
        mean_offset: at_one.mean.into(),
        shots_per_level: m.units(),
        chunk: m.chunk,
        chunks_per_level: m.chunks_per_level(),
        sequence: None,
    }
}
