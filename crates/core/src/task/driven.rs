//! The plan schemes as tasks: one task type per (goal, scheme), a goal's
//! shot with the arm driven by a predictive or hybrid law
//! ([`crate::drive`]) instead of impedance.
//!
//! The task vector is the plan, the hybrid law's gains, then the goal's
//! puck components:
//!
//! | task | q | n |
//! |---|---|---|
//! | [`LinePredictive`] | theta_o_f, theta_a_f, omega_o_f, omega_a_f, t_f, y_p0 | 6 |
//! | [`LineHybrid`] | theta_o_f, theta_a_f, omega_o_f, omega_a_f, t_f, kappa_o, c_o, kappa_a, c_a, y_p0 | 10 |
//! | [`PlanePredictive`] | theta_o_f, theta_a_f, omega_o_f, omega_a_f, t_f, x_p0, y_p0 | 7 |
//! | [`PlaneHybrid`] | theta_o_f, theta_a_f, omega_o_f, omega_a_f, t_f, kappa_o, c_o, kappa_a, c_a, x_p0, y_p0 | 11 |
//!
//! The plan starts from the problem's initial state, which must be at rest.
//! The true arm is `problem.arm` with a point mass [`Driven::load`] at the
//! mallet ([`crate::load::Loaded`]) that the controller does not know
//! unless its internal model ([`Driven::model`]) allows for it. Only the
//! first-principles model runs these tasks (the thesis model is refused
//! with [`ShotError::Unsupported`]), with the exact strike or contact.
//! The plan's end t_f is a breakpoint of the right-hand side (its jerk
//! jumps there): the integration stops at t_f and restarts
//! ([`crate::ode::solve_pieces`], [`crate::batch::Batched::next_breakpoint`]).
//! A force pulse at the mallet ([`Driven::pulse`], [`crate::pulse`]) adds
//! its onset and end as breakpoints ([`breakpoint`]); its work enters the
//! energy balance.
//!
//! Invariant: a shot is `Ok` only if its inputs pass [`validate`] and its
//! result passes the checks of an actively driven arm
//! ([`crate::effort::balance_rule`] instead of the passive arm's energy
//! bound, which does not hold for an arm that is driven), the mallet
//! approaches, and the launch and rest are finite; every path (plain,
//! dual numbers, SIMD lanes) runs the same checks on the same real parts.

use super::line::{self, Line, TaskVector};
use super::plane::{self, Plane, PlaneShot, PlaneShotOf, X_P0, Y_P0};
use super::{ComponentSpec, Goal, NominalScale, Task, TaskSpec, ARM_COMPONENTS};
use crate::arm::{Arm, State};
use crate::batch::{shoot_one, Batched};
use crate::bound::Impossibility;
use crate::contact::{ContactEvent, ContactGuard};
use crate::drive::{Drive, Gains, InternalModel};
use crate::effort::{balance_rule, driven_profile, profile, TorqueSample};
use crate::error::ShotError;
use crate::goal::{solver_error, strike_gap, strike_time_correction, Shot, ShotOf, TaskConfig};
use crate::lanes::Lane;
use crate::load::Loaded;
use crate::model::{Dynamics, ModelKind};
use crate::ode::{solve_pieces, DenseStep, Stats, Termination};
use crate::plan::Plan;
use crate::pulse::{self, Pulse, PulseField};
use crate::scalar::Scalar;
use crate::scheme::{Hybrid, PlanScheme, Predictive};
use crate::strike::{Exit, Guard, SearchBudget, StrikeEvent, StrikeRule};
use crate::torque::TorqueLaw;
use std::sync::OnceLock;

/// A goal's shot driven by the plan scheme `K` (module documentation).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Driven<G, K> {
    /// The goal's own constants (none for the line task; the radii,
    /// friction and rails for the plane task).
    pub goal: G,
    /// The scheme.
    pub scheme: K,
    /// What the controller believes the arm is (default: the true arm, no
    /// load).
    pub model: InternalModel,
    /// The true arm's point mass at the mallet B, kg (default 0): an
    /// unexpected load unless `model.load` allows for it.
    pub load: f64,
    /// A force pulse at the mallet ([`crate::pulse`]; default none), which
    /// the controller does not know of.
    pub pulse: Option<Pulse>,
}

/// The line task driven by the predictive law (n = 6).
pub type LinePredictive = Driven<Line, Predictive>;
/// The line task driven by the hybrid law (n = 10).
pub type LineHybrid = Driven<Line, Hybrid>;
/// The plane task driven by the predictive law (n = 7).
pub type PlanePredictive = Driven<Plane, Predictive>;
/// The plane task driven by the hybrid law (n = 11).
pub type PlaneHybrid = Driven<Plane, Hybrid>;

/// Number of plan components (theta_o_f, theta_a_f, omega_o_f, omega_a_f,
/// t_f), the first of every plan task's vector.
pub const PLAN: usize = 5;
/// Index of t_f in q.
pub const T_F: usize = 4;

/// The plan's components.
pub const PLAN_COMPONENTS: [ComponentSpec; PLAN] = [
    ComponentSpec::new("theta_o_f", "thOf", "rad", NominalScale::Angle),
    ComponentSpec::new("theta_a_f", "thAf", "rad", NominalScale::Angle),
    ComponentSpec::new("omega_o_f", "wOf", "rad/s", NominalScale::Magnitude),
    ComponentSpec::new("omega_a_f", "wAf", "rad/s", NominalScale::Magnitude),
    ComponentSpec::new("t_f", "tf", "s", NominalScale::Magnitude),
];

const LINE_Y: ComponentSpec = line::SPEC.components[6];
const PLANE_X: ComponentSpec = plane::SPEC.components[X_P0];
const PLANE_Y: ComponentSpec = plane::SPEC.components[Y_P0];
const P: [ComponentSpec; PLAN] = PLAN_COMPONENTS;
const G: [ComponentSpec; 6] = ARM_COMPONENTS;

/// [`LinePredictive`]'s names.
pub const LINE_PREDICTIVE: TaskSpec = TaskSpec {
    name: "line-predictive",
    components: &[P[0], P[1], P[2], P[3], P[4], LINE_Y],
    goals: line::SPEC.goals,
};
/// [`LineHybrid`]'s names.
pub const LINE_HYBRID: TaskSpec = TaskSpec {
    name: "line-hybrid",
    components: &[P[0], P[1], P[2], P[3], P[4], G[0], G[1], G[2], G[3], LINE_Y],
    goals: line::SPEC.goals,
};
/// [`PlanePredictive`]'s names.
pub const PLANE_PREDICTIVE: TaskSpec = TaskSpec {
    name: "plane-predictive",
    components: &[P[0], P[1], P[2], P[3], P[4], PLANE_X, PLANE_Y],
    goals: plane::SPEC.goals,
};
/// [`PlaneHybrid`]'s names.
pub const PLANE_HYBRID: TaskSpec = TaskSpec {
    name: "plane-hybrid",
    components: &[
        P[0], P[1], P[2], P[3], P[4], G[0], G[1], G[2], G[3], PLANE_X, PLANE_Y,
    ],
    goals: plane::SPEC.goals,
};

/// Index of the first puck component of scheme `K`'s task vector.
pub const fn puck_index<K: PlanScheme>() -> usize {
    if K::FEEDBACK {
        PLAN + 4
    } else {
        PLAN
    }
}

/// What a plan task needs of its goal ([`Line`], [`Plane`]): its puck
/// components, its contact search and its result after the contact.
pub trait DrivenGoal: Batched {
    /// Number of puck components (1 for the line, 2 for the plane).
    const PUCK: usize;
    /// The goal's result in a generic scalar.
    type Of<S: Scalar>: Copy;
    /// The goal's own task vector with the puck components `puck` and
    /// Table 3's impedance (for the goal's own validation and contact
    /// geometry, which do not read the impedance part).
    fn proxy(puck: &[f64]) -> Self::Vector;
    /// Integrate `f` from the initial state to the first contact (the
    /// goal's event, located exactly; with derivatives corrected by the
    /// implicit function theorem), cut at `breakpoints`.
    fn contact<S: Scalar, F, B, J>(
        f: F,
        breakpoints: B,
        jump: J,
        puck: &[S],
        cfg: &TaskConfig<Self>,
    ) -> Result<(S, State<S>, Stats), ShotError>
    where
        F: FnMut(f64, &State<S>) -> State<S>,
        B: Fn(f64) -> f64,
        J: Fn(f64, &mut State<S>);
    /// The impact and the puck's motion after a contact at `t` in the
    /// finite state `y` (no energy rule: see [`balance_rule`]).
    fn after<S: Scalar>(
        cfg: &TaskConfig<Self>,
        puck: &[S],
        t: S,
        y: State<S>,
        stats: Stats,
    ) -> Result<Self::Of<S>, ShotError>;
    /// The plain record of a result.
    fn record(of: &Self::Of<f64>, cfg: &TaskConfig<Self>) -> Self::Shot;
    /// A result's contact time (s) and arm state.
    fn contact_of(of: &Self::Of<f64>) -> (f64, State<f64>);
    /// The impedance default shot's contact time and state (for the plan
    /// tasks' default vectors) and its puck components.
    fn impedance_contact() -> (f64, State<f64>, Vec<f64>);
}

impl DrivenGoal for Line {
    const PUCK: usize = 1;
    type Of<S: Scalar> = ShotOf<S>;

    fn proxy(puck: &[f64]) -> TaskVector {
        let mut q = TaskVector::TABLE3;
        q.0[6] = puck[0];
        q
    }

    fn contact<S: Scalar, F, B, J>(
        f: F,
        breakpoints: B,
        jump: J,
        puck: &[S],
        cfg: &TaskConfig<Line>,
    ) -> Result<(S, State<S>, Stats), ShotError>
    where
        F: FnMut(f64, &State<S>) -> State<S>,
        B: Fn(f64) -> f64,
        J: Fn(f64, &mut State<S>),
    {
        let p = &cfg.problem;
        let y_p0 = puck[0];
        let r_p = y_p0.re();
        let two_l2 = 2.0 * p.arm.length * p.arm.length;
        let event = StrikeEvent {
            two_l2,
            r_p2: r_p * r_p,
            gap: strike_gap(cfg, r_p)?,
            budget: Default::default(),
        };
        let mut guard = Guard {
            max_cos: (p.initial[0] - p.initial[2]).cos(),
            diverged_at: None,
        };
        let y0 = p.initial.map(S::cst);
        let sol = solve_pieces(
            f,
            0.0,
            y0,
            p.horizon,
            breakpoints,
            jump,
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
                Ok((t, y, sol.stats))
            }
            _ => {
                if let Some(t) = guard.diverged_at {
                    return Err(ShotError::Diverged { t });
                }
                Err(ShotError::NoStrike {
                    r_p,
                    horizon: p.horizon,
                    max_reach: (two_l2 * (1.0 + guard.max_cos)).max(0.0).sqrt(),
                })
            }
        }
    }

    fn after<S: Scalar>(
        cfg: &TaskConfig<Line>,
        puck: &[S],
        t: S,
        y: State<S>,
        stats: Stats,
    ) -> Result<ShotOf<S>, ShotError> {
        let problem = &cfg.problem;
        let arm = problem.arm;
        // As crate::goal::impact: rotate the strike point onto +y.
        let [x_b, y_b] = arm.mallet_position(&y);
        let beta = x_b.atan2(y_b);
        let rotated = [y[0] - beta, y[1], y[2] - beta, y[3]];
        let v = arm.mallet_velocity(&rotated);
        let v0 = problem.puck.launch_speed(v[1]);
        let y_final = problem.puck.final_position(puck[0], v0);
        let fail = |what| ShotError::Impossible { t: t.re(), what };
        if !(v0.re().is_finite() && v0.re() > 0.0) {
            return Err(fail(Impossibility::PuckSpeed { v0: v0.re() }));
        }
        if !y_final.re().is_finite() {
            return Err(fail(Impossibility::YFinal {
                y_final: y_final.re(),
            }));
        }
        Ok(ShotOf {
            y_final,
            strike_time: t,
            beta,
            v_mallet: v,
            puck_speed: v0,
            state: y,
            stats,
        })
    }

    fn record(of: &ShotOf<f64>, cfg: &TaskConfig<Line>) -> Shot {
        of.shot(cfg.problem.target)
    }

    fn contact_of(of: &ShotOf<f64>) -> (f64, State<f64>) {
        (of.strike_time, of.state)
    }

    fn impedance_contact() -> (f64, State<f64>, Vec<f64>) {
        let q = TaskVector::TABLE3;
        let s = crate::goal::shoot_generic::<f64>(&q.0, &TaskConfig::default())
            .expect("the line task's default shot strikes");
        (s.strike_time, s.state, vec![q.y_p0()])
    }
}

impl DrivenGoal for Plane {
    const PUCK: usize = 2;
    type Of<S: Scalar> = PlaneShotOf<S>;

    fn proxy(puck: &[f64]) -> [f64; plane::N] {
        let mut q = plane::DEFAULT_Q;
        q[X_P0] = puck[0];
        q[Y_P0] = puck[1];
        q
    }

    fn contact<S: Scalar, F, B, J>(
        f: F,
        breakpoints: B,
        jump: J,
        puck: &[S],
        cfg: &TaskConfig<Plane>,
    ) -> Result<(S, State<S>, Stats), ShotError>
    where
        F: FnMut(f64, &State<S>) -> State<S>,
        B: Fn(f64) -> f64,
        J: Fn(f64, &mut State<S>),
    {
        let p = &cfg.problem;
        let q_re = Plane::proxy(&[puck[0].re(), puck[1].re()]);
        let gap = plane::contact_gap(&q_re, cfg);
        let event = ContactEvent {
            gap,
            budget: Default::default(),
        };
        let mut guard = ContactGuard {
            gap,
            nearest: gap.gap_at(p.initial[0], p.initial[2]) + gap.reach * gap.reach,
            diverged_at: None,
        };
        let y0 = p.initial.map(S::cst);
        let sol = solve_pieces(
            f,
            0.0,
            y0,
            p.horizon,
            breakpoints,
            jump,
            &cfg.solver.ode,
            &event,
            &mut guard,
        )
        .map_err(solver_error)?;
        let (Termination::Event, Some(hit)) = (sol.termination, sol.events.last()) else {
            if let Some(t) = guard.diverged_at {
                return Err(ShotError::Diverged { t });
            }
            return Err(plane::no_contact(&q_re, cfg, guard.nearest));
        };
        let (t, y) = if S::HAS_DERIVATIVES {
            plane::contact_time_correction(
                &hit.dense,
                hit.t,
                &p.arm,
                [puck[0], puck[1]],
                gap.reach,
            )?
        } else {
            (S::cst(hit.t), hit.y)
        };
        Ok((t, y, sol.stats))
    }

    fn after<S: Scalar>(
        cfg: &TaskConfig<Plane>,
        puck: &[S],
        t: S,
        y: State<S>,
        stats: Stats,
    ) -> Result<PlaneShotOf<S>, ShotError> {
        plane::launch(cfg, [puck[0], puck[1]], t, y, stats)
    }

    fn record(of: &PlaneShotOf<f64>, cfg: &TaskConfig<Plane>) -> PlaneShot {
        of.shot(cfg)
    }

    fn contact_of(of: &PlaneShotOf<f64>) -> (f64, State<f64>) {
        (of.contact_time, of.state)
    }

    fn impedance_contact() -> (f64, State<f64>, Vec<f64>) {
        let q = plane::DEFAULT_Q;
        let s = plane::shoot_generic::<f64>(&q, &TaskConfig::default())
            .expect("the plane task's default shot makes contact");
        (s.contact_time, s.state, vec![q[X_P0], q[Y_P0]])
    }
}

/// The goal's configuration of a plan task's configuration (the same
/// problem and solver with the goal's own constants).
pub fn goal_config<G: Task, K>(cfg: &TaskConfig<Driven<G, K>>) -> TaskConfig<G>
where
    Driven<G, K>: Task<Target = G::Target>,
{
    cfg.with_task(cfg.problem.task.goal)
}

/// The configuration of a plan task with the goal's configuration `cfg`
/// and the task's own settings `task`.
pub fn driven_config<G: Task, K>(
    cfg: &TaskConfig<G>,
    task: Driven<G, K>,
) -> TaskConfig<Driven<G, K>>
where
    Driven<G, K>: Task<Target = G::Target>,
{
    cfg.with_task(task)
}

fn invalid(field: &'static str, value: f64, reason: &'static str) -> ShotError {
    ShotError::InvalidInput {
        field,
        value,
        reason,
    }
}

fn finite(field: &'static str, v: f64) -> Result<(), ShotError> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(invalid(field, v, "must be finite"))
    }
}

/// Reject inputs outside their ranges before any integration: the
/// lagrange model with the exact strike or contact, a finite plan with
/// positive t_f, the hybrid gains in the impedance components' ranges, an
/// initial state at rest, an internal model with positive links, finite
/// non-negative loads, and the goal's own checks of the puck components
/// ([`crate::goal::validate`], [`crate::task::plane::validate`]).
pub fn validate<G: DrivenGoal, K: PlanScheme>(
    q: &[f64],
    cfg: &TaskConfig<Driven<G, K>>,
) -> Result<(), ShotError>
where
    Driven<G, K>: Task<Target = G::Target>,
{
    let p = &cfg.problem;
    if p.model != ModelKind::Lagrange {
        return Err(ShotError::Unsupported {
            what: "the predictive and hybrid schemes run the lagrange model only",
        });
    }
    if cfg.strike_rule() != StrikeRule::Exact {
        return Err(ShotError::Unsupported {
            what:
                "the predictive and hybrid schemes locate the strike exactly (no grid strike rule)",
        });
    }
    for (c, v) in PLAN_COMPONENTS.iter().zip(q) {
        finite(c.name, *v)?;
    }
    if q[T_F] <= 0.0 {
        return Err(invalid("t_f", q[T_F], "the plan's duration must be > 0"));
    }
    if K::FEEDBACK {
        for (c, v) in super::Component::ALL.iter().zip(&q[PLAN..PLAN + 4]) {
            crate::ranges::component_rule(*c, *v)?;
        }
    }
    for (field, v) in ["th1(0)", "w1(0)", "th2(0)", "w2(0)"]
        .into_iter()
        .zip(p.initial)
    {
        finite(field, v)?;
    }
    for (field, v) in [("w1(0)", p.initial[1]), ("w2(0)", p.initial[3])] {
        if v != 0.0 {
            return Err(invalid(
                field,
                v,
                "the plan starts at rest: the initial state must be at rest",
            ));
        }
    }
    let t = &p.task;
    if let Some(a) = t.model.arm {
        if !(a.length.is_finite() && a.length > 0.0) {
            return Err(invalid("model.length", a.length, "must be finite and > 0"));
        }
        if !(a.mass.is_finite() && a.mass > 0.0) {
            return Err(invalid("model.mass", a.mass, "must be finite and > 0"));
        }
    }
    for (field, v) in [("model.load", t.model.load), ("load", t.load)] {
        if !(v.is_finite() && v >= 0.0) {
            return Err(invalid(
                field,
                v,
                "the point mass at the mallet must be finite and >= 0",
            ));
        }
    }
    pulse::check(&t.pulse, p.model, true)?;
    G::start(&G::proxy(&q[puck_index::<K>()..]), &goal_config(cfg)).map(|_| ())
}

/// The first breakpoint after `t` (s) of the plan shot of `q` under `cfg`:
/// the plan's end, or the pulse's onset or end.
#[inline(always)]
pub fn breakpoint<G, K>(q: &[f64], cfg: &TaskConfig<Driven<G, K>>, t: f64) -> f64
where
    Driven<G, K>: Task,
{
    plan_breakpoint(q[T_F], t).min(pulse::breakpoint(&pulse::active(cfg.problem.task.pulse), t))
}

/// The plan of `q` from the initial state `initial`.
pub fn plan_of<S: Scalar>(q: &[S], initial: &State<f64>) -> Plan<S> {
    Plan {
        start: [initial[0], initial[2] - initial[0]],
        theta_f: [q[0], q[1]],
        omega_f: [q[2], q[3]],
        t_f: q[T_F],
    }
}

/// The law of `q` under `cfg` (plan, gains, internal model).
pub fn law_of<G, K: PlanScheme, S: Scalar>(q: &[S], cfg: &TaskConfig<Driven<G, K>>) -> Drive<S, K>
where
    Driven<G, K>: Task,
{
    let p = &cfg.problem;
    let zero = S::cst(0.0);
    let gains = if K::FEEDBACK {
        Gains {
            kappa_o: q[PLAN],
            c_o: q[PLAN + 1],
            kappa_a: q[PLAN + 2],
            c_a: q[PLAN + 3],
        }
    } else {
        Gains {
            kappa_o: zero,
            c_o: zero,
            kappa_a: zero,
            c_a: zero,
        }
    };
    Drive {
        plan: plan_of(q, &p.initial),
        gains,
        model_arm: p.task.model.arm.unwrap_or(p.arm),
        model_load: p.task.model.load,
        kind: K::default(),
    }
}

/// The first breakpoint after `t` of a plan ending at `t_f` (s).
#[inline(always)]
pub fn plan_breakpoint(t_f: f64, t: f64) -> f64 {
    if t < t_f {
        t_f
    } else {
        f64::INFINITY
    }
}

/// One plan shot in any scalar type (duals for derivatives): validate,
/// integrate the true (loaded) arm under the law to the goal's contact,
/// check the result ([`balance_rule`] on the real parts) and launch the
/// puck.
pub fn shoot_generic<G: DrivenGoal, K: PlanScheme, S: Scalar>(
    q: &[S],
    cfg: &TaskConfig<Driven<G, K>>,
) -> Result<G::Of<S>, ShotError>
where
    Driven<G, K>: Task<Target = G::Target>,
{
    let mut buf = [0.0; 16];
    let q_re = &mut buf[..q.len()];
    for (r, v) in q_re.iter_mut().zip(q) {
        *r = v.re();
    }
    let q_re = &*q_re;
    validate(q_re, cfg)?;
    let gcfg = goal_config(cfg);
    let law = law_of(q, cfg);
    let dynamics = Loaded {
        load: cfg.problem.task.load,
    };
    let arm = cfg.problem.arm;
    let pulse = pulse::active(cfg.problem.task.pulse);
    let f = |t: f64, y: &State<S>| {
        let (mo, ma) = law.moments(S::cst(t), y);
        let (mo, ma) = PulseField::<S>::at(&pulse, t).apply(&arm, y, mo, ma);
        let (a1, a2) = dynamics.accel(&arm, y, mo, ma);
        [y[1], a1, y[3], a2]
    };
    let t_f = q_re[T_F];
    let puck = &q[puck_index::<K>()..];
    let jump = |t_b: f64, y: &mut State<S>| {
        // The plan's end moves with t_f; the pulse's onset and end do not.
        if S::HAS_DERIVATIVES && t_b == t_f {
            breakpoint_jump(&law, &arm, cfg.problem.task.load, y);
        }
    };
    let (t, y, stats) = G::contact(f, |t| breakpoint(q_re, cfg, t), jump, puck, &gcfg)?;
    let y_re = y.map(|v| v.re());
    check_state(t.re(), &y_re)?;
    let prof = profile(q_re, cfg, t.re(), &y_re, None)?;
    balance_rule(&prof).map_err(|what| ShotError::Impossible { t: t.re(), what })?;
    G::after(&gcfg, puck, t, y, stats)
}

/// The second-order correction at the plan's end for dual numbers: the
/// integration cuts at the real part of t_f, but the breakpoint moves with
/// t_f, and the right-hand side's explicit time derivative jumps there (the
/// plan's jerk, from [`Plan::end_jerk`] to 0). Restarting a piece at the
/// real cut with the state of the left piece misses
///
/// ```text
/// y(t_f+) += -1/2 (d_t f_left - d_t f_right) delta^2,   delta = t_f - re(t_f),
/// ```
///
/// (Taylor expansions of both pieces about the cut; the values and first
/// time derivatives agree there), whose only non-zero components are the
/// accelerations' jump M(y)^-1 M^(d_plan) jerk (the law's moments are
/// linear in the plan's acceleration through the internal model's mass
/// matrix; its feedback terms are continuous). delta has no real part and
/// delta^2 no first-order part, so values and Jacobians are unchanged; a
/// Hessian's t_f-t_f entry gets the term the fixed cut misses.
fn breakpoint_jump<S: Scalar, K: PlanScheme>(
    law: &Drive<S, K>,
    arm: &Arm,
    load: f64,
    y: &mut State<S>,
) {
    let jerk = law.plan.end_jerk();
    let jerk_abs = [jerk[0], jerk[0] + jerk[1]];
    let d_plan = -law.plan.theta_f[1].re();
    let mh = crate::load::mass_matrix(&law.model_arm, law.model_load, d_plan);
    let q = [
        mh[0][0] * jerk_abs[0] + mh[0][1] * jerk_abs[1],
        mh[1][0] * jerk_abs[0] + mh[1][1] * jerk_abs[1],
    ];
    let m = crate::load::mass_matrix(arm, load, y[0].re() - y[2].re());
    let det = m[0][0] * m[1][1] - m[0][1] * m[1][0];
    let da = [
        (m[1][1] * q[0] - m[0][1] * q[1]) / det,
        (m[0][0] * q[1] - m[1][0] * q[0]) / det,
    ];
    let delta = law.plan.t_f - law.plan.t_f.re();
    let d2 = delta * delta * 0.5;
    y[1] -= d2 * da[0];
    y[3] -= d2 * da[1];
}

pub(crate) fn check_state(t: f64, y: &State<f64>) -> Result<(), ShotError> {
    if y.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(ShotError::Impossible {
            t,
            what: Impossibility::State,
        })
    }
}

/// One plan shot's record: the goal's shot and the effort of its moments up
/// to the contact. The moments are those applied at the joints: the law's,
/// or with motor noise ([`crate::task::noisy`]) the noisy ones
/// ([`crate::effort`]); a pulse at the mallet is not among them.
#[derive(Clone, Debug, PartialEq)]
pub struct DrivenShot<R> {
    /// The goal's shot ([`Shot`] for the line, [`PlaneShot`] for the plane).
    pub shot: R,
    /// The effort, the integral of M_O^2 + M_A^2 from 0 to the contact,
    /// N^2 m^2 s.
    pub effort: f64,
    /// The largest |M_O| or |M_A| up to the contact (over the quadrature
    /// nodes and step ends of [`crate::effort::profile`]), N m.
    pub peak_moment: f64,
    /// The work of the moments on the arm up to the contact, J.
    pub work: f64,
}

/// The shot after its contact at `t` (s) in state `y` (f64: the one-shot
/// and the lanes' path).
fn finish<G: DrivenGoal, K: PlanScheme>(
    q: &[f64],
    cfg: &TaskConfig<Driven<G, K>>,
    t: f64,
    y: State<f64>,
    stats: Stats,
) -> Result<DrivenShot<G::Shot>, ShotError>
where
    Driven<G, K>: Task<Target = G::Target>,
{
    finish_with(q, cfg, &law_of::<G, K, f64>(q, cfg), None, t, y, stats)
}

/// [`finish`] with the applied moments `law` (the plan law, or it with
/// motor noise) and the extra breakpoints `more` (the noise's knots) for
/// the profile: the effort, the peak and the work are `law`'s moments'.
pub(crate) fn finish_with<G: DrivenGoal, K: PlanScheme, L: TorqueLaw<f64>>(
    q: &[f64],
    cfg: &TaskConfig<Driven<G, K>>,
    law: &L,
    more: Option<&dyn Fn(f64) -> f64>,
    t: f64,
    y: State<f64>,
    stats: Stats,
) -> Result<DrivenShot<G::Shot>, ShotError>
where
    Driven<G, K>: Task<Target = G::Target>,
{
    check_state(t, &y)?;
    let prof = driven_profile(q, cfg, law, more, t, &y, None)?;
    balance_rule(&prof).map_err(|what| ShotError::Impossible { t, what })?;
    let gcfg = goal_config(cfg);
    let of = G::after(&gcfg, &q[puck_index::<K>()..], t, y, stats)?;
    Ok(DrivenShot {
        shot: G::record(&of, &gcfg),
        effort: prof.effort,
        peak_moment: prof.peak,
        work: prof.work,
    })
}

/// The moments of the plan shot of `q` sampled every `dt` s (> 0) from 0
/// to the contact, and at the contact (for `shot --json`): the shot is
/// computed first (the same checks as [`shoot_generic`]), then
/// [`profile`] samples its motion.
pub fn torque_series<G: DrivenGoal, K: PlanScheme>(
    q: &[f64],
    cfg: &TaskConfig<Driven<G, K>>,
    dt: f64,
) -> Result<Vec<TorqueSample>, ShotError>
where
    Driven<G, K>: Task<Target = G::Target>,
{
    if !(dt.is_finite() && dt > 0.0) {
        return Err(invalid(
            "dt",
            dt,
            "the sampling interval must be finite and > 0",
        ));
    }
    let of = shoot_generic::<G, K, f64>(q, cfg)?;
    let (t, y) = G::contact_of(&of);
    let mut out = Vec::new();
    profile(q, cfg, t, &y, Some((dt, &mut out)))?;
    Ok(out)
}

/// Each lane's right-hand side of a plan task: its law and the true arm's
/// dynamics.
#[derive(Clone, Copy, Debug)]
pub struct DriveField<V, K> {
    /// The law, lane by lane.
    pub law: Drive<V, K>,
    /// The true arm's equations of motion (the same in every lane).
    pub dynamics: Loaded,
    /// The force pulse at the mallet on each lane's current piece.
    pub pulse: PulseField<V>,
}

impl<V: Lane, K: PlanScheme> DriveField<V, K> {
    /// The law's joint moments (M_O, M_A) in every lane.
    #[inline(always)]
    pub fn moments(&self, t: V, y: &[V; 4]) -> (V, V) {
        self.law.moments(t, y)
    }

    /// y' of the true arm under the joint moments (M_O, M_A) and the pulse.
    #[inline(always)]
    pub fn accel(&self, arm: &Arm, y: &[V; 4], mo: V, ma: V) -> [V; 4] {
        let (mo, ma) = self.pulse.apply(arm, y, mo, ma);
        let (a1, a2) = self.dynamics.accel(arm, y, mo, ma);
        [y[1], a1, y[3], a2]
    }
}

fn field_of<G, K: PlanScheme>(q: &[f64], cfg: &TaskConfig<Driven<G, K>>) -> DriveField<f64, K>
where
    Driven<G, K>: Task,
{
    DriveField {
        law: law_of(q, cfg),
        dynamics: Loaded {
            load: cfg.problem.task.load,
        },
        pulse: PulseField::at(&pulse::active(cfg.problem.task.pulse), 0.0),
    }
}

fn set_field<V: Lane, K: PlanScheme>(f: &mut DriveField<V, K>, i: usize, v: &DriveField<f64, K>) {
    let (l, w) = (&mut f.law, &v.law);
    for j in 0..2 {
        l.plan.theta_f[j].set(i, w.plan.theta_f[j]);
        l.plan.omega_f[j].set(i, w.plan.omega_f[j]);
    }
    l.plan.t_f.set(i, w.plan.t_f);
    l.plan.start = w.plan.start;
    l.gains.kappa_o.set(i, w.gains.kappa_o);
    l.gains.c_o.set(i, w.gains.c_o);
    l.gains.kappa_a.set(i, w.gains.kappa_a);
    l.gains.c_a.set(i, w.gains.c_a);
    l.model_arm = w.model_arm;
    l.model_load = w.model_load;
    f.dynamics = v.dynamics;
    f.pulse.set(i, &v.pulse);
}

fn get_field<V: Lane, K: PlanScheme>(f: &DriveField<V, K>, i: usize) -> DriveField<f64, K> {
    let l = &f.law;
    DriveField {
        law: Drive {
            plan: Plan {
                start: l.plan.start,
                theta_f: [l.plan.theta_f[0].get(i), l.plan.theta_f[1].get(i)],
                omega_f: [l.plan.omega_f[0].get(i), l.plan.omega_f[1].get(i)],
                t_f: l.plan.t_f.get(i),
            },
            gains: Gains {
                kappa_o: l.gains.kappa_o.get(i),
                c_o: l.gains.c_o.get(i),
                kappa_a: l.gains.kappa_a.get(i),
                c_a: l.gains.c_a.get(i),
            },
            model_arm: l.model_arm,
            model_load: l.model_load,
            kind: K::default(),
        },
        dynamics: f.dynamics,
        pulse: f.pulse.get(i),
    }
}

/// An idle lane's field: a plan of the problem's start (the constants
/// every lane shares: the start, the internal model, the true load, so that
/// [`set_field`]'s copy of them is the same for every lane).
fn idle_field<V: Lane, G, K: PlanScheme>(cfg: &TaskConfig<Driven<G, K>>) -> DriveField<V, K>
where
    Driven<G, K>: Task,
{
    let zero = V::splat(0.0);
    let p = &cfg.problem;
    DriveField {
        law: Drive {
            plan: Plan {
                start: [p.initial[0], p.initial[2] - p.initial[0]],
                theta_f: [zero; 2],
                omega_f: [zero; 2],
                t_f: V::splat(1.0),
            },
            gains: Gains {
                kappa_o: zero,
                c_o: zero,
                kappa_a: zero,
                c_a: zero,
            },
            model_arm: p.task.model.arm.unwrap_or(p.arm),
            model_load: p.task.model.load,
            kind: K::default(),
        },
        dynamics: Loaded { load: p.task.load },
        pulse: PulseField::at(&pulse::active(p.task.pulse), 0.0),
    }
}

/// Where the default plan ends, as a fraction of the impedance default's
/// contact time t_s before it: t_f = (1 - DEFAULT_LEAD) t_s.
///
/// A plan that ends exactly at the contact (t_f = t_s) strikes at its
/// breakpoint, where the goal is once but not twice differentiable (the
/// strike state's acceleration jumps from the quintic's to zero as the
/// strike moves across t_f), so differences and Hessians there are
/// one-sided. Ending the plan 10% earlier puts the contact on the smooth
/// constant-velocity piece with the same contact state.
pub const DEFAULT_LEAD: f64 = 0.1;

/// The default vector of a plan task: a plan through the goal's impedance
/// default shot's contact state (its joint angles and rates at the contact
/// time t_s), ending at t_f = (1 - [`DEFAULT_LEAD`]) t_s and reaching that
/// state at t_s on its constant-velocity piece; Table 3's stiffness and
/// damping as the hybrid gains, and the impedance default's puck.
pub fn default_q<G: DrivenGoal, K: PlanScheme>() -> Vec<f64> {
    static LINE: OnceLock<(f64, State<f64>, Vec<f64>)> = OnceLock::new();
    static PLANE: OnceLock<(f64, State<f64>, Vec<f64>)> = OnceLock::new();
    let cell = if G::PUCK == 1 { &LINE } else { &PLANE };
    let (t_s, y, puck) = cell.get_or_init(G::impedance_contact);
    let (theta, omega) = ([y[0], y[2] - y[0]], [y[1], y[3] - y[1]]);
    // The plan reaches the strike state at t_s on its constant-velocity
    // piece, DEFAULT_LEAD of t_s after its end.
    let t_f = t_s * (1.0 - DEFAULT_LEAD);
    let lead = t_s - t_f;
    let mut q = vec![
        theta[0] - omega[0] * lead,
        theta[1] - omega[1] * lead,
        omega[0],
        omega[1],
        t_f,
    ];
    if K::FEEDBACK {
        q.extend_from_slice(&TaskVector::TABLE3.0[..4]);
    }
    q.extend_from_slice(puck);
    q
}

macro_rules! plan_task {
    ($ty:ty, $goal:ty, $scheme:ty, $spec:expr, $n:expr, $m:expr, |$of:ident| $goal_of:expr) => {
        impl Task for $ty {
            type Target = <$goal as Task>::Target;
            const SPEC: &'static TaskSpec = &$spec;
            fn default_target() -> Self::Target {
                <$goal as Task>::default_target()
            }
            fn target_values(target: &Self::Target) -> Vec<f64> {
                <$goal as Task>::target_values(target)
            }
            fn target_from(values: &[f64]) -> Option<Self::Target> {
                <$goal as Task>::target_from(values)
            }
            fn default_q() -> Vec<f64> {
                default_q::<$goal, $scheme>()
            }
        }

        impl Goal<$n, $m> for $ty {
            fn goal<S: Scalar>(q: &[S; $n], cfg: &TaskConfig<Self>) -> Result<[S; $m], ShotError> {
                let $of = shoot_generic::<$goal, $scheme, S>(q, cfg)?;
                Ok($goal_of)
            }
        }

        impl $ty {
            /// One shot in plain floating point (the batched integrator on
            /// one lane, so [`crate::batch::shoot_batch_of`] gives the same
            /// bits).
            pub fn shoot(
                q: &[f64; $n],
                cfg: &TaskConfig<Self>,
            ) -> Result<DrivenShot<<$goal as Batched>::Shot>, ShotError> {
                shoot_one(q, cfg)
            }
        }

        impl Batched for $ty {
            type Vector = [f64; $n];
            type Shot = DrivenShot<<$goal as Batched>::Shot>;
            type Geometry<V: Lane> = <$goal as Batched>::Geometry<V>;
            type Field<V: Lane> = DriveField<V, $scheme>;

            #[inline(always)]
            fn values(q: &[f64; $n]) -> &[f64] {
                q
            }
            fn runs_batched(_cfg: &TaskConfig<Self>) -> bool {
                true
            }
            fn one_by_one(q: &[f64; $n], cfg: &TaskConfig<Self>) -> Result<Self::Shot, ShotError> {
                shoot_one(q, cfg)
            }
            fn field(q: &[f64; $n], cfg: &TaskConfig<Self>) -> DriveField<f64, $scheme> {
                field_of(q, cfg)
            }
            #[inline(always)]
            fn set_field<V: Lane>(
                f: &mut DriveField<V, $scheme>,
                i: usize,
                v: &DriveField<f64, $scheme>,
            ) {
                set_field(f, i, v)
            }
            #[inline(always)]
            fn get_field<V: Lane>(
                f: &DriveField<V, $scheme>,
                i: usize,
            ) -> DriveField<f64, $scheme> {
                get_field(f, i)
            }
            #[inline(always)]
            fn idle_field<V: Lane>(cfg: &TaskConfig<Self>) -> DriveField<V, $scheme> {
                idle_field(cfg)
            }
            #[inline(always)]
            fn rhs<V: Lane>(arm: &Arm, f: &DriveField<V, $scheme>, t: V, y: &[V; 4]) -> [V; 4] {
                let (mo, ma) = f.moments(t, y);
                f.accel(arm, y, mo, ma)
            }
            fn next_breakpoint(q: &[f64; $n], cfg: &TaskConfig<Self>, t: f64) -> f64 {
                breakpoint(q, cfg, t)
            }
            #[inline(always)]
            fn piece(
                _q: &[f64; $n],
                cfg: &TaskConfig<Self>,
                f: &mut DriveField<f64, $scheme>,
                t0: f64,
            ) {
                f.pulse = PulseField::at(&pulse::active(cfg.problem.task.pulse), t0);
            }
            fn start(
                q: &[f64; $n],
                cfg: &TaskConfig<Self>,
            ) -> Result<Self::Geometry<f64>, ShotError> {
                validate(q, cfg)?;
                <$goal as Batched>::start(
                    &<$goal>::proxy(&q[puck_index::<$scheme>()..]),
                    &goal_config(cfg),
                )
            }
            #[inline(always)]
            fn set_geometry<V: Lane>(g: &mut Self::Geometry<V>, i: usize, v: &Self::Geometry<f64>) {
                <$goal as Batched>::set_geometry(g, i, v)
            }
            #[inline(always)]
            fn geometry<V: Lane>(g: &Self::Geometry<V>, i: usize) -> Self::Geometry<f64> {
                <$goal as Batched>::geometry(g, i)
            }
            #[inline(always)]
            fn idle<V: Lane>() -> Self::Geometry<V> {
                <$goal as Batched>::idle()
            }
            #[inline(always)]
            fn nearness<V: Lane>(arm: &Arm, g: &Self::Geometry<V>, y: &[V; 4]) -> V {
                <$goal as Batched>::nearness(arm, g, y)
            }
            #[inline(always)]
            fn may_contact<V: Lane>(
                arm: &Arm,
                g: &Self::Geometry<V>,
                y: &[V; 4],
                y1: &[V; 4],
                ke: &[[V; 4]; 15],
                ys15: &[V; 4],
                h: V,
            ) -> V::Mask {
                <$goal as Batched>::may_contact(arm, g, y, y1, ke, ys15, h)
            }
            fn search(
                arm: &Arm,
                g: &Self::Geometry<f64>,
                budget: &mut SearchBudget,
                dense: &DenseStep<f64, 4>,
                xtol: f64,
            ) -> Exit {
                <$goal as Batched>::search(arm, g, budget, dense, xtol)
            }
            fn finish(
                cfg: &TaskConfig<Self>,
                q: &[f64; $n],
                t: f64,
                y: State<f64>,
                stats: Stats,
            ) -> Result<Self::Shot, ShotError> {
                finish(q, cfg, t, y, stats)
            }
            fn miss(cfg: &TaskConfig<Self>, q: &[f64; $n], nearest: f64) -> ShotError {
                <$goal as Batched>::miss(
                    &goal_config(cfg),
                    &<$goal>::proxy(&q[puck_index::<$scheme>()..]),
                    nearest,
                )
            }
        }
    };
}

plan_task!(
    LinePredictive,
    Line,
    Predictive,
    LINE_PREDICTIVE,
    6,
    1,
    |s| [s.y_final]
);
plan_task!(
    LineHybrid,
    Line,
    Hybrid,
    LINE_HYBRID,
    10,
    1,
    |s| [s.y_final]
);
plan_task!(
    PlanePredictive,
    Plane,
    Predictive,
    PLANE_PREDICTIVE,
    7,
    2,
    |s| s.rest
);
plan_task!(PlaneHybrid, Plane, Hybrid, PLANE_HYBRID, 11, 2, |s| s.rest);
