//! Accuracy of the own sine and cosine (`airgem_core::sincos`) against the
//! platform's `f64::sin_cos` and against a double-double reference.

use airgem_core::sincos::{sin_cos, RANGE};

mod common;
use common::uniform_stream;

/// Distance in units in the last place between two finite doubles.
fn ulps(a: f64, b: f64) -> u64 {
    let key = |x: f64| {
        let i = x.to_bits() as i64;
        if i < 0 {
            i64::MIN - i
        } else {
            i
        }
    };
    key(a).abs_diff(key(b))
}

/// Points a step of `k` ulps away from the doubles nearest to n pi/2.
fn near_multiples(limit: f64) -> Vec<f64> {
    let mut v = Vec::new();
    let mut n = 0.0;
    while n * std::f64::consts::FRAC_PI_2 <= limit {
        let c = n * std::f64::consts::FRAC_PI_2;
        for k in -64i64..=64 {
            let b = (c.to_bits() as i64 + k) as u64;
            for x in [f64::from_bits(b), -f64::from_bits(b)] {
                if x.is_finite() && x.abs() <= limit {
                    v.push(x);
                }
            }
        }
        n += 1.0;
    }
    v
}

#[test]
fn within_one_ulp_of_the_platform_on_1e7_points() {
    // The relative angle th1 - th2 stays within a few turns; 1e7 points on
    // [-4 pi, 4 pi] plus the doubles next to every multiple of pi/2 there.
    let lim = 4.0 * std::f64::consts::PI;
    let mut u = uniform_stream(7, -lim, lim);
    let mut worst = (0u64, 0u64);
    let mut differ = 0usize;
    let pts: Vec<f64> = (0..10_000_000)
        .map(|_| u())
        .chain(near_multiples(lim))
        .collect();
    for &x in &pts {
        let (s, c) = sin_cos(x);
        let (s0, c0) = x.sin_cos();
        let (ds, dc) = (ulps(s, s0), ulps(c, c0));
        differ += usize::from(ds != 0) + usize::from(dc != 0);
        worst = (worst.0.max(ds), worst.1.max(dc));
    }
    eprintln!(
        "{} points on [-4pi, 4pi]: max |sin - libm| {} ulp, max |cos - libm| {} ulp, {} of {} values differ",
        pts.len(),
        worst.0,
        worst.1,
        differ,
        2 * pts.len()
    );
    assert!(worst.0 <= 1 && worst.1 <= 1, "{worst:?}");
}

// ---- a double-double reference ------------------------------------------

#[derive(Clone, Copy)]
struct Dd(f64, f64);

fn two_sum(a: f64, b: f64) -> Dd {
    let s = a + b;
    let bb = s - a;
    Dd(s, (a - (s - bb)) + (b - bb))
}
fn add(a: Dd, b: Dd) -> Dd {
    let s = two_sum(a.0, b.0);
    let t = two_sum(s.0, s.1 + a.1 + b.1);
    two_sum(t.0, t.1)
}
fn mul(a: Dd, b: Dd) -> Dd {
    let p = a.0 * b.0;
    let e = a.0.mul_add(b.0, -p);
    two_sum(p, e + a.0 * b.1 + a.1 * b.0)
}
fn div_f(a: Dd, b: f64) -> Dd {
    let q = a.0 / b;
    let p = q * b;
    let e = q.mul_add(b, -p);
    let r = ((a.0 - p) - e + a.1) / b;
    two_sum(q, r)
}

/// (sin x, cos x) in double-double, |x| <= 128.
fn dd_sin_cos(x: f64) -> (Dd, Dd) {
    // pi/2 as a sum of three doubles.
    const P: [f64; 3] = [
        std::f64::consts::FRAC_PI_2,
        6.123_233_995_736_766e-17,
        -1.497_384_904_859_169_8e-33,
    ];
    let n = (x / P[0]).round();
    let mut r = Dd(x, 0.0);
    for p in P {
        let np = Dd(n * p, n.mul_add(p, -(n * p)));
        r = add(r, Dd(-np.0, -np.1));
    }
    // Taylor series on |r| <= pi/4 + tiny.
    let r2 = mul(r, r);
    let (mut s, mut c) = (r, Dd(1.0, 0.0));
    let (mut ts, mut tc) = (r, Dd(1.0, 0.0));
    for k in 1..20 {
        let kk = 2.0 * k as f64;
        ts = div_f(mul(ts, r2), -(kk * (kk + 1.0)));
        tc = div_f(mul(tc, r2), -((kk - 1.0) * kk));
        s = add(s, ts);
        c = add(c, tc);
    }
    let q = (n as i64).rem_euclid(4);
    let neg = |a: Dd| Dd(-a.0, -a.1);
    match q {
        0 => (s, c),
        1 => (c, neg(s)),
        2 => (neg(s), neg(c)),
        _ => (neg(c), s),
    }
}

/// Error of `v` against the reference `r`, in ulps of `v`.
fn err_ulps(v: f64, r: Dd) -> f64 {
    let d = (v - r.0) - r.1;
    let ulp = f64::from_bits(v.abs().to_bits() + 1) - v.abs();
    (d / ulp).abs()
}

#[test]
fn faithful_against_a_double_double_reference() {
    let mut report = Vec::new();
    for lim in [4.0 * std::f64::consts::PI, RANGE] {
        let mut u = uniform_stream(11, -lim, lim);
        let pts: Vec<f64> = (0..1_000_000)
            .map(|_| u())
            .chain(near_multiples(lim))
            .collect();
        let (mut own, mut libm) = (0.0f64, 0.0f64);
        for &x in &pts {
            let (rs, rc) = dd_sin_cos(x);
            let (s, c) = sin_cos(x);
            let (s0, c0) = x.sin_cos();
            own = own.max(err_ulps(s, rs)).max(err_ulps(c, rc));
            libm = libm.max(err_ulps(s0, rs)).max(err_ulps(c0, rc));
        }
        report.push(format!(
            "|x| <= {lim:.4}: {} points, max error own {own:.4} ulp, libm {libm:.4} ulp",
            pts.len()
        ));
        assert!(own < 1.0, "not faithful: {own} ulp");
    }
    eprintln!("{}", report.join("\n"));
}

#[test]
fn platform_fallback_outside_the_range() {
    for x in [RANGE * 1.000_001, -200.0, 1e6, 1e22, -3e300] {
        let (s, c) = sin_cos(x);
        let (s0, c0) = x.sin_cos();
        assert_eq!(
            (s.to_bits(), c.to_bits()),
            (s0.to_bits(), c0.to_bits()),
            "{x}"
        );
    }
    for x in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let (s, c) = sin_cos(x);
        assert!(s.is_nan() && c.is_nan());
    }
    // Exact values at 0 and signed zeros.
    assert_eq!(sin_cos(0.0), (0.0, 1.0));
    assert!(sin_cos(-0.0).0.is_sign_negative());
}

#[test]
fn atan2_and_acos_against_the_platform() {
    use airgem_core::atan::{acos, atan2};
    let mut u = uniform_stream(13, -3.0, 3.0);
    let mut worst = 0;
    for _ in 0..1_000_000 {
        let (y, x) = (u(), u());
        worst = worst.max(ulps(atan2(y, x), y.atan2(x)));
    }
    for (y, x) in [
        (0.0, -1.0),
        (-0.0, -1.0),
        (0.0, 1.0),
        (1.0, 0.0),
        (-1.0, 0.0),
        (1e-300, -1.0),
        (1e300, 1e-10),
    ] {
        worst = worst.max(ulps(atan2(y, x), y.atan2(x)));
    }
    let mut u = uniform_stream(17, -1.0, 1.0);
    let mut worst_acos = 0;
    for _ in 0..1_000_000 {
        let c = u();
        worst_acos = worst_acos.max(ulps(acos(c), c.acos()));
    }
    eprintln!("atan2: max {worst} ulp from the platform on 1e6 points of [-3, 3]^2; acos: max {worst_acos} ulp on 1e6 points of [-1, 1]");
    assert!(worst <= 1, "atan2 {worst} ulp");
    assert!(worst_acos <= 4, "acos {worst_acos} ulp");
}
