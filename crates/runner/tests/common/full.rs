//! The full test set. Without `AIRGEM_FULL_TESTS=1` (which `.ci/run`
//! sets) the slowest tests run at a smaller size that still exercises
//! every behaviour they check, and say so on the terminal.

use std::fmt::Display;
use std::io::Write;

/// The environment variable that asks for the full test set.
pub const FULL_TESTS: &str = "AIRGEM_FULL_TESTS";

/// Is the full test set asked for (`AIRGEM_FULL_TESTS=1`)?
pub fn full_tests() -> bool {
    std::env::var(FULL_TESTS).as_deref() == Ok("1")
}

/// `full` with `AIRGEM_FULL_TESTS=1`, otherwise `quick`, which is said on
/// the terminal: written to standard error directly, so that the test
/// harness does not capture it (a passing test's `eprintln!` is hidden).
pub fn full_or_quick<T: Display>(test: &str, what: &str, full: T, quick: T) -> T {
    if full_tests() {
        return full;
    }
    let _ = writeln!(
        std::io::stderr(),
        "QUICK {test}: {what} {quick} instead of {full}; \
         {FULL_TESTS}=1 cargo test --workspace runs the full size (as CI does)"
    );
    quick
}
