//! The AVX-512F wide types: 16 × f32 and 8 × f64, each loading a run of 12- or 24-byte
//! vectors as three whole registers and splitting them into x, y and z with two-source
//! permutes (the tables below), and back for stores. Soundness as in the parent module: made
//! only from an [`Avx512`] token.

use std::arch::x86_64::*;
use std::ops::{Add, Div, Mul, Sub};

use super::super::Wide;
use super::Avx512;

/// Index vectors of the 16 × f32 split: for component `c`, `SPLIT[c][0]` gathers what
/// registers 0 and 1 hold of it (`3q + c < 32`) and `SPLIT[c][1]` then takes the rest from
/// register 2. `L` is 16 (f32) or 8 (f64).
pub(in crate::simd) const fn split_indices<const L: usize>() -> [[[i64; L]; 2]; 3] {
    let mut out = [[[0i64; L]; 2]; 3];
    let mut c = 0;
    while c < 3 {
        let mut q = 0;
        while q < L {
            let g = 3 * q + c;
            if g < 2 * L {
                out[c][0][q] = g as i64;
                out[c][1][q] = q as i64;
            } else {
                out[c][1][q] = (L + g - 2 * L) as i64;
            }
            q += 1;
        }
        c += 1;
    }
    out
}

/// Index vectors that put x, y and z of `L` vectors back as three registers of consecutive
/// components: `MERGE[k][0]` takes from x and y, `MERGE[k][1]` then from z.
pub(in crate::simd) const fn merge_indices<const L: usize>() -> [[[i64; L]; 2]; 3] {
    let mut out = [[[0i64; L]; 2]; 3];
    let mut k = 0;
    while k < 3 {
        let mut p = 0;
        while p < L {
            let g = L * k + p;
            let (s, c) = (g / 3, g % 3);
            match c {
                0 => {
                    out[k][0][p] = s as i64;
                    out[k][1][p] = p as i64;
                }
                1 => {
                    out[k][0][p] = (L + s) as i64;
                    out[k][1][p] = p as i64;
                }
                _ => out[k][1][p] = (L + s) as i64,
            }
            p += 1;
        }
        k += 1;
    }
    out
}

/// The tables as 32-bit indices (what the 16 × f32 permutes read).
const fn narrow(t: [[[i64; 16]; 2]; 3]) -> [[[i32; 16]; 2]; 3] {
    let mut out = [[[0i32; 16]; 2]; 3];
    let mut k = 0;
    while k < 3 {
        let mut h = 0;
        while h < 2 {
            let mut p = 0;
            while p < 16 {
                out[k][h][p] = t[k][h][p] as i32;
                p += 1;
            }
            h += 1;
        }
        k += 1;
    }
    out
}

const SPLIT_F32: [[[i32; 16]; 2]; 3] = narrow(split_indices::<16>());
const MERGE_F32: [[[i32; 16]; 2]; 3] = narrow(merge_indices::<16>());
const SPLIT_F64: [[[i64; 8]; 2]; 3] = split_indices::<8>();
const MERGE_F64: [[[i64; 8]; 2]; 3] = merge_indices::<8>();

/// Sixteen f32 lanes in a 512-bit register (AVX-512F).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Avx512F32(__m512);

ops!(
    Avx512F32,
    _mm512_add_ps,
    _mm512_sub_ps,
    _mm512_mul_ps,
    _mm512_div_ps
);

impl Avx512F32 {
    /// An index vector of a permute.
    #[inline(always)]
    fn idx(a: &[i32; 16]) -> __m512i {
        // SAFETY: AVX-512F (called only by methods of a value of this type); a is 16 i32.
        unsafe { _mm512_loadu_si512(a.as_ptr().cast()) }
    }
}

impl Wide for Avx512F32 {
    type R = f32;
    type Isa = Avx512;
    type Mask = __mmask16;
    const LANES: usize = 16;
    #[inline(always)]
    fn splat(_: Avx512, r: f32) -> Self {
        // SAFETY: the token says the CPU has AVX-512F.
        unsafe { Self(_mm512_set1_ps(r)) }
    }
    #[inline(always)]
    fn load(_: Avx512, s: &[f32]) -> Self {
        let s = &s[..16];
        // SAFETY: AVX-512F (the token); s holds the sixteen f32 read.
        unsafe { Self(_mm512_loadu_ps(s.as_ptr())) }
    }
    #[inline(always)]
    fn from_fn(_: Avx512, mut f: impl FnMut(usize) -> f32) -> Self {
        let v: [f32; 16] = std::array::from_fn(&mut f);
        // SAFETY: AVX-512F (the token).
        unsafe {
            Self(_mm512_setr_ps(
                v[0], v[1], v[2], v[3], v[4], v[5], v[6], v[7], v[8], v[9], v[10], v[11], v[12],
                v[13], v[14], v[15],
            ))
        }
    }
    /// Sixteen particles' 48 components as they lie, three registers of sixteen.
    #[inline(always)]
    fn load3(_: Avx512, s: &[f32]) -> [Self; 3] {
        let s = &s[..48];
        let p = s.as_ptr();
        // SAFETY: AVX-512F (the token); the three loads lie in s, 48 f32.
        unsafe {
            [
                Self(_mm512_loadu_ps(p)),
                Self(_mm512_loadu_ps(p.add(16))),
                Self(_mm512_loadu_ps(p.add(32))),
            ]
        }
    }
    #[inline(always)]
    fn split3(m: [Self; 3]) -> [Self; 3] {
        let m = m.map(|r| r.0);
        let part = |c: usize| {
            // SAFETY: AVX-512F (values of this type exist).
            unsafe {
                let t = _mm512_permutex2var_ps(m[0], Self::idx(&SPLIT_F32[c][0]), m[1]);
                Self(_mm512_permutex2var_ps(t, Self::idx(&SPLIT_F32[c][1]), m[2]))
            }
        };
        [part(0), part(1), part(2)]
    }
    #[inline(always)]
    fn store3(f: [Self; 3], out: &mut [f32]) {
        let out = &mut out[..48];
        let p = out.as_mut_ptr();
        let f = f.map(|r| r.0);
        for (q, m) in MERGE_F32.iter().enumerate() {
            // SAFETY: AVX-512F (values of this type exist); the store lies in out, 48 f32.
            unsafe {
                let t = _mm512_permutex2var_ps(f[0], Self::idx(&m[0]), f[1]);
                let r = _mm512_permutex2var_ps(t, Self::idx(&m[1]), f[2]);
                _mm512_storeu_ps(p.add(16 * q), r);
            }
        }
    }
    #[inline(always)]
    fn store(self, out: &mut [f32]) {
        let out = &mut out[..16];
        // SAFETY: AVX-512F (a value of this type exists); out holds the sixteen f32 written.
        unsafe { _mm512_storeu_ps(out.as_mut_ptr(), self.0) }
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        // SAFETY: AVX-512F (a value of this type exists).
        unsafe { Self(_mm512_sqrt_ps(self.0)) }
    }
    #[inline(always)]
    fn gt(self, o: Self) -> __mmask16 {
        // SAFETY: AVX-512F (a value of this type exists).
        unsafe { _mm512_cmp_ps_mask::<_CMP_GT_OQ>(self.0, o.0) }
    }
    #[inline(always)]
    fn ne(self, o: Self) -> __mmask16 {
        // SAFETY: AVX-512F (a value of this type exists).
        unsafe { _mm512_cmp_ps_mask::<_CMP_NEQ_UQ>(self.0, o.0) }
    }
    #[inline(always)]
    fn select(m: __mmask16, a: Self, b: Self) -> Self {
        // SAFETY: AVX-512F (values of this type exist).
        unsafe { Self(_mm512_mask_blend_ps(m, b.0, a.0)) }
    }
    #[inline(always)]
    fn or_zero(self, m: __mmask16) -> Self {
        // SAFETY: AVX-512F (a value of this type exists).
        unsafe { Self(_mm512_maskz_mov_ps(m, self.0)) }
    }
}

/// Eight f64 lanes in a 512-bit register (AVX-512F).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Avx512F64(__m512d);

ops!(
    Avx512F64,
    _mm512_add_pd,
    _mm512_sub_pd,
    _mm512_mul_pd,
    _mm512_div_pd
);

impl Avx512F64 {
    /// An index vector of a permute.
    #[inline(always)]
    fn idx(a: &[i64; 8]) -> __m512i {
        // SAFETY: AVX-512F (called only by methods of a value of this type); a is 8 i64.
        unsafe { _mm512_loadu_si512(a.as_ptr().cast()) }
    }
}

impl Wide for Avx512F64 {
    type R = f64;
    type Isa = Avx512;
    type Mask = __mmask8;
    const LANES: usize = 8;
    #[inline(always)]
    fn splat(_: Avx512, r: f64) -> Self {
        // SAFETY: the token says the CPU has AVX-512F.
        unsafe { Self(_mm512_set1_pd(r)) }
    }
    #[inline(always)]
    fn load(_: Avx512, s: &[f64]) -> Self {
        let s = &s[..8];
        // SAFETY: AVX-512F (the token); s holds the eight f64 read.
        unsafe { Self(_mm512_loadu_pd(s.as_ptr())) }
    }
    #[inline(always)]
    fn from_fn(_: Avx512, mut f: impl FnMut(usize) -> f64) -> Self {
        let v = [f(0), f(1), f(2), f(3), f(4), f(5), f(6), f(7)];
        // SAFETY: AVX-512F (the token).
        unsafe {
            Self(_mm512_setr_pd(
                v[0], v[1], v[2], v[3], v[4], v[5], v[6], v[7],
            ))
        }
    }
    /// Eight particles' 24 components as they lie, three registers of eight.
    #[inline(always)]
    fn load3(_: Avx512, s: &[f64]) -> [Self; 3] {
        let s = &s[..24];
        let p = s.as_ptr();
        // SAFETY: AVX-512F (the token); the three loads lie in s, 24 f64.
        unsafe {
            [
                Self(_mm512_loadu_pd(p)),
                Self(_mm512_loadu_pd(p.add(8))),
                Self(_mm512_loadu_pd(p.add(16))),
            ]
        }
    }
    #[inline(always)]
    fn split3(m: [Self; 3]) -> [Self; 3] {
        let m = m.map(|r| r.0);
        let part = |c: usize| {
            // SAFETY: AVX-512F (values of this type exist).
            unsafe {
                let t = _mm512_permutex2var_pd(m[0], Self::idx(&SPLIT_F64[c][0]), m[1]);
                Self(_mm512_permutex2var_pd(t, Self::idx(&SPLIT_F64[c][1]), m[2]))
            }
        };
        [part(0), part(1), part(2)]
    }
    #[inline(always)]
    fn store3(f: [Self; 3], out: &mut [f64]) {
        let out = &mut out[..24];
        let p = out.as_mut_ptr();
        let f = f.map(|r| r.0);
        for (q, m) in MERGE_F64.iter().enumerate() {
            // SAFETY: AVX-512F (values of this type exist); the store lies in out, 24 f64.
            unsafe {
                let t = _mm512_permutex2var_pd(f[0], Self::idx(&m[0]), f[1]);
                let r = _mm512_permutex2var_pd(t, Self::idx(&m[1]), f[2]);
                _mm512_storeu_pd(p.add(8 * q), r);
            }
        }
    }
    #[inline(always)]
    fn store(self, out: &mut [f64]) {
        let out = &mut out[..8];
        // SAFETY: AVX-512F (a value of this type exists); out holds the eight f64 written.
        unsafe { _mm512_storeu_pd(out.as_mut_ptr(), self.0) }
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        // SAFETY: AVX-512F (a value of this type exists).
        unsafe { Self(_mm512_sqrt_pd(self.0)) }
    }
    #[inline(always)]
    fn gt(self, o: Self) -> __mmask8 {
        // SAFETY: AVX-512F (a value of this type exists).
        unsafe { _mm512_cmp_pd_mask::<_CMP_GT_OQ>(self.0, o.0) }
    }
    #[inline(always)]
    fn ne(self, o: Self) -> __mmask8 {
        // SAFETY: AVX-512F (a value of this type exists).
        unsafe { _mm512_cmp_pd_mask::<_CMP_NEQ_UQ>(self.0, o.0) }
    }
    #[inline(always)]
    fn select(m: __mmask8, a: Self, b: Self) -> Self {
        // SAFETY: AVX-512F (values of this type exist).
        unsafe { Self(_mm512_mask_blend_pd(m, b.0, a.0)) }
    }
    #[inline(always)]
    fn or_zero(self, m: __mmask8) -> Self {
        // SAFETY: AVX-512F (a value of this type exists).
        unsafe { Self(_mm512_maskz_mov_pd(m, self.0)) }
    }
}
