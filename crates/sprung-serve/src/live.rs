//! The live world: a scene built in either precision with the viewer's settings, the drag
//! force, and the messages that describe it (the `scene` JSON and the topology).

use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};

use serde_json::json;
use sprung::forces::{ControlForce, Gust, WindParams};
use sprung::real::{to_f64, vec3_from};
use sprung::{Explosion, IntegratorKind, Real, Shape, World};
use sprung_scene::{ForceSpec, Precision, Scene};

use crate::protocol::{Header, KIND_TOPOLOGY, put_f32s, put_u32s};

/// The world, in the precision the viewer asked for.
pub use sprung::AnyWorld;
pub(crate) use sprung::with_world;

/// What the viewer may change without editing the scene file.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Settings {
    /// Integrator.
    pub integrator: IntegratorKind,
    /// Fixed step, seconds.
    pub dt: f64,
    /// Precision.
    pub precision: Precision,
    /// Wind on.
    pub wind: bool,
}

impl Settings {
    /// The scene's own settings.
    #[must_use]
    pub fn of(scene: &Scene) -> Self {
        Self {
            integrator: scene.simulation.integrator,
            dt: scene.simulation.dt,
            precision: scene.simulation.precision,
            wind: scene.forces.iter().any(|f| matches!(f, ForceSpec::Wind(_))),
        }
    }
}

/// The wind the viewer turns on when the scene has none: 5 m/s towards −z with a little +x,
/// and a gust of 3 m/s at 0.4 Hz.
#[must_use]
pub fn default_wind() -> WindParams {
    let mut w = WindParams::constant([1.5, 0.0, -5.0]);
    w.gusts.push(Gust {
        amplitude: [0.0, 0.0, -3.0],
        frequency: 0.4,
        phase: 0.0,
    });
    w
}

/// The drag target shared with the control force's closure: which particle (u64::MAX:
/// none), where to, and the pull's stiffness and damping (f64 bits).
#[derive(Debug)]
pub struct Drag {
    particle: AtomicU64,
    target: [AtomicU64; 3],
    stiffness: AtomicU64,
    damping: AtomicU64,
}

impl Default for Drag {
    fn default() -> Self {
        Self {
            particle: AtomicU64::new(u64::MAX),
            target: [0.0f64; 3].map(|v| AtomicU64::new(v.to_bits())),
            stiffness: AtomicU64::new(0),
            damping: AtomicU64::new(0),
        }
    }
}

impl Drag {
    /// The particle being dragged.
    #[must_use]
    pub fn particle(&self) -> Option<usize> {
        let p = self.particle.load(Ordering::Relaxed);
        (p != u64::MAX).then_some(p as usize)
    }

    fn set(&self, particle: Option<usize>, target: [f64; 3], k: f64, c: f64) {
        for (a, v) in self.target.iter().zip(target) {
            a.store(v.to_bits(), Ordering::Relaxed);
        }
        self.stiffness.store(k.to_bits(), Ordering::Relaxed);
        self.damping.store(c.to_bits(), Ordering::Relaxed);
        self.particle
            .store(particle.map_or(u64::MAX, |p| p as u64), Ordering::Relaxed);
    }

    fn load(&self, a: &AtomicU64) -> f64 {
        f64::from_bits(a.load(Ordering::Relaxed))
    }

    /// The pull on particle `i` at `x` moving at `v`: k·(target − x) − c·v on the dragged
    /// particle, zero on every other.
    fn force(&self, i: usize, x: [f64; 3], v: [f64; 3]) -> [f64; 3] {
        if self.particle() != Some(i) {
            return [0.0; 3];
        }
        let (k, c) = (self.load(&self.stiffness), self.load(&self.damping));
        [0, 1, 2].map(|a| k * (self.load(&self.target[a]) - x[a]) - c * v[a])
    }
}

/// Positions and whole-step velocities in f64, carried from one world to the next.
pub type Carried = (Vec<[f64; 3]>, Vec<[f64; 3]>);

/// A world with what the viewer added to it.
pub struct Live {
    /// The world.
    pub world: AnyWorld,
    /// The settings it was built with.
    pub settings: Settings,
    /// The drag shared with its control force.
    pub drag: Arc<Drag>,
    drag_installed: bool,
    /// Names of the energy values in each frame.
    pub energy_terms: Vec<String>,
}

fn build_in<R: Real>(scene: &Scene) -> Result<World<R>, String> {
    scene.build::<R>().map_err(|e| e.to_string())
}

impl Live {
    /// Builds `scene` with `settings`; with `carry` (positions and whole-step velocities of
    /// the world before) when the particle count is the same.
    pub fn build(
        scene: &Scene,
        settings: Settings,
        carry: Option<Carried>,
    ) -> Result<Live, String> {
        let mut s = scene.clone();
        s.simulation.integrator = settings.integrator;
        s.simulation.dt = settings.dt;
        s.simulation.precision = settings.precision;
        let has_wind = s.forces.iter().any(|f| matches!(f, ForceSpec::Wind(_)));
        if settings.wind && !has_wind {
            s.forces.push(ForceSpec::Wind(default_wind()));
        } else if !settings.wind {
            s.forces.retain(|f| !matches!(f, ForceSpec::Wind(_)));
        }
        let mut world = match settings.precision {
            Precision::F32 => AnyWorld::F32(build_in(&s)?),
            Precision::F64 => AnyWorld::F64(build_in(&s)?),
        };
        if let Some((x, v)) = carry {
            with_world!(&mut world, w => carry_state(w, &x, &v))?;
        }
        let mut live = Live {
            world,
            settings,
            drag: Arc::new(Drag::default()),
            drag_installed: false,
            energy_terms: Vec::new(),
        };
        live.energy_terms = live.energy_names();
        Ok(live)
    }

    /// Positions and whole-step velocities in f64 (to carry over to a rebuilt world).
    pub fn state_f64(&mut self) -> Carried {
        with_world!(&mut self.world, w => state_of(w))
    }

    fn energy_names(&mut self) -> Vec<String> {
        let r = with_world!(&mut self.world, w => w.energy());
        let mut names = vec!["kinetic".to_string()];
        names.extend(r.potential.iter().map(|(n, _)| n.clone()));
        names.extend(["dissipated", "injected", "balance"].map(String::from));
        names
    }

    /// The energy values in the order of `energy_terms` (a term that appeared later is
    /// left out so that the frame keeps its layout).
    pub fn energy_values(&mut self) -> Vec<f32> {
        let r = with_world!(&mut self.world, w => w.energy());
        let mut v = vec![r.kinetic as f32];
        for name in &self.energy_terms[1..self.energy_terms.len() - 3] {
            v.push(r.potential_term(name).unwrap_or(0.0) as f32);
        }
        v.extend([r.dissipated, r.injected, r.balance()].map(|e| e as f32));
        v
    }

    /// Particle count.
    pub fn particles(&self) -> usize {
        with_world!(&self.world, w => w.model().particle_count())
    }

    /// Spring count now (tearing lowers it).
    pub fn springs(&self) -> usize {
        with_world!(&self.world, w => w.model().springs.len())
    }

    /// Starts or moves the drag of `particle` to `target`. The pull is a control force
    /// (its work is booked as injected energy): stiffness k = min(M·ω², 0.2·m/dt²) with M
    /// the moving mass and ω = 6 rad/s (firm, and ω·dt ≤ 0.45 on the particle itself),
    /// damping c = √(k·m).
    pub fn drag_to(&mut self, particle: usize, target: [f64; 3]) -> Result<(), String> {
        let n = self.particles();
        if particle >= n {
            return Err(format!(
                "drag_start: particle {particle} does not exist (the scene has {n}: 0 to {})",
                n.saturating_sub(1)
            ));
        }
        let (m, total) = with_world!(&self.world, w => {
            let model = w.model();
            let total: f64 = (0..n)
                .filter(|&i| !model.is_pinned(i))
                .map(|i| model.mass[i].as_f64())
                .sum();
            (model.mass[particle].as_f64(), total)
        });
        let dt = self.settings.dt;
        let k = (total * 36.0).min(0.2 * m / (dt * dt));
        let c = (k * m).sqrt();
        self.drag.set(Some(particle), target, k, c);
        if !self.drag_installed {
            let drag = Arc::clone(&self.drag);
            with_world!(&mut self.world, w => install_drag(w, drag))?;
            self.drag_installed = true;
        }
        Ok(())
    }

    /// Moves the drag target (no-op when nothing is dragged).
    pub fn drag_move(&mut self, target: [f64; 3]) -> Result<(), String> {
        match self.drag.particle() {
            Some(p) => self.drag_to(p, target),
            None => Ok(()),
        }
    }

    /// Lets go.
    pub fn drag_end(&mut self) {
        self.drag.set(None, [0.0; 3], 0.0, 0.0);
    }

    /// An explosion at `centre` starting now. Default strength: a particle of mean mass at
    /// 0.3 m gets 3 m/s.
    pub fn explode(&mut self, centre: [f64; 3], strength: Option<f64>) -> Result<(), String> {
        let n = self.particles().max(1);
        let mean = with_world!(&self.world, w => w
            .model()
            .mass
            .iter()
            .map(|m| m.as_f64())
            .sum::<f64>())
            / n as f64;
        let s = strength.unwrap_or(mean * 3.0 * 0.09);
        with_world!(&mut self.world, w => {
            let e = Explosion::new(centre, w.time(), 30.0, s);
            w.add_explosion(e).map_err(|e| format!("explode: {e}"))
        })
    }

    /// The topology message: springs, rest lengths, triangles, radii, pins.
    pub fn topology(&self, frame: u32) -> Vec<u8> {
        with_world!(&self.world, w => topology_of(w, frame))
    }

    /// Colliders as JSON for the page, and which of them move.
    pub fn colliders_json(&self) -> (serde_json::Value, Vec<usize>) {
        with_world!(&self.world, w => {
            let mut moving = Vec::new();
            let list: Vec<_> = w
                .colliders()
                .iter()
                .enumerate()
                .map(|(i, c)| {
                    if c.is_moving() {
                        moving.push(i);
                    }
                    let mut j = shape_json(&c.shape);
                    j["name"] = json!(c.name);
                    j
                })
                .collect();
            (json!(list), moving)
        })
    }

    /// The offsets of the colliders listed in `moving` at the current time.
    pub fn collider_offsets(&self, moving: &[usize]) -> Vec<f32> {
        with_world!(&self.world, w => {
            let t = w.time();
            moving
                .iter()
                .flat_map(|&i| w.colliders()[i].offset_at(t).map(|v| v as f32))
                .collect()
        })
    }
}

fn state_of<R: Real>(w: &mut World<R>) -> Carried {
    let x = w.positions().iter().map(|p| to_f64::<R>(*p)).collect();
    let v = w.velocities().into_iter().map(to_f64::<R>).collect();
    (x, v)
}

fn carry_state<R: Real>(w: &mut World<R>, x: &[[f64; 3]], v: &[[f64; 3]]) -> Result<(), String> {
    if x.len() != w.model().particle_count() {
        return Ok(());
    }
    let xs: Vec<_> = x.iter().map(|p| vec3_from::<R>(*p)).collect();
    let vs: Vec<_> = v.iter().map(|p| vec3_from::<R>(*p)).collect();
    w.set_positions(&xs).map_err(|e| e.to_string())?;
    w.set_velocities(&vs).map_err(|e| e.to_string())
}

fn install_drag<R: Real>(w: &mut World<R>, drag: Arc<Drag>) -> Result<(), String> {
    let n = w.model().particle_count() as u32;
    let f = ControlForce::closure(
        (0..n).collect(),
        Box::new(move |_t, i, x, v| vec3_from::<R>(drag.force(i, to_f64::<R>(x), to_f64::<R>(v)))),
    );
    w.add_control_force(f).map_err(|e| e.to_string())
}

fn topology_of<R: Real>(w: &World<R>, frame: u32) -> Vec<u8> {
    let m = w.model();
    let n = m.particle_count();
    let s = &m.springs;
    let mut out = Vec::with_capacity(40 + 12 * s.len() + 12 * m.triangles.len() + 5 * n);
    Header {
        kind: KIND_TOPOLOGY,
        frame,
        flags: 0,
        t: w.time(),
        n: n as u32,
        a: s.len() as u32,
        b: m.triangles.len() as u32,
        c: 0,
    }
    .write(&mut out);
    put_u32s(&mut out, s.a.iter().zip(&s.b).flat_map(|(&a, &b)| [a, b]));
    put_f32s(&mut out, s.rest_length.iter().map(|l| l.as_f64() as f32));
    put_u32s(&mut out, m.triangles.iter().flatten().copied());
    put_f32s(&mut out, m.radius.iter().map(|r| r.as_f64() as f32));
    out.extend((0..n).map(|i| u8::from(m.is_pinned(i))));
    out
}

fn shape_json(s: &Shape) -> serde_json::Value {
    match *s {
        Shape::Plane { point, normal } => {
            json!({"type": "plane", "point": point, "normal": normal})
        }
        Shape::Sphere { center, radius } => {
            json!({"type": "sphere", "center": center, "radius": radius})
        }
        Shape::Box {
            center,
            half_extents,
            rotation,
        } => {
            json!({"type": "box", "center": center, "half_extents": half_extents, "rotation": rotation})
        }
        Shape::Capsule { a, b, radius } => {
            json!({"type": "capsule", "a": a, "b": b, "radius": radius})
        }
    }
}
