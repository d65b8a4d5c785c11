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
pub use stream::{shot_rng, trial_rng, TrialNoise};
