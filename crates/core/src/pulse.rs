//! A force pulse at the mallet: a constant force F (N, world x and y) on
//! the mallet B during [onset, onset + duration), one piece of code for
//! every task that carries one ([`crate::task::WithLoad`],
//! [`crate::task::Driven`]).
//!
//! # Derivation
//!
//! B = L (sin th1 + sin th2, cos th1 + cos th2) ([`crate::arm::Arm::mallet_position`],
//! absolute angles clockwise from +y), so its Jacobian with respect to
//! (th1, th2) is
//!
//! ```text
//! J_B = L [[ cos th1,  cos th2],
//!          [-sin th1, -sin th2]],
//! ```
//!
//! and the virtual work F . dB = (J_B^T F) . d theta gives the generalized
//! forces on (th1, th2)
//!
//! ```text
//! Q_F = J_B^T F = L (cos th1 F_x - sin th1 F_y, cos th2 F_x - sin th2 F_y).
//! ```
//!
//! The arm's equations are M(d) a + C = Q with Q = (-M_O + M_A, -M_A)
//! ([`crate::model::Lagrange`], [`crate::load::Loaded`]); any Q is a pair
//! of joint moments (M_A = -Q2, M_O = -Q1 - Q2), so the pulse enters as
//! the moments (M_O - Q_F1 - Q_F2, M_A - Q_F2) ([`PulseField::apply`]):
//! the same equations of motion, the pulse's generalized force added to
//! the joints'. A +x force on an arm whose links point along +y (th = 0)
//! gives Q_F = (L F_x, L F_x) > 0: both angles grow, B moves toward +x.
//!
//! The force switches on at the onset and off at the end: both are
//! breakpoints of the right-hand side ([`Pulse::next_breakpoint`]): the
//! integration stops there and restarts, so every piece sees the pulse
//! either on or off throughout ([`Pulse::force_at`] of the piece's start,
//! or of any stage time, which the integrator clamps to the piece).
//!
//! # Energy
//!
//! The pulse does work on the arm (F . (B(t2) - B(t1)) over its span), so
//! the passive impedance arm's energy bound ([`crate::bound`]) no longer
//! holds for a pulsed arm. A pulsed shot is checked by the energy balance
//! of [`crate::effort::balance_rule`] instead: the arm's kinetic energy
//! changes by the work of the joint moments plus the pulse's work,
//! integrated along the motion ([`crate::effort`]); that balance holds for
//! any forces, passive or not.
//!
//! Invariant: a pulse of zero force or zero duration is no pulse ([`active`]):
//! the shot takes the unpulsed path, chosen once per shot, bit for bit; a
//! pulse runs on the lagrange model with the exact strike or contact only
//! ([`check`]).

use crate::arm::Arm;
use crate::error::ShotError;
use crate::lanes::{Lane, Real};
use crate::model::ModelKind;

/// A constant force at the mallet during [onset, onset + duration).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pulse {
    /// The force (F_x, F_y), N, in world axes.
    pub force: [f64; 2],
    /// When it starts, s (>= 0).
    pub onset: f64,
    /// How long it lasts, s (>= 0).
    pub duration: f64,
}

impl Pulse {
    /// When it ends, s.
    pub fn end(&self) -> f64 {
        self.onset + self.duration
    }

    /// The first breakpoint of the pulse after `t` (s): its onset, its end,
    /// or infinity.
    #[inline(always)]
    pub fn next_breakpoint(&self, t: f64) -> f64 {
        if t < self.onset {
            self.onset
        } else if t < self.end() {
            self.end()
        } else {
            f64::INFINITY
        }
    }

    /// The force at time `t` (s): `force` in [onset, end), else zero.
    #[inline(always)]
    pub fn force_at(&self, t: f64) -> [f64; 2] {
        if self.onset <= t && t < self.end() {
            self.force
        } else {
            [0.0, 0.0]
        }
    }

    /// The pulse's generalized force (Q_1, Q_2) on (th1, th2) at angles
    /// (th1, th2) with the force `f` (module documentation).
    #[inline(always)]
    pub fn generalized_force<V: Real>(arm: &Arm, th1: V, th2: V, f: [V; 2]) -> (V, V) {
        let (s1, c1) = th1.sin_cos();
        let (s2, c2) = th2.sin_cos();
        (
            (c1 * f[0] - s1 * f[1]) * arm.length,
            (c2 * f[0] - s2 * f[1]) * arm.length,
        )
    }
}

/// The pulse that acts: `None` for no pulse, a zero force or a zero
/// duration (module invariant).
pub fn active(pulse: Option<Pulse>) -> Option<Pulse> {
    pulse.filter(|p| p.force != [0.0, 0.0] && p.duration != 0.0)
}

/// The first breakpoint of `pulse` after `t` (infinite for none).
#[inline(always)]
pub fn breakpoint(pulse: &Option<Pulse>, t: f64) -> f64 {
    match pulse {
        Some(p) => p.next_breakpoint(t),
        None => f64::INFINITY,
    }
}

/// Validate a pulse: a finite force, a finite onset >= 0 and a finite
/// duration >= 0 ([`ShotError::InvalidInput`]); one that acts needs the
/// lagrange model (`model`) with the exact strike (`exact`)
/// ([`ShotError::Unsupported`]).
pub fn check(pulse: &Option<Pulse>, model: ModelKind, exact: bool) -> Result<(), ShotError> {
    let Some(p) = pulse else { return Ok(()) };
    let invalid = |field, value, reason| {
        Err(ShotError::InvalidInput {
            field,
            value,
            reason,
        })
    };
    for (field, v) in [("pulse.force_x", p.force[0]), ("pulse.force_y", p.force[1])] {
        if !v.is_finite() {
            return invalid(field, v, "the pulse's force must be finite");
        }
    }
    if !(p.onset.is_finite() && p.onset >= 0.0) {
        return invalid("pulse.onset", p.onset, "must be finite and >= 0");
    }
    if !(p.duration.is_finite() && p.duration >= 0.0) {
        return invalid("pulse.duration", p.duration, "must be finite and >= 0");
    }
    if active(*pulse).is_some() {
        if model != ModelKind::Lagrange {
            return Err(ShotError::Unsupported {
                what: "a force pulse at the mallet runs the lagrange model only",
            });
        }
        if !exact {
            return Err(ShotError::Unsupported {
                what: "a force pulse at the mallet needs the exact strike (no grid strike rule)",
            });
        }
    }
    Ok(())
}

/// The pulse in each lane's right-hand side: whether the shot has one
/// (the same in every lane, chosen once per shot) and each lane's force
/// on its current piece (the pulse's force or zero).
#[derive(Clone, Copy, Debug)]
pub struct PulseField<V> {
    /// Does the shot have a pulse that acts?
    pub pulsed: bool,
    /// The force on the lane's current piece, N.
    pub force: [V; 2],
}

impl<V: Real> PulseField<V> {
    /// The field of `pulse` (already [`active`]) at time `t` (s).
    pub fn at(pulse: &Option<Pulse>, t: f64) -> PulseField<V> {
        let f = pulse.map_or([0.0, 0.0], |p| p.force_at(t));
        PulseField {
            pulsed: pulse.is_some(),
            force: f.map(V::from_f64),
        }
    }

    /// The joint moments with the pulse's generalized force added (module
    /// documentation); unchanged without a pulse.
    #[inline(always)]
    pub fn apply(&self, arm: &Arm, y: &[V; 4], mo: V, ma: V) -> (V, V) {
        if !self.pulsed {
            return (mo, ma);
        }
        let (q1, q2) = Pulse::generalized_force(arm, y[0], y[2], self.force);
        (mo - q1 - q2, ma - q2)
    }
}

impl<V: Lane> PulseField<V> {
    /// Set lane `i` to `v`.
    #[inline(always)]
    pub fn set(&mut self, i: usize, v: &PulseField<f64>) {
        self.pulsed = v.pulsed;
        self.force[0].set(i, v.force[0]);
        self.force[1].set(i, v.force[1]);
    }

    /// Lane `i`.
    #[inline(always)]
    pub fn get(&self, i: usize) -> PulseField<f64> {
        PulseField {
            pulsed: self.pulsed,
            force: [self.force[0].get(i), self.force[1].get(i)],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_generalized_force_is_the_jacobians_transpose() {
        let arm = Arm {
            length: 0.7,
            mass: 1.0,
        };
        let (th1, th2) = (0.4, -1.1);
        let f = [2.0, -3.0];
        let (q1, q2) = Pulse::generalized_force(&arm, th1, th2, f);
        // Central differences of F . B.
        let work = |a: f64, b: f64| {
            let p = arm.mallet_position(&[a, 0.0, b, 0.0]);
            f[0] * p[0] + f[1] * p[1]
        };
        let h = 1e-6;
        let d1 = (work(th1 + h, th2) - work(th1 - h, th2)) / (2.0 * h);
        let d2 = (work(th1, th2 + h) - work(th1, th2 - h)) / (2.0 * h);
        assert!((q1 - d1).abs() < 1e-8 && (q2 - d2).abs() < 1e-8);
    }

    #[test]
    fn breakpoints_and_the_force_switch_at_onset_and_end() {
        let p = Pulse {
            force: [1.0, 2.0],
            onset: 0.1,
            duration: 0.05,
        };
        assert_eq!(p.next_breakpoint(0.0), 0.1);
        assert_eq!(p.next_breakpoint(0.1), p.end());
        assert_eq!(p.next_breakpoint(p.end()), f64::INFINITY);
        assert_eq!(p.force_at(0.0999), [0.0, 0.0]);
        assert_eq!(p.force_at(0.1), [1.0, 2.0]);
        assert_eq!(p.force_at(p.end()), [0.0, 0.0]);
        assert_eq!(active(Some(Pulse { duration: 0.0, ..p })), None);
        assert_eq!(
            active(Some(Pulse {
                force: [0.0; 2],
                ..p
            })),
            None
        );
        let bad = Pulse { onset: -1.0, ..p };
        assert!(matches!(
            check(&Some(bad), ModelKind::Lagrange, true),
            Err(ShotError::InvalidInput {
                field: "pulse.onset",
                ..
            })
        ));
        assert!(matches!(
            check(&Some(p), ModelKind::Thesis, true),
            Err(ShotError::Unsupported { .. })
        ));
    }
}
