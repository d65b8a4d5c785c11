//! Why a shot could not be evaluated: typed, never a panic.
//!
//! Every failure maps to one of the four failure classes of
//! [`Status`](crate::status::Status), the columns of the output's failure
//! counts.

use crate::bound::Impossibility;
use crate::ode::SolveError;
use crate::status::Status;

/// A failed shot. [`ShotError::status`] is its class, recorded in the
/// `status` column of the output.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ShotError {
    /// A non-finite or non-physical input.
    #[error("invalid input: {field} = {}: {reason}", crate::numfmt::exact(*value))]
    InvalidInput {
        /// Which input.
        field: &'static str,
        /// Its value.
        value: f64,
        /// What is wrong with it.
        reason: &'static str,
    },
    /// The mallet never reached the puck distance r_P before the horizon.
    #[error("no strike: the mallet never reached r_P = {} m within {} s (closest reach {} m at step ends)", crate::numfmt::exact(*r_p), crate::numfmt::exact(*horizon), crate::numfmt::sig(*max_reach, 6))]
    NoStrike {
        /// Puck distance from O, m.
        r_p: f64,
        /// Time horizon, s.
        horizon: f64,
        /// Largest |r_B| seen at step ends, m.
        max_reach: f64,
    },
    /// The mallet never touched the puck (plane task) before the horizon.
    #[error("no contact: the mallet never touched the puck at ({}, {}) m within {} s (closest approach of the centres {} m at step ends; they touch at {} m)", crate::numfmt::exact(p0[0]), crate::numfmt::exact(p0[1]), crate::numfmt::exact(*horizon), crate::numfmt::sig(*nearest, 6), crate::numfmt::sig(*reach, 6))]
    NoContact {
        /// The puck's centre, m.
        p0: [f64; 2],
        /// Time horizon, s.
        horizon: f64,
        /// Smallest distance of the centres seen at step ends, m.
        nearest: f64,
        /// The distance at which they touch, r_m + r_p, m.
        reach: f64,
    },
    /// A combination of settings that the task does not support.
    #[error("invalid input: {what}")]
    Unsupported {
        /// What is not supported.
        what: &'static str,
    },
    /// The puck's slide could not be followed to rest.
    #[error("solver failure: {0}")]
    Slide(crate::slide::TooManyBounces),
    /// The arm's state blew up.
    #[error("the arm diverged at t = {} s", crate::numfmt::sig(*t, 6))]
    Diverged {
        /// Time, s.
        t: f64,
    },
    /// The arm's state at the strike or the shot's result is not finite, or
    /// the result breaks the energy bound ([`crate::bound`]). Recorded as
    /// `diverged`.
    #[error("impossible result at the strike (t = {} s): {what}", crate::numfmt::sig(*t, 6))]
    Impossible {
        /// Strike time, s.
        t: f64,
        /// What is impossible.
        what: Impossibility,
    },
    /// The integrator could not meet its tolerance.
    #[error("solver failure: {0}")]
    Solver(SolveError),
}

impl ShotError {
    /// The failure class recorded in the output's `status` column.
    pub fn status(&self) -> Status {
        match self {
            ShotError::InvalidInput { .. } | ShotError::Unsupported { .. } => Status::InvalidInput,
            ShotError::NoStrike { .. } | ShotError::NoContact { .. } => Status::NoStrike,
            ShotError::Diverged { .. } | ShotError::Impossible { .. } => Status::Diverged,
            ShotError::Solver(_) | ShotError::Slide(_) => Status::SolverFailure,
        }
    }

    /// The failure classes as written, in [`Status::FAILURES`] order.
    pub const STATUSES: [&'static str; 4] = [
        Status::FAILURES[0].as_str(),
        Status::FAILURES[1].as_str(),
        Status::FAILURES[2].as_str(),
        Status::FAILURES[3].as_str(),
    ];
}
