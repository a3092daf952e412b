//! Long-range distance limits: along each row and column of a cloth and along each rope or
//! hair strand, particles 2, 4, 8, … apart may be no farther apart than the rest lengths
//! of the springs between them add up to. A unilateral constraint (it never pushes), with
//! compliance 0, projected after the distance constraints, coarsest span first.
//!
//! One projection of the distance constraints moves a correction about one spring along a
//! chain, so a long row stretched by a load or a fast swing needs as many projections as it
//! has springs to be pulled back; a limit over 2ᵏ springs pulls it back over 2ᵏ springs at
//! once, and the spans 2, 4, … 2ᵏ nest, so every stretch of a row is bounded within one
//! pass. The bound is valid whatever the shape: the distance between two particles is at
//! most the length of any path of springs between them, and no spring on the path is
//! stretched while it holds; on a straight row it is the rest distance itself. The tethers
//! to the pins (`tethers.rs`) are the same idea for a pin and a particle.
//!
//! Built from the bodies the builders recorded (cloth grids, ropes, hair), over the
//! structural springs that are still there: a row cut by a tear is two rows. Spans are
//! aligned to the start of each run of springs, so the limits of one span and one row share
//! particles only at their ends: even and odd ones take two colours, rows and columns
//! others, so each colour projects in parallel with the same bits for any thread count.

use crate::model::{BodyKind, Model};
use crate::real::Real;

/// The limits, by colour.
#[derive(Clone, Debug, Default)]
pub(crate) struct Limits<R: Real> {
    /// The two particles of each limit.
    pub(crate) ends: Vec<[u32; 2]>,
    /// Its length, metres: the sum of the rest lengths along its path.
    pub(crate) length: Vec<R>,
    /// `path[path_at[k]..path_at[k + 1]]`: the springs along limit `k`.
    path_at: Vec<u32>,
    path: Vec<u32>,
    /// `colour[c]..colour[c + 1]`: the limits of colour `c` (coarsest span first).
    pub(crate) colour: Vec<usize>,
}

/// One chain: the particles in order and the springs between consecutive ones.
pub(super) struct Chain {
    pub(super) particles: Vec<u32>,
    pub(super) springs: Vec<u32>,
}

/// The chains of structural springs of `model`'s bodies: cloth rows, ropes and hair strands
/// (`[0]`), and cloth columns (`[1]`). The chains of one entry share no particle.
pub(super) fn chains<R: Real>(model: &Model<R>) -> [Vec<Chain>; 2] {
    let mut chains: [Vec<Chain>; 2] = [Vec::new(), Vec::new()];
    let spring = |p: u32, q: u32| spring_between(model, p, q);
    for body in &model.bodies {
        let first = body.particles.start as u32;
        match body.kind {
            BodyKind::Cloth { width, height } => {
                let (w, h) = (width as u32, height as u32);
                for j in 0..h {
                    let row: Vec<u32> = (0..w).map(|i| first + j * w + i).collect();
                    split(&row, &spring, &mut chains[0]);
                }
                for i in 0..w {
                    let col: Vec<u32> = (0..h).map(|j| first + j * w + i).collect();
                    split(&col, &spring, &mut chains[1]);
                }
            }
            BodyKind::Rope => {
                let all: Vec<u32> = body.particles.clone().map(|p| p as u32).collect();
                split(&all, &spring, &mut chains[0]);
            }
            BodyKind::Hair {
                strands,
                per_strand,
            } => {
                for s in 0..strands as u32 {
                    let one: Vec<u32> = (0..per_strand as u32)
                        .map(|k| first + s * per_strand as u32 + k)
                        .collect();
                    split(&one, &spring, &mut chains[0]);
                }
            }
            _ => {}
        }
    }
    chains
}

impl<R: Real> Limits<R> {
    /// The limits of `model`'s cloth rows and columns, ropes and hair strands.
    pub(crate) fn build(model: &Model<R>) -> Self {
        let chains = chains(model);
        let longest = chains
            .iter()
            .flatten()
            .map(|c| c.springs.len())
            .max()
            .unwrap_or(0);
        // Spans 2, 4, … below the longest chain, coarsest first.
        let mut spans = Vec::new();
        let mut s = 2usize;
        while s <= longest {
            spans.push(s);
            s *= 2;
        }
        spans.reverse();
        let mut out = Limits {
            colour: vec![0],
            path_at: vec![0],
            ..Default::default()
        };
        for &s in &spans {
            for dir in &chains {
                for parity in 0..2 {
                    for c in dir {
                        let mut at = parity * s;
                        while at + s <= c.springs.len() {
                            out.ends.push([c.particles[at], c.particles[at + s]]);
                            out.path.extend_from_slice(&c.springs[at..at + s]);
                            out.path_at.push(out.path.len() as u32);
                            at += 2 * s;
                        }
                    }
                    if out.ends.len() > *out.colour.last().expect("one entry") {
                        out.colour.push(out.ends.len());
                    }
                }
            }
        }
        out.length = vec![R::zero(); out.ends.len()];
        out.refresh(model);
        out
    }

    /// Recomputes the lengths from the springs' rest lengths (after plastic flow).
    pub(crate) fn refresh(&mut self, model: &Model<R>) {
        let rest = &model.springs.rest_length;
        for k in 0..self.ends.len() {
            let path = &self.path[self.path_at[k] as usize..self.path_at[k + 1] as usize];
            let sum: f64 = path.iter().map(|&s| rest[s as usize].as_f64()).sum();
            self.length[k] = R::lit(sum);
        }
    }

    /// Number of limits.
    pub(crate) fn len(&self) -> usize {
        self.ends.len()
    }

    /// Number of colours.
    pub(crate) fn colours(&self) -> usize {
        self.colour.len() - 1
    }
}

/// Cuts `particles` where no spring joins two consecutive ones, keeping runs of two or
/// more springs.
fn split(particles: &[u32], spring: &impl Fn(u32, u32) -> Option<u32>, out: &mut Vec<Chain>) {
    let mut chain = Chain {
        particles: vec![particles[0]],
        springs: Vec::new(),
    };
    for w in particles.windows(2) {
        match spring(w[0], w[1]) {
            Some(s) => {
                chain.particles.push(w[1]);
                chain.springs.push(s);
            }
            None => {
                let done = std::mem::replace(
                    &mut chain,
                    Chain {
                        particles: vec![w[1]],
                        springs: Vec::new(),
                    },
                );
                if done.springs.len() >= 2 {
                    out.push(done);
                }
            }
        }
    }
    if chain.springs.len() >= 2 {
        out.push(chain);
    }
}

/// The structural spring between `p` and `q` with the shortest rest length, if any.
fn spring_between<R: Real>(model: &Model<R>, p: u32, q: u32) -> Option<u32> {
    let sp = &model.springs;
    super::springs_between(model, p, q)
        .filter(|&s| sp.family[s] == crate::model::SpringFamily::Structural)
        .min_by(|&a, &b| {
            sp.rest_length[a]
                .partial_cmp(&sp.rest_length[b])
                .expect("rest lengths are finite")
                .then(a.cmp(&b))
        })
        .map(|s| s as u32)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::builder::{ClothDesc, ModelBuilder};
    use crate::model::SpringParams;

    #[test]
    fn a_cloth_gets_nested_spans_along_rows_and_columns() {
        let mut b = ModelBuilder::new();
        let p = SpringParams::new(100.0, 0.0);
        b.cloth(&ClothDesc {
            name: "c".into(),
            origin: [0.0; 3],
            u: [1.0, 0.0, 0.0],
            v: [0.0, 0.0, 1.0],
            width: 9,
            height: 3,
            spacing: 0.5,
            particle_mass: 1.0,
            radius: 0.0,
            structural: p,
            shear: Some(p),
            bending: None,
            pins: vec![],
        })
        .unwrap();
        let (model, _) = b.finalize::<f64>().unwrap();
        let l = Limits::build(&model);
        // Rows: 8 springs each, spans 8 (1), 4 (2), 2 (4): 7 per row, 3 rows. Columns: 2
        // springs each, span 2 (1), 9 columns.
        assert_eq!(l.len(), 3 * 7 + 9);
        // Coarsest first: the first limit spans a whole row, 4 m.
        assert_eq!((l.ends[0], l.length[0]), ([0, 8], 4.0));
        // No particle twice in a colour.
        for c in 0..l.colours() {
            let mut seen = [false; 27];
            for k in l.colour[c]..l.colour[c + 1] {
                for p in l.ends[k] {
                    assert!(
                        !std::mem::replace(&mut seen[p as usize], true),
                        "colour {c}"
                    );
                }
            }
        }
        // Every limit is as long as the rest lengths along it.
        for k in 0..l.len() {
            let [a, b] = l.ends[k];
            let steps = if b - a < 9 { b - a } else { (b - a) / 9 };
            assert_eq!(l.length[k], 0.5 * f64::from(steps), "limit {k}");
        }
    }
}
