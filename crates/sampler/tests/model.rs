//! Accessors, moments and the exact draw formula of `NoiseModel`, and the serde names of
//! `Distribution`.

mod common;

use airgem_core::task::{Component, TaskVector, N_TASK};
use airgem_sampler::{shot_rng, Distribution, NoiseModel};
use common::{bits, gaussian_all_seven, seven_correlation, seven_sigma};
use nalgebra::{Cholesky, DMatrix, DVector};
use rand::RngExt;
use rand_distr::StandardNormal;

#[test]
fn distribution_serde_names() {
    assert_eq!(
        serde_json::to_string(&Distribution::Gaussian).unwrap(),
        "\"gaussian\""
    );
    assert_eq!(
        serde_json::to_string(&Distribution::Uniform01).unwrap(),
        "\"uniform01\""
    );
    assert_eq!(
        serde_json::from_str::<Distribution>("\"gaussian\"").unwrap(),
        Distribution::Gaussian
    );
    assert_eq!(
        serde_json::from_str::<Distribution>("\"uniform01\"").unwrap(),
        Distribution::Uniform01
    );
    assert!(serde_json::from_str::<Distribution>("\"Gaussian\"").is_err());
    assert!(serde_json::from_str::<Distribution>("\"uniform\"").is_err());
}

#[test]
fn accessors_report_perturbed_components_in_task_order() {
    let sigma = [None, Some(0.2), None, None, Some(0.01), None, Some(0.003)];
    let model = NoiseModel::new(Distribution::Gaussian, sigma, None).expect("valid");
    assert_eq!(model.distribution(), Distribution::Gaussian);
    assert_eq!(
        model.perturbed(),
        &[Component::CO, Component::ThetaO0, Component::YP0]
    );
    assert_eq!(model.sigma(), [0.0, 0.2, 0.0, 0.0, 0.01, 0.0, 0.003]);
    assert_eq!(model.mean_offset(), [0.0; N_TASK]);
    let cov = model.covariance();
    for i in 0..N_TASK {
        for j in 0..N_TASK {
            let expected = if i == j {
                model.sigma()[i].powi(2)
            } else {
                0.0
            };
            assert_eq!(cov[(i, j)], expected, "({i},{j})");
        }
    }
}

#[test]
fn gaussian_covariance_is_sigma_rho_sigma_in_task_coordinates() {
    // Perturb kappa_o (index 0), theta_a0 (5), y_p0 (6): correlation index k maps to them.
    let sigma = [Some(0.5), None, None, None, None, Some(0.02), Some(0.004)];
    let rho = DMatrix::from_row_slice(3, 3, &[1.0, 0.4, -0.1, 0.4, 1.0, 0.25, -0.1, 0.25, 1.0]);
    let model = NoiseModel::new(Distribution::Gaussian, sigma, Some(rho.clone())).expect("valid");
    let cov = model.covariance();
    let idx = [0, 5, 6];
    for i in 0..N_TASK {
        for j in 0..N_TASK {
            let expected = match (
                idx.iter().position(|&t| t == i),
                idx.iter().position(|&t| t == j),
            ) {
                (Some(a), Some(b)) => model.sigma()[i] * model.sigma()[j] * rho[(a, b)],
                _ => 0.0,
            };
            assert!(
                (cov[(i, j)] - expected).abs() <= 1e-16,
                "({i},{j}): {} vs {expected}",
                cov[(i, j)]
            );
        }
    }
    assert_eq!(cov, cov.transpose());
}

#[test]
fn uniform_moments_are_bias_and_width_squared_over_twelve() {
    let sigma = [Some(1.2), None, None, Some(0.6), None, None, None];
    let model = NoiseModel::new(Distribution::Uniform01, sigma, None).expect("valid");
    assert_eq!(model.mean_offset(), [0.6, 0.0, 0.0, 0.3, 0.0, 0.0, 0.0]);
    let cov = model.covariance();
    assert_eq!(cov[(0, 0)], 1.2 * 1.2 / 12.0);
    assert_eq!(cov[(3, 3)], 0.6 * 0.6 / 12.0);
    assert_eq!(cov.iter().filter(|&&x| x != 0.0).count(), 2);
}

/// `draw` equals q* + m · L z computed independently: the same stream's normals and
/// nalgebra's Cholesky factor of the correlation (not the crate's own factorisation).
#[test]
fn gaussian_draw_matches_independent_computation() {
    let sigma = seven_sigma();
    let rho = seven_correlation();
    let model = gaussian_all_seven();
    let chol = Cholesky::new(rho).expect("positive definite").unpack();
    let s = DVector::from_iterator(N_TASK, sigma.map(|s| s.unwrap_or(0.0)));
    let multiplier = 0.7;
    for shot in 0..200 {
        let mut rng = shot_rng(5, 1, shot);
        let z = DVector::from_iterator(
            N_TASK,
            (0..N_TASK).map(|_| rng.sample::<f64, _>(StandardNormal)),
        );
        let delta = (&chol * z).component_mul(&s) * multiplier;
        let q = model.draw(&TaskVector::TABLE3, multiplier, 5, 1, shot);
        for i in 0..N_TASK {
            let expected = TaskVector::TABLE3.0[i] + delta[i];
            assert!(
                (q.0[i] - expected).abs() <= 1e-14 * expected.abs().max(1.0),
                "shot {shot}, {i}"
            );
        }
    }
}

/// `draw` for Uniform01 is exactly q*_i + (m · sigma_i) · U_i with the stream's uniforms
/// assigned to the perturbed components in task order.
#[test]
fn uniform_draw_matches_formula_exactly() {
    let sigma = [None, Some(0.3), None, None, Some(0.02), None, Some(0.01)];
    let model = NoiseModel::new(Distribution::Uniform01, sigma, None).expect("valid");
    let multiplier = 3.0;
    let q_star = TaskVector::TABLE3;
    for shot in 0..200 {
        let mut rng = shot_rng(8, 2, shot);
        let mut expected = q_star;
        for i in [1, 4, 6] {
            let u: f64 = rng.random();
            expected.0[i] += multiplier * sigma[i].unwrap_or(0.0) * u;
        }
        assert_eq!(
            bits(&model.draw(&q_star, multiplier, 8, 2, shot)),
            bits(&expected)
        );
    }
}

#[test]
fn multiplier_zero_returns_q_star_exactly() {
    let q_star = TaskVector::TABLE3;
    let uniform =
        NoiseModel::new(Distribution::Uniform01, [Some(0.5); N_TASK], None).expect("valid");
    for model in [gaussian_all_seven(), uniform] {
        for shot in 0..100 {
            assert_eq!(bits(&model.draw(&q_star, 0.0, 1, 0, shot)), bits(&q_star));
        }
    }
}

/// A perturbed component with sigma 0 stays at q* but still consumes its draw, so the
/// other (uncorrelated) components' draws are unchanged.
#[test]
fn zero_sigma_keeps_other_components_draws() {
    let with = [
        Some(0.5),
        Some(0.25),
        Some(0.5),
        None,
        None,
        None,
        Some(0.005),
    ];
    let mut zeroed = with;
    zeroed[Component::CO.index()] = Some(0.0);
    for distribution in [Distribution::Gaussian, Distribution::Uniform01] {
        let a = NoiseModel::new(distribution, with, None).expect("valid");
        let b = NoiseModel::new(distribution, zeroed, None).expect("valid");
        for shot in 0..100 {
            let qa = a.draw(&TaskVector::TABLE3, 1.0, 3, 0, shot);
            let qb = b.draw(&TaskVector::TABLE3, 1.0, 3, 0, shot);
            assert_eq!(qb.c_o(), TaskVector::TABLE3.c_o());
            assert_ne!(qa.c_o(), TaskVector::TABLE3.c_o());
            for c in [Component::KappaO, Component::KappaA, Component::YP0] {
                assert_eq!(
                    qa.get(c).to_bits(),
                    qb.get(c).to_bits(),
                    "{distribution:?} {c} shot {shot}"
                );
            }
        }
    }
}
