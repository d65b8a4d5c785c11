//! Issue 19, items 3, 4 and 8, through the binary: values beyond the core's
//! accepted ranges are refused with one line that names the field and the
//! range (exit 2, nothing written), shots pushed out of range by the noise
//! are `invalid_input` rows (never ok), and an unreachable target's message
//! tells the range of f that was explored.

use crate::common::*;
use airgem_runner::experiment::Experiment;
use airgem_runner::experiment::Manifest;
use airgem_runner::store::Dataset;
use serde_json::{json, Value};
use std::fs;
use tempfile::TempDir;

/// The one-line error of a refused command (exit 2), as text.
fn refused(args: &[&str]) -> String {
    let o = airgem(args);
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
    assert!(err.starts_with("error: "), "{args:?}: {err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: {err}");
    assert!(o.stdout.is_empty(), "{args:?}");
    err
}

fn q_with_c_o(c_o: &str) -> String {
    format!("10,{c_o},10,5,0.7227,-1.4454,0.4466")
}

#[test]
fn shots_beyond_the_damping_range_are_invalid_input_naming_it() {
    for c_o in ["1e13", "1e30", "1e50", "1e100", "1e200", "1.797e308"] {
        let q = q_with_c_o(c_o);
        for cmd in ["shot", "gem"] {
            let err = refused(&[cmd, "--q", &q]);
            assert!(err.contains("(invalid_input)") || cmd == "gem", "{err}");
            assert!(err.contains("invalid input: c_o = "), "{err}");
            assert!(err.contains("<= 1e12 N m s/rad"), "{err}");
        }
        let err = refused(&["solve", "--vary", "kappa_a", "--q", &q]);
        assert!(err.contains("c_o") && err.contains("1e12"), "{err}");
    }
    for bad in ["NaN", "inf", "-inf"] {
        let err = refused(&["shot", "--q", &q_with_c_o(bad)]);
        assert!(
            err.contains("must be finite") && err.contains("invalid_input"),
            "{err}"
        );
    }
    // -0.0 and a subnormal damping are no damping: ok, the same y_final.
    let y = |c_o: &str| {
        let o = airgem(&["shot", "--json", "--q", &q_with_c_o(c_o)]);
        assert!(o.status.success(), "{c_o}: {}", text(&o.stderr));
        let v: Value = serde_json::from_slice(&o.stdout).unwrap();
        v["y_final"].as_f64().unwrap()
    };
    let none = y("0");
    for c_o in ["-0.0", "5e-324"] {
        assert!((y(c_o) - none).abs() < 1e-12 * none, "{c_o}");
    }
}

#[test]
fn tolerances_beyond_their_range_are_refused_naming_it() {
    for flag in ["--rtol", "--atol"] {
        for v in ["1e308", "1e10", "1", "0.001"] {
            let err = refused(&["shot", flag, v]);
            let field = &flag[2..];
            assert!(err.contains(&format!("invalid input: {field} = ")), "{err}");
            assert!(
                err.contains("<= 1e-6") && err.contains("invalid_input"),
                "{err}"
            );
        }
    }
    // Tiny tolerances are accepted; unmeetable, they are a solver failure.
    let err = refused(&["shot", "--rtol", "5e-324", "--atol", "5e-324"]);
    assert!(err.contains("solver_failure"), "{err}");
    let o = airgem(&["shot", "--rtol", "1e-6", "--atol", "1e-6"]);
    assert!(o.status.success(), "{}", text(&o.stderr));
}

/// `experiments/ci-small.json` with `q_star.<key>` = `v` (raw JSON text).
fn ci_small_with(key: &str, v: &str) -> String {
    let mut m = shipped_json("ci-small.json");
    m["q_star"][key] = json!(0.5);
    m.to_string()
        .replace(&format!("\"{key}\":0.5"), &format!("\"{key}\":{v}"))
}

#[test]
fn a_manifest_q_star_beyond_its_range_is_refused_before_anything_is_computed() {
    for (key, v, needle) in [
        ("c_o", "1e200", "<= 1e12 N m s/rad"),
        ("c_o", "1.797e308", "<= 1e12 N m s/rad"),
        ("c_o", "1e30", "<= 1e12 N m s/rad"),
        ("c_a", "-1e-300", "must be >= 0"),
        ("theta_o0", "7", "[-2 pi, 2 pi]"),
    ] {
        let manifest = ci_small_with(key, v);
        let tmp = TempDir::new().unwrap();
        let path = tmp.path().join("m.json");
        fs::write(&path, &manifest).unwrap();
        let out = tmp.path().join("out");
        let err = refused(&run_no_report_args(s(&path), s(&out), &[]));
        let field = format!("q_star.{key}");
        assert!(err.contains(&format!("manifest field '{field}'")), "{err}");
        assert!(err.contains(needle), "{err}");
        assert!(!out.exists(), "{key} = {v}: the output folder was created");
        // The library says the same, before it solves anything.
        let e = Experiment::prepare(Manifest::parse(&manifest).unwrap()).unwrap_err();
        assert_eq!(e.path, field.as_str(), "{e}");
    }
    // A tolerance the manifest parser allows but the core refuses.
    let m: Value = serde_json::from_str(&ci_small_with("c_o", "5.0")).unwrap();
    let mut m = m;
    m["rtol"] = json!(0.5);
    let e = Experiment::prepare(Manifest::parse(&m.to_string()).unwrap()).unwrap_err();
    assert_eq!(e.path, "rtol", "{e}");
    assert!(e.to_string().contains("<= 1e-6"), "{e}");
}

#[test]
fn noise_that_drives_shots_out_of_range_gives_invalid_input_rows_never_ok() {
    // The run: Gaussian noise of sigma 1e40 on c_O gave 4 of 4 ok
    // shots, a mean goal error of -2.4e183 and a NaN std. Every draw now
    // lies outside [0, 1e12]: invalid input, recorded as a failure.
    let tmp = TempDir::new().unwrap();
    let manifest = json!({
        "name": "wild-damping",
        "noise": {"sigma": {"c_o": 1e40}},
        "levels": [1.0],
        "shots": 4,
        "seed": 1
    });
    let path = tmp.path().join("m.json");
    fs::write(&path, manifest.to_string()).unwrap();
    let out = tmp.path().join("out");
    let o = run_no_report(&path, &out, &[]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let ds = Dataset::open(&out).unwrap();
    let mut statuses = Vec::new();
    for c in ds.plan().level_chunks(0) {
        let rows = ds.read_part(&c).unwrap();
        for i in 0..rows.len() {
            assert!(rows.q[1][i].abs() > 1e12, "c_o = {}", rows.q[1][i]);
            assert_eq!(rows.y_final()[i], None);
            statuses.push(rows.status[i].to_string());
        }
    }
    assert_eq!(statuses, vec!["invalid_input"; 4]);
    let md = fs::read_to_string(out.join("summary.md")).unwrap();
    assert!(!md.contains("NaN") && !md.contains("e183"), "{md}");
    let v = airgem(&["verify", out.to_str().unwrap()]);
    assert!(v.status.success(), "{}", text(&v.stderr));
}

#[test]
fn an_unreachable_target_names_the_values_of_f_explored() {
    // f(kappa_a) on [0, 1000] is 5.6 m at Table 3's kappa_a = 10 and 2791.9
    // m at 1000 (the scan misses the lower values near 0+); the message
    // said "f ranges over [0, 0]".
    let f_1000 = {
        let o = airgem(&["shot", "--json", "--q", "10,5,1000,5,0.7227,-1.4454,0.4466"]);
        let v: Value = serde_json::from_slice(&o.stdout).unwrap();
        v["y_final"].as_f64().unwrap()
    };
    assert!((f_1000 - 2791.909).abs() < 1e-3, "{f_1000}");
    for target in ["1e308", "1e4"] {
        let err = refused(&["solve", "--vary", "kappa_a", "--target", target]);
        assert!(!err.contains("[0, 0]"), "{err}");
        assert!(
            err.contains("f ranges over [5.648186, 2791.909] m"),
            "{err}"
        );
        assert!(
            err.contains("closest to the target: 2791.909 m at kappa_a = 1000"),
            "{err}"
        );
        assert!(err.contains("minimum at kappa_a = 10,"), "{err}");
    }
    let err = refused(&["solve", "--vary", "kappa_a", "--target", "-5"]);
    assert!(
        err.contains("closest to the target: 5.648186 m at kappa_a = 10"),
        "{err}"
    );
}
