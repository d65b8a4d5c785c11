//! Seeded, order-independent perturbation of an airgem task vector q of the
//! task's size n (the line task's 7 components, the plane task's 8).
//!
//! * [`shot_rng`] gives the random stream of one shot, a function of
//!   (seed, level index, shot index) only, so rows are identical for any thread count,
//!   shard split or resume.
//! * [`NoiseModel`] holds a validated noise specification ([`Distribution`], absolute
//!   sigma per component in SI units, optional correlation) and draws
//!   q = q* + multiplier · noise for a shot with [`NoiseModel::perturb`]
//!   (n = `N`, the model's task checked at [`NoiseModel::for_task`]; the line
//!   task's [`NoiseModel::new`] and [`NoiseModel::draw`] are it at n = 7). Its
//!   [`covariance`](NoiseModel::covariance) and [`mean_offset`](NoiseModel::mean_offset)
//!   give the exact first two moments of the noise for delta-method predictions.
//!   [`NoiseModel::from_names`] takes the sigmas by component name (canonical or
//!   short, from the task's [`TaskSpec`](airgem_core::task::TaskSpec)); its
//!   errors name the task's components ([`TaskComponent`]).
//!
//! Invariant: a shot's noise is a function of (seed, level, shot), the
//! distribution, the sigmas and the correlation only: the k-th draw of the
//! shot's stream feeds the k-th perturbed component in task order whatever
//! the task, so the line task's draws are the same bits as before the sampler
//! took the task's n, and a plane model's draws on the components it shares
//! with a line model are the line model's.

#![deny(missing_docs)]

mod component;
mod correlation;
mod distribution;
mod error;
mod noise;
mod shapes;
mod stream;

pub use component::{NamedComponent, TaskComponent};
pub use correlation::CORRELATION_TOLERANCE;
pub use distribution::Distribution;
pub use error::NoiseError;
pub use noise::NoiseModel;
pub use stream::{
    disturbance_draw, disturbance_rng, shot_rng, trial_rng, DisturbanceDraw, TrialNoise,
};
