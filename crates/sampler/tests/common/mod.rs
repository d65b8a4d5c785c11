//! Helpers shared by the integration tests (each defined once).

#![allow(dead_code)] // each test crate uses its own subset

use airgem_core::task::{TaskVector, N_TASK};
use airgem_sampler::{Distribution, NoiseModel};
use nalgebra::DMatrix;

/// The sigmas of [`gaussian_all_seven`], SI units.
pub fn seven_sigma() -> [Option<f64>; N_TASK] {
    [
        Some(0.5),
        Some(0.25),
        Some(0.5),
        Some(0.25),
        Some(0.01),
        Some(0.02),
        Some(0.005),
    ]
}

/// The correlation matrix of [`gaussian_all_seven`].
pub fn seven_correlation() -> DMatrix<f64> {
    let mut rho = DMatrix::<f64>::identity(N_TASK, N_TASK);
    for (i, j, v) in [
        (0, 1, 0.3),
        (0, 2, 0.5),
        (2, 3, -0.2),
        (4, 5, 0.4),
        (1, 6, 0.1),
    ] {
        rho[(i, j)] = v;
        rho[(j, i)] = v;
    }
    rho
}

/// A Gaussian model perturbing all seven components with a full correlation matrix.
pub fn gaussian_all_seven() -> NoiseModel {
    NoiseModel::new(
        Distribution::Gaussian,
        seven_sigma(),
        Some(seven_correlation()),
    )
    .expect("valid model")
}

/// Bit patterns of a task vector, for exact comparisons and hashing.
pub fn bits(q: &TaskVector) -> [u64; N_TASK] {
    q.0.map(f64::to_bits)
}
