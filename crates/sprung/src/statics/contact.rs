//! The colliders as one-sided constraints of Newton's method (physics.md §8.3): a particle
//! of radius r stays where the collider's signed distance is at least r, and where it rests
//! on a collider with its net force pushing in, its displacement has no normal part.

use glam::{DMat3, DVec3};

use crate::collide::Shape;
use crate::real::{Real, Vec3, to_f64};
use crate::world::World;

/// The colliders' shapes at the world's time.
pub(super) struct Contacts {
    shapes: Vec<Shape>,
}

/// Whether a particle at signed distance `dist` from a surface, radius `r`, at `p`, touches
/// it: on the surface up to the contact stage's skin and rounding (as the residual counts).
pub(super) fn touches(dist: f64, r: f64, p: DVec3) -> bool {
    dist - r <= 1e-9 * (1.0 + p.abs().max_element() + r)
}

impl Contacts {
    /// The colliders of `world`, where they are at its time.
    pub(super) fn of<R: Real>(world: &World<R>) -> Self {
        let t = world.time();
        Self {
            shapes: world.colliders().iter().map(|c| c.shape_at(t)).collect(),
        }
    }

    /// Whether there is no collider.
    pub(super) fn is_empty(&self) -> bool {
        self.shapes.is_empty()
    }

    /// `p` moved out of every collider it is inside (to the distance `r`, plus a skin of a
    /// few ulps so that the rounded position is outside too), as the contact stage does.
    pub(super) fn project(&self, mut p: DVec3, r: f64) -> DVec3 {
        let eps = f64::EPSILON;
        for _pass in 0..4 {
            let mut inside = false;
            for shape in &self.shapes {
                let (dist, n) = shape.distance(p, DVec3::ZERO);
                if dist >= r {
                    continue;
                }
                inside = true;
                p += n * (r - dist + 4.0 * eps * (p.abs().max_element() + r));
            }
            if !inside {
                break;
            }
        }
        p
    }

    /// Per particle, the projector onto the displacements Newton may take: zero for pinned
    /// particles, I − Σ n·nᵀ (normals made orthonormal) over the colliders a free particle
    /// touches while its net force `f` pushes into them, I otherwise. Returns how many
    /// particles are held by a collider.
    pub(super) fn filters<R: Real>(
        &self,
        world: &World<R>,
        x: &[Vec3<R>],
        f: &[DVec3],
        out: &mut [DMat3],
    ) -> usize {
        let model = world.model();
        let mut held = 0;
        for (i, o) in out.iter_mut().enumerate() {
            if model.inv_mass[i] == R::zero() {
                *o = DMat3::ZERO;
                continue;
            }
            let p = DVec3::from(to_f64::<R>(x[i]));
            let r = model.radius[i].as_f64();
            let mut basis: Vec<DVec3> = Vec::new();
            for shape in &self.shapes {
                let (dist, n) = shape.distance(p, DVec3::ZERO);
                if !touches(dist, r, p) || f[i].dot(n) >= 0.0 {
                    continue;
                }
                // Gram–Schmidt against the normals already taken.
                let mut u = n;
                for b in &basis {
                    u -= *b * b.dot(u);
                }
                let len = u.length();
                if len > 1e-6 {
                    basis.push(u / len);
                }
            }
            let mut m = DMat3::IDENTITY;
            for b in &basis {
                m -= DMat3::from_cols(*b * b.x, *b * b.y, *b * b.z);
            }
            held += usize::from(!basis.is_empty());
            *o = m;
        }
        held
    }
}
