//! Pinned streams: fail if a dependency upgrade (rand, rand_distr, rand_chacha) or a change
//! to the key derivation alters the random numbers, which would silently change every
//! experiment's rows. Values are written with 17 significant digits, which round-trips an
//! f64 exactly, so the comparisons are bitwise.

// 17 significant digits are deliberate (see above); clippy would truncate them to the
// shortest round-tripping form, which hides how the values were pinned.
#![allow(clippy::excessive_precision)]

use airgem_core::task::{TaskVector, N_TASK};
use airgem_sampler::{shot_rng, Distribution, NoiseModel};
use nalgebra::DMatrix;
use rand::RngExt;
use rand_distr::StandardNormal;

#[test]
fn first_standard_normals_of_shot_42_0_0() {
    let mut rng = shot_rng(42, 0, 0);
    let got: [f64; 5] = std::array::from_fn(|_| rng.sample(StandardNormal));
    let expected = [
        -4.0805804506403298e-1,
        7.5952055941429941e-1,
        9.8837449864389260e-1,
        3.0713003665567054e0,
        -1.0430721668422181e-1,
    ];
    assert_eq!(got, expected);
}

#[test]
fn first_standard_uniforms_of_shot_42_0_0() {
    let mut rng = shot_rng(42, 0, 0);
    let got: [f64; 5] = std::array::from_fn(|_| rng.random::<f64>());
    let expected = [
        3.6533163061144835e-1,
        7.2304113071779064e-1,
        8.1489126212398910e-1,
        8.9267328716506034e-1,
        4.5273979287351518e-1,
    ];
    assert_eq!(got, expected);
}

/// Gaussian, five of seven components perturbed with a correlation, multiplier 2,
/// q* = Table 3, (seed, level, shot) = (42, 3, 17).
#[test]
fn gaussian_draw_for_table3() {
    #[rustfmt::skip]
    let rho = DMatrix::from_row_slice(5, 5, &[
         1.0, 0.2, 0.5, 0.0, -0.3,
         0.2, 1.0, 0.0, 0.0,  0.0,
         0.5, 0.0, 1.0, 0.1,  0.0,
         0.0, 0.0, 0.1, 1.0,  0.0,
        -0.3, 0.0, 0.0, 0.0,  1.0,
    ]);
    let sigma = [
        Some(0.5),
        Some(0.25),
        Some(0.5),
        None,
        Some(0.01),
        None,
        Some(0.005),
    ];
    let model = NoiseModel::new(Distribution::Gaussian, sigma, Some(rho)).expect("valid model");
    let q = model.draw(&TaskVector::TABLE3, 2.0, 42, 3, 17);
    let expected = TaskVector([
        1.1977642240961993e1,
        5.1474582651307994e0,
        1.0197205598079536e1,
        5.0,
        7.3272013342246822e-1,
        -1.4454,
        4.3142250309455860e-1,
    ]);
    assert_eq!(q, expected);
}

/// Uniform01, all seven components perturbed with width 0.5, multiplier 2,
/// q* = Table 3, (seed, level, shot) = (42, 3, 17).
#[test]
fn uniform01_draw_for_table3() {
    let model =
        NoiseModel::new(Distribution::Uniform01, [Some(0.5); N_TASK], None).expect("valid model");
    let q = model.draw(&TaskVector::TABLE3, 2.0, 42, 3, 17);
    let expected = TaskVector([
        1.0904802420114130e1,
        5.4647023670861739e0,
        1.0123584719029724e1,
        5.6296619083962689e0,
        7.5092211437017797e-1,
        -1.3907538759268561e0,
        1.3797705751700526e0,
    ]);
    assert_eq!(q, expected);
}
