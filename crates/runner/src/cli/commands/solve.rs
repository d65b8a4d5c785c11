//! `airgem solve`: find q* with f(q*) = target by varying one component.

use crate::cli::commands::model_args::{ModelArgs, Resolved};
use crate::cli::error::CliError;
use crate::cli::names::by_name;
use airgem_core::gem::{default_tolerance, solve_for_target};
use airgem_core::numfmt::{exact, sig};
use airgem_core::task::Component;
use clap::Args;
use serde_json::json;

/// `airgem solve` arguments.
#[derive(Args, Debug)]
#[command(allow_negative_numbers = true)]
pub struct SolveArgs {
    /// Model, starting task vector, target, tolerances.
    #[command(flatten)]
    pub model: ModelArgs,
    /// The free component (kappa_o, c_o, kappa_a, c_a, theta_o0, theta_a0, y_p0 or short forms).
    #[arg(long)]
    pub vary: Component,
    /// Tolerance on |f(q*) - target|, m; finite and > 0. Default: the integrator's
    /// accuracy at the target, max(rtol |target|, atol) (7e-10 m at the defaults).
    #[arg(long, allow_hyphen_values = true)]
    pub tol: Option<f64>,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
}

/// Solve and format the result.
pub fn run(a: &SolveArgs) -> Result<String, CliError> {
    let Resolved { q, cfg, .. } = a.model.resolve()?;
    let tol = a
        .tol
        .unwrap_or_else(|| default_tolerance(&cfg, cfg.problem.target));
    let s = solve_for_target(&q, &cfg, cfg.problem.target, a.vary, None, tol)
        .map_err(|e| CliError::input(e.to_string()))?;
    if a.json {
        let v = json!({
            "model": cfg.problem.model.name(),
            "vary": a.vary.name(),
            "target": cfg.problem.target,
            "q_star": by_name(&s.q_star.0),
            "y_final": s.y_final,
            "goal_error": s.y_final - cfg.problem.target,
            "evaluations": s.evaluations,
        });
        return Ok(format!("{v}\n"));
    }
    Ok(format!(
        "{} = {} gives y_final = {} m (target {} m, {} evaluations)\nq* = {}\n",
        a.vary,
        exact(s.q_star.get(a.vary)),
        sig(s.y_final, 15),
        exact(cfg.problem.target),
        s.evaluations,
        s.q_star
            .0
            .iter()
            .map(|v| exact(*v))
            .collect::<Vec<_>>()
            .join(",")
    ))
}
