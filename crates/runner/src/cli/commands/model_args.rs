//! Options shared by every command that evaluates the goal function.
//!
//! Invariant: without `--goal plane` (and without `--set`) the options
//! resolve to exactly what they did before tasks were values; the plane
//! task's constants are refused for the line task, and `--from` for the
//! plane task.

use crate::cli::error::CliError;
pub use crate::cli::parse::Numbers;
use crate::experiment::record::Record;
use crate::experiment::task::driven;
use crate::experiment::TaskModel;
use crate::store::Dataset;
use airgem_core::goal::{ShotConfig, TaskConfig};
use airgem_core::model::ModelKind;
use airgem_core::scheme::Scheme;
use airgem_core::slide::Rails;
use airgem_core::task::plane::{Plane, N as PLANE_N};
use airgem_core::task::{Line, Task, TaskKind, TaskSpec, TaskVector, TaskVectorError, N_TASK};
use clap::Args;
use std::path::PathBuf;

/// Options shared by every command that evaluates the goal function.
#[derive(Args, Debug, Clone)]
pub struct ModelArgs {
    /// Use this results folder's settings: its q* (after its solve), model,
    /// target and tolerances; any option below given as well overrides them.
    /// Results folders hold line-task experiments.
    #[arg(long, value_name = "OUT")]
    pub from: Option<PathBuf>,
    /// The task: line (the thesis's puck on the y-axis, goal y_final; the
    /// default) or plane (a puck at (x_p0, y_p0) struck obliquely, goal the
    /// rest point (x_final, y_final)).
    #[arg(long)]
    pub goal: Option<TaskKind>,
    /// Control scheme: impedance (springs and dampers about rest angles, the
    /// default), predictive (the inverse dynamics of a planned joint
    /// trajectory, feed-forward) or hybrid (predictive plus impedance about
    /// the plan). It sets the task vector: theta_o_f, theta_a_f, omega_o_f,
    /// omega_a_f, t_f (hybrid: then kO, cO, kA, cA), then the puck's.
    #[arg(long)]
    pub scheme: Option<Scheme>,
    /// A point mass at the mallet, kg, that the arm carries and its
    /// controller does not know (an unexpected load): the predictive and
    /// hybrid schemes on shot and eval, the impedance scheme on shot.
    /// Default 0.
    #[arg(long, value_name = "KG")]
    pub load: Option<f64>,
    /// Dynamics model: lagrange (first principles) or thesis (Appendix A,
    /// literal; line task only). Default lagrange.
    #[arg(long)]
    pub model: Option<ModelKind>,
    /// Task vector in the task's order (SI units): kO,cO,kA,cA,thO0,thA0,yP0
    /// for line, kO,cO,kA,cA,thO0,thA0,xP0,yP0 for plane; default Table 3's
    /// q* (line) or the plane task's default.
    #[arg(long, allow_hyphen_values = true, value_parser = crate::cli::parse::task_numbers)]
    pub q: Option<Numbers>,
    /// Change one component of q (the default, --q or --from's q*) by name,
    /// e.g. --set y_p0=0.5 or --set kA=11; repeatable.
    #[arg(long, value_name = "NAME=VALUE", allow_hyphen_values = true)]
    pub set: Vec<String>,
    /// Target: y_T in m for line (default 7), X,Y in m for plane (default
    /// 1.5,5).
    #[arg(long, allow_hyphen_values = true, value_parser = crate::cli::parse::target)]
    pub target: Option<Numbers>,
    /// Relative tolerance of the integrator. Default 1e-10.
    #[arg(long)]
    pub rtol: Option<f64>,
    /// Absolute tolerance of the integrator. Default 1e-10.
    #[arg(long)]
    pub atol: Option<f64>,
    /// Plane task: the mallet's radius r_m, m. Default 0.04815.
    #[arg(long)]
    pub mallet_radius: Option<f64>,
    /// Plane task: the puck's radius r_p, m. Default 0.03165.
    #[arg(long)]
    pub puck_radius: Option<f64>,
    /// Plane task: Coulomb friction mu_c between mallet and puck. Default 0.
    #[arg(long)]
    pub contact_friction: Option<f64>,
    /// Plane task: rails x_min,x_max,y_max,restitution,friction (m, m, m,
    /// -, -). Default none.
    #[arg(long, allow_hyphen_values = true, value_parser = crate::cli::parse::numbers)]
    pub rails: Option<Numbers>,
}

/// What the options resolve to for the line task.
#[derive(Clone, Debug)]
pub struct Resolved {
    /// The task vector, SI.
    pub q: TaskVector,
    /// The shot configuration.
    pub cfg: ShotConfig,
    /// The record of the `--from` folder, if one was given.
    pub run: Option<Record>,
}

/// What the options resolve to for the plane task.
#[derive(Clone, Debug)]
pub struct ResolvedPlane {
    /// The task vector, SI.
    pub q: [f64; PLANE_N],
    /// The shot configuration.
    pub cfg: TaskConfig<Plane>,
}

/// What the options resolve to for a task of the predictive or hybrid
/// scheme.
#[derive(Clone, Debug)]
pub struct ResolvedDriven {
    /// The task vector, SI (the scheme's components).
    pub q: Vec<f64>,
    /// The task's configuration (with the hidden load).
    pub task: TaskModel,
}

/// The error of a command that runs the impedance scheme only, asked for
/// a task of another scheme.
pub fn impedance_only(command: &str, r: &ResolvedDriven) -> CliError {
    CliError::input(format!(
        "`airgem {command}` runs the impedance scheme only in this release; the {} scheme runs in manifests (\"scheme\"), `airgem shot` and `airgem eval`",
        r.task.scheme()
    ))
}

/// The resolved options of any task.
#[derive(Clone, Debug)]
pub enum ResolvedTask {
    /// The line task.
    Line(Box<Resolved>),
    /// The plane task.
    Plane(Box<ResolvedPlane>),
    /// A task of the predictive or hybrid scheme.
    Driven(Box<ResolvedDriven>),
}

impl ResolvedTask {
    /// The task's names.
    pub fn spec(&self) -> &'static TaskSpec {
        match self {
            ResolvedTask::Line(_) => Line::SPEC,
            ResolvedTask::Plane(_) => Plane::SPEC,
            ResolvedTask::Driven(r) => r.task.spec(),
        }
    }
}

/// Apply `--set name=value` changes to `q` of the task `spec`.
fn apply_sets(spec: &'static TaskSpec, q: &mut [f64], sets: &[String]) -> Result<(), CliError> {
    for s in sets {
        let (name, value) = s
            .split_once('=')
            .ok_or_else(|| CliError::input(format!("--set takes NAME=VALUE, got '{s}'")))?;
        let i = spec
            .index(name.trim())
            .map_err(|e| CliError::input(format!("--set: {e}")))?;
        q[i] = value.trim().parse::<f64>().map_err(|_| {
            CliError::input(format!(
                "--set {}: '{}' is not a number",
                name.trim(),
                value.trim()
            ))
        })?;
    }
    Ok(())
}

/// Seven numbers for the line task's `option` (`--q <Q>`, `--sigma
/// <SIGMA>`, `--scale <SCALE>`): another count is the message the option's
/// parser gave before the plane task, word for word.
pub fn line_vector(v: &Numbers, option: &str) -> Result<[f64; N_TASK], CliError> {
    <[f64; N_TASK]>::try_from(&v[..])
        .map_err(|_| CliError::input(v.refused(option, TaskVectorError::Count(v.len()))))
}

/// `--q` for the task `spec`: exactly n numbers.
fn vector(spec: &TaskSpec, v: &[f64]) -> Result<Vec<f64>, CliError> {
    if v.len() != spec.n() {
        let shorts: Vec<&str> = spec.components.iter().map(|c| c.short).collect();
        return Err(CliError::input(format!(
            "--q: expected {} comma-separated numbers ({}), got {}",
            spec.n(),
            shorts.join(","),
            v.len()
        )));
    }
    Ok(v.to_vec())
}

impl ModelArgs {
    /// The task asked for (line unless `--goal plane`).
    pub fn task(&self) -> TaskKind {
        self.goal.unwrap_or_default()
    }

    /// Resolve the options for the task asked for.
    pub fn resolve_task(&self) -> Result<ResolvedTask, CliError> {
        let scheme = self.scheme.unwrap_or_default();
        if scheme != Scheme::Impedance {
            return self
                .resolve_driven(scheme)
                .map(|r| ResolvedTask::Driven(Box::new(r)));
        }
        if self.load.is_some() {
            return Err(CliError::input(
                "--load on the impedance arm is taken by shot only (for eval, give --scheme predictive or hybrid; in a manifest, \"disturbance\")",
            ));
        }
        match self.task() {
            TaskKind::Line => self.resolve().map(|r| ResolvedTask::Line(Box::new(r))),
            TaskKind::Plane => self
                .resolve_plane()
                .map(|r| ResolvedTask::Plane(Box::new(r))),
        }
    }

    /// Resolve the options for the line task: the `--from` folder's
    /// settings (if any), with the options given on top; otherwise Table
    /// 3's q*, the lagrange model, target 7 m and tolerances 1e-10.
    pub fn resolve(&self) -> Result<Resolved, CliError> {
        for (flag, given) in [
            ("--mallet-radius", self.mallet_radius.is_some()),
            ("--puck-radius", self.puck_radius.is_some()),
            ("--contact-friction", self.contact_friction.is_some()),
            ("--rails", self.rails.is_some()),
        ] {
            if given {
                return Err(CliError::input(format!(
                    "{flag} is a constant of the plane task: give --goal plane"
                )));
            }
        }
        let run = match &self.from {
            Some(out) => Some(Dataset::open(out)?.record().clone()),
            None => None,
        };
        if let Some(rec) = &run {
            if rec.geometry.is_none() {
                let hint = if rec.manifest.task == TaskKind::Plane
                    && rec.manifest.scheme == Scheme::Impedance
                {
                    " (add --goal plane)".to_string()
                } else {
                    format!(": give its q* with --scheme {} --q …", rec.manifest.scheme)
                };
                return Err(CliError::input(format!(
                    "--from: {} holds a {} task experiment, not one of the line task{hint}",
                    self.from
                        .as_deref()
                        .unwrap_or(std::path::Path::new(""))
                        .display(),
                    rec.manifest.spec().name,
                )));
            }
        }
        let (q, mut cfg) = match &run {
            Some(rec) => (rec.line().q_star, rec.manifest.shot_config()),
            None => (TaskVector::TABLE3, ShotConfig::default()),
        };
        if let Some(m) = self.model {
            cfg.problem.model = m;
        }
        if let Some(t) = &self.target {
            // A comma is no number: `f64`'s message, as before the plane.
            cfg.problem.target = match t.1.parse::<f64>() {
                Ok(y) => y,
                Err(e) => return Err(CliError::input(t.refused("--target <TARGET>", e))),
            };
        }
        if let Some(r) = self.rtol {
            cfg.solver.ode.rtol = r;
        }
        if let Some(a) = self.atol {
            cfg.solver.ode.atol = a;
        }
        let mut q = match &self.q {
            Some(v) => TaskVector(line_vector(v, "--q <Q>")?),
            None => q,
        };
        apply_sets(Line::SPEC, &mut q.0, &self.set)?;
        Ok(Resolved { q, cfg, run })
    }

    /// Resolve the options for a task of the predictive or hybrid `scheme`:
    /// the goal's configuration (model, target, tolerances, the plane's
    /// constants) driven by the scheme's law, the hidden `--load`, and the
    /// scheme's default plan with `--q` and `--set` on top.
    pub fn resolve_driven(&self, scheme: Scheme) -> Result<ResolvedDriven, CliError> {
        if self.from.is_some() {
            return Err(CliError::input(
                "--from reads a results folder of the impedance line task: it cannot be used with --scheme",
            ));
        }
        let goal = self.task();
        let spec = goal.spec_for(scheme);
        let load = self.load.unwrap_or(0.0);
        let task = match goal {
            TaskKind::Line => {
                let mut cfg = ShotConfig::default();
                if let Some(m) = self.model {
                    cfg.problem.model = m;
                }
                if let Some(t) = &self.target {
                    cfg.problem.target = match t[..] {
                        [y] => y,
                        _ => {
                            return Err(CliError::input(format!(
                                "--target: the line task's target is one number, y_T (m), got {} numbers",
                                t.len()
                            )))
                        }
                    };
                }
                if let Some(r) = self.rtol {
                    cfg.solver.ode.rtol = r;
                }
                if let Some(a) = self.atol {
                    cfg.solver.ode.atol = a;
                }
                match scheme {
                    Scheme::Hybrid => TaskModel::LineHybrid(driven(&cfg, load)),
                    _ => TaskModel::LinePredictive(driven(&cfg, load)),
                }
            }
            TaskKind::Plane => {
                let cfg = self.plane_config(None)?;
                match scheme {
                    Scheme::Hybrid => TaskModel::PlaneHybrid(driven(&cfg, load)),
                    _ => TaskModel::PlanePredictive(driven(&cfg, load)),
                }
            }
        };
        let mut q = match &self.q {
            Some(v) => vector(spec, v)?,
            None => goal.default_q_for(scheme),
        };
        apply_sets(spec, &mut q, &self.set)?;
        Ok(ResolvedDriven { q, task })
    }

    /// Resolve the options for the plane task: its defaults with the
    /// options given on top.
    pub fn resolve_plane(&self) -> Result<ResolvedPlane, CliError> {
        let run = match &self.from {
            Some(out) => Some(Dataset::open(out)?.record().clone()),
            None => None,
        };
        let from = match &run {
            None => None,
            Some(rec) => match rec.manifest.task_model() {
                TaskModel::Plane(cfg) => {
                    let q: [f64; PLANE_N] =
                        rec.gem.q_star.clone().try_into().expect("n = 8 recorded");
                    Some((q, cfg))
                }
                _ => {
                    return Err(CliError::input(format!(
                        "--from: {} holds a {} task experiment, not one of the plane task (impedance): leave out --goal plane",
                        self.from.as_deref().unwrap_or(std::path::Path::new("")).display(),
                        rec.manifest.spec().name,
                    )))
                }
            },
        };
        let cfg = self.plane_config(from.as_ref().map(|f| f.1))?;
        let mut q: [f64; PLANE_N] = match &self.q {
            Some(v) => vector(Plane::SPEC, v)?
                .try_into()
                .expect("n = 8 numbers checked"),
            None => match &from {
                Some((q, _)) => *q,
                None => Plane::default_q().try_into().expect("n = 8"),
            },
        };
        apply_sets(Plane::SPEC, &mut q, &self.set)?;
        Ok(ResolvedPlane { q, cfg })
    }

    /// The plane task's configuration from the options: `base` (a results
    /// folder's) or the defaults, with the model, target, tolerances and the
    /// plane's constants given.
    fn plane_config(&self, base: Option<TaskConfig<Plane>>) -> Result<TaskConfig<Plane>, CliError> {
        let mut cfg = base.unwrap_or_default();
        if let Some(m) = self.model {
            cfg.problem.model = m;
        }
        if let Some(t) = &self.target {
            cfg.problem.target = Plane::target_from(t).ok_or_else(|| {
                CliError::input(format!(
                    "--target: the plane task's target is X,Y (m), got {} numbers",
                    t.len()
                ))
            })?;
        }
        if let Some(r) = self.rtol {
            cfg.solver.ode.rtol = r;
        }
        if let Some(a) = self.atol {
            cfg.solver.ode.atol = a;
        }
        let task = &mut cfg.problem.task;
        if let Some(r) = self.mallet_radius {
            task.mallet_radius = r;
        }
        if let Some(r) = self.puck_radius {
            task.puck_radius = r;
        }
        if let Some(mu) = self.contact_friction {
            task.contact_friction = mu;
        }
        if let Some(r) = &self.rails {
            let [x_min, x_max, y_max, restitution, friction] = r[..] else {
                return Err(CliError::input(format!(
                    "--rails takes x_min,x_max,y_max,restitution,friction, got {} numbers",
                    r.len()
                )));
            };
            task.rails = Some(Rails {
                x: [x_min, x_max],
                y_max,
                restitution,
                friction,
            });
        }
        Ok(cfg)
    }
}
