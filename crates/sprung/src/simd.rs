//! Wide numbers: one expression, several widths, the same bits.
//!
//! A hot expression (the spring force, `forces::springs::kernels::spring_force`) is written
//! once, generic over [`Wide`]: a number of [`Wide::LANES`] lanes with `+ − × ÷`, `sqrt`, a
//! comparison and a select, splat, and loads and stores of consecutive xyz vectors (12 or
//! 24 bytes each). It is implemented by
//! - [`Lanes`]`<R, N>`: plain arrays, which the compiler vectorises for the level it compiles
//!   for (`Lanes<R, 1>` is the scalar expression itself);
//! - on x86-64, `Avx2F32` (8 × f32), `Avx512F32` (16 × f32) and `Avx512F64` (8 × f64)
//!   (simd/x86.rs), which load a run of vectors as whole registers and split them into x, y
//!   and z with shuffles.
//!
//! A level ([`Simd`]: [`Portable`], and on x86-64 `Avx2` and `Avx512`) names the type used for
//! each precision, and is a token: a value of it exists only where the CPU has what it needs,
//! and the hand-written types can only be made from one, so everything written over them is
//! safe code. [`run`] picks the level once per process ([`level`]) and runs a [`Job`] at it,
//! compiled inside one `#[target_feature]` function per level (the job is inlined into it).
//!
//! Every implementation uses the same IEEE operations in the same order: no fused
//! multiply-adds (Rust never contracts `a * b + c`), no approximate reciprocals or square
//! roots, so a result never depends on which level ran.

use std::ops::{Add, Div, Mul, Sub};

use crate::real::Real;

#[cfg(target_arch = "x86_64")]
mod x86;

#[cfg(all(test, target_arch = "x86_64"))]
pub(crate) use x86::{Avx2, Avx2F32, Avx512, Avx512F32, Avx512F64};

/// How wide the hot loops run: chosen once per process from what the CPU has (the widest),
/// or from the environment variable `SPRUNG_SIMD` (`portable`, `avx2` or `avx512`, never
/// wider than the CPU allows), which measurements and tests use. Every level gives the same
/// bits.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub(crate) enum Level {
    /// Plain Rust, as the build targets it.
    Portable,
    /// Compiled for AVX2, with 8 × f32 segment blocks.
    #[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]
    Avx2,
    /// Compiled for AVX-512F, with 16 × f32 and 8 × f64 segment blocks.
    #[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]
    Avx512,
}

impl Level {
    /// The widest level this CPU runs.
    #[must_use]
    pub(crate) fn available() -> Level {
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
    pub(crate) fn name(self) -> &'static str {
        match self {
            Level::Portable => "portable",
            Level::Avx2 => "avx2",
            Level::Avx512 => "avx512",
        }
    }
}

/// The level in use (see [`Level`]); read once.
#[must_use]
pub(crate) fn level() -> Level {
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

/// The name of the SIMD level the spring sums run at in this process: `"portable"`,
/// `"avx2"` or `"avx512"` — the widest the CPU has, or a narrower one asked for with the
/// environment variable `SPRUNG_SIMD` (same names). Every level gives the same bits; this
/// is for reports and measurements.
#[must_use]
pub fn simd_level_name() -> &'static str {
    level().name()
}

/// A number of [`LANES`](Wide::LANES) lanes of one precision. Its arithmetic is IEEE
/// arithmetic lane by lane (correctly rounded `+ − × ÷` and `sqrt`, nothing fused), so an
/// expression over it gives in each lane the bits the same expression gives over `R`.
///
/// The constructors take an [`Isa`](Wide::Isa) token (the proof that the CPU has the
/// instructions the type is made of), so that a value exists only where it may be used.
pub(crate) trait Wide:
    Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Div<Output = Self>
{
    /// The scalar of each lane.
    type R: Real;
    /// What a value is made from: `()` for plain arrays, a level token for the others.
    type Isa: Copy;
    /// The result of a comparison, lane by lane.
    type Mask: Copy;
    /// Number of lanes.
    const LANES: usize;
    /// Every lane `r`.
    fn splat(isa: Self::Isa, r: Self::R) -> Self;
    /// Lane q from `s[q]`, q < LANES. Panics when `s` is shorter.
    fn load(isa: Self::Isa, s: &[Self::R]) -> Self;
    /// Lane q is `f(q)`, q < LANES, built in registers (for values gathered from scattered
    /// places: a whole-register load of lanes just stored one by one waits for the stores).
    fn from_fn(isa: Self::Isa, f: impl FnMut(usize) -> Self::R) -> Self;
    /// The `LANES` xyz vectors of `s[..3 · LANES]` as three values in a layout of the type's
    /// own: lanes hold components, the same component at the same place whatever the data,
    /// so values loaded so can be added and subtracted before [`split3`](Wide::split3). Panics
    /// when `s` is shorter.
    fn load3(isa: Self::Isa, s: &[Self::R]) -> [Self; 3];
    /// [`load3`](Wide::load3)'s layout to x, y and z: lane q of `[x, y, z]` is vector q.
    fn split3(m: [Self; 3]) -> [Self; 3];
    /// The vectors `(x[q], y[q], z[q])` to `out[3q..3q + 3]`, q < LANES. Panics when `out`
    /// is shorter than `3 · LANES`.
    fn store3(f: [Self; 3], out: &mut [Self::R]);
    /// Lane q to `out[q]`, q < LANES. Panics when `out` is shorter.
    fn store(self, out: &mut [Self::R]);
    /// Square root, correctly rounded.
    #[must_use]
    fn sqrt(self) -> Self;
    /// `self > o` (ordered: false where either is NaN).
    fn gt(self, o: Self) -> Self::Mask;
    /// `self != o` (unordered: true where either is NaN, as `!=` of the scalars).
    fn ne(self, o: Self) -> Self::Mask;
    /// `a` where `m`, else `b`.
    fn select(m: Self::Mask, a: Self, b: Self) -> Self;
    /// `self` where `m`, else `+0`.
    #[must_use]
    fn or_zero(self, m: Self::Mask) -> Self;
}

/// `N` lanes as a plain array: the portable [`Wide`], which needs no CPU feature.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Lanes<R, const N: usize>(pub(crate) [R; N]);

macro_rules! lanes_op {
    ($tr:ident, $f:ident, $op:tt) => {
        impl<R: Real, const N: usize> $tr for Lanes<R, N> {
            type Output = Self;
            #[inline(always)]
            // `a = a op b` on purpose: `Real` promises the binary operators, not the
            // assigning ones.
            #[allow(clippy::assign_op_pattern)]
            fn $f(self, o: Self) -> Self {
                let mut r = self.0;
                for q in 0..N {
                    r[q] = r[q] $op o.0[q];
                }
                Lanes(r)
            }
        }
    };
}
lanes_op!(Add, add, +);
lanes_op!(Sub, sub, -);
lanes_op!(Mul, mul, *);
lanes_op!(Div, div, /);

impl<R: Real, const N: usize> Wide for Lanes<R, N> {
    type R = R;
    type Isa = ();
    type Mask = [bool; N];
    const LANES: usize = N;
    #[inline(always)]
    fn splat((): (), r: R) -> Self {
        Lanes([r; N])
    }
    #[inline(always)]
    fn load((): (), s: &[R]) -> Self {
        Lanes(s[..N].try_into().expect("N lanes"))
    }
    #[inline(always)]
    fn from_fn((): (), f: impl FnMut(usize) -> R) -> Self {
        Lanes(std::array::from_fn(f))
    }
    #[inline(always)]
    fn load3((): (), s: &[R]) -> [Self; 3] {
        let s = &s[..3 * N];
        [0, 1, 2].map(|r| Self::load((), &s[r * N..]))
    }
    #[inline(always)]
    fn split3(m: [Self; 3]) -> [Self; 3] {
        // Component c of vector q is element 3q + c of the three arrays end to end.
        let mut out = [Lanes([R::zero(); N]); 3];
        for q in 0..N {
            for (c, o) in out.iter_mut().enumerate() {
                let g = 3 * q + c;
                o.0[q] = m[g / N].0[g % N];
            }
        }
        out
    }
    #[inline(always)]
    fn store3(f: [Self; 3], out: &mut [R]) {
        let out = &mut out[..3 * N];
        for q in 0..N {
            for c in 0..3 {
                out[3 * q + c] = f[c].0[q];
            }
        }
    }
    #[inline(always)]
    fn store(self, out: &mut [R]) {
        out[..N].copy_from_slice(&self.0);
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        Lanes(self.0.map(R::sqrt))
    }
    #[inline(always)]
    fn gt(self, o: Self) -> [bool; N] {
        std::array::from_fn(|q| self.0[q] > o.0[q])
    }
    #[inline(always)]
    fn ne(self, o: Self) -> [bool; N] {
        std::array::from_fn(|q| self.0[q] != o.0[q])
    }
    #[inline(always)]
    fn select(m: [bool; N], a: Self, b: Self) -> Self {
        Lanes(std::array::from_fn(|q| if m[q] { a.0[q] } else { b.0[q] }))
    }
    #[inline(always)]
    fn or_zero(self, m: [bool; N]) -> Self {
        let mut r = self.0;
        for q in 0..N {
            r[q] = if m[q] { r[q] } else { R::zero() };
        }
        Lanes(r)
    }
}

/// A SIMD level as a type, and a token: a value of it exists only where the CPU has what it
/// needs. It names the [`Wide`] type of each precision's segment blocks (the widest that
/// pays) and of blocks of eight, and makes their tokens.
pub(crate) trait Simd: Copy {
    /// The widest blocks in f32.
    type F32: Wide<R = f32>;
    /// Blocks of eight in f32 (after the widest ones).
    type F32x8: Wide<R = f32>;
    /// The widest blocks in f64.
    type F64: Wide<R = f64>;
    /// The token of [`F32`](Simd::F32).
    fn f32(self) -> <Self::F32 as Wide>::Isa;
    /// The token of [`F32x8`](Simd::F32x8).
    fn f32x8(self) -> <Self::F32x8 as Wide>::Isa;
    /// The token of [`F64`](Simd::F64).
    fn f64(self) -> <Self::F64 as Wide>::Isa;
}

/// The portable level: plain arrays of eight, compiled for what the build targets.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Portable;

impl Simd for Portable {
    type F32 = Lanes<f32, 8>;
    type F32x8 = Lanes<f32, 8>;
    type F64 = Lanes<f64, 8>;
    #[inline(always)]
    fn f32(self) {}
    #[inline(always)]
    fn f32x8(self) {}
    #[inline(always)]
    fn f64(self) {}
}

/// Work that runs at a SIMD level: its body, generic over the level, is written once and
/// compiled for each (see [`run`]).
pub(crate) trait Job {
    /// What it returns.
    type Out;
    /// Runs it at level `s`. Implementations are `#[inline(always)]`, so that the body is
    /// compiled inside the level's `#[target_feature]` function.
    fn run<S: Simd>(self, s: S) -> Self::Out;
}

/// Runs `job` at the level in use ([`level`]).
#[inline(always)]
pub(crate) fn run<J: Job>(job: J) -> J::Out {
    run_at(level(), job)
}

/// Runs `job` at level `at`, which must not be wider than the CPU has (panics if it is).
#[inline(always)]
pub(crate) fn run_at<J: Job>(at: Level, job: J) -> J::Out {
    match at {
        Level::Portable => job.run(Portable),
        #[cfg(target_arch = "x86_64")]
        Level::Avx2 => x86::run_avx2(job),
        #[cfg(target_arch = "x86_64")]
        Level::Avx512 => x86::run_avx512(job),
        #[cfg(not(target_arch = "x86_64"))]
        _ => panic!("SIMD level {} needs x86-64", at.name()),
    }
}

#[cfg(test)]
mod tests;
