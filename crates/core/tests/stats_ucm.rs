//! The population UCM split (`Geometry::population_ucm`) against the sample statistics
//! the summary computes, over seeded replications.

use airgem_core::gem::{Geometry, Scaling};
use airgem_core::task::{Component, TaskVector, N_TASK};

const GRAD: [f64; N_TASK] = [0.4, -0.2, 0.5, -0.3, 2.0, 1.5, 3.0];

fn geometry(subset: &[Component], scaling: Scaling, sigma: &[f64; N_TASK]) -> Geometry {
    let q = TaskVector::TABLE3;
    let s = scaling.resolve(&q.0, sigma, subset).unwrap();
    Geometry::new(q, GRAD, s, subset).unwrap()
}

/// The summary's sample dV: deviations from the sample mean in scaled coordinates.
fn sample_dv(geo: &Geometry, us: &[Vec<f64>]) -> f64 {
    let k = geo.subset.len();
    let n = us.len() as f64;
    let mean: Vec<f64> = (0..k)
        .map(|j| us.iter().map(|u| u[j]).sum::<f64>() / n)
        .collect();
    let (mut s_ort, mut s_tot) = (0.0, 0.0);
    for u in us {
        let e: Vec<f64> = u.iter().zip(&mean).map(|(a, m)| a - m).collect();
        let en: f64 = e.iter().zip(&geo.normal).map(|(a, b)| a * b).sum();
        s_ort += en * en;
        s_tot += e.iter().map(|a| a * a).sum::<f64>();
    }
    let kf = k as f64;
    let (vu, vo, vt) = (
        (s_tot - s_ort) / ((kf - 1.0) * (n - 1.0)),
        s_ort / (n - 1.0),
        s_tot / (kf * (n - 1.0)),
    );
    (vu - vo) / vt
}

#[test]
fn isotropic_noise_has_population_dv_zero_and_dvz_at_the_baseline() {
    // Relative sigma with nominal scaling: Sigma_u = s^2 I whatever the gradient.
    let q = TaskVector::TABLE3;
    let s = 0.01;
    let cov: [[f64; N_TASK]; N_TASK] = std::array::from_fn(|i| {
        std::array::from_fn(|j| if i == j { (s * q.0[i]).powi(2) } else { 0.0 })
    });
    for (subset, k) in [
        (&Component::ALL[..], 7.0),
        (
            &[Component::KappaO, Component::KappaA, Component::YP0][..],
            3.0,
        ),
    ] {
        let geo = geometry(subset, Scaling::Nominal, &[0.0; N_TASK]);
        let p = geo.population_ucm(&cov, 10_000).unwrap();
        let kf: f64 = k;
        assert!(p.dv.abs() < 1e-14, "{p:?}");
        assert!((p.dvz - 0.5 * (kf - 1.0).ln()).abs() < 1e-14);
        assert_eq!(p.dvz_baseline, 0.5 * (kf - 1.0).ln());
        let sd = (2.0 * kf / ((kf - 1.0) * 9_999.0)).sqrt();
        assert!((p.dv_sd / sd - 1.0).abs() < 1e-12, "{} vs {sd}", p.dv_sd);
        assert!((p.v_ucm - s * s).abs() < 1e-18 && (p.v_ort - s * s).abs() < 1e-18);
    }
    // The sweep's k = 7, N = 10,000: a spread of 0.0153 around 0, and dVz 0.896.
    let geo = geometry(&Component::ALL, Scaling::Nominal, &[0.0; N_TASK]);
    let p = geo.population_ucm(&cov, 10_000).unwrap();
    assert!((p.dv_sd - 0.0153).abs() < 1e-4 && (p.dvz - 0.8959).abs() < 1e-4);
}

#[test]
fn population_values_match_replicated_samples() {
    // Correlated Gaussian noise, sigma scaling, all seven components.
    let sigma = [0.5, 0.2, 0.4, 0.3, 0.05, 0.08, 0.01];
    let l: [[f64; N_TASK]; N_TASK] = std::array::from_fn(|i| {
        std::array::from_fn(|j| match j.cmp(&i) {
            std::cmp::Ordering::Less => 0.3 * sigma[i] * (((i + 2 * j) % 3) as f64 - 1.0),
            std::cmp::Ordering::Equal => sigma[i],
            std::cmp::Ordering::Greater => 0.0,
        })
    });
    let cov: [[f64; N_TASK]; N_TASK] = std::array::from_fn(|i| {
        std::array::from_fn(|j| (0..N_TASK).map(|m| l[i][m] * l[j][m]).sum())
    });
    let geo = geometry(&Component::ALL, Scaling::Sigma, &sigma);
    const N: u64 = 400;
    const R: usize = 400;
    let p = geo.population_ucm(&cov, N).unwrap();
    assert!(p.dv.abs() > 0.3, "the test needs a non-zero dV: {p:?}");
    let mut state = 0x0ACE_u64;
    let mut uniform = move || {
        state ^= state >> 12;
        state ^= state << 25;
        state ^= state >> 27;
        (state.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut normal = move || {
        let u1 = 1.0 - uniform();
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * uniform()).cos()
    };
    let dvs: Vec<f64> = (0..R)
        .map(|_| {
            let us: Vec<Vec<f64>> = (0..N)
                .map(|_| {
                    let z: [f64; N_TASK] = std::array::from_fn(|_| normal());
                    let q = TaskVector(std::array::from_fn(|i| {
                        TaskVector::TABLE3.0[i] + (0..N_TASK).map(|m| l[i][m] * z[m]).sum::<f64>()
                    }));
                    geo.scaled_deviation(&q)
                })
                .collect();
            sample_dv(&geo, &us)
        })
        .collect();
    let mean = dvs.iter().sum::<f64>() / R as f64;
    let sd = (dvs.iter().map(|d| (d - mean).powi(2)).sum::<f64>() / (R as f64 - 1.0)).sqrt();
    eprintln!(
        "population dV {:.4} (sd of the estimate {:.4}); {R} replications of {N} shots: mean {mean:.4}, sd {sd:.4}",
        p.dv, p.dv_sd
    );
    assert!((mean - p.dv).abs() < 4.0 * p.dv_sd / (R as f64).sqrt());
    // The sd of a sample sd over R replications is about sd / sqrt(2R) (3.5%).
    assert!((sd / p.dv_sd - 1.0).abs() < 0.15, "{sd} vs {}", p.dv_sd);
}
