//! The linear theory's predictions for one partition of a sequence
//! experiment (docs/statistics.md §7.2).
//!
//! Linearised, the goal error of trial k is e_k = J_s d_k = Σ_i σ_i u_i y_i,k
//! with y_i = v_i·d the normal coordinates, and the law's normal part
//! −Σ_i γ_i v_i (u_iᵀe)/σ_i = −Σ_i γ_i v_i y_i, so the loop decouples: each
//! normal coordinate y_i is the scalar AR(1) of [`LinearModel`] with gain
//! γ_P,i, and each tangent coordinate b_j·d the one with γ_T, each driven by
//! the scaled noises projected on its direction (σ_w² = vᵀΣ_w v,
//! σ_η² = vᵀΣ_η v). The coordinates' noises are correlated (vᵀΣ_w v' ≠ 0), so
//! a goal component's error e_j = Σ_a σ_a u_a,j y_a has the variance of
//! [`Combination`] over the pairs of normal coordinates ([`CrossModel`]).

use super::CoordinateStats;
use crate::analysis::linear_theory::{Combination, CrossModel, LinearModel};
use crate::experiment::derived::SequenceDerived;
use crate::experiment::record::Record;
use airgem_core::gem::Manifold;

/// The process and execution noise covariances at multiplier 1 (n x n,
/// SI²).
pub(super) struct Noise {
    process: Vec<Vec<f64>>,
    execution: Option<Vec<Vec<f64>>>,
}

/// The linear models of one controller at one level.
pub(super) struct Models {
    /// Along each normal direction v_i.
    pub normals: Vec<LinearModel>,
    /// Along each tangent basis vector.
    pub tangents: Vec<LinearModel>,
    /// Every pair of normal coordinates (m > 1 only).
    pub pairs: Vec<Vec<CrossModel>>,
}

/// (theory, expected) of one statistic.
pub(super) type Prediction = (Option<f64>, Option<f64>);

/// The goal-error predictions of a partition.
pub(super) struct GoalPredictions {
    /// Of the goal error (m = 1); none for the distance (m > 1).
    pub mean: Prediction,
    /// See `mean`.
    pub std: Prediction,
    /// Each goal component's mean and std (m > 1 only).
    pub components: Vec<(Prediction, Prediction)>,
}

/// The covariance `cov` (n x n, SI²) at multiplier `mult`, scaled and
/// restricted to the subset: (S⁻¹ Σ S⁻¹)·mult², k x k.
fn scaled(gem: &Manifold, cov: &[Vec<f64>], mult: f64) -> Vec<Vec<f64>> {
    gem.subset
        .iter()
        .map(|&a| {
            gem.subset
                .iter()
                .map(|&b| cov[a][b] / (gem.scales[a] * gem.scales[b]) * mult * mult)
                .collect()
        })
        .collect()
}

/// vᵀ M v.
fn quadratic(m: &[Vec<f64>], v: &[f64]) -> f64 {
    m.iter()
        .zip(v)
        .map(|(row, vi)| vi * row.iter().zip(v).map(|(a, b)| a * b).sum::<f64>())
        .sum()
}

/// aᵀ M b.
fn bilinear(m: &[Vec<f64>], a: &[f64], b: &[f64]) -> f64 {
    m.iter()
        .zip(a)
        .map(|(row, ai)| ai * row.iter().zip(b).map(|(x, y)| x * y).sum::<f64>())
        .sum()
}

impl Noise {
    /// The recorded noises of `rec` (process) and of its sequence section
    /// `derived` (execution).
    pub(super) fn of(rec: &Record, derived: &SequenceDerived) -> Noise {
        Noise {
            process: rec.derived.covariance.values(),
            execution: derived.execution_covariance.as_ref().map(|c| c.values()),
        }
    }

    /// The models for gains `normal_gains` (one per normal direction) and
    /// `tangent_gain` at multiplier `mult`.
    pub(super) fn models(
        &self,
        rec: &Record,
        normal_gains: &[f64],
        tangent_gain: f64,
        mult: f64,
    ) -> Models {
        let gem = &rec.gem;
        let pw = scaled(gem, &self.process, mult);
        let pe = self.execution.as_ref().map(|c| scaled(gem, c, mult));
        let along = |v: &[f64], gain: f64| LinearModel {
            gain,
            process_var: quadratic(&pw, v),
            execution_var: pe.as_ref().map_or(0.0, |pe| quadratic(pe, v)),
        };
        let normals: Vec<LinearModel> = gem
            .normal_basis
            .iter()
            .zip(normal_gains)
            .map(|(v, g)| along(v, *g))
            .collect();
        let tangents = gem
            .tangent_basis
            .iter()
            .map(|b| along(b, tangent_gain))
            .collect();
        let pairs = if gem.m() > 1 {
            let basis = &gem.normal_basis;
            (0..basis.len())
                .map(|a| {
                    (0..basis.len())
                        .map(|b| CrossModel {
                            a: normals[a],
                            b: normals[b],
                            process_cov: bilinear(&pw, &basis[a], &basis[b]),
                            execution_cov: pe
                                .as_ref()
                                .map_or(0.0, |pe| bilinear(pe, &basis[a], &basis[b])),
                        })
                        .collect()
                })
                .collect()
        } else {
            Vec::new()
        };
        Models {
            normals,
            tangents,
            pairs,
        }
    }
}

/// The linear model's mean goal error of the line task: with γ_P > 0 the
/// loop integrates the goal error (δ_P moves by −γ_P e/|g_s| every trial),
/// so its mean is driven to 0 whatever f(q*) − y_T; without normal
/// correction it stays at f(q*) − y_T (m).
fn linear_mean_goal_error(rec: &Record, normal_gain: f64) -> f64 {
    if normal_gain > 0.0 {
        0.0
    } else {
        rec.y_star() - rec.line_target()
    }
}

/// The predictions of the goal error's statistics for `normal_gains`, from
/// the normal coordinates' models and statistics (their variances'
/// predictions), for `trials` trials per sequence and `present` sequences.
pub(super) fn goal_predictions(
    rec: &Record,
    models: &Models,
    normal_gains: &[f64],
    normals: &[CoordinateStats],
    (trials, present): (u64, u64),
) -> GoalPredictions {
    let gem = &rec.gem;
    if gem.m() == 1 {
        let g = gem.sensitivities[0];
        let std_of = |v: Option<f64>| v.filter(|v| *v >= 0.0).map(|v| g * v.sqrt());
        let mean = Some(linear_mean_goal_error(rec, normal_gains[0]));
        return GoalPredictions {
            mean: (mean, mean),
            std: (
                std_of(normals[0].variance.theory),
                std_of(normals[0].variance.expected),
            ),
            components: Vec::new(),
        };
    }
    // g(q*) − y_T, by goal component.
    let offset: Vec<f64> = match &rec.derived.goal_star {
        Some(g) => g
            .values()
            .iter()
            .zip(rec.target())
            .map(|(g, t)| g - t)
            .collect(),
        None => vec![f64::NAN; gem.m()],
    };
    let root = |v: Option<f64>| v.filter(|v| *v >= 0.0).map(f64::sqrt);
    let components = (0..gem.m())
        .map(|j| {
            // An uncorrected direction keeps its share u_a (u_aᵀ offset) of
            // the offset; a corrected one integrates it away.
            let mean: f64 = gem
                .goal_directions
                .iter()
                .zip(normal_gains)
                .filter(|(_, g)| **g == 0.0)
                .map(|(u, _)| u[j] * u.iter().zip(&offset).map(|(a, b)| a * b).sum::<f64>())
                .fold(0.0, |a, b| a + b);
            let coefficients: Vec<f64> = gem
                .sensitivities
                .iter()
                .zip(&gem.goal_directions)
                .map(|(s, u)| s * u[j])
                .collect();
            let z = Combination {
                pairs: &models.pairs,
                coefficients: &coefficients,
            };
            let std = (
                root(z.stationary_variance()),
                root(z.expected_variance(trials as usize, present.max(1))),
            );
            ((Some(mean), Some(mean)), std)
        })
        .collect();
    GoalPredictions {
        mean: (None, None),
        std: (None, None),
        components,
    }
}
