//! One Dormand-Prince 8(5,3) step and its 7th-order dense output.

use super::tableau::{A, C, D, E3, E5};
use crate::scalar::Scalar;

/// The 13 stage derivatives of one step (stage 12 is f at the step's end).
pub(crate) type Stages<S, const N: usize> = [[S; N]; 13];

/// y + h * sum_j a_j k_j over the non-zero entries of one tableau row.
/// The state index is innermost so the loop vectorizes for `f64`.
#[inline(always)]
fn combine<S: Scalar, const N: usize>(
    y: &[S; N],
    h: f64,
    row: &[(usize, f64)],
    k: &[[S; N]],
) -> [S; N] {
    let mut acc = [S::cst(0.0); N];
    for &(j, a) in row {
        for (acc_i, k_ji) in acc.iter_mut().zip(&k[j]) {
            *acc_i += *k_ji * a;
        }
    }
    let mut out = *y;
    for (o, a) in out.iter_mut().zip(acc) {
        *o += a * h;
    }
    out
}

/// Result of attempting one step from (t, y) with size h.
pub(crate) struct Attempt<S, const N: usize> {
    /// The 8th-order solution at t + h.
    pub y_new: [S; N],
    /// Stage derivatives; `k[12]` = f(t + h, y_new).
    pub k: Stages<S, N>,
    /// Scaled error norm (accept if <= 1).
    pub err: f64,
}

/// Attempt one step; `f0` = f(t, y). Uses 12 new right-hand-side evaluations.
#[inline(always)]
pub(crate) fn attempt<S: Scalar, const N: usize, F>(
    f: &mut F,
    t: f64,
    y: &[S; N],
    f0: &[S; N],
    h: f64,
    rtol: f64,
    atol: f64,
) -> Attempt<S, N>
where
    F: FnMut(f64, &[S; N]) -> [S; N],
{
    let mut k: Stages<S, N> = [[S::cst(0.0); N]; 13];
    k[0] = *f0;
    for s in 1..12 {
        let ys = combine(y, h, A[s], &k[..s]);
        k[s] = f(t + C[s] * h, &ys);
    }
    let y_new = combine(y, h, A[12], &k[..12]);
    k[12] = f(t + h, &y_new);

    // Error estimate of dop853.f / SciPy, on real parts only.
    let mut e5 = 0.0;
    let mut e3 = 0.0;
    for i in 0..N {
        let scale = atol + rtol * y[i].re().abs().max(y_new[i].re().abs());
        let mut s5 = 0.0;
        let mut s3 = 0.0;
        for j in 0..12 {
            let kj = k[j][i].re();
            s5 += E5[j] * kj;
            s3 += E3[j] * kj;
        }
        e5 += (s5 / scale) * (s5 / scale);
        e3 += (s3 / scale) * (s3 / scale);
    }
    let err = if e5 == 0.0 && e3 == 0.0 {
        0.0
    } else {
        h.abs() * e5 / ((e5 + 0.01 * e3) * N as f64).sqrt()
    };
    Attempt { y_new, k, err }
}

/// The 7th-order continuous extension of one accepted step on [t0, t0 + h].
#[derive(Clone, Copy, Debug)]
pub struct DenseStep<S, const N: usize> {
    /// Start of the step, s.
    pub t0: f64,
    /// Step size, s.
    pub h: f64,
    /// State at t0.
    pub y0: [S; N],
    /// Interpolation coefficients F0..F6 (SciPy's notation).
    f: [[S; N]; 7],
}

impl<S: Scalar, const N: usize> DenseStep<S, N> {
    /// Build the dense output of an accepted step (3 extra right-hand-side
    /// evaluations).
    pub(crate) fn build<F>(
        f: &mut F,
        t0: f64,
        h: f64,
        y0: &[S; N],
        y1: &[S; N],
        k: &Stages<S, N>,
    ) -> Self
    where
        F: FnMut(f64, &[S; N]) -> [S; N],
    {
        let mut ke = [[S::cst(0.0); N]; 16];
        ke[..13].copy_from_slice(k);
        for s in 13..16 {
            let ys = combine(y0, h, A[s], &ke[..s]);
            ke[s] = f(t0 + C[s] * h, &ys);
        }
        let mut coef = [[S::cst(0.0); N]; 7];
        for i in 0..N {
            let dy = y1[i] - y0[i];
            let f_old = ke[0][i];
            let f_new = ke[12][i];
            coef[0][i] = dy;
            coef[1][i] = f_old * h - dy;
            coef[2][i] = dy * 2.0 - (f_new + f_old) * h;
        }
        // Stages 1..=4 have zero weight in every dense-output row.
        const USED: [usize; 12] = [0, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15];
        for (r, drow) in D.iter().enumerate() {
            let mut acc = [S::cst(0.0); N];
            for j in USED {
                let d = drow[j];
                for (acc_i, k_ji) in acc.iter_mut().zip(&ke[j]) {
                    *acc_i += *k_ji * d;
                }
            }
            for (c, a) in coef[3 + r].iter_mut().zip(acc) {
                *c = a * h;
            }
        }
        DenseStep {
            t0,
            h,
            y0: *y0,
            f: coef,
        }
    }

    /// Interpolation coefficients F0..F6 (SciPy's notation): the state at
    /// fraction x is y0 + x (F0 + (1-x)(F1 + x(F2 + (1-x)(F3 + x(F4 +
    /// (1-x)(F5 + x F6)))))).
    pub fn coefficients(&self) -> &[[S; N]; 7] {
        &self.f
    }

    /// The same step with every number replaced by its real part.
    pub fn re(&self) -> DenseStep<f64, N> {
        DenseStep {
            t0: self.t0,
            h: self.h,
            y0: self.y0.map(|v| v.re()),
            f: self.f.map(|r| r.map(|v| v.re())),
        }
    }

    /// End of the step, s.
    pub fn t1(&self) -> f64 {
        self.t0 + self.h
    }

    /// State at the fraction `x` = (t - t0)/h of the step (`x` may itself carry
    /// derivatives, e.g. an event time that depends on parameters).
    #[inline]
    pub fn eval_frac(&self, x: S) -> [S; N] {
        let one_minus = -x + 1.0;
        let mut out = self.y0;
        for (i, o) in out.iter_mut().enumerate() {
            let mut acc = self.f[6][i];
            for r in (0..6).rev() {
                acc = self.f[r][i] + acc * if r % 2 == 0 { one_minus } else { x };
            }
            *o += acc * x;
        }
        out
    }

    /// State at time t (s), t in [t0, t0 + h].
    #[inline]
    pub fn eval(&self, t: f64) -> [S; N] {
        self.eval_frac(S::cst((t - self.t0) / self.h))
    }
}
