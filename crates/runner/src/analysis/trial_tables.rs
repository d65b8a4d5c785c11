//! The two renderings of a sequence experiment's summary:
//! `summary.parquet` (one row per controller and level) and `summary.md`.

use crate::analysis::bootstrap::REPLICATES;
use crate::analysis::table::Columns;
use crate::analysis::trial_summary::{CoordinateStats, Stat, TrialSummary};
use crate::experiment::record::Record;
use airgem_core::status::Status;
use std::fmt::Write as _;

mod goal;

/// Below this many sequences per partition summary.md warns that the
/// bootstrap intervals cannot be trusted.
pub const FEW_SEQUENCES: u64 = 10;

/// The five columns of a [`Stat`] named `name`: the estimate, `_lo`,
/// `_hi`, `_theory` and `_expected`.
fn stat_columns(
    cols: &mut Columns<TrialSummary>,
    name: &str,
    f: impl Fn(&TrialSummary) -> Stat + Copy + 'static,
) {
    cols.with_interval(name, move |t| f(t).estimate, move |t| f(t).ci)
        .opt(&format!("{name}_theory"), move |t| f(t).theory)
        .opt(&format!("{name}_expected"), move |t| f(t).expected);
}

/// The four statistics of a coordinate, as `<prefix>_lag1`, `_slope`,
/// `_dfa_alpha`, `_variance` (five columns each).
fn coordinate_columns(
    cols: &mut Columns<TrialSummary>,
    prefix: &str,
    f: impl Fn(&TrialSummary) -> &CoordinateStats + Copy + 'static,
) {
    stat_columns(cols, &format!("{prefix}_lag1"), move |t| f(t).lag1);
    stat_columns(cols, &format!("{prefix}_slope"), move |t| f(t).slope);
    stat_columns(cols, &format!("{prefix}_dfa_alpha"), move |t| {
        f(t).dfa_alpha
    });
    stat_columns(cols, &format!("{prefix}_variance"), move |t| f(t).variance);
}

/// The columns of a sequence experiment's `summary.parquet`, in file
/// order: `controller`, `law` (strings), `normal_gain`, `tangent_gain`
/// (f64), `level` (u32), `noise` (f64), `sequences`, `present`, `trials`,
/// `ok` and one count per failure class (u64), then the nullable floats:
/// for δ_P (`normal_*`), the mean over the tangent basis (`tangent_*`) and
/// each tangent direction (`t1_*`, ...) the lag-1 autocorrelation, slope,
/// DFA α and variance, each with `_lo`, `_hi`, `_theory` and `_expected`;
/// the goal error's mean and std likewise; `body_goal_sensitivity`.
pub fn columns(dims: usize) -> Columns<TrialSummary> {
    let mut c: Columns<TrialSummary> = Columns::new();
    c.utf8("controller", |t| t.name.clone())
        .utf8("law", |t| t.law.clone())
        .f64("normal_gain", |t| t.normal_gain)
        .f64("tangent_gain", |t| t.tangent_gain)
        .u32("level", |t| t.level)
        .f64("noise", |t| t.noise)
        .u64("sequences", |t| t.sequences)
        .u64("present", |t| t.present)
        .u64("trials", |t| t.trials)
        .u64("ok", |t| t.ok)
        .failures(|t| t.failures);
    coordinate_columns(&mut c, "normal", |t| &t.normal);
    coordinate_columns(&mut c, "tangent", |t| &t.tangent_mean);
    for i in 0..dims {
        coordinate_columns(&mut c, &format!("t{}", i + 1), move |t| &t.tangent[i]);
    }
    stat_columns(&mut c, "mean_goal_error", |t| t.mean_goal_error);
    stat_columns(&mut c, "std_goal_error", |t| t.std_goal_error);
    c.opt("body_goal_sensitivity", |t| t.body_goal_sensitivity);
    c
}

/// The bytes of a sequence experiment's `summary.parquet` ([`columns`]; a
/// goal of m > 1 components, [`goal::columns`]), recording `parts_digest`.
pub fn encode_parquet(
    rec: &Record,
    rows: &[TrialSummary],
    parts_digest: &str,
) -> std::io::Result<Vec<u8>> {
    let dims = rec.gem.tangent_basis.len();
    let cols = if rec.gem.m() > 1 {
        goal::columns(rec, dims)
    } else {
        columns(dims)
    };
    cols.encode(rows, &rec.engine, parts_digest)
}

fn num(v: Option<f64>) -> String {
    v.map(|x| {
        if x != 0.0 && (x.abs() < 1e-3 || x.abs() >= 1e4) {
            format!("{x:.4e}")
        } else {
            format!("{x:.4}")
        }
    })
    .unwrap_or_else(|| "—".into())
}

/// `estimate [lo, hi]`.
fn with_ci(s: &Stat) -> String {
    match s.ci {
        Some((a, b)) => format!("{} [{}, {}]", num(s.estimate), num(Some(a)), num(Some(b))),
        None => num(s.estimate),
    }
}

/// Does the interval hold `v`? `✓`, `✗`, or nothing to compare.
fn mark(s: &Stat, v: Option<f64>) -> &'static str {
    match (s.ci, v) {
        (Some((a, b)), Some(v)) if a <= v && v <= b => " ✓",
        (Some(_), Some(_)) => " ✗",
        _ => "",
    }
}

/// `theory / expected` with marks for whether the interval holds them.
fn predictions(s: &Stat) -> String {
    format!(
        "{}{} / {}{}",
        num(s.theory),
        mark(s, s.theory),
        num(s.expected),
        mark(s, s.expected)
    )
}

fn coordinate_table(
    s: &mut String,
    title: &str,
    rows: &[TrialSummary],
    pick: impl Fn(&TrialSummary) -> &CoordinateStats,
) {
    let _ = writeln!(s, "\n## {title}\n");
    let _ = writeln!(s, "| controller | level | lag-1 [95% CI] | theory / expected | slope [95% CI] | theory / expected | DFA α [95% CI] | expected | variance [95% CI] | theory / expected |");
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|---|");
    for t in rows {
        let c = pick(t);
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} | {}{} | {} | {} |",
            t.name,
            t.level,
            with_ci(&c.lag1),
            predictions(&c.lag1),
            with_ci(&c.slope),
            predictions(&c.slope),
            with_ci(&c.dfa_alpha),
            num(c.dfa_alpha.expected),
            mark(&c.dfa_alpha, c.dfa_alpha.expected),
            with_ci(&c.variance),
            predictions(&c.variance),
        );
    }
}

/// `v` − `truth` with its interval shifted alike: the bias of an estimate.
fn bias(v: Option<f64>, ci: Option<(f64, f64)>, truth: f64) -> String {
    let shifted = Stat {
        estimate: v.map(|x| x - truth),
        ci: ci.map(|(a, b)| (a - truth, b - truth)),
        theory: None,
        expected: None,
    };
    with_ci(&shifted)
}

/// The gains the error-correction slopes estimate, −slope, against the
/// true gains the controllers applied: the estimate, its bias [95% CI] and
/// the bias the linear model expects (execution noise biases it; more data
/// does not remove that).
fn gain_table(s: &mut String, rows: &[TrialSummary]) {
    let _ = writeln!(s, "\n## Gain estimates against the true gains\n");
    let _ = writeln!(s, "The least-squares gain estimate is −slope of δ_{{k+1}} − δ_k on δ_k. Bias = estimate − true gain, with its 95% interval; `expected` is the linear model's expectation of the bias.\n");
    let _ = writeln!(s, "| controller | level | true γ_P | −slope of δ_P | bias [95% CI] | expected | true γ_T | −slope of δ_T | bias [95% CI] | expected |");
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|---|");
    let neg = |v: Option<f64>| v.map(|x| -x);
    let neg_ci = |c: Option<(f64, f64)>| c.map(|(a, b)| (-b, -a));
    for t in rows {
        let (p, q) = (&t.normal.slope, &t.tangent_mean.slope);
        let _ = writeln!(
            s,
            "| {} | {} | {:.6} | {} | {} | {} | {:.6} | {} | {} | {} |",
            t.name,
            t.level,
            t.normal_gain,
            num(neg(p.estimate)),
            bias(neg(p.estimate), neg_ci(p.ci), t.normal_gain),
            num(neg(p.expected).map(|x| x - t.normal_gain)),
            t.tangent_gain,
            num(neg(q.estimate)),
            bias(neg(q.estimate), neg_ci(q.ci), t.tangent_gain),
            num(neg(q.expected).map(|x| x - t.tangent_gain)),
        );
    }
}

/// The human-readable `summary.md` of a sequence experiment (a goal of
/// m > 1 components: [`goal::markdown`]).
pub fn markdown(rec: &Record, rows: &[TrialSummary]) -> String {
    if rec.gem.m() > 1 {
        return goal::markdown(rec, rows);
    }
    let m = &rec.manifest;
    let mut s = String::new();
    let _ = writeln!(s, "# Summary: {}\n", m.name);
    let trials = m.sequence().map_or(0, |q| q.trials);
    let _ = writeln!(
        s,
        "model `{}`, f(q*) = {:.9} m, target {} m, sensitivity |g_s| = {:.6e} m, {} sequences of {trials} trials per controller and level, manifest {}, {}\n",
        m.model.name(),
        rec.y_star(),
        rec.line_target(),
        rec.line().sensitivity,
        m.units(),
        rec.hash,
        rec.engine
    );
    let _ = writeln!(s, "## Controllers\n");
    let _ = writeln!(
        s,
        "| controller | law | γ_P | γ_T | body-goal sensitivity \\|g_s\\|/√(γ_P(2−γ_P)) (m) |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|");
    for t in rows.iter().filter(|t| t.level == 0) {
        let _ = writeln!(
            s,
            "| {} | {} | {:.6} | {:.6} | {} |",
            t.name,
            t.law,
            t.normal_gain,
            t.tangent_gain,
            num(t.body_goal_sensitivity)
        );
    }
    let _ = writeln!(s, "\n## Trials\n");
    let _ = writeln!(s, "| controller | level | noise | sequences present/planned | ok trials | failed trials | mean goal error (m) [95% CI] | predicted | std goal error (m) [95% CI] | theory / expected |");
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|---|");
    for t in rows {
        let failed: Vec<String> = Status::FAILURES
            .iter()
            .zip(t.failures)
            .filter(|(_, c)| *c > 0)
            .map(|(n, c)| format!("{n} {c}"))
            .collect();
        let _ = writeln!(
            s,
            "| {} | {} | {:.3e} | {}/{} | {} | {} | {} | {} | {} | {} |",
            t.name,
            t.level,
            t.noise,
            t.present,
            t.sequences,
            t.ok,
            if failed.is_empty() {
                "0".to_string()
            } else {
                failed.join(", ")
            },
            with_ci(&t.mean_goal_error),
            num(t.mean_goal_error.theory),
            with_ci(&t.std_goal_error),
            predictions(&t.std_goal_error),
        );
    }
    coordinate_table(&mut s, "δ_P, normal to the GEM", rows, |t| &t.normal);
    coordinate_table(
        &mut s,
        "δ_T, along the GEM (mean over the tangent basis)",
        rows,
        |t| &t.tangent_mean,
    );
    gain_table(&mut s, rows);
    for i in 0..rec.line().tangent_basis.len() {
        coordinate_table(
            &mut s,
            &format!("Tangent direction t{}", i + 1),
            rows,
            |t| &t.tangent[i],
        );
    }
    let missing: u64 = rows
        .iter()
        .map(|t| t.sequences.saturating_sub(t.present))
        .sum();
    if missing > 0 {
        let _ = writeln!(s, "\n**Incomplete**: {missing} planned sequences are not on disk (an interrupted or sharded run); rerun or finish the shards, then `airgem summarize`.");
    }
    if m.units() < FEW_SEQUENCES {
        let _ = writeln!(s, "\n**Few sequences**: the intervals resample {} sequences; with fewer than {FEW_SEQUENCES} the bootstrap sees too few units to be trusted (intervals come out too narrow). Run more sequences before reading them.", m.units());
    }
    let _ = writeln!(s, "\n## Conventions\n");
    let _ = writeln!(s, "* Coordinates: d = S⁻¹(q − q*) over the subset, δ_P = n·d (`normal`), t_i = b_i·d (`t1`, ...) with the tangent basis of `manifest.json`; every trial counts (d is known before the shot), the goal error only where the trial is `ok`.");
    let _ = writeln!(s, "* lag-1: pooled over sequences, each centred on its own mean. slope: the pooled within-sequence least-squares slope of δ_{{k+1}} − δ_k on δ_k. DFA α: DFA1 over log-spaced windows from 4 to N/4 trials. variance: over all trials of all sequences.");
    let _ = writeln!(s, "* theory: the linear model's stationary value (lag-1 1 − γ, slope −γ, Var δ_P = nᵀΣ_w n/(γ_P(2 − γ_P)), std(e) = |g_s|·√Var δ_P; with execution noise the biased forms of docs/statistics.md §7). expected: the linear model's exact expectation of the same estimator for N trials from d_0 = 0, which includes the estimators' finite-N bias. ✓/✗: whether the 95% interval holds the prediction.");
    let _ = writeln!(s, "* 95% intervals: BCa bootstrap over sequences ({REPLICATES} replicates, seeded by the manifest seed and the controller and level).");
    s
}
