//! Motor noise inside the movement (`airgem_core::noise`,
//! `airgem_core::task::noisy`; the generator: `tests/noise_knots.rs`): noise off is the noiseless task bit for bit; the SIMD lanes
//! give the one-lane bits with a different key in every lane, whatever
//! the batch; a noisy shot agrees with an independent integration (RK4
//! with the noise interpolated from the knot values, every knot a step
//! boundary) in its goal and in its effort of the applied moments; and
//! the goal's variance scales as c_sd^2 and sigma_0^2.

//!
//! Built only with `--features slow-tests` (crates/core/Cargo.toml): its
//! noisy integrator for four tasks and every lane width took over 5 min to
//! compile in CI's test profile, and no command reaches motor noise yet.
#![cfg(feature = "slow-tests")]

mod common;
use airgem_core::batch::{shoot_batch_of_width, Batched, Width};
use airgem_core::error::ShotError;
use airgem_core::goal::{shoot, TaskConfig};
use airgem_core::model::ModelKind;
use airgem_core::noise::{knot_values, MotorNoise};
use airgem_core::pulse::Pulse;
use airgem_core::task::noisy::{noisy_config, shoot_batch_noisy_width};
use airgem_core::task::{
    Keyed, LineLoaded, LinePredictive, Motor, Noisy, PlaneHybrid, PlaneLoaded, Task, TaskVector,
};
use common::{lagrangian, quintic};

fn arr<const N: usize>(q: &[f64]) -> [f64; N] {
    q.try_into().unwrap()
}

fn bits<R: std::fmt::Debug>(r: &Result<R, ShotError>) -> String {
    match r {
        Ok(s) => format!("Ok {s:?}"),
        Err(e) => format!("Err {e:?}"),
    }
}

fn noise(c_sd: f64, sigma_0: f64) -> MotorNoise {
    MotorNoise {
        c_sd,
        sigma_0,
        knot: 0.01,
    }
}

// ---------------------------------------------------------------------------
// Noise off; lanes; keys.

/// Every noisy path of `cfg` with noise `n` for the vectors `qs` with keys
/// `1000 + i`: the one-lane results.
fn one_lane<T: Motor>(cfg: &TaskConfig<T>, n: MotorNoise, qs: &[T::Vector]) -> Vec<String> {
    let ncfg = noisy_config(cfg, n);
    qs.iter()
        .enumerate()
        .map(|(i, q)| {
            bits(&Noisy::<T>::shoot(
                &Keyed {
                    q: *q,
                    key: 1000 + i as u64,
                },
                &ncfg,
            ))
        })
        .collect()
}

fn keyed<Q: Copy>(qs: &[Q]) -> Vec<Keyed<Q>> {
    qs.iter()
        .enumerate()
        .map(|(i, q)| Keyed {
            q: *q,
            key: 1000 + i as u64,
        })
        .collect()
}

/// With the noise off every path is the noiseless task's (`plain`, its own
/// one-lane shot), bit for bit; with it on, every width gives the
/// one-lane bits (a key per lane), in any batch order and composition, and
/// the noise changes the shots.
fn check_task<T: Motor>(
    cfg: &TaskConfig<T>,
    qs: &[T::Vector],
    min_ok: usize,
    plain: impl Fn(&T::Vector, &TaskConfig<T>) -> String,
) {
    let name = T::SPEC.name;
    let plain: Vec<String> = qs.iter().map(|q| plain(q, cfg)).collect();
    let off = noise(0.0, 0.0);
    assert_eq!(one_lane(cfg, off, qs), plain, "{name}: noise off");
    let on = noise(0.1, 0.5);
    let one = one_lane(cfg, on, qs);
    let ok = one.iter().filter(|s| s.starts_with("Ok")).count();
    println!("{name}: {ok} of {} noisy shots ok", qs.len());
    assert!(ok >= min_ok, "{name}: {ok} ok of {}", qs.len());
    let changed = one.iter().zip(&plain).filter(|(a, b)| a != b).count();
    assert!(changed >= ok, "{name}: the noise changes every shot");
    let shots = keyed(qs);
    let batch = |n: MotorNoise, shots: &[Keyed<T::Vector>], w: Width| {
        let mut out = Vec::new();
        shoot_batch_of_width(&noisy_config(cfg, n), shots, &mut out, w);
        out.iter().map(bits).collect::<Vec<String>>()
    };
    for w in Width::available() {
        assert_eq!(
            batch(off, &shots, w),
            plain,
            "{name} {}: noise off",
            w.name()
        );
        assert_eq!(batch(on, &shots, w), one, "{name} {}", w.name());
        // Reversed, and every third shot alone: the same results.
        let rev: Vec<_> = shots.iter().rev().copied().collect();
        let mut back = batch(on, &rev, w);
        back.reverse();
        assert_eq!(back, one, "{name} {}: reversed", w.name());
        let some: Vec<_> = shots.iter().step_by(3).copied().collect();
        let third: Vec<String> = one.iter().step_by(3).cloned().collect();
        assert_eq!(batch(on, &some, w), third, "{name} {}: subset", w.name());
    }
    // The same key twice is the same shot; another key another.
    let ncfg = noisy_config(cfg, on);
    assert_eq!(bits(&Noisy::<T>::shoot(&shots[0], &ncfg)), one[0]);
    let other = Keyed {
        key: 77,
        ..shots[0]
    };
    assert_ne!(bits(&Noisy::<T>::shoot(&other, &ncfg)), one[0], "{name}");
}

fn impedance_vectors(q0: &[f64]) -> Vec<Vec<f64>> {
    (0..13)
        .map(|k| {
            let u = k as f64 / 12.0;
            let mut q = q0.to_vec();
            q[0] *= 0.85 + 0.3 * u;
            q[2] *= 1.1 - 0.2 * u;
            q[4] += 0.05 * (u - 0.5);
            q
        })
        .collect()
}

fn plan_vectors(q0: &[f64]) -> Vec<Vec<f64>> {
    let mut out: Vec<Vec<f64>> = (0..13)
        .map(|k| {
            let u = k as f64 / 12.0;
            let mut q = q0.to_vec();
            q[4] *= 0.8 + 0.4 * u;
            q[0] += 0.04 * (u - 0.5);
            q[3] *= 0.95 + 0.1 * u;
            q
        })
        .collect();
    out[4][4] = -0.1; // fails at its start
    out
}

#[test]
fn noisy_lanes_are_bit_identical_to_one_lane_for_both_goals_and_both_plan_schemes() {
    let pulse = Pulse {
        force: [3.0, -2.0],
        onset: 0.05,
        duration: 0.08,
    };
    // The plain impedance line (load 0, no pulse), and with load and pulse.
    let qs: Vec<TaskVector> = impedance_vectors(&TaskVector::TABLE3.0)
        .iter()
        .map(|q| TaskVector(arr(q)))
        .collect();
    let mut c = TaskConfig::<LineLoaded>::default();
    check_task(&c, &qs, 13, |q, c| bits(&LineLoaded::shoot(q, c)));
    c.problem.task.load = 0.2;
    c.problem.task.pulse = Some(pulse);
    check_task(&c, &qs, 13, |q, c| bits(&LineLoaded::shoot(q, c)));
    let qs: Vec<[f64; 8]> = impedance_vectors(&PlaneLoaded::default_q())
        .iter()
        .map(|q| arr(q))
        .collect();
    let mut c = TaskConfig::<PlaneLoaded>::default();
    check_task(&c, &qs, 13, |q, c| bits(&PlaneLoaded::shoot(q, c)));
    c.problem.task.load = 0.1;
    c.problem.task.pulse = Some(pulse);
    check_task(&c, &qs, 13, |q, c| bits(&PlaneLoaded::shoot(q, c)));
    // The plan tasks; with a hidden load and a pulse the open-loop plane
    // arm's noisy shots may miss the puck (NoContact: 3 of 13 measured),
    // and the misses run their lanes to the horizon through every knot.
    macro_rules! driven {
        ($t:ty, $n:expr) => {{
            let qs: Vec<[f64; $n]> = plan_vectors(&<$t>::default_q())
                .iter()
                .map(|q| arr(q))
                .collect();
            let mut c = TaskConfig::<$t>::default();
            check_task(&c, &qs, 12, |q, c| bits(&<$t>::shoot(q, c)));
            c.problem.task.load = 0.25;
            c.problem.task.pulse = Some(pulse);
            check_task(&c, &qs, 8, |q, c| bits(&<$t>::shoot(q, c)));
        }};
    }
    // Both goals and both plan schemes, in two of the four tasks (every
    // (goal, scheme) pair shares its lane code with these; each task
    // instantiated here costs minutes of release compile time on CI).
    driven!(LinePredictive, 6);
    driven!(PlaneHybrid, 11);
}

#[test]
fn noise_is_checked_with_typed_errors() {
    let q = TaskVector::TABLE3;
    let cfg = TaskConfig::<LineLoaded>::default();
    let shot = Keyed { q, key: 1 };
    for (n, field) in [
        (noise(-0.1, 0.0), "noise.c_sd"),
        (noise(f64::NAN, 0.0), "noise.c_sd"),
        (noise(0.1, f64::INFINITY), "noise.sigma_0"),
        (
            MotorNoise {
                knot: 0.0,
                ..noise(0.1, 0.1)
            },
            "noise.knot",
        ),
        (
            MotorNoise {
                knot: f64::NAN,
                ..noise(0.1, 0.1)
            },
            "noise.knot",
        ),
    ] {
        let e = Noisy::<LineLoaded>::shoot(&shot, &noisy_config(&cfg, n)).unwrap_err();
        assert!(
            matches!(e, ShotError::InvalidInput { field: f, .. } if f == field),
            "{e:?}"
        );
        let mut out = Vec::new();
        shoot_batch_noisy_width(&cfg, &n, &[shot], &mut out, Width::best());
        assert!(
            matches!(out[0], Err(ShotError::InvalidInput { .. })),
            "{:?}",
            out[0]
        );
    }
    let thesis = TaskConfig::<LineLoaded>::for_model(ModelKind::Thesis);
    let e = Noisy::<LineLoaded>::shoot(&shot, &noisy_config(&thesis, noise(0.1, 0.0)));
    assert!(matches!(e, Err(ShotError::Unsupported { .. })), "{e:?}");
    // Noise off on the thesis model: the thesis shot.
    let off = Noisy::<LineLoaded>::shoot(&shot, &noisy_config(&thesis, noise(0.0, 0.0)));
    assert_eq!(
        bits(&off),
        bits(&shoot(&q, &TaskConfig::for_model(ModelKind::Thesis)))
    );
}

// ---------------------------------------------------------------------------
// The independent integration.

/// [th1, w1, th2, w2, effort].
type State = [f64; 5];

/// The commanded moments: impedance (`plan` None) or the predictive plan
/// of `q` (on its quintic while `before`).
fn commanded(q: &[f64], plan: bool, initial: &State, t: f64, y: &State, before: bool) -> [f64; 2] {
    if !plan {
        return [
            q[0] * (y[0] - q[4]) + q[1] * y[1],
            q[2] * (y[2] - y[0] - q[5]) + q[3] * (y[3] - y[1]),
        ];
    }
    let start = [initial[0], initial[2] - initial[0]];
    let tf = q[4];
    let p: [[f64; 3]; 2] = std::array::from_fn(|j| {
        if before {
            let [c3, c4, c5] = quintic(start[j], q[j], q[2 + j], tf);
            [
                start[j] + c3 * t.powi(3) + c4 * t.powi(4) + c5 * t.powi(5),
                3.0 * c3 * t * t + 4.0 * c4 * t.powi(3) + 5.0 * c5 * t.powi(4),
                6.0 * c3 * t + 12.0 * c4 * t * t + 20.0 * c5 * t.powi(3),
            ]
        } else {
            [q[j] + q[2 + j] * (t - tf), q[2 + j], 0.0]
        }
    });
    let yp = [p[0][0], p[0][1], p[0][0] + p[1][0], p[0][1] + p[1][1], 0.0];
    let a = [p[0][2], p[0][2] + p[1][2]];
    let (mm, c) = lagrangian(1.0, 1.0, 0.0, &yp);
    let q1 = mm[0][0] * a[0] + mm[0][1] * a[1] + c[0];
    let q2 = mm[1][0] * a[0] + mm[1][1] * a[1] + c[1];
    [-q1 - q2, -q2]
}

/// One noisy shot's setting.
struct Setup<'a> {
    q: &'a [f64],
    plan: bool,
    initial: State,
    noise: MotorNoise,
    key: u64,
}

/// y' with the applied moments tau_j = tau_cmd (1 + c_sd eps) + sigma_0 eta,
/// eps and eta linear on the knot interval k between its end values.
fn rhs(s: &Setup, k: u64, t: f64, y: &State, before: bool) -> State {
    let m = commanded(s.q, s.plan, &s.initial, t, y, before);
    let (a, b) = (knot_values(s.key, k), knot_values(s.key, k + 1));
    let w = (t - k as f64 * s.noise.knot) / s.noise.knot;
    let e: Vec<f64> = (0..4).map(|i| (1.0 - w) * a[i] + w * b[i]).collect();
    let mo = m[0] * (1.0 + s.noise.c_sd * e[0]) + s.noise.sigma_0 * e[2];
    let ma = m[1] * (1.0 + s.noise.c_sd * e[1]) + s.noise.sigma_0 * e[3];
    let (mm, c) = lagrangian(1.0, 1.0, 0.0, y);
    let r = [-mo + ma - c[0], -ma - c[1]];
    let det = mm[0][0] * mm[1][1] - mm[0][1] * mm[1][0];
    [
        y[1],
        (mm[1][1] * r[0] - mm[0][1] * r[1]) / det,
        y[3],
        (mm[0][0] * r[1] - mm[1][0] * r[0]) / det,
        mo * mo + ma * ma,
    ]
}

fn rk4(s: &Setup, k: u64, t: f64, y: &State, h: f64, before: bool) -> State {
    let add = |a: &State, d: &State, c: f64| -> State { std::array::from_fn(|i| a[i] + c * d[i]) };
    let k1 = rhs(s, k, t, y, before);
    let k2 = rhs(s, k, t + h / 2.0, &add(y, &k1, h / 2.0), before);
    let k3 = rhs(s, k, t + h / 2.0, &add(y, &k2, h / 2.0), before);
    let k4 = rhs(s, k, t + h, &add(y, &k3, h), before);
    std::array::from_fn(|i| y[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]))
}

/// The independent line shot: (y_final, effort up to the strike). RK4 of
/// step about `h` on each piece between breakpoints (the knots, the plan's
/// end), the strike by bisection on the last step's length.
fn independent(s: &Setup, y_p0: f64, h: f64) -> (f64, f64) {
    let tf = if s.plan { s.q[4] } else { f64::INFINITY };
    let radius = |y: &State| (y[0].sin() + y[2].sin()).hypot(y[0].cos() + y[2].cos());
    let (mut t, mut y) = (0.0, s.initial);
    let mut k = 0u64;
    let y_hit = 'shot: loop {
        // The piece [t, end) on knot interval k.
        let knot_end = (k + 1) as f64 * s.noise.knot;
        let end = if t < tf && tf < knot_end {
            tf
        } else {
            knot_end
        };
        let before = t < tf;
        let n = ((end - t) / h).ceil().max(1.0) as u64;
        let hs = (end - t) / n as f64;
        for i in 0..n {
            let next = rk4(s, k, t, &y, hs, before);
            if y_p0 - radius(&next) <= 0.0 {
                let (mut lo, mut hi) = (0.0, hs);
                for _ in 0..200 {
                    let mid = 0.5 * (lo + hi);
                    if mid <= lo || mid >= hi {
                        break;
                    }
                    if y_p0 - radius(&rk4(s, k, t, &y, mid, before)) > 0.0 {
                        lo = mid;
                    } else {
                        hi = mid;
                    }
                }
                break 'shot rk4(s, k, t, &y, 0.5 * (lo + hi), before);
            }
            y = next;
            t = if i + 1 == n { end } else { t + hs };
        }
        if end == knot_end {
            k += 1;
        }
        assert!(t < 3.0, "no strike");
    };
    let (s1, c1) = y_hit[0].sin_cos();
    let (s2, c2) = y_hit[2].sin_cos();
    let b = [s1 + s2, c1 + c2];
    let vb = [
        c1 * y_hit[1] + c2 * y_hit[3],
        -(s1 * y_hit[1] + s2 * y_hit[3]),
    ];
    let r = b[0].hypot(b[1]);
    let vn = (vb[0] * b[0] + vb[1] * b[1]) / r;
    let p = airgem_core::puck::Puck::default();
    let v0 = (1.0 + p.restitution) * vn;
    (
        y_p0 + v0 * v0.abs() / (2.0 * p.friction * p.gravity),
        y_hit[4],
    )
}

fn tight<T: Task>(mut cfg: TaskConfig<T>) -> TaskConfig<T> {
    cfg.solver.ode.rtol = 1e-12;
    cfg.solver.ode.atol = 1e-12;
    cfg
}

#[test]
fn noisy_shots_agree_with_an_independent_integration_and_the_effort_is_the_applied_moments() {
    let n = noise(0.2, 1.0);
    // The impedance line.
    let q = TaskVector::TABLE3;
    let cfg = tight(TaskConfig::<LineLoaded>::default());
    let plain = LineLoaded::shoot(&q, &cfg).unwrap();
    for key in [3u64, 4] {
        let s = Noisy::<LineLoaded>::shoot(&Keyed { q, key }, &noisy_config(&cfg, n)).unwrap();
        let setup = Setup {
            q: &q.0,
            plan: false,
            initial: [
                cfg.problem.initial[0],
                0.0,
                cfg.problem.initial[2],
                0.0,
                0.0,
            ],
            noise: n,
            key,
        };
        let (fine, _) = independent(&setup, q.0[6], 2e-5);
        let (coarse, _) = independent(&setup, q.0[6], 4e-5);
        let d = (s.y_final - fine).abs();
        println!(
            "noisy impedance line, key {key}: {} vs {fine} ({d:.2e} m; the noise moved it {:.2e} m; reference's own {:.1e} m)",
            s.y_final,
            s.y_final - plain.y_final,
            (fine - coarse).abs()
        );
        assert!((fine - coarse).abs() < 1e-9);
        assert!((s.y_final - plain.y_final).abs() > 1e-3);
        assert!(d <= 1e-8, "{d:e} m");
    }
    // The predictive line: the goal, and the effort of the applied moments.
    let q = arr::<6>(&LinePredictive::default_q());
    let cfg = tight(TaskConfig::<LinePredictive>::default());
    let plain = LinePredictive::shoot(&q, &cfg).unwrap();
    for key in [5u64, 6] {
        let s = Noisy::<LinePredictive>::shoot(&Keyed { q, key }, &noisy_config(&cfg, n)).unwrap();
        let setup = Setup {
            q: &q,
            plan: true,
            initial: [
                cfg.problem.initial[0],
                0.0,
                cfg.problem.initial[2],
                0.0,
                0.0,
            ],
            noise: n,
            key,
        };
        let (fine, effort) = independent(&setup, q[5], 2e-5);
        let (coarse, _) = independent(&setup, q[5], 4e-5);
        let d = (s.shot.y_final - fine).abs();
        let de = (s.effort - effort).abs() / effort;
        println!(
            "noisy predictive line, key {key}: {} vs {fine} ({d:.2e} m, reference's own {:.1e} m); effort {} vs {effort} ({de:.1e} relative; noiseless {})",
            s.shot.y_final,
            (fine - coarse).abs(),
            s.effort,
            plain.effort
        );
        assert!((fine - coarse).abs() < 1e-9);
        assert!(d <= 1e-8, "{d:e} m");
        assert!(de <= 1e-8, "effort {de:e}");
        assert!((s.effort - plain.effort).abs() > 1e-3 * plain.effort);
        assert!(s.peak_moment != plain.peak_moment);
    }
}

// ---------------------------------------------------------------------------
// Variance.

/// y_final of the line task `T` under `cfg` with noise `n` for keys
/// `keys` (every shot must strike).
fn finals<T: Motor>(
    cfg: &TaskConfig<T>,
    n: MotorNoise,
    q: T::Vector,
    keys: std::ops::Range<u64>,
    y: impl Fn(&T::Shot) -> f64,
) -> Vec<f64> {
    let shots: Vec<_> = keys.map(|key| Keyed { q, key }).collect();
    let mut out = Vec::new();
    shoot_batch_noisy_width(cfg, &n, &shots, &mut out, Width::best());
    out.iter().map(|r| y(r.as_ref().unwrap())).collect()
}

fn var(v: &[f64]) -> f64 {
    let m = v.iter().sum::<f64>() / v.len() as f64;
    v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (v.len() - 1) as f64
}

fn scaling<T: Motor>(cfg: &TaskConfig<T>, q: T::Vector, y: impl Fn(&T::Shot) -> f64 + Copy) {
    let name = T::SPEC.name;
    let n = 300u64;
    let t0 = std::time::Instant::now();
    let plain = {
        let mut out = Vec::new();
        shoot_batch_of_width(cfg, &vec![q; n as usize], &mut out, Width::best());
        out
    };
    let t_plain = t0.elapsed();
    let t0 = std::time::Instant::now();
    let a = finals(cfg, noise(0.01, 0.0), q, 0..n, y);
    let t_noisy = t0.elapsed();
    println!(
        "{name}: {n} shots noiseless {:.1} ms, noisy {:.1} ms ({:.1}x)",
        t_plain.as_secs_f64() * 1e3,
        t_noisy.as_secs_f64() * 1e3,
        t_noisy.as_secs_f64() / t_plain.as_secs_f64()
    );
    assert!(plain.iter().all(|r| r.is_ok()));
    let b = finals(cfg, noise(0.02, 0.0), q, 0..n, y);
    let c = finals(cfg, noise(0.04, 0.0), q, 0..n, y);
    let (va, vb, vc) = (var(&a), var(&b), var(&c));
    // The same keys at every level: y(c) = y0 + c g(eps) + O(c^2), so the
    // ratios are 4 up to the goal's curvature, O(c), whatever the sample.
    println!(
        "{name}: Var(y_final) at c_sd 0.01, 0.02, 0.04: {va:.3e}, {vb:.3e}, {vc:.3e} (ratios {:.4}, {:.4})",
        vb / va,
        vc / vb
    );
    assert!(va > 0.0);
    assert!((vb / va - 4.0).abs() < 0.2 && (vc / vb - 4.0).abs() < 0.4);
    // Independent keys: the ratio of two sample variances of n = 300 has
    // sd(ln ratio) = sqrt(2/(n-1) + 2/(n-1)) = 0.116; asserted within 4 sd.
    let d = finals(cfg, noise(0.02, 0.0), q, n..2 * n, y);
    let r = var(&d) / va;
    let sd = (4.0 / (n - 1) as f64).sqrt();
    println!(
        "{name}: independent keys: ratio {r:.3} (4 within a factor {:.2})",
        (4.0 * sd).exp()
    );
    assert!((r / 4.0).ln().abs() < 4.0 * sd, "{r}");
    // sigma_0 alone: the same law in sigma_0^2.
    let e = finals(cfg, noise(0.0, 0.05), q, 0..n, y);
    let f = finals(cfg, noise(0.0, 0.1), q, 0..n, y);
    let rs = var(&f) / var(&e);
    println!("{name}: Var at sigma_0 0.05, 0.1 N m: ratio {rs:.4}");
    assert!((rs - 4.0).abs() < 0.2);
}

#[test]
fn the_goals_variance_grows_as_c_sd_squared() {
    scaling(
        &TaskConfig::<LineLoaded>::default(),
        TaskVector::TABLE3,
        |s| s.y_final,
    );
    scaling(
        &TaskConfig::<LinePredictive>::default(),
        arr::<6>(&LinePredictive::default_q()),
        |s| s.shot.y_final,
    );
}

#[test]
fn the_wrapper_reads_the_shots_key_from_its_vector() {
    // Batched::values of a keyed vector are the task vector's.
    let k = Keyed {
        q: TaskVector::TABLE3,
        key: 9,
    };
    assert_eq!(
        <Noisy<LineLoaded> as Batched>::values(&k),
        &TaskVector::TABLE3.0[..]
    );
    assert_eq!(Noisy::<PlaneHybrid>::SPEC, PlaneHybrid::SPEC);
}
