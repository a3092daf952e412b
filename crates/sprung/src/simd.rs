//! Wider vectors where the CPU has them, with the same bits as everywhere else.
//!
//! The hot loops are written once, as portable Rust over small arrays, and inlined into
//! copies compiled for AVX2 and for AVX-512F (`#[target_feature]`); [`level`] says which
//! copy runs (checked at run time; the build itself targets plain x86-64). All use the same
//! IEEE operations in the same order: no fused multiply-adds (Rust never contracts
//! `a * b + c`), no approximate reciprocals, so a result never depends on which one ran.
//!
//! Three kernels are written by hand, for a segment's springs (ends `i..i + n` joined to
//! `j..j + n`, as grid builders emit them): 8 f32 springs (AVX2), 16 f32 springs and 8 f64
//! springs (AVX-512F), each loading the 12- or 24-byte vectors of its ends as whole registers
//! and splitting them into x, y and z with shuffles. Each is the expression of
//! `forces::springs::lane`, operation for operation; tests check them against it bit for
//! bit.

/// How wide the hot loops run: chosen once per process from what the CPU has (the widest),
/// or from the environment variable `SPRUNG_SIMD` (`portable`, `avx2` or `avx512`, never
/// wider than the CPU allows), which measurements and tests use. Every level gives the same
/// bits.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Level {
    /// Plain Rust, as the build targets it.
    Portable,
    /// Compiled for AVX2, with the eight-spring f32 kernel.
    Avx2,
    /// Compiled for AVX-512F, with the sixteen-spring f32 kernel.
    Avx512,
}

impl Level {
    /// The widest level this CPU runs.
    #[must_use]
    pub fn available() -> Level {
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx512f")
                && std::arch::is_x86_feature_detected!("avx2")
            {
                return Level::Avx512;
            }
            if std::arch::is_x86_feature_detected!("avx2") {
                return Level::Avx2;
            }
        }
        Level::Portable
    }

    /// Its name, as `SPRUNG_SIMD` spells it.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Level::Portable => "portable",
            Level::Avx2 => "avx2",
            Level::Avx512 => "avx512",
        }
    }
}

/// The level in use (see [`Level`]); read once.
#[must_use]
pub fn level() -> Level {
    static L: std::sync::OnceLock<Level> = std::sync::OnceLock::new();
    *L.get_or_init(|| {
        let best = Level::available();
        let asked = match std::env::var("SPRUNG_SIMD").ok().as_deref().map(str::trim) {
            Some("portable") => Level::Portable,
            Some("avx2") => Level::Avx2,
            Some("avx512") => Level::Avx512,
            _ => best,
        };
        asked.min(best)
    })
}

/// Writes the forces of the eight springs `(i + q, j + q)`, q < 8, on their `a` ends to
/// `out[3q..3q + 3]`. `x` and `v` point at the first component of particle 0 of the slices
/// they belong to; `k`, `rest` and `kd` are the springs' parameters.
///
/// # Safety
/// The CPU must have AVX2; particles `i..i + 8` and `j..j + 8` must lie inside the two slices
/// (each particle three consecutive `f32`), and `out` must be valid for 24 writes.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
#[allow(clippy::too_many_arguments)]
pub(crate) unsafe fn spring_block_f32(
    x: *const f32,
    v: *const f32,
    out: *mut f32,
    i: usize,
    j: usize,
    k: &[f32; 8],
    rest: &[f32; 8],
    kd: &[f32; 8],
) {
    use std::arch::x86_64::*;
    // Eight particles' 24 components, as three registers whose low halves hold particles
    // 0..4 and high halves 4..8: [x0 y0 z0 x1 | x4 y4 z4 x5], [y1 z1 x2 y2 | y5 z5 x6 y6],
    // [z2 x3 y3 z3 | z6 x7 y7 z7]. Loading them so takes no shuffles.
    let load = |p: *const f32| {
        // SAFETY: p..p + 24 lies in the slice (the caller's contract).
        unsafe {
            [
                _mm256_loadu2_m128(p.add(12), p),
                _mm256_loadu2_m128(p.add(16), p.add(4)),
                _mm256_loadu2_m128(p.add(20), p.add(8)),
            ]
        }
    };
    // Those registers into x, y and z of particles 0..8 (in lane order 0..8).
    let split = |m: [__m256; 3]| {
        let xy = _mm256_shuffle_ps::<0b10_01_11_10>(m[1], m[2]);
        let yz = _mm256_shuffle_ps::<0b01_00_10_01>(m[0], m[1]);
        [
            _mm256_shuffle_ps::<0b10_00_11_00>(m[0], xy),
            _mm256_shuffle_ps::<0b11_01_10_00>(yz, xy),
            _mm256_shuffle_ps::<0b11_00_11_01>(yz, m[2]),
        ]
    };
    let diff = |a: [__m256; 3], b: [__m256; 3]| {
        [
            _mm256_sub_ps(b[0], a[0]),
            _mm256_sub_ps(b[1], a[1]),
            _mm256_sub_ps(b[2], a[2]),
        ]
    };
    // SAFETY (the four loads): particles i..i + 8 and j..j + 8 are inside x and v.
    let d = split(diff(
        load(unsafe { x.add(3 * i) }),
        load(unsafe { x.add(3 * j) }),
    ));
    let u = split(diff(
        load(unsafe { v.add(3 * i) }),
        load(unsafe { v.add(3 * j) }),
    ));
    // SAFETY: k, rest and kd are eight f32 each.
    let (k, rest, kd) = unsafe {
        (
            _mm256_loadu_ps(k.as_ptr()),
            _mm256_loadu_ps(rest.as_ptr()),
            _mm256_loadu_ps(kd.as_ptr()),
        )
    };
    let (mul, add) = (|a, b| _mm256_mul_ps(a, b), |a, b| _mm256_add_ps(a, b));
    let len = _mm256_sqrt_ps(add(add(mul(d[0], d[0]), mul(d[1], d[1])), mul(d[2], d[2])));
    let inv = _mm256_div_ps(_mm256_set1_ps(1.0), len);
    let n = [mul(d[0], inv), mul(d[1], inv), mul(d[2], inv)];
    let rate = add(add(mul(n[0], u[0]), mul(n[1], u[1])), mul(n[2], u[2]));
    let mag = add(mul(k, _mm256_sub_ps(len, rest)), mul(kd, rate));
    let ok = _mm256_cmp_ps::<_CMP_GT_OQ>(len, _mm256_set1_ps(f32::MIN_POSITIVE));
    let fx = _mm256_and_ps(mul(n[0], mag), ok);
    let fy = _mm256_and_ps(mul(n[1], mag), ok);
    let fz = _mm256_and_ps(mul(n[2], mag), ok);
    // Back to the loading layout.
    let xy = _mm256_shuffle_ps::<0b10_00_10_00>(fx, fy);
    let yz = _mm256_shuffle_ps::<0b11_01_11_01>(fy, fz);
    let zx = _mm256_shuffle_ps::<0b11_01_10_00>(fz, fx);
    let r = [
        _mm256_shuffle_ps::<0b10_00_10_00>(xy, zx),
        _mm256_shuffle_ps::<0b11_01_10_00>(yz, xy),
        _mm256_shuffle_ps::<0b11_01_11_01>(zx, yz),
    ];
    // SAFETY: out..out + 24 is valid for writes (the caller's contract).
    unsafe {
        for (q, o) in [0usize, 4, 8].into_iter().enumerate() {
            _mm256_storeu2_m128(out.add(o + 12), out.add(o), r[q]);
        }
    }
}

/// Index vectors of [`spring_block16_f32`]: for component `c`, `SPLIT[c][0]` gathers what
/// registers 0 and 1 hold of x/y/z (`3q + c < 32`) and `SPLIT[c][1]` then takes the rest
/// from register 2.
const fn split_indices() -> [[[i32; 16]; 2]; 3] {
    let mut out = [[[0i32; 16]; 2]; 3];
    let mut c = 0;
    while c < 3 {
        let mut q = 0;
        while q < 16 {
            let g = 3 * q + c;
            if g < 32 {
                out[c][0][q] = g as i32;
                out[c][1][q] = q as i32;
            } else {
                out[c][1][q] = (16 + g - 32) as i32;
            }
            q += 1;
        }
        c += 1;
    }
    out
}

/// Index vectors that put x, y and z of sixteen vectors back as three registers of
/// consecutive components: `MERGE[k][0]` takes from x and y, `MERGE[k][1]` then from z.
const fn merge_indices() -> [[[i32; 16]; 2]; 3] {
    let mut out = [[[0i32; 16]; 2]; 3];
    let mut k = 0;
    while k < 3 {
        let mut p = 0;
        while p < 16 {
            let g = 16 * k + p;
            let (s, c) = (g / 3, g % 3);
            match c {
                0 => {
                    out[k][0][p] = s as i32;
                    out[k][1][p] = p as i32;
                }
                1 => {
                    out[k][0][p] = (16 + s) as i32;
                    out[k][1][p] = p as i32;
                }
                _ => out[k][1][p] = (16 + s) as i32,
            }
            p += 1;
        }
        k += 1;
    }
    out
}

const SPLIT: [[[i32; 16]; 2]; 3] = split_indices();
const MERGE: [[[i32; 16]; 2]; 3] = merge_indices();

/// As [`spring_block_f32`] for the sixteen springs `(i + q, j + q)`, q < 16, writing
/// `out[3q..3q + 3]`: each particle range is three 512-bit loads, split into x, y and z by
/// two permutes per component.
///
/// # Safety
/// The CPU must have AVX-512F; particles `i..i + 16` and `j..j + 16` must lie inside the two
/// slices, and `out` must be valid for 48 writes.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
#[inline]
#[allow(clippy::too_many_arguments)]
pub(crate) unsafe fn spring_block16_f32(
    x: *const f32,
    v: *const f32,
    out: *mut f32,
    i: usize,
    j: usize,
    k: &[f32; 16],
    rest: &[f32; 16],
    kd: &[f32; 16],
) {
    use std::arch::x86_64::*;
    let idx = |a: &[i32; 16]| {
        // SAFETY: sixteen i32.
        unsafe { _mm512_loadu_si512(a.as_ptr().cast()) }
    };
    let load = |p: *const f32| {
        // SAFETY: p..p + 48 lies in the slice (the caller's contract).
        unsafe {
            [
                _mm512_loadu_ps(p),
                _mm512_loadu_ps(p.add(16)),
                _mm512_loadu_ps(p.add(32)),
            ]
        }
    };
    let diff = |a: [__m512; 3], b: [__m512; 3]| {
        [
            _mm512_sub_ps(b[0], a[0]),
            _mm512_sub_ps(b[1], a[1]),
            _mm512_sub_ps(b[2], a[2]),
        ]
    };
    let part = |m: &[__m512; 3], c: usize| {
        let t = _mm512_permutex2var_ps(m[0], idx(&SPLIT[c][0]), m[1]);
        _mm512_permutex2var_ps(t, idx(&SPLIT[c][1]), m[2])
    };
    let split = |m: [__m512; 3]| [part(&m, 0), part(&m, 1), part(&m, 2)];
    // SAFETY (the four loads): particles i..i + 16 and j..j + 16 are inside x and v.
    let d = split(diff(
        load(unsafe { x.add(3 * i) }),
        load(unsafe { x.add(3 * j) }),
    ));
    let u = split(diff(
        load(unsafe { v.add(3 * i) }),
        load(unsafe { v.add(3 * j) }),
    ));
    // SAFETY: k, rest and kd are sixteen f32 each.
    let (k, rest, kd) = unsafe {
        (
            _mm512_loadu_ps(k.as_ptr()),
            _mm512_loadu_ps(rest.as_ptr()),
            _mm512_loadu_ps(kd.as_ptr()),
        )
    };
    let (mul, add) = (|a, b| _mm512_mul_ps(a, b), |a, b| _mm512_add_ps(a, b));
    let len = _mm512_sqrt_ps(add(add(mul(d[0], d[0]), mul(d[1], d[1])), mul(d[2], d[2])));
    let inv = _mm512_div_ps(_mm512_set1_ps(1.0), len);
    let n = [mul(d[0], inv), mul(d[1], inv), mul(d[2], inv)];
    let rate = add(add(mul(n[0], u[0]), mul(n[1], u[1])), mul(n[2], u[2]));
    let mag = add(mul(k, _mm512_sub_ps(len, rest)), mul(kd, rate));
    let ok = _mm512_cmp_ps_mask::<_CMP_GT_OQ>(len, _mm512_set1_ps(f32::MIN_POSITIVE));
    let f = [
        _mm512_maskz_mul_ps(ok, n[0], mag),
        _mm512_maskz_mul_ps(ok, n[1], mag),
        _mm512_maskz_mul_ps(ok, n[2], mag),
    ];
    for (q, m) in MERGE.iter().enumerate() {
        let t = _mm512_permutex2var_ps(f[0], idx(&m[0]), f[1]);
        let r = _mm512_permutex2var_ps(t, idx(&m[1]), f[2]);
        // SAFETY: out..out + 48 is valid for writes (the caller's contract).
        unsafe { _mm512_storeu_ps(out.add(16 * q), r) };
    }
}

/// As [`split_indices`] for eight f64 lanes (three 512-bit registers of eight doubles).
const fn split_indices_f64() -> [[[i64; 8]; 2]; 3] {
    let mut out = [[[0i64; 8]; 2]; 3];
    let mut c = 0;
    while c < 3 {
        let mut q = 0;
        while q < 8 {
            let g = 3 * q + c;
            if g < 16 {
                out[c][0][q] = g as i64;
                out[c][1][q] = q as i64;
            } else {
                out[c][1][q] = (8 + g - 16) as i64;
            }
            q += 1;
        }
        c += 1;
    }
    out
}

/// As [`merge_indices`] for eight f64 lanes.
const fn merge_indices_f64() -> [[[i64; 8]; 2]; 3] {
    let mut out = [[[0i64; 8]; 2]; 3];
    let mut k = 0;
    while k < 3 {
        let mut p = 0;
        while p < 8 {
            let g = 8 * k + p;
            let (s, c) = (g / 3, g % 3);
            match c {
                0 => {
                    out[k][0][p] = s as i64;
                    out[k][1][p] = p as i64;
                }
                1 => {
                    out[k][0][p] = (8 + s) as i64;
                    out[k][1][p] = p as i64;
                }
                _ => out[k][1][p] = (8 + s) as i64,
            }
            p += 1;
        }
        k += 1;
    }
    out
}

const SPLIT_F64: [[[i64; 8]; 2]; 3] = split_indices_f64();
const MERGE_F64: [[[i64; 8]; 2]; 3] = merge_indices_f64();

/// As [`spring_block16_f32`] in f64: the eight springs `(i + q, j + q)`, q < 8, writing
/// `out[3q..3q + 3]`.
///
/// # Safety
/// The CPU must have AVX-512F; particles `i..i + 8` and `j..j + 8` must lie inside the two
/// slices (each particle three consecutive `f64`), and `out` must be valid for 24 writes.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
#[inline]
#[allow(clippy::too_many_arguments)]
pub(crate) unsafe fn spring_block8_f64(
    x: *const f64,
    v: *const f64,
    out: *mut f64,
    i: usize,
    j: usize,
    k: &[f64; 8],
    rest: &[f64; 8],
    kd: &[f64; 8],
) {
    use std::arch::x86_64::*;
    let idx = |a: &[i64; 8]| {
        // SAFETY: eight i64.
        unsafe { _mm512_loadu_si512(a.as_ptr().cast()) }
    };
    let load = |p: *const f64| {
        // SAFETY: p..p + 24 lies in the slice (the caller's contract).
        unsafe {
            [
                _mm512_loadu_pd(p),
                _mm512_loadu_pd(p.add(8)),
                _mm512_loadu_pd(p.add(16)),
            ]
        }
    };
    let diff = |a: [__m512d; 3], b: [__m512d; 3]| {
        [
            _mm512_sub_pd(b[0], a[0]),
            _mm512_sub_pd(b[1], a[1]),
            _mm512_sub_pd(b[2], a[2]),
        ]
    };
    let part = |m: &[__m512d; 3], c: usize| {
        let t = _mm512_permutex2var_pd(m[0], idx(&SPLIT_F64[c][0]), m[1]);
        _mm512_permutex2var_pd(t, idx(&SPLIT_F64[c][1]), m[2])
    };
    let split = |m: [__m512d; 3]| [part(&m, 0), part(&m, 1), part(&m, 2)];
    // SAFETY (the four loads): particles i..i + 8 and j..j + 8 are inside x and v.
    let d = split(diff(
        load(unsafe { x.add(3 * i) }),
        load(unsafe { x.add(3 * j) }),
    ));
    let u = split(diff(
        load(unsafe { v.add(3 * i) }),
        load(unsafe { v.add(3 * j) }),
    ));
    // SAFETY: k, rest and kd are eight f64 each.
    let (k, rest, kd) = unsafe {
        (
            _mm512_loadu_pd(k.as_ptr()),
            _mm512_loadu_pd(rest.as_ptr()),
            _mm512_loadu_pd(kd.as_ptr()),
        )
    };
    let (mul, add) = (|a, b| _mm512_mul_pd(a, b), |a, b| _mm512_add_pd(a, b));
    let len = _mm512_sqrt_pd(add(add(mul(d[0], d[0]), mul(d[1], d[1])), mul(d[2], d[2])));
    let inv = _mm512_div_pd(_mm512_set1_pd(1.0), len);
    let n = [mul(d[0], inv), mul(d[1], inv), mul(d[2], inv)];
    let rate = add(add(mul(n[0], u[0]), mul(n[1], u[1])), mul(n[2], u[2]));
    let mag = add(mul(k, _mm512_sub_pd(len, rest)), mul(kd, rate));
    let ok = _mm512_cmp_pd_mask::<_CMP_GT_OQ>(len, _mm512_set1_pd(f64::MIN_POSITIVE));
    let f = [
        _mm512_maskz_mul_pd(ok, n[0], mag),
        _mm512_maskz_mul_pd(ok, n[1], mag),
        _mm512_maskz_mul_pd(ok, n[2], mag),
    ];
    for (q, m) in MERGE_F64.iter().enumerate() {
        let t = _mm512_permutex2var_pd(f[0], idx(&m[0]), f[1]);
        let r = _mm512_permutex2var_pd(t, idx(&m[1]), f[2]);
        // SAFETY: out..out + 24 is valid for writes (the caller's contract).
        unsafe { _mm512_storeu_pd(out.add(8 * q), r) };
    }
}

#[cfg(all(test, target_arch = "x86_64"))]
mod tests;
