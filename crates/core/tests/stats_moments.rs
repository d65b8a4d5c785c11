//! The delta-method moments (`gem::moments`) against a goal function whose
//! moments are known in closed form, f(q) = c1 exp(a.x) + c2 exp(b.x) with
//! x = q - q*, under Gaussian (correlated) and uniform01 noise, and against
//! a Monte Carlo of the same function.
//!
//! Each check shows the order of the error as the noise shrinks: the old
//! formula (`second_order_variance`, no noise mean) is off at O(eps^3) for
//! uniform noise, the quadratic model (`quadratic_moments`) at O(eps^4), and
//! the complete expansion (`Expansion::moments`) at O(eps^6). A formula of a
//! lower order than claimed fails the slope assertions.
//!
//! Numbers are printed with `cargo test --test stats_moments -- --nocapture`.

use airgem_core::gem::moments::{
    expand_with, linear_variance, quadratic_moments, second_order_variance, Mat, Moments,
    NoiseMoments, RELATIVE_STEP,
};
use airgem_core::task::N_TASK;

mod common;
use common::*;

const Q_STAR: [f64; N_TASK] = [0.5, -1.0, 2.0, 0.3, 1.0, -0.7, 0.4];
const A: [f64; N_TASK] = [0.9, -0.4, 0.3, 0.7, -0.2, 0.5, 0.6];
const B: [f64; N_TASK] = [-0.3, 0.8, 0.5, -0.6, 0.4, 0.2, -0.7];
const C1: f64 = 1.3;
const C2: f64 = -0.6;

/// (f, grad, Hessian) of the test function at q.
fn analytic(q: &[f64; N_TASK]) -> Result<(f64, [f64; N_TASK], Mat), ()> {
    let x: [f64; N_TASK] = std::array::from_fn(|i| q[i] - Q_STAR[i]);
    let (ea, eb) = (C1 * dot(&A, &x).exp(), C2 * dot(&B, &x).exp());
    Ok((
        ea + eb,
        std::array::from_fn(|i| ea * A[i] + eb * B[i]),
        std::array::from_fn(|i| std::array::from_fn(|j| ea * A[i] * A[j] + eb * B[i] * B[j])),
    ))
}

/// The noise shapes under test, at multiplier `s`.
#[derive(Clone, Copy, Debug)]
enum Shape {
    /// Correlated Gaussian, factor s L0.
    Gaussian,
    /// uniform01 of width s w_i per component (mean s w_i / 2).
    Uniform,
}

const WIDTH: [f64; N_TASK] = [1.0, 0.8, 1.2, 0.6, 1.0, 0.9, 0.7];

/// A fixed lower-triangular factor (std of order 1, correlated).
fn l0() -> Mat {
    std::array::from_fn(|i| {
        std::array::from_fn(|j| match j.cmp(&i) {
            std::cmp::Ordering::Equal => 0.8 + 0.05 * i as f64,
            std::cmp::Ordering::Less => 0.15 * ((i * 7 + j * 3) % 5) as f64 - 0.3,
            std::cmp::Ordering::Greater => 0.0,
        })
    })
}

fn noise(shape: Shape, s: f64) -> NoiseMoments {
    match shape {
        Shape::Gaussian => NoiseMoments::gaussian(l0().map(|r| r.map(|v| s * v))),
        Shape::Uniform => {
            let mut n = NoiseMoments::gaussian([[0.0; N_TASK]; N_TASK]);
            for (i, w) in WIDTH.iter().enumerate() {
                n.mean[i] = s * w / 2.0;
                n.factor[i][i] = s * w / 12f64.sqrt();
                n.excess_kurtosis[i] = -1.2;
            }
            n
        }
    }
}

/// E exp(a.d) for the noise.
fn mgf(shape: Shape, s: f64, a: &[f64; N_TASK]) -> f64 {
    let n = noise(shape, s);
    match shape {
        Shape::Gaussian => {
            let cov = n.covariance();
            let q: f64 = (0..N_TASK)
                .map(|i| (0..N_TASK).map(|j| a[i] * cov[i][j] * a[j]).sum::<f64>())
                .sum();
            (dot(a, &n.mean) + 0.5 * q).exp()
        }
        Shape::Uniform => (0..N_TASK)
            .map(|i| {
                let t = a[i] * s * WIDTH[i];
                if t == 0.0 {
                    1.0
                } else {
                    t.exp_m1() / t
                }
            })
            .product(),
    }
}

/// Exact mean shift and variance of f(q* + d).
fn exact_moments(shape: Shape, s: f64) -> Moments {
    let add = |u: &[f64; N_TASK], v: &[f64; N_TASK]| -> [f64; N_TASK] {
        std::array::from_fn(|i| u[i] + v[i])
    };
    let m = C1 * mgf(shape, s, &A) + C2 * mgf(shape, s, &B);
    let m2 = C1 * C1 * mgf(shape, s, &add(&A, &A))
        + 2.0 * C1 * C2 * mgf(shape, s, &add(&A, &B))
        + C2 * C2 * mgf(shape, s, &add(&B, &B));
    Moments {
        mean_shift: m - (C1 + C2),
        variance: m2 - m * m,
    }
}

/// (old, quadratic, complete) predictions at multiplier s.
fn predictions(shape: Shape, s: f64) -> (Moments, Moments, Moments) {
    let (f0, g, h) = analytic(&Q_STAR).unwrap();
    let n = noise(shape, s);
    let cov = n.covariance();
    let old = Moments {
        // The shipped formulas: the mean shift already had mu; the variance did not.
        mean_shift: airgem_core::gem::moments::mean_shift(&g, &h, &cov, &n.mean),
        variance: second_order_variance(&g, &h, &cov),
    };
    let quadratic = quadratic_moments(&g, &h, &n);
    let complete = expand_with(analytic, &Q_STAR, &n, RELATIVE_STEP)
        .unwrap()
        .moments(f0)
        .moments;
    (old, quadratic, complete)
}

/// log2 of the error ratio between multipliers s and s/2.
fn order(err: impl Fn(f64) -> f64, s: f64) -> f64 {
    (err(s) / err(s / 2.0)).abs().log2()
}

fn check_orders(shape: Shape, var_old: f64, mean_quadratic: f64) {
    let s = 0.2;
    let e = |s: f64| exact_moments(shape, s);
    let p = |s: f64| predictions(shape, s);
    for k in 0..3 {
        let s = s / f64::from(1 << k);
        let (ex, (o, q, c)) = (e(s), p(s));
        eprintln!(
            "{shape:?} s = {s}: var exact {:.9e} | old {:+.3e} quadratic {:+.3e} complete {:+.3e} (relative errors); mean exact {:.6e} | quadratic {:+.3e} complete {:+.3e}",
            ex.variance,
            o.variance / ex.variance - 1.0,
            q.variance / ex.variance - 1.0,
            c.variance / ex.variance - 1.0,
            ex.mean_shift,
            q.mean_shift / ex.mean_shift - 1.0,
            c.mean_shift / ex.mean_shift - 1.0,
        );
    }
    let slope = |name: &str, got: f64, want: f64| {
        eprintln!("{shape:?}: {name} error order {got:.2} (expected {want})");
        assert!(
            (got - want).abs() < 0.4,
            "{shape:?} {name}: order {got}, expected {want}"
        );
    };
    slope(
        "old variance",
        order(|s| p(s).0.variance - e(s).variance, s),
        var_old,
    );
    slope(
        "quadratic variance",
        order(|s| p(s).1.variance - e(s).variance, s),
        4.0,
    );
    slope(
        "complete variance",
        order(|s| p(s).2.variance - e(s).variance, s),
        6.0,
    );
    slope(
        "quadratic mean",
        order(|s| p(s).1.mean_shift - e(s).mean_shift, s),
        mean_quadratic,
    );
    slope(
        "complete mean",
        order(|s| p(s).2.mean_shift - e(s).mean_shift, s),
        6.0,
    );
}

#[test]
fn error_orders_gaussian() {
    // Zero-mean Gaussian: the old variance is the quadratic one, O(eps^4).
    check_orders(Shape::Gaussian, 4.0, 4.0);
}

#[test]
fn error_orders_uniform01() {
    // uniform01: the old variance lacks the mean (O(eps^3)); the quadratic
    // mean lacks 1/6 T[mu^3] + 1/2 T[mu, Sigma] (O(eps^3)).
    check_orders(Shape::Uniform, 3.0, 3.0);
}

/// Monte Carlo of the test function: the corrected formulas agree with the
/// sample variance within its standard error, the old formula does not.
#[test]
fn monte_carlo_separates_old_and_corrected_variance() {
    const N: usize = 1_000_000;
    for (shape, s) in [(Shape::Uniform, 0.4), (Shape::Gaussian, 0.15)] {
        let n = noise(shape, s);
        let mut rng = Xorshift64Star(0x00DE_17A0 + s.to_bits());
        let (mut s1, mut s2, mut s4) = (0.0, 0.0, 0.0);
        let f0 = C1 + C2;
        let mut ys = Vec::with_capacity(N);
        for _ in 0..N {
            let d: [f64; N_TASK] = match shape {
                Shape::Gaussian => {
                    let z: [f64; N_TASK] = std::array::from_fn(|_| rng.normal());
                    std::array::from_fn(|i| dot(&n.factor[i], &z))
                }
                Shape::Uniform => std::array::from_fn(|i| s * WIDTH[i] * rng.uniform()),
            };
            let q: [f64; N_TASK] = std::array::from_fn(|i| Q_STAR[i] + d[i]);
            let y = analytic(&q).unwrap().0 - f0;
            s1 += y;
            ys.push(y);
        }
        let mean = s1 / N as f64;
        for y in &ys {
            let c = (y - mean) * (y - mean);
            s2 += c;
            s4 += c * c;
        }
        let var = s2 / (N as f64 - 1.0);
        // SE of a sample variance: sqrt((m4 - var^2) / N).
        let se = ((s4 / N as f64 - var * var) / N as f64).sqrt();
        let (o, q, c) = predictions(shape, s);
        let ex = exact_moments(shape, s);
        let z = |v: f64| (v - var) / se;
        eprintln!(
            "{shape:?} s = {s}: MC var {var:.6e} +- {se:.1e} (exact {:.6e}); old {:.6e} ({:+.1} SE), quadratic {:.6e} ({:+.1} SE), complete {:.6e} ({:+.1} SE); linear {:.6e}",
            ex.variance,
            o.variance,
            z(o.variance),
            q.variance,
            z(q.variance),
            c.variance,
            z(c.variance),
            linear_variance(&analytic(&Q_STAR).unwrap().1, &n.covariance()),
        );
        assert!(
            z(ex.variance).abs() < 4.0,
            "MC disagrees with the exact value"
        );
        assert!(z(c.variance).abs() < 4.0, "complete variance off");
        assert!(
            z(o.variance).abs() > 10.0,
            "the old formula should be many SE off"
        );
        if let Shape::Uniform = shape {
            // The mean correction alone: the quadratic model with mu is within
            // a few per cent, the old formula far off.
            assert!((q.variance / var - 1.0).abs() < 0.3 * (o.variance / var - 1.0).abs());
        }
    }
}
