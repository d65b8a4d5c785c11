//! Integration across breakpoints: times at which the right-hand side is
//! not smooth (a plan's end, later a knot of a noise series), which no step
//! may cross.
//!
//! The span is cut at the breakpoints; each piece is its own [`solve`]
//! (f evaluated afresh at the piece's start, a new initial step), with the
//! event and the observer carried across, the step budget shared and the
//! counters summed. On each piece the right-hand side is evaluated as its
//! left limit at the piece's end: a stage time at or beyond the breakpoint
//! (rounding of t + c h) is clamped to [`piece_top`], just below it, so a
//! law that switches at the breakpoint (`t < t_b`) takes the piece's own
//! branch at every stage, and the next piece's first evaluation, at
//! t = t_b exactly, the next branch.
//!
//! Invariant: with no breakpoint inside (t0, t_end) this is exactly
//! [`solve`] (the same bits), and the batched integrator
//! ([`crate::batch`]) performs the same cuts, restarts and clamps lane by
//! lane.

use super::solve::{solve, Dop853, Solution, SolveError, Stats, Termination};
use super::{Event, Observer};
use crate::scalar::Scalar;

/// The largest stage time of a piece ending at `end`: just below `end` if
/// the piece ends at a breakpoint (`breakpoint`), unbounded at the span's
/// end.
#[inline(always)]
pub fn piece_top(end: f64, breakpoint: bool) -> f64 {
    if breakpoint {
        next_down(end)
    } else {
        f64::INFINITY
    }
}

/// The largest double below `x` (finite x).
fn next_down(x: f64) -> f64 {
    if x == 0.0 {
        -f64::from_bits(1)
    } else if x > 0.0 {
        f64::from_bits(x.to_bits() - 1)
    } else {
        f64::from_bits(x.to_bits() + 1)
    }
}

/// [`solve`] from `t0` to `t_end`, cut at every breakpoint of
/// `next_breakpoint(t)` (the first breakpoint after t; infinite for none)
/// inside the span (module documentation). `f(t, y)` receives stage times
/// clamped to the current piece. `jump(t_b, y)` may correct the state at
/// each breakpoint t_b before the next piece starts (for a breakpoint that
/// moves with a dual-number parameter, whose second derivatives the fixed
/// cut misses; it must not change real parts).
#[allow(clippy::too_many_arguments)]
pub fn solve_pieces<S, const N: usize, F, B, J, E, O>(
    mut f: F,
    t0: f64,
    y0: [S; N],
    t_end: f64,
    next_breakpoint: B,
    jump: J,
    opts: &Dop853,
    event: &E,
    observer: &mut O,
) -> Result<Solution<S, N>, SolveError>
where
    S: Scalar,
    F: FnMut(f64, &[S; N]) -> [S; N],
    B: Fn(f64) -> f64,
    J: Fn(f64, &mut [S; N]),
    E: Event<N>,
    O: Observer<S, N>,
{
    let mut total = Stats::default();
    let (mut t, mut y) = (t0, y0);
    let mut events = Vec::new();
    loop {
        let b = next_breakpoint(t);
        let inner = b < t_end;
        let end = if inner { b } else { t_end };
        let top = piece_top(end, inner);
        let used = total.accepted + total.rejected;
        let piece_opts = Dop853 {
            max_steps: opts.max_steps.saturating_sub(used),
            ..*opts
        };
        let g = |s: f64, y: &[S; N]| f(s.min(top), y);
        let sol = solve(g, t, y, end, &piece_opts, event, observer).map_err(|e| match e {
            SolveError::MaxSteps { t, steps } => SolveError::MaxSteps {
                t,
                steps: steps + used,
            },
            other => other,
        })?;
        total.rhs_evals += sol.stats.rhs_evals;
        total.accepted += sol.stats.accepted;
        total.rejected += sol.stats.rejected;
        events.extend(sol.events);
        if sol.termination != Termination::End || !inner {
            return Ok(Solution {
                t: sol.t,
                y: sol.y,
                termination: sol.termination,
                events,
                stats: total,
            });
        }
        (t, y) = (end, sol.y);
        jump(end, &mut y);
    }
}
