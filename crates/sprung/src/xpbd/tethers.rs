//! Long-range attachments (tethers): each free particle may be no farther from its nearest
//! pin than its rest distance along the springs. A unilateral constraint, projected with
//! compliance 0 after the distance constraints; it caps the stretch a long chain of
//! constraints shows under a heavy load when the substeps cannot carry the load to the pin.
//!
//! The rest distance is the geodesic one: Dijkstra over the spring graph (edge lengths the
//! rest lengths) from every pinned particle at once; ties go to the smaller particle index,
//! so the tethers depend on the model alone.

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use crate::model::Model;
use crate::real::Real;

/// One tether per free particle that springs connect to a pin, in particle order.
#[derive(Clone, Debug, Default)]
pub(crate) struct Tethers<R: Real> {
    /// The free particle.
    pub(crate) particle: Vec<u32>,
    /// Its nearest pin along the springs.
    pub(crate) pin: Vec<u32>,
    /// The geodesic rest distance, metres.
    pub(crate) length: Vec<R>,
    /// The pinned particles the tethers were built for.
    pub(crate) pins: Vec<u32>,
}

impl<R: Real> Tethers<R> {
    /// The tethers of `model` as its pins are now.
    pub(crate) fn build(model: &Model<R>) -> Self {
        let n = model.particle_count();
        let pins = pinned(model);
        let mut dist = vec![f64::INFINITY; n];
        let mut from = vec![u32::MAX; n];
        let mut heap = BinaryHeap::new();
        for &p in &pins {
            dist[p as usize] = 0.0;
            from[p as usize] = p;
            heap.push(Reverse((0.0f64.to_bits(), p)));
        }
        if !pins.is_empty() {
            let inc = model.incidence();
            let sp = &model.springs;
            while let Some(Reverse((d, i))) = heap.pop() {
                let d = f64::from_bits(d);
                let i = i as usize;
                if d > dist[i] {
                    continue;
                }
                for &e in &inc.entries[inc.offsets[i] as usize..inc.offsets[i + 1] as usize] {
                    let s = (e >> 1) as usize;
                    let j = if e & 1 == 1 { sp.a[s] } else { sp.b[s] } as usize;
                    // Pins are sources: a path never goes through one.
                    if model.inv_mass[j] == R::zero() {
                        continue;
                    }
                    let nd = d + sp.rest_length[s].as_f64();
                    if nd < dist[j] || (nd == dist[j] && from[i] < from[j]) {
                        dist[j] = nd;
                        from[j] = from[i];
                        // Distances are non-negative, so their bits order as they do.
                        heap.push(Reverse((nd.to_bits(), j as u32)));
                    }
                }
            }
        }
        let mut t = Tethers {
            pins,
            ..Default::default()
        };
        for (i, (&w, (&f, &d))) in model
            .inv_mass
            .iter()
            .zip(from.iter().zip(&dist))
            .enumerate()
        {
            if w != R::zero() && f != u32::MAX {
                t.particle.push(i as u32);
                t.pin.push(f);
                t.length.push(R::lit(d));
            }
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

    #[test]
    fn geodesic_distance_to_the_nearest_pin() {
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
            shear: None,
            bending: None,
            pins: vec![(0, 0), (4, 0)],
        })
        .unwrap();
        let (model, _) = b.finalize::<f64>().unwrap();
        let t = Tethers::build(&model);
        assert_eq!(t.pins, vec![0, 4]);
        assert_eq!(t.len(), 18);
        // Particle (1, 2) = 11: 1 + 2 steps from pin 0, 3 + 2 from pin 4.
        let k = t.particle.iter().position(|&p| p == 11).unwrap();
        assert_eq!((t.pin[k], t.length[k]), (0, 1.5));
        // Particle (2, 3) = 17: 2 + 3 from either pin; the tie goes to pin 0.
        let k = t.particle.iter().position(|&p| p == 17).unwrap();
        assert_eq!((t.pin[k], t.length[k]), (0, 2.5));
        // Particle (3, 1) = 8: nearer pin 4.
        let k = t.particle.iter().position(|&p| p == 8).unwrap();
        assert_eq!((t.pin[k], t.length[k]), (4, 1.0));
        assert!(t.pins_match(&model));
    }
}
