//! `airgem shot`: one evaluation of the goal function.

use crate::cli::commands::model_args::{ModelArgs, Resolved};
use crate::cli::error::CliError;
use crate::cli::names::by_name;
use airgem_core::goal::shoot;
use airgem_core::numfmt::{exact, sig};
use clap::Args;
use serde_json::json;

/// `airgem shot` arguments.
#[derive(Args, Debug)]
#[command(allow_negative_numbers = true)]
pub struct ShotArgs {
    /// Model, task vector, target, tolerances.
    #[command(flatten)]
    pub model: ModelArgs,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
}

/// Evaluate the shot and format it as text or JSON.
pub fn run(args: &ModelArgs, as_json: bool) -> Result<String, CliError> {
    let Resolved { q, cfg, .. } = args.resolve()?;
    let s = shoot(&q, &cfg).map_err(|e| CliError::input(format!("{} ({})", e, e.status())))?;
    if as_json {
        let v = json!({
            "model": cfg.problem.model.name(),
            "q": by_name(&q.0),
            "target": cfg.problem.target,
            "y_final": s.y_final,
            "goal_error": s.goal_error,
            "strike_time": s.strike_time,
            "beta": s.beta,
            "v_mallet": [s.v_mallet[0], s.v_mallet[1]],
            "puck_speed": s.puck_speed,
            "rhs_evals": s.rhs_evals,
            "steps": s.steps,
            "rtol": cfg.solver.ode.rtol,
            "atol": cfg.solver.ode.atol,
        });
        return Ok(format!("{v}\n"));
    }
    let signed = |x: f64| {
        if x >= 0.0 {
            format!("+{}", sig(x, 12))
        } else {
            sig(x, 12)
        }
    };
    Ok(format!(
        "model        {}\n\
         y_final      {} m\n\
         goal_error   {} m (target {} m)\n\
         strike_time  {} s\n\
         beta         {} rad\n\
         v_mallet     ({}, {}) m/s\n\
         puck_speed   {} m/s\n\
         rhs_evals    {} ({} steps)\n",
        cfg.problem.model,
        sig(s.y_final, 12),
        signed(s.goal_error),
        exact(cfg.problem.target),
        sig(s.strike_time, 12),
        sig(s.beta, 12),
        sig(s.v_mallet[0], 9),
        sig(s.v_mallet[1], 9),
        sig(s.puck_speed, 9),
        s.rhs_evals,
        s.steps
    ))
}
