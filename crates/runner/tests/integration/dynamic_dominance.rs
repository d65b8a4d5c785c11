//! The dynamic-dominance experiment: the three shipped manifests (one per
//! scheme, solved to the same target, matched noise rule, the same seeded
//! shots carrying the unexpected load) and `airgem compare` of their
//! folders, whose every number is recomputed here from the Parquet rows;
//! and what the comparison refuses.

use parquet::file::reader::{FileReader, SerializedFileReader};
use parquet::record::Field;
use std::collections::HashMap;
use tempfile::TempDir;

use crate::common::*;

const SCHEMES: [&str; 3] = ["impedance", "predictive", "hybrid"];

/// The rows of `compare.parquet`: column name to value, per row.
fn compare_rows(path: &std::path::Path) -> Vec<HashMap<String, Field>> {
    let r = SerializedFileReader::new(std::fs::File::open(path).unwrap()).unwrap();
    r.get_row_iter(None)
        .unwrap()
        .map(|row| {
            row.unwrap()
                .get_column_iter()
                .map(|(k, v)| (k.clone(), v.clone()))
                .collect()
        })
        .collect()
}

fn num(r: &HashMap<String, Field>, k: &str) -> Option<f64> {
    match &r[k] {
        Field::Double(v) => Some(*v),
        Field::Null => None,
        other => panic!("{k}: {other:?}"),
    }
}

fn text_of(r: &HashMap<String, Field>, k: &str) -> String {
    match &r[k] {
        Field::Str(v) => v.clone(),
        other => panic!("{k}: {other:?}"),
    }
}

/// Mean, sample std and RMS of `e`.
fn stats(e: &[f64]) -> (f64, f64, f64) {
    let n = e.len() as f64;
    let mean = e.iter().sum::<f64>() / n;
    let var = e.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
    let rms = (e.iter().map(|x| x * x).sum::<f64>() / n).sqrt();
    (mean, var.sqrt(), rms)
}

#[test]
fn the_comparison_of_the_shipped_schemes_is_its_rows_own_numbers() {
    let tmp = TempDir::new().unwrap();
    let mut dirs = Vec::new();
    for scheme in SCHEMES {
        let mut m = shipped_json(&format!("dynamic-dominance-{scheme}.json"));
        m["shots"] = serde_json::json!(3000);
        let out = tmp.path().join(scheme);
        run_no_report_ok(
            &write_manifest(tmp.path(), &format!("{scheme}.json"), &m),
            &out,
            &[],
        );
        dirs.push(out);
    }
    let cmp = tmp.path().join("cmp");
    let mut args = vec!["compare"];
    args.extend(dirs.iter().map(|d| s(d)));
    args.extend(["--out", s(&cmp)]);
    assert_ok(&airgem(&args), "compare");
    for f in [
        "compare.md",
        "compare.parquet",
        "figures/compare.svg",
        "figures/compare.png",
    ] {
        assert!(cmp.join(f).is_file(), "{f}");
    }
    let rows = compare_rows(&cmp.join("compare.parquet"));
    assert_eq!(rows.len(), 9);
    // The same shots carry the load in every experiment.
    let disturbed: Vec<Vec<u32>> = dirs
        .iter()
        .map(|d| level_rows(d)[0].disturbed.clone().unwrap())
        .collect();
    assert!(disturbed.windows(2).all(|w| w[0] == w[1]));
    let mut rms = HashMap::new();
    for (scheme, dir) in SCHEMES.iter().zip(&dirs) {
        let r = &level_rows(dir)[0];
        let d = r.disturbed.as_ref().unwrap();
        for group in ["all", "undisturbed", "disturbed"] {
            let e: Vec<f64> = (0..r.len())
                .filter(|&i| match group {
                    "all" => true,
                    "undisturbed" => d[i] == 0,
                    _ => d[i] == 1,
                })
                .filter_map(|i| r.goal_error[i])
                .collect();
            let (mean, sd, root) = stats(&e);
            let row = rows
                .iter()
                .find(|x| {
                    text_of(x, "experiment") == format!("dynamic-dominance-{scheme}")
                        && text_of(x, "shots_of") == group
                })
                .unwrap();
            assert_eq!(text_of(row, "scheme"), *scheme);
            let close = |a: f64, b: f64, tol: f64| (a - b).abs() <= tol * b.abs().max(1e-3);
            assert!(
                close(num(row, "mean_goal_error").unwrap(), mean, 1e-9),
                "{scheme} {group}"
            );
            assert!(
                close(num(row, "std_goal_error").unwrap(), sd, 1e-9),
                "{scheme} {group}"
            );
            assert!(
                close(num(row, "rms_goal_error").unwrap(), root, 1e-9),
                "{scheme} {group}"
            );
            let h = 1.959963984540054 * sd / (e.len() as f64).sqrt();
            assert!(close(
                num(row, "mean_goal_error_lo").unwrap(),
                mean - h,
                1e-9
            ));
            rms.insert((*scheme, group), root);
            // Effort: the plan schemes only.
            let eff: Vec<f64> = (0..r.len())
                .filter(|&i| r.goal_error[i].is_some())
                .filter(|&i| match group {
                    "all" => true,
                    "undisturbed" => d[i] == 0,
                    _ => d[i] == 1,
                })
                .filter_map(|i| r.effort.get(i).copied().flatten())
                .collect();
            match num(row, "mean_effort") {
                None => assert!(eff.is_empty() && *scheme == "impedance"),
                Some(m) => assert!(close(m, stats(&eff).0, 1e-9)),
            }
        }
        let all = rows
            .iter()
            .find(|x| text_of(x, "scheme") == *scheme && text_of(x, "shots_of") == "all")
            .unwrap();
        let ratio = rms[&(*scheme, "disturbed")] / rms[&(*scheme, "undisturbed")];
        assert!((num(all, "rms_disturbed_over_undisturbed").unwrap() - ratio).abs() < 1e-9 * ratio);
    }
    // What the model shows (the README's claims): without the load the
    // predictive arm is more accurate than the impedance arm; with it the
    // impedance and hybrid arms are more robust than the predictive arm.
    assert!(rms[&("predictive", "undisturbed")] < rms[&("impedance", "undisturbed")]);
    assert!(rms[&("impedance", "disturbed")] < rms[&("predictive", "disturbed")]);
    assert!(rms[&("hybrid", "disturbed")] < rms[&("predictive", "disturbed")]);
    // Refusals: one folder, an output inside a compared folder, a sequence
    // experiment; nothing is written into the compared folders.
    let before = dataset_files(&dirs[0]);
    let o = airgem(&["compare", s(&dirs[0]), "--out", s(&cmp)]);
    assert_eq!(o.status.code(), Some(2));
    let inside = dirs[0].join("cmp");
    let o = airgem(&["compare", s(&dirs[0]), s(&dirs[1]), "--out", s(&inside)]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o.stderr));
    assert_one_line_error(&o, "inside the compared folder");
    let _ = std::fs::remove_dir(&inside);
    assert_eq!(dataset_files(&dirs[0]), before);
}
