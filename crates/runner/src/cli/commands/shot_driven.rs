//! `airgem shot --scheme predictive|hybrid`: one shot of an arm driven by
//! its plan, with what its moments cost (effort, peak moment, work) and,
//! with `--json`, the moments sampled every millisecond up to the strike.

use crate::cli::commands::model_args::ResolvedDriven;
use crate::cli::commands::shot::q_line;
use crate::cli::error::CliError;
use crate::cli::names::task_by_name;
use crate::experiment::TaskModel;
use airgem_core::effort::TorqueSample;
use airgem_core::error::ShotError;
use airgem_core::goal::TaskConfig;
use airgem_core::numfmt::{exact, sig};
use airgem_core::scheme::PlanScheme;
use airgem_core::task::driven::{torque_series, DrivenGoal, DrivenShot};
use airgem_core::task::{Driven, Task};
use serde_json::json;

/// The sampling interval of the torque series in `--json`, s.
pub const SERIES_DT: f64 = 1e-3;

/// What one plan shot gives, in the goal's terms.
struct Driven1 {
    goal: Vec<f64>,
    goal_error: Vec<f64>,
    strike_time: f64,
    effort: f64,
    peak_moment: f64,
    work: f64,
    series: Vec<TorqueSample>,
}

fn input(e: ShotError) -> CliError {
    CliError::input(format!("{} ({})", e, e.status()))
}

/// One shot of `q` with `cfg`, through `shoot` (the core's one-shot path)
/// and the torque series.
fn one<G, K, const N: usize>(
    q: &[f64],
    cfg: &TaskConfig<Driven<G, K>>,
    shoot: impl Fn(&[f64; N], &TaskConfig<Driven<G, K>>) -> Result<DrivenShot<G::Shot>, ShotError>,
    goal: impl Fn(&G::Shot) -> (Vec<f64>, Vec<f64>, f64),
) -> Result<Driven1, CliError>
where
    G: DrivenGoal,
    K: PlanScheme,
    Driven<G, K>: Task<Target = G::Target>,
{
    let arr: [f64; N] = q
        .try_into()
        .map_err(|_| CliError::input(format!("expected {N} numbers, got {}", q.len())))?;
    let s = shoot(&arr, cfg).map_err(input)?;
    let (g, e, t) = goal(&s.shot);
    Ok(Driven1 {
        goal: g,
        goal_error: e,
        strike_time: t,
        effort: s.effort,
        peak_moment: s.peak_moment,
        work: s.work,
        series: torque_series(q, cfg, SERIES_DT).map_err(input)?,
    })
}

/// The shot of a predictive or hybrid task, as text or JSON.
pub fn driven_shot(r: &ResolvedDriven, as_json: bool) -> Result<String, CliError> {
    use airgem_core::goal::Shot;
    use airgem_core::task::plane::PlaneShot;
    use airgem_core::task::{LineHybrid, LinePredictive, PlaneHybrid, PlanePredictive};
    let line = |s: &Shot| (vec![s.y_final], vec![s.goal_error], s.strike_time);
    let plane = |s: &PlaneShot| (s.rest.to_vec(), s.goal_error.to_vec(), s.contact_time);
    let (d, load, model) = match &r.task {
        TaskModel::LinePredictive(c) => (
            one(&r.q, c, LinePredictive::shoot, line)?,
            c.problem.task.load,
            c.problem.model,
        ),
        TaskModel::LineHybrid(c) => (
            one(&r.q, c, LineHybrid::shoot, line)?,
            c.problem.task.load,
            c.problem.model,
        ),
        TaskModel::PlanePredictive(c) => (
            one(&r.q, c, PlanePredictive::shoot, plane)?,
            c.problem.task.load,
            c.problem.model,
        ),
        TaskModel::PlaneHybrid(c) => (
            one(&r.q, c, PlaneHybrid::shoot, plane)?,
            c.problem.task.load,
            c.problem.model,
        ),
        other => unreachable!("an impedance task ({}) is not driven", other.spec()),
    };
    let spec = r.task.spec();
    let target = r.task.target();
    if as_json {
        let mut v = json!({
            "goal": r.task.kind().name(),
            "scheme": r.task.scheme().name(),
            "task": spec.name,
            "model": model.name(),
            "q": task_by_name(spec, &r.q),
            "target": if target.len() == 1 { json!(target[0]) } else { json!(target) },
            "goal_error": if d.goal_error.len() == 1 { json!(d.goal_error[0]) } else { json!(d.goal_error) },
            "strike_time": d.strike_time,
            "effort": d.effort,
            "peak_moment": d.peak_moment,
            "work": d.work,
            "load": load,
            "torque": {
                "dt": SERIES_DT,
                "t": d.series.iter().map(|s| s.t).collect::<Vec<_>>(),
                "m_o": d.series.iter().map(|s| s.m_o).collect::<Vec<_>>(),
                "m_a": d.series.iter().map(|s| s.m_a).collect::<Vec<_>>(),
            },
        });
        let obj = v.as_object_mut().expect("an object");
        for (g, x) in spec.goals.iter().zip(&d.goal) {
            obj.insert(g.name.to_string(), json!(x));
        }
        return Ok(format!("{v}\n"));
    }
    let list = |v: &[f64], digits: usize| {
        v.iter()
            .map(|x| sig(*x, digits))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let names: Vec<&str> = spec.goals.iter().map(|g| g.name).collect();
    Ok(format!(
        "task         {} (scheme {}, model {})\n\
         {}\
         goal         ({}) = ({}) m\n\
         goal_error   ({}) m (target ({}) m)\n\
         strike_time  {} s\n\
         effort       {} N^2 m^2 s (the integral of M_O^2 + M_A^2 up to the strike)\n\
         peak_moment  {} N m\n\
         work         {} J\n\
         load         {} kg at the mallet (the internal model's: 0)\n",
        spec.name,
        r.task.scheme(),
        model,
        q_line(spec, &r.q),
        names.join(", "),
        list(&d.goal, 12),
        list(&d.goal_error, 12),
        target
            .iter()
            .map(|x| exact(*x))
            .collect::<Vec<_>>()
            .join(", "),
        sig(d.strike_time, 12),
        sig(d.effort, 9),
        sig(d.peak_moment, 9),
        sig(d.work, 9),
        exact(load),
    ))
}
