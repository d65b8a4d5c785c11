//! The statistics of a goal of m > 1 components (the plane task's rest
//! point) at one level: each component's mean and standard deviation, the
//! Monte-Carlo covariance of the goal error beside its linear and complete
//! predictions, and the 95% error ellipse, measured and predicted.
//!
//! With the goal errors e (m-vectors) of the ok shots, the Monte-Carlo
//! covariance is C = Σ (e − ē)(e − ē)ᵀ / (N − 1). For m = 2 the 95% error
//! ellipse of a Gaussian with covariance C has semi-axes √(χ²₂(0.95) λ_i),
//! λ_1 ≥ λ_2 the eigenvalues of C and χ²₂(0.95) = −2 ln 0.05 = 5.9915, and
//! its major axis at the angle ½ atan2(2 C_xy, C_xx − C_yy) from +x
//! (degrees, in (−90°, 90°]). The predicted ellipses are the same formulas
//! on J Σ Jᵀ (linear) and on the complete O(ε⁴) covariance.
//!
//! Intervals: each component's mean from its standard error, its standard
//! deviation from the fourth moment (as the line task's goal error); the
//! covariance entries, the ratios of the variances to their predictions
//! and the ellipse from the deterministic block bootstrap of
//! [`crate::analysis::bootstrap`] (the same blocks and draws as the UCM
//! split's).
//!
//! Invariant: every number is a function of the rows of the level and the
//! recorded predictions alone, merged in a fixed order, so it is the same
//! whatever the threads, shards or resumes that wrote the parts.

use crate::analysis::level::{Interval, Z95};
use crate::analysis::moments::Moments;

/// χ²₂(0.95) = −2 ln 0.05: the squared radius of the 95% ellipse of a
/// bivariate standard normal.
pub const CHI2_2_95: f64 = 5.991464547107982;

/// A 2 x 2 covariance's 95% ellipse: semi-axes (major, minor) and the major
/// axis's angle from +x in degrees; `None` unless the covariance is finite
/// and positive semi-definite.
pub fn ellipse(c: [[f64; 2]; 2]) -> Option<[f64; 3]> {
    let (a, b, d) = (c[0][0], c[0][1], c[1][1]);
    if !(a.is_finite() && b.is_finite() && d.is_finite()) {
        return None;
    }
    let mean = 0.5 * (a + d);
    let r = (0.25 * (a - d) * (a - d) + b * b).sqrt();
    let (l1, l2) = (mean + r, mean - r);
    if l2 < -1e-12 * l1.abs() || l1 < 0.0 {
        return None;
    }
    let angle = 0.5 * (2.0 * b).atan2(a - d);
    Some([
        (CHI2_2_95 * l1).sqrt(),
        (CHI2_2_95 * l2.max(0.0)).sqrt(),
        angle.to_degrees(),
    ])
}

/// One goal component's mean and standard deviation over the ok shots,
/// with their intervals.
#[derive(Clone, Debug, PartialEq)]
pub struct ComponentStats {
    /// Mean, the goal's unit.
    pub mean: Option<f64>,
    /// 95% interval of the mean (mean ± z·sd/√N).
    pub mean_ci: Interval,
    /// Standard deviation.
    pub std: Option<f64>,
    /// 95% interval of the standard deviation.
    pub std_ci: Interval,
}

impl ComponentStats {
    /// The statistics of `m`'s values.
    pub fn of(m: &Moments) -> ComponentStats {
        let mean_ci = match (m.mean(), m.std()) {
            (Some(mu), Some(sd)) if m.count() >= 2 => {
                let h = Z95 * sd / (m.count() as f64).sqrt();
                Some((mu - h, mu + h))
            }
            _ => None,
        };
        ComponentStats {
            mean: m.mean(),
            mean_ci,
            std: m.std(),
            std_ci: m.std_interval(Z95),
        }
    }
}

/// A 2 x 2 symmetric matrix's three entries (xx, xy, yy).
pub type Cov2 = [f64; 3];

/// The goal statistics of one level of a task with m = 2.
#[derive(Clone, Debug, PartialEq)]
pub struct GoalSummary {
    /// The goal components' names (`x_final`, `y_final`).
    pub names: [&'static str; 2],
    /// Each goal component's statistics (of the goal itself).
    pub goal: [ComponentStats; 2],
    /// Each goal component's error's mean (the bias), with its interval.
    pub error: [ComponentStats; 2],
    /// The Monte-Carlo covariance of the goal error (xx, xy, yy).
    pub cov: Option<Cov2>,
    /// 95% bootstrap intervals of `cov`'s entries.
    pub cov_ci: [Interval; 3],
    /// The linear prediction J Σ Jᵀ.
    pub linear_cov: Cov2,
    /// The complete O(ε⁴) prediction.
    pub complete_cov: Cov2,
    /// The predicted mean shift, complete to O(ε⁴), of each component.
    pub complete_mean_shift: [f64; 2],
    /// Monte-Carlo over linear, for xx, xy, yy (`None` where the
    /// prediction is 0).
    pub mc_over_linear: [Option<f64>; 3],
    /// Their intervals (the covariance intervals over the prediction).
    pub mc_over_linear_ci: [Interval; 3],
    /// Monte-Carlo over complete, for xx, xy, yy.
    pub mc_over_complete: [Option<f64>; 3],
    /// Their intervals.
    pub mc_over_complete_ci: [Interval; 3],
    /// The measured 95% ellipse: major, minor semi-axes (the goal's unit)
    /// and the major axis's angle (degrees).
    pub ellipse: Option<[f64; 3]>,
    /// Bootstrap intervals of `ellipse`'s three numbers.
    pub ellipse_ci: [Interval; 3],
    /// The ellipse of the linear prediction.
    pub linear_ellipse: Option<[f64; 3]>,
    /// The ellipse of the complete prediction.
    pub complete_ellipse: Option<[f64; 3]>,
}

/// The entries (xx, xy, yy) of a 2 x 2 matrix.
pub fn entries(m: &[Vec<f64>]) -> Cov2 {
    [m[0][0], m[0][1], m[1][1]]
}

/// The matrix of entries (xx, xy, yy).
pub fn matrix(c: Cov2) -> [[f64; 2]; 2] {
    [[c[0], c[1]], [c[1], c[2]]]
}

/// `mc / prediction` entry by entry, with the intervals carried over.
pub fn ratios(
    mc: Option<Cov2>,
    ci: &[Interval; 3],
    prediction: Cov2,
) -> ([Option<f64>; 3], [Interval; 3]) {
    let mut r = [None; 3];
    let mut rci = [None; 3];
    for i in 0..3 {
        let p = prediction[i];
        if p == 0.0 || !p.is_finite() {
            continue;
        }
        r[i] = mc.map(|c| c[i] / p);
        rci[i] = ci[i].map(|(lo, hi)| {
            let (a, b) = (lo / p, hi / p);
            if a <= b {
                (a, b)
            } else {
                (b, a)
            }
        });
    }
    (r, rci)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_ellipse_of_a_diagonal_covariance_lies_on_its_axes() {
        let e = ellipse([[4.0, 0.0], [0.0, 1.0]]).unwrap();
        assert!((e[0] - (CHI2_2_95 * 4.0).sqrt()).abs() < 1e-12);
        assert!((e[1] - CHI2_2_95.sqrt()).abs() < 1e-12);
        assert!(e[2].abs() < 1e-12);
        let v = ellipse([[1.0, 0.0], [0.0, 4.0]]).unwrap();
        assert!((v[2] - 90.0).abs() < 1e-12);
    }

    #[test]
    fn a_rotated_covariance_gives_its_rotation_and_eigenvalues() {
        // R diag(9, 1) Rᵀ with R a rotation by 30°.
        let t = 30f64.to_radians();
        let (c, s) = (t.cos(), t.sin());
        let m = [
            [9.0 * c * c + s * s, 8.0 * c * s],
            [8.0 * c * s, 9.0 * s * s + c * c],
        ];
        let e = ellipse(m).unwrap();
        assert!((e[0] - (CHI2_2_95 * 9.0).sqrt()).abs() < 1e-12);
        assert!((e[1] - CHI2_2_95.sqrt()).abs() < 1e-12);
        assert!((e[2] - 30.0).abs() < 1e-10);
        // χ²₂(0.95) is −2 ln 0.05.
        assert_eq!(CHI2_2_95, -2.0 * 0.05f64.ln());
    }

    #[test]
    fn an_indefinite_matrix_has_no_ellipse() {
        assert_eq!(ellipse([[1.0, 2.0], [2.0, 1.0]]), None);
        assert_eq!(ellipse([[f64::NAN, 0.0], [0.0, 1.0]]), None);
    }
}
