//! Physics acceptance tests of the arm dynamics (README, "The two models").
//!
//! Every expectation here is computed independently of the model code:
//! the equilibrium from the spring rest angles, energy and angular momentum
//! from rod integrals, the dissipated power from the damper law, symmetry
//! images by hand, and a second, independently derived set of equations of
//! motion (Lagrangian in relative coordinates, own fixed-step RK4).
//!
//! Conventions: state `[th1, w1, th2, w2]`, absolute angles clockwise from +y,
//! B = L (sin th1 + sin th2, cos th1 + cos th2).

use airgem_core::arm::{Arm, State, TABLE1_INITIAL};
use airgem_core::model::ModelKind;
use airgem_core::ode::Dop853;
use airgem_core::torque::{Impedance, TorqueLaw, ZeroTorque};
use airgem_core::trajectory::{sample, Sample};
use std::f64::consts::{FRAC_PI_2, PI, TAU};

mod common;
use common::*;

/// Table 3's impedance (q* without y_P0).
const TABLE3: Impedance<f64> = Impedance {
    kappa_o: 10.0,
    c_o: 5.0,
    kappa_a: 10.0,
    c_a: 5.0,
    theta_o0: 0.7227,
    theta_a0: -1.4454,
};

const MODELS: [ModelKind; 2] = [ModelKind::Lagrange, ModelKind::Thesis];

fn run<T: TorqueLaw<f64>>(
    model: ModelKind,
    arm: Arm,
    law: &T,
    initial: State<f64>,
    t_end: f64,
    dt: f64,
    solver: &Dop853,
) -> Vec<Sample> {
    let out = sample(model, arm, law, initial, t_end, dt, solver).expect("integration failed");
    let n = (t_end / dt).round() as usize + 1;
    assert_eq!(out.len(), n, "sample count");
    out
}

/// Kinetic plus spring energy, J.
fn total_energy(arm: &Arm, law: &Impedance<f64>, y: &State<f64>) -> f64 {
    arm.kinetic_energy(y) + law.spring_energy(y)
}

fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

// ---------------------------------------------------------------------------
// Independent kinematics: rod integrals by Simpson's rule (exact here, the
// integrands are quadratic in the arc length).
// ---------------------------------------------------------------------------

/// (kinetic energy, angular momentum about O along d th/dt) by integrating
/// dm = m/L ds along both rods.
fn rod_integrals(arm: &Arm, y: &State<f64>) -> (f64, f64) {
    let (l, rho) = (arm.length, arm.mass / arm.length);
    let [th1, w1, th2, w2] = *y;
    let u = |th: f64| [th.sin(), th.cos()];
    let du = |th: f64, w: f64| [w * th.cos(), -w * th.sin()];
    let a = [l * u(th1)[0], l * u(th1)[1]];
    let va = [l * du(th1, w1)[0], l * du(th1, w1)[1]];
    // Point at arc length s on link 1 and link 2: position and velocity.
    let point = |link: usize, s: f64| -> ([f64; 2], [f64; 2]) {
        if link == 1 {
            (
                [s * u(th1)[0], s * u(th1)[1]],
                [s * du(th1, w1)[0], s * du(th1, w1)[1]],
            )
        } else {
            (
                [a[0] + s * u(th2)[0], a[1] + s * u(th2)[1]],
                [va[0] + s * du(th2, w2)[0], va[1] + s * du(th2, w2)[1]],
            )
        }
    };
    let mut ke = 0.0;
    let mut lz = 0.0;
    for link in [1, 2] {
        for (s, wgt) in [(0.0, 1.0), (0.5 * l, 4.0), (l, 1.0)] {
            let (p, v) = point(link, s);
            let wq = wgt * l / 6.0 * rho;
            ke += wq * 0.5 * (v[0] * v[0] + v[1] * v[1]);
            // Clockwise-positive moment of momentum: -(x vy - y vx).
            lz += wq * -(p[0] * v[1] - p[1] * v[0]);
        }
    }
    (ke, lz)
}

#[test]
fn energy_and_momentum_formulas_match_rod_integrals() {
    let mut rng = SplitMix64(0x0A11_6E11);
    for arm in [
        Arm::default(),
        Arm {
            length: 0.7,
            mass: 1.8,
        },
    ] {
        for _ in 0..20 {
            let y = [
                rng.uniform(-4.0, 4.0),
                rng.uniform(-10.0, 10.0),
                rng.uniform(-4.0, 4.0),
                rng.uniform(-10.0, 10.0),
            ];
            let (ke, lz) = rod_integrals(&arm, &y);
            let scale = 1.0 + ke.abs();
            assert!(
                (arm.kinetic_energy(&y) - ke).abs() < 1e-12 * scale,
                "kinetic energy {} vs rod integral {ke} at {y:?}",
                arm.kinetic_energy(&y)
            );
            assert!(
                (arm.angular_momentum(&y) - lz).abs() < 1e-12 * (1.0 + lz.abs()),
                "angular momentum {} vs rod integral {lz} at {y:?}",
                arm.angular_momentum(&y)
            );
            // Mallet velocity = chain rule of the mallet position (central
            // difference along the velocity direction in angle space).
            let h = 1e-5;
            let plus = arm.mallet_position(&[y[0] + h * y[1], 0.0, y[2] + h * y[3], 0.0]);
            let minus = arm.mallet_position(&[y[0] - h * y[1], 0.0, y[2] - h * y[3], 0.0]);
            let v = arm.mallet_velocity(&y);
            for i in 0..2 {
                let fd = (plus[i] - minus[i]) / (2.0 * h);
                assert!((v[i] - fd).abs() < 1e-6 * (1.0 + fd.abs()), "v_B[{i}]");
            }
            // Geometry of B and |r_B|^2.
            let b = arm.mallet_position(&y);
            let l = arm.length;
            let expect = [l * (y[0].sin() + y[2].sin()), l * (y[0].cos() + y[2].cos())];
            assert!(max_abs_diff(&b, &expect) < 1e-14);
            assert!((arm.reach_sq(&y) - (b[0] * b[0] + b[1] * b[1])).abs() < 1e-13);
        }
    }
}

#[test]
fn spring_energy_formula() {
    let law = Impedance {
        kappa_o: 3.0,
        c_o: 1.0,
        kappa_a: 7.0,
        c_a: 2.0,
        theta_o0: 0.4,
        theta_a0: -1.1,
    };
    let y = [1.0, 5.0, -0.5, -3.0];
    let expect = 0.5 * 3.0 * 0.6f64.powi(2) + 0.5 * 7.0 * (-1.5f64 + 1.1).powi(2);
    assert!((law.spring_energy(&y) - expect).abs() < 1e-15);
    let (mo, ma) = law.moments(0.0, &y);
    assert!((mo - (3.0 * 0.6 + 1.0 * 5.0)).abs() < 1e-15);
    assert!((ma - (7.0 * (-1.5 + 1.1) + 2.0 * (-8.0))).abs() < 1e-14);
}

// ---------------------------------------------------------------------------
// 1. Equilibrium
// ---------------------------------------------------------------------------

fn assert_settled(
    arm: Arm,
    law: &Impedance<f64>,
    initial: State<f64>,
    t_end: f64,
    what: &str,
) -> f64 {
    let s = run(
        ModelKind::Lagrange,
        arm,
        law,
        initial,
        t_end,
        t_end,
        &Dop853::default(),
    );
    let last = s.last().unwrap();
    assert_eq!(last.t, t_end);
    let y = last.state;
    let errs = [
        y[0] - law.theta_o0,
        y[1],
        y[2] - (law.theta_o0 + law.theta_a0),
        y[3],
    ];
    let worst = errs.iter().map(|e| e.abs()).fold(0.0, f64::max);
    eprintln!("{what}: state {y:?}, worst deviation from rest {worst:.3e}");
    assert!(
        worst < 1e-8,
        "{what}: not at rest at th1 = thO0, th2 = thO0 + thA0 after {t_end} s: deviations {errs:?}"
    );
    worst
}

#[test]
fn lagrange_settles_at_spring_rest_angles_table3() {
    assert_settled(
        Arm::default(),
        &TABLE3,
        TABLE1_INITIAL,
        30.0,
        "Table 3 from Table 1",
    );
}

#[test]
fn lagrange_settles_at_spring_rest_angles_random() {
    let mut rng = SplitMix64(20_240_601);
    for case in 0..8 {
        let law = Impedance {
            kappa_o: rng.uniform(5.0, 20.0),
            c_o: rng.uniform(3.0, 8.0),
            kappa_a: rng.uniform(5.0, 20.0),
            c_a: rng.uniform(3.0, 8.0),
            theta_o0: rng.uniform(-3.0, 3.0),
            theta_a0: rng.uniform(-2.8, 2.8),
        };
        let initial = if case % 2 == 0 {
            TABLE1_INITIAL
        } else {
            [
                rng.uniform(-3.0, 3.0),
                rng.uniform(-5.0, 5.0),
                rng.uniform(-3.0, 3.0),
                rng.uniform(-5.0, 5.0),
            ]
        };
        let arm = if case < 4 {
            Arm::default()
        } else {
            Arm {
                length: rng.uniform(0.5, 1.5),
                mass: rng.uniform(0.5, 2.0),
            }
        };
        assert_settled(
            arm,
            &law,
            initial,
            30.0,
            &format!("case {case} {law:?} {arm:?}"),
        );
    }
}

// ---------------------------------------------------------------------------
// 2. Energy with and without damping
// ---------------------------------------------------------------------------

#[test]
fn damped_energy_is_non_increasing() {
    let arm = Arm::default();
    let other = Impedance {
        kappa_o: 15.0,
        c_o: 2.0,
        kappa_a: 4.0,
        c_a: 7.0,
        theta_o0: -0.6,
        theta_a0: 2.0,
    };
    for (law, initial) in [(TABLE3, TABLE1_INITIAL), (other, [0.3, 4.0, 2.5, -6.0])] {
        let s = run(
            ModelKind::Lagrange,
            arm,
            &law,
            initial,
            5.0,
            1e-3,
            &Dop853::default(),
        );
        let e: Vec<f64> = s
            .iter()
            .map(|p| total_energy(&arm, &law, &p.state))
            .collect();
        let e0 = e[0];
        let worst_rise = e
            .windows(2)
            .map(|w| (w[1] - w[0]) / e0)
            .fold(f64::NEG_INFINITY, f64::max);
        eprintln!(
            "damped energy: E0 = {e0:.6}, E(5) = {:.3e}, largest relative rise over 1 ms {worst_rise:.3e}",
            e[e.len() - 1]
        );
        assert!(
            worst_rise < 1e-10,
            "energy rose by {worst_rise:e} (relative) within one sample"
        );
        assert!(e[e.len() - 1] < 0.05 * e0, "energy hardly dissipated");
    }
}

#[test]
fn damped_energy_loss_equals_dissipated_work() {
    let arm = Arm {
        length: 0.9,
        mass: 1.3,
    };
    let other = Impedance {
        kappa_o: 15.0,
        c_o: 2.0,
        kappa_a: 4.0,
        c_a: 7.0,
        theta_o0: -0.6,
        theta_a0: 2.0,
    };
    for (law, initial) in [(TABLE3, TABLE1_INITIAL), (other, [0.3, 4.0, 2.5, -6.0])] {
        let dt = 1e-4;
        let s = run(
            ModelKind::Lagrange,
            arm,
            &law,
            initial,
            5.0,
            dt,
            &tol(1e-12),
        );
        let power = |y: &State<f64>| law.c_o * y[1] * y[1] + law.c_a * (y[3] - y[1]).powi(2);
        // Cumulative trapezoid W(t_k) = int_0^t_k P dt.
        let mut work = vec![0.0; s.len()];
        for k in 1..s.len() {
            work[k] = work[k - 1] + 0.5 * dt * (power(&s[k - 1].state) + power(&s[k].state));
        }
        let e: Vec<f64> = s
            .iter()
            .map(|p| total_energy(&arm, &law, &p.state))
            .collect();
        let mut worst: f64 = 0.0;
        for (t1, t2) in [
            (0.0, 0.1),
            (0.0, 0.25),
            (0.0, 0.5),
            (0.2, 1.0),
            (0.0, 2.0),
            (1.0, 3.0),
            (0.0, 5.0),
        ] {
            let (k1, k2) = ((t1 / dt).round() as usize, (t2 / dt).round() as usize);
            let de = e[k2] - e[k1];
            let w = work[k2] - work[k1];
            let rel = (de + w).abs() / w;
            worst = worst.max(rel);
            assert!(
                rel < 1e-5,
                "[{t1}, {t2}]: E change {de} vs dissipated {w} (relative mismatch {rel:e})"
            );
        }
        eprintln!("dissipation balance: worst relative mismatch {worst:.3e}");
    }
}

#[test]
fn undamped_energy_is_conserved() {
    let arm = Arm::default();
    let law = Impedance {
        c_o: 0.0,
        c_a: 0.0,
        ..TABLE3
    };
    for model_initial in [TABLE1_INITIAL, [0.2, 3.0, -2.0, -1.0]] {
        let s = run(
            ModelKind::Lagrange,
            arm,
            &law,
            model_initial,
            3.0,
            1e-3,
            &Dop853::default(),
        );
        let e0 = total_energy(&arm, &law, &s[0].state);
        let drift = s
            .iter()
            .map(|p| ((total_energy(&arm, &law, &p.state) - e0) / e0).abs())
            .fold(0.0, f64::max);
        eprintln!("undamped springs: E0 = {e0:.6}, max relative drift over 3 s {drift:.3e}");
        assert!(drift < 1e-8, "energy drift {drift:e}");
    }
}

// ---------------------------------------------------------------------------
// 3. Free double pendulum
// ---------------------------------------------------------------------------

#[test]
fn free_double_pendulum_conserves_energy_and_angular_momentum() {
    // (solver, bound): the 1e-9 bound is met with rtol = atol = 1e-12; at the
    // default 1e-10 the fast-spinning cases drift by a few 1e-9 in 10 s
    // (integration error, not a model error), so that run gets 1e-8.
    for (solver, bound) in [(tol(1e-12), 1e-9), (Dop853::default(), 1e-8)] {
        for (arm, initial) in [
            (Arm::default(), [0.3, 2.0, -1.1, -3.0]),
            (Arm::default(), [FRAC_PI_2, 1.0, -FRAC_PI_2, -4.0]),
            (
                Arm {
                    length: 0.6,
                    mass: 2.5,
                },
                [2.5, -1.5, 0.4, 6.0],
            ),
        ] {
            let s = run(
                ModelKind::Lagrange,
                arm,
                &ZeroTorque,
                initial,
                10.0,
                1e-2,
                &solver,
            );
            let e0 = arm.kinetic_energy(&initial);
            let l0 = arm.angular_momentum(&initial);
            assert!(l0.abs() > 0.1 * arm.mass * arm.length.powi(2));
            let mut de: f64 = 0.0;
            let mut dl: f64 = 0.0;
            for p in &s {
                de = de.max(((arm.kinetic_energy(&p.state) - e0) / e0).abs());
                dl = dl.max(((arm.angular_momentum(&p.state) - l0) / l0).abs());
            }
            // The motion is genuinely non-trivial: the elbow angle changes.
            let phi: Vec<f64> = s.iter().map(|p| p.state[2] - p.state[0]).collect();
            let span = phi.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
                - phi.iter().cloned().fold(f64::INFINITY, f64::min);
            eprintln!(
                "free pendulum {initial:?}, rtol {:e}: energy drift {de:.3e}, angular momentum drift {dl:.3e}, elbow span {span:.2} rad",
                solver.rtol
            );
            assert!(span > 0.5);
            assert!(de < bound, "energy drift {de:e}");
            assert!(dl < bound, "angular momentum drift {dl:e}");
        }
    }
}

// ---------------------------------------------------------------------------
// 4. Rotation invariance, 5. mirror symmetry
// ---------------------------------------------------------------------------

#[test]
fn rotation_about_o_rotates_the_motion() {
    let arm = Arm::default();
    let alphas = [0.7, -1.3, 3.9, -5.0, TAU + 0.25, PI];
    // The rotated run takes a different step sequence (the error scale uses
    // |th|), so the comparison sees integration error: at the default
    // rtol = 1e-10 it is just under 1e-9, at 1e-12 it leaves a wide margin.
    let solver = tol(1e-12);
    for model in MODELS {
        let mut worst: f64 = 0.0;
        for initial in [TABLE1_INITIAL, [0.4, 1.5, 2.0, -2.5]] {
            let base = run(model, arm, &TABLE3, initial, 1.0, 1e-3, &solver);
            for alpha in alphas {
                let law = Impedance {
                    theta_o0: TABLE3.theta_o0 + alpha,
                    ..TABLE3
                };
                let y0 = [
                    initial[0] + alpha,
                    initial[1],
                    initial[2] + alpha,
                    initial[3],
                ];
                let rot = run(model, arm, &law, y0, 1.0, 1e-3, &solver);
                for (a, b) in base.iter().zip(&rot) {
                    assert_eq!(a.t, b.t);
                    let expect_state = [
                        a.state[0] + alpha,
                        a.state[1],
                        a.state[2] + alpha,
                        a.state[3],
                    ];
                    let e1 = max_abs_diff(&b.state, &expect_state);
                    let e2 = max_abs_diff(&b.mallet, &rotate_cw(a.mallet, alpha));
                    worst = worst.max(e1).max(e2);
                    assert!(
                        e1 < 1e-9 && e2 < 1e-9,
                        "{model}, alpha = {alpha}, t = {}: state error {e1:e}, mallet error {e2:e}",
                        a.t
                    );
                }
            }
        }
        eprintln!("{model}: rotation invariance, worst error {worst:.3e}");
    }
}

#[test]
fn mirror_image_mirrors_the_motion() {
    let arm = Arm::default();
    let mirror = Impedance {
        theta_o0: -TABLE3.theta_o0,
        theta_a0: -TABLE3.theta_a0,
        ..TABLE3
    };
    for model in MODELS {
        let mut worst: f64 = 0.0;
        for initial in [TABLE1_INITIAL, [0.4, 1.5, 2.0, -2.5]] {
            let base = run(model, arm, &TABLE3, initial, 1.0, 1e-3, &Dop853::default());
            let m0 = initial.map(|v| -v);
            let img = run(model, arm, &mirror, m0, 1.0, 1e-3, &Dop853::default());
            for (a, b) in base.iter().zip(&img) {
                let e1 = max_abs_diff(&b.state, &a.state.map(|v| -v));
                let e2 = max_abs_diff(&b.mallet, &[-a.mallet[0], a.mallet[1]]);
                worst = worst.max(e1).max(e2);
                assert!(
                    e1 < 1e-9 && e2 < 1e-9,
                    "{model}, t = {}: state error {e1:e}, mallet error {e2:e}",
                    a.t
                );
            }
        }
        eprintln!("{model}: mirror symmetry, worst error {worst:.3e}");
    }
}

// ---------------------------------------------------------------------------
// 6. Independent equations of motion
// ---------------------------------------------------------------------------

/// Lagrangian in (th1, phi = th2 - th1), derived independently:
/// T = m L^2 [ (5/6 + cos(phi)/2) w1^2 + (1/3 + cos(phi)/2) w1 phi' + phi'^2/6 ],
/// V = kO/2 (th1 - thO0)^2 + kA/2 (phi - thA0)^2,
/// Rayleigh R = cO/2 w1^2 + cA/2 phi'^2.
/// Returns d/dt of z = [th1, w1, phi, phi'].
fn relative_rhs(arm: &Arm, law: &Impedance<f64>, z: &[f64; 4]) -> [f64; 4] {
    let ml2 = arm.mass * arm.length * arm.length;
    let [th1, w1, phi, dphi] = *z;
    let (s, c) = phi.sin_cos();
    let m11 = 5.0 / 3.0 + c;
    let m12 = 1.0 / 3.0 + 0.5 * c;
    let m22 = 1.0 / 3.0;
    let q1 = -law.kappa_o * (th1 - law.theta_o0) - law.c_o * w1;
    let q2 = -law.kappa_a * (phi - law.theta_a0) - law.c_a * dphi;
    let r1 = q1 / ml2 + s * dphi * w1 + 0.5 * s * dphi * dphi;
    let r2 = q2 / ml2 - 0.5 * s * w1 * w1;
    let det = m11 * m22 - m12 * m12;
    let a1 = (m22 * r1 - m12 * r2) / det;
    let aphi = (m11 * r2 - m12 * r1) / det;
    [w1, a1, dphi, aphi]
}

fn rk4_step(arm: &Arm, law: &Impedance<f64>, z: &[f64; 4], h: f64) -> [f64; 4] {
    let add = |a: &[f64; 4], b: &[f64; 4], f: f64| [0, 1, 2, 3].map(|i| a[i] + f * b[i]);
    let k1 = relative_rhs(arm, law, z);
    let k2 = relative_rhs(arm, law, &add(z, &k1, 0.5 * h));
    let k3 = relative_rhs(arm, law, &add(z, &k2, 0.5 * h));
    let k4 = relative_rhs(arm, law, &add(z, &k3, h));
    [0, 1, 2, 3].map(|i| z[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]))
}

#[test]
fn lagrange_matches_independent_relative_coordinate_rk4() {
    let other = Impedance {
        kappa_o: 15.0,
        c_o: 0.5,
        kappa_a: 4.0,
        c_a: 1.5,
        theta_o0: -0.6,
        theta_a0: 2.0,
    };
    let cases = [
        (Arm::default(), TABLE3, TABLE1_INITIAL),
        (
            Arm {
                length: 0.7,
                mass: 1.8,
            },
            other,
            [0.3, 4.0, 2.5, -6.0],
        ),
        (
            Arm::default(),
            Impedance {
                kappa_o: 0.0,
                c_o: 0.0,
                kappa_a: 0.0,
                c_a: 0.0,
                ..other
            },
            [1.0, 3.0, -0.5, -2.0],
        ),
    ];
    let h = 1e-5;
    let every = 1000; // compare every 10 ms
    let t_end = 0.5;
    for (arm, law, initial) in cases {
        let reference = run(
            ModelKind::Lagrange,
            arm,
            &law,
            initial,
            t_end,
            h * every as f64,
            &tol(1e-12),
        );
        let mut z = [
            initial[0],
            initial[1],
            initial[2] - initial[0],
            initial[3] - initial[1],
        ];
        let mut worst: f64 = 0.0;
        let n = (t_end / h).round() as usize;
        for k in 1..=n {
            z = rk4_step(&arm, &law, &z, h);
            if k % every == 0 {
                let mine = [z[0], z[1], z[0] + z[2], z[1] + z[3]];
                let theirs = reference[k / every].state;
                let err = max_abs_diff(&mine, &theirs);
                worst = worst.max(err);
                assert!(
                    err < 1e-8,
                    "t = {}: own RK4 {mine:?} vs engine {theirs:?} (error {err:e})",
                    k as f64 * h
                );
            }
        }
        eprintln!("cross-check {law:?}: worst state difference {worst:.3e}");
    }
}

// ---------------------------------------------------------------------------
// 7. The thesis model is a different model
// ---------------------------------------------------------------------------

#[test]
fn thesis_literal_rhs_differs_from_lagrange() {
    let arm = Arm::default();
    let lag = run(
        ModelKind::Lagrange,
        arm,
        &TABLE3,
        TABLE1_INITIAL,
        0.5,
        1e-3,
        &Dop853::default(),
    );
    let the = run(
        ModelKind::Thesis,
        arm,
        &TABLE3,
        TABLE1_INITIAL,
        0.5,
        1e-3,
        &Dop853::default(),
    );
    let diff = lag
        .iter()
        .zip(&the)
        .map(|(a, b)| max_abs_diff(&a.state, &b.state))
        .fold(0.0, f64::max);
    eprintln!("thesis vs lagrange: largest state difference over 0.5 s {diff:.3e}");
    assert!(diff > 1e-3);
    // Both start from the same state.
    assert_eq!(lag[0].state, the[0].state);
}

/// Not an engine bug but a property of the literal equations worth pinning:
/// linearised at rest, the thesis RHS has the effective stiffness matrix
/// K = [[(24 - 12c) kA + 8 kO, -(24 - 12c) kA], [36 c kO - (96 + 36c) kA,
/// (96 + 36c) kA]] / (23 - 9 cos 2d) with c = cos(thA0), whose determinant
/// is proportional to kO kA (768 + 1152 c - 432 c^2): negative (a saddle) for
/// c < -0.552, i.e. |thA0| > 2.156 rad. The lagrange arm is stable there.
#[test]
fn thesis_literal_rest_is_unstable_for_a_sharp_elbow() {
    let c = -0.5520f64;
    assert!(768.0 + 1152.0 * c - 432.0 * c * c > 0.0);
    let c = -0.5530f64;
    assert!(768.0 + 1152.0 * c - 432.0 * c * c < 0.0);
    let arm = Arm::default();
    let law = Impedance {
        theta_a0: -3.0,
        ..TABLE3
    };
    let rest = [law.theta_o0, 0.0, law.theta_o0 + law.theta_a0, 0.0];
    let nudged = [rest[0] + 1e-6, 0.0, rest[2], 0.0];
    let dev = |model| {
        let s = run(model, arm, &law, nudged, 10.0, 10.0, &Dop853::default());
        max_abs_diff(&s.last().unwrap().state, &rest)
    };
    let (lag, the) = (dev(ModelKind::Lagrange), dev(ModelKind::Thesis));
    eprintln!("nudged rest, thA0 = -3: lagrange deviation after 10 s {lag:.2e}, thesis {the:.2e}");
    assert!(lag < 1e-9);
    assert!(the > 1e-2);
    // With Table 3's mild elbow angle the thesis arm is stable too (its
    // slowest mode decays at only ~0.5/s, hence 60 s).
    let s = run(
        ModelKind::Thesis,
        arm,
        &TABLE3,
        TABLE1_INITIAL,
        60.0,
        60.0,
        &Dop853::default(),
    );
    let y = s.last().unwrap().state;
    assert!((y[0] - TABLE3.theta_o0).abs() < 1e-8);
    assert!((y[2] - TABLE3.theta_o0 - TABLE3.theta_a0).abs() < 1e-8);
}
