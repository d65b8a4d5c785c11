//! Any task with motor noise on its joint moments ([`crate::noise`]): the
//! wrapper task [`Noisy<T>`], whose batch vector [`Keyed`] carries each
//! shot's key beside its task vector, so that shots with different keys
//! run side by side in SIMD lanes.
//!
//! The tasks that take noise are the [`Motor`] tasks: the impedance tasks
//! with a load and a pulse ([`LineLoaded`], [`PlaneLoaded`]; with load 0
//! and no pulse they are the plain [`crate::task::Line`] and
//! [`crate::task::Plane`]) and the four plan tasks of
//! [`crate::task::driven`]. A noisy shot is
//!
//! ```text
//! shoot_batch_noisy(&cfg, &noise, &[Keyed { q, key }, ...], &mut out)
//! ```
//!
//! with `cfg` the task's own configuration (load, pulse, model, ...).
//! Each lane holds its piece's knot values ([`crate::noise::KnotLanes`],
//! set at every restart by [`Batched::piece`]) and interpolates them at its
//! own time; every knot is a breakpoint. The applied moments pass through
//! the task's own equations of motion (and its pulse) unchanged.
//!
//! A noisy arm is not passive: the shot is checked by the energy balance
//! of [`crate::effort::balance_rule`] on the applied moments (and the
//! pulse), integrated again along the motion as the plan tasks' are; a
//! plan task's effort, peak moment and work are those of the applied
//! (noisy) moments ([`crate::task::driven::DrivenShot`]).
//!
//! Not here: derivatives. [`Noisy`] has no [`crate::task::Goal`] (no dual
//! numbers, no Jacobian of a noisy shot), only the f64 lanes.
//!
//! Invariant: with the noise off (c_sd = sigma_0 = 0) every shot of
//! [`Noisy<T>`] is `T`'s, bit for bit: the path is chosen once per shot
//! (no knots, the task's own right-hand side and finish); with the noise on
//! the result of a shot depends only on its task vector, its key and the
//! configuration: not on its lane, the vector width, or the other shots of
//! the batch.

use super::driven::{finish_with, law_of, DriveField, DrivenShot, LineHybrid, LinePredictive};
use super::driven::{PlaneHybrid, PlanePredictive};
use super::line::Line;
use super::loaded::{forced_finish, LineLoaded, LoadField, PlaneLoaded};
use super::plane::Plane;
use super::{Task, TaskSpec};
use crate::arm::{Arm, State};
use crate::batch::{shoot_batch_of_width, shoot_one, Batched, Width};
use crate::error::ShotError;
use crate::goal::{impedance, TaskConfig};
use crate::lanes::Lane;
use crate::noise::{interpolate, KnotLanes, MotorNoise, NoiseSeries};
use crate::ode::{DenseStep, Stats};
use crate::scheme::{Hybrid, Predictive};
use crate::strike::{Exit, SearchBudget};
use crate::torque::TorqueLaw;
use std::cell::Cell;

/// Task `T` with motor noise `noise` on its joint moments.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Noisy<T> {
    /// The noiseless task (its load, pulse, scheme, ...).
    pub task: T,
    /// The motor noise.
    pub noise: MotorNoise,
}

/// One noisy shot as a batch takes it: the task vector and the shot's key
/// (which seeds its knot values).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Keyed<Q> {
    /// The task vector.
    pub q: Q,
    /// The key.
    pub key: u64,
}

/// What a task needs to take motor noise: its right-hand side split into
/// the commanded moments and the arm's response to the applied ones, and
/// its finish with the applied moments.
pub trait Motor: Batched {
    /// The commanded joint moments (M_O, M_A) in every lane.
    fn moments<V: Lane>(f: &Self::Field<V>, t: V, y: &[V; 4]) -> (V, V);
    /// y' under the applied moments (M_O, M_A) (and the task's pulse):
    /// `rhs` is `accel` of `moments`, the same operations.
    fn accel<V: Lane>(arm: &Arm, f: &Self::Field<V>, y: &[V; 4], mo: V, ma: V) -> [V; 4];
    /// The shot after its contact at `t` in state `y` with the noise
    /// `series`: checked, and (plan tasks) its effort, of the applied
    /// moments.
    fn finish_noisy(
        cfg: &TaskConfig<Self>,
        q: &Self::Vector,
        series: &NoiseSeries,
        t: f64,
        y: State<f64>,
        stats: Stats,
    ) -> Result<Self::Shot, ShotError>;
}

/// The noiseless task's configuration of `cfg`.
pub fn inner_config<T: Task>(cfg: &TaskConfig<Noisy<T>>) -> TaskConfig<T> {
    cfg.with_task(cfg.problem.task.task)
}

/// The noisy configuration of task configuration `cfg` with `noise`.
pub fn noisy_config<T: Task>(cfg: &TaskConfig<T>, noise: MotorNoise) -> TaskConfig<Noisy<T>> {
    cfg.with_task(Noisy {
        task: cfg.problem.task,
        noise,
    })
}

/// Shoot every keyed vector of `shots` of task `T` under `cfg` with motor
/// noise `noise` and append the results to `out`, in order, on the fastest
/// lane layout: each result is [`Noisy::shoot`]'s for the same shot. With
/// the noise off, `T`'s own batch ([`crate::batch::shoot_batch_of`]; the
/// keys are not read).
pub fn shoot_batch_noisy<T: Motor>(
    cfg: &TaskConfig<T>,
    noise: &MotorNoise,
    shots: &[Keyed<T::Vector>],
    out: &mut Vec<Result<T::Shot, ShotError>>,
) {
    shoot_batch_noisy_width(cfg, noise, shots, out, Width::best())
}

/// [`shoot_batch_noisy`] on a chosen lane layout (the scalar one if this
/// CPU cannot run `width`).
pub fn shoot_batch_noisy_width<T: Motor>(
    cfg: &TaskConfig<T>,
    noise: &MotorNoise,
    shots: &[Keyed<T::Vector>],
    out: &mut Vec<Result<T::Shot, ShotError>>,
    width: Width,
) {
    if noise.is_off() {
        let qs: Vec<T::Vector> = shots.iter().map(|s| s.q).collect();
        shoot_batch_of_width(cfg, &qs, out, width);
    } else {
        shoot_batch_of_width(&noisy_config(cfg, *noise), shots, out, width);
    }
}

impl<T: Task> Task for Noisy<T> {
    type Target = T::Target;
    const SPEC: &'static TaskSpec = T::SPEC;
    fn default_target() -> Self::Target {
        T::default_target()
    }
    fn target_values(target: &Self::Target) -> Vec<f64> {
        T::target_values(target)
    }
    fn target_from(values: &[f64]) -> Option<Self::Target> {
        T::target_from(values)
    }
    fn default_q() -> Vec<f64> {
        T::default_q()
    }
}

impl<T: Motor> Noisy<T> {
    /// One noisy shot in plain floating point (the batched integrator on
    /// one lane, so [`shoot_batch_noisy`] gives the same bits).
    pub fn shoot(q: &Keyed<T::Vector>, cfg: &TaskConfig<Self>) -> Result<T::Shot, ShotError> {
        if Self::runs_batched(cfg) {
            shoot_one(q, cfg)
        } else {
            Self::one_by_one(q, cfg)
        }
    }
}

/// Each lane's right-hand side of a noisy task: the task's own, whether
/// the noise is on (the same in every lane), the noise's constants, and
/// each lane's knot values on its current piece.
#[derive(Clone, Copy, Debug)]
pub struct NoisyField<F, V> {
    /// The task's own field.
    pub inner: F,
    /// Is the noise on?
    pub on: bool,
    /// The noise.
    pub noise: MotorNoise,
    /// Each lane's knot values.
    pub knots: KnotLanes<V>,
}

/// A knot interval's index and its values at both ends.
type CachedKnots = (u64, [f64; 4], [f64; 4]);

/// The applied moments of a law with the noise of one shot (f64; for the
/// profile's integration). The knot values of the last interval used are
/// kept.
pub(crate) struct NoisyLaw<'a, L> {
    law: L,
    series: &'a NoiseSeries,
    cache: Cell<Option<CachedKnots>>,
}

impl<'a, L> NoisyLaw<'a, L> {
    pub(crate) fn new(law: L, series: &'a NoiseSeries) -> Self {
        NoisyLaw {
            law,
            series,
            cache: Cell::new(None),
        }
    }
}

impl<L: TorqueLaw<f64>> TorqueLaw<f64> for NoisyLaw<'_, L> {
    fn moments(&self, t: f64, y: &State<f64>) -> (f64, f64) {
        let (mo, ma) = self.law.moments(t, y);
        let n = &self.series.noise;
        let k = n.knot_index(t);
        let (a, b) = match self.cache.get() {
            Some((kc, a, b)) if kc == k => (a, b),
            _ => {
                let (a, b) = (self.series.knot(k), self.series.knot(k + 1));
                self.cache.set(Some((k, a, b)));
                (a, b)
            }
        };
        let e = interpolate(t, n.knot_time(k), n.knot, &a, &b);
        (n.apply(mo, e[0], e[2]), n.apply(ma, e[1], e[3]))
    }
}

fn series_of<Q>(q: &Keyed<Q>, noise: &MotorNoise) -> NoiseSeries {
    NoiseSeries {
        noise: *noise,
        key: q.key,
    }
}

impl<T: Motor> Batched for Noisy<T> {
    type Vector = Keyed<T::Vector>;
    type Shot = T::Shot;
    type Geometry<V: Lane> = T::Geometry<V>;
    type Field<V: Lane> = NoisyField<T::Field<V>, V>;

    #[inline(always)]
    fn values(q: &Self::Vector) -> &[f64] {
        T::values(&q.q)
    }
    fn runs_batched(cfg: &TaskConfig<Self>) -> bool {
        let noise = &cfg.problem.task.noise;
        if noise.is_off() {
            T::runs_batched(&inner_config(cfg))
        } else {
            true
        }
    }
    fn one_by_one(q: &Self::Vector, cfg: &TaskConfig<Self>) -> Result<Self::Shot, ShotError> {
        // Only with the noise off (runs_batched).
        cfg.problem.task.noise.validate()?;
        T::one_by_one(&q.q, &inner_config(cfg))
    }
    fn field(q: &Self::Vector, cfg: &TaskConfig<Self>) -> Self::Field<f64> {
        let noise = cfg.problem.task.noise;
        NoisyField {
            inner: T::field(&q.q, &inner_config(cfg)),
            on: !noise.is_off(),
            noise,
            knots: KnotLanes::zero(),
        }
    }
    #[inline(always)]
    fn set_field<V: Lane>(f: &mut Self::Field<V>, i: usize, v: &Self::Field<f64>) {
        T::set_field(&mut f.inner, i, &v.inner);
        f.on = v.on;
        f.noise = v.noise;
        f.knots.set(i, &v.knots);
    }
    #[inline(always)]
    fn get_field<V: Lane>(f: &Self::Field<V>, i: usize) -> Self::Field<f64> {
        NoisyField {
            inner: T::get_field(&f.inner, i),
            on: f.on,
            noise: f.noise,
            knots: f.knots.get(i),
        }
    }
    #[inline(always)]
    fn idle_field<V: Lane>(cfg: &TaskConfig<Self>) -> Self::Field<V> {
        let noise = cfg.problem.task.noise;
        NoisyField {
            inner: T::idle_field(&inner_config(cfg)),
            on: !noise.is_off(),
            noise,
            knots: KnotLanes::zero(),
        }
    }
    #[inline(always)]
    fn rhs<V: Lane>(arm: &Arm, f: &Self::Field<V>, t: V, y: &[V; 4]) -> [V; 4] {
        if !f.on {
            return T::rhs(arm, &f.inner, t, y);
        }
        let (mo, ma) = T::moments(&f.inner, t, y);
        let k = &f.knots;
        let e = interpolate(t, k.t_k, f.noise.knot, &k.a, &k.b);
        let n = &f.noise;
        T::accel(
            arm,
            &f.inner,
            y,
            n.apply(mo, e[0], e[2]),
            n.apply(ma, e[1], e[3]),
        )
    }
    fn next_breakpoint(q: &Self::Vector, cfg: &TaskConfig<Self>, t: f64) -> f64 {
        let b = T::next_breakpoint(&q.q, &inner_config(cfg), t);
        let noise = &cfg.problem.task.noise;
        if noise.is_off() {
            b
        } else {
            b.min(noise.next_knot(t))
        }
    }
    #[inline(always)]
    fn piece(q: &Self::Vector, cfg: &TaskConfig<Self>, f: &mut Self::Field<f64>, t0: f64) {
        T::piece(&q.q, &inner_config(cfg), &mut f.inner, t0);
        if f.on {
            f.knots = KnotLanes::piece(&series_of(q, &f.noise), t0);
        }
    }
    fn start(q: &Self::Vector, cfg: &TaskConfig<Self>) -> Result<Self::Geometry<f64>, ShotError> {
        let noise = &cfg.problem.task.noise;
        noise.validate()?;
        let icfg = inner_config(cfg);
        let g = T::start(&q.q, &icfg)?;
        if !noise.is_off() && !T::runs_batched(&icfg) {
            return Err(ShotError::Unsupported {
                what: "motor noise runs the lagrange model with the exact strike only",
            });
        }
        Ok(g)
    }
    #[inline(always)]
    fn set_geometry<V: Lane>(g: &mut Self::Geometry<V>, i: usize, v: &Self::Geometry<f64>) {
        T::set_geometry(g, i, v)
    }
    #[inline(always)]
    fn geometry<V: Lane>(g: &Self::Geometry<V>, i: usize) -> Self::Geometry<f64> {
        T::geometry(g, i)
    }
    #[inline(always)]
    fn idle<V: Lane>() -> Self::Geometry<V> {
        T::idle()
    }
    #[inline(always)]
    fn nearness<V: Lane>(arm: &Arm, g: &Self::Geometry<V>, y: &[V; 4]) -> V {
        T::nearness(arm, g, y)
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
        T::may_contact(arm, g, y, y1, ke, ys15, h)
    }
    fn search(
        arm: &Arm,
        g: &Self::Geometry<f64>,
        budget: &mut SearchBudget,
        dense: &DenseStep<f64, 4>,
        xtol: f64,
    ) -> Exit {
        T::search(arm, g, budget, dense, xtol)
    }
    fn finish(
        cfg: &TaskConfig<Self>,
        q: &Self::Vector,
        t: f64,
        y: State<f64>,
        stats: Stats,
    ) -> Result<Self::Shot, ShotError> {
        let noise = &cfg.problem.task.noise;
        let icfg = inner_config(cfg);
        if noise.is_off() {
            T::finish(&icfg, &q.q, t, y, stats)
        } else {
            T::finish_noisy(&icfg, &q.q, &series_of(q, noise), t, y, stats)
        }
    }
    fn miss(cfg: &TaskConfig<Self>, q: &Self::Vector, nearest: f64) -> ShotError {
        T::miss(&inner_config(cfg), &q.q, nearest)
    }
}

macro_rules! impedance_motor {
    ($ty:ty, $goal:ty) => {
        impl Motor for $ty {
            #[inline(always)]
            fn moments<V: Lane>(f: &LoadField<V>, t: V, y: &[V; 4]) -> (V, V) {
                f.moments(t, y)
            }
            #[inline(always)]
            fn accel<V: Lane>(arm: &Arm, f: &LoadField<V>, y: &[V; 4], mo: V, ma: V) -> [V; 4] {
                f.accel(arm, y, mo, ma)
            }
            fn finish_noisy(
                cfg: &TaskConfig<Self>,
                q: &Self::Vector,
                series: &NoiseSeries,
                t: f64,
                y: State<f64>,
                stats: Stats,
            ) -> Result<Self::Shot, ShotError> {
                let values = <Self as Batched>::values(q);
                let law = NoisyLaw::new(impedance(values), series);
                let knots = |s: f64| series.noise.next_knot(s);
                forced_finish::<$goal, _>(cfg, values, &law, Some(&knots), t, y, stats)
            }
        }
    };
}

impedance_motor!(LineLoaded, Line);
impedance_motor!(PlaneLoaded, Plane);

macro_rules! plan_motor {
    ($ty:ty, $goal:ty, $scheme:ty) => {
        impl Motor for $ty {
            #[inline(always)]
            fn moments<V: Lane>(f: &DriveField<V, $scheme>, t: V, y: &[V; 4]) -> (V, V) {
                f.moments(t, y)
            }
            #[inline(always)]
            fn accel<V: Lane>(
                arm: &Arm,
                f: &DriveField<V, $scheme>,
                y: &[V; 4],
                mo: V,
                ma: V,
            ) -> [V; 4] {
                f.accel(arm, y, mo, ma)
            }
            fn finish_noisy(
                cfg: &TaskConfig<Self>,
                q: &Self::Vector,
                series: &NoiseSeries,
                t: f64,
                y: State<f64>,
                stats: Stats,
            ) -> Result<DrivenShot<<$goal as Batched>::Shot>, ShotError> {
                let law = NoisyLaw::new(law_of::<$goal, $scheme, f64>(q, cfg), series);
                let knots = |s: f64| series.noise.next_knot(s);
                finish_with(q, cfg, &law, Some(&knots), t, y, stats)
            }
        }
    };
}

plan_motor!(LinePredictive, Line, Predictive);
plan_motor!(LineHybrid, Line, Hybrid);
plan_motor!(PlanePredictive, Plane, Predictive);
plan_motor!(PlaneHybrid, Plane, Hybrid);
