//! The goal function f(q) = y_final: one solve of the arm, the strike, the
//! impact and the puck's slide.
//!
//! Invariant: a shot is `Ok` only if its inputs are inside their ranges
//! ([`crate::ranges`], checked before any integration) and its result passes
//! [`crate::bound::check`] (finite, V0 > 0, within the arm's energy); every
//! other outcome is a typed [`ShotError`], reached within
//! [`SHOT_MAX_STEPS`] steps of bounded work each.

use crate::arm::{Arm, State, TABLE1_INITIAL};
use crate::error::ShotError;
use crate::model::{Dynamics, Lagrange, ModelKind, ThesisLiteral};
use crate::ode::{solve, DenseStep, Dop853, NoEvent, SolveError, Stats, Termination};
use crate::puck::Puck;
use crate::scalar::Scalar;
use crate::strike::{GridStrike, Guard, StrikeEvent, StrikeGap, StrikeRule};
use crate::task::{Line, Task, TaskVector, N_TASK};
use crate::torque::Impedance;

pub use crate::ranges::{validate, MAX_REST_ANGLE};

/// The thesis's MATLAB output grid, `linspace(0, t_final, samples)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OutputGrid {
    /// Last grid time, s (thesis: 100).
    pub t_final: f64,
    /// Number of samples including both ends (thesis: 100000).
    pub samples: u64,
}

impl Default for OutputGrid {
    fn default() -> Self {
        OutputGrid {
            t_final: 100.0,
            samples: 100_000,
        }
    }
}

impl OutputGrid {
    /// Grid spacing, s.
    pub fn dt(&self) -> f64 {
        self.t_final / (self.samples - 1) as f64
    }
}

/// Most integrator steps (accepted and rejected) one shot may take: a shot
/// that needs more is a `solver_failure`. Well-posed shots take tens of steps
/// (lagrange) to a few thousand (the thesis model at extreme stiffness, the
/// lagrange model at damping ~1e3-1e5); the bound keeps a failing shot to
/// 20k steps of work, 12-17 ms in `f64` (measured with
/// `examples/ranges.rs`; the integrator's general budget of 10^5 let it
/// take 50-150 ms), and about 25 times that for a Hessian's nested dual
/// numbers. Every step's work is bounded too (see [`crate::strike`]).
pub const SHOT_MAX_STEPS: usize = 20_000;

/// The physical problem of a shot: the arm (its equations of motion, its
/// links and its start), the puck, the time the strike may take, the task
/// and its target. What is asked, not how it is computed ([`Solver`]).
/// Defaults are the thesis's; the task is the line task unless named.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Problem<T: Task = Line> {
    /// Equations of motion.
    pub model: ModelKind,
    /// Link length and mass.
    pub arm: Arm,
    /// Impact and friction.
    pub puck: Puck,
    /// Initial arm state `[th1, w1, th2, w2]` before any rotation (rad, rad/s).
    pub initial: State<f64>,
    /// Time horizon for the strike, s (thesis: 100): a mallet that has not
    /// reached the puck by then has not struck (the problem's time span).
    pub horizon: f64,
    /// The task, with its own constants ([`crate::task`]).
    pub task: T,
    /// The goal's target, in the goal's units: y_T (m, thesis: 7 L) for the
    /// line task, (x_T, y_T) for the plane task.
    pub target: T::Target,
}

impl<T: Task> Default for Problem<T> {
    fn default() -> Self {
        Problem {
            model: ModelKind::Lagrange,
            arm: Arm::default(),
            puck: Puck::default(),
            initial: TABLE1_INITIAL,
            horizon: 100.0,
            task: T::default(),
            target: T::default_target(),
        }
    }
}

/// How a shot is computed: the integrator's settings, the thesis's output
/// grid and the strike rule. Defaults: rtol = atol = 1e-10, a step budget
/// of [`SHOT_MAX_STEPS`], the thesis's grid and each model's own strike
/// rule.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Solver {
    /// Integrator settings (rtol = atol = 1e-10 by default).
    pub ode: Dop853,
    /// The thesis's output grid (used by [`StrikeRule::GridNearest`]).
    pub grid: OutputGrid,
    /// Diagnostics only: replace the model's own strike rule (e.g. the
    /// thesis equations with exact event location). `None` for normal use.
    pub strike_override: Option<StrikeRule>,
}

impl Default for Solver {
    fn default() -> Self {
        Solver {
            ode: Dop853 {
                max_steps: SHOT_MAX_STEPS,
                ..Dop853::default()
            },
            grid: OutputGrid::default(),
            strike_override: None,
        }
    }
}

impl Solver {
    /// The strike rule in force for `model`: the override, else the model's
    /// own (the exact crossing for lagrange, the thesis's grid sample for
    /// thesis).
    pub fn strike_rule(&self, model: ModelKind) -> StrikeRule {
        self.strike_override.unwrap_or(match model {
            ModelKind::Lagrange => StrikeRule::Exact,
            ModelKind::Thesis => StrikeRule::GridNearest,
        })
    }
}

/// One shot's full specification: the problem and the solver, two values
/// that the shot's entry points take together (as `solve(problem,
/// algorithm)`); the physics ([`crate::bound`], the impact) reads only the
/// problem, the integration only the solver.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TaskConfig<T: Task> {
    /// What is asked.
    pub problem: Problem<T>,
    /// How it is computed.
    pub solver: Solver,
}

/// The line task's shot configuration (the thesis's shot).
pub type ShotConfig = TaskConfig<Line>;

impl<T: Task> TaskConfig<T> {
    /// Default configuration for one model.
    pub fn for_model(model: ModelKind) -> Self {
        TaskConfig {
            problem: Problem {
                model,
                ..Problem::default()
            },
            solver: Solver::default(),
        }
    }

    /// The strike rule in force: the override, else the model's own.
    pub fn strike_rule(&self) -> StrikeRule {
        self.solver.strike_rule(self.problem.model)
    }

    /// The same problem and solver for another task type of the same
    /// target, whose value is `task` (a task wrapped in a load, a scheme or
    /// motor noise, or unwrapped again).
    pub fn with_task<U: Task<Target = T::Target>>(&self, task: U) -> TaskConfig<U> {
        let p = &self.problem;
        TaskConfig {
            problem: Problem {
                model: p.model,
                arm: p.arm,
                puck: p.puck,
                initial: p.initial,
                horizon: p.horizon,
                task,
                target: p.target,
            },
            solver: self.solver,
        }
    }
}

/// One evaluated shot.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Shot {
    /// Where the puck stops, y_Pf, m.
    pub y_final: f64,
    /// y_final - target, m.
    pub goal_error: f64,
    /// Time of the strike, s.
    pub strike_time: f64,
    /// Rotation angle beta of the strike point, clockwise from +y, rad.
    pub beta: f64,
    /// Mallet velocity at the strike after the -beta rotation, (vx, vy) m/s.
    pub v_mallet: [f64; 2],
    /// Puck launch speed V0, m/s.
    pub puck_speed: f64,
    /// Right-hand-side evaluations used.
    pub rhs_evals: usize,
    /// Accepted integration steps.
    pub steps: usize,
}

/// A shot carried out in a generic scalar (derivatives ride along).
#[derive(Clone, Copy, Debug)]
pub struct ShotOf<S> {
    /// Where the puck stops, m.
    pub y_final: S,
    /// Strike time, s.
    pub strike_time: S,
    /// Strike rotation angle, rad.
    pub beta: S,
    /// Rotated mallet velocity, m/s.
    pub v_mallet: [S; 2],
    /// Puck launch speed, m/s.
    pub puck_speed: S,
    /// Arm state at the strike (unrotated).
    pub state: State<S>,
    /// Integrator work counters.
    pub stats: Stats,
}

/// Evaluate the goal function f(q) in plain floating point.
///
/// The lagrange model with the exact strike runs the batched integrator of
/// [`crate::batch`] on one lane, so [`crate::batch::shoot_batch`] gives the
/// same bits; other configurations run [`shoot_generic`].
pub fn shoot(q: &TaskVector, cfg: &ShotConfig) -> Result<Shot, ShotError> {
    if crate::batch::batched(cfg) {
        return crate::batch::shoot_one(q, cfg);
    }
    Ok(shoot_generic::<f64>(&q.0, cfg)?.shot(cfg.problem.target))
}

/// Evaluate the goal function in any scalar type (`Dual` for derivatives).
/// Inputs are validated on their real parts.
pub fn shoot_generic<S: Scalar>(q: &[S; N_TASK], cfg: &ShotConfig) -> Result<ShotOf<S>, ShotError> {
    validate(&TaskVector(q.map(|v| v.re())), cfg)?;
    match cfg.problem.model {
        ModelKind::Lagrange => shoot_with(Lagrange, q, cfg),
        ModelKind::Thesis => shoot_with(ThesisLiteral, q, cfg),
    }
}

/// The impedance law of a task vector: its first six components
/// (kappa_o, c_o, kappa_a, c_a, theta_o0, theta_a0), which every task
/// shares.
pub fn impedance<S: Copy>(q: &[S]) -> Impedance<S> {
    Impedance {
        kappa_o: q[0],
        c_o: q[1],
        kappa_a: q[2],
        c_a: q[3],
        theta_o0: q[4],
        theta_a0: q[5],
    }
}

/// |g'| below this fraction of 2 L^2 (|w1| + |w2|) counts as a tangential
/// strike in the derivative correction (dimensionless).
const TANGENT_TOL: f64 = 1e-10;

/// Implicit-function correction of a strike at `t_hit` (s) on the dense step
/// `d`: Newton on g(t, q) = |r_B(t; q)|^2 - y_P0^2 with the dense output in
/// S; each iteration doubles the order of correct derivatives (2 suffice
/// for Hessians). A tangential strike (|g'| ~ 0: the strike time has no
/// derivative) is a typed error, never a division by ~0.
pub(crate) fn strike_time_correction<S: Scalar>(
    d: &DenseStep<S, 4>,
    t_hit: f64,
    two_l2: f64,
    y_p0: S,
) -> Result<(S, State<S>), ShotError> {
    let mut t = S::cst(t_hit);
    for _ in 0..2 {
        let y = d.eval_frac((t - d.t0) / d.h);
        let (s, c) = (y[0] - y[2]).sin_cos();
        let g = (c + 1.0) * two_l2 - y_p0 * y_p0;
        let g_dot = -(s * (y[1] - y[3])) * two_l2;
        let rate = two_l2 * (y[1].re().abs() + y[3].re().abs());
        let gd = g_dot.re();
        if !gd.is_finite() || gd.abs() <= TANGENT_TOL * rate {
            return Err(ShotError::Solver(SolveError::TangentialEvent { t: t_hit }));
        }
        t -= g / g_dot;
    }
    Ok((t, d.eval_frac((t - d.t0) / d.h)))
}

/// The gap of th1 - th2 in which the shot starts (see [`StrikeGap`]).
pub(crate) fn strike_gap(cfg: &ShotConfig, r_p: f64) -> Result<StrikeGap, ShotError> {
    StrikeGap::new(
        cfg.problem.arm.length,
        r_p,
        cfg.problem.initial[0] - cfg.problem.initial[2],
    )
    .ok_or(ShotError::InvalidInput {
        field: "y_p0",
        value: r_p,
        reason: "the mallet starts at or beyond r_P: no outward crossing",
    })
}

/// The shot's error for an integrator error: a non-finite state is
/// `Diverged`, everything else a solver failure.
pub fn solver_error(e: SolveError) -> ShotError {
    match e {
        SolveError::NonFinite { t } => ShotError::Diverged { t },
        other => ShotError::Solver(other),
    }
}

/// The shot of `q` with the equations of motion `model` (inputs already
/// validated).
pub(crate) fn shoot_with<S: Scalar, M: Dynamics>(
    model: M,
    q: &[S; N_TASK],
    cfg: &ShotConfig,
) -> Result<ShotOf<S>, ShotError> {
    let arm = cfg.problem.arm;
    let law = impedance(q);
    let y0: State<S> = cfg.problem.initial.map(S::cst);
    let y_p0 = q[6];
    let r_p = y_p0.re();
    let rhs = |t: f64, y: &State<S>| model.rhs(&arm, &law, S::cst(t), y);
    let no_strike = |max_reach: f64| ShotError::NoStrike {
        r_p,
        horizon: cfg.problem.horizon,
        max_reach,
    };

    let (t_strike, state, stats) = match cfg.strike_rule() {
        StrikeRule::Exact => {
            let two_l2 = 2.0 * arm.length * arm.length;
            let gap = strike_gap(cfg, r_p)?;
            let event = StrikeEvent {
                two_l2,
                r_p2: r_p * r_p,
                gap,
                budget: Default::default(),
            };
            let mut guard = Guard {
                max_cos: (cfg.problem.initial[0] - cfg.problem.initial[2]).cos(),
                diverged_at: None,
            };
            let sol = solve(
                rhs,
                0.0,
                y0,
                cfg.problem.horizon,
                &cfg.solver.ode,
                &event,
                &mut guard,
            )
            .map_err(solver_error)?;
            match (sol.termination, sol.events.last()) {
                (Termination::Event, Some(hit)) => {
                    let (t, y) = if S::HAS_DERIVATIVES {
                        strike_time_correction(&hit.dense, hit.t, two_l2, y_p0)?
                    } else {
                        (S::cst(hit.t), hit.y)
                    };
                    (t, y, sol.stats)
                }
                _ => {
                    if let Some(t) = guard.diverged_at {
                        return Err(ShotError::Diverged { t });
                    }
                    return Err(no_strike((two_l2 * (1.0 + guard.max_cos)).max(0.0).sqrt()));
                }
            }
        }
        StrikeRule::GridNearest => {
            let dt = cfg.solver.grid.dt();
            let last_k = ((cfg.problem.horizon.min(cfg.solver.grid.t_final)) / dt).floor() as u64;
            let mut obs = GridStrike::new(arm, r_p, dt, last_k, &y0);
            let t_end = (last_k as f64 * dt).min(cfg.problem.horizon).max(dt);
            let sol = solve(rhs, 0.0, y0, t_end, &cfg.solver.ode, &NoEvent, &mut obs)
                .map_err(solver_error)?;
            match obs.found {
                Some((t, y)) => (S::cst(t), y, sol.stats),
                None => {
                    if let Some(t) = obs.diverged_at {
                        return Err(ShotError::Diverged { t });
                    }
                    return Err(no_strike(obs.max_reach));
                }
            }
        }
    };

    let q_re = TaskVector(q.map(|v| v.re()));
    impact(&cfg.problem, &q_re, y_p0, t_strike, state, stats)
}

/// The impact and the slide after a strike at `t_strike` (s) in `state`,
/// for task vector `q` (real parts) with puck position `y_p0`; the result
/// is checked by [`crate::bound::check`] (the one check every path shares).
pub(crate) fn impact<S: Scalar>(
    problem: &Problem,
    q: &TaskVector,
    y_p0: S,
    t_strike: S,
    state: State<S>,
    stats: Stats,
) -> Result<ShotOf<S>, ShotError> {
    let arm = problem.arm;
    // beta: the strike point's angle clockwise from +y; rotate by -beta.
    let [x_b, y_b] = arm.mallet_position(&state);
    let beta = x_b.atan2(y_b);
    let rotated = [state[0] - beta, state[1], state[2] - beta, state[3]];
    let v = arm.mallet_velocity(&rotated);
    let v0 = problem.puck.launch_speed(v[1]);
    let y_final = problem.puck.final_position(y_p0, v0);
    crate::bound::check(problem, q, t_strike.re(), &state, v0, y_final)?;
    Ok(ShotOf {
        y_final,
        strike_time: t_strike,
        beta,
        v_mallet: v,
        puck_speed: v0,
        state,
        stats,
    })
}

impl ShotOf<f64> {
    /// The plain record of this shot for target y_T (m).
    pub(crate) fn shot(&self, target: f64) -> Shot {
        Shot {
            y_final: self.y_final,
            goal_error: self.y_final - target,
            strike_time: self.strike_time,
            beta: self.beta,
            v_mallet: self.v_mallet,
            puck_speed: self.puck_speed,
            rhs_evals: self.stats.rhs_evals,
            steps: self.stats.accepted,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dual::Dual;

    #[test]
    fn tangential_strike_time_is_a_typed_error() {
        // A rigid rotation (w1 = w2): d, hence |r_B|, is constant, so
        // g' = 0 exactly at a strike with |r_B| = r_P.
        type D1 = Dual<f64, 1>;
        let mut f = |_t: f64, y: &State<D1>| [y[1], D1::cst(0.0), y[3], D1::cst(0.0)];
        let y0: State<D1> = [2.5, 1.0, 0.0, 1.0].map(D1::cst);
        let y1: State<D1> = [2.51, 1.0, 0.01, 1.0].map(D1::cst);
        let mut k = [y0.map(|_| D1::cst(0.0)); 13];
        for kj in k.iter_mut() {
            *kj = f(0.0, &y0);
        }
        let d = DenseStep::build(&mut f, 0.0, 0.01, &y0, &y1, &k);
        let r_p = (2.0 * (1.0 + 2.5f64.cos())).sqrt();
        let r = strike_time_correction(&d, 0.005, 2.0, D1::variable(r_p, 0));
        assert!(
            matches!(r, Err(ShotError::Solver(SolveError::TangentialEvent { t })) if t == 0.005),
            "{r:?}"
        );
        // A transversal crossing is corrected (finite derivative parts).
        let y1: State<D1> = [2.51, 1.0, 0.0, 0.0].map(D1::cst);
        let y0: State<D1> = [2.5, 1.0, 0.0, 0.0].map(D1::cst);
        let mut k = [y0; 13];
        for kj in k.iter_mut() {
            *kj = f(0.0, &y0);
        }
        let d = DenseStep::build(&mut f, 0.0, 0.01, &y0, &y1, &k);
        let r_p = (2.0 * (1.0 + 2.505f64.cos())).sqrt();
        let (t, _) = strike_time_correction(&d, 0.005, 2.0, D1::variable(r_p, 0)).unwrap();
        assert!((t.re - 0.005).abs() < 1e-12 && t.eps[0].is_finite() && t.eps[0] != 0.0);
    }
}
