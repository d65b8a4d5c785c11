//! Helpers shared by the integration tests that drive the `airgem` binary.

#![allow(dead_code)] // each test crate uses its own subset

use std::process::{Command, Output, Stdio};

/// Path of the binary under test.
pub fn bin() -> &'static str {
    env!("CARGO_BIN_EXE_airgem")
}

/// Run the binary with `args` (no standard input), capturing its output.
pub fn airgem(args: &[&str]) -> Output {
    Command::new(bin())
        .args(args)
        .stdin(Stdio::null())
        .output()
        .expect("cannot start the airgem binary")
}

/// Bytes of an output stream as text.
pub fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}
