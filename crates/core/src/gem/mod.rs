//! Goal-equivalent-manifold analysis (thesis chapter 4, in all 7 dimensions):
//! exact gradient and Hessian, scaling, the normal/tangent geometry, the
//! per-shot split, delta-method moments and solving for q*.

pub mod derivative;
pub mod geometry;
pub mod moments;
pub mod scaling;
pub mod solve;

pub use derivative::{gradient, hessian, partial, Gradient, Hessian};
pub use geometry::{Geometry, GeometryError, PopulationUcm, Split};
pub use moments::{
    expand, expand_with, quadratic_moments, CompleteMoments, Expansion, Moments, NoiseMoments,
};
pub use scaling::{ScaleError, Scaling, UnknownScaling};
pub use solve::{default_range, default_tolerance, solve_for_target, SolveForError, Solved};
