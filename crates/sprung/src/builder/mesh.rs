//! Mesh soft body (physics.md §6): a surface mesh (triangles) or a tetrahedral mesh whose
//! edges become structural springs. On a surface mesh, every edge shared by two triangles
//! also gets a bending spring between the two vertices opposite it (it resists folding).
//! The triangles (for a tetrahedral mesh, its boundary faces, oriented outward) are the
//! body's triangles: drawn, and the faces a pressure model pushes (`forces::Pressure`).
//! Reading files is not the engine's job: `sprung-scene` reads OBJ files into this.

use super::{BodyHandle, ModelBuilder, Particle};
use crate::error::{Error, Result, finite3, non_negative, positive};
use crate::model::{BodyKind, SpringFamily, SpringParams};

/// A mesh soft body: one particle per vertex.
#[derive(Clone, Debug, PartialEq)]
pub struct MeshDesc {
    /// Body name.
    pub name: String,
    /// Vertex positions, metres.
    pub vertices: Vec<[f64; 3]>,
    /// Surface triangles (vertex indices); may be empty when `tetrahedra` is not.
    pub triangles: Vec<[u32; 3]>,
    /// Tetrahedra (vertex indices); their edges become springs too.
    pub tetrahedra: Vec<[u32; 4]>,
    /// Mass of each particle, kilograms.
    pub particle_mass: f64,
    /// Radius of each particle, metres.
    pub radius: f64,
    /// Initial velocity of every particle, m/s.
    pub velocity: [f64; 3],
    /// Edge springs.
    pub structural: SpringParams,
    /// Springs across the edges of a surface mesh (opposite vertices of two triangles).
    pub bending: Option<SpringParams>,
}

fn edge(a: u32, b: u32) -> (u32, u32) {
    (a.min(b), a.max(b))
}

/// Faces of tetrahedra that belong to one tetrahedron only, oriented away from its fourth vertex.
fn boundary_faces(v: &[[f64; 3]], tets: &[[u32; 4]]) -> Vec<[u32; 3]> {
    let mut faces: Vec<([u32; 3], [u32; 3])> = Vec::with_capacity(tets.len() * 4);
    for t in tets {
        for (f, opp) in [
            ([t[0], t[1], t[2]], t[3]),
            ([t[0], t[1], t[3]], t[2]),
            ([t[0], t[2], t[3]], t[1]),
            ([t[1], t[2], t[3]], t[0]),
        ] {
            let [a, b, c] = f;
            let sub = |p: u32, q: u32| [0, 1, 2].map(|k| v[p as usize][k] - v[q as usize][k]);
            let (u, w, o) = (sub(b, a), sub(c, a), sub(opp, a));
            let n = [
                u[1] * w[2] - u[2] * w[1],
                u[2] * w[0] - u[0] * w[2],
                u[0] * w[1] - u[1] * w[0],
            ];
            let oriented = if n[0] * o[0] + n[1] * o[1] + n[2] * o[2] > 0.0 {
                [a, c, b]
            } else {
                f
            };
            let mut key = f;
            key.sort_unstable();
            faces.push((key, oriented));
        }
    }
    faces.sort_by_key(|f| f.0);
    let mut out = Vec::new();
    let mut i = 0;
    while i < faces.len() {
        let mut j = i + 1;
        while j < faces.len() && faces[j].0 == faces[i].0 {
            j += 1;
        }
        if j - i == 1 {
            out.push(faces[i].1);
        }
        i = j;
    }
    out
}

impl ModelBuilder {
    /// Adds a mesh soft body (physics.md §6): particles at the vertices, structural springs
    /// on the unique edges (in sorted order), bending springs across surface edges.
    pub fn mesh(&mut self, d: &MeshDesc) -> Result<BodyHandle> {
        let what = |k: &str| format!("mesh '{}' {k}", d.name);
        let n = d.vertices.len();
        if n < 2 || (d.triangles.is_empty() && d.tetrahedra.is_empty()) {
            let m = format!(
                "needs vertices and triangles or tetrahedra, got {n} vertices, {} triangles",
                d.triangles.len()
            );
            return Err(Error::invalid(what("elements"), m));
        }
        if n > u32::MAX as usize / 2 {
            return Err(Error::invalid(
                what("vertices"),
                format!("too many vertices ({n})"),
            ));
        }
        positive(what("particle_mass"), d.particle_mass)?;
        non_negative(what("radius"), d.radius)?;
        finite3(what("velocity"), d.velocity)?;
        for (i, p) in d.vertices.iter().enumerate() {
            finite3(what(&format!("vertex {i}")), *p)?;
        }
        let bad = |kind: &str, k: usize, ids: &[u32]| -> Result<()> {
            if let Some(&v) = ids.iter().find(|&&v| v as usize >= n) {
                return Err(Error::invalid(
                    what(&format!("{kind} {k}")),
                    format!("vertex {v} does not exist (there are {n})"),
                ));
            }
            let mut s = ids.to_vec();
            s.sort_unstable();
            if s.windows(2).any(|w| w[0] == w[1]) {
                return Err(Error::invalid(
                    what(&format!("{kind} {k}")),
                    format!("repeats a vertex: {ids:?}"),
                ));
            }
            Ok(())
        };
        for (k, t) in d.triangles.iter().enumerate() {
            bad("triangle", k, t)?;
        }
        for (k, t) in d.tetrahedra.iter().enumerate() {
            bad("tetrahedron", k, t)?;
        }
        let start = self.begin_body();
        let first = self.particles.len();
        for &x in &d.vertices {
            let mut p = Particle::at(x, d.particle_mass).with_velocity(d.velocity);
            p.radius = d.radius;
            self.add_particle(p);
        }
        // Unique edges, sorted: the spring order does not depend on the element order.
        let mut edges: Vec<(u32, u32)> = Vec::new();
        for t in &d.triangles {
            edges.extend([edge(t[0], t[1]), edge(t[1], t[2]), edge(t[2], t[0])]);
        }
        for t in &d.tetrahedra {
            edges.extend([
                edge(t[0], t[1]),
                edge(t[0], t[2]),
                edge(t[0], t[3]),
                edge(t[1], t[2]),
                edge(t[1], t[3]),
                edge(t[2], t[3]),
            ]);
        }
        edges.sort_unstable();
        edges.dedup();
        for &(a, b) in &edges {
            self.add_spring_of(
                first + a as usize,
                first + b as usize,
                d.structural,
                None,
                SpringFamily::Structural,
            );
        }
        if let Some(bend) = d.bending {
            // (edge, opposite vertex) of every triangle; an edge with two gets a spring.
            let mut opp: Vec<((u32, u32), u32)> = Vec::new();
            for t in &d.triangles {
                opp.extend([
                    (edge(t[0], t[1]), t[2]),
                    (edge(t[1], t[2]), t[0]),
                    (edge(t[2], t[0]), t[1]),
                ]);
            }
            opp.sort_unstable();
            let mut bends: Vec<(u32, u32)> = opp
                .windows(2)
                .filter(|w| w[0].0 == w[1].0 && w[0].1 != w[1].1)
                .map(|w| edge(w[0].1, w[1].1))
                .filter(|e| edges.binary_search(e).is_err())
                .collect();
            bends.sort_unstable();
            bends.dedup();
            for (a, b) in bends {
                self.add_spring_of(
                    first + a as usize,
                    first + b as usize,
                    bend,
                    None,
                    SpringFamily::Bending,
                );
            }
        }
        let faces = if d.tetrahedra.is_empty() {
            d.triangles.clone()
        } else {
            boundary_faces(&d.vertices, &d.tetrahedra)
        };
        let off = first as u32;
        self.triangles
            .extend(faces.iter().map(|f| f.map(|v| v + off)));
        Ok(self.end_body(&d.name, BodyKind::Mesh, start))
    }
}

#[cfg(test)]
mod tests {
    use super::boundary_faces;

    #[test]
    fn one_tetrahedron_has_four_outward_faces() {
        let v = [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
        ];
        let f = boundary_faces(&v, &[[0, 1, 2, 3]]);
        assert_eq!(f.len(), 4);
        // Signed volume of the closed surface is positive when faces point outward.
        let vol: f64 = f
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| v[i as usize]);
                (a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0])
                    + a[2] * (b[0] * c[1] - b[1] * c[0]))
                    / 6.0
            })
            .sum();
        assert!((vol - 1.0 / 6.0).abs() < 1e-12, "{vol}");
    }
}
