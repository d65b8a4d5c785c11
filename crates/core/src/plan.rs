//! A joint plan: the motion a predictive or hybrid controller intends, in
//! the *joint* angles theta_O = th1 (shoulder, absolute) and theta_A =
//! th2 - th1 (elbow, relative).
//!
//! Per joint a quintic on [0, t_f] from rest at the start angle to the
//! final angle and rate with no acceleration at either end:
//!
//! ```text
//! theta(0) = theta_start, theta'(0) = 0,   theta''(0) = 0,
//! theta(t_f) = theta_f,   theta'(t_f) = omega_f, theta''(t_f) = 0,
//! ```
//!
//! and for t >= t_f the constant-velocity continuation theta_f + omega_f
//! (t - t_f). With s = t / t_f and Delta = theta_f - theta_start,
//!
//! ```text
//! theta(t) = theta_start + Delta p(s) + omega_f t_f h(s),
//! p(s) = 10 s^3 - 15 s^4 + 6 s^5,   h(s) = -4 s^3 + 7 s^4 - 3 s^5,
//! ```
//!
//! (p carries the displacement: p(0) = 0, p(1) = 1, p' = p'' = 0 at both
//! ends; h the final rate: h(0..1) = 0, h'(1) = 1, h'' = 0 at both ends
//! and h'(0) = 0.)
//!
//! Invariant: the plan's angle, rate and acceleration are continuous at
//! t_f; its jerk is not, so t_f is a breakpoint of any right-hand side that
//! follows the plan ([`crate::batch::Batched::next_breakpoint`]). The plan
//! is generic over [`Real`]: dual numbers carry derivatives with respect to
//! theta_f, omega_f and t_f, and SIMD lanes each evaluate their own plan
//! at their own time (the piece is chosen per lane by [`Real::if_lt`]).

use crate::lanes::Real;

/// A joint plan (module documentation). Index 0 is the shoulder
/// (theta_O), index 1 the elbow (theta_A = th2 - th1).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plan<S> {
    /// Joint angles at t = 0 (the problem's initial state), rad.
    pub start: [f64; 2],
    /// Joint angles at t_f, rad.
    pub theta_f: [S; 2],
    /// Joint rates at t_f (and after), rad/s.
    pub omega_f: [S; 2],
    /// End of the quintic, s (> 0).
    pub t_f: S,
}

/// The plan at one time: joint angles, rates and accelerations.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlanPoint<S> {
    /// Joint angles (theta_O, theta_A), rad.
    pub theta: [S; 2],
    /// Joint rates, rad/s.
    pub omega: [S; 2],
    /// Joint accelerations, rad/s^2.
    pub alpha: [S; 2],
}

impl<S: Real> PlanPoint<S> {
    /// The absolute link angles (th1, th2), rates (w1, w2) and
    /// accelerations of this point: th1 = theta_O, th2 = theta_O +
    /// theta_A, and likewise for the rates and accelerations.
    #[inline(always)]
    pub fn absolute(&self) -> ([S; 2], [S; 2], [S; 2]) {
        let abs = |v: [S; 2]| [v[0], v[0] + v[1]];
        (abs(self.theta), abs(self.omega), abs(self.alpha))
    }
}

/// The joint angles (theta_O, theta_A) of an arm state `[th1, w1, th2,
/// w2]`, and their rates.
#[inline(always)]
pub fn joint_angles<S: Real>(y: &[S; 4]) -> ([S; 2], [S; 2]) {
    ([y[0], y[2] - y[0]], [y[1], y[3] - y[1]])
}

impl<S: Real> Plan<S> {
    /// The plan at time `t` (s): the quintic before t_f, the
    /// constant-velocity continuation from t_f on.
    #[inline(always)]
    pub fn at(&self, t: S) -> PlanPoint<S> {
        let tf = self.t_f;
        let s = t / tf;
        // The two shape polynomials and their s-derivatives (Horner).
        let s2 = s * s;
        let s3 = s2 * s;
        let p = s3 * ((s * 6.0 - 15.0) * s + 10.0);
        let dp = s2 * ((s * 30.0 - 60.0) * s + 30.0);
        let ddp = s * ((s * 120.0 - 180.0) * s + 60.0);
        let h = s3 * ((s * -3.0 + 7.0) * s - 4.0);
        let dh = s2 * ((s * -15.0 + 28.0) * s - 12.0);
        let ddh = s * ((s * -60.0 + 84.0) * s - 24.0);
        let after = t - tf;
        let zero = S::from_f64(0.0);
        let mut out = PlanPoint {
            theta: [zero; 2],
            omega: [zero; 2],
            alpha: [zero; 2],
        };
        for j in 0..2 {
            let (th_f, w_f) = (self.theta_f[j], self.omega_f[j]);
            let delta = th_f - self.start[j];
            let th_q = delta * p + w_f * tf * h + self.start[j];
            let w_q = delta * dp / tf + w_f * dh;
            let a_q = delta * ddp / (tf * tf) + w_f * ddh / tf;
            let th_l = th_f + w_f * after;
            out.theta[j] = t.if_lt(tf, th_q, th_l);
            out.omega[j] = t.if_lt(tf, w_q, w_f);
            out.alpha[j] = t.if_lt(tf, a_q, zero);
        }
        out
    }
}

impl<S: crate::scalar::Scalar> Plan<S> {
    /// The joint jerks theta''' just before t_f (real parts), rad/s^3:
    /// 60 Delta / t_f^3 - 36 omega_f / t_f^2 (p'''(1) = 60, h'''(1) = -36).
    /// After t_f the jerk is 0: this is the jump at the breakpoint.
    pub fn end_jerk(&self) -> [f64; 2] {
        let tf = self.t_f.re();
        std::array::from_fn(|j| {
            let delta = self.theta_f[j].re() - self.start[j];
            60.0 * delta / (tf * tf * tf) - 36.0 * self.omega_f[j].re() / (tf * tf)
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn boundary_conditions_hold() {
        let plan = Plan {
            start: [1.5, -3.0],
            theta_f: [0.4, -1.0],
            omega_f: [-2.0, 5.0],
            t_f: 0.7,
        };
        let a = plan.at(0.0);
        assert_eq!(a.theta, [1.5, -3.0]);
        assert_eq!((a.omega, a.alpha), ([0.0; 2], [0.0; 2]));
        let below = plan.at(0.7 * (1.0 - 1e-15));
        let above = plan.at(0.7);
        for j in 0..2 {
            assert!((below.theta[j] - plan.theta_f[j]).abs() < 1e-12);
            assert!((below.omega[j] - plan.omega_f[j]).abs() < 1e-12);
            assert!(below.alpha[j].abs() < 1e-11);
            assert_eq!(above.theta[j], plan.theta_f[j]);
            assert_eq!(above.omega[j], plan.omega_f[j]);
            assert_eq!(above.alpha[j], 0.0);
        }
        // The jerk before t_f by differences of the acceleration.
        let (a, b) = (plan.at(0.7 - 2e-6), plan.at(0.7 - 1e-6));
        for j in 0..2 {
            let jerk = (b.alpha[j] - a.alpha[j]) / 1e-6;
            assert!(
                (jerk - plan.end_jerk()[j]).abs() < 1e-4 * jerk.abs(),
                "{jerk}"
            );
        }
        let late = plan.at(1.7);
        assert!((late.theta[0] - (0.4 - 2.0)).abs() < 1e-15);
        // Rate and acceleration are the derivatives of the angle.
        let (t, e) = (0.31, 1e-6);
        let (m, p, c) = (plan.at(t - e), plan.at(t + e), plan.at(t));
        for j in 0..2 {
            assert!(((p.theta[j] - m.theta[j]) / (2.0 * e) - c.omega[j]).abs() < 1e-7);
            assert!(((p.omega[j] - m.omega[j]) / (2.0 * e) - c.alpha[j]).abs() < 1e-6);
        }
    }
}
