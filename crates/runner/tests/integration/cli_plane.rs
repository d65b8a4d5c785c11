//! The one-shot commands for the plane task (`--goal plane`): shot, gem,
//! solve and trajectory against the core's own numbers, `--set`, the q
//! that shot prints, and the one-line errors of options that do not fit
//! the task.

use airgem_core::gem::jacobian;
use airgem_core::goal::TaskConfig;
use airgem_core::task::plane::{self, Plane, DEFAULT_Q};
use serde_json::{json, Value};
use std::process::Output;
use tempfile::TempDir;

use crate::common::{
    airgem, assert_ok, assert_one_line_error, json, run_no_report_ok, write_manifest_one_line,
};

/// A command that succeeded: its stdout, which must be UTF-8.
fn ok(out: &Output) -> String {
    assert_ok(out, "airgem");
    String::from_utf8(out.stdout.clone()).expect("utf-8")
}

fn pair(v: &Value) -> [f64; 2] {
    let a = v.as_array().expect("an array");
    assert_eq!(a.len(), 2);
    [a[0].as_f64().unwrap(), a[1].as_f64().unwrap()]
}

#[test]
fn shot_json_has_the_plane_fields_and_the_cores_numbers() {
    let v = json(&airgem(&["shot", "--goal", "plane", "--json"]));
    let core = plane::shoot(&DEFAULT_Q, &TaskConfig::<Plane>::default()).unwrap();
    assert_eq!(v["goal"], "plane");
    assert_eq!(v["x_final"].as_f64(), Some(core.rest[0]));
    assert_eq!(v["y_final"].as_f64(), Some(core.rest[1]));
    assert_eq!(pair(&v["goal_error"]), core.goal_error);
    assert_eq!(pair(&v["contact"]), core.contact);
    assert_eq!(pair(&v["v_puck"]), core.v_puck);
    assert_eq!(v["stick"].as_bool(), Some(core.stick));
    assert_eq!(v["bounces"].as_u64(), Some(0));
    assert_eq!(v["q"]["x_p0"].as_f64(), Some(DEFAULT_Q[6]));
    // The plane's constants as flags reach the shot.
    let mut cfg = TaskConfig::<Plane>::default();
    cfg.problem.task.contact_friction = 0.3;
    cfg.problem.task.puck_radius = 0.04;
    let core = plane::shoot(&DEFAULT_Q, &cfg).unwrap();
    let v = json(&airgem(&[
        "shot",
        "--goal",
        "plane",
        "--contact-friction",
        "0.3",
        "--puck-radius",
        "0.04",
        "--json",
    ]));
    assert_eq!(v["x_final"].as_f64(), Some(core.rest[0]));
    assert_eq!(v["stick"].as_bool(), Some(core.stick));
}

#[test]
fn shot_text_prints_the_q_it_used_and_set_changes_one_component() {
    let text = ok(&airgem(&["shot", "--goal", "plane", "--set", "xP0=0.1"]));
    assert!(
        text.contains(
            "q            10,5,10,5,0.7227,-1.4454,0.1,0.53 (kO,cO,kA,cA,thO0,thA0,xP0,yP0)"
        ),
        "{text}"
    );
    let full = ok(&airgem(&[
        "shot",
        "--goal",
        "plane",
        "--q",
        "10,5,10,5,0.7227,-1.4454,0.1,0.53",
    ]));
    assert_eq!(text, full);
    // The line task: canonical or short names, repeatable.
    let set = ok(&airgem(&[
        "shot",
        "--set",
        "kappa_a=11",
        "--set",
        "yP0=0.45",
    ]));
    let q = ok(&airgem(&["shot", "--q", "10,5,11,5,0.7227,-1.4454,0.45"]));
    assert_eq!(set, q);
    assert!(set.contains("(kO,cO,kA,cA,thO0,thA0,yP0)"), "{set}");
}

#[test]
fn options_that_do_not_fit_the_task_are_one_line_errors() {
    assert_one_line_error(
        &airgem(&["shot", "--goal", "plane", "--set", "foo=1"]),
        "unknown task component 'foo'",
    );
    assert_one_line_error(&airgem(&["shot", "--set", "kA"]), "--set takes NAME=VALUE");
    assert_one_line_error(
        &airgem(&["shot", "--mallet-radius", "0.1"]),
        "--mallet-radius is a constant of the plane task",
    );
    assert_one_line_error(
        &airgem(&[
            "shot",
            "--goal",
            "plane",
            "--q",
            "10,5,10,5,0.7227,-1.4454,0.45",
        ]),
        "--q: expected 8 comma-separated numbers (kO,cO,kA,cA,thO0,thA0,xP0,yP0), got 7",
    );
    assert_one_line_error(
        &airgem(&["shot", "--goal", "plane", "--q", "1,2,3"]),
        "--q: expected 8 comma-separated numbers (kO,cO,kA,cA,thO0,thA0,xP0,yP0), got 3",
    );
    assert_one_line_error(
        &airgem(&["gem", "--goal", "plane", "--scale", "foo"]),
        "or 8 comma-separated scales",
    );
    assert_one_line_error(
        &airgem(&["shot", "--goal", "plane", "--target", "3"]),
        "the plane task's target is X,Y",
    );
}

#[test]
fn gem_json_has_the_jacobian_by_name_and_orthonormal_bases() {
    let v = json(&airgem(&["gem", "--goal", "plane", "--json"]));
    let j = jacobian(&DEFAULT_Q, &TaskConfig::<Plane>::default()).unwrap();
    for (g, goal) in ["x_final", "y_final"].into_iter().enumerate() {
        for (i, c) in [
            "kappa_o", "c_o", "kappa_a", "c_a", "theta_o0", "theta_a0", "x_p0", "y_p0",
        ]
        .into_iter()
        .enumerate()
        {
            assert_eq!(
                v["jacobian"][goal][c].as_f64(),
                Some(j.jacobian[g][i]),
                "{goal}/{c}"
            );
        }
    }
    let s: Vec<f64> = v["sensitivities"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    assert_eq!(s.len(), 2);
    assert!(s[0] >= s[1] && s[1] > 0.0, "{s:?}");
    let rows = |key: &str| -> Vec<Vec<f64>> {
        v[key]
            .as_array()
            .unwrap()
            .iter()
            .map(|r| {
                r.as_object()
                    .unwrap()
                    .values()
                    .map(|x| x.as_f64().unwrap())
                    .collect()
            })
            .collect()
    };
    let (normal, tangent) = (rows("normal_basis"), rows("tangent_basis"));
    assert_eq!((normal.len(), tangent.len()), (2, 6));
    let all: Vec<Vec<f64>> = normal.into_iter().chain(tangent).collect();
    for (a, u) in all.iter().enumerate() {
        for (b, w) in all.iter().enumerate() {
            let d: f64 = u.iter().zip(w).map(|(x, y)| x * y).sum();
            let want = if a == b { 1.0 } else { 0.0 };
            assert!((d - want).abs() < 1e-12, "basis {a}.{b} = {d}");
        }
    }
}

#[test]
fn solve_reaches_an_off_axis_target_and_an_unreachable_one_names_the_closest() {
    let v = json(&airgem(&[
        "solve",
        "--goal",
        "plane",
        "--vary",
        "kappa_a,theta_o0",
        "--target",
        "1.5,5",
        "--json",
    ]));
    let names = [
        "kappa_o", "c_o", "kappa_a", "c_a", "theta_o0", "theta_a0", "x_p0", "y_p0",
    ];
    let q: [f64; 8] = std::array::from_fn(|i| v["q_star"][names[i]].as_f64().unwrap());
    let mut cfg = TaskConfig::<Plane>::default();
    cfg.problem.target = [1.5, 5.0];
    let shot = plane::shoot(&q, &cfg).unwrap();
    let err = shot.goal_error[0].hypot(shot.goal_error[1]);
    assert!(err <= v["tolerance"].as_f64().unwrap(), "|error| {err}");
    // The varied components moved, the others did not.
    for i in [0, 1, 3, 5, 6, 7] {
        assert_eq!(q[i], DEFAULT_Q[i]);
    }
    assert_one_line_error(
        &airgem(&[
            "solve", "--goal", "plane", "--vary", "kA,thO0", "--target", "50,5",
        ]),
        "the closest point found is",
    );
    assert_one_line_error(
        &airgem(&[
            "solve", "--goal", "plane", "--vary", "kA", "--target", "1.5,5",
        ]),
        "--vary",
    );
}

#[test]
fn the_trajectory_carries_the_puck_from_p0_to_its_rest_point() {
    let csv = ok(&airgem(&["trajectory", "--goal", "plane"]));
    let mut lines = csv.lines();
    assert_eq!(lines.next(), Some("t,th1,w1,th2,w2,xB,yB,xP,yP"));
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    let shot = plane::shoot(&DEFAULT_Q, &TaskConfig::<Plane>::default()).unwrap();
    for r in &rows {
        if r[0] < shot.contact_time {
            assert_eq!((r[7], r[8]), (DEFAULT_Q[6], DEFAULT_Q[7]), "t = {}", r[0]);
        }
    }
    let last = rows.last().unwrap();
    assert!(last[0] <= shot.contact_time + shot.slide_time + 1e-3);
    let d = (last[7] - shot.rest[0]).hypot(last[8] - shot.rest[1]);
    assert!(d < 1e-5, "the last row is {d} m from the rest point");
}

/// Values the line task refuses only once it knows the task (eight
/// numbers, two components, X,Y) are refused with the previous release's
/// messages, word for word (they were clap's then).
#[test]
fn the_line_tasks_messages_are_the_previous_releases() {
    let eight = "10,5,10,5,0.7227,-1.4454,0.4466,1";
    let seven = "(kO,cO,kA,cA,thO0,thA0,yP0), got 8 (see `airgem --help`)";
    for (args, message) in [
        (
            vec!["shot", "--q", eight],
            format!("invalid value '{eight}' for '--q <Q>': expected 7 comma-separated numbers {seven}"),
        ),
        (
            vec!["gem", "--sigma", eight],
            format!("invalid value '{eight}' for '--sigma <SIGMA>': expected 7 comma-separated numbers {seven}"),
        ),
        (
            vec!["gem", "--scale", eight],
            format!("invalid value '{eight}' for '--scale <SCALE>': expected 7 comma-separated numbers {seven}"),
        ),
        (
            vec!["solve", "--vary", "kA,kO"],
            "invalid value 'kA,kO' for '--vary <VARY>': unknown task component 'kA,kO' (expected one of kappa_o, c_o, kappa_a, c_a, theta_o0, theta_a0, y_p0 or kO, cO, kA, cA, thO0, thA0, yP0) (see `airgem --help`)".to_string(),
        ),
        (
            vec!["shot", "--target", "1,2"],
            "invalid value '1,2' for '--target <TARGET>': invalid float literal (see `airgem --help`)".to_string(),
        ),
    ] {
        let out = airgem(&args);
        assert_one_line_error(&out, &message);
        assert_eq!(String::from_utf8_lossy(&out.stderr), format!("error: {message}\n"));
    }
}

/// `--set` changes one component of a results folder's q* and keeps its
/// other settings (line task).
#[test]
fn set_changes_one_component_of_the_from_folders_q_star() {
    let tmp = TempDir::new().unwrap();
    let m = write_manifest_one_line(
        tmp.path(),
        "m.json",
        &json!({
            "name": "set",
            "q_star": {"kappa_o": 10.0, "c_o": 5.0, "kappa_a": 10.0, "c_a": 5.0,
                       "theta_o0": 0.7227, "theta_a0": -1.4454, "y_p0": 0.4466},
            "solve": {"target": 6.5, "vary": "kappa_a"},
            "target": 6.5,
            "noise": {"sigma": {"kappa_o": 1e-3}, "relative": true},
            "levels": [1.0],
            "shots": 20,
            "seed": 2
        }),
    );
    let out = tmp.path().join("out");
    run_no_report_ok(&m, &out, &[]);
    let from = out.to_str().unwrap();
    let base = json(&airgem(&["shot", "--from", from, "--json"]));
    let set = json(&airgem(&[
        "shot", "--from", from, "--set", "yP0=0.45", "--json",
    ]));
    let names = ["kappa_o", "c_o", "kappa_a", "c_a", "theta_o0", "theta_a0"];
    for n in names {
        assert_eq!(set["q"][n], base["q"][n], "{n}");
    }
    assert_eq!(set["q"]["y_p0"].as_f64(), Some(0.45));
    assert_eq!(set["target"], base["target"]);
    let q: Vec<String> = names
        .iter()
        .map(|n| base["q"][n].as_f64().unwrap().to_string())
        .chain(["0.45".to_string()])
        .collect();
    let given = json(&airgem(&[
        "shot",
        "--from",
        from,
        "--q",
        &q.join(","),
        "--json",
    ]));
    assert_eq!(set, given);
}

/// `--goal plane --from OUT` reads a plane folder: its solved q*, target,
/// tolerances and constants; the shot there hits the folder's target, and
/// options on top override. A line folder with `--goal plane`, or a plane
/// folder without it, is a one-line error naming the folder's task.
#[test]
fn from_reads_a_plane_folders_q_star_target_and_constants() {
    let tmp = TempDir::new().unwrap();
    let m = write_manifest_one_line(
        tmp.path(),
        "m.json",
        &json!({
            "name": "from-plane",
            "goal": "plane",
            "plane": {"contact_friction": 0.1},
            "target": [1.2, 4.5],
            "solve": {"vary": ["kappa_a", "theta_o0"]},
            "noise": {"sigma": {"kappa_o": 1e-3, "x_p0": 1e-3}, "relative": true},
            "levels": [1.0],
            "shots": 20,
            "seed": 2
        }),
    );
    let out = tmp.path().join("out");
    run_no_report_ok(&m, &out, &[]);
    let from = out.to_str().unwrap();
    let v = json(&airgem(&[
        "shot", "--goal", "plane", "--from", from, "--json",
    ]));
    let rec = airgem_runner::store::Dataset::open(&out)
        .unwrap()
        .record()
        .clone();
    let names = [
        "kappa_o", "c_o", "kappa_a", "c_a", "theta_o0", "theta_a0", "x_p0", "y_p0",
    ];
    for (i, n) in names.iter().enumerate() {
        assert_eq!(
            v["q"][n].as_f64().unwrap().to_bits(),
            rec.gem.q_star[i].to_bits(),
            "{n}"
        );
    }
    assert_eq!(v["contact_friction"], 0.1);
    assert_eq!(v["target"], json!([1.2, 4.5]));
    let e = v["goal_error"].as_array().unwrap();
    let d = e[0].as_f64().unwrap().hypot(e[1].as_f64().unwrap());
    assert!(d < 1e-8, "the folder's q* hits its target: {d} m off");
    // Options on top of the folder's settings.
    let moved = json(&airgem(&[
        "shot",
        "--goal",
        "plane",
        "--from",
        from,
        "--contact-friction",
        "0",
        "--set",
        "xP0=0.09",
        "--json",
    ]));
    assert_eq!(moved["contact_friction"], 0.0);
    assert_eq!(moved["q"]["x_p0"], 0.09);
    assert_eq!(moved["q"]["kappa_a"], v["q"]["kappa_a"]);
    // The wrong task either way, named.
    let o = airgem(&["shot", "--from", from]);
    assert_one_line_error(
        &o,
        "holds a plane task experiment, not one of the line task (add --goal plane)",
    );
    let line = tmp.path().join("line");
    let lm = write_manifest_one_line(
        tmp.path(),
        "l.json",
        &crate::common::sixteen_parts("from-line", 3),
    );
    run_no_report_ok(&lm, &line, &[]);
    let o = airgem(&["shot", "--goal", "plane", "--from", line.to_str().unwrap()]);
    assert_one_line_error(
        &o,
        "holds a line task experiment, not one of the plane task",
    );
}
