//! The summary of a sequence experiment: one [`TrialSummary`] per
//! controller and level, streamed over the verified trial parts, with 95%
//! bootstrap intervals over sequences and the linear theory's predictions.
//!
//! Every sequence is one series per coordinate: δ_P (the `normal` column)
//! and each tangent coordinate `t{i}`. The estimators (lag-1
//! autocorrelation, error-correction slope, DFA1 exponent, variance) are
//! those of [`crate::analysis::series`]; the tangent estimates are also
//! averaged over the tangent basis. Goal-error statistics use the ok
//! trials. Intervals: the block bootstrap of [`crate::analysis::bootstrap`]
//! with sequences as units (B = [`REPLICATES`], seeded by the manifest seed
//! and the partition), so they are deterministic. Predictions: for each
//! coordinate, the [`LinearModel`] with the controller's gain and the
//! scaled process and execution variances along it; `theory` is its
//! stationary (N → ∞) value and `expected` the exact expectation of the
//! estimator for N trials from d_0 = 0.

use crate::analysis::bootstrap::{intervals, REPLICATES};
use crate::analysis::level::Interval;
use crate::analysis::linear_theory::{Expected, LinearModel};
use crate::analysis::moments::Moments;
use crate::analysis::reduce::{reduce, Blocked, UnitStats};
use crate::analysis::series::{dfa_windows, SeriesStats};
use crate::experiment::record::matrix7;
use crate::experiment::record::Record;
use crate::store::schema::{Rows, TrialRows};
use crate::store::{Dataset, DatasetError};
use airgem_core::status::Status;
use airgem_core::task::N_TASK;

/// One statistic: its estimate, 95% bootstrap interval and the linear
/// theory's stationary value and finite-N expectation.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Stat {
    /// The estimate from the data.
    pub estimate: Option<f64>,
    /// Its 95% bootstrap interval over sequences.
    pub ci: Interval,
    /// The linear theory's stationary (N → ∞) value.
    pub theory: Option<f64>,
    /// The linear theory's expectation of the estimator for the
    /// experiment's N trials per sequence, from d_0 = 0.
    pub expected: Option<f64>,
}

/// The temporal statistics of one coordinate's series.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct CoordinateStats {
    /// Lag-1 autocorrelation (dimensionless).
    pub lag1: Stat,
    /// Error-correction slope of Δδ on δ (dimensionless).
    pub slope: Stat,
    /// DFA1 exponent α (dimensionless).
    pub dfa_alpha: Stat,
    /// Variance over all trials (scaled units squared).
    pub variance: Stat,
    /// DFA fluctuation F(n) per window size (scaled units).
    pub fluctuation: Vec<Option<f64>>,
    /// The linear theory's expectation of F(n).
    pub fluctuation_expected: Vec<Option<f64>>,
}

/// The summary of one controller at one level.
#[derive(Clone, Debug, PartialEq)]
pub struct TrialSummary {
    /// Controller index.
    pub controller: usize,
    /// Controller name.
    pub name: String,
    /// Its law (`gem`, `lq`, `none`).
    pub law: String,
    /// γ_P applied (dimensionless).
    pub normal_gain: f64,
    /// γ_T applied (dimensionless).
    pub tangent_gain: f64,
    /// Level index.
    pub level: u32,
    /// Noise multiplier (dimensionless).
    pub noise: f64,
    /// Planned sequences.
    pub sequences: u64,
    /// Sequences found on disk.
    pub present: u64,
    /// Trials per sequence.
    pub trials: u64,
    /// `ok` trials.
    pub ok: u64,
    /// Trials per failure class, in [`Status::FAILURES`](airgem_core::status::Status::FAILURES) order.
    pub failures: [u64; 4],
    /// δ_P, the signed normal deviation.
    pub normal: CoordinateStats,
    /// Each tangent coordinate t_i, in basis order.
    pub tangent: Vec<CoordinateStats>,
    /// Lag-1, slope and DFA α averaged over the tangent basis (`variance`
    /// is the mean variance per tangent direction).
    pub tangent_mean: CoordinateStats,
    /// Mean goal error of ok trials, m (theory: 0 with normal correction,
    /// which integrates the goal error away; f(q*) − y_T without).
    pub mean_goal_error: Stat,
    /// Std of the goal error of ok trials, m (theory: |g_s|·sqrt(Var δ_P)).
    pub std_goal_error: Stat,
    /// |g_s| / sqrt(γ_P(2 − γ_P)): the goal-error std per unit std of the
    /// process noise along n, m (None when γ_P = 0).
    pub body_goal_sensitivity: Option<f64>,
    /// DFA window sizes, trials.
    pub windows: Vec<usize>,
}

/// The mergeable statistics of a set of whole sequences.
#[derive(Clone, Debug, PartialEq)]
struct BlockStats {
    sequences: u64,
    ok: u64,
    failures: [u64; 4],
    goal: Moments,
    normal: SeriesStats,
    tangent: Vec<SeriesStats>,
}

impl BlockStats {
    fn new(windows: &[usize], dims: usize) -> BlockStats {
        BlockStats {
            sequences: 0,
            ok: 0,
            failures: [0; 4],
            goal: Moments::default(),
            normal: SeriesStats::new(windows),
            tangent: vec![SeriesStats::new(windows); dims],
        }
    }

    /// Add the sequence in rows `r` of `rows`.
    fn push_sequence(&mut self, rows: &Rows, r: std::ops::Range<usize>) {
        self.sequences += 1;
        for i in r.clone() {
            match (rows.status[i], rows.goal_error[i]) {
                (Status::Ok, Some(e)) => {
                    self.ok += 1;
                    self.goal.push(e);
                }
                (s, _) => {
                    if let Some(j) = s.failure_index() {
                        self.failures[j] += 1;
                    }
                }
            }
        }
        self.normal.push_series(&rows.normal[r.clone()]);
        for (t, col) in self.tangent.iter_mut().zip(&rows.tangent_coords) {
            t.push_series(&col[r.clone()]);
        }
    }

    fn merge_stats(&mut self, o: &BlockStats) {
        self.sequences += o.sequences;
        self.ok += o.ok;
        for (a, b) in self.failures.iter_mut().zip(o.failures) {
            *a += b;
        }
        self.goal.merge(&o.goal);
        self.normal.merge(&o.normal);
        for (a, b) in self.tangent.iter_mut().zip(&o.tangent) {
            a.merge(b);
        }
    }

    /// The bootstrapped statistics, in this order: for δ_P and then each
    /// tangent coordinate its lag-1, slope, α and variance; then the
    /// tangent means of those four; then the goal error's mean and std.
    fn stats(&self) -> Vec<Option<f64>> {
        let four = |s: &SeriesStats| [s.lag1(), s.slope(), s.dfa_alpha(), s.variance()];
        let mut v: Vec<Option<f64>> = four(&self.normal).to_vec();
        let per: Vec<[Option<f64>; 4]> = self.tangent.iter().map(four).collect();
        for p in &per {
            v.extend(p);
        }
        for j in 0..4 {
            v.push(mean_of(per.iter().map(|p| p[j])));
        }
        v.push(self.goal.mean());
        v.push(self.goal.std());
        v
    }
}

/// The mean of values that are all defined (None if any is not, or none).
fn mean_of(values: impl Iterator<Item = Option<f64>>) -> Option<f64> {
    let v: Option<Vec<f64>> = values.collect();
    let v = v.filter(|v| !v.is_empty())?;
    Some(v.iter().sum::<f64>() / v.len() as f64)
}

impl UnitStats for BlockStats {
    type Context = ();

    fn push(&mut self, _: &(), rows: &Rows, r: std::ops::Range<usize>) {
        self.push_sequence(rows, r);
    }

    fn merge(&mut self, later: &BlockStats) {
        self.merge_stats(later);
    }
}

/// The scaled covariance of a noise over the subset at `mult`:
/// (S⁻¹ Σ S⁻¹)·mult² restricted to the subset, as a k×k matrix.
fn scaled_covariance(rec: &Record, cov: &[[f64; N_TASK]; N_TASK], mult: f64) -> Vec<Vec<f64>> {
    let geo = rec.line();
    geo.subset
        .iter()
        .map(|a| {
            geo.subset
                .iter()
                .map(|b| {
                    cov[a.index()][b.index()] / (geo.scales[a.index()] * geo.scales[b.index()])
                        * mult
                        * mult
                })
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

/// The linear model's mean goal error: with γ_P > 0 the loop integrates
/// the goal error (δ_P moves by −γ_P e/|g_s| every trial), so its mean is
/// driven to 0 whatever f(q*) − y_T; without normal correction it stays at
/// f(q*) − y_T (m).
fn linear_mean_goal_error(rec: &Record, normal_gain: f64) -> f64 {
    if normal_gain > 0.0 {
        0.0
    } else {
        rec.y_star() - rec.line_target()
    }
}

/// One coordinate's statistics: the estimates `est` (lag-1, slope, α,
/// variance) with their intervals `ci`, beside what `model` predicts for
/// its estimators (`expected` from [`LinearModel::expected`]).
fn coordinate(
    est: [Option<f64>; 4],
    ci: &[Interval],
    model: LinearModel,
    expected: Expected,
    s: &SeriesStats,
) -> CoordinateStats {
    let stat = |j: usize, theory: Option<f64>, expected: Option<f64>| Stat {
        estimate: est[j],
        ci: ci[j],
        theory,
        expected,
    };
    CoordinateStats {
        lag1: stat(0, model.stationary_lag1(), expected.lag1),
        slope: stat(1, model.stationary_slope(), expected.slope),
        dfa_alpha: stat(2, None, expected.dfa_alpha),
        variance: stat(3, model.stationary_variance(), expected.variance),
        fluctuation: s.fluctuation(),
        fluctuation_expected: expected.fluctuation,
    }
}

/// The summary of every controller at every level, streamed over the
/// verified trial parts on disk (missing parts count as not present; a
/// damaged or foreign part is an error, never skipped).
pub fn summarize_trials(ds: &Dataset) -> Result<Vec<TrialSummary>, DatasetError> {
    ds.refuse_strays()?;
    let rec = ds.record();
    let m = &rec.manifest;
    let (Some(spec), Some(derived)) = (m.sequence(), rec.derived.sequence.as_ref()) else {
        return Ok(Vec::new());
    };
    let geo = rec.line();
    let dims = geo.tangent_basis.len();
    let windows = dfa_windows(spec.trials as usize);
    let process = rec.covariance();
    let execution: Option<[[f64; N_TASK]; N_TASK]> = derived
        .execution_covariance
        .as_ref()
        .map(|c| matrix7(&c.values()));
    let mut out = Vec::new();
    for (ci, gains) in derived.gains.iter().enumerate() {
        for (level, &mult) in rec.levels().iter().enumerate() {
            let empty = Blocked::new(
                (),
                spec.sequences,
                spec.trials as usize,
                BlockStats::new(&windows, dims),
            );
            let acc = reduce::<TrialRows, _>(ds, ci, level, empty)?.dense();
            let mut total = BlockStats::new(&windows, dims);
            acc.iter().for_each(|b| total.merge_stats(b));
            let partition = (ci * rec.levels().len() + level) as u64;
            let boot = intervals(
                &acc,
                |b| b.sequences == 0,
                || BlockStats::new(&windows, dims),
                BlockStats::merge_stats,
                BlockStats::stats,
                (m.seed, partition),
                REPLICATES,
            );
            let est = total.stats();
            let pw = scaled_covariance(rec, &process, mult);
            let pe = execution.map(|c| scaled_covariance(rec, &c, mult));
            let along = |v: &[f64], gain: f64| LinearModel {
                gain,
                process_var: quadratic(&pw, v),
                execution_var: pe.as_ref().map_or(0.0, |pe| quadratic(pe, v)),
            };
            let (gp, gt) = (gains.normal_gain, gains.tangent_gain);
            let present = total.sequences;
            let predict = |model: LinearModel| {
                let expected = model.expected(spec.trials as usize, present.max(1), &windows);
                (model, expected)
            };
            let four = |j: usize| -> [Option<f64>; 4] { std::array::from_fn(|i| est[4 * j + i]) };
            let (model, expected) = predict(along(&geo.normal, gp));
            let normal = coordinate(four(0), &boot[0..4], model, expected, &total.normal);
            let tangent: Vec<CoordinateStats> = geo
                .tangent_basis
                .iter()
                .zip(&total.tangent)
                .enumerate()
                .map(|(i, (b, s))| {
                    let (model, expected) = predict(along(b, gt));
                    coordinate(
                        four(i + 1),
                        &boot[4 * (i + 1)..4 * (i + 2)],
                        model,
                        expected,
                        s,
                    )
                })
                .collect();
            let base = 4 * (dims + 1);
            let mean_stat = |j: usize, pick: fn(&CoordinateStats) -> &Stat| Stat {
                estimate: est[base + j],
                ci: boot[base + j],
                theory: mean_of(tangent.iter().map(|t| pick(t).theory)),
                expected: mean_of(tangent.iter().map(|t| pick(t).expected)),
            };
            let tangent_mean = CoordinateStats {
                lag1: mean_stat(0, |t| &t.lag1),
                slope: mean_stat(1, |t| &t.slope),
                dfa_alpha: mean_stat(2, |t| &t.dfa_alpha),
                variance: mean_stat(3, |t| &t.variance),
                fluctuation: Vec::new(),
                fluctuation_expected: Vec::new(),
            };
            let g = geo.sensitivity;
            let std_of = |v: Option<f64>| v.filter(|v| *v >= 0.0).map(|v| g * v.sqrt());
            out.push(TrialSummary {
                controller: ci,
                name: gains.controller.clone(),
                law: gains.law.clone(),
                normal_gain: gp,
                tangent_gain: gt,
                level: level as u32,
                noise: mult,
                sequences: spec.sequences,
                present,
                trials: spec.trials,
                ok: total.ok,
                failures: total.failures,
                mean_goal_error: Stat {
                    estimate: est[base + 4],
                    ci: boot[base + 4],
                    theory: Some(linear_mean_goal_error(rec, gp)),
                    expected: Some(linear_mean_goal_error(rec, gp)),
                },
                std_goal_error: Stat {
                    estimate: est[base + 5],
                    ci: boot[base + 5],
                    theory: std_of(normal.variance.theory),
                    expected: std_of(normal.variance.expected),
                },
                body_goal_sensitivity: (gp > 0.0).then(|| g / (gp * (2.0 - gp)).sqrt()),
                normal,
                tangent,
                tangent_mean,
                windows: windows.clone(),
            });
        }
    }
    Ok(out)
}
