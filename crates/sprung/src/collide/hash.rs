//! A spatial hash for particle–particle contacts: a uniform grid of cells as large as the
//! largest contact distance, hashed into a table of about 2N buckets. Building it is a
//! counting sort (O(N)); each particle then looks at the 27 cells around its own, so finding
//! all pairs is O(N) for a bounded density. Pairs come out sorted by (i, j), with the same
//! result for any thread count.

use rayon::prelude::*;

use crate::parallel::{CHUNK, threshold};
use crate::real::{Real, Vec3, Vector3};

/// Contact distance of two particles: the sum of their radii, at least `thickness`.
#[inline]
#[must_use]
pub fn contact_distance(ri: f64, rj: f64, thickness: f64) -> f64 {
    (ri + rj).max(thickness)
}

/// Whether particles `i` and `j` are closer than their contact distance.
#[inline]
fn touching<R: Real>(x: &[Vec3<R>], radius: &[R], thickness: f64, i: usize, j: usize) -> bool {
    let d = contact_distance(radius[i].as_f64(), radius[j].as_f64(), thickness);
    d > 0.0 && (x[j] - x[i]).length_squared().as_f64() < d * d
}

/// All pairs i < j closer than their contact distance, by checking every pair (O(N²)); for
/// tests and small sets.
#[must_use]
pub fn pairs_brute_force<R: Real>(x: &[Vec3<R>], radius: &[R], thickness: f64) -> Vec<[u32; 2]> {
    let mut out = Vec::new();
    for i in 0..x.len() {
        for j in i + 1..x.len() {
            if touching(x, radius, thickness, i, j) {
                out.push([i as u32, j as u32]);
            }
        }
    }
    out
}

/// The grid and its bucket table, kept between steps to reuse the allocations.
#[derive(Clone, Debug, Default)]
pub struct SpatialHash {
    /// Cell edge, metres.
    cell: f64,
    /// log2 of the bucket count.
    bits: u32,
    /// Cell of each particle (`None`: not finite).
    cells: Vec<Option<[i64; 3]>>,
    /// `items[start[b]..start[b + 1]]` are the particles of bucket b, in index order.
    start: Vec<u32>,
    /// Particle indices by bucket.
    items: Vec<u32>,
}

impl SpatialHash {
    /// An empty hash.
    #[must_use]
    pub fn new() -> Self {
        Self::default()
    }

    fn bucket(&self, c: [i64; 3]) -> usize {
        let h = (c[0] as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15)
            ^ (c[1] as u64).wrapping_mul(0xC2B2_AE3D_27D4_EB4F)
            ^ (c[2] as u64).wrapping_mul(0x1656_67B1_9E37_79F9);
        (h >> (64 - self.bits)) as usize
    }

    /// Bins the particles into cells of edge `cell` metres.
    fn build<R: Real>(&mut self, x: &[Vec3<R>], cell: f64) {
        let n = x.len();
        self.cell = cell;
        self.bits = (2 * n).next_power_of_two().max(64).trailing_zeros();
        let inv = 1.0 / cell;
        self.cells.clear();
        self.cells.extend(x.iter().map(|p| {
            let a = p.to_array();
            let c = [0, 1, 2].map(|k| a[k].as_f64() * inv);
            c.iter()
                .all(|v| v.is_finite())
                .then(|| c.map(|v| v.floor() as i64))
        }));
        let buckets = 1usize << self.bits;
        self.start.clear();
        self.start.resize(buckets + 1, 0);
        for k in 0..n {
            if let Some(c) = self.cells[k] {
                let b = self.bucket(c);
                self.start[b + 1] += 1;
            }
        }
        for b in 0..buckets {
            self.start[b + 1] += self.start[b];
        }
        let mut fill = self.start.clone();
        self.items.clear();
        self.items.resize(self.start[buckets] as usize, 0);
        for i in 0..n {
            if let Some(c) = self.cells[i] {
                let b = self.bucket(c);
                self.items[fill[b] as usize] = i as u32;
                fill[b] += 1;
            }
        }
    }

    /// The partners j > i of particle `i`, sorted, appended to `out`. Each neighbour cell is
    /// looked up in its bucket and only the particles of that very cell count, so a particle
    /// is found once even when two cells share a bucket.
    fn partners_of<R: Real>(
        &self,
        x: &[Vec3<R>],
        radius: &[R],
        thickness: f64,
        i: usize,
        out: &mut Vec<[u32; 2]>,
    ) {
        let Some(c) = self.cells[i] else { return };
        let from = out.len();
        for dz in -1..=1 {
            for dy in -1..=1 {
                for dx in -1..=1 {
                    let q = [
                        c[0].wrapping_add(dx),
                        c[1].wrapping_add(dy),
                        c[2].wrapping_add(dz),
                    ];
                    let b = self.bucket(q);
                    for &j in &self.items[self.start[b] as usize..self.start[b + 1] as usize] {
                        if j as usize > i
                            && self.cells[j as usize] == Some(q)
                            && touching(x, radius, thickness, i, j as usize)
                        {
                            out.push([i as u32, j]);
                        }
                    }
                }
            }
        }
        out[from..].sort_unstable();
    }

    /// All pairs i < j closer than their contact distance (sum of radii, at least
    /// `thickness`), sorted by (i, j), into `out`.
    pub fn pairs<R: Real>(
        &mut self,
        x: &[Vec3<R>],
        radius: &[R],
        thickness: f64,
        out: &mut Vec<[u32; 2]>,
    ) {
        out.clear();
        let largest = radius.iter().fold(0.0f64, |m, r| m.max(r.as_f64()));
        let cell = contact_distance(largest, largest, thickness);
        if !(cell > 0.0 && cell.is_finite()) || x.len() < 2 {
            return;
        }
        self.build::<R>(x, cell);
        let n = x.len();
        if n < threshold() {
            for i in 0..n {
                self.partners_of(x, radius, thickness, i, out);
            }
            return;
        }
        let this = &*self;
        let parts: Vec<Vec<[u32; 2]>> = (0..n.div_ceil(CHUNK))
            .into_par_iter()
            .map(|c| {
                let mut v = Vec::new();
                for i in c * CHUNK..((c + 1) * CHUNK).min(n) {
                    this.partners_of(x, radius, thickness, i, &mut v);
                }
                v
            })
            .collect();
        for p in parts {
            out.extend_from_slice(&p);
        }
    }
}
