//! The plane task: a puck at a point P0 = (x_p0, y_p0) of the plane,
//! struck obliquely by the mallet's disc, sliding to rest at the 2-D goal
//! (x_final, y_final).
//!
//! q = (kappa_o, c_o, kappa_a, c_a, theta_o0, theta_a0, x_p0, y_p0) (n = 8);
//! the first six are the line task's impedance parameters. It runs the
//! first-principles arm ([`crate::model::ModelKind::Lagrange`]) only, unrotated:
//! the arm swings from its initial state and the puck is where it is. One
//! shot:
//!
//! 1. contact: the first time the mallet's disc (radius r_m, centre B)
//!    touches the puck's (radius r_p, centre P0), located exactly
//!    ([`crate::contact`]); a mallet that never reaches it is `no_strike`;
//! 2. impact along the line of centres n = (P0 - B)/|P0 - B| by the heavy
//!    mallet, which does not spin ([`crate::impact`]): the puck leaves with
//!    (1 + e)(v_B . n) along n and, by Coulomb friction mu_c at the
//!    contact, a tangential velocity and a spin (stick or slide);
//! 3. slide to rest in a straight line, or off the rails if any
//!    ([`crate::slide`]).
//!
//! Invariant: a shot is `Ok` only if its inputs are in range ([`validate`],
//! before any integration), the arm's energy at the contact is within the
//! passive arm's bound, the mallet approaches (v_B . n > 0), and the launch
//! velocity and the rest point are finite; every other outcome is a typed
//! [`ShotError`].

use super::{ComponentSpec, Goal, GoalSpec, NominalScale, Task, TaskSpec, ARM_COMPONENTS};
use crate::arm::{Arm, State};
use crate::bound::{energy_rule, Impossibility};
use crate::contact::{ContactEvent, ContactGap, ContactGuard};
use crate::error::ShotError;
use crate::goal::{impedance, solver_error, TaskConfig};
use crate::impact::impact;
use crate::model::{Dynamics, Lagrange, ModelKind};
use crate::ode::{solve, DenseStep, SolveError, Stats, Termination};
use crate::scalar::Scalar;
use crate::slide::{slide, Rails};
use crate::strike::StrikeRule;
use crate::task::Component;

/// The plane task's size n.
pub const N: usize = 8;
/// The plane task's goal dimension m.
pub const M: usize = 2;

/// Index of x_p0 in q.
pub const X_P0: usize = 6;
/// Index of y_p0 in q.
pub const Y_P0: usize = 7;

/// The plane task's names.
pub const SPEC: TaskSpec = TaskSpec {
    name: "plane",
    components: &[
        ARM_COMPONENTS[0],
        ARM_COMPONENTS[1],
        ARM_COMPONENTS[2],
        ARM_COMPONENTS[3],
        ARM_COMPONENTS[4],
        ARM_COMPONENTS[5],
        ComponentSpec::new("x_p0", "xP0", "m", NominalScale::PuckDistance),
        ComponentSpec::new("y_p0", "yP0", "m", NominalScale::PuckDistance),
    ],
    goals: &[
        GoalSpec {
            name: "x_final",
            unit: "m",
        },
        GoalSpec {
            name: "y_final",
            unit: "m",
        },
    ],
};

/// The plane task's constants.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plane {
    /// The mallet's radius r_m, m (default 0.04815, the AirHockeyChallenge
    /// table's mallet).
    pub mallet_radius: f64,
    /// The puck's radius r_p, m (default 0.03165, the AirHockeyChallenge
    /// puck).
    pub puck_radius: f64,
    /// Coulomb friction mu_c between mallet and puck (default 0: a
    /// frictionless mallet, as the AirHockeyChallenge's).
    pub contact_friction: f64,
    /// The table's rails, if any (default none).
    pub rails: Option<Rails>,
}

impl Default for Plane {
    fn default() -> Self {
        Plane {
            mallet_radius: 0.04815,
            puck_radius: 0.03165,
            contact_friction: 0.0,
            rails: None,
        }
    }
}

/// The default task vector: Table 3's impedance parameters with the puck
/// where their mallet path meets it nearly head on.
pub const DEFAULT_Q: [f64; N] = [10.0, 5.0, 10.0, 5.0, 0.7227, -1.4454, 0.08, 0.53];

/// The default target (x_T, y_T), m.
pub const DEFAULT_TARGET: [f64; M] = [1.5, 5.0];

impl Task for Plane {
    type Target = [f64; M];
    const SPEC: &'static TaskSpec = &SPEC;
    fn default_target() -> [f64; M] {
        DEFAULT_TARGET
    }
    fn target_values(target: &[f64; M]) -> Vec<f64> {
        target.to_vec()
    }
    fn target_from(values: &[f64]) -> Option<[f64; M]> {
        <[f64; M]>::try_from(values).ok()
    }
    fn default_q() -> Vec<f64> {
        DEFAULT_Q.to_vec()
    }
}

impl Goal<N, M> for Plane {
    fn goal<S: Scalar>(q: &[S; N], cfg: &TaskConfig<Plane>) -> Result<[S; M], ShotError> {
        Ok(shoot_generic(q, cfg)?.rest)
    }
}

/// One evaluated plane shot.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlaneShot {
    /// Where the puck stops, (x_final, y_final), m.
    pub rest: [f64; 2],
    /// rest - target, m.
    pub goal_error: [f64; 2],
    /// Time of the contact, s.
    pub contact_time: f64,
    /// The contact point of the two discs, B + r_m n, m.
    pub contact: [f64; 2],
    /// The mallet's centre B at the contact, m.
    pub mallet: [f64; 2],
    /// The line of centres n (unit, from mallet to puck).
    pub normal: [f64; 2],
    /// The mallet's velocity at the contact, m/s.
    pub v_mallet: [f64; 2],
    /// The puck's launch velocity, m/s.
    pub v_puck: [f64; 2],
    /// The puck's spin after the impact, rad/s (counter-clockwise).
    pub spin: f64,
    /// Did the contact stick (the puck leaves rolling on the mallet) rather
    /// than slide?
    pub stick: bool,
    /// Bounces off the rails.
    pub bounces: usize,
    /// The slide's duration, s.
    pub slide_time: f64,
    /// Right-hand-side evaluations used.
    pub rhs_evals: usize,
    /// Accepted integration steps.
    pub steps: usize,
}

/// A plane shot in a generic scalar.
#[derive(Clone, Copy, Debug)]
pub struct PlaneShotOf<S> {
    /// Where the puck stops, m.
    pub rest: [S; 2],
    /// Contact time, s.
    pub contact_time: S,
    /// The mallet's centre at the contact, m.
    pub mallet: [S; 2],
    /// The line of centres.
    pub normal: [S; 2],
    /// The mallet's velocity at the contact, m/s.
    pub v_mallet: [S; 2],
    /// The puck's launch velocity, m/s.
    pub v_puck: [S; 2],
    /// The puck's spin after the impact, rad/s.
    pub spin: S,
    /// Stick (true) or slide at the contact.
    pub stick: bool,
    /// Bounces off the rails.
    pub bounces: usize,
    /// The slide's duration, s.
    pub slide_time: S,
    /// Arm state at the contact.
    pub state: State<S>,
    /// Integrator work counters.
    pub stats: Stats,
}

impl PlaneShotOf<f64> {
    /// The plain record of this shot for the target (m).
    pub(crate) fn shot(&self, cfg: &TaskConfig<Plane>) -> PlaneShot {
        let t = cfg.problem.target;
        let r_m = cfg.problem.task.mallet_radius;
        PlaneShot {
            rest: self.rest,
            goal_error: [self.rest[0] - t[0], self.rest[1] - t[1]],
            contact_time: self.contact_time,
            contact: [
                self.mallet[0] + r_m * self.normal[0],
                self.mallet[1] + r_m * self.normal[1],
            ],
            mallet: self.mallet,
            normal: self.normal,
            v_mallet: self.v_mallet,
            v_puck: self.v_puck,
            spin: self.spin,
            stick: self.stick,
            bounces: self.bounces,
            slide_time: self.slide_time,
            rhs_evals: self.stats.rhs_evals,
            steps: self.stats.accepted,
        }
    }
}

fn check(field: &'static str, value: f64, ok: bool, reason: &'static str) -> Result<(), ShotError> {
    if !value.is_finite() {
        Err(ShotError::InvalidInput {
            field,
            value,
            reason: "must be finite",
        })
    } else if ok {
        Ok(())
    } else {
        Err(ShotError::InvalidInput {
            field,
            value,
            reason,
        })
    }
}

/// The contact geometry of `q` under `cfg`.
pub fn contact_gap(q: &[f64; N], cfg: &TaskConfig<Plane>) -> ContactGap {
    let t = &cfg.problem.task;
    ContactGap {
        p: [q[X_P0], q[Y_P0]],
        reach: t.mallet_radius + t.puck_radius,
        length: cfg.problem.arm.length,
    }
}

/// Reject inputs outside their ranges before any integration: the
/// impedance components as the line task's ([`crate::ranges`]), finite
/// puck coordinates, the arm, the puck, the plane's constants and rails,
/// the solver settings, a finite target and initial state, and a mallet
/// that starts clear of the puck (and a puck inside the rails).
pub fn validate(q: &[f64; N], cfg: &TaskConfig<Plane>) -> Result<(), ShotError> {
    let p = &cfg.problem;
    if p.model != ModelKind::Lagrange {
        return Err(ShotError::Unsupported {
            what: "the plane task runs the lagrange model only (the thesis model is the line task's reproduction)",
        });
    }
    if cfg.strike_rule() != StrikeRule::Exact {
        return Err(ShotError::Unsupported {
            what: "the plane task locates its contact exactly (no grid strike rule)",
        });
    }
    for (c, v) in Component::ALL.iter().zip(q).take(6) {
        crate::ranges::component_rule(*c, *v)?;
    }
    check("x_p0", q[X_P0], true, "")?;
    check("y_p0", q[Y_P0], true, "")?;
    crate::ranges::validate_physics(p.arm, &p.puck, p.horizon, &cfg.solver.ode)?;
    check("target x", p.target[0], true, "")?;
    check("target y", p.target[1], true, "")?;
    for (field, v) in ["th1(0)", "w1(0)", "th2(0)", "w2(0)"]
        .into_iter()
        .zip(p.initial)
    {
        check(field, v, true, "")?;
    }
    let t = &p.task;
    check(
        "mallet_radius",
        t.mallet_radius,
        t.mallet_radius > 0.0,
        "must be > 0",
    )?;
    check(
        "puck_radius",
        t.puck_radius,
        t.puck_radius > 0.0,
        "must be > 0",
    )?;
    check(
        "contact_friction",
        t.contact_friction,
        t.contact_friction >= 0.0,
        "must be >= 0",
    )?;
    let gap = contact_gap(q, cfg);
    let start = gap.gap_at(p.initial[0], p.initial[2]);
    check(
        "x_p0",
        q[X_P0],
        start > 0.0,
        "the mallet starts touching the puck (|P0 - B(0)| <= r_m + r_p)",
    )?;
    if let Some(r) = &t.rails {
        check("rails.x_min", r.x[0], true, "")?;
        check(
            "rails.x_max",
            r.x[1],
            r.x[1] > r.x[0],
            "must be above x_min",
        )?;
        check("rails.y_max", r.y_max, true, "")?;
        check(
            "rails.restitution",
            r.restitution,
            (0.0..=1.0).contains(&r.restitution),
            "must be in [0, 1]",
        )?;
        check(
            "rails.friction",
            r.friction,
            r.friction >= 0.0,
            "must be >= 0",
        )?;
        let rp = t.puck_radius;
        check(
            "x_p0",
            q[X_P0],
            q[X_P0] >= r.x[0] + rp && q[X_P0] <= r.x[1] - rp,
            "the puck must lie between the side rails",
        )?;
        check(
            "y_p0",
            q[Y_P0],
            q[Y_P0] <= r.y_max - rp,
            "the puck must lie below the far rail",
        )?;
    }
    Ok(())
}

/// |g'| below this fraction of 2 |P0 - B| |v_B| counts as a tangential
/// contact in the derivative correction (dimensionless).
const TANGENT_TOL: f64 = 1e-10;

/// Implicit-function correction of a contact at `t_hit` (s) on the dense
/// step `d`: Newton on g(t, q) = |P0(q) - B(t; q)|^2 - R^2 with the dense
/// output in S (two iterations, as the line task's strike). A tangential
/// contact (|g'| ~ 0) is a typed error.
pub(crate) fn contact_time_correction<S: Scalar>(
    d: &DenseStep<S, 4>,
    t_hit: f64,
    arm: &Arm,
    p: [S; 2],
    reach: f64,
) -> Result<(S, State<S>), ShotError> {
    let mut t = S::cst(t_hit);
    for _ in 0..2 {
        let y = d.eval_frac((t - d.t0) / d.h);
        let b = arm.mallet_position(&y);
        let v = arm.mallet_velocity(&y);
        let (dx, dy) = (p[0] - b[0], p[1] - b[1]);
        let g = dx * dx + dy * dy - reach * reach;
        let g_dot = -((dx * v[0] + dy * v[1]) * 2.0);
        let rate = 2.0
            * (dx.re() * dx.re() + dy.re() * dy.re()).sqrt()
            * (v[0].re() * v[0].re() + v[1].re() * v[1].re()).sqrt();
        let gd = g_dot.re();
        if !gd.is_finite() || gd.abs() <= TANGENT_TOL * rate {
            return Err(ShotError::Solver(SolveError::TangentialEvent { t: t_hit }));
        }
        t -= g / g_dot;
    }
    Ok((t, d.eval_frac((t - d.t0) / d.h)))
}

/// Evaluate the plane shot in any scalar type (duals for derivatives).
pub fn shoot_generic<S: Scalar>(
    q: &[S; N],
    cfg: &TaskConfig<Plane>,
) -> Result<PlaneShotOf<S>, ShotError> {
    validate(&q.map(|v| v.re()), cfg)?;
    shoot_with(Lagrange, q, cfg)
}

/// The plane shot of `q` with the equations of motion `model` (inputs
/// already validated).
pub(crate) fn shoot_with<S: Scalar, D: Dynamics>(
    model: D,
    q: &[S; N],
    cfg: &TaskConfig<Plane>,
) -> Result<PlaneShotOf<S>, ShotError> {
    let q_re = q.map(|v| v.re());
    let arm = cfg.problem.arm;
    let law = impedance(q);
    let y0: State<S> = cfg.problem.initial.map(S::cst);
    let gap = contact_gap(&q_re, cfg);
    let rhs = |t: f64, y: &State<S>| model.rhs(&arm, &law, S::cst(t), y);
    let event = ContactEvent {
        gap,
        budget: Default::default(),
    };
    let mut guard = ContactGuard {
        gap,
        nearest: gap.gap_at(cfg.problem.initial[0], cfg.problem.initial[2]) + gap.reach * gap.reach,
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
    let (Termination::Event, Some(hit)) = (sol.termination, sol.events.last()) else {
        if let Some(t) = guard.diverged_at {
            return Err(ShotError::Diverged { t });
        }
        return Err(no_contact(&q_re, cfg, guard.nearest));
    };
    let (t, y) = if S::HAS_DERIVATIVES {
        contact_time_correction(&hit.dense, hit.t, &arm, [q[X_P0], q[Y_P0]], gap.reach)?
    } else {
        (S::cst(hit.t), hit.y)
    };
    after_contact(cfg, q, t, y, sol.stats)
}

/// The shot's error for a mallet that never touched the puck; `nearest` is
/// the smallest |P0 - B|^2 seen, m^2.
pub(crate) fn no_contact(q: &[f64; N], cfg: &TaskConfig<Plane>, nearest: f64) -> ShotError {
    let t = &cfg.problem.task;
    ShotError::NoContact {
        p0: [q[X_P0], q[Y_P0]],
        horizon: cfg.problem.horizon,
        nearest: nearest.max(0.0).sqrt(),
        reach: t.mallet_radius + t.puck_radius,
    }
}

/// The impact, the checks and the slide after a contact at `t` (s) in
/// arm state `y`, for task vector `q` (the one function every path
/// shares).
pub(crate) fn after_contact<S: Scalar>(
    cfg: &TaskConfig<Plane>,
    q: &[S; N],
    t: S,
    y: State<S>,
    stats: Stats,
) -> Result<PlaneShotOf<S>, ShotError> {
    let problem = &cfg.problem;
    let arm = problem.arm;
    let t_re = t.re();
    let fail = |what| ShotError::Impossible { t: t_re, what };
    let y_re = y.map(|v| v.re());
    if !y_re.iter().all(|v| v.is_finite()) {
        return Err(fail(Impossibility::State));
    }
    let law = impedance(&q.map(|v| v.re()));
    energy_rule(&arm, &law, &problem.initial, &y_re).map_err(fail)?;
    launch(cfg, [q[X_P0], q[Y_P0]], t, y, stats)
}

/// The impact and the slide after a contact at `t` (s) in arm state `y`
/// (finite) with the puck at `p0`: the part of [`after_contact`] after the
/// energy rule, which every scheme shares.
pub(crate) fn launch<S: Scalar>(
    cfg: &TaskConfig<Plane>,
    p0: [S; 2],
    t: S,
    y: State<S>,
    stats: Stats,
) -> Result<PlaneShotOf<S>, ShotError> {
    let problem = &cfg.problem;
    let task = &problem.task;
    let arm = problem.arm;
    let t_re = t.re();
    let fail = |what| ShotError::Impossible { t: t_re, what };
    let b = arm.mallet_position(&y);
    let v_b = arm.mallet_velocity(&y);
    let (dx, dy) = (p0[0] - b[0], p0[1] - b[1]);
    let dist = (dx * dx + dy * dy).sqrt();
    let n = [dx / dist, dy / dist];
    // The puck is at rest: its velocity relative to the mallet is -v_B.
    let imp = impact(
        [-v_b[0], -v_b[1]],
        S::cst(0.0),
        n,
        task.puck_radius,
        problem.puck.restitution,
        task.contact_friction,
    );
    let v = imp.dv;
    let speed = (v[0].re() * v[0].re() + v[1].re() * v[1].re()).sqrt();
    if !(imp.normal.re() > 0.0 && speed.is_finite()) {
        return Err(fail(Impossibility::PuckSpeed {
            v0: imp.normal.re(),
        }));
    }
    let rest = slide(
        p0,
        v,
        imp.dw,
        problem.puck.friction,
        problem.puck.gravity,
        task.puck_radius,
        task.rails.as_ref(),
        |_| {},
    )
    .map_err(ShotError::Slide)?;
    let (x, yf) = (rest.position[0].re(), rest.position[1].re());
    if !(x.is_finite() && yf.is_finite()) {
        return Err(fail(Impossibility::Rest { x, y: yf }));
    }
    Ok(PlaneShotOf {
        rest: rest.position,
        contact_time: t,
        mallet: b,
        normal: n,
        v_mallet: v_b,
        v_puck: v,
        spin: imp.dw,
        stick: imp.stick,
        bounces: rest.bounces,
        slide_time: rest.duration,
        state: y,
        stats,
    })
}

/// Evaluate one plane shot in plain floating point: the batched integrator
/// on one lane ([`crate::batch`]), so [`crate::batch::shoot_batch`] gives
/// the same bits.
pub fn shoot(q: &[f64; N], cfg: &TaskConfig<Plane>) -> Result<PlaneShot, ShotError> {
    crate::batch::shoot_one(q, cfg)
}

/// The puck's legs to rest after the shot of `q` (for the trajectory of the
/// puck): each leg's start, velocity, spin, length, duration and the rail it
/// ends at, and the contact time (s) they start at.
pub fn puck_legs(
    q: &[f64; N],
    cfg: &TaskConfig<Plane>,
) -> Result<(f64, Vec<crate::slide::Leg<f64>>), ShotError> {
    let s = shoot(q, cfg)?;
    let task = &cfg.problem.task;
    let mut legs = Vec::new();
    slide(
        [q[X_P0], q[Y_P0]],
        s.v_puck,
        s.spin,
        cfg.problem.puck.friction,
        cfg.problem.puck.gravity,
        task.puck_radius,
        task.rails.as_ref(),
        |l| legs.push(*l),
    )
    .map_err(ShotError::Slide)?;
    Ok((s.contact_time, legs))
}

/// The smooth piece of the goal a shot lies on: stick or slide at the
/// contact, and the rails the puck meets in order (the goal is smooth
/// within one regime; a change of regime is a kink).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Regime {
    /// Did the contact stick?
    pub stick: bool,
    /// The rails met, in order.
    pub rails: Vec<crate::slide::Rail>,
}

/// The regime of the shot of `q`.
pub fn regime(q: &[f64; N], cfg: &TaskConfig<Plane>) -> Result<Regime, ShotError> {
    let stick = shoot(q, cfg)?.stick;
    let (_, legs) = puck_legs(q, cfg)?;
    Ok(Regime {
        stick,
        rails: legs.iter().filter_map(|l| l.rail).collect(),
    })
}

/// The components along which the regime changes within a relative step
/// `relative` of `q` (either way; the step is relative to |q_i|, or to 1
/// SI unit where q_i = 0): where the goal has a kink close to q, its
/// derivatives at q are those of q's own piece only.
pub fn kinks_near(
    q: &[f64; N],
    cfg: &TaskConfig<Plane>,
    relative: f64,
) -> Result<Vec<usize>, ShotError> {
    let here = regime(q, cfg)?;
    let mut out = Vec::new();
    for i in 0..N {
        let h = relative * if q[i] != 0.0 { q[i].abs() } else { 1.0 };
        for sign in [-1.0, 1.0] {
            let mut p = *q;
            p[i] += sign * h;
            if regime(&p, cfg).ok().as_ref() != Some(&here) {
                out.push(i);
                break;
            }
        }
    }
    Ok(out)
}

/// Where the puck is at time `t` (s): at P0 until the contact at
/// `contact_time`, then along `legs` (each at the speed friction leaves
/// it, falling linearly in time at mu_k g = `decel`, m/s^2), then at rest.
pub fn puck_at(
    p0: [f64; 2],
    contact_time: f64,
    legs: &[crate::slide::Leg<f64>],
    decel: f64,
    t: f64,
) -> [f64; 2] {
    let mut tau = t - contact_time;
    if tau <= 0.0 {
        return p0;
    }
    let mut at = p0;
    for leg in legs {
        let v = leg.velocity;
        let speed = (v[0] * v[0] + v[1] * v[1]).sqrt();
        if speed == 0.0 {
            return leg.start;
        }
        let u = [v[0] / speed, v[1] / speed];
        if tau < leg.duration {
            let s = speed * tau - 0.5 * decel * tau * tau;
            return [leg.start[0] + s * u[0], leg.start[1] + s * u[1]];
        }
        tau -= leg.duration;
        at = [
            leg.start[0] + leg.length * u[0],
            leg.start[1] + leg.length * u[1],
        ];
    }
    at
}
