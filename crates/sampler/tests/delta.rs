//! The delta-method moments (`airgem_core::gem::moments`) fed by the sampler's exact
//! noise moments (`NoiseModel::moments`) against Monte Carlo runs drawn by the sampler
//! itself: a cheap analytic goal function under lognormal and truncated-Gaussian noise,
//! and the real `lagrange` goal function at the sweep's level 0.1 (Gaussian) and under
//! uniform01 noise. In each case the shipped formula (`second_order_variance`, which has
//! no noise mean and no higher cumulants) is many standard errors off and the corrected
//! one is not.
//!
//! Numbers are printed with `cargo test -p airgem-sampler --test delta -- --nocapture`.

use airgem_core::gem::moments::{
    expand, expand_with, linear_variance, quadratic_moments, second_order_variance, Mat,
    RELATIVE_STEP,
};
use airgem_core::gem::{hessian, solve_for_target};
use airgem_core::goal::{shoot, ShotConfig};
use airgem_core::task::{Component, TaskVector, N_TASK};
use airgem_sampler::{Distribution, NoiseModel};

fn dot(a: &[f64; N_TASK], b: &[f64; N_TASK]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

const A: [f64; N_TASK] = [0.9, -0.4, 0.3, 0.7, -0.2, 0.5, 0.6];
const B: [f64; N_TASK] = [-0.3, 0.8, 0.5, -0.6, 0.4, 0.2, -0.7];

/// c1 exp(a.x) + c2 exp(b.x) in relative deviations x_i = gain (q_i - q*_i) / |q*_i|,
/// with its gradient and Hessian in q.
fn analytic(
    q_star: TaskVector,
    gain: f64,
) -> impl Fn(&[f64; N_TASK]) -> Result<(f64, [f64; N_TASK], Mat), ()> {
    move |q| {
        let s = q_star.0.map(|v| v.abs() / gain);
        let x: [f64; N_TASK] = std::array::from_fn(|i| (q[i] - q_star.0[i]) / s[i]);
        let (ea, eb) = (1.3 * dot(&A, &x).exp(), -0.6 * dot(&B, &x).exp());
        Ok((
            ea + eb,
            std::array::from_fn(|i| (ea * A[i] + eb * B[i]) / s[i]),
            std::array::from_fn(|i| {
                std::array::from_fn(|j| (ea * A[i] * A[j] + eb * B[i] * B[j]) / (s[i] * s[j]))
            }),
        ))
    }
}

/// Sample variance and its standard error sqrt((m4 - s^4) / N).
fn variance_with_se(ys: &[f64]) -> (f64, f64, f64) {
    let n = ys.len() as f64;
    let mean = ys.iter().sum::<f64>() / n;
    let (m2, m4) = ys.iter().fold((0.0, 0.0), |(a, b), y| {
        let c = (y - mean) * (y - mean);
        (a + c, b + c * c)
    });
    let var = m2 / (n - 1.0);
    (mean, var, ((m4 / n - var * var) / n).sqrt())
}

#[test]
fn analytic_goal_under_skewed_noise() {
    const N: u64 = 400_000;
    let q_star = TaskVector::TABLE3;
    // Lognormal: log-std 0.15. Truncated: std 0.6 |q*_i| before truncation, so that the
    // cut at 0 (1.7 std below q*) shapes the noise, on a function 4 times gentler.
    for (d, sigma, gain) in [
        (Distribution::Lognormal, [0.15; N_TASK], 1.0),
        (
            Distribution::TruncatedGaussian,
            q_star.0.map(|v| 0.6 * v.abs()),
            0.25,
        ),
    ] {
        let m = 1.0;
        let f = analytic(q_star, gain);
        let (f0, g, h) = f(&q_star.0).unwrap();
        let model = NoiseModel::new(d, sigma.map(Some), None).unwrap();
        let noise = model.moments(&q_star, m);
        let ys: Vec<f64> = (0..N)
            .map(|s| f(&model.draw(&q_star, m, 5, 0, s).0).unwrap().0 - f0)
            .collect();
        let (mean, var, se) = variance_with_se(&ys);
        let mean_se = (var / N as f64).sqrt();
        let cov = noise.covariance();
        let old = second_order_variance(&g, &h, &cov);
        let quad = quadratic_moments(&g, &h, &noise);
        let full = expand_with(&f, &q_star.0, &noise, RELATIVE_STEP)
            .unwrap()
            .moments(f0);
        let z = |v: f64| (v - var) / se;
        eprintln!(
            "{d:?}: MC var {var:.5e} +- {se:.1e} | linear {:.5e} | old {old:.5e} ({:+.1} SE) | quadratic {:.5e} ({:+.1} SE) | complete {:.5e} ({:+.1} SE)",
            linear_variance(&g, &cov),
            z(old),
            quad.variance,
            z(quad.variance),
            full.moments.variance,
            z(full.moments.variance),
        );
        eprintln!(
            "{d:?}: MC mean {mean:.5e} +- {mean_se:.1e} | quadratic {:.5e} | complete {:.5e}",
            quad.mean_shift, full.moments.mean_shift
        );
        assert!(
            z(old).abs() > 10.0,
            "{d:?}: the old formula should be far off"
        );
        assert!(
            z(full.moments.variance).abs() < 4.0,
            "{d:?}: complete variance"
        );
        assert!(
            (full.moments.mean_shift - mean).abs() < 4.0 * mean_se,
            "{d:?}: complete mean"
        );
    }
}

/// The sweep's operating point: Table 3 with kappa_a solved for y_final = 7 m.
fn sweep_q_star(cfg: &ShotConfig) -> TaskVector {
    solve_for_target(
        &TaskVector::TABLE3,
        cfg,
        7.0,
        Component::KappaA,
        None,
        1e-10,
    )
    .unwrap()
    .q_star
}

/// Monte Carlo of the real goal function with the quadratic model at q* as a control
/// variate: Var f = Var(Y_q) (exact, `quadratic_moments`) + [s^2(Y) - s^2(Y_q)], the
/// bracket estimated from the same draws with standard error sd(w) / sqrt(N),
/// w_i = (Y_i - mean Y)^2 - (Y_q,i - mean Y_q)^2.
struct ControlVariate {
    var: f64,
    se: f64,
    mean: f64,
    mean_se: f64,
    failed: usize,
}

fn control_variate(
    model: &NoiseModel,
    q_star: &TaskVector,
    m: f64,
    n: u64,
    cfg: &ShotConfig,
) -> ControlVariate {
    let h = hessian(q_star, cfg).unwrap();
    let noise = model.moments(q_star, m);
    let quad = quadratic_moments(&h.grad, &h.hessian, &noise);
    let (mut ys, mut yq) = (Vec::new(), Vec::new());
    let mut failed = 0;
    for s in 0..n {
        let q = model.draw(q_star, m, 20261214, 10, s);
        let Ok(shot) = shoot(&q, cfg) else {
            failed += 1;
            continue;
        };
        let d: [f64; N_TASK] = std::array::from_fn(|i| q.0[i] - q_star.0[i]);
        let hd: [f64; N_TASK] = std::array::from_fn(|i| dot(&h.hessian[i], &d));
        ys.push(shot.y_final - h.value);
        yq.push(dot(&h.grad, &d) + 0.5 * dot(&d, &hd));
    }
    let k = ys.len() as f64;
    let (my, mq) = (ys.iter().sum::<f64>() / k, yq.iter().sum::<f64>() / k);
    let w: Vec<f64> = ys
        .iter()
        .zip(&yq)
        .map(|(y, q)| (y - my) * (y - my) - (q - mq) * (q - mq))
        .collect();
    let (wm, wv, _) = variance_with_se(&w);
    // The mean with the same control: E Y = E Y_q (exact) + mean(Y - Y_q).
    let r: Vec<f64> = ys.iter().zip(&yq).map(|(y, q)| y - q).collect();
    let (rm, rv, _) = variance_with_se(&r);
    ControlVariate {
        var: quad.variance + wm * k / (k - 1.0),
        se: (wv / k).sqrt(),
        mean: quad.mean_shift + rm,
        mean_se: (rv / k).sqrt(),
        failed,
    }
}

/// Level 0.1 of experiments/sweep.json (Gaussian, sigma_i = |q*_i| times 0.1 on all
/// seven components): issue 9 measured old 2.0597, control-variate MC 2.0714 +- 0.0012,
/// complete O(eps^4) 2.0725 (std, m).
#[test]
fn real_goal_at_sweep_level_0_1() {
    let cfg = ShotConfig::default();
    let q_star = sweep_q_star(&cfg);
    let model = NoiseModel::new(
        Distribution::Gaussian,
        q_star.0.map(|v| Some(v.abs())),
        None,
    )
    .unwrap();
    let m = 0.1;
    let noise = model.moments(&q_star, m);
    let h = hessian(&q_star, &cfg).unwrap();
    let old = second_order_variance(&h.grad, &h.hessian, &noise.covariance());
    let full = expand(&q_star, &cfg, &noise).unwrap().moments(h.value);
    let mc = control_variate(&model, &q_star, m, 20_000, &cfg);
    let sd = |v: f64| v.sqrt();
    let se_std = mc.se / (2.0 * mc.var.sqrt());
    eprintln!(
        "sweep level 0.1: std old {:.5} | MC {:.5} +- {se_std:.5} ({} failed) | complete {:.5} (third-derivative term {:.4} m^2)",
        sd(old),
        sd(mc.var),
        mc.failed,
        sd(full.moments.variance),
        full.third_derivative_variance
    );
    eprintln!(
        "sweep level 0.1: mean shift quadratic {:.5} | MC {:.5} +- {:.5} | complete {:.5} (higher-order term {:.5} m)",
        quadratic_moments(&h.grad, &h.hessian, &noise).mean_shift,
        mc.mean,
        mc.mean_se,
        full.moments.mean_shift,
        full.higher_order_mean
    );
    // The finite-difference step: a third of and three times RELATIVE_STEP change the
    // third- and fourth-derivative terms by a small fraction of themselves.
    for step in [RELATIVE_STEP / 3.0, RELATIVE_STEP * 3.0] {
        let other = expand_with(
            |q| hessian(&TaskVector(*q), &cfg).map(|h| (h.value, h.grad, h.hessian)),
            &q_star.0,
            &noise,
            step,
        )
        .unwrap()
        .moments(h.value);
        let rel_t = other.third_derivative_variance / full.third_derivative_variance - 1.0;
        let rel_m = other.higher_order_mean / full.higher_order_mean - 1.0;
        eprintln!("step {step:e}: third-derivative variance term {rel_t:+.2e}, higher-order mean term {rel_m:+.2e} (relative change)");
        assert!(rel_t.abs() < 1e-3 && rel_m.abs() < 1e-3, "step {step}");
    }
    assert_eq!(mc.failed, 0);
    assert!(
        (sd(old) - sd(mc.var)).abs() > 6.0 * se_std,
        "the old std should be off"
    );
    assert!((sd(full.moments.variance) - sd(mc.var)).abs() < 4.0 * se_std);
    assert!((full.moments.mean_shift - mc.mean).abs() < 4.0 * mc.mean_se);
}

/// uniform01 on the real model (Appendix C's noise, width 0.2 |q*_i| on all seven
/// components, multipliers 1 and 3): the variance without the noise mean is far off.
#[test]
fn real_goal_under_uniform01() {
    let cfg = ShotConfig::default();
    let q_star = sweep_q_star(&cfg);
    let model = NoiseModel::new(
        Distribution::Uniform01,
        q_star.0.map(|v| Some(0.2 * v.abs())),
        None,
    )
    .unwrap();
    let h = hessian(&q_star, &cfg).unwrap();
    for m in [1.0, 3.0] {
        let noise = model.moments(&q_star, m);
        let old = second_order_variance(&h.grad, &h.hessian, &noise.covariance());
        let quad = quadratic_moments(&h.grad, &h.hessian, &noise);
        let full = expand(&q_star, &cfg, &noise).unwrap().moments(h.value);
        let mc = control_variate(&model, &q_star, m, 10_000, &cfg);
        let se_std = mc.se / (2.0 * mc.var.sqrt());
        let rel = |v: f64| v.sqrt() / mc.var.sqrt() - 1.0;
        eprintln!(
            "uniform01 x{m}: std MC {:.5} +- {se_std:.5} ({} failed) | old {:+.2}% | quadratic {:+.2}% | complete {:+.2}%",
            mc.var.sqrt(),
            mc.failed,
            100.0 * rel(old),
            100.0 * rel(quad.variance),
            100.0 * rel(full.moments.variance),
        );
        assert!((old.sqrt() - mc.var.sqrt()).abs() > 10.0 * se_std);
        assert!((full.moments.variance.sqrt() - mc.var.sqrt()).abs() < 4.0 * se_std);
    }
}
