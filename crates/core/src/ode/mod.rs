//! Ordinary differential equations: the DOP853 integrator with dense output
//! and event location, generic over the scalar type and the state size.
//!
//! * problem: a right-hand side `FnMut(t, &[S; N]) -> [S; N]`, an initial
//!   state and a time span;
//! * algorithm: [`Dop853`] (tolerances, step limits, event screening);
//! * solution: [`Solution`] (final state, events with their dense step,
//!   work counters).

mod dop853;
pub mod event;
mod pieces;
mod solve;
pub mod tableau;

pub use dop853::DenseStep;
pub use event::{Direction, Event, NoEvent};
pub use pieces::{piece_top, solve_pieces};
pub(crate) use solve::{initial_step, step_factor, MAX_FACTOR, MIN_FACTOR};
pub use solve::{
    solve, Dop853, EventHit, Flow, NoObserver, Observer, Solution, SolveError, Stats, StepView,
    Termination,
};
