//! The report's text: the run and operating-point tables, the per-level
//! summary with its intervals and conventions, and the figure sections.

use super::data::RunInfo;
use super::document::Block;
use super::symbols::symbol;
use super::util::{fmt_g, interval, multiplier, render_rows, sig_step, Cell, Notation};
use super::{Built, Coverage, CAMERA};
use crate::analysis::level::LevelSummary;
use crate::analysis::trial_tables::prediction;
use airgem_core::task::Component;

/// What was drawn, for the report's text.
pub(crate) struct Drawn<'a> {
    /// The report's title ([`title`]).
    pub title: &'a str,
    /// Shots on disk against shots planned.
    pub coverage: &'a Coverage,
    /// The level of Figures 4-6.
    pub level: usize,
    /// Its label, e.g. `level 5 (noise ×0.0003162)`.
    pub level_label: &'a str,
    /// The figures, in report order.
    pub figures: &'a [Built],
    /// What was not drawn, and why.
    pub skipped: &'a [String],
    /// The summary's warnings ([`crate::analysis::summary::warnings`]).
    pub warnings: &'a [String],
}

/// The report's title: `airgem report: NAME`, with `PARTIAL: N of M shots`
/// when fewer shots than planned are on disk.
/// The report's title, marked PARTIAL with the units on disk when some
/// are missing (of either kind of experiment).
pub(crate) fn title(name: &str, coverage: &Coverage) -> String {
    if coverage.is_partial() {
        format!(
            "airgem report: {name} (PARTIAL: {} of {} {})",
            coverage.present, coverage.planned, coverage.unit
        )
    } else {
        format!("airgem report: {name}")
    }
}

/// One row of the "Run" table.
pub(crate) type Row = Vec<String>;

fn row(item: &str, value: String) -> Row {
    vec![item.to_string(), value]
}

/// The rows of a run table after its counts: the `n` levels (`levels`,
/// their multipliers written out), the seed and the noise (compact JSON).
pub(crate) fn plan_rows(n: usize, levels: &str, seed: &str, noise: &str) -> [Row; 3] {
    [
        row("levels (noise multipliers)", format!("{n}: {levels}")),
        row("seed", seed.to_string()),
        row("noise", format!("`{noise}`")),
    ]
}

/// The "Run" table of either kind of experiment: the run's identity, its
/// `counts` rows, its levels, seed, noise and target, its `extra` rows,
/// the GEM scaling and subset, and `level` (the row naming the level of
/// the per-level figures).
pub(crate) fn run_table(run: &RunInfo, counts: Vec<Row>, extra: Vec<Row>, level: Row) -> Block {
    let levels = run
        .levels
        .iter()
        .map(|v| format!("×{}", multiplier(*v)))
        .collect::<Vec<_>>()
        .join(", ");
    let subset = if run.subset.is_empty() {
        "—".to_string()
    } else {
        run.subset
            .iter()
            .map(|c| c.name())
            .collect::<Vec<_>>()
            .join(", ")
    };
    let mut rows = vec![
        row("name", run.name.clone()),
        row("engine", run.engine.clone()),
        row("manifest hash", format!("`{}`", run.manifest_hash)),
        row("model", run.model.to_string()),
    ];
    rows.extend(counts);
    rows.extend(plan_rows(run.levels.len(), &levels, &run.seed, &run.noise));
    rows.push(row("target y_T", format!("{} m", fmt_g(run.target, 7))));
    rows.extend(extra);
    rows.push(row(
        "GEM scaling, subset",
        format!("{}; {subset}", run.scaling),
    ));
    rows.push(level);
    Block::Table {
        header: vec!["item".to_string(), "value".to_string()],
        rows,
    }
}

pub(crate) fn blocks(run: &RunInfo, summary: &[LevelSummary], d: &Drawn) -> Vec<Block> {
    let mut b = Vec::new();
    b.push(Block::Title(d.title.to_string()));
    if d.coverage.is_partial() {
        b.push(Block::Para(format!(
            "PARTIAL: {} of {} planned shots are on disk. The run is interrupted, still running, or sharded with shards left \
to run: every statistic and figure here describes only the shots on disk (each figure says so in a red banner). Finish the run \
(rerun the same command, or the missing shards), then draw the report again.",
            d.coverage.present, d.coverage.planned
        )));
    }
    b.push(Block::Para(
        "Generated from this results directory alone (`manifest.json`, `shots/`); only the deterministic motion \
of Figures 2-3 is re-simulated. Regenerating it from the same content gives the same files; `report.json` records the digest of the \
parts it was drawn from."
            .to_string(),
    ));

    if !d.warnings.is_empty() {
        b.push(Block::Section("Warnings".to_string()));
        b.push(Block::List(d.warnings.to_vec()));
    }

    b.push(Block::Section("Run".to_string()));
    b.push(run_table(
        run,
        vec![row("shots per level", run.shots_per_level.to_string())],
        Vec::new(),
        row("level in Figures 4-6", d.level_label.to_string()),
    ));

    b.push(Block::Section("Operating point q*".to_string()));
    b.push(Block::Para(format!(
        "f(q*) = {} m; sensitivity |g| = {} m per unit of the scaled coordinates (`derived.sensitivity`).",
        fmt_g(run.y_star, 9),
        fmt_g(run.sensitivity, 6)
    )));
    let normal_of = |c: Component| {
        run.normal
            .iter()
            .find(|(x, _)| *x == c)
            .map_or("—".to_string(), |(_, v)| fmt_g(*v, 6))
    };
    b.push(Block::Table {
        header: [
            "component",
            "unit",
            "q*",
            "∂f/∂q_i [m/unit]",
            "σ at ×1",
            "scale s_i",
            "normal n_i",
        ]
        .map(str::to_string)
        .to_vec(),
        rows: Component::ALL
            .iter()
            .map(|c| {
                vec![
                    format!("`{}` ({})", c.name(), symbol(*c)),
                    c.unit().to_string(),
                    fmt_g(run.q_star.get(*c), 8),
                    fmt_g(run.gradient[c.index()], 6),
                    fmt_g(run.sigma[c.index()], 4),
                    fmt_g(run.scales[c.index()], 6),
                    normal_of(*c),
                ]
            })
            .collect(),
    });

    b.push(Block::Section("Summary per level".to_string()));
    summary_blocks(run, summary, &mut b);

    b.push(Block::Section("Figures".to_string()));
    b.push(Block::Para(format!(
        "Each figure is in `figures/` as PNG and SVG with the same basename. Figures 4-6 show level {}. The 3-D views use a fixed \
camera: pitch = {} rad, yaw = {} rad, scale = {} (plotters' projection).",
        d.level, CAMERA.pitch, CAMERA.yaw, CAMERA.scale
    )));
    figure_blocks(&mut b, d.figures, d.skipped);
    b
}

/// An estimate and its `[lo, hi]` in two cells, at one step (that of
/// [`interval`] with `predictions`), and that step.
fn est_ci(
    v: Option<f64>,
    ci: Option<(f64, f64)>,
    sig: usize,
    predictions: &[Option<f64>],
) -> ([Cell; 2], Option<i32>) {
    let (_, step) = interval(v, ci, sig, predictions);
    let step = step.or_else(|| v.and_then(|v| sig_step(v, sig)));
    let bounds = match ci {
        Some((a, b)) => Cell::text("[")
            .num(Some(a), step)
            .and(", ")
            .num(Some(b), step)
            .and("]"),
        None => Cell::text("—"),
    };
    ([Cell::default().num(v, step), bounds], step)
}

/// `v` with `sig` significant digits.
fn sig(v: Option<f64>, sig: usize) -> Cell {
    Cell::default().num(v, v.and_then(|v| sig_step(v, sig)))
}

/// A table of `rows` under `header`, its numbers in one notation.
fn table(header: &[&str], rows: &[Vec<Cell>]) -> Block {
    Block::Table {
        header: header.iter().map(|x| x.to_string()).collect(),
        rows: render_rows(rows).1,
    }
}

/// The goal-error values per level in `unit` (m, or mm with `k` = 1000).
fn goal_rows(rows: &[LevelSummary], k: f64) -> Vec<Vec<Cell>> {
    let x = |v: Option<f64>| v.map(|v| v * k);
    rows.iter()
        .map(|r| {
            let (lin, comp) = (x(Some(r.linear_std)), x(r.complete_std));
            let ([std, ci], step) = est_ci(
                x(r.std_goal_error),
                r.std_goal_error_ci.map(|(a, b)| (a * k, b * k)),
                4,
                &[lin, comp],
            );
            let at = |v: Option<f64>| prediction(v, step, "");
            // A mean is written to two significant digits of its standard
            // error std/√ok, its predicted shift beside it at that step.
            let se = x(r.std_goal_error).map(|sd| sd / (r.ok.max(1) as f64).sqrt());
            let mean_step = se.and_then(|v| sig_step(v, 2));
            let mean = x(r.mean_goal_error);
            let mean = match mean_step {
                Some(_) => Cell::default().num(mean, mean_step),
                None => sig(mean, 5),
            };
            vec![
                Cell::text(r.level.to_string()),
                mean,
                prediction(x(Some(r.complete_mean_shift)), mean_step, ""),
                std,
                ci,
                at(lin),
                at(comp),
            ]
        })
        .collect()
}

/// The goal-error table: in mm where that fits in fixed point, else in m.
fn goal_table(rows: &[LevelSummary]) -> Block {
    let mm = goal_rows(rows, 1e3);
    let (body, unit) = if render_rows(&mm).0 == Notation::Fixed {
        (mm, "mm")
    } else {
        (goal_rows(rows, 1.0), "m")
    };
    let h = |x: &str| format!("{x} [{unit}]");
    let head = [
        "level".to_string(),
        h("mean goal error"),
        h("O(ε⁴) mean shift"),
        h("std goal error"),
        "95% CI".to_string(),
        h("linear std"),
        h("O(ε⁴) std"),
    ];
    table(&head.iter().map(String::as_str).collect::<Vec<_>>(), &body)
}

fn summary_blocks(run: &RunInfo, rows: &[LevelSummary], b: &mut Vec<Block>) {
    b.push(Block::Para(
        "Computed from the verified part files when the report is drawn (the same code as `airgem summarize`). Goal-error statistics use the ok shots (a failed shot has no outcome); normal, tangent and UCM statistics use every row, since q is drawn before the shot is evaluated. Intervals are 95%: the fourth-moment interval of a sample variance for the standard deviations, the tangent variances and the ratios; a deterministic BCa block bootstrap (1000 replicates) for V_UCM, V_ORT, dV and dVz. An estimate and its interval are rounded to two significant digits of the estimate's distance to the nearer bound, so all three print differently, a mean goal error to two significant digits of its standard error, and the predictions beside them to the same step; a value that rounds to 0 there is written 0. Each table is in one notation: fixed point, or scientific throughout where fixed point would need more than 6 decimals."
            .to_string(),
    ));
    let mut head = vec!["level", "noise", "shots", "present", "ok"];
    head.extend(airgem_core::status::Status::FAILURES.map(|s| s.as_str()));
    let counts = rows
        .iter()
        .map(|r| {
            let mut v = vec![
                r.level.to_string(),
                multiplier(r.noise),
                r.shots.to_string(),
                r.present.to_string(),
                r.ok.to_string(),
            ];
            v.extend(r.failures.iter().map(u64::to_string));
            v.into_iter().map(Cell::text).collect()
        })
        .collect::<Vec<_>>();
    b.push(table(&head, &counts));
    if rows.iter().all(|r| r.failures.iter().all(|f| *f == 0)) {
        b.push(Block::Para(format!(
            "No shot failed at any level: all {} shots on disk have status ok.",
            rows.iter().map(|r| r.present).sum::<u64>()
        )));
    }
    b.push(goal_table(rows));
    let ratio = |v: Option<f64>, ci| est_ci(v, ci, 4, &[Some(1.0)]).0;
    let body: Vec<Vec<Cell>> = rows
        .iter()
        .map(|r| {
            let mut v = vec![Cell::text(r.level.to_string())];
            v.extend(ratio(r.mc_over_linear, r.mc_over_linear_ci));
            v.extend(ratio(r.mc_over_complete, r.mc_over_complete_ci));
            v
        })
        .collect();
    b.push(table(
        &["level", "MC/linear", "95% CI", "MC/O(ε⁴)", "95% CI"],
        &body,
    ));
    let mut head: Vec<String> = ["level", "std normal", "95% CI"]
        .map(str::to_string)
        .to_vec();
    for c in &run.subset {
        head.push(format!("tangent var {}", symbol(*c)));
        head.push("95% CI".to_string());
    }
    let body: Vec<Vec<Cell>> = rows
        .iter()
        .map(|r| {
            let mut v = vec![Cell::text(r.level.to_string())];
            v.extend(est_ci(r.std_normal, r.std_normal_ci, 4, &[]).0);
            for (x, c) in r.tangent_var.iter().zip(&r.tangent_var_ci) {
                v.extend(est_ci(*x, *c, 4, &[]).0);
            }
            v
        })
        .collect();
    b.push(table(
        &head.iter().map(String::as_str).collect::<Vec<_>>(),
        &body,
    ));
    ucm_blocks(run, rows, b);
}

/// What dVz's value at dV = 0 means, with k components and its value
/// `baseline` here: with k = 2 that value is 0 itself.
pub(crate) fn no_synergy(k: usize, baseline: Option<f64>) -> String {
    match baseline {
        Some(v) if v.abs() < 1e-12 => format!(
            "at dV = 0 it is ½ ln(k − 1), which is 0 here (k = {k}): with two components dVz = 0 means no synergy, as dV = 0 does (with more components the no-synergy value is ½ ln(k − 1) > 0)"
        ),
        Some(v) => format!(
            "at dV = 0 it is ½ ln(k − 1) = {} here (k = {k}), so that value, not 0, means no synergy",
            fmt_g(v, 4)
        ),
        None => "at dV = 0 it is ½ ln(k − 1), so that value (0 only for k = 2) means no synergy".to_string(),
    }
}

/// The UCM split per level, and what its numbers mean.
fn ucm_blocks(run: &RunInfo, rows: &[LevelSummary], b: &mut Vec<Block>) {
    let baseline = rows.iter().find_map(|r| r.dvz_baseline);
    let body: Vec<Vec<Cell>> = rows
        .iter()
        .map(|r| {
            let mut v = vec![Cell::text(r.level.to_string())];
            v.extend(est_ci(r.v_ucm, r.v_ucm_ci, 4, &[]).0);
            v.extend(est_ci(r.v_ort, r.v_ort_ci, 4, &[]).0);
            v
        })
        .collect();
    b.push(table(
        &["level", "V_UCM", "95% CI", "V_ORT", "95% CI"],
        &body,
    ));
    let body: Vec<Vec<Cell>> = rows
        .iter()
        .map(|r| {
            let mut v = vec![Cell::text(r.level.to_string())];
            v.extend(est_ci(r.dv, r.dv_ci, 4, &[r.dv_population]).0);
            // dV of the noise, at the step of its sampling spread.
            v.push(match (r.dv_population, r.dv_sd) {
                (Some(p), Some(sd)) => Cell::default()
                    .num(Some(p), sig_step(sd, 2))
                    .and(" ± ")
                    .num(Some(sd), sig_step(sd, 3)),
                _ => Cell::text("—"),
            });
            v.extend(est_ci(r.dvz, r.dvz_ci, 4, &[r.dvz_baseline]).0);
            v
        })
        .collect();
    b.push(table(
        &[
            "level",
            "dV",
            "95% CI",
            "dV population ± sampling sd",
            "dVz",
            "95% CI",
        ],
        &body,
    ));
    b.push(Block::Para(format!(
        "dVz = ½ ln((k + dV)/(k/(k−1) − dV)) is the boundary-adapted Fisher z of dV used in the UCM literature; {}. dV population is dV of the injected noise, exact from its covariance and the normal n: dV does not depend on the simulated outcomes, so the estimate differs from it by sampling error only (± its expected spread over the level's shots). The per-shot normal and tangent columns use the GEM normal at q*; the UCM split uses it {}.",
        no_synergy(run.subset.len(), baseline),
        if run.sample_mean_normal {
            "at each level's sample mean of q (`linearization: sample_mean`; the tilt from the q* normal is in `normal_tilt_deg`)"
        } else {
            "at q* too (`linearization: q_star`; standard UCM would take the level's sample mean, which at small noise agrees)"
        }
    )));
}

/// Every figure's block, in order, and what was not drawn (of either kind
/// of report).
pub(crate) fn figure_blocks(b: &mut Vec<Block>, figures: &[Built], skipped: &[String]) {
    for f in figures {
        b.push(Block::Figure(f.doc.clone()));
    }
    if !skipped.is_empty() {
        b.push(Block::Section("Not drawn".to_string()));
        b.push(Block::List(skipped.to_vec()));
    }
}
