//! Motor noise inside the movement: signal-dependent and constant noise on
//! each joint moment, as continuous piecewise-linear processes of time.
//!
//! On each joint moment j in {O, A} the arm receives
//!
//! ```text
//! tau_j(t) = tau_cmd,j(t) (1 + c_sd eps_j(t)) + sigma_0 eta_j(t),
//! ```
//!
//! where eps_j and eta_j are the piecewise-linear interpolants of i.i.d.
//! N(0, 1) values at the knots t_k = k knot, k = 0, 1, 2, ...: on
//! [t_k, t_k+1), with w = (t - t_k) / knot,
//!
//! ```text
//! e(t) = (1 - w) e_k + w e_k+1,
//! ```
//!
//! so the value at a knot is e_k from both sides. Every knot is a
//! breakpoint of the right-hand side (the integration stops and restarts
//! there, [`crate::batch::Batched::next_breakpoint`]), so a shot's steps
//! never straddle a kink of the noise, and its result does not depend on
//! step sizes or on the lane it runs in.
//!
//! # The generator
//!
//! The knot values of a shot come from its `key` (the caller's, one per
//! shot) through a counter-based generator: no state, any knot of any shot
//! computed directly. The pair (eps_O, eps_A) (process 0) or (eta_O,
//! eta_A) (process 1) at knot k is one Box-Muller pair from two uniforms,
//! each the 53 high bits of a splitmix64 output: the splitmix64 sequence of
//! seed mix(key ^ SALT) at position 4 k + 2 process + draw ([`uniform`]).
//! The Box-Muller transform `sqrt(-2 ln u1) (cos, sin)(2 pi u2)` is
//! computed with IEEE-exact operations only (+, -, *, /, sqrt) and the
//! crate's own elementary functions: [`ln`] here (a decomposition into
//! exponent and mantissa and the atanh series, exact-operation only,
//! within 2 ulp of the true logarithm over (0, 1], tested against `f64::ln`)
//! and [`crate::sincos::sin_cos`] (within 1 ulp). So the knot values are the
//! same bits on every platform, in every lane and every build (pinned in
//! the tests). The uniforms lie in (0, 1) (never 0), so |e_k| <= 8.6.
//!
//! Invariant: with c_sd = sigma_0 = 0 the noise is off ([`MotorNoise::is_off`])
//! and a noisy task runs its noiseless task's path, chosen once per shot,
//! bit for bit ([`crate::task::noisy`]); a noise with c_sd > 0 or
//! sigma_0 > 0 passes [`MotorNoise::validate`].

use crate::error::ShotError;
use crate::lanes::{Lane, Real};

/// The motor noise of a configuration (module documentation).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MotorNoise {
    /// Signal-dependent coefficient c_sd (dimensionless, >= 0).
    pub c_sd: f64,
    /// Constant noise sigma_0, N m (>= 0).
    pub sigma_0: f64,
    /// The knot spacing, s (>= [`MIN_KNOT`]; default 0.01).
    pub knot: f64,
}

impl Default for MotorNoise {
    /// No noise, knots every 10 ms.
    fn default() -> Self {
        MotorNoise {
            c_sd: 0.0,
            sigma_0: 0.0,
            knot: 0.01,
        }
    }
}

/// The smallest knot spacing accepted, s (a shot of 1 s then has a million
/// pieces; a finer one would mostly restart the integrator).
pub const MIN_KNOT: f64 = 1e-6;

impl MotorNoise {
    /// Is the noise off (c_sd = sigma_0 = 0)?
    pub fn is_off(&self) -> bool {
        self.c_sd == 0.0 && self.sigma_0 == 0.0
    }

    /// c_sd and sigma_0 finite and >= 0, the knot finite and >= [`MIN_KNOT`]
    /// ([`ShotError::InvalidInput`]).
    pub fn validate(&self) -> Result<(), ShotError> {
        for (field, v) in [("noise.c_sd", self.c_sd), ("noise.sigma_0", self.sigma_0)] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(ShotError::InvalidInput {
                    field,
                    value: v,
                    reason: "the motor noise's size must be finite and >= 0",
                });
            }
        }
        if !(self.knot.is_finite() && self.knot >= MIN_KNOT) {
            return Err(ShotError::InvalidInput {
                field: "noise.knot",
                value: self.knot,
                reason: "the noise's knot spacing must be finite and >= 1e-6 s",
            });
        }
        Ok(())
    }

    /// The time of knot k, s.
    #[inline(always)]
    pub fn knot_time(&self, k: u64) -> f64 {
        k as f64 * self.knot
    }

    /// The index k of the knot interval [t_k, t_k+1) that holds `t` >= 0
    /// (exact: t_k <= t < t_k+1 in floating point).
    pub fn knot_index(&self, t: f64) -> u64 {
        let mut k = (t / self.knot).floor().max(0.0) as u64;
        while k > 0 && self.knot_time(k) > t {
            k -= 1;
        }
        while self.knot_time(k + 1) <= t {
            k += 1;
        }
        k
    }

    /// The first knot after `t` (s).
    #[inline(always)]
    pub fn next_knot(&self, t: f64) -> f64 {
        self.knot_time(self.knot_index(t) + 1)
    }

    /// The applied moment of commanded moment `m` with the noise values
    /// `eps` and `eta` (module documentation).
    #[inline(always)]
    pub fn apply<V: Real>(&self, m: V, eps: V, eta: V) -> V {
        m * (eps * self.c_sd + 1.0) + eta * self.sigma_0
    }
}

/// The noise of one shot: the configuration and the shot's key.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NoiseSeries {
    /// The noise.
    pub noise: MotorNoise,
    /// The shot's key.
    pub key: u64,
}

impl NoiseSeries {
    /// The values at knot k: [eps_O, eps_A, eta_O, eta_A].
    pub fn knot(&self, k: u64) -> [f64; 4] {
        knot_values(self.key, k)
    }

    /// The interpolated values [eps_O, eps_A, eta_O, eta_A] at `t` >= 0.
    pub fn at(&self, t: f64) -> [f64; 4] {
        let k = self.noise.knot_index(t);
        interpolate(
            t,
            self.noise.knot_time(k),
            self.noise.knot,
            &self.knot(k),
            &self.knot(k + 1),
        )
    }
}

/// (1 - w) a + w b with w = (t - t_k) / knot, component by component (the
/// operations every path uses).
#[inline(always)]
pub fn interpolate<V: Real>(t: V, t_k: V, knot: f64, a: &[V; 4], b: &[V; 4]) -> [V; 4] {
    let w = (t - t_k) / knot;
    let u = -w + 1.0;
    std::array::from_fn(|i| a[i] * u + b[i] * w)
}

/// The knot values of one piece, lane by lane: the piece's knot time and
/// the values at both ends of its knot interval.
#[derive(Clone, Copy, Debug)]
pub struct KnotLanes<V> {
    /// t_k, s.
    pub t_k: V,
    /// [eps_O, eps_A, eta_O, eta_A] at t_k.
    pub a: [V; 4],
    /// The same at t_k+1.
    pub b: [V; 4],
}

impl<V: Lane> KnotLanes<V> {
    /// All zero.
    pub fn zero() -> Self {
        let z = V::splat(0.0);
        KnotLanes {
            t_k: z,
            a: [z; 4],
            b: [z; 4],
        }
    }

    /// Set lane `i` to `v`.
    #[inline(always)]
    pub fn set(&mut self, i: usize, v: &KnotLanes<f64>) {
        self.t_k.set(i, v.t_k);
        for c in 0..4 {
            self.a[c].set(i, v.a[c]);
            self.b[c].set(i, v.b[c]);
        }
    }

    /// Lane `i`.
    #[inline(always)]
    pub fn get(&self, i: usize) -> KnotLanes<f64> {
        KnotLanes {
            t_k: self.t_k.get(i),
            a: self.a.map(|v| v.get(i)),
            b: self.b.map(|v| v.get(i)),
        }
    }
}

impl KnotLanes<f64> {
    /// The piece of `series` that starts at `t0`.
    pub fn piece(series: &NoiseSeries, t0: f64) -> Self {
        let k = series.noise.knot_index(t0);
        KnotLanes {
            t_k: series.noise.knot_time(k),
            a: series.knot(k),
            b: series.knot(k + 1),
        }
    }
}

/// Salt of the key (the fractional part of pi's bits), so that key 0 is
/// no special seed.
const SALT: u64 = 0x243F_6A88_85A3_08D3;
/// splitmix64's increment (2^64 / golden ratio).
const GOLDEN: u64 = 0x9E37_79B9_7F4A_7C15;

/// splitmix64's output function.
#[inline(always)]
fn mix(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The uniform in (0, 1) of (`key`, knot `k`, `process` 0 or 1, `draw` 0
/// or 1): (53 high bits + 1/2) 2^-53 of the splitmix64 sequence of seed
/// mix(key ^ SALT) at position 4 k + 2 process + draw.
pub fn uniform(key: u64, k: u64, process: u64, draw: u64) -> f64 {
    let seed = mix(key ^ SALT);
    let n = (k << 2) | (process << 1) | draw;
    let x = mix(seed.wrapping_add(n.wrapping_add(1).wrapping_mul(GOLDEN)));
    ((x >> 11) as f64 + 0.5) * (1.0 / (1u64 << 53) as f64)
}

/// ln 2 split for the exponent's part: the high part has 32 significant
/// bits, so e ln2_hi is exact for |e| < 2^21.
#[allow(clippy::excessive_precision)]
const LN2_HI: f64 = 6.931_471_803_691_238_164_9e-1;
#[allow(clippy::excessive_precision)]
const LN2_LO: f64 = 1.908_214_929_270_587_700_02e-10;

/// The natural logarithm of a positive normal `x` with IEEE-exact
/// operations only: x = m 2^e with m in [sqrt(1/2), sqrt(2)), s = (m - 1) /
/// (m + 1), ln m = 2 atanh s = 2 s (1 + s^2/3 + s^4/5 + ...), 13 terms
/// (|s| <= 0.1716, the first omitted term is below 1e-19 of the sum); e ln 2
/// is added in two parts. Within 2 ulp of the true value (tested). Not for
/// 0, subnormals, negatives, infinities or NaN (the generator never gives
/// them); returns NaN for those.
pub fn ln(x: f64) -> f64 {
    if !(x.is_finite() && x >= f64::MIN_POSITIVE) {
        return f64::NAN;
    }
    let bits = x.to_bits();
    let mut e = ((bits >> 52) & 0x7ff) as i64 - 1023;
    let mut m = f64::from_bits((bits & ((1u64 << 52) - 1)) | (1023u64 << 52));
    if m > std::f64::consts::SQRT_2 {
        m *= 0.5;
        e += 1;
    }
    let s = (m - 1.0) / (m + 1.0);
    let s2 = s * s;
    // 1 + s2/3 + ... + s2^12/25 by Horner.
    let mut p = 1.0 / 25.0;
    for n in (0..12).rev() {
        p = p * s2 + 1.0 / (2 * n + 1) as f64;
    }
    let ef = e as f64;
    // The small parts first, then the large.
    (ef * LN2_LO + 2.0 * s * p) + ef * LN2_HI
}

/// The four knot values [eps_O, eps_A, eta_O, eta_A] of `key` at knot
/// `k`: one Box-Muller pair per process (module documentation).
pub fn knot_values(key: u64, k: u64) -> [f64; 4] {
    let pair = |process: u64| {
        let u1 = uniform(key, k, process, 0);
        let u2 = uniform(key, k, process, 1);
        let r = (-2.0 * ln(u1)).sqrt();
        let (s, c) = crate::sincos::sin_cos(std::f64::consts::TAU * u2);
        (r * c, r * s)
    };
    let (e_o, e_a) = pair(0);
    let (n_o, n_a) = pair(1);
    [e_o, e_a, n_o, n_a]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ln_is_within_2_ulp_of_the_platforms() {
        let mut worst = 0.0f64;
        let mut k = 0u64;
        while k < 200_000 {
            let u = uniform(7, k, 0, 0);
            for v in [u, u * 1e-300, 1.0 - u * 1e-10, 1.0 + u, u * 1e10] {
                let (a, b) = (ln(v), v.ln());
                let ulp = f64::EPSILON * b.abs().max(f64::MIN_POSITIVE);
                if b != 0.0 {
                    worst = worst.max((a - b).abs() / ulp);
                }
            }
            k += 1;
        }
        assert!(worst <= 2.0, "{worst} ulp");
        assert_eq!(ln(1.0), 0.0);
        assert!(ln(0.0).is_nan() && ln(-1.0).is_nan() && ln(f64::NAN).is_nan());
    }

    #[test]
    fn knot_indices_are_exact() {
        let n = MotorNoise {
            knot: 0.01,
            ..MotorNoise::default()
        };
        for k in 0..10_000u64 {
            let t = n.knot_time(k);
            assert_eq!(n.knot_index(t), k);
            assert_eq!(n.next_knot(t), n.knot_time(k + 1));
            let mid = t + 0.5 * n.knot;
            assert_eq!(n.knot_index(mid), k);
        }
    }
}
