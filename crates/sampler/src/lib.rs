//! Seeded, order-independent perturbation of the airgem 7-D task vector
//! q = (kappa_o, c_o, kappa_a, c_a, theta_o0, theta_a0, y_p0).
//!
//! * [`shot_rng`] gives the random stream of one shot, a function of
//!   (seed, level index, shot index) only, so rows are identical for any thread count,
//!   shard split or resume.
//! * [`NoiseModel`] holds a validated noise specification ([`Distribution`], absolute
//!   sigma per component in SI units, optional correlation) and draws
//!   q = q* + multiplier · noise for a shot with [`NoiseModel::draw`]. Its
//!   [`covariance`](NoiseModel::covariance) and [`mean_offset`](NoiseModel::mean_offset)
//!   give the exact first two moments of the noise for delta-method predictions.

#![deny(missing_docs)]

mod distribution;
mod error;
mod noise;
mod shapes;
mod stream;

pub use distribution::Distribution;
pub use error::NoiseError;
pub use noise::{NoiseModel, CORRELATION_TOLERANCE};
pub use stream::{shot_rng, trial_rng, TrialNoise};
