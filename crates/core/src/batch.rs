//! Many shots at once: the lagrange shot with the exact strike, integrated
//! in SIMD lanes.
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
//! The strike is the first exit of th1 - th2 from its gap on each step's
//! dense output, as in [`crate::goal::shoot_generic`]. For th1 - th2 alone that output needs only 2 of the 3
//! extra stage evaluations (`may_strike`), and its Bernstein bound tells
//! whether the step can hold the strike; only such a step builds the full
//! dense output (3 more evaluations) and locates the crossing. The search
//! and the check of the located result ([`crate::bound`]) are the one-lane
//! path's own functions, run on the lane's numbers, so a lane whose search
//! gives up or whose result is impossible fails exactly as the one-lane shot
//! does, whatever its neighbours.

use crate::arm::{Arm, State};
use crate::error::ShotError;
use crate::goal::{impact, impedance, solver_error, strike_gap, validate, Shot, ShotConfig};
use crate::lanes::{Lane, Portable};
use crate::model::{Dynamics, Lagrange, ModelKind};
use crate::ode::tableau::{A, D, E3, E5};
use crate::ode::{initial_step, step_factor, DenseStep, SolveError, Stats, MAX_FACTOR, MIN_FACTOR};
use crate::strike::{
    d_polynomial, SearchBudget, StrikeGap, StrikeRule, BERNSTEIN as BERNSTEIN_ROWS,
    DIVERGENCE_LIMIT,
};
use crate::task::TaskVector;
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

/// Does `cfg` run on the batched integrator (the lagrange model with the
/// exact strike)? Other configurations are shot one by one.
pub(crate) fn batched(cfg: &ShotConfig) -> bool {
    cfg.problem.model == ModelKind::Lagrange && cfg.strike_rule() == StrikeRule::Exact
}

/// Evaluate f(q) for every task vector of `qs` and append the results to
/// `out`, in the order of `qs`, on the fastest lane layout of this CPU.
///
/// Each result is bit for bit what [`crate::goal::shoot`] returns for the
/// same q and `cfg`. Configurations other than the lagrange model with the
/// exact strike are shot one by one. The shot path does not allocate
/// (`out` grows once, by `qs.len()`).
pub fn shoot_batch(cfg: &ShotConfig, qs: &[TaskVector], out: &mut Vec<Result<Shot, ShotError>>) {
    shoot_batch_width(cfg, qs, out, Width::best());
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
    let base = out.len();
    if !batched(cfg) {
        out.extend(qs.iter().map(|q| crate::goal::shoot(q, cfg)));
        return;
    }
    // Every slot is overwritten by its shot's result below.
    out.resize(base + qs.len(), Err(ShotError::Diverged { t: f64::NAN }));
    let slots = &mut out[base..];
    let mut emit = |i: usize, r: Result<Shot, ShotError>| slots[i] = r;
    let width = if width.is_available() {
        width
    } else {
        Width::Scalar
    };
    match width {
        Width::Scalar => run::<f64>(cfg, qs, &mut emit),
        Width::Portable2 => run::<Portable<2>>(cfg, qs, &mut emit),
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
pub(crate) fn shoot_one(q: &TaskVector, cfg: &ShotConfig) -> Result<Shot, ShotError> {
    let mut result = None;
    run::<f64>(cfg, std::slice::from_ref(q), &mut |_, r| result = Some(r));
    result.expect("run emits one result per shot")
}

#[cfg(target_arch = "x86_64")]
mod x86 {
    use super::run;
    use crate::error::ShotError;
    use crate::goal::{Shot, ShotConfig};
    use crate::lanes::x86::{F64x4, F64x8};
    use crate::task::TaskVector;

    type Emit<'a> = dyn FnMut(usize, Result<Shot, ShotError>) + 'a;

    /// # Safety
    /// The CPU must have AVX2.
    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn avx2x4(cfg: &ShotConfig, qs: &[TaskVector], emit: &mut Emit<'_>) {
        run::<F64x4>(cfg, qs, emit)
    }

    /// # Safety
    /// The CPU must have AVX-512F.
    #[target_feature(enable = "avx512f")]
    pub(super) unsafe fn avx512x8(cfg: &ShotConfig, qs: &[TaskVector], emit: &mut Emit<'_>) {
        run::<F64x8>(cfg, qs, emit)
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

/// Can th1 - th2 leave the gap (lo, hi) during the step from y to y1 of
/// size h with stages k, on the dense output of that step?
///
/// The dense output of d = th1 - th2 is linear in the d-components of the
/// 16 stage derivatives, and the d-component of a stage derivative is the
/// relative angular velocity of its stage state, w1 - w2. So stages 13 and
/// 14 are evaluated (their accelerations enter the velocities of stages 14
/// and 15) and stage 15's velocities are combined without evaluating it:
/// d's dense output is then known exactly, with 2 evaluations instead of 3.
/// Its range on the step is bounded by its Bernstein coefficients. False
/// only if that range lies inside the gap with a margin for rounding: then
/// the step cannot hold the strike and its full dense output is not built.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn may_strike<V: Lane>(
    arm: &Arm,
    law: &Impedance<V>,
    y: &[V; 4],
    y1: &[V; 4],
    k: &[[V; 4]; 13],
    h: V,
    lo: V,
    hi: V,
) -> V::Mask {
    let zero = V::splat(0.0);
    let mut ke = [[zero; 4]; 15];
    ke[..13].copy_from_slice(k);
    let ys = combine(y, h, 13, &ke);
    ke[13] = Lagrange.rhs(arm, law, 0.0, &ys);
    let ys = combine(y, h, 14, &ke);
    ke[14] = Lagrange.rhs(arm, law, 0.0, &ys);
    let ys15 = combine(y, h, 15, &ke);
    // d-components of the 16 stage derivatives.
    let mut kd = [zero; 16];
    for j in 0..15 {
        kd[j] = ke[j][0] - ke[j][2];
    }
    kd[15] = ys15[1] - ys15[3];
    // Dense coefficients F0..F6 of d, and the sum of the magnitudes of
    // their terms.
    let f0 = (y1[0] - y[0]) - (y1[2] - y[2]);
    let mut fd = [f0; 7];
    fd[1] = kd[0] * h - f0;
    fd[2] = f0 * 2.0 - (kd[12] + kd[0]) * h;
    let d0 = y[0] - y[2];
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
    let slack = (mag + lo.abs().max(hi.abs())) * SCREEN_MARGIN;
    let inside = V::and((lo + slack).lt(bmin), bmax.lt(hi - slack));
    V::not(inside)
}

/// The per-lane state of the integrator.
struct Lanes<V: Lane> {
    /// Time, s.
    t: V,
    /// Next step size, s.
    h: V,
    /// State.
    y: [V; 4],
    /// f(t, y).
    fy: [V; 4],
    /// Each lane's joint-moment law.
    law: Impedance<V>,
    /// The strike gap of th1 - th2 (rad).
    lo: V,
    hi: V,
    /// Steps attempted, steps accepted, right-hand-side evaluations.
    steps: V,
    accepted: V,
    rhs: V,
    /// Was the lane's last attempt rejected?
    rejected_last: V::Mask,
    /// Closest approach of th1 - th2 to full extension at step ends (rad).
    near: V,
    /// Which shot each lane carries (`None`: idle).
    shot: [Option<usize>; MAX_W],
    /// What is left of each lane's strike-search work.
    budget: [SearchBudget; MAX_W],
}

impl<V: Lane> Lanes<V> {
    /// Put shot `j` in lane `i`: validate it, evaluate f(0, y0) and pick the
    /// first step (as `ode::solve` does). Err if the shot ends right here.
    #[inline(always)]
    fn start(
        &mut self,
        i: usize,
        j: usize,
        q: &TaskVector,
        cfg: &ShotConfig,
    ) -> Result<(), ShotError> {
        validate(q, cfg)?;
        let gap = strike_gap(cfg, q.y_p0())?;
        let law = impedance(&q.0);
        let y0 = cfg.problem.initial;
        let f = |t: f64, y: &State<f64>| Lagrange.rhs(&cfg.problem.arm, &law, t, y);
        let f0 = f(0.0, &y0);
        if !y0.iter().chain(f0.iter()).all(|v| v.is_finite()) {
            return Err(ShotError::Diverged { t: 0.0 });
        }
        let mut stats = Stats {
            rhs_evals: 1,
            ..Stats::default()
        };
        let h = match cfg.solver.ode.h_init {
            Some(h) => h.min(cfg.problem.horizon).min(cfg.solver.ode.h_max),
            None => initial_step(
                &mut { f },
                0.0,
                &y0,
                &f0,
                cfg.problem.horizon,
                &cfg.solver.ode,
                &mut stats,
            ),
        };
        self.t.set(i, 0.0);
        self.h.set(i, h);
        for c in 0..4 {
            self.y[c].set(i, y0[c]);
            self.fy[c].set(i, f0[c]);
        }
        set_law(&mut self.law, i, &law);
        self.lo.set(i, gap.lo);
        self.hi.set(i, gap.hi);
        self.steps.set(i, 0.0);
        self.accepted.set(i, 0.0);
        self.rhs.set(i, stats.rhs_evals as f64);
        self.near.set(i, wrap_abs(y0[0] - y0[2]));
        let rl = self.rejected_last;
        self.rejected_last = V::mask_from(|l| l != i && V::test(rl, l));
        self.shot[i] = Some(j);
        self.budget[i] = SearchBudget::default();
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
    fn park(&mut self, i: usize) {
        self.shot[i] = None;
        self.t.set(i, 0.0);
        self.h.set(i, 1e-3);
        for c in 0..4 {
            self.y[c].set(i, 0.0);
            self.fy[c].set(i, 0.0);
        }
        set_law(&mut self.law, i, &impedance(&[0.0; 7]));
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
fn run<V: Lane>(
    cfg: &ShotConfig,
    qs: &[TaskVector],
    emit: &mut dyn FnMut(usize, Result<Shot, ShotError>),
) {
    assert!(V::W <= MAX_W);
    let arm = cfg.problem.arm;
    let opts = &cfg.solver.ode;
    let t_end = V::splat(cfg.problem.horizon);
    let two_l2 = 2.0 * arm.length * arm.length;
    let zero = V::splat(0.0);
    let mut ln = Lanes::<V> {
        t: zero,
        h: V::splat(1e-3),
        y: [zero; 4],
        fy: [zero; 4],
        law: impedance(&[zero; 7]),
        lo: V::splat(-1.0),
        hi: V::splat(1.0),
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
    let refill = |ln: &mut Lanes<V>,
                  i: usize,
                  next: &mut usize,
                  emit: &mut dyn FnMut(usize, Result<Shot, ShotError>)| {
        while *next < qs.len() {
            let j = *next;
            *next += 1;
            match ln.start(i, j, &qs[j], cfg) {
                Ok(()) => return,
                Err(e) => emit(j, Err(e)),
            }
        }
        ln.park(i);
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
        let last = t_end.le(ln.t + ln.h);
        let h_try = V::select(last, t_end - ln.t, ln.h);
        let (y1, k, err) = attempt(&arm, &ln.law, &ln.y, &ln.fy, h_try, opts.rtol, opts.atol);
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
        // An accepted step evaluates 2 stages more for d's dense output.
        let maybe = if V::any(accept) {
            ln.rhs = ln.rhs + V::select(accept, V::splat(2.0), zero);
            may_strike(&arm, &ln.law, &ln.y, &y1, &k, h_try, ln.lo, ln.hi)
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
        ln.near = V::select(accept, ln.near.min(wrap_abs(y1[0] - y1[2])), ln.near);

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
                let law = get_law(&ln.law, i);
                let mut f = |t: f64, y: &State<f64>| Lagrange.rhs(&arm, &law, t, y);
                let ks: [State<f64>; 13] = std::array::from_fn(|s| lane(&k[s], i));
                let (t0, h) = (t_old.get(i), h_try.get(i));
                let dense = DenseStep::build(&mut f, t0, h, &lane(&y_old, i), &lane(&y1, i), &ks);
                ln.rhs.set(i, ln.rhs.get(i) + 3.0);
                let gap = StrikeGap {
                    lo: ln.lo.get(i),
                    hi: ln.hi.get(i),
                };
                let exit = ln.budget[i].search(&gap, &d_polynomial(&dense), opts.event_xtol / h);
                match exit.at(t0) {
                    Ok(None) => {}
                    Ok(Some(x)) => {
                        let t_ev = t0 + x * h;
                        let y_ev = dense.eval_frac(x);
                        let s = impact(&cfg.problem, q, q.y_p0(), t_ev, y_ev, ln.stats(i));
                        emit(j, s.map(|s| s.shot(cfg.problem.target)));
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
                let near = ln.near.get(i);
                let max_reach = (two_l2 * (1.0 + near.cos())).max(0.0).sqrt();
                emit(
                    j,
                    Err(ShotError::NoStrike {
                        r_p: q.y_p0(),
                        horizon: cfg.problem.horizon,
                        max_reach,
                    }),
                );
                refill(&mut ln, i, &mut next, emit);
            }
        }
    }
}

/// One DOP853 attempt in every lane (the operations of
/// `ode::dop853::attempt`): the 8th-order solution, the 13 stage
/// derivatives and the scaled error norm.
#[inline(always)]
#[allow(clippy::type_complexity)]
fn attempt<V: Lane>(
    arm: &Arm,
    law: &Impedance<V>,
    y: &[V; 4],
    f0: &[V; 4],
    h: V,
    rtol: f64,
    atol: f64,
) -> ([V; 4], [[V; 4]; 13], V) {
    let zero = V::splat(0.0);
    let mut k = [[zero; 4]; 13];
    k[0] = *f0;
    for s in 1..12 {
        let ys = combine(y, h, s, &k);
        k[s] = Lagrange.rhs(arm, law, 0.0, &ys);
    }
    let y1 = combine(y, h, 12, &k);
    k[12] = Lagrange.rhs(arm, law, 0.0, &y1);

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
