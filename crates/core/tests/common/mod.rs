//! Helpers shared by the core's integration tests (each defined once).

#![allow(dead_code)] // each test crate uses its own subset

use airgem_core::ode::Dop853;
use airgem_core::task::{Component, TaskVector};

/// The integrator with `rtol = atol = tol`.
pub fn tol(tol: f64) -> Dop853 {
    Dop853 {
        rtol: tol,
        atol: tol,
        ..Dop853::default()
    }
}

/// Rotate a point clockwise by alpha (the angle convention's positive sense).
pub fn rotate_cw(p: [f64; 2], alpha: f64) -> [f64; 2] {
    let (s, c) = alpha.sin_cos();
    [p[0] * c + p[1] * s, p[1] * c - p[0] * s]
}

/// Table 3's q* with component `c` set to `v`.
pub fn q_with(c: Component, v: f64) -> TaskVector {
    let mut q = TaskVector::TABLE3;
    q.set(c, v);
    q
}

/// The dot product of two vectors of one length.
pub fn dot(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// Deterministic SplitMix64 (no dev-dependency needed).
pub struct SplitMix64(pub u64);

impl SplitMix64 {
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [lo, hi) with 53 random bits.
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        let u = (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
        lo + (hi - lo) * u
    }

    /// Uniform in (0, 1) with 53 random bits: the midpoints of the 2^53
    /// cells, never 0 (its logarithm is finite).
    pub fn open_unit(&mut self) -> f64 {
        ((self.next_u64() >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }

    /// Standard normal by Box-Muller from two [`Self::open_unit`] draws
    /// (the cosine one of the pair).
    pub fn normal(&mut self) -> f64 {
        let u1 = self.open_unit();
        let u2 = self.open_unit();
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }
}

/// A seeded uniform stream on [lo, hi) ([`SplitMix64`] from `seed`).
pub fn uniform_stream(seed: u64, lo: f64, hi: f64) -> impl FnMut() -> f64 {
    let mut rng = SplitMix64(seed);
    move || rng.uniform(lo, hi)
}

/// xorshift64*: deterministic, dependency-free.
pub struct Xorshift64Star(pub u64);

impl Xorshift64Star {
    /// Seeded with `seed` (0, a fixed point of xorshift, is taken as 1).
    pub fn new(seed: u64) -> Self {
        Xorshift64Star(seed.max(1))
    }

    pub fn next_u64(&mut self) -> u64 {
        let mut x = self.0;
        x ^= x >> 12;
        x ^= x << 25;
        x ^= x >> 27;
        self.0 = x;
        x.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }

    /// Uniform in [0, 1) with 53 random bits.
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in [a, b).
    pub fn range(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.uniform()
    }

    /// Standard normal by Box-Muller (one of the pair; simple and sufficient).
    pub fn normal(&mut self) -> f64 {
        let u1 = 1.0 - self.uniform(); // (0, 1]
        let u2 = self.uniform();
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }
}

/// theta(t) = a + c3 t^3 + c4 t^4 + c5 t^5 with theta(T) = b, theta'(T) = v,
/// theta''(T) = 0 (Cramer's rule on the 3x3 system): the coefficients
/// [c3, c4, c5] of the independent integrations' joint plans.
pub fn quintic(a: f64, b: f64, v: f64, tf: f64) -> [f64; 3] {
    let m = [
        [tf.powi(3), tf.powi(4), tf.powi(5)],
        [3.0 * tf * tf, 4.0 * tf.powi(3), 5.0 * tf.powi(4)],
        [6.0 * tf, 12.0 * tf * tf, 20.0 * tf.powi(3)],
    ];
    let r = [b - a, v, 0.0];
    let det3 = |m: [[f64; 3]; 3]| {
        m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
            - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
    };
    let d = det3(m);
    std::array::from_fn(|k| {
        let mut mk = m;
        for i in 0..3 {
            mk[i][k] = r[i];
        }
        det3(mk) / d
    })
}

/// The mass matrix and velocity terms of two uniform rods (length `l`,
/// mass `m`) with a point mass `ml` at the mallet, at the state `y` =
/// [th1, w1, th2, w2, …], so that M(d) [a1, a2] + C = Q; the rods' and the
/// load's Lagrangians written separately (not in the engine's combined
/// coefficients):
///
/// ```text
/// T = m L^2 (2/3 w1^2 + 1/2 cos d w1 w2 + 1/6 w2^2)
///   + 1/2 m_L L^2 (w1^2 + 2 cos d w1 w2 + w2^2),   d = th1 - th2.
/// ```
pub fn lagrangian(l: f64, m: f64, ml: f64, y: &[f64]) -> ([[f64; 2]; 2], [f64; 2]) {
    let (sd, cd) = (y[0] - y[2]).sin_cos();
    let l2 = l * l;
    let rods = [
        [4.0 / 3.0 * m * l2, 0.5 * m * l2 * cd],
        [0.5 * m * l2 * cd, m * l2 / 3.0],
    ];
    let point = [[ml * l2, ml * l2 * cd], [ml * l2 * cd, ml * l2]];
    let mm = [
        [rods[0][0] + point[0][0], rods[0][1] + point[0][1]],
        [rods[1][0] + point[1][0], rods[1][1] + point[1][1]],
    ];
    // d/dt dT/dw - dT/dth beyond M a: rods m L^2/2 sin d (w2^2, -w1^2),
    // load m_L L^2 sin d (w2^2, -w1^2).
    let c = [
        0.5 * m * l2 * sd * y[3] * y[3] + ml * l2 * sd * y[3] * y[3],
        -0.5 * m * l2 * sd * y[1] * y[1] - ml * l2 * sd * y[1] * y[1],
    ];
    (mm, c)
}
