//! Acceptance tests of the goal function f(q) = y_final (README, "The two models" and "Errata in the thesis"):
//! published numbers, strike geometry, the one-solve-plus-rotation shortcut
//! against the thesis's two-solve procedure, and typed failures.

use airgem_core::arm::{Arm, State};
use airgem_core::error::ShotError;
use airgem_core::goal::{impedance, shoot, shoot_generic, validate, ShotConfig};
use airgem_core::model::ModelKind;
use airgem_core::ode::{Dop853, SolveError};
use airgem_core::strike::StrikeRule;
use airgem_core::task::{Component, TaskVector};
use airgem_core::trajectory::{sample, trajectory};

const MODELS: [ModelKind; 2] = [ModelKind::Lagrange, ModelKind::Thesis];

/// mu_k g of the thesis (0.2 * 9.81), m/s^2.
const MU_G: f64 = 0.2 * 9.81;

fn q_with(c: Component, v: f64) -> TaskVector {
    let mut q = TaskVector::TABLE3;
    q.set(c, v);
    q
}

/// Rotate a point clockwise by alpha (the angle convention's positive sense).
fn rotate_cw(p: [f64; 2], alpha: f64) -> [f64; 2] {
    let (s, c) = alpha.sin_cos();
    [p[0] * c + p[1] * s, p[1] * c - p[0] * s]
}

fn exact(model: ModelKind) -> ShotConfig {
    let mut cfg = ShotConfig::for_model(model);
    cfg.solver.strike_override = Some(StrikeRule::Exact);
    cfg
}

// ---------------------------------------------------------------------------
// 1-2. Published and reference values at Table 3's q*
// ---------------------------------------------------------------------------

#[test]
fn thesis_model_reproduces_table3() {
    let shot = shoot(
        &TaskVector::TABLE3,
        &ShotConfig::for_model(ModelKind::Thesis),
    )
    .unwrap();
    eprintln!("thesis model, grid strike: {shot:?}");
    // Table 3 prints 6.99672; the literal Appendix A code gives 6.996729...
    assert!((shot.y_final - 6.99672).abs() < 1e-5, "{}", shot.y_final);
    assert!((shot.y_final - 6.996729).abs() < 1e-6, "{}", shot.y_final);
    assert!((shot.goal_error - (shot.y_final - 7.0)).abs() < 1e-15);
    // The strike sits on the thesis's output grid t_k = k * 100 / 99999.
    let dt = 100.0 / 99_999.0;
    let k = (shot.strike_time / dt).round();
    assert_eq!(shot.strike_time, k * dt, "strike not on the grid");
    assert_eq!(k, 163.0);

    // The same equations with the crossing located exactly (Octave with a
    // terminal event: 7.007794).
    let ex = shoot(&TaskVector::TABLE3, &exact(ModelKind::Thesis)).unwrap();
    eprintln!("thesis model, exact strike: {ex:?}");
    assert!((ex.y_final - 7.0078).abs() < 5e-4, "{}", ex.y_final);
    assert!((ex.y_final - 7.007794).abs() < 1e-4, "{}", ex.y_final);
    assert!(ex.strike_time < shot.strike_time && shot.strike_time - ex.strike_time < dt);
}

#[test]
fn lagrange_model_at_table3() {
    let shot = shoot(&TaskVector::TABLE3, &ShotConfig::default()).unwrap();
    eprintln!("lagrange model: {shot:?}");
    assert!(
        shot.y_final > 5.6 && shot.y_final < 5.7,
        "y_final = {}",
        shot.y_final
    );
    assert!(
        shot.strike_time > 0.15 && shot.strike_time < 0.25,
        "strike time {}",
        shot.strike_time
    );
    // The default model is lagrange with the exact strike.
    assert_eq!(ShotConfig::default().problem.model, ModelKind::Lagrange);
    assert_eq!(ShotConfig::default().strike_rule(), StrikeRule::Exact);
    assert_eq!(
        ShotConfig::for_model(ModelKind::Thesis).strike_rule(),
        StrikeRule::GridNearest
    );
    let same = shoot(&TaskVector::TABLE3, &exact(ModelKind::Lagrange)).unwrap();
    assert_eq!(same, shot);
}

// ---------------------------------------------------------------------------
// 3. Tolerance convergence
// ---------------------------------------------------------------------------

#[test]
fn y_final_converges_with_tolerance() {
    for cfg0 in [
        ShotConfig::for_model(ModelKind::Lagrange),
        ShotConfig::for_model(ModelKind::Thesis),
        exact(ModelKind::Thesis),
    ] {
        let ys: Vec<f64> = [1e-8, 1e-10, 1e-12]
            .iter()
            .map(|&t| {
                let mut cfg = cfg0;
                cfg.solver.ode.rtol = t;
                cfg.solver.ode.atol = t;
                shoot(&TaskVector::TABLE3, &cfg).unwrap().y_final
            })
            .collect();
        let (d1, d2) = ((ys[1] - ys[0]).abs(), (ys[2] - ys[1]).abs());
        eprintln!(
            "{} / {:?}: y(1e-8) = {:.12}, y(1e-10) = {:.12}, y(1e-12) = {:.12}; |y10-y8| = {d1:.2e}, |y12-y10| = {d2:.2e}",
            cfg0.problem.model,
            cfg0.strike_rule(),
            ys[0],
            ys[1],
            ys[2]
        );
        assert!(d2 < 1e-8, "|y12 - y10| = {d2:e}");
        assert!(d1 > d2 || d1 < 1e-10, "not converging: {d1:e} then {d2:e}");
    }
}

// ---------------------------------------------------------------------------
// 4. Strike geometry and impact
// ---------------------------------------------------------------------------

fn some_qs() -> Vec<TaskVector> {
    vec![
        TaskVector::TABLE3,
        q_with(Component::YP0, 1.2),
        TaskVector([25.0, 3.0, 6.0, 2.0, -0.4, 1.9, 0.9]),
        TaskVector([4.0, 1.0, 30.0, 8.0, 2.5, -2.0, 0.3]),
    ]
}

#[test]
fn strike_geometry_exact_rule() {
    for model in MODELS {
        let cfg = exact(model);
        let arm = cfg.problem.arm;
        for q in some_qs() {
            let s = shoot_generic::<f64>(&q.0, &cfg).unwrap();
            let y_p0 = q.y_p0();
            let b = arm.mallet_position(&s.state);
            let r = b[0].hypot(b[1]);
            assert!((r - y_p0).abs() < 1e-12, "{model} {q:?}: |r_B| = {r}");
            // beta is the strike point's clockwise angle from +y.
            assert!((s.beta - b[0].atan2(b[1])).abs() < 1e-15);
            // Rotated by -beta the mallet sits on the +y axis at the puck.
            let rb = rotate_cw(b, -s.beta);
            assert!(
                rb[0].abs() < 1e-12 && (rb[1] - y_p0).abs() < 1e-12,
                "{rb:?}"
            );
            let rotated: State<f64> = [
                s.state[0] - s.beta,
                s.state[1],
                s.state[2] - s.beta,
                s.state[3],
            ];
            let rb2 = arm.mallet_position(&rotated);
            assert!(
                rb2[0].abs() < 1e-12 && (rb2[1] - y_p0).abs() < 1e-12,
                "{rb2:?}"
            );
            // The reported velocity is the strike velocity rotated by -beta.
            let v = rotate_cw(arm.mallet_velocity(&s.state), -s.beta);
            assert!((v[0] - s.v_mallet[0]).abs() < 1e-12 && (v[1] - s.v_mallet[1]).abs() < 1e-12);
            // Moving outward through the puck, radial speed = d|r_B|/dt.
            assert!(s.v_mallet[1] > 0.0, "{model} {q:?}: mallet moving inward");
            let w = s.state;
            let radial =
                -(2.0 * arm.length * arm.length) * (w[0] - w[2]).sin() * (w[1] - w[3]) / (2.0 * r);
            assert!((radial - s.v_mallet[1]).abs() < 1e-12 * (1.0 + radial.abs()));
            // Impact and slide.
            assert!((s.puck_speed - 1.8 * s.v_mallet[1]).abs() < 1e-12);
            let y_final = y_p0 + s.puck_speed * s.puck_speed / (2.0 * MU_G);
            assert!(
                (s.y_final - y_final).abs() < 1e-12,
                "{} vs {y_final}",
                s.y_final
            );
            // shoot() reports the same numbers.
            let shot = shoot(&q, &cfg).unwrap();
            assert_eq!(shot.y_final, s.y_final);
            assert_eq!(shot.v_mallet, s.v_mallet);
            assert_eq!(shot.strike_time, s.strike_time);
            // It is the first outward crossing: before it, |r_B| < y_P0.
            let pre = sample(
                model,
                arm,
                &impedance(&q.0),
                cfg.problem.initial,
                s.strike_time * (1.0 - 1e-9),
                s.strike_time / 500.0,
                &cfg.solver.ode,
            )
            .unwrap();
            assert!(pre.iter().all(|p| p.mallet[0].hypot(p.mallet[1]) < y_p0));
        }
    }
}

#[test]
fn thesis_grid_strike_is_the_nearest_grid_sample() {
    let cfg = ShotConfig::for_model(ModelKind::Thesis);
    let dt = cfg.solver.grid.dt();
    assert_eq!(dt, 100.0 / 99_999.0);
    for q in some_qs() {
        let s = shoot_generic::<f64>(&q.0, &cfg).unwrap();
        let k = (s.strike_time / dt).round() as usize;
        assert_eq!(s.strike_time, k as f64 * dt);
        let grid = sample(
            ModelKind::Thesis,
            cfg.problem.arm,
            &impedance(&q.0),
            cfg.problem.initial,
            (k + 1) as f64 * dt,
            dt,
            &cfg.solver.ode,
        )
        .unwrap();
        assert_eq!(grid.len(), k + 2);
        let h: Vec<f64> = grid
            .iter()
            .map(|p| p.mallet[0].hypot(p.mallet[1]) - q.y_p0())
            .collect();
        // First outward crossing between samples j-1 and j.
        let j = (1..h.len())
            .find(|&j| h[j - 1] < 0.0 && h[j] >= 0.0)
            .expect("no crossing");
        let nearest = if h[j - 1].abs() <= h[j].abs() {
            j - 1
        } else {
            j
        };
        assert_eq!(nearest, k, "{q:?}: chose sample {k}, nearest is {nearest}");
        let mine = grid[k].state;
        for (a, b) in mine.iter().zip(s.state) {
            assert!((a - b).abs() < 1e-9);
        }
        // Impact uses the grid sample's own beta and velocity.
        let b = cfg.problem.arm.mallet_position(&s.state);
        let v = rotate_cw(cfg.problem.arm.mallet_velocity(&s.state), -b[0].atan2(b[1]));
        assert!((v[1] - s.v_mallet[1]).abs() < 1e-12);
        assert!((s.y_final - (q.y_p0() + (1.8 * v[1]).powi(2) / (2.0 * MU_G))).abs() < 1e-12);
    }
}

// ---------------------------------------------------------------------------
// 5. One solve + rotation == the thesis's two-solve procedure
// ---------------------------------------------------------------------------

#[test]
fn rotated_second_solve_hits_the_puck_with_the_same_velocity() {
    for model in MODELS {
        for cfg in [ShotConfig::for_model(model), exact(model)] {
            let arm = cfg.problem.arm;
            for q in some_qs() {
                let s = shoot_generic::<f64>(&q.0, &cfg).unwrap();
                let t_s = s.strike_time;
                // Where the strike happens (for the grid rule: the grid sample,
                // not exactly on the puck).
                let r_strike = arm.reach_sq(&s.state).sqrt();
                if cfg.strike_rule() == StrikeRule::Exact {
                    assert!((r_strike - q.y_p0()).abs() < 1e-12);
                } else {
                    assert!((r_strike - q.y_p0()).abs() < 0.02);
                }
                // (a) through the public trajectory(rotate = true).
                let traj = trajectory(&q, &cfg, t_s, t_s / 1000.0, true).unwrap();
                // (b) by hand: initial angles and thO0 rotated by -beta,
                // thA0 not rotated.
                let mut law = impedance(&q.0);
                law.theta_o0 -= s.beta;
                let mut y0 = cfg.problem.initial;
                y0[0] -= s.beta;
                y0[2] -= s.beta;
                let hand =
                    sample(model, arm, &law, y0, t_s, t_s / 1000.0, &cfg.solver.ode).unwrap();
                for (how, run) in [("trajectory(rotate)", &traj), ("by hand", &hand)] {
                    assert_eq!(run.len(), 1001);
                    let last = run.last().unwrap();
                    assert!((last.t - t_s).abs() < 1e-15);
                    let b = last.mallet;
                    let v = arm.mallet_velocity(&last.state);
                    let err_b = b[0].abs().max((b[1] - r_strike).abs());
                    let err_v = (v[0] - s.v_mallet[0])
                        .abs()
                        .max((v[1] - s.v_mallet[1]).abs());
                    eprintln!(
                        "{model}/{:?} y_p0 = {}, {how}: second solve misses the puck by {err_b:.2e} m, velocity by {err_v:.2e} m/s",
                        cfg.strike_rule(),
                        q.y_p0()
                    );
                    assert!(err_b < 1e-8, "mallet at {b:?}, expected (0, {r_strike})");
                    assert!(err_v < 1e-8, "velocity {v:?} vs {:?}", s.v_mallet);
                }
                // Eq (18) as printed also rotates thA0: then the second solve
                // misses the puck.
                let mut bad = law;
                bad.theta_a0 -= s.beta;
                let wrong =
                    sample(model, arm, &bad, y0, t_s, t_s / 1000.0, &cfg.solver.ode).unwrap();
                let b = wrong.last().unwrap().mallet;
                let miss = b[0].abs().max((b[1] - r_strike).abs());
                assert!(
                    miss > 1e-3,
                    "rotating thA0 should break the shot ({miss:e})"
                );
            }
        }
    }
}

// ---------------------------------------------------------------------------
// 6. Every failure is a typed error
// ---------------------------------------------------------------------------

fn expect_invalid(q: &TaskVector, cfg: &ShotConfig, field: &str) {
    let e = shoot(q, cfg).expect_err("should be rejected");
    match &e {
        ShotError::InvalidInput { field: f, .. } => {
            assert_eq!(*f, field, "{e}");
        }
        other => panic!("expected InvalidInput({field}), got {other:?}"),
    }
    assert_eq!(e.status(), "invalid_input");
    // (Compared through Debug: the offending value may be NaN.)
    let same = |other: ShotError| assert_eq!(format!("{other:?}"), format!("{e:?}"));
    same(validate(q, cfg).unwrap_err());
    same(shoot_generic::<f64>(&q.0, cfg).unwrap_err());
}

#[test]
fn non_finite_components_are_invalid_input() {
    for model in MODELS {
        let cfg = ShotConfig::for_model(model);
        for c in Component::ALL {
            for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                expect_invalid(&q_with(c, bad), &cfg, c.name());
            }
        }
    }
}

#[test]
fn non_physical_inputs_are_invalid_input() {
    for model in MODELS {
        let cfg = ShotConfig::for_model(model);
        for c in [
            Component::KappaO,
            Component::CO,
            Component::KappaA,
            Component::CA,
        ] {
            for bad in [-1.0, -1e-300, -1e300] {
                expect_invalid(&q_with(c, bad), &cfg, c.name());
            }
        }
        for bad in [0.0, -0.0, -0.3, 2.0, 2.0 + 1e-15, 2.5, 1e300] {
            expect_invalid(&q_with(Component::YP0, bad), &cfg, "y_p0");
        }
        // Rest angles within one turn either way.
        for c in [Component::ThetaO0, Component::ThetaA0] {
            for bad in [1e10, -7.0, std::f64::consts::TAU * (1.0 + 1e-15)] {
                expect_invalid(&q_with(c, bad), &cfg, c.name());
            }
            for ok in [std::f64::consts::TAU, -std::f64::consts::TAU] {
                assert!(validate(&q_with(c, ok), &cfg).is_ok(), "{c} = {ok}");
            }
        }
        // A message echoes the value exactly and briefly, never as hundreds
        // of digits. (The lagrange model refuses a puck inside the folded
        // start; the thesis model's grid rule strikes it at t = 0.)
        if model == ModelKind::Lagrange {
            let e = shoot(&q_with(Component::YP0, 1e-300), &cfg).unwrap_err();
            let msg = e.to_string();
            assert!(msg.contains("y_p0 = 1e-300") && msg.len() < 200, "{msg}");
        }
        // The reach scales with L: y_P0 = 2.1 is fine for L = 1.5 (rest
        // reach 3 cos(0.7227) = 2.25 m).
        let mut long = cfg;
        long.problem.arm.length = 1.5;
        assert!(validate(&q_with(Component::YP0, 2.5), &long).is_ok());
        assert!(shoot(&q_with(Component::YP0, 2.1), &long).is_ok());
        expect_invalid(&q_with(Component::YP0, 3.0), &long, "y_p0");
        for (len, mass, field) in [
            (0.0, 1.0, "length"),
            (-1.0, 1.0, "length"),
            (f64::NAN, 1.0, "length"),
            (f64::INFINITY, 1.0, "length"),
            (1.0, 0.0, "mass"),
            (1.0, -2.0, "mass"),
            (1.0, f64::NAN, "mass"),
        ] {
            let mut c2 = cfg;
            c2.problem.arm = Arm { length: len, mass };
            expect_invalid(&TaskVector::TABLE3, &c2, field);
        }
        // Initial state: non-finite, or already at/beyond the puck.
        for (i, field) in ["th1(0)", "w1(0)", "th2(0)", "w2(0)"]
            .into_iter()
            .enumerate()
        {
            let mut c2 = cfg;
            c2.problem.initial[i] = f64::NAN;
            expect_invalid(&TaskVector::TABLE3, &c2, field);
        }
        let mut straight = cfg;
        straight.problem.initial = [0.0, 0.0, 0.0, 0.0];
        expect_invalid(&TaskVector::TABLE3, &straight, "y_p0");
        // Puck, horizon and solver settings.
        let mut c2 = cfg;
        c2.problem.puck.restitution = 1.5;
        expect_invalid(&TaskVector::TABLE3, &c2, "restitution");
        let mut c2 = cfg;
        c2.problem.puck.friction = 0.0;
        expect_invalid(&TaskVector::TABLE3, &c2, "friction");
        let mut c2 = cfg;
        c2.problem.puck.gravity = -9.81;
        expect_invalid(&TaskVector::TABLE3, &c2, "gravity");
        let mut c2 = cfg;
        c2.problem.horizon = 0.0;
        expect_invalid(&TaskVector::TABLE3, &c2, "horizon");
        let mut c2 = cfg;
        c2.solver.ode.rtol = 0.0;
        expect_invalid(&TaskVector::TABLE3, &c2, "rtol");
        let mut c2 = cfg;
        c2.solver.ode.atol = f64::NAN;
        expect_invalid(&TaskVector::TABLE3, &c2, "atol");
        let mut c2 = cfg;
        c2.problem.target = f64::INFINITY;
        expect_invalid(&TaskVector::TABLE3, &c2, "target");
    }
    // The thesis grid is only checked when the grid rule is in force.
    let mut c2 = ShotConfig::for_model(ModelKind::Thesis);
    c2.solver.grid.samples = 1;
    expect_invalid(&TaskVector::TABLE3, &c2, "grid.samples");
    c2.solver.grid.samples = 0;
    expect_invalid(&TaskVector::TABLE3, &c2, "grid.samples");
    c2.solver.grid.samples = 100_000;
    c2.solver.grid.t_final = 0.0;
    expect_invalid(&TaskVector::TABLE3, &c2, "grid.t_final");
    c2.solver.strike_override = Some(StrikeRule::Exact);
    assert!(shoot(&TaskVector::TABLE3, &c2).is_ok());
    // trajectory() checks its own grid too.
    let cfg = ShotConfig::default();
    for (t_end, dt, field) in [
        (f64::NAN, 0.01, "t_end"),
        (-1.0, 0.01, "t_end"),
        (1.0, 0.0, "dt"),
        (1.0, f64::INFINITY, "dt"),
    ] {
        match trajectory(&TaskVector::TABLE3, &cfg, t_end, dt, false) {
            Err(ShotError::InvalidInput { field: f, .. }) => assert_eq!(f, field),
            other => panic!("expected InvalidInput({field}), got {other:?}"),
        }
    }
}

fn expect_no_strike(q: &TaskVector, cfg: &ShotConfig) -> f64 {
    match shoot(q, cfg) {
        Err(e @ ShotError::NoStrike { .. }) => {
            assert_eq!(e.status(), "no_strike");
            let ShotError::NoStrike {
                r_p,
                horizon,
                max_reach,
            } = e
            else {
                unreachable!()
            };
            assert_eq!(r_p, q.y_p0());
            assert_eq!(horizon, cfg.problem.horizon);
            assert!(max_reach < r_p, "max reach {max_reach} >= r_P {r_p}");
            max_reach
        }
        other => panic!(
            "{} {q:?}: expected NoStrike, got {other:?}",
            cfg.problem.model
        ),
    }
}

#[test]
fn mallet_that_never_reaches_the_puck_is_no_strike() {
    // Elbow rest angle -3.0: the rest reach 2 L |cos(1.5)| = 0.1415 m is short
    // of y_P0 = 0.4466 m, and the (well-damped) swing does not overshoot it.
    let q = q_with(Component::ThetaA0, -3.0);
    let reach = expect_no_strike(&q, &ShotConfig::default());
    eprintln!("thA0 = -3.0, lagrange: closest reach {reach:.6} m");
    assert!(reach > 2.0 * 1.5f64.cos() - 1e-6 && reach < 0.2);
    // Not so for the thesis equations: their rest configuration is a saddle
    // for cos(thA0) < -0.552 (tests/physics.rs,
    // thesis_literal_rest_is_unstable_for_a_sharp_elbow), so that arm opens
    // up and does reach the puck.
    assert!(shoot(&q, &ShotConfig::for_model(ModelKind::Thesis)).is_ok());

    for model in MODELS {
        for cfg0 in [ShotConfig::for_model(model), exact(model)] {
            // Horizon shorter than the swing (the strike is at ~0.16-0.22 s).
            let mut cfg = cfg0;
            cfg.problem.horizon = 0.05;
            expect_no_strike(&TaskVector::TABLE3, &cfg);
            // No stiffness: the arm never moves from the folded start.
            let mut q = TaskVector::TABLE3;
            q.set(Component::KappaO, 0.0);
            q.set(Component::KappaA, 0.0);
            let reach = expect_no_strike(&q, &cfg0);
            assert!(reach < 1e-12);
            // Zero stiffness and zero damping too.
            q.set(Component::CO, 0.0);
            q.set(Component::CA, 0.0);
            expect_no_strike(&q, &cfg0);
        }
    }
}

#[test]
fn unmeetable_tolerance_is_solver_failure() {
    for model in MODELS {
        for cfg0 in [ShotConfig::for_model(model), exact(model)] {
            let mut cfg = cfg0;
            cfg.solver.ode.max_steps = 3;
            let e = shoot(&TaskVector::TABLE3, &cfg).unwrap_err();
            assert!(
                matches!(e, ShotError::Solver(SolveError::MaxSteps { steps: 3, .. })),
                "{e:?}"
            );
            assert_eq!(e.status(), "solver_failure");
            let mut cfg = cfg0;
            cfg.solver.ode = Dop853 {
                rtol: 1e-300,
                atol: 1e-300,
                ..cfg.solver.ode
            };
            let e = shoot(&TaskVector::TABLE3, &cfg).unwrap_err();
            assert!(
                matches!(e, ShotError::Solver(SolveError::StepSizeUnderflow { .. })),
                "{e:?}"
            );
            assert_eq!(e.status(), "solver_failure");
        }
    }
}

#[test]
fn blown_up_arm_is_diverged() {
    for model in MODELS {
        for cfg0 in [ShotConfig::for_model(model), exact(model)] {
            // (a) The engine's divergence guard: a rigid spin of 1e9 rad/s
            // (beyond its 1e8 limit on any state component) with no springs,
            // so the folded arm never opens and never strikes.
            let mut cfg = cfg0;
            cfg.problem.initial[1] = 1e9;
            cfg.problem.initial[3] = 1e9;
            let q = TaskVector([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.4466]);
            let e = shoot(&q, &cfg).unwrap_err();
            assert!(
                matches!(e, ShotError::Diverged { t } if t > 0.0 && t < 1e-6),
                "{e:?}"
            );
            assert_eq!(e.status(), "diverged");
            // (b) A finite but overflowing stiffness: the joint moment
            // kA (th2 - th1 - thA0) is -inf at the start.
            let q = q_with(Component::KappaA, f64::MAX);
            let e = shoot(&q, &cfg0).unwrap_err();
            assert!(matches!(e, ShotError::Diverged { t } if t == 0.0), "{e:?}");
            assert_eq!(e.status(), "diverged");
        }
    }
}

#[test]
fn status_strings() {
    let all = [
        ShotError::InvalidInput {
            field: "y_p0",
            value: 0.0,
            reason: "x",
        },
        ShotError::NoStrike {
            r_p: 0.4,
            horizon: 1.0,
            max_reach: 0.1,
        },
        ShotError::Diverged { t: 0.0 },
        ShotError::Solver(SolveError::MaxSteps { t: 0.0, steps: 3 }),
    ];
    let got: Vec<&str> = all.iter().map(|e| e.status().as_str()).collect();
    assert_eq!(
        got,
        ["invalid_input", "no_strike", "diverged", "solver_failure"]
    );
    assert_eq!(ShotError::STATUSES.to_vec(), got);
}

/// trajectory() validates t_end and dt but not their ratio: the sample
/// buffer is pre-allocated with `Vec::with_capacity(t_end / dt + 1)`, so a
/// finite, positive but very fine grid panics ("capacity overflow") instead
/// of returning a typed error (and a slightly coarser one, ~1e17 samples,
/// aborts the process on the failed allocation).
#[test]
fn trajectory_with_an_absurd_sample_count_is_a_typed_error() {
    let cfg = ShotConfig::default();
    let r = std::panic::catch_unwind(|| trajectory(&TaskVector::TABLE3, &cfg, 100.0, 1e-16, false));
    match r {
        Ok(Err(ShotError::InvalidInput { .. })) => {}
        Ok(other) => panic!("expected InvalidInput, got {:?}", other.map(|v| v.len())),
        Err(_) => panic!("trajectory() panicked for t_end = 100 s, dt = 1e-16 s"),
    }
}

#[test]
fn a_failing_shot_stops_at_the_shot_step_budget() {
    // Damping 1e9 makes the motion too stiff for the explicit integrator at
    // rtol 1e-10: the shot gives up after SHOT_MAX_STEPS steps (not the
    // integrator's general 10^5), for both models and the batched path.
    let q = q_with(Component::CO, 1e9);
    for model in MODELS {
        let cfg = ShotConfig::for_model(model);
        assert_eq!(cfg.solver.ode.max_steps, airgem_core::goal::SHOT_MAX_STEPS);
        match shoot(&q, &cfg) {
            Err(ShotError::Solver(SolveError::MaxSteps { steps, .. })) => {
                assert_eq!(steps, airgem_core::goal::SHOT_MAX_STEPS, "{model:?}")
            }
            other => panic!("{model:?}: {other:?}"),
        }
    }
}
