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

use crate::model::Model;
use crate::real::Real;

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

/// The pinned particles of `model`, in index order.
fn pinned<R: Real>(model: &Model<R>) -> Vec<u32> {
    (0..model.particle_count())
        .filter(|&i| model.inv_mass[i] == R::zero())
        .map(|i| i as u32)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::builder::{ClothDesc, ModelBuilder};
    use crate::model::SpringParams;

    fn cloth(shear: bool, pins: Vec<(usize, usize)>) -> Model<f64> {
        let mut b = ModelBuilder::new();
        let p = SpringParams::new(100.0, 0.0);
        b.cloth(&ClothDesc {
            name: "c".into(),
            origin: [0.0; 3],
            u: [1.0, 0.0, 0.0],
            v: [0.0, 0.0, 1.0],
            width: 5,
            height: 4,
            spacing: 0.5,
            particle_mass: 1.0,
            radius: 0.0,
            structural: p,
            shear: shear.then_some(p),
            bending: None,
            pins,
        })
        .unwrap();
        b.finalize::<f64>().unwrap().0
    }

    fn tethers_of(t: &Tethers<f64>, particle: u32) -> Vec<(u32, f64)> {
        let k = t.particle.iter().position(|&p| p == particle).unwrap();
        (t.offsets[k] as usize..t.offsets[k + 1] as usize)
            .map(|e| (t.pin[e], t.length[e]))
            .collect()
    }

    #[test]
    fn without_shear_the_distance_runs_along_the_grid_to_every_pin() {
        // No diagonal springs: the triangles have no spring across them, so the distance
        // is the graph's (steps of 0.5 m along the grid).
        let model = cloth(false, vec![(0, 0), (4, 0)]);
        let t = Tethers::build(&model);
        assert_eq!(t.pins, vec![0, 4]);
        assert_eq!((t.particles(), t.len()), (18, 36));
        // Particle (1, 2) = 11: 1 + 2 steps from pin 0, 3 + 2 from pin 4.
        assert_eq!(tethers_of(&t, 11), vec![(0, 1.5), (4, 2.5)]);
        assert!(t.pins_match(&model));
    }

    #[test]
    fn with_shear_the_distance_is_the_straight_line_across_the_sheet() {
        let model = cloth(true, vec![(0, 0), (4, 0)]);
        let t = Tethers::build(&model);
        // Particle (i, j) = 5j + i lies at (0.5 i, 0, 0.5 j): the straight-line distance,
        // not the grid's path (for (2, 1): 0.5·(1 + √2) = 1.207 along springs, 0.5·√5 =
        // 1.118 straight).
        for j in 0..4usize {
            for i in 0..5usize {
                let p = (5 * j + i) as u32;
                if j == 0 && (i == 0 || i == 4) {
                    continue;
                }
                let got = tethers_of(&t, p);
                let want = |pi: f64| 0.5 * ((i as f64 - pi).powi(2) + (j as f64).powi(2)).sqrt();
                assert_eq!(got.len(), 2, "particle {p}");
                assert_eq!((got[0].0, got[1].0), (0, 4));
                for (k, pi) in [0.0, 4.0].into_iter().enumerate() {
                    let w = want(pi);
                    assert!(
                        (got[k].1 - w).abs() < 1e-12,
                        "particle ({i}, {j}) to pin {k}: {} != {w}",
                        got[k].1
                    );
                }
            }
        }
    }

    #[test]
    fn above_four_pins_each_particle_gets_its_nearest() {
        let pins: Vec<_> = (0..5).map(|i| (i, 0)).collect();
        let model = cloth(true, pins);
        let t = Tethers::build(&model);
        assert_eq!((t.particles(), t.len()), (15, 15));
        // Particle (3, 2) = 13: straight down to pin (3, 0), 1 m.
        assert_eq!(tethers_of(&t, 13), vec![(3, 1.0)]);
    }

    #[test]
    fn unfolding_gives_the_planar_distance() {
        // Source at the origin; A = (1, 0), B = (0, 1); C = (1, 1): √2.
        let d = unfold(1.0, 1.0, 2f64.sqrt(), 1.0, 1.0).unwrap();
        assert!((d - 2f64.sqrt()).abs() < 1e-15);
        // The line from the source to C misses AB: no straight path across.
        assert_eq!(unfold(1.0, 2.0, 1.0, 3.0, 2.5), None);
    }
}
