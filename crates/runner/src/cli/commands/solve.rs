//! `airgem solve`: find q* with g(q*) = target by varying m components (one
//! for the line task, two for the plane task).

use crate::cli::commands::model_args::{
    impedance_only, ModelArgs, Resolved, ResolvedPlane, ResolvedTask,
};
use crate::cli::error::CliError;
use crate::cli::names::{by_name, task_by_name};
use crate::cli::parse::refused;
use airgem_core::gem::{default_tolerance, solve_for_point, solve_for_target};
use airgem_core::numfmt::{exact, sig};
use airgem_core::task::plane::Plane;
use airgem_core::task::{Component, Task};
use clap::Args;
use serde_json::json;

/// `airgem solve` arguments.
#[derive(Args, Debug)]
#[command(allow_negative_numbers = true)]
pub struct SolveArgs {
    /// Task, model, starting task vector, target, tolerances.
    #[command(flatten)]
    pub model: ModelArgs,
    /// The free components, as many as the goal has: one for the line task
    /// (kappa_o, c_o, kappa_a, c_a, theta_o0, theta_a0, y_p0 or short
    /// forms), two for the plane task (e.g. kappa_a,theta_o0).
    #[arg(long)]
    pub vary: String,
    /// Tolerance on |g(q*) - target| (Euclidean), m; finite and > 0.
    /// Default: the integrator's accuracy at the target, max(rtol |target|,
    /// atol) (7e-10 m at the defaults for the line task).
    #[arg(long, allow_hyphen_values = true)]
    pub tol: Option<f64>,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
}

/// Solve and format the result.
pub fn run(a: &SolveArgs) -> Result<String, CliError> {
    match a.model.resolve_task()? {
        ResolvedTask::Line(r) => line(a, &r),
        ResolvedTask::Plane(r) => plane(a, &r),
        ResolvedTask::Driven(r) => Err(impedance_only("solve", &r)),
    }
}

fn line(a: &SolveArgs, r: &Resolved) -> Result<String, CliError> {
    let Resolved { q, cfg, .. } = r;
    // One component, parsed as before the plane task (so its messages
    // are the previous release's, word for word).
    let vary: Component = a
        .vary
        .parse()
        .map_err(|e| CliError::input(refused("--vary <VARY>", &a.vary, e)))?;
    let target = cfg.problem.target;
    let tol = a.tol.unwrap_or_else(|| default_tolerance(cfg, target));
    let s = solve_for_target(q, cfg, target, vary, None, tol)
        .map_err(|e| CliError::input(e.to_string()))?;
    if a.json {
        let v = json!({
            "model": cfg.problem.model.name(),
            "vary": vary.name(),
            "target": target,
            "q_star": by_name(&s.q_star.0),
            "y_final": s.y_final,
            "goal_error": s.y_final - target,
            "evaluations": s.evaluations,
        });
        return Ok(format!("{v}\n"));
    }
    Ok(format!(
        "{} = {} gives y_final = {} m (target {} m, {} evaluations)\nq* = {}\n",
        vary,
        exact(s.q_star.get(vary)),
        sig(s.y_final, 15),
        exact(target),
        s.evaluations,
        s.q_star
            .0
            .iter()
            .map(|v| exact(*v))
            .collect::<Vec<_>>()
            .join(",")
    ))
}

fn plane(a: &SolveArgs, r: &ResolvedPlane) -> Result<String, CliError> {
    let spec = Plane::SPEC;
    let ResolvedPlane { q, cfg } = r;
    let vary = spec
        .indices(&a.vary)
        .map_err(|e| CliError::input(format!("--vary: {e}")))?;
    let vary: [usize; 2] = vary[..].try_into().map_err(|_| {
        CliError::input(format!(
            "--vary: the plane task's goal (x_final, y_final) has 2 components, so two components vary (e.g. --vary kappa_a,theta_o0), got {}",
            vary.len()
        ))
    })?;
    let target = cfg.problem.target;
    let norm = (target[0] * target[0] + target[1] * target[1]).sqrt();
    let tol = a
        .tol
        .unwrap_or((cfg.solver.ode.rtol * norm).max(cfg.solver.ode.atol));
    let s =
        solve_for_point(q, cfg, &target, &vary, tol).map_err(|e| CliError::input(e.to_string()))?;
    let names: Vec<&str> = vary.iter().map(|&i| spec.components[i].name).collect();
    let error = [s.value[0] - target[0], s.value[1] - target[1]];
    if a.json {
        let v = json!({
            "goal": spec.name,
            "model": cfg.problem.model.name(),
            "vary": names,
            "target": target,
            "q_star": task_by_name(spec, &s.q_star),
            "x_final": s.value[0],
            "y_final": s.value[1],
            "goal_error": error,
            "tolerance": tol,
            "evaluations": s.evaluations,
        });
        return Ok(format!("{v}\n"));
    }
    let at: Vec<String> = vary
        .iter()
        .map(|&i| format!("{} = {}", spec.components[i].name, exact(s.q_star[i])))
        .collect();
    Ok(format!(
        "{} give (x_final, y_final) = ({}, {}) m (target ({}, {}) m, |error| {} m, {} evaluations)\nq* = {}\n",
        at.join(", "),
        sig(s.value[0], 15),
        sig(s.value[1], 15),
        exact(target[0]),
        exact(target[1]),
        sig((error[0] * error[0] + error[1] * error[1]).sqrt(), 3),
        s.evaluations,
        s.q_star.iter().map(|v| exact(*v)).collect::<Vec<_>>().join(",")
    ))
}
