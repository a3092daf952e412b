//! Adding a scene's colliders, particle collisions, attachments, hair paths and pressure
//! models to a built world (contact.rs and soft.rs parse them).

use sprung::forces::Pressure;
use sprung::{AttachTarget, Attachment, Real, World};

use crate::format::Scene;
use crate::soft::SoftBodySpec;
use crate::spans::{Loc, SceneError};

/// Adds the colliders, particle collisions, attachments, hair paths and pressure models.
pub(crate) fn apply<R: Real>(
    scene: &Scene,
    world: &mut World<R>,
    hair: &[sprung::BodyHandle],
) -> Result<(), SceneError> {
    let c = &scene.contact;
    let at = |loc: &Loc, e: &sprung::Error| loc.error(&scene.origin, e.to_string());
    for (col, loc) in c.colliders.iter().zip(&c.collider_locs) {
        world.add_collider(col.clone()).map_err(|e| at(loc, &e))?;
    }
    world
        .set_particle_collisions(c.collisions)
        .map_err(|e| at(&c.collisions_loc, &e))?;
    let s = &scene.soft;
    for ((h, handle), loc) in s.hair.iter().zip(hair).zip(&s.hair_locs) {
        if let Some(keys) = &h.path {
            for r in h.desc.roots(handle) {
                world
                    .attach(Attachment::path(r, keys.clone()))
                    .map_err(|e| at(loc, &e))?;
            }
        }
    }
    for (a, loc) in c.attachments.iter().zip(&c.attachment_locs) {
        for &p in &a.target.particles {
            let p = p as usize;
            let what = match &a.what {
                AttachTarget::Point(q) if q[0].is_nan() => {
                    AttachTarget::Point(sprung::real::to_f64::<R>(world.positions()[p]))
                }
                other => other.clone(),
            };
            let att = Attachment {
                particle: p,
                target: what,
                release: a.release,
            };
            world.attach(att).map_err(|e| at(loc, &e))?;
        }
    }
    for (spec, loc) in s.soft_bodies.iter().zip(&s.locs) {
        if let SoftBodySpec::Mesh(d, Some(p)) = spec {
            let f = Pressure::for_body(world.model(), world.positions(), &d.name, p.nrt, p.ambient)
                .map_err(|e| at(loc, &e))?;
            world.add_force(Box::new(f));
        }
    }
    Ok(())
}
