//! Computing the rows of one chunk: draw, shoot, split (shots), or run its
//! sequences ([`crate::exec::sequence`]); and encoding them as the chunk's part.

use crate::exec::sequence::compute_trials;
use crate::experiment::plan::Chunk;
use crate::experiment::Experiment;
use crate::store::schema::Rows;
use crate::store::write::EncodedPart;
use crate::store::{Dataset, DatasetError};
use airgem_core::status::Status;
use std::ops::Range;

/// Compute shots `range` of level `level` (each a pure function of the
/// manifest, the level and the shot index). The shots are evaluated
/// together by the task's batch ([`crate::experiment::task::TaskModel::shoot`]),
/// which runs them in SIMD lanes where the CPU has them, with results
/// bit-identical to one shot at a time.
pub fn compute(exp: &Experiment, level: usize, range: Range<u64>) -> Rows {
    let mult = exp.manifest.levels[level];
    let n = (range.end - range.start) as usize;
    let qs: Vec<Vec<f64>> = range
        .clone()
        .map(|j| {
            let mut q = Vec::with_capacity(exp.q_star.len());
            exp.noise.draw_into(
                &exp.q_star,
                mult,
                exp.manifest.seed,
                level as u64,
                j,
                &mut q,
            );
            q
        })
        .collect();
    let mut shots = Vec::with_capacity(n);
    exp.task.shoot(&qs, &mut shots);
    let mut rows = Rows::with_capacity(exp.spec(), n, exp.gem.tangent_basis.len());
    for ((j, q), shot) in range.zip(&qs).zip(shots) {
        rows.noise.push(mult);
        rows.shot.push(j);
        for (col, v) in rows.q.iter_mut().zip(q) {
            col.push(*v);
        }
        rows.push_split(&exp.gem.split(q));
        match shot {
            Ok(s) => {
                rows.push_outcome(Some(&s));
                rows.status.push(Status::Ok);
            }
            Err(e) => {
                rows.push_outcome(None);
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
