//! Control schemes, by name: how the joint moments of a shot are made.
//!
//! * [`Scheme::Impedance`] (default): springs and dampers about rest angles
//!   ([`crate::torque::Impedance`]), the thesis's scheme; its tasks are
//!   [`crate::task::Line`] and [`crate::task::Plane`].
//! * [`Scheme::Predictive`]: the inverse dynamics of a joint plan under the
//!   arm's internal model, feed-forward only ([`crate::drive`]).
//! * [`Scheme::Hybrid`]: predictive plus impedance about the plan.
//!
//! Invariant: the impedance scheme's shots are exactly those of the tasks
//! before schemes existed (bit for bit); the plan schemes are their own
//! task types ([`crate::task::driven`]), one per (goal, scheme).

use std::fmt;
use std::str::FromStr;

/// A control scheme.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Scheme {
    /// Springs and dampers about rest angles (the default).
    #[default]
    Impedance,
    /// Feed-forward inverse dynamics of a joint plan.
    Predictive,
    /// Predictive plus impedance about the plan.
    Hybrid,
}

impl Scheme {
    /// Every scheme, the default first (the names [`FromStr`] accepts).
    pub const ALL: [Scheme; 3] = [Scheme::Impedance, Scheme::Predictive, Scheme::Hybrid];

    /// The scheme's name (`impedance`, `predictive`, `hybrid`).
    pub fn name(self) -> &'static str {
        match self {
            Scheme::Impedance => "impedance",
            Scheme::Predictive => "predictive",
            Scheme::Hybrid => "hybrid",
        }
    }
}

impl fmt::Display for Scheme {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Error for a scheme name that is not one of [`Scheme::ALL`].
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("unknown scheme '{0}' (expected 'impedance', 'predictive' or 'hybrid')")]
pub struct UnknownScheme(pub String);

impl FromStr for Scheme {
    type Err = UnknownScheme;
    fn from_str(s: &str) -> Result<Self, UnknownScheme> {
        Scheme::ALL
            .into_iter()
            .find(|m| m.name() == s)
            .ok_or_else(|| UnknownScheme(s.to_string()))
    }
}

/// A plan-following scheme as a type: [`Predictive`] or [`Hybrid`].
pub trait PlanScheme: Copy + fmt::Debug + Default + PartialEq + Send + Sync + 'static {
    /// The scheme's value.
    const SCHEME: Scheme;
    /// Does the law add impedance about the plan (and the task vector
    /// carry its four gains)?
    const FEEDBACK: bool;
}

/// The predictive scheme as a type.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Predictive;

/// The hybrid scheme as a type.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Hybrid;

impl PlanScheme for Predictive {
    const SCHEME: Scheme = Scheme::Predictive;
    const FEEDBACK: bool = false;
}

impl PlanScheme for Hybrid {
    const SCHEME: Scheme = Scheme::Hybrid;
    const FEEDBACK: bool = true;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip() {
        for s in Scheme::ALL {
            assert_eq!(s.name().parse::<Scheme>(), Ok(s));
        }
        assert_eq!(Scheme::default(), Scheme::Impedance);
        assert!("pid".parse::<Scheme>().is_err());
    }
}
