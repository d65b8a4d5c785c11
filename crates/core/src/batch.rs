//! Many shots at once: the lagrange shot with an exact contact (the line
//! task's strike, the plane task's contact), integrated in SIMD lanes, for
//! every task ([`Batched`]).
//!
//! Each lane carries one shot with its own time, step size, step sequence
//! and counters, and performs exactly the operations of the one-lane
//! (scalar) integration of that shot: every arithmetic operation is the
//! lane-wise IEEE operation ([`crate::lanes`]), the sine and cosine are
//! [`crate::sincos`], and every decision (accept or reject, the next step
//! size, the end of the shot) is taken per lane. A lane whose shot ends
//! takes the next shot of the batch. So a shot's result does not depend on
//! its lane, on the other shots of the batch or on the vector width, and
//! [`shoot_batch`] gives the same bits as [`crate::goal::shoot`] (which runs
//! this integrator on one lane).
//!
//! The line task's strike is the first exit of th1 - th2 from its gap on
//! each step's dense output, as in [`crate::goal::shoot_generic`]; the
//! plane task's contact the first touch of the discs ([`crate::contact`]).
//! The angles' dense output needs only 2 of the 3 extra stage evaluations
//! (`extra_stages`), and its Bernstein bound tells whether the step can
//! hold the contact (`may_strike`; for the plane task, whether the mallet
//! can move far enough to reach the puck); only such a step builds the full
//! dense output (3 more evaluations) and locates the crossing. The search
//! and the check of the located result ([`crate::bound`]) are the one-lane
//! path's own functions, run on the lane's numbers, so a lane whose search
//! gives up or whose result is impossible fails exactly as the one-lane shot
//! does, whatever its neighbours.

use crate::arm::{Arm, State};
use crate::contact::{clear_of_contact, ContactGap, LANE_CLEARANCE};
use crate::error::ShotError;
use crate::goal::{
    impact, impedance, solver_error, strike_gap, validate, Shot, ShotConfig, TaskConfig,
};
use crate::lanes::{Lane, Portable};
use crate::model::{Dynamics, Lagrange, ModelKind};
use crate::ode::tableau::{A, C, D, E3, E5};
use crate::ode::{
    initial_step, piece_top, step_factor, DenseStep, SolveError, Stats, MAX_FACTOR, MIN_FACTOR,
};
use crate::strike::{
    d_polynomial, Exit, SearchBudget, StrikeGap, StrikeRule, BERNSTEIN as BERNSTEIN_ROWS,
    DIVERGENCE_LIMIT,
};
use crate::task::plane::{self, PlaneShot, N as PLANE_N};
use crate::task::{Line, Plane, Task, TaskVector};
use crate::torque::Impedance;

/// A lane layout of the batched integrator.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Width {
    /// One lane, portable `f64` code (what [`crate::goal::shoot`] runs).
    Scalar,
    /// 2 lanes in a plain `[f64; 2]` ([`Portable`]): portable code that the
    /// compiler lowers to one SSE2 register on x86-64 and one NEON register
    /// on aarch64. Runs on every CPU.
    Portable2,
    /// 4 lanes in one AVX2 register (x86-64).
    Avx2x4,
    /// 8 lanes in one AVX-512 register (x86-64).
    Avx512x8,
}

impl Width {
    /// Every layout, narrowest first.
    pub const ALL: [Width; 4] = [
        Width::Scalar,
        Width::Portable2,
        Width::Avx2x4,
        Width::Avx512x8,
    ];

    /// Number of lanes.
    pub fn lanes(self) -> usize {
        match self {
            Width::Scalar => 1,
            Width::Portable2 => 2,
            Width::Avx2x4 => 4,
            Width::Avx512x8 => 8,
        }
    }

    /// Short name (`scalar`, `portable2`, `avx2x4`, `avx512x8`).
    pub fn name(self) -> &'static str {
        match self {
            Width::Scalar => "scalar",
            Width::Portable2 => "portable2",
            Width::Avx2x4 => "avx2x4",
            Width::Avx512x8 => "avx512x8",
        }
    }

    /// Can this layout run on this CPU (checked at run time)?
    pub fn is_available(self) -> bool {
        match self {
            Width::Scalar | Width::Portable2 => true,
            #[cfg(target_arch = "x86_64")]
            Width::Avx2x4 => std::arch::is_x86_feature_detected!("avx2"),
            #[cfg(target_arch = "x86_64")]
            Width::Avx512x8 => std::arch::is_x86_feature_detected!("avx512f"),
            #[cfg(not(target_arch = "x86_64"))]
            _ => false,
        }
    }

    /// The layouts this CPU can run, narrowest first.
    pub fn available() -> Vec<Width> {
        Width::ALL
            .into_iter()
            .filter(|w| w.is_available())
            .collect()
    }

    /// The layout [`shoot_batch`] uses: on x86-64 the fastest this CPU can
    /// run (AVX-512 x 8, else AVX2 x 4, else portable x 2 on SSE2: one
    /// register per lane group measured fastest, `examples/bench.rs`); on
    /// every other architecture portable x 2 (one NEON register on aarch64;
    /// not measured, see docs/performance.md).
    pub fn best() -> Width {
        #[cfg(target_arch = "x86_64")]
        let order = [Width::Avx512x8, Width::Avx2x4, Width::Portable2];
        #[cfg(not(target_arch = "x86_64"))]
        let order = [Width::Portable2];
        order
            .into_iter()
            .find(|w| w.is_available())
            .unwrap_or(Width::Scalar)
    }
}

/// A sink of results: `emit(index, result)`.
type Emit<'a, R> = dyn FnMut(usize, Result<R, ShotError>) + 'a;

/// Evaluate f(q) for every line task vector of `qs` and append the results
/// to `out`, in the order of `qs`, on the fastest lane layout of this CPU.
///
/// Each result is bit for bit what [`crate::goal::shoot`] returns for the
/// same q and `cfg`. Configurations other than the lagrange model with the
/// exact strike are shot one by one. The shot path does not allocate
/// (`out` grows once, by `qs.len()`). [`shoot_batch_of`] does the same for
/// any task.
pub fn shoot_batch(cfg: &ShotConfig, qs: &[TaskVector], out: &mut Vec<Result<Shot, ShotError>>) {
    shoot_batch_of(cfg, qs, out);
}

/// [`shoot_batch`] on a chosen lane layout (the scalar one if this CPU
/// cannot run `width`). For tests and benchmarks: the results are the same
/// for every layout.
pub fn shoot_batch_width(
    cfg: &ShotConfig,
    qs: &[TaskVector],
    out: &mut Vec<Result<Shot, ShotError>>,
    width: Width,
) {
    shoot_batch_of_width(cfg, qs, out, width);
}

/// Evaluate the goal function of task `T` for every task vector of `qs` and
/// append the results to `out`, in order, on the fastest lane layout of
/// this CPU: bit for bit the one-shot path's results
/// ([`crate::goal::shoot`], [`crate::task::plane::shoot`]).
pub fn shoot_batch_of<T: Batched>(
    cfg: &TaskConfig<T>,
    qs: &[T::Vector],
    out: &mut Vec<Result<T::Shot, ShotError>>,
) {
    shoot_batch_of_width(cfg, qs, out, Width::best());
}

/// [`shoot_batch_of`] on a chosen lane layout (the scalar one if this CPU
/// cannot run `width`).
pub fn shoot_batch_of_width<T: Batched>(
    cfg: &TaskConfig<T>,
    qs: &[T::Vector],
    out: &mut Vec<Result<T::Shot, ShotError>>,
    width: Width,
) {
    let base = out.len();
    if !T::runs_batched(cfg) {
        out.extend(qs.iter().map(|q| T::one_by_one(q, cfg)));
        return;
    }
    // Every slot is overwritten by its shot's result below.
    out.resize(base + qs.len(), Err(ShotError::Diverged { t: f64::NAN }));
    let slots = &mut out[base..];
    let mut emit = |i: usize, r: Result<T::Shot, ShotError>| slots[i] = r;
    let width = if width.is_available() {
        width
    } else {
        Width::Scalar
    };
    match width {
        Width::Scalar => run::<T, f64>(cfg, qs, &mut emit),
        Width::Portable2 => run::<T, Portable<2>>(cfg, qs, &mut emit),
        #[cfg(target_arch = "x86_64")]
        // SAFETY: the CPU has AVX2 (checked by `is_available` above).
        Width::Avx2x4 => unsafe { x86::avx2x4(cfg, qs, &mut emit) },
        #[cfg(target_arch = "x86_64")]
        // SAFETY: the CPU has AVX-512F (checked by `is_available` above).
        Width::Avx512x8 => unsafe { x86::avx512x8(cfg, qs, &mut emit) },
        #[cfg(not(target_arch = "x86_64"))]
        _ => unreachable!("only the scalar and portable layouts are available"),
    }
}

/// One shot on the one-lane integrator (no allocation).
pub(crate) fn shoot_one<T: Batched>(
    q: &T::Vector,
    cfg: &TaskConfig<T>,
) -> Result<T::Shot, ShotError> {
    let mut result = None;
    run::<T, f64>(cfg, std::slice::from_ref(q), &mut |_, r| result = Some(r));
    result.expect("run emits one result per shot")
}

/// Does the line configuration `cfg` run on the batched integrator?
pub(crate) fn batched(cfg: &ShotConfig) -> bool {
    Line::runs_batched(cfg)
}

#[cfg(target_arch = "x86_64")]
mod x86 {
    use super::{run, Batched, Emit};
    use crate::goal::TaskConfig;
    use crate::lanes::x86::{F64x4, F64x8};

    /// # Safety
    /// The CPU must have AVX2.
    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn avx2x4<T: Batched>(
        cfg: &TaskConfig<T>,
        qs: &[T::Vector],
        emit: &mut Emit<'_, T::Shot>,
    ) {
        run::<T, F64x4>(cfg, qs, emit)
    }

    /// # Safety
    /// The CPU must have AVX-512F.
    #[target_feature(enable = "avx512f")]
    pub(super) unsafe fn avx512x8<T: Batched>(
        cfg: &TaskConfig<T>,
        qs: &[T::Vector],
        emit: &mut Emit<'_, T::Shot>,
    ) {
        run::<T, F64x8>(cfg, qs, emit)
    }
}

/// What the batched integrator needs of a task: the task vector it takes,
/// the result it gives, and the task's contact test (the line task's
/// strike, the plane task's contact), per lane and exactly.
///
/// Invariant (what makes a lane's bits its shot's): `may_contact` is false
/// only where the exact `search` of the same step would find no contact
/// within its first piece, so a step the lanes skip is one the one-lane
/// and the generic path decide at no cost to the shot's search budget;
/// `start`, `search`, `finish` and `miss` are the one-shot path's own
/// functions on the lane's numbers.
pub trait Batched: Task {
    /// The task vector as a batch takes it.
    type Vector: Copy + Send + Sync;
    /// The record of one shot.
    type Shot: Clone + std::fmt::Debug + PartialEq + Send;
    /// The constants of one shot's contact test, lane by lane.
    type Geometry<V: Lane>: Copy;
    /// Each lane's right-hand side: its joint-moment law and the arm's
    /// equations of motion ([`Batched::rhs`]), lane by lane.
    type Field<V: Lane>: Copy;
    /// The vector's numbers in task order.
    fn values(q: &Self::Vector) -> &[f64];
    /// Does `cfg` run on the batched integrator? Other configurations are
    /// shot one by one by [`Batched::one_by_one`].
    fn runs_batched(cfg: &TaskConfig<Self>) -> bool;
    /// One shot of a configuration that does not run batched.
    fn one_by_one(q: &Self::Vector, cfg: &TaskConfig<Self>) -> Result<Self::Shot, ShotError>;
    /// The right-hand side of the shot of `q` (after [`Batched::start`]).
    fn field(q: &Self::Vector, cfg: &TaskConfig<Self>) -> Self::Field<f64>;
    /// Set lane `i` of `f` to `v`.
    fn set_field<V: Lane>(f: &mut Self::Field<V>, i: usize, v: &Self::Field<f64>);
    /// Lane `i` of `f`.
    fn get_field<V: Lane>(f: &Self::Field<V>, i: usize) -> Self::Field<f64>;
    /// A right-hand side for idle lanes (finite on a finite state), with
    /// the constants every lane of `cfg` shares.
    fn idle_field<V: Lane>(cfg: &TaskConfig<Self>) -> Self::Field<V>;
    /// y' = f(t, y) in every lane, each lane at its own time `t` (s).
    fn rhs<V: Lane>(arm: &Arm, f: &Self::Field<V>, t: V, y: &[V; 4]) -> [V; 4];
    /// The first breakpoint of the shot of `q` after time `t` (s): a time
    /// at which the right-hand side is not smooth (a plan's end, a knot),
    /// which no step may cross. The integration stops there and restarts as
    /// a new solve would (f evaluated afresh, a new initial step);
    /// infinite for none (the default).
    fn next_breakpoint(q: &Self::Vector, cfg: &TaskConfig<Self>, t: f64) -> f64 {
        let _ = (q, cfg, t);
        f64::INFINITY
    }
    /// Prepare lane field `f` of the shot of `q` for the piece of smooth
    /// right-hand side that starts at `t0` (s): the values that are
    /// constant on each piece between breakpoints (a pulse's force, a
    /// noise series' knot values). Called at the shot's start (t0 = 0) and
    /// at every restart at a breakpoint; nothing by default.
    #[inline(always)]
    fn piece(q: &Self::Vector, cfg: &TaskConfig<Self>, f: &mut Self::Field<f64>, t0: f64) {
        let _ = (q, cfg, f, t0);
    }
    /// Validate q and give its contact geometry (Err: the shot ends here).
    fn start(q: &Self::Vector, cfg: &TaskConfig<Self>) -> Result<Self::Geometry<f64>, ShotError>;
    /// Set lane `i` of `g` to `v`.
    fn set_geometry<V: Lane>(g: &mut Self::Geometry<V>, i: usize, v: &Self::Geometry<f64>);
    /// Lane `i` of `g`.
    fn geometry<V: Lane>(g: &Self::Geometry<V>, i: usize) -> Self::Geometry<f64>;
    /// A geometry for idle lanes.
    fn idle<V: Lane>() -> Self::Geometry<V>;
    /// How near the mallet is to the contact in state `y` (smaller is
    /// nearer; its minimum over the step ends goes into a miss's message).
    fn nearness<V: Lane>(arm: &Arm, g: &Self::Geometry<V>, y: &[V; 4]) -> V;
    /// Can the step from `y` to `y1` of size `h` hold the contact? `ke`
    /// are its 13 stage derivatives and the dense output's stages 13 and
    /// 14, `ys15` the state of stage 15 (`extra_stages`, which costs the
    /// 2 right-hand-side evaluations).
    fn may_contact<V: Lane>(
        arm: &Arm,
        g: &Self::Geometry<V>,
        y: &[V; 4],
        y1: &[V; 4],
        ke: &[[V; 4]; 15],
        ys15: &[V; 4],
        h: V,
    ) -> V::Mask;
    /// The exact search of one step's dense output.
    fn search(
        arm: &Arm,
        g: &Self::Geometry<f64>,
        budget: &mut SearchBudget,
        dense: &DenseStep<f64, 4>,
        xtol: f64,
    ) -> Exit;
    /// The shot after a contact at `t` (s) in state `y`.
    fn finish(
        cfg: &TaskConfig<Self>,
        q: &Self::Vector,
        t: f64,
        y: State<f64>,
        stats: Stats,
    ) -> Result<Self::Shot, ShotError>;
    /// The shot's error when the horizon passes without a contact, given the
    /// smallest [`Batched::nearness`] at step ends.
    fn miss(cfg: &TaskConfig<Self>, q: &Self::Vector, nearest: f64) -> ShotError;
}

/// The line task's strike gap of th1 - th2, lane by lane.
#[derive(Clone, Copy, Debug)]
pub struct LineGap<V> {
    lo: V,
    hi: V,
}

impl Batched for Line {
    type Vector = TaskVector;
    type Shot = Shot;
    type Geometry<V: Lane> = LineGap<V>;
    type Field<V: Lane> = Impedance<V>;

    #[inline(always)]
    fn field(q: &TaskVector, _cfg: &ShotConfig) -> Impedance<f64> {
        impedance(&q.0)
    }
    #[inline(always)]
    fn set_field<V: Lane>(f: &mut Impedance<V>, i: usize, v: &Impedance<f64>) {
        set_law(f, i, v)
    }
    #[inline(always)]
    fn get_field<V: Lane>(f: &Impedance<V>, i: usize) -> Impedance<f64> {
        get_law(f, i)
    }
    #[inline(always)]
    fn idle_field<V: Lane>(_cfg: &TaskConfig<Self>) -> Impedance<V> {
        impedance(&[V::splat(0.0); 6])
    }
    #[inline(always)]
    fn rhs<V: Lane>(arm: &Arm, f: &Impedance<V>, t: V, y: &[V; 4]) -> [V; 4] {
        Lagrange.rhs(arm, f, t, y)
    }

    #[inline(always)]
    fn values(q: &TaskVector) -> &[f64] {
        &q.0
    }
    fn runs_batched(cfg: &ShotConfig) -> bool {
        cfg.problem.model == ModelKind::Lagrange && cfg.strike_rule() == StrikeRule::Exact
    }
    fn one_by_one(q: &TaskVector, cfg: &ShotConfig) -> Result<Shot, ShotError> {
        crate::goal::shoot(q, cfg)
    }
    #[inline(always)]
    fn start(q: &TaskVector, cfg: &ShotConfig) -> Result<LineGap<f64>, ShotError> {
        validate(q, cfg)?;
        let gap = strike_gap(cfg, q.y_p0())?;
        Ok(LineGap {
            lo: gap.lo,
            hi: gap.hi,
        })
    }
    #[inline(always)]
    fn set_geometry<V: Lane>(g: &mut LineGap<V>, i: usize, v: &LineGap<f64>) {
        g.lo.set(i, v.lo);
        g.hi.set(i, v.hi);
    }
    #[inline(always)]
    fn geometry<V: Lane>(g: &LineGap<V>, i: usize) -> LineGap<f64> {
        LineGap {
            lo: g.lo.get(i),
            hi: g.hi.get(i),
        }
    }
    #[inline(always)]
    fn idle<V: Lane>() -> LineGap<V> {
        LineGap {
            lo: V::splat(-1.0),
            hi: V::splat(1.0),
        }
    }
    #[inline(always)]
    fn nearness<V: Lane>(_arm: &Arm, _g: &LineGap<V>, y: &[V; 4]) -> V {
        wrap_abs(y[0] - y[2])
    }
    #[inline(always)]
    fn may_contact<V: Lane>(
        _arm: &Arm,
        g: &LineGap<V>,
        y: &[V; 4],
        y1: &[V; 4],
        ke: &[[V; 4]; 15],
        ys15: &[V; 4],
        h: V,
    ) -> V::Mask {
        may_strike(y, y1, ke, ys15, h, g.lo, g.hi)
    }
    fn search(
        _arm: &Arm,
        g: &LineGap<f64>,
        budget: &mut SearchBudget,
        dense: &DenseStep<f64, 4>,
        xtol: f64,
    ) -> Exit {
        let gap = StrikeGap { lo: g.lo, hi: g.hi };
        budget.search(&gap, &d_polynomial(dense), xtol)
    }
    fn finish(
        cfg: &ShotConfig,
        q: &TaskVector,
        t: f64,
        y: State<f64>,
        stats: Stats,
    ) -> Result<Shot, ShotError> {
        let s = impact(&cfg.problem, q, q.y_p0(), t, y, stats);
        s.map(|s| s.shot(cfg.problem.target))
    }
    fn miss(cfg: &ShotConfig, q: &TaskVector, nearest: f64) -> ShotError {
        let two_l2 = 2.0 * cfg.problem.arm.length * cfg.problem.arm.length;
        let max_reach = (two_l2 * (1.0 + nearest.cos())).max(0.0).sqrt();
        ShotError::NoStrike {
            r_p: q.y_p0(),
            horizon: cfg.problem.horizon,
            max_reach,
        }
    }
}

/// The plane task's contact geometry, lane by lane.
#[derive(Clone, Copy, Debug)]
pub struct PlaneGap<V> {
    px: V,
    py: V,
    reach: V,
}

impl Batched for Plane {
    type Vector = [f64; PLANE_N];
    type Shot = PlaneShot;
    type Geometry<V: Lane> = PlaneGap<V>;
    type Field<V: Lane> = Impedance<V>;

    #[inline(always)]
    fn field(q: &[f64; PLANE_N], _cfg: &TaskConfig<Plane>) -> Impedance<f64> {
        impedance(q)
    }
    #[inline(always)]
    fn set_field<V: Lane>(f: &mut Impedance<V>, i: usize, v: &Impedance<f64>) {
        set_law(f, i, v)
    }
    #[inline(always)]
    fn get_field<V: Lane>(f: &Impedance<V>, i: usize) -> Impedance<f64> {
        get_law(f, i)
    }
    #[inline(always)]
    fn idle_field<V: Lane>(_cfg: &TaskConfig<Self>) -> Impedance<V> {
        impedance(&[V::splat(0.0); 6])
    }
    #[inline(always)]
    fn rhs<V: Lane>(arm: &Arm, f: &Impedance<V>, t: V, y: &[V; 4]) -> [V; 4] {
        Lagrange.rhs(arm, f, t, y)
    }

    #[inline(always)]
    fn values(q: &[f64; PLANE_N]) -> &[f64] {
        q
    }
    fn runs_batched(_cfg: &TaskConfig<Plane>) -> bool {
        true
    }
    fn one_by_one(q: &[f64; PLANE_N], cfg: &TaskConfig<Plane>) -> Result<PlaneShot, ShotError> {
        shoot_one(q, cfg)
    }
    fn start(q: &[f64; PLANE_N], cfg: &TaskConfig<Plane>) -> Result<PlaneGap<f64>, ShotError> {
        plane::validate(q, cfg)?;
        let g = plane::contact_gap(q, cfg);
        Ok(PlaneGap {
            px: g.p[0],
            py: g.p[1],
            reach: g.reach,
        })
    }
    #[inline(always)]
    fn set_geometry<V: Lane>(g: &mut PlaneGap<V>, i: usize, v: &PlaneGap<f64>) {
        g.px.set(i, v.px);
        g.py.set(i, v.py);
        g.reach.set(i, v.reach);
    }
    #[inline(always)]
    fn geometry<V: Lane>(g: &PlaneGap<V>, i: usize) -> PlaneGap<f64> {
        PlaneGap {
            px: g.px.get(i),
            py: g.py.get(i),
            reach: g.reach.get(i),
        }
    }
    #[inline(always)]
    fn idle<V: Lane>() -> PlaneGap<V> {
        PlaneGap {
            px: V::splat(10.0),
            py: V::splat(10.0),
            reach: V::splat(0.1),
        }
    }
    #[inline(always)]
    fn nearness<V: Lane>(arm: &Arm, g: &PlaneGap<V>, y: &[V; 4]) -> V {
        let (s1, c1) = y[0].sin_cos();
        let (s2, c2) = y[2].sin_cos();
        let dx = g.px - (s1 + s2) * arm.length;
        let dy = g.py - (c1 + c2) * arm.length;
        dx * dx + dy * dy
    }
    #[inline(always)]
    fn may_contact<V: Lane>(
        arm: &Arm,
        g: &PlaneGap<V>,
        y: &[V; 4],
        y1: &[V; 4],
        ke: &[[V; 4]; 15],
        ys15: &[V; 4],
        h: V,
    ) -> V::Mask {
        let hull = |c: usize| {
            let mut kd = [V::splat(0.0); 16];
            for j in 0..15 {
                kd[j] = ke[j][c];
            }
            kd[15] = ys15[c + 1];
            let (lo, hi, _) = polynomial_hull(y[c], y1[c] - y[c], &kd, h);
            (lo, hi)
        };
        let (lo1, hi1) = hull(0);
        let (lo2, hi2) = hull(2);
        V::not(clear_of_contact(
            arm.length,
            g.px,
            g.py,
            g.reach,
            [y[0], y[2]],
            [lo1, hi1, lo2, hi2],
            LANE_CLEARANCE,
        ))
    }
    fn search(
        arm: &Arm,
        g: &PlaneGap<f64>,
        budget: &mut SearchBudget,
        dense: &DenseStep<f64, 4>,
        xtol: f64,
    ) -> Exit {
        let gap = ContactGap {
            p: [g.px, g.py],
            reach: g.reach,
            length: arm.length,
        };
        gap.search_step(budget, dense, xtol)
    }
    fn finish(
        cfg: &TaskConfig<Plane>,
        q: &[f64; PLANE_N],
        t: f64,
        y: State<f64>,
        stats: Stats,
    ) -> Result<PlaneShot, ShotError> {
        plane::after_contact(cfg, q, t, y, stats).map(|s| s.shot(cfg))
    }
    fn miss(cfg: &TaskConfig<Plane>, q: &[f64; PLANE_N], nearest: f64) -> ShotError {
        plane::no_contact(q, cfg, nearest)
    }
}

/// Most lanes of any layout.
const MAX_W: usize = 8;

/// 2 pi.
const TAU: f64 = std::f64::consts::TAU;
/// 1.5 * 2^52: adding and subtracting it rounds to an integer.
const TOINT: f64 = 1.5 / f64::EPSILON;

/// Relative margin of [`may_strike`]'s exclusion, for the different rounding
/// of its coefficients and of the dense output's (a sum of n terms is
/// within n eps of the sum of their magnitudes; this is ~500 times that).
const SCREEN_MARGIN: f64 = 1e-12;

/// |d - 2 pi k| for the nearest k: how close d = th1 - th2 is to full
/// extension (rad).
#[inline(always)]
fn wrap_abs<V: Lane>(d: V) -> V {
    let k = (d * (1.0 / TAU) + TOINT) - TOINT;
    (d - k * TAU).abs()
}

/// y + h sum_j a_j k_j over row `s` of the Runge-Kutta matrix (the
/// operations of `ode::dop853`'s stage combination).
#[inline(always)]
fn combine<V: Lane>(y: &[V; 4], h: V, s: usize, k: &[[V; 4]]) -> [V; 4] {
    let zero = V::splat(0.0);
    let mut acc = [zero; 4];
    for &(j, a) in A[s] {
        for c in 0..4 {
            acc[c] = acc[c] + k[j][c] * a;
        }
    }
    let mut out = *y;
    for c in 0..4 {
        out[c] = out[c] + acc[c] * h;
    }
    out
}

/// The dense output's extra stages that the angles' polynomials need:
/// stages 13 and 14 are evaluated (their accelerations enter the
/// velocities of stages 14 and 15) and stage 15's state is combined without
/// evaluating it. The angle components of the 16 stage derivatives are then
/// the stages' angular velocities: the derivatives of stages 0..15 and
/// stage 15's state.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn extra_stages<T: Batched, V: Lane>(
    arm: &Arm,
    field: &T::Field<V>,
    top: V,
    t: V,
    y: &[V; 4],
    k: &[[V; 4]; 13],
    h: V,
) -> ([[V; 4]; 15], [V; 4]) {
    let zero = V::splat(0.0);
    let mut ke = [[zero; 4]; 15];
    ke[..13].copy_from_slice(k);
    let ys = combine(y, h, 13, &ke);
    ke[13] = T::rhs(arm, field, (t + h * C[13]).min(top), &ys);
    let ys = combine(y, h, 14, &ke);
    ke[14] = T::rhs(arm, field, (t + h * C[14]).min(top), &ys);
    let ys15 = combine(y, h, 15, &ke);
    (ke, ys15)
}

/// The range of an angle's (or an angle difference's) dense polynomial over
/// a step, bounded by its Bernstein coefficients, from its value `d0` at
/// the step's start, its change `f0` over the step and the 16 stage
/// derivatives `kd` of it: (min, max, the sum of the magnitudes of the
/// terms of its coefficients).
#[inline(always)]
fn polynomial_hull<V: Lane>(d0: V, f0: V, kd: &[V; 16], h: V) -> (V, V, V) {
    let zero = V::splat(0.0);
    // Dense coefficients F0..F6, and the sum of the magnitudes of their terms.
    let mut fd = [f0; 7];
    fd[1] = kd[0] * h - f0;
    fd[2] = f0 * 2.0 - (kd[12] + kd[0]) * h;
    let mut mag = d0.abs() + f0.abs() * 4.0 + (kd[0].abs() * 2.0 + kd[12].abs()) * h;
    for (r, drow) in D.iter().enumerate() {
        let mut acc = zero;
        let mut abs = zero;
        for j in [0, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15] {
            let term = kd[j] * drow[j];
            acc = acc + term;
            abs = abs + term.abs();
        }
        fd[3 + r] = acc * h;
        mag = mag + abs * h;
    }
    // Power coefficients of the nested form, then Bernstein coefficients.
    let mut p = [zero; 8];
    p[0] = fd[6];
    for (deg, r) in (0..6).rev().enumerate() {
        let mut q = [zero; 8];
        for i in 0..=deg {
            if r % 2 == 1 {
                q[i + 1] = p[i];
            } else {
                q[i] = q[i] + p[i];
                q[i + 1] = q[i + 1] - p[i];
            }
        }
        q[0] = q[0] + fd[r];
        p = q;
    }
    let mut a = [d0; 8];
    a[1..8].copy_from_slice(&p[..7]);
    let (mut bmin, mut bmax) = (d0, d0);
    for row in &BERNSTEIN_ROWS[1..] {
        let mut b = zero;
        for (aj, m) in a.iter().zip(row) {
            b = b + *aj * *m;
        }
        bmin = bmin.min(b);
        bmax = bmax.max(b);
    }
    (bmin, bmax, mag)
}

/// Can th1 - th2 leave the gap (lo, hi) during the step from y to y1 of
/// size h with stages k, on the dense output of that step?
///
/// The dense output of d = th1 - th2 is linear in the d-components of the
/// 16 stage derivatives, and the d-component of a stage derivative is the
/// relative angular velocity of its stage state, w1 - w2. So stages 13 and
/// 14 are evaluated and stage 15's velocities are combined without
/// evaluating it ([`extra_stages`]): d's dense output is then known exactly,
/// with 2 evaluations instead of 3. Its range on the step is bounded by its
/// Bernstein coefficients. False only if that range lies inside the gap
/// with a margin for rounding: then the step cannot hold the strike and its
/// full dense output is not built.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn may_strike<V: Lane>(
    y: &[V; 4],
    y1: &[V; 4],
    ke: &[[V; 4]; 15],
    ys15: &[V; 4],
    h: V,
    lo: V,
    hi: V,
) -> V::Mask {
    let zero = V::splat(0.0);
    // d-components of the 16 stage derivatives.
    let mut kd = [zero; 16];
    for j in 0..15 {
        kd[j] = ke[j][0] - ke[j][2];
    }
    kd[15] = ys15[1] - ys15[3];
    let f0 = (y1[0] - y[0]) - (y1[2] - y[2]);
    let d0 = y[0] - y[2];
    let (bmin, bmax, mag) = polynomial_hull(d0, f0, &kd, h);
    let slack = (mag + lo.abs().max(hi.abs())) * SCREEN_MARGIN;
    let inside = V::and((lo + slack).lt(bmin), bmax.lt(hi - slack));
    V::not(inside)
}

/// The per-lane state of the integrator.
struct Lanes<T: Batched, V: Lane> {
    /// Time, s.
    t: V,
    /// Next step size, s.
    h: V,
    /// State.
    y: [V; 4],
    /// f(t, y).
    fy: [V; 4],
    /// Each lane's right-hand side.
    field: T::Field<V>,
    /// Each lane's end of its current piece of smooth right-hand side: its
    /// next breakpoint, or the horizon.
    seg_end: V,
    /// The largest stage time of the current piece
    /// ([`crate::ode::piece_top`]: just below a breakpoint, else infinite).
    seg_top: V,
    /// Each lane's contact geometry.
    geometry: T::Geometry<V>,
    /// Steps attempted, steps accepted, right-hand-side evaluations.
    steps: V,
    accepted: V,
    rhs: V,
    /// Was the lane's last attempt rejected?
    rejected_last: V::Mask,
    /// Smallest [`Batched::nearness`] at step ends.
    near: V,
    /// Which shot each lane carries (`None`: idle).
    shot: [Option<usize>; MAX_W],
    /// What is left of each lane's strike-search work.
    budget: [SearchBudget; MAX_W],
}

impl<T: Batched, V: Lane> Lanes<T, V> {
    /// Put shot `j` in lane `i`: validate it, evaluate f(0, y0) and pick the
    /// first step (as `ode::solve` does). Err if the shot ends right here.
    #[inline(always)]
    fn start(
        &mut self,
        i: usize,
        j: usize,
        q: &T::Vector,
        cfg: &TaskConfig<T>,
    ) -> Result<(), ShotError> {
        let geometry = T::start(q, cfg)?;
        let field = T::field(q, cfg);
        T::set_field(&mut self.field, i, &field);
        T::set_geometry(&mut self.geometry, i, &geometry);
        self.steps.set(i, 0.0);
        self.accepted.set(i, 0.0);
        self.rhs.set(i, 0.0);
        self.begin(i, q, cfg, 0.0, &cfg.problem.initial)?;
        let y0 = cfg.problem.initial;
        self.near
            .set(i, T::nearness::<f64>(&cfg.problem.arm, &geometry, &y0));
        self.shot[i] = Some(j);
        self.budget[i] = SearchBudget::default();
        Ok(())
    }

    /// Begin a piece of smooth right-hand side in lane i at time `t0` (s)
    /// in state `y0`: evaluate f(t0, y0) and pick the first step to the
    /// piece's end (as `ode::solve` does). Err if the shot ends right here.
    #[inline(always)]
    fn begin(
        &mut self,
        i: usize,
        q: &T::Vector,
        cfg: &TaskConfig<T>,
        t0: f64,
        y0: &State<f64>,
    ) -> Result<(), ShotError> {
        let mut field = T::get_field(&self.field, i);
        T::piece(q, cfg, &mut field, t0);
        T::set_field(&mut self.field, i, &field);
        let b = T::next_breakpoint(q, cfg, t0);
        let inner = b < cfg.problem.horizon;
        let seg_end = if inner { b } else { cfg.problem.horizon };
        let top = piece_top(seg_end, inner);
        let f = |t: f64, y: &State<f64>| T::rhs::<f64>(&cfg.problem.arm, &field, t.min(top), y);
        let f0 = f(t0, y0);
        if !y0.iter().chain(f0.iter()).all(|v| v.is_finite()) {
            return Err(ShotError::Diverged { t: t0 });
        }
        let mut stats = Stats {
            rhs_evals: 1,
            ..Stats::default()
        };
        let h = match cfg.solver.ode.h_init {
            Some(h) => h.min(seg_end - t0).min(cfg.solver.ode.h_max),
            None => initial_step(
                &mut { f },
                t0,
                y0,
                &f0,
                seg_end - t0,
                &cfg.solver.ode,
                &mut stats,
            ),
        };
        self.t.set(i, t0);
        self.h.set(i, h);
        self.seg_end.set(i, seg_end);
        self.seg_top.set(i, top);
        for c in 0..4 {
            self.y[c].set(i, y0[c]);
            self.fy[c].set(i, f0[c]);
        }
        self.rhs.set(i, self.rhs.get(i) + stats.rhs_evals as f64);
        let rl = self.rejected_last;
        self.rejected_last = V::mask_from(|l| l != i && V::test(rl, l));
        Ok(())
    }

    /// Lane i's counters.
    fn stats(&self, i: usize) -> Stats {
        let (steps, accepted) = (self.steps.get(i) as usize, self.accepted.get(i) as usize);
        Stats {
            rhs_evals: self.rhs.get(i) as usize,
            accepted,
            rejected: steps - accepted,
        }
    }

    /// Park lane i (no shot left): a harmless state that stays finite.
    fn park(&mut self, i: usize, cfg: &TaskConfig<T>) {
        self.shot[i] = None;
        self.t.set(i, 0.0);
        self.h.set(i, 1e-3);
        for c in 0..4 {
            self.y[c].set(i, 0.0);
            self.fy[c].set(i, 0.0);
        }
        self.seg_end.set(i, 1.0);
        self.seg_top.set(i, f64::INFINITY);
        T::set_field(&mut self.field, i, &T::idle_field::<f64>(cfg));
        T::set_geometry(&mut self.geometry, i, &T::idle::<f64>());
    }
}

fn set_law<V: Lane>(law: &mut Impedance<V>, i: usize, l: &Impedance<f64>) {
    law.kappa_o.set(i, l.kappa_o);
    law.c_o.set(i, l.c_o);
    law.kappa_a.set(i, l.kappa_a);
    law.c_a.set(i, l.c_a);
    law.theta_o0.set(i, l.theta_o0);
    law.theta_a0.set(i, l.theta_a0);
}

fn get_law<V: Lane>(law: &Impedance<V>, i: usize) -> Impedance<f64> {
    Impedance {
        kappa_o: law.kappa_o.get(i),
        c_o: law.c_o.get(i),
        kappa_a: law.kappa_a.get(i),
        c_a: law.c_a.get(i),
        theta_o0: law.theta_o0.get(i),
        theta_a0: law.theta_a0.get(i),
    }
}

/// Lane i of a state vector.
fn lane<V: Lane>(y: &[V; 4], i: usize) -> State<f64> {
    std::array::from_fn(|c| y[c].get(i))
}

/// Integrate every shot of `qs` and hand each result to `emit(index, ..)`.
#[inline(always)]
fn run<T: Batched, V: Lane>(cfg: &TaskConfig<T>, qs: &[T::Vector], emit: &mut Emit<'_, T::Shot>) {
    assert!(V::W <= MAX_W);
    let arm = cfg.problem.arm;
    let opts = &cfg.solver.ode;
    let horizon = cfg.problem.horizon;
    let zero = V::splat(0.0);
    let mut ln = Lanes::<T, V> {
        t: zero,
        h: V::splat(1e-3),
        y: [zero; 4],
        fy: [zero; 4],
        field: T::idle_field::<V>(cfg),
        seg_end: V::splat(horizon),
        seg_top: V::splat(f64::INFINITY),
        geometry: T::idle::<V>(),
        steps: zero,
        accepted: zero,
        rhs: zero,
        rejected_last: V::mask_from(|_| false),
        near: zero,
        shot: [None; MAX_W],
        budget: [SearchBudget::default(); MAX_W],
    };
    let mut next = 0usize;
    // Fill lane i with the next shot that does not end at its start.
    let refill =
        |ln: &mut Lanes<T, V>, i: usize, next: &mut usize, emit: &mut Emit<'_, T::Shot>| {
            while *next < qs.len() {
                let j = *next;
                *next += 1;
                match ln.start(i, j, &qs[j], cfg) {
                    Ok(()) => return,
                    Err(e) => emit(j, Err(e)),
                }
            }
            ln.park(i, cfg);
        };
    for i in 0..V::W {
        refill(&mut ln, i, &mut next, emit);
    }
    let max_steps = V::splat(opts.max_steps as f64);
    loop {
        let active = V::mask_from(|i| ln.shot[i].is_some());
        if !V::any(active) {
            break;
        }
        // Step budget and step-size floor, as at the top of ode::solve's loop.
        let h_floor = ln.t.abs().max(V::splat(f64::MIN_POSITIVE)) * (10.0 * f64::EPSILON);
        let over = V::and(active, max_steps.le(ln.steps));
        let under = V::and(active, ln.h.lt(h_floor));
        if V::any(V::or(over, under)) {
            for i in 0..V::W {
                let Some(j) = ln.shot[i] else { continue };
                let (t, h) = (ln.t.get(i), ln.h.get(i));
                let e = if V::test(over, i) {
                    SolveError::MaxSteps {
                        t,
                        steps: ln.steps.get(i) as usize,
                    }
                } else if V::test(under, i) {
                    SolveError::StepSizeUnderflow { t, h }
                } else {
                    continue;
                };
                emit(j, Err(ShotError::Solver(e)));
                refill(&mut ln, i, &mut next, emit);
            }
            continue;
        }

        // One attempt in every lane.
        let t_end = ln.seg_end;
        let last = t_end.le(ln.t + ln.h);
        let h_try = V::select(last, t_end - ln.t, ln.h);
        let top = ln.seg_top;
        let (y1, k, err) = attempt::<T, V>(
            &arm, &ln.field, top, ln.t, &ln.y, &ln.fy, h_try, opts.rtol, opts.atol,
        );
        ln.steps = ln.steps + 1.0;
        ln.rhs = ln.rhs + 12.0;
        let y1_finite = V::and(
            V::and(y1[0].finite(), y1[1].finite()),
            V::and(y1[2].finite(), y1[3].finite()),
        );
        let fin = V::and(err.finite(), y1_finite);
        let accept = V::and(fin, err.le(V::splat(1.0)));
        let fatal = V::and(active, V::and(V::not(y1_finite), h_try.le(h_floor * 1e3)));
        // Step sizes after a rejection and after an acceptance.
        let sf = step_factor(err);
        let h_rej = V::select(
            fin,
            h_try * sf.max(V::splat(MIN_FACTOR)),
            h_try * MIN_FACTOR,
        );
        let mut fac = V::select(
            err.eq(zero),
            V::splat(MAX_FACTOR),
            sf.min(V::splat(MAX_FACTOR)),
        );
        fac = V::select(ln.rejected_last, fac.min(V::splat(1.0)), fac);
        let h_acc = (h_try * fac).min(V::splat(opts.h_max));
        let t_new = V::select(last, t_end, ln.t + h_try);

        // Lanes that need a look of their own.
        // An accepted step evaluates 2 stages more for the angles' dense output.
        let maybe = if V::any(accept) {
            ln.rhs = ln.rhs + V::select(accept, V::splat(2.0), zero);
            let (ke, ys15) = extra_stages::<T, V>(&arm, &ln.field, top, ln.t, &ln.y, &k, h_try);
            T::may_contact(&arm, &ln.geometry, &ln.y, &y1, &ke, &ys15, h_try)
        } else {
            V::mask_from(|_| false)
        };
        let limit = V::splat(DIVERGENCE_LIMIT);
        let big = V::or(
            V::or(limit.le(y1[0].abs()), limit.le(y1[1].abs())),
            V::or(limit.le(y1[2].abs()), limit.le(y1[3].abs())),
        );
        let special_acc = V::and(accept, V::or(V::or(maybe, big), last));
        let special = V::and(active, V::or(special_acc, fatal));
        let (y_old, t_old) = (ln.y, ln.t);

        // Commit every lane's step.
        ln.rejected_last = V::not(accept);
        ln.h = V::select(accept, h_acc, h_rej);
        ln.t = V::select(accept, t_new, ln.t);
        for c in 0..4 {
            ln.y[c] = V::select(accept, y1[c], ln.y[c]);
            ln.fy[c] = V::select(accept, k[12][c], ln.fy[c]);
        }
        ln.accepted = V::select(accept, ln.accepted + 1.0, ln.accepted);
        ln.near = V::select(
            accept,
            ln.near.min(T::nearness(&arm, &ln.geometry, &y1)),
            ln.near,
        );

        if !V::any(special) {
            continue;
        }
        for i in 0..V::W {
            if !V::test(special, i) {
                continue;
            }
            let Some(j) = ln.shot[i] else { continue };
            let q = &qs[j];
            if V::test(fatal, i) {
                emit(j, Err(ShotError::Diverged { t: t_old.get(i) }));
                refill(&mut ln, i, &mut next, emit);
                continue;
            }
            if V::test(maybe, i) {
                let field = T::get_field(&ln.field, i);
                let top = ln.seg_top.get(i);
                let mut f = |t: f64, y: &State<f64>| T::rhs::<f64>(&arm, &field, t.min(top), y);
                let ks: [State<f64>; 13] = std::array::from_fn(|s| lane(&k[s], i));
                let (t0, h) = (t_old.get(i), h_try.get(i));
                let dense = DenseStep::build(&mut f, t0, h, &lane(&y_old, i), &lane(&y1, i), &ks);
                ln.rhs.set(i, ln.rhs.get(i) + 3.0);
                let geometry = T::geometry(&ln.geometry, i);
                let exit = T::search(
                    &arm,
                    &geometry,
                    &mut ln.budget[i],
                    &dense,
                    opts.event_xtol / h,
                );
                match exit.at(t0) {
                    Ok(None) => {}
                    Ok(Some(x)) => {
                        let t_ev = t0 + x * h;
                        let y_ev = dense.eval_frac(x);
                        emit(j, T::finish(cfg, q, t_ev, y_ev, ln.stats(i)));
                        refill(&mut ln, i, &mut next, emit);
                        continue;
                    }
                    Err(e) => {
                        emit(j, Err(solver_error(e)));
                        refill(&mut ln, i, &mut next, emit);
                        continue;
                    }
                }
            }
            if V::test(big, i) {
                emit(j, Err(ShotError::Diverged { t: t_new.get(i) }));
                refill(&mut ln, i, &mut next, emit);
                continue;
            }
            if V::test(last, i) {
                let t_b = t_new.get(i);
                if t_b < horizon {
                    // A breakpoint: restart the lane's integration there.
                    if let Err(e) = ln.begin(i, q, cfg, t_b, &lane(&ln.y, i)) {
                        emit(j, Err(e));
                        refill(&mut ln, i, &mut next, emit);
                    }
                    continue;
                }
                emit(j, Err(T::miss(cfg, q, ln.near.get(i))));
                refill(&mut ln, i, &mut next, emit);
            }
        }
    }
}

/// One DOP853 attempt in every lane (the operations of
/// `ode::dop853::attempt`): the 8th-order solution, the 13 stage
/// derivatives and the scaled error norm.
#[inline(always)]
#[allow(clippy::type_complexity, clippy::too_many_arguments)]
fn attempt<T: Batched, V: Lane>(
    arm: &Arm,
    field: &T::Field<V>,
    top: V,
    t: V,
    y: &[V; 4],
    f0: &[V; 4],
    h: V,
    rtol: f64,
    atol: f64,
) -> ([V; 4], [[V; 4]; 13], V) {
    let zero = V::splat(0.0);
    let mut k = [[zero; 4]; 13];
    k[0] = *f0;
    // Each stage at its own time t + c_s h, lane by lane (the operations
    // of `ode::dop853::attempt`).
    for s in 1..12 {
        let ys = combine(y, h, s, &k);
        k[s] = T::rhs(arm, field, (t + h * C[s]).min(top), &ys);
    }
    let y1 = combine(y, h, 12, &k);
    k[12] = T::rhs(arm, field, (t + h).min(top), &y1);

    let mut e5 = zero;
    let mut e3 = zero;
    for i in 0..4 {
        let scale = y[i].abs().max(y1[i].abs()) * rtol + atol;
        let mut s5 = zero;
        let mut s3 = zero;
        for j in 0..12 {
            s5 = s5 + k[j][i] * E5[j];
            s3 = s3 + k[j][i] * E3[j];
        }
        e5 = e5 + (s5 / scale) * (s5 / scale);
        e3 = e3 + (s3 / scale) * (s3 / scale);
    }
    let both_zero = V::and(e5.eq(zero), e3.eq(zero));
    let err = V::select(
        both_zero,
        zero,
        h.abs() * e5 / ((e5 + e3 * 0.01) * 4.0).sqrt(),
    );
    (y1, k, err)
}
