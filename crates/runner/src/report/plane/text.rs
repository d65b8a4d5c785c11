//! The plane report's text: the run and operating-point tables, the
//! per-level summary of the rest point (bias, covariance against J Σ Jᵀ
//! and O(ε⁴), the 95% ellipses, the UCM split over the 2-D normal space,
//! the contact and rail regimes) and the figure sections. Lengths are in
//! mm, covariances in mm².

use super::info::PlaneRun;
use super::rows::Regimes;
use crate::analysis::goal_stats::GoalSummary;
use crate::analysis::level::{Interval, LevelSummary};
use crate::report::contents::{figure_blocks, plan_rows, Row};
use crate::report::document::Block;
use crate::report::util::{fmt_g, fmt_opt};
use crate::report::{Built, Coverage};

/// What was drawn, for the text.
pub(crate) struct Drawn<'a> {
    /// The report's title.
    pub title: &'a str,
    /// Shots on disk against shots planned.
    pub coverage: &'a Coverage,
    /// The level of the per-level figures.
    pub level: usize,
    /// Its label.
    pub level_label: &'a str,
    /// The figures, in report order.
    pub figures: &'a [Built],
    /// What was not drawn, and why.
    pub skipped: &'a [String],
    /// The summary's warnings.
    pub warnings: &'a [String],
    /// Each level's contact and rail regimes.
    pub regimes: &'a [Regimes],
}

/// Significant digits of the report's lengths and covariances.
pub(crate) const SIG: usize = 5;
/// Significant digits of intervals.
pub(crate) const SIG_CI: usize = 4;
/// Significant digits of ratios and dimensionless indices.
pub(crate) const SIG_RATIO: usize = 4;

/// `v` m in mm, with [`SIG`] digits.
pub(crate) fn mm(v: Option<f64>) -> String {
    fmt_opt(v.filter(|x| x.is_finite()).map(|x| x * 1e3), SIG)
}

/// An interval in m, in mm.
pub(crate) fn mm_ci(v: Interval) -> String {
    ci(v.map(|(a, b)| (a * 1e3, b * 1e3)), SIG_CI)
}

/// `v` m² in mm².
pub(crate) fn mm2(v: Option<f64>) -> String {
    fmt_opt(v.filter(|x| x.is_finite()).map(|x| x * 1e6), SIG)
}

fn mm2_ci(v: Interval) -> String {
    ci(v.map(|(a, b)| (a * 1e6, b * 1e6)), SIG_CI)
}

fn ci(v: Interval, sig: usize) -> String {
    v.map_or("—".to_string(), |(a, b)| {
        format!("[{}, {}]", fmt_g(a, sig), fmt_g(b, sig))
    })
}

fn ratio(v: Option<f64>) -> String {
    fmt_opt(v, SIG_RATIO)
}

fn row(item: &str, value: String) -> Row {
    vec![item.to_string(), value]
}

fn header(h: &[&str]) -> Vec<String> {
    h.iter().map(|x| x.to_string()).collect()
}

/// An ellipse [major m, minor m, angle °] as `major, minor mm; angle°`.
pub(crate) fn ellipse_text(e: Option<[f64; 3]>) -> String {
    e.map_or("—".to_string(), |e| {
        format!(
            "{}, {} mm; {}°",
            fmt_g(e[0] * 1e3, SIG),
            fmt_g(e[1] * 1e3, SIG),
            fmt_g(e[2], SIG_RATIO)
        )
    })
}

/// The report's blocks.
pub(crate) fn blocks(run: &PlaneRun, summary: &[LevelSummary], d: &Drawn) -> Vec<Block> {
    let mut b = vec![Block::Title(d.title.to_string())];
    if d.coverage.is_partial() {
        b.push(Block::Para(format!(
            "PARTIAL: {} of {} planned shots are on disk. The run is interrupted, still running, or sharded with shards left \
to run: every statistic and figure here describes only the shots on disk (each figure says so in a red banner). Finish the run \
(rerun the same command, or the missing shards), then draw the report again.",
            d.coverage.present, d.coverage.planned
        )));
    }
    b.push(Block::Para(
        "The plane task: the arm's mallet disc strikes a puck resting at P0 = (x_P0, y_P0) obliquely, and the goal is the puck's \
rest point (x_final, y_final), a 2-D goal, against the target (x_T, y_T). Generated from this results directory alone \
(`manifest.json`, `shots/`); only the deterministic shot at q* of `plane_arm` is re-simulated. Regenerating it from the same \
content gives the same files; `report.json` records the digest of the parts it was drawn from. Lengths are in mm, covariances \
in mm²."
            .to_string(),
    ));
    if !d.warnings.is_empty() {
        b.push(Block::Section("Warnings".to_string()));
        b.push(Block::List(d.warnings.to_vec()));
    }
    b.push(Block::Section("Run".to_string()));
    b.push(run_table(run, d.level_label));
    b.push(Block::Section("Operating point q*".to_string()));
    operating_point(run, &mut b);
    b.push(Block::Section("Summary per level".to_string()));
    summary_blocks(run, summary, d.regimes, &mut b);
    b.push(Block::Section("Figures".to_string()));
    b.push(Block::Para(format!(
        "Each figure is in `figures/` as PNG and SVG with the same basename. `plane_rest`, `plane_gem_normal` and \
`plane_gem_tangent` show level {}{}.",
        d.level,
        if summary.len() >= 2 {
            "; the sweep plots show every level"
        } else {
            ""
        }
    )));
    figure_blocks(&mut b, d.figures, d.skipped);
    b
}

fn run_table(run: &PlaneRun, level_label: &str) -> Block {
    let t = &run.cfg.problem.task;
    let rails = t
        .rails
        .map_or("none (the puck slides freely)".to_string(), |r| {
            format!(
                "x = {} m and x = {} m, y = {} m; restitution {}, friction {}",
                fmt_g(r.x[0], 6),
                fmt_g(r.x[1], 6),
                fmt_g(r.y_max, 6),
                fmt_g(r.restitution, 4),
                fmt_g(r.friction, 4)
            )
        });
    plane_run_table(
        run,
        vec![row("shots per level", run.shots_per_level.to_string())],
        vec![
            row(
                "mallet radius r_m, puck radius r_p",
                format!(
                    "{} m, {} m",
                    fmt_g(t.mallet_radius, 6),
                    fmt_g(t.puck_radius, 6)
                ),
            ),
            row("contact friction μ_c", fmt_g(t.contact_friction, 4)),
            row("rails", rails),
        ],
        row("level of the per-level figures", level_label.to_string()),
    )
}

/// The run table of a plane experiment: its identity, then `counts` (what
/// the plan runs), the levels, seed, noise and target, then `extra`, the
/// GEM subset and `level` (the level of the figures).
pub(crate) fn plane_run_table(
    run: &PlaneRun,
    counts: Vec<Row>,
    extra: Vec<Row>,
    level: Row,
) -> Block {
    let levels = run
        .levels
        .iter()
        .map(|v| format!("×{}", fmt_g(*v, 4)))
        .collect::<Vec<_>>()
        .join(", ");
    let mut rows = vec![
        row("name", run.name.clone()),
        row("engine", run.engine.clone()),
        row("manifest hash", format!("`{}`", run.manifest_hash)),
        row("task", "plane (n = 8, goal (x_final, y_final))".to_string()),
        row("model", run.model.to_string()),
    ];
    rows.extend(counts);
    rows.extend(plan_rows(run.levels.len(), &levels, &run.seed, &run.noise));
    rows.extend([row(
        "target (x_T, y_T)",
        format!(
            "({}, {}) m",
            fmt_g(run.target[0], 7),
            fmt_g(run.target[1], 7)
        ),
    )]);
    rows.extend(extra);
    rows.push(row(
        "GEM scaling, subset",
        format!("{}; {}", run.scaling, run.subset_names()),
    ));
    rows.push(level);
    Block::Table {
        header: header(&["item", "value"]),
        rows,
    }
}

fn operating_point(run: &PlaneRun, b: &mut Vec<Block>) {
    let s = |i: usize| run.sensitivities.get(i).copied();
    b.push(Block::Para(format!(
        "The rest point at q* is ({}, {}) m (`derived.goal_star`), {} mm from the target. The GEM's normal space has m = 2 \
directions v1, v2: the right singular vectors of the scaled Jacobian J_s over the subset (k = {}), in the order of their \
sensitivities s1 = {} m and s2 = {} m per unit of the scaled coordinates u = (q − q*)/s (`derived.sensitivities`); the \
tangent space has k − m = {} directions, along which the rest point does not move to first order.",
        fmt_g(run.goal_star[0], 10),
        fmt_g(run.goal_star[1], 10),
        fmt_g(
            (run.goal_star[0] - run.target[0]).hypot(run.goal_star[1] - run.target[1]) * 1e3,
            3
        ),
        run.subset.len(),
        fmt_opt(s(0), 6),
        fmt_opt(s(1), 6),
        run.tangent_dims
    )));
    let basis = |v: usize, i: usize| {
        run.subset
            .iter()
            .position(|&c| c == i)
            .and_then(|p| run.normal_basis.get(v).and_then(|b| b.get(p)))
            .map_or("—".to_string(), |x| fmt_g(*x, 5))
    };
    b.push(Block::Table {
        header: header(&[
            "component",
            "unit",
            "q*",
            "∂x_final/∂q_i [m/unit]",
            "∂y_final/∂q_i [m/unit]",
            "σ at ×1",
            "scale s_i",
            "v1_i",
            "v2_i",
        ]),
        rows: (0..run.q_star.len())
            .map(|i| {
                vec![
                    format!("`{}` ({})", run.name_of(i), run.symbol(i)),
                    run.unit_of(i).to_string(),
                    fmt_g(run.q_star[i], 8),
                    fmt_g(run.jacobian[0][i], 6),
                    fmt_g(run.jacobian[1][i], 6),
                    fmt_g(run.sigma[i], 4),
                    fmt_g(run.scales[i], 6),
                    basis(0, i),
                    basis(1, i),
                ]
            })
            .collect(),
    });
}

fn goal(l: &LevelSummary) -> Option<&GoalSummary> {
    l.goal.as_ref()
}

fn summary_blocks(run: &PlaneRun, rows: &[LevelSummary], regimes: &[Regimes], b: &mut Vec<Block>) {
    b.push(Block::Para(
        "Computed from the verified part files when the report is drawn (the same code as `airgem summarize`, whose \
`summary.md` gives the same numbers in m). Rest-point statistics use the ok shots (a failed shot has no rest point); the normal, \
tangent and UCM statistics use every row, since q is drawn before the shot is evaluated. Intervals are 95%: a mean ± 1.96 standard \
errors; the fourth-moment interval of a sample variance for the standard deviations; a deterministic block bootstrap (1000 \
replicates) for the covariance entries, their ratios to the predictions, the ellipse, V_UCM, V_ORT, dV and dVz."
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
    b.push(Block::Para(
        "The rest point: the mean of x_final − x_T and y_final − y_T (the bias) with its interval, beside the mean shift that \
the O(ε⁴) prediction expects from the curvature of the rest point and the noise's mean (it is of second order in the noise, so \
at small noise the bias's interval may exclude 0 by that amount), and the distance from the target (`goal_error`)."
            .to_string(),
    ));
    b.push(Block::Table {
        header: header(&[
            "level",
            "mean x_final − x_T [mm]",
            "95% CI",
            "mean y_final − y_T [mm]",
            "95% CI",
            "O(ε⁴) mean shift x, y [mm]",
            "mean distance [mm]",
            "std distance [mm]",
            "95% CI",
        ]),
        rows: rows
            .iter()
            .map(|r| {
                let g = goal(r);
                let e = |j: usize| g.map(|g| &g.error[j]);
                vec![
                    r.level.to_string(),
                    mm(e(0).and_then(|c| c.mean)),
                    mm_ci(e(0).and_then(|c| c.mean_ci)),
                    mm(e(1).and_then(|c| c.mean)),
                    mm_ci(e(1).and_then(|c| c.mean_ci)),
                    g.map_or("—".to_string(), |g| {
                        format!(
                            "{}, {}",
                            mm(Some(g.complete_mean_shift[0])),
                            mm(Some(g.complete_mean_shift[1]))
                        )
                    }),
                    mm(r.mean_goal_error),
                    mm(r.std_goal_error),
                    mm_ci(r.std_goal_error_ci),
                ]
            })
            .collect(),
    });
    covariance_blocks(rows, b);
    ucm_blocks(run, rows, b);
    regime_blocks(run, rows, regimes, b);
}

/// The rest point's covariance, measured and predicted, and its 95% error
/// ellipse.
fn covariance_blocks(rows: &[LevelSummary], b: &mut Vec<Block>) {
    let cells = rows.len() * 3;
    b.push(Block::Para(format!(
        "The covariance of the rest point (of the goal error; mm²) per entry xx, xy, yy: Monte Carlo with its interval, the \
linear prediction J Σ Jᵀ (exact Jacobian at q*) and the prediction complete to O(ε⁴), and Monte Carlo over each. A ratio of 1 is \
an exact prediction. These are {cells} ratios to each prediction, each with a 95% interval: even where a prediction is exact, about \
one interval in twenty misses 1 by chance."
    )));
    let pairs = ["xx", "xy", "yy"];
    b.push(Block::Table {
        header: header(&[
            "level",
            "entry",
            "Monte Carlo [mm²]",
            "95% CI",
            "linear J Σ Jᵀ [mm²]",
            "MC/linear",
            "95% CI",
            "O(ε⁴) [mm²]",
            "MC/O(ε⁴)",
            "95% CI",
        ]),
        rows: rows
            .iter()
            .filter_map(|r| goal(r).map(|g| (r, g)))
            .flat_map(|(r, g)| {
                pairs.iter().enumerate().map(move |(i, p)| {
                    vec![
                        r.level.to_string(),
                        format!("cov_{p}"),
                        mm2(g.cov.map(|c| c[i])),
                        mm2_ci(g.cov_ci[i]),
                        mm2(Some(g.linear_cov[i])),
                        ratio(g.mc_over_linear[i]),
                        ci(g.mc_over_linear_ci[i], SIG_CI),
                        mm2(Some(g.complete_cov[i])),
                        ratio(g.mc_over_complete[i]),
                        ci(g.mc_over_complete_ci[i], SIG_CI),
                    ]
                })
            })
            .collect(),
    });
    b.push(Block::Para(
        "The 95% error ellipse of the rest point: the region a Gaussian with the covariance C holds 95% of its points in, with \
semi-axes √(5.9915 λ) for the eigenvalues λ of C (5.9915 = χ²₂(0.95)) and its major axis at ½ atan2(2 C_xy, C_xx − C_yy) from +x; \
measured (with bootstrap intervals) and of the two predicted covariances."
            .to_string(),
    ));
    b.push(Block::Table {
        header: header(&[
            "level",
            "semi-major [mm]",
            "95% CI",
            "semi-minor [mm]",
            "95% CI",
            "angle from +x [°]",
            "95% CI",
            "linear: semi-axes; angle",
            "O(ε⁴): semi-axes; angle",
        ]),
        rows: rows
            .iter()
            .filter_map(|r| goal(r).map(|g| (r, g)))
            .map(|(r, g)| {
                let e = g.ellipse;
                vec![
                    r.level.to_string(),
                    mm(e.map(|e| e[0])),
                    mm_ci(g.ellipse_ci[0]),
                    mm(e.map(|e| e[1])),
                    mm_ci(g.ellipse_ci[1]),
                    fmt_opt(e.map(|e| e[2]), SIG_RATIO),
                    ci(g.ellipse_ci[2], SIG_CI),
                    ellipse_text(g.linear_ellipse),
                    ellipse_text(g.complete_ellipse),
                ]
            })
            .collect(),
    });
}

fn ucm_blocks(run: &PlaneRun, rows: &[LevelSummary], b: &mut Vec<Block>) {
    let (k, m) = (run.subset.len(), 2usize);
    b.push(Block::Para(format!(
        "The UCM split in the scaled coordinates u = (q − q*)/s over the subset (k = {k}): V_ORT is the variance per degree of \
freedom in the 2-D normal space (the shots' n1, n2), V_UCM per degree of freedom in the {} tangent directions, dV = (V_UCM − \
V_ORT)/V_TOT and dVz = ½ ln((k/m + dV)/(k/(k−m) − dV)). dV population is dV of the injected noise, exact from its covariance and \
the normal basis: dV does not depend on the simulated outcomes, so the estimate differs from it by sampling error only (± its \
expected spread over the level's shots).",
        k.saturating_sub(m)
    )));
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
                    fmt_opt(r.v_ucm, SIG),
                    ci(r.v_ucm_ci, SIG_CI),
                    fmt_opt(r.v_ort, SIG),
                    ci(r.v_ort_ci, SIG_CI),
                    fmt_opt(r.dv, SIG_RATIO),
                    ci(r.dv_ci, SIG_CI),
                    match (r.dv_population, r.dv_sd) {
                        (Some(p), Some(sd)) => format!("{} ± {}", fmt_g(p, 4), fmt_g(sd, 3)),
                        (Some(p), None) => fmt_g(p, 4),
                        _ => "—".to_string(),
                    },
                    fmt_opt(r.dvz, SIG_RATIO),
                    ci(r.dvz_ci, SIG_CI),
                ]
            })
            .collect(),
    });
    if let Some(base) = rows.iter().find_map(|r| r.dvz_baseline) {
        b.push(Block::Para(format!(
            "At dV = 0, dVz is ½ ln((k − m)/m) = {} (k = {k}, m = 2), not 0: that value means no synergy.",
            fmt_g(base, 4)
        )));
    }
}

fn regime_blocks(run: &PlaneRun, rows: &[LevelSummary], regimes: &[Regimes], b: &mut Vec<Block>) {
    b.push(Block::Para(
        "Contact and rails: how each level's ok shots left the mallet (the contact stuck, so the puck left rolling on the \
mallet, or slid) and how many times they bounced off the rails. The rest point is smooth within one regime; a change of regime \
is a kink, where the predictions taken at q* hold only on q*'s side."
            .to_string(),
    ));
    b.push(Block::Table {
        header: header(&["level", "ok", "stuck", "slid", "bounces: shots"]),
        rows: rows
            .iter()
            .zip(regimes)
            .map(|(r, g)| {
                vec![
                    r.level.to_string(),
                    g.ok().to_string(),
                    g.stick.to_string(),
                    g.slide.to_string(),
                    if g.bounces.is_empty() {
                        "—".to_string()
                    } else {
                        g.bounces
                            .iter()
                            .map(|(k, v)| format!("{k}: {v}"))
                            .collect::<Vec<_>>()
                            .join(", ")
                    },
                ]
            })
            .collect(),
    });
    if super::sweep::regimes_vary(regimes) {
        b.push(Block::Para(
            "The regime varies between the shots: `plane_regimes` below shows the shares per level.".to_string(),
        ));
        return;
    }
    let ok: u64 = regimes.iter().map(Regimes::ok).sum();
    if ok == 0 {
        b.push(Block::Para(
            "No level has an ok shot, so there is no regime to count.".to_string(),
        ));
        return;
    }
    let stuck = regimes.iter().any(|g| g.stick > 0);
    let bounces = regimes
        .iter()
        .find_map(|g| g.bounces.keys().next().copied())
        .unwrap_or(0);
    let rails = if run.cfg.problem.task.rails.is_some() {
        format!(
            "had {} off the rails",
            super::fig_arm::bounces(bounces as usize)
        )
    } else {
        "met no rail (there are none)".to_string()
    };
    b.push(Block::Para(format!(
        "The regime does not vary: all {} ok {} {} and {rails}, at every level (so `plane_regimes` is not drawn).",
        ok,
        if ok == 1 { "shot" } else { "shots" },
        if stuck {
            "stuck at the contact"
        } else {
            "slid at the contact"
        },
    )));
}
