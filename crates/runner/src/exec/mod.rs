//! Executing an experiment: one chunk of the plan into rows ([`compute`],
//! [`sequence`] for closed-loop trials), and a whole experiment into a
//! results folder ([`execute`]).

pub(crate) mod compute;
pub(crate) mod execute;
pub(crate) mod sequence;

pub use execute::{execute, Done, RunOptions, RunReport};
