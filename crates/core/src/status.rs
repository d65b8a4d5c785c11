//! The status of a shot: `ok`, or the class of its failure.
//!
//! Invariant: the strings ([`Status::as_str`]) are what every row's `status`
//! column and every count column of the summaries are named, so they never
//! change; [`Status::FAILURES`] fixes the order of the count columns.

use std::fmt;

/// The status of one shot.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Status {
    /// The shot struck and the puck came to rest.
    Ok,
    /// A non-finite or out-of-range input.
    InvalidInput,
    /// The mallet never reached the puck.
    NoStrike,
    /// The arm's state blew up, or the result is not finite or breaks the
    /// energy bound.
    Diverged,
    /// The integrator could not meet its tolerance or its step budget.
    SolverFailure,
}

impl Status {
    /// The failure classes, in the order of the summaries' count columns.
    pub const FAILURES: [Status; 4] = [
        Status::InvalidInput,
        Status::NoStrike,
        Status::Diverged,
        Status::SolverFailure,
    ];

    /// The status as written in the output (`ok`, `invalid_input`, ...).
    pub const fn as_str(self) -> &'static str {
        match self {
            Status::Ok => "ok",
            Status::InvalidInput => "invalid_input",
            Status::NoStrike => "no_strike",
            Status::Diverged => "diverged",
            Status::SolverFailure => "solver_failure",
        }
    }

    /// The status written as `s`, if it is one.
    pub fn parse(s: &[u8]) -> Option<Status> {
        std::iter::once(Status::Ok)
            .chain(Status::FAILURES)
            .find(|k| k.as_str().as_bytes() == s)
    }

    /// Is this `ok`?
    pub fn is_ok(self) -> bool {
        self == Status::Ok
    }

    /// The position of a failure class in [`Status::FAILURES`] (`None` for
    /// `ok`).
    pub fn failure_index(self) -> Option<usize> {
        Status::FAILURES.iter().position(|s| *s == self)
    }
}

impl fmt::Display for Status {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

impl PartialEq<&str> for Status {
    fn eq(&self, other: &&str) -> bool {
        self.as_str() == *other
    }
}

impl PartialEq<Status> for &str {
    fn eq(&self, other: &Status) -> bool {
        *self == other.as_str()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn strings_round_trip_and_keep_their_order() {
        for s in std::iter::once(Status::Ok).chain(Status::FAILURES) {
            assert_eq!(Status::parse(s.as_str().as_bytes()), Some(s));
        }
        assert_eq!(
            Status::FAILURES.map(Status::as_str),
            ["invalid_input", "no_strike", "diverged", "solver_failure"]
        );
        assert_eq!(Status::parse(b"OK"), None);
        assert_eq!(Status::Diverged.failure_index(), Some(2));
        assert_eq!(Status::Ok.failure_index(), None);
        assert!(Status::Ok == "ok" && "no_strike" == Status::NoStrike);
    }
}
