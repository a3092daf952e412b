//! The parsed scene: what a scene file describes, checked, before it becomes a `World`.
//!
//! Bodies reuse the engine's own descriptions (`sprung::Particle`, `RopeDesc`, `ClothDesc`);
//! particle indices are global: `[[particles]]` first, then ropes, then cloths, each in
//! file order.

use std::path::PathBuf;

use sprung::{
    AttachTarget, ClothDesc, Collider, Discontinuity, IntegratorKind, Particle, ParticleCollisions,
    RopeDesc, SpringParams, VelocityDamping,
};

use crate::spans::Loc;

/// Floating-point precision the scene asks to be run in: the engine's ([`sprung::Choice`]
/// gives its names, "f32" and "f64").
pub use sprung::Precision;

/// The `[simulation]` table.
#[derive(Clone, Debug, PartialEq)]
pub struct Simulation {
    /// Time-stepping method.
    pub integrator: IntegratorKind,
    /// Substeps, iterations and tethers of the XPBD solver (used when `integrator` is xpbd).
    pub xpbd: sprung::XpbdSettings,
    /// Fixed step, seconds (> 0).
    pub dt: f64,
    /// Number of steps to run (from `steps`, or `duration / dt` rounded up).
    pub steps: u64,
    /// Steps between recorded frames (>= 1).
    pub record_every: u64,
    /// Precision to run in.
    pub precision: Precision,
    /// Velocity damping (`VelocityDamping::None` when not given).
    pub damping: VelocityDamping,
    /// Whether the energy account is kept (`energy = "on"`, the default, or `"off"`):
    /// [`sprung::StepSettings::energy_tracking`].
    pub energy_tracking: bool,
}

impl Simulation {
    /// The settings the world steps with: dt, damping and energy tracking from the table,
    /// every other one `sprung::StepSettings`'s default.
    #[must_use]
    pub fn step_settings(&self) -> sprung::StepSettings {
        sprung::StepSettings {
            dt: self.dt,
            damping: self.damping,
            energy_tracking: self.energy_tracking,
            ..sprung::StepSettings::default()
        }
    }

    /// Simulated time of the whole run, seconds: `steps · dt`.
    #[must_use]
    pub fn duration(&self) -> f64 {
        self.steps as f64 * self.dt
    }
}

/// One `[[springs]]` entry.
#[derive(Clone, Debug, PartialEq)]
pub struct SpringSpec {
    /// First particle (global index).
    pub a: usize,
    /// Second particle (global index).
    pub b: usize,
    /// Stiffness (N/m) and damping (N·s/m).
    pub params: SpringParams,
    /// Rest length, metres; `None`: the initial distance.
    pub rest_length: Option<f64>,
    /// Compliance α under XPBD, m/N; `None`: 1/k.
    pub compliance: Option<f64>,
}

/// The particles a control force or an event acts on.
#[derive(Clone, Debug, PartialEq)]
pub struct Target {
    /// Global particle indices.
    pub particles: Vec<u32>,
    /// How the file named them, for summaries (`body 'cloth'`, `particles [3, 4]`).
    pub description: String,
}

/// How a control force varies in time.
#[derive(Clone, Debug, PartialEq)]
pub enum ControlSpec {
    /// A constant force, newtons.
    Constant([f64; 3]),
    /// `(t, force)` keys, times strictly increasing, linear in between.
    Keyframes(Vec<(f64, [f64; 3])>),
}

/// One `[[forces]]` entry.
#[derive(Clone, Debug, PartialEq)]
pub enum ForceSpec {
    /// Uniform gravity, acceleration `g` in m/s².
    Gravity {
        /// Acceleration, m/s².
        g: [f64; 3],
    },
    /// Drag f = −linear·v − quadratic·|v|·v.
    Drag {
        /// N·s/m.
        linear: f64,
        /// N·s²/m².
        quadratic: f64,
    },
    /// A control force on some particles (each gets the whole force).
    Control {
        /// Which particles.
        target: Target,
        /// The force.
        profile: ControlSpec,
    },
    /// N-body gravity (physics.md §4).
    NBody(sprung::forces::NBodyParams),
    /// Wind on cloth triangles and lone particles.
    Wind(sprung::forces::WindParams),
    /// Buoyancy in a fluid half-space.
    Buoyancy(sprung::forces::Buoyancy),
    /// A uniform electric field and Coulomb's law between charges.
    Electric(sprung::forces::ElectricParams),
    /// A magnetic field: uniform and point dipoles.
    Magnetic(sprung::forces::Magnetic),
    /// Quadratic air drag per particle.
    AirDrag(sprung::forces::AirDrag),
}

/// One `[[events]]` entry: an impulse or teleport at a time.
#[derive(Clone, Debug, PartialEq)]
pub struct EventSpec {
    /// When, seconds.
    pub time: f64,
    /// Which particles.
    pub target: Target,
    /// Impulse J (N·s, each particle) or teleport offset d (m).
    pub what: Discontinuity,
}

/// Places in the file of each part, for errors the engine finds at build time.
#[derive(Clone, Debug, Default, PartialEq)]
pub(crate) struct Locs {
    pub simulation: Loc,
    pub dt: Loc,
    pub damping: Loc,
    pub particles: Vec<Loc>,
    pub springs: Vec<Loc>,
    pub ropes: Vec<Loc>,
    pub cloths: Vec<Loc>,
    pub forces: Vec<Loc>,
    pub events: Vec<Loc>,
    pub explosions: Vec<Loc>,
}

/// A scene: the simulation settings and everything in it, validated.
#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    /// Scene name (default: the file stem).
    pub name: String,
    /// The file it was read from, if any.
    pub source: Option<PathBuf>,
    /// Integrator, step, length of the run, output, precision, damping.
    pub simulation: Simulation,
    /// `[[particles]]`, global indices 0..
    pub particles: Vec<Particle>,
    /// Electric charge of each `[[particles]]` entry, coulombs (0 when not given).
    pub charges: Vec<f64>,
    /// `[[springs]]`.
    pub springs: Vec<SpringSpec>,
    /// `[[ropes]]`.
    pub ropes: Vec<RopeDesc>,
    /// `[[cloths]]`.
    pub cloths: Vec<ClothDesc>,
    /// `[[forces]]`, in file order.
    pub forces: Vec<ForceSpec>,
    /// `[[events]]`, in file order (explosions apart).
    pub events: Vec<EventSpec>,
    /// `[[events]]` of type `explosion`, in file order.
    pub explosions: Vec<sprung::Explosion>,
    /// What the file is called in messages.
    /// `[[soft_bodies]]`, `[[hair]]` and the spring limits of every body (soft.rs).
    pub soft: crate::soft::SoftBodies,
    /// The `compliance` of body families (xpbd.rs), in file order.
    pub compliance: Vec<crate::xpbd::ComplianceSpec>,
    /// `[[colliders]]`, `[collisions]`, `[[attachments]]` (contact.rs).
    pub contact: Contact,
    /// `[[rigid_clusters]]` (rigid.rs).
    pub rigid_clusters: RigidClusters,
    pub(crate) origin: String,
    pub(crate) locs: Locs,
}

/// Spring counts of one body by family: (structural, shear, bending).
pub(crate) fn rope_springs(r: &RopeDesc) -> (usize, usize, usize) {
    (
        r.segments,
        0,
        if r.bending.is_some() {
            r.segments - 1
        } else {
            0
        },
    )
}

/// Spring counts of a cloth by family: (structural, shear, bending).
pub(crate) fn cloth_springs(c: &ClothDesc) -> (usize, usize, usize) {
    let (w, h) = (c.width, c.height);
    let structural = (w - 1) * h + w * (h - 1);
    let shear = if c.shear.is_some() {
        2 * (w - 1) * (h - 1)
    } else {
        0
    };
    let bending = if c.bending.is_some() {
        (w - 2) * h + w * (h - 2)
    } else {
        0
    };
    (structural, shear, bending)
}

impl Scene {
    /// What the scene file is called in messages (the path, or the `origin` given).
    #[must_use]
    pub fn origin(&self) -> &str {
        &self.origin
    }

    /// Number of particles the scene makes.
    #[must_use]
    pub fn particle_count(&self) -> usize {
        self.particles.len()
            + self.ropes.iter().map(|r| r.segments + 1).sum::<usize>()
            + self
                .cloths
                .iter()
                .map(|c| c.width * c.height)
                .sum::<usize>()
            + self.soft.particle_count()
    }

    /// Number of springs the scene makes.
    #[must_use]
    pub fn spring_count(&self) -> usize {
        let (s, h, b) = self.springs_by_family();
        self.springs.len() + s + h + b
    }

    /// Springs of ropes, cloths, soft bodies and hair by family: (structural, shear, bending); the
    /// `[[springs]]` (family custom) are not counted here.
    #[must_use]
    pub fn springs_by_family(&self) -> (usize, usize, usize) {
        let all = self
            .ropes
            .iter()
            .map(rope_springs)
            .chain(self.cloths.iter().map(cloth_springs))
            .chain([self.soft.springs_by_family()]);
        all.fold((0, 0, 0), |(a, b, c), (x, y, z)| (a + x, b + y, c + z))
    }

    /// Number of pinned particles.
    #[must_use]
    pub fn pinned_count(&self) -> usize {
        let ropes = self
            .ropes
            .iter()
            .map(|r| usize::from(r.pin_start) + usize::from(r.pin_end));
        let mut cloth_pins = 0;
        for c in &self.cloths {
            let mut p = c.pins.clone();
            p.sort_unstable();
            p.dedup();
            cloth_pins += p.len();
        }
        self.particles.iter().filter(|p| p.pinned).count()
            + ropes.sum::<usize>()
            + cloth_pins
            + self.soft.pinned_count()
            + self.contact.kinematic_count()
    }
}

// The sections' tables (their readers: contact.rs, rigid.rs).

/// One `[[attachments]]` entry, for each of its particles.
#[derive(Clone, Debug, PartialEq)]
pub struct AttachSpec {
    /// Which particles.
    pub target: Target,
    /// Point, particle or path (the same for every particle of the target).
    pub what: AttachTarget,
    /// Release time, seconds.
    pub release: Option<f64>,
}

/// Colliders, particle collisions and attachments of a scene.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Contact {
    /// `[[colliders]]`, in file order.
    pub colliders: Vec<Collider>,
    /// `[collisions]` when `particles = true`.
    pub collisions: Option<ParticleCollisions>,
    /// `[[attachments]]`, in file order.
    pub attachments: Vec<AttachSpec>,
    pub(crate) collider_locs: Vec<Loc>,
    pub(crate) collisions_loc: Loc,
    pub(crate) attachment_locs: Vec<Loc>,
}

impl Contact {
    /// Particles that point and path attachments make kinematic (w = 0), each once; a
    /// particle that is also pinned otherwise is counted twice by `Scene::pinned_count`.
    #[must_use]
    pub fn kinematic_count(&self) -> usize {
        let mut p: Vec<u32> = self
            .attachments
            .iter()
            .filter(|a| !matches!(a.what, AttachTarget::Particle { .. }))
            .flat_map(|a| a.target.particles.iter().copied())
            .collect();
        p.sort_unstable();
        p.dedup();
        p.len()
    }

    /// Lines for `sprung check`: colliders, particle collisions, attachments.
    #[must_use]
    pub fn describe(&self) -> Vec<String> {
        let mut out = Vec::new();
        if !self.colliders.is_empty() {
            let list: Vec<String> = self
                .colliders
                .iter()
                .map(|c| {
                    let m = &c.material;
                    let moving = if c.is_moving() { ", moving" } else { "" };
                    format!(
                        "{} '{}' (e = {}, μ = {}/{}{moving})",
                        c.shape.type_name(),
                        c.name,
                        m.restitution,
                        m.static_friction,
                        m.dynamic_friction
                    )
                })
                .collect();
            out.push(format!("colliders: {}", list.join("; ")));
        }
        if let Some(c) = &self.collisions {
            out.push(format!(
                "particle collisions: on (spatial hash), thickness {} m, e = {}, μ = {}, {} iterations",
                c.thickness, c.material.restitution, c.material.static_friction, c.iterations
            ));
        }
        for a in &self.attachments {
            let kind = match a.what {
                AttachTarget::Point(_) => "pinned at a point",
                AttachTarget::Particle { .. } => "joined to a particle",
                AttachTarget::Path(_) => "moved along a path",
            };
            let release = a
                .release
                .map_or(String::new(), |t| format!(", released at t = {t} s"));
            out.push(format!(
                "attachment: {} {kind}{release}",
                a.target.description
            ));
        }
        out
    }
}

/// One `[[rigid_clusters]]` entry.
#[derive(Clone, Debug, PartialEq)]
pub struct RigidClusterSpec {
    /// Its particles.
    pub target: Target,
    /// Stiffness in (0, 1].
    pub stiffness: f64,
}

/// The `[[rigid_clusters]]` of a scene, in file order, with where each is.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RigidClusters {
    /// The clusters.
    pub clusters: Vec<RigidClusterSpec>,
    pub(crate) locs: Vec<Loc>,
}
