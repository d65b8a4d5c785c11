//! Goal-equivalent-manifold analysis (thesis chapter 4, in all n
//! dimensions of a task and for goals of any dimension m): exact
//! derivatives (gradient and Hessian of the line task's y_final; Jacobian
//! and Hessians of any task's goal), scaling, the normal/tangent geometry
//! (the line task's [`Geometry`], m = 1, which the dataset pipeline uses;
//! [`Manifold`] for any m, which equals it for m = 1), the per-shot split,
//! delta-method moments (one goal component; [`goal_moments`] for m) and
//! solving for q* (one component; [`solve_for_point`] for m).

pub mod derivative;
pub mod geometry;
pub mod goal_moments;
pub mod jacobian;
pub mod manifold;
pub mod moments;
pub mod scaling;
pub mod solve;

pub use derivative::{gradient, hessian, partial, Gradient, Hessian};
pub use geometry::{Geometry, GeometryError, PopulationUcm, Split};
pub use goal_moments::{
    complete_goal_moments, expand_goal, linear_goal_covariance, quadratic_goal_moments, GoalMoments,
};
pub use jacobian::{hessians, jacobian, partials, Hessians, Jacobian};
pub use manifold::{Manifold, ManifoldError, ManifoldSplit, UcmSplit};
pub use moments::{
    expand, expand_with, quadratic_moments, CompleteMoments, Expansion, Moments, NoiseMoments,
};
pub use scaling::{ScaleError, Scaling, TaskScaleError, UnknownScaling};
pub use solve::{
    default_range, default_tolerance, solve_for_point, solve_for_target, SolveForError,
    SolvePointError, Solved, SolvedPoint, Unreachable,
};
