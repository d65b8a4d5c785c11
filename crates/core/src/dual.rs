//! Forward-mode dual numbers with `N` derivative directions, generic over the
//! inner scalar so that `Dual<Dual<f64, N>, N>` yields second derivatives.
//!
//! Stack-allocated (`[T; N]`), no heap, `Copy`: fit for the integrator's
//! fixed-size state.

use crate::scalar::Scalar;
use std::ops::{Add, AddAssign, Div, Mul, MulAssign, Neg, Sub, SubAssign};

/// A value `re` with derivative parts `eps[i]` = d(value)/d(x_i).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dual<T, const N: usize> {
    /// The value.
    pub re: T,
    /// Partial derivatives with respect to the `N` seeded directions.
    pub eps: [T; N],
}

impl<T: Scalar, const N: usize> Dual<T, N> {
    /// The `i`-th independent variable with value `x` (derivative part e_i).
    pub fn variable(x: T, i: usize) -> Self {
        let mut eps = [T::cst(0.0); N];
        eps[i] = T::cst(1.0);
        Dual { re: x, eps }
    }

    #[inline(always)]
    fn chain(self, f: T, df: T) -> Self {
        let mut eps = self.eps;
        for e in eps.iter_mut() {
            *e *= df;
        }
        Dual { re: f, eps }
    }
}

impl<T: Scalar, const N: usize> Add for Dual<T, N> {
    type Output = Self;
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        let mut eps = self.eps;
        for (e, oe) in eps.iter_mut().zip(o.eps) {
            *e += oe;
        }
        Dual {
            re: self.re + o.re,
            eps,
        }
    }
}

impl<T: Scalar, const N: usize> Sub for Dual<T, N> {
    type Output = Self;
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        let mut eps = self.eps;
        for (e, oe) in eps.iter_mut().zip(o.eps) {
            *e -= oe;
        }
        Dual {
            re: self.re - o.re,
            eps,
        }
    }
}

impl<T: Scalar, const N: usize> Mul for Dual<T, N> {
    type Output = Self;
    #[inline(always)]
    fn mul(self, o: Self) -> Self {
        let mut eps = self.eps;
        for (e, oe) in eps.iter_mut().zip(o.eps) {
            *e = *e * o.re + self.re * oe;
        }
        Dual {
            re: self.re * o.re,
            eps,
        }
    }
}

impl<T: Scalar, const N: usize> Div for Dual<T, N> {
    type Output = Self;
    #[inline(always)]
    fn div(self, o: Self) -> Self {
        // The real part is a true division, so that it equals the plain f64
        // quotient bit for bit (re * (1 / o) rounds twice and differs in the
        // last bit about 9 times in 10); the derivative parts may use the
        // reciprocal, since they only need to be accurate.
        let q = self.re / o.re;
        let inv = T::cst(1.0) / o.re;
        let mut eps = self.eps;
        for (e, oe) in eps.iter_mut().zip(o.eps) {
            *e = (*e - q * oe) * inv;
        }
        Dual { re: q, eps }
    }
}

impl<T: Scalar, const N: usize> Neg for Dual<T, N> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        let mut eps = self.eps;
        for e in eps.iter_mut() {
            *e = -*e;
        }
        Dual { re: -self.re, eps }
    }
}

impl<T: Scalar, const N: usize> Add<f64> for Dual<T, N> {
    type Output = Self;
    #[inline(always)]
    fn add(self, o: f64) -> Self {
        Dual {
            re: self.re + o,
            eps: self.eps,
        }
    }
}

impl<T: Scalar, const N: usize> Sub<f64> for Dual<T, N> {
    type Output = Self;
    #[inline(always)]
    fn sub(self, o: f64) -> Self {
        Dual {
            re: self.re - o,
            eps: self.eps,
        }
    }
}

impl<T: Scalar, const N: usize> Mul<f64> for Dual<T, N> {
    type Output = Self;
    #[inline(always)]
    fn mul(self, o: f64) -> Self {
        let mut eps = self.eps;
        for e in eps.iter_mut() {
            *e = *e * o;
        }
        Dual {
            re: self.re * o,
            eps,
        }
    }
}

impl<T: Scalar, const N: usize> Div<f64> for Dual<T, N> {
    type Output = Self;
    #[inline(always)]
    fn div(self, o: f64) -> Self {
        // Divide every part (not multiply by 1 / o): the real part must equal
        // the f64 quotient bit for bit.
        let mut eps = self.eps;
        for e in eps.iter_mut() {
            *e = *e / o;
        }
        Dual {
            re: self.re / o,
            eps,
        }
    }
}

impl<T: Scalar, const N: usize> AddAssign for Dual<T, N> {
    #[inline(always)]
    fn add_assign(&mut self, o: Self) {
        *self = *self + o;
    }
}

impl<T: Scalar, const N: usize> SubAssign for Dual<T, N> {
    #[inline(always)]
    fn sub_assign(&mut self, o: Self) {
        *self = *self - o;
    }
}

impl<T: Scalar, const N: usize> MulAssign for Dual<T, N> {
    #[inline(always)]
    fn mul_assign(&mut self, o: Self) {
        *self = *self * o;
    }
}

impl<T: Scalar, const N: usize> Scalar for Dual<T, N> {
    const HAS_DERIVATIVES: bool = true;

    #[inline(always)]
    fn cst(x: f64) -> Self {
        Dual {
            re: T::cst(x),
            eps: [T::cst(0.0); N],
        }
    }
    #[inline(always)]
    fn re(&self) -> f64 {
        self.re.re()
    }
    #[inline(always)]
    fn sin(self) -> Self {
        let (s, c) = self.re.sin_cos();
        self.chain(s, c)
    }
    #[inline(always)]
    fn cos(self) -> Self {
        let (s, c) = self.re.sin_cos();
        self.chain(c, -s)
    }
    #[inline(always)]
    fn sin_cos(self) -> (Self, Self) {
        let (s, c) = self.re.sin_cos();
        (self.chain(s, c), self.chain(c, -s))
    }
    #[inline(always)]
    /// Square root. At an argument of exactly 0 the derivative 1/(2 sqrt x)
    /// is +inf: a derivative part that is exactly 0 (the argument does not
    /// move in that direction) stays 0, and a non-zero part a becomes
    /// a * inf = +-inf (the one-sided derivative from x > 0), never
    /// 0 * inf = NaN. With nested duals the rule applies to whole inner
    /// values, so zero parts inside a non-zero inner value still meet
    /// 0 * inf. A negative argument gives NaN throughout, as f64 does.
    fn sqrt(self) -> Self {
        let r = self.re.sqrt();
        let df = T::cst(0.5) / r;
        if r.re() == 0.0 {
            let zero = T::cst(0.0);
            let mut eps = self.eps;
            for e in eps.iter_mut() {
                if *e != zero {
                    *e *= df;
                }
            }
            return Dual { re: r, eps };
        }
        self.chain(r, df)
    }
    #[inline(always)]
    fn atan2(self, x: Self) -> Self {
        // d atan2(y, x) = (x dy - y dx) / (x^2 + y^2)
        let r2 = self.re * self.re + x.re * x.re;
        let mut eps = self.eps;
        for (e, xe) in eps.iter_mut().zip(x.eps) {
            *e = (x.re * *e - self.re * xe) / r2;
        }
        Dual {
            re: self.re.atan2(x.re),
            eps,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    type D2 = Dual<f64, 2>;

    fn f<S: Scalar>(x: S, y: S) -> S {
        (x * y).sin() + (x / y).sqrt() * y.cos() - y.atan2(x) * 3.0
    }

    #[test]
    fn derivatives_match_closed_form() {
        let (x, y) = (0.7_f64, 1.3_f64);
        let v = f(D2::variable(x, 0), D2::variable(y, 1));
        assert!((v.re - f(x, y)).abs() < 1e-15);
        let dfdx = y * (x * y).cos() + 0.5 / (x * y).sqrt() * y.cos() + 3.0 * y / (x * x + y * y);
        let dfdy = x * (x * y).cos()
            - 0.5 * x.sqrt() * y.powf(-1.5) * y.cos()
            - (x / y).sqrt() * y.sin()
            - 3.0 * x / (x * x + y * y);
        assert!((v.eps[0] - dfdx).abs() < 1e-13, "{} vs {}", v.eps[0], dfdx);
        assert!((v.eps[1] - dfdy).abs() < 1e-13, "{} vs {}", v.eps[1], dfdy);
    }

    #[test]
    fn division_real_part_is_the_f64_quotient_bit_for_bit() {
        // re * (1 / o) differs from re / o in the last bit for most pairs;
        // the dual's real part must be the plain quotient.
        let mut x = 0.123_456_789_f64;
        let mut differ = 0;
        for _ in 0..200 {
            x = (x * 3.7 + 0.31).fract() + 0.5;
            let y = (x * 7.3 + 0.17).fract() + 0.25;
            if x * (1.0 / y) != x / y {
                differ += 1;
            }
            let d = D2::variable(x, 0) / D2::variable(y, 1);
            assert_eq!(d.re.to_bits(), (x / y).to_bits(), "{x} / {y}");
            assert!((d.eps[0] - 1.0 / y).abs() <= 1e-15 / y);
            assert!((d.eps[1] + x / (y * y)).abs() <= 1e-15 * x / (y * y));
            let c = D2::variable(x, 0) / y;
            assert_eq!(c.re.to_bits(), (x / y).to_bits());
            assert_eq!(c.eps[0].to_bits(), (1.0 / y).to_bits());
        }
        // The probes do exercise the case where the two roundings differ.
        assert!(differ > 50, "only {differ} of 200 probes round differently");
    }

    #[test]
    fn sqrt_at_zero_has_no_nan_derivative() {
        let z = Dual::<f64, 3> {
            re: 0.0,
            eps: [2.0, 0.0, -1.0],
        }
        .sqrt();
        assert_eq!(z.re, 0.0);
        assert_eq!(z.eps, [f64::INFINITY, 0.0, f64::NEG_INFINITY]);
        // Away from 0 the ordinary chain rule: d sqrt(x) = dx / (2 sqrt(x)).
        let w = D2::variable(4.0, 1).sqrt();
        assert_eq!((w.re, w.eps), (2.0, [0.0, 0.25]));
        // A constant zero has an all-zero derivative.
        assert_eq!(D2::cst(0.0).sqrt().eps, [0.0, 0.0]);
    }

    #[test]
    fn nested_duals_give_second_derivatives() {
        // g(x, y) = sin(x) * y^2: g_xy = 2 y cos(x), g_xx = -sin(x) y^2.
        type DD = Dual<Dual<f64, 2>, 2>;
        let (x, y) = (0.4_f64, 2.0_f64);
        let xv = DD {
            re: Dual::variable(x, 0),
            eps: [Dual::cst(1.0), Dual::cst(0.0)],
        };
        let yv = DD {
            re: Dual::variable(y, 1),
            eps: [Dual::cst(0.0), Dual::cst(1.0)],
        };
        let g = xv.sin() * yv * yv;
        assert!((g.eps[0].eps[1] - 2.0 * y * x.cos()).abs() < 1e-14);
        assert!((g.eps[1].eps[0] - 2.0 * y * x.cos()).abs() < 1e-14);
        assert!((g.eps[0].eps[0] + x.sin() * y * y).abs() < 1e-14);
        assert!((g.eps[1].eps[1] - 2.0 * x.sin()).abs() < 1e-14);
    }
}
