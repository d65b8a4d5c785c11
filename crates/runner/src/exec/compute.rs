//! Computing the rows of one chunk: draw, shoot, split (shots), or run its
//! sequences ([`crate::exec::sequence`]); and encoding them as the chunk's part.

use crate::exec::sequence::compute_trials;
use crate::experiment::plan::Chunk;
use crate::experiment::Experiment;
use crate::store::schema::Rows;
use crate::store::write::EncodedPart;
use crate::store::{Dataset, DatasetError};
use airgem_core::batch::shoot_batch;
use airgem_core::status::Status;
use airgem_core::task::TaskVector;
use std::ops::Range;

/// Compute shots `range` of level `level` (each a pure function of the
/// manifest, the level and the shot index). The shots are evaluated
/// together by [`shoot_batch`], which runs them in SIMD lanes where the CPU
/// has them, with results bit-identical to one shot at a time.
pub fn compute(exp: &Experiment, level: usize, range: Range<u64>) -> Rows {
    let mult = exp.manifest.levels[level];
    let n = (range.end - range.start) as usize;
    let qs: Vec<TaskVector> = range
        .clone()
        .map(|j| {
            exp.noise
                .draw(&exp.q_star, mult, exp.manifest.seed, level as u64, j)
        })
        .collect();
    let mut shots = Vec::with_capacity(n);
    shoot_batch(&exp.cfg, &qs, &mut shots);
    let mut rows = Rows::with_capacity(n, exp.geometry.tangent_basis.len());
    for ((j, q), shot) in range.zip(&qs).zip(shots) {
        rows.noise.push(mult);
        rows.shot.push(j);
        for (col, v) in rows.q.iter_mut().zip(q.0) {
            col.push(v);
        }
        rows.push_split(&exp.geometry.split(q));
        match shot {
            Ok(s) => {
                rows.y_final.push(Some(s.y_final));
                rows.goal_error.push(Some(s.goal_error));
                rows.strike_time.push(Some(s.strike_time));
                rows.puck_speed.push(Some(s.puck_speed));
                rows.status.push(Status::Ok);
            }
            Err(e) => {
                rows.y_final.push(None);
                rows.goal_error.push(None);
                rows.strike_time.push(None);
                rows.puck_speed.push(None);
                rows.status.push(e.status());
            }
        }
    }
    rows
}

/// Chunk `c` of `exp` in `ds`, encoded with its digest: its shot rows, or
/// the trial rows of its sequences.
pub fn compute_part(
    exp: &Experiment,
    ds: &Dataset,
    c: &Chunk,
) -> Result<EncodedPart, DatasetError> {
    match (exp.manifest.sequence(), &exp.derived.sequence) {
        (Some(spec), Some(d)) => ds.encode_part(
            c,
            &compute_trials(exp, spec.trials, &d.gains[c.controller], c),
        ),
        _ => ds.encode_part(c, &compute(exp, c.level, c.shots())),
    }
}
