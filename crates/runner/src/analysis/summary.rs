//! The summary of a dataset: every level's [`LevelSummary`], streamed over
//! the verified parts, and its two renderings, `summary.parquet` and
//! `summary.md`.

use crate::analysis::bootstrap::REPLICATES;
use crate::analysis::goal_tables;
use crate::analysis::groups::{
    effort_columns, group_column, markdown_section, table_rows, ShotGroup,
};
pub use crate::analysis::level::LevelSummary;
use crate::analysis::level::{Interval, LevelAccumulator, Piece};
use crate::analysis::reduce::{reduce, Each};
use crate::analysis::table::Columns;
use crate::analysis::trial_summary::{summarize_trials, TrialSummary};
use crate::analysis::trial_tables;
use crate::experiment::record::Record;
use crate::store::digest::{sha256_hex, write_with_digest};
use crate::store::parts_digest::summarized_parts_digest;
use crate::store::schema::Rows;
use crate::store::{Dataset, DatasetError};
use airgem_core::status::Status;
use std::fmt::Write as _;

/// The summary of every level, streamed over the verified parts on disk
/// (missing parts count as not present; a damaged or foreign part is an
/// error, never skipped).
pub fn summarize(ds: &Dataset) -> Result<Vec<LevelSummary>, DatasetError> {
    ds.refuse_strays()?;
    let rec = ds.record();
    let piece = Piece::of(rec);
    let groups: &[ShotGroup] = if rec.manifest.disturbance.is_some() {
        &[ShotGroup::All, ShotGroup::Undisturbed, ShotGroup::Disturbed]
    } else {
        &[ShotGroup::All]
    };
    (0..rec.levels().len())
        .map(|level| {
            let units = rec.manifest.units();
            let empty = Each(
                groups
                    .iter()
                    .map(|g| LevelAccumulator::for_group(&rec.gem, piece, units, *g))
                    .collect(),
            );
            let acc = reduce::<Rows, _>(ds, 0, level, empty)?;
            let mut done = acc
                .0
                .iter()
                .map(|a| a.finish(rec, level, rec.manifest.seed, REPLICATES));
            let mut all = done.next().expect("the group of all shots comes first");
            all.groups = done
                .map(|mut g| {
                    g.shots = g.present;
                    g
                })
                .collect();
            Ok(all)
        })
        .collect()
}

/// A dataset's summary: per level of a shot experiment, or per controller
/// and level of a sequence experiment.
#[derive(Clone, Debug, PartialEq)]
pub enum Summary {
    /// A shot experiment's levels.
    Shots(Vec<LevelSummary>),
    /// A sequence experiment's controllers × levels.
    Trials(Vec<TrialSummary>),
}

impl Summary {
    /// Units (shots, or sequences) found on disk, and planned.
    pub fn counts(&self) -> (u64, u64) {
        match self {
            Summary::Shots(l) => (
                l.iter().map(|l| l.present).sum(),
                l.iter().map(|l| l.shots).sum(),
            ),
            Summary::Trials(t) => (
                t.iter().map(|t| t.present).sum(),
                t.iter().map(|t| t.sequences).sum(),
            ),
        }
    }

    /// What a unit is: `shots` or `sequences`.
    pub fn unit(&self) -> &'static str {
        match self {
            Summary::Shots(_) => "shots",
            Summary::Trials(_) => "sequences",
        }
    }
}

/// The summary of `ds`, of its kind ([`summarize`] or [`summarize_trials`]).
pub fn summarize_dataset(ds: &Dataset) -> Result<Summary, DatasetError> {
    Ok(if ds.is_sequence() {
        Summary::Trials(summarize_trials(ds)?)
    } else {
        Summary::Shots(summarize(ds)?)
    })
}

/// Write `summary.parquet` and `summary.md` of either kind atomically, each
/// with its SHA-256 in `digests/` ([`write_with_digest`]), so `verify` and
/// `status` catch a damaged summary. `summary.parquet` records the digest of
/// the parts it is computed from (see [`parts_digest`](crate::store::parts_digest)),
/// so `airgem status` can tell whether it is current.
pub fn write_dataset_summary(ds: &Dataset, summary: &Summary) -> Result<(), DatasetError> {
    let rec = ds.record();
    let pq = ds.layout().summary_parquet();
    let parts = summarized_parts_digest(ds)?;
    let (bytes, text) = match summary {
        Summary::Shots(levels) => (encode_parquet(rec, levels, &parts), markdown(rec, levels)),
        Summary::Trials(rows) => (
            trial_tables::encode_parquet(rec, rows, &parts),
            trial_tables::markdown(rec, rows),
        ),
    };
    let bytes = bytes.map_err(DatasetError::io(&pq))?;
    let layout = ds.layout();
    for ((path, digest, rel), bytes) in layout
        .summary_files()
        .into_iter()
        .zip([&bytes[..], text.as_bytes()])
    {
        write_with_digest(
            layout.root(),
            &path,
            &digest,
            rel,
            bytes,
            &sha256_hex(bytes),
        )
        .map_err(DatasetError::io(&path))?;
    }
    Ok(())
}

/// The columns of `summary.parquet` (one row per level), in file order:
/// `level` (u32), `noise` (f64), `shots`, `present`, `ok` and one count per
/// failure class (u64), then nullable floats; every statistic with an
/// interval is followed by `<name>_lo` and `<name>_hi`.
pub fn columns(rec: &Record) -> Columns<LevelSummary> {
    if rec.manifest.spec().m() > 1 {
        return goal_tables::columns(rec);
    }
    let mut c: Columns<LevelSummary> = Columns::new();
    c.u32("level", |l| l.level).f64("noise", |l| l.noise);
    group_column(&mut c, rec);
    c.u64("shots", |l| l.shots)
        .u64("present", |l| l.present)
        .u64("ok", |l| l.ok)
        .failures(|l| l.failures)
        .opt("mean_goal_error", |l| l.mean_goal_error)
        .with_interval(
            "std_goal_error",
            |l| l.std_goal_error,
            |l| l.std_goal_error_ci,
        )
        .opt("mean_y_final", |l| l.mean_y_final)
        .with_interval("std_normal", |l| l.std_normal, |l| l.std_normal_ci);
    for (j, comp) in rec.subset_names().into_iter().enumerate() {
        c.with_interval(
            &format!("tangent_var_{comp}"),
            move |l| l.tangent_var[j],
            move |l| l.tangent_var_ci[j],
        );
    }
    c.opt("linear_std", |l| Some(l.linear_std))
        .with_interval(
            "mc_over_linear",
            |l| l.mc_over_linear,
            |l| l.mc_over_linear_ci,
        )
        .opt("quadratic_mean_shift", |l| Some(l.quadratic_mean_shift))
        .opt("quadratic_std", |l| l.quadratic_std)
        .opt("complete_mean_shift", |l| Some(l.complete_mean_shift))
        .opt("complete_std", |l| l.complete_std)
        .with_interval(
            "mc_over_complete",
            |l| l.mc_over_complete,
            |l| l.mc_over_complete_ci,
        )
        .with_interval("v_ucm", |l| l.v_ucm, |l| l.v_ucm_ci)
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

/// The bytes of `summary.parquet` ([`columns`]), recording `parts_digest`
/// under the footer key
/// [`PARTS_DIGEST_KEY`](crate::store::parts_digest::PARTS_DIGEST_KEY).
pub fn encode_parquet(
    rec: &Record,
    levels: &[LevelSummary],
    parts_digest: &str,
) -> std::io::Result<Vec<u8>> {
    columns(rec).encode(&table_rows(levels), &rec.engine, parts_digest)
}

/// A number of summary.md with five significant digits (`—` for none).
pub(crate) fn opt(v: Option<f64>) -> String {
    v.map(|x| format!("{x:.4e}")).unwrap_or_else(|| "—".into())
}

/// An interval of summary.md, as [`opt`] writes its ends.
pub(crate) fn ci(v: Interval) -> String {
    v.map(|(a, b)| format!("[{a:.4e}, {b:.4e}]"))
        .unwrap_or_else(|| "—".into())
}

/// A ratio or correlation of summary.md with four decimals.
pub(crate) fn fixed(v: Option<f64>) -> String {
    v.map(|x| format!("{x:.4}")).unwrap_or_else(|| "—".into())
}

/// An interval of summary.md, as [`fixed`] writes its ends.
pub(crate) fn fixed_ci(v: Interval) -> String {
    v.map(|(a, b)| format!("[{a:.4}, {b:.4}]"))
        .unwrap_or_else(|| "—".into())
}

/// What a reader of the summary must know before comparing its numbers
/// with the predictions, one sentence each (empty when nothing applies).
///
/// Today: levels where ok shots struck at another grid sample than q* did
/// (the thesis model, [`Piece`]): those shots lie on another smooth piece
/// of f, while the gradient and Hessian behind the predictions are those of
/// q*'s piece.
pub fn warnings(rec: &Record, levels: &[LevelSummary]) -> Vec<String> {
    let Some(piece) = Piece::of(rec) else {
        return Vec::new();
    };
    levels
        .iter()
        .filter_map(|l| {
            let off = l.off_piece.filter(|n| *n > 0)?;
            Some(format!(
                "level {}: {off} of {} ok shots struck at another grid sample than q* (t = {:.6} s). The `{}` model takes the strike at the nearest sample of its output grid, so f is piecewise smooth and jumps where that sample changes; its gradient and Hessian at q* are those of q*'s piece. The linear and O(ε⁴) predictions describe only the shots on that piece, so MC/linear and MC/O(ε⁴) here measure the jumps, not the linearisation.",
                l.level,
                l.ok,
                piece.strike_time,
                rec.manifest.model.name()
            ))
        })
        .collect()
}

/// The human-readable `summary.md`.
pub fn markdown(rec: &Record, levels: &[LevelSummary]) -> String {
    if rec.manifest.spec().m() > 1 {
        return goal_tables::markdown(rec, levels);
    }
    let name = &rec.manifest.name;
    let model = rec.manifest.model.name();
    let mut s = String::new();
    let _ = writeln!(s, "# Summary: {name}\n");
    let _ = writeln!(
        s,
        "model `{model}`, f(q*) = {:.9} m, target {} m, sensitivity {:.6e} m, manifest {}, {}\n",
        rec.y_star(),
        rec.line_target(),
        rec.sensitivity(),
        rec.hash,
        rec.engine
    );
    let _ = writeln!(s, "## Goal error\n");
    let _ = writeln!(s, "| level | noise | present/planned | ok | failed | mean goal error (m) | std goal error (m) | 95% CI | linear std (m) | MC/linear | 95% CI | O(ε⁴) mean shift (m) | O(ε⁴) std (m) | MC/O(ε⁴) | 95% CI |");
    let _ = writeln!(
        s,
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"
    );
    for l in levels {
        let _ = writeln!(
            s,
            "| {} | {:.3e} | {}/{} | {} | {} | {} | {} | {} | {:.4e} | {} | {} | {:.4e} | {} | {} | {} |",
            l.level,
            l.noise,
            l.present,
            l.shots,
            l.ok,
            l.failures.iter().sum::<u64>(),
            opt(l.mean_goal_error),
            opt(l.std_goal_error),
            ci(l.std_goal_error_ci),
            l.linear_std,
            fixed(l.mc_over_linear),
            fixed_ci(l.mc_over_linear_ci),
            l.complete_mean_shift,
            opt(l.complete_std),
            fixed(l.mc_over_complete),
            fixed_ci(l.mc_over_complete_ci),
        );
    }
    ucm_table(&mut s, "GEM split and UCM (scaled coordinates)", levels);
    markdown_section(&mut s, rec, levels);
    failures_note(&mut s, levels);
    let missing: u64 = levels
        .iter()
        .map(|l| l.shots.saturating_sub(l.present))
        .sum();
    let warn = warnings(rec, levels);
    if !warn.is_empty() {
        let _ = writeln!(s, "\n## Warnings\n");
        for w in warn {
            let _ = writeln!(s, "* {w}");
        }
    }
    incomplete_note(&mut s, missing);
    let subset: Vec<&str> = rec.subset_names();
    let _ = writeln!(s, "\n## Conventions\n");
    let _ = writeln!(s, "* Goal-error statistics use the ok shots (a failed shot has no outcome). Normal, tangent and UCM statistics use every row: q is drawn before the shot is evaluated, so it does not depend on the outcome.");
    let _ = writeln!(s, "* Normal, tangent and UCM columns use the scaled coordinates u = (q − q*)/s over the subset {subset:?}, with the `{}` scaling; the per-shot normal and tangent columns use the GEM normal at q*; the UCM split (V_UCM, V_ORT, dV, dVz) uses it at {} (`linearization`).", rec.derived.scaling, match rec.manifest.linearization { crate::experiment::manifest::Linearization::QStar => "q* as well", crate::experiment::manifest::Linearization::SampleMean => "each level's sample mean of q (its tilt from the q* normal is `normal_tilt_deg`; the bootstrap keeps that normal fixed)" });
    let _ = writeln!(s, "* dVz = ½ ln((k + dV)/(k/(k−1) − dV)) is the boundary-adapted Fisher z of dV; at dV = 0 it equals ½ ln(k − 1) (the column \"dVz at dV = 0\"), so that value, not 0, means no synergy.");
    let _ = writeln!(s, "* dV population is dV of the injected noise itself, exact from its covariance and n: the estimate differs from it by sampling error only, since dV does not depend on the simulated outcomes.");
    let _ = writeln!(s, "* Predictions: linear std = √(gᵀΣg); the O(ε⁴) mean shift and std complete the delta method to fourth order in the noise (third and fourth derivatives, the noise mean, skewness and kurtosis); `summary.parquet` also has the quadratic model's moments (`quadratic_mean_shift`, `quadratic_std`). MC/linear and MC/O(ε⁴) are the Monte-Carlo std over the prediction.");
    let _ = writeln!(s, "* 95% intervals: for the standard deviations, the tangent variances and the linear/MC ratio, the large-sample interval of a sample variance from the fourth moment; for V_UCM, V_ORT, dV and dVz, a deterministic block bootstrap ({REPLICATES} replicates of up to 1000 blocks of consecutive shots, seeded by the manifest seed and the level).");
    s
}

/// The UCM table of summary.md under `title` (the same for every task).
pub(crate) fn ucm_table(s: &mut String, title: &str, levels: &[LevelSummary]) {
    let _ = writeln!(s, "\n## {title}\n");
    let _ = writeln!(s, "| level | std normal | 95% CI | V_UCM | 95% CI | V_ORT | 95% CI | dV | 95% CI | dV population (± sampling sd) | dVz | 95% CI | dVz at dV = 0 |");
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    for l in levels {
        let pop = match (l.dv_population, l.dv_sd) {
            (Some(p), Some(sd)) => format!("{p:.4} ± {sd:.4}"),
            (Some(p), None) => format!("{p:.4}"),
            _ => "—".into(),
        };
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            l.level,
            opt(l.std_normal),
            ci(l.std_normal_ci),
            opt(l.v_ucm),
            ci(l.v_ucm_ci),
            opt(l.v_ort),
            ci(l.v_ort_ci),
            fixed(l.dv),
            fixed_ci(l.dv_ci),
            pop,
            fixed(l.dvz),
            fixed_ci(l.dvz_ci),
            fixed(l.dvz_baseline),
        );
    }
}

/// The failed shots of every level, by class, in summary.md (nothing when
/// none failed).
pub(crate) fn failures_note(s: &mut String, levels: &[LevelSummary]) {
    let fails: Vec<String> = levels
        .iter()
        .filter(|l| l.failures.iter().any(|c| *c > 0))
        .map(|l| {
            let parts: Vec<String> = Status::FAILURES
                .iter()
                .zip(l.failures)
                .filter(|(_, c)| *c > 0)
                .map(|(s, c)| format!("{s} {c}"))
                .collect();
            format!("level {}: {}", l.level, parts.join(", "))
        })
        .collect();
    if !fails.is_empty() {
        let _ = writeln!(
            s,
            "\nFailed shots (recorded as rows with null outcomes): {}",
            fails.join("; ")
        );
    }
}

/// summary.md's note on `missing` planned shots not on disk.
pub(crate) fn incomplete_note(s: &mut String, missing: u64) {
    if missing > 0 {
        let _ = writeln!(s, "\n**Incomplete**: {missing} planned shots are not on disk (an interrupted or sharded run); rerun or finish the shards, then `airgem summarize`.");
    }
}
