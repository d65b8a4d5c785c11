//! `airgem gem`: the GEM geometry at q*, for any task (the line task's
//! m = 1 geometry; the plane task's normal and tangent spaces of its 2-D
//! goal).

use crate::cli::commands::model_args::{
    impedance_only, line_vector, ModelArgs, Resolved, ResolvedTask,
};
use crate::cli::error::CliError;
use crate::cli::names::{by_name, matrix_by_name, parse_subset, subset_by_name};
use crate::cli::parse::{Numbers, ScaleArg};
use airgem_core::gem::{hessian, Geometry, Scaling};
use airgem_core::numfmt::sig;
use airgem_core::task::{Component, TaskSpec, N_TASK};
use clap::Args;
use serde_json::json;
use std::fmt::Write;

/// Explicit scales for the task `spec`: n positive finite numbers.
pub(super) fn explicit_scales(spec: &TaskSpec, v: &[f64]) -> Result<Vec<f64>, CliError> {
    if v.len() != spec.n() {
        let shorts: Vec<&str> = spec.components.iter().map(|c| c.short).collect();
        return Err(CliError::input(format!(
            "--scale: expected {} comma-separated numbers ({}), got {}",
            spec.n(),
            shorts.join(","),
            v.len()
        )));
    }
    if let Some((c, x)) = spec
        .components
        .iter()
        .zip(v)
        .find(|(_, x)| !(x.is_finite() && **x > 0.0))
    {
        return Err(CliError::input(format!(
            "every scale must be positive and finite, got {x} for {}",
            c.name
        )));
    }
    Ok(v.to_vec())
}

/// `airgem gem` arguments.
#[derive(Args, Debug)]
#[command(allow_negative_numbers = true)]
pub struct GemArgs {
    /// Task, model, task vector (q*), target, tolerances.
    #[command(flatten)]
    pub model: ModelArgs,
    /// Axis scaling: nominal (s = |q*|, the puck's distance |P0| for the
    /// plane task's x_p0 and y_p0; default), nominal_angles_rad, unit (raw
    /// SI), sigma (needs --sigma), or n comma-separated scales (SI). With
    /// --from OUT: the run's scaling (its noise std for sigma).
    #[arg(long, value_parser = crate::cli::parse::scale_arg, allow_hyphen_values = true)]
    pub scale: Option<ScaleArg>,
    /// Noise standard deviations per component (n numbers, SI), for --scale
    /// sigma; for the plane task also the independent Gaussian noise whose
    /// goal covariance, mean shift and UCM split are predicted.
    #[arg(long, value_parser = crate::cli::parse::task_numbers, allow_hyphen_values = true)]
    pub sigma: Option<Numbers>,
    /// Components spanned by the geometry, e.g. kO,kA,yP0 (default: all n,
    /// or the run's subset with --from OUT).
    #[arg(long)]
    pub subset: Option<String>,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
}

/// Compute and format the GEM geometry.
pub fn run(a: &GemArgs) -> Result<String, CliError> {
    match a.model.resolve_task()? {
        ResolvedTask::Line(r) => line(a, *r),
        ResolvedTask::Plane(r) => super::gem_plane::run(a, &r),
        ResolvedTask::Driven(r) => Err(impedance_only("gem", &r)),
    }
}

fn line(a: &GemArgs, r: Resolved) -> Result<String, CliError> {
    let Resolved { q, cfg, run } = r;
    let subset = match (&a.subset, &run) {
        (Some(s), _) => parse_subset(s).map_err(CliError::input)?,
        (None, Some(rec)) => rec.line().subset.clone(),
        (None, None) => Component::ALL.to_vec(),
    };
    let scaling = match (&a.scale, &run) {
        (Some(ScaleArg::Named(s)), _) => *s,
        (Some(ScaleArg::Values(v)), _) => Scaling::Explicit(line_vector(v, "--scale <SCALE>")?),
        (None, Some(rec)) => rec.manifest.scale,
        (None, None) => Scaling::Nominal,
    };
    // The run's sigma scales are its noise std at multiplier 1.
    let sigma = match (&a.sigma, &run) {
        (Some(s), _) => Some(line_vector(s, "--sigma <SIGMA>")?),
        (None, Some(rec)) if scaling == Scaling::Sigma => Some(rec.line().scales),
        _ => None,
    };
    let sigma_given = sigma.is_some();
    let sigma = sigma.unwrap_or([0.0; N_TASK]);
    if scaling == Scaling::Sigma && !sigma_given {
        return Err(CliError::input("--scale sigma needs --sigma s1,...,s7"));
    }
    let scales = scaling
        .resolve(&q.0, &sigma, &subset)
        .map_err(|e| CliError::input(e.to_string()))?;
    let h = hessian(&q, &cfg).map_err(|e| CliError::input(format!("{} ({})", e, e.status())))?;
    let geo =
        Geometry::new(q, h.grad, scales, &subset).map_err(|e| CliError::input(e.to_string()))?;
    if a.json {
        let v = json!({
            "model": cfg.problem.model.name(),
            "q_star": by_name(&q.0),
            "y_final": h.value,
            "goal_error": h.value - cfg.problem.target,
            "target": cfg.problem.target,
            "scale": scaling.to_string(),
            "scales": by_name(&scales),
            "subset": geo.subset.iter().map(|c| c.name()).collect::<Vec<_>>(),
            "gradient": by_name(&h.grad),
            "scaled_gradient": subset_by_name(&geo.subset, &geo.scaled_gradient),
            "sensitivity": geo.sensitivity,
            "normal": subset_by_name(&geo.subset, &geo.normal),
            "tangent_basis": geo.tangent_basis.iter().map(|t| subset_by_name(&geo.subset, t)).collect::<Vec<_>>(),
            "hessian": matrix_by_name(&h.hessian),
        });
        return Ok(format!("{v}\n"));
    }
    let mut out = String::new();
    let _ = writeln!(
        out,
        "model {}   scale {}   y_final {} m   goal_error {} m",
        cfg.problem.model,
        scaling,
        sig(h.value, 12),
        sig(h.value - cfg.problem.target, 7)
    );
    let _ = writeln!(
        out,
        "sensitivity |S grad f| = {} m",
        sig(geo.sensitivity, 10)
    );
    let _ = writeln!(
        out,
        "{:<10} {:>14} {:>16} {:>16} {:>12}",
        "component", "q*", "df/dq (SI)", "s*df/dq (m)", "normal"
    );
    for (k, c) in geo.subset.iter().enumerate() {
        let i = c.index();
        let _ = writeln!(
            out,
            "{:<10} {:>14.6} {:>16.9e} {:>16.9e} {:>12.8}",
            c.name(),
            q.0[i],
            h.grad[i],
            geo.scaled_gradient[k],
            geo.normal[k]
        );
    }
    let _ = writeln!(
        out,
        "tangent basis ({} vectors, rows over {}):",
        geo.tangent_basis.len(),
        geo.subset
            .iter()
            .map(|c| c.name())
            .collect::<Vec<_>>()
            .join(",")
    );
    for t in &geo.tangent_basis {
        let _ = writeln!(
            out,
            "  [{}]",
            t.iter()
                .map(|v| format!("{v:+.8}"))
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    let _ = writeln!(out, "hessian (SI):");
    for row in &h.hessian {
        let _ = writeln!(
            out,
            "  [{}]",
            row.iter()
                .map(|v| format!("{v:+.6e}"))
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    Ok(out)
}
