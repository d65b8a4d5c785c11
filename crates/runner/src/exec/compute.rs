//! Computing the rows of one chunk: draw, shoot, split (shots), or run its
//! sequences ([`crate::exec::sequence`]); and encoding them as the chunk's part.

use crate::exec::sequence::compute_trials;
use crate::experiment::plan::Chunk;
use crate::experiment::{Experiment, Outcome, ShotDisturbance};
use crate::store::schema::Rows;
use crate::store::write::EncodedPart;
use crate::store::{Dataset, DatasetError};
use airgem_core::error::ShotError;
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
    let (shots, disturbed) = match &exp.manifest.disturbance {
        None => {
            let mut shots = Vec::with_capacity(n);
            exp.task.shoot(&qs, &mut shots);
            (shots, None)
        }
        Some(spec) => {
            let seed = exp.manifest.seed;
            let ds: Vec<ShotDisturbance> = range
                .clone()
                .map(|j| spec.of_shot(seed, level as u64, j))
                .collect();
            let shots = shoot_grouped(exp, &qs, &ds);
            (shots, Some(ds.iter().map(|d| u32::from(d.any())).collect()))
        }
    };
    let mut rows = Rows::with_capacity(exp.spec(), n, exp.gem.tangent_basis.len());
    rows.disturbed = disturbed;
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

/// Shoot `qs` with shot `i` disturbed by `ds[i]`: the shots of each
/// distinct disturbance together through the task's batch (whose lanes are
/// bit for bit one shot at a time, so the grouping changes no result), the
/// outcomes back in shot order.
fn shoot_grouped(
    exp: &Experiment,
    qs: &[Vec<f64>],
    ds: &[ShotDisturbance],
) -> Vec<Result<Outcome, ShotError>> {
    let mut out: Vec<Option<Result<Outcome, ShotError>>> = vec![None; qs.len()];
    let mut kinds: Vec<ShotDisturbance> = Vec::new();
    for d in ds {
        if !kinds.contains(d) {
            kinds.push(*d);
        }
    }
    for kind in kinds {
        let idx: Vec<usize> = (0..qs.len()).filter(|&i| ds[i] == kind).collect();
        let group: Vec<Vec<f64>> = idx.iter().map(|&i| qs[i].clone()).collect();
        let mut shots = Vec::with_capacity(group.len());
        exp.task.shoot_disturbed(&kind, &group, &mut shots);
        for (i, s) in idx.into_iter().zip(shots) {
            out[i] = Some(s);
        }
    }
    out.into_iter()
        .map(|s| s.expect("every shot belongs to the group of its own disturbance"))
        .collect()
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
