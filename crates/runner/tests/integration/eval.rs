//! `airgem eval`: every row's goal against `airgem shot --json` at that q,
//! the Jacobian against `airgem gem --json`, q* and `--set` for missing
//! components, `--keep`, bad cells, threads and splits, `-` for standard
//! input and output, and the structural errors.

use std::collections::HashMap;
use std::io::Write;
use std::path::Path;
use std::process::{Command, Output, Stdio};
use tempfile::TempDir;

use crate::common::{airgem, assert_ok, assert_one_line_error, bin, json, s};

/// The output of `airgem eval` as its header and its rows, each a map
/// from column name to cell.
fn table(out: &str) -> (Vec<String>, Vec<HashMap<String, String>>) {
    let mut lines = out.lines();
    let header: Vec<String> = lines
        .next()
        .expect("a header")
        .split(',')
        .map(String::from)
        .collect();
    let rows = lines
        .map(|l| {
            let cells: Vec<&str> = l.split(',').collect();
            assert_eq!(cells.len(), header.len(), "{l}");
            header
                .iter()
                .cloned()
                .zip(cells.iter().map(|c| c.to_string()))
                .collect()
        })
        .collect();
    (header, rows)
}

fn write(dir: &Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    s(&p).to_string()
}

fn eval(args: &[&str]) -> String {
    assert_ok(&airgem(&[&["eval"], args].concat()), "airgem eval")
}

/// A printed number's bits.
fn bits(cell: &str) -> u64 {
    cell.parse::<f64>()
        .unwrap_or_else(|_| panic!("{cell:?} is no number"))
        .to_bits()
}

/// A JSON number's bits.
fn jbits(v: &serde_json::Value) -> u64 {
    v.as_f64().expect("a number").to_bits()
}

const LINE: [&str; 7] = [
    "kappa_o", "c_o", "kappa_a", "c_a", "theta_o0", "theta_a0", "y_p0",
];
const PLANE: [&str; 8] = [
    "kappa_o", "c_o", "kappa_a", "c_a", "theta_o0", "theta_a0", "x_p0", "y_p0",
];

/// The row's task vector as `--q` takes it.
fn q_of(row: &HashMap<String, String>, names: &[&str]) -> String {
    names
        .iter()
        .map(|n| row[*n].clone())
        .collect::<Vec<_>>()
        .join(",")
}

#[test]
fn every_rows_goal_is_shots_for_the_line_task() {
    let d = TempDir::new().unwrap();
    let input = write(
        d.path(),
        "q.csv",
        "kO,kappa_a,yP0,c_a\n10,10,0.4466,5\n11.5,9.25,0.45,5.1\n9,10.5,0.43,4.75\n10.25,10,0.47,5\n",
    );
    let (header, rows) = table(&eval(&["--in", &input]));
    let want: Vec<String> = LINE
        .iter()
        .chain(&["y_final", "goal_error", "status"])
        .map(|s| s.to_string())
        .collect();
    assert_eq!(header, want);
    assert_eq!(rows.len(), 4);
    assert_eq!(rows[1]["kappa_o"], "11.5");
    assert_eq!(rows[1]["c_o"], "5", "a missing component is q*'s");
    for row in &rows {
        assert_eq!(row["status"], "ok");
        let v = json(&airgem(&["shot", "--json", "--q", &q_of(row, &LINE)]));
        assert_eq!(bits(&row["y_final"]), jbits(&v["y_final"]));
        assert_eq!(bits(&row["goal_error"]), jbits(&v["goal_error"]));
    }
}

#[test]
fn every_rows_goal_is_shots_for_the_plane_task() {
    let d = TempDir::new().unwrap();
    let input = write(
        d.path(),
        "q.csv",
        "xP0,y_p0,kO\n0.08,0.53,10\n0.1,0.5,10.5\n-0.05,0.55,9.5\n0.06,0.54,9.5\n",
    );
    let out = eval(&["--in", &input, "--goal", "plane", "--target", "1,4"]);
    let (header, rows) = table(&out);
    let want: Vec<String> = PLANE
        .iter()
        .chain(&[
            "x_final",
            "y_final",
            "goal_error_x",
            "goal_error_y",
            "goal_error",
            "status",
        ])
        .map(|s| s.to_string())
        .collect();
    assert_eq!(header, want);
    assert_eq!(rows.len(), 4);
    for row in &rows {
        let args = [
            "shot",
            "--goal",
            "plane",
            "--target",
            "1,4",
            "--json",
            "--q",
            &q_of(row, &PLANE),
        ];
        if row["x_p0"] == "-0.05" {
            // The mallet misses this puck: shot's failure, the row's status.
            assert_eq!(row["status"], "no_strike");
            assert_eq!(row["x_final"], "");
            let out = airgem(&args);
            assert_eq!(out.status.code(), Some(2));
            assert!(String::from_utf8_lossy(&out.stdout).contains("(no_strike)"));
            continue;
        }
        assert_eq!(row["status"], "ok");
        let v = json(&airgem(&args));
        assert_eq!(bits(&row["x_final"]), jbits(&v["x_final"]));
        assert_eq!(bits(&row["y_final"]), jbits(&v["y_final"]));
        let e = &v["goal_error"];
        assert_eq!(bits(&row["goal_error_x"]), jbits(&e[0]));
        assert_eq!(bits(&row["goal_error_y"]), jbits(&e[1]));
        let (ex, ey) = (e[0].as_f64().unwrap(), e[1].as_f64().unwrap());
        assert_eq!(bits(&row["goal_error"]), ex.hypot(ey).to_bits());
    }
}

#[test]
fn the_jacobian_columns_are_gems() {
    let d = TempDir::new().unwrap();
    let input = write(d.path(), "q.csv", "kO,yP0\n10,0.4466\n11,0.45\n");
    let (header, rows) = table(&eval(&["--in", &input, "--jacobian"]));
    assert_eq!(header.last().unwrap(), "d_y_final__d_y_p0");
    for row in &rows {
        let v = json(&airgem(&["gem", "--json", "--q", &q_of(row, &LINE)]));
        for c in LINE {
            let cell = &row[&format!("d_y_final__d_{c}")];
            assert_eq!(bits(cell), jbits(&v["gradient"][c]), "{c}");
        }
    }
    let input = write(d.path(), "p.csv", "xP0,kA\n0.08,10\n0.12,10.5\n");
    let out = eval(&["--in", &input, "--goal", "plane", "--jacobian"]);
    let (header, rows) = table(&out);
    assert_eq!(header.len(), 8 + 6 + 16);
    for row in &rows {
        let v = json(&airgem(&[
            "gem",
            "--goal",
            "plane",
            "--json",
            "--q",
            &q_of(row, &PLANE),
        ]));
        for g in ["x_final", "y_final"] {
            for c in PLANE {
                let cell = &row[&format!("d_{g}__d_{c}")];
                assert_eq!(bits(cell), jbits(&v["jacobian"][g][c]), "{g} {c}");
            }
        }
    }
}

#[test]
fn missing_components_take_q_star_and_set() {
    let d = TempDir::new().unwrap();
    let input = write(d.path(), "q.csv", "kappa_o\n10.5\n");
    let q = "10,5,10,5,0.7,-1.4,0.44";
    let out = eval(&["--in", &input, "--q", q, "--set", "cA=5.5"]);
    let (_, rows) = table(&out);
    assert_eq!(q_of(&rows[0], &LINE), "10.5,5,10,5.5,0.7,-1.4,0.44");
    let v = json(&airgem(&[
        "shot",
        "--json",
        "--q",
        "10.5,5,10,5.5,0.7,-1.4,0.44",
    ]));
    assert_eq!(bits(&rows[0]["y_final"]), jbits(&v["y_final"]));
    // A column wins over --set for its component.
    let out = eval(&["--in", &input, "--set", "kO=12", "--set", "yP0=0.45"]);
    let (_, rows) = table(&out);
    assert_eq!(rows[0]["kappa_o"], "10.5");
    assert_eq!(rows[0]["y_p0"], "0.45");
    // The plane task's default q*.
    let out = eval(&["--in", &input, "--goal", "plane"]);
    let (_, rows) = table(&out);
    assert_eq!(
        q_of(&rows[0], &PLANE),
        "10.5,5,10,5,0.7227,-1.4454,0.08,0.53"
    );
}

#[test]
fn keep_passes_a_column_through_and_an_unknown_column_is_an_error() {
    let d = TempDir::new().unwrap();
    let input = write(
        d.path(),
        "q.csv",
        "trial,kO,note\n7,10,\"a, b\"\nx1,11,plain\n",
    );
    let out = airgem(&["eval", "--in", &input]);
    assert_one_line_error(&out, "unknown column 'trial'");
    assert!(String::from_utf8_lossy(&out.stderr).contains("kappa_o"));
    let out = eval(&["--in", &input, "--keep"]);
    let lines: Vec<&str> = out.lines().collect();
    assert!(lines[0].starts_with("trial,note,kappa_o,"), "{}", lines[0]);
    assert!(lines[1].starts_with("7,\"a, b\",10,"), "{}", lines[1]);
    assert!(lines[2].starts_with("x1,plain,11,"), "{}", lines[2]);
    // Two columns of one component.
    let input = write(d.path(), "dup.csv", "kO,kappa_o\n10,10\n");
    assert_one_line_error(&airgem(&["eval", "--in", &input]), "both the component");
}

#[test]
fn bad_cells_are_invalid_input_and_the_other_rows_unaffected() {
    let d = TempDir::new().unwrap();
    let good = "kO,yP0\n10,0.4466\n11,0.45\n";
    let bad = "kO,yP0\n10,0.4466\nNaN,0.45\n11,0.45\nabc,0.45\n10,5\n10,\n10,inf\n";
    let (_, g) = table(&eval(&["--in", &write(d.path(), "g.csv", good)]));
    let (_, b) = table(&eval(&[
        "--in",
        &write(d.path(), "b.csv", bad),
        "--jacobian",
    ]));
    assert_eq!(b.len(), 7);
    let status: Vec<&str> = b.iter().map(|r| r["status"].as_str()).collect();
    assert_eq!(
        status,
        [
            "ok",
            "invalid_input",
            "ok",
            "invalid_input",
            "invalid_input",
            "invalid_input",
            "invalid_input"
        ]
    );
    assert_eq!(b[0]["y_final"], g[0]["y_final"]);
    assert_eq!(b[2]["y_final"], g[1]["y_final"]);
    for r in [&b[1], &b[3], &b[4], &b[5], &b[6]] {
        assert_eq!(r["y_final"], "", "a failed row's outcome is empty");
        assert_eq!(r["goal_error"], "");
        assert_eq!(r["d_y_final__d_kappa_o"], "");
    }
    assert_eq!(b[3]["kappa_o"], "", "an unparsable cell is printed empty");
    assert_eq!(b[1]["kappa_o"], "NaN");
    // The tolerances are checked per row, as shot checks them.
    let (_, t) = table(&eval(&[
        "--in",
        &write(d.path(), "g.csv", good),
        "--rtol",
        "-1",
    ]));
    assert!(t.iter().all(|r| r["status"] == "invalid_input"));
    let shot = airgem(&["shot", "--rtol", "-1"]);
    assert!(String::from_utf8_lossy(&shot.stderr).contains("(invalid_input)"));
}

/// `n` task vectors around q*, deterministic, some of them missing the puck.
fn many_rows(n: usize) -> Vec<String> {
    let mut x: u64 = 0x9e37_79b9_7f4a_7c15;
    let mut u = || {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        (x >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    (0..n)
        .map(|_| {
            format!(
                "{},{},{},{}",
                10.0 + 4.0 * u(),
                10.0 + 4.0 * u(),
                0.7227 + 0.2 * u(),
                0.4466 + 0.3 * u()
            )
        })
        .collect()
}

#[test]
fn threads_and_splits_give_identical_output() {
    let d = TempDir::new().unwrap();
    let rows = many_rows(150);
    let head = "kO,kA,thO0,yP0\n";
    let all = write(d.path(), "all.csv", &(head.to_string() + &rows.join("\n")));
    let one = eval(&["--in", &all, "--threads", "1", "--jacobian"]);
    let two = eval(&["--in", &all, "--threads", "2", "--jacobian"]);
    assert_eq!(one, two);
    let (_, t) = table(&one);
    assert_eq!(t.len(), 150);
    assert!(t.iter().any(|r| r["status"] == "ok"));
    let a = write(
        d.path(),
        "a.csv",
        &(head.to_string() + &rows[..37].join("\n")),
    );
    let b = write(
        d.path(),
        "b.csv",
        &(head.to_string() + &rows[37..].join("\n")),
    );
    let a = eval(&["--in", &a, "--jacobian"]);
    let b = eval(&["--in", &b, "--jacobian", "--threads", "1"]);
    let b_rows: String = b.lines().skip(1).map(|l| format!("{l}\n")).collect();
    assert_eq!(a + &b_rows, one);
    // Many blocks of parsed lines (256 KiB, about 3,700 of these lines) and
    // two windows of output rows (32,768 rows, chunks of 512).
    let rows = many_rows(40_000);
    let all = write(d.path(), "big.csv", &(head.to_string() + &rows.join("\n")));
    let one = eval(&["--in", &all, "--threads", "1"]);
    assert_eq!(one, eval(&["--in", &all, "--threads", "2"]));
    let a = write(
        d.path(),
        "a.csv",
        &(head.to_string() + &rows[..19_999].join("\n")),
    );
    let b = write(
        d.path(),
        "b.csv",
        &(head.to_string() + &rows[19_999..].join("\n")),
    );
    let b = eval(&["--in", &b]);
    let b_rows: String = b.lines().skip(1).map(|l| format!("{l}\n")).collect();
    assert_eq!(eval(&["--in", &a]) + &b_rows, one);
    // A structural error past the first block names its own line.
    let mut bad = rows[..5_000].to_vec();
    bad[4_498] = "1,2".into();
    let bad = write(d.path(), "bad.csv", &(head.to_string() + &bad.join("\n")));
    assert_one_line_error(&airgem(&["eval", "--in", &bad]), "line 4500: 2 fields");
}

#[test]
fn dash_is_standard_input_and_output_and_a_file_is_written_whole() {
    let d = TempDir::new().unwrap();
    let csv = "kO,yP0\r\n10,0.4466\r\n11,0.45\r\n";
    let file = eval(&["--in", &write(d.path(), "q.csv", csv)]);
    let mut child = Command::new(bin())
        .args(["eval", "--in", "-", "--out", "-"])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    child
        .stdin
        .take()
        .unwrap()
        .write_all(csv.as_bytes())
        .unwrap();
    let out: Output = child.wait_with_output().unwrap();
    assert_eq!(assert_ok(&out, "eval from stdin"), file);
    let target = d.path().join("f.csv");
    let said = eval(&["--in", &write(d.path(), "q.csv", csv), "--out", s(&target)]);
    assert!(said.contains("2 rows"), "{said}");
    assert_eq!(std::fs::read_to_string(&target).unwrap(), file);
    let names: Vec<String> = std::fs::read_dir(d.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert!(!names.iter().any(|n| n.ends_with(".tmp")), "{names:?}");
}

#[test]
fn structural_errors_name_the_line_and_leave_no_file() {
    let d = TempDir::new().unwrap();
    let target = d.path().join("f.csv");
    let input = write(d.path(), "q.csv", "kO,yP0\n10,0.4466\n11\n");
    let out = airgem(&["eval", "--in", &input, "--out", s(&target)]);
    assert_one_line_error(&out, "line 3: 1 fields, the header has 2");
    assert!(!target.exists());
    let input = write(d.path(), "e.csv", "");
    assert_one_line_error(&airgem(&["eval", "--in", &input]), "no header line");
    let input = write(d.path(), "u.csv", "kO\n\"10\n");
    assert_one_line_error(&airgem(&["eval", "--in", &input]), "line 2");
    // An output that cannot be put in place: no file, no temporary left.
    let good = write(d.path(), "g.csv", "kO\n10\n");
    std::fs::create_dir(d.path().join("sub")).unwrap();
    let out = airgem(&["eval", "--in", &good, "--out", s(&d.path().join("sub"))]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("is a folder"));
    let left: Vec<String> = std::fs::read_dir(d.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".tmp"))
        .collect();
    assert!(left.is_empty(), "{left:?}");
    let missing = d.path().join("none.csv");
    assert_one_line_error(&airgem(&["eval", "--in", s(&missing)]), "cannot read");
}
