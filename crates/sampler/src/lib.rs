//! Seeded, order-independent perturbation of the airgem 7-D task vector
//! q = (kappa_o, c_o, kappa_a, c_a, theta_o0, theta_a0, y_p0).
//!
//! * [`shot_rng`] gives the random stream of one shot, a function of
//!   (seed, level index, shot index) only, so rows are identical for any thread count,
//!   shard split or resume.

#![warn(missing_docs)]

mod stream;

pub use stream::shot_rng;
