//! The summary tables of a sequence experiment of a task whose goal has
//! m > 1 components (the plane task): the line task's tables with one set
//! of columns per normal direction (`n1_*`, `n2_*`, … in place of
//! `normal_*`), the goal error per goal component (`mean_goal_error_x`, …)
//! and the distance to the target (`mean_goal_error`, `std_goal_error`).

use super::numbers::Cell;
use super::{
    completeness, coordinate_columns, coordinate_table, gain_cells, md_table, partition_cells,
    prediction, predictions as marked_predictions, scaled, stat_cell, stat_columns, strings,
    trials_heading, Against, Tally, MM_PER_M,
};
use crate::analysis::bootstrap::REPLICATES;
use crate::analysis::table::Columns;
use crate::analysis::trial_summary::{CoordinateStats, GoalComponentStats, TrialSummary};
use crate::experiment::record::Record;
use std::fmt::Write as _;

/// The suffix of goal component `j`'s columns (`x` of `x_final`).
fn suffix(rec: &Record, j: usize) -> &'static str {
    let name = rec.manifest.spec().goals[j].name;
    name.split('_').next().unwrap_or(name)
}

/// Normal coordinate `i`'s statistics (an empty set past the end).
fn normal(t: &TrialSummary, i: usize) -> &CoordinateStats {
    t.normals.get(i).unwrap_or(&t.normal)
}

/// Goal component `j`'s statistics (undefined past the end).
fn component(t: &TrialSummary, j: usize) -> GoalComponentStats {
    t.goal_components.get(j).copied().unwrap_or_default()
}

/// The columns of `summary.parquet` for a goal of m > 1 components, in
/// file order: `controller`, `law` (strings), the gain along each normal
/// direction `n1_gain` .. `nm_gain`, `tangent_gain` (f64), `level` (u32),
/// `noise` (f64), `sequences`, `present`, `trials`, `ok` and one count per
/// failure class (u64), then the nullable floats: for each normal
/// coordinate (`n1_*` ..), the mean over the tangent basis (`tangent_*`)
/// and each tangent direction (`t1_*`, ...) the lag-1 autocorrelation,
/// slope, DFA α and variance, each with `_lo`, `_hi`, `_theory` and
/// `_expected`; each goal component's error's mean and std likewise
/// (`mean_goal_error_x`, `std_goal_error_x`, ...); the distance to the
/// target's (`mean_goal_error`, `std_goal_error`, without predictions);
/// `n1_body_goal_sensitivity` ...
pub(super) fn columns(rec: &Record, dims: usize) -> Columns<TrialSummary> {
    let m = rec.gem.m();
    let mut c: Columns<TrialSummary> = Columns::new();
    c.utf8("controller", |t| t.name.clone())
        .utf8("law", |t| t.law.clone());
    for i in 0..m {
        c.f64(&format!("n{}_gain", i + 1), move |t| {
            t.normal_gains.get(i).copied().unwrap_or(f64::NAN)
        });
    }
    c.f64("tangent_gain", |t| t.tangent_gain)
        .u32("level", |t| t.level)
        .f64("noise", |t| t.noise)
        .u64("sequences", |t| t.sequences)
        .u64("present", |t| t.present)
        .u64("trials", |t| t.trials)
        .u64("ok", |t| t.ok)
        .failures(|t| t.failures);
    for i in 0..m {
        coordinate_columns(&mut c, &format!("n{}", i + 1), move |t| normal(t, i));
    }
    coordinate_columns(&mut c, "tangent", |t| &t.tangent_mean);
    for i in 0..dims {
        coordinate_columns(&mut c, &format!("t{}", i + 1), move |t| &t.tangent[i]);
    }
    for j in 0..m {
        let s = suffix(rec, j);
        stat_columns(&mut c, &format!("mean_goal_error_{s}"), move |t| {
            component(t, j).mean
        });
        stat_columns(&mut c, &format!("std_goal_error_{s}"), move |t| {
            component(t, j).std
        });
    }
    stat_columns(&mut c, "mean_goal_error", |t| t.mean_goal_error);
    stat_columns(&mut c, "std_goal_error", |t| t.std_goal_error);
    for i in 0..m {
        c.opt(&format!("n{}_body_goal_sensitivity", i + 1), move |t| {
            t.body_goal_sensitivities.get(i).copied().flatten()
        });
    }
    c
}

/// The gains the error-correction slopes estimate, per normal direction
/// and for the tangent mean, against the gains the controllers applied.
fn gain_table(s: &mut String, rows: &[TrialSummary], m: usize) {
    let _ = writeln!(s, "\n## Gain estimates against the true gains\n");
    let _ = writeln!(s, "The least-squares gain estimate is −slope of y_{{k+1}} − y_k on y_k for each coordinate y. Bias = estimate − true gain, with its 95% interval; `expected` is the linear model's expectation of the bias.\n");
    let body: Vec<Vec<Cell>> = rows
        .iter()
        .flat_map(|t| {
            (0..m)
                .map(|i| {
                    (
                        format!("n{}", i + 1),
                        t.normal_gains.get(i).copied().unwrap_or(f64::NAN),
                        &normal(t, i).slope,
                    )
                })
                .chain(std::iter::once((
                    "tangent (mean)".to_string(),
                    t.tangent_gain,
                    &t.tangent_mean.slope,
                )))
                .map(|(name, gain, p)| {
                    let mut v = vec![
                        Cell::text(&t.name),
                        Cell::text(t.level.to_string()),
                        Cell::text(name),
                    ];
                    v.extend(gain_cells(p, gain));
                    v
                })
                .collect::<Vec<_>>()
        })
        .collect();
    let head = [
        "controller",
        "level",
        "coordinate",
        "true gain",
        "−slope",
        "bias [95% CI]",
        "expected",
    ];
    md_table(s, &strings(&head), &body);
}

/// The header line: task, model, goal at q*, target, sensitivities.
fn header(s: &mut String, rec: &Record) {
    let m = &rec.manifest;
    let spec = m.spec();
    let list = |v: &[f64], digits: usize| {
        v.iter()
            .map(|x| format!("{x:.digits$}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let goal_star = rec
        .derived
        .goal_star
        .as_ref()
        .map(|g| g.values())
        .unwrap_or_default();
    let names: Vec<&str> = spec.goals.iter().map(|g| g.name).collect();
    let sens: Vec<String> = rec
        .gem
        .sensitivities
        .iter()
        .enumerate()
        .map(|(i, x)| format!("σ_{} = {x:.6e}", i + 1))
        .collect();
    let trials = m.sequence().map_or(0, |q| q.trials);
    let _ = writeln!(
        s,
        "task `{}`, model `{}`, goal at q* ({}) = ({}) m, target ({}) m, sensitivities {} m per unit of u, {} sequences of {trials} trials per controller and level, manifest {}, {}\n",
        spec.name,
        m.model.name(),
        names.join(", "),
        list(&goal_star, 9),
        rec.target().iter().map(|x| x.to_string()).collect::<Vec<_>>().join(", "),
        sens.join(", "),
        m.units(),
        rec.hash,
        rec.engine
    );
}

/// The controllers with their gains and body-goal sensitivities.
fn controller_table(s: &mut String, rows: &[TrialSummary], m: usize) {
    let dirs = |f: &dyn Fn(usize) -> String| (0..m).map(f).collect::<Vec<_>>().join(" | ");
    let _ = writeln!(s, "## Controllers\n");
    let _ = writeln!(
        s,
        "| controller | law | {} | γ_T | {} |",
        dirs(&|i| format!("γ_P,{}", i + 1)),
        dirs(&|i| format!(
            "body-goal sensitivity σ_{0}/√(γ_P,{0}(2−γ_P,{0})) (m)",
            i + 1
        ))
    );
    let _ = writeln!(s, "|---|---|{}---|{}", "---|".repeat(m), "---|".repeat(m));
    for t in rows.iter().filter(|t| t.level == 0) {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {:.6} | {} |",
            t.name,
            t.law,
            dirs(&|i| format!("{:.6}", t.normal_gains.get(i).copied().unwrap_or(f64::NAN))),
            t.tangent_gain,
            dirs(&|i| Cell::default()
                .num(t.body_goal_sensitivities.get(i).copied().flatten(), None)
                .alone()),
        );
    }
}

/// The trials per partition and the goal error: the distance to the
/// target, then each goal component, in mm, every interval's bounds
/// distinguishable (the line task's [`super::stat_cell`]), with the count
/// of its comparisons under the table.
fn goal_tables(s: &mut String, rec: &Record, rows: &[TrialSummary], m: usize) {
    trials_heading(s, rows);
    let body: Vec<Vec<Cell>> = rows
        .iter()
        .map(|t| {
            let mut v = partition_cells(t);
            v.extend([
                stat_cell(&scaled(&t.mean_goal_error, MM_PER_M)).0,
                stat_cell(&scaled(&t.std_goal_error, MM_PER_M)).0,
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
        "mean distance to target (mm) [95% CI]",
        "std distance (mm) [95% CI]",
    ];
    md_table(s, &strings(&head), &body);
    let _ = writeln!(s, "\n## Goal error by component\n");
    let mut tally = Tally::default();
    let mut body: Vec<Vec<Cell>> = Vec::new();
    for t in rows {
        for j in 0..m {
            let c = component(t, j);
            let mean = scaled(&c.mean, MM_PER_M);
            let std = scaled(&c.std, MM_PER_M);
            let (mean_cell, mean_step) = stat_cell(&mean);
            let (std_cell, std_step) = stat_cell(&std);
            let mark = tally.mark(Against::Theory, &mean, mean.theory);
            body.push(vec![
                Cell::text(&t.name),
                Cell::text(t.level.to_string()),
                Cell::text(format!("goal_error_{}", suffix(rec, j))),
                mean_cell,
                prediction(mean.theory, mean_step, mark),
                std_cell,
                marked_predictions(&mut tally, &std, std_step),
            ]);
        }
    }
    let head = [
        "controller",
        "level",
        "component",
        "mean (mm) [95% CI]",
        "predicted (mm)",
        "std (mm) [95% CI]",
        "theory / expected (mm)",
    ];
    md_table(s, &strings(&head), &body);
    let _ = writeln!(s, "\n{}", tally.sentence());
}

/// `summary.md` of a sequence experiment of a goal of m > 1 components.
pub(super) fn markdown(rec: &Record, rows: &[TrialSummary]) -> String {
    let m = rec.gem.m();
    let manifest = &rec.manifest;
    let mut s = String::new();
    let _ = writeln!(s, "# Summary: {}\n", manifest.name);
    header(&mut s, rec);
    controller_table(&mut s, rows, m);
    goal_tables(&mut s, rec, rows, m);
    for i in 0..m {
        let _ = coordinate_table(
            &mut s,
            &format!("n{}, along the normal direction v_{}", i + 1, i + 1),
            rows,
            |t| normal(t, i),
        );
    }
    let _ = coordinate_table(
        &mut s,
        "δ_T, along the GEM (mean over the tangent basis)",
        rows,
        |t| &t.tangent_mean,
    );
    gain_table(&mut s, rows, m);
    for i in 0..rec.gem.tangent_basis.len() {
        let _ = coordinate_table(
            &mut s,
            &format!("Tangent direction t{}", i + 1),
            rows,
            |t| &t.tangent[i],
        );
    }
    completeness(&mut s, rows, manifest.units());
    let _ = writeln!(s, "\n## Conventions\n");
    let _ = writeln!(s, "* Coordinates: d = S⁻¹(q − q*) over the subset; n_i = v_i·d (`n1`, `n2`, ...) along the normal basis v_i of `manifest.json` (`derived.normal_basis`, ordered by the sensitivities σ_i, the singular values of the scaled Jacobian J_s = Σ_i σ_i u_i v_iᵀ); t_i = b_i·d (`t1`, ...) along the tangent basis. Every trial counts (d is known before the shot), the goal error only where the trial is `ok`.");
    let _ = writeln!(s, "* The law: u = −Σ_i γ_P,i v_i (u_iᵀe)/σ_i − γ_T P_T d (for `gem` every γ_P,i = γ_P: u = −γ_P J_s⁺e − γ_T P_T d; for `lq` γ_P,i = (ασ_i² + λ)/(ασ_i² + β + λ)). Linearised, e = Σ_i σ_i u_i n_i and the normal part is −Σ_i γ_P,i v_i n_i, so each n_i is the scalar loop of gain γ_P,i.");
    let _ = writeln!(s, "* lag-1: pooled over sequences, each centred on its own mean. slope: the pooled within-sequence least-squares slope of y_{{k+1}} − y_k on y_k. DFA α: DFA1 over log-spaced windows from 4 to N/4 trials. variance: over all trials of all sequences.");
    let _ = writeln!(s, "* theory: the linear model's stationary value per coordinate (lag-1 1 − γ, slope −γ, Var n_i = v_iᵀΣ_w v_i/(γ_P,i(2 − γ_P,i)); with execution noise the biased forms of docs/statistics.md §7). A goal component's std: √(Σ_ab c_a c_b Cov(n_a, n_b)), c_a = σ_a u_a,j, from the cross-covariances of the normal coordinates. The distance to the target has no prediction. expected: the linear model's exact expectation of the same estimator for N trials from d_0 = 0. ✓/✗: whether the 95% interval holds the prediction.");
    let _ = writeln!(s, "* 95% intervals: BCa bootstrap over sequences ({REPLICATES} replicates, seeded by the manifest seed and the controller and level).");
    s
}
