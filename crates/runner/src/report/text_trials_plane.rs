//! The text of a sequence experiment's report where the goal has m > 1
//! components (the plane task): the run table, the goal-error tables (the
//! distance to the target and each goal component), each normal
//! direction's lag-1 and variance against its AR(1) theory, and the
//! paragraphs of the four figures, in the plane's quantities (x_final,
//! y_final in mm; the normal coordinates n1 … nm; the tangent coordinates
//! t1 …). Every number is the trial summary's ([`TrialSummary`], as in
//! `summary.md`), at the same rounding.

use super::document::Block;
use super::plane::{plane_run_table, PlaneRun};
use super::section_trials::{controller_label, fmt_beside, fmt_stat, range, windows, Sequence0};
use super::section_trials_gem::rms;
use super::text_trials::{expected, table};
use super::trials_run::TrialRun;
use super::util::{fmt_g, Cell};
use crate::analysis::trial_summary::{CoordinateStats, Stat, TrialSummary};
use crate::analysis::trial_tables::numbers::{column_power, power_label};
use crate::analysis::trial_tables::{prediction, scaled, stat_cell, Against, Tally, MM_PER_M};

/// Goal component `j`'s name and its target's: (`x_final`, `x_T`).
pub(crate) fn error_names(run: &TrialRun, j: usize) -> (&'static str, String) {
    (run.goal_name(j), format!("{}_T", run.goal_axis(j)))
}

/// `σ_1 = 34.97 m, σ_2 = 8.842 m`: the sensitivities per unit of each
/// normal coordinate.
fn sensitivities(p: &PlaneRun) -> String {
    p.sensitivities
        .iter()
        .enumerate()
        .map(|(i, s)| format!("σ_{} = {} m", i + 1, fmt_g(*s, 4)))
        .collect::<Vec<_>>()
        .join(", ")
}

fn row(item: &str, value: String) -> Vec<String> {
    vec![item.to_string(), value]
}

/// The run table of a plane sequence experiment.
pub(crate) fn run_table(p: &PlaneRun, rows: &[TrialSummary], level_label: &str) -> Block {
    let pair = |v: [f64; 2], sig: usize| format!("({}, {}) m", fmt_g(v[0], sig), fmt_g(v[1], sig));
    let n = rows
        .first()
        .map_or("—".to_string(), |s| s.trials.to_string());
    plane_run_table(
        p,
        vec![
            row("trials per sequence N", n),
            row(
                "sequences per controller and level S",
                p.shots_per_level.to_string(),
            ),
        ],
        vec![
            row("goal at q* (x_final, y_final)", pair(p.goal_star, 9)),
            row("sensitivities (per unit of n1, n2)", sensitivities(p)),
        ],
        row("level of the figures", level_label.to_string()),
    )
}

/// The goal-error tables: the distance to the target per controller and
/// level, then each goal component's mean and std against the linear
/// model, in mm, each table with the count of its comparisons.
pub(crate) fn goal_tables(run: &TrialRun, rows: &[TrialSummary], b: &mut Vec<Block>) {
    let body: Vec<Vec<Cell>> = rows
        .iter()
        .map(|s| {
            vec![
                Cell::text(&s.name),
                Cell::text(s.level.to_string()),
                Cell::text(format!("{} of {}", s.present, s.sequences)),
                Cell::text(s.ok.to_string()),
                Cell::text(super::text_trials::failed(s)),
                stat_cell(&scaled(&s.mean_goal_error, MM_PER_M)).0,
                stat_cell(&scaled(&s.std_goal_error, MM_PER_M)).0,
            ]
        })
        .collect();
    b.push(table(
        &[
            "controller",
            "level",
            "sequences",
            "ok trials",
            "failed trials",
            "mean distance to target [mm]",
            "std distance [mm]",
        ],
        &body,
    ));
    let mut tally = Tally::default();
    let mut body: Vec<Vec<Cell>> = Vec::new();
    for s in rows {
        for (j, c) in s.goal_components.iter().enumerate() {
            let (name, target) = error_names(run, j);
            let mean = scaled(&c.mean, MM_PER_M);
            let (cell, step) = stat_cell(&mean);
            let m = tally.mark(Against::Theory, &mean, mean.theory);
            let mut v = vec![
                Cell::text(&s.name),
                Cell::text(s.level.to_string()),
                Cell::text(format!("{name} − {target}")),
                cell,
                prediction(mean.theory, step, m),
            ];
            let std = scaled(&c.std, MM_PER_M);
            let (cell, step) = stat_cell(&std);
            v.extend([cell, expected(&mut tally, &std, step)]);
            body.push(v);
        }
    }
    b.push(table(
        &[
            "controller",
            "level",
            "goal error",
            "mean [mm]",
            "pred.",
            "std [mm]",
            "exp.",
        ],
        &body,
    ));
    if tally.made() > 0 {
        b.push(Block::Para(tally.sentence()));
    }
}

/// `estimate [lo, hi] against theory v ✓, expected w ✓`.
fn against(s: &Stat, tally: &mut Tally) -> String {
    let t = tally.mark(Against::Theory, s, s.theory);
    let e = tally.mark(Against::Expected, s, s.expected);
    format!(
        "{} against theory {}{t}, expected {}{e}",
        fmt_stat(s),
        fmt_beside(s, s.theory),
        fmt_beside(s, s.expected)
    )
}

/// Each normal direction's lag-1 and variance at the report's level
/// against its AR(1) theory, one paragraph per direction, from the trial
/// summary (the numbers of `summary.md`'s tables `n1, along the normal
/// direction v_1`, …, at the same rounding and in the same units).
pub(crate) fn direction_blocks(
    run: &TrialRun,
    summary: &[TrialSummary],
    level: usize,
    b: &mut Vec<Block>,
) {
    b.push(Block::Section(
        "Each normal direction against its AR(1) theory".to_string(),
    ));
    let trials = summary.first().map_or(0, |s| s.trials);
    b.push(Block::Para(format!(
        "To first order each normal coordinate n_i = v_i·d is its own scalar loop, n_(k+1) = (1 − γ_P,i) n_k + w_k, an AR(1) \
process: its lag-1 autocorrelation is 1 − γ_P,i and its variance v_iᵀΣ_w v_i / (γ_P,i(2 − γ_P,i)) in the stationary state \
(`theory`, N → ∞); `expected` is the linear model's expectation of the same estimator for N = {trials} trials from d_0 = 0, \
which includes the estimators' finite-N bias. Below, per normal direction and controller at level {level}: the estimate with \
its 95% bootstrap interval over sequences, ✓ where the interval holds the prediction and ✗ where it does not. Variances are in \
the scaled units squared, in units of the power of ten named, as in `summary.md`."
    )));
    let at: Vec<&TrialSummary> = summary
        .iter()
        .filter(|s| s.level as usize == level)
        .collect();
    let sigma = match &run.task {
        super::trials_run::TrialTask::Plane(p) => p.sensitivities.clone(),
        super::trials_run::TrialTask::Line(_) => Vec::new(),
    };
    let mut tally = Tally::default();
    for i in 0..run.m() {
        let n = run.normal_name(i);
        let p = column_power(
            summary
                .iter()
                .filter_map(|s| s.normals.get(i)?.variance.estimate),
        );
        let per: Vec<String> = at
            .iter()
            .filter_map(|s| {
                let c = s.normals.get(i)?;
                let gain = s.normal_gains.get(i).copied().unwrap_or(f64::NAN);
                let var = scaled(&c.variance, 10f64.powi(-p));
                Some(format!(
                    "{} (γ_P,{} = {}): lag-1 {}; variance{} {}",
                    s.name,
                    i + 1,
                    fmt_g(gain, 3),
                    against(&c.lag1, &mut tally),
                    power_label(p),
                    against(&var, &mut tally),
                ))
            })
            .collect();
        let s = sigma.get(i).map_or(String::new(), |s| {
            format!(", σ_{} = {} m per unit", i + 1, fmt_g(*s, 4))
        });
        b.push(Block::Para(format!(
            "{n} (along the normal direction v_{}{s}): {}.",
            i + 1,
            per.join("; ")
        )));
    }
    // The same comparisons as the tables above: they are counted there.
    let _ = tally;
}

/// The paragraph of `trials_series`.
pub(crate) fn series_paragraph(
    run: &TrialRun,
    level_label: &str,
    rows: &[&TrialSummary],
    first: &[Option<Sequence0>],
) -> String {
    let m = run.m();
    let names = |f: &dyn Fn(usize) -> String| (0..m).map(f).collect::<Vec<_>>().join(" and ");
    let errors = names(&|j| {
        let (g, t) = error_names(run, j);
        format!("{g} − {t}")
    });
    let normals = names(&|i| run.normal_name(i));
    let per: Vec<String> = rows
        .iter()
        .zip(first)
        .filter_map(|(s, f)| {
            let f = f.as_ref()?;
            let mut v: Vec<String> = f
                .normals
                .iter()
                .enumerate()
                .map(|(i, n)| format!("{} in {}", run.normal_name(i), range(n)))
                .collect();
            if let Some(t) = f.tangents.first() {
                v.push(format!("t1 in {}", range(t)));
            }
            if let Some(d) = f.errors.get(m) {
                let far = d.iter().flatten().fold(0.0, |a: f64, b| a.max(*b));
                v.push(format!("distance up to {} mm", fmt_g(far * MM_PER_M, 3)));
            }
            Some(format!("{}: {}", s.name, v.join(", ")))
        })
        .collect();
    format!(
        "Sequence 0 of each controller at {level_label}, trial by trial. Top row: the goal error of each component, {errors} \
in mm (the rest point's offset from the target). Middle row: the normal coordinates {normals} of the scaled deviation \
d = S⁻¹(q − q*) (the trial parts' columns), which carry the goal error: to first order it moves σ_i along u_i per unit of n_i. \
Bottom row: the distance to the target in mm, and t1, the first coordinate along the GEM, which leaves the rest point unchanged \
to first order. Each normal coordinate is its own loop: the controller keeps a share 1 − γ_P,i of n_i from one trial to the \
next, so the normal coordinates and the error components stay about 0 and change sign often. t1 wanders like a random walk \
with γ_T = 0 (minimum intervention) and is pulled back towards 0 with γ_T > 0. Controllers with the same gain along a direction \
see the same noise there, so their lines nearly coincide (earlier controllers are drawn wider). Ranges over the sequence: {}.",
        if per.is_empty() {
            "no sequence 0 on disk".to_string()
        } else {
            per.join("; ")
        }
    )
}

/// `f(name, stats)` of each normal coordinate of `s`.
fn per_normal(
    run: &TrialRun,
    s: &TrialSummary,
    f: impl Fn(String, &CoordinateStats) -> String,
) -> Vec<String> {
    s.normals
        .iter()
        .enumerate()
        .map(|(i, c)| f(run.normal_name(i), c))
        .collect()
}

/// One coordinate's lag-1 and slope beside their expectations.
fn lag_slope(name: &str, c: &CoordinateStats) -> String {
    format!(
        "{name} lag-1 {} (expected {}), slope {} (expected {})",
        fmt_stat(&c.lag1),
        fmt_beside(&c.lag1, c.lag1.expected),
        fmt_stat(&c.slope),
        fmt_beside(&c.slope, c.slope.expected),
    )
}

/// The paragraph of `trials_correction`.
pub(crate) fn correction_paragraph(
    run: &TrialRun,
    level_label: &str,
    rows: &[&TrialSummary],
    has_tangent: bool,
) -> String {
    let m = run.m();
    let normals = (0..m)
        .map(|i| run.normal_name(i))
        .collect::<Vec<_>>()
        .join(", ");
    let per: Vec<String> = rows
        .iter()
        .map(|s| {
            let mut v = per_normal(run, s, |n, c| lag_slope(&n, c));
            if has_tangent {
                v.push(lag_slope("δ_T", &s.tangent_mean));
            }
            format!("{}: {}", controller_label(s), v.join("; "))
        })
        .collect();
    let mip: String = rows
        .iter()
        .filter(|s| has_tangent && s.tangent_gain == 0.0 && s.normal_gains.iter().all(|g| *g > 0.0))
        .map(|s| {
            let lags = s
                .normals
                .iter()
                .enumerate()
                .map(|(i, c)| {
                    format!(
                        "{} lag-1 = {}",
                        run.normal_name(i),
                        fmt_beside(&c.lag1, c.lag1.estimate)
                    )
                })
                .collect::<Vec<_>>()
                .join(", ");
            format!(
                " Minimum intervention ({}): δ_T wanders (α = {}, lag-1 = {}) while every normal direction is corrected ({lags}).",
                s.name,
                fmt_beside(&s.tangent_mean.dfa_alpha, s.tangent_mean.dfa_alpha.estimate),
                fmt_beside(&s.tangent_mean.lag1, s.tangent_mean.lag1.estimate),
            )
        })
        .collect();
    format!(
        "For each controller at {level_label}: the lag-1 autocorrelation ρ (upper row) and the error-correction slope (lower \
row, the least-squares slope of Δy_k = y_(k+1) − y_k on y_k) of each normal coordinate ({normals}) and of δ_T (averaged over the \
tangent coordinates t_i), one column each, pooled over the sequences on disk, with 95% bootstrap intervals over sequences as \
error bars. Black triangles: the linear model's expectation of the same estimator for N trials from d_0 = 0; red crosses: its \
stationary value, the AR(1) theory of each coordinate (ρ = 1 − γ, slope = −γ with the controller's gain along it; none where \
there is no stationary law). Grey dashed lines mark ρ = 0, 1 and slopes 0, −1. A direction corrected completely has ρ ≈ 0 and \
slope ≈ −1; one left alone ρ ≈ 1 and slope ≈ 0; an `lq` controller's gains differ between the normal directions, and so do \
its estimates. Here: {}.{mip}",
        per.join("; ")
    )
}

/// The paragraph of `trials_dfa`.
pub(crate) fn dfa_paragraph(run: &TrialRun, level_label: &str, rows: &[&TrialSummary]) -> String {
    let m = run.m();
    let names = (0..m)
        .map(|i| run.normal_name(i))
        .chain(std::iter::once("t1".to_string()))
        .collect::<Vec<_>>()
        .join(", ");
    let windows = windows(rows);
    let alpha = |name: String, c: &CoordinateStats| {
        format!(
            "{name} α = {} (expected {})",
            fmt_stat(&c.dfa_alpha),
            fmt_beside(&c.dfa_alpha, c.dfa_alpha.expected)
        )
    };
    let per: Vec<String> = rows
        .iter()
        .map(|s| {
            let mut v = per_normal(run, s, alpha);
            if let Some(c) = s.tangent.first() {
                v.push(alpha("t1".to_string(), c));
            }
            format!("{}: {}", s.name, v.join(", "))
        })
        .collect();
    format!(
        "DFA1 of {names} (left to right) at {level_label}: F(n) is the root-mean-square deviation of the integrated, \
mean-removed series from its least-squares line in windows of n trials, pooled over the sequences on disk (windows n = \
{windows}), on log-log axes; solid lines with markers are measured, thick dashed lines in the same colour are the linear \
model's expectation. The DFA exponent α is the slope of log F(n) against log n (the fitted value is in the legend with the \
expected one): α ≈ 0.5 means uncorrelated fluctuations (every deviation corrected at once), α ≈ 1.5 a random walk (nothing \
corrected), and values in between a persistent series, corrected slowly; each normal direction with its own gain has its own \
α. Here, with 95% bootstrap intervals: {}.",
        per.join("; ")
    )
}

/// The paragraph of `trials_gem`.
pub(crate) fn gem_paragraph(
    run: &TrialRun,
    level_label: &str,
    rows: &[&TrialSummary],
    first: &[Option<Sequence0>],
    trials: u64,
) -> String {
    let subset = match &run.task {
        super::trials_run::TrialTask::Plane(p) => p.subset_names(),
        super::trials_run::TrialTask::Line(_) => String::new(),
    };
    let per: Vec<String> = rows
        .iter()
        .zip(first)
        .filter_map(|(s, f)| {
            let f = f.as_ref()?;
            let normal: Vec<f64> = (0..f.trial.len())
                .map(|k| f.normals.iter().map(|n| n[k] * n[k]).sum::<f64>().sqrt())
                .collect();
            let far = f
                .tangents
                .first()
                .map_or(0.0, |t| t.iter().map(|v| v.abs()).fold(0.0, f64::max));
            Some(format!(
                "{}: rms |n| {}, largest |t1| {}",
                s.name,
                fmt_g(rms(&normal), 3),
                fmt_g(far, 3)
            ))
        })
        .collect();
    let tangent = match run.tangent_dims {
        0 => "",
        1 => " Below: t1 against n1, the one direction along the GEM against the first normal one.",
        _ => " Below: the first two tangent coordinates (t1, t2), along which the rest point does not move to first order.",
    };
    format!(
        "Sequence 0 of each controller (one column each) at {level_label}, in the scaled coordinates d = S⁻¹(q − q*) over the \
GEM subset ({subset}). Above: the GEM's normal space (n1, n2), onto which the whole GEM projects, to first order, as the one \
point q* (the red dot at the origin), so distance from the origin is goal error.{tangent} Every panel is on one scale, so the spreads compare directly. Points \
are trials, joined in order by a faint grey line and coloured by trial index k on viridis from dark purple (k = 0) to yellow \
(k = {last}); failed trials are purple crosses. With γ_T = 0 (minimum intervention) the walk drifts along the GEM, later trials \
far from q*, while its normal cloud stays as tight as the other controllers'; with γ_T > 0 the tangent walk stays in a cloud \
about q*, tighter the larger γ_T. Per controller: {}.",
        if per.is_empty() {
            "no sequence 0 on disk".to_string()
        } else {
            per.join("; ")
        },
        last = trials.saturating_sub(1),
    )
}
