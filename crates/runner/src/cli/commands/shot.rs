//! `airgem shot`: one evaluation of the goal function.

use crate::cli::commands::model_args::{ModelArgs, Resolved, ResolvedPlane, ResolvedTask};
use crate::cli::error::CliError;
use crate::cli::names::{by_name, task_by_name};
use crate::experiment::task::loaded;
use airgem_core::goal::shoot;
use airgem_core::numfmt::{exact, sig};
use airgem_core::scheme::Scheme;
use airgem_core::task::plane::{self, Plane};
use airgem_core::task::{Line, LineLoaded, PlaneLoaded, Task, TaskSpec};
use clap::Args;
use serde_json::json;

/// `airgem shot` arguments.
#[derive(Args, Debug)]
#[command(allow_negative_numbers = true)]
pub struct ShotArgs {
    /// Task, model, task vector, target, tolerances.
    #[command(flatten)]
    pub model: ModelArgs,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
}

/// Evaluate the shot and format it as text or JSON.
pub fn run(args: &ModelArgs, as_json: bool) -> Result<String, CliError> {
    // An impedance shot takes --load here (the other commands refuse it).
    let impedance = args.scheme.unwrap_or_default() == Scheme::Impedance;
    let (args, load) = match args.load.filter(|_| impedance) {
        Some(l) if l.is_finite() && l >= 0.0 => {
            let mut a = args.clone();
            a.load = None;
            (std::borrow::Cow::Owned(a), l)
        }
        Some(l) => {
            return Err(CliError::input(format!(
                "--load {l}: the point mass at the mallet must be finite and >= 0 kg"
            )))
        }
        None => (std::borrow::Cow::Borrowed(args), 0.0),
    };
    match args.resolve_task()? {
        ResolvedTask::Line(r) => line(&r, load, as_json),
        ResolvedTask::Plane(r) => plane_shot(&r, load, as_json),
        ResolvedTask::Driven(r) => super::shot_driven::driven_shot(&r, as_json),
    }
}

/// An impedance shot's error as the CLI prints it.
fn shot_error(e: airgem_core::error::ShotError) -> CliError {
    CliError::input(format!("{} ({})", e, e.status()))
}

/// A signed number with 12 significant digits.
fn signed(x: f64) -> String {
    if x >= 0.0 {
        format!("+{}", sig(x, 12))
    } else {
        sig(x, 12)
    }
}

/// The `q` line of the text output: the values, reusable as `--q`, and
/// the task's short names.
pub fn q_line(spec: &TaskSpec, q: &[f64]) -> String {
    let values: Vec<String> = q.iter().map(|v| exact(*v)).collect();
    let names: Vec<&str> = spec.components.iter().map(|c| c.short).collect();
    format!("q            {} ({})\n", values.join(","), names.join(","))
}

fn line(r: &Resolved, load: f64, as_json: bool) -> Result<String, CliError> {
    let Resolved { q, cfg, .. } = r;
    let s = if load > 0.0 {
        LineLoaded::shoot(q, &loaded(cfg, load, None))
    } else {
        shoot(q, cfg)
    }
    .map_err(shot_error)?;
    if as_json {
        let v = json!({
            "model": cfg.problem.model.name(),
            "load": load,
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
    Ok(format!(
        "model        {}{}\n\
         {}\
         y_final      {} m\n\
         goal_error   {} m (target {} m)\n\
         strike_time  {} s\n\
         beta         {} rad\n\
         v_mallet     ({}, {}) m/s\n\
         puck_speed   {} m/s\n\
         rhs_evals    {} ({} steps)\n",
        cfg.problem.model,
        load_note(load),
        q_line(Line::SPEC, &q.0),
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

/// The model line's note of an unexpected load.
fn load_note(load: f64) -> String {
    if load > 0.0 {
        format!(", an unexpected {} kg at the mallet", exact(load))
    } else {
        String::new()
    }
}

fn plane_shot(r: &ResolvedPlane, load: f64, as_json: bool) -> Result<String, CliError> {
    let ResolvedPlane { q, cfg } = r;
    let s = if load > 0.0 {
        PlaneLoaded::shoot(q, &loaded(cfg, load, None))
    } else {
        plane::shoot(q, cfg)
    }
    .map_err(shot_error)?;
    let task = &cfg.problem.task;
    let t = cfg.problem.target;
    if as_json {
        let rails = task.rails.map(|r| {
            json!({"x": r.x, "y_max": r.y_max, "restitution": r.restitution, "friction": r.friction})
        });
        let v = json!({
            "goal": Plane::SPEC.name,
            "model": cfg.problem.model.name(),
            "load": load,
            "q": task_by_name(Plane::SPEC, q),
            "target": t,
            "x_final": s.rest[0],
            "y_final": s.rest[1],
            "goal_error": s.goal_error,
            "contact": s.contact,
            "contact_time": s.contact_time,
            "mallet": s.mallet,
            "normal": s.normal,
            "v_mallet": s.v_mallet,
            "v_puck": s.v_puck,
            "spin": s.spin,
            "stick": s.stick,
            "bounces": s.bounces,
            "slide_time": s.slide_time,
            "mallet_radius": task.mallet_radius,
            "puck_radius": task.puck_radius,
            "contact_friction": task.contact_friction,
            "restitution": cfg.problem.puck.restitution,
            "rails": rails,
            "rhs_evals": s.rhs_evals,
            "steps": s.steps,
            "rtol": cfg.solver.ode.rtol,
            "atol": cfg.solver.ode.atol,
        });
        return Ok(format!("{v}\n"));
    }
    let pair = |v: [f64; 2], d: usize| format!("({}, {})", sig(v[0], d), sig(v[1], d));
    let rails = match task.rails {
        Some(r) => format!(
            "x in [{}, {}], y <= {}, e_r {}, mu_r {}",
            exact(r.x[0]),
            exact(r.x[1]),
            exact(r.y_max),
            exact(r.restitution),
            exact(r.friction)
        ),
        None => "none".to_string(),
    };
    Ok(format!(
        "goal         plane (model {}{})\n\
         {}\
         rest         {} m\n\
         goal_error   ({}, {}) m (target ({}, {}) m)\n\
         contact      {} m at t = {} s (mallet at {} m)\n\
         normal       {}\n\
         v_mallet     {} m/s\n\
         v_puck       {} m/s\n\
         spin         {} rad/s ({})\n\
         bounces      {} (rails: {})\n\
         slide_time   {} s\n\
         rhs_evals    {} ({} steps)\n",
        cfg.problem.model,
        load_note(load),
        q_line(Plane::SPEC, q),
        pair(s.rest, 12),
        signed(s.goal_error[0]),
        signed(s.goal_error[1]),
        exact(t[0]),
        exact(t[1]),
        pair(s.contact, 9),
        sig(s.contact_time, 12),
        pair(s.mallet, 9),
        pair(s.normal, 9),
        pair(s.v_mallet, 9),
        pair(s.v_puck, 9),
        sig(s.spin, 9),
        if s.stick {
            "the contact stuck"
        } else {
            "the contact slid"
        },
        s.bounces,
        rails,
        sig(s.slide_time, 9),
        s.rhs_evals,
        s.steps
    ))
}
