//! The x86-64 levels and their hand-written [`Wide`] types: 8 × f32 on AVX2, 16 × f32 and
//! 8 × f64 on AVX-512F. Each loads a run of 12- or 24-byte vectors as three whole registers
//! and splits them into x, y and z with shuffles (and back for stores).
//!
//! Soundness: a level token ([`Avx2`], [`Avx512`]) is made only by `detect`, which checks the
//! CPU; the wide types are made only from a token (their constructors take one), so a value
//! of them proves that the CPU runs the instructions inside its methods. Every raw load and
//! store is of a slice whose length was checked just before.

use std::arch::x86_64::*;
use std::ops::{Add, Div, Mul, Sub};

use super::{Job, Lanes, Simd, Wide};

pub(crate) use avx512::{Avx512F32, Avx512F64};
#[cfg(test)]
pub(super) use avx512::{merge_indices, split_indices};

/// The AVX2 level: the CPU has AVX2 (a value exists only then).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Avx2(());

/// The AVX-512 level: the CPU has AVX-512F and AVX2 (a value exists only then).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Avx512(());

impl Avx2 {
    /// The token, if the CPU has AVX2.
    #[inline(always)]
    pub(crate) fn detect() -> Option<Self> {
        std::arch::is_x86_feature_detected!("avx2").then_some(Avx2(()))
    }
}

impl Avx512 {
    /// The token, if the CPU has AVX-512F and AVX2.
    #[inline(always)]
    pub(crate) fn detect() -> Option<Self> {
        (std::arch::is_x86_feature_detected!("avx512f")
            && std::arch::is_x86_feature_detected!("avx2"))
        .then_some(Avx512(()))
    }

    /// The AVX2 token (the level has AVX2 too).
    #[inline(always)]
    pub(crate) fn avx2(self) -> Avx2 {
        Avx2(())
    }
}

impl Simd for Avx2 {
    type F32 = Avx2F32;
    type F32x8 = Avx2F32;
    type F64 = Lanes<f64, 8>;
    #[inline(always)]
    fn f32(self) -> Avx2 {
        self
    }
    #[inline(always)]
    fn f32x8(self) -> Avx2 {
        self
    }
    #[inline(always)]
    fn f64(self) {}
}

impl Simd for Avx512 {
    type F32 = Avx512F32;
    type F32x8 = Avx2F32;
    type F64 = Avx512F64;
    #[inline(always)]
    fn f32(self) -> Avx512 {
        self
    }
    #[inline(always)]
    fn f32x8(self) -> Avx2 {
        self.avx2()
    }
    #[inline(always)]
    fn f64(self) -> Avx512 {
        self
    }
}

/// `job` at the AVX2 level, compiled for it. Panics if the CPU lacks AVX2.
#[inline(always)]
pub(super) fn run_avx2<J: Job>(job: J) -> J::Out {
    #[target_feature(enable = "avx2")]
    fn body<J: Job>(job: J, s: Avx2) -> J::Out {
        job.run(s)
    }
    let s = Avx2::detect().expect("SIMD level avx2: this CPU has no AVX2");
    // SAFETY: the token exists, so the CPU has AVX2.
    unsafe { body(job, s) }
}

/// `job` at the AVX-512 level, compiled for it. Panics if the CPU lacks AVX-512F or AVX2.
#[inline(always)]
pub(super) fn run_avx512<J: Job>(job: J) -> J::Out {
    #[target_feature(enable = "avx2,avx512f")]
    fn body<J: Job>(job: J, s: Avx512) -> J::Out {
        job.run(s)
    }
    let s = Avx512::detect().expect("SIMD level avx512: this CPU has no AVX-512F");
    // SAFETY: the token exists, so the CPU has AVX-512F and AVX2.
    unsafe { body(job, s) }
}

/// Implements `+ − × ÷` of a wide type by one intrinsic each.
macro_rules! ops {
    ($t:ident, $add:ident, $sub:ident, $mul:ident, $div:ident) => {
        ops!(@one $t, Add, add, $add);
        ops!(@one $t, Sub, sub, $sub);
        ops!(@one $t, Mul, mul, $mul);
        ops!(@one $t, Div, div, $div);
    };
    (@one $t:ident, $tr:ident, $f:ident, $intr:ident) => {
        impl $tr for $t {
            type Output = Self;
            #[inline(always)]
            fn $f(self, o: Self) -> Self {
                // SAFETY: a value of this type exists, so the CPU has its instructions
                // (its constructors take the token of a level that has them).
                unsafe { $t($intr(self.0, o.0)) }
            }
        }
    };
}

// (After the macro, which the AVX-512 types use too.)
mod avx512;

/// Eight f32 lanes in a 256-bit register (AVX2).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Avx2F32(__m256);

ops!(
    Avx2F32,
    _mm256_add_ps,
    _mm256_sub_ps,
    _mm256_mul_ps,
    _mm256_div_ps
);

impl Wide for Avx2F32 {
    type R = f32;
    type Isa = Avx2;
    type Mask = __m256;
    const LANES: usize = 8;
    #[inline(always)]
    fn splat(_: Avx2, r: f32) -> Self {
        // SAFETY: the token says the CPU has AVX2.
        unsafe { Self(_mm256_set1_ps(r)) }
    }
    #[inline(always)]
    fn load(_: Avx2, s: &[f32]) -> Self {
        let s = &s[..8];
        // SAFETY: AVX2 (the token); s holds the eight f32 read.
        unsafe { Self(_mm256_loadu_ps(s.as_ptr())) }
    }
    #[inline(always)]
    fn from_fn(_: Avx2, mut f: impl FnMut(usize) -> f32) -> Self {
        let v = [f(0), f(1), f(2), f(3), f(4), f(5), f(6), f(7)];
        // SAFETY: AVX2 (the token).
        unsafe {
            Self(_mm256_setr_ps(
                v[0], v[1], v[2], v[3], v[4], v[5], v[6], v[7],
            ))
        }
    }
    /// Eight particles' 24 components as three registers whose low halves hold particles
    /// 0..4 and high halves 4..8: [x0 y0 z0 x1 | x4 y4 z4 x5], [y1 z1 x2 y2 | y5 z5 x6 y6],
    /// [z2 x3 y3 z3 | z6 x7 y7 z7]. Loading them so takes no shuffles.
    #[inline(always)]
    fn load3(_: Avx2, s: &[f32]) -> [Self; 3] {
        let s = &s[..24];
        let p = s.as_ptr();
        // SAFETY: AVX2 (the token); every half loaded lies in s, 24 f32.
        unsafe {
            [
                Self(_mm256_loadu2_m128(p.add(12), p)),
                Self(_mm256_loadu2_m128(p.add(16), p.add(4))),
                Self(_mm256_loadu2_m128(p.add(20), p.add(8))),
            ]
        }
    }
    #[inline(always)]
    fn split3(m: [Self; 3]) -> [Self; 3] {
        let m = m.map(|r| r.0);
        // SAFETY: AVX2 (values of this type exist).
        unsafe {
            let xy = _mm256_shuffle_ps::<0b10_01_11_10>(m[1], m[2]);
            let yz = _mm256_shuffle_ps::<0b01_00_10_01>(m[0], m[1]);
            [
                Self(_mm256_shuffle_ps::<0b10_00_11_00>(m[0], xy)),
                Self(_mm256_shuffle_ps::<0b11_01_10_00>(yz, xy)),
                Self(_mm256_shuffle_ps::<0b11_00_11_01>(yz, m[2])),
            ]
        }
    }
    #[inline(always)]
    fn store3(f: [Self; 3], out: &mut [f32]) {
        let out = &mut out[..24];
        let p = out.as_mut_ptr();
        let [fx, fy, fz] = f.map(|r| r.0);
        // SAFETY: AVX2 (values of this type exist); every half stored lies in out, 24 f32.
        unsafe {
            // Back to the loading layout.
            let xy = _mm256_shuffle_ps::<0b10_00_10_00>(fx, fy);
            let yz = _mm256_shuffle_ps::<0b11_01_11_01>(fy, fz);
            let zx = _mm256_shuffle_ps::<0b11_01_10_00>(fz, fx);
            let r = [
                _mm256_shuffle_ps::<0b10_00_10_00>(xy, zx),
                _mm256_shuffle_ps::<0b11_01_10_00>(yz, xy),
                _mm256_shuffle_ps::<0b11_01_11_01>(zx, yz),
            ];
            for (q, o) in [0usize, 4, 8].into_iter().enumerate() {
                _mm256_storeu2_m128(p.add(o + 12), p.add(o), r[q]);
            }
        }
    }
    #[inline(always)]
    fn store(self, out: &mut [f32]) {
        let out = &mut out[..8];
        // SAFETY: AVX2 (a value of this type exists); out holds the eight f32 written.
        unsafe { _mm256_storeu_ps(out.as_mut_ptr(), self.0) }
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        // SAFETY: AVX2 (a value of this type exists).
        unsafe { Self(_mm256_sqrt_ps(self.0)) }
    }
    #[inline(always)]
    fn gt(self, o: Self) -> __m256 {
        // SAFETY: AVX2 (a value of this type exists).
        unsafe { _mm256_cmp_ps::<_CMP_GT_OQ>(self.0, o.0) }
    }
    #[inline(always)]
    fn ne(self, o: Self) -> __m256 {
        // SAFETY: AVX2 (a value of this type exists).
        unsafe { _mm256_cmp_ps::<_CMP_NEQ_UQ>(self.0, o.0) }
    }
    #[inline(always)]
    fn select(m: __m256, a: Self, b: Self) -> Self {
        // SAFETY: AVX2 (values of this type exist).
        unsafe { Self(_mm256_blendv_ps(b.0, a.0, m)) }
    }
    #[inline(always)]
    fn or_zero(self, m: __m256) -> Self {
        // SAFETY: AVX2 (a value of this type exists).
        unsafe { Self(_mm256_and_ps(self.0, m)) }
    }
}
