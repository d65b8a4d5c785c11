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
