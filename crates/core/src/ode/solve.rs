//! The adaptive DOP853 solve loop: step-size control, event screening and
//! location, observers.

use super::dop853::{attempt, DenseStep};
use super::event::{brent, Event};
use crate::lanes::Lane;
use crate::scalar::Scalar;

/// Settings of the Dormand-Prince 8(5,3) algorithm.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dop853 {
    /// Relative tolerance (dimensionless).
    pub rtol: f64,
    /// Absolute tolerance (units of the state).
    pub atol: f64,
    /// First step size, s; `None` picks it as Hairer/SciPy do.
    pub h_init: Option<f64>,
    /// Largest step size, s.
    pub h_max: f64,
    /// Most steps (accepted + rejected) before giving up.
    pub max_steps: usize,
    /// Interior points per step at which the event function is checked on
    /// the dense output, to catch crossings that go across and back within
    /// one step (0 = check step ends only, and skip the dense output of steps
    /// without a sign change at their ends).
    pub interior_checks: usize,
    /// Absolute tolerance of event times, s.
    pub event_xtol: f64,
}

impl Default for Dop853 {
    fn default() -> Self {
        Dop853 {
            rtol: 1e-10,
            atol: 1e-10,
            h_init: None,
            h_max: f64::INFINITY,
            max_steps: 100_000,
            interior_checks: 4,
            event_xtol: 1e-14,
        }
    }
}

/// Why an integration could not be completed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SolveError {
    /// The step size needed for the tolerance fell below rounding level.
    #[error("step size {} s at t = {} s is below rounding level: tolerance cannot be met", crate::numfmt::sig(*h, 6), crate::numfmt::sig(*t, 6))]
    StepSizeUnderflow {
        /// Time, s.
        t: f64,
        /// Step size, s.
        h: f64,
    },
    /// The step budget ran out.
    #[error("{steps} steps taken by t = {} s without reaching the end: tolerance cannot be met in the step budget", crate::numfmt::sig(*t, 6))]
    MaxSteps {
        /// Time, s.
        t: f64,
        /// Steps taken.
        steps: usize,
    },
    /// The state became NaN or infinite.
    #[error("the state became non-finite at t = {} s", crate::numfmt::sig(*t, 6))]
    NonFinite {
        /// Time, s.
        t: f64,
    },
    /// An exact event search could not decide, within its bounded work,
    /// whether the event occurs in a step: the event function stays within
    /// rounding of zero over a stretch of the step (a graze at rounding
    /// level, or coefficients too large for the step's rounding).
    #[error("the event search on the step at t = {} s is undecided within its bounded work: the event function stays within rounding of zero (a graze at rounding level)", crate::numfmt::sig(*t, 6))]
    UndecidedEvent {
        /// Start of the step, s.
        t: f64,
    },
    /// An event function crosses zero with (nearly) zero slope, so the
    /// event time has no derivative with respect to the parameters.
    #[error("the event at t = {} s is tangential (its rate is ~0): the event time is not differentiable", crate::numfmt::sig(*t, 6))]
    TangentialEvent {
        /// Event time, s.
        t: f64,
    },
}

/// Why an integration stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Termination {
    /// Reached the end of the time span.
    End,
    /// A terminal event occurred.
    Event,
    /// The observer asked to stop.
    Observer,
}

/// Work counters of one solve.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Stats {
    /// Right-hand-side evaluations.
    pub rhs_evals: usize,
    /// Accepted steps.
    pub accepted: usize,
    /// Rejected steps.
    pub rejected: usize,
}

/// One located event.
#[derive(Clone, Copy, Debug)]
pub struct EventHit<S, const N: usize> {
    /// Event time, s (at or just past the zero, within `event_xtol`).
    pub t: f64,
    /// State at the event time.
    pub y: [S; N],
    /// Dense output of the step that contains the event.
    pub dense: DenseStep<S, N>,
}

/// The result of a solve.
#[derive(Clone, Debug)]
pub struct Solution<S, const N: usize> {
    /// Final time, s.
    pub t: f64,
    /// Final state.
    pub y: [S; N],
    /// Why it stopped.
    pub termination: Termination,
    /// Events located, in time order (the last one is the terminal one when
    /// `termination` is [`Termination::Event`]).
    pub events: Vec<EventHit<S, N>>,
    /// Work counters.
    pub stats: Stats,
}

/// What an observer tells the solver after a step.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Flow {
    /// Keep integrating.
    Continue,
    /// Stop now.
    Stop,
}

/// One accepted step as an observer sees it.
pub struct StepView<'a, S, const N: usize> {
    /// Start of the step, s.
    pub t0: f64,
    /// End of the step, s (the event time if a terminal event cut it short).
    pub t1: f64,
    /// State at t1.
    pub y1: &'a [S; N],
    /// Dense output (only when the observer asked for it).
    pub dense: Option<&'a DenseStep<S, N>>,
}

/// Sees every accepted step (DifferentialEquations.jl's callbacks, reduced to
/// what this engine needs: sampling on a grid, stopping early).
pub trait Observer<S, const N: usize> {
    /// Does this observer need the dense output of every step (3 extra
    /// right-hand-side evaluations per step)?
    const WANTS_DENSE: bool;
    /// Called after each accepted step.
    fn step(&mut self, step: &StepView<'_, S, N>) -> Flow;
}

/// An observer that does nothing.
#[derive(Clone, Copy, Debug, Default)]
pub struct NoObserver;

impl<S, const N: usize> Observer<S, N> for NoObserver {
    const WANTS_DENSE: bool = false;
    fn step(&mut self, _step: &StepView<'_, S, N>) -> Flow {
        Flow::Continue
    }
}

/// Safety factor of the step-size control.
pub(crate) const SAFETY: f64 = 0.9;
/// Smallest step-size ratio after a rejected step.
pub(crate) const MIN_FACTOR: f64 = 0.2;
/// Largest step-size ratio after an accepted step.
pub(crate) const MAX_FACTOR: f64 = 10.0;

/// SAFETY * err^(-1/8), the step-size ratio for an error norm `err` > 0,
/// with the eighth root taken by three correctly rounded square roots (the
/// same bits on every machine and in every lane; `powf` is the platform's).
#[inline(always)]
pub(crate) fn step_factor<V: Lane>(err: V) -> V {
    V::splat(SAFETY) / err.sqrt().sqrt().sqrt()
}

#[inline(always)]
fn re<S: Scalar, const N: usize>(y: &[S; N]) -> [f64; N] {
    y.map(|v| v.re())
}

fn rms_scaled<const N: usize>(v: &[f64; N], scale: &[f64; N]) -> f64 {
    (v.iter()
        .zip(scale)
        .map(|(a, s)| (a / s) * (a / s))
        .sum::<f64>()
        / N as f64)
        .sqrt()
}

/// Hairer's starting step size (as SciPy's `select_initial_step`, order 7).
pub(crate) fn initial_step<S: Scalar, const N: usize, F>(
    f: &mut F,
    t0: f64,
    y0: &[S; N],
    f0: &[S; N],
    span: f64,
    opts: &Dop853,
    stats: &mut Stats,
) -> f64
where
    F: FnMut(f64, &[S; N]) -> [S; N],
{
    let y0r = re(y0);
    let f0r = re(f0);
    let scale = y0r.map(|v| opts.atol + v.abs() * opts.rtol);
    let d0 = rms_scaled(&y0r, &scale);
    let d1 = rms_scaled(&f0r, &scale);
    let h0 = if d0 < 1e-5 || d1 < 1e-5 {
        1e-6
    } else {
        0.01 * d0 / d1
    };
    let h0 = h0.min(span);
    let mut y1 = *y0;
    for i in 0..N {
        y1[i] += f0[i] * h0;
    }
    let f1 = re(&f(t0 + h0, &y1));
    stats.rhs_evals += 1;
    let mut diff = [0.0; N];
    for i in 0..N {
        diff[i] = f1[i] - f0r[i];
    }
    let d2 = rms_scaled(&diff, &scale) / h0;
    let h1 = if d1 <= 1e-15 && d2 <= 1e-15 {
        (h0 * 1e-3).max(1e-6)
    } else {
        (0.01 / d1.max(d2)).sqrt().sqrt().sqrt()
    };
    (100.0 * h0).min(h1).min(span).min(opts.h_max)
}

/// Integrate y' = f(t, y) from (t0, y0) to t_end (> t0) with DOP853.
///
/// `event` is located on every step (see [`Event`]); `observer` sees every
/// accepted step. No heap allocation happens per step (only when a
/// non-terminal event is recorded).
pub fn solve<S, const N: usize, F, E, O>(
    mut f: F,
    t0: f64,
    y0: [S; N],
    t_end: f64,
    opts: &Dop853,
    event: &E,
    observer: &mut O,
) -> Result<Solution<S, N>, SolveError>
where
    S: Scalar,
    F: FnMut(f64, &[S; N]) -> [S; N],
    E: Event<N>,
    O: Observer<S, N>,
{
    let mut stats = Stats::default();
    let mut events = Vec::new();
    let mut t = t0;
    let mut y = y0;
    let mut fy = f(t, &y);
    stats.rhs_evals += 1;
    if !re(&y).iter().chain(re(&fy).iter()).all(|v| v.is_finite()) {
        return Err(SolveError::NonFinite { t });
    }
    let mut h = match opts.h_init {
        Some(h) => h.min(t_end - t0).min(opts.h_max),
        None => initial_step(&mut f, t0, &y, &fy, t_end - t0, opts, &mut stats),
    };
    let mut g_prev = if E::ACTIVE && !E::EXACT {
        event.value(t, &re(&y))
    } else {
        0.0
    };
    let mut steps = 0usize;
    let mut rejected_last = false;

    while t < t_end {
        if steps >= opts.max_steps {
            return Err(SolveError::MaxSteps { t, steps });
        }
        let h_floor = 10.0 * f64::EPSILON * t.abs().max(f64::MIN_POSITIVE);
        if h < h_floor {
            return Err(SolveError::StepSizeUnderflow { t, h });
        }
        let last = t + h >= t_end;
        let h_try = if last { t_end - t } else { h };
        let at = attempt(&mut f, t, &y, &fy, h_try, opts.rtol, opts.atol);
        stats.rhs_evals += 12;
        steps += 1;
        if !at.err.is_finite() || !re(&at.y_new).iter().all(|v| v.is_finite()) {
            // Treat as a failed step; if h is already tiny this becomes underflow.
            if !re(&at.y_new).iter().all(|v| v.is_finite()) && h_try <= 1e3 * h_floor {
                return Err(SolveError::NonFinite { t });
            }
            stats.rejected += 1;
            h = h_try * MIN_FACTOR;
            rejected_last = true;
            continue;
        }
        if at.err > 1.0 {
            stats.rejected += 1;
            h = h_try * Lane::max(step_factor(at.err), MIN_FACTOR);
            rejected_last = true;
            continue;
        }
        // Accepted.
        stats.accepted += 1;
        let t_new = if last { t_end } else { t + h_try };
        let f_new = at.k[12];
        let mut dense: Option<DenseStep<S, N>> = None;

        if E::ACTIVE {
            // The step fraction of the first counted crossing, if any.
            let mut hit = None;
            if E::EXACT {
                let d = DenseStep::build(&mut f, t, h_try, &y, &at.y_new, &at.k);
                stats.rhs_evals += 3;
                hit = event.first_crossing(&d.re(), opts.event_xtol / h_try)?;
                dense = Some(d);
            } else {
                let g_new = event.value(t_new, &re(&at.y_new));
                let dir = event.direction();
                let n_int = opts.interior_checks;
                // With interior checks, screen on the dense output (3 extra
                // evaluations per step); without, only the step ends count
                // and the dense output is built only for a step with a
                // crossing.
                if n_int > 0 || dir.crosses(g_prev, g_new) {
                    let d = DenseStep::build(&mut f, t, h_try, &y, &at.y_new, &at.k);
                    stats.rhs_evals += 3;
                    let gd = |x: f64| {
                        if x == 0.0 {
                            g_prev
                        } else if x == 1.0 {
                            g_new
                        } else {
                            event.value(t + x * h_try, &re(&d.eval_frac(S::cst(x))))
                        }
                    };
                    let (mut xa, mut ga) = (0.0, g_prev);
                    for j in 1..=n_int + 1 {
                        let x = j as f64 / (n_int + 1) as f64;
                        let gx = gd(x);
                        if dir.crosses(ga, gx) {
                            let xtol = opts.event_xtol / h_try;
                            hit = Some(brent(gd, xa, x, ga, gx, xtol));
                            break;
                        }
                        xa = x;
                        ga = gx;
                    }
                    dense = Some(d);
                }
                g_prev = g_new;
            }
            if let (Some(x_ev), Some(d)) = (hit, dense) {
                let t_ev = t + x_ev * h_try;
                let y_ev = d.eval_frac(S::cst(x_ev));
                events.push(EventHit {
                    t: t_ev,
                    y: y_ev,
                    dense: d,
                });
                if event.terminal() {
                    let view = StepView {
                        t0: t,
                        t1: t_ev,
                        y1: &y_ev,
                        dense: if O::WANTS_DENSE { Some(&d) } else { None },
                    };
                    observer.step(&view);
                    return Ok(Solution {
                        t: t_ev,
                        y: y_ev,
                        termination: Termination::Event,
                        events,
                        stats,
                    });
                }
                // Non-terminal: recorded; integration continues from the
                // step end. A second crossing inside the same step is not
                // recorded.
            }
        }

        if O::WANTS_DENSE && dense.is_none() {
            dense = Some(DenseStep::build(&mut f, t, h_try, &y, &at.y_new, &at.k));
            stats.rhs_evals += 3;
        }
        let view = StepView {
            t0: t,
            t1: t_new,
            y1: &at.y_new,
            dense: if O::WANTS_DENSE { dense.as_ref() } else { None },
        };
        let flow = observer.step(&view);

        t = t_new;
        y = at.y_new;
        fy = f_new;
        if flow == Flow::Stop {
            return Ok(Solution {
                t,
                y,
                termination: Termination::Observer,
                events,
                stats,
            });
        }
        // Next step size.
        let mut factor = if at.err == 0.0 {
            MAX_FACTOR
        } else {
            Lane::min(step_factor(at.err), MAX_FACTOR)
        };
        if rejected_last {
            factor = Lane::min(factor, 1.0);
        }
        rejected_last = false;
        h = Lane::min(h_try * factor, opts.h_max);
    }
    Ok(Solution {
        t,
        y,
        termination: Termination::End,
        events,
        stats,
    })
}
