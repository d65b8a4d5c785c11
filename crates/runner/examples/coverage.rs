//! Coverage benchmark of the summary's 95% intervals on the real model: R
//! seeded replications of a small `lagrange` experiment (correlated
//! Gaussian noise on kappa_o, kappa_a, y_p0, one level), each run and
//! summarized by the library exactly as `airgem run` does. It counts how
//! often each interval covers its population value: ΔV of the injected
//! noise (exact), the complete O(ε⁴) std of the goal error (exact up to
//! O(ε⁶), negligible at this noise) and the ratio 1 of MC over it.
//!
//!     cargo run --release -p airgem-runner --example coverage [-- R [SHOTS]]
//!
//! A benchmark, not a test: it prints a table and asserts nothing.

use airgem_runner::analysis::summarize;
use airgem_runner::exec::{execute, RunOptions};
use airgem_runner::experiment::Experiment;
use airgem_runner::experiment::Manifest;
use airgem_runner::store::Dataset;
use std::time::Instant;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let reps: u64 = args.get(1).and_then(|a| a.parse().ok()).unwrap_or(200);
    let shots: u64 = args.get(2).and_then(|a| a.parse().ok()).unwrap_or(1000);
    let dir = std::env::temp_dir().join(format!("airgem-coverage-{}", std::process::id()));
    let t0 = Instant::now();
    let mut hits = [0u64; 5];
    let names = [
        "dv covers dv_population",
        "dvz covers dVz(dv_population)",
        "std_goal_error covers complete_std",
        "mc_over_complete covers 1",
        "mc_over_linear covers 1",
    ];
    for r in 0..reps {
        let text = format!(
            r#"{{"name": "cov", "solve": {{"target": 7.0, "vary": "kappa_a"}},
                "noise": {{"sigma": {{"kappa_o": 1e-3, "kappa_a": 2e-3, "y_p0": 1e-3}}, "relative": true,
                          "correlation": [[1, 0.5, 0.2], [0.5, 1, -0.3], [0.2, -0.3, 1]]}},
                "levels": [1], "shots": {shots}, "seed": {}}}"#,
            1000 + r
        );
        let exp = Experiment::prepare(Manifest::parse(&text).expect("manifest")).expect("prepare");
        let out = dir.join(r.to_string());
        execute(&exp, &out, RunOptions::default(), &|_| {}).expect("run");
        let ds = Dataset::open(&out).expect("open");
        let s = &summarize(&ds).expect("summarize")[0];
        let covers = |ci: Option<(f64, f64)>, v: Option<f64>| match (ci, v) {
            (Some((lo, hi)), Some(v)) => lo <= v && v <= hi,
            _ => false,
        };
        let k = exp.line().subset.len();
        let dvz_pop = s
            .dv_population
            .and_then(|d| airgem_runner::analysis::dvz(d, k));
        hits[0] += u64::from(covers(s.dv_ci, s.dv_population));
        hits[1] += u64::from(covers(s.dvz_ci, dvz_pop));
        hits[2] += u64::from(covers(s.std_goal_error_ci, s.complete_std));
        hits[3] += u64::from(covers(s.mc_over_complete_ci, Some(1.0)));
        hits[4] += u64::from(covers(s.mc_over_linear_ci, Some(1.0)));
        let _ = std::fs::remove_dir_all(&out);
    }
    let _ = std::fs::remove_dir_all(&dir);
    println!(
        "coverage of 95% intervals, real lagrange model, {reps} replications x {shots} shots ({:.1} s)",
        t0.elapsed().as_secs_f64()
    );
    println!("| interval | covered | share |");
    println!("|---|---|---|");
    for (n, h) in names.iter().zip(hits) {
        println!(
            "| {n} | {h}/{reps} | {:.1}% |",
            100.0 * h as f64 / reps as f64
        );
    }
}
