//! One level's statistics: the mergeable per-block state, and the finished
//! [`LevelSummary`] with its 95% confidence intervals and the population
//! values that are known in advance.
//!
//! In scaled coordinates u over the subset (k components), with deviations
//! from the level mean e = u − ū and the GEM's normal basis v_1..v_m (m = 1:
//! the unit normal n): V_UCM = Σ|e − Σ_i (e·v_i)v_i|² / ((k−m)(N−1)),
//! V_ORT = Σ_i Σ(e·v_i)² / (m(N−1)), V_TOT = Σ|e|² / (k(N−1)),
//! ΔV = (V_UCM − V_ORT)/V_TOT and ΔVz = ½ ln((k/m + ΔV)/(k/(k−m) − ΔV)), the
//! boundary-adapted Fisher z of ΔV (whose range is [−k/m, k/(k−m)]).
//! ΔVz = ½ ln((k − m)/m) at ΔV = 0, so that, not 0, is "no synergy". For a
//! goal of m > 1 components the goal's own statistics are
//! [`crate::analysis::goal_stats`]'s.
//!
//! Which rows count: goal-error statistics use ok shots (a failed shot has no
//! outcome); q-based statistics (normal, tangent, UCM) use every row, since q
//! is drawn before the shot is evaluated and does not depend on its outcome.
//!
//! Intervals: the variances of the goal error, the normal component and the
//! tangent components use the large-sample interval of a sample variance
//! from the fourth moment, and their standard deviations and the linear
//! ratio the same interval transformed; V_UCM, V_ORT, ΔV and ΔVz use the
//! deterministic block bootstrap of [`crate::analysis::bootstrap`].

use crate::analysis::bootstrap::intervals;
use crate::analysis::goal_stats::{ellipse, entries, matrix, ratios, ComponentStats, GoalSummary};
pub use crate::analysis::groups::ShotGroup;
pub use crate::analysis::level_sums::{dvz, dvz_of};
use crate::analysis::level_sums::{split, BlockSums, RawSums};
use crate::analysis::moments::{CoMoments, Moments};
use crate::analysis::reduce::{Blocked, UnitStats};
use crate::analysis::sample_mean::sample_mean_basis;
use crate::experiment::manifest::Linearization;
use crate::experiment::record::Record;
use crate::store::schema::Rows;
use airgem_core::gem::Manifold;
use airgem_core::strike::StrikeRule;

/// z of a two-sided 95% normal interval.
pub const Z95: f64 = 1.959963984540054;

/// A 95% confidence interval (low, high).
pub type Interval = Option<(f64, f64)>;

/// The summary of one level.
#[derive(Clone, Debug, PartialEq)]
pub struct LevelSummary {
    /// Level index.
    pub level: u32,
    /// Noise multiplier (dimensionless).
    pub noise: f64,
    /// Planned shots.
    pub shots: u64,
    /// Rows found on disk.
    pub present: u64,
    /// `ok` rows.
    pub ok: u64,
    /// Rows per failure class, in [`Status::FAILURES`](airgem_core::status::Status::FAILURES) order.
    pub failures: [u64; 4],
    /// Mean goal error of ok shots, m.
    pub mean_goal_error: Option<f64>,
    /// Std of the goal error of ok shots, m.
    pub std_goal_error: Option<f64>,
    /// 95% interval of `std_goal_error`, m.
    pub std_goal_error_ci: Interval,
    /// Mean y_final of ok shots, m.
    pub mean_y_final: Option<f64>,
    /// Std of the normal component over all rows (dimensionless).
    pub std_normal: Option<f64>,
    /// 95% interval of `std_normal`.
    pub std_normal_ci: Interval,
    /// Variance of each subset component of the tangent vector (dimensionless).
    pub tangent_var: Vec<Option<f64>>,
    /// 95% interval of each `tangent_var`.
    pub tangent_var_ci: Vec<Interval>,
    /// Linear prediction of the goal-error std, sqrt(gᵀΣg), m.
    pub linear_std: f64,
    /// std_goal_error / linear_std (Monte Carlo over the linear prediction).
    pub mc_over_linear: Option<f64>,
    /// 95% interval of `mc_over_linear`.
    pub mc_over_linear_ci: Interval,
    /// Mean shift of the quadratic model (noise mean included), m.
    pub quadratic_mean_shift: f64,
    /// Std of the quadratic model (`None` if its variance is negative), m.
    pub quadratic_std: Option<f64>,
    /// Mean shift complete to O(ε⁴), m.
    pub complete_mean_shift: f64,
    /// Std complete to O(ε⁴) (`None` if the variance is negative), m.
    pub complete_std: Option<f64>,
    /// std_goal_error / complete_std.
    pub mc_over_complete: Option<f64>,
    /// 95% interval of `mc_over_complete`.
    pub mc_over_complete_ci: Interval,
    /// UCM variance per DOF (dimensionless).
    pub v_ucm: Option<f64>,
    /// 95% interval of `v_ucm`.
    pub v_ucm_ci: Interval,
    /// Orthogonal variance per DOF (dimensionless).
    pub v_ort: Option<f64>,
    /// 95% interval of `v_ort`.
    pub v_ort_ci: Interval,
    /// (V_UCM − V_ORT) / V_TOT.
    pub dv: Option<f64>,
    /// 95% interval of `dv`.
    pub dv_ci: Interval,
    /// ΔV of the injected noise, exact from Σ and n (no sampling error).
    pub dv_population: Option<f64>,
    /// The spread of the sample ΔV expected over the planned shots.
    pub dv_sd: Option<f64>,
    /// Fisher-type z of ΔV.
    pub dvz: Option<f64>,
    /// 95% interval of `dvz`.
    pub dvz_ci: Interval,
    /// ΔVz at ΔV = 0, ½ ln((k − m)/m): the value that means no synergy.
    pub dvz_baseline: Option<f64>,
    /// A goal of m > 1 components: its components' statistics, covariance
    /// and error ellipse ([`GoalSummary`]); `None` for m = 1.
    pub goal: Option<GoalSummary>,
    /// With `"linearization": "sample_mean"`: the angle between the GEM
    /// normals at q* and at the level's sample mean, degrees.
    pub normal_tilt_deg: Option<f64>,
    /// With a strike sampled on a grid (the thesis model): ok shots that
    /// struck at another grid sample than q* did, so lie on another smooth
    /// piece of f than q* (see [`Piece`]); `None` for the exact strike.
    pub off_piece: Option<u64>,
    /// Which shots these are: all, or one group of a disturbed experiment.
    pub group: ShotGroup,
    /// Mean effort ∫(M_O² + M_A²) dt of the ok shots of a predictive or
    /// hybrid task, N² m² s (`None` for impedance).
    pub mean_effort: Option<f64>,
    /// 95% interval of `mean_effort` (x̄ ± 1.96 s/√n).
    pub mean_effort_ci: Interval,
    /// Mean peak moment of those shots, N m.
    pub mean_peak_moment: Option<f64>,
    /// A manifest with a `disturbance`: the undisturbed and the disturbed
    /// shots' own summaries (in that order; empty otherwise).
    pub groups: Vec<LevelSummary>,
}

/// The smooth piece of f that q* lies on, when f has pieces.
///
/// With the thesis model's strike rule (the strike taken at the nearest
/// sample of the output grid) f is piecewise smooth: it jumps where the grid
/// sample of the strike changes. The gradient and Hessian at q*, and so the
/// linear and second-order predictions, are those of q*'s piece. A shot is
/// on that piece when it struck at the same grid time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Piece {
    /// The strike time at q*, s (a grid sample).
    pub strike_time: f64,
}

impl Piece {
    /// q*'s piece for `rec`'s experiment: `None` for the exact strike
    /// (f is smooth) or if the shot at q* fails.
    pub fn of(rec: &Record) -> Option<Piece> {
        let cfg = rec.manifest.shot_config();
        if cfg.strike_rule() == StrikeRule::Exact {
            return None;
        }
        let geometry = rec.geometry.as_ref()?;
        let shot = airgem_core::goal::shoot(&geometry.q_star, &cfg).ok()?;
        Some(Piece {
            strike_time: shot.strike_time,
        })
    }
}

/// The mergeable statistics of a set of rows of one level.
#[derive(Clone, Debug, PartialEq)]
pub struct LevelStats {
    q: Vec<Moments>,
    present: u64,
    ok: u64,
    failures: [u64; 4],
    goal: Moments,
    y_final: Moments,
    normal: Moments,
    tangent: Vec<Moments>,
    u: CoMoments,
    /// m > 1: each goal component's value and error over the ok shots, and
    /// the error vectors' co-moments (empty for m = 1).
    goal_parts: Vec<Moments>,
    error_parts: Vec<Moments>,
    e: CoMoments,
    off_piece: u64,
    effort: Moments,
    peak_moment: Moments,
}

impl LevelStats {
    /// Empty statistics of a task of `n` components and a goal of `m`, for
    /// a GEM subset of `k` components.
    pub fn new(n: usize, m: usize, k: usize) -> LevelStats {
        let parts = if m > 1 { m } else { 0 };
        LevelStats {
            q: vec![Moments::default(); n],
            present: 0,
            ok: 0,
            failures: [0; 4],
            goal: Moments::default(),
            y_final: Moments::default(),
            normal: Moments::default(),
            tangent: vec![Moments::default(); k],
            u: CoMoments::new(k),
            goal_parts: vec![Moments::default(); parts],
            error_parts: vec![Moments::default(); parts],
            e: CoMoments::new(parts),
            off_piece: 0,
            effort: Moments::default(),
            peak_moment: Moments::default(),
        }
    }

    /// Add row `i` of `rows`, counting it off q*'s `piece` (if f has pieces)
    /// when it struck at another time.
    fn push_row(&mut self, geo: &Manifold, piece: Option<Piece>, rows: &Rows, i: usize) {
        self.present += 1;
        for (m, col) in self.q.iter_mut().zip(&rows.q) {
            m.push(col[i]);
        }
        if rows.is_ok(i) {
            self.ok += 1;
            if let (Some(g), Some(y)) = (rows.goal_error[i], rows.y_final()[i]) {
                self.goal.push(g);
                self.y_final.push(y);
            }
            if let (Some(Some(e)), Some(Some(p))) = (rows.effort.get(i), rows.peak_moment.get(i)) {
                self.effort.push(*e);
                self.peak_moment.push(*p);
            }
            if piece.is_some_and(|p| rows.strike_time[i] != Some(p.strike_time)) {
                self.off_piece += 1;
            }
            if !self.goal_parts.is_empty() {
                let errors: Option<Vec<f64>> = rows.goal_error_parts.iter().map(|c| c[i]).collect();
                let goals: Option<Vec<f64>> = rows.goal.iter().map(|c| c[i]).collect();
                if let (Some(e), Some(g)) = (errors, goals) {
                    for (m, v) in self.goal_parts.iter_mut().zip(&g) {
                        m.push(*v);
                    }
                    for (m, v) in self.error_parts.iter_mut().zip(&e) {
                        m.push(*v);
                    }
                    self.e.push(&e);
                }
            }
        } else if let Some(j) = rows.status[i].failure_index() {
            self.failures[j] += 1;
        }
        self.normal.push(rows.normal[i]);
        let u: Vec<f64> = geo
            .subset
            .iter()
            .map(|&c| (rows.q[c][i] - geo.q_star[c]) / geo.scales[c])
            .collect();
        // Per-DOF tangent variance uses the tangent vector of u itself,
        // u − Σ (u·v_i) v_i (for m = 1, u − (u·n) n).
        let along: Vec<f64> = geo
            .normal_basis
            .iter()
            .map(|v| u.iter().zip(v).map(|(a, b)| a * b).sum())
            .collect();
        for (j, t) in self.tangent.iter_mut().enumerate() {
            let mut x = u[j];
            for (c, v) in along.iter().zip(&geo.normal_basis) {
                x -= c * v[j];
            }
            t.push(x);
        }
        self.u.push(&u);
    }

    /// Merge the statistics of later rows into these.
    fn merge_stats(&mut self, o: &LevelStats) {
        for (a, b) in self.q.iter_mut().zip(&o.q) {
            a.merge(b);
        }
        self.present += o.present;
        self.ok += o.ok;
        for (a, b) in self.failures.iter_mut().zip(o.failures) {
            *a += b;
        }
        self.goal.merge(&o.goal);
        self.y_final.merge(&o.y_final);
        self.normal.merge(&o.normal);
        for (a, b) in self.tangent.iter_mut().zip(&o.tangent) {
            a.merge(b);
        }
        self.u.merge(&o.u);
        for (a, b) in self.goal_parts.iter_mut().zip(&o.goal_parts) {
            a.merge(b);
        }
        for (a, b) in self.error_parts.iter_mut().zip(&o.error_parts) {
            a.merge(b);
        }
        self.e.merge(&o.e);
        self.off_piece += o.off_piece;
        self.effort.merge(&o.effort);
        self.peak_moment.merge(&o.peak_moment);
    }

    /// No rows?
    pub fn is_empty(&self) -> bool {
        self.present == 0
    }

    /// (V_UCM, V_ORT, ΔV, ΔVz) over the orthonormal normal basis `basis`.
    fn ucm(&self, basis: &[Vec<f64>]) -> [Option<f64>; 4] {
        let m = basis.len();
        let k = basis.first().map_or(0, Vec::len);
        let rows = self.u.count();
        let s_tot = self.u.trace();
        if rows < 2 || k <= m || s_tot <= 0.0 {
            return [None; 4];
        }
        let s_ort = basis
            .iter()
            .map(|v| self.u.quadratic_form(v))
            .fold(0.0, |a, b| a + b);
        split(s_tot, s_ort, k, m, rows as f64)
    }
}

/// What the statistics of a level's shots need besides the rows: the GEM
/// of the experiment and q*'s piece of f (if f has pieces).
#[derive(Clone, Debug)]
pub struct LevelContext {
    /// The GEM of the split.
    pub geometry: Manifold,
    /// q*'s piece of f ([`Piece`]).
    pub piece: Option<Piece>,
    /// The shots counted: all, or one group of a disturbed experiment.
    pub group: ShotGroup,
}

impl UnitStats for LevelStats {
    type Context = LevelContext;

    fn push(&mut self, ctx: &LevelContext, rows: &Rows, r: std::ops::Range<usize>) {
        for i in r {
            if ctx.group.counts(rows, i) {
                self.push_row(&ctx.geometry, ctx.piece, rows, i);
            }
        }
    }

    fn merge(&mut self, later: &LevelStats) {
        self.merge_stats(later);
    }
}

/// A level's statistics, per bootstrap block of shots.
pub type LevelAccumulator = Blocked<LevelStats>;

impl Blocked<LevelStats> {
    /// The 95% bootstrap intervals of the UCM split's four statistics over
    /// `basis`, then (a goal of `goal_dims` = 2 components) the goal error's
    /// three covariance entries and its ellipse's three numbers; one draw of
    /// blocks serves them all.
    fn bootstrap(
        &self,
        basis: &[Vec<f64>],
        goal_dims: usize,
        key: (u64, u64),
        replicates: usize,
    ) -> Vec<Interval> {
        let k = self.context().geometry.subset.len();
        let raw: Vec<BlockSums> = self
            .dense()
            .iter()
            .map(|s| BlockSums {
                u: RawSums::of(&s.u),
                e: RawSums::of(&s.e),
            })
            .collect();
        intervals(
            &raw,
            |r| r.u.n == 0.0,
            || BlockSums {
                u: RawSums::zero(k),
                e: RawSums::zero(goal_dims),
            },
            BlockSums::merge,
            |r| {
                let mut out = if basis.is_empty() {
                    vec![None; 4]
                } else {
                    r.u.ucm(basis).to_vec()
                };
                if goal_dims == 2 {
                    let cov = r.e.cov2();
                    out.extend((0..3).map(|i| cov.map(|c| c[i])));
                    let e = cov.and_then(|c| ellipse(matrix(c)));
                    out.extend((0..3).map(|i| e.map(|e| e[i])));
                }
                out
            },
            key,
            replicates,
        )
    }

    /// No shots yet, of a level of `shots` planned shots, split by
    /// `geometry`, counted against q*'s `piece` of f.
    pub fn for_level(geometry: &Manifold, piece: Option<Piece>, shots: u64) -> LevelAccumulator {
        LevelAccumulator::for_group(geometry, piece, shots, ShotGroup::All)
    }

    /// [`LevelAccumulator::for_level`] counting only the shots of `group`.
    pub fn for_group(
        geometry: &Manifold,
        piece: Option<Piece>,
        shots: u64,
        group: ShotGroup,
    ) -> LevelAccumulator {
        let spec = geometry.spec;
        let zero = LevelStats::new(spec.n(), spec.m(), geometry.subset.len());
        let ctx = LevelContext {
            geometry: geometry.clone(),
            piece,
            group,
        };
        Blocked::new(ctx, shots, 1, zero)
    }

    /// The level's summary, with intervals from `replicates` bootstrap
    /// resamples seeded by (`seed`, level).
    pub fn finish(&self, rec: &Record, level: usize, seed: u64, replicates: usize) -> LevelSummary {
        let piece = self.context().piece;
        let noise = rec.levels()[level];
        let geo = &self.context().geometry;
        let k = geo.subset.len();
        let m = geo.m();
        let t = self.total();
        let (basis, normal_tilt_deg) = match rec.manifest.linearization {
            Linearization::QStar => (Some(geo.normal_basis.clone()), None),
            Linearization::SampleMean => {
                let mean: Vec<Option<f64>> = t.q.iter().map(Moments::mean).collect();
                match sample_mean_basis(rec, &mean) {
                    Some((basis, tilt)) => (Some(basis), Some(tilt)),
                    None => (None, None),
                }
            }
        };
        let basis = basis.unwrap_or_default();
        let ucm = |s: &LevelStats| {
            if basis.is_empty() {
                [None; 4]
            } else {
                s.ucm(&basis)
            }
        };
        let [v_ucm, v_ort, dv, dvz_hat] = ucm(&t);
        let goal_dims = t.e.dim();
        let boot = self.bootstrap(&basis, goal_dims, (seed, level as u64), replicates);
        // The line task's scalar predictions (a task with m > 1 is summarized by
        // its own statistics, not these).
        let pred = rec.derived.predictions[level].line().copied().unwrap_or(
            crate::experiment::derived::Prediction {
                linear_std: f64::NAN,
                quadratic_mean_shift: f64::NAN,
                quadratic_variance: f64::NAN,
                complete_mean_shift: f64::NAN,
                complete_variance: f64::NAN,
                dv_population: None,
                dv_sd: None,
            },
        );
        let goal_pred = rec.derived.predictions[level].goal();
        let linear_std = pred.linear_std;
        let std_goal_error = t.goal.std();
        let std_goal_error_ci = t.goal.std_interval(Z95);
        let sqrt_nonneg = |v: f64| (v >= 0.0).then(|| v.sqrt());
        let complete_std = sqrt_nonneg(pred.complete_variance);
        let over = |p: Option<f64>| -> (Option<f64>, Interval) {
            match p.filter(|p| *p > 0.0) {
                None => (None, None),
                Some(p) => (
                    std_goal_error.map(|s| s / p),
                    std_goal_error_ci.map(|(lo, hi)| (lo / p, hi / p)),
                ),
            }
        };
        let (mc_over_linear, mc_over_linear_ci) = over(Some(linear_std));
        let (mc_over_complete, mc_over_complete_ci) = over(complete_std);
        LevelSummary {
            level: level as u32,
            noise,
            shots: rec.manifest.units(),
            present: t.present,
            ok: t.ok,
            failures: t.failures,
            mean_goal_error: t.goal.mean(),
            std_goal_error,
            std_goal_error_ci,
            mean_y_final: t.y_final.mean(),
            std_normal: t.normal.std(),
            std_normal_ci: t.normal.std_interval(Z95),
            tangent_var: t.tangent.iter().map(Moments::variance).collect(),
            tangent_var_ci: t.tangent.iter().map(|m| m.variance_interval(Z95)).collect(),
            linear_std,
            mc_over_linear,
            mc_over_linear_ci,
            quadratic_mean_shift: pred.quadratic_mean_shift,
            quadratic_std: sqrt_nonneg(pred.quadratic_variance),
            complete_mean_shift: pred.complete_mean_shift,
            complete_std,
            mc_over_complete,
            mc_over_complete_ci,
            v_ucm,
            v_ucm_ci: boot[0],
            v_ort,
            v_ort_ci: boot[1],
            dv,
            dv_ci: boot[2],
            dv_population: goal_pred.map_or(pred.dv_population, |g| g.dv_population),
            dv_sd: goal_pred.map_or(pred.dv_sd, |g| g.dv_sd),
            dvz: dvz_hat,
            dvz_ci: boot[3],
            dvz_baseline: (k > m).then(|| 0.5 * (((k - m) as f64) / m as f64).ln()),
            goal: (goal_dims == 2).then(|| goal_summary(rec, level, &t, &boot[4..])),
            normal_tilt_deg,
            off_piece: piece.map(|_| t.off_piece),
            group: self.context().group,
            mean_effort: t.effort.mean(),
            mean_effort_ci: t.effort.mean_interval(Z95),
            mean_peak_moment: t.peak_moment.mean(),
            groups: Vec::new(),
        }
    }
}

/// The goal statistics of a level of a task with m = 2, from its total
/// statistics `t` and the bootstrap intervals `boot` of the covariance
/// entries (3) and the ellipse (3).
fn goal_summary(rec: &Record, level: usize, t: &LevelStats, boot: &[Interval]) -> GoalSummary {
    let spec = rec.manifest.spec();
    let names = [spec.goals[0].name, spec.goals[1].name];
    let p = rec.derived.predictions[level].goal();
    let linear_cov = p.map_or([f64::NAN; 3], |p| entries(&p.linear_covariance.values()));
    let complete_cov = p.map_or([f64::NAN; 3], |p| entries(&p.complete_covariance.values()));
    let complete_mean_shift = p.map_or([f64::NAN; 2], |p| {
        let v = p.complete_mean_shift.values();
        [v[0], v[1]]
    });
    let n = t.e.count();
    let cov = (n >= 2).then(|| {
        let d = n as f64 - 1.0;
        [
            t.e.comoment(0, 0) / d,
            t.e.comoment(0, 1) / d,
            t.e.comoment(1, 1) / d,
        ]
    });
    let cov_ci = [boot[0], boot[1], boot[2]];
    let (mc_over_linear, mc_over_linear_ci) = ratios(cov, &cov_ci, linear_cov);
    let (mc_over_complete, mc_over_complete_ci) = ratios(cov, &cov_ci, complete_cov);
    GoalSummary {
        names,
        goal: [
            ComponentStats::of(&t.goal_parts[0]),
            ComponentStats::of(&t.goal_parts[1]),
        ],
        error: [
            ComponentStats::of(&t.error_parts[0]),
            ComponentStats::of(&t.error_parts[1]),
        ],
        cov,
        cov_ci,
        linear_cov,
        complete_cov,
        complete_mean_shift,
        mc_over_linear,
        mc_over_linear_ci,
        mc_over_complete,
        mc_over_complete_ci,
        ellipse: cov.and_then(|c| ellipse(matrix(c))),
        ellipse_ci: [boot[3], boot[4], boot[5]],
        linear_ellipse: ellipse(matrix(linear_cov)),
        complete_ellipse: ellipse(matrix(complete_cov)),
    }
}
