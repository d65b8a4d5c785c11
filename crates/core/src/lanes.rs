//! Numbers that carry several independent shots side by side ("lanes").
//!
//! [`Real`] is the arithmetic the equations of motion need (`+ - * /`, a
//! constant, `sin_cos`); every [`Scalar`] is one. [`Lane`] adds what the
//! batched integrator needs: lane-wise comparisons, masks, selection, square
//! root. Every operation of every implementation is lane-wise and is the
//! IEEE-754 operation of the same name in round-to-nearest (no fused
//! multiply-add, no reassociation), so a lane computes bit for bit what the
//! scalar `f64` implementation computes for the same inputs.
//!
//! Implementations: `f64` (1 lane, the scalar path); [`Portable`] (N lanes
//! in a plain `[f64; N]`, every operation written lane by lane in portable
//! Rust, which the compiler lowers to the target's base vector instructions:
//! SSE2 on x86-64, NEON on aarch64); and on x86-64 `F64x4` (AVX2, 4 lanes)
//! and `F64x8` (AVX-512F, 8 lanes). Those two are private to the crate:
//! their safe methods execute vector instructions, so only `crate::batch`,
//! which checks the CPU first, may use them.

use crate::scalar::Scalar;
use std::fmt::Debug;
use std::ops::{Add, Div, Mul, Neg, Sub};

/// The arithmetic of the equations of motion: a field with constants from
/// `f64` and a sine-cosine.
pub trait Real:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + Add<f64, Output = Self>
    + Sub<f64, Output = Self>
    + Mul<f64, Output = Self>
    + Div<f64, Output = Self>
{
    /// A constant.
    fn from_f64(x: f64) -> Self;
    /// Sine and cosine of an angle in rad.
    fn sin_cos(self) -> (Self, Self);
    /// `if self < o { a } else { b }`, lane by lane (on the real parts for
    /// a [`Scalar`]): a piecewise law's choice of piece, taken per lane.
    fn if_lt(self, o: Self, a: Self, b: Self) -> Self;
}

impl<S: Scalar> Real for S {
    #[inline(always)]
    fn from_f64(x: f64) -> Self {
        S::cst(x)
    }
    #[inline(always)]
    fn sin_cos(self) -> (Self, Self) {
        Scalar::sin_cos(self)
    }
    #[inline(always)]
    fn if_lt(self, o: Self, a: Self, b: Self) -> Self {
        if self.re() < o.re() {
            a
        } else {
            b
        }
    }
}

/// A vector of `W` independent `f64` lanes with lane-wise IEEE operations.
pub trait Lane: Real + Debug {
    /// Number of lanes.
    const W: usize;
    /// One boolean per lane.
    type Mask: Copy + Debug;

    /// All lanes equal to `x`.
    fn splat(x: f64) -> Self;
    /// Lane `i`.
    fn get(self, i: usize) -> f64;
    /// Set lane `i` to `v`.
    fn set(&mut self, i: usize, v: f64);
    /// Square root (correctly rounded).
    fn sqrt(self) -> Self;
    /// Absolute value.
    fn abs(self) -> Self;
    /// `if self > o { self } else { o }` per lane (x86 `maxpd` semantics).
    fn max(self, o: Self) -> Self;
    /// `if self < o { self } else { o }` per lane (x86 `minpd` semantics).
    fn min(self, o: Self) -> Self;
    /// `self < o` per lane (false if either is NaN).
    fn lt(self, o: Self) -> Self::Mask;
    /// `self <= o` per lane (false if either is NaN).
    fn le(self, o: Self) -> Self::Mask;
    /// `self == o` per lane (false if either is NaN).
    fn eq(self, o: Self) -> Self::Mask;
    /// `m ? a : b` per lane.
    fn select(m: Self::Mask, a: Self, b: Self) -> Self;
    /// Bits 0 and 1 of each lane's IEEE bit pattern (for quadrant numbers
    /// produced by the 1.5 * 2^52 rounding trick).
    fn low_bits(self) -> (Self::Mask, Self::Mask);
    /// Lane-wise and.
    fn and(a: Self::Mask, b: Self::Mask) -> Self::Mask;
    /// Lane-wise or.
    fn or(a: Self::Mask, b: Self::Mask) -> Self::Mask;
    /// Lane-wise exclusive or.
    fn xor(a: Self::Mask, b: Self::Mask) -> Self::Mask;
    /// Lane-wise not.
    fn not(a: Self::Mask) -> Self::Mask;
    /// Is any lane set?
    fn any(m: Self::Mask) -> bool;
    /// Is lane `i` set?
    fn test(m: Self::Mask, i: usize) -> bool;
    /// A mask with lane `i` set to `v(i)`.
    fn mask_from(v: impl FnMut(usize) -> bool) -> Self::Mask;

    /// Finite (not NaN, not infinite) per lane.
    #[inline(always)]
    fn finite(self) -> Self::Mask {
        self.abs().lt(Self::splat(f64::INFINITY))
    }
}

impl Lane for f64 {
    const W: usize = 1;
    type Mask = bool;

    #[inline(always)]
    fn splat(x: f64) -> Self {
        x
    }
    #[inline(always)]
    fn get(self, _i: usize) -> f64 {
        self
    }
    #[inline(always)]
    fn set(&mut self, _i: usize, v: f64) {
        *self = v;
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        f64::abs(self)
    }
    #[inline(always)]
    fn max(self, o: Self) -> Self {
        if self > o {
            self
        } else {
            o
        }
    }
    #[inline(always)]
    fn min(self, o: Self) -> Self {
        if self < o {
            self
        } else {
            o
        }
    }
    #[inline(always)]
    fn lt(self, o: Self) -> bool {
        self < o
    }
    #[inline(always)]
    fn le(self, o: Self) -> bool {
        self <= o
    }
    #[inline(always)]
    fn eq(self, o: Self) -> bool {
        self == o
    }
    #[inline(always)]
    fn select(m: bool, a: Self, b: Self) -> Self {
        if m {
            a
        } else {
            b
        }
    }
    #[inline(always)]
    fn low_bits(self) -> (bool, bool) {
        let b = self.to_bits();
        (b & 1 != 0, b & 2 != 0)
    }
    #[inline(always)]
    fn and(a: bool, b: bool) -> bool {
        a & b
    }
    #[inline(always)]
    fn or(a: bool, b: bool) -> bool {
        a | b
    }
    #[inline(always)]
    fn xor(a: bool, b: bool) -> bool {
        a ^ b
    }
    #[inline(always)]
    fn not(a: bool) -> bool {
        !a
    }
    #[inline(always)]
    fn any(m: bool) -> bool {
        m
    }
    #[inline(always)]
    fn test(m: bool, _i: usize) -> bool {
        m
    }
    #[inline(always)]
    fn mask_from(mut v: impl FnMut(usize) -> bool) -> bool {
        v(0)
    }
}

/// `N` lanes in a plain array: every operation is the `f64` operation of
/// the same name applied lane by lane, written in portable Rust (no
/// intrinsics, no `unsafe`). Rust never contracts `a * b + c` into a fused
/// multiply-add nor reassociates, so each lane is bit for bit the `f64`
/// path by construction; the loops over `N` are lowered to the target's base
/// vector instructions (SSE2 on x86-64, NEON on aarch64, both part of the
/// base instruction set, so no run-time check is needed). Masks are one
/// `u64` per lane, all ones (true) or zero (false).
#[derive(Clone, Copy, Debug)]
#[repr(C, align(16))]
pub struct Portable<const N: usize>(pub [f64; N]);

/// All ones (true) or zero (false).
#[inline(always)]
fn mask_bit(b: bool) -> u64 {
    if b {
        u64::MAX
    } else {
        0
    }
}

impl<const N: usize> Portable<N> {
    /// `f(a_i, b_i)` in every lane.
    #[inline(always)]
    fn zip(self, o: Self, f: impl Fn(f64, f64) -> f64) -> Self {
        let mut r = self.0;
        for (a, b) in r.iter_mut().zip(o.0) {
            *a = f(*a, b);
        }
        Portable(r)
    }

    /// `f(a_i)` in every lane.
    #[inline(always)]
    fn each(self, f: impl Fn(f64) -> f64) -> Self {
        let mut r = self.0;
        for v in r.iter_mut() {
            *v = f(*v);
        }
        Portable(r)
    }

    /// The mask of `f(a_i, b_i)`.
    #[inline(always)]
    fn cmp(self, o: Self, f: impl Fn(f64, f64) -> bool) -> [u64; N] {
        let mut m = [0; N];
        for ((m, a), b) in m.iter_mut().zip(self.0).zip(o.0) {
            *m = mask_bit(f(a, b));
        }
        m
    }

    /// `f(m_i, n_i)` on two masks.
    #[inline(always)]
    fn mask_zip(a: [u64; N], b: [u64; N], f: impl Fn(u64, u64) -> u64) -> [u64; N] {
        let mut m = a;
        for (x, y) in m.iter_mut().zip(b) {
            *x = f(*x, y);
        }
        m
    }
}

macro_rules! portable_binop {
    ($tr:ident, $f:ident, $op:tt) => {
        impl<const N: usize> $tr for Portable<N> {
            type Output = Self;
            #[inline(always)]
            fn $f(self, o: Self) -> Self {
                self.zip(o, |a, b| a $op b)
            }
        }
        impl<const N: usize> $tr<f64> for Portable<N> {
            type Output = Self;
            #[inline(always)]
            fn $f(self, o: f64) -> Self {
                self.each(|a| a $op o)
            }
        }
    };
}
portable_binop!(Add, add, +);
portable_binop!(Sub, sub, -);
portable_binop!(Mul, mul, *);
portable_binop!(Div, div, /);

impl<const N: usize> Neg for Portable<N> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        self.each(|a| -a)
    }
}

impl<const N: usize> Real for Portable<N> {
    #[inline(always)]
    fn from_f64(x: f64) -> Self {
        Portable([x; N])
    }
    #[inline(always)]
    fn sin_cos(self) -> (Self, Self) {
        crate::sincos::sin_cos_lanes(self)
    }
    #[inline(always)]
    fn if_lt(self, o: Self, a: Self, b: Self) -> Self {
        Self::select(self.lt(o), a, b)
    }
}

impl<const N: usize> Lane for Portable<N> {
    const W: usize = N;
    type Mask = [u64; N];

    #[inline(always)]
    fn splat(x: f64) -> Self {
        Portable([x; N])
    }
    #[inline(always)]
    fn get(self, i: usize) -> f64 {
        self.0[i]
    }
    #[inline(always)]
    fn set(&mut self, i: usize, v: f64) {
        self.0[i] = v;
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        self.each(f64::sqrt)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        self.each(f64::abs)
    }
    #[inline(always)]
    fn max(self, o: Self) -> Self {
        self.zip(o, |a, b| if a > b { a } else { b })
    }
    #[inline(always)]
    fn min(self, o: Self) -> Self {
        self.zip(o, |a, b| if a < b { a } else { b })
    }
    #[inline(always)]
    fn lt(self, o: Self) -> [u64; N] {
        self.cmp(o, |a, b| a < b)
    }
    #[inline(always)]
    fn le(self, o: Self) -> [u64; N] {
        self.cmp(o, |a, b| a <= b)
    }
    #[inline(always)]
    fn eq(self, o: Self) -> [u64; N] {
        self.cmp(o, |a, b| a == b)
    }
    #[inline(always)]
    fn select(m: [u64; N], a: Self, b: Self) -> Self {
        let mut r = b.0;
        for ((r, a), m) in r.iter_mut().zip(a.0).zip(m) {
            *r = f64::from_bits((a.to_bits() & m) | (r.to_bits() & !m));
        }
        Portable(r)
    }
    #[inline(always)]
    fn low_bits(self) -> ([u64; N], [u64; N]) {
        let b0 = std::array::from_fn(|i| mask_bit(self.0[i].to_bits() & 1 != 0));
        let b1 = std::array::from_fn(|i| mask_bit(self.0[i].to_bits() & 2 != 0));
        (b0, b1)
    }
    #[inline(always)]
    fn and(a: [u64; N], b: [u64; N]) -> [u64; N] {
        Self::mask_zip(a, b, |x, y| x & y)
    }
    #[inline(always)]
    fn or(a: [u64; N], b: [u64; N]) -> [u64; N] {
        Self::mask_zip(a, b, |x, y| x | y)
    }
    #[inline(always)]
    fn xor(a: [u64; N], b: [u64; N]) -> [u64; N] {
        Self::mask_zip(a, b, |x, y| x ^ y)
    }
    #[inline(always)]
    fn not(a: [u64; N]) -> [u64; N] {
        Self::mask_zip(a, a, |x, _| !x)
    }
    #[inline(always)]
    fn any(m: [u64; N]) -> bool {
        m.iter().fold(0, |acc, &x| acc | x) != 0
    }
    #[inline(always)]
    fn test(m: [u64; N], i: usize) -> bool {
        m[i] != 0
    }
    #[inline(always)]
    fn mask_from(mut v: impl FnMut(usize) -> bool) -> [u64; N] {
        std::array::from_fn(|i| mask_bit(v(i)))
    }
}

/// x86-64 vector lanes. Their methods may only run on a CPU with the named
/// feature: callers check with `is_x86_feature_detected!` and call them from
/// a `#[target_feature]` function, into which everything here inlines.
#[cfg(target_arch = "x86_64")]
pub(crate) mod x86 {
    use super::{Lane, Real};
    use crate::sincos::sin_cos_lanes;
    use std::arch::x86_64::*;
    use std::ops::{Add, Div, Mul, Neg, Sub};

    /// 4 lanes in an AVX2 register.
    #[derive(Clone, Copy, Debug)]
    pub struct F64x4(pub __m256d);

    /// 8 lanes in an AVX-512F register.
    #[derive(Clone, Copy, Debug)]
    pub struct F64x8(pub __m512d);

    macro_rules! binop {
        ($t:ident, $tr:ident, $f:ident, $intr:ident, $set1:ident) => {
            impl $tr for $t {
                type Output = Self;
                #[inline(always)]
                fn $f(self, o: Self) -> Self {
                    // SAFETY: only reached inside a function compiled for,
                    // and dispatched on, the vector feature (module docs).
                    $t(unsafe { $intr(self.0, o.0) })
                }
            }
            impl $tr<f64> for $t {
                type Output = Self;
                #[inline(always)]
                fn $f(self, o: f64) -> Self {
                    // SAFETY: as above.
                    $t(unsafe { $intr(self.0, $set1(o)) })
                }
            }
        };
    }
    binop!(F64x4, Add, add, _mm256_add_pd, _mm256_set1_pd);
    binop!(F64x4, Sub, sub, _mm256_sub_pd, _mm256_set1_pd);
    binop!(F64x4, Mul, mul, _mm256_mul_pd, _mm256_set1_pd);
    binop!(F64x4, Div, div, _mm256_div_pd, _mm256_set1_pd);
    binop!(F64x8, Add, add, _mm512_add_pd, _mm512_set1_pd);
    binop!(F64x8, Sub, sub, _mm512_sub_pd, _mm512_set1_pd);
    binop!(F64x8, Mul, mul, _mm512_mul_pd, _mm512_set1_pd);
    binop!(F64x8, Div, div, _mm512_div_pd, _mm512_set1_pd);

    impl Neg for F64x4 {
        type Output = Self;
        #[inline(always)]
        fn neg(self) -> Self {
            // SAFETY: as above. Negation flips the sign bit, as f64's does.
            F64x4(unsafe { _mm256_xor_pd(self.0, _mm256_set1_pd(-0.0)) })
        }
    }
    impl Neg for F64x8 {
        type Output = Self;
        #[inline(always)]
        fn neg(self) -> Self {
            // SAFETY: as above.
            F64x8(unsafe {
                _mm512_castsi512_pd(_mm512_xor_si512(
                    _mm512_castpd_si512(self.0),
                    _mm512_set1_epi64(i64::MIN),
                ))
            })
        }
    }

    impl Real for F64x4 {
        #[inline(always)]
        fn from_f64(x: f64) -> Self {
            Self::splat(x)
        }
        #[inline(always)]
        fn sin_cos(self) -> (Self, Self) {
            sin_cos_lanes(self)
        }
        #[inline(always)]
        fn if_lt(self, o: Self, a: Self, b: Self) -> Self {
            Self::select(self.lt(o), a, b)
        }
    }
    impl Real for F64x8 {
        #[inline(always)]
        fn from_f64(x: f64) -> Self {
            Self::splat(x)
        }
        #[inline(always)]
        fn sin_cos(self) -> (Self, Self) {
            sin_cos_lanes(self)
        }
        #[inline(always)]
        fn if_lt(self, o: Self, a: Self, b: Self) -> Self {
            Self::select(self.lt(o), a, b)
        }
    }

    /// AVX2 masks are all-ones / all-zeros lanes of a double vector.
    impl Lane for F64x4 {
        const W: usize = 4;
        type Mask = __m256d;

        #[inline(always)]
        fn splat(x: f64) -> Self {
            // SAFETY: as above.
            F64x4(unsafe { _mm256_set1_pd(x) })
        }
        #[inline(always)]
        fn get(self, i: usize) -> f64 {
            assert!(i < 4);
            // SAFETY: the register is 4 doubles in memory order and i < 4
            // (a plain load, no intrinsic, so it compiles anywhere).
            unsafe { *(&self.0 as *const __m256d as *const f64).add(i) }
        }
        #[inline(always)]
        fn set(&mut self, i: usize, v: f64) {
            assert!(i < 4);
            // SAFETY: as in `get`; a plain store into lane i.
            unsafe { *(&mut self.0 as *mut __m256d as *mut f64).add(i) = v }
        }
        #[inline(always)]
        fn sqrt(self) -> Self {
            // SAFETY: as above.
            F64x4(unsafe { _mm256_sqrt_pd(self.0) })
        }
        #[inline(always)]
        fn abs(self) -> Self {
            // SAFETY: as above.
            F64x4(unsafe { _mm256_andnot_pd(_mm256_set1_pd(-0.0), self.0) })
        }
        #[inline(always)]
        fn max(self, o: Self) -> Self {
            // SAFETY: as above. maxpd(a, b) = a > b ? a : b.
            F64x4(unsafe { _mm256_max_pd(self.0, o.0) })
        }
        #[inline(always)]
        fn min(self, o: Self) -> Self {
            // SAFETY: as above. minpd(a, b) = a < b ? a : b.
            F64x4(unsafe { _mm256_min_pd(self.0, o.0) })
        }
        #[inline(always)]
        fn lt(self, o: Self) -> __m256d {
            // SAFETY: as above.
            unsafe { _mm256_cmp_pd::<_CMP_LT_OQ>(self.0, o.0) }
        }
        #[inline(always)]
        fn le(self, o: Self) -> __m256d {
            // SAFETY: as above.
            unsafe { _mm256_cmp_pd::<_CMP_LE_OQ>(self.0, o.0) }
        }
        #[inline(always)]
        fn eq(self, o: Self) -> __m256d {
            // SAFETY: as above.
            unsafe { _mm256_cmp_pd::<_CMP_EQ_OQ>(self.0, o.0) }
        }
        #[inline(always)]
        fn select(m: __m256d, a: Self, b: Self) -> Self {
            // SAFETY: as above. blendv takes `a` where the mask is set.
            F64x4(unsafe { _mm256_blendv_pd(b.0, a.0, m) })
        }
        #[inline(always)]
        fn low_bits(self) -> (__m256d, __m256d) {
            // SAFETY: as above.
            unsafe {
                let b = _mm256_castpd_si256(self.0);
                let one = _mm256_set1_epi64x(1);
                let two = _mm256_set1_epi64x(2);
                let b0 = _mm256_cmpeq_epi64(_mm256_and_si256(b, one), one);
                let b1 = _mm256_cmpeq_epi64(_mm256_and_si256(b, two), two);
                (_mm256_castsi256_pd(b0), _mm256_castsi256_pd(b1))
            }
        }
        #[inline(always)]
        fn and(a: __m256d, b: __m256d) -> __m256d {
            // SAFETY: as above.
            unsafe { _mm256_and_pd(a, b) }
        }
        #[inline(always)]
        fn or(a: __m256d, b: __m256d) -> __m256d {
            // SAFETY: as above.
            unsafe { _mm256_or_pd(a, b) }
        }
        #[inline(always)]
        fn xor(a: __m256d, b: __m256d) -> __m256d {
            // SAFETY: as above.
            unsafe { _mm256_xor_pd(a, b) }
        }
        #[inline(always)]
        fn not(a: __m256d) -> __m256d {
            // SAFETY: as above.
            unsafe { _mm256_xor_pd(a, _mm256_castsi256_pd(_mm256_set1_epi64x(-1))) }
        }
        #[inline(always)]
        fn any(m: __m256d) -> bool {
            // SAFETY: as above.
            unsafe { _mm256_movemask_pd(m) != 0 }
        }
        #[inline(always)]
        fn test(m: __m256d, i: usize) -> bool {
            // SAFETY: as above.
            unsafe { (_mm256_movemask_pd(m) >> i) & 1 != 0 }
        }
        #[inline(always)]
        fn mask_from(mut v: impl FnMut(usize) -> bool) -> __m256d {
            let a: [i64; 4] = std::array::from_fn(|i| if v(i) { -1 } else { 0 });
            // SAFETY: the register is 4 64-bit lanes (a plain copy).
            unsafe { std::mem::transmute::<[i64; 4], __m256d>(a) }
        }
    }

    /// AVX-512 masks are the k-register bit masks.
    impl Lane for F64x8 {
        const W: usize = 8;
        type Mask = __mmask8;

        #[inline(always)]
        fn splat(x: f64) -> Self {
            // SAFETY: as above.
            F64x8(unsafe { _mm512_set1_pd(x) })
        }
        #[inline(always)]
        fn get(self, i: usize) -> f64 {
            assert!(i < 8);
            // SAFETY: the register is 8 doubles in memory order and i < 8
            // (a plain load, no intrinsic, so it compiles anywhere).
            unsafe { *(&self.0 as *const __m512d as *const f64).add(i) }
        }
        #[inline(always)]
        fn set(&mut self, i: usize, v: f64) {
            assert!(i < 8);
            // SAFETY: as in `get`; a plain store into lane i.
            unsafe { *(&mut self.0 as *mut __m512d as *mut f64).add(i) = v }
        }
        #[inline(always)]
        fn sqrt(self) -> Self {
            // SAFETY: as above.
            F64x8(unsafe { _mm512_sqrt_pd(self.0) })
        }
        #[inline(always)]
        fn abs(self) -> Self {
            // SAFETY: as above.
            F64x8(unsafe { _mm512_abs_pd(self.0) })
        }
        #[inline(always)]
        fn max(self, o: Self) -> Self {
            // The comparison and blend give exactly `a > b ? a : b`.
            Self::select(o.lt(self), self, o)
        }
        #[inline(always)]
        fn min(self, o: Self) -> Self {
            Self::select(self.lt(o), self, o)
        }
        #[inline(always)]
        fn lt(self, o: Self) -> __mmask8 {
            // SAFETY: as above.
            unsafe { _mm512_cmp_pd_mask::<_CMP_LT_OQ>(self.0, o.0) }
        }
        #[inline(always)]
        fn le(self, o: Self) -> __mmask8 {
            // SAFETY: as above.
            unsafe { _mm512_cmp_pd_mask::<_CMP_LE_OQ>(self.0, o.0) }
        }
        #[inline(always)]
        fn eq(self, o: Self) -> __mmask8 {
            // SAFETY: as above.
            unsafe { _mm512_cmp_pd_mask::<_CMP_EQ_OQ>(self.0, o.0) }
        }
        #[inline(always)]
        fn select(m: __mmask8, a: Self, b: Self) -> Self {
            // SAFETY: as above. The blend takes `a` where the mask is set.
            F64x8(unsafe { _mm512_mask_blend_pd(m, b.0, a.0) })
        }
        #[inline(always)]
        fn low_bits(self) -> (__mmask8, __mmask8) {
            // SAFETY: as above.
            unsafe {
                let b = _mm512_castpd_si512(self.0);
                (
                    _mm512_test_epi64_mask(b, _mm512_set1_epi64(1)),
                    _mm512_test_epi64_mask(b, _mm512_set1_epi64(2)),
                )
            }
        }
        #[inline(always)]
        fn and(a: __mmask8, b: __mmask8) -> __mmask8 {
            a & b
        }
        #[inline(always)]
        fn or(a: __mmask8, b: __mmask8) -> __mmask8 {
            a | b
        }
        #[inline(always)]
        fn xor(a: __mmask8, b: __mmask8) -> __mmask8 {
            a ^ b
        }
        #[inline(always)]
        fn not(a: __mmask8) -> __mmask8 {
            !a
        }
        #[inline(always)]
        fn any(m: __mmask8) -> bool {
            m != 0
        }
        #[inline(always)]
        fn test(m: __mmask8, i: usize) -> bool {
            (m >> i) & 1 != 0
        }
        #[inline(always)]
        fn mask_from(mut v: impl FnMut(usize) -> bool) -> __mmask8 {
            (0..8).fold(0, |m, i| m | (u8::from(v(i)) << i))
        }
    }
}
