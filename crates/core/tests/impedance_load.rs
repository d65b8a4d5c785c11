//! The impedance tasks with an unexpected load at the mallet
//! (`task::loaded`): with no load every path is bit for bit the impedance
//! task's; with a load the shots agree with an independent integration
//! (equations from the kinetic energy of the rods and the point mass,
//! fixed-step RK4, bisection on one step's length for the strike, the
//! puck laws written out), the lanes with one lane, the Jacobian with
//! differences.

use airgem_core::batch::{shoot_batch_of_width, Width};
use airgem_core::error::ShotError;
use airgem_core::gem::jacobian;
use airgem_core::goal::{shoot, TaskConfig};
use airgem_core::model::ModelKind;
use airgem_core::task::plane::{self, DEFAULT_Q};
use airgem_core::task::{Goal, LineLoaded, Plane, PlaneLoaded, TaskVector, WithLoad};

type State = [f64; 4];

/// Accelerations of the rods (m, L) with a point mass ml at B under the
/// springs and dampers of q, from Lagrange's equations of
/// T = m L^2 (2/3 w1^2 + 1/2 c w1 w2 + 1/6 w2^2) + 1/2 ml L^2 (w1^2 + 2 c w1 w2 + w2^2).
fn rhs(m: f64, l: f64, ml: f64, q: &[f64], y: &State) -> State {
    let [th1, w1, th2, w2] = *y;
    let mo = q[0] * (th1 - q[4]) + q[1] * w1;
    let ma = q[2] * (th2 - th1 - q[5]) + q[3] * (w2 - w1);
    let (sd, cd) = (th1 - th2).sin_cos();
    let l2 = l * l;
    let m11 = (4.0 / 3.0 * m + ml) * l2;
    let m12 = (0.5 * m + ml) * l2 * cd;
    let m22 = (m / 3.0 + ml) * l2;
    let k = (0.5 * m + ml) * l2 * sd;
    let b1 = -mo + ma - k * w2 * w2;
    let b2 = -ma + k * w1 * w1;
    let det = m11 * m22 - m12 * m12;
    [
        w1,
        (m22 * b1 - m12 * b2) / det,
        w2,
        (m11 * b2 - m12 * b1) / det,
    ]
}

fn rk4(m: f64, l: f64, ml: f64, q: &[f64], y: &State, h: f64) -> State {
    let add = |a: &State, k: &State, f: f64| -> State { std::array::from_fn(|i| a[i] + f * k[i]) };
    let k1 = rhs(m, l, ml, q, y);
    let k2 = rhs(m, l, ml, q, &add(y, &k1, h / 2.0));
    let k3 = rhs(m, l, ml, q, &add(y, &k2, h / 2.0));
    let k4 = rhs(m, l, ml, q, &add(y, &k3, h));
    std::array::from_fn(|i| y[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]))
}

/// The independent shot: y_final (line, `reach` None) or the rest point.
fn independent(ml: f64, q: &[f64], reach: Option<f64>, h: f64) -> Vec<f64> {
    let (m, l) = (1.0, 1.0);
    let (e, mu, g) = (0.8, 0.2, 9.81);
    let puck = &q[6..];
    let mallet = |y: &State| {
        let (s1, c1) = y[0].sin_cos();
        let (s2, c2) = y[2].sin_cos();
        (
            [l * (s1 + s2), l * (c1 + c2)],
            [l * (c1 * y[1] + c2 * y[3]), -l * (s1 * y[1] + s2 * y[3])],
        )
    };
    let gap = |y: &State| {
        let (b, _) = mallet(y);
        match reach {
            None => puck[0] - b[0].hypot(b[1]),
            Some(r) => (puck[0] - b[0]).hypot(puck[1] - b[1]) - r,
        }
    };
    let mut y = airgem_core::arm::TABLE1_INITIAL;
    let hit = loop {
        let next = rk4(m, l, ml, q, &y, h);
        if gap(&next) <= 0.0 {
            let (mut lo, mut hi) = (0.0, h);
            for _ in 0..200 {
                let mid = 0.5 * (lo + hi);
                if mid <= lo || mid >= hi {
                    break;
                }
                if gap(&rk4(m, l, ml, q, &y, mid)) > 0.0 {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            break rk4(m, l, ml, q, &y, 0.5 * (lo + hi));
        }
        y = next;
    };
    let (b, vb) = mallet(&hit);
    match reach {
        None => {
            let vn = (vb[0] * b[0] + vb[1] * b[1]) / b[0].hypot(b[1]);
            let v0 = (1.0 + e) * vn;
            vec![puck[0] + v0 * v0.abs() / (2.0 * mu * g)]
        }
        Some(_) => {
            let d = [puck[0] - b[0], puck[1] - b[1]];
            let len = d[0].hypot(d[1]);
            let n = [d[0] / len, d[1] / len];
            let dvn = (1.0 + e) * (vb[0] * n[0] + vb[1] * n[1]);
            let dist = dvn * dvn / (2.0 * mu * g);
            vec![puck[0] + dist * n[0], puck[1] + dist * n[1]]
        }
    }
}

fn line_vectors() -> Vec<TaskVector> {
    let mut out = vec![TaskVector::TABLE3];
    for (i, f) in [(0, 1.2), (1, 0.8), (2, 0.9), (3, 1.3), (6, 1.2)] {
        let mut q = TaskVector::TABLE3;
        q.0[i] *= f;
        out.push(q);
    }
    out
}

fn plane_vectors() -> Vec<[f64; 8]> {
    let mut out = vec![DEFAULT_Q];
    for (i, d) in [(0, 1.0), (3, -0.5), (6, -0.02), (7, 0.05)] {
        let mut q = DEFAULT_Q;
        q[i] += d;
        out.push(q);
    }
    out
}

fn bits<R: std::fmt::Debug>(r: &Result<R, ShotError>) -> String {
    format!("{r:?}")
}

#[test]
fn with_no_load_every_path_is_the_impedance_tasks_bit_for_bit() {
    let lc = TaskConfig::<LineLoaded>::default();
    let pc = TaskConfig::<PlaneLoaded>::default();
    for q in line_vectors() {
        let own = shoot(&q, &TaskConfig::default());
        assert_eq!(bits(&LineLoaded::shoot(&q, &lc)), bits(&own));
        assert_eq!(
            LineLoaded::goal(&q.0, &lc).unwrap()[0].to_bits(),
            airgem_core::task::Line::goal(&q.0, &TaskConfig::default()).unwrap()[0].to_bits()
        );
        let a = jacobian(&q.0, &lc).unwrap();
        let b = jacobian(&q.0, &TaskConfig::<airgem_core::task::Line>::default()).unwrap();
        assert_eq!(format!("{:?}", a.jacobian), format!("{:?}", b.jacobian));
    }
    for q in plane_vectors() {
        let own = plane::shoot(&q, &TaskConfig::default());
        assert_eq!(bits(&PlaneLoaded::shoot(&q, &pc)), bits(&own));
    }
    // The thesis model and its grid strike run unchanged with no load.
    let thesis = TaskConfig::<LineLoaded>::for_model(ModelKind::Thesis);
    let q = TaskVector::TABLE3;
    assert_eq!(
        bits(&LineLoaded::shoot(&q, &thesis)),
        bits(&shoot(&q, &TaskConfig::for_model(ModelKind::Thesis)))
    );
    let mut loaded = thesis;
    loaded.problem.task.load = 0.1;
    assert!(matches!(
        LineLoaded::shoot(&q, &loaded),
        Err(ShotError::Unsupported { .. })
    ));
    loaded.problem.task.load = -0.1;
    assert!(matches!(
        LineLoaded::shoot(&q, &loaded),
        Err(ShotError::InvalidInput { field: "load", .. })
    ));
}

#[test]
fn loaded_shots_agree_with_an_independent_integration() {
    let mut compared = 0;
    for load in [0.1, 0.5] {
        let mut lc = TaskConfig::<LineLoaded>::default();
        lc.problem.task.load = load;
        for q in line_vectors() {
            let s = LineLoaded::shoot(&q, &lc).unwrap();
            let coarse = independent(load, &q.0, None, 4e-5);
            let fine = independent(load, &q.0, None, 2e-5);
            assert!((coarse[0] - fine[0]).abs() < 1e-9);
            let d = (s.y_final - fine[0]).abs();
            println!(
                "line load {load}: {:?}: {} vs {}: {d:.2e} m",
                q.0, s.y_final, fine[0]
            );
            assert!(d <= 1e-8, "{d:e}");
            let unloaded = shoot(&q, &TaskConfig::default()).unwrap();
            assert!(
                (s.y_final - unloaded.y_final).abs() > 1e-3,
                "the load changes the shot"
            );
        }
        let mut pc = TaskConfig::<PlaneLoaded>::default();
        pc.problem.task.load = load;
        let reach = Plane::default().mallet_radius + Plane::default().puck_radius;
        for q in plane_vectors() {
            let s = match PlaneLoaded::shoot(&q, &pc) {
                Ok(s) => s,
                Err(e) => {
                    println!("plane load {load}: {q:?}: {e}");
                    continue;
                }
            };
            if s.contact_time > 1.0 {
                continue;
            }
            let fine = independent(load, &q, Some(reach), 2e-5);
            let d = (s.rest[0] - fine[0]).hypot(s.rest[1] - fine[1]);
            println!(
                "plane load {load}: {q:?}: {:?} vs {fine:?}: {d:.2e} m",
                s.rest
            );
            assert!(d <= 1e-8, "{d:e}");
            compared += 1;
        }
    }
    assert!(compared >= 8, "{compared} plane shots compared");
}

#[test]
fn loaded_lanes_are_bit_identical_to_one_lane() {
    for load in [0.0, 0.3] {
        let mut lc = TaskConfig::<LineLoaded>::default();
        lc.problem.task.load = load;
        let mut qs = line_vectors();
        qs.extend(line_vectors().into_iter().map(|mut q| {
            q.0[4] += 0.1;
            q
        }));
        let one: Vec<String> = qs
            .iter()
            .map(|q| bits(&LineLoaded::shoot(q, &lc)))
            .collect();
        let mut pc = TaskConfig::<PlaneLoaded>::default();
        pc.problem.task.load = load;
        let ps = plane_vectors();
        let pone: Vec<String> = ps
            .iter()
            .map(|q| bits(&PlaneLoaded::shoot(q, &pc)))
            .collect();
        for w in Width::available() {
            let mut out = Vec::new();
            shoot_batch_of_width(&lc, &qs, &mut out, w);
            assert_eq!(
                out.iter().map(bits).collect::<Vec<_>>(),
                one,
                "{}",
                w.name()
            );
            let mut out = Vec::new();
            shoot_batch_of_width(&pc, &ps, &mut out, w);
            assert_eq!(
                out.iter().map(bits).collect::<Vec<_>>(),
                pone,
                "{}",
                w.name()
            );
        }
    }
}

#[test]
fn the_loaded_jacobian_agrees_with_central_differences() {
    let mut c = TaskConfig::<WithLoad<airgem_core::task::Line>>::default();
    c.problem.task.load = 0.3;
    c.solver.ode.rtol = 1e-13;
    c.solver.ode.atol = 1e-13;
    let q = TaskVector::TABLE3.0;
    let j = jacobian(&q, &c).unwrap();
    let row = (0..7)
        .map(|i| (j.jacobian[0][i] * q[i]).powi(2))
        .sum::<f64>()
        .sqrt();
    for i in 0..7 {
        let h = 1e-4 * q[i].abs();
        let at = |d: f64| {
            let mut p = q;
            p[i] += d;
            LineLoaded::goal::<f64>(&p, &c).unwrap()[0]
        };
        let d1 = (at(h) - at(-h)) / (2.0 * h);
        let d2 = (at(h / 2.0) - at(-h / 2.0)) / h;
        let d = (4.0 * d2 - d1) / 3.0;
        let err = (j.jacobian[0][i] - d).abs() * q[i].abs() / row;
        assert!(
            err <= 1e-6,
            "d/dq{i}: {} vs {d} ({err:e})",
            j.jacobian[0][i]
        );
    }
}
