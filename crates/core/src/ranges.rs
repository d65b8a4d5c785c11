//! The accepted range of every input of a shot, checked by [`validate`]
//! before any integration (the status of a value outside its range is
//! `invalid_input`, and its message names the range).
//!
//! Invariant: an input inside these ranges gives, in milliseconds, either a
//! result that passes [`crate::bound::check`] or a typed failure; outside
//! them nothing is integrated. The ranges were chosen by measurement
//! (`cargo run --release -p airgem-core --example ranges`, the lagrange
//! model at sweep.json's q*, each value also shot at rtol = atol = 1e-13 for
//! comparison; times on a 2-core Skylake-SP machine):
//!
//! | input | accepted | measured |
//! |---|---|---|
//! | κ_O, κ_A (N m/rad) | finite, >= 0 | every finite stiffness ends quickly and typed: with no damping f only rescales time (10-20 steps at any κ); ok up to ~1e14 (y_final ~1e13 m, within ~1e-7 of the 1e-13 solve), then `diverged` from ~1e15-1e16 (the 1e8 rad/s guard), `solver_failure` where the first step underflows (κ above ~1e100 in the measurement), `diverged` at t = 0 where κ (θ − θ0) overflows (f64::MAX, which a test uses). Under 15 µs a shot. |
//! | c_O, c_A (N m s/rad) | [0, [`MAX_DAMPING`] = 1e12] | the motion's fast time scale is ~I/c, so the steps grow with c: ok up to c_O ~1e5 (4,790 steps) and c_A ~1e3 (14,123 steps), from there `solver_failure` at the [`crate::goal::SHOT_MAX_STEPS`] budget (12-27 ms). Beyond ~1e30 the explicit integrator accepts steps on which the state has blown up (at κ_A = 10: c_O = 1e32 gave y_final = −9e74 m as ok, 1e50 −1.3e212 m, 1e100 NaN; from 1e150 the blown-up step hung the strike search): 1e12 leaves 18 orders of magnitude to that, and 3 above the largest damping the tests use (1e9). |
//! | θ_O0, θ_A0 (rad) | [−2π, 2π] ([`MAX_REST_ANGLE`]) | one turn either way |
//! | y_P0 (m) | (0, 2L), and beyond the mallet's start | the puck must be reachable and not yet reached |
//! | rtol | (0, [`MAX_RTOL`] = 1e-6] | at q*, y_final is within 3e-8 of the 1e-13 solve at 1e-6, 1.8e-5 at 1e-3; at rtol = atol = 1e-3 random shots give impossible results (energy 262 E(0), negative V0), from ~1e10 y_final is inf or NaN. Tiny tolerances are accepted: rtol 1e-300 with atol 1e-10 gives the same y_final, rtol = atol = 1e-300 (or 5e-324) fails with `solver_failure` in microseconds. |
//! | h_init, h_max (s) | h_init finite > 0; h_max > 0 (may be infinite) | |
//! | max_steps | 1..=[`crate::goal::SHOT_MAX_STEPS`] | the step budget of a shot |
//! | event_xtol (s) | (0, [`MAX_EVENT_XTOL`] = 1e-6] | the strike time's tolerance |
//! | interior_checks | 0..=[`MAX_INTERIOR_CHECKS`] = 64 | unused by the strike (it is exact) |
//! | thesis grid | t_final > 0, 2..=[`MAX_GRID_SAMPLES`] = 10^6 samples | each sample is one dense-output evaluation (~20 ns) |
//!
//! The shipped manifests, the tests and the docs use stiffness 0-1e6 and
//! f64::MAX (to test the overflow), damping 0-1e9, tolerances 1e-13 to
//! 1e-8 and 1e-300 (to test underflow): all inside. The sweep perturbs
//! every component of q* by up to 10% relative Gaussian noise, so its
//! draws stay within a few tens of percent of q* (c ~ 5), far inside.

use crate::arm::Arm;
use crate::error::ShotError;
use crate::goal::{ShotConfig, SHOT_MAX_STEPS};
use crate::ode::Dop853;
use crate::puck::Puck;
use crate::strike::StrikeRule;
use crate::task::{Component, TaskVector};

/// Largest |rest angle| accepted, rad: one full turn. A larger θ_O0 or θ_A0
/// winds the spring by more than a turn, which no arm does.
pub const MAX_REST_ANGLE: f64 = std::f64::consts::TAU;

/// Largest damping c_O, c_A accepted, N m s/rad (module documentation).
pub const MAX_DAMPING: f64 = 1e12;

/// Largest relative tolerance accepted (module documentation).
pub const MAX_RTOL: f64 = 1e-6;

/// Largest absolute tolerance accepted, rad and rad/s (module documentation).
pub const MAX_ATOL: f64 = 1e-6;

/// Largest event-time tolerance accepted, s.
pub const MAX_EVENT_XTOL: f64 = 1e-6;

/// Most interior event checks per step accepted.
pub const MAX_INTERIOR_CHECKS: usize = 64;

/// Most samples of the thesis's output grid accepted (10 times the
/// thesis's 10^5).
pub const MAX_GRID_SAMPLES: u64 = 1_000_000;

fn check(field: &'static str, value: f64, ok: bool, reason: &'static str) -> Result<(), ShotError> {
    if value.is_finite() && ok {
        Ok(())
    } else if !value.is_finite() {
        Err(ShotError::InvalidInput {
            field,
            value,
            reason: "must be finite",
        })
    } else {
        Err(ShotError::InvalidInput {
            field,
            value,
            reason,
        })
    }
}

/// The rule of one task component on its own (its range, independent of
/// the arm and the rest of the configuration).
fn component(c: Component, v: f64) -> Result<(), ShotError> {
    let f = c.name();
    match c {
        Component::KappaO | Component::KappaA => {
            check(f, v, v >= 0.0, "stiffness must be >= 0 (and finite)")
        }
        Component::CO | Component::CA => check(
            f,
            v,
            (0.0..=MAX_DAMPING).contains(&v),
            "damping must be >= 0 and <= 1e12 N m s/rad (the range the integrator handles, airgem_core::ranges)",
        ),
        Component::ThetaO0 | Component::ThetaA0 => check(
            f,
            v,
            v.abs() <= MAX_REST_ANGLE,
            "rest angle must be within [-2 pi, 2 pi] rad (one turn either way)",
        ),
        Component::YP0 => check(f, v, v > 0.0, "puck distance r_P must be > 0"),
    }
}

/// Check every component of `q` against its own range (the part of
/// [`validate`] that does not depend on the configuration), in task order.
pub fn validate_components(q: &TaskVector) -> Result<(), ShotError> {
    Component::ALL
        .into_iter()
        .try_for_each(|c| component(c, q.get(c)))
}

/// Reject inputs outside their ranges (module documentation) before any
/// integration.
pub fn validate(q: &TaskVector, cfg: &ShotConfig) -> Result<(), ShotError> {
    let y_p0 = q.y_p0();
    for c in Component::ALL {
        if c != Component::YP0 {
            component(c, q.get(c))?;
        }
    }
    let arm = cfg.problem.arm;
    arm_rules(&arm)?;
    component(Component::YP0, y_p0)?;
    check(
        "y_p0",
        y_p0,
        y_p0 < arm.reach(),
        "puck distance r_P must be below the reach 2L",
    )?;
    puck_rules(&cfg.problem.puck)?;
    check(
        "horizon",
        cfg.problem.horizon,
        cfg.problem.horizon > 0.0,
        "must be > 0",
    )?;
    solver(&cfg.solver.ode)?;
    check("target", cfg.problem.target, true, "")?;
    for (field, v) in ["th1(0)", "w1(0)", "th2(0)", "w2(0)"]
        .into_iter()
        .zip(cfg.problem.initial)
    {
        check(field, v, true, "")?;
    }
    let r0 = arm.reach_sq(&cfg.problem.initial).sqrt();
    check(
        "y_p0",
        y_p0,
        r0 < y_p0,
        "the mallet starts at or beyond r_P: no outward crossing",
    )?;
    if cfg.strike_rule() == StrikeRule::GridNearest {
        check(
            "grid.t_final",
            cfg.solver.grid.t_final,
            cfg.solver.grid.t_final > 0.0,
            "must be > 0",
        )?;
        let n = cfg.solver.grid.samples as f64;
        check(
            "grid.samples",
            n,
            (2..=MAX_GRID_SAMPLES).contains(&cfg.solver.grid.samples),
            "must be in 2..=10^6 (each sample is one dense-output evaluation)",
        )?;
    }
    Ok(())
}

/// The rule of one impedance component (kappa_o .. theta_a0), which every
/// task shares, or of y_p0 (the line task's).
pub(crate) fn component_rule(c: Component, v: f64) -> Result<(), ShotError> {
    component(c, v)
}

fn arm_rules(arm: &Arm) -> Result<(), ShotError> {
    check(
        "length",
        arm.length,
        arm.length > 0.0,
        "link length must be > 0",
    )?;
    check("mass", arm.mass, arm.mass > 0.0, "link mass must be > 0")
}

fn puck_rules(p: &Puck) -> Result<(), ShotError> {
    check(
        "restitution",
        p.restitution,
        (0.0..=1.0).contains(&p.restitution),
        "must be in [0, 1]",
    )?;
    check("friction", p.friction, p.friction > 0.0, "must be > 0")?;
    check("gravity", p.gravity, p.gravity > 0.0, "must be > 0")
}

/// The checks every task shares, in the line task's order: the arm, the
/// puck, the horizon and the integrator settings.
pub(crate) fn validate_physics(
    arm: Arm,
    puck: &Puck,
    horizon: f64,
    ode: &Dop853,
) -> Result<(), ShotError> {
    arm_rules(&arm)?;
    puck_rules(puck)?;
    check("horizon", horizon, horizon > 0.0, "must be > 0")?;
    solver(ode)
}

/// The integrator settings of a shot.
fn solver(s: &Dop853) -> Result<(), ShotError> {
    check(
        "rtol",
        s.rtol,
        s.rtol > 0.0 && s.rtol <= MAX_RTOL,
        "must be > 0 and <= 1e-6 (the range where the error control holds, airgem_core::ranges)",
    )?;
    check(
        "atol",
        s.atol,
        s.atol > 0.0 && s.atol <= MAX_ATOL,
        "must be > 0 and <= 1e-6 (the range where the error control holds, airgem_core::ranges)",
    )?;
    if let Some(h) = s.h_init {
        check("h_init", h, h > 0.0, "must be > 0")?;
    }
    // h_max may be infinite (no limit), not NaN or <= 0.
    let positive = s.h_max > 0.0;
    if !positive {
        return Err(ShotError::InvalidInput {
            field: "h_max",
            value: s.h_max,
            reason: "must be > 0 (infinite for no limit)",
        });
    }
    check(
        "max_steps",
        s.max_steps as f64,
        (1..=SHOT_MAX_STEPS).contains(&s.max_steps),
        "must be in 1..=20000 (the step budget of a shot)",
    )?;
    check(
        "event_xtol",
        s.event_xtol,
        s.event_xtol > 0.0 && s.event_xtol <= MAX_EVENT_XTOL,
        "must be > 0 and <= 1e-6 s",
    )?;
    check(
        "interior_checks",
        s.interior_checks as f64,
        s.interior_checks <= MAX_INTERIOR_CHECKS,
        "must be at most 64",
    )?;
    Ok(())
}
