//! What a Python `World` does to its engine world besides the model: forces, control,
//! colliders, attachments, events. Before the model is built they are kept in order and
//! applied right after `World::new`; after it they are applied at once.

use std::sync::Arc;

use sprung::forces::{Ambient, ControlForce, Pressure};
use sprung::real::to_f64;
use sprung::{
    AttachTarget, Attachment, Collider, Explosion, ParticleCollisions, ScheduledEvent, World,
};
use sprung_scene::{ControlSpec, ForceSpec};

use crate::callback::{CallbackForce, CallbackState};
use crate::forces::engine_force;
use crate::inner::PyReal;

/// One thing to apply to a world.
#[derive(Clone)]
pub enum Op {
    /// A force parsed from a `[[forces]]` table.
    Force(ForceSpec),
    /// A constant or keyframed control force.
    Control {
        /// Its particles.
        particles: Vec<u32>,
        /// Constant or keyframed.
        profile: ControlSpec,
    },
    /// A Python function of (t, x, v).
    Callback(Arc<CallbackState>),
    /// A collider.
    Collider(Collider),
    /// Particle–particle collisions on (`Some`) or off.
    Collisions(Option<ParticleCollisions>),
    /// Attachments; a `Point` with NaN coordinates holds the particle where it is.
    Attach(Vec<Attachment>),
    /// An impulse or teleport at a time.
    Event(ScheduledEvent),
    /// An explosion.
    Explosion(Explosion),
    /// The pressure model of a closed mesh body.
    Pressure {
        /// The body.
        body: String,
        /// n·R·T, joules.
        nrt: f64,
        /// Ambient pressure.
        ambient: Ambient,
    },
    /// The XPBD solver's settings (the integrator becomes xpbd).
    Xpbd(crate::world_xpbd::XpbdSpec),
}

/// Applies `op` to `w`.
pub fn apply<R: PyReal>(op: &Op, w: &mut World<R>) -> sprung::Result<()> {
    match op {
        Op::Force(spec) => w.add_force(engine_force::<R>(spec)?),
        Op::Control { particles, profile } => {
            let f = match profile {
                ControlSpec::Constant(f) => ControlForce::constant(particles.clone(), *f),
                ControlSpec::Keyframes(k) => ControlForce::keyframes(particles.clone(), k.clone())?,
            };
            w.add_control_force(f)?;
        }
        Op::Callback(state) => w.add_force(Box::new(CallbackForce::<R>::new(state.clone()))),
        Op::Collider(c) => {
            w.add_collider(c.clone())?;
        }
        Op::Collisions(c) => w.set_particle_collisions(*c)?,
        Op::Attach(list) => {
            for a in list {
                let mut a = a.clone();
                if let AttachTarget::Point(p) = &mut a.target
                    && p[0].is_nan()
                {
                    let i = a.particle;
                    let n = w.positions().len();
                    if i >= n {
                        return Err(sprung::Error::OutOfRange {
                            what: "attachment particle".into(),
                            index: i,
                            count: n,
                        });
                    }
                    *p = to_f64::<R>(w.positions()[i]);
                }
                w.attach(a)?;
            }
        }
        Op::Event(e) => w.schedule(e.clone())?,
        Op::Explosion(e) => w.add_explosion(*e)?,
        Op::Pressure { body, nrt, ambient } => {
            let f = Pressure::for_body(w.model(), w.positions(), body, *nrt, *ambient)?;
            w.add_force(Box::new(f));
        }
        Op::Xpbd(spec) => spec.apply(w)?,
    }
    Ok(())
}
