//! A manifest resolved into everything a run needs: the shot configuration,
//! the (solved) operating point, the noise model and the GEM geometry.

pub(crate) mod derived;
pub(crate) mod disturbance;
pub(crate) mod error;
pub(crate) mod manifest;
mod manifest_task;
pub(crate) mod noise;
pub(crate) mod plan;
mod raw;
pub(crate) mod record;
pub(crate) mod schema;
pub(crate) mod sequence;
pub(crate) mod task;
pub(crate) mod task_ops;
pub(crate) mod validate;

pub use disturbance::{DisturbanceSpec, LoadSpec, PulseSpec, ShotDisturbance};
pub use manifest::{Manifest, ManifestError};
pub use plan::{Chunk, Plan};
pub use record::Record;
pub use schema::{manifest_schema, manifest_schema_text, NAME_PATTERN, SHIPPED_SCHEMA_PATH};
pub use task::{Effort, Outcome, TaskModel, TaskNoise};

use crate::experiment::derived::{
    subset_vector, Derived, GoalPrediction, LevelPrediction, Named, NamedMatrix, Prediction,
    SequenceDerived,
};
use crate::experiment::task::{Derivatives, NoiseSummary};
use airgem_core::error::ShotError;
use airgem_core::gem::{Manifold, Scaling};
use airgem_core::task::TaskSpec;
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
    /// The task's shot configuration (model, constants, tolerances, target).
    pub task: TaskModel,
    /// Operating point after the optional solve (n, SI).
    pub q_star: Vec<f64>,
    /// The goal at q* (m).
    pub goal_star: Vec<f64>,
    /// Absolute noise std (or uniform width) per component at multiplier 1
    /// (n).
    pub sigma: Vec<f64>,
    /// The noise model (of each shot, or the process noise w of each trial).
    pub noise: TaskNoise,
    /// A sequence experiment's execution noise η, if any.
    pub execution: Option<TaskNoise>,
    /// The GEM at q* over the subset.
    pub gem: Manifold,
    /// The goal's value, Jacobian and Hessians at q*, SI.
    pub derivatives: Derivatives,
    /// The line task's geometry (the same numbers as `gem`), for code that
    /// runs the line task only; `None` for another task.
    pub geometry: Option<airgem_core::gem::Geometry>,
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
        let task = manifest.task_model();
        let spec = task.spec();
        let mut q_star = manifest.q_star.clone();
        check_inputs(&task, &q_star, "q_star")?;
        if let Some(s) = &manifest.solve {
            q_star = task
                .solve(&q_star, &s.target, &s.vary)
                .map_err(fail("solve"))?;
            check_inputs(&task, &q_star, "solve")?;
        }
        let (noise, sigma) = manifest.noise.resolve(manifest.spec(), &q_star, "noise")?;
        check_levels(&manifest, &sigma, "noise.sigma")?;
        let execution = match &manifest.execution_noise {
            None => None,
            Some(e) => {
                let (model, s) = e.resolve(manifest.spec(), &q_star, "execution_noise")?;
                check_levels(&manifest, &s, "execution_noise.sigma")?;
                Some((model, s))
            }
        };
        let d = task.derivatives(&q_star).map_err(|e| {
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
            .resolve_for(
                spec,
                &q_star,
                &at_one.std,
                manifest.explicit_scale.as_deref(),
                &manifest.subset,
            )
            .map_err(|e| fail("scale")(e.to_string()))?;
        let gem = Manifold::new(spec, &q_star, &d.jacobian, &scales, &manifest.subset)
            .map_err(|e| fail("subset")(gem_message(&e, spec)))?;
        let hash = manifest.hash();
        let predictions =
            predict(&manifest, &task, &q_star, &d, &gem, &noise).map_err(|e| fail("q_star")(e))?;
        let mut derived = derive(&manifest, &q_star, &d, &gem, &sigma, &at_one, predictions);
        derived.sequence = manifest.sequence().map(|q| {
            SequenceDerived::of(
                q,
                &gem,
                execution
                    .as_ref()
                    .map(|(model, s)| (s.as_slice(), model.moments(&q_star, 1.0)))
                    .as_ref()
                    .map(|(s, m)| (*s, m)),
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
            task,
            q_star,
            goal_star: d.value.clone(),
            sigma,
            noise,
            execution: execution.map(|(model, _)| model),
            geometry: crate::experiment::record::line_geometry(&gem),
            gem,
            derivatives: d,
            derived,
        })
    }

    /// The scaling in force.
    pub fn scaling(&self) -> Scaling {
        self.manifest.scale
    }

    /// The task's names.
    pub fn spec(&self) -> &'static TaskSpec {
        self.task.spec()
    }

    /// The line task's geometry, for code that runs the line task only
    /// (callers check the task first).
    pub fn line(&self) -> &airgem_core::gem::Geometry {
        self.geometry
            .as_ref()
            .expect("line-only code is reached only for line-task experiments")
    }

    /// The line task's f(q*), m (the last goal component of another task).
    pub fn y_star(&self) -> f64 {
        self.goal_star.last().copied().unwrap_or(f64::NAN)
    }
}

/// The message of a GEM that cannot be built: the line task's words for a
/// vanishing gradient (as every earlier release said it).
fn gem_message(e: &airgem_core::gem::ManifoldError, spec: &TaskSpec) -> String {
    match e {
        airgem_core::gem::ManifoldError::RankDeficient { .. } if spec.m() == 1 => {
            airgem_core::gem::GeometryError::ZeroGradient.to_string()
        }
        airgem_core::gem::ManifoldError::BadScale => {
            airgem_core::gem::GeometryError::BadScale.to_string()
        }
        other => other.to_string(),
    }
}

/// Reject an operating point `q` or a solver setting outside the core's
/// accepted ranges ([`airgem_core::ranges`]), in microseconds, with one
/// line that names the range. A component of the manifest's q* out of its
/// own range is blamed on `q_star.<component>` (e.g. `q_star.c_o`); one
/// that does not fit the arm (a puck beyond the reach), or a solved point,
/// on `whole` (`q_star` or `solve`); a solver setting or the target on its
/// own field.
fn check_inputs(task: &TaskModel, q: &[f64], whole: &'static str) -> Result<(), PrepareError> {
    let spec = task.spec();
    let error = |path: &'static str, e: ShotError| PrepareError {
        path,
        message: e.to_string(),
    };
    let component = |field: &str| spec.components.iter().position(|c| c.name == field);
    task.check_components(q).map_err(|e| {
        let path = match &e {
            ShotError::InvalidInput { field, .. } => match component(field) {
                Some(i) if whole == "q_star" => component_path(spec, i),
                _ => whole,
            },
            _ => whole,
        };
        error(path, e)
    })?;
    task.check(q).map_err(|e| {
        let path = match &e {
            ShotError::InvalidInput { field, .. } if component(field).is_none() => field,
            _ => whole,
        };
        error(path, e)
    })
}

/// `q_star.<component>` for component `i` of the task.
fn component_path(spec: &TaskSpec, i: usize) -> &'static str {
    const PATHS: [(&str, &str); 8] = [
        ("kappa_o", "q_star.kappa_o"),
        ("c_o", "q_star.c_o"),
        ("kappa_a", "q_star.kappa_a"),
        ("c_a", "q_star.c_a"),
        ("theta_o0", "q_star.theta_o0"),
        ("theta_a0", "q_star.theta_a0"),
        ("x_p0", "q_star.x_p0"),
        ("y_p0", "q_star.y_p0"),
    ];
    PATHS
        .iter()
        .find(|(n, _)| *n == spec.components[i].name)
        .map_or("q_star", |(_, p)| p)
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
fn check_levels(m: &Manifest, sigma: &[f64], sigma_path: &'static str) -> Result<(), PrepareError> {
    let spec = m.spec();
    for (c, &s) in spec.components.iter().zip(sigma) {
        let c = c.name;
        if s != 0.0 && !(s * s).is_finite() {
            return Err(PrepareError {
                path: sigma_path,
                message: format!("{c} has a noise scale of {s:e} whose square overflows"),
            });
        }
    }
    for (i, &level) in m.levels.iter().enumerate() {
        for (c, &s) in spec.components.iter().zip(sigma) {
            let c = c.name;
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
    task: &TaskModel,
    q_star: &[f64],
    d: &Derivatives,
    gem: &Manifold,
    noise: &TaskNoise,
) -> Result<Vec<LevelPrediction>, String> {
    let spec = task.spec();
    let goals: Vec<&str> = spec.goals.iter().map(|g| g.name).collect();
    let mut memo = HashMap::new();
    m.levels
        .iter()
        .enumerate()
        .map(|(i, &level)| {
            let p = task
                .predictions(q_star, d, noise, level, &mut memo)
                .map_err(|e: ShotError| {
                    format!(
                        "the derivatives near q* + mean noise of levels[{i}] cannot be evaluated: {e} ({})",
                        e.status()
                    )
                })?;
            let cov = noise.moments(q_star, level).covariance;
            let pop = gem.population_ucm(&cov, m.units());
            let dv_population = pop.map(|p| p.dv).filter(|v| v.is_finite());
            let dv_sd = pop.map(|p| p.dv_sd).filter(|v| v.is_finite());
            Ok(if spec.m() == 1 {
                LevelPrediction::Line(Prediction {
                    linear_std: p.linear[0][0].sqrt(),
                    quadratic_mean_shift: p.quadratic_mean_shift[0],
                    quadratic_variance: p.quadratic_covariance[0][0],
                    complete_mean_shift: p.complete_mean_shift[0],
                    complete_variance: p.complete_covariance[0][0],
                    dv_population,
                    dv_sd,
                })
            } else {
                let mat = |x: &[Vec<f64>]| NamedMatrix::of(goals.iter().copied(), &goals, x);
                LevelPrediction::Goal(GoalPrediction {
                    linear_covariance: mat(&p.linear),
                    quadratic_mean_shift: Named::of(goals.iter().copied(), &p.quadratic_mean_shift),
                    quadratic_covariance: mat(&p.quadratic_covariance),
                    complete_mean_shift: Named::of(goals.iter().copied(), &p.complete_mean_shift),
                    complete_covariance: mat(&p.complete_covariance),
                    dv_population,
                    dv_sd,
                })
            })
        })
        .collect()
}

fn derive(
    m: &Manifest,
    q_star: &[f64],
    d: &Derivatives,
    g: &Manifold,
    sigma: &[f64],
    at_one: &NoiseSummary,
    predictions: Vec<LevelPrediction>,
) -> Derived {
    let spec = m.spec();
    let goals: Vec<&str> = spec.goals.iter().map(|g| g.name).collect();
    let names: Vec<&str> = spec.components.iter().map(|c| c.name).collect();
    let line = spec.m() == 1;
    Derived {
        q_star: Named::components(spec, q_star),
        y_star: line.then(|| d.value[0]),
        goal_star: (!line).then(|| Named::of(goals.iter().copied(), &d.value)),
        gradient: line.then(|| Named::components(spec, &d.jacobian[0])),
        jacobian: (!line).then(|| NamedMatrix::of(goals.iter().copied(), &names, &d.jacobian)),
        hessian: line.then(|| NamedMatrix::components(spec, &d.hessians[0])),
        hessians: (!line).then(|| {
            d.hessians
                .iter()
                .map(|h| NamedMatrix::components(spec, h))
                .collect()
        }),
        scales: Named::components(spec, &g.scales),
        scaling: m.scale_name(),
        subset: g
            .subset
            .iter()
            .map(|&i| spec.components[i].name.to_string())
            .collect(),
        normal: line.then(|| g.normal_basis[0].clone()),
        normal_basis: (!line).then(|| {
            g.normal_basis
                .iter()
                .map(|b| subset_vector(spec, &g.subset, b))
                .collect()
        }),
        tangent_basis: g
            .tangent_basis
            .iter()
            .map(|b| subset_vector(spec, &g.subset, b))
            .collect(),
        sensitivity: line.then(|| g.sensitivities[0]),
        sensitivities: (!line).then(|| g.sensitivities.clone()),
        levels: m.levels.clone(),
        predictions,
        sigma: Named::components(spec, sigma),
        covariance: NamedMatrix::components(spec, &at_one.covariance),
        mean_offset: Named::components(spec, &at_one.mean),
        shots_per_level: m.units(),
        chunk: m.chunk,
        chunks_per_level: m.chunks_per_level(),
        sequence: None,
    }
}
