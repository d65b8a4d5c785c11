//! The report's text: the run and operating-point tables, the per-level
//! summary with its intervals and conventions, and the figure sections.

use super::data::RunInfo;
use super::document::Block;
use super::symbols::symbol;
use super::util::{fmt_g, fmt_opt};
use super::{Built, Coverage, CAMERA};
use crate::analysis::level::LevelSummary;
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

/// The "Run" table of either kind of experiment: the run's identity, its
/// `counts` rows, its levels, seed, noise and target, its `extra` rows,
/// the GEM scaling and subset, and `level` (the row naming the level of
/// the per-level figures).
pub(crate) fn run_table(run: &RunInfo, counts: Vec<Row>, extra: Vec<Row>, level: Row) -> Block {
    let levels = run
        .levels
        .iter()
        .map(|v| format!("×{}", fmt_g(*v, 4)))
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
    rows.extend([
        row(
            "levels (noise multipliers)",
            format!("{}: {levels}", run.levels.len()),
        ),
        row("seed", run.seed.clone()),
        row("noise", format!("`{}`", run.noise)),
        row("target y_T", format!("{} m", fmt_g(run.target, 7))),
    ]);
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

fn ci(v: Option<(f64, f64)>, sig: usize) -> String {
    v.map_or("—".to_string(), |(a, b)| {
        format!("[{}, {}]", fmt_g(a, sig), fmt_g(b, sig))
    })
}

fn summary_blocks(run: &RunInfo, rows: &[LevelSummary], b: &mut Vec<Block>) {
    let header = |h: &[&str]| h.iter().map(|x| x.to_string()).collect::<Vec<_>>();
    b.push(Block::Para(
        "Computed from the verified part files when the report is drawn (the same code as `airgem summarize`). Goal-error statistics use the ok shots (a failed shot has no outcome); normal, tangent and UCM statistics use every row, since q is drawn before the shot is evaluated. Intervals are 95%: the fourth-moment interval of a sample variance for the standard deviations, the tangent variances and the ratios; a deterministic BCa block bootstrap (1000 replicates) for V_UCM, V_ORT, dV and dVz."
            .to_string(),
    ));
    let mut head = vec!["level", "noise", "shots", "present", "ok"];
    head.extend(airgem_core::status::Status::FAILURES.map(|s| s.as_str()));
    b.push(Block::Table {
        header: header(&head),
        rows: rows
            .iter()
            .map(|r| {
                let mut v = vec![
                    r.level.to_string(),
                    fmt_g(r.noise, 4),
                    r.shots.to_string(),
                    r.present.to_string(),
                    r.ok.to_string(),
                ];
                v.extend(r.failures.iter().map(u64::to_string));
                v
            })
            .collect(),
    });
    b.push(Block::Table {
        header: header(&[
            "level",
            "mean goal error [m]",
            "std goal error [m]",
            "95% CI",
            "linear std [m]",
            "MC/linear",
            "95% CI",
            "O(ε⁴) mean shift [m]",
            "O(ε⁴) std [m]",
            "MC/O(ε⁴)",
            "95% CI",
        ]),
        rows: rows
            .iter()
            .map(|r| {
                vec![
                    r.level.to_string(),
                    fmt_opt(r.mean_goal_error, 5),
                    fmt_opt(r.std_goal_error, 5),
                    ci(r.std_goal_error_ci, 4),
                    fmt_g(r.linear_std, 5),
                    fmt_opt(r.mc_over_linear, 4),
                    ci(r.mc_over_linear_ci, 4),
                    fmt_g(r.complete_mean_shift, 5),
                    fmt_opt(r.complete_std, 5),
                    fmt_opt(r.mc_over_complete, 4),
                    ci(r.mc_over_complete_ci, 4),
                ]
            })
            .collect(),
    });
    let mut head: Vec<String> = header(&["level", "std normal", "95% CI"]);
    for c in &run.subset {
        head.push(format!("tangent var {}", symbol(*c)));
        head.push("95% CI".to_string());
    }
    b.push(Block::Table {
        header: head,
        rows: rows
            .iter()
            .map(|r| {
                let mut v = vec![
                    r.level.to_string(),
                    fmt_opt(r.std_normal, 5),
                    ci(r.std_normal_ci, 4),
                ];
                for (x, c) in r.tangent_var.iter().zip(&r.tangent_var_ci) {
                    v.push(fmt_opt(*x, 5));
                    v.push(ci(*c, 4));
                }
                v
            })
            .collect(),
    });
    ucm_blocks(run, rows, b);
}

/// The UCM split per level, and what its numbers mean.
fn ucm_blocks(run: &RunInfo, rows: &[LevelSummary], b: &mut Vec<Block>) {
    let header = |h: &[&str]| h.iter().map(|x| x.to_string()).collect::<Vec<_>>();
    let baseline = rows.iter().find_map(|r| r.dvz_baseline);
    b.push(Block::Table {
        header: header(&[
            "level",
            "V_UCM",
            "95% CI",
            "V_ORT",
            "95% CI",
            "dV",
            "95% CI",
            "dV population ± sampling sd",
            "dVz",
            "95% CI",
        ]),
        rows: rows
            .iter()
            .map(|r| {
                vec![
                    r.level.to_string(),
                    fmt_opt(r.v_ucm, 5),
                    ci(r.v_ucm_ci, 4),
                    fmt_opt(r.v_ort, 5),
                    ci(r.v_ort_ci, 4),
                    fmt_opt(r.dv, 4),
                    ci(r.dv_ci, 4),
                    match (r.dv_population, r.dv_sd) {
                        (Some(p), Some(sd)) => format!("{} ± {}", fmt_g(p, 4), fmt_g(sd, 3)),
                        _ => "—".to_string(),
                    },
                    fmt_opt(r.dvz, 4),
                    ci(r.dvz_ci, 4),
                ]
            })
            .collect(),
    });
    b.push(Block::Para(format!(
        "dVz = ½ ln((k + dV)/(k/(k−1) − dV)) is the boundary-adapted Fisher z of dV used in the UCM literature; at dV = 0 it is ½ ln(k − 1){}, so that value, not 0, means no synergy. dV population is dV of the injected noise, exact from its covariance and the normal n: dV does not depend on the simulated outcomes, so the estimate differs from it by sampling error only (± its expected spread over the level's shots). The per-shot normal and tangent columns use the GEM normal at q*; the UCM split uses it {}.",
        baseline.map_or(String::new(), |v| format!(" = {} here (k = {})", fmt_g(v, 4), run.subset.len())),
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
