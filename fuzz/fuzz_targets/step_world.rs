//! Small worlds built from arbitrary bytes (particles, springs, forces, colliders, an
//! integrator, dt from 1e-12 s to 1e6 s, damping, impulses, explosions) and stepped: every
//! call returns Ok or an error, never panics, and a step always ends (the step count is
//! bounded, and no integrator loops without a cap).
#![no_main]

use libfuzzer_sys::fuzz_target;
use sprung::collide::Collider;
use sprung::forces::{AirDrag, Drag, Gravity, Magnetic, NBodyGravity, NBodyMethod, NBodyParams};
use sprung::{
    Explosion, IntegratorKind, Material, ModelBuilder, Particle, Shape, SpringParams,
    VelocityDamping, World, XpbdSettings,
};

/// Reads bytes as numbers; zeros once the bytes run out.
struct Bytes<'a>(&'a [u8]);

impl Bytes<'_> {
    fn u8(&mut self) -> u8 {
        match self.0.split_first() {
            Some((&b, rest)) => {
                self.0 = rest;
                b
            }
            None => 0,
        }
    }
    /// A number of either sign from 10^-6 to 10^6 (and 0), with specials.
    fn num(&mut self) -> f64 {
        let b = self.u8();
        let m = f64::from(self.u8()) / 255.0;
        match b {
            0 => 0.0,
            1 => f64::NAN,
            2 => f64::INFINITY,
            3 => -1e300,
            4 => f64::MIN_POSITIVE,
            _ => {
                let e = f64::from(b % 13) - 6.0;
                let s = if b & 0x80 != 0 { -1.0 } else { 1.0 };
                s * (1.0 + m) * 10f64.powf(e)
            }
        }
    }
    fn vec(&mut self) -> [f64; 3] {
        [self.num(), self.num(), self.num()]
    }
    /// A modest coordinate in [-2, 2).
    fn coord(&mut self) -> f64 {
        f64::from(self.u8()) / 64.0 - 2.0
    }
}

fn run(data: &[u8]) -> Option<()> {
    let mut b = Bytes(data);
    let n = 1 + usize::from(b.u8() % 24);
    let mut mb = ModelBuilder::new();
    for _ in 0..n {
        let flags = b.u8();
        let x = [b.coord(), b.coord(), b.coord()];
        let mass = if flags & 1 != 0 { b.num() } else { 1.0 };
        let mut p = Particle::at(x, mass).with_velocity(if flags & 2 != 0 { b.vec() } else { [0.0; 3] });
        if flags & 4 != 0 {
            p = p.pinned();
        }
        let i = mb.add_particle(p);
        if flags & 8 != 0 {
            mb.set_charge(i, b.num());
        }
    }
    let springs = usize::from(b.u8() % 48);
    for _ in 0..springs {
        let (i, j) = (usize::from(b.u8()) % n, usize::from(b.u8()) % n);
        let params = SpringParams::new(b.num(), b.num());
        let rest = (b.u8() & 1 != 0).then(|| b.num());
        mb.add_spring(i, j, params, rest);
    }
    let (model, state) = mb.finalize::<f64>().ok()?;
    let kind = IntegratorKind::ALL[usize::from(b.u8()) % IntegratorKind::ALL.len()];
    let dt = 10f64.powf(f64::from(b.u8() % 19) - 12.0) * (1.0 + f64::from(b.u8()) / 64.0);
    let mut w = World::new(model, state, kind, dt).ok()?;
    let forces = b.u8();
    if forces & 1 != 0 {
        w.add_force(Box::new(Gravity::new(b.vec())));
    }
    if forces & 2 != 0 {
        w.add_force(Box::new(Drag::new(b.num(), b.num())));
    }
    if forces & 4 != 0 {
        w.add_force(Box::new(AirDrag {
            density: b.num(),
            drag_coefficient: b.num(),
            area: None,
        }));
    }
    if forces & 8 != 0 {
        w.add_force(Box::new(Magnetic {
            field: b.vec(),
            dipoles: Vec::new(),
        }));
    }
    if forces & 16 != 0 {
        let method = if b.u8() & 1 != 0 {
            NBodyMethod::Direct
        } else {
            NBodyMethod::BarnesHut { theta: b.num() }
        };
        if let Ok(f) = NBodyGravity::<f64>::new(NBodyParams::new(b.num(), b.num(), method)) {
            w.add_force(Box::new(f));
        }
    }
    if forces & 32 != 0 {
        let shape = if b.u8() & 1 != 0 {
            Shape::Plane {
                point: b.vec(),
                normal: b.vec(),
            }
        } else {
            Shape::Sphere {
                center: b.vec(),
                radius: b.num(),
            }
        };
        let _ = w.add_collider(Collider::new("c", shape).with_material(Material::new(b.num(), b.num())));
    }
    if forces & 64 != 0 {
        let _ = w.add_explosion(Explosion::new(b.vec(), b.num(), b.num(), b.num()));
    }
    if forces & 128 != 0 {
        let d = b.num();
        let _ = w.set_damping(if b.u8() & 1 != 0 {
            VelocityDamping::Exact(d)
        } else {
            VelocityDamping::Linear(d)
        });
    }
    if kind == IntegratorKind::Xpbd {
        let _ = w.set_xpbd(XpbdSettings {
            substeps: 1 + u32::from(b.u8() % 16),
            iterations: 1 + u32::from(b.u8() % 8),
            tethers: b.u8() & 1 != 0,
            compliance: Vec::new(),
        });
    }
    let _ = w.queue_impulse(usize::from(b.u8()) % n, b.vec());
    let steps = 1 + usize::from(b.u8() % 64);
    for _ in 0..steps {
        if w.step().is_err() {
            break;
        }
    }
    let _ = w.energy();
    let s = w.snapshot();
    w.restore(&s).ok()?;
    Some(())
}

fuzz_target!(|data: &[u8]| {
    let _ = run(data);
});
