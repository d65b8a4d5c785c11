//! Finding the strike: the first time the mallet reaches the puck's distance
//! r_P from O going outward, either exactly (event location) or, for the
//! thesis model, at the nearest sample of the thesis's output grid.
//!
//! Invariant: the search work is bounded. The exact search
//! ([`StrikeGap::first_exit`]) examines at most [`MAX_PIECES`] pieces of a
//! step (each a fixed number of operations, plus one Brent location of at
//! most 200 iterations for the piece that holds the crossing), and the
//! steps of one shot together at most [`MAX_SHOT_SUBDIVISIONS`] pieces
//! beyond their first ([`SearchBudget`]); a step it cannot decide within
//! that budget, or whose polynomial is not finite, ends the shot with a
//! typed error instead of being searched further. The grid rule evaluates
//! each grid sample once per shot.

use crate::arm::{Arm, State};
use crate::ode::event::brent;
use crate::ode::{DenseStep, Direction, Event, Flow, Observer, SolveError, StepView};
use crate::scalar::Scalar;

/// How the strike instant is chosen.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StrikeRule {
    /// The exact crossing |r_B| = r_P (rising), located on the dense output.
    Exact,
    /// The sample of the thesis's output grid t_k = k T/(n-1) nearest to the
    /// first outward crossing (argmin of ||r_B(t_k)| - r_P|; README, "The two models").
    GridNearest,
}

/// |r_B|^2 - r_P^2 = 2 L^2 (1 + cos(th1 - th2)) - r_P^2, rising, located
/// exactly on every step (see [`StrikeGap`]).
#[derive(Clone, Debug)]
pub(crate) struct StrikeEvent {
    pub two_l2: f64,
    pub r_p2: f64,
    /// The gap of d = th1 - th2 that the shot starts in.
    pub gap: StrikeGap,
    /// The shot's search budget ([`SearchBudget`]).
    pub budget: std::cell::Cell<SearchBudget>,
}

impl Event<4> for StrikeEvent {
    const EXACT: bool = true;
    #[inline(always)]
    fn value(&self, _t: f64, y: &[f64; 4]) -> f64 {
        self.two_l2 * (1.0 + (y[0] - y[2]).cos()) - self.r_p2
    }
    fn direction(&self) -> Direction {
        Direction::Rising
    }
    fn first_crossing(
        &self,
        dense: &DenseStep<f64, 4>,
        xtol: f64,
    ) -> Result<Option<f64>, SolveError> {
        let mut budget = self.budget.get();
        let exit = budget.search(&self.gap, &d_polynomial(dense), xtol);
        self.budget.set(budget);
        exit.at(dense.t0)
    }
}

/// The values of d = th1 - th2 at which the mallet is short of the puck.
///
/// With two links of length L, |r_B|^2 = 2 L^2 (1 + cos d) = 4 L^2
/// cos^2(d/2), so |r_B| < r_P exactly when d lies in one of the open gaps
/// (2 pi k + d*, 2 pi (k+1) - d*), d* = 2 acos(r_P / (2 L)) in (0, pi).
/// A shot starts inside one gap; its strike is the first time d leaves it.
/// Over one step d's dense output is a polynomial of degree 7 in the step
/// fraction, so whether it leaves the gap inside the step is decided from
/// the polynomial itself ([`StrikeGap::first_exit`]), not from samples.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StrikeGap {
    /// Lower end of the gap, rad.
    pub lo: f64,
    /// Upper end of the gap, rad.
    pub hi: f64,
}

/// Largest subdivision depth of the Bernstein search (pieces of 2^-40 of a
/// step; at that width the polynomial is within rounding of the threshold).
const MAX_DEPTH: u32 = 40;

/// Most pieces [`StrikeGap::first_exit`] examines on one step.
///
/// Resolving a crossing or a near miss takes about two pieces per level,
/// down to the depth that separates it from the gap's edge (about 23 levels
/// for a miss by the rounding margin), for each of the at most 7 turns and
/// crossings of a degree-7 polynomial: a few hundred at the very worst. The
/// most any step needs, measured (`examples/ranges.rs pieces`), is 1 on the
/// 2.3e7 steps of 2,000 random shots over the accepted ranges (the same on
/// the shipped experiments) and 15 on 10^6 adversarial polynomials within
/// a few ulps to 1e-12 of the gap's edge. Only a polynomial that stays
/// within rounding of the edge over a stretch of the step, or one that is
/// not finite (c_O = 1e150 and above did that, before damping was bounded),
/// makes the number of pieces grow like 2^depth: such a step was searched
/// for hours. A piece costs ~50-100 ns.
pub const MAX_PIECES: u32 = 1024;

/// Most pieces beyond the first of each step that the searches of one shot
/// examine together (the first piece of a step is its Bernstein bound,
/// which the batched integrator screens without a search). With
/// [`MAX_PIECES`] it bounds the search work of a shot to ~0.5 ms whatever
/// its steps; a shot that needs more ends as undecided (`solver_failure`).
pub const MAX_SHOT_SUBDIVISIONS: u32 = 4 * MAX_PIECES;

/// What is left of one shot's search work (see [`MAX_SHOT_SUBDIVISIONS`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SearchBudget {
    /// Pieces beyond the first of each step still allowed.
    pub subdivisions: u32,
}

impl Default for SearchBudget {
    fn default() -> Self {
        SearchBudget {
            subdivisions: MAX_SHOT_SUBDIVISIONS,
        }
    }
}

impl SearchBudget {
    /// [`StrikeGap::first_exit`] on one step within what is left of the
    /// shot's budget, which it spends.
    pub fn search(&mut self, gap: &StrikeGap, a: &[f64; 8], xtol: f64) -> Exit {
        let limit = MAX_PIECES.min(self.subdivisions.saturating_add(1));
        let (exit, pieces) = gap.first_exit_within(a, xtol, limit);
        self.subdivisions -= pieces.saturating_sub(1).min(self.subdivisions);
        exit
    }
}

/// What the strike search decides about one step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Exit {
    /// d stays inside the gap over the whole step.
    Stays,
    /// d leaves the gap at this step fraction (at or just past the crossing).
    At(f64),
    /// A coefficient of d's polynomial (or their sum) is not finite.
    NonFinite,
    /// The pieces allowed ([`MAX_PIECES`], or what is left of the shot's
    /// [`MAX_SHOT_SUBDIVISIONS`]) did not decide it.
    Undecided,
}

impl Exit {
    /// The integrator's view of the decision for the step starting at `t0` (s).
    pub fn at(self, t0: f64) -> Result<Option<f64>, SolveError> {
        match self {
            Exit::Stays => Ok(None),
            Exit::At(x) => Ok(Some(x)),
            Exit::NonFinite => Err(SolveError::NonFinite { t: t0 }),
            Exit::Undecided => Err(SolveError::UndecidedEvent { t: t0 }),
        }
    }
}

/// BERNSTEIN[i][j] = C(i, j) / C(7, j): Bernstein coefficient i of a degree-7
/// polynomial is sum_j BERNSTEIN[i][j] a_j from its power coefficients a.
pub(crate) const BERNSTEIN: [[f64; 8]; 8] = {
    let binom = [
        [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [1.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [1.0, 2.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [1.0, 3.0, 3.0, 1.0, 0.0, 0.0, 0.0, 0.0],
        [1.0, 4.0, 6.0, 4.0, 1.0, 0.0, 0.0, 0.0],
        [1.0, 5.0, 10.0, 10.0, 5.0, 1.0, 0.0, 0.0],
        [1.0, 6.0, 15.0, 20.0, 15.0, 6.0, 1.0, 0.0],
        [1.0, 7.0, 21.0, 35.0, 35.0, 21.0, 7.0, 1.0],
    ];
    let mut m = [[0.0; 8]; 8];
    let mut i = 0;
    while i < 8 {
        let mut j = 0;
        while j <= i {
            m[i][j] = binom[i][j] / binom[7][j];
            j += 1;
        }
        i += 1;
    }
    m
};

/// Power-basis coefficients (in the step fraction x) of d(x) = th1(x) -
/// th2(x) on a step's dense output.
pub fn d_polynomial(dense: &DenseStep<f64, 4>) -> [f64; 8] {
    let f = dense.coefficients();
    let fd = |r: usize| f[r][0] - f[r][2];
    // Nested form y0 + x (F0 + (1-x)(F1 + x(F2 + (1-x)(F3 + x(F4 + (1-x)(F5 + x F6))))));
    // p holds the inner polynomial, lowest power first.
    let mut p = [0.0; 8];
    p[0] = fd(6);
    for (deg, r) in (0..6).rev().enumerate() {
        let mut q = [0.0; 8];
        for i in 0..=deg {
            if r % 2 == 1 {
                // F_r + x p
                q[i + 1] = p[i];
            } else {
                // F_r + (1 - x) p
                q[i] += p[i];
                q[i + 1] -= p[i];
            }
        }
        q[0] += fd(r);
        p = q;
    }
    let y0 = dense.y0;
    let mut a = [0.0; 8];
    a[0] = y0[0] - y0[2];
    a[1..8].copy_from_slice(&p[..7]);
    a
}

impl StrikeGap {
    /// The gap around d0 = th1(0) - th2(0) for an arm of link length L (m)
    /// and a puck at r_P (m), 0 < r_P < 2 L; `None` if the mallet does not
    /// start short of the puck.
    pub fn new(length: f64, r_p: f64, d0: f64) -> Option<StrikeGap> {
        let d_star = 2.0 * crate::atan::acos(r_p / (2.0 * length));
        let k = ((d0 - d_star) / std::f64::consts::TAU).floor();
        let lo = k * std::f64::consts::TAU + d_star;
        let hi = (k + 1.0) * std::f64::consts::TAU - d_star;
        (lo < d0 && d0 < hi).then_some(StrikeGap { lo, hi })
    }

    /// The first step fraction x in [0, 1] at which the polynomial d(x)
    /// (power coefficients `a`) leaves the gap, located to `xtol` (at or
    /// just past the crossing) ([`Exit::At`]), or [`Exit::Stays`] if it
    /// stays inside.
    ///
    /// Bernstein coefficients bound a polynomial's range on an interval; a
    /// piece whose coefficients lie inside the gap (with a margin for
    /// rounding) is excluded, a piece with a monotone control polygon
    /// crosses at most once and is bracketed for Brent's method, any other
    /// piece is halved (de Casteljau), left half first. At most
    /// [`MAX_PIECES`] pieces are examined ([`Exit::Undecided`] beyond), and
    /// a polynomial that is not finite is not searched ([`Exit::NonFinite`]).
    pub fn first_exit(&self, a: &[f64; 8], xtol: f64) -> Exit {
        self.first_exit_counted(a, xtol).0
    }

    /// [`StrikeGap::first_exit`] and the number of pieces it examined.
    pub fn first_exit_counted(&self, a: &[f64; 8], xtol: f64) -> (Exit, u32) {
        self.first_exit_within(a, xtol, MAX_PIECES)
    }

    /// [`StrikeGap::first_exit_counted`] examining at most `max_pieces`
    /// pieces ([`Exit::Undecided`] beyond).
    pub fn first_exit_within(&self, a: &[f64; 8], xtol: f64, max_pieces: u32) -> (Exit, u32) {
        let scale: f64 = a.iter().map(|v| v.abs()).sum::<f64>() + self.lo.abs().max(self.hi.abs());
        if !scale.is_finite() {
            return (Exit::NonFinite, 0);
        }
        if a[0] <= self.lo || a[0] >= self.hi {
            // Already outside at the step's start (rounding between steps).
            return (Exit::At(0.0), 0);
        }
        let mut b = [0.0; 8];
        for (i, bi) in b.iter_mut().enumerate() {
            for j in 0..=i {
                *bi += BERNSTEIN[i][j] * a[j];
            }
        }
        let margin = 64.0 * f64::EPSILON * scale;
        let mut pieces = 0;
        let limit = (margin, max_pieces);
        let exit = match self.search(a, &b, 0.0, 1.0, 0, limit, xtol, &mut pieces) {
            Ok(Some(x)) => Exit::At(x),
            Ok(None) => Exit::Stays,
            Err(Undecided) => Exit::Undecided,
        };
        (exit, pieces)
    }

    /// Value of d(x) by Horner's rule.
    fn eval(a: &[f64; 8], x: f64) -> f64 {
        a.iter().rev().fold(0.0, |acc, &c| acc * x + c)
    }

    /// The first exit on the piece [x0, x0 + w] with Bernstein coefficients
    /// `b`, excluding pieces inside the gap by `margin`; `Err` once `pieces`
    /// (the pieces examined so far on this step) reaches `max_pieces`.
    #[allow(clippy::too_many_arguments)]
    fn search(
        &self,
        a: &[f64; 8],
        b: &[f64; 8],
        x0: f64,
        w: f64,
        depth: u32,
        (margin, max_pieces): (f64, u32),
        xtol: f64,
        pieces: &mut u32,
    ) -> Result<Option<f64>, Undecided> {
        if *pieces >= max_pieces {
            return Err(Undecided);
        }
        *pieces += 1;
        let (mn, mx) = b
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &v| {
                (l.min(v), h.max(v))
            });
        if mn > self.lo + margin && mx < self.hi - margin {
            return Ok(None);
        }
        let up = b.windows(2).all(|p| p[1] >= p[0]);
        let down = b.windows(2).all(|p| p[1] <= p[0]);
        if up || down || depth == MAX_DEPTH {
            let x1 = x0 + w;
            // g >= 0 outside the gap on the side the piece heads to.
            let g = |x: f64| {
                let d = Self::eval(a, x);
                if up || (!down && b[7] >= b[0]) {
                    d - self.hi
                } else {
                    self.lo - d
                }
            };
            let (ga, gb) = (g(x0), g(x1));
            return Ok(if ga >= 0.0 {
                Some(x0)
            } else if gb >= 0.0 {
                Some(brent(g, x0, x1, ga, gb, xtol))
            } else {
                None
            });
        }
        // de Casteljau at the midpoint.
        let mut left = [0.0; 8];
        let mut right = *b;
        for (i, l) in left.iter_mut().enumerate() {
            *l = right[0];
            for j in 0..7 - i {
                right[j] = (right[j] + right[j + 1]) * 0.5;
            }
        }
        let half = w * 0.5;
        let limit = (margin, max_pieces);
        match self.search(a, &left, x0, half, depth + 1, limit, xtol, pieces)? {
            Some(x) => Ok(Some(x)),
            None => self.search(a, &right, x0 + half, half, depth + 1, limit, xtol, pieces),
        }
    }
}

/// The search ran out of [`MAX_PIECES`].
#[derive(Clone, Copy, Debug)]
struct Undecided;

/// A state magnitude beyond which the arm is declared diverged (rad or rad/s).
pub(crate) const DIVERGENCE_LIMIT: f64 = 1e8;

fn diverged<S: Scalar>(y: &State<S>) -> bool {
    y.iter()
        .any(|v| !v.re().is_finite() || v.re().abs() >= DIVERGENCE_LIMIT)
}

/// Watches every step: records the largest reach and stops on divergence.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Guard {
    /// Largest cos(th1 - th2) at step ends.
    pub max_cos: f64,
    /// Time at which the state blew up.
    pub diverged_at: Option<f64>,
}

impl<S: Scalar> Observer<S, 4> for Guard {
    const WANTS_DENSE: bool = false;
    #[inline(always)]
    fn step(&mut self, step: &StepView<'_, S, 4>) -> Flow {
        if diverged(step.y1) {
            self.diverged_at = Some(step.t1);
            return Flow::Stop;
        }
        let c = (step.y1[0].re() - step.y1[2].re()).cos();
        if c > self.max_cos {
            self.max_cos = c;
        }
        Flow::Continue
    }
}

/// Samples the dense output on the thesis's grid and stops at the first
/// outward crossing of r_P, keeping the nearer of the two bracketing samples.
pub(crate) struct GridStrike<S> {
    pub arm: Arm,
    pub r_p: f64,
    pub dt: f64,
    pub next_k: u64,
    pub last_k: u64,
    /// Previous sample: (t_k, |r_B| - r_P, state).
    pub prev: (f64, f64, State<S>),
    /// The chosen sample (t_k, state).
    pub found: Option<(f64, State<S>)>,
    pub max_reach: f64,
    pub diverged_at: Option<f64>,
}

impl<S: Scalar> GridStrike<S> {
    pub fn new(arm: Arm, r_p: f64, dt: f64, last_k: u64, y0: &State<S>) -> Self {
        let r0 = arm.reach_sq(y0).re().sqrt();
        GridStrike {
            arm,
            r_p,
            dt,
            next_k: 1,
            last_k,
            prev: (0.0, r0 - r_p, *y0),
            found: None,
            max_reach: r0,
            diverged_at: None,
        }
    }
}

impl<S: Scalar> Observer<S, 4> for GridStrike<S> {
    const WANTS_DENSE: bool = true;
    fn step(&mut self, step: &StepView<'_, S, 4>) -> Flow {
        if diverged(step.y1) {
            self.diverged_at = Some(step.t1);
            return Flow::Stop;
        }
        let Some(dense) = step.dense else {
            return Flow::Continue;
        };
        while self.next_k <= self.last_k {
            let tk = self.next_k as f64 * self.dt;
            if tk > step.t1 {
                break;
            }
            let y = dense.eval(tk);
            let r = self.arm.reach_sq(&y).re().sqrt();
            self.max_reach = self.max_reach.max(r);
            let h = r - self.r_p;
            self.next_k += 1;
            let (tp, hp, yp) = self.prev;
            if hp < 0.0 && h >= 0.0 {
                // MATLAB's argmin keeps the first of equal values.
                self.found = Some(if hp.abs() <= h.abs() {
                    (tp, yp)
                } else {
                    (tk, y)
                });
                return Flow::Stop;
            }
            self.prev = (tk, h, y);
        }
        Flow::Continue
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_search_that_never_excludes_stops_at_its_piece_budget() {
        // The failure mode behind c_O = 1e150 and above: with a NaN margin
        // no piece is ever excluded and no control polygon is monotone, so
        // the search used to visit all 2^40 pieces of the step. The budget
        // stops it at exactly `max_pieces`.
        let gap = StrikeGap::new(1.0, 0.4466, std::f64::consts::PI).unwrap();
        let a = [3.0, 1.0, -3.0, 2.0, 0.5, -0.5, 0.1, 0.0];
        let mut b = [0.0; 8];
        for (i, bi) in b.iter_mut().enumerate() {
            for j in 0..=i {
                *bi += BERNSTEIN[i][j] * a[j];
            }
        }
        let nan = [f64::NAN; 8];
        for (coef, max_pieces) in [(&b, 17), (&nan, MAX_PIECES)] {
            let mut pieces = 0;
            let r = gap.search(
                &a,
                coef,
                0.0,
                1.0,
                0,
                (f64::NAN, max_pieces),
                1e-14,
                &mut pieces,
            );
            assert!(r.is_err(), "{r:?}");
            assert_eq!(pieces, max_pieces);
        }
    }
}
