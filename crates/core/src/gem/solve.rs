//! Solving f(q*) = y_T for one free component by safeguarded Newton on the
//! exact derivative, inside a bracket ([`solve_for_target`]), and g(q*) = T
//! for a goal of m components by varying m of them ([`solve_for_point`]).
//!
//! Invariant: a solve returns `Ok` only with |g(q*) - T| within its
//! tolerance; otherwise the error names the closest point it evaluated.

use super::derivative::partial;
use super::jacobian::partials;
use crate::error::ShotError;
use crate::goal::{ShotConfig, TaskConfig};
use crate::numfmt::{exact, sig};
use crate::ranges::{MAX_DAMPING, MAX_REST_ANGLE};
use crate::task::{Component, Goal, TaskVector};

/// A solved operating point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Solved {
    /// q* with the free component replaced.
    pub q_star: TaskVector,
    /// f(q*), m.
    pub y_final: f64,
    /// Goal-function evaluations used (each with its derivative).
    pub evaluations: usize,
}

/// Why no operating point was found.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SolveForError {
    /// The target is not reached anywhere in the allowed range. The range
    /// reported is that of the values of f actually evaluated (the march
    /// from q0, the scan and the refinement of its extremes on the exact
    /// derivative), so it is the range of f over [lo, hi] up to extrema
    /// narrower than the scan spacing, or inside regions where f cannot be
    /// evaluated.
    #[error("no {vary} in [{}, {}] gives y_final = {}: at the {evaluations} points evaluated f ranges over [{}, {}] m (minimum at {vary} = {}, maximum at {vary} = {}); closest to the target: {} m at {vary} = {}", exact(*lo), exact(*hi), exact(*target), sig(*f_min, 7), sig(*f_max, 7), sig(*min_at, 9), sig(*max_at, 9), sig(*closest, 7), sig(*closest_at, 9))]
    NoSolution {
        /// The free component.
        vary: Component,
        /// Lower end of the range searched.
        lo: f64,
        /// Upper end of the range searched.
        hi: f64,
        /// The target, m.
        target: f64,
        /// Smallest f evaluated, m.
        f_min: f64,
        /// Largest f evaluated, m.
        f_max: f64,
        /// Where f_min is, in the unit of `vary`.
        min_at: f64,
        /// Where f_max is, in the unit of `vary`.
        max_at: f64,
        /// The value of f evaluated closest to the target, m.
        closest: f64,
        /// Where `closest` is, in the unit of `vary`.
        closest_at: f64,
        /// Points at which f was evaluated successfully.
        evaluations: usize,
    },
    /// The tolerance is not finite and > 0.
    #[error("bad tolerance {} m: it must be finite and > 0", exact(*tol))]
    BadTolerance {
        /// The rejected tolerance, m.
        tol: f64,
    },
    /// The target is not finite.
    #[error("bad target y_final = {} m: it must be finite", exact(*target))]
    BadTarget {
        /// The rejected target, m.
        target: f64,
    },
    /// The starting point itself cannot be evaluated.
    #[error("the starting point cannot be evaluated: {0}")]
    Start(ShotError),
    /// The allowed range is empty or non-finite.
    #[error("bad search range [{}, {}] for {vary}", exact(*lo), exact(*hi))]
    BadRange {
        /// The free component.
        vary: Component,
        /// Lower end.
        lo: f64,
        /// Upper end.
        hi: f64,
    },
    /// The bracket shrank to rounding level around a jump of f (the thesis
    /// model's grid-sampled strike makes f piecewise continuous).
    #[error("f jumps across the target at {vary} = {}: from {} to {} m; no exact solution", sig(*at, 12), sig(*left, 10), sig(*right, 10))]
    Discontinuous {
        /// The free component.
        vary: Component,
        /// Where the jump is.
        at: f64,
        /// f just below, m.
        left: f64,
        /// f just above, m.
        right: f64,
    },
    /// Newton did not meet the tolerance in the iteration budget.
    #[error("no convergence: |f - target| = {} m after {evaluations} evaluations", sig(*residual, 6))]
    NoConvergence {
        /// Final residual, m.
        residual: f64,
        /// Evaluations used.
        evaluations: usize,
    },
}

/// The default search range of a component: physical limits around q0,
/// within the component's accepted range ([`crate::ranges`]).
pub fn default_range(c: Component, q0: f64, cfg: &ShotConfig) -> (f64, f64) {
    match c {
        Component::YP0 => (
            1e-9 * cfg.problem.arm.reach(),
            cfg.problem.arm.reach() * (1.0 - 1e-9),
        ),
        Component::KappaO | Component::KappaA => (0.0, (100.0 * q0.abs()).max(1e3)),
        Component::CO | Component::CA => (0.0, (100.0 * q0.abs()).clamp(1e3, MAX_DAMPING)),
        Component::ThetaO0 | Component::ThetaA0 => (
            (q0 - std::f64::consts::PI).max(-MAX_REST_ANGLE),
            (q0 + std::f64::consts::PI).min(MAX_REST_ANGLE),
        ),
    }
}

/// The default tolerance on |f(q*) - target|, m: max(rtol |target|, atol)
/// of the integrator (7e-10 m for the defaults rtol = atol = 1e-10 and a
/// 7 m target). f itself is only that accurate (its error against a much
/// tighter solve is about 7e-10 m at rtol 1e-10), so a tighter tolerance is
/// met by the discrete solution but means nothing more about the true f.
pub fn default_tolerance(cfg: &ShotConfig, target: f64) -> f64 {
    (cfg.solver.ode.rtol * target.abs()).max(cfg.solver.ode.atol)
}

/// Find q* = q0 with component `vary` changed so that |f(q*) - target| <= tol
/// (m), with `vary` in `range` (default [`default_range`]).
///
/// `target` must be finite and `tol` finite and > 0 ([`default_tolerance`]
/// is the natural choice). The search brackets a root by marching from q0,
/// then by a 64-point scan of the range; if neither brackets one, the scan's
/// largest and smallest samples are refined on the exact derivative
/// (Brent's method on df/dq_vary = 0 between their neighbours), which finds
/// a root just beyond an extremum the scan missed, or else reports the
/// extremes of f.
pub fn solve_for_target(
    q0: &TaskVector,
    cfg: &ShotConfig,
    target: f64,
    vary: Component,
    range: Option<(f64, f64)>,
    tol: f64,
) -> Result<Solved, SolveForError> {
    let i = vary.index();
    let x0 = q0.0[i];
    let (lo, hi) = range.unwrap_or_else(|| default_range(vary, x0, cfg));
    if !target.is_finite() {
        return Err(SolveForError::BadTarget { target });
    }
    if !(tol.is_finite() && tol > 0.0) {
        return Err(SolveForError::BadTolerance { tol });
    }
    if !(lo.is_finite() && hi.is_finite() && lo < hi) {
        return Err(SolveForError::BadRange { vary, lo, hi });
    }
    let mut evals = 0usize;
    // Every value of f evaluated (the range the search has explored).
    let mut seen = Explored::default();
    let mut eval = |x: f64| -> Result<(f64, f64), ShotError> {
        let mut q = *q0;
        q.0[i] = x;
        evals += 1;
        let (f, df) = partial(&q, cfg, vary)?;
        seen.note(x, f, target);
        Ok((f - target, df))
    };
    let x0 = x0.clamp(lo, hi);
    let (r0, d0) = eval(x0).map_err(SolveForError::Start)?;
    if r0.abs() <= tol {
        let mut q = *q0;
        q.0[i] = x0;
        return Ok(Solved {
            q_star: q,
            y_final: r0 + target,
            evaluations: 1,
        });
    }

    // 1. Bracket: march from x0 in the Newton direction (then the other),
    //    doubling the step, until the residual changes sign; failing that,
    //    scan the whole range.
    let newton_dir = if d0 != 0.0 { -(r0 / d0).signum() } else { 1.0 };
    let first = if d0 != 0.0 {
        (r0 / d0).abs()
    } else {
        f64::INFINITY
    };
    let first = first.min(0.05 * (hi - lo)).max(1e-12 * (hi - lo));
    let mut bracket = None;
    let mut found = None;
    'dirs: for dir in [newton_dir, -newton_dir] {
        let mut step = first;
        let (mut xa, mut ra) = (x0, r0);
        for _ in 0..60 {
            let xb = (xa + dir * step).clamp(lo, hi);
            if xb == xa {
                break;
            }
            let Ok((rb, _)) = eval(xb) else {
                break; // a failing shot (e.g. no strike) ends this direction
            };
            if rb.abs() <= tol {
                found = Some((xb, rb));
                break 'dirs;
            }
            if (rb > 0.0) != (ra > 0.0) {
                bracket = Some(if xa < xb {
                    (xa, ra, xb, rb)
                } else {
                    (xb, rb, xa, ra)
                });
                break 'dirs;
            }
            xa = xb;
            ra = rb;
            step *= 2.0;
        }
    }
    if bracket.is_none() && found.is_none() {
        const SCAN: usize = 64;
        let mut samples: Vec<Option<(f64, f64, f64)>> = Vec::with_capacity(SCAN + 1);
        let mut prev: Option<(f64, f64)> = None;
        for k in 0..=SCAN {
            let x = lo + (hi - lo) * k as f64 / SCAN as f64;
            let Ok((r, d)) = eval(x) else {
                prev = None;
                samples.push(None);
                continue;
            };
            samples.push(Some((x, r, d)));
            if let Some((xp, rp)) = prev {
                if (r > 0.0) != (rp > 0.0) {
                    bracket = Some((xp, rp, x, r));
                    break;
                }
            }
            prev = Some((x, r));
        }
        if bracket.is_none() {
            // 2. No sign change among the samples: refine the largest and the
            //    smallest on the exact derivative.
            for sign in [-1.0, 1.0] {
                let Some(k) =
                    (0..samples.len())
                        .filter(|&k| samples[k].is_some())
                        .max_by(|&a, &b| {
                            let (ra, rb) = (samples[a].map(|v| v.1), samples[b].map(|v| v.1));
                            (sign * ra.unwrap_or(0.0)).total_cmp(&(sign * rb.unwrap_or(0.0)))
                        })
                else {
                    continue;
                };
                let (xk, rk, _) = samples[k].expect("filtered");
                let left = k.checked_sub(1).and_then(|j| samples[j]);
                let right = samples.get(k + 1).copied().flatten();
                let crossing = refine_extremum(&mut eval, left, right, sign, (xk, rk));
                if bracket.is_none() {
                    bracket = crossing;
                }
            }
        }
    }
    if let Some((x, r)) = found {
        let mut q = *q0;
        q.0[i] = x;
        return Ok(Solved {
            q_star: q,
            y_final: r + target,
            evaluations: evals,
        });
    }
    let Some((mut a, mut ra, mut b, _rb)) = bracket else {
        return Err(SolveForError::NoSolution {
            vary,
            lo,
            hi,
            target,
            f_min: seen.min.1,
            f_max: seen.max.1,
            min_at: seen.min.0,
            max_at: seen.max.0,
            closest: seen.closest.1,
            closest_at: seen.closest.0,
            evaluations: seen.count,
        });
    };

    // 2. Safeguarded Newton (Numerical Recipes' rtsafe): a Newton step that
    //    leaves the bracket or does not shrink fast enough becomes bisection.
    let mut x = 0.5 * (a + b);
    let mut dx_old = b - a;
    let mut dx = dx_old;
    for _ in 0..100 {
        let (r, d) = match eval(x) {
            Ok(v) => v,
            Err(_) => {
                // A failing interior point: shrink towards the upper end's
                // opposite side and retry by bisection.
                b = x;
                x = 0.5 * (a + b);
                continue;
            }
        };
        if r.abs() <= tol {
            let mut q = *q0;
            q.0[i] = x;
            return Ok(Solved {
                q_star: q,
                y_final: r + target,
                evaluations: evals,
            });
        }
        if (r > 0.0) == (ra > 0.0) {
            a = x;
            ra = r;
        } else {
            b = x;
        }
        let newton = x - r / d;
        let slow = (2.0 * r).abs() > (dx_old * d).abs();
        dx_old = dx;
        if d == 0.0 || !(newton > a && newton < b) || slow {
            dx = 0.5 * (b - a);
            x = a + dx;
        } else {
            dx = r / d;
            x = newton;
        }
        if b - a <= 4.0 * f64::EPSILON * x.abs().max(1.0) {
            let left = eval(a).map(|(r, _)| r + target).unwrap_or(f64::NAN);
            let right = eval(b).map(|(r, _)| r + target).unwrap_or(f64::NAN);
            return Err(SolveForError::Discontinuous {
                vary,
                at: x,
                left,
                right,
            });
        }
    }
    let residual = eval(x).map(|(r, _)| r.abs()).unwrap_or(f64::INFINITY);
    Err(SolveForError::NoConvergence {
        residual,
        evaluations: evals,
    })
}

/// A scan sample: (x, f(x) - target, df/dx).
type Sample = (f64, f64, f64);

/// A bracket of the target: (x_a, f(x_a) - target, x_b, f(x_b) - target), x_a < x_b.
type Bracket = (f64, f64, f64, f64);

/// Refine an extremum of f (a maximum for `sign` = 1, a minimum for -1) that
/// the scan put at sample `at` = (x, r), between its neighbours `left` and
/// `right` (None where there is none or f failed): Brent's method on the
/// exact derivative, when it changes sign between them. Returns the first
/// bracket of the target (x_a, r_a, x_b, r_b with x_a < x_b) met on the way,
/// if any (every point evaluated is also noted by `eval` itself).
fn refine_extremum(
    eval: &mut impl FnMut(f64) -> Result<(f64, f64), ShotError>,
    left: Option<Sample>,
    right: Option<Sample>,
    sign: f64,
    at: (f64, f64),
) -> Option<Bracket> {
    let (Some((xa, ra, da)), Some((xb, rb, db))) = (left, right) else {
        return None;
    };
    // An interior extremum: sign * f' > 0 on the left, < 0 on the right.
    if !(sign * da > 0.0 && sign * db < 0.0) {
        return None;
    }
    let mut crossing = None;
    let base = at.1;
    let mut visit = |x: f64, r: f64| {
        if crossing.is_none() && (r > 0.0) != (base > 0.0) {
            // The target lies between the scan's extreme sample and x.
            crossing = Some(if x < at.0 {
                (x, r, at.0, base)
            } else {
                (at.0, base, x, r)
            });
        }
    };
    visit(xa, ra);
    visit(xb, rb);
    let xtol = 1e-12 * (xb - xa).abs().max(xa.abs().max(xb.abs()) * 1e-4);
    let x = crate::ode::event::brent(
        |x| match eval(x) {
            Ok((r, d)) => {
                visit(x, r);
                d
            }
            // A failing point: treat it as beyond the extremum on the
            // right, so that the bracket shrinks away from it.
            Err(_) => -sign,
        },
        xa,
        xb,
        da,
        db,
        xtol,
    );
    if let Ok((r, _)) = eval(x) {
        visit(x, r);
    }
    crossing
}

/// The values of f a search has evaluated: their number, the smallest, the
/// largest and the one closest to the target, each as (x, f(x)).
#[derive(Clone, Copy, Debug)]
struct Explored {
    count: usize,
    min: (f64, f64),
    max: (f64, f64),
    closest: (f64, f64),
}

impl Default for Explored {
    fn default() -> Self {
        Explored {
            count: 0,
            min: (f64::NAN, f64::INFINITY),
            max: (f64::NAN, f64::NEG_INFINITY),
            closest: (f64::NAN, f64::NAN),
        }
    }
}

impl Explored {
    /// Note f(x) = `f` (m) for target `target` (m). f is kept itself, never
    /// recovered from a residual (f - target + target loses f entirely when
    /// |target| >> |f|); of two values whose distances to the target round
    /// to the same number, the one on the target's side is the closer.
    fn note(&mut self, x: f64, f: f64, target: f64) {
        self.count += 1;
        if f < self.min.1 {
            self.min = (x, f);
        }
        if f > self.max.1 {
            self.max = (x, f);
        }
        let best = self.closest.1;
        let (d, d_best) = ((f - target).abs(), (best - target).abs());
        let towards = (f > best) == (target > best) && f != best;
        if best.is_nan() || d < d_best || (d == d_best && towards) {
            self.closest = (x, f);
        }
    }
}

/// Why a vector goal could not be solved for.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SolvePointError {
    /// The target is not finite, or the tolerance not finite and > 0.
    #[error("bad target or tolerance: the target must be finite and the tolerance finite and > 0")]
    BadInput,
    /// The components to vary are not m distinct components of the task.
    #[error("vary names {given} components but the goal has {m}: give {m} distinct components")]
    BadVary {
        /// How many were given (distinct).
        given: usize,
        /// The goal dimension.
        m: usize,
    },
    /// The starting point itself cannot be evaluated.
    #[error("the starting point cannot be evaluated: {0}")]
    Start(ShotError),
    /// No point reached the target within the tolerance: the closest found.
    #[error("{0}")]
    Unreachable(Box<Unreachable>),
}

/// The closest a solve got to an unreachable target.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{}", unreachable_message(.goals, .target, .closest, .vary, .at, *.evaluations))]
pub struct Unreachable {
    /// The goal components' names.
    pub goals: Vec<&'static str>,
    /// The target.
    pub target: Vec<f64>,
    /// The goal value closest to the target that was evaluated.
    pub closest: Vec<f64>,
    /// The components varied.
    pub vary: Vec<&'static str>,
    /// Their values at the closest point.
    pub at: Vec<f64>,
    /// Goal evaluations used.
    pub evaluations: usize,
}

fn unreachable_message(
    goals: &[&str],
    target: &[f64],
    closest: &[f64],
    vary: &[&str],
    at: &[f64],
    evaluations: usize,
) -> String {
    let list = |v: &[f64], d: usize| v.iter().map(|x| sig(*x, d)).collect::<Vec<_>>().join(", ");
    let dist = closest
        .iter()
        .zip(target)
        .map(|(a, b)| (a - b) * (a - b))
        .sum::<f64>()
        .sqrt();
    let at: Vec<String> = vary
        .iter()
        .zip(at)
        .map(|(n, v)| format!("{n} = {}", sig(*v, 9)))
        .collect();
    format!(
        "no {} varies to reach ({}) = ({}) m: the closest point found is ({}) m, {} m away, at {} ({evaluations} evaluations)",
        vary.join(", "),
        goals.join(", "),
        list(target, 7),
        list(closest, 7),
        sig(dist, 4),
        at.join(", ")
    )
}

/// A solved operating point of a vector goal.
#[derive(Clone, Debug, PartialEq)]
pub struct SolvedPoint<const N: usize, const M: usize> {
    /// q* (SI).
    pub q_star: [f64; N],
    /// g(q*).
    pub value: [f64; M],
    /// Goal evaluations used (each with its derivatives along `vary`).
    pub evaluations: usize,
}

/// Solve g(q) = `target` for task `T` by varying the m components `vary`
/// (positions in q) from `q0`, to |g(q*) - target| <= `tol` (Euclidean, in
/// the goal's units): Newton's method on the m x m system with the exact
/// derivatives along `vary`, safeguarded by a backtracking line search on
/// |g - target| (a step that fails or does not decrease it is halved, up
/// to 30 times); where the m x m Jacobian is singular the step is the
/// Gauss-Newton steepest descent. Every evaluated point is kept, and a
/// target no step gets closer to is [`SolvePointError::Unreachable`],
/// naming the closest point found.
pub fn solve_for_point<T: Goal<N, M>, const N: usize, const M: usize>(
    q0: &[f64; N],
    cfg: &TaskConfig<T>,
    target: &[f64; M],
    vary: &[usize; M],
    tol: f64,
) -> Result<SolvedPoint<N, M>, SolvePointError> {
    if !(target.iter().all(|v| v.is_finite()) && tol.is_finite() && tol > 0.0) {
        return Err(SolvePointError::BadInput);
    }
    let mut distinct = vary.to_vec();
    distinct.sort_unstable();
    distinct.dedup();
    if distinct.len() != M || distinct.iter().any(|&i| i >= N) {
        return Err(SolvePointError::BadVary {
            given: distinct.len(),
            m: M,
        });
    }
    let norm = |r: &[f64; M]| r.iter().map(|x| x * x).sum::<f64>().sqrt();
    let mut evaluations = 0usize;
    let mut eval = |q: &[f64; N]| {
        evaluations += 1;
        partials(q, cfg, vary).map(|(g, j)| {
            let r: [f64; M] = std::array::from_fn(|k| g[k] - target[k]);
            (g, r, j)
        })
    };
    let mut q = *q0;
    let (mut g, mut r, mut jac) = eval(&q).map_err(SolvePointError::Start)?;
    let mut best = (q, g, norm(&r));
    for _ in 0..50 {
        let res = norm(&r);
        if res <= tol {
            return Ok(SolvedPoint {
                q_star: q,
                value: g,
                evaluations,
            });
        }
        let minus_r = r.map(|x| -x);
        let step = linear_solve(&jac, &minus_r).unwrap_or_else(|| {
            // Steepest descent of |r|^2 / 2, scaled to the Gauss-Newton length.
            let jtr: [f64; M] = std::array::from_fn(|c| (0..M).map(|k| jac[k][c] * r[k]).sum());
            let jjtr: [f64; M] = std::array::from_fn(|k| (0..M).map(|c| jac[k][c] * jtr[c]).sum());
            let alpha =
                jtr.iter().map(|x| x * x).sum::<f64>() / jjtr.iter().map(|x| x * x).sum::<f64>();
            jtr.map(|x| -alpha * x)
        });
        let mut lambda = 1.0;
        let mut moved = false;
        for _ in 0..30 {
            let mut trial = q;
            for (c, &i) in vary.iter().enumerate() {
                trial[i] = q[i] + lambda * step[c];
            }
            if let Ok((gt, rt, jt)) = eval(&trial) {
                let rn = norm(&rt);
                if rn < best.2 {
                    best = (trial, gt, rn);
                }
                if rn <= (1.0 - 1e-4 * lambda) * res {
                    q = trial;
                    g = gt;
                    r = rt;
                    jac = jt;
                    moved = true;
                    break;
                }
            }
            lambda *= 0.5;
        }
        if !moved {
            break;
        }
    }
    if best.2 <= tol {
        return Ok(SolvedPoint {
            q_star: best.0,
            value: best.1,
            evaluations,
        });
    }
    let spec = T::SPEC;
    Err(SolvePointError::Unreachable(Box::new(Unreachable {
        goals: spec.goals.iter().map(|g| g.name).collect(),
        target: target.to_vec(),
        closest: best.1.to_vec(),
        vary: vary.iter().map(|&i| spec.components[i].name).collect(),
        at: vary.iter().map(|&i| best.0[i]).collect(),
        evaluations,
    })))
}

/// Solve A x = b (m x m) by Gaussian elimination with partial pivoting;
/// `None` if A is singular to rounding.
fn linear_solve<const M: usize>(a: &[[f64; M]; M], b: &[f64; M]) -> Option<[f64; M]> {
    let mut a = *a;
    let mut b = *b;
    let scale = a.iter().flatten().fold(0.0_f64, |m, x| m.max(x.abs()));
    if !(scale > 0.0 && scale.is_finite()) {
        return None;
    }
    for c in 0..M {
        let p = (c..M).max_by(|&i, &j| a[i][c].abs().total_cmp(&a[j][c].abs()))?;
        if a[p][c].abs() <= 1e-12 * scale {
            return None;
        }
        a.swap(c, p);
        b.swap(c, p);
        for i in c + 1..M {
            let f = a[i][c] / a[c][c];
            let pivot_row = a[c];
            for (x, p) in a[i][c..].iter_mut().zip(&pivot_row[c..]) {
                *x -= f * p;
            }
            b[i] -= f * b[c];
        }
    }
    let mut x = [0.0; M];
    for c in (0..M).rev() {
        let s: f64 = (c + 1..M).map(|j| a[c][j] * x[j]).sum();
        x[c] = (b[c] - s) / a[c][c];
    }
    Some(x)
}
