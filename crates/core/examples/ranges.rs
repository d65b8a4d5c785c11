//! The measurements behind the accepted input ranges (`airgem_core::ranges`)
//! and the energy bound (`airgem_core::bound`).
//!
//! ```sh
//! cargo run --release -p airgem-core --example ranges -- MODE [ARGS]
//! ```
//!
//! Modes (values are comma-separated lists):
//!
//! * `components V1,V2,.. [thesis]`: each of κ_O, c_O, κ_A, c_A set to each
//!   value at sweep.json's q*: status, steps, RHS evaluations, µs per shot,
//!   the relative difference from a solve at rtol = atol = 1e-13, the arm's
//!   energy at the strike over its initial energy, V0.
//! * `rtol V1,..` / `atol V1,..`: the same at q* for each tolerance.
//! * `energy RTOL,ATOL,DMAX,KLO,KHI [MODEL] [N]`: N random shots (stiffness
//!   10^KLO..10^KHI, damping 0 if DMAX < -50 else 10^-3..10^DMAX, angles in
//!   [-2π, 2π], y_P0 in (0.01, 1.99)): the largest E(strike)/E(0) - 1 among
//!   those that strike (including those the energy bound rejects, which
//!   report both energies), how many exceed the bound's slack, and the
//!   smallest V0 of the ok shots.
//! * `corners`: every corner of the accepted ranges (each component at both
//!   ends, both tolerances at both ends: 512 shots) and 20,000 random points
//!   inside them: statuses and the slowest shot, for `shoot` (what `airgem
//!   shot` and `airgem run` use) and, on the corners, for the exact
//!   gradient (dual numbers).
//! * `pieces`: the pieces the exact strike search examines per step
//!   (`airgem_core::strike::MAX_PIECES`), on every step of 2,000 random
//!   shots inside the ranges and on 10^6 adversarial polynomials at the
//!   gap's edge, and the time per piece.

use airgem_core::bound::{energy, Impossibility, ENERGY_SLACK};
use airgem_core::error::ShotError;
use airgem_core::gem::gradient;
use airgem_core::goal::{shoot, shoot_generic, ShotConfig};
use airgem_core::model::ModelKind;
use airgem_core::model::{Dynamics, Lagrange};
use airgem_core::ode::{solve, DenseStep, Flow, NoEvent, Observer, StepView};
use airgem_core::ranges::{MAX_ATOL, MAX_DAMPING, MAX_RTOL};
use airgem_core::strike::{d_polynomial, Exit, StrikeGap};
use airgem_core::task::TaskVector;
use std::collections::BTreeMap;
use std::time::Instant;

/// sweep.json's q* (kappa_a solved so that f(q*) = 7 m).
const Q: [f64; 7] = [10.0, 5.0, 11.367039, 5.0, 0.7227, -1.4454, 0.4466];

/// A seeded uniform stream on [0, 1).
fn uniform(seed: u64) -> impl FnMut() -> f64 {
    let mut st = seed;
    move || {
        st = st
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (st >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// (result, µs per shot): repeated for at least 20 ms or 50 times.
fn timed<T>(mut f: impl FnMut() -> T) -> (T, f64) {
    let t = Instant::now();
    let mut reps = 0;
    loop {
        let r = f();
        reps += 1;
        if t.elapsed().as_secs_f64() > 0.02 || reps >= 50 {
            return (r, t.elapsed().as_secs_f64() * 1e6 / reps as f64);
        }
    }
}

fn describe(q: [f64; 7], cfg: &ShotConfig) -> String {
    let (r, us) = timed(|| shoot(&TaskVector(q), cfg));
    let mut tight = *cfg;
    tight.solver.ode.rtol = 1e-13;
    tight.solver.ode.atol = 1e-13;
    let rt = shoot(&TaskVector(q), &tight);
    let qv = TaskVector(q);
    match r {
        Ok(s) => {
            let ratio = shoot_generic::<f64>(&q, cfg)
                .map(|g| {
                    energy(&cfg.problem, &qv, &g.state)
                        / energy(&cfg.problem, &qv, &cfg.problem.initial)
                })
                .unwrap_or(f64::NAN);
            let d = rt
                .map(|t| ((s.y_final - t.y_final) / t.y_final).abs())
                .unwrap_or(f64::NAN);
            format!(
                "ok y={:.6e} steps={} rhs={} us={us:.1} rel_vs_1e-13={d:.1e} E/E0={ratio:.9} v0={:.3e}",
                s.y_final, s.steps, s.rhs_evals, s.puck_speed
            )
        }
        Err(e) => format!("{} us={us:.1} ({e})", e.status()),
    }
}

fn list(s: Option<&String>) -> Vec<f64> {
    s.map(|s| s.split(',').map(|v| v.parse().expect("a number")).collect())
        .unwrap_or_default()
}

fn model(s: Option<&String>) -> ModelKind {
    match s.map(String::as_str) {
        Some("thesis") => ModelKind::Thesis,
        _ => ModelKind::Lagrange,
    }
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let mode = args.get(1).map(String::as_str).unwrap_or("corners");
    match mode {
        "components" => {
            let cfg = ShotConfig::for_model(model(args.get(3)));
            for idx in 0..4 {
                for v in list(args.get(2)) {
                    let mut q = Q;
                    q[idx] = v;
                    println!(
                        "{} = {v:e}: {}",
                        ["kappa_o", "c_o", "kappa_a", "c_a"][idx],
                        describe(q, &cfg)
                    );
                }
            }
        }
        "rtol" | "atol" => {
            for v in list(args.get(2)) {
                let mut cfg = ShotConfig::default();
                if mode == "rtol" {
                    cfg.solver.ode.rtol = v;
                } else {
                    cfg.solver.ode.atol = v;
                }
                println!("{mode} = {v:e}: {}", describe(Q, &cfg));
            }
        }
        "energy" => energy_mode(&args),
        "corners" => corners(),
        "pieces" => pieces(),
        other => panic!("unknown mode {other}"),
    }
}

fn energy_mode(args: &[String]) {
    let v = list(args.get(2));
    let mut cfg = ShotConfig::for_model(model(args.get(3)));
    cfg.solver.ode.rtol = v[0];
    cfg.solver.ode.atol = v[1];
    let n: usize = args.get(4).map_or(2000, |s| s.parse().expect("a count"));
    let mut u = uniform(0x2222_5678_9abc_def1);
    let (mut worst, mut worst_q, mut struck, mut above, mut vmin) =
        (f64::NEG_INFINITY, [0.0; 7], 0, 0, f64::INFINITY);
    let (mut rejected, mut other_impossible) = (0, 0);
    for _ in 0..n {
        let e = |u: f64, a: f64, b: f64| 10f64.powf(a + (b - a) * u);
        let damp = |u: f64| if v[2] < -50.0 { 0.0 } else { e(u, -3.0, v[2]) };
        let q = [
            e(u(), v[3], v[4]),
            damp(u()),
            e(u(), v[3], v[4]),
            damp(u()),
            (u() - 0.5) * 4.0 * std::f64::consts::PI,
            (u() - 0.5) * 4.0 * std::f64::consts::PI,
            0.01 + 1.98 * u(),
        ];
        let qv = TaskVector(q);
        // E(strike)/E(0) - 1 whatever the bound says (it reports the two
        // energies when it rejects a shot), and V0.
        let r = match shoot_generic::<f64>(&q, &cfg) {
            Ok(g) => {
                vmin = vmin.min(g.puck_speed);
                Some(
                    energy(&cfg.problem, &qv, &g.state)
                        / energy(&cfg.problem, &qv, &cfg.problem.initial)
                        - 1.0,
                )
            }
            Err(ShotError::Impossible {
                what: Impossibility::Energy { strike, initial },
                ..
            }) => Some(strike / initial - 1.0),
            Err(ShotError::Impossible { .. }) => {
                other_impossible += 1;
                None
            }
            Err(_) => None,
        };
        if let Some(r) = r {
            struck += 1;
            above += usize::from(r > 0.0);
            rejected += usize::from(r > ENERGY_SLACK);
            if r > worst {
                worst = r;
                worst_q = q;
            }
        }
    }
    println!(
        "{} rtol {:e} atol {:e} damping {} kappa 1e{}..1e{}: {struck}/{n} struck, {above} with E > E0, {rejected} beyond the slack, {other_impossible} other impossible, max E/E0 - 1 = {worst:.3e} at {:?}, min V0 of the ok shots {vmin:.3e}",
        cfg.problem.model,
        v[0],
        v[1],
        if v[2] < -50.0 { "0".to_string() } else { format!("1e-3..1e{}", v[2]) },
        v[3],
        v[4],
        worst_q.map(|x| format!("{x:.3e}"))
    );
}

/// Collects every step's dense output (up to the step budget).
struct Steps(Vec<DenseStep<f64, 4>>);

impl Observer<f64, 4> for Steps {
    const WANTS_DENSE: bool = true;
    fn step(&mut self, s: &StepView<'_, f64, 4>) -> Flow {
        if let Some(d) = s.dense {
            self.0.push(*d);
        }
        Flow::Continue
    }
}

fn pieces() {
    let tau = 2.0 * std::f64::consts::PI;
    let mut u = uniform(0x9135_0001);
    let (mut worst, mut steps) = (0u32, 0usize);
    for _ in 0..2000 {
        let e = |u: f64, a: f64, b: f64| 10f64.powf(a + (b - a) * u);
        let q = [
            e(u(), -3.0, 14.0),
            e(u(), -3.0, 12.0),
            e(u(), -3.0, 14.0),
            e(u(), -3.0, 12.0),
            (u() - 0.5) * 2.0 * tau,
            (u() - 0.5) * 2.0 * tau,
            1.98 * u() + 0.01,
        ];
        let cfg = ShotConfig::default();
        let law = airgem_core::goal::impedance(&q);
        let rhs = |t: f64, y: &[f64; 4]| Lagrange.rhs(&cfg.problem.arm, &law, t, y);
        let Some(gap) = StrikeGap::new(1.0, q[6], cfg.problem.initial[0] - cfg.problem.initial[2])
        else {
            continue;
        };
        let mut obs = Steps(Vec::new());
        let _ = solve(
            rhs,
            0.0,
            cfg.problem.initial,
            2.0,
            &cfg.solver.ode,
            &NoEvent,
            &mut obs,
        );
        for d in &obs.0 {
            let (exit, n) = gap.first_exit_counted(&d_polynomial(d), 1e-14 / d.h);
            steps += 1;
            worst = worst.max(n);
            if exit != Exit::Stays {
                break; // the strike ends the shot
            }
        }
    }
    println!("random shots: {steps} steps searched, at most {worst} pieces on one step");
    let gap = StrikeGap::new(1.0, 0.4466, std::f64::consts::PI).expect("a gap");
    let ulp = gap.hi - f64::from_bits(gap.hi.to_bits() - 1);
    let (mut worst, mut total) = (0u32, 0u64);
    let t = Instant::now();
    for i in 0..1_000_000 {
        let mut a = [0.0; 8];
        // Within a few ulps, or 1e-14 .. 1e-12, of the gap's upper edge.
        let depth = if i % 2 == 0 {
            ulp * (1.0 + 8.0 * u())
        } else {
            10f64.powf(-14.0 + 2.0 * u())
        };
        a[0] = gap.hi - depth;
        let s = 10f64.powf(-17.0 + 4.0 * u());
        for c in a.iter_mut().skip(1) {
            *c = (u() - 0.5) * s;
        }
        let (_, n) = gap.first_exit_counted(&a, 1e-14);
        worst = worst.max(n);
        total += u64::from(n);
    }
    let ns = t.elapsed().as_secs_f64() * 1e9 / total as f64;
    println!(
        "adversarial polynomials: at most {worst} pieces, {ns:.0} ns per piece (with the setup)"
    );
}

/// A task vector in short scientific notation.
fn fmt(q: &[f64; 7]) -> String {
    let v: Vec<String> = q.iter().map(|x| format!("{x:.4e}")).collect();
    format!("[{}]", v.join(", "))
}

fn corners() {
    let tau = 2.0 * std::f64::consts::PI;
    // Both ends of every range (the open ends of y_P0 and the tolerances
    // just inside).
    let ends: [[f64; 2]; 7] = [
        [0.0, f64::MAX],
        [0.0, MAX_DAMPING],
        [0.0, f64::MAX],
        [0.0, MAX_DAMPING],
        [-tau, tau],
        [-tau, tau],
        [f64::MIN_POSITIVE, 2.0 * (1.0 - f64::EPSILON)],
    ];
    let tols = [
        [5e-324, 5e-324],
        [5e-324, MAX_ATOL],
        [MAX_RTOL, 5e-324],
        [MAX_RTOL, MAX_ATOL],
    ];
    let mut statuses: BTreeMap<String, usize> = BTreeMap::new();
    let mut worst = (0.0, String::new());
    let mut worst_grad = (0.0, String::new());
    let mut note = |what: &str, r: &Result<f64, ShotError>| {
        let k = format!(
            "{what}: {}",
            r.as_ref().map_or_else(|e| e.status().as_str(), |_| "ok")
        );
        *statuses.entry(k).or_insert(0) += 1;
    };
    for bits in 0..128u32 {
        let q: [f64; 7] = std::array::from_fn(|i| ends[i][((bits >> i) & 1) as usize]);
        for [rtol, atol] in tols {
            let mut cfg = ShotConfig::default();
            cfg.solver.ode.rtol = rtol;
            cfg.solver.ode.atol = atol;
            let (r, us) = timed(|| shoot(&TaskVector(q), &cfg).map(|s| s.y_final));
            note("corner shot", &r);
            if us > worst.0 {
                worst = (
                    us,
                    format!("{} rtol {rtol:e} atol {atol:e}: {r:?}", fmt(&q)),
                );
            }
            let t = Instant::now();
            let g = gradient(&TaskVector(q), &cfg).map(|g| g.value);
            let us = t.elapsed().as_secs_f64() * 1e6;
            note("corner gradient", &g);
            if us > worst_grad.0 {
                worst_grad = (
                    us,
                    format!("{} rtol {rtol:e} atol {atol:e}: {g:?}", fmt(&q)),
                );
            }
        }
    }
    // Random points inside the ranges: log-uniform stiffness and damping
    // over their whole span, angles and y_P0 uniform, tolerances
    // log-uniform in [1e-14, 1e-6].
    let mut u = uniform(0x5EED_2026);
    let mut worst_random = (0.0, String::new());
    for _ in 0..20_000 {
        let e = |u: f64, a: f64, b: f64| 10f64.powf(a + (b - a) * u);
        let q = [
            e(u(), -3.0, 308.0),
            e(u(), -3.0, 12.0),
            e(u(), -3.0, 308.0),
            e(u(), -3.0, 12.0),
            (u() - 0.5) * 2.0 * tau,
            (u() - 0.5) * 2.0 * tau,
            1.999 * u() + 1e-6,
        ];
        let mut cfg = ShotConfig::default();
        cfg.solver.ode.rtol = e(u(), -14.0, -6.0);
        cfg.solver.ode.atol = e(u(), -14.0, -6.0);
        let t = Instant::now();
        let r = shoot(&TaskVector(q), &cfg).map(|s| s.y_final);
        let us = t.elapsed().as_secs_f64() * 1e6;
        note("random shot", &r);
        if us > worst_random.0 {
            worst_random = (
                us,
                format!(
                    "{} rtol {:e} atol {:e}: {r:?}",
                    fmt(&q),
                    cfg.solver.ode.rtol,
                    cfg.solver.ode.atol
                ),
            );
        }
    }
    for (k, v) in &statuses {
        println!("{k}: {v}");
    }
    println!("slowest corner shot: {:.0} us at {}", worst.0, worst.1);
    println!(
        "slowest corner gradient: {:.0} us at {}",
        worst_grad.0, worst_grad.1
    );
    println!(
        "slowest random shot: {:.0} us at {}",
        worst_random.0, worst_random.1
    );
}
