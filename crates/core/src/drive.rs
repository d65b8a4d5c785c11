//! The predictive and hybrid joint-moment laws: a joint plan
//! ([`crate::plan`]) turned into moments by the arm's internal model.
//!
//! Predictive: the moments are the inverse dynamics of the plan under the
//! internal model (links `model.arm`, a point mass `model.load` at B,
//! [`crate::load::inverse_dynamics`]), evaluated on the plan's own angles,
//! rates and accelerations (feed-forward: the measured state does not
//! enter). Hybrid adds impedance about the plan, in the convention of
//! [`crate::torque::Impedance`] (a positive moment opposes a positive
//! joint displacement, so both terms restore):
//!
//! ```text
//! M_O += kappa_O (theta_O - theta_O,plan) + c_O (omega_O - omega_O,plan),
//! M_A += kappa_A (theta_A - theta_A,plan) + c_A (omega_A - omega_A,plan),
//! ```
//!
//! theta_O = th1 and theta_A = th2 - th1 of the measured state.
//!
//! Invariant: with the internal model equal to the true arm (no hidden
//! load), the predictive law makes the true arm's accelerations the plan's,
//! so a shot follows its plan to the integrator's tolerance (the
//! acceptance test `tests/schemes.rs`).

use crate::arm::{Arm, State};
use crate::lanes::Real;
use crate::load::inverse_dynamics;
use crate::plan::{joint_angles, Plan};
use crate::scheme::PlanScheme;
use crate::torque::TorqueLaw;

/// What the controller believes the arm is.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct InternalModel {
    /// The links (`None`: the true arm's, [`crate::goal::Problem::arm`]).
    pub arm: Option<Arm>,
    /// The point mass at B the controller allows for, kg (default 0).
    pub load: f64,
}

/// The hybrid law's impedance about the plan.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Gains<S> {
    /// Shoulder stiffness, N m/rad.
    pub kappa_o: S,
    /// Shoulder damping, N m s/rad.
    pub c_o: S,
    /// Elbow stiffness, N m/rad.
    pub kappa_a: S,
    /// Elbow damping, N m s/rad.
    pub c_a: S,
}

/// A plan-following law of scheme `K` (module documentation).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Drive<S, K> {
    /// The plan.
    pub plan: Plan<S>,
    /// The impedance about the plan (read only if `K::FEEDBACK`).
    pub gains: Gains<S>,
    /// The internal model's links.
    pub model_arm: Arm,
    /// The internal model's point mass at B, kg.
    pub model_load: f64,
    /// The scheme.
    pub kind: K,
}

impl<S: Real, K: PlanScheme> TorqueLaw<S> for Drive<S, K> {
    #[inline(always)]
    fn moments(&self, t: S, y: &State<S>) -> (S, S) {
        let p = self.plan.at(t);
        let (th, w, a) = p.absolute();
        let (mut mo, mut ma) = inverse_dynamics(&self.model_arm, self.model_load, th, w, a);
        if K::FEEDBACK {
            let (theta, omega) = joint_angles(y);
            let g = &self.gains;
            mo = mo + g.kappa_o * (theta[0] - p.theta[0]) + g.c_o * (omega[0] - p.omega[0]);
            ma = ma + g.kappa_a * (theta[1] - p.theta[1]) + g.c_a * (omega[1] - p.omega[1]);
        }
        (mo, ma)
    }
}
