//! Running the `airgem` binary.

use serde_json::Value;
use std::path::Path;
use std::process::{Child, Command, Output, Stdio};

/// Path of the binary under test.
pub fn bin() -> &'static str {
    env!("CARGO_BIN_EXE_airgem")
}

/// Run the binary with `args` (no standard input), capturing its output.
pub fn airgem(args: &[&str]) -> Output {
    airgem_env(args, &[])
}

/// [`airgem`] with extra environment variables.
pub fn airgem_env(args: &[&str], env: &[(&str, &str)]) -> Output {
    let mut c = Command::new(bin());
    c.args(args).stdin(Stdio::null());
    for (k, v) in env {
        c.env(k, v);
    }
    c.output().expect("cannot start the airgem binary")
}

/// Start the binary with `args` (no standard input, both outputs piped).
pub fn spawn(args: &[&str]) -> Child {
    Command::new(bin())
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("cannot start the airgem binary")
}

/// Bytes of an output stream as text.
pub fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

/// A path as a command-line argument.
pub fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// `what` succeeded; its standard output.
pub fn assert_ok(o: &Output, what: &str) -> String {
    assert!(
        o.status.success(),
        "{what} failed ({}):\nstdout: {}\nstderr: {}",
        o.status,
        text(&o.stdout),
        text(&o.stderr)
    );
    text(&o.stdout)
}

/// A command that succeeded and printed one JSON object on stdout: that
/// object.
pub fn json(out: &Output) -> Value {
    assert!(
        out.status.success(),
        "stderr: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("stdout is one JSON object")
}

/// A failure: exit code 2, nothing on stdout, and exactly one line on
/// stderr, `error: ...`, that says `what`.
pub fn assert_one_line_error(out: &Output, what: &str) {
    assert_eq!(
        out.status.code(),
        Some(2),
        "stdout: {}",
        String::from_utf8_lossy(&out.stdout)
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(err.trim_end().lines().count(), 1, "not one line: {err:?}");
    assert!(err.starts_with("error: "), "{err}");
    assert!(err.contains(what), "{err:?} does not mention {what:?}");
    assert!(out.stdout.is_empty());
}

/// The arguments of `airgem run MANIFEST --out OUT --quiet EXTRA...`.
pub fn run_args<'a>(manifest: &'a str, out: &'a str, extra: &[&'a str]) -> Vec<&'a str> {
    let mut args = vec!["run", manifest, "--out", out, "--quiet"];
    args.extend_from_slice(extra);
    args
}

/// `airgem run MANIFEST --out OUT --quiet EXTRA...`.
pub fn run(manifest: &Path, out: &Path, extra: &[&str]) -> Output {
    airgem(&run_args(s(manifest), s(out), extra))
}

/// [`run`], insisting on success; its standard output.
pub fn run_ok(manifest: &Path, out: &Path, extra: &[&str]) -> String {
    let o = run(manifest, out, extra);
    assert_ok(
        &o,
        &format!(
            "airgem run {} --out {} {extra:?}",
            manifest.display(),
            out.display()
        ),
    )
}

/// The arguments of `airgem run MANIFEST --out OUT --quiet --no-report
/// EXTRA...`.
pub fn run_no_report_args<'a>(manifest: &'a str, out: &'a str, extra: &[&'a str]) -> Vec<&'a str> {
    let mut args = run_args(manifest, out, &["--no-report"]);
    args.extend_from_slice(extra);
    args
}

/// `airgem run MANIFEST --out OUT --quiet --no-report EXTRA...`.
pub fn run_no_report(manifest: &Path, out: &Path, extra: &[&str]) -> Output {
    airgem(&run_no_report_args(s(manifest), s(out), extra))
}

/// [`run_no_report`], insisting on success; its standard output.
pub fn run_no_report_ok(manifest: &Path, out: &Path, extra: &[&str]) -> String {
    let mut args = vec!["--no-report"];
    args.extend_from_slice(extra);
    run_ok(manifest, out, &args)
}

/// Does a run's stdout say that `n` files on disk were redone (damaged or
/// foreign)? (Two wordings of the same count.)
pub fn says_redone(stdout: &str, n: usize) -> bool {
    stdout.contains(&format!("({n} damaged or foreign files redone)"))
        || stdout.contains(&format!(
            "({n} files on disk did not match their place and were redone"
        ))
}
