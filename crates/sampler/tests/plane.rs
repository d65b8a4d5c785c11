//! The sampler at the plane task's n = 8: a model built for `Plane::SPEC`
//! perturbs x_p0 and y_p0 like any other component, the k-th draw of a
//! shot's stream feeds the k-th perturbed component in task order (so a
//! plane model draws, for the components it shares with a line model, the
//! line model's numbers bit for bit), and its sample mean and covariance
//! agree with `mean_offset()` / `covariance()` (or `moments_of`) within 4
//! standard errors. Every expectation is computed here from the sigmas, the
//! correlation and the raw shot stream, never read back from the model.

use airgem_core::task::{plane, Line, Plane, Task, TaskVector, N_TASK};
use airgem_sampler::{shot_rng, Distribution, NoiseModel};
use nalgebra::{DMatrix, SMatrix};
use rand::RngExt;
use rand_distr::StandardNormal;

const N8: usize = plane::N;
/// Draws per Monte-Carlo check.
const DRAWS: u64 = 200_000;
/// Tolerance in standard errors.
const K: f64 = 4.0;

/// A positive-definite 8 x 8 correlation with every entry non-zero and
/// mixed signs: D R D with R_ij = 0.55^|i-j| (AR(1)) and D = diag(+-1).
fn rho8() -> DMatrix<f64> {
    let sign = [1.0, -1.0, 1.0, 1.0, -1.0, 1.0, -1.0, 1.0];
    DMatrix::from_fn(N8, N8, |i, j| {
        sign[i] * sign[j] * 0.55f64.powi((i as i32 - j as i32).abs())
    })
}

/// Plausible plane sigmas (SI units): impedances, angles, puck position.
const SIGMA8: [f64; N8] = [0.5, 0.25, 0.7, 0.1, 0.02, 0.03, 0.01, 0.015];

/// Sample mean and unbiased sample covariance of the rows.
fn sample_moments(rows: &[[f64; N8]]) -> ([f64; N8], SMatrix<f64, N8, N8>) {
    let n = rows.len() as f64;
    let mut mean = [0.0; N8];
    for r in rows {
        for i in 0..N8 {
            mean[i] += r[i] / n;
        }
    }
    let mut cov = SMatrix::<f64, N8, N8>::zeros();
    for r in rows {
        for i in 0..N8 {
            for j in 0..N8 {
                cov[(i, j)] += (r[i] - mean[i]) * (r[j] - mean[j]) / (n - 1.0);
            }
        }
    }
    (mean, cov)
}

#[test]
fn a_plane_model_perturbs_x_p0_and_y_p0() {
    let (s_x, s_y, m) = (0.01, 0.02, 1.5);
    let mut sigma = [None; N8];
    sigma[plane::X_P0] = Some(s_x);
    sigma[plane::Y_P0] = Some(s_y);
    let model = NoiseModel::for_task(Plane::SPEC, Distribution::Gaussian, sigma, None).unwrap();
    assert_eq!(model.task().name, "plane");
    let names: Vec<&str> = model.perturbed().iter().map(|c| c.name()).collect();
    assert_eq!(names, ["x_p0", "y_p0"]);
    assert_eq!(model.sigma(), [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, s_x, s_y]);

    let q_star = plane::DEFAULT_Q;
    for shot in 0..50 {
        let q = model.perturb(&q_star, m, 7, 2, shot);
        // The first two standard normals of the shot, to x_p0 then y_p0.
        let mut rng = shot_rng(7, 2, shot);
        let z0: f64 = rng.sample(StandardNormal);
        let z1: f64 = rng.sample(StandardNormal);
        let dx = q[plane::X_P0] - q_star[plane::X_P0];
        let dy = q[plane::Y_P0] - q_star[plane::Y_P0];
        assert!(dx != 0.0 && dy != 0.0, "shot {shot}: the puck did not move");
        assert_eq!(
            q[plane::X_P0].to_bits(),
            (q_star[plane::X_P0] + m * (s_x * z0)).to_bits()
        );
        assert_eq!(
            q[plane::Y_P0].to_bits(),
            (q_star[plane::Y_P0] + m * (s_y * z1)).to_bits()
        );
        for i in 0..plane::X_P0 {
            assert_eq!(q[i].to_bits(), q_star[i].to_bits(), "component {i} moved");
        }
    }

    // The same with the other shapes: the k-th uniform / normal to the k-th
    // perturbed component.
    let uniform = NoiseModel::for_task(Plane::SPEC, Distribution::Uniform01, sigma, None).unwrap();
    let lognormal =
        NoiseModel::for_task(Plane::SPEC, Distribution::Lognormal, sigma, None).unwrap();
    let q = uniform.perturb(&q_star, m, 7, 2, 3);
    let mut rng = shot_rng(7, 2, 3);
    let (u0, u1): (f64, f64) = (rng.random(), rng.random());
    assert_eq!(q[6], q_star[6] + m * s_x * u0);
    assert_eq!(q[7], q_star[7] + m * s_y * u1);
    let q = lognormal.perturb(&q_star, m, 7, 2, 3);
    let mut rng = shot_rng(7, 2, 3);
    let (z0, z1): (f64, f64) = (rng.sample(StandardNormal), rng.sample(StandardNormal));
    assert_eq!(q[6], q_star[6] * (m * s_x * z0).exp());
    assert_eq!(q[7], q_star[7] * (m * s_y * z1).exp());
}

/// A correlated draw at n = 8 is q* + m L z with L = diag(sigma) chol(rho)
/// (here from nalgebra's own factorisation) and z the shot's first 8
/// standard normals.
#[test]
fn correlated_plane_draw_is_the_scaled_cholesky_factor_times_the_stream() {
    let model = NoiseModel::for_task(
        Plane::SPEC,
        Distribution::Gaussian,
        SIGMA8.map(Some),
        Some(rho8()),
    )
    .unwrap();
    let chol = rho8().cholesky().expect("positive definite").l();
    let q_star = plane::DEFAULT_Q;
    let m = 2.0;
    for shot in 0..20 {
        let q = model.perturb(&q_star, m, 11, 0, shot);
        let mut rng = shot_rng(11, 0, shot);
        let z: [f64; N8] = std::array::from_fn(|_| rng.sample(StandardNormal));
        for i in 0..N8 {
            let expected: f64 = (0..=i).map(|j| SIGMA8[i] * chol[(i, j)] * z[j]).sum();
            let got = (q[i] - q_star[i]) / m;
            assert!(
                (got - expected).abs() <= 1e-12 * (1.0 + q_star[i].abs()),
                "shot {shot}, component {i}: {got} vs {expected}"
            );
        }
    }
}

/// Line and plane models with the same sigmas and correlation on the
/// same perturbed positions draw, for every shape and shot, the same bits.
#[test]
fn a_plane_model_draws_the_line_models_numbers_on_the_shared_components() {
    let line_q = TaskVector::TABLE3.0;
    // The plane's q*: the line's first six, and the line's y_p0 for both
    // puck coordinates, so a plane coordinate fed the line's y_p0 draw is
    // compared bit for bit too.
    let mut plane_q = plane::DEFAULT_Q;
    plane_q[..6].copy_from_slice(&line_q[..6]);
    plane_q[plane::X_P0] = line_q[6];
    plane_q[plane::Y_P0] = line_q[6];
    #[rustfmt::skip]
    let rho3 = DMatrix::from_row_slice(3, 3, &[
         1.0, 0.4, -0.3,
         0.4, 1.0,  0.2,
        -0.3, 0.2,  1.0,
    ]);
    // (line positions, plane positions) perturbed with the same sigmas in
    // the same order.
    let cases: [([usize; 3], [usize; 3]); 3] = [
        // Only the shared six.
        ([0, 2, 4], [0, 2, 4]),
        // y_p0 in both.
        ([1, 4, 6], [1, 4, plane::Y_P0]),
        // The line's y_p0 against the plane's x_p0: both third perturbed.
        ([0, 5, 6], [0, 5, plane::X_P0]),
    ];
    let sig = [0.5, 0.04, 0.01];
    for (line_at, plane_at) in cases {
        for d in Distribution::ALL {
            let mut ls = [None; N_TASK];
            let mut ps = [None; N8];
            for k in 0..3 {
                ls[line_at[k]] = Some(sig[k]);
                ps[plane_at[k]] = Some(sig[k]);
            }
            let rho = (d == Distribution::Gaussian).then(|| rho3.clone());
            let line = NoiseModel::new(d, ls, rho.clone()).unwrap();
            let plane = NoiseModel::for_task(Plane::SPEC, d, ps, rho).unwrap();
            for shot in 0..300 {
                let (seed, level) = (99, shot % 4);
                let ql = line.draw(&TaskVector(line_q), 1.7, seed, level, shot).0;
                let qp = plane.perturb(&plane_q, 1.7, seed, level, shot);
                for k in 0..3 {
                    assert_eq!(
                        ql[line_at[k]].to_bits(),
                        qp[plane_at[k]].to_bits(),
                        "{d:?}, case {line_at:?}, shot {shot}, perturbed #{k}"
                    );
                    assert_ne!(qp[plane_at[k]], plane_q[plane_at[k]]);
                }
                for i in (0..N8).filter(|i| !plane_at.contains(i)) {
                    assert_eq!(qp[i].to_bits(), plane_q[i].to_bits(), "{d:?}: {i} moved");
                }
            }
            // The moments of the shared positions agree bit for bit as well.
            let (ml, mp) = (
                line.moments(&TaskVector(line_q), 1.7),
                plane.moments_of(&plane_q, 1.7),
            );
            for a in 0..3 {
                let (li, pi) = (line_at[a], plane_at[a]);
                assert_eq!(ml.mean[li].to_bits(), mp.mean[pi].to_bits());
                assert_eq!(ml.skewness[li].to_bits(), mp.skewness[pi].to_bits());
                for b in 0..3 {
                    let (lj, pj) = (line_at[b], plane_at[b]);
                    assert_eq!(ml.factor[li][lj].to_bits(), mp.factor[pi][pj].to_bits());
                    assert_eq!(
                        line.covariance()[(li, lj)].to_bits(),
                        plane.covariance()[(pi, pj)].to_bits()
                    );
                }
            }
        }
    }
}

#[test]
fn correlated_gaussian_at_n8_matches_covariance_within_standard_errors() {
    let rho = rho8();
    let model = NoiseModel::for_task(
        Plane::SPEC,
        Distribution::Gaussian,
        SIGMA8.map(Some),
        Some(rho.clone()),
    )
    .unwrap();
    // The model's moments are sigma_i sigma_j rho_ij and 0.
    let cov = model.covariance();
    for i in 0..N8 {
        assert_eq!(model.mean_offset()[i], 0.0);
        for j in 0..N8 {
            let expected = SIGMA8[i] * SIGMA8[j] * rho[(i, j)];
            assert!(
                (cov[(i, j)] - expected).abs() <= 1e-15 * expected.abs(),
                "({i},{j})"
            );
        }
    }

    let (q_star, m) = (plane::DEFAULT_Q, 1.5);
    let rows: Vec<[f64; N8]> = (0..DRAWS)
        .map(|shot| model.perturb(&q_star, m, 2026, 1, shot))
        .collect();
    let (mean, sample) = sample_moments(&rows);
    let n = DRAWS as f64;
    let c = cov * (m * m);
    for i in 0..N8 {
        let expected = q_star[i] + m * model.mean_offset()[i];
        let se = (c[(i, i)] / n).sqrt();
        let err = mean[i] - expected;
        assert!(err.abs() < K * se, "mean {i}: {err:e} vs SE {se:e}");
        for j in 0..N8 {
            // Var of a Gaussian sample covariance: (C_ii C_jj + C_ij^2) / n.
            let se = ((c[(i, i)] * c[(j, j)] + c[(i, j)].powi(2)) / n).sqrt();
            let err = sample[(i, j)] - c[(i, j)];
            assert!(err.abs() < K * se, "cov ({i},{j}): {err:e} vs SE {se:e}");
        }
    }
    // The correlation is resolved: rho_67 (x_p0, y_p0) = -0.55 is many SE
    // from 0, so a sampler that drew the puck's coordinates independently
    // would fail the check above.
    let se67 = ((c[(6, 6)] * c[(7, 7)]) / n).sqrt();
    assert!(c[(6, 7)].abs() > 50.0 * se67);
}

#[test]
fn uniform01_at_n8_matches_mean_offset_and_covariance_within_standard_errors() {
    let model =
        NoiseModel::for_task(Plane::SPEC, Distribution::Uniform01, SIGMA8.map(Some), None).unwrap();
    // Width w: mean w/2, variance w^2/12, independent components.
    for (i, s) in SIGMA8.iter().enumerate() {
        assert_eq!(model.mean_offset()[i], s / 2.0);
        for j in 0..N8 {
            let expected = if i == j { s * s / 12.0 } else { 0.0 };
            assert_eq!(model.covariance()[(i, j)], expected, "({i},{j})");
        }
    }

    let (q_star, m) = (plane::DEFAULT_Q, 1.5);
    let rows: Vec<[f64; N8]> = (0..DRAWS)
        .map(|shot| model.perturb(&q_star, m, 2026, 2, shot))
        .collect();
    let (mean, sample) = sample_moments(&rows);
    let n = DRAWS as f64;
    let c = model.covariance() * (m * m);
    for i in 0..N8 {
        let w = m * SIGMA8[i];
        // Every draw stays within [q*, q* + w] (w included for rounding).
        assert!(rows
            .iter()
            .all(|r| r[i] >= q_star[i] && r[i] <= q_star[i] + w));
        let expected = q_star[i] + m * model.mean_offset()[i];
        let se = (c[(i, i)] / n).sqrt();
        let err = mean[i] - expected;
        assert!(err.abs() < K * se, "mean {i}: {err:e} vs SE {se:e}");
        // Var of the sample variance of U(0, w): (mu4 - sigma^4) / n = w^4 / (180 n).
        let se = w * w / (180.0 * n).sqrt();
        let err = sample[(i, i)] - c[(i, i)];
        assert!(err.abs() < K * se, "var {i}: {err:e} vs SE {se:e}");
        for j in (0..N8).filter(|&j| j != i) {
            let se = (c[(i, i)] * c[(j, j)] / n).sqrt();
            assert!(sample[(i, j)].abs() < K * se, "cov ({i},{j})");
        }
    }
}

/// Lognormal and truncated Gaussian have no fixed covariance (NaN on the
/// perturbed components); their `moments_of` at q* gives the mean and the
/// std that the samples match, the puck's coordinates included.
#[test]
fn lognormal_and_truncated_at_n8_match_moments_of_within_standard_errors() {
    // x_p0 = 0.08 m with a truncated sigma of 0.06 m: truncation at 0 is
    // 1.3 sigma away and shifts the mean noticeably.
    let cases = [
        (
            Distribution::Lognormal,
            [0.1, 0.2, 0.05, 0.3, 0.1, 0.05, 0.2, 0.1],
        ),
        (
            Distribution::TruncatedGaussian,
            [5.0, 3.0, 2.0, 1.0, 0.3, 0.5, 0.06, 0.2],
        ),
    ];
    let q_star = plane::DEFAULT_Q;
    let n = DRAWS as f64;
    for (d, s) in cases {
        let model = NoiseModel::for_task(Plane::SPEC, d, s.map(Some), None).unwrap();
        assert!(model.mean_offset().iter().all(|x| x.is_nan()));
        let mo = model.moments_of(&q_star, 1.0);
        let std = mo.std();
        let rows: Vec<[f64; N8]> = (0..DRAWS)
            .map(|shot| model.perturb(&q_star, 1.0, 5, 0, shot))
            .collect();
        let (mean, sample) = sample_moments(&rows);
        for i in 0..N8 {
            assert!(rows.iter().all(|r| r[i].signum() == q_star[i].signum()));
            let se = std[i] / n.sqrt();
            let err = mean[i] - (q_star[i] + mo.mean[i]);
            assert!(err.abs() < K * se, "{d:?} mean {i}: {err:e} vs SE {se:e}");
            // Var of the sample variance: sigma^4 (kurtosis_excess + 2) / n.
            let var = std[i] * std[i];
            let se = var * ((mo.excess_kurtosis[i] + 2.0) / n).sqrt();
            let err = sample[(i, i)] - var;
            assert!(err.abs() < K * se, "{d:?} var {i}: {err:e} vs SE {se:e}");
        }
        if d == Distribution::TruncatedGaussian {
            // The truncation's mean shift on x_p0 is resolved (> 10 SE).
            assert!(mo.mean[plane::X_P0] > 10.0 * std[plane::X_P0] / n.sqrt());
        }
    }
}

#[test]
fn a_line_model_from_for_task_is_new() {
    let sigma = [Some(0.5), None, Some(0.8), None, None, None, Some(0.01)];
    #[rustfmt::skip]
    let rho = DMatrix::from_row_slice(3, 3, &[1.0, 0.5, -0.3, 0.5, 1.0, 0.2, -0.3, 0.2, 1.0]);
    let a = NoiseModel::new(Distribution::Gaussian, sigma, Some(rho.clone())).unwrap();
    let b = NoiseModel::for_task(Line::SPEC, Distribution::Gaussian, sigma, Some(rho)).unwrap();
    assert_eq!(a, b);
    assert_eq!(a.task().name, "line");
    // Their errors read the same, the line's naming its `Component`s.
    let bad = DMatrix::from_row_slice(3, 3, &[1.0, 0.9, 0.9, 0.9, 1.0, -0.9, 0.9, -0.9, 1.0]);
    let ea = NoiseModel::new(Distribution::Gaussian, sigma, Some(bad.clone())).unwrap_err();
    let eb =
        NoiseModel::for_task(Line::SPEC, Distribution::Gaussian, sigma, Some(bad)).unwrap_err();
    assert_eq!(ea.to_string(), eb.to_string());
    assert!(ea.to_string().contains("at row 2 (y_p0)"), "{ea}");
}
