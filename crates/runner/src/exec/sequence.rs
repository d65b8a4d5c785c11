//! Closed-loop trial sequences: computing the rows of one chunk of whole
//! sequences of a sequence experiment.
//!
//! In the scaled coordinates of the GEM subset, d = S⁻¹(q − q*), with the
//! scaled Jacobian J_s = Σ_i σ_i u_i v_iᵀ (m x k; the sensitivities σ_i,
//! the normal basis v_i and the goal directions u_i of the GEM) and
//! P_T = I − Σ_i v_i v_iᵀ, each sequence starts at x_0 = 0 and trial k
//! executes q_k = q* + S(x_k + η_k), η_k the execution noise (none unless
//! the manifest gives `execution_noise`). Its goal error e_k = g(q_k) − y_T
//! (m components) comes from the real goal function, and the controller
//! applies
//!
//! u_k = −Σ_i γ_P,i v_i (u_iᵀ e_k)/σ_i − γ_T P_T d_k,
//!
//! d_k = S⁻¹(q_k − q*) the executed deviation, γ_P,i the gain along v_i
//! ([`ControllerGains::direction_gains`]: γ_P for every direction under
//! `gem`, so the normal part is −γ_P J_s⁺ e_k with J_s⁺ = V Σ⁻¹ Uᵀ). For the
//! line task (m = 1: u_1 = 1, v_1 = n = g_s/|g_s|, σ_1 = |g_s|) this is
//! u_k = −γ_P (e_k/|g_s|) n − γ_T P_T d_k, computed with the same
//! operations in the same order ([`correction`]). After a failed shot there
//! is no goal error and u_k = 0. The next trial plans
//! x_{k+1} = x_k + u_k + w_k, w_k the process noise at the level, scaled.
//! The noises of trial k come from [`trial_rng`] streams keyed by (seed,
//! level, sequence, trial) alone, so every row is a pure function of the
//! manifest and its indices, and every controller sees the same noise.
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
use airgem_core::gem::Manifold;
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

/// The correction u over the subset (scaled) after an ok trial with goal
/// error `e` (m components, the goal's units) and executed tangent part
/// `tangent` = P_T d (k): u = −Σ_i γ_i v_i (u_iᵀ e)/σ_i − γ_T P_T d, with
/// `normal_gains` γ_1..γ_m and `tangent_gain` γ_T. Sums run in the order of
/// the normal basis, each started from its first term, so for m = 1, where
/// u_1 = 1, every number is the line law's −γ_P (e/|g_s|) n − γ_T P_T d,
/// bit for bit.
pub(crate) fn correction(
    gem: &Manifold,
    normal_gains: &[f64],
    tangent_gain: f64,
    e: &[f64],
    tangent: &[f64],
) -> Vec<f64> {
    // (γ_i u_iᵀe)/σ_i per normal direction: the coordinate v_i·d the
    // linearised goal error implies, times the gain.
    let along: Vec<f64> = gem
        .goal_directions
        .iter()
        .zip(&gem.sensitivities)
        .zip(normal_gains)
        .map(|((u, sigma), gain)| {
            let ue = u
                .iter()
                .zip(e)
                .map(|(a, b)| a * b)
                .reduce(|a, b| a + b)
                .unwrap_or(0.0);
            gain * ue / sigma
        })
        .collect();
    tangent
        .iter()
        .enumerate()
        .map(|(j, tv)| {
            let normal = gem
                .normal_basis
                .iter()
                .zip(&along)
                .map(|(v, a)| -a * v[j])
                .reduce(|a, b| a + b)
                .unwrap_or(0.0);
            normal - tangent_gain * tv
        })
        .collect()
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
    let geo = &exp.gem;
    let spec = exp.spec();
    let m = geo.m();
    let (gp, gt) = (gains.direction_gains(m), gains.tangent_gain);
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
                    correction(geo, &gp, gt, &sh.goal_error[..m], &split.tangent_vector)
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

#[cfg(test)]
mod tests {
    use super::*;
    use airgem_core::task::{Line, Task};

    /// A deterministic stream of numbers in (−1, 1) (xorshift64*).
    struct Numbers(u64);
    impl Numbers {
        fn next(&mut self) -> f64 {
            self.0 ^= self.0 >> 12;
            self.0 ^= self.0 << 25;
            self.0 ^= self.0 >> 27;
            let x = self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11;
            2.0 * (x as f64 / (1u64 << 53) as f64) - 1.0
        }
    }

    #[test]
    fn for_one_goal_component_the_correction_is_the_line_law_bit_for_bit() {
        let mut r = Numbers(0x9e37_79b9_7f4a_7c15);
        let q = airgem_core::task::TaskVector::TABLE3.0.to_vec();
        for case in 0..200 {
            // A line-task GEM over a subset of 1 to 7 components, with a
            // random gradient and random scales.
            let k = 1 + case % 7;
            let subset: Vec<usize> = (0..7).filter(|i| (i + case) % 7 < k).collect();
            let grad: Vec<f64> = (0..7).map(|_| 3.0 * r.next()).collect();
            let scales: Vec<f64> = (0..7).map(|_| 0.1 + r.next().abs()).collect();
            let gem = Manifold::new(Line::SPEC, &q, &[grad], &scales, &subset).unwrap();
            let (n, g) = (&gem.normal_basis[0], gem.sensitivities[0]);
            let (gp, gt) = (2.0 * r.next().abs(), 2.0 * r.next().abs());
            let e = 1e-3 * r.next();
            let tangent: Vec<f64> = (0..k).map(|_| 1e-2 * r.next()).collect();
            // The law as the line task computed it before m-D goals.
            let along = gp * e / g;
            let old: Vec<f64> = n
                .iter()
                .zip(&tangent)
                .map(|(n, tv)| -along * n - gt * tv)
                .collect();
            let new = correction(&gem, &[gp], gt, &[e], &tangent);
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&new), bits(&old), "case {case}");
        }
    }

    #[test]
    fn for_two_goal_components_the_normal_part_is_the_pseudo_inverse() {
        // J_s (2 x 4) with J_s⁺ e computed independently: J_sᵀ (J_s J_sᵀ)⁻¹ e.
        let spec = airgem_core::task::plane::Plane::SPEC;
        let q = airgem_core::task::plane::Plane::default_q();
        let jac = vec![
            vec![1.0, 0.2, -0.7, 0.0, 0.3, 0.0, 0.5, 0.1],
            vec![-0.4, 0.0, 0.9, 0.0, 0.6, 0.0, 0.2, -1.3],
        ];
        let scales = vec![0.5, 1.0, 2.0, 1.0, 0.25, 1.0, 1.5, 0.8];
        let subset = [0, 2, 4, 7];
        let gem = Manifold::new(spec, &q, &jac, &scales, &subset).unwrap();
        let js: Vec<Vec<f64>> = jac
            .iter()
            .map(|row| subset.iter().map(|&i| scales[i] * row[i]).collect())
            .collect();
        let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
        let (a, b, c) = (
            dot(&js[0], &js[0]),
            dot(&js[0], &js[1]),
            dot(&js[1], &js[1]),
        );
        let det = a * c - b * b;
        let e = [2e-3, -5e-4];
        let y = [(c * e[0] - b * e[1]) / det, (a * e[1] - b * e[0]) / det];
        let pinv: Vec<f64> = (0..4).map(|j| js[0][j] * y[0] + js[1][j] * y[1]).collect();
        let tangent = [0.01, -0.02, 0.005, 0.03];
        let (gp, gt) = (0.5, 0.2);
        let u = correction(&gem, &[gp, gp], gt, &e, &tangent);
        for j in 0..4 {
            let want = -gp * pinv[j] - gt * tangent[j];
            assert!((u[j] - want).abs() < 1e-14, "{j}: {} vs {want}", u[j]);
        }
        // Per-direction gains: only direction 2's share of e is corrected
        // when γ_1 = 0, and then J_s u = −γ_2 u_2 (u_2ᵀe).
        let u = correction(&gem, &[0.0, 1.0], 0.0, &e, &[0.0; 4]);
        let u2 = &gem.goal_directions[1];
        let ue = dot(u2, &e);
        for (row, u2i) in js.iter().zip(u2) {
            assert!((dot(row, &u) + u2i * ue).abs() < 1e-15);
        }
    }
}
