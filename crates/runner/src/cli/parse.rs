//! Value parsers for the options: negative, fractional and huge values
//! reach a range check that says the range, instead of clap's "unexpected
//! argument" or "invalid digit"; every failure is a [`ValueError`].
//!
//! Invariant: for the line task every message is the previous release's,
//! word for word; values whose count depends on the task are checked
//! against it once it is known ([`Numbers::refused`] words the line
//! task's as its parser did).

use airgem_core::gem::{Scaling, UnknownScaling};
use airgem_core::task::{Component, TaskVector, TaskVectorError};
use std::num::{NonZeroU32, NonZeroU64};

/// Why an option's value was refused (clap prints it after the option).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ValueError {
    /// Not a whole number.
    #[error("expected a whole number >= {min}, got '{text}'")]
    NotWhole {
        /// The least value accepted.
        min: i128,
        /// What was given.
        text: String,
    },
    /// A whole number below the least accepted.
    #[error("expected a whole number >= {min}, got {value}")]
    TooSmall {
        /// The least value accepted.
        min: i128,
        /// What was given.
        value: i128,
    },
    /// A whole number too large for the option.
    #[error("{0} is too large")]
    TooLarge(i128),
    /// `--shard` without a `/`.
    #[error("expected K/N, e.g. 0/3")]
    ShardForm,
    /// A side of `--shard K/N` that is not a whole number.
    #[error("{what} '{text}' is not a whole number")]
    ShardNotWhole {
        /// `shard index` or `shard count`.
        what: &'static str,
        /// What was given.
        text: String,
    },
    /// `--shard K/N` out of range.
    #[error("need 0 <= K < N, got {k}/{n}")]
    ShardRange {
        /// K.
        k: i128,
        /// N.
        n: i128,
    },
    /// A shard count too large.
    #[error("shard count {0} is too large")]
    ShardTooLarge(i128),
    /// Comma-separated scales that are not a task vector.
    #[error(transparent)]
    Scales(#[from] TaskVectorError),
    /// A scale that is not positive and finite.
    #[error("every scale must be positive and finite, got {value} for {component}")]
    Scale {
        /// The component.
        component: Component,
        /// Its scale.
        value: f64,
    },
    /// Neither a scaling's name nor comma-separated scales.
    #[error("{0}, or 7 comma-separated scales")]
    ScaleName(UnknownScaling),
    /// Neither a scaling's name nor comma-separated scales, for the plane
    /// task.
    #[error("{0}, or 8 comma-separated scales")]
    PlaneScaleName(UnknownScaling),
    /// One of the plane task's eight numbers that is not a number.
    #[error("component {component} ('{text}') is not a number")]
    PlaneNotANumber {
        /// The plane task's component.
        component: &'static str,
        /// What was written for it.
        text: String,
    },
    /// One of a list of numbers that is not a number.
    #[error("'{0}' is not a number")]
    NotANumber(String),
    /// A single number that is not one (the message of `f64`'s parser).
    #[error(transparent)]
    Float(#[from] std::num::ParseFloatError),
}

/// Comma-separated numbers, and the text they were read from (their
/// count is checked against the task once it is known).
#[derive(Clone, Debug, PartialEq)]
pub struct Numbers(pub Vec<f64>, pub String);

impl Numbers {
    /// The message clap gives for a value its parser refuses, for a value
    /// of `option` (e.g. `--q <Q>`) found wrong once the task is known: the
    /// line task's messages are the previous release's, word for word.
    pub fn refused(&self, option: &str, why: impl std::fmt::Display) -> String {
        refused(option, &self.1, why)
    }
}

/// clap's message for a refused value `text` of `option`.
pub fn refused(option: &str, text: &str, why: impl std::fmt::Display) -> String {
    format!("invalid value '{text}' for '{option}': {why} (see `airgem --help`)")
}

impl std::ops::Deref for Numbers {
    type Target = [f64];
    fn deref(&self) -> &[f64] {
        &self.0
    }
}

/// Comma-separated numbers of any count (`--rails`).
pub fn numbers(s: &str) -> Result<Numbers, ValueError> {
    s.split(',')
        .map(|p| {
            let p = p.trim();
            p.parse::<f64>()
                .map_err(|_| ValueError::NotANumber(p.to_string()))
        })
        .collect::<Result<Vec<f64>, ValueError>>()
        .map(|v| Numbers(v, s.to_string()))
}

/// A task vector of either task (`--q`, `--sigma`): eight numbers are the
/// plane task's (kO,cO,kA,cA,thO0,thA0,xP0,yP0); anything else is read as
/// the line task's seven, with its messages unchanged. The count is
/// checked against the task asked for once it is known.
pub fn task_numbers(s: &str) -> Result<Numbers, ValueError> {
    if asks_for_scheme(std::env::args()) {
        // A plan scheme's vector: any count, checked against the task's n
        // once the task is resolved.
        return numbers(s);
    }
    task_numbers_for(s, asks_for_plane(std::env::args()))
}

/// Whether the command line asks for a scheme other than impedance
/// (`--scheme predictive`, `--scheme=hybrid`): the value parser of `--q`
/// peeks at it to accept the scheme's number of components.
fn asks_for_scheme(args: impl Iterator<Item = String>) -> bool {
    let args: Vec<String> = args.collect();
    args.iter().enumerate().any(|(i, a)| {
        let value = match a.strip_prefix("--scheme=") {
            Some(v) => Some(v),
            None if a == "--scheme" => args.get(i + 1).map(String::as_str),
            None => None,
        };
        value.is_some_and(|v| v != "impedance")
    })
}

/// Whether the command line asks for the plane task (`--goal plane`): a
/// value parser runs before the task is known, and peeks at it only to
/// word the plane task's messages (the line task's are unchanged).
fn asks_for_plane(args: impl Iterator<Item = String>) -> bool {
    let args: Vec<String> = args.collect();
    args.iter().enumerate().any(|(i, a)| {
        a == "--goal=plane" || (a == "--goal" && args.get(i + 1).is_some_and(|v| v == "plane"))
    })
}

/// [`task_numbers`] for the plane task (`plane`: any count, checked
/// against 8 once the task is resolved) or not.
fn task_numbers_for(s: &str, plane: bool) -> Result<Numbers, ValueError> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    if plane || parts.len() == airgem_core::task::plane::N {
        let spec = <airgem_core::task::Plane as airgem_core::task::Task>::SPEC;
        return parts
            .iter()
            .enumerate()
            .map(|(i, p)| {
                p.parse::<f64>().map_err(|_| match spec.components.get(i) {
                    Some(c) => ValueError::PlaneNotANumber {
                        component: c.name,
                        text: p.to_string(),
                    },
                    None => ValueError::NotANumber(p.to_string()),
                })
            })
            .collect::<Result<Vec<f64>, ValueError>>()
            .map(|v| Numbers(v, s.to_string()));
    }
    Ok(Numbers(TaskVector::parse_csv(s)?.0.to_vec(), s.to_string()))
}

/// `--target`: one number (the line task's y_T; `f64`'s message) or
/// comma-separated numbers (the plane task's X,Y).
pub fn target(s: &str) -> Result<Numbers, ValueError> {
    if s.contains(',') {
        return numbers(s);
    }
    Ok(Numbers(vec![s.parse::<f64>()?], s.to_string()))
}

/// `--scale` of either task: a scaling's name, or comma-separated scales
/// (eight are the plane task's, checked against it later; anything else
/// is [`scale`]'s seven, with its messages).
pub fn scale_arg(s: &str) -> Result<ScaleArg, ValueError> {
    scale_arg_for(s, asks_for_plane(std::env::args()))
}

/// [`scale_arg`] for the plane task (`plane`) or not.
fn scale_arg_for(s: &str, plane: bool) -> Result<ScaleArg, ValueError> {
    if plane {
        if s.contains(',') {
            return task_numbers_for(s, true).map(ScaleArg::Values);
        }
        return Scaling::parse_name(s)
            .map(ScaleArg::Named)
            .map_err(ValueError::PlaneScaleName);
    }
    if s.split(',').count() == airgem_core::task::plane::N {
        return task_numbers_for(s, false).map(ScaleArg::Values);
    }
    scale(s).map(|sc| match sc {
        Scaling::Explicit(v) => ScaleArg::Values(Numbers(v.to_vec(), s.to_string())),
        named => ScaleArg::Named(named),
    })
}

/// `--scale`: a scaling's name or n comma-separated scales.
#[derive(Clone, Debug, PartialEq)]
pub enum ScaleArg {
    /// A named scaling.
    Named(Scaling),
    /// Explicit scales (SI), one per component of the task.
    Values(Numbers),
}

/// Parse a whole number of at least `min` that fits in `T`.
fn whole<T: TryFrom<i128>>(s: &str, min: i128) -> Result<T, ValueError> {
    let v: i128 = s.trim().parse().map_err(|_| ValueError::NotWhole {
        min,
        text: s.to_string(),
    })?;
    if v < min {
        return Err(ValueError::TooSmall { min, value: v });
    }
    T::try_from(v).map_err(|_| ValueError::TooLarge(v))
}

/// A count of at least 1 (`--threads`).
pub fn count(s: &str) -> Result<usize, ValueError> {
    whole(s, 1)
}

/// An index from 0 (`--level`).
pub fn index(s: &str) -> Result<usize, ValueError> {
    whole(s, 0)
}

/// A count of at least 1 (`--tasks`).
pub fn count_u64(s: &str) -> Result<NonZeroU64, ValueError> {
    whole::<u64>(s, 1).map(|n| NonZeroU64::new(n).expect("checked >= 1"))
}

/// A count of at least 1 (`--cpus-per-task`).
pub fn count_u32(s: &str) -> Result<NonZeroU32, ValueError> {
    whole::<u32>(s, 1).map(|n| NonZeroU32::new(n).expect("checked >= 1"))
}

/// `--shard K/N` with 0 <= K < N.
pub fn shard(s: &str) -> Result<(u64, u64), ValueError> {
    let (k, n) = s.split_once('/').ok_or(ValueError::ShardForm)?;
    let whole = |v: &str, what: &'static str| {
        v.trim()
            .parse::<i128>()
            .map_err(|_| ValueError::ShardNotWhole {
                what,
                text: v.to_string(),
            })
    };
    let (k, n) = (whole(k, "shard index")?, whole(n, "shard count")?);
    if n < 1 || k < 0 || k >= n {
        return Err(ValueError::ShardRange { k, n });
    }
    let n = u64::try_from(n).map_err(|_| ValueError::ShardTooLarge(n))?;
    Ok((k as u64, n))
}

/// `--scale`: a scaling's name or 7 comma-separated scales.
pub fn scale(s: &str) -> Result<Scaling, ValueError> {
    if s.contains(',') {
        let v = TaskVector::parse_csv(s)?;
        if let Some((c, x)) = Component::ALL
            .iter()
            .zip(v.0)
            .find(|(_, x)| !(x.is_finite() && *x > 0.0))
        {
            return Err(ValueError::Scale {
                component: *c,
                value: x,
            });
        }
        return Ok(Scaling::Explicit(v.0));
    }
    Scaling::parse_name(s).map_err(ValueError::ScaleName)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn args(a: &[&str]) -> impl Iterator<Item = String> {
        a.iter()
            .map(|s| s.to_string())
            .collect::<Vec<_>>()
            .into_iter()
    }

    #[test]
    fn the_plane_task_is_seen_on_the_command_line() {
        assert!(asks_for_plane(args(&["airgem", "shot", "--goal", "plane"])));
        assert!(asks_for_plane(args(&["airgem", "shot", "--goal=plane"])));
        assert!(!asks_for_plane(args(&["airgem", "shot", "--goal", "line"])));
        assert!(!asks_for_plane(args(&["airgem", "shot", "--q", "plane"])));
    }

    #[test]
    fn task_numbers_word_each_tasks_messages() {
        // The line task's messages, as before the plane task.
        assert_eq!(
            task_numbers_for("1,2,3", false).unwrap_err().to_string(),
            "expected 7 comma-separated numbers (kO,cO,kA,cA,thO0,thA0,yP0), got 3"
        );
        assert_eq!(task_numbers_for("1,2,3,4,5,6,7,8", false).unwrap().len(), 8);
        // The plane task: any count (checked against 8 later), its names.
        assert_eq!(task_numbers_for("1,2,3", true).unwrap().len(), 3);
        assert_eq!(
            task_numbers_for("1,2,3,4,5,6,x,8", true)
                .unwrap_err()
                .to_string(),
            "component x_p0 ('x') is not a number"
        );
        assert_eq!(
            scale_arg_for("foo", true).unwrap_err().to_string(),
            "unknown scaling 'foo': expected nominal, nominal_angles_rad, sigma or unit, or 8 comma-separated scales"
        );
        assert_eq!(
            scale_arg_for("foo", false).unwrap_err().to_string(),
            "unknown scaling 'foo': expected nominal, nominal_angles_rad, sigma or unit, or 7 comma-separated scales"
        );
    }

    #[test]
    fn counts_and_indices_say_their_range() {
        assert_eq!(count("3"), Ok(3));
        assert_eq!(
            count("-1").unwrap_err().to_string(),
            "expected a whole number >= 1, got -1"
        );
        assert_eq!(
            count("0").unwrap_err().to_string(),
            "expected a whole number >= 1, got 0"
        );
        assert_eq!(index("0"), Ok(0));
        assert_eq!(
            index("-1").unwrap_err().to_string(),
            "expected a whole number >= 0, got -1"
        );
        assert!(index("1.5").unwrap_err().to_string().contains("got '1.5'"));
        assert!(count_u32("99999999999")
            .unwrap_err()
            .to_string()
            .contains("too large"));
        assert_eq!(count_u64("7").map(|n| n.get()), Ok(7));
    }
}
