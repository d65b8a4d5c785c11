//! Acceptance tests of the GEM (goal-equivalent manifold) analysis: exact
//! gradient and Hessian against finite differences, the normal/tangent
//! geometry and its scaling, the per-shot split, the O(eps^2) flatness of f on
//! the tangent plane, the tangent-plane solve (thesis eq 29), the
//! delta-method moments against Monte Carlo, and solving f(q*) = y_T.
//!
//! Measured numbers are printed with `cargo test --test gem -- --nocapture`.

use airgem_core::error::ShotError;
use airgem_core::gem::moments::{linear_variance, mean_shift, second_order_variance};
use airgem_core::gem::{
    default_range, default_tolerance, gradient, hessian, partial, solve_for_target, Geometry,
    GeometryError, Scaling, SolveForError, Split,
};
use airgem_core::goal::{shoot, Shot, ShotConfig};
use airgem_core::model::ModelKind;
use airgem_core::task::{Component, TaskVector, N_TASK};

// ---------------------------------------------------------------- helpers

/// xorshift64* with a fixed seed: deterministic, dependency-free.
struct Rng(u64);

impl Rng {
    fn new(seed: u64) -> Self {
        Rng(seed.max(1))
    }

    fn next_u64(&mut self) -> u64 {
        let mut x = self.0;
        x ^= x >> 12;
        x ^= x << 25;
        x ^= x >> 27;
        self.0 = x;
        x.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }

    /// Uniform in [0, 1) with 53 random bits.
    fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in [a, b).
    fn range(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.uniform()
    }

    /// Standard normal by Box-Muller (one of the pair; simple and sufficient).
    fn normal(&mut self) -> f64 {
        let u1 = 1.0 - self.uniform(); // (0, 1]
        let u2 = self.uniform();
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }
}

fn lagrange() -> ShotConfig {
    ShotConfig::for_model(ModelKind::Lagrange)
}

fn thesis() -> ShotConfig {
    ShotConfig::for_model(ModelKind::Thesis)
}

const Q_STAR: TaskVector = TaskVector::TABLE3;

/// The thesis's 3-D view of the GEM.
const VIEW3: [Component; 3] = [Component::KappaO, Component::KappaA, Component::YP0];

fn shot(q: &TaskVector, cfg: &ShotConfig) -> Shot {
    shoot(q, cfg).unwrap_or_else(|e| panic!("shot at {q:?} failed: {e}"))
}

fn f(q: &TaskVector, cfg: &ShotConfig) -> f64 {
    shot(q, cfg).y_final
}

fn with(q: &TaskVector, i: usize, x: f64) -> TaskVector {
    let mut p = *q;
    p.0[i] = x;
    p
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn norm(a: &[f64]) -> f64 {
    dot(a, a).sqrt()
}

/// A random task vector near Table 3: stiffness and damping within +-10 %,
/// rest angles within +-0.05 rad, y_p0 in [0.3, 0.6]; regenerated until the
/// shot succeeds in `cfg`.
fn random_task(rng: &mut Rng, cfg: &ShotConfig) -> TaskVector {
    loop {
        let s = Q_STAR.0;
        let q = TaskVector([
            s[0] * rng.range(0.9, 1.1),
            s[1] * rng.range(0.9, 1.1),
            s[2] * rng.range(0.9, 1.1),
            s[3] * rng.range(0.9, 1.1),
            s[4] + rng.range(-0.05, 0.05),
            s[5] + rng.range(-0.05, 0.05),
            rng.range(0.3, 0.6),
        ]);
        if shoot(&q, cfg).is_ok() {
            return q;
        }
    }
}

/// Central differences of f along component `i` with steps h, h/2, h/4 and
/// two levels of Richardson extrapolation.
struct Richardson {
    /// Twice-extrapolated derivative (error O(h^6)).
    value: f64,
    /// |value - once-extrapolated value at (h/2, h/4)|: the table's own
    /// consistency.
    gap: f64,
    /// All seven shots (q and q +- h_k e_i) struck at the same strike time;
    /// for the thesis model's grid strike: the same grid index, i.e. the same
    /// smooth piece of f.
    same_strike_time: bool,
}

fn richardson(q: &TaskVector, cfg: &ShotConfig, i: usize, h: f64) -> Option<Richardson> {
    let t0 = shoot(q, cfg).ok()?.strike_time;
    let mut d = [0.0; 3];
    let mut same = true;
    for (k, dk) in d.iter_mut().enumerate() {
        let hk = h / f64::from(1u8 << k);
        let (xp, xm) = (q.0[i] + hk, q.0[i] - hk);
        let p = shoot(&with(q, i, xp), cfg).ok()?;
        let m = shoot(&with(q, i, xm), cfg).ok()?;
        same &= p.strike_time == t0 && m.strike_time == t0;
        // xp - xm is exact (Sterbenz), so this is the true step taken.
        *dk = (p.y_final - m.y_final) / (xp - xm);
    }
    let r1a = d[1] + (d[1] - d[0]) / 3.0;
    let r1b = d[2] + (d[2] - d[1]) / 3.0;
    let r2 = r1b + (r1b - r1a) / 15.0;
    Some(Richardson {
        value: r2,
        gap: (r2 - r1b).abs(),
        same_strike_time: same,
    })
}

/// Gradient tolerance: 1e-6 relative, 1e-9 m per SI unit absolute floor.
fn grad_tol(g: f64) -> f64 {
    (1e-6 * g.abs()).max(1e-9)
}

/// The dual-number solve's real part is f up to rounding (the dual strike
/// time is Newton-refined, and dual arithmetic rounds differently).
fn assert_same_value(dual: f64, plain: f64, point: usize) {
    assert!(
        (dual - plain).abs() <= 1e-12 * plain.abs(),
        "point {point}: dual value {dual} vs f {plain}"
    );
}

fn base_step(q: &TaskVector, i: usize) -> f64 {
    1e-3 * q.0[i].abs().max(1e-3)
}

// ---------------------------------------------------- 1. gradient vs FD

fn test_points(cfg: &ShotConfig, seed: u64, n: usize) -> Vec<TaskVector> {
    let mut rng = Rng::new(seed);
    let mut pts = vec![Q_STAR];
    pts.extend((0..n).map(|_| random_task(&mut rng, cfg)));
    pts
}

#[test]
fn gradient_matches_richardson_differences_lagrange() {
    let cfg = lagrange();
    let mut worst_rel: f64 = 0.0;
    let mut worst_ratio: f64 = 0.0;
    for (n, q) in test_points(&cfg, 0x9E37_79B9_7F4A_7C15, 20)
        .iter()
        .enumerate()
    {
        let g = gradient(q, &cfg).unwrap();
        assert_same_value(g.value, f(q, &cfg), n);
        for i in 0..N_TASK {
            let r = richardson(q, &cfg, i, base_step(q, i)).expect("FD shots succeed");
            let err = (g.grad[i] - r.value).abs();
            worst_rel = worst_rel.max(err / g.grad[i].abs());
            worst_ratio = worst_ratio.max(err / grad_tol(g.grad[i]));
            assert!(
                err <= grad_tol(g.grad[i]),
                "lagrange point {n} {q:?} component {}: exact {} vs Richardson {} (err {err:e}, table gap {:e})",
                Component::ALL[i],
                g.grad[i],
                r.value,
                r.gap
            );
        }
    }
    eprintln!("lagrange gradient: max rel err {worst_rel:e}, max err/tol {worst_ratio:.3}");
}

#[test]
fn table3_gradients_match_measured_values() {
    let lg = gradient(&Q_STAR, &lagrange()).unwrap();
    assert!((lg.value - 5.648185637).abs() < 1e-8, "{}", lg.value);
    let want = [
        0.01244, 0.04069, 0.93977, -1.76890, -0.08758, 6.90615, -2.49553,
    ];
    for (g, w) in lg.grad.iter().zip(want) {
        assert!((g - w).abs() < 1e-5, "lagrange grad {:?}", lg.grad);
    }
    let th = gradient(&Q_STAR, &thesis()).unwrap();
    assert!((th.value - 6.99672947).abs() < 1e-7, "{}", th.value);
    let want = [0.24004, -0.28030, 0.68467, -1.73420, -3.26860, 5.51383, 1.0];
    for (g, w) in th.grad.iter().zip(want) {
        assert!((g - w).abs() < 1e-5, "thesis grad {:?}", th.grad);
    }
    // The grid strike time does not move with y_p0, so df/dy_p0 = 1 exactly.
    assert_eq!(th.grad[6], 1.0);
}

#[test]
fn partial_agrees_with_gradient() {
    for cfg in [lagrange(), thesis()] {
        for q in test_points(&cfg, 0x1234_5678, 3) {
            let g = gradient(&q, &cfg).unwrap();
            for i in 0..N_TASK {
                let (v, d) = partial(&q, &cfg, Component::ALL[i]).unwrap();
                assert_same_value(v, g.value, i);
                assert!(
                    (d - g.grad[i]).abs() <= 1e-12 * g.grad[i].abs().max(1e-3),
                    "{} component {i}: partial {d} vs gradient {}",
                    cfg.problem.model,
                    g.grad[i]
                );
            }
        }
    }
}

#[test]
fn gradient_matches_richardson_differences_thesis_on_smooth_pieces() {
    let cfg = thesis();
    let mut worst_rel: f64 = 0.0;
    let (mut checked, mut total, mut shrunk) = (0usize, 0usize, 0usize);
    for (n, q) in test_points(&cfg, 0xD1B5_4A32_D192_ED03, 20)
        .iter()
        .enumerate()
    {
        let g = gradient(q, &cfg).unwrap();
        assert_same_value(g.value, f(q, &cfg), n);
        for i in 0..N_TASK {
            total += 1;
            // Shrink h until no difference straddles a grid-index jump.
            let mut h = base_step(q, i);
            let mut found = None;
            for attempt in 0..3 {
                let r = richardson(q, &cfg, i, h).expect("FD shots succeed");
                if r.same_strike_time {
                    shrunk += usize::from(attempt > 0);
                    found = Some(r);
                    break;
                }
                h /= 10.0;
            }
            let Some(r) = found else { continue };
            checked += 1;
            let err = (g.grad[i] - r.value).abs();
            worst_rel = worst_rel.max(err / g.grad[i].abs());
            assert!(
                err <= grad_tol(g.grad[i]),
                "thesis point {n} {q:?} component {} (h = {h:e}): exact {} vs Richardson {} (err {err:e}, gap {:e})",
                Component::ALL[i],
                g.grad[i],
                r.value,
                r.gap
            );
        }
    }
    let frac = checked as f64 / total as f64;
    eprintln!(
        "thesis gradient: {checked}/{total} pairs checked ({:.1} %), {shrunk} with a shrunk step, max rel err {worst_rel:e}",
        100.0 * frac
    );
    assert!(
        frac >= 0.8,
        "only {checked}/{total} pairs on one smooth piece"
    );
}

/// Near the jump at y_p0 ~ 0.446277 the thesis f is discontinuous but the
/// exact derivative is that of the smooth piece, df/dy_p0 = 1; differences
/// across the jump are detected by the strike time (and the Richardson table).
#[test]
fn thesis_grid_jump_is_detected_and_exact_derivative_is_the_pieces() {
    let cfg = thesis();
    // Locate the jump between 0.4462 and 0.4464 by bisection on strike_time.
    let (mut a, mut b) = (0.4462, 0.4464);
    let ta = shot(&with(&Q_STAR, 6, a), &cfg).strike_time;
    assert_ne!(ta, shot(&with(&Q_STAR, 6, b), &cfg).strike_time);
    for _ in 0..60 {
        let m = 0.5 * (a + b);
        if shot(&with(&Q_STAR, 6, m), &cfg).strike_time == ta {
            a = m;
        } else {
            b = m;
        }
    }
    let (fa, fb) = (f(&with(&Q_STAR, 6, a), &cfg), f(&with(&Q_STAR, 6, b), &cfg));
    eprintln!("thesis jump at y_p0 = {a:.9}: f {fa:.6} -> {fb:.6}");
    assert!((a - 0.446277).abs() < 1e-6, "jump at {a}");
    assert!((fa - 7.0251).abs() < 1e-3 && (fb - 6.9964).abs() < 1e-3);
    // On either side, the exact df/dy_p0 is 1.
    for x in [a - 1e-5, b + 1e-5] {
        let (_, d) = partial(&with(&Q_STAR, 6, x), &cfg, Component::YP0).unwrap();
        assert_eq!(d, 1.0);
    }
    // A difference straddling the jump: flagged, and wildly off.
    let mid = with(&Q_STAR, 6, 0.5 * (a + b));
    let r = richardson(&mid, &cfg, 6, 1e-4).unwrap();
    assert!(!r.same_strike_time);
    assert!((r.value - 1.0).abs() > 1.0);
}

// ---------------------------------------------------------- 2. Hessian

#[test]
fn hessian_matches_differences_of_exact_gradient() {
    let cfg = lagrange();
    let mut worst_rel: f64 = 0.0;
    let mut worst_ratio: f64 = 0.0;
    for (n, q) in test_points(&cfg, 0x2545_F491_4F6C_DD1D, 3)
        .iter()
        .enumerate()
    {
        let h = hessian(q, &cfg).unwrap();
        let g = gradient(q, &cfg).unwrap();
        assert_same_value(h.value, f(q, &cfg), n);
        for i in 0..N_TASK {
            assert!(
                (h.grad[i] - g.grad[i]).abs() <= 1e-12 * g.grad[i].abs().max(1.0),
                "point {n}: Hessian's grad {:?} vs gradient {:?}",
                h.grad,
                g.grad
            );
            for j in 0..N_TASK {
                assert_eq!(h.hessian[i][j], h.hessian[j][i], "asymmetric at {i},{j}");
            }
        }
        for j in 0..N_TASK {
            // Column j by central differences of the exact gradient, with one
            // Richardson step (steps h, h/2).
            let step = base_step(q, j);
            let diff = |s: f64| {
                let (xp, xm) = (q.0[j] + s, q.0[j] - s);
                let gp = gradient(&with(q, j, xp), &cfg).unwrap().grad;
                let gm = gradient(&with(q, j, xm), &cfg).unwrap().grad;
                let w = xp - xm;
                std::array::from_fn::<f64, N_TASK, _>(|i| (gp[i] - gm[i]) / w)
            };
            let (d1, d2) = (diff(step), diff(0.5 * step));
            for i in 0..N_TASK {
                let fd = d2[i] + (d2[i] - d1[i]) / 3.0;
                let exact = h.hessian[i][j];
                let err = (exact - fd).abs();
                let tol = (1e-5 * exact.abs()).max(1e-8);
                worst_rel = worst_rel.max(err / exact.abs());
                worst_ratio = worst_ratio.max(err / tol);
                assert!(
                    err <= tol,
                    "point {n} H[{i}][{j}]: exact {exact} vs FD {fd} (err {err:e})"
                );
            }
        }
    }
    eprintln!("hessian: max rel err {worst_rel:e}, max err/tol {worst_ratio:.3}");
}

// --------------------------------------------------------- 3. geometry

fn nominal_geometry(q: &TaskVector, cfg: &ShotConfig, subset: &[Component]) -> Geometry {
    let g = gradient(q, cfg).unwrap().grad;
    let s = Scaling::Nominal
        .resolve(&q.0, &[0.0; N_TASK], subset)
        .unwrap();
    Geometry::new(*q, g, s, subset).unwrap()
}

fn check_geometry(geo: &Geometry, subset: &[Component]) {
    let k = subset.len();
    assert_eq!(geo.subset.len(), k);
    assert_eq!(geo.normal.len(), k);
    assert!(
        (norm(&geo.normal) - 1.0).abs() < 1e-14,
        "|n| = {}",
        norm(&geo.normal)
    );
    assert_eq!(geo.tangent_basis.len(), k - 1);
    for (a, ta) in geo.tangent_basis.iter().enumerate() {
        assert_eq!(ta.len(), k);
        assert!(dot(ta, &geo.normal).abs() < 1e-14, "t{a} . n");
        for (b, tb) in geo.tangent_basis.iter().enumerate() {
            let want = if a == b { 1.0 } else { 0.0 };
            assert!((dot(ta, tb) - want).abs() < 1e-14, "t{a} . t{b}");
        }
    }
    let sg: Vec<f64> = geo
        .subset
        .iter()
        .map(|c| geo.scales[c.index()] * geo.gradient[c.index()])
        .collect();
    assert!((geo.sensitivity - norm(&sg)).abs() <= 1e-14 * norm(&sg));
    for (a, b) in geo.scaled_gradient.iter().zip(&sg) {
        assert_eq!(a, b);
    }
    for (n, g) in geo.normal.iter().zip(&sg) {
        assert!((n * geo.sensitivity - g).abs() <= 1e-14 * geo.sensitivity);
    }
}

#[test]
fn geometry_normal_tangent_and_sensitivity() {
    for cfg in [lagrange(), thesis()] {
        for subset in [&Component::ALL[..], &VIEW3[..]] {
            let geo = nominal_geometry(&Q_STAR, &cfg, subset);
            check_geometry(&geo, subset);
            eprintln!(
                "{} {:?}: sensitivity {:.6} m, normal {:?}",
                cfg.problem.model,
                geo.subset
                    .iter()
                    .map(|c| c.short_name())
                    .collect::<Vec<_>>(),
                geo.sensitivity,
                geo.normal
            );
        }
    }
    // Unit and Sigma scalings and a one-component subset.
    let g = gradient(&Q_STAR, &lagrange()).unwrap().grad;
    let sigma = Q_STAR.0.map(|v| 0.01 * v.abs());
    for scaling in [Scaling::Unit, Scaling::Sigma] {
        let s = scaling.resolve(&Q_STAR.0, &sigma, &Component::ALL).unwrap();
        let geo = Geometry::new(Q_STAR, g, s, &Component::ALL).unwrap();
        check_geometry(&geo, &Component::ALL);
    }
    let geo = Geometry::new(Q_STAR, g, [1.0; N_TASK], &[Component::CA]).unwrap();
    check_geometry(&geo, &[Component::CA]);
    assert_eq!(geo.normal, vec![-1.0]); // df/dc_A < 0
                                        // The subset is kept in task order whatever order it was given in.
    let geo = nominal_geometry(
        &Q_STAR,
        &thesis(),
        &[Component::YP0, Component::KappaO, Component::KappaA],
    );
    assert_eq!(geo.subset, VIEW3.to_vec());
}

#[test]
fn scaling_resolution_and_errors() {
    let sigma = [0.1, 0.05, 0.1, 0.05, 0.01, 0.01, 0.005];
    let all = &Component::ALL[..];
    // Each scaling resolves to what it says.
    assert_eq!(
        Scaling::Nominal.resolve(&[-1.0, 2.0, 3.0, 4.0, -5.0, 6.0, 7.0], &sigma, all),
        Ok([1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0])
    );
    assert_eq!(Scaling::Sigma.resolve(&Q_STAR.0, &sigma, all), Ok(sigma));
    assert_eq!(
        Scaling::Unit.resolve(&Q_STAR.0, &sigma, all),
        Ok([1.0; N_TASK])
    );
    let ex = [2.0; N_TASK];
    assert_eq!(
        Scaling::Explicit(ex).resolve(&Q_STAR.0, &sigma, all),
        Ok(ex)
    );

    // Nominal with a zero q* component in the subset fails, naming it.
    let q0 = with(&Q_STAR, Component::ThetaO0.index(), 0.0);
    let e = Scaling::Nominal.resolve(&q0.0, &sigma, all).unwrap_err();
    assert_eq!(e.component, Component::ThetaO0);
    assert_eq!(e.value, 0.0);
    assert_eq!(e.scaling, "nominal");
    // ... but is fine when the zero component is outside the subset.
    assert!(Scaling::Nominal.resolve(&q0.0, &sigma, &VIEW3).is_ok());

    // Sigma with a zero sigma in the subset fails; outside is fine.
    let mut s0 = sigma;
    s0[Component::CO.index()] = 0.0;
    let e = Scaling::Sigma.resolve(&Q_STAR.0, &s0, all).unwrap_err();
    assert_eq!(e.component, Component::CO);
    assert!(Scaling::Sigma.resolve(&Q_STAR.0, &s0, &VIEW3).is_ok());

    // Explicit with NaN / infinity / zero fails; outside the subset is fine.
    for bad in [f64::NAN, f64::INFINITY, 0.0] {
        let mut ex = [1.0; N_TASK];
        ex[Component::KappaA.index()] = bad;
        let e = Scaling::Explicit(ex)
            .resolve(&Q_STAR.0, &sigma, all)
            .unwrap_err();
        assert_eq!(e.component, Component::KappaA);
        assert!(e.value.is_nan() || e.value == bad);
        let mut ex = [1.0; N_TASK];
        ex[Component::CA.index()] = bad;
        assert!(Scaling::Explicit(ex)
            .resolve(&Q_STAR.0, &sigma, &VIEW3)
            .is_ok());
    }
    // A NaN q* component under nominal scaling is also caught.
    let qn = with(&Q_STAR, 0, f64::NAN);
    assert!(Scaling::Nominal.resolve(&qn.0, &sigma, all).is_err());
}

#[test]
fn geometry_rejects_bad_subsets_and_zero_gradient() {
    let g = gradient(&Q_STAR, &lagrange()).unwrap().grad;
    let s = [1.0; N_TASK];
    assert_eq!(
        Geometry::new(Q_STAR, g, s, &[]),
        Err(GeometryError::BadSubset)
    );
    assert_eq!(
        Geometry::new(Q_STAR, g, s, &[Component::KappaO, Component::KappaO]),
        Err(GeometryError::BadSubset)
    );
    assert_eq!(
        Geometry::new(
            Q_STAR,
            g,
            s,
            &[Component::YP0, Component::KappaA, Component::YP0]
        ),
        Err(GeometryError::BadSubset)
    );
    assert_eq!(
        Geometry::new(Q_STAR, [0.0; N_TASK], s, &VIEW3),
        Err(GeometryError::ZeroGradient)
    );
    // A gradient that vanishes on the subset only.
    let mut g2 = [0.0; N_TASK];
    g2[Component::CO.index()] = 1.0;
    assert_eq!(
        Geometry::new(Q_STAR, g2, s, &VIEW3),
        Err(GeometryError::ZeroGradient)
    );
    let mut gn = g;
    gn[0] = f64::NAN;
    assert_eq!(
        Geometry::new(Q_STAR, gn, s, &VIEW3),
        Err(GeometryError::ZeroGradient)
    );
}

#[test]
fn scaling_changes_normal_but_not_sign_of_linear_error() {
    let g = gradient(&Q_STAR, &lagrange()).unwrap().grad;
    let all = &Component::ALL[..];
    let sigma = Q_STAR.0.map(|v| 0.02 * v.abs());
    let build = |sc: Scaling| {
        let s = sc.resolve(&Q_STAR.0, &sigma, all).unwrap();
        Geometry::new(Q_STAR, g, s, all).unwrap()
    };
    let nominal = build(Scaling::Nominal);
    let unit = build(Scaling::Unit);
    let other = build(Scaling::Explicit([3.0, -0.5, 7.0, 1e-2, 2.0, 0.3, 1e3]));
    // The normals point in clearly different directions.
    let cos = dot(&nominal.normal, &unit.normal);
    eprintln!("cos(angle between nominal and unit normals) = {cos:.6}");
    assert!(
        cos < 0.99,
        "nominal and unit normals nearly equal: cos {cos}"
    );
    let mut rng = Rng::new(7);
    for _ in 0..200 {
        let q = TaskVector(std::array::from_fn(|i| {
            Q_STAR.0[i] + 0.01 * Q_STAR.0[i].abs() * rng.range(-1.0, 1.0)
        }));
        let lin = dot(
            &g,
            &std::array::from_fn::<f64, N_TASK, _>(|i| q.0[i] - Q_STAR.0[i]),
        );
        for geo in [&nominal, &unit, &other] {
            let sp = geo.split(&q);
            assert!((sp.linear_error - lin).abs() <= 1e-12 * lin.abs().max(1e-3));
            // u . n = (grad . dq) / |S grad| in any scaling.
            assert!(
                (sp.normal * geo.sensitivity - lin).abs() <= 1e-12 * lin.abs().max(1e-3),
                "normal {} sensitivity {} lin {lin}",
                sp.normal,
                geo.sensitivity
            );
            if lin.abs() > 1e-12 {
                assert_eq!(sp.normal.signum(), lin.signum());
            }
        }
    }
}

// ------------------------------------------------------ 4. split

fn check_split(geo: &Geometry, q: &TaskVector) -> Split {
    let sp = geo.split(q);
    let u = geo.scaled_deviation(q);
    let uu = dot(&u, &u);
    assert!(
        (uu - (sp.normal * sp.normal + sp.tangent * sp.tangent)).abs() <= 1e-12 * uu,
        "|u|^2 {uu} vs {} + {}",
        sp.normal * sp.normal,
        sp.tangent * sp.tangent
    );
    assert!(dot(&sp.tangent_vector, &geo.normal).abs() <= 1e-14 * uu.sqrt());
    assert!((norm(&sp.tangent_vector) - sp.tangent).abs() <= 1e-14 * uu.sqrt());
    // The signed tangent coordinates: t_i = b_i . u, sum t_i^2 = tangent^2,
    // and sum t_i b_i rebuilds the tangent vector.
    assert_eq!(sp.tangent_coordinates.len(), geo.subset.len() - 1);
    for (t, b) in sp.tangent_coordinates.iter().zip(&geo.tangent_basis) {
        assert_eq!(*t, dot(b, &u));
    }
    // To 1e-12 relative; where the tangent part is tiny against u (u along
    // n), both sides carry the rounding of a projection of u, a few ulps of
    // |u|, so the bound is 2 tangent (64 eps |u|) there.
    let tt = dot(&sp.tangent_coordinates, &sp.tangent_coordinates);
    let tan2 = sp.tangent * sp.tangent;
    assert!(
        (tt - tan2).abs() <= 1e-12 * tan2 + 128.0 * f64::EPSILON * uu.sqrt() * sp.tangent,
        "sum t^2 {tt} vs tangent^2 {tan2}"
    );
    for (c, want) in sp.tangent_vector.iter().enumerate() {
        let rebuilt: f64 = sp
            .tangent_coordinates
            .iter()
            .zip(&geo.tangent_basis)
            .map(|(t, b)| t * b[c])
            .sum();
        assert!((rebuilt - want).abs() <= 1e-14 * uu.sqrt());
    }
    let dq: [f64; N_TASK] = std::array::from_fn(|i| q.0[i] - geo.q_star.0[i]);
    let lin = dot(&geo.gradient, &dq);
    let scale: f64 = (0..N_TASK).map(|i| (geo.gradient[i] * dq[i]).abs()).sum();
    assert!((sp.linear_error - lin).abs() <= 1e-14 * scale.max(1e-300));
    sp
}

#[test]
fn split_properties() {
    let mut rng = Rng::new(0xA5A5_5A5A);
    for cfg in [lagrange(), thesis()] {
        for subset in [&Component::ALL[..], &VIEW3[..]] {
            let geo = nominal_geometry(&Q_STAR, &cfg, subset);
            for _ in 0..200 {
                let mag = 10f64.powf(rng.range(-6.0, -1.0));
                let q = TaskVector(std::array::from_fn(|i| {
                    Q_STAR.0[i] * (1.0 + mag * rng.range(-1.0, 1.0))
                }));
                check_split(&geo, &q);
            }
            // A deviation along n (in scaled coordinates) is purely normal,
            // one along a tangent basis vector purely tangent.
            let move_along = |dir: &[f64], a: f64| {
                let mut q = Q_STAR;
                for (c, d) in geo.subset.iter().zip(dir) {
                    q.0[c.index()] += a * geo.scales[c.index()] * d;
                }
                q
            };
            for a in [1e-4, -3e-3, 0.05] {
                let sp = check_split(&geo, &move_along(&geo.normal, a));
                assert!(
                    (sp.normal - a).abs() <= 1e-12 * a.abs(),
                    "{} vs {a}",
                    sp.normal
                );
                // Rounding floor: u_i = ((q*_i + s_i a n_i) - q*_i) / s_i.
                assert!(
                    sp.tangent <= 1e-12 * a.abs() + 1e-14,
                    "tangent {}",
                    sp.tangent
                );
                for t in &geo.tangent_basis {
                    let sp = check_split(&geo, &move_along(t, a));
                    assert!(
                        sp.normal.abs() <= 1e-12 * a.abs() + 1e-14,
                        "normal {}",
                        sp.normal
                    );
                    assert!((sp.tangent - a.abs()).abs() <= 1e-12 * a.abs() + 1e-14);
                    // ... and linearly goal-equivalent.
                    let scale: f64 = geo
                        .subset
                        .iter()
                        .zip(t)
                        .map(|(c, d)| {
                            (a * geo.scales[c.index()] * d * geo.gradient[c.index()]).abs()
                        })
                        .sum();
                    // Rounding floor of q - q*: eps |q*_i| per component.
                    let floor: f64 = (0..N_TASK)
                        .map(|i| 1e-15 * (geo.q_star.0[i] * geo.gradient[i]).abs())
                        .sum();
                    assert!(
                        sp.linear_error.abs() <= 1e-12 * scale + floor,
                        "linear error {} (scale {scale:e})",
                        sp.linear_error
                    );
                }
            }
            // The zero deviation.
            let sp = geo.split(&Q_STAR);
            assert_eq!((sp.normal, sp.tangent, sp.linear_error), (0.0, 0.0, 0.0));
        }
    }
}

// ------------------------------------------ 5. O(eps^2) on the tangent plane

/// Least-squares slope of log y against log x.
fn loglog_slope(xs: &[f64], ys: &[f64]) -> f64 {
    let lx: Vec<f64> = xs.iter().map(|x| x.ln()).collect();
    let ly: Vec<f64> = ys.iter().map(|y| y.ln()).collect();
    let n = lx.len() as f64;
    let (mx, my) = (lx.iter().sum::<f64>() / n, ly.iter().sum::<f64>() / n);
    let sxy: f64 = lx.iter().zip(&ly).map(|(x, y)| (x - mx) * (y - my)).sum();
    let sxx: f64 = lx.iter().map(|x| (x - mx) * (x - mx)).sum();
    sxy / sxx
}

fn solved_q_star() -> TaskVector {
    let cfg = lagrange();
    let s = solve_for_target(&Q_STAR, &cfg, 7.0, Component::KappaA, None, 1e-12).unwrap();
    s.q_star
}

#[test]
fn goal_error_is_second_order_on_tangent_plane_and_first_order_along_normal() {
    let cfg = lagrange();
    let q_star = solved_q_star();
    let f0 = f(&q_star, &cfg);
    assert!((f0 - 7.0).abs() < 1e-10);
    let h = hessian(&q_star, &cfg).unwrap();
    let geo = nominal_geometry(&q_star, &cfg, &Component::ALL);
    let eps: Vec<f64> = (0..7).map(|k| 10f64.powf(-4.0 + k as f64 / 3.0)).collect();
    let point = |dir: &[f64], e: f64| {
        TaskVector(std::array::from_fn(|i| {
            q_star.0[i] + e * geo.scales[i] * dir[i]
        }))
    };
    // Tangent directions: each basis vector and a random unit combination.
    let mut rng = Rng::new(99);
    let mut dirs = geo.tangent_basis.clone();
    let mix: Vec<f64> = (0..geo.tangent_basis.len()).map(|_| rng.normal()).collect();
    let mut t: Vec<f64> = vec![0.0; N_TASK];
    for (c, b) in mix.iter().zip(&geo.tangent_basis) {
        for (ti, bi) in t.iter_mut().zip(b) {
            *ti += c * bi;
        }
    }
    let nt = norm(&t);
    t.iter_mut().for_each(|v| *v /= nt);
    dirs.push(t);
    for (k, dir) in dirs.iter().enumerate() {
        assert!((norm(dir) - 1.0).abs() < 1e-14 && dot(dir, &geo.normal).abs() < 1e-14);
        // Second-order prediction 1/2 eps^2 t^T S H S t.
        let sd: Vec<f64> = (0..N_TASK).map(|i| geo.scales[i] * dir[i]).collect();
        let curv: f64 = (0..N_TASK)
            .map(|i| {
                (0..N_TASK)
                    .map(|j| sd[i] * h.hessian[i][j] * sd[j])
                    .sum::<f64>()
            })
            .sum();
        let errs: Vec<f64> = eps
            .iter()
            .map(|&e| (f(&point(dir, e), &cfg) - f0).abs())
            .collect();
        let slope = loglog_slope(&eps, &errs);
        let ratio = (f(&point(dir, 1e-4), &cfg) - f0) / (0.5 * 1e-8 * curv);
        eprintln!(
            "tangent dir {k}: slope {slope:.4}, 1/2 t'SHSt = {:.4e}, (f-f0)/prediction at eps=1e-4: {ratio:.6}",
            0.5 * curv
        );
        assert!(
            (1.8..=2.2).contains(&slope),
            "tangent dir {k}: slope {slope}, errs {errs:?}"
        );
        assert!((ratio - 1.0).abs() < 1e-2, "tangent dir {k}: ratio {ratio}");
    }
    let errs: Vec<f64> = eps
        .iter()
        .map(|&e| (f(&point(&geo.normal, e), &cfg) - f0).abs())
        .collect();
    let slope = loglog_slope(&eps, &errs);
    let ratio = (f(&point(&geo.normal, 1e-4), &cfg) - f0) / (1e-4 * geo.sensitivity);
    eprintln!("normal: slope {slope:.4}, (f-f0)/(eps |Sg|) at eps=1e-4: {ratio:.6}");
    assert!(
        (0.9..=1.1).contains(&slope),
        "normal slope {slope}, errs {errs:?}"
    );
    assert!((ratio - 1.0).abs() < 1e-2);
}

// --------------------------------------------------- 6. plane solve (eq 29)

#[test]
fn plane_solve_is_eq29_with_sign_corrected() {
    let mut rng = Rng::new(29);
    for cfg in [thesis(), lagrange()] {
        let geo = nominal_geometry(&Q_STAR, &cfg, &VIEW3);
        let g = geo.gradient;
        for _ in 0..100 {
            let dko = rng.range(-1.0, 1.0);
            let dka = rng.range(-1.0, 1.0);
            let dy = geo.plane_solve(Component::YP0, &[dko, dka]).unwrap();
            let want = -(g[0] * dko + g[2] * dka) / g[6];
            assert!((dy - want).abs() <= 1e-14 * want.abs().max(1e-300));
            let dq = [dko, 0.0, dka, 0.0, 0.0, 0.0, dy];
            let scale = (g[0] * dko).abs() + (g[2] * dka).abs() + (g[6] * dy).abs();
            assert!(
                dot(&g, &dq).abs() <= 1e-14 * scale,
                "grad . dq = {}",
                dot(&g, &dq)
            );
            // The solved point lies on the tangent plane: no normal part.
            let q = TaskVector(std::array::from_fn(|i| Q_STAR.0[i] + 1e-3 * dq[i]));
            let sp = geo.split(&q);
            assert!(
                sp.normal.abs() <= 1e-12 * sp.tangent + 1e-14,
                "normal {}",
                sp.normal
            );
            // Solving for kappa_o instead (others in subset order: kA, yP0).
            let dko2 = geo.plane_solve(Component::KappaO, &[dka, dy]).unwrap();
            assert!((dko2 - dko).abs() <= 1e-12 * dko.abs().max(1.0));
        }
        // None: component outside the subset, wrong count, zero derivative.
        assert_eq!(geo.plane_solve(Component::CO, &[1.0, 1.0]), None);
        assert_eq!(geo.plane_solve(Component::YP0, &[1.0]), None);
        assert_eq!(geo.plane_solve(Component::YP0, &[1.0, 1.0, 1.0]), None);
        let mut g0 = g;
        g0[6] = 0.0;
        let geo0 = Geometry::new(Q_STAR, g0, geo.scales, &VIEW3).unwrap();
        assert_eq!(geo0.plane_solve(Component::YP0, &[1.0, 1.0]), None);
    }
    // The thesis numbers at Table 3: dyP0 = -(0.24004 dkO + 0.68467 dkA) / 1.
    let geo = nominal_geometry(&Q_STAR, &thesis(), &VIEW3);
    let dy = geo.plane_solve(Component::YP0, &[1.0, 1.0]).unwrap();
    assert!((dy + 0.24004 + 0.68467).abs() < 2e-5, "{dy}");
}

// ------------------------------------------------------ 7. delta method

#[test]
fn delta_method_moments_match_monte_carlo() {
    let cfg = lagrange();
    let q = Q_STAR;
    let hs = hessian(&q, &cfg).unwrap();
    let (f0, g, hm) = (hs.value, hs.grad, hs.hessian);
    let sd = q.0.map(|v| 1e-3 * v.abs());
    let mut cov = [[0.0; N_TASK]; N_TASK];
    for i in 0..N_TASK {
        cov[i][i] = sd[i] * sd[i];
    }
    let zero = [0.0; N_TASK];
    let shift = mean_shift(&g, &hm, &cov, &zero);
    let var2 = second_order_variance(&g, &hm, &cov);
    let var1 = linear_variance(&g, &cov);

    const N: usize = 4000;
    let mut rng = Rng::new(0x5EED_1234);
    let (mut s1, mut s2) = (0.0, 0.0);
    // Antithetic pairs: (f(q+d) + f(q-d))/2 - f0 = 1/2 d'Hd + O(d^4) cancels
    // the linear term and tests the mean shift sharply.
    let (mut a1, mut a2) = (0.0, 0.0);
    let mut anti = Vec::with_capacity(N);
    for _ in 0..N {
        let z: [f64; N_TASK] = std::array::from_fn(|_| rng.normal());
        let qp = TaskVector(std::array::from_fn(|i| q.0[i] + sd[i] * z[i]));
        let qm = TaskVector(std::array::from_fn(|i| q.0[i] - sd[i] * z[i]));
        let (fp, fm) = (f(&qp, &cfg) - f0, f(&qm, &cfg) - f0);
        s1 += fp;
        s2 += fp * fp;
        let a = 0.5 * (fp + fm);
        a1 += a;
        a2 += a * a;
        anti.push(a);
    }
    let n = N as f64;
    let mean = s1 / n;
    let var = (s2 - n * mean * mean) / (n - 1.0);
    let se = (var / n).sqrt();
    let amean = a1 / n;
    let ase = ((a2 - n * amean * amean) / (n - 1.0) / n).sqrt();
    eprintln!(
        "delta method: mean shift {shift:.4e} | MC mean {mean:.4e} +- {se:.2e} | antithetic {amean:.4e} +- {ase:.2e}"
    );
    eprintln!(
        "delta method: var lin {var1:.6e}, 2nd-order {var2:.6e} | MC {var:.6e} (ratio {:.4})",
        var / var2
    );
    assert!(
        (mean - shift).abs() <= 4.0 * se,
        "MC mean {mean} vs {shift} (se {se})"
    );
    assert!(
        (amean - shift).abs() <= 4.0 * ase,
        "antithetic {amean} vs {shift} (se {ase})"
    );
    assert!((var / var2 - 1.0).abs() <= 0.1, "MC var {var} vs {var2}");
    // The second-order term on its own: the antithetic average is
    // 1/2 d'Hd + O(d^4), whose variance is 1/4 Var(d'Hd) = 1/2 tr((H Sigma)^2)
    // = var2 - var1 for Gaussian d. (This replaces `var2 >= var1`, which holds
    // for any positive semi-definite Sigma whatever the term's value.) The
    // term is required to be many standard errors from 0, so that dropping,
    // halving or doubling it fails.
    let am = a1 / n;
    let (m2, m4) = anti.iter().fold((0.0, 0.0), |(s2, s4), a| {
        let c = (a - am) * (a - am);
        (s2 + c, s4 + c * c)
    });
    let avar = m2 / (n - 1.0);
    let avar_se = ((m4 / n - avar * avar) / n).sqrt();
    let term = var2 - var1;
    eprintln!("second-order term 1/2 tr((H Sigma)^2) = {term:.4e} | antithetic variance {avar:.4e} +- {avar_se:.1e}");
    assert!(
        term > 10.0 * avar_se,
        "the test has no power: {term} vs SE {avar_se}"
    );
    assert!(
        (avar - term).abs() <= 4.0 * avar_se,
        "antithetic variance {avar} vs 1/2 tr((H Sigma)^2) = {term} (SE {avar_se})"
    );

    // With a mean offset mu: f(q + mu) - f0 = g.mu + 1/2 mu'H mu + O(mu^3).
    let mu = q.0.map(|v| 1e-3 * v.abs());
    let pred = mean_shift(&g, &hm, &[[0.0; N_TASK]; N_TASK], &mu);
    let actual = f(&TaskVector(std::array::from_fn(|i| q.0[i] + mu[i])), &cfg) - f0;
    let quad = pred - dot(&g, &mu);
    eprintln!("mean offset: predicted {pred:.9e}, actual {actual:.9e} (quadratic part {quad:.3e})");
    assert!((actual - pred).abs() < 0.05 * quad.abs());
}

/// The closed forms with a correlated covariance Sigma = L L^T, checked
/// against independent expressions: g' Sigma g = |L' g|^2,
/// tr(H Sigma) = tr(L' H L), tr((H Sigma)^2) = |L' H L|_F^2.
#[test]
fn delta_method_closed_forms_with_correlated_covariance() {
    let hs = hessian(&Q_STAR, &lagrange()).unwrap();
    let (g, hm) = (hs.grad, hs.hessian);
    let mut rng = Rng::new(0x00C0_FFEE);
    let mut l = [[0.0; N_TASK]; N_TASK];
    for (i, row) in l.iter_mut().enumerate() {
        for v in row.iter_mut().take(i + 1) {
            *v = 1e-3 * rng.normal();
        }
    }
    let mut cov = [[0.0; N_TASK]; N_TASK];
    for i in 0..N_TASK {
        for j in 0..N_TASK {
            cov[i][j] = (0..N_TASK).map(|k| l[i][k] * l[j][k]).sum();
        }
    }
    let ltg: Vec<f64> = (0..N_TASK)
        .map(|k| (0..N_TASK).map(|i| l[i][k] * g[i]).sum())
        .collect();
    let m: Vec<Vec<f64>> = (0..N_TASK)
        .map(|a| {
            (0..N_TASK)
                .map(|b| {
                    (0..N_TASK)
                        .map(|i| {
                            (0..N_TASK)
                                .map(|j| l[i][a] * hm[i][j] * l[j][b])
                                .sum::<f64>()
                        })
                        .sum()
                })
                .collect()
        })
        .collect();
    let lin = dot(&ltg, &ltg);
    let tr: f64 = (0..N_TASK).map(|a| m[a][a]).sum();
    let fro2: f64 = m.iter().flatten().map(|v| v * v).sum();
    let mu = [1e-3, -2e-3, 5e-3, 0.0, 1e-4, -1e-4, 2e-4];
    let h_mu: f64 = (0..N_TASK)
        .map(|i| (0..N_TASK).map(|j| mu[i] * hm[i][j] * mu[j]).sum::<f64>())
        .sum();
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b.abs().max(1e-300);
    assert!(close(linear_variance(&g, &cov), lin));
    assert!(close(mean_shift(&g, &hm, &cov, &[0.0; N_TASK]), 0.5 * tr));
    assert!(close(
        mean_shift(&g, &hm, &cov, &mu),
        dot(&g, &mu) + 0.5 * tr + 0.5 * h_mu
    ));
    assert!(close(
        second_order_variance(&g, &hm, &cov),
        lin + 0.5 * fro2
    ));
}

// ------------------------------------------------------ 8. solve_for_target

#[test]
fn solve_kappa_a_to_target_lagrange() {
    let cfg = lagrange();
    let s = solve_for_target(&Q_STAR, &cfg, 7.0, Component::KappaA, None, 1e-10).unwrap();
    let y = f(&s.q_star, &cfg);
    eprintln!(
        "lagrange kappa_a* = {:.9} (f = {y:.12}, {} evaluations)",
        s.q_star.kappa_a(),
        s.evaluations
    );
    assert!((y - 7.0).abs() < 1e-10);
    assert_same_value(s.y_final, y, 0);
    for c in Component::ALL {
        if c != Component::KappaA {
            assert_eq!(s.q_star.get(c), Q_STAR.get(c), "{c} changed");
        }
    }
    assert!((s.q_star.kappa_a() - 11.367039).abs() < 1e-5);
}

#[test]
fn solve_y_p0_lagrange_no_solution_at_7_and_solution_at_5() {
    let cfg = lagrange();
    match solve_for_target(&Q_STAR, &cfg, 7.0, Component::YP0, None, 1e-10) {
        Err(SolveForError::NoSolution {
            vary,
            lo,
            hi,
            target,
            f_min,
            f_max,
            max_at,
            ..
        }) => {
            eprintln!(
                "y_p0 -> 7: NoSolution on [{lo}, {hi}], f in [{f_min}, {f_max}], max at {max_at}"
            );
            assert_eq!(vary, Component::YP0);
            assert_eq!(target, 7.0);
            assert_eq!((lo, hi), default_range(Component::YP0, Q_STAR.y_p0(), &cfg));
            // The refined maximum: f there, and a vanishing derivative.
            assert!((f_max - f(&with(&Q_STAR, 6, max_at), &cfg)).abs() < 1e-12);
            let (_, d) = partial(&with(&Q_STAR, 6, max_at), &cfg, Component::YP0).unwrap();
            assert!(d.abs() < 1e-6, "df/dy_p0 = {d} at the reported maximum");
            assert!(f_max > 5.7733 && f_max < 5.7734, "f_max {f_max}");
            assert!(f_min < f_max);
        }
        other => panic!("expected NoSolution, got {other:?}"),
    }
    // The peak really is below 7: a fine scan of f(y_p0).
    let mut best = (0.0, f64::NEG_INFINITY);
    for k in 1..400 {
        let x = 0.005 * f64::from(k);
        if let Ok(s) = shoot(&with(&Q_STAR, 6, x), &cfg) {
            if s.y_final > best.1 {
                best = (x, s.y_final);
            }
        }
    }
    eprintln!(
        "lagrange max f(y_p0) on a 0.005 grid: {:.6} at y_p0 = {}",
        best.1, best.0
    );
    assert!(best.1 < 5.8 && best.1 > 5.7 && (best.0 - 0.35).abs() < 0.05);

    // Just below the peak: the 64-point scan's samples all lie below 5.772
    // (its largest is 5.771858), so only the refinement around the largest
    // sample finds the roots on either side of the peak (f(0.354) = 5.77332).
    let s = solve_for_target(&Q_STAR, &cfg, 5.772, Component::YP0, None, 1e-10).unwrap();
    let y = f(&s.q_star, &cfg);
    eprintln!(
        "y_p0 -> 5.772: y_p0* = {:.9} (f = {y:.12}, {} evaluations)",
        s.q_star.y_p0(),
        s.evaluations
    );
    assert!((y - 5.772).abs() < 1e-10);
    assert!(
        (s.q_star.y_p0() - 0.354).abs() < 0.02,
        "{}",
        s.q_star.y_p0()
    );

    let s = solve_for_target(&Q_STAR, &cfg, 5.0, Component::YP0, None, 1e-10).unwrap();
    let y = f(&s.q_star, &cfg);
    eprintln!("y_p0 -> 5: y_p0* = {:.9} (f = {y:.12})", s.q_star.y_p0());
    assert!((y - 5.0).abs() < 1e-10);
    assert!(s.q_star.y_p0() > 0.0 && s.q_star.y_p0() < 2.0);
    for c in Component::ALL {
        if c != Component::YP0 {
            assert_eq!(s.q_star.get(c), Q_STAR.get(c));
        }
    }
}

#[test]
fn solve_thesis_model() {
    let cfg = thesis();
    let s = solve_for_target(&Q_STAR, &cfg, 7.0, Component::KappaA, None, 1e-10).unwrap();
    let y = f(&s.q_star, &cfg);
    eprintln!("thesis kappa_a* = {:.9} (f = {y:.12})", s.q_star.kappa_a());
    assert!((y - 7.0).abs() < 1e-10);
    match solve_for_target(&Q_STAR, &cfg, 7.0, Component::YP0, None, 1e-10) {
        Ok(s) => {
            let y = f(&s.q_star, &cfg);
            eprintln!("thesis y_p0* = {:.9} (f = {y:.12})", s.q_star.y_p0());
            assert!((y - 7.0).abs() < 1e-10);
        }
        Err(SolveForError::Discontinuous {
            vary,
            at,
            left,
            right,
        }) => {
            eprintln!("thesis y_p0: jump at {at}: {left} -> {right}");
            assert_eq!(vary, Component::YP0);
            assert!((left - 7.0) * (right - 7.0) < 0.0, "jump must straddle 7");
        }
        Err(e) => panic!("unexpected {e:?}"),
    }
}

#[test]
fn solve_rejects_bad_ranges_and_failing_start() {
    let cfg = lagrange();
    for (lo, hi) in [
        (5.0, 5.0),
        (6.0, 5.0),
        (f64::NAN, 20.0),
        (0.0, f64::NAN),
        (0.0, f64::INFINITY),
        (f64::NEG_INFINITY, 1.0),
    ] {
        match solve_for_target(&Q_STAR, &cfg, 7.0, Component::KappaA, Some((lo, hi)), 1e-10) {
            Err(SolveForError::BadRange { vary, .. }) => assert_eq!(vary, Component::KappaA),
            other => panic!("range ({lo}, {hi}): expected BadRange, got {other:?}"),
        }
    }
    for target in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let e = solve_for_target(&Q_STAR, &cfg, target, Component::KappaA, None, 1e-10);
        match e {
            Err(SolveForError::BadTarget { target: t }) => {
                assert_eq!(t.to_bits(), target.to_bits())
            }
            other => panic!("target {target}: expected BadTarget, got {other:?}"),
        }
    }
    // A tolerance must be finite and > 0: inf used to accept the start
    // (y_final 5.648 for a target of 7), 0, -1 and NaN to end in a bogus
    // "jump" report.
    for tol in [f64::INFINITY, 0.0, -1.0, f64::NAN, -0.0] {
        match solve_for_target(&Q_STAR, &cfg, 7.0, Component::KappaA, None, tol) {
            Err(SolveForError::BadTolerance { tol: t }) => {
                assert_eq!(t.to_bits(), tol.to_bits());
                assert!(SolveForError::BadTolerance { tol }
                    .to_string()
                    .contains("finite and > 0"));
            }
            other => panic!("tol {tol}: expected BadTolerance, got {other:?}"),
        }
    }
    // The default tolerance is the integrator's accuracy at the target.
    assert_eq!(default_tolerance(&cfg, 7.0), 7.0 * cfg.solver.ode.rtol);
    assert_eq!(default_tolerance(&cfg, 0.0), cfg.solver.ode.atol);
    // y_p0 = 3 m is beyond the reach 2 L: the start cannot be evaluated.
    let far = with(&Q_STAR, 6, 3.0);
    match solve_for_target(&far, &cfg, 7.0, Component::KappaA, None, 1e-10) {
        Err(SolveForError::Start(ShotError::InvalidInput { field, .. })) => {
            assert_eq!(field, "y_p0")
        }
        other => panic!("expected Start(InvalidInput), got {other:?}"),
    }
    // The target already met at the start: one evaluation, q unchanged.
    let f0 = f(&Q_STAR, &cfg);
    let s = solve_for_target(&Q_STAR, &cfg, f0, Component::CO, None, 1e-10).unwrap();
    assert_eq!((s.q_star, s.evaluations), (Q_STAR, 1));
}
