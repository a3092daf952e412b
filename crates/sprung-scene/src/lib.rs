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
//! integrator = "symplectic_euler"        # euler | symplectic_euler | leapfrog | velocity_verlet | verlet | rk4
//! dt = 0.001                             # seconds, > 0
//! duration = 5.0                         # seconds (steps = duration / dt, rounded up); OR steps = 5000
//! record_every = 10                      # steps between recorded frames, >= 1, default 1
//! precision = "f64"                      # "f32" | "f64", default "f64"
//! damping = { drag = 0.5, model = "exact" }  # optional velocity damping, physics.md §3:
//!                                        # "exact" (default) v ← v·(1 − drag)^dt, drag in [0, 1)
//!                                        # "linear" v ← v·(1 − dt·drag), drag >= 0
//!
//! [[particles]]                          # any number; global indices 0, 1, ... in file order
//! x = [0.0, 1.0, 0.0]                    # metres
//! v = [0.0, 0.0, 0.0]                    # m/s, optional
//! mass = 1.0                             # kg, > 0
//! radius = 0.02                          # m, optional, >= 0, default 0.01
//! pinned = false                         # optional
//!
//! [[springs]]                            # between global particle indices: [[particles]] first,
//! a = 0                                  # then ropes, then cloths, each in file order
//! b = 1
//! stiffness = 100.0                      # N/m, >= 0
//! damping = 0.1                          # N·s/m, optional, >= 0, default 0
//! rest_length = 1.0                      # m, optional, default: the initial distance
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
//!
//! [[events]]
//! type = "impulse"                       # or "teleport"
//! time = 1.0                             # s, >= 0; applied at the end of the first step
//!                                        # that reaches it (t_n >= time)
//! particles = [5]                        # or body, or body + indices, as for control forces
//! impulse = [0, 2, 0]                    # N·s on each particle (impulse); for teleport:
//!                                        # offset = [0.1, 0, 0] in metres
//! ```
//!
//! Integers are accepted wherever a number is expected; counts and indices must be
//! integers. Unknown keys are errors. A scene makes at most 2 000 000 particles.

mod analytic;
mod bodies;
mod build;
mod control;
mod format;
mod parse;
mod reader;
mod spans;
mod summary;

use std::path::Path;

pub use analytic::Analytic;
pub use bodies::PIN_SETS;
pub use control::{EARTH_G, EVENT_TYPES, FORCE_TYPES};
pub use format::{
    ControlSpec, EventSpec, ForceSpec, Precision, Scene, Simulation, SpringSpec, Target,
};
pub use parse::{DEFAULT_RADIUS, MAX_PARTICLES, MAX_STEPS};
pub use spans::{SceneError, line_col};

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
