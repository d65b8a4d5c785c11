//! The plane task against independent expectations: the reductions of the
//! impact law, the slide with rails, the exact Jacobian against
//! differences, the GEM's linear algebra, a Monte Carlo of the rest points
//! against J Sigma J^T, solving for a point, and m = 1 against the line
//! task's GEM.

#![allow(clippy::needless_range_loop)]

use airgem_core::batch::shoot_batch_of;
use airgem_core::gem::{
    hessians, jacobian, linear_goal_covariance, quadratic_goal_moments, solve_for_point, Geometry,
    Manifold, ManifoldError, NoiseMoments, SolvePointError,
};
use airgem_core::goal::{ShotConfig, TaskConfig};
use airgem_core::impact::relative_energy;
use airgem_core::slide::Rails;
use airgem_core::task::plane::{self, Plane, PlaneShot, DEFAULT_Q};
use airgem_core::task::{Line, Task, TaskVector};

mod common;
use common::SplitMix64;

fn cfg() -> TaskConfig<Plane> {
    TaskConfig::default()
}

fn with_friction(mu: f64) -> TaskConfig<Plane> {
    let mut c = cfg();
    c.problem.task.contact_friction = mu;
    c
}

fn shot(q: &[f64; 8], c: &TaskConfig<Plane>) -> PlaneShot {
    plane::shoot(q, c).unwrap_or_else(|e| panic!("{q:?}: {e}"))
}

/// Task vectors whose mallet path meets the puck at different angles of
/// the line of centres (head on to strongly oblique, on both sides).
fn points() -> Vec<[f64; 8]> {
    [
        (0.058, 0.532),
        (0.08, 0.53),
        (0.1, 0.53),
        (0.03, 0.53),
        (0.0, 0.5),
        (0.12, 0.6),
        (0.09, 0.8),
    ]
    .into_iter()
    .map(|(x, y)| {
        let mut q = DEFAULT_Q;
        q[6] = x;
        q[7] = y;
        q
    })
    .collect()
}

fn dot(a: [f64; 2], b: [f64; 2]) -> f64 {
    a[0] * b[0] + a[1] * b[1]
}

#[test]
fn the_normal_impulse_is_one_plus_e_times_the_approach_and_mu_zero_sends_the_puck_along_n() {
    let e = cfg().problem.puck.restitution;
    for q in points() {
        for mu in [0.0, 0.1, 0.5, 5.0] {
            let s = shot(&q, &with_friction(mu));
            let n = s.normal;
            let t = [-n[1], n[0]];
            let vn = dot(s.v_mallet, n);
            assert!(vn > 0.0);
            assert!((dot(s.v_puck, n) - (1.0 + e) * vn).abs() < 1e-12 * vn);
            if mu == 0.0 {
                assert!(dot(s.v_puck, t).abs() < 1e-15, "{q:?}: {:?}", s.v_puck);
                assert_eq!(s.spin, 0.0);
            }
            // The line of centres is the contact geometry: the centres are
            // r_m + r_p apart at the contact.
            let p = cfg().problem.task;
            let d = [q[6] - s.mallet[0], q[7] - s.mallet[1]];
            let dist = dot(d, d).sqrt();
            assert!(
                (dist - (p.mallet_radius + p.puck_radius)).abs() < 1e-9,
                "{dist}"
            );
        }
    }
}

#[test]
fn a_head_on_contact_gives_one_plus_e_times_v_b_for_any_friction() {
    // Put the puck exactly ahead of the mallet at a moment of its path: the
    // first contact is then (nearly) head on. The tangential part of v_B
    // relative to n is what friction acts on; for a head-on contact it is
    // ~0, and the launch is (1 + e) v_B whatever mu_c.
    let base = shot(&DEFAULT_Q, &cfg());
    // The mallet's position and velocity a little before the contact.
    let mut q = DEFAULT_Q;
    let v = base.v_mallet;
    let speed = dot(v, v).sqrt();
    let reach = 0.04815 + 0.03165;
    q[6] = base.mallet[0] + reach * v[0] / speed;
    q[7] = base.mallet[1] + reach * v[1] / speed;
    let e = 0.8;
    let launches: Vec<[f64; 2]> = [0.0, 0.3, 3.0]
        .into_iter()
        .map(|mu| shot(&q, &with_friction(mu)).v_puck)
        .collect();
    for s in [0.0, 0.3, 3.0].map(|mu| shot(&q, &with_friction(mu))) {
        let n = s.normal;
        let t = [-n[1], n[0]];
        let oblique = dot(s.v_mallet, t).abs() / dot(s.v_mallet, s.v_mallet).sqrt();
        assert!(oblique < 0.01, "not head on: {oblique}");
        for c in 0..2 {
            let want = (1.0 + e) * dot(s.v_mallet, n) * n[c];
            // The launch differs from (1 + e) v_B only by the tangential
            // part, at most |v_B . t| / 3.
            assert!((s.v_puck[c] - want).abs() <= dot(s.v_mallet, t).abs() / 3.0 + 1e-12);
        }
    }
    // With the tangential part ~0 the launches hardly depend on mu_c.
    for l in &launches[1..] {
        assert!((l[0] - launches[0][0]).abs() < 0.01 && (l[1] - launches[0][1]).abs() < 0.01);
    }
}

#[test]
fn the_launch_is_continuous_at_the_stick_slide_boundary() {
    let e = 0.8;
    for q in points() {
        let s = shot(&q, &cfg());
        let n = s.normal;
        let t = [-n[1], n[0]];
        let (vn, vt) = (dot(s.v_mallet, n), dot(s.v_mallet, t));
        // Stick when |v_t| / 3 <= mu (1 + e) v_n.
        let boundary = vt.abs() / (3.0 * (1.0 + e) * vn);
        if boundary < 1e-6 {
            continue;
        }
        let (below, above) = (
            shot(&q, &with_friction(boundary * (1.0 - 1e-9))),
            shot(&q, &with_friction(boundary * (1.0 + 1e-9))),
        );
        assert!(!below.stick && above.stick, "{q:?}");
        for c in 0..2 {
            let jump = (above.v_puck[c] - below.v_puck[c]).abs();
            assert!(
                jump < 1e-8 * dot(s.v_mallet, s.v_mallet).sqrt(),
                "{q:?}: {jump}"
            );
        }
        assert!((above.spin - below.spin).abs() < 1e-6 * (1.0 + above.spin.abs()));
    }
}

#[test]
fn the_pucks_energy_in_the_mallets_frame_never_rises() {
    let r_p = cfg().problem.task.puck_radius;
    for e in [0.0, 0.5, 0.8, 1.0] {
        for mu in [0.0, 0.05, 0.3, 2.0] {
            let mut c = with_friction(mu);
            c.problem.puck.restitution = e;
            for q in points() {
                let s = shot(&q, &c);
                let vb = s.v_mallet;
                let before = relative_energy([-vb[0], -vb[1]], 0.0, r_p);
                let rel = [s.v_puck[0] - vb[0], s.v_puck[1] - vb[1]];
                let after = relative_energy(rel, s.spin, r_p);
                assert!(
                    after <= before * (1.0 + 1e-12),
                    "e {e} mu {mu}: {before} -> {after}"
                );
            }
        }
    }
}

#[test]
fn elastic_frictionless_rails_give_the_mirror_image_of_the_straight_line() {
    let r_p = cfg().problem.task.puck_radius;
    let rails = Rails {
        x: [-0.9, 0.9],
        y_max: 3.0,
        restitution: 1.0,
        friction: 0.0,
    };
    let (xl, xr, yf) = (rails.x[0] + r_p, rails.x[1] - r_p, rails.y_max - r_p);
    let fold = |x: f64| {
        let w = xr - xl;
        let u = (x - xl).rem_euclid(2.0 * w);
        xl + if u > w { 2.0 * w - u } else { u }
    };
    let mut bounced = 0;
    for mu in [0.0, 0.4] {
        let free = with_friction(mu);
        let mut railed = free;
        railed.problem.task.rails = Some(rails);
        for q in points() {
            let a = shot(&q, &free);
            let b = shot(&q, &railed);
            let want = [
                fold(a.rest[0]),
                if a.rest[1] > yf {
                    2.0 * yf - a.rest[1]
                } else {
                    a.rest[1]
                },
            ];
            bounced += usize::from(b.bounces > 0);
            assert!(
                (b.rest[0] - want[0]).abs() < 1e-11 && (b.rest[1] - want[1]).abs() < 1e-11,
                "{q:?}: {:?} vs {want:?} ({} bounces)",
                b.rest,
                b.bounces
            );
        }
    }
    assert!(bounced >= 8, "{bounced}");
}

/// Central differences of the goal with Richardson extrapolation (error
/// O(h^4)).
fn richardson(q: &[f64; 8], c: &TaskConfig<Plane>, i: usize, h: f64) -> [f64; 2] {
    let at = |d: f64| {
        let mut p = *q;
        p[i] += d;
        shot(&p, c).rest
    };
    let (p1, m1, p2, m2) = (at(h), at(-h), at(h / 2.0), at(-h / 2.0));
    std::array::from_fn(|k| {
        let d1 = (p1[k] - m1[k]) / (2.0 * h);
        let d2 = (p2[k] - m2[k]) / h;
        (4.0 * d2 - d1) / 3.0
    })
}

#[test]
fn the_jacobian_agrees_with_central_differences() {
    for mu in [0.0, 0.3] {
        let mut c = with_friction(mu);
        c.solver.ode.rtol = 1e-13;
        c.solver.ode.atol = 1e-13;
        for q in points() {
            let j = jacobian(&q, &c).unwrap();
            // The dual solve's contact-time correction moves the value by
            // the event tolerance's order only.
            let plain = shot(&q, &c).rest;
            for k in 0..2 {
                assert!((j.value[k] - plain[k]).abs() < 1e-12 * (1.0 + plain[k].abs()));
            }
            for i in 0..8 {
                let typical = if q[i] != 0.0 { q[i].abs() } else { 0.1 };
                let d = richardson(&q, &c, i, 1e-4 * typical);
                for k in 0..2 {
                    let row: f64 = (0..8)
                        .map(|m| {
                            (j.jacobian[k][m] * if q[m] != 0.0 { q[m].abs() } else { 0.1 }).powi(2)
                        })
                        .sum::<f64>()
                        .sqrt();
                    let err = (j.jacobian[k][i] - d[k]).abs() * typical;
                    assert!(
                        err <= 1e-6 * row,
                        "mu {mu} {q:?}: d{k}/dq{i} exact {} differences {} (scaled error {err:e} of row {row:e})",
                        j.jacobian[k][i],
                        d[k]
                    );
                }
            }
        }
    }
}

#[test]
fn hessians_are_symmetric_and_their_rows_are_the_jacobians_derivatives() {
    let c = with_friction(0.3);
    let q = DEFAULT_Q;
    let h = hessians(&q, &c).unwrap();
    let j = jacobian(&q, &c).unwrap();
    assert_eq!(h.value, j.value);
    for k in 0..2 {
        for a in 0..8 {
            assert!(
                (h.jacobian[k][a] - j.jacobian[k][a]).abs()
                    <= 1e-12 * (1.0 + j.jacobian[k][a].abs())
            );
        }
    }
    // d/dq_i of the Jacobian by differences of exact Jacobians.
    for i in [2, 4, 6, 7] {
        let step = 1e-5 * q[i].abs();
        let mut p = q;
        p[i] += step;
        let mut m = q;
        m[i] -= step;
        let (jp, jm) = (jacobian(&p, &c).unwrap(), jacobian(&m, &c).unwrap());
        for k in 0..2 {
            for a in 0..8 {
                let d = (jp.jacobian[k][a] - jm.jacobian[k][a]) / (2.0 * step);
                let scale = h.hessians[k][i].iter().map(|v| v.abs()).fold(0.0, f64::max);
                assert!(
                    (h.hessians[k][i][a] - d).abs() <= 1e-5 * scale,
                    "H_{k}[{i}][{a}] = {} vs {d}",
                    h.hessians[k][i][a]
                );
            }
        }
    }
}

#[test]
fn for_a_linear_goal_p_n_is_the_row_space_projector_and_the_split_adds_up() {
    // A linear "goal" g(q) = A q: its GEM is the null space of A S.
    let a = vec![
        vec![1.0, 0.5, -2.0, 0.0, 0.3, 0.7, 1.1, -0.4],
        vec![0.2, -1.0, 0.4, 0.9, 0.0, -0.6, 0.5, 1.3],
    ];
    let q = DEFAULT_Q;
    let scales = Plane::SPEC.nominal_scales(&q, false);
    let subset: Vec<usize> = (0..8).collect();
    let g = Manifold::new(Plane::SPEC, &q, &a, &scales, &subset).unwrap();
    let js = &g.scaled_jacobian;
    // Row-space projector J^T (J J^T)^-1 J.
    let jjt = [
        [common::dot(&js[0], &js[0]), common::dot(&js[0], &js[1])],
        [common::dot(&js[1], &js[0]), common::dot(&js[1], &js[1])],
    ];
    let det = jjt[0][0] * jjt[1][1] - jjt[0][1] * jjt[1][0];
    let inv = [
        [jjt[1][1] / det, -jjt[0][1] / det],
        [-jjt[1][0] / det, jjt[0][0] / det],
    ];
    let pn = g.normal_projector();
    for r in 0..8 {
        for c in 0..8 {
            let want: f64 = (0..2)
                .map(|x| (0..2).map(|y| js[x][r] * inv[x][y] * js[y][c]).sum::<f64>())
                .sum();
            assert!((pn[r][c] - want).abs() < 1e-14, "P_N[{r}][{c}]");
        }
    }
    // The tangent basis spans the null space, orthonormally.
    assert_eq!(g.tangent_basis.len(), 6);
    for (i, b) in g.tangent_basis.iter().enumerate() {
        for row in js {
            assert!(common::dot(row, b).abs() < 1e-13 * common::dot(row, row).sqrt());
        }
        for (j, c) in g.tangent_basis.iter().enumerate() {
            assert!((common::dot(b, c) - f64::from(u8::from(i == j))).abs() < 1e-14);
        }
    }
    // Singular values: J_s v_i = sigma_i u_i, sigma_1 >= sigma_2.
    assert!(g.sensitivities[0] >= g.sensitivities[1]);
    for (i, v) in g.normal_basis.iter().enumerate() {
        for k in 0..2 {
            let jv = common::dot(&js[k], v);
            assert!((jv - g.sensitivities[i] * g.goal_directions[i][k]).abs() < 1e-13);
        }
    }
    // (k - m) V_UCM + m V_ORT = tr(Sigma_s) for a random covariance.
    let mut s = 11u64;
    let mut u = || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    for _ in 0..20 {
        let l: Vec<Vec<f64>> = (0..8).map(|_| (0..8).map(|_| u()).collect()).collect();
        let cov: Vec<Vec<f64>> = (0..8)
            .map(|i| {
                (0..8)
                    .map(|j| (0..8).map(|m| l[i][m] * l[j][m]).sum::<f64>() * scales[i] * scales[j])
                    .collect()
            })
            .collect();
        let split = g.population_ucm(&cov, 1000).unwrap();
        let tr: f64 = (0..8).map(|i| cov[i][i] / (scales[i] * scales[i])).sum();
        assert!(((6.0 * split.v_ucm + 2.0 * split.v_ort) - tr).abs() < 1e-12 * tr);
        assert!((split.dvz_baseline - 0.5 * 3.0f64.ln()).abs() < 1e-15);
    }
    // Isotropic noise in u: dV = 0 and dVz at its baseline.
    let iso: Vec<Vec<f64>> = (0..8)
        .map(|i| {
            (0..8)
                .map(|j| if i == j { scales[i] * scales[i] } else { 0.0 })
                .collect()
        })
        .collect();
    let split = g.population_ucm(&iso, 1000).unwrap();
    assert!(split.dv.abs() < 1e-14 && (split.dvz - split.dvz_baseline).abs() < 1e-14);
    // A subset as large as the goal has no tangent space and no UCM
    // split; a smaller one no normal space of rank m.
    let flat = Manifold::new(Plane::SPEC, &q, &a, &scales, &[0, 1]).unwrap();
    assert!(flat.tangent_basis.is_empty());
    assert_eq!(flat.population_ucm(&iso, 1000), None);
    assert!(matches!(
        Manifold::new(Plane::SPEC, &q, &a, &scales, &[0]),
        Err(ManifoldError::TooSmall { k: 1, m: 2 })
    ));
}

#[test]
fn for_m_1_the_manifold_is_the_line_tasks_geometry_bit_for_bit() {
    use airgem_core::gem::{gradient, hessian, quadratic_moments};
    let line = ShotConfig::default();
    let q = TaskVector([10.0, 5.0, 11.367039, 5.0, 0.7227, -1.4454, 0.4466]);
    let g = gradient(&q, &line).unwrap();
    let j = jacobian::<Line, 7, 1>(&q.0, &line).unwrap();
    assert_eq!(j.jacobian[0].map(f64::to_bits), g.grad.map(f64::to_bits));
    let scales = Line::SPEC.nominal_scales(&q.0, false);
    let s7: [f64; 7] = scales.clone().try_into().unwrap();
    for subset in [
        vec![0, 2, 6],
        (0..7).collect::<Vec<usize>>(),
        vec![1, 4],
        vec![6],
    ] {
        let comps: Vec<_> = subset
            .iter()
            .map(|&i| airgem_core::task::Component::ALL[i])
            .collect();
        let old = Geometry::new(q, g.grad, s7, &comps).unwrap();
        let new = Manifold::new(Line::SPEC, &q.0, &[g.grad.to_vec()], &scales, &subset).unwrap();
        assert_eq!(new.sensitivities[0].to_bits(), old.sensitivity.to_bits());
        assert_eq!(new.normal_basis[0], old.normal);
        assert_eq!(new.tangent_basis, old.tangent_basis);
        // Every shot's split, bit for bit, at deviations of every size.
        for (r, size) in [1e-9, 1e-4, 0.3].iter().enumerate() {
            let dq: Vec<f64> = (0..7)
                .map(|i| size * s7[i] * ((i * 7 + r * 3) as f64 * 0.77).sin())
                .collect();
            let qq = TaskVector(std::array::from_fn(|i| q.0[i] + dq[i]));
            let (o, w) = (old.split(&qq), new.split(&qq.0));
            assert_eq!(o.normal.to_bits(), w.normal.to_bits());
            assert_eq!(w.normal_coordinates, vec![o.normal]);
            assert_eq!(o.tangent.to_bits(), w.tangent.to_bits());
            assert_eq!(o.tangent_vector, w.tangent_vector);
            assert_eq!(o.tangent_coordinates, w.tangent_coordinates);
            assert_eq!(w.linear_errors, vec![o.linear_error]);
        }
        // The population split, every number.
        let mut cov = [[0.0; 7]; 7];
        for (i, row) in cov.iter_mut().enumerate() {
            for (k, v) in row.iter_mut().enumerate() {
                *v = 1e-4 * s7[i] * s7[k] * if i == k { 1.0 + 0.1 * i as f64 } else { 0.05 };
            }
        }
        let covv: Vec<Vec<f64>> = cov.iter().map(|r| r.to_vec()).collect();
        let (a, b) = match (
            old.population_ucm(&cov, 500),
            new.population_ucm(&covv, 500),
        ) {
            (Some(a), Some(b)) => (a, b),
            (None, None) if subset.len() == 1 => continue,
            (a, b) => panic!("{subset:?}: {a:?} against {b:?}"),
        };
        for (x, y) in [
            (a.v_ucm, b.v_ucm),
            (a.v_ort, b.v_ort),
            (a.v_tot, b.v_tot),
            (a.dv, b.dv),
            (a.dvz, b.dvz),
            (a.dvz_baseline, b.dvz_baseline),
            (a.dv_sd, b.dv_sd),
        ] {
            assert_eq!(x.to_bits(), y.to_bits(), "{subset:?}: {x} vs {y}");
        }
        // The linear prediction and the quadratic moments.
        let lin = new.linear_goal_covariance(&covv)[0][0];
        let want = airgem_core::gem::moments::linear_variance(&g.grad, &cov);
        assert!((lin - want).abs() <= 1e-15 * want);
    }
    let h = hessian(&q, &line).unwrap();
    let mut l = [[0.0; 7]; 7];
    for (i, row) in l.iter_mut().enumerate() {
        row[i] = 1e-3 * s7[i];
    }
    let noise = NoiseMoments::gaussian(l);
    let one = quadratic_moments(&h.grad, &h.hessian, &noise);
    let vec = quadratic_goal_moments(&[h.grad], &[h.hessian], &noise);
    assert_eq!(vec.covariance[0][0].to_bits(), one.variance.to_bits());
    assert_eq!(vec.mean_shift[0].to_bits(), one.mean_shift.to_bits());
}

#[test]
fn at_small_noise_the_rest_points_covariance_is_j_sigma_j_transpose() {
    // Independent Gaussian noise of 1e-4 relative on every component: the
    // Monte Carlo covariance of 6000 rest points against J Sigma J^T, each
    // entry within 4 of its standard errors (sqrt((C_kk C_ll + C_kl^2) /
    // (N - 1)) for Gaussian outcomes), and the quadratic model's
    // correction far below that.
    let c = with_friction(0.2);
    let q = DEFAULT_Q;
    let sd: Vec<f64> = Plane::SPEC
        .nominal_scales(&q, false)
        .iter()
        .map(|s| 1e-4 * s)
        .collect();
    let mut rng = SplitMix64(2026);
    let n = 6000;
    let qs: Vec<[f64; 8]> = (0..n)
        .map(|_| std::array::from_fn(|i| q[i] + sd[i] * rng.normal()))
        .collect();
    let mut out = Vec::new();
    shoot_batch_of(&c, &qs, &mut out);
    let rests: Vec<[f64; 2]> = out.iter().map(|r| r.as_ref().unwrap().rest).collect();
    let mean: [f64; 2] =
        std::array::from_fn(|k| rests.iter().map(|r| r[k]).sum::<f64>() / n as f64);
    let mc: [[f64; 2]; 2] = std::array::from_fn(|k| {
        std::array::from_fn(|l| {
            rests
                .iter()
                .map(|r| (r[k] - mean[k]) * (r[l] - mean[l]))
                .sum::<f64>()
                / (n - 1) as f64
        })
    });
    let mut cov = [[0.0; 8]; 8];
    for i in 0..8 {
        cov[i][i] = sd[i] * sd[i];
    }
    let h = hessians(&q, &c).unwrap();
    let lin = linear_goal_covariance(&h.jacobian, &cov);
    let mut factor = [[0.0; 8]; 8];
    for i in 0..8 {
        factor[i][i] = sd[i];
    }
    let quad = quadratic_goal_moments(&h.jacobian, &h.hessians, &NoiseMoments::gaussian(factor));
    for k in 0..2 {
        for l in 0..2 {
            let se = ((lin[k][k] * lin[l][l] + lin[k][l] * lin[k][l]) / (n - 1) as f64).sqrt();
            assert!(
                (mc[k][l] - lin[k][l]).abs() < 4.0 * se,
                "C[{k}][{l}]: MC {} vs J S J^T {} (se {se:e})",
                mc[k][l],
                lin[k][l]
            );
            assert!((quad.covariance[k][l] - lin[k][l]).abs() < 0.01 * se);
        }
    }
    // The two goal components are strongly correlated here: the test would
    // not pass with the off-diagonal left out.
    assert!(lin[0][1].abs() > 0.3 * (lin[0][0] * lin[1][1]).sqrt());
}

#[test]
fn solving_for_a_point_reaches_it_and_an_unreachable_one_names_the_closest() {
    let c = cfg();
    let target = [1.5, 5.0];
    let s = solve_for_point(&DEFAULT_Q, &c, &target, &[2, 4], 1e-9).unwrap();
    let r = shot(&s.q_star, &c).rest;
    let miss = ((r[0] - target[0]).powi(2) + (r[1] - target[1]).powi(2)).sqrt();
    assert!(miss <= 1e-9, "{miss}");
    for k in 0..2 {
        assert!((r[k] - s.value[k]).abs() < 1e-12 * (1.0 + r[k].abs()));
    }
    for i in [0, 1, 3, 5, 6, 7] {
        assert_eq!(s.q_star[i], DEFAULT_Q[i]);
    }
    // 40 m away is beyond the arm's strength at these stiffnesses.
    let e = solve_for_point(&DEFAULT_Q, &c, &[0.0, 40.0], &[6, 7], 1e-9).unwrap_err();
    let msg = e.to_string();
    assert!(matches!(e, SolvePointError::Unreachable(_)), "{msg}");
    assert!(
        msg.contains("closest point found") && msg.contains("x_p0 = ") && !msg.contains('\n'),
        "{msg}"
    );
}

/// As the line task's (tests/gem.rs, `assert_same_value`): the dual
/// solve's real part is the scalar shot's up to rounding (the dual contact
/// time is Newton-refined, and dual arithmetic rounds differently), within
/// 1e-12 relative; not bit for bit.
#[test]
fn the_dual_paths_value_is_the_scalar_shots_rest_point_up_to_rounding() {
    let mut railed = with_friction(0.3);
    railed.problem.task.rails = Some(Rails {
        x: [-0.5, 0.5],
        y_max: 2.5,
        restitution: 0.9,
        friction: 0.1,
    });
    let mut worst = 0.0f64;
    for c in [cfg(), with_friction(0.05), with_friction(1.0), railed] {
        for q in points() {
            let rest = shot(&q, &c).rest;
            let j = jacobian(&q, &c).unwrap();
            let h = hessians(&q, &c).unwrap();
            for k in 0..2 {
                for v in [j.value[k], h.value[k]] {
                    let rel = (v - rest[k]).abs() / rest[k].abs().max(1.0);
                    assert!(rel <= 1e-12, "{q:?}: dual {v} vs scalar {}", rest[k]);
                    worst = worst.max(rel);
                }
            }
        }
    }
    println!("worst relative difference {worst:.1e}");
}

#[test]
fn a_mallet_path_that_never_reaches_the_puck_is_no_strike() {
    for (x, y) in [(1.5, 1.5), (0.5, 0.1), (-0.3, 0.2)] {
        let mut q = DEFAULT_Q;
        q[6] = x;
        q[7] = y;
        let e = plane::shoot(&q, &cfg()).unwrap_err();
        assert_eq!(e.status().to_string(), "no_strike", "({x}, {y}): {e}");
    }
}

/// The complete O(eps^4) covariance's off-diagonal against its diagonal by
/// polarisation: the expansion of x_final + y_final is the sum of the two
/// components' (every derivative is linear in the goal), and the
/// one-component complete variance of that sum, which tests/gem.rs and
/// stats_moments.rs check against closed forms and Monte Carlo, must be
/// C_xx + C_yy + 2 C_xy, with the noise's own skewness and kurtosis terms.
#[test]
fn the_complete_covariance_is_the_one_component_variance_by_polarisation() {
    use airgem_core::gem::{complete_goal_moments, expand_goal};
    let c = with_friction(0.3);
    let q = DEFAULT_Q;
    let scales = Plane::SPEC.nominal_scales(&q, false);
    let mut factor = [[0.0; 8]; 8];
    for i in 0..8 {
        factor[i][i] = 1e-3 * scales[i];
    }
    // A correlated pair and skewed, heavy- and light-tailed sources.
    factor[6][2] = 0.5e-3 * scales[6];
    let mut noise = NoiseMoments::gaussian(factor);
    noise.skewness = [0.8, 0.0, -0.5, 0.3, 0.0, 0.6, 1.1, -0.9];
    noise.excess_kurtosis = [1.5, -1.2, 0.0, 2.0, 0.4, -0.6, 3.0, 1.0];
    let exps = expand_goal(&q, &c, &noise).unwrap();
    let g = shot(&q, &c).rest;
    let vec = complete_goal_moments(&exps, &g);
    let mut sum = exps[0].clone();
    sum.value += exps[1].value;
    for i in 0..8 {
        sum.grad[i] += exps[1].grad[i];
        for j in 0..8 {
            sum.hessian[i][j] += exps[1].hessian[i][j];
            for m in 0..8 {
                sum.third[m][i][j] += exps[1].third[m][i][j];
                sum.fourth[m][i][j] += exps[1].fourth[m][i][j];
            }
        }
    }
    let var_sum = sum.moments(g[0] + g[1]).moments.variance;
    let c = vec.covariance;
    let polar = c[0][0] + c[1][1] + 2.0 * c[0][1];
    assert!(
        (var_sum - polar).abs() <= 1e-12 * var_sum.abs(),
        "Var(x + y) {var_sum} vs C_xx + C_yy + 2 C_xy {polar}"
    );
    assert_eq!(c[0][1].to_bits(), c[1][0].to_bits());
    // The diagonal and the mean shifts are the one-component predictions.
    for k in 0..2 {
        let one = exps[k].moments(g[k]).moments;
        assert_eq!(c[k][k].to_bits(), one.variance.to_bits());
        assert_eq!(vec.mean_shift[k].to_bits(), one.mean_shift.to_bits());
    }
    // The cross terms matter here: the pair is far from uncorrelated.
    assert!(c[0][1].abs() > 0.1 * (c[0][0] * c[1][1]).sqrt());
}
