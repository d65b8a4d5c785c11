//! Acceptance tests of the DOP853 integrator (`airgem_core::ode`) against
//! closed-form solutions.

use airgem_core::dual::Dual;
use airgem_core::ode::{
    solve, DenseStep, Direction, Dop853, Event, Flow, NoEvent, NoObserver, Observer, SolveError,
    StepView, Termination,
};
use airgem_core::scalar::Scalar;
use std::f64::consts::PI;

mod common;
use common::*;

// ---------------------------------------------------------------- helpers

/// Settings that force a fixed step h: every step is accepted (huge
/// tolerances) and the controller cannot grow the step past h.
fn fixed(h: f64) -> Dop853 {
    Dop853 {
        rtol: 1e10,
        atol: 1e10,
        h_init: Some(h),
        h_max: h,
        ..Dop853::default()
    }
}

/// Harmonic oscillator y0'' = -y0 as (y0, y0').
fn osc<S: Scalar>(_t: f64, y: &[S; 2]) -> [S; 2] {
    [y[1], -y[0]]
}

/// y' = y cos t, solution exp(sin t) for y(0) = 1.
fn expsin<S: Scalar>(t: f64, y: &[S; 1]) -> [S; 1] {
    [y[0] * t.cos()]
}

/// y' = 1 + y^2, solution tan t for y(0) = 0 (nonlinear).
fn tan_rhs<S: Scalar>(_t: f64, y: &[S; 1]) -> [S; 1] {
    [y[0] * y[0] + 1.0]
}

/// An event from a closure.
struct Ev<G> {
    g: G,
    dir: Direction,
    terminal: bool,
}

impl<const N: usize, G: Fn(f64, &[f64; N]) -> f64> Event<N> for Ev<G> {
    fn value(&self, t: f64, y: &[f64; N]) -> f64 {
        (self.g)(t, y)
    }
    fn direction(&self) -> Direction {
        self.dir
    }
    fn terminal(&self) -> bool {
        self.terminal
    }
}

/// One accepted step as recorded by [`Recorder`].
#[derive(Clone, Debug)]
struct Rec<S, const N: usize> {
    t0: f64,
    t1: f64,
    y1: [S; N],
    dense: Option<DenseStep<S, N>>,
}

/// Records every accepted step (with its dense output when `DENSE`), and
/// asks to stop after `stop_after` steps.
struct Recorder<S, const N: usize, const DENSE: bool> {
    steps: Vec<Rec<S, N>>,
    stop_after: usize,
}

impl<S, const N: usize, const DENSE: bool> Recorder<S, N, DENSE> {
    fn new() -> Self {
        Recorder {
            steps: Vec::new(),
            stop_after: usize::MAX,
        }
    }
}

impl<S: Scalar, const N: usize, const DENSE: bool> Observer<S, N> for Recorder<S, N, DENSE> {
    const WANTS_DENSE: bool = DENSE;
    fn step(&mut self, step: &StepView<'_, S, N>) -> Flow {
        assert_eq!(step.dense.is_some(), DENSE, "dense present iff WANTS_DENSE");
        self.steps.push(Rec {
            t0: step.t0,
            t1: step.t1,
            y1: *step.y1,
            dense: step.dense.copied(),
        });
        if self.steps.len() >= self.stop_after {
            Flow::Stop
        } else {
            Flow::Continue
        }
    }
}

fn ulps_same_sign(a: f64, b: f64) -> u64 {
    if a == b {
        return 0;
    }
    let (ia, ib) = (a.to_bits() as i64, b.to_bits() as i64);
    assert_eq!(ia < 0, ib < 0, "{a} and {b} differ in sign");
    ia.abs_diff(ib)
}

fn sci(v: &[f64]) -> String {
    let parts: Vec<String> = v.iter().map(|x| format!("{x:.3e}")).collect();
    format!("[{}]", parts.join(", "))
}

fn osc_err(y: &[f64; 2], t: f64) -> f64 {
    (y[0] - t.cos()).abs().max((y[1] + t.sin()).abs())
}

// ---------------------------------------------------------------- 1. accuracy

#[test]
fn harmonic_oscillator_global_error_and_tolerance_scaling() {
    let t_end = 10.0;
    let mut errs = Vec::new();
    for &tl in &[1e-6, 1e-8, 1e-10] {
        let sol = solve(
            osc,
            0.0,
            [1.0, 0.0],
            t_end,
            &tol(tl),
            &NoEvent,
            &mut NoObserver,
        )
        .unwrap();
        assert_eq!(sol.termination, Termination::End);
        assert_eq!(sol.t, t_end);
        let e = osc_err(&sol.y, t_end);
        println!(
            "oscillator tol {tl:e}: error {e:.3e}, accepted {}, rejected {}, rhs {}",
            sol.stats.accepted, sol.stats.rejected, sol.stats.rhs_evals
        );
        errs.push((tl, e, sol.stats.accepted));
    }
    let (_, e6, n6) = errs[0];
    let (_, e8, _) = errs[1];
    let (_, e10, n10) = errs[2];
    assert!(e10 < 1e-9, "error at tol 1e-10: {e10:e}");
    assert!(e6 < 1e-4, "error at tol 1e-6: {e6:e}");
    assert!(e6 > e8 && e8 > e10, "error must decrease with tolerance");
    // Tolerance proportionality: tightening the tolerance by 1e4 buys about
    // 1e4 in accuracy (DOP853 is close to proportional).
    let ratio = e6 / e10;
    assert!(
        (1e3..1e5).contains(&ratio),
        "error ratio tol 1e-6 / 1e-10 = {ratio:e}"
    );
    assert!(n10 > n6);
}

// ---------------------------------------------------------------- 2. order

/// Errors at T of the fixed-step solves with h, h/2, h/4, and the observed orders.
fn fixed_step_orders<F>(f: F, y0: f64, t_end: f64, h: f64, exact: f64) -> ([f64; 3], [f64; 2])
where
    F: Fn(f64, &[f64; 1]) -> [f64; 1] + Copy,
{
    let mut e = [0.0; 3];
    for (k, ek) in e.iter_mut().enumerate() {
        let hk = h / 2f64.powi(k as i32);
        let sol = solve(f, 0.0, [y0], t_end, &fixed(hk), &NoEvent, &mut NoObserver).unwrap();
        let n = (t_end / hk).round() as usize;
        assert_eq!(sol.stats.accepted, n, "fixed step {hk}: step count");
        assert_eq!(sol.stats.rejected, 0);
        *ek = (sol.y[0] - exact).abs();
    }
    let ord = [(e[0] / e[1]).log2(), (e[1] / e[2]).log2()];
    (e, ord)
}

#[test]
fn order_of_convergence_is_eight() {
    // exp(sin t) on [0, 2] with h = 0.5, 0.25, 0.125.
    let (e, ord) = fixed_step_orders(expsin, 1.0, 2.0, 0.5, 2f64.sin().exp());
    println!("exp(sin t): errors {}, observed orders {ord:.3?}", sci(&e));
    for (k, &ek) in e.iter().enumerate() {
        assert!(
            ek > 1e-14 && ek < 1e-6,
            "error {k} = {ek:e} outside the asymptotic range"
        );
    }
    for o in ord {
        assert!((7.5..8.8).contains(&o), "observed order {o}");
    }
    // tan t on [0, 1] with h = 0.25, 0.125, 0.0625 (nonlinear).
    let (e, ord) = fixed_step_orders(tan_rhs, 0.0, 1.0, 0.25, 1f64.tan());
    println!("tan t: errors {}, observed orders {ord:.3?}", sci(&e));
    for (k, &ek) in e.iter().enumerate() {
        assert!(
            ek > 1e-14 && ek < 1e-6,
            "error {k} = {ek:e} outside the asymptotic range"
        );
    }
    for o in ord {
        assert!((7.5..8.8).contains(&o), "observed order {o}");
    }
}

// ---------------------------------------------------------------- 3. dense output

/// Largest error of the dense output of one fixed step [t0, t0 + h] of
/// y' = y cos t started on the exact solution, over interior points.
fn dense_error_one_step(t0: f64, h: f64) -> f64 {
    let mut rec = Recorder::<f64, 1, true>::new();
    let y0 = [t0.sin().exp()];
    let sol = solve(expsin, t0, y0, t0 + h, &fixed(h), &NoEvent, &mut rec).unwrap();
    assert_eq!(sol.stats.accepted, 1);
    let d = rec.steps[0].dense.unwrap();
    (1..10)
        .map(|j| {
            let x = j as f64 / 10.0;
            let t = t0 + x * h;
            (d.eval_frac(x)[0] - t.sin().exp()).abs()
        })
        .fold(0.0, f64::max)
}

#[test]
fn dense_output_is_seventh_order() {
    let t0 = 0.3;
    let e: Vec<f64> = [0.5, 0.25, 0.125]
        .iter()
        .map(|&h| dense_error_one_step(t0, h))
        .collect();
    let ord = [(e[0] / e[1]).log2(), (e[1] / e[2]).log2()];
    println!(
        "dense output, one step h = 0.5, 0.25, 0.125: max interior errors {}, \
         observed local orders {ord:.3?}",
        sci(&e)
    );
    for &ek in &e {
        assert!(
            ek > 1e-14,
            "error {ek:e} at rounding level: the test cannot see the order"
        );
    }
    for o in ord {
        assert!(
            (7.0..9.0).contains(&o),
            "observed local order of the interpolant {o}"
        );
    }
}

#[test]
fn dense_output_matches_step_ends_and_solution() {
    let mut rec = Recorder::<f64, 1, true>::new();
    let t_end = 10.0;
    let sol = solve(
        expsin,
        0.0,
        [1.0],
        t_end,
        &Dop853::default(),
        &NoEvent,
        &mut rec,
    )
    .unwrap();
    assert_eq!(rec.steps.len(), sol.stats.accepted);
    let mut y_prev = [1.0];
    let mut t_prev = 0.0;
    let mut worst_end = 0u64;
    let mut worst_interior: f64 = 0.0;
    for s in &rec.steps {
        let d = s.dense.unwrap();
        assert_eq!(s.t0, t_prev, "steps are contiguous");
        assert_eq!(d.t0, s.t0);
        assert!((d.t1() - s.t1).abs() <= 4.0 * f64::EPSILON * s.t1.abs());
        assert_eq!(d.y0, y_prev, "dense y0 is the previous step's end state");
        // The interpolant reproduces both ends.
        assert_eq!(d.eval_frac(0.0), y_prev, "eval_frac(0) must be y0 exactly");
        let u = ulps_same_sign(d.eval_frac(1.0)[0], s.y1[0]);
        assert!(u <= 1, "eval_frac(1) is {u} ulps off the step end");
        worst_end = worst_end.max(u);
        for j in 1..8 {
            let t = s.t0 + (s.t1 - s.t0) * j as f64 / 8.0;
            worst_interior = worst_interior.max((d.eval(t)[0] - t.sin().exp()).abs());
        }
        y_prev = s.y1;
        t_prev = s.t1;
    }
    assert_eq!(t_prev, t_end);
    assert_eq!(sol.y, y_prev);
    println!(
        "dense output over {} steps at tol 1e-10: eval_frac(1) within {worst_end} ulp of the step end, \
         worst interior error {worst_interior:.3e}",
        rec.steps.len()
    );
    assert!(
        worst_interior < 1e-8,
        "interior dense error {worst_interior:e}"
    );
}

#[test]
fn work_counters_follow_the_documented_costs() {
    // Fixed steps: 1 evaluation for f(t0) + 12 per step; a dense observer
    // adds 3 per step.
    let h = 0.25;
    let plain = solve(
        expsin,
        0.0,
        [1.0],
        2.0,
        &fixed(h),
        &NoEvent,
        &mut NoObserver,
    )
    .unwrap();
    assert_eq!(plain.stats.accepted, 8);
    assert_eq!(plain.stats.rhs_evals, 1 + 12 * 8);
    let mut rec = Recorder::<f64, 1, true>::new();
    let dense = solve(expsin, 0.0, [1.0], 2.0, &fixed(h), &NoEvent, &mut rec).unwrap();
    assert_eq!(dense.stats.rhs_evals, 1 + 15 * 8);
    assert_eq!(
        dense.y, plain.y,
        "asking for dense output must not change the solution"
    );
}

// ---------------------------------------------------------------- 4. Arenstorf

const ARENSTORF_MU: f64 = 0.012277471;
// Digits as published (Hairer, Norsett & Wanner).
#[allow(clippy::excessive_precision)]
const ARENSTORF_Y0: [f64; 4] = [0.994, 0.0, 0.0, -2.00158510637908252240537862224];
const ARENSTORF_T: f64 = 17.0652165601579625588917206249;

/// Restricted three-body problem (Hairer, Norsett & Wanner I, II.0), state
/// (x, y, x', y').
fn arenstorf(_t: f64, s: &[f64; 4]) -> [f64; 4] {
    let mu = ARENSTORF_MU;
    let mup = 1.0 - mu;
    let (x, y, vx, vy) = (s[0], s[1], s[2], s[3]);
    let d1 = ((x + mu).powi(2) + y * y).powf(1.5);
    let d2 = ((x - mup).powi(2) + y * y).powf(1.5);
    [
        vx,
        vy,
        x + 2.0 * vy - mup * (x + mu) / d1 - mu * (x - mup) / d2,
        y - 2.0 * vx - mup * y / d1 - mu * y / d2,
    ]
}

#[test]
fn arenstorf_orbit_closes_after_one_period() {
    for &tl in &[1e-8, 1e-10, 1e-12] {
        let sol = solve(
            arenstorf,
            0.0,
            ARENSTORF_Y0,
            ARENSTORF_T,
            &tol(tl),
            &NoEvent,
            &mut NoObserver,
        )
        .unwrap();
        let err = (0..4)
            .map(|i| (sol.y[i] - ARENSTORF_Y0[i]).abs())
            .fold(0.0, f64::max);
        println!(
            "Arenstorf tol {tl:e}: max |y(T) - y0| = {err:.3e}, accepted {}, rejected {}, rhs evals {}",
            sol.stats.accepted, sol.stats.rejected, sol.stats.rhs_evals
        );
        if tl == 1e-12 {
            assert!(err < 1e-7, "orbit does not close: {err:e}");
            assert!(sol.stats.accepted > 50 && sol.stats.accepted < 3000);
            assert!(sol.stats.rhs_evals < 12 * 4000);
        }
    }
}

#[test]
fn polynomial_exactness_of_step_and_interpolant() {
    // Quadrature conditions: the 8th-order step integrates y = t^8 exactly
    // (y' of degree 7), the 7th-order interpolant reproduces y = t^7.
    let h = 0.5;
    let run = |deg: i32| {
        let mut rec = Recorder::<f64, 1, true>::new();
        let f = move |t: f64, _y: &[f64; 1]| [deg as f64 * t.powi(deg - 1)];
        let sol = solve(f, 0.0, [0.0], 2.0, &fixed(h), &NoEvent, &mut rec).unwrap();
        let end_err = (sol.y[0] - 2f64.powi(deg)).abs();
        let mut dense_err: f64 = 0.0;
        for s in &rec.steps {
            let d = s.dense.unwrap();
            for j in 1..10 {
                let t = s.t0 + h * j as f64 / 10.0;
                dense_err = dense_err.max((d.eval(t)[0] - t.powi(deg)).abs());
            }
        }
        (end_err, dense_err)
    };
    let (e7, d7) = run(7);
    let (e8, d8) = run(8);
    let (e9, _) = run(9);
    println!(
        "y = t^k, h = 0.5 on [0, 2]: step-end errors k=7 {e7:.1e}, k=8 {e8:.1e}, k=9 {e9:.1e}; \
         interior errors k=7 {d7:.1e}, k=8 {d8:.1e}"
    );
    let round = 1e-12; // values up to 2^9 = 512
    assert!(
        e7 < round && e8 < round,
        "step not exact for t^7 / t^8: {e7:e} {e8:e}"
    );
    assert!(
        e9 > 1e3 * round,
        "t^9 should not be integrated exactly: {e9:e}"
    );
    assert!(d7 < round, "interpolant not exact for t^7: {d7:e}");
    assert!(
        d8 > 1e3 * round,
        "interpolant should not be exact for t^8: {d8:e}"
    );
}

// ---------------------------------------------------------------- 5. events

#[test]
fn terminal_event_at_closed_form_time_and_direction_filtering() {
    let cases = [
        (Direction::Falling, PI / 3.0),
        (Direction::Rising, 5.0 * PI / 3.0),
        (Direction::Either, PI / 3.0),
    ];
    // At the default tolerance the event time is as accurate as the dense
    // output (~1e-10 here); at 1e-13 it is at the 1e-13 level.
    for (tl, bound) in [(1e-10, 1e-9), (1e-13, 1e-12)] {
        for (dir, t_exact) in cases {
            let ev = Ev {
                g: |_t: f64, y: &[f64; 2]| y[0] - 0.5,
                dir,
                terminal: true,
            };
            let mut rec = Recorder::<f64, 2, false>::new();
            let sol = solve(osc, 0.0, [1.0, 0.0], 10.0, &tol(tl), &ev, &mut rec).unwrap();
            assert_eq!(sol.termination, Termination::Event, "{dir:?}");
            assert_eq!(sol.events.len(), 1);
            let hit = sol.events.last().unwrap();
            let err = (hit.t - t_exact).abs();
            println!("cos t = 0.5, {dir:?}, tol {tl:e}: t_event error {err:.2e}");
            assert!(
                err < bound,
                "{dir:?}: event at {} vs {t_exact}: {err:e}",
                hit.t
            );
            assert_eq!(sol.t, hit.t);
            assert_eq!(sol.y, hit.y);
            assert!(osc_err(&hit.y, t_exact) < 10.0 * bound);
            // The reported point is at or just past the crossing.
            let g = hit.y[0] - 0.5;
            match dir {
                Direction::Rising => assert!(g >= 0.0),
                // cos falls through 0.5 first
                Direction::Falling | Direction::Either => assert!(g <= 0.0),
            }
            assert!(g.abs() < 1e-12);
            // The dense step of the event contains it and reproduces its state.
            assert!(hit.dense.t0 <= hit.t && hit.t <= hit.dense.t1());
            let yd = hit.dense.eval(hit.t);
            assert!((yd[0] - hit.y[0]).abs() < 1e-14 && (yd[1] - hit.y[1]).abs() < 1e-14);
            // The observer sees the step cut short at the event.
            let last = rec.steps.last().unwrap();
            assert_eq!(last.t1, hit.t);
            assert_eq!(last.y1, hit.y);
            assert_eq!(rec.steps.len(), sol.stats.accepted);
        }
    }
}

#[test]
fn terminal_event_time_at_tight_tolerance() {
    let ev = Ev {
        g: |_t: f64, y: &[f64; 2]| y[0] - 0.5,
        dir: Direction::Falling,
        terminal: true,
    };
    let sol = solve(
        osc,
        0.0,
        [1.0, 0.0],
        10.0,
        &tol(1e-13),
        &ev,
        &mut NoObserver,
    )
    .unwrap();
    let err = (sol.t - PI / 3.0).abs();
    println!("cos t = 0.5 at rtol = atol = 1e-13: t_event error {err:.2e}");
    assert_eq!(sol.termination, Termination::Event);
    assert!(err < 1e-12, "event time error {err:e}");
}

#[test]
fn non_terminal_events_record_every_crossing() {
    let t_end = 20.0;
    let zeros: Vec<f64> = (0..)
        .map(|k| PI / 2.0 + k as f64 * PI)
        .take_while(|&t| t <= t_end)
        .collect();
    assert_eq!(zeros.len(), 6);
    // Falling zeros of cos are k even, rising ones k odd.
    let cases = [
        (Direction::Either, zeros.clone()),
        (
            Direction::Falling,
            zeros.iter().copied().step_by(2).collect(),
        ),
        (
            Direction::Rising,
            zeros.iter().copied().skip(1).step_by(2).collect::<Vec<_>>(),
        ),
    ];
    for (dir, expect) in cases {
        let ev = Ev {
            g: |_t: f64, y: &[f64; 2]| y[0],
            dir,
            terminal: false,
        };
        for (tl, bound) in [(1e-10, 1e-9), (1e-13, 1e-11)] {
            let sol = solve(osc, 0.0, [1.0, 0.0], t_end, &tol(tl), &ev, &mut NoObserver).unwrap();
            assert_eq!(sol.termination, Termination::End);
            assert_eq!(sol.t, t_end);
            assert!(
                osc_err(&sol.y, t_end) < 1e-9,
                "recording events must not disturb the solve"
            );
            let times: Vec<f64> = sol.events.iter().map(|e| e.t).collect();
            assert_eq!(times.len(), expect.len(), "{dir:?}: {times:?}");
            let worst = times
                .iter()
                .zip(&expect)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            println!(
                "cos t = 0 on [0, 20], {dir:?}, tol {tl:e}: {} crossings, \
                 worst time error {worst:.2e}",
                times.len()
            );
            assert!(worst < bound, "{dir:?}: {times:?} vs {expect:?}");
            for w in sol.events.windows(2) {
                assert!(w[0].t < w[1].t, "events in time order");
            }
        }
    }
}

// ---------------------------------------------------------------- 6. grazing

/// sin t rising through 0.9995: the crossing window around pi/2 is only
/// 2 acos(0.9995) = 0.063 wide.
const GRAZE: f64 = 0.9995;

fn graze_event() -> Ev<impl Fn(f64, &[f64; 2]) -> f64> {
    Ev {
        g: |_t: f64, y: &[f64; 2]| y[0] - GRAZE,
        dir: Direction::Rising,
        terminal: true,
    }
}

#[test]
fn grazing_crossing_needs_interior_checks() {
    // Fixed h = 0.3: the step [1.5, 1.8] has both ends below 0.9995
    // (sin 1.5 = 0.99749, sin 1.8 = 0.97385) but its interior point
    // 1.56 (of 4) is at 0.99995.
    let t_exact = GRAZE.asin();
    let h = 0.3;
    let mut rec = Recorder::<f64, 2, false>::new();
    let opts = Dop853 {
        interior_checks: 0,
        ..fixed(h)
    };
    let sol = solve(osc, 0.0, [0.0, 1.0], 3.0, &opts, &graze_event(), &mut rec).unwrap();
    for s in &rec.steps {
        assert!(
            s.y1[0] < GRAZE,
            "a step end at t = {} is inside the window",
            s.t1
        );
    }
    assert_eq!(
        sol.termination,
        Termination::End,
        "with interior_checks = 0 the crossing is missed"
    );
    assert!(sol.events.is_empty());

    let opts = Dop853 {
        interior_checks: 4,
        ..fixed(h)
    };
    let sol = solve(
        osc,
        0.0,
        [0.0, 1.0],
        3.0,
        &opts,
        &graze_event(),
        &mut NoObserver,
    )
    .unwrap();
    assert_eq!(
        sol.termination,
        Termination::Event,
        "the interior checks find the crossing"
    );
    let err = (sol.t - t_exact).abs();
    println!("grazing, fixed h = 0.3, 4 interior checks: t_event error {err:.2e}");
    assert!(err < 1e-10, "event at {} vs {t_exact}: {err:e}", sol.t);
}

#[test]
fn grazing_crossing_with_adaptive_steps() {
    // Adaptive steps at a tight tolerance: found with the default checks.
    let t_exact = GRAZE.asin();
    for (tl, bound) in [(1e-10, 1e-8), (1e-12, 1e-10)] {
        let sol = solve(
            osc,
            0.0,
            [0.0, 1.0],
            3.0,
            &tol(tl),
            &graze_event(),
            &mut NoObserver,
        )
        .unwrap();
        assert_eq!(sol.termination, Termination::Event, "tol {tl:e}");
        let err = (sol.t - t_exact).abs();
        // dt = dy / y' with y' = cos t* = 0.0316: the time is ill-conditioned.
        println!("grazing, adaptive tol {tl:e}, 4 interior checks: t_event error {err:.2e}");
        assert!(
            err < bound,
            "tol {tl:e}: event at {} vs {t_exact}: {err:e}",
            sol.t
        );
    }
}

#[test]
fn grazing_crossing_with_long_adaptive_steps() {
    // Loose tolerances: one step (h = 1.13 at 1e-6, 0.85 at 1e-7) spans the
    // whole window and one of its 4 interior check points lies inside it
    // (sin t - 0.9995 = +2.8e-5 at t = 1.6015, +1.3e-4 at t = 1.5435), so
    // screening on the 7th-order dense output would see the crossing.
    let t_exact = GRAZE.asin();
    for tl in [1e-6, 1e-7] {
        let mut rec = Recorder::<f64, 2, false>::new();
        let no_checks = Dop853 {
            interior_checks: 0,
            ..tol(tl)
        };
        let sol = solve(
            osc,
            0.0,
            [0.0, 1.0],
            3.0,
            &no_checks,
            &graze_event(),
            &mut rec,
        )
        .unwrap();
        let window = PI - 2.0 * t_exact;
        let step = rec
            .steps
            .iter()
            .find(|s| s.t0 < t_exact && s.t1 > PI - t_exact)
            .expect("one step spans the window");
        let h = step.t1 - step.t0;
        let inside = (1..5)
            .map(|j| step.t0 + h * j as f64 / 5.0)
            .find(|&t| t.sin() > GRAZE)
            .expect("a check point lies inside the window");
        println!(
            "grazing, tol {tl:e}: step [{:.4}, {:.4}] (h {h:.3}) spans the {window:.4}-wide window, \
             check point t = {inside:.4} has sin t - 0.9995 = {:.2e}",
            step.t0,
            step.t1,
            inside.sin() - GRAZE
        );
        assert_eq!(
            sol.termination,
            Termination::End,
            "ends-only screening misses it"
        );

        let sol = solve(
            osc,
            0.0,
            [0.0, 1.0],
            3.0,
            &tol(tl),
            &graze_event(),
            &mut NoObserver,
        )
        .unwrap();
        assert_eq!(
            sol.termination,
            Termination::Event,
            "tol {tl:e}: the default interior checks miss the crossing"
        );
        // Ill-conditioned time (y' = 0.0316): the dense output at this
        // tolerance places the root within ~3e-5.
        let err = (sol.t - t_exact).abs();
        assert!(
            err < 1e-4,
            "tol {tl:e}: event at {} vs {t_exact}: {err:e}",
            sol.t
        );
    }
}

// ---------------------------------------------------------------- 7. duals

#[test]
fn dual_numbers_give_parameter_derivatives_along_the_same_steps() {
    type D1 = Dual<f64, 1>;
    let (k, t_end) = (0.7, 3.0);
    let kd = D1::variable(k, 0);
    let mut rec_d = Recorder::<D1, 1, false>::new();
    let dual = solve(
        |_t, y: &[D1; 1]| [-(kd * y[0])],
        0.0,
        [D1::cst(1.0)],
        t_end,
        &Dop853::default(),
        &NoEvent,
        &mut rec_d,
    )
    .unwrap();
    let mut rec_f = Recorder::<f64, 1, false>::new();
    let plain = solve(
        |_t, y: &[f64; 1]| [-k * y[0]],
        0.0,
        [1.0],
        t_end,
        &Dop853::default(),
        &NoEvent,
        &mut rec_f,
    )
    .unwrap();
    let y_exact = (-k * t_end).exp();
    let dy_exact = -t_end * y_exact;
    let rel_val = (dual.y[0].re - y_exact).abs() / y_exact;
    let rel_der = (dual.y[0].eps[0] - dy_exact).abs() / dy_exact.abs();
    println!(
        "y' = -k y, dual: rel. error of y(T) {rel_val:.2e}, of dy/dk {rel_der:.2e}; steps {} / rhs {} (f64: {} / {})",
        dual.stats.accepted, dual.stats.rhs_evals, plain.stats.accepted, plain.stats.rhs_evals
    );
    assert!(rel_val < 1e-9);
    assert!(rel_der < 1e-9, "dy/dk = {} vs {dy_exact}", dual.y[0].eps[0]);
    assert_eq!(
        dual.stats, plain.stats,
        "duals must take the step sequence of the f64 solve"
    );
    let td: Vec<f64> = rec_d.steps.iter().map(|s| s.t1).collect();
    let tf: Vec<f64> = rec_f.steps.iter().map(|s| s.t1).collect();
    assert_eq!(td, tf);
    // Real parts are the very same floating-point operations.
    assert_eq!(dual.y[0].re, plain.y[0]);
}

// ---------------------------------------------------------------- 8. errors

#[test]
fn blow_up_is_a_typed_error_near_the_singularity() {
    // y' = y^2, y(0) = 1: y = 1/(1 - t) blows up at t = 1.
    let res = solve(
        |_t, y: &[f64; 1]| [y[0] * y[0]],
        0.0,
        [1.0],
        2.0,
        &Dop853::default(),
        &NoEvent,
        &mut NoObserver,
    );
    println!("y' = y^2 to t = 2: {res:?}");
    let t = match res {
        Err(SolveError::StepSizeUnderflow { t, .. }) | Err(SolveError::NonFinite { t }) => t,
        other => panic!("expected StepSizeUnderflow or NonFinite, got {other:?}"),
    };
    // The numerical solution's own singularity sits within the tolerance
    // of t = 1 (it may be a hair past it).
    assert!((t - 1.0).abs() < 1e-3, "failure at t = {t}");
}

#[test]
fn step_budget_is_a_typed_error() {
    let opts = Dop853 {
        max_steps: 5,
        ..Dop853::default()
    };
    let res = solve(
        osc,
        0.0,
        [1.0, 0.0],
        1000.0,
        &opts,
        &NoEvent,
        &mut NoObserver,
    );
    match res {
        Err(SolveError::MaxSteps { t, steps }) => {
            assert_eq!(steps, 5);
            assert!(t > 0.0 && t < 1000.0);
        }
        other => panic!("expected MaxSteps, got {other:?}"),
    }
}

#[test]
fn non_finite_initial_state_is_a_typed_error() {
    let res = solve(
        osc,
        0.0,
        [f64::NAN, 0.0],
        1.0,
        &Dop853::default(),
        &NoEvent,
        &mut NoObserver,
    );
    assert!(
        matches!(res, Err(SolveError::NonFinite { t }) if t == 0.0),
        "{res:?}"
    );
    let res = solve(
        osc,
        0.0,
        [0.0, f64::INFINITY],
        1.0,
        &Dop853::default(),
        &NoEvent,
        &mut NoObserver,
    );
    assert!(matches!(res, Err(SolveError::NonFinite { .. })), "{res:?}");
}

#[test]
fn rhs_turning_nan_is_a_typed_error() {
    // f is NaN past t = 1 (sqrt of a negative number): no panic, no hang.
    let res = solve(
        |t: f64, _y: &[f64; 1]| [(1.0 - t).sqrt()],
        0.0,
        [0.0],
        2.0,
        &Dop853::default(),
        &NoEvent,
        &mut NoObserver,
    );
    println!("f = sqrt(1 - t) to t = 2: {res:?}");
    let t = match res {
        Err(SolveError::StepSizeUnderflow { t, .. }) | Err(SolveError::NonFinite { t }) => t,
        other => panic!("expected StepSizeUnderflow or NonFinite, got {other:?}"),
    };
    assert!(t <= 1.0 && t > 0.99, "failure at t = {t}");
}

// ---------------------------------------------------------------- 9. observer

#[test]
fn observer_stop_after_three_steps() {
    let mut rec = Recorder::<f64, 2, false> {
        steps: Vec::new(),
        stop_after: 3,
    };
    let sol = solve(
        osc,
        0.0,
        [1.0, 0.0],
        10.0,
        &Dop853::default(),
        &NoEvent,
        &mut rec,
    )
    .unwrap();
    assert_eq!(sol.termination, Termination::Observer);
    assert_eq!(sol.stats.accepted, 3);
    assert_eq!(rec.steps.len(), 3);
    let last = rec.steps.last().unwrap();
    assert_eq!(sol.t, last.t1);
    assert_eq!(sol.y, last.y1);
    assert!(sol.t < 10.0);
    assert!(osc_err(&sol.y, sol.t) < 1e-10);
}

// ---------------------------------------------------------------- step-size limits

#[test]
fn every_step_respects_h_max() {
    // `h_max` is the largest step size, including a user-given first step.
    for h_init in [None, Some(1.0)] {
        let opts = Dop853 {
            h_init,
            h_max: 0.1,
            ..Dop853::default()
        };
        let mut rec = Recorder::<f64, 2, false>::new();
        solve(osc, 0.0, [1.0, 0.0], 2.0, &opts, &NoEvent, &mut rec).unwrap();
        let h_big = rec.steps.iter().map(|s| s.t1 - s.t0).fold(0.0, f64::max);
        println!("h_init {h_init:?}, h_max 0.1: largest step {h_big}");
        assert!(
            h_big <= 0.1 * (1.0 + 1e-12),
            "h_init {h_init:?}: step of {h_big} > h_max"
        );
    }
}
