//! Value parsers for the options that take counts and indices: negative,
//! fractional and huge values reach a range check that says the range,
//! instead of clap's "unexpected argument" or "invalid digit".

use std::num::{NonZeroU32, NonZeroU64};

/// Parse a whole number of at least `min` that fits in `T`.
fn whole<T: TryFrom<i128>>(s: &str, min: i128) -> Result<T, String> {
    let v: i128 = s
        .trim()
        .parse()
        .map_err(|_| format!("expected a whole number >= {min}, got '{s}'"))?;
    if v < min {
        return Err(format!("expected a whole number >= {min}, got {v}"));
    }
    T::try_from(v).map_err(|_| format!("{v} is too large"))
}

/// A count of at least 1 (`--threads`).
pub fn count(s: &str) -> Result<usize, String> {
    whole(s, 1)
}

/// An index from 0 (`--level`).
pub fn index(s: &str) -> Result<usize, String> {
    whole(s, 0)
}

/// A count of at least 1 (`--tasks`).
pub fn count_u64(s: &str) -> Result<NonZeroU64, String> {
    whole::<u64>(s, 1).map(|n| NonZeroU64::new(n).expect("checked >= 1"))
}

/// A count of at least 1 (`--cpus-per-task`).
pub fn count_u32(s: &str) -> Result<NonZeroU32, String> {
    whole::<u32>(s, 1).map(|n| NonZeroU32::new(n).expect("checked >= 1"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_and_indices_say_their_range() {
        assert_eq!(count("3"), Ok(3));
        assert_eq!(
            count("-1").unwrap_err(),
            "expected a whole number >= 1, got -1"
        );
        assert_eq!(
            count("0").unwrap_err(),
            "expected a whole number >= 1, got 0"
        );
        assert_eq!(index("0"), Ok(0));
        assert_eq!(
            index("-1").unwrap_err(),
            "expected a whole number >= 0, got -1"
        );
        assert!(index("1.5").unwrap_err().contains("got '1.5'"));
        assert!(count_u32("99999999999").unwrap_err().contains("too large"));
        assert_eq!(count_u64("7").map(|n| n.get()), Ok(7));
    }
}
