//! The plane task against an independent integration: the arm's equations
//! of motion written out here from its kinetic energy (two uniform rods,
//! no gravity on the table), integrated by fixed-step classical RK4, the
//! contact |P0 - B(t)| = r_m + r_p found by bisection on the length of a
//! single RK4 step from the last step before it, the impact law and the
//! straight slide to rest written out from the physics. Nothing here calls
//! the engine's dynamics, integrator, event search, impact or slide; only
//! the constants are read from the default configuration.
//!
//! Acceptance (issue 21): rest points within 1e-8 m at >= 5 task vectors,
//! with and without contact friction.

use airgem_core::goal::TaskConfig;
use airgem_core::task::plane::{self, Plane, DEFAULT_Q};

/// The state [th1, w1, th2, w2].
type State = [f64; 4];

/// The constants one shot needs.
struct Setup {
    length: f64,
    mass: f64,
    initial: State,
    restitution: f64,
    mu_k: f64,
    gravity: f64,
    r_m: f64,
    r_p: f64,
    mu_c: f64,
}

impl Setup {
    fn of(cfg: &TaskConfig<Plane>) -> Setup {
        let p = &cfg.problem;
        Setup {
            length: p.arm.length,
            mass: p.arm.mass,
            initial: p.initial,
            restitution: p.puck.restitution,
            mu_k: p.puck.friction,
            gravity: p.puck.gravity,
            r_m: p.task.mallet_radius,
            r_p: p.task.puck_radius,
            mu_c: p.task.contact_friction,
        }
    }
}

/// The arm's accelerations from Lagrange's equations for
/// T = m L^2 (2/3 w1^2 + 1/2 cos(th1 - th2) w1 w2 + 1/6 w2^2) with the
/// generalised forces Q1 = -M_O + M_A, Q2 = -M_A of the springs and
/// dampers M_O = kO (th1 - thO0) + cO w1, M_A = kA (th2 - th1 - thA0) +
/// cA (w2 - w1):
///   m L^2 (4/3 a1 + c/2 a2 + s/2 w2^2) = Q1,
///   m L^2 (c/2 a1 + 1/3 a2 - s/2 w1^2) = Q2,  c, s of th1 - th2.
fn rhs(s: &Setup, q: &[f64; 8], y: &State) -> State {
    let [th1, w1, th2, w2] = *y;
    let mo = q[0] * (th1 - q[4]) + q[1] * w1;
    let ma = q[2] * (th2 - th1 - q[5]) + q[3] * (w2 - w1);
    let ml2 = s.mass * s.length * s.length;
    let (q1, q2) = ((-mo + ma) / ml2, -ma / ml2);
    let (sd, cd) = (th1 - th2).sin_cos();
    let (b1, b2) = (q1 - 0.5 * sd * w2 * w2, q2 + 0.5 * sd * w1 * w1);
    let (m11, m12, m22) = (4.0 / 3.0, 0.5 * cd, 1.0 / 3.0);
    let det = m11 * m22 - m12 * m12;
    let a1 = (m22 * b1 - m12 * b2) / det;
    let a2 = (m11 * b2 - m12 * b1) / det;
    [w1, a1, w2, a2]
}

fn rk4(s: &Setup, q: &[f64; 8], y: &State, h: f64) -> State {
    let add = |a: &State, k: &State, f: f64| -> State {
        [
            a[0] + f * k[0],
            a[1] + f * k[1],
            a[2] + f * k[2],
            a[3] + f * k[3],
        ]
    };
    let k1 = rhs(s, q, y);
    let k2 = rhs(s, q, &add(y, &k1, h / 2.0));
    let k3 = rhs(s, q, &add(y, &k2, h / 2.0));
    let k4 = rhs(s, q, &add(y, &k3, h));
    let mut out = *y;
    for i in 0..4 {
        out[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
    out
}

fn mallet(s: &Setup, y: &State) -> ([f64; 2], [f64; 2]) {
    let (s1, c1) = y[0].sin_cos();
    let (s2, c2) = y[2].sin_cos();
    let l = s.length;
    (
        [l * (s1 + s2), l * (c1 + c2)],
        [l * (c1 * y[1] + c2 * y[3]), -l * (s1 * y[1] + s2 * y[3])],
    )
}

fn gap(s: &Setup, p0: [f64; 2], y: &State) -> f64 {
    let (b, _) = mallet(s, y);
    (p0[0] - b[0]).hypot(p0[1] - b[1]) - (s.r_m + s.r_p)
}

/// The independent shot: (rest point, stick?).
fn independent(s: &Setup, q: &[f64; 8], h: f64) -> ([f64; 2], bool) {
    let p0 = [q[6], q[7]];
    let mut y = s.initial;
    assert!(
        gap(s, p0, &y) > 0.0,
        "the puck must start clear of the mallet"
    );
    let mut steps = 0usize;
    let y_contact = loop {
        let next = rk4(s, q, &y, h);
        if gap(s, p0, &next) <= 0.0 {
            // The first crossing: bisect the length of one step from y.
            let (mut lo, mut hi) = (0.0, h);
            for _ in 0..200 {
                let mid = 0.5 * (lo + hi);
                if mid <= lo || mid >= hi {
                    break;
                }
                if gap(s, p0, &rk4(s, q, &y, mid)) > 0.0 {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            break rk4(s, q, &y, 0.5 * (lo + hi));
        }
        y = next;
        steps += 1;
        assert!(steps < 10_000_000, "{q:?}: no contact");
    };
    let (b, vb) = mallet(s, &y_contact);
    let d = [p0[0] - b[0], p0[1] - b[1]];
    let len = d[0].hypot(d[1]);
    let n = [d[0] / len, d[1] / len];
    let t = [-n[1], n[0]];
    let vn = vb[0] * n[0] + vb[1] * n[1];
    let vt = vb[0] * t[0] + vb[1] * t[1];
    assert!(vn > 0.0, "{q:?}: the mallet must approach");
    // Normal impulse (1 + e) v_n per unit mass; at the rim the tangential
    // impulse J moves the contact point by 3 J / m_p (translation J/m_p,
    // spin J r/I = 2 J/(m_p r)): sticking matches v_t, else Coulomb's
    // bound mu_c times the normal impulse.
    let dvn = (1.0 + s.restitution) * vn;
    let stick = vt.abs() / 3.0 <= s.mu_c * dvn;
    let dvt = if stick {
        vt / 3.0
    } else {
        s.mu_c * dvn * vt.signum()
    };
    let v = [dvn * n[0] + dvt * t[0], dvn * n[1] + dvt * t[1]];
    let speed = v[0].hypot(v[1]);
    let dist = speed * speed / (2.0 * s.mu_k * s.gravity);
    (
        [p0[0] + dist * v[0] / speed, p0[1] + dist * v[1] / speed],
        stick,
    )
}

/// Task vectors: the puck at several points of the mallet's path, hit
/// head on to strongly obliquely on both sides, and other springs.
fn points() -> Vec<[f64; 8]> {
    let mut out = Vec::new();
    for (x, y) in [
        (0.08, 0.53),
        (0.03, 0.53),
        (0.12, 0.6),
        (0.09, 0.8),
        (0.0, 0.5),
    ] {
        let mut q = DEFAULT_Q;
        q[6] = x;
        q[7] = y;
        out.push(q);
    }
    let mut q = DEFAULT_Q;
    q[0] = 12.0;
    q[3] = 4.0;
    out.push(q);
    out
}

fn check(mu_c: f64) -> (f64, usize, usize) {
    let mut cfg = TaskConfig::<Plane>::default();
    cfg.problem.task.contact_friction = mu_c;
    let setup = Setup::of(&cfg);
    let mut worst = 0.0f64;
    let (mut sticks, mut slides) = (0, 0);
    for q in points() {
        let shot = plane::shoot(&q, &cfg).unwrap_or_else(|e| panic!("{q:?}: {e}"));
        let (coarse, _) = independent(&setup, &q, 4e-5);
        let (fine, stick) = independent(&setup, &q, 2e-5);
        // The reference's own error (RK4: 16x smaller at half the step).
        let own = (coarse[0] - fine[0]).hypot(coarse[1] - fine[1]);
        assert!(
            own < 1e-9,
            "{q:?}: the reference moved {own:e} m at half its step"
        );
        assert_eq!(shot.stick, stick, "{q:?}: stick/slide");
        if stick {
            sticks += 1;
        } else {
            slides += 1;
        }
        let d = (shot.rest[0] - fine[0]).hypot(shot.rest[1] - fine[1]);
        println!(
            "mu_c {mu_c}: q {q:?}: rest ({:.9}, {:.9}) vs independent ({:.9}, {:.9}): {d:.2e} m",
            shot.rest[0], shot.rest[1], fine[0], fine[1]
        );
        assert!(d < 1e-8, "{q:?}: {d:e} m from the independent rest point");
        worst = worst.max(d);
    }
    (worst, sticks, slides)
}

#[test]
fn rest_points_agree_with_an_independent_rk4_integration_without_contact_friction() {
    let (worst, _, slides) = check(0.0);
    assert!(slides >= 5);
    println!("worst {worst:.2e} m");
}

#[test]
fn rest_points_agree_with_an_independent_rk4_integration_with_contact_friction() {
    // mu_c = 0.05 slides at the oblique contacts and sticks at the
    // nearly head-on ones; mu_c = 1 sticks at all.
    let (w_low, stick_low, slide_low) = check(0.05);
    let (w_high, stick_high, _) = check(1.0);
    assert!(stick_low >= 1 && slide_low >= 1 && stick_high >= 5);
    println!("worst {w_low:.2e} m (mu_c 0.05), {w_high:.2e} m (mu_c 1)");
}
