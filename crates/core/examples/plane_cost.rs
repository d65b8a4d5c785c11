//! The cost of one plane shot beside one line shot (scalar path, one
//! thread, default settings: rtol = atol = 1e-10): the same impedance
//! parameters, the line task at Table 3's q* and the plane task at its
//! default q with the puck's position varied over a small grid.
//!
//! ```sh
//! cargo run --release -p airgem-core --example plane_cost -- [--shots N]
//! ```
//!
//! Prints one `key value` line per measurement: microseconds and RHS
//! evaluations per shot for each task, and their ratio.

use airgem_core::goal::{shoot, ShotConfig, TaskConfig};
use airgem_core::task::plane::{self, Plane, DEFAULT_Q};
use airgem_core::task::TaskVector;
use std::hint::black_box;
use std::time::Instant;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let shots: usize = args
        .iter()
        .position(|a| a == "--shots")
        .and_then(|i| args.get(i + 1))
        .map(|s| s.parse().expect("--shots N"))
        .unwrap_or(20_000);
    let line_cfg = ShotConfig::default();
    let mut line_q: Vec<TaskVector> = Vec::with_capacity(shots);
    let plane_cfg = TaskConfig::<Plane>::default();
    let mut plane_q: Vec<[f64; 8]> = Vec::with_capacity(shots);
    for i in 0..shots {
        let f = (i % 100) as f64 / 100.0;
        let mut q = TaskVector::TABLE3;
        q.0[6] = 0.44 + 0.01 * f;
        line_q.push(q);
        let mut p = DEFAULT_Q;
        p[6] = 0.05 + 0.05 * f;
        p[7] = 0.52 + 0.02 * f;
        plane_q.push(p);
    }
    let t = Instant::now();
    let mut line_evals = 0usize;
    for q in &line_q {
        let s = shoot(black_box(q), &line_cfg).expect("a line shot");
        line_evals += s.rhs_evals;
    }
    let line_us = t.elapsed().as_secs_f64() * 1e6 / shots as f64;
    let t = Instant::now();
    let mut plane_evals = 0usize;
    for q in &plane_q {
        let s = plane::shoot(black_box(q), &plane_cfg).expect("a plane shot");
        plane_evals += s.rhs_evals;
    }
    let plane_us = t.elapsed().as_secs_f64() * 1e6 / shots as f64;
    println!("shots {shots}");
    println!("line_us_per_shot {line_us:.2}");
    println!(
        "line_rhs_evals_per_shot {:.1}",
        line_evals as f64 / shots as f64
    );
    println!("plane_us_per_shot {plane_us:.2}");
    println!(
        "plane_rhs_evals_per_shot {:.1}",
        plane_evals as f64 / shots as f64
    );
    println!("plane_over_line {:.2}", plane_us / line_us);
}
