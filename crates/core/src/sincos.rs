//! Sine and cosine built only from IEEE-754 `+ - *` (round to nearest), so
//! that the same binary gives the same bits on every machine and in every
//! SIMD lane.
//!
//! The method is fdlibm's (as in musl's `__rem_pio2`, `__sin`, `__cos`):
//! the argument is reduced by the nearest multiple n of pi/2 with a
//! Cody-Waite split of pi/2 into a 33-bit, a 33-bit and a 53-bit part (the
//! products with n are exact for |n| < 2^20), giving the reduced argument as
//! an unevaluated sum y0 + y1 (about 118 bits of pi/2 in all); the two
//! polynomial kernels on [-pi/4, pi/4] have a relative error below 2^-58.
//! The results are within 1 ulp of the exact values (the tests measure 1e7
//! points against glibc and against a double-double reference).
//!
//! For |x| > [`RANGE`] (and for NaN and infinities) the reduction above is
//! not accurate enough and [`sin_cos`] falls back to the platform's
//! `f64::sin_cos` (the same function for the scalar path and every lane).

#![allow(clippy::excessive_precision)]

use crate::lanes::Lane;

/// Largest |x| (rad) computed here rather than by the platform library.
pub const RANGE: f64 = 128.0;

/// 1.5 * 2^52: adding and subtracting it rounds to an integer.
const TOINT: f64 = 1.5 / f64::EPSILON;
/// 2/pi.
const INVPIO2: f64 = std::f64::consts::FRAC_2_PI;
/// First 33 bits of pi/2.
const PIO2_1: f64 = 1.570_796_326_734_125_614_17;
/// Next 33 bits of pi/2.
const PIO2_2: f64 = 6.077_100_506_303_965_976_60e-11;
/// pi/2 - PIO2_1 - PIO2_2 to 53 bits.
const PIO2_2T: f64 = 2.022_266_248_795_950_631_54e-21;

const S1: f64 = -1.666_666_666_666_663_243_48e-1;
const S2: f64 = 8.333_333_333_322_489_461_24e-3;
const S3: f64 = -1.984_126_982_985_794_931_34e-4;
const S4: f64 = 2.755_731_370_707_006_767_89e-6;
const S5: f64 = -2.505_076_025_340_686_341_95e-8;
const S6: f64 = 1.589_690_995_211_550_102_21e-10;

const C1: f64 = 4.166_666_666_666_660_190_37e-2;
const C2: f64 = -1.388_888_888_887_410_957_49e-3;
const C3: f64 = 2.480_158_728_947_672_941_78e-5;
const C4: f64 = -2.755_731_435_139_066_330_35e-7;
const C5: f64 = 2.087_572_321_298_174_827_90e-9;
const C6: f64 = -1.135_964_755_778_819_482_65e-11;

/// (sin x, cos x) for |x| <= RANGE, lane by lane, with the same operations
/// in the same order for every lane type.
#[inline(always)]
fn kernel<V: Lane>(x: V) -> (V, V) {
    // n = nearest integer to x / (pi/2); its two low bits are those of t.
    let t = x * INVPIO2 + TOINT;
    let n = t - TOINT;
    let (q0, q1) = t.low_bits();
    // x - n pi/2 = y0 + y1 (two Cody-Waite rounds; n * PIO2_1 and
    // n * PIO2_2 are exact).
    let r = x - n * PIO2_1;
    let w = n * PIO2_2;
    let r2 = r - w;
    let w2 = n * PIO2_2T - ((r - r2) - w);
    let y0 = r2 - w2;
    let y1 = (r2 - y0) - w2;

    let z = y0 * y0;
    let zz = z * z;
    // __sin(y0, y1, 1)
    let rs = z * (z * S4 + S3) + S2 + z * zz * (z * S6 + S5);
    let v = z * y0;
    let s = y0 - ((z * (y1 * 0.5 - v * rs) - y1) - v * S1);
    // __cos(y0, y1)
    let rc = z * (z * (z * C3 + C2) + C1) + zz * zz * (z * (z * C6 + C5) + C4);
    let hz = z * 0.5;
    let wc = -hz + 1.0;
    let c = wc + (((-wc + 1.0) - hz) + (z * rc - y0 * y1));

    // Quadrant n mod 4: (s, c), (c, -s), (-s, -c), (-c, s).
    let sin = V::select(q0, c, s);
    let cos = V::select(q0, s, c);
    let sin = V::select(q1, -sin, sin);
    let cos = V::select(V::xor(q0, q1), -cos, cos);
    (sin, cos)
}

/// (sin x, cos x), x in rad: the own kernel for |x| <= [`RANGE`], the
/// platform's `f64::sin_cos` otherwise.
#[inline(always)]
pub fn sin_cos(x: f64) -> (f64, f64) {
    if x.abs() <= RANGE {
        kernel(x)
    } else {
        f64::sin_cos(x)
    }
}

/// [`sin_cos`] lane by lane: the kernel on all lanes, then the fallback for
/// the lanes outside [`RANGE`] (each the same call the scalar path makes).
#[inline(always)]
pub fn sin_cos_lanes<V: Lane>(x: V) -> (V, V) {
    let (mut s, mut c) = kernel(x);
    let outside = V::not(x.abs().le(V::splat(RANGE)));
    if V::any(outside) {
        for i in 0..V::W {
            if V::test(outside, i) {
                let (si, ci) = f64::sin_cos(x.get(i));
                s.set(i, si);
                c.set(i, ci);
            }
        }
    }
    (s, c)
}
