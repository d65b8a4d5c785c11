//! Executing an experiment: one chunk of the plan into rows ([`compute`],
//! [`sequence`] for closed-loop trials), and a whole experiment into a
//! results folder ([`execute`]).

pub mod compute;
pub mod execute;
pub mod sequence;
