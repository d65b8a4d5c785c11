//! The two dynamics models, selected by name. They are never blended.
//!
//! * [`ModelKind::Lagrange`] (default): two uniform thin rods from first
//!   principles (README, "The two models").
//! * [`ModelKind::Thesis`]: the thesis's Appendix A right-hand side exactly as
//!   printed (README, "Errata in the thesis"), kept to reproduce its published numbers.

use crate::arm::{Arm, State};
use crate::lanes::Real;
use crate::torque::TorqueLaw;
use std::fmt;
use std::str::FromStr;

/// Which equations of motion to integrate.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum ModelKind {
    /// First-principles Lagrangian model (the default).
    #[default]
    Lagrange,
    /// The thesis's Appendix A equations, literally, with the strike taken at
    /// the nearest sample of its output grid.
    Thesis,
}

impl ModelKind {
    /// Every model, in the order of the documentation (the names
    /// [`FromStr`] accepts, and the manifest schema's list).
    pub const ALL: [ModelKind; 2] = [ModelKind::Lagrange, ModelKind::Thesis];

    /// The model's name (`lagrange` or `thesis`).
    pub fn name(self) -> &'static str {
        match self {
            ModelKind::Lagrange => "lagrange",
            ModelKind::Thesis => "thesis",
        }
    }
}

impl fmt::Display for ModelKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Error for a model name that is not one of [`ModelKind::ALL`].
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("unknown model '{0}' (expected 'lagrange' or 'thesis')")]
pub struct UnknownModel(pub String);

impl FromStr for ModelKind {
    type Err = UnknownModel;
    fn from_str(s: &str) -> Result<Self, UnknownModel> {
        ModelKind::ALL
            .into_iter()
            .find(|m| m.name() == s)
            .ok_or_else(|| UnknownModel(s.to_string()))
    }
}

/// Angular accelerations (th1'', th2'') from the joint moments.
pub trait Dynamics: Copy {
    /// (th1'', th2''), rad/s^2, given the state and (M_O, M_A) in N m.
    fn accel<S: Real>(&self, arm: &Arm, y: &State<S>, mo: S, ma: S) -> (S, S);

    /// The full right-hand side y' = (w1, th1'', w2, th2'').
    #[inline(always)]
    fn rhs<S: Real, T: TorqueLaw<S>>(&self, arm: &Arm, law: &T, t: S, y: &State<S>) -> State<S> {
        let (mo, ma) = law.moments(t, y);
        let (a1, a2) = self.accel(arm, y, mo, ma);
        [y[1], a1, y[3], a2]
    }
}

/// First-principles dynamics: M(d) [th1'', th2''] + C = Q with
/// M = m L^2 [[4/3, cos d / 2], [cos d / 2, 1/3]], d = th1 - th2,
/// C = m L^2 / 2 [sin d w2^2, -sin d w1^2], Q = (-M_O + M_A, -M_A).
#[derive(Clone, Copy, Debug, Default)]
pub struct Lagrange;

impl Dynamics for Lagrange {
    #[inline(always)]
    fn accel<S: Real>(&self, arm: &Arm, y: &State<S>, mo: S, ma: S) -> (S, S) {
        let ml2 = arm.mass * arm.length * arm.length;
        let (s, c) = (y[0] - y[2]).sin_cos();
        // Right-hand sides Q - C, and the mass matrix divided by m L^2.
        let r1 = ma - mo - s * y[3] * y[3] * (0.5 * ml2);
        let r2 = -ma + s * y[1] * y[1] * (0.5 * ml2);
        let m12 = c * 0.5;
        // One division: 1 / det, det = (4/9 - m12^2) m L^2 >= 7/36 m L^2.
        let inv_det = S::from_f64(1.0) / ((-(m12 * m12) + 4.0 / 9.0) * ml2);
        let a1 = (r1 * (1.0 / 3.0) - m12 * r2) * inv_det;
        let a2 = (r2 * (4.0 / 3.0) - m12 * r1) * inv_det;
        (a1, a2)
    }
}

/// The Appendix A right-hand side exactly as printed (README, "Errata in the thesis"),
/// including its sign and parenthesis errors and the missing m in the w2^2
/// term of th1''.
#[derive(Clone, Copy, Debug, Default)]
pub struct ThesisLiteral;

impl Dynamics for ThesisLiteral {
    #[inline(always)]
    fn accel<S: Real>(&self, arm: &Arm, y: &State<S>, mo: S, ma: S) -> (S, S) {
        let (l2, m) = (arm.length * arm.length, arm.mass);
        let d = y[0] - y[2];
        let (s, c) = d.sin_cos();
        let s2 = s * c * 2.0; // sin(2d)
        let c2 = c * c * 2.0 - 1.0; // cos(2d)
        let denom = (c2 * 9.0 - 23.0) * (l2 * m);
        let w1s = y[1] * y[1];
        let w2s = y[3] * y[3];
        let a1 = (-(ma * 8.0) * 3.0 + mo * 8.0 + ma * c * 12.0
            - s2 * w1s * (3.0 * l2 * m)
            - s * w2s * (4.0 * l2))
            / denom;
        let a2 = (ma * 96.0 + ma * c * 36.0 + mo * c * 36.0
            - s * w1s * (48.0 * l2 * m)
            - s2 * w2s * (9.0 * l2 * m))
            / denom;
        (a1, a2)
    }
}
