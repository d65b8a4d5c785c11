//! The command-line tool's error: a one-line message and an exit code.

use crate::store::DatasetError;
use std::fmt;

/// Exit code for bad input (invalid arguments, manifests or parameters, and
/// shots that fail with a typed error).
pub const EXIT_INPUT: u8 = 2;
/// Exit code for failures of the environment (I/O, a held lock).
pub const EXIT_RUNTIME: u8 = 1;

/// An error to report on one line before exiting with `code`.
#[derive(Debug)]
pub struct CliError {
    /// Process exit code.
    pub code: u8,
    /// One-line message.
    pub message: String,
    /// Text for standard output before the message (e.g. `verify`'s
    /// findings, one per line).
    pub stdout: String,
}

impl CliError {
    /// A bad-input error (exit code 2).
    pub fn input(message: impl Into<String>) -> Self {
        CliError {
            code: EXIT_INPUT,
            message: message.into(),
            stdout: String::new(),
        }
    }

    /// An environment/runtime error (exit code 1).
    pub fn runtime(message: impl Into<String>) -> Self {
        CliError {
            code: EXIT_RUNTIME,
            message: message.into(),
            stdout: String::new(),
        }
    }
}

impl From<DatasetError> for CliError {
    fn from(e: DatasetError) -> CliError {
        if let Some(signal) = e.signal() {
            CliError {
                code: 128 + signal as u8,
                message: e.to_string(),
                stdout: String::new(),
            }
        } else if e.is_input() {
            CliError::input(e.to_string())
        } else {
            CliError::runtime(e.to_string())
        }
    }
}

impl fmt::Display for CliError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for CliError {}
