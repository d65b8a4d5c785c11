//! Closed-loop trial sequences: computing the rows of one chunk of whole
//! sequences of a sequence experiment.
//!
//! In the scaled coordinates of the GEM subset, d = S⁻¹(q − q*), with
//! g_s = S∇f(q*), n = g_s/|g_s| and P_T = I − nnᵀ, each sequence starts at
//! x_0 = 0 and trial k executes q_k = q* + S(x_k + η_k), η_k the execution
//! noise (none unless the manifest gives `execution_noise`). Its goal error
//! e_k = f(q_k) − y_T comes from the real goal function, and the controller
//! applies u_k = −γ_P (e_k/|g_s|) n − γ_T P_T d_k, d_k = S⁻¹(q_k − q*) the
//! executed deviation; after a failed shot there is no goal error and
//! u_k = 0. The next trial plans x_{k+1} = x_k + u_k + w_k, w_k the process
//! noise at the level, scaled. The noises of trial k come from
//! [`trial_rng`] streams keyed by (seed, level, sequence, trial) alone, so
//! every row is a pure function of the manifest and its indices, and every
//! controller sees the same noise.
//!
//! The sequences of a chunk advance together: trial k of every sequence is
//! shot in one batch of the task (SIMD lanes where the CPU has them, with
//! results bit-identical to one shot at a time), then each sequence takes
//! its correction.

use crate::experiment::derived::ControllerGains;
use crate::experiment::plan::Chunk;
use crate::experiment::task::TaskNoise;
use crate::experiment::Experiment;
use crate::store::schema::TrialRows;
use airgem_core::status::Status;
use airgem_sampler::{trial_rng, TrialNoise};

/// A noise draw of trial `trial` of `sequence`, scaled over the subset:
/// S⁻¹(draw − q*) restricted to the subset's components.
fn scaled_draw(
    exp: &Experiment,
    model: &TaskNoise,
    c: &Chunk,
    sequence: u64,
    trial: u64,
    noise: TrialNoise,
) -> Vec<f64> {
    let mult = exp.manifest.levels[c.level];
    let mut rng = trial_rng(exp.manifest.seed, c.level as u64, sequence, trial, noise);
    let q = model.draw_from(&exp.q_star, mult, &mut rng);
    exp.gem.scaled_deviation(&q)
}

/// The task vector that plans deviation `x` (scaled, over the subset).
fn planned(exp: &Experiment, x: &[f64]) -> Vec<f64> {
    let geo = &exp.gem;
    let mut q = exp.q_star.clone();
    for (&c, xi) in geo.subset.iter().zip(x) {
        q[c] += geo.scales[c] * xi;
    }
    q
}

/// The rows of chunk `c` of a sequence experiment of `trials` trials per
/// sequence: its sequences, trial by trial, under the controller with
/// `gains` (controller `c.controller`) at level `c.level`.
pub fn compute_trials(
    exp: &Experiment,
    trials: u64,
    gains: &ControllerGains,
    c: &Chunk,
) -> TrialRows {
    let (gp, gt) = (gains.normal_gain, gains.tangent_gain);
    let geo = &exp.gem;
    let spec = exp.spec();
    // The controllers act along the one normal of a goal of m = 1 (the
    // manifest refuses a sequence of any other task).
    let (normal, sensitivity) = (&geo.normal_basis[0], geo.sensitivities[0]);
    let k = geo.subset.len();
    let n_seq = c.len() as usize;
    // Sequence-major rows: row of (sequence i, trial t) is i·trials + t.
    let mut rows = TrialRows::with_capacity(spec, n_seq * trials as usize, geo.tangent_basis.len());
    let mut per_seq: Vec<TrialRows> = (0..n_seq)
        .map(|_| TrialRows::with_capacity(spec, trials as usize, geo.tangent_basis.len()))
        .collect();
    let mut x = vec![vec![0.0; k]; n_seq];
    let mut qs: Vec<Vec<f64>> = Vec::with_capacity(n_seq);
    let mut shots = Vec::with_capacity(n_seq);
    for t in 0..trials {
        qs.clear();
        for (i, xi) in x.iter().enumerate() {
            let s = c.start + i as u64;
            let mut d = xi.clone();
            if let Some(model) = &exp.execution {
                let eta = scaled_draw(exp, model, c, s, t, TrialNoise::Execution);
                d.iter_mut().zip(eta).for_each(|(a, b)| *a += b);
            }
            qs.push(planned(exp, &d));
        }
        shots.clear();
        exp.task.shoot(&qs, &mut shots);
        for (i, (q, shot)) in qs.iter().zip(&shots).enumerate() {
            let s = c.start + i as u64;
            let split = geo.split(q);
            let r = &mut per_seq[i];
            r.sequence.push(s);
            r.trial.push(t);
            for (col, v) in r.q.iter_mut().zip(q) {
                col.push(*v);
            }
            // The correction: from the observed goal error and the executed
            // tangent deviation; none after a failed shot.
            let u: Vec<f64> = match shot {
                Ok(sh) => {
                    r.push_outcome(Some(sh));
                    r.status.push(Status::Ok);
                    let along = gp * sh.goal_error[0] / sensitivity;
                    normal
                        .iter()
                        .zip(&split.tangent_vector)
                        .map(|(n, tv)| -along * n - gt * tv)
                        .collect()
                }
                Err(e) => {
                    r.push_outcome(None);
                    r.status.push(e.status());
                    vec![0.0; k]
                }
            };
            r.push_split(&split);
            r.correction
                .push(u.iter().map(|v| v * v).sum::<f64>().sqrt());
            if t + 1 < trials {
                let w = scaled_draw(exp, &exp.noise, c, s, t, TrialNoise::Process);
                for ((xj, uj), wj) in x[i].iter_mut().zip(&u).zip(w) {
                    *xj += uj + wj;
                }
            }
        }
    }
    for r in per_seq {
        rows.append(r);
    }
    rows
}
