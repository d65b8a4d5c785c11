//! Sample moments of many draws agree with the model within their standard errors.
//!
//! Every tolerance is 4 standard errors of the estimator, computed from the model's
//! own moments (never a hand-picked loose bound). The draws are seeded, so each test is
//! deterministic; 4 SE makes a correct implementation pass with probability ~1 - 6e-5 per
//! checked quantity for a fresh seed, while any systematic error of a few per cent in a
//! sigma, a correlation or the bias is many SE away at N = 200,000.

use airgem_core::task::{Component, TaskVector, N_TASK};
use airgem_sampler::{Distribution, NoiseModel};
use nalgebra::{DMatrix, SMatrix};

const N: u64 = 200_000;
const K: f64 = 4.0;

/// Sample mean and unbiased sample covariance of the rows.
fn moments(rows: &[[f64; N_TASK]]) -> ([f64; N_TASK], SMatrix<f64, N_TASK, N_TASK>) {
    let n = rows.len() as f64;
    let mut mean = [0.0; N_TASK];
    for r in rows {
        for i in 0..N_TASK {
            mean[i] += r[i] / n;
        }
    }
    let mut cov = SMatrix::<f64, N_TASK, N_TASK>::zeros();
    for r in rows {
        for i in 0..N_TASK {
            for j in 0..N_TASK {
                cov[(i, j)] += (r[i] - mean[i]) * (r[j] - mean[j]) / (n - 1.0);
            }
        }
    }
    (mean, cov)
}

#[test]
fn gaussian_moments_match_sigma_and_correlation() {
    use Component::{KappaA, KappaO, YP0};
    let q_star = TaskVector::TABLE3;
    let multiplier = 1.5;
    let (s_ko, s_ka, s_yp) = (0.5, 0.8, 0.01); // N m/rad, N m/rad, m
    let mut sigma = [None; N_TASK];
    sigma[KappaO.index()] = Some(s_ko);
    sigma[KappaA.index()] = Some(s_ka);
    sigma[YP0.index()] = Some(s_yp);
    #[rustfmt::skip]
    let rho = DMatrix::from_row_slice(3, 3, &[
         1.0, 0.5, -0.3,
         0.5, 1.0,  0.2,
        -0.3, 0.2,  1.0,
    ]);
    let model = NoiseModel::new(Distribution::Gaussian, sigma, Some(rho.clone())).expect("valid");

    let rows: Vec<[f64; N_TASK]> = (0..N)
        .map(|shot| model.draw(&q_star, multiplier, 2024, 1, shot).0)
        .collect();

    // Unperturbed components are exactly q*.
    for c in [
        Component::CO,
        Component::CA,
        Component::ThetaO0,
        Component::ThetaA0,
    ] {
        assert!(
            rows.iter()
                .all(|r| r[c.index()].to_bits() == q_star.get(c).to_bits()),
            "{c}"
        );
    }

    let (mean, cov) = moments(&rows);
    let n = N as f64;
    let perturbed = [(KappaO, s_ko), (KappaA, s_ka), (YP0, s_yp)];
    for &(c, s) in &perturbed {
        let i = c.index();
        let se = multiplier * s / n.sqrt();
        let err = mean[i] - q_star.get(c);
        assert!(err.abs() < K * se, "mean of {c}: off by {err:e}, SE {se:e}");
    }
    for (a, &(ci, si)) in perturbed.iter().enumerate() {
        for (b, &(cj, sj)) in perturbed.iter().enumerate() {
            let (i, j) = (ci.index(), cj.index());
            let expected = multiplier * multiplier * si * sj * rho[(a, b)];
            // The model reports the same covariance (at multiplier 1).
            let reported = multiplier * multiplier * model.covariance()[(i, j)];
            assert!(
                (reported - expected).abs() <= 1e-15 * expected.abs(),
                "{ci},{cj}"
            );
            // Normal theory: Var(S_ij) = (S_ii S_jj + S_ij^2) / N to leading order
            // (2 S_ii^2 / N on the diagonal).
            let var_ii = (multiplier * si).powi(2);
            let var_jj = (multiplier * sj).powi(2);
            let se = ((var_ii * var_jj + expected * expected) / n).sqrt();
            let err = cov[(i, j)] - expected;
            assert!(
                err.abs() < K * se,
                "cov({ci},{cj}) = {:e}, expected {expected:e}, SE {se:e}",
                cov[(i, j)]
            );
        }
    }
    assert!(model.mean_offset().iter().all(|&m| m == 0.0));
}

#[test]
fn uniform01_moments_match_appendix_c() {
    use Component::{ThetaO0, CO};
    let q_star = TaskVector::TABLE3;
    let multiplier = 2.0;
    let (s_co, s_th) = (0.3, 0.02); // N m s/rad, rad: interval widths
    let mut sigma = [None; N_TASK];
    sigma[CO.index()] = Some(s_co);
    sigma[ThetaO0.index()] = Some(s_th);
    let model = NoiseModel::new(Distribution::Uniform01, sigma, None).expect("valid");

    let rows: Vec<[f64; N_TASK]> = (0..N)
        .map(|shot| model.draw(&q_star, multiplier, 77, 0, shot).0)
        .collect();

    for c in Component::ALL {
        let i = c.index();
        match c {
            CO | ThetaO0 => {
                let width = multiplier * model.sigma()[i];
                let lo = q_star.get(c);
                assert!(
                    rows.iter().all(|r| r[i] >= lo && r[i] < lo + width),
                    "{c} out of [q*, q*+w)"
                );
            }
            _ => assert!(
                rows.iter()
                    .all(|r| r[i].to_bits() == q_star.get(c).to_bits()),
                "{c}"
            ),
        }
    }

    let (mean, cov) = moments(&rows);
    let n = N as f64;
    let perturbed = [(CO, s_co), (ThetaO0, s_th)];
    for &(c, s) in &perturbed {
        let i = c.index();
        let w = multiplier * s;
        // Bias sigma/2 and variance sigma^2/12 (at multiplier 1), as the model reports.
        assert_eq!(model.mean_offset()[i], s / 2.0);
        assert_eq!(model.covariance()[(i, i)], s * s / 12.0);

        let se_mean = w / (12.0 * n).sqrt();
        let err = mean[i] - (q_star.get(c) + multiplier * model.mean_offset()[i]);
        assert!(
            err.abs() < K * se_mean,
            "mean of {c}: off by {err:e}, SE {se_mean:e}"
        );

        // Var(s^2) = (mu4 - sigma^4) / N with mu4 = w^4/80, sigma^4 = w^4/144: w^4 / (180 N).
        let se_var = w * w / (180.0 * n).sqrt();
        let expected = multiplier * multiplier * model.covariance()[(i, i)];
        let err = cov[(i, i)] - expected;
        assert!(
            err.abs() < K * se_var,
            "var of {c}: off by {err:e}, SE {se_var:e}"
        );
    }
    // Independent components: covariance 0 with SE (w1 w2 / 12) / sqrt(N).
    let (i, j) = (CO.index(), ThetaO0.index());
    let se = multiplier * multiplier * s_co * s_th / 12.0 / n.sqrt();
    assert!(
        cov[(i, j)].abs() < K * se,
        "cov(c_o, theta_o0) = {:e}, SE {se:e}",
        cov[(i, j)]
    );
    assert_eq!(model.covariance()[(i, j)], 0.0);
}
