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
