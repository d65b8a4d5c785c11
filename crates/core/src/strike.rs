//! Finding the strike: the first time the mallet reaches the puck's distance
//! r_P from O going outward, either exactly (event location) or, for the
//! thesis model, at the nearest sample of the thesis's output grid.

use crate::arm::{Arm, State};
use crate::ode::{Direction, Event, Flow, Observer, StepView};
use crate::scalar::Scalar;

/// How the strike instant is chosen.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StrikeRule {
    /// The exact crossing |r_B| = r_P (rising), located on the dense output.
    Exact,
    /// The sample of the thesis's output grid t_k = k T/(n-1) nearest to the
    /// first outward crossing (argmin of ||r_B(t_k)| - r_P|; seed-notes §2).
    GridNearest,
}

/// |r_B|^2 - r_P^2 = 2 L^2 (1 + cos(th1 - th2)) - r_P^2, rising.
#[derive(Clone, Copy, Debug)]
pub(crate) struct StrikeEvent {
    pub two_l2: f64,
    pub r_p2: f64,
}

impl Event<4> for StrikeEvent {
    #[inline(always)]
    fn value(&self, _t: f64, y: &[f64; 4]) -> f64 {
        self.two_l2 * (1.0 + (y[0] - y[2]).cos()) - self.r_p2
    }
    fn direction(&self) -> Direction {
        Direction::Rising
    }
}

/// A state magnitude beyond which the arm is declared diverged (rad or rad/s).
pub(crate) const DIVERGENCE_LIMIT: f64 = 1e8;

fn diverged<S: Scalar>(y: &State<S>) -> bool {
    y.iter()
        .any(|v| !v.re().is_finite() || v.re().abs() >= DIVERGENCE_LIMIT)
}

/// Watches every step: records the largest reach and stops on divergence.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Guard {
    /// Largest cos(th1 - th2) at step ends.
    pub max_cos: f64,
    /// Time at which the state blew up.
    pub diverged_at: Option<f64>,
}

impl<S: Scalar> Observer<S, 4> for Guard {
    const WANTS_DENSE: bool = false;
    #[inline(always)]
    fn step(&mut self, step: &StepView<'_, S, 4>) -> Flow {
        if diverged(step.y1) {
            self.diverged_at = Some(step.t1);
            return Flow::Stop;
        }
        let c = (step.y1[0].re() - step.y1[2].re()).cos();
        if c > self.max_cos {
            self.max_cos = c;
        }
        Flow::Continue
    }
}

/// Samples the dense output on the thesis's grid and stops at the first
/// outward crossing of r_P, keeping the nearer of the two bracketing samples.
pub(crate) struct GridStrike<S> {
    pub arm: Arm,
    pub r_p: f64,
    pub dt: f64,
    pub next_k: u64,
    pub last_k: u64,
    /// Previous sample: (t_k, |r_B| - r_P, state).
    pub prev: (f64, f64, State<S>),
    /// The chosen sample (t_k, state).
    pub found: Option<(f64, State<S>)>,
    pub max_reach: f64,
    pub diverged_at: Option<f64>,
}

impl<S: Scalar> GridStrike<S> {
    pub fn new(arm: Arm, r_p: f64, dt: f64, last_k: u64, y0: &State<S>) -> Self {
        let r0 = arm.reach_sq(y0).re().sqrt();
        GridStrike {
            arm,
            r_p,
            dt,
            next_k: 1,
            last_k,
            prev: (0.0, r0 - r_p, *y0),
            found: None,
            max_reach: r0,
            diverged_at: None,
        }
    }
}

impl<S: Scalar> Observer<S, 4> for GridStrike<S> {
    const WANTS_DENSE: bool = true;
    fn step(&mut self, step: &StepView<'_, S, 4>) -> Flow {
        if diverged(step.y1) {
            self.diverged_at = Some(step.t1);
            return Flow::Stop;
        }
        let Some(dense) = step.dense else {
            return Flow::Continue;
        };
        while self.next_k <= self.last_k {
            let tk = self.next_k as f64 * self.dt;
            if tk > step.t1 {
                break;
            }
            let y = dense.eval(tk);
            let r = self.arm.reach_sq(&y).re().sqrt();
            self.max_reach = self.max_reach.max(r);
            let h = r - self.r_p;
            self.next_k += 1;
            let (tp, hp, yp) = self.prev;
            if hp < 0.0 && h >= 0.0 {
                // MATLAB's argmin keeps the first of equal values.
                self.found = Some(if hp.abs() <= h.abs() {
                    (tp, yp)
                } else {
                    (tk, y)
                });
                return Flow::Stop;
            }
            self.prev = (tk, h, y);
        }
        Flow::Continue
    }
}
