//! Event functions with SciPy `solve_ivp` semantics (direction, terminal) and
//! the bracketed root finder that locates them on the dense output.

use super::dop853::DenseStep;
use super::solve::SolveError;

/// Which sign changes of an event function count (SciPy's `direction`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Direction {
    /// From negative to non-negative (g increasing through 0).
    Rising,
    /// From positive to non-positive (g decreasing through 0).
    Falling,
    /// Either of the above.
    Either,
}

impl Direction {
    /// Does the change from `ga` to `gb` count as a crossing?
    #[inline(always)]
    pub fn crosses(self, ga: f64, gb: f64) -> bool {
        let up = ga < 0.0 && gb >= 0.0;
        let down = ga > 0.0 && gb <= 0.0;
        match self {
            Direction::Rising => up,
            Direction::Falling => down,
            Direction::Either => up || down,
        }
    }
}

/// A scalar event function g(t, y) whose zeros the integrator locates.
///
/// It is evaluated on real parts only, so a dual-number solve finds the same
/// event time as the plain solve.
pub trait Event<const N: usize> {
    /// False only for [`NoEvent`]: lets the solver compile the event checks out.
    const ACTIVE: bool = true;
    /// True if [`Event::first_crossing`] decides exactly, from each step's
    /// dense output, whether and where the event occurs in the step. False
    /// (the default): the solver screens `value` at the step ends and at
    /// `Dop853::interior_checks` interior points, and a crossing that goes
    /// across and back between two of them is missed.
    const EXACT: bool = false;
    /// The event function's value at time t (s) and state y.
    fn value(&self, t: f64, y: &[f64; N]) -> f64;
    /// For an exact event: the first step fraction x in [0, 1] at which the
    /// event occurs on the dense output `dense` (real parts), located to
    /// `xtol` (a fraction of the step) at or just past the crossing; `None`
    /// if it does not occur in the step. An error ends the solve (a dense
    /// output that is not finite, or a search that cannot decide within its
    /// bounded work). Unused when `EXACT` is false.
    fn first_crossing(
        &self,
        _dense: &DenseStep<f64, N>,
        _xtol: f64,
    ) -> Result<Option<f64>, SolveError> {
        Ok(None)
    }
    /// Which crossings count.
    fn direction(&self) -> Direction {
        Direction::Either
    }
    /// Stop the integration at the first counted crossing?
    fn terminal(&self) -> bool {
        true
    }
}

/// The absence of an event.
#[derive(Clone, Copy, Debug, Default)]
pub struct NoEvent;

impl<const N: usize> Event<N> for NoEvent {
    const ACTIVE: bool = false;
    fn value(&self, _t: f64, _y: &[f64; N]) -> f64 {
        1.0
    }
}

/// Brent's method (Brent 1973, `zero`) for a root of `g` in [a, b] where
/// g(a) and g(b) have opposite signs (or one is zero). Converges to within
/// `xtol` + 4 eps |x|. Returns the end of the final bracket on the side where
/// g has the sign of g(b), so the returned point is at or just past the root
/// in the direction of the crossing.
pub fn brent<G: FnMut(f64) -> f64>(mut g: G, a: f64, b: f64, ga: f64, gb: f64, xtol: f64) -> f64 {
    if ga == 0.0 {
        return a;
    }
    if gb == 0.0 {
        return b;
    }
    // (xa, fa) and (xb, fb) always bracket; xb is the best estimate.
    let (mut xa, mut fa, mut xb, mut fb) = (a, ga, b, gb);
    let (mut xc, mut fc) = (xa, fa);
    let mut d = xb - xa;
    let mut e = d;
    for _ in 0..200 {
        if (fb > 0.0) == (fc > 0.0) {
            xc = xa;
            fc = fa;
            d = xb - xa;
            e = d;
        }
        if fc.abs() < fb.abs() {
            xa = xb;
            xb = xc;
            xc = xa;
            fa = fb;
            fb = fc;
            fc = fa;
        }
        let tol = 2.0 * f64::EPSILON * xb.abs() + 0.5 * xtol;
        let m = 0.5 * (xc - xb);
        if m.abs() <= tol || fb == 0.0 {
            break;
        }
        if e.abs() >= tol && fa.abs() > fb.abs() {
            let s = fb / fa;
            let (mut p, mut q);
            if xa == xc {
                p = 2.0 * m * s;
                q = 1.0 - s;
            } else {
                let qa = fa / fc;
                let r = fb / fc;
                p = s * (2.0 * m * qa * (qa - r) - (xb - xa) * (r - 1.0));
                q = (qa - 1.0) * (r - 1.0) * (s - 1.0);
            }
            if p > 0.0 {
                q = -q;
            } else {
                p = -p;
            }
            if 2.0 * p < (3.0 * m * q - (tol * q).abs()).min((e * q).abs()) {
                e = d;
                d = p / q;
            } else {
                d = m;
                e = m;
            }
        } else {
            d = m;
            e = m;
        }
        xa = xb;
        fa = fb;
        xb += if d.abs() > tol { d } else { tol.copysign(m) };
        fb = g(xb);
    }
    // Report the bracket end whose sign matches g(b): at or past the crossing.
    if fb == 0.0 || (fb > 0.0) == (gb > 0.0) {
        xb
    } else {
        xc
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn brent_finds_roots_to_tolerance() {
        let root = brent(|x| x * x - 2.0, 0.0, 2.0, -2.0, 2.0, 1e-15);
        assert!((root - 2f64.sqrt()).abs() < 1e-15);
        let root = brent(|x: f64| x.cos() - x, 0.0, 1.0, 1.0, 1f64.cos() - 1.0, 1e-14);
        assert!((root - 0.739_085_133_215_160_6).abs() < 1e-14);
        // A root at the bracket end is returned exactly.
        assert_eq!(brent(|x| x - 1.0, 0.0, 1.0, -1.0, 0.0, 1e-14), 1.0);
    }

    #[test]
    fn brent_result_lies_past_the_crossing() {
        // Rising crossing of x^3 - 0.3 at 0.3^(1/3): result has g >= 0.
        let g = |x: f64| x * x * x - 0.3;
        let r = brent(g, 0.0, 1.0, g(0.0), g(1.0), 1e-14);
        assert!(g(r) >= 0.0);
        assert!((r - 0.3f64.cbrt()).abs() < 2e-14);
    }

    #[test]
    fn direction_filters() {
        assert!(Direction::Rising.crosses(-1.0, 0.0));
        assert!(!Direction::Rising.crosses(0.0, 1.0));
        assert!(!Direction::Rising.crosses(1.0, -1.0));
        assert!(Direction::Falling.crosses(1.0, -1.0));
        assert!(Direction::Either.crosses(1.0, -1.0) && Direction::Either.crosses(-1.0, 1.0));
    }
}
