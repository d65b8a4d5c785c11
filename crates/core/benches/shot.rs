//! Benchmarks of the goal function f(q) (one DOP853 solve of the arm up to the
//! strike, then the impact and the puck's slide) and of its exact derivatives.
//!
//! Run with `cargo bench -p airgem-core --bench shot`. Before measuring, the
//! integrator work per shot (RHS evaluations and accepted steps) is printed to
//! stderr for both models at each tolerance, so the output documents what one
//! "shot" costs in solver terms.

use std::hint::black_box;
use std::time::Duration;

use airgem_core::gem::{gradient, hessian};
use airgem_core::goal::{shoot, ShotConfig};
use airgem_core::model::ModelKind;
use airgem_core::task::TaskVector;
use criterion::{BenchmarkId, Criterion, SamplingMode, Throughput};

/// Tolerances of the sweep; rtol and atol are both set to this value (the
/// default configuration has rtol = atol = 1e-10).
const TOLERANCES: [f64; 3] = [1e-8, 1e-10, 1e-12];

/// Number of shots in the batch benchmarks.
const BATCH: usize = 1000;

const MEASUREMENT: Duration = Duration::from_secs(3);
const WARM_UP: Duration = Duration::from_secs(1);
const SAMPLES: usize = 30;

fn config(model: ModelKind, tol: f64) -> ShotConfig {
    let mut cfg = ShotConfig::for_model(model);
    cfg.solver.ode.rtol = tol;
    cfg.solver.ode.atol = tol;
    cfg
}

/// Table 3's q* with kappa_o nudged by i * 1e-7, i = 0..BATCH.
fn batch() -> Vec<TaskVector> {
    (0..BATCH)
        .map(|i| {
            let mut q = TaskVector::TABLE3;
            q.0[0] += i as f64 * 1e-7;
            q
        })
        .collect()
}

fn print_work_per_shot() {
    let q = TaskVector::TABLE3;
    eprintln!("work per shot at Table 3's q* (rtol = atol = tol):");
    eprintln!(
        "  {:<9} {:>7} {:>10} {:>8} {:>18}",
        "model", "tol", "rhs_evals", "steps", "y_final [m]"
    );
    for model in [ModelKind::Lagrange, ModelKind::Thesis] {
        for tol in TOLERANCES {
            let shot = shoot(&q, &config(model, tol)).expect("shot at q* must succeed");
            eprintln!(
                "  {:<9} {:>7.0e} {:>10} {:>8} {:>18.12}",
                model.name(),
                tol,
                shot.rhs_evals,
                shot.steps,
                shot.y_final
            );
        }
    }
    let g = gradient(&q, &ShotConfig::default()).expect("gradient at q* must succeed");
    eprintln!(
        "  gradient (lagrange, tol 1e-10): {} rhs evals of the dual solve",
        g.rhs_evals
    );
    eprintln!();
}

fn bench_shot(c: &mut Criterion) {
    let q = TaskVector::TABLE3;
    let qs = batch();
    for model in [ModelKind::Lagrange, ModelKind::Thesis] {
        let cfg = ShotConfig::for_model(model);
        // Every q of the batch must be a valid shot, or the timings lie.
        for q in &qs {
            shoot(q, &cfg).expect("batch shot must succeed");
        }
        let mut group = c.benchmark_group(format!("shot/{}", model.name()));
        group
            .measurement_time(MEASUREMENT)
            .warm_up_time(WARM_UP)
            .sample_size(SAMPLES);
        group.throughput(Throughput::Elements(1));
        group.bench_function("single", |b| {
            b.iter(|| shoot(black_box(&q), black_box(&cfg)))
        });
        // A batch takes milliseconds: flat sampling fits 30 samples in the
        // measurement time without criterion asking for more.
        group
            .throughput(Throughput::Elements(BATCH as u64))
            .sampling_mode(SamplingMode::Flat);
        group.bench_function(BenchmarkId::new("batch", BATCH), |b| {
            b.iter(|| {
                let mut sum = 0.0;
                for q in black_box(&qs) {
                    sum += shoot(q, black_box(&cfg)).map_or(f64::NAN, |s| s.y_final);
                }
                sum
            })
        });
        group.finish();
    }
}

fn bench_rtol(c: &mut Criterion) {
    let q = TaskVector::TABLE3;
    let mut group = c.benchmark_group("shot/rtol");
    group
        .measurement_time(MEASUREMENT)
        .warm_up_time(WARM_UP)
        .sample_size(SAMPLES)
        .throughput(Throughput::Elements(1));
    for tol in TOLERANCES {
        let cfg = config(ModelKind::Lagrange, tol);
        group.bench_with_input(
            BenchmarkId::from_parameter(format!("{tol:.0e}")),
            &cfg,
            |b, cfg| b.iter(|| shoot(black_box(&q), black_box(cfg))),
        );
    }
    group.finish();
}

fn bench_gem(c: &mut Criterion) {
    let q = TaskVector::TABLE3;
    let cfg = ShotConfig::default();
    let mut group = c.benchmark_group("gem");
    group
        .measurement_time(MEASUREMENT)
        .warm_up_time(WARM_UP)
        .sample_size(SAMPLES);
    group.bench_function("gradient", |b| {
        b.iter(|| gradient(black_box(&q), black_box(&cfg)))
    });
    group.bench_function("hessian", |b| {
        b.iter(|| hessian(black_box(&q), black_box(&cfg)))
    });
    group.finish();
}

fn main() {
    print_work_per_shot();
    let mut c = Criterion::default().configure_from_args();
    bench_shot(&mut c);
    bench_rtol(&mut c);
    bench_gem(&mut c);
    c.final_summary();
}
