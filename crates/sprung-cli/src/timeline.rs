//! The topology of every recorded frame: springs break and triangles go with them, plastic
//! flow moves rest lengths, pins are released. A snapshot is kept only when something
//! changed since the last one, so a scene whose topology never changes keeps one.

use sprung::{Real, World};

use crate::commands::Topology;

/// Snapshots of the drawable topology, each valid from its frame until the next one's.
#[derive(Default)]
pub struct Timeline {
    /// `(first frame, topology)`, frames increasing; the first snapshot is frame 0.
    snapshots: Vec<(usize, Topology)>,
    /// Particle radii, metres (they never change).
    radii: Vec<f32>,
    /// The surface height of a buoyancy force's fluid, if the scene has one.
    water_level: Option<f32>,
}

/// Whether `world`'s model still has the springs, rest lengths and triangles of `t`, and
/// every particle drawn pinned in `t` is still pinned (a released pin ends a snapshot).
fn unchanged<R: Real>(world: &World<R>, t: &Topology) -> bool {
    let m = world.model();
    let sp = &m.springs;
    sp.len() == t.edges.len()
        && m.triangles.len() == t.triangles.len()
        && sp
            .a
            .iter()
            .zip(&sp.b)
            .zip(&t.edges)
            .all(|((&a, &b), e)| [a, b] == *e)
        && sp
            .rest_length
            .iter()
            .zip(&t.rest_lengths)
            .all(|(l, &r)| l.as_f64() as f32 == r)
        && m.triangles == t.triangles
        && t.pinned
            .iter()
            .enumerate()
            .all(|(i, &p)| !p || m.is_pinned(i))
}

impl Timeline {
    /// Records the topology of `world` as frame `frame`'s, if it differs from the last one.
    pub fn observe<R: Real>(&mut self, world: &World<R>, frame: usize) {
        if self
            .snapshots
            .last()
            .is_some_and(|(_, last)| unchanged(world, last))
        {
            return;
        }
        if self.snapshots.is_empty() {
            self.radii = world
                .model()
                .radius
                .iter()
                .map(|r| r.as_f64() as f32)
                .collect();
            self.water_level = world.forces().iter().find_map(|f| {
                f.as_any()
                    .downcast_ref::<sprung::forces::Buoyancy>()
                    .filter(|b| b.g[0] == 0.0 && b.g[2] == 0.0 && b.g[1] < 0.0)
                    .map(|b| b.surface as f32)
            });
        }
        let springs = world.model().springs.len();
        self.snapshots
            .push((frame, crate::draw::topology(world, springs)));
    }

    /// The topology in force at frame `frame` (the one of the last snapshot at or before it).
    pub fn at(&self, frame: usize) -> Option<&Topology> {
        let k = self.snapshots.partition_point(|(f, _)| *f <= frame);
        k.checked_sub(1).map(|k| &self.snapshots[k].1)
    }

    /// What the renderer draws at each change, with the frame it starts at.
    pub fn views(&self) -> Vec<sprung_render::TimedTopology<'_>> {
        self.snapshots
            .iter()
            .map(|(f, t)| {
                let mut v = t.view();
                v.radii = &self.radii;
                v.water_level = self.water_level;
                (*f, v)
            })
            .collect()
    }
}
