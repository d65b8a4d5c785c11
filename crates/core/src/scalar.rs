//! The number type the dynamics and the integrator are generic over.
//!
//! `f64` is the plain, fast path; [`crate::dual::Dual`] carries forward-mode
//! derivatives through the very same code (nested duals give second
//! derivatives). Step-size control, event detection and every branch use only
//! the real part [`Scalar::re`], so a dual solve takes exactly the step
//! sequence of the plain solve and its derivative parts are the derivatives of
//! that discrete solution.
//!
//! `f64`'s sine, cosine and arctangent are [`crate::sincos::sin_cos`] and
//! [`crate::atan::atan2`] (IEEE operations only, the same bits on every
//! machine), not the platform library's.

use std::fmt::Debug;
use std::ops::{Add, AddAssign, Div, Mul, MulAssign, Neg, Sub, SubAssign};

/// A real number, possibly carrying derivative parts.
pub trait Scalar:
    Copy
    + Debug
    + PartialEq
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + Add<f64, Output = Self>
    + Sub<f64, Output = Self>
    + Mul<f64, Output = Self>
    + Div<f64, Output = Self>
    + AddAssign
    + SubAssign
    + MulAssign
    + Send
    + Sync
    + 'static
{
    /// True if the type carries derivative parts (so that derivative-only
    /// corrections, such as the event-time correction, are worth doing).
    const HAS_DERIVATIVES: bool;

    /// A constant (all derivative parts zero).
    fn cst(x: f64) -> Self;
    /// The real (value) part.
    fn re(&self) -> f64;
    /// Sine (argument in rad).
    fn sin(self) -> Self;
    /// Cosine (argument in rad).
    fn cos(self) -> Self;
    /// Sine and cosine together.
    fn sin_cos(self) -> (Self, Self);
    /// Square root.
    fn sqrt(self) -> Self;
    /// Four-quadrant arctangent of `self / x`, rad.
    fn atan2(self, x: Self) -> Self;
    /// Square.
    fn sq(self) -> Self {
        self * self
    }
}

impl Scalar for f64 {
    const HAS_DERIVATIVES: bool = false;

    #[inline(always)]
    fn cst(x: f64) -> Self {
        x
    }
    #[inline(always)]
    fn re(&self) -> f64 {
        *self
    }
    #[inline(always)]
    fn sin(self) -> Self {
        crate::sincos::sin_cos(self).0
    }
    #[inline(always)]
    fn cos(self) -> Self {
        crate::sincos::sin_cos(self).1
    }
    #[inline(always)]
    fn sin_cos(self) -> (Self, Self) {
        crate::sincos::sin_cos(self)
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
    #[inline(always)]
    fn atan2(self, x: Self) -> Self {
        crate::atan::atan2(self, x)
    }
}
