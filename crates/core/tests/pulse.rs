//! A force pulse at the mallet (`airgem_core::pulse`): the SIMD lanes give
//! the one-lane bits, the shots agree with an independent integration
//! (RK4 with the pulse's generalized force written out from B(theta)),
//! and the physics: a null pulse or one after the horizon is no pulse, one
//! after the strike changes nothing, a +x push turns the strike toward +x,
//! and a forced impedance arm may end with more energy than it started
//! with (the passive bound is not the check).
//!
//! The independent integration calls nothing of the engine's dynamics,
//! plan, integrator, event search or impact.

mod common;
use airgem_core::batch::{shoot_batch_of_width, Batched, Width};
use airgem_core::error::ShotError;
use airgem_core::gem::jacobian;
use airgem_core::goal::{shoot, TaskConfig};
use airgem_core::model::ModelKind;
use airgem_core::pulse::Pulse;
use airgem_core::task::loaded;
use airgem_core::task::{
    Goal, LineHybrid, LineLoaded, LinePredictive, PlaneHybrid, PlaneLoaded, PlanePredictive, Task,
    TaskVector,
};
use common::{lagrangian, quintic};

// ---------------------------------------------------------------------------
// The independent model.

/// [th1, w1, th2, w2].
type State = [f64; 4];

#[derive(Clone, Copy)]
enum Law<'a> {
    /// kappa_o, c_o, kappa_a, c_a, theta_o0, theta_a0.
    Impedance(&'a [f64]),
    /// The plan vector and whether the hybrid gains follow it.
    Plan(&'a [f64], bool),
}

struct Setup<'a> {
    length: f64,
    mass: f64,
    load: f64,
    initial: State,
    law: Law<'a>,
    pulse: Pulse,
    restitution: f64,
    mu_k: f64,
    gravity: f64,
    /// Plane task: r_m + r_p (None: the line task).
    reach: Option<f64>,
}

/// (M_O, M_A) of the law at t in state y; `before`: on the plan's quintic.
fn moments(s: &Setup, t: f64, y: &State, before: bool) -> (f64, f64) {
    match s.law {
        Law::Impedance(g) => (
            g[0] * (y[0] - g[4]) + g[1] * y[1],
            g[2] * (y[2] - y[0] - g[5]) + g[3] * (y[3] - y[1]),
        ),
        Law::Plan(q, hybrid) => {
            let start = [s.initial[0], s.initial[2] - s.initial[0]];
            let tf = q[4];
            let p: [[f64; 3]; 2] = std::array::from_fn(|j| {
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
            });
            let yp = [p[0][0], p[0][1], p[0][0] + p[1][0], p[0][1] + p[1][1]];
            let a = [p[0][2], p[0][2] + p[1][2]];
            // The internal model is the rods without the load.
            let (mm, c) = lagrangian(s.length, s.mass, 0.0, &yp);
            let q1 = mm[0][0] * a[0] + mm[0][1] * a[1] + c[0];
            let q2 = mm[1][0] * a[0] + mm[1][1] * a[1] + c[1];
            let (mut mo, mut ma) = (-q1 - q2, -q2);
            if hybrid {
                let g = &q[5..9];
                mo += g[0] * (y[0] - p[0][0]) + g[1] * (y[1] - p[0][1]);
                ma += g[2] * ((y[2] - y[0]) - p[1][0]) + g[3] * ((y[3] - y[1]) - p[1][1]);
            }
            (mo, ma)
        }
    }
}

/// y' with the pulse's force `f` on B: dB/dth1 = L (cos th1, -sin th1),
/// dB/dth2 = L (cos th2, -sin th2), Q_F,i = F . dB/dth_i.
fn rhs(s: &Setup, t: f64, y: &State, before: bool, f: [f64; 2]) -> State {
    let (mo, ma) = moments(s, t, y, before);
    let l = s.length;
    let qf = [
        l * (y[0].cos() * f[0] - y[0].sin() * f[1]),
        l * (y[2].cos() * f[0] - y[2].sin() * f[1]),
    ];
    let (mm, c) = lagrangian(s.length, s.mass, s.load, y);
    let b = [-mo + ma - c[0] + qf[0], -ma - c[1] + qf[1]];
    let det = mm[0][0] * mm[1][1] - mm[0][1] * mm[1][0];
    [
        y[1],
        (mm[1][1] * b[0] - mm[0][1] * b[1]) / det,
        y[3],
        (mm[0][0] * b[1] - mm[1][0] * b[0]) / det,
    ]
}

fn rk4(s: &Setup, t: f64, y: &State, h: f64, before: bool, f: [f64; 2]) -> State {
    let add = |a: &State, k: &State, c: f64| -> State { std::array::from_fn(|i| a[i] + c * k[i]) };
    let k1 = rhs(s, t, y, before, f);
    let k2 = rhs(s, t + h / 2.0, &add(y, &k1, h / 2.0), before, f);
    let k3 = rhs(s, t + h / 2.0, &add(y, &k2, h / 2.0), before, f);
    let k4 = rhs(s, t + h, &add(y, &k3, h), before, f);
    std::array::from_fn(|i| y[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]))
}

fn mallet(s: &Setup, y: &State) -> ([f64; 2], [f64; 2]) {
    let l = s.length;
    (
        [l * (y[0].sin() + y[2].sin()), l * (y[0].cos() + y[2].cos())],
        [
            l * (y[0].cos() * y[1] + y[2].cos() * y[3]),
            -l * (y[0].sin() * y[1] + y[2].sin() * y[3]),
        ],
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

/// The independent shot's goal (y_final, or the rest point) with RK4 of
/// step about `h`, landing exactly on the plan's end and the pulse's onset
/// and end, the strike by bisection on the last step's length.
fn independent(s: &Setup, puck: &[f64], h: f64) -> Vec<f64> {
    let tf = match s.law {
        Law::Plan(q, _) => q[4],
        Law::Impedance(_) => f64::INFINITY,
    };
    let mut cuts = vec![tf, s.pulse.onset, s.pulse.onset + s.pulse.duration];
    cuts.retain(|c| c.is_finite() && *c > 0.0);
    cuts.sort_by(f64::total_cmp);
    let (mut t, mut y) = (0.0, s.initial);
    let mut seg = 0;
    let (_, y_hit) = loop {
        let seg_end = cuts.get(seg).copied().unwrap_or(f64::INFINITY);
        let before = t < tf;
        let on = s.pulse.onset <= t && t < s.pulse.onset + s.pulse.duration;
        let f = if on { s.pulse.force } else { [0.0, 0.0] };
        let (step, lands) = if seg_end.is_finite() {
            let n = ((seg_end - t) / h).ceil().max(1.0);
            let hs = (seg_end - t) / n;
            (hs, t + 1.5 * hs >= seg_end)
        } else {
            (h, false)
        };
        let next = rk4(s, t, &y, step, before, f);
        if gap(s, puck, &next) <= 0.0 {
            let (mut lo, mut hi) = (0.0, step);
            for _ in 0..200 {
                let mid = 0.5 * (lo + hi);
                if mid <= lo || mid >= hi {
                    break;
                }
                if gap(s, puck, &rk4(s, t, &y, mid, before, f)) > 0.0 {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            let x = 0.5 * (lo + hi);
            break (t + x, rk4(s, t, &y, x, before, f));
        }
        if lands {
            t = seg_end;
            seg += 1;
        } else {
            t += step;
        }
        y = next;
        assert!(t < 5.0, "no strike");
    };
    let (b, vb) = mallet(s, &y_hit);
    match s.reach {
        None => {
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
            let dvn = (1.0 + s.restitution) * vn;
            let dist = dvn * dvn / (2.0 * s.mu_k * s.gravity);
            vec![puck[0] + dist * n[0], puck[1] + dist * n[1]]
        }
    }
}

fn setup<'a, T: Task>(cfg: &TaskConfig<T>, load: f64, law: Law<'a>, pulse: Pulse) -> Setup<'a> {
    let p = &cfg.problem;
    let d = airgem_core::task::Plane::default();
    let plane = T::SPEC.goals.len() == 2;
    Setup {
        length: p.arm.length,
        mass: p.arm.mass,
        load,
        initial: p.initial,
        law,
        pulse,
        restitution: p.puck.restitution,
        mu_k: p.puck.friction,
        gravity: p.puck.gravity,
        reach: plane.then_some(d.mallet_radius + d.puck_radius),
    }
}

fn tight<T: Task>(mut cfg: TaskConfig<T>) -> TaskConfig<T> {
    cfg.solver.ode.rtol = 1e-12;
    cfg.solver.ode.atol = 1e-12;
    cfg
}

fn arr<const N: usize>(q: &[f64]) -> [f64; N] {
    q.try_into().unwrap()
}

fn bits<R: std::fmt::Debug>(r: &Result<R, ShotError>) -> String {
    match r {
        Ok(s) => format!("Ok {s:?}"),
        Err(e) => format!("Err {e:?}"),
    }
}

/// A pulse from `a` to `b` of the unpulsed strike time `t_s`.
fn pulse_of(force: [f64; 2], t_s: f64, a: f64, b: f64) -> Pulse {
    Pulse {
        force,
        onset: a * t_s,
        duration: (b - a) * t_s,
    }
}

// ---------------------------------------------------------------------------
// Agreement with the independent integration.

#[test]
fn pulsed_shots_agree_with_an_independent_integration() {
    // Impedance line (with and without a load at the mallet).
    for load in [0.0, 0.2] {
        let q = TaskVector::TABLE3;
        let mut cfg = tight(TaskConfig::<LineLoaded>::default());
        cfg.problem.task.load = load;
        let t_s = LineLoaded::shoot(&q, &cfg).unwrap().strike_time;
        let pulse = pulse_of([6.0, -4.0], t_s, 0.2, 0.6);
        cfg.problem.task.pulse = Some(pulse);
        let engine = LineLoaded::shoot(&q, &cfg).unwrap();
        let s = setup(&cfg, load, Law::Impedance(&q.0[..6]), pulse);
        let fine = independent(&s, &q.0[6..], 2e-5);
        let coarse = independent(&s, &q.0[6..], 4e-5);
        let unpulsed = LineLoaded::shoot(&q, &{
            let mut c = cfg;
            c.problem.task.pulse = None;
            c
        })
        .unwrap();
        let d = (engine.y_final - fine[0]).abs();
        println!(
            "impedance line, load {load}: {} vs {} ({d:.2e} m; the pulse moved it {:.3e} m; reference's own {:.1e} m)",
            engine.y_final,
            fine[0],
            engine.y_final - unpulsed.y_final,
            (fine[0] - coarse[0]).abs()
        );
        assert!((fine[0] - coarse[0]).abs() < 1e-9);
        assert!((engine.y_final - unpulsed.y_final).abs() > 1e-3);
        assert!(d <= 1e-8, "{d:e} m");
    }
    // Predictive line: the pulse spans the plan's end t_f.
    {
        let q = arr::<6>(&LinePredictive::default_q());
        let mut cfg = tight(TaskConfig::<LinePredictive>::default());
        let t_s = LinePredictive::shoot(&q, &cfg).unwrap().shot.strike_time;
        let pulse = pulse_of([-5.0, 3.0], t_s, 0.5, 0.95);
        assert!(pulse.onset < q[4] && q[4] < pulse.onset + pulse.duration);
        cfg.problem.task.pulse = Some(pulse);
        let engine = LinePredictive::shoot(&q, &cfg).unwrap();
        let s = setup(&cfg, 0.0, Law::Plan(&q, false), pulse);
        let fine = independent(&s, &q[5..], 2e-5);
        let coarse = independent(&s, &q[5..], 4e-5);
        let d = (engine.shot.y_final - fine[0]).abs();
        println!(
            "predictive line: {} vs {} ({d:.2e} m; reference's own {:.1e} m)",
            engine.shot.y_final,
            fine[0],
            (fine[0] - coarse[0]).abs()
        );
        assert!((fine[0] - coarse[0]).abs() < 1e-9);
        assert!(d <= 1e-8, "{d:e} m");
    }
    // Hybrid plane with a hidden load.
    {
        let q = arr::<11>(&PlaneHybrid::default_q());
        let mut cfg = tight(TaskConfig::<PlaneHybrid>::default());
        cfg.problem.task.load = 0.03;
        let t_s = PlaneHybrid::shoot(&q, &cfg).unwrap().shot.contact_time;
        let pulse = pulse_of([3.0, 4.0], t_s, 0.3, 0.7);
        cfg.problem.task.pulse = Some(pulse);
        let engine = PlaneHybrid::shoot(&q, &cfg).unwrap();
        let s = setup(&cfg, 0.03, Law::Plan(&q, true), pulse);
        let fine = independent(&s, &q[9..], 2e-5);
        let coarse = independent(&s, &q[9..], 4e-5);
        let r = engine.shot.rest;
        let d = (r[0] - fine[0]).abs().max((r[1] - fine[1]).abs());
        let own = (fine[0] - coarse[0]).abs().max((fine[1] - coarse[1]).abs());
        println!("hybrid plane: {r:?} vs {fine:?} ({d:.2e} m; reference's own {own:.1e} m)");
        assert!(own < 1e-9);
        assert!(d <= 1e-8, "{d:e} m");
    }
}

// ---------------------------------------------------------------------------
// Lanes.

fn impedance_vectors(q0: &[f64]) -> Vec<Vec<f64>> {
    (0..19)
        .map(|k| {
            let u = k as f64 / 18.0;
            let mut q = q0.to_vec();
            q[0] *= 0.85 + 0.3 * u;
            q[2] *= 1.1 - 0.2 * u;
            q[4] += 0.05 * (u - 0.5);
            q
        })
        .collect()
}

fn plan_vectors(q0: &[f64]) -> Vec<Vec<f64>> {
    let mut out: Vec<Vec<f64>> = (0..19)
        .map(|k| {
            let u = k as f64 / 18.0;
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

fn lanes_agree<T, const N: usize>(
    cfg: &TaskConfig<T>,
    qs: &[Vec<f64>],
    one: impl Fn(&[f64; N], &TaskConfig<T>) -> String,
    wrap: impl Fn([f64; N]) -> T::Vector,
) where
    T: Batched,
{
    let vs: Vec<T::Vector> = qs.iter().map(|q| wrap(arr(q))).collect();
    let scalar: Vec<String> = qs.iter().map(|q| one(&arr(q), cfg)).collect();
    let ok = scalar.iter().filter(|s| s.starts_with("Ok")).count();
    assert!(ok >= qs.len() - 2, "{}: {ok} ok", T::SPEC.name);
    for w in Width::available() {
        let mut out = Vec::new();
        shoot_batch_of_width(cfg, &vs, &mut out, w);
        for (i, r) in out.iter().enumerate() {
            assert_eq!(
                bits(r),
                scalar[i],
                "{} {}: shot {i}",
                T::SPEC.name,
                w.name()
            );
        }
    }
}

#[test]
fn simd_lanes_with_a_pulse_are_bit_identical_to_the_scalar_path() {
    let pulse = Pulse {
        force: [4.0, -2.5],
        onset: 0.05,
        duration: 0.08,
    };
    for load in [0.0, 0.2] {
        let mut c = TaskConfig::<LineLoaded>::default();
        c.problem.task = loaded::WithLoad {
            load,
            pulse: Some(pulse),
            ..Default::default()
        };
        let qs = impedance_vectors(&TaskVector::TABLE3.0);
        lanes_agree::<LineLoaded, 7>(
            &c,
            &qs,
            |q, c| bits(&LineLoaded::shoot(&TaskVector(*q), c)),
            TaskVector,
        );
        let mut c = TaskConfig::<PlaneLoaded>::default();
        c.problem.task.load = load;
        c.problem.task.pulse = Some(pulse);
        let qs = impedance_vectors(&PlaneLoaded::default_q());
        lanes_agree::<PlaneLoaded, 8>(&c, &qs, |q, c| bits(&PlaneLoaded::shoot(q, c)), |q| q);
    }
    macro_rules! driven {
        ($t:ty, $n:expr) => {{
            let mut c = TaskConfig::<$t>::default();
            c.problem.task.load = 0.25;
            c.problem.task.pulse = Some(pulse);
            let qs = plan_vectors(&<$t>::default_q());
            lanes_agree::<$t, $n>(&c, &qs, |q, c| bits(&<$t>::shoot(q, c)), |q| q);
        }};
    }
    driven!(LinePredictive, 6);
    driven!(LineHybrid, 10);
    driven!(PlanePredictive, 7);
    driven!(PlaneHybrid, 11);
}

// ---------------------------------------------------------------------------
// Physics.

#[test]
fn a_null_pulse_or_one_after_the_horizon_is_no_pulse_bit_for_bit() {
    let q = TaskVector::TABLE3;
    let base = TaskConfig::<LineLoaded>::default();
    let plain = bits(&shoot(&q, &TaskConfig::default()));
    assert_eq!(bits(&LineLoaded::shoot(&q, &base)), plain);
    let horizon = base.problem.horizon;
    for pulse in [
        Pulse {
            force: [0.0, 0.0],
            onset: 0.05,
            duration: 0.1,
        },
        Pulse {
            force: [5.0, 1.0],
            onset: 0.05,
            duration: 0.0,
        },
        Pulse {
            force: [5.0, 1.0],
            onset: horizon,
            duration: 1.0,
        },
    ] {
        let mut c = base;
        c.problem.task.pulse = Some(pulse);
        assert_eq!(bits(&LineLoaded::shoot(&q, &c)), plain, "{pulse:?}");
        let mut d = TaskConfig::<LineHybrid>::default();
        let qd = arr::<10>(&LineHybrid::default_q());
        let none = bits(&LineHybrid::shoot(&qd, &d));
        d.problem.task.pulse = Some(pulse);
        assert_eq!(bits(&LineHybrid::shoot(&qd, &d)), none, "{pulse:?}");
    }
}

#[test]
fn a_pulse_after_the_strike_changes_nothing_and_a_push_turns_the_strike() {
    let q = TaskVector::TABLE3;
    let base = TaskConfig::<LineLoaded>::default();
    let s0 = LineLoaded::shoot(&q, &base).unwrap();
    // After the strike (but before the horizon): the same shot to the
    // integrator's tolerance (its last step may be cut at the onset).
    let mut c = base;
    c.problem.task.pulse = Some(Pulse {
        force: [50.0, 50.0],
        onset: s0.strike_time * 1.01,
        duration: 0.2,
    });
    assert!(c.problem.task.pulse.unwrap().onset < c.problem.horizon);
    let s1 = LineLoaded::shoot(&q, &c).unwrap();
    let d = (s1.y_final - s0.y_final).abs();
    println!("a pulse after the strike: y_final moved {d:.1e} m");
    assert!(d < 1e-9 && (s1.strike_time - s0.strike_time).abs() < 1e-11);
    // A push toward +x during the swing turns the strike point clockwise
    // from +y (beta = atan2(x_B, y_B) grows); toward -x, the other way.
    let push = |fx: f64| {
        let mut c = base;
        c.problem.task.pulse = Some(pulse_of([fx, 0.0], s0.strike_time, 0.3, 0.8));
        LineLoaded::shoot(&q, &c).unwrap().beta
    };
    let (plus, minus) = (push(3.0), push(-3.0));
    println!("beta: no pulse {}, +x {plus}, -x {minus}", s0.beta);
    assert!(plus > s0.beta + 1e-3 && minus < s0.beta - 1e-3);
    // The same for the predictive arm.
    let qd = arr::<6>(&LinePredictive::default_q());
    let mut d = TaskConfig::<LinePredictive>::default();
    let b0 = LinePredictive::shoot(&qd, &d).unwrap().shot;
    d.problem.task.pulse = Some(pulse_of([3.0, 0.0], b0.strike_time, 0.3, 0.8));
    let b1 = LinePredictive::shoot(&qd, &d).unwrap().shot;
    assert!(b1.beta > b0.beta + 1e-3, "{} vs {}", b1.beta, b0.beta);
}

#[test]
fn a_forced_impedance_arm_may_gain_energy_and_passes_the_balance() {
    // Pushing along the mallet's motion for the whole swing gives the arm
    // more energy than its springs held: the passive bound would refuse
    // it, the forced arm's balance accepts it.
    let q = TaskVector::TABLE3;
    let base = TaskConfig::<LineLoaded>::default();
    let s0 = loaded::shoot_line_generic::<f64>(&q.0, &base).unwrap();
    let energy = |y: &[f64; 4]| {
        let law = airgem_core::goal::impedance(&q.0);
        base.problem.arm.kinetic_energy(y) + law.spring_energy(y)
    };
    let e0 = energy(&base.problem.initial);
    // Along the strike point's direction: the work of a constant force is
    // F . (B(t_s) - B(0)), B(0) = O, about |F| r_P.
    let b = base.problem.arm.mallet_position(&s0.state);
    let r = b[0].hypot(b[1]);
    let dir = [b[0] / r, b[1] / r];
    let f = 2.0 * e0 / r;
    let mut c = base;
    c.problem.task.pulse = Some(Pulse {
        force: [dir[0] * f, dir[1] * f],
        onset: 0.0,
        duration: 1.0,
    });
    let s = loaded::shoot_line_generic::<f64>(&q.0, &c).unwrap();
    let e = energy(&s.state);
    println!("forced impedance arm: E(0) = {e0} J, E(strike) = {e} J");
    assert!(e > 1.05 * e0, "{e} vs {e0}");
    // The lanes' shot is the generic one's.
    let lane = LineLoaded::shoot(&q, &c).unwrap();
    assert!((lane.y_final - s.y_final).abs() < 1e-12);
}

#[test]
fn pulses_are_checked_with_typed_errors() {
    let q = TaskVector::TABLE3;
    let ok = Pulse {
        force: [1.0, 1.0],
        onset: 0.0,
        duration: 0.1,
    };
    let cases = [
        (
            Pulse {
                force: [f64::NAN, 0.0],
                ..ok
            },
            "pulse.force_x",
        ),
        (
            Pulse {
                force: [0.0, f64::INFINITY],
                ..ok
            },
            "pulse.force_y",
        ),
        (Pulse { onset: -0.1, ..ok }, "pulse.onset"),
        (
            Pulse {
                onset: f64::NAN,
                ..ok
            },
            "pulse.onset",
        ),
        (
            Pulse {
                duration: -1.0,
                ..ok
            },
            "pulse.duration",
        ),
    ];
    for (p, field) in cases {
        let mut c = TaskConfig::<LineLoaded>::default();
        c.problem.task.pulse = Some(p);
        let e = LineLoaded::shoot(&q, &c).unwrap_err();
        assert!(
            matches!(e, ShotError::InvalidInput { field: f, .. } if f == field),
            "{e:?}"
        );
        let mut d = TaskConfig::<PlanePredictive>::default();
        d.problem.task.pulse = Some(p);
        let e = PlanePredictive::shoot(&arr(&PlanePredictive::default_q()), &d).unwrap_err();
        assert!(
            matches!(e, ShotError::InvalidInput { field: f, .. } if f == field),
            "{e:?}"
        );
        let mut out = Vec::new();
        shoot_batch_of_width(&c, &[q], &mut out, Width::best());
        assert!(matches!(out[0], Err(ShotError::InvalidInput { .. })));
    }
    let mut thesis = TaskConfig::<LineLoaded>::for_model(ModelKind::Thesis);
    thesis.problem.task.pulse = Some(ok);
    assert!(matches!(
        LineLoaded::shoot(&q, &thesis),
        Err(ShotError::Unsupported { .. })
    ));
    assert!(matches!(
        loaded::shoot_line_generic::<f64>(&q.0, &thesis),
        Err(ShotError::Unsupported { .. })
    ));
}

// ---------------------------------------------------------------------------
// Derivatives.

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

/// The dual-number Jacobian of a pulsed shot against differences (scaled
/// by the components' sizes, as `tests/schemes.rs`).
fn check_jacobian<T: Goal<N, M>, const N: usize, const M: usize>(c: &TaskConfig<T>, q: &[f64]) {
    let q: [f64; N] = arr(q);
    let j = jacobian(&q, c).unwrap();
    let typical = |v: f64| if v != 0.0 { v.abs() } else { 0.1 };
    let mut worst = 0.0f64;
    for i in 0..N {
        let d = richardson(&q, c, i, 1e-4 * typical(q[i]));
        for (k, dk) in d.iter().enumerate() {
            let row = (0..N)
                .map(|m| (j.jacobian[k][m] * typical(q[m])).powi(2))
                .sum::<f64>()
                .sqrt();
            let err = (j.jacobian[k][i] - dk).abs() * typical(q[i]) / row;
            worst = worst.max(err);
            assert!(
                err <= 1e-6,
                "{}: d{k}/dq{i} dual {} differences {dk} ({err:e})",
                T::SPEC.name,
                j.jacobian[k][i]
            );
        }
    }
    println!(
        "{} with a pulse: worst scaled Jacobian error {worst:.2e}",
        T::SPEC.name
    );
}

#[test]
fn pulsed_jacobians_agree_with_central_differences() {
    let pulse = Pulse {
        force: [4.0, -3.0],
        onset: 0.05,
        duration: 0.1,
    };
    let mut c = tight13(TaskConfig::<LineLoaded>::default());
    c.problem.task.pulse = Some(pulse);
    check_jacobian::<LineLoaded, 7, 1>(&c, &TaskVector::TABLE3.0);
    c.problem.task.load = 0.2;
    check_jacobian::<LineLoaded, 7, 1>(&c, &TaskVector::TABLE3.0);
    let mut c = tight13(TaskConfig::<PlaneLoaded>::default());
    c.problem.task.pulse = Some(pulse);
    check_jacobian::<PlaneLoaded, 8, 2>(&c, &PlaneLoaded::default_q());
    let mut c = tight13(TaskConfig::<LinePredictive>::default());
    c.problem.task.pulse = Some(pulse);
    check_jacobian::<LinePredictive, 6, 1>(&c, &LinePredictive::default_q());
    let mut c = tight13(TaskConfig::<PlaneHybrid>::default());
    c.problem.task.pulse = Some(pulse);
    check_jacobian::<PlaneHybrid, 11, 2>(&c, &PlaneHybrid::default_q());
}

fn tight13<T: Task>(mut cfg: TaskConfig<T>) -> TaskConfig<T> {
    cfg.solver.ode.rtol = 1e-13;
    cfg.solver.ode.atol = 1e-13;
    cfg
}
