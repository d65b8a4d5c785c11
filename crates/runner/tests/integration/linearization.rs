//! `"linearization": "sample_mean"`: the UCM split's normal is taken at each
//! level's sample mean of q. With biased noise (uniform01, mean σ/2) the
//! normal tilts away from the q* normal, and the tilt matches one computed
//! here from the rows on disk; with unbiased noise at small σ it does not.

use airgem_core::gem::gradient;
use airgem_core::task::{TaskVector, N_TASK};
use airgem_runner::analysis::summarize;
use airgem_runner::exec::{execute, RunOptions};
use airgem_runner::store::Dataset;
use tempfile::TempDir;

use crate::common::*;

/// Run the manifest `text` into `dir` through the library; the dataset.
fn execute_text(text: &str, dir: &std::path::Path) -> Dataset {
    let exp = prepare_text(text);
    execute(&exp, dir, RunOptions::default(), &|_| {}).unwrap();
    Dataset::open(dir).unwrap()
}

fn tilt_from_rows(ds: &Dataset, level: usize) -> f64 {
    let rec = ds.record();
    let mut sums = [0.0; N_TASK];
    let mut n = 0.0;
    for c in ds.plan().level_chunks(level) {
        let rows = ds.read_part(&c).unwrap();
        for (s, col) in sums.iter_mut().zip(&rows.q) {
            *s += col.iter().sum::<f64>();
        }
        n += rows.len() as f64;
    }
    let mean = TaskVector(sums.map(|s| s / n));
    let g = gradient(&mean, &rec.manifest.shot_config()).unwrap().grad;
    let geo = rec.line();
    let gs: Vec<f64> = geo
        .subset
        .iter()
        .map(|c| geo.scales[c.index()] * g[c.index()])
        .collect();
    let norm = gs.iter().map(|x| x * x).sum::<f64>().sqrt();
    let cos: f64 = gs.iter().zip(&geo.normal).map(|(a, b)| a / norm * b).sum();
    cos.clamp(-1.0, 1.0).acos().to_degrees()
}

#[test]
fn biased_noise_tilts_the_sample_mean_normal_and_q_star_linearization_reports_none() {
    let tmp = TempDir::new().unwrap();
    let m = |lin: &str, dist: &str, sigma: f64| {
        format!(
            r#"{{"name": "lin", "noise": {{"distribution": "{dist}", "relative": true,
               "sigma": {{"kappa_o": {sigma}, "kappa_a": {sigma}, "y_p0": {sigma}}}}},
               "levels": [1, 3], "shots": 400, "chunk": 100, "seed": 9, "linearization": "{lin}"}}"#
        )
    };
    let ds = execute_text(&m("sample_mean", "uniform01", 0.1), &tmp.path().join("u"));
    let s = summarize(&ds).unwrap();
    for (level, sl) in s.iter().enumerate() {
        let tilt = sl.normal_tilt_deg.unwrap();
        let want = tilt_from_rows(&ds, level);
        assert!(
            (tilt - want).abs() < 1e-9,
            "level {level}: {tilt} vs {want}"
        );
        assert!(tilt > 0.05, "biased noise tilts the normal: {tilt}°");
    }
    assert!(
        s[1].normal_tilt_deg.unwrap() > s[0].normal_tilt_deg.unwrap(),
        "a larger bias tilts more"
    );
    // The same rows with the q* normal give other UCM numbers, and no tilt.
    let q = execute_text(&m("q_star", "uniform01", 0.1), &tmp.path().join("q"));
    let sq = summarize(&q).unwrap();
    assert_eq!(sq[1].normal_tilt_deg, None);
    assert_ne!(sq[1].v_ort, s[1].v_ort);
    assert_eq!(
        sq[1].std_normal, s[1].std_normal,
        "per-shot columns use q* either way"
    );
    // Unbiased small noise: the sample mean is q* to within its sampling error.
    let g = execute_text(&m("sample_mean", "gaussian", 1e-4), &tmp.path().join("g"));
    let sg = summarize(&g).unwrap();
    assert!(
        sg[0].normal_tilt_deg.unwrap() < 0.01,
        "{:?}",
        sg[0].normal_tilt_deg
    );
}
