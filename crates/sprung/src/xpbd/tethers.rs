//! Long-range attachments (tethers): a free particle may be no farther from a pin than its
//! rest distance to it over the body. A unilateral constraint, projected with compliance 0
//! after the distance constraints; it caps the stretch a long chain of constraints shows
//! under a heavy load when the substeps cannot carry the load to the pin.
//!
//! Which pins: every pin a particle is connected to when the model has at most
//! [`ALL_PINS`] pins (a cloth hung from two corners gets a tether to each corner, which
//! holds the edge between them straight), otherwise the nearest one.
//!
//! The rest distance is measured over the rest shape the springs describe, from the rest
//! lengths alone: Dijkstra over the spring graph, where a particle reached through a
//! triangle whose three edges are springs may also be reached in a straight line across it
//! (the fast-marching update of Kimmel and Sethian 1998, unfolding the two known corners'
//! distances into the plane of the triangle). On a flat sheet that gives the straight-line
//! distance where the graph alone would give a path along the grid (up to 8 % longer on a
//! cloth of structural and shear springs, slack a tether would let the cloth stretch by);
//! a rope or a lattice without triangles gets the graph distance, exact along a chain.
//! Either is an upper bound on how far the particle can be from the pin without stretching
//! a spring, so a tether never pulls on a body at rest. Ties go to the smaller particle
//! index, so the tethers depend on the model alone.

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use super::project::{Shared, for_chunks};
use crate::model::Model;
use crate::real::{Precision, Real};
use crate::simd::{Simd, Wide};

/// At most this many pins: every particle is tethered to each pin it is connected to.
/// Above it, to its nearest pin only.
pub(crate) const ALL_PINS: usize = 4;

/// The tethers, grouped by free particle in particle order.
#[derive(Clone, Debug, Default)]
pub(crate) struct Tethers<R: Real> {
    /// The free particles that have tethers, in increasing order.
    pub(crate) particle: Vec<u32>,
    /// `offsets[k]..offsets[k + 1]` are the tethers of `particle[k]` (`particle.len() + 1`
    /// entries, or none when there are no tethers).
    pub(crate) offsets: Vec<u32>,
    /// The pin of each tether.
    pub(crate) pin: Vec<u32>,
    /// Its rest distance, metres.
    pub(crate) length: Vec<R>,
    /// The pinned particles the tethers were built for.
    pub(crate) pins: Vec<u32>,
}

/// The rest geometry the distances are measured over.
struct Geometry<'a, R: Real> {
    model: &'a Model<R>,
    /// `tris[tri_offsets[i]..tri_offsets[i + 1]]`: the triangles at particle `i`.
    tri_offsets: Vec<u32>,
    tris: Vec<u32>,
    /// The rest lengths of each triangle's edges (p0p1, p1p2, p2p0), where all three are
    /// springs.
    tri_edges: Vec<Option<[f64; 3]>>,
}

impl<'a, R: Real> Geometry<'a, R> {
    fn new(model: &'a Model<R>) -> Self {
        let n = model.particle_count();
        let tris = &model.triangles;
        let mut count = vec![0u32; n + 1];
        for t in tris {
            for &p in t {
                count[p as usize + 1] += 1;
            }
        }
        for i in 0..n {
            count[i + 1] += count[i];
        }
        let mut fill = count.clone();
        let mut at = vec![0u32; count[n] as usize];
        for (k, t) in tris.iter().enumerate() {
            for &p in t {
                at[fill[p as usize] as usize] = k as u32;
                fill[p as usize] += 1;
            }
        }
        let tri_edges = tris
            .iter()
            .map(|&[p, q, r]| Some([rest(model, p, q)?, rest(model, q, r)?, rest(model, r, p)?]))
            .collect();
        Self {
            model,
            tri_offsets: count,
            tris: at,
            tri_edges,
        }
    }

    /// Rest distances from `sources` (each its own origin): the distance to the nearest
    /// source and which source it is (`u32::MAX` where none is reachable). Paths may pass
    /// through other pins (a cloth's straight line from one corner to a particle beside the
    /// other may cross the triangles at that corner).
    fn march(&self, sources: &[u32]) -> (Vec<f64>, Vec<u32>) {
        let model = self.model;
        let n = model.particle_count();
        let mut dist = vec![f64::INFINITY; n];
        let mut from = vec![u32::MAX; n];
        let mut done = vec![false; n];
        let mut heap = BinaryHeap::new();
        for &p in sources {
            dist[p as usize] = 0.0;
            from[p as usize] = p;
            heap.push(Reverse((0.0f64.to_bits(), p)));
        }
        let inc = model.incidence();
        let sp = &model.springs;
        let relax = |heap: &mut BinaryHeap<_>,
                     dist: &mut [f64],
                     from: &mut [u32],
                     j: usize,
                     d: f64,
                     f: u32| {
            if d < dist[j] || (d == dist[j] && f < from[j]) {
                dist[j] = d;
                from[j] = f;
                // Distances are non-negative, so their bits order as they do.
                heap.push(Reverse((d.to_bits(), j as u32)));
            }
        };
        while let Some(Reverse((d, i))) = heap.pop() {
            let i = i as usize;
            let d = f64::from_bits(d);
            if done[i] || d > dist[i] {
                continue;
            }
            done[i] = true;
            let f = from[i];
            for &e in &inc.entries[inc.offsets[i] as usize..inc.offsets[i + 1] as usize] {
                let s = (e >> 1) as usize;
                let j = if e & 1 == 1 { sp.a[s] } else { sp.b[s] } as usize;
                if !done[j] {
                    relax(
                        &mut heap,
                        &mut dist,
                        &mut from,
                        j,
                        d + sp.rest_length[s].as_f64(),
                        f,
                    );
                }
            }
            // Across each triangle with i and another settled corner of the same source.
            let tri = &self.tris[self.tri_offsets[i] as usize..self.tri_offsets[i + 1] as usize];
            for &t in tri {
                let Some(len) = self.tri_edges[t as usize] else {
                    continue;
                };
                let corners = model.triangles[t as usize];
                let at = corners
                    .iter()
                    .position(|&p| p as usize == i)
                    .expect("a corner");
                for (o, third) in [(1, 2), (2, 1)] {
                    let (j, k) = (
                        corners[(at + o) % 3] as usize,
                        corners[(at + third) % 3] as usize,
                    );
                    if !done[j] || from[j] != f || done[k] {
                        continue;
                    }
                    // Edge lengths |ij|, |ik|, |jk| from the triangle's (p0p1, p1p2, p2p0).
                    let edge = |u: usize, v: usize| {
                        let (pu, pv) = (
                            corners
                                .iter()
                                .position(|&p| p as usize == u)
                                .expect("corner"),
                            corners
                                .iter()
                                .position(|&p| p as usize == v)
                                .expect("corner"),
                        );
                        if (pu + 1) % 3 == pv { len[pu] } else { len[pv] }
                    };
                    if let Some(dk) = unfold(d, dist[j], edge(i, j), edge(i, k), edge(j, k)) {
                        relax(&mut heap, &mut dist, &mut from, k, dk.max(d), f);
                    }
                }
            }
        }
        (dist, from)
    }
}

/// The rest length of a spring between `p` and `q` (the shortest, if several).
fn rest<R: Real>(model: &Model<R>, p: u32, q: u32) -> Option<f64> {
    super::springs_between(model, p, q)
        .map(|s| model.springs.rest_length[s].as_f64())
        .reduce(f64::min)
}

/// The distance to corner C of a triangle ABC from a source whose distances to A and B are
/// `ta` and `tb`: A, B and the source unfolded into the plane of the triangle, the source
/// on the far side of AB from C. `None` where the straight line from the source to C does
/// not cross AB (the path then goes along an edge) or the lengths do not form triangles.
fn unfold(ta: f64, tb: f64, c: f64, b: f64, a: f64) -> Option<f64> {
    // A at the origin, B at (c, 0), C above the axis.
    let cx = (b * b - a * a + c * c) / (2.0 * c);
    let cy2 = b * b - cx * cx;
    let sx = (ta * ta - tb * tb + c * c) / (2.0 * c);
    let sy2 = ta * ta - sx * sx;
    if !(cy2 > 0.0 && sy2 >= 0.0) {
        return None;
    }
    let (cy, sy) = (cy2.sqrt(), -sy2.sqrt());
    // Where the line from the source to C crosses the axis.
    let cross = sx + (cx - sx) * (-sy) / (cy - sy);
    if !(0.0..=c).contains(&cross) {
        return None;
    }
    Some(((cx - sx) * (cx - sx) + (cy - sy) * (cy - sy)).sqrt())
}

impl<R: Real> Tethers<R> {
    /// The tethers of `model` as its pins are now.
    pub(crate) fn build(model: &Model<R>) -> Self {
        let n = model.particle_count();
        let pins = pinned(model);
        let mut t = Tethers {
            pins: pins.clone(),
            ..Default::default()
        };
        if pins.is_empty() {
            return t;
        }
        let geo = Geometry::new(model);
        // Per particle, its (pin, distance) in pin order.
        let mut each: Vec<Vec<(u32, f64)>> = vec![Vec::new(); n];
        if pins.len() <= ALL_PINS {
            for &p in &pins {
                let (dist, _) = geo.march(&[p]);
                for (i, &d) in dist.iter().enumerate() {
                    if d.is_finite() && model.inv_mass[i] != R::zero() {
                        each[i].push((p, d));
                    }
                }
            }
        } else {
            let (dist, from) = geo.march(&pins);
            for i in 0..n {
                if from[i] != u32::MAX && model.inv_mass[i] != R::zero() {
                    each[i].push((from[i], dist[i]));
                }
            }
        }
        for (i, list) in each.iter().enumerate() {
            if list.is_empty() {
                continue;
            }
            if t.offsets.is_empty() {
                t.offsets.push(0);
            }
            t.particle.push(i as u32);
            for &(p, d) in list {
                t.pin.push(p);
                t.length.push(R::lit(d));
            }
            t.offsets.push(t.pin.len() as u32);
        }
        t
    }

    /// Whether the model's pins are still those the tethers were built for.
    pub(crate) fn pins_match(&self, model: &Model<R>) -> bool {
        let mut it = self.pins.iter();
        model
            .inv_mass
            .iter()
            .enumerate()
            .filter(|(_, w)| **w == R::zero())
            .all(|(i, _)| it.next() == Some(&(i as u32)))
            && it.next().is_none()
    }

    /// Number of tethers.
    pub(crate) fn len(&self) -> usize {
        self.pin.len()
    }

    /// Number of particles with tethers.
    pub(crate) fn particles(&self) -> usize {
        self.particle.len()
    }
}

/// |x_i − x_pin| ≤ L for each tether: the particle moved towards the pin, each particle's
/// tethers in order. Particles side by side with as many tethers each run as one block of
/// lanes (the same operations, so the same bits); the others one by one.
pub(super) fn project<R: Real>(t: &Tethers<R>, xs: Shared<R>, par: bool) {
    // Chunks of particles: each particle's tethers, in order, in one task.
    for_chunks(par, t.particles(), |s, e| {
        crate::simd::run(Chunk {
            t,
            range: s..e,
            x: xs,
        });
    });
}

/// The tethers of particles `range`, at a SIMD level.
struct Chunk<'a, R: Real> {
    t: &'a Tethers<R>,
    range: std::ops::Range<usize>,
    x: Shared<R>,
}

impl<R: Real> crate::simd::Job for Chunk<'_, R> {
    type Out = ();
    #[inline(always)]
    fn run<S: Simd>(self, s: S) {
        let (t, x) = (self.t, self.x.get());
        let mut k = self.range.start;
        while k < self.range.end {
            let left = self.range.end - k;
            // SAFETY: tether particles are distinct and free (one task each), pins are never
            // written, and both are particles of the positions (built from the model); R is
            // the precision the casts name.
            let did = unsafe {
                match R::PRECISION {
                    Precision::F32 => {
                        let length = bytemuck::cast_slice::<R, f32>(&t.length);
                        block::<S::F32x8>(s.f32x8(), t, length, x.cast(), k, left)
                    }
                    Precision::F64 => {
                        let length = bytemuck::cast_slice::<R, f64>(&t.length);
                        block::<S::F64>(s.f64(), t, length, x.cast(), k, left)
                    }
                }
            };
            if did == 0 {
                // SAFETY: as above.
                unsafe { one(t, k, x) };
                k += 1;
            } else {
                k += did;
            }
        }
    }
}

/// The tethers of particle `k`.
///
/// # Safety
/// `x` holds the positions of every particle of the tethers, and no other task reads or
/// writes particle `k` meanwhile.
#[inline(always)]
unsafe fn one<R: Real>(t: &Tethers<R>, k: usize, x: *mut R) {
    let i = t.particle[k] as usize;
    for q in t.offsets[k] as usize..t.offsets[k + 1] as usize {
        let p = t.pin[q] as usize;
        // SAFETY: the function's contract.
        unsafe {
            let pi = x.add(3 * i);
            let pp = x.add(3 * p);
            let d = [*pi - *pp, *pi.add(1) - *pp.add(1), *pi.add(2) - *pp.add(2)];
            let len2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
            let l = t.length[q];
            if len2 > l * l {
                let len = len2.sqrt();
                let f = (len - l) / len;
                *pi -= f * d[0];
                *pi.add(1) -= f * d[1];
                *pi.add(2) -= f * d[2];
            }
        }
    }
}

/// Particles `k..k + W::LANES` as one block of lanes, projected as [`one`] does lane by lane,
/// if there are that many of `left`, they are consecutive and they have as many tethers
/// each; returns how many particles it did (0 or `W::LANES`).
///
/// # Safety
/// As [`one`], for each of those particles; `length` is `t.length` and `x` the positions,
/// in `W`'s precision.
#[inline(always)]
unsafe fn block<W: Wide>(
    isa: W::Isa,
    t: &Tethers<impl Real>,
    length: &[W::R],
    x: *mut W::R,
    k: usize,
    left: usize,
) -> usize {
    let n = W::LANES;
    if left < n {
        return 0;
    }
    let (i0, o0) = (t.particle[k], t.offsets[k]);
    let c = t.offsets[k + 1] - o0;
    let fits = (1..n).all(|l| {
        t.particle[k + l] == i0 + l as u32 && t.offsets[k + l + 1] - t.offsets[k + l] == c
    });
    if !fits {
        return 0;
    }
    let (i0, o0, c) = (i0 as usize, o0 as usize, c as usize);
    // SAFETY: the caller's contract: particles i0..i0 + n are this task's, the pins are
    // particles no task writes, and tether o0 + l·c + j is lane l's j-th.
    unsafe {
        let own = std::slice::from_raw_parts_mut(x.add(3 * i0), 3 * n);
        let mut pi = W::split3(W::load3(isa, own));
        for j in 0..c {
            let q = |l: usize| o0 + l * c + j;
            let pin = |l: usize| 3 * *t.pin.get_unchecked(q(l)) as usize;
            let pp: [W; 3] = std::array::from_fn(|a| W::from_fn(isa, |l| *x.add(pin(l) + a)));
            let l = W::from_fn(isa, |l| *length.get_unchecked(q(l)));
            let d = [pi[0] - pp[0], pi[1] - pp[1], pi[2] - pp[2]];
            let len2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
            let far = len2.gt(l * l);
            let len = len2.sqrt();
            let f = (len - l) / len;
            pi = std::array::from_fn(|a| W::select(far, pi[a] - f * d[a], pi[a]));
        }
        W::store3(pi, own);
    }
    n
}

/// The pinned particles of `model`, in index order.
fn pinned<R: Real>(model: &Model<R>) -> Vec<u32> {
    (0..model.particle_count())
        .filter(|&i| model.inv_mass[i] == R::zero())
        .map(|i| i as u32)
        .collect()
}

#[cfg(test)]
#[path = "tethers_tests.rs"]
mod tests;
