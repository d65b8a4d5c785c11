//! Mallet-puck impact and the puck's slide with Coulomb friction.

use crate::scalar::Scalar;

/// Impact and friction parameters (thesis values by default).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Puck {
    /// Coefficient of restitution e (dimensionless, 0..=1); thesis 0.8.
    pub restitution: f64,
    /// Kinetic friction coefficient mu_k (dimensionless, > 0); thesis 0.2.
    pub friction: f64,
    /// Gravitational acceleration g, m/s^2; thesis 9.81.
    pub gravity: f64,
}

impl Default for Puck {
    fn default() -> Self {
        Puck {
            restitution: 0.8,
            friction: 0.2,
            gravity: 9.81,
        }
    }
}

impl Puck {
    /// Puck launch speed V0 = (1 + e) v_n (eq 21) from the mallet's velocity
    /// component v_n along the line of impact, m/s.
    pub fn launch_speed<S: Scalar>(&self, v_n: S) -> S {
        v_n * (1.0 + self.restitution)
    }

    /// Where the puck stops: y_P0 + V0 |V0| / (2 mu_k g) (eq 19 at rest), m.
    pub fn final_position<S: Scalar>(&self, y_p0: S, v0: S) -> S {
        let speed = if v0.re() < 0.0 { -v0 } else { v0 };
        y_p0 + v0 * speed / (2.0 * self.friction * self.gravity)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slide_distance_matches_kinematics() {
        // v^2 = 2 a d with a = mu g: V0 = 3 m/s, mu = 0.2 -> d = 9 / 3.924 m.
        let p = Puck::default();
        let d = p.final_position(0.5, 3.0) - 0.5;
        assert!((d - 9.0 / (2.0 * 0.2 * 9.81)).abs() < 1e-15);
        assert!((p.launch_speed(2.0) - 3.6).abs() < 1e-15);
    }
}
