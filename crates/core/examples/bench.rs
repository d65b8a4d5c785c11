//! In-memory throughput of the goal function at `experiments/sweep.json`'s
//! settings (lagrange model, rtol = atol = 1e-10, all 7 components perturbed
//! with relative Gaussian noise), for `scripts/bench.sh`.
//!
//! ```sh
//! cargo run --release -p airgem-core --example bench -- [--shots N] [--sigma S] [--sample PATH M] [--only LAYOUT]
//! ```
//!
//! Prints one `key value` line per measurement (the lane layouts this CPU
//! has; shots/s for the scalar path and for every other layout on 1 and on
//! all threads; RHS evaluations per shot, ns per RHS evaluation).
//! With `--sample PATH M` it also writes the first M task vectors and their
//! y_final as CSV (for the SciPy peer). `--only LAYOUT` (e.g. `portable2`)
//! times that layout alone on one thread, for profiling.

use airgem_core::arm::State;
use airgem_core::batch::{shoot_batch_width, Width};
use airgem_core::goal::{impedance, shoot, ShotConfig};
use airgem_core::model::{Dynamics, Lagrange};
use airgem_core::task::TaskVector;
use std::hint::black_box;
use std::io::Write;
use std::time::Instant;

/// q* of `experiments/sweep.json` after its solve (kappa_a so that f(q*) = 7 m).
const Q_STAR: [f64; 7] = [10.0, 5.0, 11.367039, 5.0, 0.7227, -1.4454, 0.4466];

/// A fixed, seeded sample: q*_i (1 + sigma z_i), z standard normal
/// (SplitMix64 and Box-Muller; the sample only has to be the same every run).
fn sample(n: usize, sigma: f64) -> Vec<TaskVector> {
    let mut s = 0x2026_1214_u64;
    let mut u = move || {
        s = s.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = s;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        ((z >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    };
    (0..n)
        .map(|_| {
            let mut q = Q_STAR;
            for v in q.iter_mut() {
                let z = (-2.0 * u().ln()).sqrt() * (std::f64::consts::TAU * u()).cos();
                *v *= 1.0 + sigma * z;
            }
            TaskVector(q)
        })
        .collect()
}

/// Shots per second over `qs` on `threads` threads (best of `reps`), one
/// `shoot` per shot (`width` None) or `shoot_batch_width` on chunks of
/// 2000 shots.
fn rate(
    qs: &[TaskVector],
    cfg: &ShotConfig,
    threads: usize,
    width: Option<Width>,
    reps: usize,
) -> f64 {
    let mut best = f64::INFINITY;
    for _ in 0..reps {
        let t0 = Instant::now();
        std::thread::scope(|sc| {
            for part in qs.chunks(qs.len().div_ceil(threads)) {
                sc.spawn(move || {
                    let mut acc = 0.0;
                    match width {
                        None => {
                            for q in part {
                                acc += shoot(q, cfg).map_or(0.0, |s| s.y_final);
                            }
                        }
                        Some(w) => {
                            let mut out = Vec::with_capacity(2000);
                            for chunk in part.chunks(2000) {
                                out.clear();
                                shoot_batch_width(cfg, chunk, &mut out, w);
                                acc += out
                                    .iter()
                                    .map(|r| r.as_ref().map_or(0.0, |s| s.y_final))
                                    .sum::<f64>();
                            }
                        }
                    }
                    black_box(acc)
                });
            }
        });
        best = best.min(t0.elapsed().as_secs_f64());
    }
    qs.len() as f64 / best
}

/// Nanoseconds per evaluation of the lagrange right-hand side.
fn ns_per_rhs(cfg: &ShotConfig) -> f64 {
    let law = impedance(&Q_STAR);
    let n = 20_000_000u32;
    let mut y: State<f64> = [2.9, 0.1, -0.3, 0.2];
    let t0 = Instant::now();
    for _ in 0..n {
        let f = Lagrange.rhs(&cfg.problem.arm, &law, 0.0, black_box(&y));
        // Feed the result back (scaled down) so the calls form a chain.
        y[1] += f[1] * 1e-12;
        y[3] += f[3] * 1e-12;
    }
    black_box(y);
    t0.elapsed().as_secs_f64() * 1e9 / n as f64
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut shots = 200_000usize;
    let mut sigma = 1e-4;
    let mut sample_out: Option<(String, usize)> = None;
    let mut only: Option<String> = None;
    let mut i = 0;
    while i < args.len() {
        match args[i].as_str() {
            "--shots" => shots = args[i + 1].parse().expect("--shots N"),
            "--sigma" => sigma = args[i + 1].parse().expect("--sigma S"),
            "--only" => only = Some(args[i + 1].clone()),
            "--sample" => {
                sample_out = Some((
                    args[i + 1].clone(),
                    args[i + 2].parse().expect("--sample PATH M"),
                ));
                i += 1;
            }
            other => panic!("unknown argument {other}"),
        }
        i += 2;
    }
    let cfg = ShotConfig::default();
    let qs = sample(shots, sigma);
    if let Some(name) = only {
        // Profiling aid: one layout on one thread, nothing else.
        let w = Width::ALL
            .into_iter()
            .find(|w| w.name() == name)
            .expect("--only LAYOUT");
        println!("{}_1t {:.0}", w.name(), rate(&qs, &cfg, 1, Some(w), 3));
        return;
    }
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());

    let (mut evals, mut ok) = (0usize, 0usize);
    for q in &qs {
        if let Ok(s) = shoot(q, &cfg) {
            evals += s.rhs_evals;
            ok += 1;
        }
    }
    if let Some((path, m)) = sample_out {
        let mut f = std::io::BufWriter::new(std::fs::File::create(&path).expect("create sample"));
        writeln!(f, "kappa_o,c_o,kappa_a,c_a,theta_o0,theta_a0,y_p0,y_final").unwrap();
        for q in qs.iter().take(m) {
            let y = shoot(q, &cfg).map_or(f64::NAN, |s| s.y_final);
            let cols: Vec<String> =
                q.0.iter()
                    .chain([y].iter())
                    .map(|v| format!("{v:e}"))
                    .collect();
            writeln!(f, "{}", cols.join(",")).unwrap();
        }
    }
    let rhs_per_shot = evals as f64 / ok.max(1) as f64;
    let ns_rhs = ns_per_rhs(&cfg);
    println!("shots {shots}");
    let names: Vec<&str> = Width::available().iter().map(|w| w.name()).collect();
    println!("widths {}", names.join(","));
    println!("ok_shots {ok}");
    println!("threads {threads}");
    println!("rhs_per_shot {rhs_per_shot:.2}");
    println!("ns_per_rhs {ns_rhs:.2}");
    let scalar_1t = rate(&qs, &cfg, 1, None, 3);
    println!("scalar_1t {scalar_1t:.0}");
    println!(
        "overhead_scalar {:.2}",
        1e9 / scalar_1t / (rhs_per_shot * ns_rhs)
    );
    println!("scalar_all {:.0}", rate(&qs, &cfg, threads, None, 3));
    for w in Width::available()
        .into_iter()
        .filter(|&w| w != Width::Scalar)
    {
        println!("{}_1t {:.0}", w.name(), rate(&qs, &cfg, 1, Some(w), 3));
        println!(
            "{}_all {:.0}",
            w.name(),
            rate(&qs, &cfg, threads, Some(w), 3)
        );
    }
    println!("best_width {}", Width::best().name());
}
