//! `airgem shot`: one evaluation of the goal function.

use crate::cli::commands::model_args::ModelArgs;
use crate::cli::error::CliError;
use crate::names::by_name;
use airgem_core::goal::shoot;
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
    let q = args.q();
    let cfg = args.config();
    let s = shoot(&q, &cfg).map_err(|e| CliError::input(format!("{} ({})", e, e.status())))?;
    if as_json {
        let v = json!({
            "model": cfg.model.name(),
            "q": by_name(&q.0),
            "target": cfg.target,
            "y_final": s.y_final,
            "goal_error": s.goal_error,
            "strike_time": s.strike_time,
            "beta": s.beta,
            "v_mallet": [s.v_mallet[0], s.v_mallet[1]],
            "puck_speed": s.puck_speed,
            "rhs_evals": s.rhs_evals,
            "steps": s.steps,
            "rtol": cfg.solver.rtol,
            "atol": cfg.solver.atol,
        });
        return Ok(format!("{v}\n"));
    }
    Ok(format!(
        "model        {}\n\
         y_final      {:.12} m\n\
         goal_error   {:+.12e} m (target {} m)\n\
         strike_time  {:.12} s\n\
         beta         {:.12} rad\n\
         v_mallet     ({:.9}, {:.9}) m/s\n\
         puck_speed   {:.9} m/s\n\
         rhs_evals    {} ({} steps)\n",
        cfg.model,
        s.y_final,
        s.goal_error,
        cfg.target,
        s.strike_time,
        s.beta,
        s.v_mallet[0],
        s.v_mallet[1],
        s.puck_speed,
        s.rhs_evals,
        s.steps
    ))
}
