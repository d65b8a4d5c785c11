//! Exact first four moments of the per-component noise shapes that are not Gaussian.
//!
//! Each function gives, for one component, the mean of d = q_i - q*_i, its standard
//! deviation, its skewness E((d - mean)^3) / std^3 and its excess kurtosis
//! E((d - mean)^4) / std^4 - 3.
//!
//! Invariant: every moment is a closed form of one component's (q*_i, scale),
//! with no sampling and nothing of the other components or of the task's n.

/// Mean (SI), std (SI), skewness and excess kurtosis (dimensionless) of one component's
/// noise.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Shape {
    pub mean: f64,
    pub std: f64,
    pub skewness: f64,
    pub excess_kurtosis: f64,
}

/// Uniform on [0, width): mean width/2, std width/sqrt(12), skewness 0, excess kurtosis
/// -6/5.
pub(crate) fn uniform(width: f64) -> Shape {
    Shape {
        mean: width / 2.0,
        std: width / 12f64.sqrt(),
        skewness: 0.0,
        excess_kurtosis: -1.2,
    }
}

/// d = c (exp(s z) - 1), z standard normal: with x = exp(s^2) - 1,
/// mean c (exp(s^2/2) - 1), std |c| sqrt(x (1 + x)), skewness sign(c) (3 + x) sqrt(x),
/// excess kurtosis 16 x + 15 x^2 + 6 x^3 + x^4 (= w^4 + 2 w^3 + 3 w^2 - 6 with w = 1 + x,
/// expanded so that it has no cancellation as s -> 0). At s = 0 or c = 0 the component
/// does not move: std 0, and skewness and kurtosis 0 by convention.
pub(crate) fn lognormal(c: f64, s: f64) -> Shape {
    let x = (s * s).exp_m1();
    let std = c.abs() * (x * (1.0 + x)).sqrt();
    if std == 0.0 {
        return Shape {
            mean: 0.0,
            std: 0.0,
            skewness: 0.0,
            excess_kurtosis: 0.0,
        };
    }
    Shape {
        mean: c * (0.5 * s * s).exp_m1(),
        std,
        skewness: c.signum() * (3.0 + x) * x.sqrt(),
        excess_kurtosis: x * (16.0 + x * (15.0 + x * (6.0 + x))),
    }
}

/// d = sign · s · W with W = Z | Z > alpha, alpha = -|c| / s, sign = +1 if c >= 0 else -1:
/// the normal c + s Z truncated to keep the sign of c. With lambda = phi(alpha) / Q(alpha)
/// (Q the upper tail), the raw moments of W follow m_k = (k - 1) m_{k-2} + alpha^{k-1}
/// lambda (m_0 = 1, m_1 = lambda); the central ones come from them. At s = 0 the
/// component does not move.
pub(crate) fn truncated_gaussian(c: f64, s: f64) -> Shape {
    if s == 0.0 {
        return Shape {
            mean: 0.0,
            std: 0.0,
            skewness: 0.0,
            excess_kurtosis: 0.0,
        };
    }
    let sign = if c >= 0.0 { 1.0 } else { -1.0 };
    let alpha = -c.abs() / s;
    let phi = (-0.5 * alpha * alpha).exp() / (2.0 * std::f64::consts::PI).sqrt();
    let tail = 0.5 * libm::erfc(alpha / std::f64::consts::SQRT_2);
    let lambda = phi / tail;
    let m1 = lambda;
    let m2 = 1.0 + alpha * lambda;
    let m3 = 2.0 * m1 + alpha * alpha * lambda;
    let m4 = 3.0 * m2 + alpha.powi(3) * lambda;
    let var = m2 - m1 * m1;
    let mu3 = m3 - 3.0 * m1 * m2 + 2.0 * m1.powi(3);
    let mu4 = m4 - 4.0 * m1 * m3 + 6.0 * m1 * m1 * m2 - 3.0 * m1.powi(4);
    Shape {
        mean: sign * s * m1,
        std: s * var.sqrt(),
        skewness: sign * mu3 / var.powf(1.5),
        excess_kurtosis: mu4 / (var * var) - 3.0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn truncation_far_away_is_the_normal() {
        let t = truncated_gaussian(1.0, 1e-3);
        assert!(t.mean.abs() < 1e-300 && (t.std / 1e-3 - 1.0).abs() < 1e-15);
        assert!(t.skewness.abs() < 1e-12 && t.excess_kurtosis.abs() < 1e-12);
    }

    #[test]
    fn truncation_at_the_mean_is_the_half_normal() {
        // Half-normal: mean sqrt(2/pi), var 1 - 2/pi, skewness
        // sqrt(2) (4 - pi) / (pi - 2)^1.5, excess kurtosis 8 (pi - 3) / (pi - 2)^2.
        let pi = std::f64::consts::PI;
        let t = truncated_gaussian(0.0, 2.0);
        assert!((t.mean - 2.0 * (2.0 / pi).sqrt()).abs() < 1e-15);
        assert!((t.std - 2.0 * (1.0 - 2.0 / pi).sqrt()).abs() < 1e-15);
        let skew = 2f64.sqrt() * (4.0 - pi) / (pi - 2.0).powf(1.5);
        assert!((t.skewness - skew).abs() < 1e-13, "{}", t.skewness);
        let kurt = 8.0 * (pi - 3.0) / (pi - 2.0).powi(2);
        assert!(
            (t.excess_kurtosis - kurt).abs() < 1e-13,
            "{}",
            t.excess_kurtosis
        );
        // A negative q* mirrors it.
        let m = truncated_gaussian(-1e-300, 2.0);
        assert!((m.mean + t.mean).abs() < 1e-12 && (m.skewness + t.skewness).abs() < 1e-12);
    }

    #[test]
    fn lognormal_small_sigma_is_the_normal_limit() {
        // s -> 0: mean c s^2 / 2, std |c| s, skewness 3 s, excess kurtosis 16 s^2.
        let (c, s) = (-2.0, 1e-4);
        let l = lognormal(c, s);
        assert!((l.mean / (c * s * s / 2.0) - 1.0).abs() < 1e-7);
        assert!((l.std / (c.abs() * s) - 1.0).abs() < 1e-7);
        assert!((l.skewness / (-3.0 * s) - 1.0).abs() < 1e-7);
        assert!((l.excess_kurtosis / (16.0 * s * s) - 1.0).abs() < 1e-6);
    }
}
