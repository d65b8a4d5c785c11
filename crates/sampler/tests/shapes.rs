//! The lognormal and truncated-Gaussian distributions: signs kept, draws reproducible and
//! independent between components, and sample moments (mean, variance, third and fourth
//! central moments) in agreement with `NoiseModel::moments` within 4 standard errors.

use airgem_core::goal::{validate, ShotConfig};
use airgem_core::task::{Component, TaskVector, N_TASK};
use airgem_sampler::{Distribution, NoiseError, NoiseModel};
use nalgebra::DMatrix;

mod common;
use common::bits;

const K: f64 = 4.0;

#[test]
fn serde_names_and_correlation_rejected() {
    for (d, name) in [
        (Distribution::Lognormal, "lognormal"),
        (Distribution::TruncatedGaussian, "truncated_gaussian"),
        (Distribution::Gaussian, "gaussian"),
        (Distribution::Uniform01, "uniform01"),
    ] {
        assert_eq!(serde_json::to_string(&d).unwrap(), format!("\"{name}\""));
        assert_eq!(
            serde_json::from_str::<Distribution>(&format!("\"{name}\"")).unwrap(),
            d
        );
        assert_eq!(d.name(), name);
    }
    for d in [Distribution::Lognormal, Distribution::TruncatedGaussian] {
        let err =
            NoiseModel::new(d, [Some(0.1); N_TASK], Some(DMatrix::identity(7, 7))).unwrap_err();
        assert_eq!(err, NoiseError::CorrelationNotSupported { distribution: d });
        assert!(err.to_string().contains(d.name()), "{err}");
        // No fixed covariance: NaN, so that nobody scales it by m^2 by mistake.
        let m = NoiseModel::new(d, [Some(0.1); N_TASK], None).unwrap();
        assert!(m.covariance()[(0, 0)].is_nan() && m.mean_offset()[0].is_nan());
    }
}

/// Relative sigma = 1 on all seven components: Gaussian noise makes stiffness and
/// damping negative in most shots; the new shapes never do.
#[test]
fn positive_parameters_stay_positive() {
    let q_star = TaskVector::TABLE3;
    let cfg = ShotConfig::default();
    let rel = |c: Component| Some(q_star.get(c).abs());
    let sigma_si: [Option<f64>; N_TASK] = Component::ALL.map(rel);
    let cases = [
        (Distribution::Gaussian, sigma_si),
        (Distribution::TruncatedGaussian, sigma_si),
        (Distribution::Lognormal, [Some(1.0); N_TASK]),
    ];
    for (d, sigma) in cases {
        let model = NoiseModel::new(d, sigma, None).unwrap();
        let mut negative = 0;
        let mut flipped = 0;
        for shot in 0..3000 {
            let q = model.draw(&q_star, 1.0, 11, 0, shot);
            if let Err(e) = validate(&q, &cfg) {
                if e.to_string().contains("must be >= 0") {
                    negative += 1;
                }
            }
            if (0..N_TASK).any(|i| q.0[i].signum() != q_star.0[i].signum() || q.0[i] == 0.0) {
                flipped += 1;
            }
        }
        eprintln!("{d:?}: {negative} of 3000 shots with a negative stiffness or damping, {flipped} with a sign change");
        match d {
            Distribution::Gaussian => assert!(negative > 1000),
            _ => assert_eq!((negative, flipped), (0, 0), "{d:?}"),
        }
    }
}

#[test]
fn draws_are_reproducible_and_components_independent() {
    let q_star = TaskVector::TABLE3;
    for d in [Distribution::Lognormal, Distribution::TruncatedGaussian] {
        let scale = |i: usize| match d {
            Distribution::Lognormal => 0.4,
            _ => 0.8 * q_star.0[i].abs(),
        };
        let all: [Option<f64>; N_TASK] = std::array::from_fn(|i| Some(scale(i)));
        let mut zeroed = all;
        zeroed[Component::CO.index()] = Some(0.0);
        let (a, b) = (
            NoiseModel::new(d, all, None).unwrap(),
            NoiseModel::new(d, zeroed, None).unwrap(),
        );
        for shot in 0..200 {
            let qa = a.draw(&q_star, 1.0, 3, 2, shot);
            // Same triple, same bits; multiplier 0 returns q*.
            assert_eq!(bits(&qa), bits(&a.draw(&q_star, 1.0, 3, 2, shot)));
            assert_eq!(bits(&a.draw(&q_star, 0.0, 3, 2, shot)), bits(&q_star));
            // A zeroed component stays at q* and leaves the others' draws alone.
            let qb = b.draw(&q_star, 1.0, 3, 2, shot);
            assert_eq!(qb.c_o(), q_star.c_o());
            for c in Component::ALL.into_iter().filter(|c| *c != Component::CO) {
                assert_eq!(qa.get(c).to_bits(), qb.get(c).to_bits(), "{d:?} {c}");
            }
        }
    }
}

/// Sample central moments m_k of one component, and the standard errors of m_2..m_4
/// from the sample's own higher moments (SE(m_k) = sqrt(Var((x - mean)^k) / N)).
fn sample_moments(xs: &[f64]) -> ([f64; 5], [f64; 5]) {
    let n = xs.len() as f64;
    let mean = xs.iter().sum::<f64>() / n;
    let mut m = [0.0; 9];
    for x in xs {
        let d = x - mean;
        let mut p = 1.0;
        for mk in m.iter_mut() {
            *mk += p / n;
            p *= d;
        }
    }
    let central = [mean, 0.0, m[2], m[3], m[4]];
    let se = [
        (m[2] / n).sqrt(),
        0.0,
        ((m[4] - m[2] * m[2]) / n).sqrt(),
        ((m[6] - m[3] * m[3]) / n).sqrt(),
        ((m[8] - m[4] * m[4]) / n).sqrt(),
    ];
    (central, se)
}

#[test]
fn sample_moments_match_the_exact_moments() {
    const N: u64 = 200_000;
    // (q*_i, sigma_i, multiplier) per component: positive and negative q*, light and
    // heavy truncation, small and large log-std.
    let q_star = TaskVector([10.0, 5.0, 10.0, 0.3, 0.7227, -1.4454, 0.4466]);
    let cases: [(Distribution, [f64; N_TASK], f64); 2] = [
        (
            Distribution::Lognormal,
            [0.05, 0.2, 0.5, 0.3, 0.1, 0.25, 0.4],
            1.0,
        ),
        (
            Distribution::TruncatedGaussian,
            [2.0, 5.0, 20.0, 0.1, 0.5, 3.0, 0.4466],
            1.5,
        ),
    ];
    for (d, sigma, m) in cases {
        let model = NoiseModel::new(d, sigma.map(Some), None).unwrap();
        let exact = model.moments(&q_star, m);
        let rows: Vec<TaskVector> = (0..N).map(|s| model.draw(&q_star, m, 99, 4, s)).collect();
        for i in 0..N_TASK {
            let xs: Vec<f64> = rows.iter().map(|q| q.0[i] - q_star.0[i]).collect();
            let (got, se) = sample_moments(&xs);
            let sd = exact.factor[i][i];
            let want = [
                exact.mean[i],
                0.0,
                sd * sd,
                exact.skewness[i] * sd.powi(3),
                (exact.excess_kurtosis[i] + 3.0) * sd.powi(4),
            ];
            eprintln!(
                "{d:?} component {i}: mean {:.4e}/{:.4e}, var {:.4e}/{:.4e}, skew {:.3}, ex. kurt {:.3}",
                got[0], want[0], got[2], want[2], exact.skewness[i], exact.excess_kurtosis[i]
            );
            for k in [0, 2, 3, 4] {
                assert!(
                    (got[k] - want[k]).abs() < K * se[k],
                    "{d:?} component {i}, moment {k}: sample {} vs exact {} (SE {})",
                    got[k],
                    want[k],
                    se[k]
                );
            }
            // The test has power: the skewness is many SE from 0 where it should be.
            if exact.skewness[i].abs() > 0.3 {
                assert!(want[3].abs() > 10.0 * se[3], "{d:?} {i}: no power");
            }
        }
    }
}

/// `moments` agrees with the fixed moments where those exist (Gaussian, uniform01: mean
/// m mu_1, covariance m^2 Sigma_1), and its `std` is the standard deviation, not the
/// uniform01 width: what `scale: "sigma"` must use.
#[test]
fn moments_agree_with_the_fixed_moments_and_std_is_a_std() {
    let q_star = TaskVector::TABLE3;
    let rho = DMatrix::from_row_slice(2, 2, &[1.0, 0.4, 0.4, 1.0]);
    let mut sigma = [None; N_TASK];
    sigma[Component::KappaO.index()] = Some(0.5);
    sigma[Component::YP0.index()] = Some(0.01);
    let gaussian = NoiseModel::new(Distribution::Gaussian, sigma, Some(rho)).unwrap();
    let uniform = NoiseModel::new(Distribution::Uniform01, sigma, None).unwrap();
    let m = 1.7;
    for model in [&gaussian, &uniform] {
        let mo = model.moments(&q_star, m);
        let cov = mo.covariance();
        for (i, row) in cov.iter().enumerate() {
            assert!((mo.mean[i] - m * model.mean_offset()[i]).abs() <= 1e-15);
            for (j, c) in row.iter().enumerate() {
                let want = m * m * model.covariance()[(i, j)];
                assert!((c - want).abs() <= 1e-15 * want.abs().max(1e-30), "{i},{j}");
            }
        }
    }
    let std = uniform.moments(&q_star, 1.0).std();
    assert_eq!(std[Component::KappaO.index()], 0.5 / 12f64.sqrt());
    assert_eq!(std[Component::YP0.index()], 0.01 / 12f64.sqrt());
    assert_eq!(std[Component::CO.index()], 0.0);
    let std = gaussian.moments(&q_star, 1.0).std();
    assert!((std[Component::KappaO.index()] - 0.5).abs() < 1e-15);
    assert!((std[Component::YP0.index()] - 0.01).abs() < 1e-17);
}
