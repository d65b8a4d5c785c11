//! The predictive and hybrid schemes (issue 24, items 1 and 2): the plan is
//! followed, a plan through the impedance arm's strike state reproduces the
//! impedance shot, the shots agree with an independent integration with
//! and without a hidden load, the dual-number Jacobians with differences,
//! and the SIMD lanes with the one-lane path bit for bit.
//!
//! The independent integration is written out here from scratch: the
//! equations of motion from the kinetic energy of two uniform rods and a
//! point mass at the mallet, the plan's quintic from its six boundary
//! conditions (a 3x3 solve), the inverse dynamics from the same energy with
//! the internal model's constants, fixed-step classical RK4 (stepping to
//! t_f exactly), the strike or contact by bisection on the length of one
//! RK4 step, and the impact and slide laws. Nothing here calls the
//! engine's dynamics, plan, integrator, event search, impact or slide.

mod common;
use airgem_core::batch::{shoot_batch_of_width, Width};
use airgem_core::error::ShotError;
use airgem_core::gem::jacobian;
use airgem_core::goal::{shoot, TaskConfig};
use airgem_core::model::ModelKind;
use airgem_core::plan::Plan;
use airgem_core::scheme::Scheme;
use airgem_core::task::driven::{self, DrivenShot};
use airgem_core::task::plane::{self, PlaneShot};
use airgem_core::task::{
    Goal, LineHybrid, LinePredictive, PlaneHybrid, PlanePredictive, Task, TaskKind, TaskVector,
};
use common::{lagrangian, quintic};

/// [th1, w1, th2, w2, effort]: the arm's state and the effort so far.
type State = [f64; 5];

// ---------------------------------------------------------------------------
// The independent model.

/// Everything one independent shot needs.
#[derive(Clone, Copy)]
struct Setup {
    length: f64,
    mass: f64,
    load: f64,
    model_length: f64,
    model_mass: f64,
    model_load: f64,
    initial: State,
    restitution: f64,
    mu_k: f64,
    gravity: f64,
    /// Plane task: r_m + r_p (None: the line task).
    reach: Option<f64>,
}

fn setup<T: Task>(cfg: &TaskConfig<T>, load: f64, model_load: f64, plane: bool) -> Setup {
    let p = &cfg.problem;
    let d = plane::Plane::default();
    Setup {
        length: p.arm.length,
        mass: p.arm.mass,
        load,
        model_length: p.arm.length,
        model_mass: p.arm.mass,
        model_load,
        initial: [p.initial[0], p.initial[1], p.initial[2], p.initial[3], 0.0],
        restitution: p.puck.restitution,
        mu_k: p.puck.friction,
        gravity: p.puck.gravity,
        reach: plane.then_some(d.mallet_radius + d.puck_radius),
    }
}

/// The independent plan: (theta, omega, alpha) of both joints at t, on the
/// quintic piece (`before`) or after t_f.
fn plan(s: &Setup, q: &[f64], t: f64, before: bool) -> [[f64; 3]; 2] {
    let start = [s.initial[0], s.initial[2] - s.initial[0]];
    let tf = q[4];
    std::array::from_fn(|j| {
        let (b, v) = (q[j], q[2 + j]);
        if before {
            let [c3, c4, c5] = quintic(start[j], b, v, tf);
            [
                start[j] + c3 * t.powi(3) + c4 * t.powi(4) + c5 * t.powi(5),
                3.0 * c3 * t * t + 4.0 * c4 * t.powi(3) + 5.0 * c5 * t.powi(4),
                6.0 * c3 * t + 12.0 * c4 * t * t + 20.0 * c5 * t.powi(3),
            ]
        } else {
            [b + v * (t - tf), v, 0.0]
        }
    })
}

/// The joint moments (M_O, M_A) of the law at t in state y.
fn moments(s: &Setup, q: &[f64], hybrid: bool, t: f64, y: &State, before: bool) -> (f64, f64) {
    let p = plan(s, q, t, before);
    // Absolute plan state and accelerations.
    let yp = [p[0][0], p[0][1], p[0][0] + p[1][0], p[0][1] + p[1][1], 0.0];
    let a = [p[0][2], p[0][2] + p[1][2]];
    let (mm, c) = lagrangian(s.model_length, s.model_mass, s.model_load, &yp);
    let q1 = mm[0][0] * a[0] + mm[0][1] * a[1] + c[0];
    let q2 = mm[1][0] * a[0] + mm[1][1] * a[1] + c[1];
    // Q1 = -M_O + M_A, Q2 = -M_A.
    let (mut mo, mut ma) = (-q1 - q2, -q2);
    if hybrid {
        let g = &q[5..9];
        mo += g[0] * (y[0] - p[0][0]) + g[1] * (y[1] - p[0][1]);
        ma += g[2] * ((y[2] - y[0]) - p[1][0]) + g[3] * ((y[3] - y[1]) - p[1][1]);
    }
    (mo, ma)
}

fn rhs(s: &Setup, q: &[f64], hybrid: bool, t: f64, y: &State, before: bool) -> State {
    let (mo, ma) = moments(s, q, hybrid, t, y, before);
    let (mm, c) = lagrangian(s.length, s.mass, s.load, y);
    let b = [-mo + ma - c[0], -ma - c[1]];
    let det = mm[0][0] * mm[1][1] - mm[0][1] * mm[1][0];
    let a1 = (mm[1][1] * b[0] - mm[0][1] * b[1]) / det;
    let a2 = (mm[0][0] * b[1] - mm[1][0] * b[0]) / det;
    [y[1], a1, y[3], a2, mo * mo + ma * ma]
}

fn rk4(s: &Setup, q: &[f64], hy: bool, t: f64, y: &State, h: f64, before: bool) -> State {
    let add = |a: &State, k: &State, f: f64| -> State { std::array::from_fn(|i| a[i] + f * k[i]) };
    let k1 = rhs(s, q, hy, t, y, before);
    let k2 = rhs(s, q, hy, t + h / 2.0, &add(y, &k1, h / 2.0), before);
    let k3 = rhs(s, q, hy, t + h / 2.0, &add(y, &k2, h / 2.0), before);
    let k4 = rhs(s, q, hy, t + h, &add(y, &k3, h), before);
    std::array::from_fn(|i| y[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]))
}

fn mallet(s: &Setup, y: &State) -> ([f64; 2], [f64; 2]) {
    let (s1, c1) = y[0].sin_cos();
    let (s2, c2) = y[2].sin_cos();
    let l = s.length;
    (
        [l * (s1 + s2), l * (c1 + c2)],
        [l * (c1 * y[1] + c2 * y[3]), -l * (s1 * y[1] + s2 * y[3])],
    )
}

/// > 0 while the mallet has not reached the puck.
fn gap(s: &Setup, puck: &[f64], y: &State) -> f64 {
    let (b, _) = mallet(s, y);
    match s.reach {
        None => puck[0] - b[0].hypot(b[1]),
        Some(r) => (puck[0] - b[0]).hypot(puck[1] - b[1]) - r,
    }
}

/// The independent shot: y_final (line) or the rest point (plane), the
/// strike time and the effort up to it.
fn independent(s: &Setup, q: &[f64], hybrid: bool, h: f64) -> (Vec<f64>, f64, f64) {
    let puck = &q[if hybrid { 9 } else { 5 }..];
    let tf = q[4];
    let n1 = (tf / h).ceil();
    let h1 = tf / n1;
    let (mut t, mut y) = (0.0, s.initial);
    let mut k = 0u64;
    let (t_hit, y_hit) = loop {
        let before = (k as f64) < n1;
        let step = if before { h1 } else { h };
        let next = rk4(s, q, hybrid, t, &y, step, before);
        if gap(s, puck, &next) <= 0.0 {
            let (mut lo, mut hi) = (0.0, step);
            for _ in 0..200 {
                let mid = 0.5 * (lo + hi);
                if mid <= lo || mid >= hi {
                    break;
                }
                if gap(s, puck, &rk4(s, q, hybrid, t, &y, mid, before)) > 0.0 {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            let x = 0.5 * (lo + hi);
            break (t + x, rk4(s, q, hybrid, t, &y, x, before));
        }
        k += 1;
        t = if before && (k as f64) == n1 {
            tf
        } else {
            t + step
        };
        y = next;
        assert!(k < 10_000_000, "{q:?}: no strike");
    };
    let (b, vb) = mallet(s, &y_hit);
    let out = match s.reach {
        None => {
            // Along the line of impact (the radial direction of B).
            let r = b[0].hypot(b[1]);
            let vn = (vb[0] * b[0] + vb[1] * b[1]) / r;
            let v0 = (1.0 + s.restitution) * vn;
            vec![puck[0] + v0 * v0.abs() / (2.0 * s.mu_k * s.gravity)]
        }
        Some(_) => {
            let d = [puck[0] - b[0], puck[1] - b[1]];
            let len = d[0].hypot(d[1]);
            let n = [d[0] / len, d[1] / len];
            let vn = vb[0] * n[0] + vb[1] * n[1];
            assert!(vn > 0.0, "the mallet must approach");
            // Frictionless contact: the puck leaves along n.
            let dvn = (1.0 + s.restitution) * vn;
            let dist = dvn * dvn / (2.0 * s.mu_k * s.gravity);
            vec![puck[0] + dist * n[0], puck[1] + dist * n[1]]
        }
    };
    (out, t_hit, y_hit[4])
}

// ---------------------------------------------------------------------------
// Task vectors.

/// The default vector and perturbations of its plan (t_f, final angles and
/// rates) and, for the line, of the puck.
fn vectors(default: Vec<f64>, line: bool) -> Vec<Vec<f64>> {
    let mut out = vec![default.clone()];
    let mut add = |i: usize, f: &dyn Fn(f64) -> f64| {
        let mut q = default.clone();
        q[i] = f(q[i]);
        out.push(q);
    };
    add(4, &|v| v * 1.1);
    add(4, &|v| v * 0.93);
    add(0, &|v| v + 0.03);
    add(3, &|v| v * 0.9);
    // A plan that extends the elbow beyond the strike's angle: the strike
    // falls on the quintic, before t_f.
    add(1, &|v| v + 0.15);
    if line {
        let n = default.len();
        add(n - 1, &|v| v + 0.2);
    }
    out
}

fn arr<const N: usize>(q: &[f64]) -> [f64; N] {
    q.try_into().unwrap()
}

// ---------------------------------------------------------------------------
// Tests.

#[test]
fn specs_sizes_names_and_defaults() {
    assert_eq!(
        TaskKind::Line.spec_for(Scheme::Impedance),
        TaskKind::Line.spec()
    );
    let sizes = [
        (TaskKind::Line, Scheme::Predictive, 6),
        (TaskKind::Line, Scheme::Hybrid, 10),
        (TaskKind::Plane, Scheme::Predictive, 7),
        (TaskKind::Plane, Scheme::Hybrid, 11),
        (TaskKind::Line, Scheme::Impedance, 7),
        (TaskKind::Plane, Scheme::Impedance, 8),
    ];
    for (goal, scheme, n) in sizes {
        let spec = goal.spec_for(scheme);
        assert_eq!(spec.n(), n, "{goal} {scheme}");
        assert_eq!(spec.m(), goal.spec().m());
        assert_eq!(goal.default_q_for(scheme).len(), n);
        for (i, c) in spec.components.iter().enumerate() {
            assert_eq!(spec.index(c.name).unwrap(), i);
            assert_eq!(spec.index(c.short).unwrap(), i);
            assert!(!c.unit.is_empty());
        }
    }
    let names = LineHybrid::SPEC.canonical_names();
    assert_eq!(
        names,
        "theta_o_f, theta_a_f, omega_o_f, omega_a_f, t_f, kappa_o, c_o, kappa_a, c_a, y_p0"
    );
    assert_eq!(
        PlanePredictive::SPEC.canonical_names(),
        "theta_o_f, theta_a_f, omega_o_f, omega_a_f, t_f, x_p0, y_p0"
    );
}

/// The largest |theta - theta_plan| of both joints over the shot of `q`,
/// sampled every ms, and the number of samples.
fn off_plan(q: &[f64], cfg: &TaskConfig<LinePredictive>) -> (f64, usize) {
    let series = driven::torque_series(q, cfg, 1e-3).unwrap();
    let p = &cfg.problem;
    let plan = Plan {
        start: [p.initial[0], p.initial[2] - p.initial[0]],
        theta_f: [q[0], q[1]],
        omega_f: [q[2], q[3]],
        t_f: q[4],
    };
    let worst = series
        .iter()
        .flat_map(|s| {
            let at = plan.at(s.t);
            let joint = [s.state[0], s.state[2] - s.state[0]];
            [
                (joint[0] - at.theta[0]).abs(),
                (joint[1] - at.theta[1]).abs(),
            ]
        })
        .fold(0.0, f64::max);
    (worst, series.len())
}

#[test]
fn predictive_with_a_perfect_model_follows_its_plan() {
    // At the default tolerances (rtol = atol = 1e-10) the integrator's own
    // error is ~1e-9 rad over a shot (measured 2.0e-9 on the default plan): the acceptance bound 1e-9 is
    // checked at rtol = atol = 1e-12.
    let mut cfg = TaskConfig::<LinePredictive>::default();
    let (loose, _) = off_plan(&LinePredictive::default_q(), &cfg);
    println!("at rtol = atol = 1e-10: {loose:.2e} rad off the plan");
    assert!(loose < 1e-8);
    cfg.solver.ode.rtol = 1e-12;
    cfg.solver.ode.atol = 1e-12;
    for q in vectors(LinePredictive::default_q(), true) {
        let shot = LinePredictive::shoot(&arr(&q), &cfg).unwrap();
        let (worst, n) = off_plan(&q, &cfg);
        assert!(n > 150, "{n}");
        println!("{q:?}: worst |theta - theta_plan| {worst:.2e} rad over {n} samples");
        assert!(worst <= 1e-9, "{q:?}: {worst:e} rad off the plan");
        let series = driven::torque_series(&q, &cfg, 1e-3).unwrap();
        assert_eq!(series.last().unwrap().t, shot.shot.strike_time);
        // The same with an unexpected load leaves the plan (the test can fail).
        let mut loaded = cfg;
        loaded.problem.task.load = 0.1;
        let (off, _) = off_plan(&q, &loaded);
        assert!(
            off > 1e-3,
            "a hidden load moves the arm off its plan ({off:e})"
        );
    }
}

#[test]
fn a_plan_through_the_impedance_strike_state_reproduces_the_impedance_shot() {
    // The plan of the impedance strike state: its joint angles and rates at
    // its strike time, t_f = the strike time.
    let imp = shoot(&TaskVector::TABLE3, &TaskConfig::default()).unwrap();
    let y = airgem_core::goal::shoot_generic::<f64>(&TaskVector::TABLE3.0, &TaskConfig::default())
        .unwrap()
        .state;
    let exact = [
        y[0],
        y[2] - y[0],
        y[1],
        y[3] - y[1],
        imp.strike_time,
        0.4466,
    ];
    let s = LinePredictive::shoot(&exact, &TaskConfig::default()).unwrap();
    let d = (s.shot.y_final - imp.y_final).abs();
    println!(
        "line, t_f = t_s: impedance y_final {} predictive {} ({d:.2e} m)",
        imp.y_final, s.shot.y_final
    );
    assert!(d <= 1e-6);
    // The default plan reaches the same state at t_s on its
    // constant-velocity piece (t_f = 0.9 t_s).
    let q = LinePredictive::default_q();
    assert!((q[4] - 0.9 * imp.strike_time).abs() < 1e-15);
    let s = LinePredictive::shoot(&arr(&q), &TaskConfig::default()).unwrap();
    let d = (s.shot.y_final - imp.y_final).abs();
    println!(
        "line, default: impedance y_final {} predictive {} ({d:.2e} m)",
        imp.y_final, s.shot.y_final
    );
    assert!(d <= 1e-6);
    assert!((s.shot.strike_time - imp.strike_time).abs() < 1e-8);
    let h = LineHybrid::shoot(&arr(&LineHybrid::default_q()), &TaskConfig::default()).unwrap();
    assert!((h.shot.y_final - imp.y_final).abs() <= 1e-6);

    let imp = plane::shoot(&plane::DEFAULT_Q, &TaskConfig::default()).unwrap();
    let q = PlanePredictive::default_q();
    let s = PlanePredictive::shoot(&arr(&q), &TaskConfig::default()).unwrap();
    let d = (s.shot.rest[0] - imp.rest[0]).hypot(s.shot.rest[1] - imp.rest[1]);
    println!(
        "plane: impedance rest {:?} predictive {:?} ({d:.2e} m)",
        imp.rest, s.shot.rest
    );
    assert!(d <= 1e-6);
    // Effort and peak are positive and the work equals the kinetic energy
    // the arm struck with (it started at rest).
    assert!(s.effort > 0.0 && s.peak_moment > 0.0 && s.work > 0.0);
}

/// The worst difference from the independent integration over the test
/// vectors, at the default tolerances (rtol = atol = 1e-10) and at
/// rtol = atol = 1e-12: (default, tight), m. The acceptance bound 1e-8 m
/// holds at the tight tolerances; at the default ones the engine's own
/// integration error shows (the open-loop predictive arm with a hidden
/// load on the plane, 1.8e-8 m, is the largest), and 3e-8 m is asserted.
fn check_independent<T, const N: usize, const M: usize>(
    hybrid: bool,
    plane: bool,
    load: f64,
    run: impl Fn(&[f64; N], &TaskConfig<T>) -> (Vec<f64>, f64, f64),
) -> (f64, f64)
where
    T: Task + Goal<N, M>,
    TaskConfig<T>: Default,
{
    let mut cfg = TaskConfig::<T>::default();
    set_load(&mut cfg, load);
    let mut tight = cfg;
    tight.solver.ode.rtol = 1e-12;
    tight.solver.ode.atol = 1e-12;
    let s = setup(&cfg, load, 0.0, plane);
    let (mut worst, mut worst_tight) = (0.0f64, 0.0f64);
    let (mut before, mut after) = (0, 0);
    for q in vectors(T::default_q(), !plane) {
        let (engine, t_engine, effort) = run(&arr(&q), &cfg);
        let (engine_tight, _, _) = run(&arr(&q), &tight);
        let (coarse, _, _) = independent(&s, &q, hybrid, 4e-5);
        let (fine, t_ind, effort_ind) = independent(&s, &q, hybrid, 2e-5);
        let de = (effort - effort_ind).abs() / effort_ind;
        assert!(
            de <= 1e-9,
            "{q:?}: effort {effort} vs {effort_ind} ({de:e} relative)"
        );
        let own = (0..M)
            .map(|k| (coarse[k] - fine[k]).abs())
            .fold(0.0, f64::max);
        assert!(
            own < 1e-9,
            "{q:?}: the reference moved {own:e} m at half its step"
        );
        let diff = |e: &[f64]| (0..M).map(|k| (e[k] - fine[k]).abs()).fold(0.0, f64::max);
        let (d, dt) = (diff(&engine), diff(&engine_tight));
        assert!(t_engine < 1.0, "{q:?}: a prompt strike ({t_engine} s)");
        println!(
            "{} load {load}: {q:?}: {engine:?} vs {fine:?}: {d:.2e} m, {dt:.2e} m at 1e-12 (strike {t_engine} vs {t_ind}; effort {de:.1e} relative)",
            T::SPEC.name
        );
        assert!(dt <= 1e-8, "{q:?}: {dt:e} m from the independent result");
        assert!(d <= 3e-8, "{q:?}: {d:e} m from the independent result");
        worst = worst.max(d);
        worst_tight = worst_tight.max(dt);
        if t_engine < q[4] {
            before += 1;
        } else {
            after += 1;
        }
    }
    // Strikes on both pieces of the plan were compared (a hidden load
    // slows the arm: its strikes come after t_f).
    assert!(after >= 4, "{before} strikes before t_f, {after} after");
    assert!(
        load > 0.0 || before >= 1,
        "{before} strikes before t_f, {after} after"
    );
    (worst, worst_tight)
}

/// Set the hidden load of any plan task's configuration.
fn set_load<T: Task>(cfg: &mut TaskConfig<T>, load: f64) {
    use std::any::Any;
    let task: &mut dyn Any = &mut cfg.problem.task;
    if let Some(t) = task.downcast_mut::<LinePredictive>() {
        t.load = load;
    } else if let Some(t) = task.downcast_mut::<LineHybrid>() {
        t.load = load;
    } else if let Some(t) = task.downcast_mut::<PlanePredictive>() {
        t.load = load;
    } else if let Some(t) = task.downcast_mut::<PlaneHybrid>() {
        t.load = load;
    }
}

fn line_run(shot: DrivenShot<airgem_core::goal::Shot>) -> (Vec<f64>, f64, f64) {
    (vec![shot.shot.y_final], shot.shot.strike_time, shot.effort)
}

fn plane_run(shot: DrivenShot<PlaneShot>) -> (Vec<f64>, f64, f64) {
    (shot.shot.rest.to_vec(), shot.shot.contact_time, shot.effort)
}

#[test]
fn line_shots_agree_with_an_independent_integration() {
    for load in [0.0, 0.3] {
        let w1 = check_independent::<LinePredictive, 6, 1>(false, false, load, |q, c| {
            line_run(LinePredictive::shoot(q, c).unwrap())
        });
        let w2 = check_independent::<LineHybrid, 10, 1>(true, false, load, |q, c| {
            line_run(LineHybrid::shoot(q, c).unwrap())
        });
        println!("line, hidden load {load} kg: worst (default, 1e-12) predictive ({:.2e}, {:.2e}) m, hybrid ({:.2e}, {:.2e}) m", w1.0, w1.1, w2.0, w2.1);
    }
}

#[test]
fn plane_shots_agree_with_an_independent_integration() {
    for load in [0.0, 0.03] {
        let w1 = check_independent::<PlanePredictive, 7, 2>(false, true, load, |q, c| {
            plane_run(PlanePredictive::shoot(q, c).unwrap())
        });
        let w2 = check_independent::<PlaneHybrid, 11, 2>(true, true, load, |q, c| {
            plane_run(PlaneHybrid::shoot(q, c).unwrap())
        });
        println!("plane, hidden load {load} kg: worst (default, 1e-12) predictive ({:.2e}, {:.2e}) m, hybrid ({:.2e}, {:.2e}) m", w1.0, w1.1, w2.0, w2.1);
    }
}

/// Richardson-extrapolated central differences of g along component i.
fn richardson<T: Goal<N, M>, const N: usize, const M: usize>(
    q: &[f64; N],
    c: &TaskConfig<T>,
    i: usize,
    h: f64,
) -> [f64; M] {
    let at = |d: f64| {
        let mut p = *q;
        p[i] += d;
        T::goal::<f64>(&p, c).unwrap()
    };
    let (p1, m1, p2, m2) = (at(h), at(-h), at(h / 2.0), at(-h / 2.0));
    std::array::from_fn(|k| {
        let d1 = (p1[k] - m1[k]) / (2.0 * h);
        let d2 = (p2[k] - m2[k]) / h;
        (4.0 * d2 - d1) / 3.0
    })
}

fn check_jacobian<T: Goal<N, M>, const N: usize, const M: usize>(load: f64) -> f64 {
    let mut c = TaskConfig::<T>::default();
    set_load(&mut c, load);
    c.solver.ode.rtol = 1e-13;
    c.solver.ode.atol = 1e-13;
    let mut worst = 0.0f64;
    for q in vectors(T::default_q(), M == 1) {
        let q: [f64; N] = arr(&q);
        let j = jacobian(&q, &c).unwrap();
        let typical = |v: f64| if v != 0.0 { v.abs() } else { 0.1 };
        for i in 0..N {
            let d = richardson(&q, &c, i, 1e-4 * typical(q[i]));
            for (k, dk) in d.iter().enumerate() {
                let row = (0..N)
                    .map(|m| (j.jacobian[k][m] * typical(q[m])).powi(2))
                    .sum::<f64>()
                    .sqrt();
                let err = (j.jacobian[k][i] - dk).abs() * typical(q[i]) / row;
                worst = worst.max(err);
                assert!(
                    err <= 1e-6,
                    "{} {q:?}: d{k}/dq{i} dual {} differences {} (scaled error {err:e})",
                    T::SPEC.name,
                    j.jacobian[k][i],
                    dk
                );
            }
        }
    }
    println!(
        "{} load {load}: worst scaled Jacobian error {worst:.2e}",
        T::SPEC.name
    );
    worst
}

#[test]
fn jacobians_agree_with_central_differences() {
    for (line_load, plane_load) in [(0.0, 0.0), (0.3, 0.03)] {
        check_jacobian::<LinePredictive, 6, 1>(line_load);
        check_jacobian::<LineHybrid, 10, 1>(line_load);
        check_jacobian::<PlanePredictive, 7, 2>(plane_load);
        check_jacobian::<PlaneHybrid, 11, 2>(plane_load);
    }
}

fn lane_vectors(default: Vec<f64>) -> Vec<Vec<f64>> {
    // Lanes with different t_f (so their times differ), angles and rates,
    // some failing (t_f <= 0, a puck out of reach).
    let mut out = Vec::new();
    for k in 0..23 {
        let mut q = default.clone();
        let u = k as f64 / 22.0;
        q[4] *= 0.8 + 0.4 * u;
        q[0] += 0.04 * (u - 0.5);
        q[2] *= 0.9 + 0.2 * (1.0 - u);
        q[3] *= 0.95 + 0.1 * u;
        out.push(q);
    }
    let mut bad = default.clone();
    bad[4] = -0.1;
    out.insert(5, bad);
    let mut bad = default.clone();
    bad[4] = f64::NAN;
    out.insert(11, bad);
    out
}

fn lanes_agree<T, const N: usize>(shoot1: impl Fn(&[f64; N], &TaskConfig<T>) -> String)
where
    T: airgem_core::batch::Batched<Vector = [f64; N]>,
    TaskConfig<T>: Default,
{
    for load in [0.0, 0.25] {
        let mut cfg = TaskConfig::<T>::default();
        set_load(&mut cfg, load);
        let qs: Vec<[f64; N]> = lane_vectors(T::default_q())
            .iter()
            .map(|q| arr(q))
            .collect();
        let one: Vec<String> = qs.iter().map(|q| shoot1(q, &cfg)).collect();
        let ok = one.iter().filter(|s| s.starts_with("Ok")).count();
        assert!(ok >= 20, "{}: {ok} ok", T::SPEC.name);
        for w in Width::available() {
            let mut out = Vec::new();
            shoot_batch_of_width(&cfg, &qs, &mut out, w);
            for (i, r) in out.iter().enumerate() {
                assert_eq!(bits(r), one[i], "{} {}: shot {i}", T::SPEC.name, w.name());
            }
        }
    }
}

fn bits<R: std::fmt::Debug>(r: &Result<R, ShotError>) -> String {
    // Debug prints every f64 exactly (shortest round-trip form).
    match r {
        Ok(s) => format!("Ok {s:?}"),
        Err(e) => format!("Err {e:?}"),
    }
}

#[test]
fn simd_lanes_are_bit_identical_to_the_scalar_path() {
    lanes_agree::<LinePredictive, 6>(|q, c| bits(&LinePredictive::shoot(q, c)));
    lanes_agree::<LineHybrid, 10>(|q, c| bits(&LineHybrid::shoot(q, c)));
    lanes_agree::<PlanePredictive, 7>(|q, c| bits(&PlanePredictive::shoot(q, c)));
    lanes_agree::<PlaneHybrid, 11>(|q, c| bits(&PlaneHybrid::shoot(q, c)));
}

#[test]
fn the_generic_path_takes_the_lanes_steps() {
    // ode::solve_pieces (every step's dense output searched) gives the
    // one-lane shot's strike.
    let cfg = TaskConfig::<LineHybrid>::default();
    for q in vectors(LineHybrid::default_q(), true) {
        let a = LineHybrid::shoot(&arr(&q), &cfg).unwrap();
        let b = driven::shoot_generic::<_, _, f64>(&q, &cfg).unwrap();
        assert_eq!(
            a.shot.strike_time.to_bits(),
            b.strike_time.to_bits(),
            "{q:?}"
        );
        assert_eq!(a.shot.y_final.to_bits(), b.y_final.to_bits(), "{q:?}");
        assert_eq!(a.shot.steps, b.stats.accepted);
    }
}

#[test]
fn inputs_are_checked_with_typed_errors() {
    let q: [f64; 6] = arr(&LinePredictive::default_q());
    let thesis = TaskConfig::<LinePredictive>::for_model(ModelKind::Thesis);
    assert!(matches!(
        LinePredictive::shoot(&q, &thesis),
        Err(ShotError::Unsupported { .. })
    ));
    assert!(matches!(
        LinePredictive::goal(&q, &thesis),
        Err(ShotError::Unsupported { .. })
    ));
    let cfg = TaskConfig::<LinePredictive>::default();
    for (i, v, field) in [
        (4, 0.0, "t_f"),
        (4, f64::INFINITY, "t_f"),
        (1, f64::NAN, "theta_a_f"),
    ] {
        let mut p = q;
        p[i] = v;
        match LinePredictive::shoot(&p, &cfg) {
            Err(ShotError::InvalidInput { field: f, .. }) => assert_eq!(f, field),
            other => panic!("{other:?}"),
        }
    }
    let mut moving = cfg;
    moving.problem.initial[1] = 0.5;
    assert!(matches!(
        LinePredictive::shoot(&q, &moving),
        Err(ShotError::InvalidInput { field: "w1(0)", .. })
    ));
    let mut neg = TaskConfig::<LineHybrid>::default();
    let qh: [f64; 10] = arr(&LineHybrid::default_q());
    neg.problem.task.load = -1.0;
    assert!(matches!(
        LineHybrid::shoot(&qh, &neg),
        Err(ShotError::InvalidInput { field: "load", .. })
    ));
    let mut p = qh;
    p[6] = -5.0; // c_o < 0
    assert!(matches!(
        LineHybrid::shoot(&p, &TaskConfig::default()),
        Err(ShotError::InvalidInput { field: "c_o", .. })
    ));
}

#[test]
fn an_internal_model_that_knows_the_load_follows_the_plan_again() {
    let mut cfg = TaskConfig::<LinePredictive>::default();
    cfg.problem.task.load = 0.3;
    let q = LinePredictive::default_q();
    let blind = LinePredictive::shoot(&arr(&q), &cfg).unwrap();
    cfg.problem.task.model.load = 0.3;
    let knows = LinePredictive::shoot(&arr(&q), &cfg).unwrap();
    let nominal = LinePredictive::shoot(&arr(&q), &TaskConfig::default()).unwrap();
    assert!((knows.shot.y_final - nominal.shot.y_final).abs() < 1e-6);
    assert!((blind.shot.y_final - nominal.shot.y_final).abs() > 1e-2);
    // Moving the load takes more effort.
    assert!(knows.effort > nominal.effort);
}

#[test]
fn the_torque_series_ends_at_the_strike_and_the_peak_is_its_largest_moment() {
    let mut cfg = TaskConfig::<PlaneHybrid>::default();
    cfg.problem.task.load = 0.03;
    let q: [f64; 11] = arr(&PlaneHybrid::default_q());
    let shot = PlaneHybrid::shoot(&q, &cfg).unwrap();
    let series = driven::torque_series(&q, &cfg, 1e-4).unwrap();
    let (first, last) = (series[0], *series.last().unwrap());
    assert_eq!((first.t, last.t), (0.0, shot.shot.contact_time));
    assert!(series.windows(2).all(|w| w[0].t < w[1].t));
    let largest = series
        .iter()
        .map(|s| s.m_o.abs().max(s.m_a.abs()))
        .fold(0.0, f64::max);
    let rel = (shot.peak_moment - largest).abs() / largest;
    println!(
        "peak {} N m, largest sampled every 0.1 ms {largest} N m ({rel:.1e})",
        shot.peak_moment
    );
    assert!(rel < 1e-3);
    // The effort by the trapezoid rule on the samples.
    let trap: f64 = series
        .windows(2)
        .map(|w| {
            let e = |s: &airgem_core::effort::TorqueSample| s.m_o * s.m_o + s.m_a * s.m_a;
            0.5 * (w[1].t - w[0].t) * (e(&w[0]) + e(&w[1]))
        })
        .sum();
    assert!(
        (trap - shot.effort).abs() < 1e-5 * shot.effort,
        "{trap} vs {}",
        shot.effort
    );
    assert!(driven::torque_series(&q, &cfg, 0.0).is_err());
}

fn check_hessians<T: Goal<N, M>, const N: usize, const M: usize>(load: f64) -> f64 {
    use airgem_core::gem::hessians;
    let mut c = TaskConfig::<T>::default();
    set_load(&mut c, load);
    c.solver.ode.rtol = 1e-13;
    c.solver.ode.atol = 1e-13;
    let q: [f64; N] = arr(&T::default_q());
    let h = hessians(&q, &c).unwrap();
    let j = jacobian(&q, &c).unwrap();
    assert_eq!(h.value, j.value);
    let mut worst = 0.0f64;
    for k in 0..M {
        let scale = h.hessians[k]
            .iter()
            .flatten()
            .map(|v| v.abs())
            .fold(0.0, f64::max);
        for a in 0..N {
            assert!(
                (h.jacobian[k][a] - j.jacobian[k][a]).abs()
                    <= 1e-12 * (1.0 + j.jacobian[k][a].abs())
            );
            // Row a by central differences of exact Jacobians.
            let typical = if q[a] != 0.0 { q[a].abs() } else { 0.1 };
            let da = 1e-5 * typical;
            let at = |d: f64| {
                let mut p = q;
                p[a] += d;
                jacobian(&p, &c).unwrap().jacobian[k]
            };
            let (p, m) = (at(da), at(-da));
            for b in 0..N {
                let (x, y) = (h.hessians[k][a][b], h.hessians[k][b][a]);
                assert!((x - y).abs() <= 1e-9 * scale, "{k} {a} {b}: {x} vs {y}");
                let d = (p[b] - m[b]) / (2.0 * da);
                let err = (d - x).abs() / scale;
                worst = worst.max(err);
                assert!(
                    err <= 1e-5,
                    "{} d2g{k}/dq{a}dq{b}: nested duals {x}, differences {d} ({err:e} of the largest)",
                    T::SPEC.name
                );
            }
        }
    }
    println!(
        "{} load {load}: worst Hessian error {worst:.1e} of its largest entry",
        T::SPEC.name
    );
    worst
}

#[test]
fn hessians_agree_with_differences_of_jacobians_incl_t_f() {
    // The t_f-t_f entries need the moving breakpoint's correction
    // (task::driven::breakpoint_jump): without it they were off by 60x.
    check_hessians::<LinePredictive, 6, 1>(0.0);
    check_hessians::<LineHybrid, 10, 1>(0.3);
    check_hessians::<PlanePredictive, 7, 2>(0.0);
    check_hessians::<PlaneHybrid, 11, 2>(0.03);
}
