//! The summary of a sequence experiment: one [`TrialSummary`] per
//! controller and level, streamed over the verified trial parts, with 95%
//! bootstrap intervals over sequences and the linear theory's predictions.
//!
//! Every sequence is one series per coordinate: each normal coordinate
//! (δ_P, the `normal` column, for a goal of m = 1; `n1` .. `nm`, the
//! coordinates along the normal basis v_1..v_m, for m > 1) and each tangent
//! coordinate `t{i}`. The estimators (lag-1 autocorrelation,
//! error-correction slope, DFA1 exponent, variance) are those of
//! [`crate::analysis::series`]; the tangent estimates are also averaged
//! over the tangent basis. Goal-error statistics use the ok trials: the
//! signed error for m = 1; for m > 1 each goal component's error and the
//! distance to the target. Intervals: the block bootstrap of
//! [`crate::analysis::bootstrap`] with sequences as units (B =
//! [`REPLICATES`], seeded by the manifest seed and the partition), so they
//! are deterministic. Predictions ([`theory`]): for each coordinate, the
//! [`LinearModel`] with the controller's gain along it (γ_P,i along v_i,
//! γ_T along the tangent basis) and the scaled process and execution
//! variances along it; `theory` is its stationary (N → ∞) value and
//! `expected` the exact expectation of the estimator for N trials from
//! d_0 = 0.

use crate::analysis::bootstrap::{intervals, REPLICATES};
use crate::analysis::level::Interval;
use crate::analysis::linear_theory::{Expected, LinearModel};
use crate::analysis::moments::Moments;
use crate::analysis::reduce::{reduce, Blocked, UnitStats};
use crate::analysis::series::{dfa_windows, SeriesStats};
use crate::experiment::derived::ControllerGains;
use crate::experiment::record::Record;
use crate::store::schema::{Rows, TrialRows};
use crate::store::{Dataset, DatasetError};
use airgem_core::status::Status;

mod theory;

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

/// The error of one goal component g_j − y_T,j (a goal of m > 1
/// components) over the ok trials, the goal's units.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct GoalComponentStats {
    /// Its mean (theory: 0 when every normal direction is corrected,
    /// which integrates the error away; the uncorrected directions' share
    /// of g(q*) − y_T otherwise).
    pub mean: Stat,
    /// Its std (theory: √(Σ_ab c_a c_b Cov(y_a, y_b)) with c_a = σ_a u_a,j
    /// over the normal coordinates y_a, the linearised goal error).
    pub std: Stat,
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
    /// γ_P applied (dimensionless); for m > 1 the gain along v_1.
    pub normal_gain: f64,
    /// The gain along each normal direction v_1..v_m (for m = 1,
    /// `[normal_gain]`).
    pub normal_gains: Vec<f64>,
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
    /// δ_P, the signed normal deviation (m = 1); for m > 1 the first normal
    /// coordinate's, `normals[0]`.
    pub normal: CoordinateStats,
    /// Each normal coordinate, n1..nm in the order of the normal basis (for
    /// m = 1 the one δ_P, as `normal`).
    pub normals: Vec<CoordinateStats>,
    /// Each tangent coordinate t_i, in basis order.
    pub tangent: Vec<CoordinateStats>,
    /// Lag-1, slope and DFA α averaged over the tangent basis (`variance`
    /// is the mean variance per tangent direction).
    pub tangent_mean: CoordinateStats,
    /// Mean goal error of ok trials, m (theory: 0 with normal correction,
    /// which integrates the goal error away; f(q*) − y_T without). For
    /// m > 1 the mean distance to the target, without a prediction.
    pub mean_goal_error: Stat,
    /// Std of the goal error of ok trials, m (theory: |g_s|·sqrt(Var δ_P)).
    /// For m > 1 the std of the distance to the target, without a
    /// prediction.
    pub std_goal_error: Stat,
    /// Each goal component's error (m > 1 only; empty for m = 1).
    pub goal_components: Vec<GoalComponentStats>,
    /// |g_s| / sqrt(γ_P(2 − γ_P)): the goal-error std per unit std of the
    /// process noise along n, m (None when γ_P = 0); for m > 1 the first
    /// normal direction's.
    pub body_goal_sensitivity: Option<f64>,
    /// σ_i / sqrt(γ_P,i(2 − γ_P,i)) per normal direction (for m = 1,
    /// `[body_goal_sensitivity]`).
    pub body_goal_sensitivities: Vec<Option<f64>>,
    /// DFA window sizes, trials.
    pub windows: Vec<usize>,
}

/// The mergeable statistics of a set of whole sequences.
#[derive(Clone, Debug, PartialEq)]
struct BlockStats {
    sequences: u64,
    ok: u64,
    failures: [u64; 4],
    /// The goal error (m = 1) or the distance to the target (m > 1).
    goal: Moments,
    /// Each goal component's error (m > 1 only).
    parts: Vec<Moments>,
    normal: Vec<SeriesStats>,
    tangent: Vec<SeriesStats>,
}

/// The sizes every partition's statistics share.
struct Shape {
    windows: Vec<usize>,
    /// Normal coordinates (the goal's m).
    m: usize,
    /// Tangent coordinates.
    dims: usize,
    sequences: u64,
    trials: u64,
}

impl Shape {
    fn empty(&self) -> BlockStats {
        BlockStats {
            sequences: 0,
            ok: 0,
            failures: [0; 4],
            goal: Moments::default(),
            parts: if self.m > 1 {
                vec![Moments::default(); self.m]
            } else {
                Vec::new()
            },
            normal: vec![SeriesStats::new(&self.windows); self.m],
            tangent: vec![SeriesStats::new(&self.windows); self.dims],
        }
    }
}

impl BlockStats {
    /// Add the sequence in rows `r` of `rows`.
    fn push_sequence(&mut self, rows: &Rows, r: std::ops::Range<usize>) {
        self.sequences += 1;
        for i in r.clone() {
            match (rows.status[i], rows.goal_error[i]) {
                (Status::Ok, Some(e)) => {
                    self.ok += 1;
                    self.goal.push(e);
                    for (m, col) in self.parts.iter_mut().zip(&rows.goal_error_parts) {
                        if let Some(v) = col[i] {
                            m.push(v);
                        }
                    }
                }
                (s, _) => {
                    if let Some(j) = s.failure_index() {
                        self.failures[j] += 1;
                    }
                }
            }
        }
        if rows.spec.m() == 1 {
            self.normal[0].push_series(&rows.normal[r.clone()]);
        } else {
            for (n, col) in self.normal.iter_mut().zip(&rows.normal_coords) {
                n.push_series(&col[r.clone()]);
            }
        }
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
        for (a, b) in self.parts.iter_mut().zip(&o.parts) {
            a.merge(b);
        }
        for (a, b) in self.normal.iter_mut().zip(&o.normal) {
            a.merge(b);
        }
        for (a, b) in self.tangent.iter_mut().zip(&o.tangent) {
            a.merge(b);
        }
    }

    /// The bootstrapped statistics, in this order: for each normal
    /// coordinate and then each tangent coordinate its lag-1, slope, α and
    /// variance; then the tangent means of those four; then the goal
    /// error's (or distance's) mean and std; then (m > 1) each goal
    /// component's mean and std.
    fn stats(&self) -> Vec<Option<f64>> {
        let four = |s: &SeriesStats| [s.lag1(), s.slope(), s.dfa_alpha(), s.variance()];
        let mut v: Vec<Option<f64>> = Vec::new();
        for n in &self.normal {
            v.extend(four(n));
        }
        let per: Vec<[Option<f64>; 4]> = self.tangent.iter().map(four).collect();
        for p in &per {
            v.extend(p);
        }
        for j in 0..4 {
            v.push(mean_of(per.iter().map(|p| p[j])));
        }
        v.push(self.goal.mean());
        v.push(self.goal.std());
        for p in &self.parts {
            v.push(p.mean());
            v.push(p.std());
        }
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

/// The merged statistics of partition (`ci`, `level`) and the bootstrap
/// intervals of [`BlockStats::stats`].
fn partition(
    ds: &Dataset,
    shape: &Shape,
    ci: usize,
    level: usize,
) -> Result<(BlockStats, Vec<Interval>), DatasetError> {
    let rec = ds.record();
    let empty = Blocked::new((), shape.sequences, shape.trials as usize, shape.empty());
    let acc = reduce::<TrialRows, _>(ds, ci, level, empty)?.dense();
    let mut total = shape.empty();
    acc.iter().for_each(|b| total.merge_stats(b));
    let partition = (ci * rec.levels().len() + level) as u64;
    let boot = intervals(
        &acc,
        |b| b.sequences == 0,
        || shape.empty(),
        BlockStats::merge_stats,
        BlockStats::stats,
        (rec.manifest.seed, partition),
        REPLICATES,
    );
    Ok((total, boot))
}

/// The summary of every controller at every level, streamed over the
/// verified trial parts on disk (missing parts count as not present; a
/// damaged or foreign part is an error, never skipped).
pub fn summarize_trials(ds: &Dataset) -> Result<Vec<TrialSummary>, DatasetError> {
    ds.refuse_strays()?;
    let rec = ds.record();
    let (Some(spec), Some(derived)) = (rec.manifest.sequence(), rec.derived.sequence.as_ref())
    else {
        return Ok(Vec::new());
    };
    let shape = Shape {
        windows: dfa_windows(spec.trials as usize),
        m: rec.gem.m(),
        dims: rec.gem.tangent_basis.len(),
        sequences: spec.sequences,
        trials: spec.trials,
    };
    let noise = theory::Noise::of(rec, derived);
    let mut out = Vec::new();
    for (ci, gains) in derived.gains.iter().enumerate() {
        for (level, &mult) in rec.levels().iter().enumerate() {
            let (total, boot) = partition(ds, &shape, ci, level)?;
            let at = At {
                controller: ci,
                level,
                mult,
            };
            out.push(summary(rec, &shape, &noise, gains, at, &total, &boot));
        }
    }
    Ok(out)
}

/// Which partition a summary is of.
#[derive(Clone, Copy)]
struct At {
    controller: usize,
    level: usize,
    mult: f64,
}

/// The summary of one partition from its merged statistics `total` and
/// intervals `boot`.
fn summary(
    rec: &Record,
    shape: &Shape,
    noise: &theory::Noise,
    gains: &ControllerGains,
    at: At,
    total: &BlockStats,
    boot: &[Interval],
) -> TrialSummary {
    let (m, dims) = (shape.m, shape.dims);
    let est = total.stats();
    let gp = gains.direction_gains(m);
    let gt = gains.tangent_gain;
    let models = noise.models(rec, &gp, gt, at.mult);
    let present = total.sequences;
    let predict = |model: LinearModel| {
        let expected = model.expected(shape.trials as usize, present.max(1), &shape.windows);
        (model, expected)
    };
    let four = |j: usize| -> [Option<f64>; 4] { std::array::from_fn(|i| est[4 * j + i]) };
    let stats_of = |j: usize, model: LinearModel, s: &SeriesStats| {
        let (model, expected) = predict(model);
        coordinate(four(j), &boot[4 * j..4 * (j + 1)], model, expected, s)
    };
    let normals: Vec<CoordinateStats> = models
        .normals
        .iter()
        .zip(&total.normal)
        .enumerate()
        .map(|(i, (model, s))| stats_of(i, *model, s))
        .collect();
    let tangent: Vec<CoordinateStats> = models
        .tangents
        .iter()
        .zip(&total.tangent)
        .enumerate()
        .map(|(i, (model, s))| stats_of(m + i, *model, s))
        .collect();
    let base = 4 * (m + dims);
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
    let goal = theory::goal_predictions(rec, &models, &gp, &normals, (shape.trials, present));
    let stat = |j: usize, (theory, expected): (Option<f64>, Option<f64>)| Stat {
        estimate: est[base + j],
        ci: boot[base + j],
        theory,
        expected,
    };
    let goal_components = (0..goal.components.len())
        .map(|j| GoalComponentStats {
            mean: stat(6 + 2 * j, goal.components[j].0),
            std: stat(7 + 2 * j, goal.components[j].1),
        })
        .collect();
    let body: Vec<Option<f64>> = rec
        .gem
        .sensitivities
        .iter()
        .zip(&gp)
        .map(|(g, gp)| (*gp > 0.0).then(|| g / (gp * (2.0 - gp)).sqrt()))
        .collect();
    TrialSummary {
        controller: at.controller,
        name: gains.controller.clone(),
        law: gains.law.clone(),
        normal_gain: gains.normal_gain,
        normal_gains: gp,
        tangent_gain: gt,
        level: at.level as u32,
        noise: at.mult,
        sequences: shape.sequences,
        present,
        trials: shape.trials,
        ok: total.ok,
        failures: total.failures,
        mean_goal_error: stat(4, goal.mean),
        std_goal_error: stat(5, goal.std),
        goal_components,
        body_goal_sensitivity: body[0],
        body_goal_sensitivities: body,
        normal: normals[0].clone(),
        normals,
        tangent,
        tangent_mean,
        windows: shape.windows.clone(),
    }
}
