//! `airgem compare`: finished shot experiments side by side (the
//! dynamic-dominance comparison of control schemes): per experiment, level
//! and group of shots (all; undisturbed and disturbed when the manifest has
//! a `disturbance`) the goal error's bias and spread with their intervals,
//! its root-mean-square and the disturbed-to-undisturbed ratio, the GEM
//! variance split and the effort; as `compare.parquet`, `compare.md` and
//! one figure.
//!
//! Invariant: every number is the experiment's own summary, recomputed
//! from its verified part files ([`crate::analysis::summarize`]); nothing
//! is read from a summary file, and nothing is written into the compared
//! folders.

use super::fig_trials_stats::{CorrectionFigure, StatPanel};
use super::plot::{render, Swatch, BLACK_RGB, C_GREY, MANY};
use super::ReportError;
use crate::analysis::groups::{rms_goal_error, ShotGroup};
use crate::analysis::level::{Interval, LevelSummary, Z95};
use crate::analysis::summarize;
use crate::analysis::summary::{ci, fixed, fixed_ci, opt};
use crate::analysis::table::Columns;
use crate::analysis::trial_summary::Stat;
use crate::store::confined::write_atomic;
use crate::store::Dataset;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// One experiment of a comparison.
#[derive(Clone, Debug)]
pub struct Compared {
    /// The experiment's name.
    pub name: String,
    /// Its task's name (e.g. `line-predictive`).
    pub task: &'static str,
    /// Its scheme's name.
    pub scheme: &'static str,
    /// Its perturbed components and their standard deviations at
    /// multiplier 1, in the components' units (the matched noise).
    pub noise: Vec<(String, f64)>,
    /// Its level summaries (groups inside).
    pub levels: Vec<LevelSummary>,
}

/// One row of `compare.parquet`: an experiment, a level and a group.
#[derive(Clone, Debug)]
pub struct CompareRow {
    /// Experiment name.
    pub experiment: String,
    /// Its task.
    pub task: &'static str,
    /// Its scheme.
    pub scheme: &'static str,
    /// Level index.
    pub level: u32,
    /// Noise multiplier.
    pub noise: f64,
    /// The group of shots.
    pub group: ShotGroup,
    /// The group's summary.
    pub summary: LevelSummary,
    /// RMS of the disturbed shots' goal error over the undisturbed shots'
    /// (on the `all` row of a disturbed experiment).
    pub rms_ratio: Option<f64>,
}

/// The x̄ ± 1.96 s/√n interval of a level's mean goal error.
pub fn mean_goal_error_ci(l: &LevelSummary) -> Interval {
    let (m, s) = (l.mean_goal_error?, l.std_goal_error?);
    let h = Z95 * s / (l.ok as f64).sqrt();
    Some((m - h, m + h))
}

/// RMS disturbed / undisturbed of a level with groups.
pub fn rms_ratio(l: &LevelSummary) -> Option<f64> {
    let u = rms_goal_error(l.groups.first()?)?;
    let d = rms_goal_error(l.groups.get(1)?)?;
    (u > 0.0).then(|| d / u)
}

/// Open and summarize each results folder of `dirs` (shot experiments only).
pub fn load(dirs: &[PathBuf]) -> Result<Vec<Compared>, ReportError> {
    dirs.iter()
        .map(|d| {
            let ds = Dataset::open(d)?;
            if ds.is_sequence() {
                return Err(ReportError::Compare(format!(
                    "{} is a sequence experiment: compare takes shot experiments",
                    d.display()
                )));
            }
            let rec = ds.record();
            let spec = rec.manifest.spec();
            let cov = rec.derived.covariance.values();
            let noise = rec
                .manifest
                .perturbed()
                .into_iter()
                .map(|i| (spec.components[i].name.to_string(), cov[i][i].sqrt()))
                .collect();
            Ok(Compared {
                name: rec.manifest.name.clone(),
                task: spec.name,
                scheme: rec.manifest.scheme.name(),
                noise,
                levels: summarize(&ds)?,
            })
        })
        .collect()
}

/// The rows of `compare.parquet`, experiment by experiment, level by level,
/// each level's groups after its `all` row.
pub fn rows(exps: &[Compared]) -> Vec<CompareRow> {
    let mut out = Vec::new();
    for e in exps {
        for l in &e.levels {
            for g in std::iter::once(l).chain(&l.groups) {
                out.push(CompareRow {
                    experiment: e.name.clone(),
                    task: e.task,
                    scheme: e.scheme,
                    level: l.level,
                    noise: l.noise,
                    group: g.group,
                    summary: g.clone(),
                    rms_ratio: (g.group == ShotGroup::All).then(|| rms_ratio(l)).flatten(),
                });
            }
        }
    }
    out
}

/// The columns of `compare.parquet`.
pub fn columns() -> Columns<CompareRow> {
    let mut c: Columns<CompareRow> = Columns::new();
    c.utf8("experiment", |r| r.experiment.clone())
        .utf8("task", |r| r.task.to_string())
        .utf8("scheme", |r| r.scheme.to_string())
        .u32("level", |r| r.level)
        .f64("noise", |r| r.noise)
        .utf8("shots_of", |r| r.group.name().to_string())
        .u64("present", |r| r.summary.present)
        .u64("ok", |r| r.summary.ok)
        .with_interval(
            "mean_goal_error",
            |r| r.summary.mean_goal_error,
            |r| mean_goal_error_ci(&r.summary),
        )
        .with_interval(
            "std_goal_error",
            |r| r.summary.std_goal_error,
            |r| r.summary.std_goal_error_ci,
        )
        .opt("rms_goal_error", |r| rms_goal_error(&r.summary))
        .opt("rms_disturbed_over_undisturbed", |r| r.rms_ratio)
        .with_interval("v_ucm", |r| r.summary.v_ucm, |r| r.summary.v_ucm_ci)
        .with_interval("v_ort", |r| r.summary.v_ort, |r| r.summary.v_ort_ci)
        .with_interval("dv", |r| r.summary.dv, |r| r.summary.dv_ci)
        .with_interval(
            "mean_effort",
            |r| r.summary.mean_effort,
            |r| r.summary.mean_effort_ci,
        )
        .opt("mean_peak_moment", |r| r.summary.mean_peak_moment);
    c
}

/// `compare.md`.
pub fn markdown(exps: &[Compared]) -> String {
    let mut s = String::new();
    let names: Vec<&str> = exps.iter().map(|e| e.name.as_str()).collect();
    let _ = writeln!(s, "# Comparison: {}\n", names.join(", "));
    let _ = writeln!(s, "Every number is the experiment's own summary, recomputed from its verified part files. The goal error is goal − target (the line task) or the distance from the target (the plane task); 95% intervals: x̄ ± 1.96 s/√n for the mean, the fourth-moment interval for the standard deviation, the block bootstrap for the variance split and x̄ ± 1.96 s/√n for the effort. RMS = √(mean² + (n − 1)/n · s²).\n");
    let _ = writeln!(s, "## The experiments\n");
    let _ = writeln!(
        s,
        "| experiment | task | scheme | per-movement noise (std at multiplier 1) |"
    );
    let _ = writeln!(s, "|---|---|---|---|");
    for e in exps {
        let noise: Vec<String> = e
            .noise
            .iter()
            .map(|(n, sd)| format!("{n} {sd:.3e}"))
            .collect();
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} |",
            e.name,
            e.task,
            e.scheme,
            noise.join(", ")
        );
    }
    let _ = writeln!(s, "\n## Goal error, variance split and effort\n");
    let _ = writeln!(s, "| experiment | level | shots | ok | mean goal error (m) | 95% CI | std goal error (m) | 95% CI | RMS (m) | RMS disturbed / undisturbed | ΔV | 95% CI | mean effort (N² m² s) | 95% CI |");
    let _ = writeln!(s, "{}|", "|---".repeat(14));
    for r in rows(exps) {
        let l = &r.summary;
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            r.experiment,
            r.level,
            r.group.name(),
            l.ok,
            opt(l.mean_goal_error),
            ci(mean_goal_error_ci(l)),
            opt(l.std_goal_error),
            ci(l.std_goal_error_ci),
            opt(rms_goal_error(l)),
            r.rms_ratio.map_or_else(|| "".into(), |x| format!("{x:.3}")),
            fixed(l.dv),
            fixed_ci(l.dv_ci),
            opt(l.mean_effort),
            ci(l.mean_effort_ci),
        );
    }
    let _ = writeln!(s, "\nThe figure `figures/compare.svg` shows level {} of each experiment. ΔV is over all shots of the level (the UCM split's coordinates are each task's own, scaled as its manifest says, so ΔV compares the structure of each scheme's variability, not its size).", figure_level(exps));
    s
}

/// The level the figure shows: the median level of the experiment with
/// the fewest levels.
pub fn figure_level(exps: &[Compared]) -> usize {
    let n = exps.iter().map(|e| e.levels.len()).min().unwrap_or(0);
    super::default_level(n)
}

/// A statistic of one experiment at the figure's level.
fn stat(e: &Compared, level: usize, pick: &dyn Fn(&LevelSummary) -> Stat) -> Option<Stat> {
    e.levels.get(level).map(pick)
}

fn group(l: &LevelSummary, g: ShotGroup) -> &LevelSummary {
    l.groups.iter().find(|x| x.group == g).unwrap_or(l)
}

/// An estimate with its interval and no theory.
fn est(v: Option<f64>, ci: Interval) -> Stat {
    Stat {
        estimate: v,
        ci,
        theory: None,
        expected: None,
    }
}

/// The figure: one column per experiment in each panel.
fn figure(exps: &[Compared]) -> CorrectionFigure {
    let level = figure_level(exps);
    let disturbed = exps
        .iter()
        .any(|e| e.levels.iter().any(|l| !l.groups.is_empty()));
    type Pick = Box<dyn Fn(&LevelSummary) -> Stat>;
    let mut specs: Vec<(String, String, Pick)> = Vec::new();
    let ratio_title = "RMS goal error, disturbed / undisturbed shots";
    let groups: &[ShotGroup] = if disturbed {
        &ShotGroup::SPLIT
    } else {
        &[ShotGroup::All]
    };
    for &g in groups {
        let label = if g == ShotGroup::All {
            String::new()
        } else {
            format!(", {} shots", g.name())
        };
        specs.push((
            format!("Mean goal error{label}"),
            "m".into(),
            Box::new(move |l| {
                let x = group(l, g);
                est(x.mean_goal_error, mean_goal_error_ci(x))
            }),
        ));
        specs.push((
            format!("Std of the goal error{label}"),
            "m".into(),
            Box::new(move |l| {
                let x = group(l, g);
                est(x.std_goal_error, x.std_goal_error_ci)
            }),
        ));
    }
    if disturbed {
        specs.push((
            ratio_title.into(),
            "ratio".into(),
            Box::new(|l| est(rms_ratio(l), None)),
        ));
    }
    specs.push((
        "ΔV (all shots, each task's scaled coordinates)".into(),
        "ΔV".into(),
        Box::new(|l| est(l.dv, l.dv_ci)),
    ));
    specs.push((
        "Mean effort ∫(M_O² + M_A²) dt (all shots)".into(),
        "N² m² s".into(),
        Box::new(|l| est(l.mean_effort, l.mean_effort_ci)),
    ));
    let panels = specs
        .into_iter()
        .map(|(title, y_desc, pick)| StatPanel {
            y_desc,
            stats: exps.iter().map(|e| stat(e, level, &*pick)).collect(),
            lines: vec![if title == ratio_title { 1.0 } else { 0.0 }],
            title,
            empty: "no experiment has this statistic (effort: the impedance scheme has none)"
                .into(),
        })
        .collect();
    CorrectionFigure {
        name: "compare",
        legend: vec![(
            Swatch::Dot(5),
            C_GREY,
            "estimate ± 95% CI (colour: experiment)".to_string(),
        )],
        title: format!("Schemes side by side at level {level}"),
        controllers: exps
            .iter()
            .enumerate()
            .map(|(i, e)| {
                let c = if i == 0 {
                    BLACK_RGB
                } else {
                    MANY[(i - 1) % MANY.len()]
                };
                (format!("{} ({})", e.name, e.scheme), c)
            })
            .collect(),
        panels,
        columns: 2,
    }
}

/// What `airgem compare` wrote.
#[derive(Clone, Debug)]
pub struct Comparison {
    /// `OUT/compare.md`.
    pub markdown: PathBuf,
    /// `OUT/compare.parquet`.
    pub parquet: PathBuf,
    /// `OUT/figures/compare.svg` (and `.png` beside it).
    pub figure: PathBuf,
}

/// Compare the results folders `dirs` into the folder `out` (created; it
/// must not be one of them or inside one).
pub fn compare(dirs: &[PathBuf], out: &Path) -> Result<Comparison, ReportError> {
    if dirs.len() < 2 {
        return Err(ReportError::Compare(
            "give at least two results folders to compare".into(),
        ));
    }
    super::plot::ensure_font()?;
    let exps = load(dirs)?;
    // Where `out` is (or would be), through every symlink of its existing
    // ancestors: it must not lie inside a compared folder.
    let canon = |p: &Path| std::fs::canonicalize(p).ok();
    let mut o = None;
    let mut tail = Vec::new();
    for a in out.ancestors() {
        let a = if a.as_os_str().is_empty() {
            Path::new(".")
        } else {
            a
        };
        if let Some(c) = canon(a) {
            o = Some(tail.iter().rev().fold(c, |p: PathBuf, n| p.join(n)));
            break;
        }
        tail.extend(a.file_name());
    }
    if let Some(o) = o {
        if let Some(d) = dirs
            .iter()
            .find(|d| canon(d).is_some_and(|d| o.starts_with(d)))
        {
            return Err(ReportError::Compare(format!(
                "the output folder {} is inside the compared folder {}: choose another",
                out.display(),
                d.display()
            )));
        }
    }
    std::fs::create_dir_all(out).map_err(|source| ReportError::Write {
        path: out.to_path_buf(),
        source,
    })?;
    let digest: Vec<String> = dirs.iter().map(|d| d.display().to_string()).collect();
    let bytes = columns()
        .encode(&rows(&exps), crate::experiment::ENGINE, &digest.join(","))
        .map_err(|source| ReportError::Write {
            path: out.join("compare.parquet"),
            source,
        })?;
    let write = |path: PathBuf, b: &[u8]| {
        write_atomic(out, &path, b)
            .map(|_| path.clone())
            .map_err(|source| ReportError::Write { path, source })
    };
    let parquet = write(out.join("compare.parquet"), &bytes)?;
    let markdown = write(out.join("compare.md"), markdown(&exps).as_bytes())?;
    let dir = out.join("figures");
    let r = render(&figure(&exps), out, &dir, None)?;
    Ok(Comparison {
        markdown,
        parquet,
        figure: r.svg_path,
    })
}
