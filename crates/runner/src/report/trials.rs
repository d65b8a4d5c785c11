//! The report of a sequence experiment of any task: the trial summary of
//! every controller and level (computed from the verified trial parts, as
//! `airgem summarize` does), sequence 0 of each controller at the chosen
//! level read from its first part, four figures and their text.
//!
//! Coverage counts whole sequences (controllers × levels × sequences
//! planned); parts are read in plan order, so the same content gives
//! byte-identical files however the run was sharded or threaded.

use super::plot::{Rgb, C_BLUE, C_GREEN, C_ORANGE, C_PURPLE, C_SKY, MANY};
use super::section_trials::{self, Sequence0};
use super::text_trials;
use super::trials_run::TrialRun;
use super::{At, Canvas, Drawn, ReportError};
use crate::analysis::trial_summary::TrialSummary;
use crate::experiment::record::vector7;
use crate::store::schema::TrialRows;
use crate::store::Dataset;

/// The colour of controller `i` (Okabe-Ito first, then Tol's muted),
/// never the vermillion of the linear theory's stationary values (red
/// crosses in `trials_correction`).
pub(crate) fn controller_colour(i: usize) -> Rgb {
    const FIRST: [Rgb; 5] = [C_BLUE, C_ORANGE, C_GREEN, C_PURPLE, C_SKY];
    FIRST
        .get(i)
        .copied()
        .unwrap_or_else(|| MANY[(i - FIRST.len()) % MANY.len()])
}

/// Sequence 0 of `controller` at `level`: the first `trials` rows of its
/// first part whose sequence index is 0, or `None` when that part is not on
/// disk.
fn sequence0(
    ds: &Dataset,
    controller: usize,
    level: usize,
    trials: u64,
) -> Result<Option<Sequence0>, ReportError> {
    let chunk = ds.plan().chunk_of(controller, level, 0);
    let Some(rows) = ds.read_present_part::<TrialRows>(&chunk)? else {
        return Ok(None);
    };
    let mut idx: Vec<usize> = (0..rows.len()).filter(|&i| rows.sequence[i] == 0).collect();
    idx.sort_by_key(|&i| rows.trial[i]);
    idx.truncate(trials as usize);
    let pick = |c: &Vec<f64>| idx.iter().map(|&i| c[i]).collect::<Vec<f64>>();
    let line = rows.spec.m() == 1;
    // A goal of one component has one normal coordinate, δ_P (`normal`);
    // of m > 1, n1 .. nm, and each component's error and the distance.
    let normals = if line {
        vec![pick(&rows.normal)]
    } else {
        rows.normal_coords.iter().map(pick).collect()
    };
    let errors = if line {
        Vec::new()
    } else {
        rows.goal_error_parts
            .iter()
            .chain(std::iter::once(&rows.goal_error))
            .map(|c| idx.iter().map(|&i| c[i]).collect())
            .collect()
    };
    Ok(Some(Sequence0 {
        trial: idx.iter().map(|&i| rows.trial[i]).collect(),
        normals,
        tangents: rows.tangent_coords.iter().map(pick).collect(),
        errors,
        q: if line {
            idx.iter().map(|&i| vector7(&rows.q_at(i))).collect()
        } else {
            Vec::new()
        },
        ok: idx.iter().map(|&i| rows.status[i].is_ok()).collect(),
    }))
}

/// The sections of a sequence experiment's report, at `at.level`: its
/// figures and its document.
pub(super) fn report_trials(
    at: &At,
    run: &TrialRun,
    summary: &[TrialSummary],
) -> Result<Drawn, ReportError> {
    let (ds, level) = (at.ds, at.level);
    let at_level: Vec<&TrialSummary> = summary
        .iter()
        .filter(|s| s.level as usize == level)
        .collect();
    let first = at_level
        .iter()
        .map(|s| sequence0(ds, s.controller, level, s.trials))
        .collect::<Result<Vec<_>, _>>()?;
    let (fig_dir, banner) = at.canvas()?;
    let canvas = Canvas {
        out: ds.layout().root(),
        dir: &fig_dir,
        banner,
    };
    let noise = run.levels[level];
    let level_label = &at.level_label;
    let lv = section_trials::Level {
        run,
        noise,
        label: level_label,
        rows: &at_level,
        first: &first,
    };
    let drawn = section_trials::figures(&canvas, &lv)?;
    let blocks = text_trials::blocks(
        run,
        summary,
        &text_trials::Drawn {
            title: &at.title,
            coverage: at.coverage,
            level,
            level_label,
            figures: &drawn.figures,
            skipped: &drawn.skipped,
        },
    );
    Ok(Drawn {
        blocks,
        figures: drawn.figures,
        skipped: drawn.skipped,
    })
}
