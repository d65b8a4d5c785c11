//! The data path's operations on a task of the core, written once for
//! every task type of n components and an m-D goal ([`TaskOps`]): shoot a
//! batch through the SIMD lanes, the value, Jacobian and Hessians by dual
//! numbers, the solve for a target, and the goal moments of a noise level.
//!
//! Invariant: every number is the core's generic code for the task
//! (`shoot_batch_of`, `jacobian`, `hessians`, `solve_for_point`,
//! `quadratic_goal_moments`, `expand_with`, `complete_goal_moments`); this
//! module only moves numbers between the task's arrays and the runner's
//! task-sized vectors. The line task keeps its own historical functions in
//! [`super::task`] (its bytes predate this module); every other task comes
//! through here, so a new task needs a [`TaskOps`] impl and nothing else.

use super::task::{vec2, Derivatives, Effort, GoalPredictions, Outcome};
use airgem_core::batch::{shoot_batch_of, Batched};
use airgem_core::error::ShotError;
use airgem_core::gem::moments::RELATIVE_STEP;
use airgem_core::gem::{
    complete_goal_moments, expand_with, hessians, jacobian, linear_goal_covariance,
    quadratic_goal_moments, solve_for_point,
};
use airgem_core::goal::Shot;
use airgem_core::goal::TaskConfig;
use airgem_core::task::driven::{self, DrivenShot};
use airgem_core::task::plane::{self, Plane, PlaneShot};
use airgem_core::task::{
    loaded, Goal, LineHybrid, LinePredictive, PlaneHybrid, PlaneLoaded, PlanePredictive,
};
use airgem_sampler::NoiseModel;

/// What the data path needs of a core task beyond its goal function: its
/// input checks and its shot record in the schema's terms.
pub trait TaskOps<const N: usize, const M: usize>: Goal<N, M> + Batched<Vector = [f64; N]> {
    /// Reject a task vector, or a setting of the configuration, that the
    /// task cannot shoot, before anything is integrated.
    fn check(q: &[f64; N], cfg: &TaskConfig<Self>) -> Result<(), ShotError>;
    /// One ok shot's outcome.
    fn outcome(shot: &Self::Shot) -> Outcome;
}

impl TaskOps<{ plane::N }, { plane::M }> for Plane {
    fn check(q: &[f64; plane::N], cfg: &TaskConfig<Plane>) -> Result<(), ShotError> {
        plane::validate(q, cfg)
    }

    fn outcome(s: &PlaneShot) -> Outcome {
        plane_outcome(s)
    }
}

impl TaskOps<{ plane::N }, { plane::M }> for PlaneLoaded {
    fn check(q: &[f64; plane::N], cfg: &TaskConfig<PlaneLoaded>) -> Result<(), ShotError> {
        plane::validate(q, &loaded::goal_config(cfg))
    }

    fn outcome(s: &PlaneShot) -> Outcome {
        plane_outcome(s)
    }
}

/// The line task's shot in the schema's terms.
pub(crate) fn line_outcome(s: &Shot) -> Outcome {
    Outcome {
        goal: [s.y_final, 0.0],
        goal_error: [s.goal_error, 0.0],
        strike_time: s.strike_time,
        puck_speed: s.puck_speed,
        stick: false,
        bounces: 0,
        effort: None,
    }
}

/// The plane task's shot in the schema's terms.
fn plane_outcome(s: &PlaneShot) -> Outcome {
    Outcome {
        goal: s.rest,
        goal_error: s.goal_error,
        strike_time: s.contact_time,
        puck_speed: s.v_puck[0].hypot(s.v_puck[1]),
        stick: s.stick,
        bounces: s.bounces as u64,
        effort: None,
    }
}

/// The plan tasks: the goal's outcome with the effort and the peak moment
/// up to the strike.
macro_rules! driven_ops {
    ($ty:ty, $n:expr, $m:expr, $shot:ty, $goal_outcome:ident) => {
        impl TaskOps<{ $n }, { $m }> for $ty {
            fn check(q: &[f64; $n], cfg: &TaskConfig<$ty>) -> Result<(), ShotError> {
                driven::validate(q, cfg)
            }

            fn outcome(s: &DrivenShot<$shot>) -> Outcome {
                Outcome {
                    effort: Some(Effort {
                        effort: s.effort,
                        peak_moment: s.peak_moment,
                    }),
                    ..$goal_outcome(&s.shot)
                }
            }
        }
    };
}

driven_ops!(LinePredictive, 6, 1, Shot, line_outcome);
driven_ops!(LineHybrid, 10, 1, Shot, line_outcome);
driven_ops!(PlanePredictive, 7, 2, PlaneShot, plane_outcome);
driven_ops!(PlaneHybrid, 11, 2, PlaneShot, plane_outcome);

/// Check `q` (n numbers) for `cfg`'s task.
pub(crate) fn check<T: TaskOps<N, M>, const N: usize, const M: usize>(
    cfg: &TaskConfig<T>,
    q: &[f64],
) -> Result<(), ShotError> {
    T::check(&to_array(q), cfg)
}

/// The target of `cfg`'s task (m numbers).
pub(crate) fn target<T: TaskOps<N, M>, const N: usize, const M: usize>(
    cfg: &TaskConfig<T>,
) -> Vec<f64> {
    T::target_values(&cfg.problem.target)
}

/// The first N numbers of `v` as an array (zeros past its end: callers
/// pass task-sized vectors).
pub(crate) fn to_array<const N: usize>(v: &[f64]) -> [f64; N] {
    std::array::from_fn(|i| v.get(i).copied().unwrap_or(0.0))
}

/// Shoot every task vector of `qs` in order through the core's batch of
/// SIMD lanes, appending the outcomes to `out`.
pub(crate) fn shoot<T: TaskOps<N, M>, const N: usize, const M: usize>(
    cfg: &TaskConfig<T>,
    qs: &[Vec<f64>],
    out: &mut Vec<Result<Outcome, ShotError>>,
) {
    let v: Vec<[f64; N]> = qs.iter().map(|q| to_array(q)).collect();
    let mut shots = Vec::with_capacity(v.len());
    shoot_batch_of::<T>(cfg, &v, &mut shots);
    out.extend(
        shots
            .iter()
            .map(|s| s.as_ref().map(T::outcome).map_err(Clone::clone)),
    );
}

/// g(q) and its Jacobian (m rows of n).
pub(crate) fn value_and_jacobian<T: TaskOps<N, M>, const N: usize, const M: usize>(
    cfg: &TaskConfig<T>,
    q: &[f64],
) -> Result<(Vec<f64>, Vec<Vec<f64>>), ShotError> {
    let j = jacobian::<T, N, M>(&to_array(q), cfg)?;
    Ok((
        j.value.to_vec(),
        j.jacobian.iter().map(|r| r.to_vec()).collect(),
    ))
}

/// g(q), its Jacobian and its Hessians.
pub(crate) fn derivatives<T: TaskOps<N, M>, const N: usize, const M: usize>(
    cfg: &TaskConfig<T>,
    q: &[f64],
) -> Result<Derivatives, ShotError> {
    let h = hessians::<T, N, M>(&to_array(q), cfg)?;
    Ok(Derivatives {
        value: h.value.to_vec(),
        jacobian: h.jacobian.iter().map(|r| r.to_vec()).collect(),
        hessians: h.hessians.iter().map(vec2).collect(),
    })
}

/// Solve g(q*) = `target` from `q0` by varying the m components `vary`, to
/// `airgem solve`'s tolerance: rtol of the target's distance from the
/// origin, at least atol.
pub(crate) fn solve<T: TaskOps<N, M>, const N: usize, const M: usize>(
    cfg: &TaskConfig<T>,
    q0: &[f64],
    target: &[f64],
    vary: &[usize],
) -> Result<Vec<f64>, String> {
    let t: [f64; M] = to_array(target);
    let v: [usize; M] = std::array::from_fn(|i| vary[i]);
    let norm = t.iter().map(|x| x * x).sum::<f64>().sqrt();
    let tol = (cfg.solver.ode.rtol * norm).max(cfg.solver.ode.atol);
    let s =
        solve_for_point::<T, N, M>(&to_array(q0), cfg, &t, &v, tol).map_err(|e| e.to_string())?;
    Ok(s.q_star.to_vec())
}

/// The goal moments of one level's `noise` about `q_star`, whose
/// derivatives are `d`, with the derivatives near q* + μ from `at` (the
/// caller's memo).
pub(crate) fn predictions<const N: usize, const M: usize>(
    noise: &NoiseModel<N>,
    q_star: &[f64],
    d: &Derivatives,
    level: f64,
    at: &mut dyn FnMut(&[f64; N]) -> Result<Derivatives, ShotError>,
) -> Result<GoalPredictions, ShotError> {
    let q: [f64; N] = to_array(q_star);
    let nm = noise.moments_of(&q, level);
    let jac: [[f64; N]; M] = std::array::from_fn(|k| to_array(&d.jacobian[k]));
    let hs: [[[f64; N]; N]; M] =
        std::array::from_fn(|k| std::array::from_fn(|i| to_array(&d.hessians[k][i])));
    let quad = quadratic_goal_moments(&jac, &hs, &nm);
    let cov = nm.covariance();
    let linear = linear_goal_covariance(&jac, &cov);
    let mut exps = Vec::with_capacity(M);
    for k in 0..M {
        exps.push(expand_with(
            |p: &[f64; N]| {
                let r = at(p)?;
                Ok((
                    r.value[k],
                    to_array(&r.jacobian[k]),
                    std::array::from_fn(|i| to_array(&r.hessians[k][i])),
                ))
            },
            &q,
            &nm,
            RELATIVE_STEP,
        )?);
    }
    let exps: [_; M] = std::array::from_fn(|k| exps[k].clone());
    let g: [f64; M] = to_array(&d.value);
    let complete = complete_goal_moments(&exps, &g);
    Ok(GoalPredictions {
        linear: vec2(&linear),
        quadratic_mean_shift: quad.mean_shift.to_vec(),
        quadratic_covariance: vec2(&quad.covariance),
        complete_mean_shift: complete.mean_shift.to_vec(),
        complete_covariance: vec2(&complete.covariance),
    })
}
