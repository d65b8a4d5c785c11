//! The arm with a point mass at the mallet: its equations of motion
//! ([`Loaded`]) and their inverse ([`inverse_dynamics`]), the predictive
//! controller's internal model.
//!
//! # Derivation
//!
//! Two uniform rods of mass m and length L (absolute angles th1, th2,
//! clockwise from +y) have the kinetic energy
//!
//! ```text
//! T_rods = m L^2 (2/3 w1^2 + 1/2 cos d w1 w2 + 1/6 w2^2),  d = th1 - th2.
//! ```
//!
//! A point mass m_L at B = L (sin th1 + sin th2, cos th1 + cos th2) moves
//! with |v_B|^2 = L^2 (w1^2 + w2^2 + 2 cos d w1 w2), so
//!
//! ```text
//! T_L = 1/2 m_L L^2 (w1^2 + 2 cos d w1 w2 + w2^2).
//! ```
//!
//! Lagrange's equations for T_L alone: dT_L/dw1 = m_L L^2 (w1 + cos d w2),
//! whose time derivative is m_L L^2 (a1 + cos d a2 - sin d (w1 - w2) w2),
//! and dT_L/dth1 = -m_L L^2 sin d w1 w2, so the th1 equation gains
//! m_L L^2 (a1 + cos d a2 + sin d w2^2); by the same steps (d cos d/dth2 =
//! +sin d) the th2 equation gains m_L L^2 (cos d a1 + a2 - sin d w1^2).
//! Together with the rods ([`crate::model::Lagrange`]):
//!
//! ```text
//! M(d) = L^2 [[4/3 m + m_L, (m/2 + m_L) cos d], [(m/2 + m_L) cos d, m/3 + m_L]],
//! C    = L^2 (m/2 + m_L) sin d [w2^2, -w1^2],
//! M(d) [a1, a2] + C = Q = (-M_O + M_A, -M_A).
//! ```
//!
//! Invariant: `Loaded { load: 0.0 }` is the rods' model (the same
//! equations as [`crate::model::Lagrange`], in another order of operations,
//! so not the same bits: the impedance shots never run it), and
//! [`inverse_dynamics`] is the exact inverse of [`Loaded::accel`] for the
//! same arm and load: the moments it gives produce the accelerations it
//! was given (to rounding).

use crate::arm::{Arm, State};
use crate::lanes::Real;
use crate::model::Dynamics;

/// The arm with a point mass `load` (kg) at the mallet B.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Loaded {
    /// The point mass at B, kg (>= 0).
    pub load: f64,
}

/// The mass-matrix coefficients (M11, M12 / cos d, M22) and the Coriolis
/// coefficient k (C = k sin d [w2^2, -w1^2]) of `arm` with `load` at B.
#[inline(always)]
fn coefficients(arm: &Arm, load: f64) -> (f64, f64, f64) {
    let l2 = arm.length * arm.length;
    let m = arm.mass;
    (
        (m * (4.0 / 3.0) + load) * l2,
        (m * 0.5 + load) * l2,
        (m * (1.0 / 3.0) + load) * l2,
    )
}

/// The mass matrix M(d) of `arm` with `load` at B at d = th1 - th2 (f64).
pub(crate) fn mass_matrix(arm: &Arm, load: f64, d: f64) -> [[f64; 2]; 2] {
    let (m11, k, m22) = coefficients(arm, load);
    let m12 = k * crate::sincos::sin_cos(d).1;
    [[m11, m12], [m12, m22]]
}

impl Dynamics for Loaded {
    #[inline(always)]
    fn accel<S: Real>(&self, arm: &Arm, y: &State<S>, mo: S, ma: S) -> (S, S) {
        let (m11, k, m22) = coefficients(arm, self.load);
        let (s, c) = (y[0] - y[2]).sin_cos();
        let m12 = c * k;
        let r1 = ma - mo - s * y[3] * y[3] * k;
        let r2 = -ma + s * y[1] * y[1] * k;
        let inv_det = S::from_f64(1.0) / (-(m12 * m12) + m11 * m22);
        let a1 = (r1 * m22 - m12 * r2) * inv_det;
        let a2 = (r2 * m11 - m12 * r1) * inv_det;
        (a1, a2)
    }
}

/// The joint moments (M_O, M_A), N m, that give `arm` with `load` at B the
/// accelerations `a` = (th1'', th2'') at angles `th` = (th1, th2) and rates
/// `w` = (w1, w2) (absolute): Q = M(d) a + C, then M_A = -Q2 and M_O =
/// -Q1 - Q2 (module documentation).
#[inline(always)]
pub fn inverse_dynamics<S: Real>(arm: &Arm, load: f64, th: [S; 2], w: [S; 2], a: [S; 2]) -> (S, S) {
    let (m11, k, m22) = coefficients(arm, load);
    let (s, c) = (th[0] - th[1]).sin_cos();
    let m12 = c * k;
    let q1 = a[0] * m11 + m12 * a[1] + s * w[1] * w[1] * k;
    let q2 = m12 * a[0] + a[1] * m22 - s * w[0] * w[0] * k;
    let ma = -q2;
    (-q1 - q2, ma)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Lagrange;

    #[test]
    fn no_load_is_the_rods_and_the_inverse_inverts() {
        let arm = Arm {
            length: 0.8,
            mass: 1.3,
        };
        let y = [0.7, -2.0, -0.4, 3.5];
        let (a1, a2) = Lagrange.accel(&arm, &y, 1.2, -0.7);
        let (b1, b2) = Loaded { load: 0.0 }.accel(&arm, &y, 1.2, -0.7);
        assert!((a1 - b1).abs() < 1e-12 && (a2 - b2).abs() < 1e-12);
        for load in [0.0, 0.25, 3.0] {
            let (a1, a2) = Loaded { load }.accel(&arm, &y, 1.2, -0.7);
            let (mo, ma) = inverse_dynamics(&arm, load, [y[0], y[2]], [y[1], y[3]], [a1, a2]);
            assert!(
                (mo - 1.2).abs() < 1e-12 && (ma + 0.7).abs() < 1e-12,
                "{mo} {ma}"
            );
        }
    }
}
