//! The task an experiment runs, as one value: its typed shot configuration
//! and noise model behind [`TaskModel`] and [`TaskNoise`], with the
//! operations the data path needs (shoot a batch, derivatives at a point,
//! input checks, the solve, the noise draw and its moments) in task-sized
//! vectors.
//!
//! Invariant: every number comes from the core's typed code for the task
//! (the line task's through exactly the functions it used before tasks
//! were values, so its bytes do not change); this module only converts
//! between the task's arrays and the runner's vectors. Nothing here is
//! specific to one task but the `match` that picks its types: every task
//! but the line task runs through the generic [`super::task_ops`].

use airgem_core::batch::shoot_batch_of;
use airgem_core::batch::Batched;
use airgem_core::drive::InternalModel;
use airgem_core::error::ShotError;
use airgem_core::gem::moments::{linear_variance, RELATIVE_STEP};
use airgem_core::gem::{
    default_tolerance, expand_with, hessian, quadratic_moments, solve_for_target, NoiseMoments,
};
use airgem_core::goal::{Shot, ShotConfig, TaskConfig};
use airgem_core::pulse::Pulse;
use airgem_core::scheme::Scheme;
use airgem_core::task::driven::{driven_config, Driven};
use airgem_core::task::plane::{Plane, M as PLANE_M, N as PLANE_N};
use airgem_core::task::{
    Line, LineHybrid, LineLoaded, LinePredictive, PlaneHybrid, PlaneLoaded, PlanePredictive, Task,
    TaskKind, TaskSpec, TaskVector, WithLoad, N_TASK,
};
use airgem_sampler::{Distribution, NamedComponent, NoiseError, NoiseModel};
use rand_chacha::ChaCha12Rng;
use std::collections::HashMap;

use super::disturbance::ShotDisturbance;
use super::task_ops::{self as ops, to_array};

/// The most goal components of any task.
pub const MAX_GOAL: usize = 2;

/// One ok shot, in the schema's terms.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Outcome {
    /// The goal components (the first m are meaningful), the goal's units.
    pub goal: [f64; MAX_GOAL],
    /// Goal minus target, per component.
    pub goal_error: [f64; MAX_GOAL],
    /// Strike (contact) time, s.
    pub strike_time: f64,
    /// The puck's launch speed, m/s.
    pub puck_speed: f64,
    /// Did the contact stick (plane task; false for the line task)?
    pub stick: bool,
    /// Rail bounces (plane task; 0 for the line task).
    pub bounces: u64,
    /// The joint moments' effort up to the strike (the predictive and
    /// hybrid schemes; `None` for impedance).
    pub effort: Option<Effort>,
}

/// What the moments of an actively driven arm cost up to the strike.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Effort {
    /// ∫ (M_O² + M_A²) dt from 0 to the strike, N² m² s.
    pub effort: f64,
    /// The largest |M_O| or |M_A| up to the strike, N m.
    pub peak_moment: f64,
}

/// The task's value, gradient or Jacobian, and Hessians at a point.
#[derive(Clone, Debug, PartialEq)]
pub struct Derivatives {
    /// g(q) (m).
    pub value: Vec<f64>,
    /// dg_j/dq_i (m rows of n).
    pub jacobian: Vec<Vec<f64>>,
    /// d²g_j/dq_i dq_l (m matrices n x n).
    pub hessians: Vec<Vec<Vec<f64>>>,
}

/// The goal moments of one noise level that the summary compares with.
#[derive(Clone, Debug, PartialEq)]
pub struct GoalPredictions {
    /// The linear covariance J Σ Jᵀ (m x m); for m = 1 `gᵀΣg`.
    pub linear: Vec<Vec<f64>>,
    /// The quadratic model's mean shift (m) and covariance (m x m).
    pub quadratic_mean_shift: Vec<f64>,
    /// See `quadratic_mean_shift`.
    pub quadratic_covariance: Vec<Vec<f64>>,
    /// The O(ε⁴) mean shift (m) and covariance (m x m).
    pub complete_mean_shift: Vec<f64>,
    /// See `complete_mean_shift`.
    pub complete_covariance: Vec<Vec<f64>>,
}

/// The scheme whose task `spec` names (impedance for the line and plane
/// tasks).
pub fn scheme_of(spec: &'static TaskSpec) -> Scheme {
    Scheme::ALL
        .into_iter()
        .find(|&k| {
            TaskKind::ALL
                .iter()
                .any(|t| t.spec_for(k).name == spec.name)
        })
        .unwrap_or_default()
}

/// The configuration of the goal's task `cfg` driven by a plan scheme `K`,
/// with the internal model of the true arm and `load` kg at the mallet
/// that the internal model does not know.
pub(crate) fn driven<G: Task, K: Default>(
    cfg: &TaskConfig<G>,
    load: f64,
) -> TaskConfig<Driven<G, K>>
where
    Driven<G, K>: Task<Target = G::Target>,
{
    driven_config(
        cfg,
        Driven {
            goal: cfg.problem.task,
            scheme: K::default(),
            model: InternalModel::default(),
            load,
            pulse: None,
        },
    )
}

/// The configuration of the impedance task `cfg` whose true arm carries
/// `load` kg at the mallet and gets `pulse`, which the impedance law knows
/// nothing of.
pub(crate) fn loaded<G: Task>(
    cfg: &TaskConfig<G>,
    load: f64,
    pulse: Option<Pulse>,
) -> TaskConfig<WithLoad<G>>
where
    WithLoad<G>: Task<Target = G::Target>,
{
    cfg.with_task(WithLoad {
        goal: cfg.problem.task,
        load,
        pulse,
    })
}

/// Shoot the line task's vectors `qs` under `cfg` of a task `T` whose
/// shot is the line task's (the line task, or it with a load), appending
/// the outcomes to `out`.
fn shoot_line<T: Batched<Vector = TaskVector, Shot = Shot>>(
    cfg: &TaskConfig<T>,
    qs: &[Vec<f64>],
    out: &mut Vec<Result<Outcome, ShotError>>,
) {
    let v: Vec<TaskVector> = qs.iter().map(|q| TaskVector(to_array(q))).collect();
    let mut shots = Vec::with_capacity(v.len());
    shoot_batch_of::<T>(cfg, &v, &mut shots);
    out.extend(
        shots
            .iter()
            .map(|s| s.as_ref().map(ops::line_outcome).map_err(Clone::clone)),
    );
}

/// A task's shot configuration.
#[derive(Clone, Debug, PartialEq)]
pub enum TaskModel {
    /// The line task.
    Line(ShotConfig),
    /// The plane task.
    Plane(TaskConfig<Plane>),
    /// The line task under the predictive scheme.
    LinePredictive(TaskConfig<LinePredictive>),
    /// The line task under the hybrid scheme.
    LineHybrid(TaskConfig<LineHybrid>),
    /// The plane task under the predictive scheme.
    PlanePredictive(TaskConfig<PlanePredictive>),
    /// The plane task under the hybrid scheme.
    PlaneHybrid(TaskConfig<PlaneHybrid>),
}

/// `match` a [`TaskModel`], the line task's arm apart and every other
/// task's through the same generic expression (each arm type-checks on
/// its own task's configuration).
macro_rules! dispatch {
    ($self:expr, $cfg:ident, line => $line:expr, generic => $gen:expr) => {
        match $self {
            TaskModel::Line($cfg) => $line,
            TaskModel::Plane($cfg) => $gen,
            TaskModel::LinePredictive($cfg) => $gen,
            TaskModel::LineHybrid($cfg) => $gen,
            TaskModel::PlanePredictive($cfg) => $gen,
            TaskModel::PlaneHybrid($cfg) => $gen,
        }
    };
}

/// Every [`TaskNoise`] through one generic expression.
macro_rules! each_noise {
    ($self:expr, $m:ident => $e:expr) => {
        match $self {
            TaskNoise::Line($m) => $e,
            TaskNoise::Plane($m) => $e,
            TaskNoise::N6($m) => $e,
            TaskNoise::N7($m) => $e,
            TaskNoise::N10($m) => $e,
            TaskNoise::N11($m) => $e,
        }
    };
}

/// A task's noise model (boxed: one per experiment, and the plane's is the
/// larger).
#[derive(Clone, Debug, PartialEq)]
pub enum TaskNoise {
    /// Over the line task's 7 components.
    Line(Box<NoiseModel<N_TASK>>),
    /// Over the plane task's 8 components.
    Plane(Box<NoiseModel<PLANE_N>>),
    /// Over the 6 components of the line task's predictive scheme.
    N6(Box<NoiseModel<6>>),
    /// Over the 7 components of the plane task's predictive scheme.
    N7(Box<NoiseModel<7>>),
    /// Over the 10 components of the line task's hybrid scheme.
    N10(Box<NoiseModel<10>>),
    /// Over the 11 components of the plane task's hybrid scheme.
    N11(Box<NoiseModel<11>>),
}

pub(crate) fn vec2<const N: usize>(m: &[[f64; N]; N]) -> Vec<Vec<f64>> {
    m.iter().map(|r| r.to_vec()).collect()
}

impl TaskModel {
    /// Which task.
    pub fn kind(&self) -> TaskKind {
        match self {
            TaskModel::Line(_) | TaskModel::LinePredictive(_) | TaskModel::LineHybrid(_) => {
                TaskKind::Line
            }
            TaskModel::Plane(_) | TaskModel::PlanePredictive(_) | TaskModel::PlaneHybrid(_) => {
                TaskKind::Plane
            }
        }
    }

    /// Which control scheme.
    pub fn scheme(&self) -> Scheme {
        match self {
            TaskModel::Line(_) | TaskModel::Plane(_) => Scheme::Impedance,
            TaskModel::LinePredictive(_) | TaskModel::PlanePredictive(_) => Scheme::Predictive,
            TaskModel::LineHybrid(_) | TaskModel::PlaneHybrid(_) => Scheme::Hybrid,
        }
    }

    /// The task's names.
    pub fn spec(&self) -> &'static TaskSpec {
        self.kind().spec_for(self.scheme())
    }

    /// The target (m numbers, the goal's units).
    pub fn target(&self) -> Vec<f64> {
        dispatch!(self, c,
            line => vec![c.problem.target],
            generic => ops::target(c))
    }

    /// Shoot every task vector of `qs` (each n long, task order), in order,
    /// through the core's batch of SIMD lanes (bit for bit one shot at a
    /// time), appending to `out`.
    pub fn shoot(&self, qs: &[Vec<f64>], out: &mut Vec<Result<Outcome, ShotError>>) {
        dispatch!(self, cfg,
            line => shoot_line(cfg, qs, out),
            generic => ops::shoot(cfg, qs, out))
    }

    /// Shoot every task vector of `qs` as [`TaskModel::shoot`] does, with
    /// the true arm disturbed by `d` (the controller's internal model, if
    /// any, does not know of it). An undisturbed `d` is [`TaskModel::shoot`]
    /// itself, bit for bit.
    pub fn shoot_disturbed(
        &self,
        d: &ShotDisturbance,
        qs: &[Vec<f64>],
        out: &mut Vec<Result<Outcome, ShotError>>,
    ) {
        if !d.any() {
            return self.shoot(qs, out);
        }
        match self {
            TaskModel::Line(cfg) => {
                shoot_line::<LineLoaded>(&loaded(cfg, d.load, d.pulse), qs, out)
            }
            TaskModel::Plane(cfg) => {
                ops::shoot::<PlaneLoaded, PLANE_N, PLANE_M>(&loaded(cfg, d.load, d.pulse), qs, out)
            }
            TaskModel::LinePredictive(cfg) => ops::shoot(&with_disturbance(cfg, d), qs, out),
            TaskModel::LineHybrid(cfg) => ops::shoot(&with_disturbance(cfg, d), qs, out),
            TaskModel::PlanePredictive(cfg) => ops::shoot(&with_disturbance(cfg, d), qs, out),
            TaskModel::PlaneHybrid(cfg) => ops::shoot(&with_disturbance(cfg, d), qs, out),
        }
    }

    /// Reject a task vector whose components are outside their own ranges
    /// (each on its own, before it is fitted to the arm).
    pub fn check_components(&self, q: &[f64]) -> Result<(), ShotError> {
        dispatch!(self, cfg,
            line => {
                let _ = cfg;
                airgem_core::ranges::validate_components(&TaskVector(to_array(q)))
            },
            generic => ops::check(cfg, q))
    }

    /// Reject a task vector, or a setting of the configuration, that the
    /// task cannot shoot (a puck beyond the reach, a solver setting out of
    /// range), before anything is integrated.
    pub fn check(&self, q: &[f64]) -> Result<(), ShotError> {
        dispatch!(self, cfg,
            line => airgem_core::goal::validate(&TaskVector(to_array(q)), cfg),
            generic => ops::check(cfg, q))
    }

    /// The value, Jacobian and Hessians at `q` (exact, by dual numbers).
    pub fn derivatives(&self, q: &[f64]) -> Result<Derivatives, ShotError> {
        dispatch!(self, cfg,
            line => {
                let h = hessian(&TaskVector(to_array(q)), cfg)?;
                Ok(Derivatives {
                    value: vec![h.value],
                    jacobian: vec![h.grad.to_vec()],
                    hessians: vec![vec2(&h.hessian)],
                })
            },
            generic => ops::derivatives(cfg, q))
    }

    /// g(q) and its Jacobian at `q` (m rows of n; exact, by dual numbers),
    /// without the Hessians [`TaskModel::derivatives`] also computes.
    pub fn jacobian(&self, q: &[f64]) -> Result<(Vec<f64>, Vec<Vec<f64>>), ShotError> {
        dispatch!(self, cfg,
            line => {
                let g = airgem_core::gem::gradient(&TaskVector(to_array(q)), cfg)?;
                Ok((vec![g.value], vec![g.grad.to_vec()]))
            },
            generic => ops::value_and_jacobian(cfg, q))
    }

    /// Solve g(q*) = `target` from `q0` by varying the components `vary`
    /// (positions in q, m of them), to the core's default tolerance.
    pub fn solve(&self, q0: &[f64], target: &[f64], vary: &[usize]) -> Result<Vec<f64>, String> {
        dispatch!(self, cfg,
            line => {
                let c = airgem_core::task::Component::ALL[vary[0]];
                let s = solve_for_target(
                    &TaskVector(to_array(q0)),
                    cfg,
                    target[0],
                    c,
                    None,
                    default_tolerance(cfg, target[0]),
                )
                .map_err(|e| e.to_string())?;
                Ok(s.q_star.0.to_vec())
            },
            generic => ops::solve(cfg, q0, target, vary))
    }

    /// The goal moments of one level's noise `noise` about `q_star`, whose
    /// derivatives are `d`: the linear covariance, the quadratic model's and
    /// the complete O(ε⁴) moments (Hessians near q* + μ through `memo`, which
    /// the levels share).
    pub fn predictions(
        &self,
        q_star: &[f64],
        d: &Derivatives,
        noise: &TaskNoise,
        level: f64,
        memo: &mut HashMap<Vec<u64>, Derivatives>,
    ) -> Result<GoalPredictions, ShotError> {
        match (self, noise) {
            (TaskModel::Line(_), TaskNoise::Line(model)) => {
                let q: [f64; N_TASK] = to_array(q_star);
                let nm = model.moments_of(&q, level);
                let cov = nm.covariance();
                let grad: [f64; N_TASK] = to_array(&d.jacobian[0]);
                let hess: [[f64; N_TASK]; N_TASK] =
                    std::array::from_fn(|i| to_array(&d.hessians[0][i]));
                let quad = quadratic_moments(&grad, &hess, &nm);
                let expansion = expand_with(
                    |p: &[f64; N_TASK]| {
                        let r = cached(self, memo, p)?;
                        Ok((
                            r.value[0],
                            to_array(&r.jacobian[0]),
                            std::array::from_fn(|i| to_array(&r.hessians[0][i])),
                        ))
                    },
                    &q,
                    &nm,
                    RELATIVE_STEP,
                )?;
                let complete = expansion.moments(d.value[0]).moments;
                Ok(GoalPredictions {
                    linear: vec![vec![linear_variance(&grad, &cov)]],
                    quadratic_mean_shift: vec![quad.mean_shift],
                    quadratic_covariance: vec![vec![quad.variance]],
                    complete_mean_shift: vec![complete.mean_shift],
                    complete_covariance: vec![vec![complete.variance]],
                })
            }
            (TaskModel::Plane(_), TaskNoise::Plane(model)) => {
                ops::predictions::<PLANE_N, PLANE_M>(model, q_star, d, level, &mut |p| {
                    cached(self, memo, p)
                })
            }
            (TaskModel::LinePredictive(_), TaskNoise::N6(model)) => {
                ops::predictions::<6, 1>(model, q_star, d, level, &mut |p| cached(self, memo, p))
            }
            (TaskModel::LineHybrid(_), TaskNoise::N10(model)) => {
                ops::predictions::<10, 1>(model, q_star, d, level, &mut |p| cached(self, memo, p))
            }
            (TaskModel::PlanePredictive(_), TaskNoise::N7(model)) => {
                ops::predictions::<7, 2>(model, q_star, d, level, &mut |p| cached(self, memo, p))
            }
            (TaskModel::PlaneHybrid(_), TaskNoise::N11(model)) => {
                ops::predictions::<11, 2>(model, q_star, d, level, &mut |p| cached(self, memo, p))
            }
            _ => unreachable!("an experiment's noise is built for its own task"),
        }
    }
}

/// A plan task's configuration `cfg` with the true arm disturbed by `d`.
fn with_disturbance<G, K>(
    cfg: &TaskConfig<Driven<G, K>>,
    d: &ShotDisturbance,
) -> TaskConfig<Driven<G, K>>
where
    Driven<G, K>: Task,
{
    let mut c = *cfg;
    c.problem.task.load = d.load;
    c.problem.task.pulse = d.pulse;
    c
}

/// The derivatives at `p`, computed once per distinct point.
fn cached<const N: usize>(
    task: &TaskModel,
    memo: &mut HashMap<Vec<u64>, Derivatives>,
    p: &[f64; N],
) -> Result<Derivatives, ShotError> {
    let key: Vec<u64> = p.iter().map(|v| v.to_bits()).collect();
    if let Some(v) = memo.get(&key) {
        return Ok(v.clone());
    }
    let r = task.derivatives(p)?;
    memo.insert(key, r.clone());
    Ok(r)
}

impl TaskNoise {
    /// The noise model of task `kind`, sigma per component (n, `None`:
    /// not perturbed); an error says whether the sigmas (true) or the
    /// correlation is at fault, and what is wrong.
    pub fn for_task(
        spec: &'static TaskSpec,
        distribution: Distribution,
        sigma: &[Option<f64>],
        correlation: Option<nalgebra::DMatrix<f64>>,
    ) -> Result<TaskNoise, (bool, String)> {
        fn why<C: NamedComponent>(e: NoiseError<C>) -> (bool, String) {
            let in_sigma = matches!(
                e,
                NoiseError::InvalidSigma { .. } | NoiseError::NothingPerturbed
            );
            (in_sigma, e.to_string())
        }
        let opt = |i: usize| sigma.get(i).copied().flatten();
        fn of<const N: usize>(
            spec: &'static TaskSpec,
            distribution: Distribution,
            sigma: [Option<f64>; N],
            correlation: Option<nalgebra::DMatrix<f64>>,
        ) -> Result<Box<NoiseModel<N>>, (bool, String)> {
            NoiseModel::<N>::for_task(spec, distribution, sigma, correlation)
                .map(Box::new)
                .map_err(why)
        }
        if spec.name == Line::SPEC.name {
            return NoiseModel::new(distribution, std::array::from_fn(opt), correlation)
                .map(|m| TaskNoise::Line(Box::new(m)))
                .map_err(why);
        }
        Ok(match spec.n() {
            PLANE_N => TaskNoise::Plane(of(
                spec,
                distribution,
                std::array::from_fn(opt),
                correlation,
            )?),
            6 => TaskNoise::N6(of(
                spec,
                distribution,
                std::array::from_fn(opt),
                correlation,
            )?),
            7 => TaskNoise::N7(of(
                spec,
                distribution,
                std::array::from_fn(opt),
                correlation,
            )?),
            10 => TaskNoise::N10(of(
                spec,
                distribution,
                std::array::from_fn(opt),
                correlation,
            )?),
            11 => TaskNoise::N11(of(
                spec,
                distribution,
                std::array::from_fn(opt),
                correlation,
            )?),
            n => unreachable!("no task has {n} components"),
        })
    }

    /// One shot's task vector at `q_star` and `multiplier`, from the stream
    /// keyed by (`seed`, `level`, `shot`), appended to `out` (n numbers).
    pub fn draw_into(
        &self,
        q_star: &[f64],
        multiplier: f64,
        seed: u64,
        level: u64,
        shot: u64,
        out: &mut Vec<f64>,
    ) {
        each_noise!(self, m => out.extend(m.perturb(&to_array(q_star), multiplier, seed, level, shot)))
    }

    /// A draw at `q_star` and `multiplier` from `rng` (n numbers).
    pub fn draw_from(&self, q_star: &[f64], multiplier: f64, rng: &mut ChaCha12Rng) -> Vec<f64> {
        each_noise!(self, m => m.perturb_from(&to_array(q_star), multiplier, rng).to_vec())
    }

    /// The mean (n), standard deviations (n) and covariance (n x n) of the
    /// noise at `q_star` and `multiplier`, SI.
    pub fn moments(&self, q_star: &[f64], multiplier: f64) -> NoiseSummary {
        fn of<const N: usize>(m: &NoiseMoments<N>) -> NoiseSummary {
            NoiseSummary {
                mean: m.mean.to_vec(),
                std: m.std().to_vec(),
                covariance: vec2(&m.covariance()),
            }
        }
        each_noise!(self, m => of(&m.moments_of(&to_array(q_star), multiplier)))
    }

    /// The line task's model, for code that runs only the line task.
    pub fn line(&self) -> Option<&NoiseModel<N_TASK>> {
        match self {
            TaskNoise::Line(m) => Some(m),
            _ => None,
        }
    }
}

/// A noise model's moments at one multiplier, in task-sized vectors (SI).
#[derive(Clone, Debug, PartialEq)]
pub struct NoiseSummary {
    /// The mean offset (n).
    pub mean: Vec<f64>,
    /// The standard deviations (n).
    pub std: Vec<f64>,
    /// The covariance (n x n).
    pub covariance: Vec<Vec<f64>>,
}
