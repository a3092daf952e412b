//! Precision: one source for `f32` and `f64`.
//!
//! Every engine type is generic over [`Real`]; `Real::Vec3` is glam's `Vec3` (12 bytes) for
//! `f32` and `DVec3` (24 bytes) for `f64`, both `repr(C)` and `Pod`, so a particle array maps
//! without copying onto a NumPy `(N, 3)` array or a WebGL buffer.

use crate::choice::Choice;
use std::fmt::{Debug, Display};
use std::iter::Sum;
use std::ops::{Add, AddAssign, Div, DivAssign, Mul, MulAssign, Neg, Sub, SubAssign};

/// A floating-point scalar the engine runs in: `f32` (games) or `f64` (convergence studies).
pub trait Real:
    num_traits::Float
    + Default
    + Debug
    + Display
    + Send
    + Sync
    + 'static
    + AddAssign
    + SubAssign
    + MulAssign
    + DivAssign
    + Sum
    + bytemuck::Pod
{
    /// The 3-vector of this precision.
    type Vec3: Vector3<Self>;
    /// `"f32"` or `"f64"`.
    const NAME: &'static str;
    /// Which of the two it is, for code that picks a kernel by precision.
    const PRECISION: Precision;
    /// Converts from `f64` (rounding for `f32`).
    fn lit(x: f64) -> Self;
    /// Converts to `f64` (exact).
    fn as_f64(self) -> f64;
}

/// The two precisions a [`Real`] can be.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Precision {
    /// `f32`: 4-byte scalars, 12-byte vectors.
    F32,
    /// `f64`: 8-byte scalars, 24-byte vectors.
    F64,
}

impl Precision {
    /// `"f32"` or `"f64"` ([`Choice::name`]).
    #[must_use]
    pub fn name(self) -> &'static str {
        Choice::name(self)
    }
}

impl Choice for Precision {
    const WHAT: &'static str = "precision";
    const ALL: &'static [Self] = &[Precision::F32, Precision::F64];

    fn name(self) -> &'static str {
        match self {
            Precision::F32 => "f32",
            Precision::F64 => "f64",
        }
    }
}

/// The vector operations the engine needs, implemented by glam's `Vec3` and `DVec3`.
pub trait Vector3<R>:
    Copy
    + Default
    + Debug
    + PartialEq
    + Send
    + Sync
    + 'static
    + Add<Output = Self>
    + Sub<Output = Self>
    + Neg<Output = Self>
    + Mul<R, Output = Self>
    + Div<R, Output = Self>
    + AddAssign
    + SubAssign
    + MulAssign<R>
    + bytemuck::Pod
{
    /// The zero vector.
    const ZERO: Self;
    /// A vector from components.
    fn new(x: R, y: R, z: R) -> Self;
    /// Dot product.
    fn dot(self, o: Self) -> R;
    /// Cross product.
    fn cross(self, o: Self) -> Self;
    /// Euclidean length.
    fn length(self) -> R;
    /// Squared length.
    fn length_squared(self) -> R;
    /// Components as an array.
    fn to_array(self) -> [R; 3];
    /// Whether all components are finite.
    fn is_finite(self) -> bool;
}

macro_rules! impl_real {
    ($r:ty, $v:ty, $name:literal, $p:ident) => {
        impl Real for $r {
            type Vec3 = $v;
            const NAME: &'static str = $name;
            const PRECISION: Precision = Precision::$p;
            #[inline(always)]
            fn lit(x: f64) -> Self {
                x as $r
            }
            #[inline(always)]
            fn as_f64(self) -> f64 {
                self as f64
            }
        }
        impl Vector3<$r> for $v {
            const ZERO: Self = <$v>::ZERO;
            #[inline(always)]
            fn new(x: $r, y: $r, z: $r) -> Self {
                <$v>::new(x, y, z)
            }
            #[inline(always)]
            fn dot(self, o: Self) -> $r {
                <$v>::dot(self, o)
            }
            #[inline(always)]
            fn cross(self, o: Self) -> Self {
                <$v>::cross(self, o)
            }
            #[inline(always)]
            fn length(self) -> $r {
                <$v>::length(self)
            }
            #[inline(always)]
            fn length_squared(self) -> $r {
                <$v>::length_squared(self)
            }
            #[inline(always)]
            fn to_array(self) -> [$r; 3] {
                <$v>::to_array(&self)
            }
            #[inline(always)]
            fn is_finite(self) -> bool {
                <$v>::is_finite(self)
            }
        }
    };
}

impl_real!(f32, glam::Vec3, "f32", F32);
impl_real!(f64, glam::DVec3, "f64", F64);

/// The vector type of precision `R`.
pub type Vec3<R> = <R as Real>::Vec3;

/// A vector of precision `R` from `f64` components.
#[inline]
#[must_use]
pub fn vec3<R: Real>(x: f64, y: f64, z: f64) -> Vec3<R> {
    Vec3::<R>::new(R::lit(x), R::lit(y), R::lit(z))
}

/// A vector of precision `R` from an `f64` array.
#[inline]
#[must_use]
pub fn vec3_from<R: Real>(a: [f64; 3]) -> Vec3<R> {
    vec3::<R>(a[0], a[1], a[2])
}

/// The components of a vector as `f64`.
#[inline]
#[must_use]
pub fn to_f64<R: Real>(v: Vec3<R>) -> [f64; 3] {
    let a = v.to_array();
    [a[0].as_f64(), a[1].as_f64(), a[2].as_f64()]
}
