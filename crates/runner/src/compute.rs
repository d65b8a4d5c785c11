//! Computing the rows of one chunk: draw, shoot, split.

use crate::dataset::experiment::Experiment;
use crate::dataset::schema::Rows;
use airgem_core::goal::shoot;
use std::ops::Range;

/// Compute shots `range` of level `level` (each a pure function of the
/// manifest, the level and the shot index).
pub fn compute(exp: &Experiment, level: usize, range: Range<u64>) -> Rows {
    let mult = exp.manifest.levels[level];
    let mut rows = Rows::with_capacity((range.end - range.start) as usize);
    for j in range {
        let q = exp
            .noise
            .draw(&exp.q_star, mult, exp.manifest.seed, level as u64, j);
        let split = exp.geometry.split(&q);
        rows.noise.push(mult);
        rows.shot.push(j);
        for (col, v) in rows.q.iter_mut().zip(q.0) {
            col.push(v);
        }
        rows.normal.push(split.normal);
        rows.tangent.push(split.tangent);
        rows.linear_error.push(split.linear_error);
        match shoot(&q, &exp.cfg) {
            Ok(s) => {
                rows.y_final.push(Some(s.y_final));
                rows.goal_error.push(Some(s.goal_error));
                rows.strike_time.push(Some(s.strike_time));
                rows.puck_speed.push(Some(s.puck_speed));
                rows.status.push("ok".to_string());
            }
            Err(e) => {
                rows.y_final.push(None);
                rows.goal_error.push(None);
                rows.strike_time.push(None);
                rows.puck_speed.push(None);
                rows.status.push(e.status().to_string());
            }
        }
    }
    rows
}
