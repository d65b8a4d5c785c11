//! The batched integrator gives the bits of the one-shot path, for every
//! lane layout this CPU has.

use airgem_core::batch::{shoot_batch, shoot_batch_width, Width};
use airgem_core::error::ShotError;
use airgem_core::goal::{shoot, Shot, ShotConfig};
use airgem_core::task::TaskVector;

mod common;
use common::SplitMix64;

/// q* of experiments/sweep.json (kappa_a solved for y_final = 7 m).
const Q_STAR: [f64; 7] = [10.0, 5.0, 11.367039, 5.0, 0.7227, -1.4454, 0.4466];

/// A chunk of 600 shots: relative Gaussian noise from 1e-6 to 0.3 on all
/// components (some of the widest miss the puck, strike late or are
/// invalid), plus hand-made failures of every kind.
fn chunk() -> Vec<TaskVector> {
    let mut rng = SplitMix64(0x00C0_FFEE);
    let mut qs: Vec<TaskVector> = (0..580)
        .map(|i| {
            let sigma = 10f64.powf(-6.0 + 5.5 * (i % 12) as f64 / 11.0);
            let mut q = Q_STAR;
            for v in q.iter_mut() {
                *v *= 1.0 + sigma * rng.normal();
            }
            TaskVector(q)
        })
        .collect();
    let mut odd = |f: &dyn Fn(&mut [f64; 7])| {
        let mut q = Q_STAR;
        f(&mut q);
        qs.insert(qs.len() / 2, TaskVector(q));
    };
    odd(&|q| q[5] = -3.0); // never reaches the puck
    odd(&|q| q[6] = -1.0); // invalid input
    odd(&|q| q[0] = f64::NAN); // invalid input
    odd(&|q| q[2] = f64::MAX); // diverges at t = 0
    odd(&|q| {
        q[0] = 0.0;
        q[2] = 0.0;
    }); // no stiffness: no strike
    odd(&|q| q[6] = 1.99); // nearly full reach
    odd(&|q| q[0] = 1e6); // stiff
    odd(&|q| {
        q[4] = 40.0;
        q[1] = 0.0;
        q[3] = 0.0;
    }); // spins up: large angles, sincos fallback lanes
    qs
}

/// Every bit of a result.
fn bits(r: &Result<Shot, ShotError>) -> String {
    match r {
        Ok(s) => format!(
            "{:x} {:x} {:x} {:x} {:x} {:x} {:x} {} {}",
            s.y_final.to_bits(),
            s.goal_error.to_bits(),
            s.strike_time.to_bits(),
            s.beta.to_bits(),
            s.v_mallet[0].to_bits(),
            s.v_mallet[1].to_bits(),
            s.puck_speed.to_bits(),
            s.rhs_evals,
            s.steps
        ),
        Err(e) => format!("{e:?}"),
    }
}

fn configs() -> Vec<(&'static str, ShotConfig)> {
    let mut short = ShotConfig::default();
    short.problem.horizon = 0.15;
    let mut tight = ShotConfig::default();
    tight.solver.ode.rtol = 1e-12;
    tight.solver.ode.atol = 1e-12;
    let mut budget = ShotConfig::default();
    budget.solver.ode.max_steps = 9;
    // th1 - th2 starts at 41 pi, beyond the own sine's range: every lane
    // takes the platform fallback.
    let mut far = ShotConfig::default();
    far.problem.initial = [41.0 * std::f64::consts::PI, 0.0, 0.0, 0.0];
    let mut stepped = ShotConfig::default();
    stepped.solver.ode.h_init = Some(1e-3);
    stepped.solver.ode.h_max = 0.01;
    vec![
        ("default", ShotConfig::default()),
        ("horizon 0.15 s", short),
        ("rtol 1e-12", tight),
        ("max_steps 9", budget),
        ("h_init, h_max", stepped),
        ("initial d = 41 pi", far),
    ]
}

#[test]
fn every_width_gives_the_bits_of_shoot() {
    let qs = chunk();
    let widths = Width::available();
    eprintln!(
        "lane layouts on this CPU: {:?}",
        widths.iter().map(|w| w.name()).collect::<Vec<_>>()
    );
    for (name, cfg) in configs() {
        let one: Vec<String> = qs.iter().map(|q| bits(&shoot(q, &cfg))).collect();
        let mut statuses = std::collections::BTreeMap::new();
        for r in qs.iter().map(|q| shoot(q, &cfg)) {
            *statuses
                .entry(r.map_or_else(|e| e.status().as_str(), |_| "ok"))
                .or_insert(0) += 1;
        }
        eprintln!("{name}: {statuses:?}");
        for &w in &widths {
            let mut out = Vec::new();
            shoot_batch_width(&cfg, &qs, &mut out, w);
            assert_eq!(out.len(), qs.len());
            for (i, r) in out.iter().enumerate() {
                assert_eq!(
                    bits(r),
                    one[i],
                    "{name}, {}: shot {i} ({:?})",
                    w.name(),
                    qs[i]
                );
            }
        }
        // The default entry point appends after what is already there.
        let mut out = vec![Err(ShotError::Diverged { t: -1.0 })];
        shoot_batch(&cfg, &qs, &mut out);
        assert_eq!(out.len(), qs.len() + 1);
        assert!(out[1..].iter().zip(&one).all(|(r, b)| bits(r) == *b));
    }
}

#[test]
fn the_portable_layout_runs_everywhere_and_best_is_available() {
    // Portable x 2 is plain Rust (SSE2 on x86-64, NEON on aarch64): every
    // CPU runs it, so the bit-identity test above always covers it, and it
    // is what `best` picks off x86-64.
    assert!(Width::Portable2.is_available());
    assert!(Width::best().is_available());
    #[cfg(not(target_arch = "x86_64"))]
    assert_eq!(Width::best(), Width::Portable2);
    let names: std::collections::BTreeSet<&str> = Width::ALL.iter().map(|w| w.name()).collect();
    assert_eq!(names.len(), Width::ALL.len());
    assert!(Width::ALL.windows(2).all(|p| p[0].lanes() <= p[1].lanes()));
}

#[test]
fn results_do_not_depend_on_the_neighbours() {
    // The same shots in reverse order, and each shot alone, on the widest
    // layout: the same bits as in order.
    let qs = chunk();
    let cfg = ShotConfig::default();
    let w = *Width::available().last().unwrap();
    let mut fwd = Vec::new();
    shoot_batch_width(&cfg, &qs, &mut fwd, w);
    let rev_qs: Vec<TaskVector> = qs.iter().rev().copied().collect();
    let mut rev = Vec::new();
    shoot_batch_width(&cfg, &rev_qs, &mut rev, w);
    for (i, r) in rev.iter().rev().enumerate() {
        assert_eq!(bits(r), bits(&fwd[i]), "shot {i}");
    }
    for (i, q) in qs.iter().enumerate().step_by(37) {
        let mut alone = Vec::new();
        shoot_batch_width(&cfg, std::slice::from_ref(q), &mut alone, w);
        assert_eq!(bits(&alone[0]), bits(&fwd[i]), "shot {i} alone");
    }
}

#[test]
fn other_configurations_are_shot_one_by_one() {
    let qs = &chunk()[..40];
    for cfg in [
        ShotConfig::for_model(airgem_core::model::ModelKind::Thesis),
        {
            let mut cfg = ShotConfig::for_model(airgem_core::model::ModelKind::Thesis);
            cfg.solver.strike_override = Some(airgem_core::strike::StrikeRule::Exact);
            cfg
        },
    ] {
        let mut out = Vec::new();
        shoot_batch(&cfg, qs, &mut out);
        for (q, r) in qs.iter().zip(&out) {
            assert_eq!(bits(r), bits(&shoot(q, &cfg)));
        }
    }
}

#[test]
fn skipping_dense_output_changes_no_result() {
    // shoot_generic builds every step's dense output and tests it exactly;
    // shoot (the batched integrator) builds it only where d's range reaches
    // the gap edge. Same bits for every strike, same status otherwise.
    use airgem_core::goal::shoot_generic;
    let qs = chunk();
    for (name, cfg) in configs() {
        let mut same = 0;
        for q in &qs {
            match (shoot(q, &cfg), shoot_generic::<f64>(&q.0, &cfg)) {
                (Ok(a), Ok(b)) => {
                    let bits = |v: [f64; 4]| v.map(f64::to_bits);
                    assert_eq!(
                        bits([a.y_final, a.strike_time, a.beta, a.puck_speed]),
                        bits([b.y_final, b.strike_time, b.beta, b.puck_speed]),
                        "{name}: {q:?}"
                    );
                    assert_eq!(a.steps, b.stats.accepted);
                    assert!(a.rhs_evals <= b.stats.rhs_evals);
                    same += 1;
                }
                (Err(a), Err(b)) => assert_eq!(a.status(), b.status(), "{name}: {q:?}"),
                (a, b) => panic!("{name}: {q:?}: {a:?} vs {b:?}"),
            }
        }
        eprintln!("{name}: {same} strikes bit-identical");
    }
}

#[test]
fn a_failing_lane_among_good_lanes_fails_alone_and_as_one_shot_does() {
    // A puck that barely slides (mu_k = 1e-306): q*'s shot still stops at
    // a finite y_final (~1.3e306 m), a stiffer shoulder's does not (V0 ~
    // 100 m/s: y_final overflows), so the result check fails that lane
    // only, in the middle of good lanes of every layout. Beside it: a lane
    // refused by validation (c_O = 1e200) and one that runs to the step
    // budget (c_A = 1e6).
    use airgem_core::bound::Impossibility;
    use airgem_core::ode::SolveError;
    let mut cfg = ShotConfig::default();
    cfg.problem.puck.friction = 1e-306;
    let good: Vec<TaskVector> = (0..9)
        .map(|i| {
            let mut q = Q_STAR;
            q[6] *= 1.0 + 1e-3 * f64::from(i);
            TaskVector(q)
        })
        .collect();
    let mut fast = Q_STAR;
    fast[0] = 1e4;
    let mut refused = Q_STAR;
    refused[1] = 1e200;
    let mut stiff = Q_STAR;
    stiff[3] = 1e6;
    let mut qs = good.clone();
    qs.insert(3, TaskVector(fast));
    qs.insert(5, TaskVector(refused));
    qs.insert(8, TaskVector(stiff));
    let one: Vec<String> = qs.iter().map(|q| bits(&shoot(q, &cfg))).collect();
    match shoot(&TaskVector(fast), &cfg) {
        Err(ShotError::Impossible {
            what: Impossibility::YFinal { y_final },
            ..
        }) => assert_eq!(y_final, f64::INFINITY),
        other => panic!("{other:?}"),
    }
    assert!(matches!(
        shoot(&TaskVector(refused), &cfg),
        Err(ShotError::InvalidInput { field: "c_o", .. })
    ));
    assert!(matches!(
        shoot(&TaskVector(stiff), &cfg),
        Err(ShotError::Solver(SolveError::MaxSteps {
            steps: 20_000,
            ..
        }))
    ));
    let alone: Vec<String> = good.iter().map(|q| bits(&shoot(q, &cfg))).collect();
    for r in good.iter().map(|q| shoot(q, &cfg)) {
        let s = r.unwrap();
        assert!(s.y_final.is_finite() && s.y_final > 1e305, "{s:?}");
    }
    for w in Width::available() {
        let mut out = Vec::new();
        shoot_batch_width(&cfg, &qs, &mut out, w);
        let got: Vec<String> = out.iter().map(bits).collect();
        assert_eq!(got, one, "{}", w.name());
        let mut without = Vec::new();
        shoot_batch_width(&cfg, &good, &mut without, w);
        assert_eq!(
            without.iter().map(bits).collect::<Vec<_>>(),
            alone,
            "{}",
            w.name()
        );
        assert_eq!(out[3].as_ref().unwrap_err().status(), "diverged");
    }
}

mod plane {
    //! The plane task on every lane layout: the bits of its one-lane path,
    //! and of its generic (ode::solve) path.
    use airgem_core::batch::{shoot_batch_of_width, Width};
    use airgem_core::error::ShotError;
    use airgem_core::goal::TaskConfig;
    use airgem_core::slide::Rails;
    use airgem_core::task::plane::{self, Plane, PlaneShot, DEFAULT_Q};

    use super::common::SplitMix64;

    fn bits(r: &Result<PlaneShot, ShotError>) -> String {
        match r {
            Ok(s) => {
                let v = [
                    s.rest[0],
                    s.rest[1],
                    s.contact_time,
                    s.v_puck[0],
                    s.v_puck[1],
                    s.spin,
                    s.slide_time,
                    s.contact[0],
                    s.contact[1],
                ];
                format!(
                    "{:x?} {} {} {} {}",
                    v.map(f64::to_bits),
                    s.stick,
                    s.bounces,
                    s.rhs_evals,
                    s.steps
                )
            }
            Err(e) => format!("{e:?}"),
        }
    }

    /// 400 plane shots: relative noise up to 0.3 on the impedance, the puck
    /// scattered over and around the mallet's path (many miss it, some
    /// graze it), and hand-made failures.
    fn chunk() -> Vec<[f64; 8]> {
        let mut rng = SplitMix64(0x5EED);
        let mut qs: Vec<[f64; 8]> = (0..390)
            .map(|i| {
                let sigma = 10f64.powf(-6.0 + 5.5 * (i % 10) as f64 / 9.0);
                let mut q = DEFAULT_Q;
                for v in q.iter_mut().take(6) {
                    *v *= 1.0 + sigma * rng.normal();
                }
                q[6] = 0.4 * rng.open_unit() - 0.1;
                q[7] = 0.2 + 1.2 * rng.open_unit();
                q
            })
            .collect();
        for f in [
            |q: &mut [f64; 8]| q[6] = f64::NAN, // invalid
            |q: &mut [f64; 8]| q[7] = 0.01,     // touching at the start
            |q: &mut [f64; 8]| q[7] = 5.0,      // out of reach
            |q: &mut [f64; 8]| q[2] = f64::MAX, // diverges at t = 0
            |q: &mut [f64; 8]| q[1] = 1e200,    // refused
            |q: &mut [f64; 8]| q[3] = 1e6,      // step budget
        ] {
            let mut q = DEFAULT_Q;
            f(&mut q);
            qs.insert(qs.len() / 2, q);
        }
        qs
    }

    fn configs() -> Vec<(&'static str, TaskConfig<Plane>)> {
        let mut friction = TaskConfig::<Plane>::default();
        friction.problem.task.contact_friction = 0.4;
        let mut rails = friction;
        rails.problem.task.rails = Some(Rails {
            x: [-0.6, 0.6],
            y_max: 2.5,
            restitution: 0.9,
            friction: 0.2,
        });
        let mut short = TaskConfig::<Plane>::default();
        short.problem.horizon = 0.15;
        vec![
            ("default", TaskConfig::default()),
            ("contact friction 0.4", friction),
            ("rails", rails),
            ("horizon 0.15 s", short),
        ]
    }

    #[test]
    fn every_width_gives_the_bits_of_the_one_lane_and_the_generic_path() {
        let qs = chunk();
        for (name, cfg) in configs() {
            let one: Vec<String> = qs.iter().map(|q| bits(&plane::shoot(q, &cfg))).collect();
            let mut statuses = std::collections::BTreeMap::new();
            let mut bounced = 0;
            for (q, r) in qs.iter().zip(qs.iter().map(|q| plane::shoot(q, &cfg))) {
                *statuses
                    .entry(r.as_ref().map_or_else(|e| e.status().as_str(), |_| "ok"))
                    .or_insert(0) += 1;
                bounced += r.as_ref().map_or(0, |s| usize::from(s.bounces > 0));
                // The generic path (ode::solve, every step's dense output
                // searched) gives the same shot.
                match (r, plane::shoot_generic::<f64>(q, &cfg)) {
                    (Ok(a), Ok(b)) => {
                        assert_eq!(
                            a.rest.map(f64::to_bits),
                            b.rest.map(f64::to_bits),
                            "{name}: {q:?}"
                        );
                        assert_eq!(a.contact_time.to_bits(), b.contact_time.to_bits());
                        assert_eq!(a.steps, b.stats.accepted);
                        assert!(a.rhs_evals <= b.stats.rhs_evals);
                    }
                    (Err(a), Err(b)) => assert_eq!(a.status(), b.status(), "{name}: {q:?}"),
                    (a, b) => panic!("{name}: {q:?}: {a:?} vs {b:?}"),
                }
            }
            eprintln!("{name}: {statuses:?}, {bounced} bounced");
            assert!(statuses.get("ok").copied().unwrap_or(0) >= 15, "{name}");
            for w in Width::available() {
                let mut out = Vec::new();
                shoot_batch_of_width(&cfg, &qs, &mut out, w);
                assert_eq!(out.len(), qs.len());
                for (i, r) in out.iter().enumerate() {
                    assert_eq!(
                        bits(r),
                        one[i],
                        "{name}, {}: shot {i} ({:?})",
                        w.name(),
                        qs[i]
                    );
                }
            }
        }
    }
}
