//! `airgem gem --goal plane`: the plane task's GEM at q* (its 2-D goal's
//! Jacobian, the normal and tangent spaces with orthonormal bases, the
//! sensitivities, the Hessians, whether the goal is smooth at q*, and with
//! `--sigma` the predicted goal moments and UCM split).
//!
//! Invariant: every number printed is the core's ([`Manifold`],
//! [`hessians`], the goal moments); this module only resolves options and
//! formats.

use crate::cli::commands::gem::{explicit_scales, GemArgs};
use crate::cli::commands::model_args::ResolvedPlane;
use crate::cli::error::CliError;
use crate::cli::names::{goals_by_name, positions_by_name, task_by_name, task_matrix_by_name};
use crate::cli::parse::{Numbers, ScaleArg};
use airgem_core::error::ShotError;
use airgem_core::gem::{
    complete_goal_moments, expand_goal, hessians, linear_goal_covariance, quadratic_goal_moments,
    GoalMoments, Hessians, Manifold, NoiseMoments, Scaling, UcmSplit,
};
use airgem_core::numfmt::sig;
use airgem_core::task::plane::{self, Plane, Regime, M as PLANE_M, N as PLANE_N};
use airgem_core::task::{Task, TaskSpec};
use serde_json::{json, Value};
use std::fmt::Write;

/// The relative step within which `gem` looks for a change of the plane
/// task's regime (stick or slide, the rails met).
const KINK_STEP: f64 = 1e-6;

/// A 2 x 2 matrix of the goal's units squared.
type Goal2 = [[f64; PLANE_M]; PLANE_M];

/// The predictions for `--sigma`'s independent Gaussian noise.
struct Predictions {
    sigma: [f64; PLANE_N],
    linear: Goal2,
    quadratic: GoalMoments<PLANE_M>,
    complete: GoalMoments<PLANE_M>,
    ucm: Option<UcmSplit>,
}

/// Everything `gem --goal plane` prints.
struct PlaneGem {
    scale_name: String,
    scales: Vec<f64>,
    h: Hessians<PLANE_N, PLANE_M>,
    jac: Vec<Vec<f64>>,
    geo: Manifold,
    regime: Regime,
    kinks: Vec<&'static str>,
    error: [f64; 2],
    predictions: Option<Predictions>,
}

fn input(e: &dyn std::fmt::Display) -> CliError {
    CliError::input(e.to_string())
}

fn shot_err(e: ShotError) -> CliError {
    CliError::input(format!("{} ({})", e, e.status()))
}

/// `--sigma` for the plane task: eight finite numbers >= 0.
fn sigma(spec: &TaskSpec, s: &Numbers) -> Result<[f64; PLANE_N], CliError> {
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
    Ok(v)
}

/// The predicted goal moments and UCM split of independent Gaussian noise
/// of standard deviations `s`.
fn predictions(
    r: &ResolvedPlane,
    h: &Hessians<PLANE_N, PLANE_M>,
    geo: &Manifold,
    s: [f64; PLANE_N],
) -> Result<Predictions, CliError> {
    let mut factor = [[0.0; PLANE_N]; PLANE_N];
    for (i, row) in factor.iter_mut().enumerate() {
        row[i] = s[i];
    }
    let nm = NoiseMoments::gaussian(factor);
    let cov = nm.covariance();
    let covv: Vec<Vec<f64>> = cov.iter().map(|r| r.to_vec()).collect();
    let exps = expand_goal(&r.q, &r.cfg, &nm).map_err(shot_err)?;
    Ok(Predictions {
        sigma: s,
        linear: linear_goal_covariance(&h.jacobian, &cov),
        quadratic: quadratic_goal_moments(&h.jacobian, &h.hessians, &nm),
        complete: complete_goal_moments(&exps, &h.value),
        ucm: geo.population_ucm(&covv, 2),
    })
}

fn compute(a: &GemArgs, r: &ResolvedPlane) -> Result<PlaneGem, CliError> {
    let spec = Plane::SPEC;
    let ResolvedPlane { q, cfg } = r;
    let subset: Vec<usize> = match &a.subset {
        Some(s) => spec.indices(s).map_err(|e| input(&e))?,
        None => (0..spec.n()).collect(),
    };
    let sigma = a.sigma.as_ref().map(|s| sigma(spec, s)).transpose()?;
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
    let h = hessians(q, cfg).map_err(shot_err)?;
    let jac: Vec<Vec<f64>> = h.jacobian.iter().map(|r| r.to_vec()).collect();
    let geo = Manifold::new(spec, q, &jac, &scales, &subset).map_err(|e| input(&e))?;
    let kinks = plane::kinks_near(q, cfg, KINK_STEP).map_err(shot_err)?;
    let t = cfg.problem.target;
    let predictions = sigma.map(|s| predictions(r, &h, &geo, s)).transpose()?;
    Ok(PlaneGem {
        scale_name: match &explicit {
            Some(_) => "explicit".to_string(),
            None => scaling.to_string(),
        },
        scales,
        error: [h.value[0] - t[0], h.value[1] - t[1]],
        regime: plane::regime(q, cfg).map_err(shot_err)?,
        kinks: kinks.iter().map(|&i| spec.components[i].name).collect(),
        h,
        jac,
        geo,
        predictions,
    })
}

/// Compute and format the plane task's GEM.
pub fn run(a: &GemArgs, r: &ResolvedPlane) -> Result<String, CliError> {
    let g = compute(a, r)?;
    if a.json {
        return Ok(format!("{}\n", to_json(r, &g)));
    }
    let mut out = head(r, &g);
    table(&mut out, r, &g);
    if let Some(p) = &g.predictions {
        noise_text(&mut out, p);
    }
    Ok(out)
}

fn rails(regime: &Regime) -> Vec<String> {
    regime
        .rails
        .iter()
        .map(|r| format!("{r:?}").to_lowercase())
        .collect()
}

fn noise_json(p: &Predictions) -> Value {
    let spec = Plane::SPEC;
    let goals = |m: &Goal2| -> Value { json!([m[0], m[1]]) };
    json!({
        "sigma": task_by_name(spec, &p.sigma),
        "linear_covariance": goals(&p.linear),
        "quadratic_mean_shift": goals_by_name(spec, &p.quadratic.mean_shift),
        "quadratic_covariance": goals(&p.quadratic.covariance),
        "complete_mean_shift": goals_by_name(spec, &p.complete.mean_shift),
        "complete_covariance": goals(&p.complete.covariance),
        "ucm": p.ucm.map(|u| json!({
            "v_ucm": u.v_ucm, "v_ort": u.v_ort, "v_tot": u.v_tot,
            "dv": u.dv, "dvz": u.dvz, "dvz_baseline": u.dvz_baseline,
        })),
    })
}

fn to_json(r: &ResolvedPlane, g: &PlaneGem) -> Value {
    let spec = Plane::SPEC;
    let (geo, h) = (&g.geo, &g.h);
    let by_goal = |rows: &[Vec<f64>], f: &dyn Fn(&[f64]) -> Value| -> Value {
        Value::Object(
            spec.goals
                .iter()
                .zip(rows)
                .map(|(goal, row)| (goal.name.to_string(), f(row)))
                .collect(),
        )
    };
    let positions = |v: &[f64]| positions_by_name(spec, &geo.subset, v);
    let hessians: Vec<Value> = h
        .hessians
        .iter()
        .map(|m| task_matrix_by_name(spec, &m.iter().map(|r| r.to_vec()).collect::<Vec<_>>()))
        .collect();
    json!({
        "goal": spec.name,
        "model": r.cfg.problem.model.name(),
        "q_star": task_by_name(spec, &r.q),
        "x_final": h.value[0],
        "y_final": h.value[1],
        "target": r.cfg.problem.target,
        "goal_error": g.error,
        "scale": g.scale_name,
        "scales": task_by_name(spec, &g.scales),
        "subset": geo.subset.iter().map(|&i| spec.components[i].name).collect::<Vec<_>>(),
        "jacobian": by_goal(&g.jac, &|row| task_by_name(spec, row)),
        "scaled_jacobian": by_goal(&geo.scaled_jacobian, &positions),
        "sensitivities": geo.sensitivities,
        "normal_basis": geo.normal_basis.iter().map(|v| positions(v)).collect::<Vec<_>>(),
        "goal_directions": geo.goal_directions.iter().map(|u| goals_by_name(spec, u)).collect::<Vec<_>>(),
        "tangent_basis": geo.tangent_basis.iter().map(|v| positions(v)).collect::<Vec<_>>(),
        "hessians": Value::Object(spec.goals.iter().zip(hessians).map(|(goal, m)| (goal.name.to_string(), m)).collect()),
        "regime": {"stick": g.regime.stick, "rails": rails(&g.regime)},
        "smooth": g.kinks.is_empty(),
        "kinks_within_1e-6": g.kinks,
        "noise": g.predictions.as_ref().map(noise_json),
    })
}

/// The value, sensitivities and regime lines.
fn head(r: &ResolvedPlane, g: &PlaneGem) -> String {
    let (h, geo) = (&g.h, &g.geo);
    let mut out = String::new();
    let _ = writeln!(
        out,
        "goal plane   model {}   scale {}   rest ({}, {}) m   goal_error ({}, {}) m",
        r.cfg.problem.model,
        g.scale_name,
        sig(h.value[0], 12),
        sig(h.value[1], 12),
        sig(g.error[0], 7),
        sig(g.error[1], 7)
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
    let rails = rails(&g.regime);
    let _ = writeln!(
        out,
        "regime: the contact {}, rails met: {}; {}",
        if g.regime.stick { "stuck" } else { "slid" },
        if rails.is_empty() {
            "none".to_string()
        } else {
            rails.join(", ")
        },
        if g.kinks.is_empty() {
            "smooth here: the regime is the same within 1e-6 (relative) of q* along every component"
                .to_string()
        } else {
            format!("NOT smooth here: the regime changes within 1e-6 (relative) of q* along {}; the derivatives are those of q*'s own piece", g.kinks.join(", "))
        }
    );
    out
}

fn vector_line(out: &mut String, v: &[f64], width: &str) {
    let cells: Vec<String> = v
        .iter()
        .map(|x| match width {
            "e" => format!("{x:+.6e}"),
            _ => format!("{x:+.8}"),
        })
        .collect();
    let _ = writeln!(out, "  [{}]", cells.join(", "));
}

/// The component table, the goal directions, the tangent basis and the
/// Hessians.
fn table(out: &mut String, r: &ResolvedPlane, g: &PlaneGem) {
    let spec = Plane::SPEC;
    let (geo, jac) = (&g.geo, &g.jac);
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
            r.q[i],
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
    let names: Vec<&str> = geo
        .subset
        .iter()
        .map(|&i| spec.components[i].name)
        .collect();
    let _ = writeln!(
        out,
        "tangent basis ({} vectors, rows over {}):",
        geo.tangent_basis.len(),
        names.join(",")
    );
    for t in &geo.tangent_basis {
        vector_line(out, t, "f");
    }
    for (goal, m) in spec.goals.iter().zip(&g.h.hessians) {
        let _ = writeln!(out, "hessian of {} (SI):", goal.name);
        for row in m {
            vector_line(out, row, "e");
        }
    }
}

fn noise_text(out: &mut String, p: &Predictions) {
    let m2 = |m: &Goal2| {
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
    let _ = writeln!(
        out,
        "  linear covariance J Sigma J^T = {} m^2",
        m2(&p.linear)
    );
    for (what, mo) in [
        ("quadratic model", &p.quadratic),
        ("complete to O(eps^4)", &p.complete),
    ] {
        let _ = writeln!(
            out,
            "  {what}: mean shift ({}, {}) m, covariance {} m^2",
            sig(mo.mean_shift[0], 7),
            sig(mo.mean_shift[1], 7),
            m2(&mo.covariance)
        );
    }
    if let Some(u) = p.ucm {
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
