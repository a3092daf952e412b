//! Soft-body lattice (physics.md §6): a box of `nx × ny × nz` particles with structural
//! springs (axis neighbours), shear springs (face and body diagonals) and bending springs
//! (two apart along each axis); the box's outer faces are its triangles (drawing, wind).
//! Without structural springs it is a block of loose particles (a granular pile), with no
//! springs and no triangles.

use super::{BodyHandle, ModelBuilder, Particle};
use crate::error::{Error, Result, finite3, non_negative, positive};
use crate::model::{BodyKind, SpringFamily, SpringParams};

/// A lattice soft body: particle `(i, j, k)` at `origin + spacing·(i, j, k)` (plus jitter).
#[derive(Clone, Debug, PartialEq)]
pub struct LatticeDesc {
    /// Body name.
    pub name: String,
    /// Position of particle (0, 0, 0), metres.
    pub origin: [f64; 3],
    /// Particles along x, y and z (each >= 1; >= 2 where springs are wanted).
    pub size: [usize; 3],
    /// Distance between neighbours, metres.
    pub spacing: f64,
    /// Mass of each particle, kilograms.
    pub particle_mass: f64,
    /// Radius of each particle, metres.
    pub radius: f64,
    /// Initial velocity of every particle, m/s.
    pub velocity: [f64; 3],
    /// Axis neighbours; `None`: no springs at all (loose particles).
    pub structural: Option<SpringParams>,
    /// Face and body diagonals.
    pub shear: Option<SpringParams>,
    /// Two apart along each axis.
    pub bending: Option<SpringParams>,
    /// Random offset of each particle, as a fraction of `spacing` (deterministic), in [0, 0.5).
    pub jitter: f64,
}

/// A deterministic pseudo-random number in [−1, 1) from an index (SplitMix64).
fn hash01(i: u64) -> f64 {
    let mut z = i.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^= z >> 31;
    (z >> 11) as f64 / (1u64 << 52) as f64 - 1.0
}

impl ModelBuilder {
    /// Adds a lattice soft body (physics.md §6).
    pub fn lattice(&mut self, d: &LatticeDesc) -> Result<BodyHandle> {
        let what = |k: &str| format!("soft body '{}' {k}", d.name);
        let [nx, ny, nz] = d.size;
        if nx < 1 || ny < 1 || nz < 1 {
            return Err(Error::invalid(
                what("size"),
                format!("each count must be at least 1, got {nx} x {ny} x {nz}"),
            ));
        }
        finite3(what("origin"), d.origin)?;
        finite3(what("velocity"), d.velocity)?;
        positive(what("spacing"), d.spacing)?;
        positive(what("particle_mass"), d.particle_mass)?;
        non_negative(what("radius"), d.radius)?;
        if !(0.0..0.5).contains(&d.jitter) {
            return Err(Error::invalid(
                what("jitter"),
                format!("must be in [0, 0.5), got {}", d.jitter),
            ));
        }
        let start = self.begin_body();
        let first = self.particles.len();
        let id = |i: usize, j: usize, k: usize| first + (k * ny + j) * nx + i;
        for k in 0..nz {
            for j in 0..ny {
                for i in 0..nx {
                    let n = (id(i, j, k) - first) as u64 * 3;
                    let off = [0, 1, 2].map(|c| d.jitter * d.spacing * hash01(n + c as u64));
                    let g = [i, j, k];
                    let x = [0, 1, 2].map(|c| d.origin[c] + d.spacing * g[c] as f64 + off[c]);
                    let mut p = Particle::at(x, d.particle_mass).with_velocity(d.velocity);
                    p.radius = d.radius;
                    self.add_particle(p);
                }
            }
        }
        if let Some(st) = d.structural {
            self.lattice_springs(d, st, first);
            self.lattice_faces(d.size, first);
        }
        Ok(self.end_body(&d.name, BodyKind::Lattice { size: d.size }, start))
    }

    fn lattice_springs(&mut self, d: &LatticeDesc, st: SpringParams, first: usize) {
        let [nx, ny, nz] = d.size;
        let id = |i: usize, j: usize, k: usize| first + (k * ny + j) * nx + i;
        // Each spring joins (i, j, k) + a to (i, j, k) + b. Springs go row by row (j, k), and
        // within a row one of these offsets at a time, along i: consecutive springs then have
        // consecutive ends, which the spring sum loads and stores as whole vectors.
        let mut offsets: Vec<([usize; 3], [usize; 3], SpringParams, SpringFamily)> = Vec::new();
        for b in [[1, 0, 0], [0, 1, 0], [0, 0, 1]] {
            offsets.push(([0; 3], b, st, SpringFamily::Structural));
        }
        if let Some(sh) = d.shear {
            for (a, b) in [
                ([0, 0, 0], [1, 1, 0]),
                ([1, 0, 0], [0, 1, 0]),
                ([0, 0, 0], [1, 0, 1]),
                ([1, 0, 0], [0, 0, 1]),
                ([0, 0, 0], [0, 1, 1]),
                ([0, 1, 0], [0, 0, 1]),
                ([0, 0, 0], [1, 1, 1]),
                ([1, 0, 0], [0, 1, 1]),
                ([0, 1, 0], [1, 0, 1]),
                ([0, 0, 1], [1, 1, 0]),
            ] {
                offsets.push((a, b, sh, SpringFamily::Shear));
            }
        }
        if let Some(be) = d.bending {
            for b in [[2, 0, 0], [0, 2, 0], [0, 0, 2]] {
                offsets.push(([0; 3], b, be, SpringFamily::Bending));
            }
        }
        for k in 0..nz {
            for j in 0..ny {
                for &(a, b, params, family) in &offsets {
                    let reach = [0, 1, 2].map(|c| a[c].max(b[c]));
                    if j + reach[1] >= ny || k + reach[2] >= nz || reach[0] >= nx {
                        continue;
                    }
                    for i in 0..nx - reach[0] {
                        self.add_spring_of(
                            id(i + a[0], j + a[1], k + a[2]),
                            id(i + b[0], j + b[1], k + b[2]),
                            params,
                            None,
                            family,
                        );
                    }
                }
            }
        }
    }

    /// Two triangles per square of the box's outer faces (one face for a one-thick side).
    fn lattice_faces(&mut self, size: [usize; 3], first: usize) {
        let [nx, ny, nz] = size;
        let id = |i: usize, j: usize, k: usize| (first + (k * ny + j) * nx + i) as u32;
        let layers = |n: usize| if n > 1 { vec![0, n - 1] } else { vec![0] };
        let mut tris: Vec<[u32; 3]> = Vec::new();
        let mut quad = |q: [u32; 4]| {
            tris.push([q[0], q[1], q[2]]);
            tris.push([q[0], q[2], q[3]]);
        };
        if nx > 1 && ny > 1 {
            for k in layers(nz) {
                for j in 0..ny - 1 {
                    for i in 0..nx - 1 {
                        quad([
                            id(i, j, k),
                            id(i + 1, j, k),
                            id(i + 1, j + 1, k),
                            id(i, j + 1, k),
                        ]);
                    }
                }
            }
        }
        if nx > 1 && nz > 1 {
            for j in layers(ny) {
                for k in 0..nz - 1 {
                    for i in 0..nx - 1 {
                        quad([
                            id(i, j, k),
                            id(i + 1, j, k),
                            id(i + 1, j, k + 1),
                            id(i, j, k + 1),
                        ]);
                    }
                }
            }
        }
        if ny > 1 && nz > 1 {
            for i in layers(nx) {
                for k in 0..nz - 1 {
                    for j in 0..ny - 1 {
                        quad([
                            id(i, j, k),
                            id(i, j + 1, k),
                            id(i, j + 1, k + 1),
                            id(i, j, k + 1),
                        ]);
                    }
                }
            }
        }
        self.triangles.extend(tris);
    }
}

#[cfg(test)]
mod tests {
    use super::hash01;

    #[test]
    fn jitter_hash_is_in_range() {
        for i in 0..1000 {
            let h = hash01(i);
            assert!((-1.0..1.0).contains(&h));
        }
    }
}
