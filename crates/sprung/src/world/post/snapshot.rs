//! What the stages after integration keep between steps, for `World::snapshot`: each
//! attachment's origin, offset and whether it still holds, each rigid cluster's last
//! rotation, the energy the contacts and clusters removed, and the springs broken so far.
//! Colliders, materials and the clusters' rest shapes are the world's setup: a restored
//! world must have the same numbers of them.

use super::PostStep;
use crate::error::Result;
use crate::plasticity::BrokenSpring;
use crate::real::Real;
use crate::snapshot::{SnapshotReader, SnapshotWriter};

/// What `PostStep::load` read, applied by `commit` once the whole snapshot is read.
pub(in crate::world) struct PostState {
    attachments: Vec<([f64; 3], [f64; 3], bool)>,
    rotations: Vec<[f64; 4]>,
    cluster_dissipated: f64,
    contact_dissipated: f64,
    broken: Vec<BrokenSpring>,
}

impl<R: Real> PostStep<R> {
    pub(in crate::world) fn save(&self, w: &mut SnapshotWriter) {
        w.len(self.colliders.len());
        w.len(self.attachments.len());
        for a in &self.attachments {
            w.f64x3(a.origin);
            w.f64x3(a.offset);
            w.bool(a.active);
        }
        w.len(self.clusters.len());
        for c in &self.clusters {
            c.rotation().to_array().iter().for_each(|&q| w.f64(q));
        }
        w.f64(self.cluster_dissipated);
        w.f64(self.contact_dissipated);
        w.len(self.broken.len());
        for b in &self.broken {
            w.u64(b.step);
            w.f64(b.t);
            w.u32(b.a);
            w.u32(b.b);
            w.f64(b.strain);
            w.len(b.index);
            w.u32(b.id);
        }
    }

    pub(in crate::world) fn load(&self, r: &mut SnapshotReader) -> Result<PostState> {
        let colliders = r.u64("colliders")? as usize;
        r.expect_len("colliders", colliders, self.colliders.len())?;
        let n = r.len("attachments", 49)?;
        r.expect_len("attachments", n, self.attachments.len())?;
        let attachments = (0..n)
            .map(|_| {
                Ok((
                    r.f64x3("attachment")?,
                    r.f64x3("attachment")?,
                    r.bool("attachment")?,
                ))
            })
            .collect::<Result<Vec<_>>>()?;
        let n = r.len("rigid clusters", 32)?;
        r.expect_len("rigid clusters", n, self.clusters.len())?;
        let rotations = (0..n)
            .map(|_| {
                let q = [
                    r.f64("cluster rotation")?,
                    r.f64("cluster rotation")?,
                    r.f64("cluster rotation")?,
                    r.f64("cluster rotation")?,
                ];
                let norm = q.iter().map(|x| x * x).sum::<f64>();
                if (norm - 1.0).abs() > 1e-6 {
                    return Err(r.error("cluster rotation", "is not a unit quaternion"));
                }
                Ok(q)
            })
            .collect::<Result<Vec<_>>>()?;
        let cluster_dissipated = r.f64("cluster energy")?;
        let contact_dissipated = r.f64("contact energy")?;
        let n = r.len("broken springs", 44)?;
        let broken = (0..n)
            .map(|_| {
                Ok(BrokenSpring {
                    step: r.u64("broken spring")?,
                    t: r.f64("broken spring")?,
                    a: r.u32("broken spring")?,
                    b: r.u32("broken spring")?,
                    strain: r.f64("broken spring")?,
                    index: r.u64("broken spring")? as usize,
                    id: r.u32("broken spring")?,
                })
            })
            .collect::<Result<Vec<_>>>()?;
        Ok(PostState {
            attachments,
            rotations,
            cluster_dissipated,
            contact_dissipated,
            broken,
        })
    }

    pub(in crate::world) fn commit(&mut self, s: PostState) {
        for (a, (origin, offset, active)) in self.attachments.iter_mut().zip(s.attachments) {
            a.origin = origin;
            a.offset = offset;
            a.active = active;
        }
        for (c, q) in self.clusters.iter_mut().zip(s.rotations) {
            c.set_rotation(glam::DQuat::from_array(q));
        }
        self.cluster_dissipated = s.cluster_dissipated;
        self.contact_dissipated = s.contact_dissipated;
        self.broken = s.broken;
    }
}
