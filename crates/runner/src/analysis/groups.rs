//! The groups of shots a disturbed experiment is summarized over: all of
//! them, the undisturbed ones and the disturbed ones, each through the one
//! level reduction ([`crate::analysis::level`]) with its rows filtered.
//!
//! Invariant: the `All` group counts every row, so the summary of an
//! experiment without a disturbance is what it was before groups.

use crate::analysis::level::LevelSummary;
use crate::analysis::summary::{ci, opt};
use crate::analysis::table::Columns;
use crate::experiment::record::Record;
use crate::experiment::task::scheme_of;
use crate::store::schema::Rows;
use airgem_core::scheme::Scheme;

/// Which shots of a level a summary counts.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum ShotGroup {
    /// Every shot.
    #[default]
    All,
    /// The shots no disturbance was applied to.
    Undisturbed,
    /// The shots a disturbance was applied to.
    Disturbed,
}

impl ShotGroup {
    /// The two groups a disturbed experiment is also summarized over.
    pub const SPLIT: [ShotGroup; 2] = [ShotGroup::Undisturbed, ShotGroup::Disturbed];

    /// The name of the group (the `shots_of` column of `summary.parquet`).
    pub fn name(self) -> &'static str {
        match self {
            ShotGroup::All => "all",
            ShotGroup::Undisturbed => "undisturbed",
            ShotGroup::Disturbed => "disturbed",
        }
    }

    /// Does the group count row `i` of `rows`? (Rows without a `disturbed`
    /// column are all undisturbed.)
    pub fn counts(self, rows: &Rows, i: usize) -> bool {
        let disturbed = rows
            .disturbed
            .as_ref()
            .is_some_and(|d| d.get(i).is_some_and(|v| *v == 1));
        match self {
            ShotGroup::All => true,
            ShotGroup::Undisturbed => !disturbed,
            ShotGroup::Disturbed => disturbed,
        }
    }
}

/// The `shots_of` column of `summary.parquet` (after `noise`), for a
/// manifest with a disturbance: which shots each row summarizes.
pub fn group_column(c: &mut Columns<LevelSummary>, rec: &Record) {
    if rec.manifest.disturbance.is_some() {
        c.utf8("shots_of", |l| l.group.name().to_string());
    }
}

/// The effort columns of `summary.parquet` (last), for a task of the
/// predictive or hybrid scheme: `mean_effort` with its interval and
/// `mean_peak_moment`.
pub fn effort_columns(c: &mut Columns<LevelSummary>, rec: &Record) {
    if scheme_of(rec.manifest.spec()) != Scheme::Impedance {
        c.with_interval("mean_effort", |l| l.mean_effort, |l| l.mean_effort_ci)
            .opt("mean_peak_moment", |l| l.mean_peak_moment);
    }
}

/// The rows of `summary.parquet`: each level, then its groups (a
/// disturbed experiment's undisturbed and disturbed shots).
pub fn table_rows(levels: &[LevelSummary]) -> Vec<LevelSummary> {
    levels
        .iter()
        .flat_map(|l| std::iter::once(l).chain(&l.groups))
        .cloned()
        .collect()
}

/// The root-mean-square goal error of `l`'s ok shots, √(mean² + (n − 1)/n · s²).
pub fn rms_goal_error(l: &LevelSummary) -> Option<f64> {
    let (m, s) = (l.mean_goal_error?, l.std_goal_error?);
    let n = l.ok as f64;
    Some((m * m + (n - 1.0) / n * s * s).sqrt())
}

/// summary.md's section on a disturbed experiment's groups (nothing for
/// an experiment without a disturbance): per level and group the shots,
/// the goal error's mean and standard deviation with its interval, the
/// effort of a plan scheme, the root-mean-square error ([`rms_goal_error`])
/// and the ratio of the disturbed shots' RMS error to the undisturbed
/// shots'.
pub fn markdown_section(s: &mut String, rec: &Record, levels: &[LevelSummary]) {
    use std::fmt::Write as _;
    let Some(d) = rec.manifest.disturbance else {
        return;
    };
    let what = match d.load {
        Some(l) => format!(
            "a point mass of {} kg at the mallet, unknown to the controller, on a seeded fraction {} of the shots",
            l.mass, l.fraction
        ),
        None => "a disturbance".into(),
    };
    let effort = scheme_of(rec.manifest.spec()) != Scheme::Impedance;
    let m = rec.manifest.spec().m();
    let error = if m > 1 {
        "distance from the target"
    } else {
        "goal error"
    };
    let _ = writeln!(s, "\n## Undisturbed and disturbed shots\n");
    let _ = writeln!(
        s,
        "Disturbance: {what}. A shot's selection comes from its own seeded stream, apart from its task vector's, so both groups draw the same per-movement noise. The predictions of the tables above are of the undisturbed arm.\n"
    );
    let _ = write!(
        s,
        "| level | shots | present | ok | mean {error} (m) | std {error} (m) | 95% CI |"
    );
    if effort {
        let _ = write!(
            s,
            " mean effort (N² m² s) | 95% CI | mean peak moment (N m) |"
        );
    }
    let _ = writeln!(s, " RMS {error} (m) | RMS disturbed / undisturbed |");
    let cols = if effort { 12 } else { 9 };
    let _ = writeln!(s, "{}", "|---".repeat(cols) + "|");
    for l in levels {
        let ratio = match (
            l.groups.first().and_then(rms_goal_error),
            l.groups.get(1).and_then(rms_goal_error),
        ) {
            (Some(u), Some(d)) if u > 0.0 => format!("{:.3}", d / u),
            _ => "—".into(),
        };
        for g in std::iter::once(l).chain(&l.groups) {
            let _ = write!(
                s,
                "| {} | {} | {} | {} | {} | {} | {} |",
                l.level,
                g.group.name(),
                g.present,
                g.ok,
                opt(g.mean_goal_error),
                opt(g.std_goal_error),
                ci(g.std_goal_error_ci),
            );
            if effort {
                let _ = write!(
                    s,
                    " {} | {} | {} |",
                    opt(g.mean_effort),
                    ci(g.mean_effort_ci),
                    opt(g.mean_peak_moment)
                );
            }
            let r = if g.group == ShotGroup::All {
                &ratio
            } else {
                ""
            };
            let _ = writeln!(s, " {} | {r} |", opt(rms_goal_error(g)));
        }
    }
}
