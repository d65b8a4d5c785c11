//! airgem-core: the two-link impedance-controlled arm taking an air-hockey shot.
//!
//! Problem / algorithm / solution are kept apart as in DifferentialEquations.jl:
//! [`model`] and [`torque`] define the right-hand side, [`ode`] integrates it
//! (Dormand-Prince 8(5,3) with dense output and event location), [`goal`]
//! turns one solve into the goal function f(q) = y_final, and [`gem`] does the
//! goal-equivalent-manifold analysis on top of it. A shot's physical problem
//! (the arm, the puck, the horizon and the target: [`goal::Problem`]) and its
//! solver settings (tolerances, the thesis's grid, the strike rule:
//! [`goal::Solver`]) are two values; the physics reads only the first.
//!
//! The control scheme ([`scheme`]) is impedance for the tasks [`task::Line`]
//! and [`task::Plane`]; a joint plan ([`plan`]) followed by the predictive
//! or hybrid law ([`drive`]) for the tasks of [`task::driven`], whose true
//! arm may carry a load at the mallet ([`load`]) that the controller does
//! not know (the impedance tasks with a load: [`task::loaded`]).

#![deny(missing_docs)]

pub mod arm;
pub mod atan;
pub mod batch;
pub mod bound;
pub mod contact;
pub mod drive;
pub mod dual;
pub mod effort;
pub mod error;
pub mod gem;
pub mod goal;
pub mod impact;
pub mod interval;
pub mod lanes;
pub mod load;
pub mod model;
pub mod noise;
pub mod numfmt;
pub mod ode;
pub mod plan;
pub mod puck;
pub mod pulse;
pub mod ranges;
pub mod scalar;
pub mod scheme;
pub mod sincos;
pub mod slide;
pub mod status;
pub mod strike;
pub mod task;
pub mod torque;
pub mod trajectory;
