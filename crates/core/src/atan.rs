//! Arctangent and arccosine from IEEE-754 `+ - * /` and `sqrt` only
//! (fdlibm's `atan` and `atan2`, as in musl), so that the strike threshold
//! d* and the strike angle beta have the same bits on every machine. For
//! NaN or infinite arguments [`atan2`] falls back to the platform's.
#![allow(clippy::excessive_precision)]

const ATANHI: [f64; 4] = [
    4.636_476_090_008_060_935_15e-1,
    std::f64::consts::FRAC_PI_4,
    9.827_937_232_473_290_540_82e-1,
    std::f64::consts::FRAC_PI_2,
];
const ATANLO: [f64; 4] = [
    2.269_877_745_296_168_709_24e-17,
    3.061_616_997_868_383_017_93e-17,
    1.390_331_103_123_099_845_16e-17,
    6.123_233_995_736_766_035_87e-17,
];
const AT: [f64; 11] = [
    3.333_333_333_333_293_180_27e-1,
    -1.999_999_999_987_648_324_76e-1,
    1.428_571_427_250_346_637_11e-1,
    -1.111_111_040_546_235_578_80e-1,
    9.090_887_133_436_506_561_96e-2,
    -7.691_876_205_044_829_994_95e-2,
    6.661_073_137_387_531_206_69e-2,
    -5.833_570_133_790_573_486_45e-2,
    4.976_877_994_615_932_360_17e-2,
    -3.653_157_274_421_691_552_70e-2,
    1.628_582_011_536_578_236_23e-2,
];
const PI: f64 = std::f64::consts::PI;
const PI_LO: f64 = 1.224_646_799_147_353_207_2e-16;

/// Arctangent of a finite x, rad, in (-pi/2, pi/2) (within 1 ulp).
pub fn atan(x: f64) -> f64 {
    let ax = x.abs();
    if ax >= 7.378_697_629_483_820_646_4e19 {
        // |x| >= 2^66
        return (ATANHI[3] + ATANLO[3]).copysign(x);
    }
    let (id, t) = if ax < 0.4375 {
        if ax < 7.450_580_596_923_828_125e-9 {
            // |x| < 2^-27
            return x;
        }
        (None, x)
    } else if ax < 1.1875 {
        if ax < 0.6875 {
            (Some(0), (2.0 * ax - 1.0) / (2.0 + ax))
        } else {
            (Some(1), (ax - 1.0) / (ax + 1.0))
        }
    } else if ax < 2.4375 {
        (Some(2), (ax - 1.5) / (1.0 + 1.5 * ax))
    } else {
        (Some(3), -1.0 / ax)
    };
    let z = t * t;
    let w = z * z;
    let s1 = z * (AT[0] + w * (AT[2] + w * (AT[4] + w * (AT[6] + w * (AT[8] + w * AT[10])))));
    let s2 = w * (AT[1] + w * (AT[3] + w * (AT[5] + w * (AT[7] + w * AT[9]))));
    match id {
        None => t - t * (s1 + s2),
        Some(i) => (ATANHI[i] - ((t * (s1 + s2) - ATANLO[i]) - t)).copysign(x),
    }
}

/// Four-quadrant arctangent of y/x, rad, in [-pi, pi] (within 1 ulp for
/// finite arguments; the platform's `atan2` for NaN or infinities).
pub fn atan2(y: f64, x: f64) -> f64 {
    if !(x.is_finite() && y.is_finite()) {
        return y.atan2(x);
    }
    if x == 1.0 {
        return atan(y);
    }
    let m = u8::from(y.is_sign_negative()) | (u8::from(x.is_sign_negative()) << 1);
    if y == 0.0 {
        return match m {
            0 | 1 => y,
            2 => PI,
            _ => -PI,
        };
    }
    if x == 0.0 {
        return (PI / 2.0).copysign(y);
    }
    let exp = |v: f64| ((v.to_bits() >> 52) & 0x7ff) as i64;
    let k = exp(y) - exp(x);
    let (z, m) = if k > 60 {
        (PI / 2.0 + 0.5 * PI_LO, m & 1)
    } else if x < 0.0 && k < -60 {
        (0.0, m)
    } else {
        (atan((y / x).abs()), m)
    };
    match m {
        0 => z,
        1 => -z,
        2 => PI - (z - PI_LO),
        _ => (z - PI_LO) - PI,
    }
}

/// Arccosine of c in [-1, 1], rad, in [0, pi]: atan2(sqrt((1-c)(1+c)), c)
/// (within a few ulp).
pub fn acos(c: f64) -> f64 {
    atan2(((1.0 - c) * (1.0 + c)).sqrt(), c)
}
