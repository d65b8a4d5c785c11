//! Exact derivatives of any task's goal function g: R^n -> R^m by
//! forward-mode dual numbers through the integrator (the Jacobian, m x n)
//! and nested duals (one Hessian per goal component), with the
//! implicit-function correction of the contact time that each task applies
//! ([`crate::task::Goal`]).
//!
//! Invariant: the dual solve takes the plain solve's step sequence, so the
//! value parts are the plain goal function's up to the contact-time
//! correction's move of the contact within the event tolerance (~1e-14 s),
//! and for the line task (m = 1) the Jacobian's one row is
//! [`super::gradient`]'s gradient bit for bit.

use crate::dual::Dual;
use crate::error::ShotError;
use crate::goal::TaskConfig;
use crate::task::Goal;

/// g(q) and its Jacobian.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Jacobian<const N: usize, const M: usize> {
    /// g(q), in the goal's units.
    pub value: [f64; M],
    /// dg_k/dq_i (row k, column i), the goal's unit per SI unit of q_i.
    pub jacobian: [[f64; N]; M],
}

/// g(q), its Jacobian and one Hessian per goal component.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hessians<const N: usize, const M: usize> {
    /// g(q).
    pub value: [f64; M],
    /// dg_k/dq_i.
    pub jacobian: [[f64; N]; M],
    /// d2 g_k / dq_i dq_j (symmetric), per goal component k.
    pub hessians: [[[f64; N]; N]; M],
}

/// The exact Jacobian of task `T`'s goal at `q`.
pub fn jacobian<T: Goal<N, M>, const N: usize, const M: usize>(
    q: &[f64; N],
    cfg: &TaskConfig<T>,
) -> Result<Jacobian<N, M>, ShotError> {
    let qd: [Dual<f64, N>; N] = std::array::from_fn(|i| Dual::variable(q[i], i));
    let g = T::goal(&qd, cfg)?;
    Ok(Jacobian {
        value: g.map(|v| v.re),
        jacobian: g.map(|v| v.eps),
    })
}

/// The exact Hessians of task `T`'s goal at `q` by forward-over-forward
/// (nested) dual numbers: one solve gives every goal component's.
pub fn hessians<T: Goal<N, M>, const N: usize, const M: usize>(
    q: &[f64; N],
    cfg: &TaskConfig<T>,
) -> Result<Hessians<N, M>, ShotError> {
    type Inner<const N: usize> = Dual<f64, N>;
    let qd: [Dual<Inner<N>, N>; N] = std::array::from_fn(|i| {
        let mut eps = [Inner::<N> {
            re: 0.0,
            eps: [0.0; N],
        }; N];
        eps[i] = Inner::<N> {
            re: 1.0,
            eps: [0.0; N],
        };
        Dual {
            re: Inner::<N>::variable(q[i], i),
            eps,
        }
    });
    let g = T::goal(&qd, cfg)?;
    let hessians = g.map(|y| {
        let mut h = [[0.0; N]; N];
        for (i, row) in h.iter_mut().enumerate() {
            for (j, v) in row.iter_mut().enumerate() {
                // Symmetrize: both orders are computed; they agree to rounding.
                *v = 0.5 * (y.eps[i].eps[j] + y.eps[j].eps[i]);
            }
        }
        h
    });
    Ok(Hessians {
        value: g.map(|v| v.re.re),
        jacobian: g.map(|v| v.re.eps),
        hessians,
    })
}

/// g(q) and its derivatives along the components `vary` only (m x |vary|,
/// cheap: |vary| derivative directions), for solving.
pub fn partials<T: Goal<N, M>, const N: usize, const M: usize, const K: usize>(
    q: &[f64; N],
    cfg: &TaskConfig<T>,
    vary: &[usize; K],
) -> Result<([f64; M], [[f64; K]; M]), ShotError> {
    let qd: [Dual<f64, K>; N] = std::array::from_fn(|i| match vary.iter().position(|&v| v == i) {
        Some(k) => Dual::variable(q[i], k),
        None => Dual {
            re: q[i],
            eps: [0.0; K],
        },
    });
    let g = T::goal(&qd, cfg)?;
    Ok((g.map(|v| v.re), g.map(|v| v.eps)))
}
