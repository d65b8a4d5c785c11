//! Value parsers for the options: negative, fractional and huge values
//! reach a range check that says the range, instead of clap's "unexpected
//! argument" or "invalid digit"; every failure is a [`ValueError`].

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
