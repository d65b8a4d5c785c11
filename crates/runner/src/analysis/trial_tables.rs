//! The two renderings of a sequence experiment's summary:
//! `summary.parquet` (one row per controller and level) and `summary.md`.

use crate::analysis::bootstrap::REPLICATES;
use crate::analysis::table::Columns;
use crate::analysis::trial_summary::{CoordinateStats, Stat, TrialSummary};
use crate::experiment::record::Record;
use airgem_core::status::Status;
use numbers::Cell;
use std::fmt::Write as _;

mod goal;
pub mod numbers;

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

/// Goal errors are written in mm in `summary.md` and in the report of a
/// sequence experiment: this many mm per m.
pub const MM_PER_M: f64 = 1e3;

/// `s` with its estimate, interval and predictions multiplied by `k`.
pub fn scaled(s: &Stat, k: f64) -> Stat {
    Stat {
        estimate: s.estimate.map(|v| v * k),
        ci: s.ci.map(|(a, b)| (a * k, b * k)),
        theory: s.theory.map(|v| v * k),
        expected: s.expected.map(|v| v * k),
    }
}

/// The prediction a ✓/✗ compares an interval with.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Against {
    /// The linear model's stationary (N → ∞) value.
    Theory,
    /// Its exact expectation of the estimator for N trials.
    Expected,
}

/// The ✓/✗ comparisons of one table: (made, missed) against `theory` and
/// against `expected`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Tally {
    /// Comparisons with `theory`, and how many of them miss.
    pub theory: (u32, u32),
    /// Comparisons with `expected`, and how many of them miss.
    pub expected: (u32, u32),
}

impl Tally {
    /// Comparisons made.
    pub fn made(&self) -> u32 {
        self.theory.0 + self.expected.0
    }

    /// Comparisons whose interval misses the prediction.
    pub fn missed(&self) -> u32 {
        self.theory.1 + self.expected.1
    }

    /// Both tallies together.
    pub fn plus(self, o: Tally) -> Tally {
        Tally {
            theory: (self.theory.0 + o.theory.0, self.theory.1 + o.theory.1),
            expected: (
                self.expected.0 + o.expected.0,
                self.expected.1 + o.expected.1,
            ),
        }
    }

    /// Does the interval of `s` hold `v`? ` ✓` or ` ✗`, counted against
    /// `what`; nothing when there is no interval or no `v`.
    pub fn mark(&mut self, what: Against, s: &Stat, v: Option<f64>) -> &'static str {
        let (Some((a, b)), Some(v)) = (s.ci, v) else {
            return "";
        };
        let hit = a <= v && v <= b;
        let c = match what {
            Against::Theory => &mut self.theory,
            Against::Expected => &mut self.expected,
        };
        c.0 += 1;
        c.1 += u32::from(!hit);
        if hit {
            " ✓"
        } else {
            " ✗"
        }
    }

    /// The sentence under a table of marks: how many comparisons it makes,
    /// how many miss, and how many would miss by chance (empty without
    /// comparisons).
    pub fn sentence(&self) -> String {
        let k = self.made();
        if k == 0 {
            return String::new();
        }
        let part = |(n, x): (u32, u32), name: &str| format!("{n} with `{name}`, {x} of them ✗");
        let parts: Vec<String> = [(self.theory, "theory"), (self.expected, "expected")]
            .into_iter()
            .filter(|(c, _)| c.0 > 0)
            .map(|(c, name)| part(c, name))
            .collect();
        format!(
            "Comparisons in this table: K = {k} ({}); {} miss. With K comparisons at 95%, about 0.05 × {k} = {:.1} are expected to miss by chance even when every prediction is exact (a rough count: the comparisons are correlated).",
            parts.join("; "),
            self.missed(),
            0.05 * f64::from(k)
        )
    }
}

/// `estimate [lo, hi]` of `s` and the step its predictions are written at.
pub fn stat_cell(s: &Stat) -> (Cell, Option<i32>) {
    numbers::interval(s.estimate, s.ci, 4, &[s.theory, s.expected])
}

/// A prediction `v` beside an estimate written at `step`, with `mark`.
pub fn prediction(v: Option<f64>, step: Option<i32>, mark: &str) -> Cell {
    Cell::default()
        .num(v, numbers::prediction_step(step, v, 3))
        .and(mark)
}

/// `theory ✓ / expected ✓` at `step`, counted in `t`.
fn predictions(t: &mut Tally, s: &Stat, step: Option<i32>) -> Cell {
    let (a, b) = (
        t.mark(Against::Theory, s, s.theory),
        t.mark(Against::Expected, s, s.expected),
    );
    let mut c = prediction(s.theory, step, a).and(" / ");
    c.append(prediction(s.expected, step, b));
    c
}

/// A Markdown table of `rows` under `header`, in one notation.
fn md_table(s: &mut String, header: &[String], rows: &[Vec<Cell>]) {
    let (_, text) = numbers::render_rows(rows);
    let _ = writeln!(s, "| {} |", header.join(" | "));
    let _ = writeln!(s, "|{}", "---|".repeat(header.len()));
    for r in text {
        let _ = writeln!(s, "| {} |", r.join(" | "));
    }
}

fn strings(h: &[&str]) -> Vec<String> {
    h.iter().map(|x| x.to_string()).collect()
}

/// A statistic, or the same scaled by 10^−`p` (a column written in units
/// of 10^p).
fn in_units(s: &Stat, p: i32) -> Stat {
    scaled(s, 10f64.powi(-p))
}

fn coordinate_table(
    s: &mut String,
    title: &str,
    rows: &[TrialSummary],
    pick: impl Fn(&TrialSummary) -> &CoordinateStats,
) -> Tally {
    let p = numbers::column_power(rows.iter().filter_map(|t| pick(t).variance.estimate));
    let unit = numbers::power_label(p);
    let mut tally = Tally::default();
    let body: Vec<Vec<Cell>> = rows
        .iter()
        .map(|t| {
            let c = pick(t);
            let mut v = vec![Cell::text(&t.name), Cell::text(t.level.to_string())];
            for st in [&c.lag1, &c.slope] {
                let (cell, step) = stat_cell(st);
                v.extend([cell, predictions(&mut tally, st, step)]);
            }
            let (cell, step) = stat_cell(&c.dfa_alpha);
            let e = c.dfa_alpha.expected;
            let m = tally.mark(Against::Expected, &c.dfa_alpha, e);
            v.extend([cell, prediction(e, step, m)]);
            let var = in_units(&c.variance, p);
            let (cell, step) = stat_cell(&var);
            v.extend([cell, predictions(&mut tally, &var, step)]);
            v
        })
        .collect();
    let _ = writeln!(s, "\n## {title}\n");
    let head = [
        "controller",
        "level",
        "lag-1 [95% CI]",
        "theory / expected",
        "slope [95% CI]",
        "theory / expected",
        "DFA α [95% CI]",
        "expected",
        &format!("variance{unit} [95% CI]"),
        &format!("theory / expected{unit}"),
    ];
    md_table(s, &strings(&head), &body);
    let _ = writeln!(s, "\n{}", tally.sentence());
    if tally.theory.1 > 0 {
        let trials = rows.first().map_or(0, |t| t.trials);
        let _ = writeln!(s, "\n`theory` is the N → ∞ value: it also misses where an estimator is biased at N = {trials} trials (the lag-1 of a random walk of N trials is below 1); `expected` includes that bias.");
    }
    tally
}

/// The gains the error-correction slopes estimate, −slope, against the
/// true gains the controllers applied: the estimate, its bias [95% CI] and
/// the bias the linear model expects (execution noise biases it; more data
/// does not remove that).
fn gain_table(s: &mut String, rows: &[TrialSummary]) {
    let _ = writeln!(s, "\n## Gain estimates against the true gains\n");
    let _ = writeln!(s, "The least-squares gain estimate is −slope of δ_{{k+1}} − δ_k on δ_k. Bias = estimate − true gain, with its 95% interval; `expected` is the linear model's expectation of the bias.\n");
    let body: Vec<Vec<Cell>> = rows
        .iter()
        .map(|t| {
            let mut v = vec![Cell::text(&t.name), Cell::text(t.level.to_string())];
            for (st, gain) in [
                (&t.normal.slope, t.normal_gain),
                (&t.tangent_mean.slope, t.tangent_gain),
            ] {
                v.extend(gain_cells(st, gain));
            }
            v
        })
        .collect();
    let head = [
        "controller",
        "level",
        "true γ_P",
        "−slope of δ_P",
        "bias [95% CI]",
        "expected",
        "true γ_T",
        "−slope of δ_T",
        "bias [95% CI]",
        "expected",
    ];
    md_table(s, &strings(&head), &body);
}

/// The cells of one gain estimate against the true `gain` applied: the
/// true gain, −slope, the bias (−slope − gain) with its 95% interval, and
/// the bias the linear model expects, at the bias's step.
pub(crate) fn gain_cells(slope: &Stat, gain: f64) -> [Cell; 4] {
    let neg = |v: Option<f64>| v.map(|x| -x);
    // Unbiased is 0; the linear model expects `expected`.
    let bias = Stat {
        estimate: neg(slope.estimate).map(|x| x - gain),
        ci: slope.ci.map(|(a, b)| (-b - gain, -a - gain)),
        theory: Some(0.0),
        expected: neg(slope.expected).map(|x| x - gain),
    };
    let (cell, step) = stat_cell(&bias);
    [
        Cell::default().num(Some(gain), Some(-6)),
        Cell::default().num(neg(slope.estimate), step),
        cell,
        prediction(bias.expected, step, ""),
    ]
}

/// What the mean goal errors of `rows` say against the linear model's
/// prediction, 0 for γ_P > 0, and why intervals that exclude it are not
/// independent misses (empty without such a controller).
pub fn mean_goal_note(rows: &[TrialSummary]) -> String {
    let with: Vec<&TrialSummary> = rows
        .iter()
        .filter(|t| t.normal_gain > 0.0 && t.mean_goal_error.ci.is_some())
        .collect();
    let missed: Vec<(&TrialSummary, f64)> = with
        .iter()
        .filter_map(|t| {
            let m = &t.mean_goal_error;
            let ((a, b), v, p) = (m.ci?, m.estimate?, m.theory?);
            (!(a <= p && p <= b)).then(|| (*t, (v - p).abs() / ((b - a) / 3.92)))
        })
        .collect();
    let head = "Mean goal error: the linear model predicts 0 for a controller with γ_P > 0 (the loop integrates the goal error away)";
    if with.is_empty() {
        return String::new();
    }
    if missed.is_empty() {
        return format!("{head}; all {} intervals hold it.", with.len());
    }
    let names: Vec<String> = missed
        .iter()
        .map(|(t, _)| format!("{} at level {}", t.name, t.level))
        .collect();
    let z = missed.iter().map(|m| m.1);
    let (lo, hi) = (
        z.clone().fold(f64::INFINITY, f64::min),
        z.fold(0.0, f64::max),
    );
    let z = if format!("{lo:.1}") == format!("{hi:.1}") {
        format!("{lo:.1}")
    } else {
        format!("{lo:.1} to {hi:.1}")
    };
    format!(
        "{head}, yet {} of {} intervals exclude 0 ({}). They are not independent misses: every controller draws the same noise (one stream per seed, level, sequence and trial), and to first order mean(e) = (|g_s|/γ_P)·mean(w·n), the sample mean of the process noise along n divided by γ_P, so at one level every controller scales one and the same draw. That draw lies {z} standard errors from 0 here (z = |estimate|/(interval width/3.92)); a 95% interval misses such a draw about 1 time in 20, and then at every controller of the level at once.",
        missed.len(),
        with.len(),
        names.join(", ")
    )
}

fn controller_table(s: &mut String, rows: &[TrialSummary]) {
    let _ = writeln!(s, "## Controllers\n");
    let body: Vec<Vec<Cell>> = rows
        .iter()
        .filter(|t| t.level == 0)
        .map(|t| {
            let sens = t.body_goal_sensitivity;
            vec![
                Cell::text(&t.name),
                Cell::text(&t.law),
                Cell::default().num(Some(t.normal_gain), Some(-6)),
                Cell::default().num(Some(t.tangent_gain), Some(-6)),
                Cell::default().num(sens, sens.and_then(|v| numbers::sig_step(v, 6))),
            ]
        })
        .collect();
    let head = [
        "controller",
        "law",
        "γ_P",
        "γ_T",
        "body-goal sensitivity \\|g_s\\|/√(γ_P(2−γ_P)) (m)",
    ];
    md_table(s, &strings(&head), &body);
}

/// The "Trials" heading of summary.md and its line of noise multipliers,
/// one per level (for every task).
pub(super) fn trials_heading(s: &mut String, rows: &[TrialSummary]) {
    let _ = writeln!(s, "\n## Trials\n");
    let mut levels: Vec<(u32, f64)> = rows.iter().map(|t| (t.level, t.noise)).collect();
    levels.sort_by_key(|l| l.0);
    levels.dedup_by_key(|l| l.0);
    let levels: Vec<String> = levels
        .iter()
        .map(|(l, v)| format!("level {l}: ×{}", numbers::multiplier(*v)))
        .collect();
    let _ = writeln!(s, "Noise multipliers: {}.\n", levels.join(", "));
}

/// The first cells of a partition's row of the trials table, for every
/// task: controller, level, sequences present/planned, ok trials and the
/// failed trials by class ("0" without any).
pub(crate) fn partition_cells(t: &TrialSummary) -> Vec<Cell> {
    let failed: Vec<String> = Status::FAILURES
        .iter()
        .zip(t.failures)
        .filter(|(_, c)| *c > 0)
        .map(|(n, c)| format!("{n} {c}"))
        .collect();
    vec![
        Cell::text(&t.name),
        Cell::text(t.level.to_string()),
        Cell::text(format!("{}/{}", t.present, t.sequences)),
        Cell::text(t.ok.to_string()),
        Cell::text(if failed.is_empty() {
            "0".to_string()
        } else {
            failed.join(", ")
        }),
    ]
}

fn trials_table(s: &mut String, rows: &[TrialSummary]) -> Tally {
    trials_heading(s, rows);
    let mut tally = Tally::default();
    let body: Vec<Vec<Cell>> = rows
        .iter()
        .map(|t| {
            let mean = scaled(&t.mean_goal_error, MM_PER_M);
            let std = scaled(&t.std_goal_error, MM_PER_M);
            let (mean_cell, mean_step) = stat_cell(&mean);
            let (std_cell, std_step) = stat_cell(&std);
            let m = tally.mark(Against::Theory, &mean, mean.theory);
            let mut v = partition_cells(t);
            v.extend([
                mean_cell,
                prediction(mean.theory, mean_step, m),
                std_cell,
                predictions(&mut tally, &std, std_step),
            ]);
            v
        })
        .collect();
    let head = [
        "controller",
        "level",
        "sequences present/planned",
        "ok trials",
        "failed trials",
        "mean goal error (mm) [95% CI]",
        "predicted (mm)",
        "std goal error (mm) [95% CI]",
        "theory / expected (mm)",
    ];
    md_table(s, &strings(&head), &body);
    let _ = writeln!(s, "\n{}", tally.sentence());
    let note = mean_goal_note(rows);
    if !note.is_empty() {
        let _ = writeln!(s, "\n{note}");
    }
    tally
}

/// summary.md's notes on planned sequences not on disk and on too few
/// sequences (`units` per partition) for the bootstrap (nothing when
/// neither applies).
pub(super) fn completeness(s: &mut String, rows: &[TrialSummary], units: u64) {
    let missing: u64 = rows
        .iter()
        .map(|t| t.sequences.saturating_sub(t.present))
        .sum();
    if missing > 0 {
        let _ = writeln!(s, "\n**Incomplete**: {missing} planned sequences are not on disk (an interrupted or sharded run); rerun or finish the shards, then `airgem summarize`.");
    }
    if units < FEW_SEQUENCES {
        let _ = writeln!(s, "\n**Few sequences**: the intervals resample {units} sequences; with fewer than {FEW_SEQUENCES} the bootstrap sees too few units to be trusted (intervals come out too narrow). Run more sequences before reading them.");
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
        "model `{}`, f(q*) = {:.9} m, target {} m, sensitivity |g_s| = {} m, {} sequences of {trials} trials per controller and level, manifest {}, {}\n",
        m.model.name(),
        rec.y_star(),
        rec.line_target(),
        Cell::default()
            .num(Some(rec.sensitivity()), numbers::sig_step(rec.sensitivity(), 7))
            .alone(),
        m.units(),
        rec.hash,
        rec.engine
    );
    controller_table(&mut s, rows);
    let mut tally = trials_table(&mut s, rows);
    tally = tally.plus(coordinate_table(
        &mut s,
        "δ_P, normal to the GEM",
        rows,
        |t| &t.normal,
    ));
    tally = tally.plus(coordinate_table(
        &mut s,
        "δ_T, along the GEM (mean over the tangent basis)",
        rows,
        |t| &t.tangent_mean,
    ));
    gain_table(&mut s, rows);
    for i in 0..rec.gem.tangent_basis.len() {
        tally = tally.plus(coordinate_table(
            &mut s,
            &format!("Tangent direction t{}", i + 1),
            rows,
            |t| &t.tangent[i],
        ));
    }
    completeness(&mut s, rows, m.units());
    conventions(&mut s, tally);
    s
}

fn conventions(s: &mut String, tally: Tally) {
    let _ = writeln!(s, "\n## Conventions\n");
    let _ = writeln!(s, "* Coordinates: d = S⁻¹(q − q*) over the subset, δ_P = n·d (`normal`), t_i = b_i·d (`t1`, ...) with the tangent basis of `manifest.json`; every trial counts (d is known before the shot), the goal error only where the trial is `ok`.");
    let _ = writeln!(s, "* lag-1: pooled over sequences, each centred on its own mean. slope: the pooled within-sequence least-squares slope of δ_{{k+1}} − δ_k on δ_k. DFA α: DFA1 over log-spaced windows from 4 to N/4 trials. variance: over all trials of all sequences.");
    let _ = writeln!(s, "* theory: the linear model's stationary value (lag-1 1 − γ, slope −γ, Var δ_P = nᵀΣ_w n/(γ_P(2 − γ_P)), std(e) = |g_s|·√Var δ_P; with execution noise the biased forms of docs/statistics.md §7). expected: the linear model's exact expectation of the same estimator for N trials from d_0 = 0, which includes the estimators' finite-N bias. ✓/✗: whether the 95% interval holds the prediction.");
    let _ = writeln!(s, "* Multiple comparisons: this file makes K = {} ✓/✗ comparisons, {} of them ✗; at 95%, about 0.05 × {} = {:.1} would miss by chance even if every prediction were exact.", tally.made(), tally.missed(), tally.made(), 0.05 * f64::from(tally.made()));
    let _ = writeln!(s, "* Numbers: goal errors in mm. An estimate and its interval are rounded to two significant digits of the estimate's distance to the nearer bound, so the three print differently, and the predictions beside them to the same step; a value that rounds to 0 there is written 0. A table is in fixed point, or in scientific notation throughout where fixed point would need more than {} decimals; `[×10ⁿ]` in a header: that column is written in units of 10ⁿ.", numbers::MAX_DECIMALS);
    let _ = writeln!(s, "* 95% intervals: BCa bootstrap over sequences ({REPLICATES} replicates, seeded by the manifest seed and the controller and level).");
}
