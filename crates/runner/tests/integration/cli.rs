//! The `airgem` command line: output shapes, exit codes and one-line errors
//! for shot, trajectory, gem and solve.

use serde_json::Value;
use std::process::Command;

use crate::common::{airgem, assert_one_line_error, json, run_no_report};

#[test]
fn shot_json_has_the_documented_fields_and_reproduces_table3() {
    let v = json(&airgem(&["shot", "--model", "thesis", "--json"]));
    for key in [
        "y_final",
        "goal_error",
        "strike_time",
        "beta",
        "v_mallet",
        "puck_speed",
        "rhs_evals",
        "model",
    ] {
        assert!(v.get(key).is_some(), "missing {key}");
    }
    assert_eq!(v["model"], "thesis");
    assert!((v["y_final"].as_f64().unwrap() - 6.99672).abs() < 1e-5);
    assert!(
        (v["goal_error"].as_f64().unwrap() - (v["y_final"].as_f64().unwrap() - 7.0)).abs() < 1e-15
    );
    assert_eq!(v["v_mallet"].as_array().unwrap().len(), 2);
    let lag = json(&airgem(&["shot", "--json"]));
    assert_eq!(lag["model"], "lagrange");
    assert!((lag["y_final"].as_f64().unwrap() - 5.648185637).abs() < 1e-8);
}

#[test]
fn shot_accepts_q_target_and_tolerance() {
    let v = json(&airgem(&[
        "shot",
        "--q",
        "10,5,11.367038889775861,5,0.7227,-1.4454,0.4466",
        "--target",
        "7",
        "--rtol",
        "1e-12",
        "--atol",
        "1e-12",
        "--json",
    ]));
    assert!(v["goal_error"].as_f64().unwrap().abs() < 1e-9);
    assert_eq!(v["rtol"].as_f64().unwrap(), 1e-12);
}

#[test]
fn every_failure_class_is_one_line_and_exit_2() {
    // Beyond the reach 2L.
    assert_one_line_error(
        &airgem(&["shot", "--q", "10,5,10,5,0.7227,-1.4454,3"]),
        "invalid_input",
    );
    // Negative stiffness.
    assert_one_line_error(
        &airgem(&["shot", "--q", "10,5,-1,5,0.7227,-1.4454,0.4466"]),
        "kappa_a",
    );
    // Not a number.
    assert_one_line_error(
        &airgem(&["shot", "--q", "10,5,NaN,5,0.7227,-1.4454,0.4466"]),
        "must be finite",
    );
    // Settles short of the puck: rest reach 2 cos(1.5) = 0.14 m < 0.4466 m.
    assert_one_line_error(
        &airgem(&["shot", "--q", "10,5,10,5,0.7227,-3,0.4466"]),
        "no_strike",
    );
    // Zero stiffness: the arm never moves.
    assert_one_line_error(
        &airgem(&["shot", "--q", "0,5,0,5,0.7227,-1.4454,0.4466"]),
        "no_strike",
    );
    // A tolerance that cannot be met.
    assert_one_line_error(
        &airgem(&["shot", "--rtol", "1e-300", "--atol", "1e-300"]),
        "solver_failure",
    );
    // Wrong number of components.
    let out = airgem(&["shot", "--q", "1,2,3"]);
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn trajectory_csv_and_json_agree_and_start_at_table1() {
    let csv = airgem(&["trajectory", "--t-end", "0.01", "--dt", "0.001"]);
    assert!(csv.status.success());
    let text = String::from_utf8(csv.stdout).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("t,th1,w1,th2,w2,xB,yB"));
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 11);
    assert_eq!(rows[0][1], std::f64::consts::FRAC_PI_2);
    assert_eq!(rows[0][3], -std::f64::consts::FRAC_PI_2);
    let v = json(&airgem(&[
        "trajectory",
        "--t-end",
        "0.01",
        "--dt",
        "0.001",
        "--format",
        "json",
    ]));
    let th2: Vec<f64> = v["th2"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    for (r, j) in rows.iter().zip(&th2) {
        assert_eq!(r[3], *j);
    }
    // The rotated path passes through the puck at (0, y_p0) at the strike time.
    let shot = json(&airgem(&["shot", "--json"]));
    let ts = shot["strike_time"].as_f64().unwrap();
    let t_end = format!("{ts}");
    let dt = format!("{}", ts / 100.0);
    let rot = json(&airgem(&[
        "trajectory",
        "--rotate",
        "--t-end",
        &t_end,
        "--dt",
        &dt,
        "--format",
        "json",
    ]));
    let xb = rot["xB"]
        .as_array()
        .unwrap()
        .last()
        .unwrap()
        .as_f64()
        .unwrap();
    let yb = rot["yB"]
        .as_array()
        .unwrap()
        .last()
        .unwrap()
        .as_f64()
        .unwrap();
    assert!(
        xb.abs() < 1e-8 && (yb - 0.4466).abs() < 1e-8,
        "({xb}, {yb})"
    );
    assert_one_line_error(&airgem(&["trajectory", "--dt", "0"]), "--dt");
}

fn keyed(v: &Value, names: &[&str]) -> Vec<f64> {
    names
        .iter()
        .map(|n| v[*n].as_f64().unwrap_or_else(|| panic!("no {n} in {v}")))
        .collect()
}

#[test]
fn gem_json_has_the_documented_keys_and_consistent_geometry() {
    let v = json(&airgem(&[
        "gem",
        "--model",
        "thesis",
        "--subset",
        "kO,kA,yP0",
        "--scale",
        "unit",
        "--json",
    ]));
    for key in [
        "q_star",
        "y_final",
        "gradient",
        "scaled_gradient",
        "sensitivity",
        "normal",
        "tangent_basis",
        "hessian",
    ] {
        assert!(v.get(key).is_some(), "missing {key}");
    }
    let all = [
        "kappa_o", "c_o", "kappa_a", "c_a", "theta_o0", "theta_a0", "y_p0",
    ];
    let sub = ["kappa_o", "kappa_a", "y_p0"];
    let g = keyed(&v["gradient"], &all);
    let sg = keyed(&v["scaled_gradient"], &sub);
    // Unit scaling: the scaled gradient is the raw one on the subset.
    assert_eq!(sg, vec![g[0], g[2], g[6]]);
    let n = keyed(&v["normal"], &sub);
    let sens = v["sensitivity"].as_f64().unwrap();
    assert!((sens - sg.iter().map(|x| x * x).sum::<f64>().sqrt()).abs() < 1e-12);
    let basis = v["tangent_basis"].as_array().unwrap();
    assert_eq!(basis.len(), 2);
    for t in basis {
        let t = keyed(t, &sub);
        assert!(t.iter().zip(&n).map(|(a, b)| a * b).sum::<f64>().abs() < 1e-14);
    }
    let h = &v["hessian"];
    for a in all {
        for b in all {
            assert_eq!(h[a][b], h[b][a]);
        }
    }
    assert_one_line_error(&airgem(&["gem", "--scale", "sigma"]), "--sigma");
    assert_one_line_error(&airgem(&["gem", "--subset", "kO,bogus"]), "bogus");
}

#[test]
fn solve_hits_the_target_or_says_why_not() {
    let v = json(&airgem(&["solve", "--vary", "kappa_a", "--json"]));
    assert!((v["y_final"].as_f64().unwrap() - 7.0).abs() < 1e-10);
    assert!((v["q_star"]["kappa_a"].as_f64().unwrap() - 11.367039).abs() < 1e-6);
    assert_eq!(v["q_star"]["y_p0"].as_f64().unwrap(), 0.4466);
    // f(y_p0) peaks at 5.77 m in the lagrange model: no solution.
    assert_one_line_error(&airgem(&["solve", "--vary", "yP0"]), "no y_p0");
    // The thesis model's grid-sampled strike makes f jump across 7 in y_p0.
    assert_one_line_error(
        &airgem(&["solve", "--vary", "yP0", "--model", "thesis"]),
        "jumps",
    );
}

#[test]
fn a_missing_required_argument_is_named_on_the_one_line() {
    // clap lists the missing argument on a line below its sentence.
    assert_one_line_error(&airgem(&["solve"]), "not provided: --vary <VARY>");
}

#[test]
fn numbers_print_with_significant_digits_never_hundreds_of_zeros() {
    let o = airgem(&["shot", "--q", "10,5,10,5,0.7227,-1.4454,1e-300"]);
    assert_one_line_error(&o, "y_p0 = 1e-300");
    assert!(String::from_utf8_lossy(&o.stderr).len() < 200);
    // The text form of an ordinary shot: 12 significant digits.
    let o = airgem(&["shot"]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("y_final      5.64818563737 m"), "{out}");
    assert!(
        out.contains("goal_error   -1.35181436263 m (target 7 m)"),
        "{out}"
    );
}

#[test]
fn rest_angles_beyond_one_turn_are_refused() {
    for q in [
        "10,5,10,5,1e10,-1.4454,0.4466",
        "10,5,10,5,0.7227,-6.3,0.4466",
    ] {
        assert_one_line_error(
            &airgem(&["shot", "--q", q]),
            "rest angle must be within [-2 pi, 2 pi] rad",
        );
    }
}

#[test]
fn a_long_trajectory_streams_within_a_small_address_space() {
    // 5e6 samples are ~680 MB of text; under a 400 MB address-space limit
    // the output must stream (it used to be built in memory first).
    for format in ["csv", "json"] {
        let cmd = format!(
            "ulimit -v 400000; exec {} trajectory --t-end 1000 --dt 2e-4 --format {format}",
            env!("CARGO_BIN_EXE_airgem")
        );
        let mut child = Command::new("sh")
            .args(["-c", &cmd])
            .stdout(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        let mut stdout = child.stdout.take().unwrap();
        let mut buf = vec![0u8; 1 << 20];
        let (mut bytes, mut lines, mut last) = (0usize, 0usize, 0u8);
        loop {
            let n = std::io::Read::read(&mut stdout, &mut buf).unwrap();
            if n == 0 {
                break;
            }
            bytes += n;
            lines += buf[..n].iter().filter(|b| **b == b'\n').count();
            last = buf[n - 1];
        }
        let status = child.wait().unwrap();
        assert!(status.success(), "{format}: {status}");
        assert!(
            bytes > 600_000_000 && last == b'\n',
            "{format}: {bytes} bytes"
        );
        let expect = if format == "csv" { 5_000_002 } else { 1 };
        assert_eq!(lines, expect, "{format}");
    }
}

#[test]
fn a_trajectory_with_invalid_input_writes_nothing_to_stdout() {
    // Checked before the first sample (and a motion that fails later is
    // integrated once without output first).
    let o = airgem(&["trajectory", "--q", "10,5,10,5,0.7227,-1.4454,-1"]);
    assert_one_line_error(&o, "y_p0");
}

#[test]
fn gem_takes_seven_explicit_scales() {
    let ones = json(&airgem(&["gem", "--scale", "1,1,1,1,1,1,1", "--json"]));
    let unit = json(&airgem(&["gem", "--scale", "unit", "--json"]));
    assert_eq!(ones["scales"], unit["scales"]);
    assert_eq!(ones["normal"], unit["normal"]);
    let bad = airgem(&["gem", "--scale", "foo"]);
    assert_one_line_error(
        &bad,
        "expected nominal, nominal_angles_rad, sigma or unit, or 7 comma-separated scales",
    );
}

#[test]
fn from_out_uses_the_runs_operating_point_and_settings() {
    let tmp = tempfile::TempDir::new().unwrap();
    let m = tmp.path().join("m.json");
    std::fs::write(
        &m,
        serde_json::json!({
            "name": "from",
            "q_star": {"kappa_o": 10.0, "c_o": 5.0, "kappa_a": 10.0, "c_a": 5.0,
                       "theta_o0": 0.7227, "theta_a0": -1.4454, "y_p0": 0.4466},
            "solve": {"target": 6.5, "vary": "kappa_a"},
            "target": 6.5,
            "noise": {"sigma": {"kappa_o": 1e-3, "c_a": 1e-3}, "relative": true},
            "levels": [1.0],
            "shots": 20,
            "seed": 2,
            "scale": "sigma",
            "rtol": 1e-11
        })
        .to_string(),
    )
    .unwrap();
    let out = tmp.path().join("out");
    let o = run_no_report(&m, &out, &[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let rec: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("manifest.json")).unwrap()).unwrap();
    let d = &rec["derived"];
    let from = out.to_str().unwrap();
    let shot = json(&airgem(&["shot", "--from", from, "--json"]));
    assert_eq!(shot["q"], d["q_star"]);
    // y* was evaluated with derivatives (dual numbers), the shot without:
    // the same to rounding.
    let y_star = d["y_star"].as_f64().unwrap();
    assert!((shot["y_final"].as_f64().unwrap() - y_star).abs() < 1e-12);
    assert_eq!(shot["target"].as_f64(), Some(6.5));
    assert_eq!(shot["rtol"].as_f64(), Some(1e-11));
    // An option given as well overrides the run's value.
    let six = json(&airgem(&[
        "shot", "--from", from, "--target", "6", "--json",
    ]));
    assert_eq!(six["target"].as_f64(), Some(6.0));
    assert_eq!(six["y_final"], shot["y_final"]);
    // gem: the run's subset and its sigma scales, hence its normal.
    let gem = json(&airgem(&["gem", "--from", from, "--json"]));
    assert_eq!(gem["subset"], d["subset"]);
    assert_eq!(gem["scales"], d["scales"]);
    let (a, b) = (
        gem["normal"].as_object().unwrap(),
        d["normal"].as_array().unwrap(),
    );
    for (i, c) in ["kappa_o", "c_a"].iter().enumerate() {
        let (x, y) = (a[*c].as_f64().unwrap(), b[i].as_f64().unwrap());
        assert!((x - y).abs() < 1e-12, "{c}: {x} vs {y}");
    }
    // solve from the solved q* needs no move; trajectory starts there.
    let s = json(&airgem(&[
        "solve", "--from", from, "--vary", "kappa_a", "--json",
    ]));
    assert_eq!(s["q_star"], d["q_star"]);
    let t = airgem(&["trajectory", "--from", from, "--t-end", "0.01"]);
    assert!(t.status.success());
    // A folder that does not exist: one line, exit 2.
    assert_one_line_error(
        &airgem(&["shot", "--from", "/nonexistent/airgem"]),
        "does not exist",
    );
}

#[test]
fn with_json_output_every_error_is_one_json_object() {
    for args in [
        // Refused by the argument parser.
        &["shot", "--q", "1,2", "--json"][..],
        &["trajectory", "--format", "json", "--dt", "x"],
        &["gem", "--scale", "foo", "--json"],
        // Refused after parsing.
        &["shot", "--q", "10,5,10,5,0.7227,-1.4454,-1", "--json"],
        &["trajectory", "--format=json", "--dt", "-1"],
        &["solve", "--vary", "yP0", "--target", "100", "--json"],
    ] {
        let o = airgem(args);
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        assert!(
            o.stderr.is_empty(),
            "{args:?}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        let v: Value = serde_json::from_slice(&o.stdout)
            .unwrap_or_else(|e| panic!("{args:?}: {e}: {}", String::from_utf8_lossy(&o.stdout)));
        assert_eq!(v["exit_code"], 2, "{args:?}");
        assert!(
            v["error"].as_str().is_some_and(|m| !m.is_empty()),
            "{args:?}"
        );
    }
}
