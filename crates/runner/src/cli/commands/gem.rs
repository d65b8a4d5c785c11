//! `airgem gem`: the GEM geometry at q*, for any task (the line task's
//! m = 1 geometry; the plane task's normal and tangent spaces of its 2-D
//! goal).

use crate::cli::commands::model_args::{ModelArgs, Resolved, ResolvedPlane, ResolvedTask};
use crate::cli::error::CliError;
use crate::cli::names::{
    by_name, goals_by_name, matrix_by_name, parse_subset, positions_by_name, subset_by_name,
    task_by_name, task_matrix_by_name,
};
use crate::cli::parse::{Numbers, ScaleArg};
use airgem_core::gem::{
    complete_goal_moments, expand_goal, hessian, hessians, linear_goal_covariance,
    quadratic_goal_moments, Geometry, Manifold, NoiseMoments, Scaling,
};
use airgem_core::numfmt::sig;
use airgem_core::task::plane::{self, Plane, N as PLANE_N};
use airgem_core::task::{Component, Task, TaskSpec, N_TASK};
use clap::Args;
use serde_json::{json, Value};
use std::fmt::Write;

/// Explicit scales for the task `spec`: n positive finite numbers.
fn explicit_scales(spec: &TaskSpec, v: &[f64]) -> Result<Vec<f64>, CliError> {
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
        ResolvedTask::Plane(r) => plane_gem(a, &r),
    }
}

fn line(a: &GemArgs, r: Resolved) -> Result<String, CliError> {
    let Resolved { q, cfg, run } = r;
    let subset = match (&a.subset, &run) {
        (Some(s), _) => parse_subset(s).map_err(CliError::input)?,
        (None, Some(rec)) => rec.geometry.subset.clone(),
        (None, None) => Component::ALL.to_vec(),
    };
    let scaling = match (&a.scale, &run) {
        (Some(ScaleArg::Named(s)), _) => *s,
        (Some(ScaleArg::Values(v)), _) => Scaling::Explicit(
            explicit_scales(airgem_core::task::Line::SPEC, v)?
                .try_into()
                .expect("7 scales checked"),
        ),
        (None, Some(rec)) => rec.manifest.scale,
        (None, None) => Scaling::Nominal,
    };
    // The run's sigma scales are its noise std at multiplier 1.
    let sigma = match (&a.sigma, &run) {
        (Some(s), _) => Some(<[f64; N_TASK]>::try_from(&s[..]).map_err(|_| {
            CliError::input(format!(
                "--sigma: expected 7 comma-separated numbers (kO,cO,kA,cA,thO0,thA0,yP0), got {}",
                s.len()
            ))
        })?),
        (None, Some(rec)) if scaling == Scaling::Sigma => Some(rec.geometry.scales),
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

/// The relative step within which `gem` looks for a change of the plane
/// task's regime (stick or slide, the rails met).
const KINK_STEP: f64 = 1e-6;

fn plane_gem(a: &GemArgs, r: &ResolvedPlane) -> Result<String, CliError> {
    let spec = Plane::SPEC;
    let ResolvedPlane { q, cfg } = r;
    let input = |e: &dyn std::fmt::Display| CliError::input(e.to_string());
    let shot_err =
        |e: airgem_core::error::ShotError| CliError::input(format!("{} ({})", e, e.status()));
    let subset: Vec<usize> = match &a.subset {
        Some(s) => spec.indices(s).map_err(|e| input(&e))?,
        None => (0..spec.n()).collect(),
    };
    let sigma: Option<[f64; PLANE_N]> = match &a.sigma {
        Some(s) => {
            let v: [f64; PLANE_N] = s[..].try_into().map_err(|_| {
                CliError::input(format!(
                    "--sigma: expected 8 comma-separated numbers (kO,cO,kA,cA,thO0,thA0,xP0,yP0), got {}",
                    s.len()
                ))
            })?;
            if let Some((c, x)) = spec
                .components
                .iter()
                .zip(v)
                .find(|(_, x)| !(x.is_finite() && *x >= 0.0))
            {
                return Err(CliError::input(format!(
                    "--sigma: every noise std must be finite and >= 0, got {x} for {}",
                    c.name
                )));
            }
            Some(v)
        }
        None => None,
    };
    let (scaling, explicit) = match &a.scale {
        Some(ScaleArg::Named(s)) => (*s, None),
        Some(ScaleArg::Values(v)) => (Scaling::Unit, Some(explicit_scales(spec, v)?)),
        None => (Scaling::Nominal, None),
    };
    if scaling == Scaling::Sigma && sigma.is_none() {
        return Err(CliError::input("--scale sigma needs --sigma s1,...,s8"));
    }
    let scales = scaling
        .resolve_for(
            spec,
            q,
            &sigma.unwrap_or([0.0; PLANE_N]),
            explicit.as_deref(),
            &subset,
        )
        .map_err(|e| input(&e))?;
    let scale_name = match &explicit {
        Some(_) => "explicit".to_string(),
        None => scaling.to_string(),
    };
    let h = hessians(q, cfg).map_err(shot_err)?;
    let jac: Vec<Vec<f64>> = h.jacobian.iter().map(|r| r.to_vec()).collect();
    let geo = Manifold::new(spec, q, &jac, &scales, &subset).map_err(|e| input(&e))?;
    let regime = plane::regime(q, cfg).map_err(shot_err)?;
    let kinks = plane::kinks_near(q, cfg, KINK_STEP).map_err(shot_err)?;
    let kink_names: Vec<&str> = kinks.iter().map(|&i| spec.components[i].name).collect();
    let t = cfg.problem.target;
    let error = [h.value[0] - t[0], h.value[1] - t[1]];
    let noise = sigma.map(|s| {
        let mut factor = [[0.0; PLANE_N]; PLANE_N];
        for (i, row) in factor.iter_mut().enumerate() {
            row[i] = s[i];
        }
        NoiseMoments::gaussian(factor)
    });
    let predictions = match &noise {
        Some(nm) => {
            let cov = nm.covariance();
            let covv: Vec<Vec<f64>> = cov.iter().map(|r| r.to_vec()).collect();
            let lin = linear_goal_covariance(&h.jacobian, &cov);
            let quad = quadratic_goal_moments(&h.jacobian, &h.hessians, nm);
            let exps = expand_goal(q, cfg, nm).map_err(shot_err)?;
            let complete = complete_goal_moments(&exps, &h.value);
            let ucm = geo.population_ucm(&covv, 2);
            Some((lin, quad, complete, ucm))
        }
        None => None,
    };
    let rails: Vec<String> = regime
        .rails
        .iter()
        .map(|r| format!("{r:?}").to_lowercase())
        .collect();
    if a.json {
        let goals = |m: &[[f64; 2]; 2]| -> Value { json!([m[0], m[1]]) };
        let noise_json = predictions.map(|(lin, quad, complete, ucm)| {
            json!({
                "sigma": task_by_name(spec, &sigma.expect("noise from sigma")),
                "linear_covariance": goals(&lin),
                "quadratic_mean_shift": goals_by_name(spec, &quad.mean_shift),
                "quadratic_covariance": goals(&quad.covariance),
                "complete_mean_shift": goals_by_name(spec, &complete.mean_shift),
                "complete_covariance": goals(&complete.covariance),
                "ucm": ucm.map(|u| json!({
                    "v_ucm": u.v_ucm, "v_ort": u.v_ort, "v_tot": u.v_tot,
                    "dv": u.dv, "dvz": u.dvz, "dvz_baseline": u.dvz_baseline,
                })),
            })
        });
        let v = json!({
            "goal": spec.name,
            "model": cfg.problem.model.name(),
            "q_star": task_by_name(spec, q),
            "x_final": h.value[0],
            "y_final": h.value[1],
            "target": t,
            "goal_error": error,
            "scale": scale_name,
            "scales": task_by_name(spec, &scales),
            "subset": geo.subset.iter().map(|&i| spec.components[i].name).collect::<Vec<_>>(),
            "jacobian": Value::Object(spec.goals.iter().zip(&jac).map(|(g, row)| (g.name.to_string(), task_by_name(spec, row))).collect()),
            "scaled_jacobian": Value::Object(spec.goals.iter().zip(&geo.scaled_jacobian).map(|(g, row)| (g.name.to_string(), positions_by_name(spec, &geo.subset, row))).collect()),
            "sensitivities": geo.sensitivities,
            "normal_basis": geo.normal_basis.iter().map(|v| positions_by_name(spec, &geo.subset, v)).collect::<Vec<_>>(),
            "goal_directions": geo.goal_directions.iter().map(|u| goals_by_name(spec, u)).collect::<Vec<_>>(),
            "tangent_basis": geo.tangent_basis.iter().map(|v| positions_by_name(spec, &geo.subset, v)).collect::<Vec<_>>(),
            "hessians": Value::Object(spec.goals.iter().zip(&h.hessians).map(|(g, m)| {
                let rows: Vec<Vec<f64>> = m.iter().map(|r| r.to_vec()).collect();
                (g.name.to_string(), task_matrix_by_name(spec, &rows))
            }).collect()),
            "regime": {"stick": regime.stick, "rails": rails},
            "smooth": kinks.is_empty(),
            "kinks_within_1e-6": kink_names,
            "noise": noise_json,
        });
        return Ok(format!("{v}\n"));
    }
    let mut out = String::new();
    let _ = writeln!(
        out,
        "goal plane   model {}   scale {}   rest ({}, {}) m   goal_error ({}, {}) m",
        cfg.problem.model,
        scale_name,
        sig(h.value[0], 12),
        sig(h.value[1], 12),
        sig(error[0], 7),
        sig(error[1], 7)
    );
    let _ = writeln!(
        out,
        "sensitivities (singular values of S J over the subset) = {} m",
        geo.sensitivities
            .iter()
            .map(|s| sig(*s, 10))
            .collect::<Vec<_>>()
            .join(", ")
    );
    let _ = writeln!(
        out,
        "regime: the contact {}, rails met: {}; {}",
        if regime.stick { "stuck" } else { "slid" },
        if rails.is_empty() {
            "none".to_string()
        } else {
            rails.join(", ")
        },
        if kinks.is_empty() {
            "smooth here: the regime is the same within 1e-6 (relative) of q* along every component"
                .to_string()
        } else {
            format!("NOT smooth here: the regime changes within 1e-6 (relative) of q* along {}; the derivatives are those of q*'s own piece", kink_names.join(", "))
        }
    );
    let _ = writeln!(
        out,
        "{:<10} {:>14} {:>16} {:>16} {:>16} {:>16} {:>12} {:>12}",
        "component",
        "q*",
        "dx_final/dq",
        "dy_final/dq",
        "s*dx_final/dq",
        "s*dy_final/dq",
        "normal 1",
        "normal 2"
    );
    for (k, &i) in geo.subset.iter().enumerate() {
        let _ = writeln!(
            out,
            "{:<10} {:>14.6} {:>16.9e} {:>16.9e} {:>16.9e} {:>16.9e} {:>12.8} {:>12.8}",
            spec.components[i].name,
            q[i],
            jac[0][i],
            jac[1][i],
            geo.scaled_jacobian[0][k],
            geo.scaled_jacobian[1][k],
            geo.normal_basis[0][k],
            geo.normal_basis[1][k]
        );
    }
    let _ = writeln!(
        out,
        "goal directions (x_final, y_final) of the normals: {}",
        geo.goal_directions
            .iter()
            .map(|u| format!("({:+.8}, {:+.8})", u[0], u[1]))
            .collect::<Vec<_>>()
            .join(", ")
    );
    let _ = writeln!(
        out,
        "tangent basis ({} vectors, rows over {}):",
        geo.tangent_basis.len(),
        geo.subset
            .iter()
            .map(|&i| spec.components[i].name)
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
    for (g, m) in spec.goals.iter().zip(&h.hessians) {
        let _ = writeln!(out, "hessian of {} (SI):", g.name);
        for row in m {
            let _ = writeln!(
                out,
                "  [{}]",
                row.iter()
                    .map(|v| format!("{v:+.6e}"))
                    .collect::<Vec<_>>()
                    .join(", ")
            );
        }
    }
    if let Some((lin, quad, complete, ucm)) = predictions {
        let m2 = |m: &[[f64; 2]; 2]| {
            format!(
                "[[{}, {}], [{}, {}]]",
                sig(m[0][0], 7),
                sig(m[0][1], 7),
                sig(m[1][0], 7),
                sig(m[1][1], 7)
            )
        };
        let _ = writeln!(
            out,
            "noise (independent Gaussian, --sigma), goal (x_final, y_final):"
        );
        let _ = writeln!(out, "  linear covariance J Sigma J^T = {} m^2", m2(&lin));
        let _ = writeln!(
            out,
            "  quadratic model: mean shift ({}, {}) m, covariance {} m^2",
            sig(quad.mean_shift[0], 7),
            sig(quad.mean_shift[1], 7),
            m2(&quad.covariance)
        );
        let _ = writeln!(
            out,
            "  complete to O(eps^4): mean shift ({}, {}) m, covariance {} m^2",
            sig(complete.mean_shift[0], 7),
            sig(complete.mean_shift[1], 7),
            m2(&complete.covariance)
        );
        if let Some(u) = ucm {
            let _ = writeln!(
                out,
                "  UCM over the subset: V_UCM {} V_ORT {} V_TOT {} dV {} dVz {} (baseline 1/2 ln((k - m)/m) = {})",
                sig(u.v_ucm, 7),
                sig(u.v_ort, 7),
                sig(u.v_tot, 7),
                sig(u.dv, 7),
                sig(u.dvz, 7),
                sig(u.dvz_baseline, 7)
            );
        }
    }
    Ok(out)
}
