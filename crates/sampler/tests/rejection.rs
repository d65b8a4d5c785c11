//! Every invalid noise specification is rejected with the right error and a message that
//! names the offending entry.

use airgem_core::task::{Component, N_TASK};
use airgem_sampler::{Distribution, NoiseError, NoiseModel};
use nalgebra::DMatrix;

/// kappa_o, kappa_a and y_p0 perturbed (so correlation indices 0, 1, 2 map to them).
fn three_sigmas() -> [Option<f64>; N_TASK] {
    [Some(0.5), None, Some(0.8), None, None, None, Some(0.01)]
}

fn valid_rho() -> DMatrix<f64> {
    DMatrix::from_row_slice(3, 3, &[1.0, 0.5, -0.3, 0.5, 1.0, 0.2, -0.3, 0.2, 1.0])
}

fn gaussian(rho: DMatrix<f64>) -> Result<NoiseModel, NoiseError> {
    NoiseModel::new(Distribution::Gaussian, three_sigmas(), Some(rho))
}

#[test]
fn the_valid_baseline_is_accepted() {
    assert!(gaussian(valid_rho()).is_ok());
}

#[test]
fn rejects_non_symmetric_correlation() {
    let mut rho = valid_rho();
    rho[(1, 2)] = 0.3;
    let err = gaussian(rho).unwrap_err();
    assert!(matches!(
        err,
        NoiseError::CorrelationNotSymmetric {
            row: 1,
            col: 2,
            row_component: Component::KappaA,
            col_component: Component::YP0,
            ..
        }
    ));
    let msg = err.to_string();
    assert!(
        msg.contains("correlation[1][2] = 0.3 but correlation[2][1] = 0.2: not symmetric"),
        "{msg}"
    );

    // An asymmetry within the tolerance is accepted.
    let mut rho = valid_rho();
    rho[(1, 2)] += 1e-14;
    assert!(gaussian(rho).is_ok());
}

#[test]
fn rejects_non_positive_definite_correlation() {
    // Pairwise plausible but jointly impossible: rho01 = rho02 = 0.9, rho12 = -0.9.
    let rho = DMatrix::from_row_slice(3, 3, &[1.0, 0.9, 0.9, 0.9, 1.0, -0.9, 0.9, -0.9, 1.0]);
    let err = gaussian(rho).unwrap_err();
    assert!(
        matches!(err, NoiseError::CorrelationNotPositiveDefinite { index: 2, component: Component::YP0, pivot } if pivot < 0.0),
        "{err:?}"
    );
    assert!(err.to_string().contains("not positive definite"), "{err}");

    // Singular (perfect correlation) is not positive definite either.
    let rho = DMatrix::from_row_slice(3, 3, &[1.0, 1.0, 0.0, 1.0, 1.0, 0.0, 0.0, 0.0, 1.0]);
    assert!(matches!(
        gaussian(rho),
        Err(NoiseError::CorrelationNotPositiveDefinite {
            index: 1,
            component: Component::KappaA,
            ..
        })
    ));

    // |rho| > 1 off the diagonal.
    let rho = DMatrix::from_row_slice(3, 3, &[1.0, 1.5, 0.0, 1.5, 1.0, 0.0, 0.0, 0.0, 1.0]);
    assert!(matches!(
        gaussian(rho),
        Err(NoiseError::CorrelationNotPositiveDefinite { .. })
    ));
}

#[test]
fn rejects_wrong_dimension() {
    for (rows, cols) in [(2, 2), (4, 4), (3, 2), (7, 7)] {
        let err = gaussian(DMatrix::identity(rows, cols)).unwrap_err();
        assert_eq!(
            err,
            NoiseError::CorrelationDimension {
                rows,
                cols,
                perturbed: vec![Component::KappaO, Component::KappaA, Component::YP0],
            }
        );
        let msg = err.to_string();
        assert!(
            msg.contains(&format!("{rows}x{cols}"))
                && msg.contains("kappa_o, kappa_a, y_p0")
                && msg.contains("3x3"),
            "{msg}"
        );
    }
}

#[test]
fn rejects_non_unit_diagonal() {
    let mut rho = valid_rho();
    rho[(2, 2)] = 0.9;
    let err = gaussian(rho).unwrap_err();
    assert_eq!(
        err,
        NoiseError::CorrelationDiagonal {
            index: 2,
            component: Component::YP0,
            value: 0.9
        }
    );
    assert!(
        err.to_string().contains("correlation[2][2] (y_p0) = 0.9"),
        "{err}"
    );
}

#[test]
fn rejects_non_finite_correlation_entry() {
    for bad in [f64::NAN, f64::INFINITY] {
        let mut rho = valid_rho();
        rho[(0, 2)] = bad;
        let err = gaussian(rho).unwrap_err();
        assert!(
            matches!(
                err,
                NoiseError::CorrelationNotFinite {
                    row: 0,
                    col: 2,
                    row_component: Component::KappaO,
                    col_component: Component::YP0,
                    ..
                }
            ),
            "{err:?}"
        );
        assert!(
            err.to_string()
                .contains("correlation[0][2] (kappa_o, y_p0)"),
            "{err}"
        );
    }
    // NaN on the diagonal is reported as non-finite, not as a diagonal mismatch.
    let mut rho = valid_rho();
    rho[(1, 1)] = f64::NAN;
    assert!(matches!(
        gaussian(rho),
        Err(NoiseError::CorrelationNotFinite { row: 1, col: 1, .. })
    ));
}

#[test]
fn rejects_negative_sigma() {
    let mut sigma = three_sigmas();
    sigma[Component::CA.index()] = Some(-0.1);
    for distribution in [Distribution::Gaussian, Distribution::Uniform01] {
        let err = NoiseModel::new(distribution, sigma, None).unwrap_err();
        assert_eq!(
            err,
            NoiseError::InvalidSigma {
                component: Component::CA,
                value: -0.1
            }
        );
        assert!(
            err.to_string().contains("sigma for c_a is -0.1 N m s/rad"),
            "{err}"
        );
    }
}

#[test]
fn rejects_non_finite_sigma() {
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let mut sigma = three_sigmas();
        sigma[Component::ThetaA0.index()] = Some(bad);
        let err = NoiseModel::new(Distribution::Gaussian, sigma, None).unwrap_err();
        assert!(
            matches!(err, NoiseError::InvalidSigma { component: Component::ThetaA0, value } if value.to_bits() == bad.to_bits()),
            "{err:?}"
        );
    }
}

#[test]
fn zero_sigma_is_accepted() {
    let mut sigma = three_sigmas();
    sigma[Component::CO.index()] = Some(0.0);
    let model = NoiseModel::new(Distribution::Gaussian, sigma, None).expect("sigma 0 is allowed");
    assert_eq!(model.perturbed().len(), 4);
}

#[test]
fn rejects_nothing_perturbed() {
    for distribution in [Distribution::Gaussian, Distribution::Uniform01] {
        let err = NoiseModel::new(distribution, [None; N_TASK], None).unwrap_err();
        assert_eq!(err, NoiseError::NothingPerturbed);
    }
    // Also with a (necessarily wrongly sized) correlation: the emptiness is reported.
    let err = NoiseModel::new(
        Distribution::Gaussian,
        [None; N_TASK],
        Some(DMatrix::identity(1, 1)),
    );
    assert_eq!(err, Err(NoiseError::NothingPerturbed));
}

#[test]
fn rejects_correlation_with_uniform01() {
    let err =
        NoiseModel::new(Distribution::Uniform01, three_sigmas(), Some(valid_rho())).unwrap_err();
    assert_eq!(err, NoiseError::CorrelationWithUniform);
    // Even the identity: Uniform01 takes no correlation at all.
    let err = NoiseModel::new(
        Distribution::Uniform01,
        three_sigmas(),
        Some(DMatrix::identity(3, 3)),
    );
    assert_eq!(err, Err(NoiseError::CorrelationWithUniform));
}
