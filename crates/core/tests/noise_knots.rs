//! The motor noise's generator (`airgem_core::noise`): its knot values
//! are N(0, 1) (mean, variance, a tail probability, the fourth moment and
//! the lag-1 correlation within their sampling error) and bit-stable
//! (pinned values).

use airgem_core::noise::{knot_values, uniform};

#[test]
fn knots_are_standard_normal_and_bit_stable() {
    // 4 x 100,000 values: the mean's standard error is 1/sqrt(N) = 1.6e-3,
    // the variance's sqrt(2/N) = 2.2e-3, P(|z| < 1) = 0.6827's binomial
    // sqrt(p (1 - p) / N) = 7.4e-4, the lag-1 correlation's 1/sqrt(N):
    // each is asserted within 5 standard errors.
    let (keys, knots) = (100u64, 1000u64);
    let n = (keys * knots * 4) as f64;
    let (mut s1, mut s2, mut inside, mut lag, mut s4) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for key in 0..keys {
        let mut prev = [0.0; 4];
        for k in 0..knots {
            let v = knot_values(key.wrapping_mul(0x1234_5678_9abc_def1), k);
            for (j, z) in v.iter().enumerate() {
                s1 += z;
                s2 += z * z;
                s4 += z * z * z * z;
                if z.abs() < 1.0 {
                    inside += 1.0;
                }
                lag += z * prev[j];
                assert!(z.is_finite() && z.abs() < 8.7);
            }
            prev = v;
        }
    }
    let mean = s1 / n;
    let var = s2 / n - mean * mean;
    let p1 = inside / n;
    let rho = lag / n;
    let kurt = s4 / n;
    println!("knots: mean {mean:.2e}, variance {var:.5}, P(|z|<1) {p1:.5}, lag-1 {rho:.2e}, E z^4 {kurt:.4}");
    assert!(mean.abs() < 5.0 / n.sqrt(), "{mean}");
    assert!((var - 1.0).abs() < 5.0 * (2.0 / n).sqrt(), "{var}");
    assert!(
        (p1 - 0.682_689_492).abs() < 5.0 * (0.6827 * 0.3173 / n).sqrt(),
        "{p1}"
    );
    assert!(rho.abs() < 5.0 / n.sqrt(), "{rho}");
    // E z^4 = 3, its standard error sqrt(96 / N) = 0.015.
    assert!((kurt - 3.0).abs() < 5.0 * (96.0 / n).sqrt(), "{kurt}");
    // The uniforms never reach 0 or 1.
    assert!((0..1000).all(|k| {
        let u = uniform(3, k, 1, 0);
        u > 0.0 && u < 1.0
    }));
    // Pinned bits (the same on every platform, lane and build).
    let pins: [(u64, u64, [u64; 4]); 3] = PINS;
    for (key, k, want) in pins {
        let got = knot_values(key, k).map(f64::to_bits);
        assert_eq!(
            got,
            want,
            "knot_values({key}, {k}) = {:?}",
            knot_values(key, k)
        );
    }
}

const PINS: [(u64, u64, [u64; 4]); 3] = [
    (
        0,
        0,
        [
            13831554222091322094,
            13822002611994584332,
            4581171528403672535,
            4595295649413157552,
        ],
    ),
    (
        1,
        7,
        [
            13833494290255132857,
            13835377612406624694,
            13825633403274305733,
            4605038070937854392,
        ],
    ),
    (
        u64::MAX,
        123_456,
        [
            13835617605091297284,
            13818444768887286114,
            4602981787610113710,
            4611211565152578323,
        ],
    ),
];
