//! The moments of a plan shot over its motion: effort, peak, work and the
//! torque series, and the energy balance that replaces the passive arm's
//! energy bound for an actively driven arm.
//!
//! Which moments: the moments the arm receives at its joints. Without
//! motor noise those are the law's; with motor noise
//! ([`crate::task::noisy`]) they are the applied, noisy moments
//! tau_cmd (1 + c_sd eps) + sigma_0 eta ([`crate::noise`]): the effort, the
//! peak and the work of a noisy shot are of those, not of the commanded
//! ones. A force pulse at the mallet is no joint moment: it enters neither
//! the effort nor the peak, only the balance (its own work). The torque
//! series ([`crate::task::driven::torque_series`]) samples the noiseless
//! law.
//!
//! # Why not the passive bound
//!
//! [`crate::bound`]'s rule, "the arm's energy at the strike is within its
//! initial energy", holds because springs and dampers only store and
//! dissipate. A predictive or hybrid law does work on the arm (it starts at
//! rest with no energy and strikes at speed), so that rule would refuse
//! every shot. What holds for any law is the balance of energy: the true
//! arm's kinetic energy changes at the rate of the moments' power,
//!
//! ```text
//! dT/dt = Q . w = -M_O w1 - M_A (w2 - w1),   T(t_s) - T(0) = W = int_0^t_s P dt,
//! ```
//!
//! (T of the rods and the point load, [`kinetic_energy`]), so an
//! integration whose arm gains more energy than the moments gave it has
//! gone wrong. [`balance_rule`] refuses T(t_s) - T(0) - W > [`ENERGY_SLACK`]
//! (T(0) + int |P| dt), the passive rule's relative slack on the energy
//! that went through the arm. A force pulse at the mallet ([`crate::pulse`])
//! adds its power F . v_B to P (its work W_F and int |F . v_B| dt are kept
//! apart, [`Profile::pulse_work`]); the balance holds for any forces, so it
//! is also the check of an impedance arm with a pulse or with motor noise,
//! which are not passive.
//!
//! # How
//!
//! [`profile`] integrates the shot again in `f64` from 0 to the contact
//! time with dense output, cut at the plan's end as the shot is
//! ([`crate::ode::solve_pieces`]), and integrates M_O^2 + M_A^2, the power
//! and |power| over each step by 8-point Gauss-Legendre quadrature on the
//! dense output (degree 15: within rounding of the step's own accuracy).
//! The peak |moment| is the largest over the quadrature nodes and the step
//! ends. The shot's own integration is untouched (no extra state enters its
//! error control), so the shot's numbers are those without the profile.
//! The profile costs about one more integration per shot.

use crate::arm::{Arm, State};
use crate::bound::{Impossibility, ENERGY_SLACK};
use crate::error::ShotError;
use crate::goal::{solver_error, TaskConfig};
use crate::load::Loaded;
use crate::model::Dynamics;
use crate::ode::{solve_pieces, Flow, NoEvent, Observer, StepView};
use crate::pulse::{Pulse, PulseField};
use crate::scheme::PlanScheme;
use crate::task::driven::{law_of, plan_breakpoint, Driven, T_F};
use crate::task::Task;
use crate::torque::TorqueLaw;

/// The moments over a shot's motion up to its contact.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Profile {
    /// int_0^t_s (M_O^2 + M_A^2) dt, N^2 m^2 s.
    pub effort: f64,
    /// Largest |M_O| or |M_A| (nodes and step ends), N m.
    pub peak: f64,
    /// The moments' work on the arm, int P dt, J.
    pub work: f64,
    /// int |P| dt, J.
    pub abs_work: f64,
    /// The true arm's kinetic energy at t = 0, J.
    pub kinetic_start: f64,
    /// The true arm's kinetic energy in the contact state, J.
    pub kinetic_end: f64,
    /// The work of the force pulse at the mallet, int F . v_B dt, J (0
    /// without a pulse, [`crate::pulse`]).
    pub pulse_work: f64,
    /// int |F . v_B| dt, J.
    pub pulse_abs_work: f64,
}

/// One sample of the moments (and of the motion they drive).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TorqueSample {
    /// Time, s.
    pub t: f64,
    /// Shoulder moment M_O, N m.
    pub m_o: f64,
    /// Elbow moment M_A, N m.
    pub m_a: f64,
    /// The arm's state `[th1, w1, th2, w2]` (rad, rad/s).
    pub state: State<f64>,
}

/// Kinetic energy of `arm` with a point mass `load` at B, J: the rods'
/// plus 1/2 load |v_B|^2.
pub fn kinetic_energy(arm: &Arm, load: f64, y: &State<f64>) -> f64 {
    let v = arm.mallet_velocity(y);
    arm.kinetic_energy(y) + 0.5 * load * (v[0] * v[0] + v[1] * v[1])
}

/// The energy balance of an actively driven arm (module documentation).
pub fn balance_rule(p: &Profile) -> Result<(), Impossibility> {
    let excess = p.kinetic_end - p.kinetic_start - p.work - p.pulse_work;
    // A NaN (an overflowing moment) is no balance either.
    if excess <= ENERGY_SLACK * (p.kinetic_start + p.abs_work + p.pulse_abs_work) {
        Ok(())
    } else {
        Err(Impossibility::Work {
            strike: p.kinetic_end,
            initial: p.kinetic_start,
            work: p.work,
        })
    }
}

/// Gauss-Legendre nodes on [-1, 1] (positive half) and their weights.
const GL_X: [f64; 4] = [
    0.183_434_642_495_649_8,
    0.525_532_409_916_329,
    0.796_666_477_413_626_7,
    0.960_289_856_497_536_3,
];
const GL_W: [f64; 4] = [
    0.362_683_783_378_362,
    0.313_706_645_877_887_3,
    0.222_381_034_453_374_5,
    0.101_228_536_290_376_3,
];

struct Collect<'a, L> {
    law: &'a L,
    arm: Arm,
    pulse: Option<Pulse>,
    acc: Profile,
    grid: Option<(f64, u64, &'a mut Vec<TorqueSample>)>,
}

impl<L: TorqueLaw<f64>> Collect<'_, L> {
    fn moments(&self, t: f64, y: &State<f64>) -> (f64, f64) {
        self.law.moments(t, y)
    }

    /// The pulse's power F . v_B at `t` in state `y`, W.
    fn pulse_power(&self, t: f64, y: &State<f64>) -> f64 {
        match &self.pulse {
            Some(p) => {
                let f = p.force_at(t);
                let v = self.arm.mallet_velocity(y);
                f[0] * v[0] + f[1] * v[1]
            }
            None => 0.0,
        }
    }
}

impl<L: TorqueLaw<f64>> Observer<f64, 4> for Collect<'_, L> {
    const WANTS_DENSE: bool = true;
    fn step(&mut self, step: &StepView<'_, f64, 4>) -> Flow {
        let Some(d) = step.dense else {
            return Flow::Continue;
        };
        let (t0, h) = (step.t0, step.t1 - step.t0);
        let (mut e, mut w, mut aw, mut peak) = (0.0, 0.0, 0.0, self.acc.peak);
        let (mut pw, mut paw) = (0.0, 0.0);
        for (x, wt) in GL_X.iter().zip(GL_W) {
            for s in [-x, *x] {
                let frac = 0.5 * (s + 1.0);
                let y = d.eval_frac(frac);
                let t = t0 + frac * h;
                let (mo, ma) = self.moments(t, &y);
                let p = -(mo * y[1] + ma * (y[3] - y[1]));
                e += wt * (mo * mo + ma * ma);
                w += wt * p;
                aw += wt * p.abs();
                peak = peak.max(mo.abs()).max(ma.abs());
                if self.pulse.is_some() {
                    let pp = self.pulse_power(t, &y);
                    pw += wt * pp;
                    paw += wt * pp.abs();
                }
            }
        }
        let (mo, ma) = self.moments(step.t1, step.y1);
        self.acc.peak = peak.max(mo.abs()).max(ma.abs());
        self.acc.effort += 0.5 * h * e;
        self.acc.work += 0.5 * h * w;
        self.acc.abs_work += 0.5 * h * aw;
        if self.pulse.is_some() {
            self.acc.pulse_work += 0.5 * h * pw;
            self.acc.pulse_abs_work += 0.5 * h * paw;
        }
        if let Some((dt, next_k, out)) = &mut self.grid {
            loop {
                let t = *next_k as f64 * *dt;
                if t > step.t1 {
                    break;
                }
                let y = if t == step.t1 { *step.y1 } else { d.eval(t) };
                let (m_o, m_a) = self.law.moments(t, &y);
                out.push(TorqueSample {
                    t,
                    m_o,
                    m_a,
                    state: y,
                });
                *next_k += 1;
            }
        }
        Flow::Continue
    }
}

/// The profile of the plan shot of `q` (real parts, validated) under `cfg`
/// up to its contact at `t_end` (s) in state `strike` (module
/// documentation). With `series = Some((dt, out))`, the moments are also
/// sampled every `dt` s from 0 to `t_end` (and at `t_end`) into `out`.
/// The moments are the law's (no motor noise: [`crate::task::noisy`]
/// profiles a noisy shot with its applied moments).
pub fn profile<G, K: PlanScheme>(
    q: &[f64],
    cfg: &TaskConfig<Driven<G, K>>,
    t_end: f64,
    strike: &State<f64>,
    series: Option<(f64, &mut Vec<TorqueSample>)>,
) -> Result<Profile, ShotError>
where
    Driven<G, K>: Task,
{
    let law = law_of::<G, K, f64>(q, cfg);
    driven_profile(q, cfg, &law, None, t_end, strike, series)
}

/// [`profile`] with the applied moments `law` (the plan law of `q`, or
/// that law with motor noise) and the extra breakpoints `more` (a noise
/// series' knots) besides the plan's end and the pulse's.
#[allow(clippy::too_many_arguments)]
pub(crate) fn driven_profile<G, K: PlanScheme, L: TorqueLaw<f64>>(
    q: &[f64],
    cfg: &TaskConfig<Driven<G, K>>,
    law: &L,
    more: Option<&dyn Fn(f64) -> f64>,
    t_end: f64,
    strike: &State<f64>,
    series: Option<(f64, &mut Vec<TorqueSample>)>,
) -> Result<Profile, ShotError>
where
    Driven<G, K>: Task,
{
    let p = &cfg.problem;
    let t_f = q[T_F];
    let pulse = crate::pulse::active(p.task.pulse);
    let b = |t: f64| {
        let b = plan_breakpoint(t_f, t).min(crate::pulse::breakpoint(&pulse, t));
        more.map_or(b, |m| b.min(m(t)))
    };
    let motion = Motion {
        arm: p.arm,
        dynamics: Loaded { load: p.task.load },
        load: p.task.load,
        pulse,
    };
    motion.profile(law, &p.initial, t_end, strike, b, &cfg.solver.ode, series)
}

/// The true arm a profile integrates: its links, its equations of motion,
/// the point mass at B (for its kinetic energy) and the pulse at B.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Motion<D> {
    /// The links.
    pub arm: Arm,
    /// The equations of motion.
    pub dynamics: D,
    /// The point mass at B, kg.
    pub load: f64,
    /// The pulse ([`crate::pulse::active`]).
    pub pulse: Option<Pulse>,
}

impl<D: Dynamics> Motion<D> {
    /// The profile of the motion under the applied moments `law` from
    /// `initial` to the contact at `t_end` in state `strike`, cut at
    /// `breakpoints` as the shot was (module documentation).
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn profile<L: TorqueLaw<f64>, B: Fn(f64) -> f64>(
        &self,
        law: &L,
        initial: &State<f64>,
        t_end: f64,
        strike: &State<f64>,
        breakpoints: B,
        opts: &crate::ode::Dop853,
        series: Option<(f64, &mut Vec<TorqueSample>)>,
    ) -> Result<Profile, ShotError> {
        let arm = self.arm;
        let y0 = *initial;
        let (mo, ma) = law.moments(0.0, &y0);
        let mut obs = Collect {
            law,
            arm,
            pulse: self.pulse,
            acc: Profile {
                peak: mo.abs().max(ma.abs()),
                kinetic_start: kinetic_energy(&arm, self.load, &y0),
                kinetic_end: kinetic_energy(&arm, self.load, strike),
                ..Profile::default()
            },
            grid: series.map(|(dt, out)| {
                out.push(TorqueSample {
                    t: 0.0,
                    m_o: mo,
                    m_a: ma,
                    state: y0,
                });
                (dt, 1, out)
            }),
        };
        if t_end > 0.0 {
            let pulse = self.pulse;
            let dynamics = self.dynamics;
            let f = |t: f64, y: &State<f64>| {
                let (mo, ma) = law.moments(t, y);
                let (mo, ma) = PulseField::<f64>::at(&pulse, t).apply(&arm, y, mo, ma);
                let (a1, a2) = dynamics.accel(&arm, y, mo, ma);
                [y[1], a1, y[3], a2]
            };
            let sol = solve_pieces(
                f,
                0.0,
                y0,
                t_end,
                breakpoints,
                |_, _: &mut State<f64>| {},
                opts,
                &NoEvent,
                &mut obs,
            )
            .map_err(solver_error)?;
            if let Some((dt, next_k, out)) = &mut obs.grid {
                let on_grid = (*next_k - 1) as f64 * *dt == t_end;
                if !on_grid {
                    let (m_o, m_a) = law.moments(t_end, &sol.y);
                    out.push(TorqueSample {
                        t: t_end,
                        m_o,
                        m_a,
                        state: sol.y,
                    });
                }
            }
        }
        Ok(obs.acc)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_balance_refuses_energy_the_moments_did_not_give() {
        let p = Profile {
            work: 2.0,
            abs_work: 2.5,
            kinetic_start: 0.0,
            kinetic_end: 2.0,
            ..Profile::default()
        };
        assert!(balance_rule(&p).is_ok());
        let within = Profile {
            kinetic_end: 2.0 + 0.9 * ENERGY_SLACK * 2.5,
            ..p
        };
        assert!(balance_rule(&within).is_ok());
        let beyond = Profile {
            kinetic_end: 2.0 + 1.1 * ENERGY_SLACK * 2.5,
            ..p
        };
        assert!(matches!(
            balance_rule(&beyond),
            Err(Impossibility::Work { .. })
        ));
        let nan = Profile {
            work: f64::NAN,
            ..p
        };
        assert!(balance_rule(&nan).is_err());
    }
}
