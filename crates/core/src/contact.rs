//! Finding the plane task's contact: the first time the mallet's disc
//! (centre B, radius r_m) touches the puck's (centre P0, radius r_p) while
//! approaching it, located exactly on each step's dense output.
//!
//! The gap function is G(t) = |P0 - B(t)|^2 - R^2 with R = r_m + r_p and
//! B = L (sin th1 + sin th2, cos th1 + cos th2); the mallet starts clear of
//! the puck (G(0) > 0), so the contact is the first x of a step's fraction
//! at which G <= 0 (falling). On a step, th1 and th2 are polynomials of
//! degree 7 in x ([`angle_polynomials`]). [`ContactGap::first_contact_within`]
//! bounds G on a piece of the step without sampling it: the Bernstein
//! coefficients of each angle bound its range, [`Interval::sin_cos`] bounds
//! their sines and cosines, and interval arithmetic bounds G, both
//! directly and in the mean-value form G(c) + G'(piece) (piece - c) (the
//! Bernstein coefficients of the angles' derivatives bound G'), whose
//! overestimate shrinks with the square of the piece. A piece whose bound
//! is above 0 by a rounding margin holds no contact; one on which G' < 0
//! holds at most one crossing, located by Brent's method; one on which
//! G' > 0 can only touch at its start; any other piece is halved (de
//! Casteljau), left half first. So a graze however narrow is found, and a
//! near miss is excluded, at the cost of a few pieces per level of
//! resolution.
//!
//! Invariant: the search work is bounded as the line task's strike search
//! is ([`crate::strike::MAX_PIECES`] a step, the shot's
//! [`SearchBudget`]); a step it cannot decide within that, or whose
//! polynomials are not finite, ends the shot with a typed error.

use crate::interval::Interval;
use crate::lanes::Lane;
use crate::ode::event::brent;
use crate::ode::{DenseStep, Direction, Event, Flow, Observer, SolveError, StepView};
use crate::scalar::Scalar;
use crate::sincos::sin_cos;
use crate::strike::{Exit, SearchBudget, BERNSTEIN, DIVERGENCE_LIMIT, MAX_PIECES};

/// Largest subdivision depth (pieces of 2^-40 of a step), as the strike
/// search's.
const MAX_DEPTH: u32 = 40;

/// Relative margin of the batched integrator's screen ([`clear_of_contact`]
/// on the lanes' own bound of the angles).
pub(crate) const LANE_CLEARANCE: f64 = 1e-9;

/// Relative margin of the same test as the exact search's first piece: ten
/// times smaller, so that a step the lanes' screen skips is one the exact
/// search excludes at its first piece, whatever the rounding of the two
/// bounds of the angles (~1e-15 of them).
const EXACT_CLEARANCE: f64 = 1e-10;

/// Is the mallet clear of the puck over a whole step? Each link's end moves
/// at most its length times its angle's change (a chord is shorter than its
/// arc), so B stays within L (D1 + D2) of B(0), D_i the largest change of
/// th_i over the step, bounded by the range `hull` = (lo1, hi1, lo2, hi2)
/// of the angles from their values `th0` at the start. True if
/// |P0 - B(0)|^2 > (R + L (D1 + D2))^2 (1 + margin): no contact on the
/// step. Lane-wise (any [`Lane`], `f64` for one shot).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(crate) fn clear_of_contact<V: Lane>(
    length: f64,
    px: V,
    py: V,
    reach: V,
    th0: [V; 2],
    hull: [V; 4],
    margin: f64,
) -> V::Mask {
    let (s1, c1) = th0[0].sin_cos();
    let (s2, c2) = th0[1].sin_cos();
    let dx = px - (s1 + s2) * length;
    let dy = py - (c1 + c2) * length;
    let d2 = dx * dx + dy * dy;
    let m1 = (hull[1] - th0[0]).max(th0[0] - hull[0]);
    let m2 = (hull[3] - th0[1]).max(th0[1] - hull[2]);
    let r = reach + (m1 + m2) * length;
    (r * r * (1.0 + margin)).lt(d2)
}

/// The contact geometry of one shot: the puck's centre, the contact
/// distance and the link length.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactGap {
    /// The puck's centre P0 (x, y), m.
    pub p: [f64; 2],
    /// The contact distance R = r_m + r_p, m.
    pub reach: f64,
    /// The link length L, m.
    pub length: f64,
}

/// Power-basis coefficients (in the step fraction x) of th1(x) and th2(x)
/// on a step's dense output.
pub fn angle_polynomials(dense: &DenseStep<f64, 4>) -> ([f64; 8], [f64; 8]) {
    let f = dense.coefficients();
    let poly = |c: usize| -> [f64; 8] {
        // y0 + x (F0 + (1-x)(F1 + x(F2 + (1-x)(F3 + x(F4 + (1-x)(F5 + x F6)))))).
        let mut p = [0.0; 8];
        p[0] = f[6][c];
        for (deg, r) in (0..6).rev().enumerate() {
            let mut q = [0.0; 8];
            for i in 0..=deg {
                if r % 2 == 1 {
                    q[i + 1] = p[i];
                } else {
                    q[i] += p[i];
                    q[i + 1] -= p[i];
                }
            }
            q[0] += f[r][c];
            p = q;
        }
        let mut a = [0.0; 8];
        a[0] = dense.y0[c];
        a[1..8].copy_from_slice(&p[..7]);
        a
    };
    (poly(0), poly(2))
}

/// Bernstein coefficients of a degree-7 polynomial on [0, 1].
fn bernstein(a: &[f64; 8]) -> [f64; 8] {
    let mut b = [0.0; 8];
    for (i, bi) in b.iter_mut().enumerate() {
        for j in 0..=i {
            *bi += BERNSTEIN[i][j] * a[j];
        }
    }
    b
}

/// Halve Bernstein coefficients at the midpoint (de Casteljau).
fn halve(b: &[f64; 8]) -> ([f64; 8], [f64; 8]) {
    let mut left = [0.0; 8];
    let mut right = *b;
    for (i, l) in left.iter_mut().enumerate() {
        *l = right[0];
        for j in 0..7 - i {
            right[j] = (right[j] + right[j + 1]) * 0.5;
        }
    }
    (left, right)
}

/// Value of a power-basis polynomial by Horner's rule.
fn eval(a: &[f64; 8], x: f64) -> f64 {
    a.iter().rev().fold(0.0, |acc, &c| acc * x + c)
}

/// The search ran out of pieces.
#[derive(Clone, Copy, Debug)]
struct Undecided;

impl ContactGap {
    /// G at the angles (th1, th2), m^2.
    pub fn gap_at(&self, th1: f64, th2: f64) -> f64 {
        let (s1, c1) = sin_cos(th1);
        let (s2, c2) = sin_cos(th2);
        let dx = self.p[0] - (s1 + s2) * self.length;
        let dy = self.p[1] - (c1 + c2) * self.length;
        dx * dx + dy * dy - self.reach * self.reach
    }

    /// The rounding margin of G's bounds, m^2: a piece is excluded only if
    /// its lower bound exceeds this.
    fn margin(&self, a1: &[f64; 8], a2: &[f64; 8]) -> f64 {
        let l = self.length;
        let scale = (self.p[0].abs() + self.p[1].abs() + 2.0 * l + self.reach).powi(2);
        let angles: f64 = a1.iter().chain(a2).map(|v| v.abs()).sum();
        // The angles' own rounding moves B by L |d theta|.
        256.0
            * f64::EPSILON
            * (scale + 4.0 * l * angles * (self.p[0].abs() + self.p[1].abs() + 2.0 * l))
    }

    /// The first step fraction x in [0, 1] at which G(x) <= 0 on the step
    /// whose angles have power coefficients `a1`, `a2`, located to `xtol`
    /// (at or just past the crossing), examining at most `max_pieces`
    /// pieces (module documentation), and the number of pieces examined.
    pub fn first_contact_within(
        &self,
        a1: &[f64; 8],
        a2: &[f64; 8],
        xtol: f64,
        max_pieces: u32,
    ) -> (Exit, u32) {
        let total: f64 =
            a1.iter().chain(a2).map(|v| v.abs()).sum::<f64>() + self.p[0].abs() + self.p[1].abs();
        if !total.is_finite() {
            return (Exit::NonFinite, 0);
        }
        let g = |x: f64| self.gap_at(eval(a1, x), eval(a2, x));
        if g(0.0) <= 0.0 {
            // Already touching at the step's start (rounding between steps).
            return (Exit::At(0.0), 0);
        }
        let (b1, b2) = (bernstein(a1), bernstein(a2));
        let (h1, h2) = (Interval::hull(&b1), Interval::hull(&b2));
        let hull = [h1.lo, h1.hi, h2.lo, h2.hi];
        let (px, py) = (self.p[0], self.p[1]);
        if clear_of_contact(
            self.length,
            px,
            py,
            self.reach,
            [a1[0], a2[0]],
            hull,
            EXACT_CLEARANCE,
        ) {
            return (Exit::Stays, 1);
        }
        let margin = self.margin(a1, a2);
        let mut pieces = 0;
        let r = self.search(
            &g,
            &b1,
            &b2,
            0.0,
            1.0,
            0,
            (margin, max_pieces),
            xtol,
            &mut pieces,
        );
        let exit = match r {
            Ok(Some(x)) => Exit::At(x),
            Ok(None) => Exit::Stays,
            Err(Undecided) => Exit::Undecided,
        };
        (exit, pieces)
    }

    /// Bounds of G and of dG/dx (x the step fraction) over a piece of width
    /// `w` with angle Bernstein coefficients `b1`, `b2`; the centre value is
    /// `g_mid`.
    fn bounds(&self, b1: &[f64; 8], b2: &[f64; 8], w: f64, g_mid: f64) -> (f64, Interval) {
        let l = self.length;
        let (t1, t2) = (Interval::hull(b1), Interval::hull(b2));
        let ((s1, c1), (s2, c2)) = (t1.sin_cos(), t2.sin_cos());
        // P - B.
        let dx = (s1 + s2).scale(-l).shift(self.p[0]);
        let dy = (c1 + c2).scale(-l).shift(self.p[1]);
        let natural = (dx.sq() + dy.sq()).shift(-self.reach * self.reach);
        // dth/dx from the derivative's Bernstein coefficients 7 (b_{j+1} - b_j) / w.
        let deriv = |b: &[f64; 8]| {
            let d: [f64; 7] = std::array::from_fn(|j| 7.0 * (b[j + 1] - b[j]) / w);
            Interval::hull(&d)
        };
        let (d1, d2) = (deriv(b1), deriv(b2));
        // B' = L (c1 d1 + c2 d2, -(s1 d1 + s2 d2)); G' = -2 (P - B) . B'.
        let bx = (c1 * d1 + c2 * d2).scale(l);
        let by = (s1 * d1 + s2 * d2).scale(-l);
        let slope = (dx * bx + dy * by).scale(-2.0);
        // Mean-value form over [c - w/2, c + w/2].
        let spread = slope * Interval::new(-0.5 * w, 0.5 * w);
        let lower = natural.lo.max(g_mid + spread.lo);
        (lower, slope)
    }

    #[allow(clippy::too_many_arguments)]
    fn search(
        &self,
        g: &impl Fn(f64) -> f64,
        b1: &[f64; 8],
        b2: &[f64; 8],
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
        let (lower, slope) = self.bounds(b1, b2, w, g(x0 + 0.5 * w));
        // (The centre value is exact arithmetic on the dense output; its own
        // rounding is within the margin.)
        if lower > margin {
            return Ok(None);
        }
        let x1 = x0 + w;
        let falling = slope.hi < 0.0;
        let rising = slope.lo > 0.0;
        if falling || rising || depth == MAX_DEPTH {
            let (ga, gb) = (g(x0), g(x1));
            return Ok(if ga <= 0.0 {
                Some(x0)
            } else if gb <= 0.0 && !rising {
                Some(brent(g, x0, x1, ga, gb, xtol))
            } else {
                None
            });
        }
        let ((l1, r1), (l2, r2)) = (halve(b1), halve(b2));
        let half = w * 0.5;
        let limit = (margin, max_pieces);
        match self.search(g, &l1, &l2, x0, half, depth + 1, limit, xtol, pieces)? {
            Some(x) => Ok(Some(x)),
            None => self.search(g, &r1, &r2, x0 + half, half, depth + 1, limit, xtol, pieces),
        }
    }

    /// [`ContactGap::first_contact_within`] on one step's dense output
    /// within what is left of the shot's budget, which it spends.
    pub fn search_step(
        &self,
        budget: &mut SearchBudget,
        dense: &DenseStep<f64, 4>,
        xtol: f64,
    ) -> Exit {
        let (a1, a2) = angle_polynomials(dense);
        let limit = MAX_PIECES.min(budget.subdivisions.saturating_add(1));
        let (exit, pieces) = self.first_contact_within(&a1, &a2, xtol, limit);
        budget.subdivisions -= pieces.saturating_sub(1).min(budget.subdivisions);
        exit
    }
}

/// The contact as an exact event of the integrator: G falling through 0.
#[derive(Clone, Debug)]
pub(crate) struct ContactEvent {
    pub gap: ContactGap,
    /// The shot's search budget.
    pub budget: std::cell::Cell<SearchBudget>,
}

impl Event<4> for ContactEvent {
    const EXACT: bool = true;
    fn value(&self, _t: f64, y: &[f64; 4]) -> f64 {
        self.gap.gap_at(y[0], y[2])
    }
    fn direction(&self) -> Direction {
        Direction::Falling
    }
    fn first_crossing(
        &self,
        dense: &DenseStep<f64, 4>,
        xtol: f64,
    ) -> Result<Option<f64>, SolveError> {
        let mut budget = self.budget.get();
        let exit = self.gap.search_step(&mut budget, dense, xtol);
        self.budget.set(budget);
        exit.at(dense.t0)
    }
}

/// Watches every step of a plane shot: the closest approach |P0 - B| at
/// step ends, and divergence.
#[derive(Clone, Copy, Debug)]
pub(crate) struct ContactGuard {
    pub gap: ContactGap,
    /// Smallest |P0 - B|^2 at step ends, m^2.
    pub nearest: f64,
    /// Time at which the state blew up.
    pub diverged_at: Option<f64>,
}

impl<S: Scalar> Observer<S, 4> for ContactGuard {
    const WANTS_DENSE: bool = false;
    fn step(&mut self, step: &StepView<'_, S, 4>) -> Flow {
        if step
            .y1
            .iter()
            .any(|v| !v.re().is_finite() || v.re().abs() >= DIVERGENCE_LIMIT)
        {
            self.diverged_at = Some(step.t1);
            return Flow::Stop;
        }
        let d2 =
            self.gap.gap_at(step.y1[0].re(), step.y1[2].re()) + self.gap.reach * self.gap.reach;
        if d2 < self.nearest {
            self.nearest = d2;
        }
        Flow::Continue
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A step on which th1 and th2 move linearly from `a` to `b`.
    fn linear(a: [f64; 2], b: [f64; 2]) -> ([f64; 8], [f64; 8]) {
        let mut p1 = [0.0; 8];
        let mut p2 = [0.0; 8];
        p1[0] = a[0];
        p1[1] = b[0] - a[0];
        p2[0] = a[1];
        p2[1] = b[1] - a[1];
        (p1, p2)
    }

    #[test]
    fn a_graze_narrower_than_a_twentieth_of_the_step_is_found_and_a_near_miss_is_not() {
        // A rigid rotation (th1 - th2 fixed) sweeps B along a circle of
        // radius rho about O; a puck at distance rho + R - depth from O is
        // touched, over a fraction of the step of about
        // 2 sqrt(2 R depth) / (rho dth), only near the middle of the step.
        let l = 1.0;
        let d = 1.2_f64; // th1 - th2
        let rho = (2.0 * l * l * (1.0 + d.cos())).sqrt();
        let reach = 0.08;
        let sweep = 1.0; // rad over the step
                         // B's direction angle (clockwise from +y) is th1 - d/2.
        let mid = 0.3 + 0.5 * sweep;
        let dir = [mid.sin(), mid.cos()];
        for (depth, touches) in [(1e-5, true), (1e-9, true), (-1e-9, false), (-1e-6, false)] {
            let dist = rho + reach - depth;
            let gap = ContactGap {
                p: [dist * dir[0], dist * dir[1]],
                reach,
                length: l,
            };
            let (a1, a2) = linear(
                [0.3 + d / 2.0, 0.3 - d / 2.0],
                [0.3 + sweep + d / 2.0, 0.3 + sweep - d / 2.0],
            );
            // Sampling at 4 interior points (and the ends) misses it.
            let sampled = (0..=5).any(|k| {
                let x = k as f64 / 5.0;
                gap.gap_at(eval(&a1, x), eval(&a2, x)) <= 0.0
            });
            assert!(!sampled);
            let (exit, pieces) = gap.first_contact_within(&a1, &a2, 1e-15, MAX_PIECES);
            match (exit, touches) {
                (Exit::At(x), true) => {
                    let width = 2.0 * (2.0 * reach * depth).sqrt() / (rho * sweep);
                    assert!(width < 0.05, "graze width {width}");
                    assert!((x - 0.5).abs() < width, "x = {x}");
                    let gx = gap.gap_at(eval(&a1, x), eval(&a2, x));
                    assert!(gx <= 0.0, "G(x) = {gx}");
                }
                (Exit::Stays, false) => {}
                other => panic!("depth {depth}: {other:?} after {pieces} pieces"),
            }
            assert!(pieces < 400, "{pieces} pieces");
        }
    }

    #[test]
    fn the_first_of_two_contacts_is_taken() {
        // B sweeps past the puck twice (a full turn and more): the first.
        let l = 1.0;
        let d = 1.0_f64;
        let rho = (2.0 * l * l * (1.0 + d.cos())).sqrt();
        let gap = ContactGap {
            p: [0.0, rho + 0.05],
            reach: 0.08,
            length: l,
        };
        // th1 - d/2 from -1 to 2 pi + 1: passes 0 (B on +y) twice.
        let (a1, a2) = linear(
            [-1.0 + d / 2.0, -1.0 - d / 2.0],
            [7.3 + d / 2.0, 7.3 - d / 2.0],
        );
        let (exit, _) = gap.first_contact_within(&a1, &a2, 1e-15, MAX_PIECES);
        let Exit::At(x) = exit else {
            panic!("{exit:?}")
        };
        let angle = -1.0 + 8.3 * x;
        assert!(angle < 0.0 && angle > -0.2, "{angle}");
    }
}
