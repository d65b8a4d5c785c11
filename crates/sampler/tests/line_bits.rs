//! The line task's draws are pinned bit for bit: a digest of every f64 the
//! noise model gives (draws, moments, covariance, mean offset) over many
//! (seed, level, shot), every distribution, correlated and not, taken from
//! the sampler before it took the task's n (commit 2ed6e1a). A change that
//! alters any bit of any line-task sample fails here.

use airgem_core::task::{TaskVector, N_TASK};
use airgem_sampler::{Distribution, NoiseModel};
use nalgebra::DMatrix;

mod common;
use common::bits;

/// FNV-1a over the bits of the f64s fed to it.
struct Digest(u64);

impl Digest {
    fn new() -> Digest {
        Digest(0xcbf2_9ce4_8422_2325)
    }
    fn add(&mut self, x: f64) {
        for b in x.to_bits().to_le_bytes() {
            self.0 ^= u64::from(b);
            self.0 = self.0.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
}

/// The noise models pinned: every distribution with all seven components,
/// with a subset, and the Gaussian with a correlation.
pub fn models() -> Vec<(&'static str, NoiseModel)> {
    let all = [
        Some(0.5),
        Some(0.25),
        Some(0.7),
        Some(0.1),
        Some(0.05),
        Some(0.02),
        Some(0.01),
    ];
    let some = [
        Some(0.5),
        None,
        Some(0.7),
        None,
        Some(0.05),
        None,
        Some(0.01),
    ];
    #[rustfmt::skip]
    let rho = DMatrix::from_row_slice(4, 4, &[
         1.0, 0.3, -0.2, 0.1,
         0.3, 1.0, 0.4, 0.0,
        -0.2, 0.4, 1.0, -0.5,
         0.1, 0.0, -0.5, 1.0,
    ]);
    let mut out = Vec::new();
    for d in Distribution::ALL {
        out.push((d.name(), NoiseModel::new(d, all, None).unwrap()));
        out.push((d.name(), NoiseModel::new(d, some, None).unwrap()));
    }
    out.push((
        "gaussian-correlated",
        NoiseModel::new(Distribution::Gaussian, some, Some(rho)).unwrap(),
    ));
    out
}

/// The nominal vectors: Table 3, and one with every sign flipped and a zero.
fn q_stars() -> [TaskVector; 2] {
    let mut other = TaskVector::TABLE3;
    for v in &mut other.0 {
        *v = -*v;
    }
    other.0[3] = 0.0;
    [TaskVector::TABLE3, other]
}

fn digest() -> u64 {
    let mut h = Digest::new();
    for (_, m) in models() {
        for v in m.sigma().into_iter().chain(m.mean_offset()) {
            h.add(v);
        }
        for v in m.covariance().iter() {
            h.add(*v);
        }
        for q in q_stars() {
            for mult in [0.0, 0.3, 1.0, 4.0] {
                let mo = m.moments(&q, mult);
                for v in mo
                    .mean
                    .iter()
                    .chain(&mo.skewness)
                    .chain(&mo.excess_kurtosis)
                {
                    h.add(*v);
                }
                for row in mo.factor {
                    for v in row {
                        h.add(v);
                    }
                }
            }
            for seed in [0, 1, 42, u64::MAX] {
                for level in 0..3 {
                    for shot in 0..60 {
                        for mult in [0.3, 4.0] {
                            for v in m.draw(&q, mult, seed, level, shot).0 {
                                h.add(v);
                            }
                        }
                    }
                }
            }
        }
    }
    h.0
}

#[test]
fn line_draws_moments_and_covariances_are_the_pinned_bits() {
    let got = digest();
    assert_eq!(got, PINNED_DIGEST, "digest {got:#018x}");
}

/// A few exact draws, shot (42, 3, 17) at multiplier 2 around Table 3, as
/// f64 bits in task order.
#[test]
fn line_draws_of_one_shot_are_the_pinned_bits() {
    let got: Vec<[u64; N_TASK]> = models()
        .iter()
        .map(|(_, m)| bits(&m.draw(&TaskVector::TABLE3, 2.0, 42, 3, 17)))
        .collect();
    if std::env::var_os("AIRGEM_PRINT_PINS").is_some() {
        for g in &got {
            println!("{:#018x?},", g);
        }
    }
    assert_eq!(got, PINNED_DRAWS.to_vec());
}

const PINNED_DIGEST: u64 = 0x4f5d_db0f_f4c1_4829;

#[rustfmt::skip]
const PINNED_DRAWS: [[u64; N_TASK]; 9] = [
[
    0x4027f48d86183d65,
    0x4013cb6ca92b7580,
    0x40216374701f0453,
    0x40147dab72092351,
    0x3fe49b479ddd728f,
    0xbff8af261e25bff0,
    0x3fdd30fd326956be,
],
[
    0x4027f48d86183d65,
    0x4014000000000000,
    0x4023b664ecd6714d,
    0x4014000000000000,
    0x3fe4244e89623bd4,
    0xbff7205bc01a36e3,
    0x3fdd5e2a7aa7cfa7,
],
[
    0x4025cf42434776b4,
    0x4014eded77fa048f,
    0x40245895e512401c,
    0x401480f46b134776,
    0x3fe7377a5b549847,
    0xbff71767b9d022d9,
    0x3fddc6e0301bae0b,
],
[
    0x4025cf42434776b4,
    0x4014000000000000,
    0x40254d1941913995,
    0x4014000000000000,
    0x3fe78599582f1271,
    0xbff7205bc01a36e3,
    0x3fdd636c091e6fe1,
],
[
    0x405210707821ca41,
    0x4012ffc1badc8c75,
    0x4005ad6fefaf18c4,
    0x40169c88424c4422,
    0x3fe5600b00fd6f2d,
    0xbff4fb1e22294fea,
    0x3fdcdb0c9aac9b2f,
],
[
    0x405210707821ca41,
    0x4014000000000000,
    0x40215267629020ca,
    0x4014000000000000,
    0x3fe511257c81c81f,
    0xbff7205bc01a36e3,
    0x3fdcef723c3a0a2a,
],
[
    0x4022ac99403026c5,
    0x40175b0075d198ce,
    0x4021eeb961d2233e,
    0x401406659fa30186,
    0x3fe995b441475604,
    0xbff7c5e4111fc9d0,
    0x3fdb1dd33344eb30,
],
[
    0x4022ac99403026c5,
    0x4014000000000000,
    0x4028b29a3e8bd5ee,
    0x4014000000000000,
    0x3fe4c378c22ef173,
    0xbff7205bc01a36e3,
    0x3fdc9f545d379994,
],
[
    0x4027f48d86183d65,
    0x4014000000000000,
    0x4025630e883faea3,
    0x4014000000000000,
    0x3fe3281a42a4bfdf,
    0xbff7205bc01a36e3,
    0x3fde24c7dc6c3d88,
],
];
