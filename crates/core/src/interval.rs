//! Closed intervals of reals with the operations the contact search bounds
//! its gap function with (sum, difference, product, square, sine and
//! cosine).
//!
//! Invariant: for x in a and y in b, x op y lies in a op b up to the
//! rounding of the endpoints' own arithmetic (a few ulps of the operands'
//! magnitudes); the search that uses them excludes a piece only with a
//! margin that covers that rounding ([`crate::contact`]). sin and cos are
//! [`crate::sincos`] at the ends, widened by [`TRIG_SLACK`], and the
//! extrema inside are found exactly from the multiples of pi/2.

use crate::sincos::sin_cos;
use std::f64::consts::{FRAC_PI_2, TAU};

/// Widening of a sine or cosine bound for the rounding of sin_cos and of
/// the extremum test (the own sin and cos are within 1 ulp).
pub const TRIG_SLACK: f64 = 4.0 * f64::EPSILON;

/// The interval [lo, hi].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Interval {
    /// Lower end.
    pub lo: f64,
    /// Upper end.
    pub hi: f64,
}

impl Interval {
    /// [lo, hi] (lo <= hi).
    pub fn new(lo: f64, hi: f64) -> Interval {
        Interval { lo, hi }
    }

    /// The hull of some values.
    pub fn hull(values: &[f64]) -> Interval {
        let (lo, hi) = values
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &v| {
                (l.min(v), h.max(v))
            });
        Interval { lo, hi }
    }

    /// a + c for a number c.
    pub fn shift(self, c: f64) -> Interval {
        Interval::new(self.lo + c, self.hi + c)
    }

    /// c a for a number c.
    pub fn scale(self, c: f64) -> Interval {
        if c >= 0.0 {
            Interval::new(self.lo * c, self.hi * c)
        } else {
            Interval::new(self.hi * c, self.lo * c)
        }
    }

    /// a^2 (>= 0).
    pub fn sq(self) -> Interval {
        let (a, b) = (self.lo * self.lo, self.hi * self.hi);
        if self.lo <= 0.0 && self.hi >= 0.0 {
            Interval::new(0.0, a.max(b))
        } else {
            Interval::new(a.min(b), a.max(b))
        }
    }

    /// The sine and cosine of every angle in [lo, hi] (rad).
    pub fn sin_cos(self) -> (Interval, Interval) {
        let whole = Interval::new(-1.0, 1.0);
        let width = self.hi - self.lo;
        if width.is_nan() || width >= TAU {
            return (whole, whole);
        }
        let (sa, ca) = sin_cos(self.lo);
        let (sb, cb) = sin_cos(self.hi);
        // An extremum of sin at pi/2 + k pi, of cos at k pi, inside [lo, hi]:
        // k from the rounded quarter turns, checked on both neighbours.
        let has = |offset: f64, period_k: i64| -> bool {
            // Is offset + 2 pi j (+ pi if period_k odd) in [lo, hi] for some j?
            let shift = offset + std::f64::consts::PI * period_k as f64;
            let j = ((self.lo - shift) / TAU).ceil();
            shift + TAU * j <= self.hi
        };
        let widen = |lo: f64, hi: f64| Interval::new(lo - TRIG_SLACK, hi + TRIG_SLACK);
        let s = widen(
            if has(-FRAC_PI_2, 0) { -1.0 } else { sa.min(sb) },
            if has(FRAC_PI_2, 0) { 1.0 } else { sa.max(sb) },
        );
        let c = widen(
            if has(0.0, 1) { -1.0 } else { ca.min(cb) },
            if has(0.0, 0) { 1.0 } else { ca.max(cb) },
        );
        (s, c)
    }
}

impl std::ops::Add for Interval {
    type Output = Interval;
    /// a + b.
    fn add(self, o: Interval) -> Interval {
        Interval::new(self.lo + o.lo, self.hi + o.hi)
    }
}

impl std::ops::Sub for Interval {
    type Output = Interval;
    /// a - b.
    fn sub(self, o: Interval) -> Interval {
        Interval::new(self.lo - o.hi, self.hi - o.lo)
    }
}

impl std::ops::Mul for Interval {
    type Output = Interval;
    /// a b.
    fn mul(self, o: Interval) -> Interval {
        Interval::hull(&[
            self.lo * o.lo,
            self.lo * o.hi,
            self.hi * o.lo,
            self.hi * o.hi,
        ])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sine_and_cosine_bounds_hold_their_values() {
        let mut s = 3u64;
        let mut u = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        for _ in 0..20_000 {
            let lo = 40.0 * u() - 20.0;
            let w = 7.0 * u() * u();
            let iv = Interval::new(lo, lo + w);
            let (si, ci) = iv.sin_cos();
            for k in 0..=16 {
                let x = lo + w * k as f64 / 16.0;
                let (sx, cx) = (x.sin(), x.cos());
                assert!(si.lo <= sx && sx <= si.hi, "sin {x} in {iv:?}: {si:?}");
                assert!(ci.lo <= cx && cx <= ci.hi, "cos {x} in {iv:?}: {ci:?}");
            }
            // Not wider than needed by more than the slack where no
            // extremum lies inside.
            if w < 1e-3 {
                assert!(si.hi - si.lo <= w + 1e-12 && ci.hi - ci.lo <= w + 1e-12);
            }
        }
    }

    #[test]
    fn products_and_squares_hold_their_values() {
        let a = Interval::new(-2.0, 3.0);
        let b = Interval::new(-1.0, 0.5);
        assert_eq!(a * b, Interval::new(-3.0, 2.0));
        assert_eq!(a.sq(), Interval::new(0.0, 9.0));
        assert_eq!(Interval::new(-3.0, -2.0).sq(), Interval::new(4.0, 9.0));
        assert_eq!(a - b, Interval::new(-2.5, 4.0));
        assert_eq!(a.scale(-2.0), Interval::new(-6.0, 4.0));
    }
}
