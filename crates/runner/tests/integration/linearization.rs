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

/// The plane task's `sample_mean` linearization, recomputed from the rows
/// on disk: the Jacobian at the level's mean of q, the normal space there,
/// its largest principal angle from q*'s (here from the eigenvalues of the
/// projection onto q*'s normal space, not from B*ᵀB's singular values), and
/// V_ORT over that normal space.
#[test]
fn the_plane_tasks_sample_mean_normal_space_and_its_tilt_equal_a_recomputation() {
    use airgem_core::gem::{jacobian, Manifold};
    use airgem_core::task::plane::Plane;
    use airgem_runner::experiment::TaskModel;
    let tmp = TempDir::new().unwrap();
    let text = |lin: &str| {
        format!(
            r#"{{"name": "lin-plane", "goal": "plane", "target": [1.5, 5.0],
               "solve": {{"vary": ["kappa_a", "theta_o0"]}},
               "noise": {{"distribution": "uniform01", "relative": true,
                          "sigma": {{"kappa_o": 0.05, "c_o": 0.05, "kappa_a": 0.05,
                                     "theta_o0": 0.05, "x_p0": 0.05, "y_p0": 0.05}}}},
               "levels": [1], "shots": 300, "chunk": 100, "seed": 4, "linearization": "{lin}"}}"#
        )
    };
    let ds = execute_text(&text("sample_mean"), &tmp.path().join("s"));
    let s = summarize(&ds).unwrap();
    let rec = ds.record();
    let gem = &rec.gem;
    let mut q: Vec<Vec<f64>> = Vec::new();
    for c in ds.plan().level_chunks(0) {
        let rows = ds.read_part(&c).unwrap();
        for i in 0..rows.len() {
            q.push(rows.q.iter().map(|col| col[i]).collect());
        }
    }
    let n = q.len() as f64;
    let mean: Vec<f64> = (0..8)
        .map(|i| q.iter().map(|r| r[i]).sum::<f64>() / n)
        .collect();
    let TaskModel::Plane(cfg) = rec.manifest.task_model() else {
        panic!("a plane task")
    };
    let j = jacobian::<Plane, 8, 2>(&mean.clone().try_into().unwrap(), &cfg).unwrap();
    let jac: Vec<Vec<f64>> = j.jacobian.iter().map(|r| r.to_vec()).collect();
    let at_mean = Manifold::new(gem.spec, &mean, &jac, &gem.scales, &gem.subset).unwrap();
    // cos² of the principal angles: the eigenvalues of [b_i · P* b_j].
    let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
    let project = |b: &[f64]| -> Vec<f64> {
        let mut p = vec![0.0; b.len()];
        for v in &gem.normal_basis {
            let c = dot(v, b);
            p.iter_mut().zip(v).for_each(|(pi, vi)| *pi += c * vi);
        }
        p
    };
    let b = &at_mean.normal_basis;
    let m = [
        [dot(&b[0], &project(&b[0])), dot(&b[0], &project(&b[1]))],
        [dot(&b[1], &project(&b[0])), dot(&b[1], &project(&b[1]))],
    ];
    let (tr, det) = (m[0][0] + m[1][1], m[0][0] * m[1][1] - m[0][1] * m[1][0]);
    let smallest = 0.5 * tr - (0.25 * tr * tr - det).max(0.0).sqrt();
    let want_tilt = smallest.clamp(0.0, 1.0).sqrt().acos().to_degrees();
    let tilt = s[0].normal_tilt_deg.unwrap();
    assert!(
        (tilt - want_tilt).abs() < 1e-6,
        "tilt {tilt}° vs {want_tilt}°"
    );
    assert!(tilt > 0.05, "biased noise tilts the normal space: {tilt}°");
    // V_ORT over the sample-mean normal space, from the scaled deviations.
    let u: Vec<Vec<f64>> = q
        .iter()
        .map(|r| {
            gem.subset
                .iter()
                .map(|&i| (r[i] - gem.q_star[i]) / gem.scales[i])
                .collect()
        })
        .collect();
    let k = gem.subset.len();
    let ubar: Vec<f64> = (0..k)
        .map(|i| u.iter().map(|r| r[i]).sum::<f64>() / n)
        .collect();
    let ss: f64 = u
        .iter()
        .map(|r| {
            let e: Vec<f64> = r.iter().zip(&ubar).map(|(a, b)| a - b).collect();
            b.iter().map(|v| dot(v, &e).powi(2)).sum::<f64>()
        })
        .sum();
    let v_ort = ss / (2.0 * (n - 1.0));
    let got = s[0].v_ort.unwrap();
    assert!(
        (got - v_ort).abs() <= 1e-10 * v_ort,
        "V_ORT {got} vs {v_ort}"
    );
    // q*'s normal space gives another V_ORT and no tilt.
    let at_q = execute_text(&text("q_star"), &tmp.path().join("q"));
    let sq = summarize(&at_q).unwrap();
    assert_eq!(sq[0].normal_tilt_deg, None);
    assert_ne!(sq[0].v_ort, s[0].v_ort);
}
