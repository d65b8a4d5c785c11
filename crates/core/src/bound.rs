//! What a shot's result may be: a finite arm state at the strike, a finite
//! launch speed V0 > 0, a finite y_final and, for the first-principles
//! model, no more mechanical energy at the strike than the arm started with.
//!
//! Invariant: every `Ok` shot of every path — [`crate::goal::shoot_generic`]
//! in `f64` and in dual numbers, and every SIMD lane of [`crate::batch`] —
//! has passed [`check`], on the real parts of the same numbers. So a result
//! that is not finite or is physically impossible is never recorded as `ok`:
//! it is [`ShotError::Impossible`], whose status is `diverged` ("the arm's
//! state or the shot's result is not finite, or the result breaks the
//! energy bound").
//!
//! The bound is the passive impedance arm's. The actively driven arms of
//! the plan schemes ([`crate::task::driven`]) are checked by the energy
//! balance [`crate::effort::balance_rule`] instead, and the impedance arm
//! with a load at the mallet ([`crate::task::loaded`]) by this bound with
//! the load's kinetic energy counted.
//!
//! # The energy bound
//!
//! The impedance arm is passive. Its mechanical energy
//!
//! ```text
//! E = ½ ωᵀ M(d) ω + ½ κ_O (th1 − θ_O0)² + ½ κ_A (th2 − th1 − θ_A0)²
//! ```
//!
//! (kinetic energy of the two rods, [`crate::arm::Arm::kinetic_energy`], and
//! the springs' potential, [`crate::torque::Impedance::spring_energy`])
//! changes at the rate dE/dt = −c_O w1² − c_A (w2 − w1)² <= 0 for
//! c_O, c_A >= 0, so E at the strike cannot exceed E at t = 0. The check
//! allows [`ENERGY_SLACK`] of E(0) for the integrator's error. The
//! largest excess measured (`examples/ranges.rs energy`, 2,000 to 20,000
//! random shots per setting over the accepted ranges, with no damping, where
//! the excess is largest) is 2.6e-9 of E(0) at the default rtol = atol =
//! 1e-10 and 4.4e-4 at the loosest accepted tolerances, rtol = atol = 1e-6:
//! the slack is 20 times that. What the bound exists for is orders of
//! magnitude beyond it: at rtol = atol = 1e-3 (measured before the
//! tolerances were bounded; refused now) random shots reached 262 E(0) with
//! a negative V0. Since the springs' energy is >= 0, the bound also bounds
//! the mallet's speed, hence V0 and y_final: a y_final beyond what E(0)
//! allows breaks it.
//!
//! The thesis model is its Appendix A right-hand side as printed, with its
//! sign errors; it is not passive (its energy at the strike reaches 2e5 E(0)
//! over the same random shots, at q* it is below E(0)), so only the
//! finiteness and V0 > 0 rules apply to it.

use crate::arm::{Arm, State};
use crate::error::ShotError;
use crate::goal::Problem;
use crate::model::ModelKind;
use crate::numfmt::sig;
use crate::scalar::Scalar;
use crate::task::TaskVector;
use crate::torque::Impedance;

/// Relative slack of the energy bound: the arm's energy at the strike may
/// exceed its initial energy by this fraction of it (the integrator's error;
/// see the module documentation for the measurement).
pub const ENERGY_SLACK: f64 = 1e-2;

/// Why a shot's result is impossible.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum Impossibility {
    /// The arm's state at the strike is not finite.
    #[error("the arm's state is not finite")]
    State,
    /// The arm's energy at the strike exceeds its initial energy by more
    /// than [`ENERGY_SLACK`].
    #[error("the arm's energy {} J exceeds its initial energy {} J by more than {ENERGY_SLACK} of it (a passive arm cannot gain energy)", sig(*strike, 6), sig(*initial, 6))]
    Energy {
        /// Energy at the strike, J.
        strike: f64,
        /// Energy at t = 0, J.
        initial: f64,
    },
    /// The actively driven arm's kinetic energy at the strike exceeds its
    /// initial energy plus the work of the moments by more than
    /// [`ENERGY_SLACK`] of the energy that went through it
    /// ([`crate::effort::balance_rule`]).
    #[error("the arm's kinetic energy {} J exceeds its initial energy {} J plus the moments' work {} J by more than {ENERGY_SLACK} of the energy moved (energy balance of a driven arm)", sig(*strike, 6), sig(*initial, 6), sig(*work, 6))]
    Work {
        /// Kinetic energy at the strike, J.
        strike: f64,
        /// Kinetic energy at t = 0, J.
        initial: f64,
        /// Work of the moments up to the strike, J.
        work: f64,
    },
    /// The puck's launch speed is not finite and > 0.
    #[error("the puck's launch speed {} m/s is not finite and > 0", sig(*v0, 6))]
    PuckSpeed {
        /// Launch speed V0, m/s.
        v0: f64,
    },
    /// The plane task's rest point is not finite.
    #[error("the rest point ({}, {}) m is not finite", sig(*x, 6), sig(*y, 6))]
    Rest {
        /// x of the rest point, m.
        x: f64,
        /// y of the rest point, m.
        y: f64,
    },
    /// y_final is not finite.
    #[error("y_final = {} m is not finite", sig(*y_final, 6))]
    YFinal {
        /// Where the puck would stop, m.
        y_final: f64,
    },
}

/// The mechanical energy of the arm of `problem` with the springs of `q`
/// in state `y` (kinetic plus spring potential), J.
pub fn energy(problem: &Problem, q: &TaskVector, y: &State<f64>) -> f64 {
    arm_energy(&problem.arm, &crate::goal::impedance(&q.0), y)
}

/// The mechanical energy of `arm` with the springs of `law` in state `y`,
/// J.
pub fn arm_energy(arm: &Arm, law: &Impedance<f64>, y: &State<f64>) -> f64 {
    arm.kinetic_energy(y) + law.spring_energy(y)
}

/// The energy rule of the first-principles model (module documentation):
/// `Err` if the arm's energy at the strike or contact (state `y`) exceeds
/// its energy in `initial` by more than [`ENERGY_SLACK`] of it.
pub(crate) fn energy_rule(
    arm: &Arm,
    law: &Impedance<f64>,
    initial: &State<f64>,
    y: &State<f64>,
) -> Result<(), Impossibility> {
    let (strike, initial) = (arm_energy(arm, law, y), arm_energy(arm, law, initial));
    // A NaN energy (an overflowing spring term) is no bound either.
    if strike <= initial + ENERGY_SLACK * initial {
        Ok(())
    } else {
        Err(Impossibility::Energy { strike, initial })
    }
}

/// Check a shot's result (module documentation): the arm's `state` at the
/// strike at `t` (s), the launch speed `v0` (m/s) and `y_final` (m), for
/// the task vector `q` (real parts). Only real parts are looked at.
pub fn check<S: Scalar>(
    problem: &Problem,
    q: &TaskVector,
    t: f64,
    state: &State<S>,
    v0: S,
    y_final: S,
) -> Result<(), ShotError> {
    let fail = |what| Err(ShotError::Impossible { t, what });
    let y = state.map(|v| v.re());
    if !y.iter().all(|v| v.is_finite()) {
        return fail(Impossibility::State);
    }
    if problem.model == ModelKind::Lagrange {
        let (strike, initial) = (energy(problem, q, &y), energy(problem, q, &problem.initial));
        // A NaN energy (an overflowing spring term) is no bound either.
        let within = strike <= initial + ENERGY_SLACK * initial;
        if !within {
            return fail(Impossibility::Energy { strike, initial });
        }
    }
    let v0 = v0.re();
    if !(v0.is_finite() && v0 > 0.0) {
        return fail(Impossibility::PuckSpeed { v0 });
    }
    let y_final = y_final.re();
    if !y_final.is_finite() {
        return fail(Impossibility::YFinal { y_final });
    }
    Ok(())
}
