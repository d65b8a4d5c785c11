//! `"linearization": "sample_mean"`: the GEM's normal space at a level's
//! sample mean of q instead of at q*, as standard UCM analyses linearize.
//!
//! Invariant: the basis is the one [`Manifold::new`] builds from the exact
//! Jacobian at the sample mean, with the experiment's scales and subset, so
//! it is q*'s normal basis whenever the mean is q*; for the line task (one
//! normal) the gradient, the normal and the tilt are computed exactly as
//! before tasks were values, so its bytes do not change.

use crate::experiment::record::Record;
use airgem_core::gem::{gradient, Manifold};
use airgem_core::task::{TaskVector, N_TASK};

/// The normal basis at the sample mean `mean` of q (n components), and its
/// tilt from q*'s normal space in degrees: for the line task's one normal
/// the angle between the two normals (as every earlier release); for
/// another task the largest principal angle between the two normal spaces,
/// acos of the smallest singular value of B*ᵀB. `None` when a mean is missing, or the Jacobian there cannot be
/// computed or has not full rank.
pub(crate) fn sample_mean_basis(
    rec: &Record,
    mean: &[Option<f64>],
) -> Option<(Vec<Vec<f64>>, f64)> {
    let q: Vec<f64> = mean.iter().copied().collect::<Option<_>>()?;
    let gem = &rec.gem;
    let q_star_basis = &gem.normal_basis;
    if rec.geometry.is_some() {
        let n = line_normal(rec, &q)?;
        let cos: f64 = n.iter().zip(&q_star_basis[0]).map(|(a, b)| a * b).sum();
        return Some((vec![n], cos.clamp(-1.0, 1.0).acos().to_degrees()));
    }
    let (_, jac) = rec.manifest.task_model().jacobian(&q).ok()?;
    let at_mean = Manifold::new(gem.spec, &q, &jac, &gem.scales, &gem.subset).ok()?;
    let basis = at_mean.normal_basis;
    // C = B*ᵀ B (m x m): its singular values are the cosines of the
    // principal angles.
    let c: Vec<Vec<f64>> = q_star_basis
        .iter()
        .map(|a| {
            basis
                .iter()
                .map(|b| a.iter().zip(b).map(|(x, y)| x * y).sum())
                .collect()
        })
        .collect();
    let cos = smallest_singular_value(&c)?;
    Some((basis, cos.clamp(-1.0, 1.0).acos().to_degrees()))
}

/// The line task's unit normal over the subset at `q` (scaled).
fn line_normal(rec: &Record, q: &[f64]) -> Option<Vec<f64>> {
    let q: [f64; N_TASK] = q.try_into().ok()?;
    let g = gradient(&TaskVector(q), &rec.manifest.shot_config()).ok()?;
    let geo = rec.line();
    let gs: Vec<f64> = geo
        .subset
        .iter()
        .map(|c| geo.scales[c.index()] * g.grad[c.index()])
        .collect();
    let norm = gs.iter().map(|x| x * x).sum::<f64>().sqrt();
    (norm > 0.0 && norm.is_finite()).then(|| gs.iter().map(|x| x / norm).collect())
}

/// The smallest singular value of a square matrix of order 1 or 2 (closed
/// form: |c| or the square root of the smaller eigenvalue of CᵀC).
fn smallest_singular_value(c: &[Vec<f64>]) -> Option<f64> {
    match c.len() {
        1 => Some(c[0][0].abs()),
        2 => {
            let (a, b, cc, d) = (c[0][0], c[0][1], c[1][0], c[1][1]);
            // CᵀC = [[p, r], [r, s]].
            let p = a * a + cc * cc;
            let s = b * b + d * d;
            let r = a * b + cc * d;
            let half_tr = 0.5 * (p + s);
            let disc = (0.25 * (p - s) * (p - s) + r * r).sqrt();
            Some((half_tr - disc).max(0.0).sqrt())
        }
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::smallest_singular_value;

    #[test]
    fn the_smallest_singular_value_of_a_rotation_and_a_scaling() {
        let t: f64 = 0.3;
        let rot = vec![vec![t.cos(), -t.sin()], vec![t.sin(), t.cos()]];
        assert!((smallest_singular_value(&rot).unwrap() - 1.0).abs() < 1e-15);
        // The principal angles of span{e1, e2} and span{e1, cos t e2 + sin t e3}:
        // B*ᵀB = diag(1, cos t).
        let tilt = vec![vec![1.0, 0.0], vec![0.0, t.cos()]];
        assert!((smallest_singular_value(&tilt).unwrap() - t.cos()).abs() < 1e-15);
        // A rotated diag(3, 0.5): the singular values do not depend on rotations.
        let (c, s) = (0.7f64.cos(), 0.7f64.sin());
        let m = vec![vec![3.0 * c, -0.5 * s], vec![3.0 * s, 0.5 * c]];
        assert!((smallest_singular_value(&m).unwrap() - 0.5).abs() < 1e-14);
        assert_eq!(smallest_singular_value(&[vec![-0.5]]), Some(0.5));
        assert_eq!(smallest_singular_value(&vec![vec![1.0; 3]; 3]), None);
    }
}
