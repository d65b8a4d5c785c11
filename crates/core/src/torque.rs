//! Joint moments: the one place where a control scheme enters the dynamics.
//!
//! A [`TorqueLaw`] maps (time, state) to the joint moments (M_O, M_A) in the
//! thesis's convention (eqs 13-14): M_O acts at the shoulder between ground
//! and link 1, M_A at the elbow between links 1 and 2, both counted positive
//! when they *oppose* a positive joint displacement, so the generalized forces
//! on (th1, th2) are Q1 = -M_O + M_A, Q2 = -M_A. Impedance control (springs
//! and dampers) is [`Impedance`]; predictive control (prescribed torque time
//! series, the thesis's future work) is another law, not another model:
//! [`crate::drive`] has the predictive and hybrid laws of a joint plan.

use crate::arm::State;
use crate::lanes::Real;

/// A joint-moment law (M_O, M_A), N m.
pub trait TorqueLaw<S: Real> {
    /// Joint moments at time t (s) and state y. The time is of the law's
    /// own number type, so that the SIMD lanes of [`crate::batch`] evaluate
    /// each lane at its own time (a law that ignores time, as
    /// [`Impedance`], computes the same bits whatever it is given).
    fn moments(&self, t: S, y: &State<S>) -> (S, S);
}

/// Torsional springs and dampers at both joints (eqs 13-14):
/// M_O = kappa_O (th1 - theta_O0) + c_O w1,
/// M_A = kappa_A (th2 - th1 - theta_A0) + c_A (w2 - w1).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Impedance<S> {
    /// Shoulder stiffness, N m/rad.
    pub kappa_o: S,
    /// Shoulder damping, N m s/rad.
    pub c_o: S,
    /// Elbow stiffness, N m/rad.
    pub kappa_a: S,
    /// Elbow damping, N m s/rad.
    pub c_a: S,
    /// Shoulder rest angle (absolute), rad.
    pub theta_o0: S,
    /// Elbow rest angle (relative, th2 - th1), rad.
    pub theta_a0: S,
}

impl<S: Real> TorqueLaw<S> for Impedance<S> {
    #[inline(always)]
    fn moments(&self, _t: S, y: &State<S>) -> (S, S) {
        let mo = self.kappa_o * (y[0] - self.theta_o0) + self.c_o * y[1];
        let ma = self.kappa_a * (y[2] - y[0] - self.theta_a0) + self.c_a * (y[3] - y[1]);
        (mo, ma)
    }
}

impl<S: Real> Impedance<S> {
    /// Spring potential energy 1/2 kO (th1 - thO0)^2 + 1/2 kA (th2 - th1 - thA0)^2, J.
    pub fn spring_energy(&self, y: &State<S>) -> S {
        let a = y[0] - self.theta_o0;
        let b = y[2] - y[0] - self.theta_a0;
        (self.kappa_o * a * a + self.kappa_a * b * b) * 0.5
    }
}

/// No joint moments: the free double pendulum (for conservation tests).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ZeroTorque;

impl<S: Real> TorqueLaw<S> for ZeroTorque {
    #[inline(always)]
    fn moments(&self, _t: S, _y: &State<S>) -> (S, S) {
        (S::from_f64(0.0), S::from_f64(0.0))
    }
}
