//! The impedance tasks with an unexpected load: [`Line`] and [`Plane`]
//! with a point mass at the mallet B that the impedance law knows nothing
//! of (issue 24 item 2's baseline against the plan schemes of
//! [`crate::task::driven`]).
//!
//! [`WithLoad<G>`] has the goal's task vector, names and target; its value
//! holds the goal's own constants and the load (kg). The arm's equations of
//! motion are [`crate::load::Loaded`]. The impedance arm is passive with or
//! without the load, so the energy bound of [`crate::bound`] holds with the
//! load's kinetic energy counted ([`loaded_energy_rule`]); the goal's own
//! checks (which count the rods' only, a weaker bound) run as well.
//!
//! [`WithLoad::pulse`] adds a force pulse at the mallet ([`crate::pulse`]).
//! A pulsed arm is forced, not passive: its shot (the forced path,
//! [`forced_finish`]) is checked by the energy balance of
//! [`crate::effort::balance_rule`] (kinetic energy against the work of the
//! joint moments and of the pulse, integrated again along the motion)
//! instead of the energy bound, and launches the puck without the bound.
//!
//! Invariant: with load 0 and no pulse every path is the goal's own,
//! chosen once per shot (not `+ 0 * ...` in the right-hand side), so the
//! shot is bit for bit the impedance task's; with a load > 0 or a pulse
//! only the lagrange model runs ([`ShotError::Unsupported`] otherwise), a
//! pulse with the exact strike only.

use super::driven::{check_state, DrivenGoal};
use super::line::{Line, TaskVector, N_TASK};
use super::plane::{self, Plane, PlaneShot, N as PLANE_N};
use super::{Goal, Task, TaskSpec};
use crate::arm::{Arm, State};
use crate::batch::{shoot_one, Batched};
use crate::bound::{Impossibility, ENERGY_SLACK};
use crate::effort::kinetic_energy;
use crate::effort::{balance_rule, Motion, Profile};
use crate::error::ShotError;
use crate::goal::{impedance, Shot, TaskConfig};
use crate::lanes::Lane;
use crate::lanes::Real;
use crate::load::Loaded;
use crate::model::{Dynamics, Lagrange, ModelKind};
use crate::ode::{DenseStep, Stats};
use crate::pulse::{Pulse, PulseField};
use crate::scalar::Scalar;
use crate::strike::{Exit, SearchBudget};
use crate::torque::{Impedance, TorqueLaw};

/// An impedance task `G` whose true arm carries `load` kg at the mallet.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct WithLoad<G> {
    /// The goal's own constants.
    pub goal: G,
    /// The point mass at B, kg (>= 0; default 0: the goal's own task).
    pub load: f64,
    /// A force pulse at the mallet ([`crate::pulse`]; default none).
    pub pulse: Option<Pulse>,
}

/// The line task with a load at the mallet.
pub type LineLoaded = WithLoad<Line>;
/// The plane task with a load at the mallet.
pub type PlaneLoaded = WithLoad<Plane>;

/// The goal's configuration of `cfg` (the same problem and solver).
pub fn goal_config<G: Task>(cfg: &TaskConfig<WithLoad<G>>) -> TaskConfig<G>
where
    WithLoad<G>: Task<Target = G::Target>,
{
    cfg.with_task(cfg.problem.task.goal)
}

/// Validate the load and the pulse of `cfg` (a load > 0 or a pulse that
/// acts need the lagrange model; a pulse the exact strike).
fn check_disturbance<G: Task>(cfg: &TaskConfig<WithLoad<G>>) -> Result<(), ShotError>
where
    WithLoad<G>: Task,
{
    let p = &cfg.problem;
    check_load(p.task.load, p.model)?;
    let exact = cfg.strike_rule() == crate::strike::StrikeRule::Exact;
    crate::pulse::check(&p.task.pulse, p.model, exact)
}

/// Does the shot carry a pulse that acts (the forced path, chosen once per
/// shot)?
fn forced<G>(cfg: &TaskConfig<WithLoad<G>>) -> bool
where
    WithLoad<G>: Task,
{
    crate::pulse::active(cfg.problem.task.pulse).is_some()
}

fn check_load(load: f64, model: ModelKind) -> Result<(), ShotError> {
    if !(load.is_finite() && load >= 0.0) {
        return Err(ShotError::InvalidInput {
            field: "load",
            value: load,
            reason: "the point mass at the mallet must be finite and >= 0",
        });
    }
    if load > 0.0 && model != ModelKind::Lagrange {
        return Err(ShotError::Unsupported {
            what: "a load at the mallet runs the lagrange model only",
        });
    }
    Ok(())
}

/// The passive arm's energy bound with the load's kinetic energy
/// counted: kinetic (rods and load) plus spring energy at the strike
/// within [`ENERGY_SLACK`] of its initial value.
pub fn loaded_energy_rule(
    arm: &Arm,
    load: f64,
    law: &Impedance<f64>,
    initial: &State<f64>,
    y: &State<f64>,
) -> Result<(), Impossibility> {
    let e = |y: &State<f64>| kinetic_energy(arm, load, y) + law.spring_energy(y);
    let (strike, initial) = (e(y), e(initial));
    if strike <= initial + ENERGY_SLACK * initial {
        Ok(())
    } else {
        Err(Impossibility::Energy { strike, initial })
    }
}

fn energy_check(
    cfg_arm: &Arm,
    load: f64,
    q: &[f64],
    initial: &State<f64>,
    t: f64,
    y: &State<f64>,
) -> Result<(), ShotError> {
    if !y.iter().all(|v| v.is_finite()) {
        return Err(ShotError::Impossible {
            t,
            what: Impossibility::State,
        });
    }
    loaded_energy_rule(cfg_arm, load, &impedance(q), initial, y)
        .map_err(|what| ShotError::Impossible { t, what })
}

/// The true arm's equations of motion: the rods' [`Lagrange`] model when
/// the load is 0, else [`Loaded`] (chosen by the load, the same for every
/// evaluation of a shot).
#[derive(Clone, Copy, Debug, Default)]
pub struct TrueArm {
    /// The point mass at B, kg.
    pub load: f64,
}

impl Dynamics for TrueArm {
    #[inline(always)]
    fn accel<S: Real>(&self, arm: &Arm, y: &State<S>, mo: S, ma: S) -> (S, S) {
        if self.load == 0.0 {
            Lagrange.accel(arm, y, mo, ma)
        } else {
            Loaded { load: self.load }.accel(arm, y, mo, ma)
        }
    }
}

/// Each lane's right-hand side: the impedance law, the true arm
/// ([`TrueArm`]) and the pulse at the mallet.
#[derive(Clone, Copy, Debug)]
pub struct LoadField<V> {
    /// The impedance law, lane by lane.
    pub law: Impedance<V>,
    /// The load, kg (the same in every lane).
    pub load: f64,
    /// The force pulse on each lane's current piece.
    pub pulse: PulseField<V>,
}

impl<V: Lane> LoadField<V> {
    /// The impedance law's joint moments (M_O, M_A) in every lane.
    #[inline(always)]
    pub fn moments(&self, t: V, y: &[V; 4]) -> (V, V) {
        self.law.moments(t, y)
    }

    /// y' of the true arm under the joint moments (M_O, M_A) and the pulse
    /// (the operations of [`Dynamics::rhs`] without a pulse).
    #[inline(always)]
    pub fn accel(&self, arm: &Arm, y: &[V; 4], mo: V, ma: V) -> [V; 4] {
        let (mo, ma) = self.pulse.apply(arm, y, mo, ma);
        let (a1, a2) = TrueArm { load: self.load }.accel(arm, y, mo, ma);
        [y[1], a1, y[3], a2]
    }

    #[inline(always)]
    fn rhs(&self, arm: &Arm, t: V, y: &[V; 4]) -> [V; 4] {
        let (mo, ma) = self.moments(t, y);
        self.accel(arm, y, mo, ma)
    }
}

/// The profile of a forced impedance shot of `q` (real parts) up to its
/// contact at `t` in state `y` under the applied moments `law` (the
/// impedance law, or it with motor noise), cut at the pulse's breakpoints
/// and `more`, and the energy balance of a forced arm on it
/// ([`crate::effort::balance_rule`], [`crate::pulse`]'s "Energy").
pub(crate) fn forced_check<G, L: TorqueLaw<f64>>(
    cfg: &TaskConfig<WithLoad<G>>,
    law: &L,
    more: Option<&dyn Fn(f64) -> f64>,
    t: f64,
    y: &State<f64>,
) -> Result<Profile, ShotError>
where
    WithLoad<G>: Task,
{
    check_state(t, y)?;
    let p = &cfg.problem;
    let load = p.task.load;
    let pulse = crate::pulse::active(p.task.pulse);
    let motion = Motion {
        arm: p.arm,
        dynamics: TrueArm { load },
        load,
        pulse,
    };
    let b = |s: f64| {
        let b = crate::pulse::breakpoint(&pulse, s);
        more.map_or(b, |m| b.min(m(s)))
    };
    let prof = motion.profile(law, &p.initial, t, y, b, &cfg.solver.ode, None)?;
    balance_rule(&prof).map_err(|what| ShotError::Impossible { t, what })?;
    Ok(prof)
}

/// The forced shot after its contact at `t` in state `y`: the balance of
/// [`forced_check`], then the goal's impact and slide (without the passive
/// arm's energy bound, which a forced arm need not keep).
pub(crate) fn forced_finish<G: DrivenGoal, L: TorqueLaw<f64>>(
    cfg: &TaskConfig<WithLoad<G>>,
    q: &[f64],
    law: &L,
    more: Option<&dyn Fn(f64) -> f64>,
    t: f64,
    y: State<f64>,
    stats: Stats,
) -> Result<G::Shot, ShotError>
where
    WithLoad<G>: Task<Target = G::Target>,
{
    forced_check(cfg, law, more, t, &y)?;
    let gcfg = goal_config(cfg);
    let of = G::after(&gcfg, &q[6..6 + G::PUCK], t, y, stats)?;
    Ok(G::record(&of, &gcfg))
}

/// The forced shot (a pulse acts) in any scalar type: the goal's contact
/// search on the true arm with the pulse, cut at the pulse's onset and
/// end, then [`forced_finish`]'s checks and the goal's impact.
fn forced_generic<G: DrivenGoal, S: Scalar>(
    q: &[S],
    cfg: &TaskConfig<WithLoad<G>>,
) -> Result<G::Of<S>, ShotError>
where
    WithLoad<G>: Task<Target = G::Target>,
{
    let p = &cfg.problem;
    let arm = p.arm;
    let law = impedance(q);
    let dynamics = TrueArm { load: p.task.load };
    let pulse = crate::pulse::active(p.task.pulse);
    let f = |t: f64, y: &State<S>| {
        let (mo, ma) = law.moments(S::cst(t), y);
        let (mo, ma) = PulseField::<S>::at(&pulse, t).apply(&arm, y, mo, ma);
        let (a1, a2) = dynamics.accel(&arm, y, mo, ma);
        [y[1], a1, y[3], a2]
    };
    let gcfg = goal_config(cfg);
    let puck = &q[6..6 + G::PUCK];
    let (t, y, stats) = G::contact(
        f,
        |t| crate::pulse::breakpoint(&pulse, t),
        |_, _: &mut State<S>| {},
        puck,
        &gcfg,
    )?;
    let q_re: Vec<f64> = q.iter().map(|v| v.re()).collect();
    forced_check(cfg, &impedance(&q_re), None, t.re(), &y.map(|v| v.re()))?;
    G::after(&gcfg, puck, t, y, stats)
}

/// The line task's generic shot with a load.
pub fn shoot_line_generic<S: Scalar>(
    q: &[S; N_TASK],
    cfg: &TaskConfig<LineLoaded>,
) -> Result<crate::goal::ShotOf<S>, ShotError> {
    let load = cfg.problem.task.load;
    check_disturbance(cfg)?;
    let gcfg = goal_config(cfg);
    if forced(cfg) {
        crate::goal::validate(&TaskVector(q.map(|v| v.re())), &gcfg)?;
        return forced_generic(q, cfg);
    }
    if load == 0.0 {
        return crate::goal::shoot_generic(q, &gcfg);
    }
    let q_re = TaskVector(q.map(|v| v.re()));
    crate::goal::validate(&q_re, &gcfg)?;
    let s = crate::goal::shoot_with(Loaded { load }, q, &gcfg)?;
    let p = &cfg.problem;
    energy_check(
        &p.arm,
        load,
        &q_re.0,
        &p.initial,
        s.strike_time.re(),
        &s.state.map(|v| v.re()),
    )?;
    Ok(s)
}

/// The plane task's generic shot with a load.
pub fn shoot_plane_generic<S: Scalar>(
    q: &[S; PLANE_N],
    cfg: &TaskConfig<PlaneLoaded>,
) -> Result<plane::PlaneShotOf<S>, ShotError> {
    let load = cfg.problem.task.load;
    check_disturbance(cfg)?;
    let gcfg = goal_config(cfg);
    if forced(cfg) {
        plane::validate(&q.map(|v| v.re()), &gcfg)?;
        return forced_generic(q, cfg);
    }
    if load == 0.0 {
        return plane::shoot_generic(q, &gcfg);
    }
    let q_re = q.map(|v| v.re());
    plane::validate(&q_re, &gcfg)?;
    let s = plane::shoot_with(Loaded { load }, q, &gcfg)?;
    let p = &cfg.problem;
    energy_check(
        &p.arm,
        load,
        &q_re,
        &p.initial,
        s.contact_time.re(),
        &s.state.map(|v| v.re()),
    )?;
    Ok(s)
}

macro_rules! loaded_task {
    ($ty:ty, $goal:ty, $n:expr, $m:expr, $generic:ident, $record:ident, |$q:ident| $arr:expr, |$of:ident| $goal_of:expr) => {
        impl Task for $ty {
            type Target = <$goal as Task>::Target;
            const SPEC: &'static TaskSpec = <$goal as Task>::SPEC;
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
                <$goal as Task>::default_q()
            }
        }

        impl Goal<$n, $m> for $ty {
            fn goal<S: Scalar>(q: &[S; $n], cfg: &TaskConfig<Self>) -> Result<[S; $m], ShotError> {
                let $of = $generic(q, cfg)?;
                Ok($goal_of)
            }
        }

        impl $ty {
            /// One shot in plain floating point (bit for bit the goal's own
            /// shot when the load is 0).
            pub fn shoot(
                q: &<$goal as Batched>::Vector,
                cfg: &TaskConfig<Self>,
            ) -> Result<<$goal as Batched>::Shot, ShotError> {
                if Self::runs_batched(cfg) {
                    shoot_one(q, cfg)
                } else {
                    Self::one_by_one(q, cfg)
                }
            }
        }

        impl Batched for $ty {
            type Vector = <$goal as Batched>::Vector;
            type Shot = <$goal as Batched>::Shot;
            type Geometry<V: Lane> = <$goal as Batched>::Geometry<V>;
            type Field<V: Lane> = LoadField<V>;

            #[inline(always)]
            fn values(q: &Self::Vector) -> &[f64] {
                <$goal as Batched>::values(q)
            }
            fn runs_batched(cfg: &TaskConfig<Self>) -> bool {
                check_disturbance(cfg).is_ok()
                    && <$goal as Batched>::runs_batched(&goal_config(cfg))
            }
            fn one_by_one(
                q: &Self::Vector,
                cfg: &TaskConfig<Self>,
            ) -> Result<Self::Shot, ShotError> {
                let load = cfg.problem.task.load;
                check_disturbance(cfg)?;
                let gcfg = goal_config(cfg);
                if load == 0.0 && !forced(cfg) {
                    return <$goal as Batched>::one_by_one(q, &gcfg);
                }
                // A load with the grid strike rule (the only unbatched
                // lagrange configuration).
                let $q = q;
                let s = $generic::<f64>(&$arr, cfg)?;
                Ok($record(&s, &gcfg))
            }
            #[inline(always)]
            fn field(q: &Self::Vector, cfg: &TaskConfig<Self>) -> LoadField<f64> {
                LoadField {
                    law: impedance(<$goal as Batched>::values(q)),
                    load: cfg.problem.task.load,
                    pulse: PulseField::at(&crate::pulse::active(cfg.problem.task.pulse), 0.0),
                }
            }
            #[inline(always)]
            fn set_field<V: Lane>(f: &mut LoadField<V>, i: usize, v: &LoadField<f64>) {
                <$goal as Batched>::set_field(&mut f.law, i, &v.law);
                f.load = v.load;
                f.pulse.set(i, &v.pulse);
            }
            #[inline(always)]
            fn get_field<V: Lane>(f: &LoadField<V>, i: usize) -> LoadField<f64> {
                LoadField {
                    law: <$goal as Batched>::get_field(&f.law, i),
                    load: f.load,
                    pulse: f.pulse.get(i),
                }
            }
            #[inline(always)]
            fn idle_field<V: Lane>(cfg: &TaskConfig<Self>) -> LoadField<V> {
                LoadField {
                    law: impedance(&[V::splat(0.0); 6]),
                    load: cfg.problem.task.load,
                    pulse: PulseField::at(&crate::pulse::active(cfg.problem.task.pulse), 0.0),
                }
            }
            fn next_breakpoint(_q: &Self::Vector, cfg: &TaskConfig<Self>, t: f64) -> f64 {
                crate::pulse::breakpoint(&crate::pulse::active(cfg.problem.task.pulse), t)
            }
            #[inline(always)]
            fn piece(_q: &Self::Vector, cfg: &TaskConfig<Self>, f: &mut LoadField<f64>, t0: f64) {
                f.pulse = PulseField::at(&crate::pulse::active(cfg.problem.task.pulse), t0);
            }
            #[inline(always)]
            fn rhs<V: Lane>(arm: &Arm, f: &LoadField<V>, t: V, y: &[V; 4]) -> [V; 4] {
                f.rhs(arm, t, y)
            }
            fn start(
                q: &Self::Vector,
                cfg: &TaskConfig<Self>,
            ) -> Result<Self::Geometry<f64>, ShotError> {
                check_disturbance(cfg)?;
                <$goal as Batched>::start(q, &goal_config(cfg))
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
                q: &Self::Vector,
                t: f64,
                y: State<f64>,
                stats: Stats,
            ) -> Result<Self::Shot, ShotError> {
                let load = cfg.problem.task.load;
                if forced(cfg) {
                    let values = <$goal as Batched>::values(q);
                    let law = impedance(values);
                    return forced_finish::<$goal, _>(cfg, values, &law, None, t, y, stats);
                }
                if load > 0.0 {
                    let p = &cfg.problem;
                    energy_check(
                        &p.arm,
                        load,
                        <$goal as Batched>::values(q),
                        &p.initial,
                        t,
                        &y,
                    )?;
                }
                <$goal as Batched>::finish(&goal_config(cfg), q, t, y, stats)
            }
            fn miss(cfg: &TaskConfig<Self>, q: &Self::Vector, nearest: f64) -> ShotError {
                <$goal as Batched>::miss(&goal_config(cfg), q, nearest)
            }
        }
    };
}

fn line_record(s: &crate::goal::ShotOf<f64>, cfg: &TaskConfig<Line>) -> Shot {
    s.shot(cfg.problem.target)
}

fn plane_record(s: &plane::PlaneShotOf<f64>, cfg: &TaskConfig<Plane>) -> PlaneShot {
    s.shot(cfg)
}

loaded_task!(
    LineLoaded,
    Line,
    N_TASK,
    1,
    shoot_line_generic,
    line_record,
    |q| q.0,
    |s| [s.y_final]
);
loaded_task!(
    PlaneLoaded,
    Plane,
    PLANE_N,
    2,
    shoot_plane_generic,
    plane_record,
    |q| *q,
    |s| s.rest
);
