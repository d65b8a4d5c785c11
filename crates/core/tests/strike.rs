//! The exact strike: a grazing crossing narrower than a twentieth of a step
//! is found (event screening at 4 interior points per step misses it).

use airgem_core::arm::{Arm, State};
use airgem_core::goal::{impedance, shoot, ShotConfig};
use airgem_core::model::{Dynamics, Lagrange, ModelKind, ThesisLiteral};
use airgem_core::ode::{solve, Direction, Dop853, Event, EventHit, NoObserver, Termination};
use airgem_core::strike::StrikeRule;
use airgem_core::task::TaskVector;

/// d|r_B|^2/dt / (2 L^2) = -sin(d) (w1 - w2): falls through 0 at a maximum
/// of the reach.
struct ReachRate;
impl Event<4> for ReachRate {
    fn value(&self, _t: f64, y: &[f64; 4]) -> f64 {
        -(y[0] - y[2]).sin() * (y[1] - y[3])
    }
    fn direction(&self) -> Direction {
        Direction::Falling
    }
}

/// The screened strike event: |r_B|^2 - r_P^2, rising (the general path).
struct Screened {
    r_p: f64,
}
impl Event<4> for Screened {
    fn value(&self, _t: f64, y: &[f64; 4]) -> f64 {
        2.0 * (1.0 + (y[0] - y[2]).cos()) - self.r_p * self.r_p
    }
    fn direction(&self) -> Direction {
        Direction::Rising
    }
}

fn reach(y: &State<f64>) -> f64 {
    Arm::default().reach_sq(y).sqrt()
}

/// Solve the arm of `q` with event `ev`; the first event, if any.
fn first_event<E: Event<4>>(
    model: ModelKind,
    q: &TaskVector,
    ev: &E,
    opts: &Dop853,
) -> Option<EventHit<f64, 4>> {
    let arm = Arm::default();
    let law = impedance(&q.0);
    let y0 = ShotConfig::default().problem.initial;
    let sol = match model {
        ModelKind::Lagrange => solve(
            |t, y: &State<f64>| Lagrange.rhs(&arm, &law, t, y),
            0.0,
            y0,
            10.0,
            opts,
            ev,
            &mut NoObserver,
        ),
        ModelKind::Thesis => solve(
            |t, y: &State<f64>| ThesisLiteral.rhs(&arm, &law, t, y),
            0.0,
            y0,
            10.0,
            opts,
            ev,
            &mut NoObserver,
        ),
    }
    .unwrap();
    (sol.termination == Termination::Event).then(|| sol.events[0])
}

/// A graze of width h/40 at the first maximum of the reach, away from every
/// screening point j/5 of its step: (q with y_p0 = r_max - eps, t_max,
/// half-width of the window in s).
fn graze(model: ModelKind) -> (TaskVector, f64, f64) {
    let opts = Dop853::default();
    for i in 0..50 {
        let mut q = TaskVector::TABLE3;
        q.0[0] *= 1.0 + 1e-3 * i as f64;
        let hit = first_event(model, &q, &ReachRate, &opts).expect("a maximum of the reach");
        let (d, t_max) = (hit.dense, hit.t);
        let x = (t_max - d.t0) / d.h;
        let r_max = reach(&hit.y);
        // Curvature of the reach at its maximum, from the dense output.
        let dt = d.h * 1e-3;
        let r_dd =
            (reach(&d.eval(t_max + dt)) + reach(&d.eval(t_max - dt)) - 2.0 * r_max) / (dt * dt);
        let half = d.h / 80.0;
        let eps = -0.5 * r_dd * half * half;
        let near_screen_point = (0..=5).any(|j| (x - j as f64 / 5.0).abs() < 0.05);
        if r_dd < 0.0 && r_max < 1.99 && !near_screen_point {
            let mut q = q;
            q.0[6] = r_max - eps;
            eprintln!(
                "{model}: graze at t = {t_max:.6} s (fraction {x:.3} of h = {:.4} s), \
                 r_max = {r_max:.9} m, window {:.2e} s = h/40",
                d.h,
                2.0 * half
            );
            return (q, t_max, half);
        }
    }
    panic!("no suitable graze found");
}

#[test]
fn graze_narrower_than_a_twentieth_of_a_step_is_struck() {
    for model in [ModelKind::Lagrange, ModelKind::Thesis] {
        let (q, t_max, half) = graze(model);
        // Screening (4 interior points) misses it.
        let screened = first_event(model, &q, &Screened { r_p: q.y_p0() }, &Dop853::default());
        if let Some(hit) = screened {
            assert!(
                hit.t > t_max + half,
                "screening found the graze at {} (expected to miss it)",
                hit.t
            );
        }
        // The exact strike finds it, on the rising side of the window.
        let mut cfg = ShotConfig::for_model(model);
        cfg.solver.strike_override = Some(StrikeRule::Exact);
        let shot = shoot(&q, &cfg).unwrap_or_else(|e| panic!("{model}: graze missed: {e}"));
        let dt = shot.strike_time - t_max;
        eprintln!("{model}: strike {dt:+.3e} s from the maximum (window half-width {half:.3e} s)");
        assert!(
            dt <= 0.0 && dt > -1.5 * half,
            "{model}: strike at {} s, not in the graze window around {t_max} s",
            shot.strike_time
        );
    }
}
