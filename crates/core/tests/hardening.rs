//! Issue 19, items 3, 4 and 8: an input outside its accepted range is
//! `invalid_input` with the range in its message; a result that is not
//! finite or breaks the energy bound is `diverged`, never ok; no shot's work
//! is unbounded; an unreachable target's message tells the range of f that
//! was explored. Work is asserted on step counts, error variants and the
//! strike search's piece counts (deterministic), never on time.

use airgem_core::arm::{State, TABLE1_INITIAL};
use airgem_core::bound::{check, Impossibility, ENERGY_SLACK};
use airgem_core::error::ShotError;
use airgem_core::gem::{gradient, hessian, partial, solve_for_target, SolveForError};
use airgem_core::goal::{impedance, shoot, shoot_generic, validate, ShotConfig, SHOT_MAX_STEPS};
use airgem_core::model::{Dynamics, Lagrange, ModelKind};
use airgem_core::ode::{solve, DenseStep, Flow, NoEvent, Observer, SolveError, StepView};
use airgem_core::ranges::{MAX_ATOL, MAX_DAMPING, MAX_RTOL};
use airgem_core::strike::{d_polynomial, Exit, SearchBudget, StrikeGap, MAX_PIECES};
use airgem_core::task::{Component, TaskVector};
use airgem_core::trajectory::trajectory;

const MODELS: [ModelKind; 2] = [ModelKind::Lagrange, ModelKind::Thesis];

/// The q of the reproductions: Table 3's q* (kappa_a = 10).
fn q_with(c: Component, v: f64) -> TaskVector {
    let mut q = TaskVector::TABLE3;
    q.set(c, v);
    q
}

/// A seeded uniform stream on [0, 1).
fn uniform(seed: u64) -> impl FnMut() -> f64 {
    let mut s = seed;
    move || {
        s = s
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (s >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// The arm's energy, written out here independently of the crate: kinetic
/// energy of two uniform rods (m = L = 1) plus the springs' potential.
fn energy(q: &TaskVector, y: &State<f64>) -> f64 {
    let c = (y[0] - y[2]).cos();
    let kinetic = 2.0 / 3.0 * y[1] * y[1] + 0.5 * c * y[1] * y[3] + y[3] * y[3] / 6.0;
    let a = y[0] - q.theta_o0();
    let b = y[2] - y[0] - q.theta_a0();
    kinetic + 0.5 * q.kappa_o() * a * a + 0.5 * q.kappa_a() * b * b
}

/// Largest |v_B|^2 / (kinetic energy) over all velocities and elbow
/// angles, for m = L = 1: with |v_B|^2 = w^T A w, A = [[1, c], [c, 1]] and
/// the kinetic energy 1/2 w^T M w, M = [[4/3, c/2], [c/2, 1/3]], it is
/// 2 max_c lambda_max(M^-1 A) (the roots of det(A - lambda M) = 0).
fn speed_per_energy() -> f64 {
    (0..=2000)
        .map(|k| {
            let c = -1.0 + f64::from(k) / 1000.0;
            // det(A - l M) = (1 - 4l/3)(1 - l/3) - c^2 (1 - l/2)^2.
            let a2 = 4.0 / 9.0 - c * c / 4.0;
            let a1 = -5.0 / 3.0 + c * c;
            let a0 = 1.0 - c * c;
            let disc = (a1 * a1 - 4.0 * a2 * a0).max(0.0).sqrt();
            2.0 * ((-a1 + disc) / (2.0 * a2))
        })
        .fold(0.0, f64::max)
}

fn expect_invalid(r: Result<f64, ShotError>, field: &str, needle: &str, what: &str) {
    match r {
        Err(e @ ShotError::InvalidInput { .. }) => {
            let ShotError::InvalidInput { field: f, .. } = &e else {
                unreachable!()
            };
            assert_eq!(*f, field, "{what}: {e}");
            assert_eq!(e.status(), "invalid_input");
            let msg = e.to_string();
            assert!(msg.contains(needle), "{what}: {msg}");
            assert!(msg.len() < 200, "{what}: {msg}");
        }
        other => panic!("{what}: expected invalid_input for {field}, got {other:?}"),
    }
}

/// Every entry point of the goal function, as its value.
fn every_path(q: &TaskVector, cfg: &ShotConfig) -> Vec<(&'static str, Result<f64, ShotError>)> {
    vec![
        ("shoot", shoot(q, cfg).map(|s| s.y_final)),
        (
            "shoot_generic",
            shoot_generic::<f64>(&q.0, cfg).map(|s| s.y_final),
        ),
        ("gradient", gradient(q, cfg).map(|g| g.value)),
        ("hessian", hessian(q, cfg).map(|h| h.value)),
        (
            "partial",
            partial(q, cfg, Component::KappaA).map(|(f, _)| f),
        ),
        (
            "trajectory",
            trajectory(q, cfg, 0.1, 0.01, false).map(|s| s.len() as f64),
        ),
    ]
}

// ---------------------------------------------------------------------------
// Item 3 and 4: damping beyond the range is invalid input, on every path
// ---------------------------------------------------------------------------

#[test]
fn damping_beyond_its_range_is_invalid_input_naming_the_range() {
    let above = f64::from_bits(MAX_DAMPING.to_bits() + 1);
    for model in MODELS {
        let cfg = ShotConfig::for_model(model);
        for c in [Component::CO, Component::CA] {
            for v in [above, 1e13, 1e30, 1e50, 1e100, 1e200, 1.797e308, f64::MAX] {
                let q = q_with(c, v);
                for (path, r) in every_path(&q, &cfg) {
                    expect_invalid(
                        r,
                        c.name(),
                        "<= 1e12 N m s/rad",
                        &format!("{model} {path} {c} = {v:e}"),
                    );
                }
            }
            for v in [-1e-300, -5e-324, -1.0, -1e200] {
                expect_invalid(
                    shoot(&q_with(c, v), &cfg).map(|s| s.y_final),
                    c.name(),
                    "must be >= 0",
                    "negative",
                );
            }
            for v in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                for (path, r) in every_path(&q_with(c, v), &cfg) {
                    expect_invalid(r, c.name(), "must be finite", path);
                }
            }
        }
    }
}

#[test]
fn damping_at_the_ends_of_its_range() {
    for model in MODELS {
        let cfg = ShotConfig::for_model(model);
        for c in [Component::CO, Component::CA] {
            // Zero, negative zero and subnormal damping are no damping: the
            // damping moment is below rounding of the spring moment.
            let none = shoot(&q_with(c, 0.0), &cfg).unwrap().y_final;
            for v in [-0.0, 5e-324, 1e-310, f64::MIN_POSITIVE] {
                let y = shoot(&q_with(c, v), &cfg).unwrap().y_final;
                assert!(
                    (y - none).abs() <= 1e-12 * none,
                    "{model} {c} = {v:e}: {y} vs {none}"
                );
            }
            // The largest damping accepted: the motion is too stiff for the
            // explicit integrator, and the shot stops at the step budget.
            match shoot(&q_with(c, MAX_DAMPING), &cfg) {
                Err(ShotError::Solver(SolveError::MaxSteps { steps, .. })) => {
                    assert_eq!(steps, SHOT_MAX_STEPS, "{model} {c}")
                }
                other => panic!("{model} {c} = 1e12: {other:?}"),
            }
        }
    }
}

// ---------------------------------------------------------------------------
// Stiffness: every finite value is accepted and ends typed
// ---------------------------------------------------------------------------

#[test]
fn any_finite_stiffness_ends_in_a_checked_result_or_a_typed_failure() {
    for model in MODELS {
        let cfg = ShotConfig::for_model(model);
        for c in [Component::KappaO, Component::KappaA] {
            for v in [1e14, 1e16, 1e20, 1e50, 1e100, 1e200, 1.797e308, f64::MAX] {
                let q = q_with(c, v);
                assert!(validate(&q, &cfg).is_ok(), "{c} = {v:e} is in range");
                match shoot(&q, &cfg) {
                    Ok(s) => {
                        assert!(s.y_final.is_finite() && s.puck_speed > 0.0, "{s:?}");
                        assert!(s.y_final > q.y_p0(), "{s:?}");
                    }
                    Err(ShotError::Solver(SolveError::MaxSteps { steps, .. })) => {
                        assert_eq!(steps, SHOT_MAX_STEPS)
                    }
                    Err(e) => assert!(
                        ["diverged", "solver_failure"].contains(&e.status().as_str()),
                        "{model} {c} = {v:e}: {e}"
                    ),
                }
            }
        }
    }
}

// ---------------------------------------------------------------------------
// Tolerances
// ---------------------------------------------------------------------------

#[test]
fn tolerances_beyond_their_range_are_invalid_input_naming_the_range() {
    let above = f64::from_bits(MAX_RTOL.to_bits() + 1);
    assert_eq!(MAX_RTOL, MAX_ATOL);
    for model in MODELS {
        for field in ["rtol", "atol"] {
            for (v, needle) in [
                (1e308, "<= 1e-6"),
                (1e10, "<= 1e-6"),
                (1.0, "<= 1e-6"),
                (1e-3, "<= 1e-6"),
                (above, "<= 1e-6"),
                (0.0, "must be > 0"),
                (-0.0, "must be > 0"),
                (-1e-10, "must be > 0"),
                (f64::INFINITY, "must be finite"),
                (f64::NAN, "must be finite"),
            ] {
                let mut cfg = ShotConfig::for_model(model);
                if field == "rtol" {
                    cfg.solver.ode.rtol = v;
                } else {
                    cfg.solver.ode.atol = v;
                }
                for (path, r) in every_path(&TaskVector::TABLE3, &cfg) {
                    expect_invalid(r, field, needle, &format!("{model} {path} {field} = {v:e}"));
                }
            }
        }
    }
}

#[test]
fn tolerances_at_the_ends_of_their_range() {
    for model in MODELS {
        let base = shoot(&TaskVector::TABLE3, &ShotConfig::for_model(model)).unwrap();
        // The loosest accepted: still close to the default (measured 3e-8).
        let mut loose = ShotConfig::for_model(model);
        loose.solver.ode.rtol = MAX_RTOL;
        loose.solver.ode.atol = MAX_ATOL;
        let s = shoot(&TaskVector::TABLE3, &loose).unwrap();
        assert!(
            (s.y_final - base.y_final).abs() < 1e-5 * base.y_final,
            "{model}: {s:?}"
        );
        // A tiny rtol beside a normal atol (or the reverse) is an absolute
        // (relative) tolerance: the same y_final to 1e-8.
        for (rtol, atol) in [(1e-300, 1e-10), (5e-324, 1e-10)] {
            let mut cfg = ShotConfig::for_model(model);
            cfg.solver.ode.rtol = rtol;
            cfg.solver.ode.atol = atol;
            let s = shoot(&TaskVector::TABLE3, &cfg).unwrap();
            assert!(
                (s.y_final - base.y_final).abs() < 1e-8,
                "{model} {rtol:e}/{atol:e}"
            );
        }
        // Tolerances below rounding cannot be met: a typed failure within
        // the step budget (or, where the other tolerance carries the error
        // control, the same result).
        for (rtol, atol) in [
            (1e-300, 1e-300),
            (5e-324, 5e-324),
            (1e-310, 1e-310),
            (1e-100, 1e-100),
            (1e-10, 1e-300),
            (1e-10, 1e-100),
            (1e-10, 1e-30),
        ] {
            let mut cfg = ShotConfig::for_model(model);
            cfg.solver.ode.rtol = rtol;
            cfg.solver.ode.atol = atol;
            for (path, r) in every_path(&TaskVector::TABLE3, &cfg) {
                if path == "trajectory" {
                    continue;
                }
                match r {
                    Ok(y) if (y - base.y_final).abs() < 1e-8 => {}
                    Err(ShotError::Solver(SolveError::StepSizeUnderflow { .. })) => {}
                    Err(ShotError::Solver(SolveError::MaxSteps { steps, .. })) => {
                        assert_eq!(steps, SHOT_MAX_STEPS)
                    }
                    other => panic!("{model} {path} rtol {rtol:e} atol {atol:e}: {other:?}"),
                }
            }
        }
    }
}

// ---------------------------------------------------------------------------
// Item 3: the result check
// ---------------------------------------------------------------------------

fn expect_impossible(r: Result<(), ShotError>, what: fn(&Impossibility) -> bool, case: &str) {
    match r {
        Err(e @ ShotError::Impossible { .. }) => {
            let ShotError::Impossible { what: w, .. } = &e else {
                unreachable!()
            };
            assert!(what(w), "{case}: {e}");
            assert_eq!(e.status(), "diverged", "{case}");
            assert!(
                e.to_string().starts_with("impossible result at the strike"),
                "{e}"
            );
        }
        other => panic!("{case}: expected an impossible result, got {other:?}"),
    }
}

#[test]
fn the_result_check_rejects_what_no_passive_arm_can_do() {
    let q = TaskVector::TABLE3;
    let cfg = ShotConfig::default();
    let s = shoot_generic::<f64>(&q.0, &cfg).unwrap();
    let t = s.strike_time;
    let e0 = energy(&q, &TABLE1_INITIAL);
    // The true strike: within the energy (damping dissipated ~30 %).
    let e = energy(&q, &s.state);
    assert!(e < 0.8 * e0 && e > 0.5 * e0, "{e} of {e0}");
    check(&cfg.problem, &q, t, &s.state, s.puck_speed, s.y_final).unwrap();
    // The same place with the velocities scaled so that the kinetic energy
    // alone is twice what the arm ever had.
    let spring = energy(&q, &[s.state[0], 0.0, s.state[2], 0.0]);
    let kinetic = e - spring;
    let up = (2.0 * e0 / kinetic).sqrt();
    let mut fast = s.state;
    fast[1] *= up;
    fast[3] *= up;
    assert!(energy(&q, &fast) > 2.0 * e0);
    let r = check(&cfg.problem, &q, t, &fast, s.puck_speed, s.y_final);
    match &r {
        Err(ShotError::Impossible {
            what: Impossibility::Energy { strike, initial },
            ..
        }) => {
            assert!((strike - energy(&q, &fast)).abs() < 1e-12 * strike);
            assert!((initial - e0).abs() < 1e-12 * e0);
        }
        other => panic!("{other:?}"),
    }
    expect_impossible(r, |w| matches!(w, Impossibility::Energy { .. }), "2 E0");
    // Within the slack: accepted (the integrator's error).
    let mut close = s.state;
    let room = (1.0 + 0.5 * ENERGY_SLACK) * e0 - e;
    let scale = ((kinetic + room) / kinetic).sqrt();
    close[1] *= scale;
    close[3] *= scale;
    assert!(energy(&q, &close) > e0 && energy(&q, &close) < (1.0 + ENERGY_SLACK) * e0);
    check(&cfg.problem, &q, t, &close, s.puck_speed, s.y_final).unwrap();
    // A state that is not finite.
    for bad in [f64::NAN, f64::INFINITY] {
        let mut y = s.state;
        y[3] = bad;
        expect_impossible(
            check(&cfg.problem, &q, t, &y, s.puck_speed, s.y_final),
            |w| *w == Impossibility::State,
            "state",
        );
    }
    // A puck that does not move forward, or at no finite speed.
    for v0 in [0.0, -0.0, -1.0, -2.3e106, f64::NAN, f64::INFINITY] {
        expect_impossible(
            check(&cfg.problem, &q, t, &s.state, v0, s.y_final),
            |w| matches!(w, Impossibility::PuckSpeed { .. }),
            "v0",
        );
    }
    for y in [f64::INFINITY, f64::NEG_INFINITY, f64::NAN] {
        expect_impossible(
            check(&cfg.problem, &q, t, &s.state, s.puck_speed, y),
            |w| matches!(w, Impossibility::YFinal { .. }),
            "y_final",
        );
    }
    // The thesis model's literal equations are not passive: the energy
    // rule does not apply to it, the others do.
    let thesis = ShotConfig::for_model(ModelKind::Thesis);
    check(&thesis.problem, &q, t, &fast, s.puck_speed, s.y_final).unwrap();
    expect_impossible(
        check(&thesis.problem, &q, t, &s.state, -1.0, s.y_final),
        |w| matches!(w, Impossibility::PuckSpeed { .. }),
        "thesis v0",
    );
}

#[test]
fn the_thesis_model_never_records_a_puck_that_goes_backwards() {
    // Random shots of the thesis model across the accepted ranges (no
    // damping, wide rest angles): some strike with the mallet moving
    // inwards (V0 <= 0, once recorded as ok with y_final < y_P0); they are
    // now `diverged`, and every ok shot sends the puck forward.
    let cfg = ShotConfig::for_model(ModelKind::Thesis);
    let mut u = uniform(0x7E515);
    let (mut ok, mut backwards) = (0, 0);
    for _ in 0..400 {
        let e = |u: f64| 10f64.powf(-2.0 + 8.0 * u);
        let q = TaskVector([
            e(u()),
            0.0,
            e(u()),
            0.0,
            (u() - 0.5) * 4.0 * std::f64::consts::PI,
            (u() - 0.5) * 4.0 * std::f64::consts::PI,
            0.01 + 1.98 * u(),
        ]);
        match shoot(&q, &cfg) {
            Ok(s) => {
                ok += 1;
                assert!(s.puck_speed > 0.0 && s.y_final > q.y_p0(), "{q:?}: {s:?}");
            }
            Err(
                e @ ShotError::Impossible {
                    what: Impossibility::PuckSpeed { v0 },
                    ..
                },
            ) => {
                assert!(v0 <= 0.0, "{e}");
                assert_eq!(e.status(), "diverged");
                backwards += 1;
            }
            Err(_) => {}
        }
    }
    eprintln!("thesis model: {ok} ok, {backwards} backwards");
    assert!(ok > 100 && backwards > 0, "{ok} ok, {backwards} backwards");
}

#[test]
fn every_ok_shot_stays_within_the_arms_energy_and_its_work_is_bounded() {
    // Random lagrange shots over the accepted ranges and tolerances: an ok
    // shot's strike state has at most the initial energy (with the slack),
    // and its y_final is at most what that energy can give the puck; every
    // failure is typed and within the step budget.
    let mut u = uniform(0xE4E6);
    let bound = speed_per_energy();
    assert!(bound > 6.0 && bound < 10.0, "{bound}");
    let puck = ShotConfig::default().problem.puck;
    let (mut ok, mut failed) = (0, 0);
    for _ in 0..600 {
        let e = |u: f64, a: f64, b: f64| 10f64.powf(a + (b - a) * u);
        let q = TaskVector([
            e(u(), -2.0, 8.0),
            if u() < 0.3 { 0.0 } else { e(u(), -3.0, 4.0) },
            e(u(), -2.0, 8.0),
            if u() < 0.3 { 0.0 } else { e(u(), -3.0, 4.0) },
            (u() - 0.5) * 4.0 * std::f64::consts::PI,
            (u() - 0.5) * 4.0 * std::f64::consts::PI,
            0.01 + 1.98 * u(),
        ]);
        let mut cfg = ShotConfig::default();
        cfg.solver.ode.rtol = e(u(), -13.0, -6.0);
        cfg.solver.ode.atol = e(u(), -13.0, -6.0);
        let e0 = energy(&q, &cfg.problem.initial);
        match shoot_generic::<f64>(&q.0, &cfg) {
            Ok(s) => {
                ok += 1;
                let es = energy(&q, &s.state);
                assert!(es <= (1.0 + ENERGY_SLACK) * e0, "{q:?}: {es} > {e0}");
                // V0 = (1 + e) v_n <= (1 + e) |v_B|, |v_B|^2 <= bound * E0.
                let v_max_sq = bound * (1.0 + ENERGY_SLACK) * e0;
                let slide = (1.0 + puck.restitution).powi(2) * v_max_sq
                    / (2.0 * puck.friction * puck.gravity);
                assert!(s.y_final - q.y_p0() <= slide * (1.0 + 1e-9), "{q:?}");
                assert!(s.y_final > q.y_p0());
                // At most 12 + 3 evaluations per step (and the 2 of the
                // first step's choice).
                assert!(s.stats.rhs_evals <= 15 * SHOT_MAX_STEPS + 2);
                assert_eq!(
                    shoot(&q, &cfg).unwrap().y_final.to_bits(),
                    s.y_final.to_bits()
                );
            }
            Err(e) => {
                failed += 1;
                assert_ne!(e.status(), "invalid_input", "{q:?}: {e}");
                if let ShotError::Solver(SolveError::MaxSteps { steps, .. }) = e {
                    assert_eq!(steps, SHOT_MAX_STEPS);
                }
                assert_eq!(shoot(&q, &cfg).unwrap_err().status(), e.status());
            }
        }
    }
    eprintln!("{ok} ok, {failed} typed failures");
    assert!(ok > 200, "{ok}");
}

// ---------------------------------------------------------------------------
// Item 4: the strike search's work is bounded
// ---------------------------------------------------------------------------

/// Collects every step's dense output (the observer of a solve that is not
/// validated, to reach the states that once hung the search).
struct Steps(Vec<DenseStep<f64, 4>>);

impl Observer<f64, 4> for Steps {
    const WANTS_DENSE: bool = true;
    fn step(&mut self, s: &StepView<'_, f64, 4>) -> Flow {
        self.0.push(*s.dense.expect("asked for"));
        Flow::Continue
    }
}

#[test]
fn the_step_that_hung_the_strike_search_is_not_finite_and_not_searched() {
    // c_O = 1e150 and above (now refused by validation): integrated
    // directly, the explicit integrator accepts a step whose dense output
    // overflows. Its polynomial's coefficients are not finite, and the
    // search that once subdivided it 2^40 times examines no piece of it.
    let gap = StrikeGap::new(1.0, 0.4466, TABLE1_INITIAL[0] - TABLE1_INITIAL[2]).unwrap();
    for c_o in [1e150, 1e200, 1.797e308] {
        let law = impedance(&q_with(Component::CO, c_o).0);
        let arm = ShotConfig::default().problem.arm;
        let rhs = |t: f64, y: &State<f64>| Lagrange.rhs(&arm, &law, t, y);
        let mut steps = Steps(Vec::new());
        let r = solve(
            rhs,
            0.0,
            TABLE1_INITIAL,
            100.0,
            &ShotConfig::default().solver.ode,
            &NoEvent,
            &mut steps,
        );
        assert!(matches!(r, Err(SolveError::NonFinite { .. })), "{r:?}");
        let exits: Vec<(Exit, u32)> = steps
            .0
            .iter()
            .map(|d| gap.first_exit_counted(&d_polynomial(d), 1e-14 / d.h))
            .collect();
        assert!(exits.iter().all(|&(_, n)| n <= MAX_PIECES), "{exits:?}");
        assert_eq!(
            exits.last(),
            Some(&(Exit::NonFinite, 0)),
            "c_O = {c_o:e}: {exits:?}"
        );
        assert_eq!(
            Exit::NonFinite.at(0.5),
            Err(SolveError::NonFinite { t: 0.5 }),
            "a non-finite step is a divergence"
        );
    }
    for bad in [f64::NAN, f64::INFINITY, 1e308] {
        let a = [3.0, bad, -bad, 0.0, 0.0, 0.0, 0.0, bad];
        assert_eq!(
            gap.first_exit_counted(&a, 1e-14),
            (Exit::NonFinite, 0),
            "{bad}"
        );
    }
}

#[test]
fn the_strike_search_stops_at_its_piece_budgets() {
    // A polynomial hugging the gap's upper edge within 1e-13 (found by the
    // adversarial search of `examples/ranges.rs pieces`): it stays inside,
    // decided after 21 pieces.
    let gap = StrikeGap::new(1.0, 0.4466, std::f64::consts::PI).unwrap();
    let a = [
        3.591989952404306,
        2.1978272558545635e-13,
        -2.1422371120084168e-13,
        -2.1022971797496243e-13,
        -8.088275068436354e-17,
        -5.145740629777132e-16,
        2.9100800042496915e-17,
        2.4980319987397323e-13,
    ];
    assert!(a[0] < gap.hi && gap.hi - a[0] < 1e-13);
    assert_eq!(gap.first_exit_counted(&a, 1e-14), (Exit::Stays, 21));
    assert_eq!(gap.first_exit_within(&a, 1e-14, 21), (Exit::Stays, 21));
    assert_eq!(gap.first_exit_within(&a, 1e-14, 20), (Exit::Undecided, 20));
    assert_eq!(
        Exit::Undecided.at(0.25),
        Err(SolveError::UndecidedEvent { t: 0.25 })
    );
    // A shot's budget: 10 pieces beyond the first left allow 11 on the next
    // step; spent, a step gets its first piece only.
    let mut budget = SearchBudget { subdivisions: 10 };
    assert_eq!(budget.search(&gap, &a, 1e-14), Exit::Undecided);
    assert_eq!(budget, SearchBudget { subdivisions: 0 });
    let inside = [3.0, 0.01, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    assert_eq!(gap.first_exit_counted(&inside, 1e-14), (Exit::Stays, 1));
    assert_eq!(budget.search(&gap, &inside, 1e-14), Exit::Stays);
    assert_eq!(budget.search(&gap, &a, 1e-14), Exit::Undecided);
    let mut fresh = SearchBudget::default();
    assert_eq!(fresh.search(&gap, &a, 1e-14), Exit::Stays);
    assert_eq!(
        fresh.subdivisions,
        SearchBudget::default().subdivisions - 20
    );
}

// ---------------------------------------------------------------------------
// Item 8: an unreachable target's message
// ---------------------------------------------------------------------------

#[test]
fn an_unreachable_target_reports_the_values_of_f_it_explored() {
    let cfg = ShotConfig::default();
    let q = TaskVector::TABLE3;
    let f_at = |x: f64| {
        partial(&q_with(Component::KappaA, x), &cfg, Component::KappaA)
            .unwrap()
            .0
    };
    for target in [1e308, 1e4, -5.0, -1e308] {
        let e = solve_for_target(&q, &cfg, target, Component::KappaA, None, 1.0).unwrap_err();
        let SolveForError::NoSolution {
            f_min,
            f_max,
            min_at,
            max_at,
            closest,
            closest_at,
            evaluations,
            ..
        } = e
        else {
            panic!("{target:e}: {e}");
        };
        // Each extreme is the value of f where it says (the same bits as
        // an evaluation there), the range is that of a real scan of
        // [0, 1000], and the closest is the nearer end.
        assert_eq!(f_at(min_at).to_bits(), f_min.to_bits(), "{target:e}: {e}");
        assert_eq!(f_at(max_at).to_bits(), f_max.to_bits(), "{target:e}: {e}");
        assert_eq!(f_at(closest_at).to_bits(), closest.to_bits());
        assert_eq!(max_at, 1000.0);
        assert!((f_max - 2791.909).abs() < 1e-3, "{e}");
        assert!(f_min > 0.4466 && f_min <= f_at(10.0), "{e}");
        assert!(evaluations > 60, "{e}");
        let nearer = if target > f_max { f_max } else { f_min };
        assert_eq!(closest, nearer);
        let msg = e.to_string();
        assert!(
            msg.contains("f ranges over [") && !msg.contains("[0, 0]"),
            "{msg}"
        );
        assert!(msg.contains("2791.909"), "{msg}");
    }
}
