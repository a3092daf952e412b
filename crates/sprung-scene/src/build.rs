//! [`Scene`] → `sprung::World`: the model through `ModelBuilder`, then forces, damping,
//! control forces and scheduled events. The engine checks everything again; its errors
//! come back as [`SceneError`]s at the part of the file they are about.

use std::ops::Range;

use sprung::forces::{ControlForce, Drag, Gravity};
use sprung::{ModelBuilder, Real, ScheduledEvent, World};

use crate::format::{ControlSpec, ForceSpec, Scene, cloth_springs, rope_springs};
use crate::spans::{Loc, SceneError};

/// Where each rope and cloth's particles and springs are, in build order.
struct Layout {
    /// (particles, springs, loc) of each rope then each cloth.
    bodies: Vec<(Range<usize>, Range<usize>, Loc)>,
}

impl Layout {
    fn of(scene: &Scene) -> Self {
        let mut p = scene.particles.len();
        let mut s = scene.springs.len();
        let mut bodies = Vec::new();
        let sizes = scene
            .ropes
            .iter()
            .map(|r| (r.segments + 1, rope_springs(r)))
            .chain(
                scene
                    .cloths
                    .iter()
                    .map(|c| (c.width * c.height, cloth_springs(c))),
            );
        let locs = scene.locs.ropes.iter().chain(&scene.locs.cloths);
        for ((n, (a, b, c)), loc) in sizes.zip(locs) {
            let m = a + b + c;
            bodies.push((p..p + n, s..s + m, loc.clone()));
            p += n;
            s += m;
        }
        Self { bodies }
    }
}

/// `N` from "`word` N ..." at the start of an engine error's `what`.
fn index_after(what: &str, word: &str) -> Option<usize> {
    let rest = what.strip_prefix(word)?.strip_prefix(' ')?;
    rest.split(' ').next()?.parse().ok()
}

/// The best place in the file for an error `ModelBuilder::finalize` found.
fn locate(scene: &Scene, layout: &Layout, e: &sprung::Error) -> Option<Loc> {
    let what = match e {
        sprung::Error::InvalidParameter { what, .. } | sprung::Error::OutOfRange { what, .. } => {
            what
        }
        _ => return None,
    };
    if let Some(i) = index_after(what, "particle") {
        if let Some(l) = scene.locs.particles.get(i) {
            return Some(l.clone());
        }
        return layout
            .bodies
            .iter()
            .find(|b| b.0.contains(&i))
            .map(|b| b.2.clone());
    }
    if let Some(s) = index_after(what, "spring") {
        if let Some(l) = scene.locs.springs.get(s) {
            return Some(l.clone());
        }
        return layout
            .bodies
            .iter()
            .find(|b| b.1.contains(&s))
            .map(|b| b.2.clone());
    }
    None
}

fn at(scene: &Scene, loc: Option<&Loc>, e: &sprung::Error) -> SceneError {
    match loc {
        Some(l) => l.error(&scene.origin, e.to_string()),
        None => SceneError::file_level(&scene.origin, e.to_string()),
    }
}

/// Builds the world in precision `R` (the scene's `precision` is advice for callers).
pub(crate) fn build<R: Real>(scene: &Scene) -> Result<World<R>, SceneError> {
    let locs = &scene.locs;
    let layout = Layout::of(scene);
    let mut b = ModelBuilder::new();
    for (p, &q) in scene.particles.iter().zip(&scene.charges) {
        let i = b.add_particle(*p);
        if q != 0.0 {
            b.set_charge(i, q);
        }
    }
    // Springs before bodies, so that spring s of an engine error is `[[springs]]` s.
    for s in &scene.springs {
        b.add_spring(s.a, s.b, s.params, s.rest_length);
    }
    for (r, loc) in scene.ropes.iter().zip(&locs.ropes) {
        b.rope(r).map_err(|e| at(scene, Some(loc), &e))?;
    }
    for (c, loc) in scene.cloths.iter().zip(&locs.cloths) {
        b.cloth(c).map_err(|e| at(scene, Some(loc), &e))?;
    }
    // Soft bodies and hair after the cloths, then every body's spring limits (soft.rs).
    let names = scene.ropes.iter().map(|r| r.name.clone());
    let names = names.chain(scene.cloths.iter().map(|c| c.name.clone()));
    let named = names
        .zip(layout.bodies.iter().map(|b| b.1.clone()))
        .collect();
    let hair = crate::soft_parse::build(&scene.soft, &mut b, named, &|l, e| {
        l.error(&scene.origin, e.to_string())
    })?;
    let (model, state) = b
        .finalize::<R>()
        .map_err(|e| at(scene, locate(scene, &layout, &e).as_ref(), &e))?;
    let sim = &scene.simulation;
    sim.damping
        .validate()
        .map_err(|e| at(scene, Some(&locs.damping), &e))?;
    let mut world = World::with_settings(model, state, sim.integrator, sim.step_settings())
        .map_err(|e| at(scene, Some(&locs.dt), &e))?;
    if sim.integrator == sprung::IntegratorKind::Xpbd {
        let s = {
            let springs: Vec<Option<f64>> = scene.springs.iter().map(|s| s.compliance).collect();
            crate::xpbd::for_model(&sim.xpbd, &scene.compliance, &springs, world.model())
        };
        world
            .set_xpbd(s)
            .map_err(|e| at(scene, Some(&locs.simulation), &e))?;
    }
    for (f, loc) in scene.forces.iter().zip(&locs.forces) {
        match f {
            ForceSpec::Gravity { g } => world.add_force(Box::new(Gravity::new(*g))),
            ForceSpec::Drag { linear, quadratic } => {
                world.add_force(Box::new(Drag::new(*linear, *quadratic)))
            }
            ForceSpec::Control { target, profile } => {
                let particles = target.particles.clone();
                let force = match profile {
                    ControlSpec::Constant(f) => ControlForce::constant(particles, *f),
                    ControlSpec::Keyframes(k) => ControlForce::keyframes(particles, k.clone())
                        .map_err(|e| at(scene, Some(loc), &e))?,
                };
                world
                    .add_control_force(force)
                    .map_err(|e| at(scene, Some(loc), &e))?;
            }
            other => {
                if let Some(force) = crate::physics::build::<R>(other) {
                    world.add_force(force.map_err(|e| at(scene, Some(loc), &e))?);
                }
            }
        }
    }
    for (ex, loc) in scene.explosions.iter().zip(&locs.explosions) {
        world
            .add_explosion(*ex)
            .map_err(|e| at(scene, Some(loc), &e))?;
    }
    for (ev, loc) in scene.events.iter().zip(&locs.events) {
        let event = ScheduledEvent {
            time: ev.time,
            particles: ev.target.particles.clone(),
            what: ev.what,
        };
        world
            .schedule(event)
            .map_err(|e| at(scene, Some(loc), &e))?;
    }
    // Colliders, particle collisions, attachments, hair paths, pressure (contact.rs).
    crate::contact_apply::apply(scene, &mut world, &hair)?;
    crate::rigid::apply(scene, &mut world)?;
    Ok(world)
}

#[cfg(test)]
mod tests {
    use super::index_after;

    #[test]
    fn engine_error_indices_are_read() {
        assert_eq!(index_after("particle 12 mass", "particle"), Some(12));
        assert_eq!(index_after("spring 3 end", "spring"), Some(3));
        assert_eq!(index_after("spring 3", "spring"), Some(3));
        assert_eq!(index_after("springs", "spring"), None);
        assert_eq!(index_after("rope 'a' start", "particle"), None);
    }
}
