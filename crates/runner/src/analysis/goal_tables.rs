//! The renderings of a shot experiment's summary for a goal of m = 2
//! components (the plane task): the columns of `summary.parquet` and the
//! text of `summary.md`. Every name comes from the task: the goal
//! components' names (`x_final`, `y_final`), their suffixes (`x`, `y`) and
//! the subset's component names.
//!
//! Invariant: every statistic with an interval is followed by `<name>_lo`
//! and `<name>_hi`; a number the level cannot give (too few ok shots, a
//! prediction of zero) is null, never NaN.

use crate::analysis::goal_stats::{ComponentStats, GoalSummary};
use crate::analysis::groups::{effort_columns, group_column, markdown_section};
use crate::analysis::level::LevelSummary;
use crate::analysis::summary::{ci, failures_note, fixed_ci, incomplete_note, ucm_table};
use crate::analysis::table::Columns;
use crate::experiment::record::Record;
use std::fmt::Write as _;

/// The suffixes of a 2-D goal's components (`x` of `x_final`).
fn suffixes(rec: &Record) -> [String; 2] {
    let spec = rec.manifest.spec();
    [0, 1].map(|j| {
        let n = spec.goals[j].name;
        n.split('_').next().unwrap_or(n).to_string()
    })
}

/// The three entries' suffixes of a 2 x 2 covariance (`xx`, `xy`, `yy`).
fn pairs(rec: &Record) -> [String; 3] {
    let [a, b] = suffixes(rec);
    [format!("{a}{a}"), format!("{a}{b}"), format!("{b}{b}")]
}

fn goal(l: &LevelSummary) -> Option<&GoalSummary> {
    l.goal.as_ref()
}

/// The columns of `summary.parquet` (one row per level) for a goal of m = 2.
pub fn columns(rec: &Record) -> Columns<LevelSummary> {
    let spec = rec.manifest.spec();
    let suffix = suffixes(rec);
    let pair = pairs(rec);
    let mut c: Columns<LevelSummary> = Columns::new();
    c.u32("level", |l| l.level).f64("noise", |l| l.noise);
    group_column(&mut c, rec);
    c.u64("shots", |l| l.shots)
        .u64("present", |l| l.present)
        .u64("ok", |l| l.ok)
        .failures(|l| l.failures);
    type Pick = fn(&GoalSummary) -> &[ComponentStats; 2];
    let groups: [(&str, Pick); 2] = [("", |g| &g.goal), ("goal_error_", |g| &g.error)];
    for (j, name) in spec.goals.iter().map(|g| g.name).enumerate() {
        for (prefix, pick) in groups {
            let col = if prefix.is_empty() {
                name.to_string()
            } else {
                format!("{prefix}{}", suffix[j])
            };
            c.with_interval(
                &format!("mean_{col}"),
                move |l| goal(l).and_then(|g| pick(g)[j].mean),
                move |l| goal(l).and_then(|g| pick(g)[j].mean_ci),
            )
            .with_interval(
                &format!("std_{col}"),
                move |l| goal(l).and_then(|g| pick(g)[j].std),
                move |l| goal(l).and_then(|g| pick(g)[j].std_ci),
            );
        }
    }
    c.opt("mean_goal_error", |l| l.mean_goal_error)
        .with_interval(
            "std_goal_error",
            |l| l.std_goal_error,
            |l| l.std_goal_error_ci,
        )
        .with_interval("std_normal", |l| l.std_normal, |l| l.std_normal_ci);
    for (j, &comp) in rec.gem.subset.iter().enumerate() {
        c.with_interval(
            &format!("tangent_var_{}", spec.components[comp].name),
            move |l| l.tangent_var[j],
            move |l| l.tangent_var_ci[j],
        );
    }
    for (i, p) in pair.iter().enumerate() {
        c.with_interval(
            &format!("cov_{p}"),
            move |l| goal(l).and_then(|g| g.cov.map(|c| c[i])),
            move |l| goal(l).and_then(|g| g.cov_ci[i]),
        );
    }
    for (i, p) in pair.iter().enumerate() {
        c.opt(&format!("linear_cov_{p}"), move |l| {
            goal(l).map(|g| g.linear_cov[i]).filter(|v| v.is_finite())
        });
    }
    for (i, p) in pair.iter().enumerate() {
        c.opt(&format!("complete_cov_{p}"), move |l| {
            goal(l).map(|g| g.complete_cov[i]).filter(|v| v.is_finite())
        });
    }
    for (j, s) in suffix.iter().enumerate() {
        c.opt(&format!("complete_mean_shift_{s}"), move |l| {
            goal(l)
                .map(|g| g.complete_mean_shift[j])
                .filter(|v| v.is_finite())
        });
    }
    for (i, p) in pair.iter().enumerate() {
        c.with_interval(
            &format!("mc_over_linear_{p}"),
            move |l| goal(l).and_then(|g| g.mc_over_linear[i]),
            move |l| goal(l).and_then(|g| g.mc_over_linear_ci[i]),
        );
    }
    for (i, p) in pair.iter().enumerate() {
        c.with_interval(
            &format!("mc_over_complete_{p}"),
            move |l| goal(l).and_then(|g| g.mc_over_complete[i]),
            move |l| goal(l).and_then(|g| g.mc_over_complete_ci[i]),
        );
    }
    let axes = ["ellipse_major", "ellipse_minor", "ellipse_angle_deg"];
    for (i, a) in axes.iter().enumerate() {
        c.with_interval(
            a,
            move |l| goal(l).and_then(|g| g.ellipse.map(|e| e[i])),
            move |l| goal(l).and_then(|g| g.ellipse_ci[i]),
        );
    }
    for (i, a) in axes.iter().enumerate() {
        c.opt(&format!("linear_{a}"), move |l| {
            goal(l).and_then(|g| g.linear_ellipse.map(|e| e[i]))
        });
    }
    for (i, a) in axes.iter().enumerate() {
        c.opt(&format!("complete_{a}"), move |l| {
            goal(l).and_then(|g| g.complete_ellipse.map(|e| e[i]))
        });
    }
    c.with_interval("v_ucm", |l| l.v_ucm, |l| l.v_ucm_ci)
        .with_interval("v_ort", |l| l.v_ort, |l| l.v_ort_ci)
        .with_interval("dv", |l| l.dv, |l| l.dv_ci)
        .opt("dv_population", |l| l.dv_population)
        .opt("dv_sd", |l| l.dv_sd)
        .with_interval("dvz", |l| l.dvz, |l| l.dvz_ci)
        .opt("dvz_baseline", |l| l.dvz_baseline)
        .opt("normal_tilt_deg", |l| l.normal_tilt_deg);
    effort_columns(&mut c, rec);
    c
}

/// A number in the goal's unit (m) with four significant digits.
fn num(v: Option<f64>) -> String {
    v.filter(|x| x.is_finite())
        .map(|x| format!("{x:.4e}"))
        .unwrap_or_else(|| "—".into())
}

fn fixed(v: Option<f64>) -> String {
    v.filter(|x| x.is_finite())
        .map(|x| format!("{x:.4}"))
        .unwrap_or_else(|| "—".into())
}

/// The human-readable `summary.md` of a goal of m = 2.
pub fn markdown(rec: &Record, levels: &[LevelSummary]) -> String {
    let spec = rec.manifest.spec();
    let names = [spec.goals[0].name, spec.goals[1].name];
    let suffix = suffixes(rec);
    let goal_star = rec
        .derived
        .goal_star
        .as_ref()
        .map(|g| g.values())
        .unwrap_or_default();
    let sens = rec.derived.sensitivities.clone().unwrap_or_default();
    let t = rec.target();
    let mut s = String::new();
    let _ = writeln!(s, "# Summary: {}\n", rec.manifest.name);
    let _ = writeln!(
        s,
        "task `{}`, model `{}`, goal at q* ({}, {}) = ({:.9}, {:.9}) m, target ({}, {}) m, sensitivities {:.6e} and {:.6e} m per unit of u, manifest {}, {}\n",
        spec.name,
        rec.manifest.model.name(),
        names[0],
        names[1],
        goal_star.first().copied().unwrap_or(f64::NAN),
        goal_star.get(1).copied().unwrap_or(f64::NAN),
        t[0],
        t[1],
        sens.first().copied().unwrap_or(f64::NAN),
        sens.get(1).copied().unwrap_or(f64::NAN),
        rec.hash,
        rec.engine
    );
    let _ = writeln!(s, "## The rest point\n");
    let _ = writeln!(
        s,
        "| level | noise | present/planned | ok | failed | mean {} (m) | 95% CI | mean {} (m) | 95% CI | mean distance to target (m) | std distance (m) | 95% CI |",
        names[0], names[1]
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|---|---|---|");
    for l in levels {
        let g = l.goal.as_ref();
        let comp = |j: usize| g.map(|g| &g.goal[j]);
        let _ = writeln!(
            s,
            "| {} | {:.3e} | {}/{} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            l.level,
            l.noise,
            l.present,
            l.shots,
            l.ok,
            l.failures.iter().sum::<u64>(),
            comp(0)
                .and_then(|c| c.mean)
                .map_or("—".into(), |x| format!("{x:.9}")),
            comp(0).map_or("—".into(), |c| c
                .mean_ci
                .map_or("—".into(), |(a, b)| format!("[{a:.9}, {b:.9}]"))),
            comp(1)
                .and_then(|c| c.mean)
                .map_or("—".into(), |x| format!("{x:.9}")),
            comp(1).map_or("—".into(), |c| c
                .mean_ci
                .map_or("—".into(), |(a, b)| format!("[{a:.9}, {b:.9}]"))),
            num(l.mean_goal_error),
            num(l.std_goal_error),
            ci(l.std_goal_error_ci),
        );
    }
    covariance_and_ellipse_tables(&mut s, rec, levels);
    ucm_table(
        &mut s,
        "GEM split and UCM (scaled coordinates, per degree of freedom)",
        levels,
    );
    markdown_section(&mut s, rec, levels);
    failures_note(&mut s, levels);
    incomplete_note(
        &mut s,
        levels
            .iter()
            .map(|l| l.shots.saturating_sub(l.present))
            .sum(),
    );
    let subset: Vec<&str> = rec
        .gem
        .subset
        .iter()
        .map(|&i| spec.components[i].name)
        .collect();
    let (k, m) = (subset.len(), spec.m());
    let _ = writeln!(s, "\n## Conventions\n");
    let _ = writeln!(s, "* The goal is the rest point ({}, {}); the goal error is its difference from the target, per component (`goal_error_{}`, `goal_error_{}`) and as the distance `goal_error`. Goal statistics use the ok shots; normal, tangent and UCM statistics use every row (q is drawn before the shot is evaluated).", names[0], names[1], suffix[0], suffix[1]);
    let _ = writeln!(s, "* The GEM's normal space has m = {m} directions: the right singular vectors of the scaled Jacobian over the subset {subset:?} (`{}` scaling), in the order of the sensitivities; a shot's `n1`, `n2` are its scaled deviation's coordinates along them and `normal` their norm. V_UCM and V_ORT are per degree of freedom (the tangent space has k − m = {} of them, the normal space {m}).", rec.derived.scaling, k.saturating_sub(m));
    let _ = writeln!(s, "* dVz = ½ ln((k/m + dV)/(k/(k−m) − dV)); at dV = 0 it equals ½ ln((k − m)/m) (the column \"dVz at dV = 0\"), so that value, not 0, means no synergy.");
    let _ = writeln!(s, "* Predictions: the linear covariance J Σ Jᵀ (exact Jacobian at q*) and the covariance complete to O(ε⁴) (third and fourth derivatives, the noise's mean, skewness and kurtosis). The 95% ellipse of a covariance C has semi-axes √(5.9915 λ) for its eigenvalues λ (5.9915 = χ²₂(0.95)) and its major axis at ½ atan2(2 C_xy, C_xx − C_yy) from +x.");
    let _ = writeln!(s, "* 95% intervals: a component's mean ± 1.96 standard errors; the standard deviations from the fourth moment; the covariance entries, their ratios to the predictions, the ellipse and V_UCM, V_ORT, dV, dVz from a deterministic block bootstrap (the same blocks and draws for all of them, seeded by the manifest seed and the level). A ratio's interval is the covariance's interval over the prediction.");
    s
}

/// summary.md's covariance table (each entry against J Σ Jᵀ and O(ε⁴)) and
/// its 95% error-ellipse table, per level.
fn covariance_and_ellipse_tables(s: &mut String, rec: &Record, levels: &[LevelSummary]) {
    let pair = pairs(rec);
    let _ = writeln!(s, "\n## Covariance of the goal error (m²)\n");
    let _ = writeln!(
        s,
        "| level | entry | Monte Carlo | 95% CI | linear J Σ Jᵀ | MC/linear | 95% CI | O(ε⁴) | MC/O(ε⁴) | 95% CI |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|---|");
    for l in levels {
        let Some(g) = l.goal.as_ref() else { continue };
        for (i, p) in pair.iter().enumerate() {
            let _ = writeln!(
                s,
                "| {} | cov_{p} | {} | {} | {} | {} | {} | {} | {} | {} |",
                l.level,
                num(g.cov.map(|c| c[i])),
                ci(g.cov_ci[i]),
                num(Some(g.linear_cov[i])),
                fixed(g.mc_over_linear[i]),
                fixed_ci(g.mc_over_linear_ci[i]),
                num(Some(g.complete_cov[i])),
                fixed(g.mc_over_complete[i]),
                fixed_ci(g.mc_over_complete_ci[i]),
            );
        }
    }
    let _ = writeln!(s, "\n## 95% error ellipse of the rest point\n");
    let _ = writeln!(
        s,
        "| level | major semi-axis (m) | 95% CI | minor semi-axis (m) | 95% CI | angle from +x (°) | 95% CI | linear: major, minor, angle | O(ε⁴): major, minor, angle |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|");
    let triple = |e: Option<[f64; 3]>| {
        e.map_or("—".into(), |e| {
            format!("{:.4e}, {:.4e}, {:.2}", e[0], e[1], e[2])
        })
    };
    for l in levels {
        let Some(g) = l.goal.as_ref() else { continue };
        let e = g.ellipse;
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            l.level,
            num(e.map(|e| e[0])),
            ci(g.ellipse_ci[0]),
            num(e.map(|e| e[1])),
            ci(g.ellipse_ci[1]),
            e.map_or("—".into(), |e| format!("{:.2}", e[2])),
            g.ellipse_ci[2].map_or("—".into(), |(a, b)| format!("[{a:.2}, {b:.2}]")),
            triple(g.linear_ellipse),
            triple(g.complete_ellipse),
        );
    }
}
