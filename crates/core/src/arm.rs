//! The two-link arm: geometry, kinematics of the mallet B, energy and angular
//! momentum.
//!
//! State vector `[th1, w1, th2, w2]`: absolute link angles (rad, clockwise
//! from +y) and their rates (rad/s). Mallet B = L (sin th1 + sin th2,
//! cos th1 + cos th2).

use crate::scalar::Scalar;

/// Arm state `[th1, w1, th2, w2]` (rad, rad/s, rad, rad/s).
pub type State<S> = [S; 4];

/// Table 1's initial state: links along the x-axis, folded over each other
/// (th1 = pi/2, th2 = -pi/2, at rest), so B starts at O.
pub const TABLE1_INITIAL: State<f64> = [
    std::f64::consts::FRAC_PI_2,
    0.0,
    -std::f64::consts::FRAC_PI_2,
    0.0,
];

/// Two identical uniform thin rods.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Arm {
    /// Length of each link L, m.
    pub length: f64,
    /// Mass of each link m, kg.
    pub mass: f64,
}

impl Default for Arm {
    /// The thesis's L = 1 m, m = 1 kg.
    fn default() -> Self {
        Arm {
            length: 1.0,
            mass: 1.0,
        }
    }
}

impl Arm {
    /// Largest distance of B from O (full extension), m.
    pub fn reach(&self) -> f64 {
        2.0 * self.length
    }

    /// Mallet position (x_B, y_B), m.
    pub fn mallet_position<S: Scalar>(&self, y: &State<S>) -> [S; 2] {
        let (s1, c1) = y[0].sin_cos();
        let (s2, c2) = y[2].sin_cos();
        [(s1 + s2) * self.length, (c1 + c2) * self.length]
    }

    /// Mallet velocity (eq 22), m/s.
    pub fn mallet_velocity<S: Scalar>(&self, y: &State<S>) -> [S; 2] {
        let (s1, c1) = y[0].sin_cos();
        let (s2, c2) = y[2].sin_cos();
        [
            (c1 * y[1] + c2 * y[3]) * self.length,
            -(s1 * y[1] + s2 * y[3]) * self.length,
        ]
    }

    /// Squared distance |r_B|^2 = 2 L^2 (1 + cos(th1 - th2)), m^2.
    pub fn reach_sq<S: Scalar>(&self, y: &State<S>) -> S {
        ((y[0] - y[2]).cos() + 1.0) * (2.0 * self.length * self.length)
    }

    /// Kinetic energy of the two rods, J.
    pub fn kinetic_energy(&self, y: &State<f64>) -> f64 {
        let ml2 = self.mass * self.length * self.length;
        let c = (y[0] - y[2]).cos();
        ml2 * (2.0 / 3.0 * y[1] * y[1] + 0.5 * c * y[1] * y[3] + y[3] * y[3] / 6.0)
    }

    /// Angular momentum of both rods about O, positive along d th/dt (i.e.
    /// clockwise in the x-y plane), kg m^2/s.
    pub fn angular_momentum(&self, y: &State<f64>) -> f64 {
        let ml2 = self.mass * self.length * self.length;
        let c = (y[0] - y[2]).cos();
        ml2 * ((4.0 / 3.0 + 0.5 * c) * y[1] + (0.5 * c + 1.0 / 3.0) * y[3])
    }
}
