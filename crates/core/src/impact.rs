//! The oblique impact of a heavy body (the mallet, a rail) on the puck, a
//! uniform disc, with restitution and Coulomb friction at the contact.
//!
//! The body is infinitely heavy (the arm is not affected, as in the thesis;
//! a rail is fixed) and does not spin (the hand holds the mallet). n is the
//! unit normal of the contact, from the body towards the puck's centre, and
//! t = (-n_y, n_x) the tangent (n turned counter-clockwise). The puck has
//! mass m, radius r and moment of inertia I = m r^2 / 2 about its centre;
//! its velocity relative to the body is v (m/s) and its spin w (rad/s,
//! counter-clockwise seen from above). The contact point of the puck is at
//! -r n from its centre, so it slides over the body at
//! s = v . t - w r (the tangential velocity of that point).
//!
//! Impulses per unit mass on the puck: normal j_n = -(1 + e) v . n >= 0 for
//! an approach (v . n < 0), tangential j_t. The tangential impulse J_t
//! changes the contact point's slip by J_t / m + r^2 J_t / I = 3 J_t / m
//! (the disc's tangential inverse mass 3 / m), so the puck *sticks*
//! (leaves with no slip) with j_t = -s / 3 when |s| / 3 <= mu j_n, and
//! otherwise *slides* with j_t = -mu j_n sgn(s). The spin changes by
//! dw = -r J_t / I = -2 j_t / r.
//!
//! Invariant: in the body's frame the puck's kinetic energy (translation and
//! spin) never rises for e <= 1: the normal part goes from v_n^2 to
//! e^2 v_n^2, and the tangential part s^2 -> (s + 3 j_t)^2 + ... falls
//! because j_t lies between 0 and -2 s / 3 (module tests).

use crate::scalar::Scalar;

/// What an impact does to the puck.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Impulse<S> {
    /// Change of the puck's velocity, (x, y) m/s.
    pub dv: [S; 2],
    /// Change of the puck's spin, rad/s (counter-clockwise).
    pub dw: S,
    /// Normal velocity change j_n = -(1 + e) v . n, m/s.
    pub normal: S,
    /// Tangential velocity change j_t along t, m/s.
    pub tangential: S,
    /// Did the contact point stick (no slip at the end of the impact)?
    pub stick: bool,
}

/// The impact of a heavy body on the puck (module documentation): `v_rel`
/// is the puck's velocity relative to the body (m/s), `spin` its spin
/// (rad/s), `n` the unit normal from the body to the puck's centre,
/// `radius` the puck's radius (m), `restitution` e and `friction` mu_c
/// (dimensionless). The branch (stick or slide, the sign of the slip) is
/// chosen on real parts, so derivatives are those of the branch taken.
pub fn impact<S: Scalar>(
    v_rel: [S; 2],
    spin: S,
    n: [S; 2],
    radius: f64,
    restitution: f64,
    friction: f64,
) -> Impulse<S> {
    let t = [-n[1], n[0]];
    let v_n = v_rel[0] * n[0] + v_rel[1] * n[1];
    let slip = v_rel[0] * t[0] + v_rel[1] * t[1] - spin * radius;
    let normal = -(v_n * (1.0 + restitution));
    let stick_needs = slip / 3.0;
    let limit = normal * friction;
    let stick = stick_needs.re().abs() <= limit.re();
    // 0 - x, not -x: a frictionless contact gives +0, not -0.
    let tangential = if stick {
        S::cst(0.0) - stick_needs
    } else if slip.re() > 0.0 {
        S::cst(0.0) - limit
    } else {
        limit
    };
    Impulse {
        dv: [
            normal * n[0] + tangential * t[0],
            normal * n[1] + tangential * t[1],
        ],
        // 0 - x: no friction leaves a spin of +0.
        dw: S::cst(0.0) - tangential * (2.0 / radius),
        normal,
        tangential,
        stick,
    }
}

/// The puck's kinetic energy per unit mass in the body's frame,
/// |v_rel|^2 / 2 + I w^2 / (2 m) = |v_rel|^2 / 2 + r^2 w^2 / 4, J/kg.
pub fn relative_energy(v_rel: [f64; 2], spin: f64, radius: f64) -> f64 {
    0.5 * (v_rel[0] * v_rel[0] + v_rel[1] * v_rel[1]) + 0.25 * radius * radius * spin * spin
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_head_on_impact_gives_one_plus_e_times_the_approach_for_any_friction() {
        // The mallet moves at 2 m/s straight at the puck (v_rel = -v_B).
        let n = [0.6, 0.8];
        for mu in [0.0, 0.1, 1.0, 100.0] {
            let i = impact([-1.2, -1.6], 0.0, n, 0.03, 0.8, mu);
            assert!((i.dv[0] - 1.8 * 1.2).abs() < 1e-15 && (i.dv[1] - 1.8 * 1.6).abs() < 1e-15);
            assert_eq!(i.dw, 0.0);
            assert!(i.stick);
        }
    }

    #[test]
    fn energy_in_the_bodys_frame_never_rises() {
        let mut s = 7u64;
        let mut u = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        for _ in 0..10_000 {
            let a = u() * std::f64::consts::TAU;
            let n = [a.cos(), a.sin()];
            let v = [4.0 * u() - 2.0, 4.0 * u() - 2.0];
            // Approaching only.
            if v[0] * n[0] + v[1] * n[1] >= 0.0 {
                continue;
            }
            let (w, r, e, mu) = (40.0 * u() - 20.0, 0.01 + 0.05 * u(), u(), 2.0 * u());
            let i = impact(v, w, n, r, e, mu);
            let after = [v[0] + i.dv[0], v[1] + i.dv[1]];
            let before = relative_energy(v, w, r);
            let later = relative_energy(after, w + i.dw, r);
            assert!(later <= before * (1.0 + 1e-12), "{before} -> {later}");
        }
    }
}
