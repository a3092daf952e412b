//! Snapshots: everything a world's next step depends on, as bytes (`World::snapshot`,
//! `World::restore`, in world/snapshot.rs).
//!
//! A [`Snapshot`] is a little-endian byte string written by [`SnapshotWriter`] and read back
//! by [`SnapshotReader`]: plain numbers and arrays, each array prefixed by its length, every
//! real number as the bits of the world's precision, so that a restore gives back the same
//! bits. The engine does no file I/O: sprung-scene puts a snapshot into a checkpoint file
//! (magic, version, checksum, the scene's text). The reader checks every length against the
//! bytes that are left before it allocates, so bytes from anywhere are refused with an
//! error, never a panic.

use crate::error::{Error, Result};
use crate::real::{Precision, Real, Vec3, Vector3};

/// The layout of the bytes [`World::snapshot`](crate::World::snapshot) writes; a snapshot of
/// another layout is refused.
pub const SNAPSHOT_LAYOUT: u32 = 3;

/// A world's state at one step, as bytes (see the module documentation).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Snapshot {
    bytes: Vec<u8>,
}

impl Snapshot {
    /// A snapshot from bytes (checked when restored).
    #[must_use]
    pub fn from_bytes(bytes: Vec<u8>) -> Self {
        Self { bytes }
    }

    /// The bytes.
    #[must_use]
    pub fn as_bytes(&self) -> &[u8] {
        &self.bytes
    }

    /// The bytes, taken.
    #[must_use]
    pub fn into_bytes(self) -> Vec<u8> {
        self.bytes
    }

    /// Its size in bytes.
    #[must_use]
    pub fn len(&self) -> usize {
        self.bytes.len()
    }

    /// Whether it holds no bytes (no world writes such a snapshot).
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.bytes.is_empty()
    }
}

/// Writes numbers and arrays as little-endian bytes.
#[derive(Debug, Default)]
pub struct SnapshotWriter {
    buf: Vec<u8>,
}

impl SnapshotWriter {
    /// An empty writer.
    #[must_use]
    pub fn new() -> Self {
        Self::default()
    }
    /// The bytes written.
    #[must_use]
    pub fn finish(self) -> Vec<u8> {
        self.buf
    }
    /// One byte.
    pub fn u8(&mut self, v: u8) {
        self.buf.push(v);
    }
    /// A bool as one byte (0 or 1).
    pub fn bool(&mut self, v: bool) {
        self.buf.push(u8::from(v));
    }
    /// A u32.
    pub fn u32(&mut self, v: u32) {
        self.buf.extend_from_slice(&v.to_le_bytes());
    }
    /// A u64.
    pub fn u64(&mut self, v: u64) {
        self.buf.extend_from_slice(&v.to_le_bytes());
    }
    /// A length or index, as a u64.
    pub fn len(&mut self, v: usize) {
        self.u64(v as u64);
    }
    /// An f64, bit for bit.
    pub fn f64(&mut self, v: f64) {
        self.buf.extend_from_slice(&v.to_bits().to_le_bytes());
    }
    /// An optional f64: a flag, then the value.
    pub fn opt_f64(&mut self, v: Option<f64>) {
        self.bool(v.is_some());
        if let Some(v) = v {
            self.f64(v);
        }
    }
    /// Three f64.
    pub fn f64x3(&mut self, v: [f64; 3]) {
        v.iter().for_each(|&x| self.f64(x));
    }
    /// A byte string, length first.
    pub fn bytes(&mut self, v: &[u8]) {
        self.len(v.len());
        self.buf.extend_from_slice(v);
    }
    /// A UTF-8 string, length first.
    pub fn str(&mut self, v: &str) {
        self.bytes(v.as_bytes());
    }
    /// u32 values, length first.
    pub fn u32s(&mut self, v: &[u32]) {
        self.len(v.len());
        v.iter().for_each(|&x| self.u32(x));
    }
    /// f64 values, length first.
    pub fn f64s(&mut self, v: &[f64]) {
        self.len(v.len());
        v.iter().for_each(|&x| self.f64(x));
    }
    /// Reals of the world's precision, bit for bit, length first.
    pub fn reals<R: Real>(&mut self, v: &[R]) {
        self.len(v.len());
        self.buf.extend_from_slice(bytemuck::cast_slice(v));
    }
    /// Vectors of the world's precision, bit for bit, length first (in vectors).
    pub fn vec3s<R: Real>(&mut self, v: &[Vec3<R>]) {
        self.len(v.len());
        self.buf.extend_from_slice(bytemuck::cast_slice(v));
    }
}

/// Reads what a [`SnapshotWriter`] wrote; every read names what it reads in its error.
#[derive(Debug)]
pub struct SnapshotReader<'a> {
    buf: &'a [u8],
    pos: usize,
}

impl<'a> SnapshotReader<'a> {
    /// A reader at the start of `buf`.
    #[must_use]
    pub fn new(buf: &'a [u8]) -> Self {
        Self { buf, pos: 0 }
    }

    /// Bytes not read yet.
    #[must_use]
    pub fn remaining(&self) -> usize {
        self.buf.len() - self.pos
    }

    /// An error naming `what` and where it is.
    #[must_use]
    pub fn error(&self, what: &str, message: impl Into<String>) -> Error {
        Error::invalid(format!("snapshot {what}"), message.into())
    }

    /// Errors unless every byte was read.
    pub fn finish(&self) -> Result<()> {
        if self.remaining() == 0 {
            Ok(())
        } else {
            Err(self.error(
                "end",
                format!(
                    "{} bytes follow the end of the data (at byte {})",
                    self.remaining(),
                    self.pos
                ),
            ))
        }
    }

    fn take(&mut self, n: usize, what: &str) -> Result<&'a [u8]> {
        if n > self.remaining() {
            return Err(self.error(
                what,
                format!(
                    "the data ends early: {n} bytes needed at byte {}, {} left (truncated or not a snapshot)",
                    self.pos,
                    self.remaining()
                ),
            ));
        }
        let s = &self.buf[self.pos..self.pos + n];
        self.pos += n;
        Ok(s)
    }

    fn array<const N: usize>(&mut self, what: &str) -> Result<[u8; N]> {
        let s = self.take(N, what)?;
        let mut a = [0u8; N];
        a.copy_from_slice(s);
        Ok(a)
    }

    /// One byte.
    pub fn u8(&mut self, what: &str) -> Result<u8> {
        Ok(self.array::<1>(what)?[0])
    }
    /// A bool (0 or 1; anything else is an error).
    pub fn bool(&mut self, what: &str) -> Result<bool> {
        match self.u8(what)? {
            0 => Ok(false),
            1 => Ok(true),
            b => Err(self.error(what, format!("expected a flag 0 or 1, got {b}"))),
        }
    }
    /// A u32.
    pub fn u32(&mut self, what: &str) -> Result<u32> {
        Ok(u32::from_le_bytes(self.array(what)?))
    }
    /// A u64.
    pub fn u64(&mut self, what: &str) -> Result<u64> {
        Ok(u64::from_le_bytes(self.array(what)?))
    }
    /// A length of items of `item` bytes each: errors when fewer bytes are left than it
    /// needs (so a bad length never allocates).
    pub fn len(&mut self, what: &str, item: usize) -> Result<usize> {
        let n = self.u64(what)?;
        let fits = usize::try_from(n)
            .ok()
            .and_then(|n| n.checked_mul(item.max(1)))
            .is_some_and(|b| b <= self.remaining());
        if !fits {
            return Err(self.error(
                what,
                format!(
                    "a length of {n} items is more than the {} bytes left (truncated or corrupted)",
                    self.remaining()
                ),
            ));
        }
        Ok(n as usize)
    }
    /// An f64.
    pub fn f64(&mut self, what: &str) -> Result<f64> {
        Ok(f64::from_bits(self.u64(what)?))
    }
    /// An optional f64.
    pub fn opt_f64(&mut self, what: &str) -> Result<Option<f64>> {
        Ok(if self.bool(what)? {
            Some(self.f64(what)?)
        } else {
            None
        })
    }
    /// Three f64.
    pub fn f64x3(&mut self, what: &str) -> Result<[f64; 3]> {
        Ok([self.f64(what)?, self.f64(what)?, self.f64(what)?])
    }
    /// A byte string.
    pub fn bytes(&mut self, what: &str) -> Result<&'a [u8]> {
        let n = self.len(what, 1)?;
        self.take(n, what)
    }
    /// A UTF-8 string.
    pub fn str(&mut self, what: &str) -> Result<&'a str> {
        let b = self.bytes(what)?;
        std::str::from_utf8(b).map_err(|_| self.error(what, "is not UTF-8 text"))
    }
    /// u32 values.
    pub fn u32s(&mut self, what: &str) -> Result<Vec<u32>> {
        let n = self.len(what, 4)?;
        (0..n).map(|_| self.u32(what)).collect()
    }
    /// f64 values.
    pub fn f64s(&mut self, what: &str) -> Result<Vec<f64>> {
        let n = self.len(what, 8)?;
        (0..n).map(|_| self.f64(what)).collect()
    }
    /// Reals of the world's precision.
    pub fn reals<R: Real>(&mut self, what: &str) -> Result<Vec<R>> {
        let size = std::mem::size_of::<R>();
        let n = self.len(what, size)?;
        let b = self.take(n * size, what)?;
        Ok(b.chunks_exact(size)
            .map(bytemuck::pod_read_unaligned::<R>)
            .collect())
    }
    /// Vectors of the world's precision.
    pub fn vec3s<R: Real>(&mut self, what: &str) -> Result<Vec<Vec3<R>>> {
        let size = std::mem::size_of::<Vec3<R>>();
        let n = self.len(what, size)?;
        let b = self.take(n * size, what)?;
        Ok(b.chunks_exact(size)
            .map(bytemuck::pod_read_unaligned::<Vec3<R>>)
            .collect())
    }
    /// Vectors, exactly `n` of them (`n` is what the world has).
    pub fn vec3s_of<R: Real>(&mut self, what: &str, n: usize) -> Result<Vec<Vec3<R>>> {
        let v = self.vec3s::<R>(what)?;
        self.expect_len(what, v.len(), n)?;
        Ok(v)
    }
    /// Errors unless `got == want`.
    pub fn expect_len(&self, what: &str, got: usize, want: usize) -> Result<()> {
        if got == want {
            Ok(())
        } else {
            Err(self.error(what, format!("has {got} entries but this world has {want}")))
        }
    }
}

/// The byte that names a precision in a snapshot: its size in bytes.
#[must_use]
pub fn precision_tag(p: Precision) -> u8 {
    match p {
        Precision::F32 => 4,
        Precision::F64 => 8,
    }
}

/// Checks that vector values are finite.
pub(crate) fn check_finite<R: Real>(r: &SnapshotReader, what: &str, v: &[Vec3<R>]) -> Result<()> {
    match v.iter().position(|p| !p.is_finite()) {
        None => Ok(()),
        Some(i) => Err(r.error(what, format!("entry {i} is not finite"))),
    }
}

/// Writes a kept acceleration (or velocity change) and whether it is valid.
pub(crate) fn save_cached<R: Real>(w: &mut SnapshotWriter, a: &[Vec3<R>], fresh: bool) {
    w.bool(fresh);
    w.vec3s::<R>(if fresh { a } else { &[] });
}

/// Reads what [`save_cached`] wrote for `n` particles.
pub(crate) fn load_cached<R: Real>(
    r: &mut SnapshotReader,
    what: &str,
    n: usize,
) -> Result<(Vec<Vec3<R>>, bool)> {
    let fresh = r.bool(what)?;
    let a = r.vec3s::<R>(what)?;
    r.expect_len(what, a.len(), if fresh { n } else { 0 })?;
    check_finite::<R>(r, what, &a)?;
    Ok((a, fresh))
}
