//! Exact derivatives of the goal function by forward-mode dual numbers
//! through the integrator, with the implicit-function correction of the
//! strike time (see [`crate::goal::shoot_generic`]).

use crate::dual::Dual;
use crate::error::ShotError;
use crate::goal::{shoot_generic, ShotConfig};
use crate::task::{Component, TaskVector, N_TASK};

/// f(q) and its gradient.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Gradient {
    /// y_final = f(q), m.
    pub value: f64,
    /// df/dq_i in SI units (m per unit of q_i).
    pub grad: [f64; N_TASK],
    /// Right-hand-side evaluations of the dual solve.
    pub rhs_evals: usize,
}

/// f(q), its gradient and its Hessian.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hessian {
    /// y_final = f(q), m.
    pub value: f64,
    /// df/dq_i, SI.
    pub grad: [f64; N_TASK],
    /// d2f/dq_i dq_j, SI (symmetric).
    pub hessian: [[f64; N_TASK]; N_TASK],
}

/// The exact gradient of y_final with respect to all 7 task components.
pub fn gradient(q: &TaskVector, cfg: &ShotConfig) -> Result<Gradient, ShotError> {
    let qd: [Dual<f64, N_TASK>; N_TASK] = std::array::from_fn(|i| Dual::variable(q.0[i], i));
    let shot = shoot_generic(&qd, cfg)?;
    Ok(Gradient {
        value: shot.y_final.re,
        grad: shot.y_final.eps,
        rhs_evals: shot.stats.rhs_evals,
    })
}

/// The exact Hessian by forward-over-forward (nested) dual numbers.
pub fn hessian(q: &TaskVector, cfg: &ShotConfig) -> Result<Hessian, ShotError> {
    type Inner = Dual<f64, N_TASK>;
    let qd: [Dual<Inner, N_TASK>; N_TASK] = std::array::from_fn(|i| {
        let mut eps = [Inner::variable(0.0, 0); N_TASK].map(|_| Dual {
            re: 0.0,
            eps: [0.0; N_TASK],
        });
        eps[i] = Dual {
            re: 1.0,
            eps: [0.0; N_TASK],
        };
        Dual {
            re: Inner::variable(q.0[i], i),
            eps,
        }
    });
    let y = shoot_generic(&qd, cfg)?.y_final;
    let mut h = [[0.0; N_TASK]; N_TASK];
    for (i, row) in h.iter_mut().enumerate() {
        for (j, v) in row.iter_mut().enumerate() {
            // Symmetrize: both orders are computed; they agree to rounding.
            *v = 0.5 * (y.eps[i].eps[j] + y.eps[j].eps[i]);
        }
    }
    Ok(Hessian {
        value: y.re.re,
        grad: y.re.eps,
        hessian: h,
    })
}

/// f(q) (m) and d f / d q_c (m per SI unit of component c) for one
/// component only (cheap: one derivative direction).
///
/// The component is a [`Component`], not a raw index, so an out-of-range
/// direction cannot be asked for (an index >= 7 used to return a silent
/// zero derivative).
pub fn partial(
    q: &TaskVector,
    cfg: &ShotConfig,
    component: Component,
) -> Result<(f64, f64), ShotError> {
    let index = component.index();
    let qd: [Dual<f64, 1>; N_TASK] = std::array::from_fn(|i| {
        if i == index {
            Dual::variable(q.0[i], 0)
        } else {
            Dual {
                re: q.0[i],
                eps: [0.0],
            }
        }
    });
    let y = shoot_generic(&qd, cfg)?.y_final;
    Ok((y.re, y.eps[0]))
}
