//! # sprung-scene
//!
//! The sprung scene file: TOML in, a validated [`sprung::World`] out, with errors that
//! name the file, line, column and key, what was expected and what is allowed.
//!
//! ```
//! let scene = sprung_scene::Scene::from_str(sprung_scene::EMBEDDED_DEMO, "demo.toml").unwrap();
//! let mut world = scene.build::<f32>().unwrap();
//! world.step_n(10).unwrap();
//! ```
//!
//! ## The format
//!
//! ```toml
//! name = "hanging_rope"                  # optional, default: the file stem
//!
//! [simulation]
//! integrator = "symplectic_euler"        # euler | symplectic_euler | leapfrog | velocity_verlet | verlet | rk4 | boris | implicit_euler | xpbd
//!                                        # (also spelt solver = "..."; give one of the two)
//! dt = 0.001                             # seconds, > 0
//! duration = 5.0                         # seconds (steps = duration / dt, rounded up); OR steps = 5000
//! record_every = 10                      # steps between recorded frames, >= 1, default 1
//! precision = "f64"                      # "f32" | "f64", default "f64"
//! energy = "on"                          # "on" | "off", default "on": the energy account
//!                                        # (dissipated and injected books, the runaway check);
//!                                        # "off" steps as fast as `sprung bench cloth`
//! damping = { drag = 0.5, model = "exact" }  # optional velocity damping, physics.md §3:
//!                                        # "exact" (default) v ← v·(1 − drag)^dt, drag in [0, 1)
//!                                        # "linear" v ← v·(1 − dt·drag), drag >= 0
//! substeps = 20                          # xpbd only: substeps per step, 1..=10000, default 1
//! iterations = 1                         # xpbd only: projections per substep, 1..=10000, default 1
//! tethers = false                        # xpbd only: long-range constraints: each free particle
//!                                        # at most its rest distance from the pins, and cloth rows,
//!                                        # ropes no longer than at rest (default false)
//! chains = false                         # xpbd only: the structural springs along cloth rows
//!                                        # and columns, ropes and strands solved chain by chain,
//!                                        # directly (default false; pair with tethers = true
//!                                        # for a cloth hung from its corners)
//!
//! [[particles]]                          # any number; global indices 0, 1, ... in file order
//! x = [0.0, 1.0, 0.0]                    # metres
//! v = [0.0, 0.0, 0.0]                    # m/s, optional
//! mass = 1.0                             # kg, > 0
//! radius = 0.02                          # m, optional, >= 0, default 0.01
//! pinned = false                         # optional
//! charge = 0.0                           # C, optional (electric and magnetic forces act on it)
//!                                        # many particles: particles = [{ x = [..], mass = 1 }, ..]
//!                                        # before the first [table] (scenes/galaxy.toml)
//!
//! [[springs]]                            # between global particle indices: [[particles]] first,
//! a = 0                                  # then ropes, then cloths, each in file order
//! b = 1
//! stiffness = 100.0                      # N/m, >= 0
//! damping = 0.1                          # N·s/m, optional, >= 0, default 0
//! rest_length = 1.0                      # m, optional, default: the initial distance
//! compliance = 0.0                       # m/N, optional, >= 0: what xpbd uses instead of 1/k
//!                                        # (0: inextensible); the other integrators ignore it
//!
//! [[ropes]]                              # segments + 1 particles from start to end
//! name = "rope"                          # optional, default "rope0", "rope1", ... (unique)
//! start = [0, 2, 0]
//! end = [1, 2, 0]
//! segments = 20                          # >= 1
//! particle_mass = 0.01                   # kg
//! radius = 0.01                          # optional
//! stiffness = 500.0                      # neighbour springs
//! damping = 0.5                          # optional
//! compliance = 0.0                       # optional, m/N: xpbd's α for the neighbour springs
//! bending = { stiffness = 5.0, damping = 0.0 }   # optional springs i–i+2
//! pin = ["start"]                        # optional: any of "start", "end"
//!
//! [[cloths]]                             # a width × height grid, particle (i, j) at
//! name = "cloth"                         # origin + spacing·(i·u + j·v); default name "cloth0", ...
//! origin = [0, 2, 0]
//! plane = "xz"                           # "xz" (horizontal: u = +x, v = +z) | "xy" (vertical,
//!                                        # hanging down: u = +x, v = −y); or u = [..], v = [..]
//! width = 20                             # particles per row, >= 2
//! height = 20                            # rows, >= 2
//! spacing = 0.05                         # m
//! particle_mass = 0.01
//! radius = 0.01                          # optional
//! structural = { stiffness = 800.0, damping = 1.0 }   # rows and columns
//! shear = { stiffness = 400.0, damping = 0.5 }        # optional, diagonals
//! bending = { stiffness = 50.0, damping = 0.1 }       # optional, two apart
//! pins = [[0, 0], [19, 0]]               # optional (i, j); or named sets, alone or in the
//!                                        # list: "corners_first_row", "first_row", "corners"
//!
//! [[forces]]
//! type = "gravity"                       # g = [0, -9.81, 0] (default), m/s²
//! [[forces]]
//! type = "drag"                          # linear = 0.0, quadratic = 0.0 (>= 0, one > 0)
//! [[forces]]
//! type = "control"                       # particles = [3, 4] (global), or body = "rope" (all
//!                                        # its particles), or body + indices (local to the
//!                                        # body: an index, or [i, j] on a cloth)
//! force = [0, 0, 1]                      # N on each particle, constant; OR
//!                                        # keyframes = [[t, fx, fy, fz], ...], t strictly increasing
//! [[forces]]
//! type = "nbody"                         # pairwise gravity, physics.md §4
//! G = 6.6743e-11                         # m³/(kg·s²), > 0 (default: Newton's constant)
//! softening = 0.0                        # ε, m, >= 0: (r² + ε²)^{3/2}
//! method = "direct"                      # "direct" (O(N²), exact) | "barnes_hut" (O(N log N))
//! theta = 0.5                            # barnes_hut only: opening angle in [0, 1] (0 = exact)
//! [[forces]]
//! type = "wind"                          # on cloth triangles ½ρ·C·A·(n·u)·|u|·n and lone
//! velocity = [5, 0, 0]                   # particles ½ρ·C·A·|u|·u; m/s, the base wind
//! keyframes = [[0, -5, 0, 0], [1, 0, 0, 0]]   # optional, [t, vx, vy, vz] added to velocity
//! gusts = [{ amplitude = [0, 0, 2], frequency = 0.7, phase = 0.0 }]   # optional, added:
//!                                        # amplitude·sin(2π·frequency·t + phase); give at
//!                                        # least one of velocity, keyframes, gusts
//! density = 1.2                          # kg/m³, > 0;  drag_coefficient = 1.0 (> 0)
//! particle_area = 0.01                   # m² per lone particle, >= 0 (default π·radius²)
//! [[forces]]
//! type = "buoyancy"                      # fluid below the surface: f = ρ_f·V_sub·|g| up
//! surface = 0.0                          # m, height along −g;  density = 1000.0 (kg/m³, > 0)
//! g = [0, -9.81, 0]                      # non-zero (says which way is up)
//! drag = 0.0                             # N·s/m, >= 0: linear fluid drag × submerged fraction
//! [[forces]]
//! type = "electric"                      # on charges: f = q·E, and Coulomb between them
//! E = [0, 0, 1]                          # V/m, optional
//! coulomb = { k = 8.9875517923e9, softening = 0.0, method = "direct" }   # optional; also
//!                                        # theta with method = "barnes_hut"; E or coulomb needed
//! [[forces]]
//! type = "magnetic"                      # f = q·v × B (the boris integrator rotates exactly)
//! B = [0, 1, 0]                          # tesla, optional
//! dipoles = [{ position = [0, 0, 0], moment = [0, 1, 0] }]   # optional point dipoles, A·m²
//! [[forces]]
//! type = "air_drag"                      # f = −½·ρ·C_d·A·|v|·v on every particle
//! density = 1.2                          # kg/m³ (> 0); drag_coefficient = 0.47 (> 0)
//! area = 0.01                            # m², > 0 (default π·radius²)
//!
//! [[events]]
//! type = "impulse"                       # or "teleport"
//! time = 1.0                             # s, >= 0; applied at the end of the first step
//!                                        # that reaches it (t_n >= time)
//! particles = [5]                        # or body, or body + indices, as for control forces
//! impulse = [0, 2, 0]                    # N·s on each particle (impulse); for teleport:
//!                                        # offset = [0.1, 0, 0] in metres
//! [[events]]
//! type = "explosion"                     # a shock wave, physics.md §4: each particle gets one
//! time = 0.5                             # radial impulse S / max(r, r_min)² when the front
//! centre = [0, 0, 0]                     # R(t) = speed·(t − time) passes it; s, >= 0; m
//! speed = 10.0                           # m/s, > 0
//! strength = 0.01                        # S, N·s·m², >= 0
//! shell_width = 0.0                      # m, >= 0: spreads the impulse over the steps the
//!                                        # shell [R − w, R] overlaps the particle
//! min_radius = 0.1                       # m, > 0 (default 0.1)
//! ```
//!
//! Deformable bodies and contact (physics.md §5, §6). Particle indices: `[[particles]]`,
//! ropes, cloths, then soft bodies, then hair, each in file order.
//!
//! ```toml
//! # Every spring family table (cloth structural/shear/bending, rope bending, soft bodies,
//! # hair) may add plasticity and breaking (the rule: sprung::plasticity), and a compliance
//! # (m/N, >= 0) that the xpbd solver uses instead of 1/k; a rope may give them at its top
//! # level for its neighbour springs:
//! structural = { stiffness = 800.0, damping = 1.0, compliance = 0.001,
//!                yield_strain = 0.05,            # >= 0: beyond |strain| 5 % the rest length creeps
//!                creep_rate = 10.0,              # 1/s, >= 0 (default: at once); needs yield_strain
//!                max_plastic_strain = 0.3,       # >= 0 (default: no cap)
//!                break_strain = 0.5 }            # > 0: stretched beyond 50 % the spring is removed
//!
//! [[soft_bodies]]
//! type = "lattice"                       # nx × ny × nz particles; particle (i, j, k) is local
//! name = "jelly"                         # index (k·ny + j)·nx + i; default name "soft0", ...
//! origin = [0, 1, 0]                     # m, particle (0, 0, 0)
//! size = [6, 6, 6]                       # whole numbers >= 1
//! spacing = 0.05                         # m, > 0
//! particle_mass = 0.01                   # kg;  radius = 0.01 (m, optional)
//! velocity = [0, 0, 0]                   # m/s, optional
//! structural = { stiffness = 500.0 }     # axis neighbours; leave out for loose particles
//! shear = { stiffness = 200.0 }          # optional: face and body diagonals
//! bending = { stiffness = 50.0 }         # optional: two apart along each axis
//! jitter = 0.0                           # optional, [0, 0.5): random offset × spacing
//! pins = ["x_min", [0, 0, 0]]            # optional: faces x_min .. z_max, or [i, j, k]
//! [[soft_bodies]]
//! type = "mesh"                          # a surface or tetrahedral mesh; its edges become springs
//! path = "meshes/icosphere.obj"          # OBJ surface, relative to the scene file, or a TetGen
//!                                        # pair "meshes/brick.ele" (reads brick.node with it); OR
//!                                        # vertices = [[x, y, z], ...] with triangles = [[a, b, c], ...]
//!                                        # and/or tetrahedra = [[a, b, c, d], ...] (0-based indices)
//! scale = 0.3                            # optional, > 0;  offset = [0, 1, 0] (m, optional)
//! particle_mass = 0.01                   # kg per vertex;  radius, velocity optional
//! structural = { stiffness = 300.0 }     # edge springs
//! bending = { stiffness = 30.0 }         # optional: across each edge of two triangles
//! pressure = { nrt = 1000.0, ambient = "rest" }  # optional, closed surface: P = nRT/V (J)
//!                                        # against ambient (Pa, >= 0, default 0; "rest": nRT/V₀)
//!
//! [[hair]]
//! name = "hair"                          # default "hair0", ...
//! scalp = { center = [0, 1.5, 0], radius = 0.15, cap = 75 }  # roots on a spherical cap
//!                                        # (cap: degrees from the top, default 90); OR
//!                                        # line = { start = [..], end = [..], direction = [0, -1, 0] }
//! strands = 80                           # >= 1
//! segments = 12                          # springs per strand, >= 1
//! length = 0.35                          # m, along the strand's axis
//! particle_mass = 0.0005                 # kg;  radius = 0.01 (m, optional)
//! structural = { stiffness = 60.0 }      # neighbour springs
//! bending = { stiffness = 6.0 }          # optional: springs i–i+2 and i–i+3 (keep the curl)
//! curl = { radius = 0.01, turns = 3 }    # optional helix
//! follow = "head"                        # optional: the roots (pinned) move with a collider's
//!                                        # keyframes; OR keyframes = [[t, dx, dy, dz], ...]
//!
//! [[colliders]]
//! type = "plane"                         # plane | sphere | box | capsule
//! name = "ground"                        # optional, unique, default "collider0", ...
//! point = [0, 0, 0]                      # plane: a point (default origin) and the outward
//! normal = [0, 1, 0]                     # normal (default +y); the solid is behind it
//! # sphere: center, radius;  box: center, half_extents, rotation = [rx, ry, rz] (degrees
//! # about x, then y, then z; optional);  capsule: a, b, radius
//! restitution = 0.5                      # [0, 1], default 0
//! friction = 0.3                         # μ, >= 0; or { static = 0.5, dynamic = 0.3 }
//! keyframes = [[0, 0, 0, 0], [1, 0.5, 0, 0]]  # optional: [t, dx, dy, dz] offsets, t increasing
//!
//! [collisions]
//! particles = true                       # particle–particle collisions (spatial hash)
//! thickness = 0.0                        # m, >= 0: smallest contact distance (cloth thickness)
//! restitution = 0.0                      # [0, 1];  friction = 0.0 as for colliders
//! iterations = 2                         # passes over the pairs per step, 1..=64
//!
//! [[attachments]]
//! type = "point"                         # point | particle | path
//! particles = [3]                        # or body (+ indices), as for control forces
//! point = [0, 1, 0]                      # point: m (default: where the particle is)
//! # particle: to = 7 (global index: joined at the present offset);
//! # path: keyframes = [[t, dx, dy, dz], ...] (offsets from where it is) or follow = "collider"
//! release = 2.0                          # optional: s, when it lets go
//!
//! [[rigid_clusters]]                     # particles matched to their shape each step
//! particles = [0, 1, 2]                  # or body (+ indices), as for control forces;
//!                                        # at least 3 not on one line, not all pinned
//! stiffness = 1.0                        # (0, 1], default 1 (rigid)
//! ```
//!
//! Integers are accepted wherever a number is expected; counts and indices must be
//! integers. Unknown keys are errors. A scene makes at most 2 000 000 particles.

mod analytic;
mod bodies;
mod build;
pub mod checkpoint;
mod contact;
mod contact_apply;
mod control;
mod format;
mod hair_parse;
pub mod npz;
mod obj;
mod parse;
mod physics;
mod reader;
mod rigid;
mod soft;
mod soft_parse;
mod spans;
mod summary;
mod tet;
mod values;
mod xpbd;

use std::path::Path;

pub mod lab;
pub mod solve;

// The scene-file tests (tests/scene/, by topic) are compiled into this crate's unit-test
// binary, not as an integration test of their own: each binary that builds worlds compiles
// the engine's generic code again. They name the crate `sprung_scene::`, as users do.
#[cfg(test)]
extern crate self as sprung_scene;
#[cfg(test)]
#[path = "../tests/scene/main.rs"]
mod scene_tests;
#[cfg(test)]
use scene_tests::common;

pub use analytic::Analytic;
pub use bodies::PIN_SETS;
pub use checkpoint::{Checkpoint, CheckpointError};
pub use contact::{ATTACHMENT_TYPES, COLLIDER_TYPES};
pub use control::{EVENT_TYPES, FORCE_TYPES};
pub use format::{
    AttachSpec, Contact, ControlSpec, EventSpec, ForceSpec, Precision, RigidClusterSpec,
    RigidClusters, Scene, Simulation, SpringSpec, Target,
};
pub use parse::ENERGY_NAMES;
pub use soft::{
    FAMILY_KEYS, HairSpec, LATTICE_FACES, LimitSpec, PressureSpec, SOFT_BODY_TYPES, SoftBodies,
    SoftBodySpec,
};
pub use spans::{SceneError, line_col};
pub use values::{DEFAULT_RADIUS, EARTH_G, MAX_PARTICLES, MAX_STEPS};
pub use xpbd::{ComplianceSpec, MAX_SUBSTEPS};

/// The demo scene, embedded so that `sprung demo` needs no file.
pub const EMBEDDED_DEMO: &str = include_str!("../../../scenes/demo.toml");

impl Scene {
    /// Reads and parses a scene file; errors name `path`.
    pub fn from_file(path: &Path) -> Result<Scene, SceneError> {
        let origin = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| {
            SceneError::file_level(&origin, format!("cannot read the scene file: {e}"))
        })?;
        parse::parse(&text, &origin, Some(path.to_path_buf()))
    }

    /// Parses scene text; `origin` is what to call it in messages (e.g. `demo.toml`), and
    /// its file stem is the default name.
    #[allow(clippy::should_implement_trait)] // two arguments: not `FromStr`
    pub fn from_str(text: &str, origin: &str) -> Result<Scene, SceneError> {
        parse::parse(text, origin, None)
    }

    /// Builds the world in precision `R`: the model, `World::new`, forces, damping, control
    /// forces and scheduled events.
    pub fn build<R: sprung::Real>(&self) -> Result<sprung::World<R>, SceneError> {
        build::build(self)
    }

    /// The closed-form solution, when the scene is one that has one (see [`Analytic`]).
    #[must_use]
    pub fn analytic(&self) -> Option<Analytic> {
        analytic::recognise(self)
    }
}
