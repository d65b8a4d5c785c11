//! The arm's motion sampled on a uniform time grid (Figures 2-3, and for
//! checking the dynamics against another simulator).

use crate::arm::{Arm, State};
use crate::error::ShotError;
use crate::goal::{impedance, shoot, validate, ShotConfig};
use crate::model::{Dynamics, Lagrange, ModelKind, ThesisLiteral};
use crate::ode::{solve, Dop853, Flow, NoEvent, Observer, SolveError, StepView};
use crate::task::TaskVector;
use crate::torque::TorqueLaw;

/// Most samples one call returns.
pub const MAX_SAMPLES: u64 = 100_000_000;

/// One sample of the motion.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample {
    /// Time, s.
    pub t: f64,
    /// State `[th1, w1, th2, w2]`, rad and rad/s.
    pub state: State<f64>,
    /// Mallet position (x_B, y_B), m.
    pub mallet: [f64; 2],
}

struct GridSampler<'a> {
    arm: Arm,
    dt: f64,
    next_k: u64,
    last_k: u64,
    sink: &'a mut dyn FnMut(Sample),
}

impl GridSampler<'_> {
    fn push(&mut self, t: f64, y: State<f64>) {
        (self.sink)(Sample {
            t,
            state: y,
            mallet: self.arm.mallet_position(&y),
        });
    }
}

impl Observer<f64, 4> for GridSampler<'_> {
    const WANTS_DENSE: bool = true;
    fn step(&mut self, step: &StepView<'_, f64, 4>) -> Flow {
        if let Some(d) = step.dense {
            while self.next_k <= self.last_k {
                let t = self.next_k as f64 * self.dt;
                if t > step.t1 {
                    break;
                }
                let y = if t == step.t1 { *step.y1 } else { d.eval(t) };
                self.push(t, y);
                self.next_k += 1;
            }
        }
        Flow::Continue
    }
}

/// Integrate any torque law from `initial` and pass each sample at
/// t = k dt, k = 0..=floor(t_end/dt), to `sink` in time order, as it is
/// computed (nothing is kept). `t_end` and `dt` in s, both > 0. On an error
/// `sink` has seen the samples before it.
#[allow(clippy::too_many_arguments)]
pub fn sample_each<T: TorqueLaw<f64>>(
    model: ModelKind,
    arm: Arm,
    law: &T,
    initial: State<f64>,
    t_end: f64,
    dt: f64,
    solver: &Dop853,
    sink: &mut dyn FnMut(Sample),
) -> Result<(), SolveError> {
    match model {
        ModelKind::Lagrange => sample_with(Lagrange, arm, law, initial, t_end, dt, solver, sink),
        ModelKind::Thesis => sample_with(ThesisLiteral, arm, law, initial, t_end, dt, solver, sink),
    }
}

/// [`sample_each`] collected into a vector; callers bound the sample count
/// (see [`MAX_SAMPLES`]).
pub fn sample<T: TorqueLaw<f64>>(
    model: ModelKind,
    arm: Arm,
    law: &T,
    initial: State<f64>,
    t_end: f64,
    dt: f64,
    solver: &Dop853,
) -> Result<Vec<Sample>, SolveError> {
    let mut out = Vec::with_capacity(((t_end / dt) as u64).min(MAX_SAMPLES) as usize + 1);
    sample_each(model, arm, law, initial, t_end, dt, solver, &mut |s| {
        out.push(s)
    })?;
    Ok(out)
}

#[allow(clippy::too_many_arguments)]
fn sample_with<M: Dynamics, T: TorqueLaw<f64>>(
    model: M,
    arm: Arm,
    law: &T,
    initial: State<f64>,
    t_end: f64,
    dt: f64,
    solver: &Dop853,
    sink: &mut dyn FnMut(Sample),
) -> Result<(), SolveError> {
    let last_k = (t_end / dt + 1e-9).floor() as u64;
    let mut obs = GridSampler {
        arm,
        dt,
        next_k: 1,
        last_k,
        sink,
    };
    obs.push(0.0, initial);
    let t_stop = last_k as f64 * dt;
    if t_stop > 0.0 {
        let rhs = |t: f64, y: &State<f64>| model.rhs(&arm, law, t, y);
        solve(rhs, 0.0, initial, t_stop, solver, &NoEvent, &mut obs)?;
    }
    Ok(())
}

/// The impedance-controlled motion for task vector `q` from the configured
/// initial state, sampled every `dt` s up to `t_end` s and passed to `sink`
/// in time order as computed (so memory does not grow with the sample
/// count). With `rotate`, the initial angles and theta_O0 are first rotated
/// by -beta of the shot (the thesis's second solve), so the mallet's path
/// passes through the puck. Inputs are checked before the first sample; on
/// a later failure `sink` has seen the samples before it.
pub fn trajectory_each(
    q: &TaskVector,
    cfg: &ShotConfig,
    t_end: f64,
    dt: f64,
    rotate: bool,
    sink: &mut dyn FnMut(Sample),
) -> Result<(), ShotError> {
    validate(q, cfg)?;
    for (field, v) in [("t_end", t_end), ("dt", dt)] {
        if !(v.is_finite() && v > 0.0) {
            return Err(ShotError::InvalidInput {
                field,
                value: v,
                reason: "must be finite and > 0",
            });
        }
    }
    if t_end / dt > MAX_SAMPLES as f64 {
        return Err(ShotError::InvalidInput {
            field: "t_end/dt",
            value: t_end / dt,
            reason: "more samples than the limit of 10^8",
        });
    }
    let mut q = *q;
    let mut initial = cfg.problem.initial;
    if rotate {
        let beta = shoot(&q, cfg)?.beta;
        initial[0] -= beta;
        initial[2] -= beta;
        q.0[4] -= beta;
    }
    sample_each(
        cfg.problem.model,
        cfg.problem.arm,
        &impedance(&q.0),
        initial,
        t_end,
        dt,
        &cfg.solver.ode,
        sink,
    )
    .map_err(|e| match e {
        SolveError::NonFinite { t } => ShotError::Diverged { t },
        other => ShotError::Solver(other),
    })
}

/// [`trajectory_each`] collected into a vector.
pub fn trajectory(
    q: &TaskVector,
    cfg: &ShotConfig,
    t_end: f64,
    dt: f64,
    rotate: bool,
) -> Result<Vec<Sample>, ShotError> {
    let mut out = Vec::new();
    trajectory_each(q, cfg, t_end, dt, rotate, &mut |s| out.push(s))?;
    Ok(out)
}
