//! `sprung._sprung.World`: the engine world behind `sprung.World` (which adds the Pythonic
//! layer in `python/sprung/_world.py`). Methods whose names start with `_` are that layer's.
//!
//! The model is collected in a `ModelBuilder` and built at the first step or state access;
//! after that particles, springs and bodies cannot be added (`ModelFrozenError`), while forces,
//! colliders, attachments and events still can. The methods are split by topic:
//! here the world itself, in `world_model.rs` its particles, springs and bodies, in
//! `world_control.rs` forces, contact and events, in `world_state.rs` its state and stepping.

use std::path::Path;
use std::sync::Arc;

use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use sprung::{IntegratorKind, VelocityDamping};
use sprung_scene::{Precision, Scene, SceneError};

use crate::callback::CallbackState;
use crate::errors::{self, ModelFrozenError};
use crate::inner::{Dtype, Inner, dtype_name, parse_dtype};
use crate::live::Live;
use crate::ops::{Op, apply};
use crate::pending::{BodyInfo, Pending};
use crate::{dispatch, fragment};

/// Where a world is in its life (one per Python World: the size of `Built` does not matter).
#[allow(clippy::large_enum_variant)]
pub enum Stage {
    /// Collecting the model.
    Building(Box<Pending>),
    /// Built: the engine world.
    Built(Inner),
    /// Built, and being stepped by `step` or `run` (the engine world is out of the object
    /// meanwhile, so that other threads can still read the step count, time and positions).
    Stepping(Stepping),
}

/// What a world being stepped still tells other threads.
pub struct Stepping {
    /// The step count, time and positions published between steps.
    pub live: Arc<Live>,
    /// Number of particles.
    pub particles: usize,
    /// Number of springs.
    pub springs: usize,
    /// The fixed step, seconds.
    pub dt: f64,
    /// The integrator.
    pub integrator: IntegratorKind,
    /// Velocity damping.
    pub damping: VelocityDamping,
}

/// The error of using a world (other than reading `x`, `t`, `steps` and its settings) while
/// `step` or `run` is stepping it.
pub fn busy() -> PyErr {
    if crate::callback::in_callback() {
        return PyRuntimeError::new_err(
            "a callback force cannot read or change the World it acts on (use its t, x, v \
             arguments)",
        );
    }
    PyRuntimeError::new_err(
        "this World is being stepped (step or run, in another thread): wait for that call to \
         return; meanwhile x (a copy taken between two steps), t, steps, dt and the counts can \
         be read (a Batch stepping it holds it whole)",
    )
}

/// What a world loaded from a scene file knows about its run.
#[derive(Clone, Debug)]
pub struct SceneInfo {
    /// The scene's name.
    pub name: String,
    /// Steps of the run.
    pub steps: u64,
    /// Steps between frames.
    pub record_every: u64,
    /// The scene's path (or name) and text, kept for `save` (world_save.rs).
    pub text: Option<(String, String)>,
}

/// `e` (an error of a scene written out from a table) at its line and column in `source`
/// (see `_load_scene_table`): the same error met reading and building the source, or `e`
/// without a line and column when the source does not give it or there is none.
fn locate(
    e: SceneError,
    source: Option<&(String, String)>,
    origin: &str,
    dtype: Option<&str>,
) -> SceneError {
    let original = match source.map(|(k, v)| (k.as_str(), v)) {
        Some(("file", path)) => Scene::from_file(Path::new(path)),
        Some(("text", text)) => Scene::from_str(text, origin),
        // A table made in Python: the lines of the text written from it mean nothing.
        _ => {
            return SceneError {
                line: None,
                column: None,
                ..e
            };
        }
    };
    let f32 = |s: &Scene| match dtype {
        Some(d) => parse_dtype(d).is_ok_and(|d| d == Dtype::F32),
        None => s.simulation.precision == Precision::F32,
    };
    let found = match original {
        Err(o) => Some(o),
        Ok(s) if f32(&s) => s.build::<f32>().err(),
        Ok(s) => s.build::<f64>().err(),
    };
    match found {
        Some(o) if o.key == e.key && o.message == e.message => o,
        _ => SceneError {
            line: None,
            column: None,
            ..e
        },
    }
}

/// A simulation: particles, springs, bodies, forces and an integrator, in float32 or float64.
#[pyclass(subclass, module = "sprung._sprung", name = "World")]
pub struct PyWorld {
    /// The precision.
    pub dtype: Dtype,
    /// Building or built.
    pub stage: Stage,
    /// The bodies, in the order they were added.
    pub bodies: Vec<BodyInfo>,
    /// Python callback forces (their errors are checked between steps).
    pub callbacks: Vec<Arc<CallbackState>>,
    /// Set for a world loaded from a scene.
    pub scene: Option<SceneInfo>,
    /// Whether the energy account is kept.
    pub tracking: bool,
    /// The fixed-step loop of `advance_frame`.
    pub frame_loop: Option<sprung::FixedStepLoop>,
}

/// `VelocityDamping` from a drag per second (`None`: no damping) and a model name.
pub fn damping(drag: Option<f64>, model: &str) -> PyResult<VelocityDamping> {
    match drag {
        None => Ok(VelocityDamping::None),
        Some(d) => VelocityDamping::from_name(model, d).map_err(errors::core),
    }
}

impl PyWorld {
    /// The engine world, built now if it is not yet.
    pub fn ensure_built(&mut self) -> PyResult<&mut Inner> {
        if let Stage::Building(p) = &self.stage {
            let inner = match self.dtype {
                Dtype::F32 => Inner::F32(p.build::<f32>().map_err(errors::core)?),
                Dtype::F64 => Inner::F64(p.build::<f64>().map_err(errors::core)?),
            };
            self.stage = Stage::Built(inner);
        }
        match &mut self.stage {
            Stage::Built(inner) => Ok(inner),
            Stage::Stepping(_) => Err(busy()),
            Stage::Building(_) => Err(PyValueError::new_err("the world could not be built")),
        }
    }

    /// Takes the engine world out of `slf` (built now if need be) for a stepping call, leaving
    /// `Stage::Stepping` there; returns it, the callbacks, and what it publishes. Give it back
    /// with [`PyWorld::put_back`].
    pub fn take(slf: &Bound<'_, Self>) -> PyResult<(Inner, Vec<Arc<CallbackState>>, Arc<Live>)> {
        let mut this = slf.try_borrow_mut().map_err(|_| busy())?;
        let callbacks = this.callbacks.clone();
        let inner = this.ensure_built()?;
        let stepping = dispatch!(&*inner, w => Stepping {
            live: Live::new(w),
            particles: w.model().particle_count(),
            springs: w.model().springs.len(),
            dt: w.dt(),
            integrator: w.integrator(),
            damping: w.damping(),
        });
        let live = stepping.live.clone();
        let Stage::Built(inner) = std::mem::replace(&mut this.stage, Stage::Stepping(stepping))
        else {
            unreachable!("ensure_built leaves the world built")
        };
        Ok((inner, callbacks, live))
    }

    /// Puts the engine world taken by [`PyWorld::take`] back and releases readers waiting
    /// on `live`.
    pub fn put_back(slf: &Bound<'_, Self>, inner: Inner, live: &Live) {
        let py = slf.py();
        let mut inner = Some(inner);
        loop {
            // Another thread may hold the object for a moment (it gets `busy` and lets go).
            if let Ok(mut this) = slf.try_borrow_mut() {
                if let Some(i) = inner.take() {
                    this.stage = Stage::Built(i);
                }
                break;
            }
            py.detach(|| std::thread::sleep(std::time::Duration::from_micros(200)));
        }
        live.finish();
    }

    /// The model under construction, or `ModelFrozenError` naming `what` once built.
    pub fn pending(&mut self, what: &str) -> PyResult<&mut Pending> {
        match &mut self.stage {
            Stage::Building(p) => Ok(p),
            Stage::Built(_) | Stage::Stepping(_) => Err(ModelFrozenError::new_err(format!(
                "{what}: the model is already built (a World builds it at the first step or state \
                 access: step, run, x, v, energy, ...); add particles, springs and bodies before \
                 that, or make a new World"
            ))),
        }
    }

    /// Applies `op` now (built) or keeps it for the build.
    pub fn push_op(&mut self, op: Op) -> PyResult<()> {
        match &mut self.stage {
            Stage::Building(p) => p.ops.push(op),
            Stage::Built(inner) => dispatch!(inner, w => apply(&op, w)).map_err(errors::core)?,
            Stage::Stepping(_) => return Err(busy()),
        }
        Ok(())
    }

    /// Number of particles (of the model so far, before it is built).
    pub fn particle_count(&self) -> usize {
        match &self.stage {
            Stage::Building(p) => p.builder.particle_count(),
            Stage::Built(inner) => dispatch!(inner, w => w.model().particle_count()),
            Stage::Stepping(s) => s.particles,
        }
    }

    /// `Ok` for a world with nothing in it yet (replacing a built world would free the memory
    /// that views of its `x` point at).
    fn check_empty(&self) -> PyResult<()> {
        if !matches!(self.stage, Stage::Building(_)) || self.particle_count() > 0 {
            return Err(ModelFrozenError::new_err(
                "a scene can only be loaded into a new, empty World (use sprung.load_scene)",
            ));
        }
        Ok(())
    }

    /// A world made from a parsed scene, in the scene's precision unless `dtype` is given.
    pub(crate) fn from_scene(scene: &Scene, dtype: Option<&str>) -> PyResult<Self> {
        Self::from_scene_with(scene, dtype, &|e| e)
    }

    /// As [`PyWorld::from_scene`], with `fix` applied to a build error.
    fn from_scene_with(
        scene: &Scene,
        dtype: Option<&str>,
        fix: &dyn Fn(SceneError) -> SceneError,
    ) -> PyResult<Self> {
        let dtype = match dtype {
            Some(d) => parse_dtype(d)?,
            None if scene.simulation.precision == Precision::F32 => Dtype::F32,
            None => Dtype::F64,
        };
        let err = |e| errors::scene(fix(e), None);
        let inner = match dtype {
            Dtype::F32 => Inner::F32(scene.build::<f32>().map_err(err)?),
            Dtype::F64 => Inner::F64(scene.build::<f64>().map_err(err)?),
        };
        let bodies = dispatch!(&inner, w => w.model().bodies.iter().map(BodyInfo::of).collect());
        Ok(Self {
            dtype,
            stage: Stage::Built(inner),
            bodies,
            callbacks: Vec::new(),
            scene: Some(SceneInfo {
                name: scene.name.clone(),
                steps: scene.simulation.steps,
                record_every: scene.simulation.record_every,
                text: None,
            }),
            tracking: true,
            frame_loop: None,
        })
    }
}

#[pymethods]
impl PyWorld {
    /// An empty world stepping with `integrator` (one of `sprung.INTEGRATORS`) every `dt`
    /// seconds in `dtype` ("float64" or "float32"); `damping` is a velocity drag per second
    /// (`damping_model` "exact" or "linear"); `energy_tracking=False` skips the energy account.
    #[new]
    #[pyo3(signature = (integrator="leapfrog", dt=sprung::DEFAULT_DT, dtype="float64", damping=None, damping_model="exact", energy_tracking=sprung::StepSettings::default().energy_tracking))]
    fn new(
        integrator: &str,
        dt: f64,
        dtype: &str,
        damping: Option<f64>,
        damping_model: &str,
        energy_tracking: bool,
    ) -> PyResult<Self> {
        let kind = IntegratorKind::from_name(integrator).map_err(errors::core)?;
        if !(dt.is_finite() && dt > 0.0) {
            return Err(PyValueError::new_err(format!(
                "dt: must be a positive finite number of seconds, got {dt}"
            )));
        }
        let mut p = Pending::new(kind, dt);
        p.damping = self::damping(damping, damping_model)?;
        p.energy_tracking = energy_tracking;
        Ok(Self {
            dtype: parse_dtype(dtype)?,
            stage: Stage::Building(Box::new(p)),
            bodies: Vec::new(),
            callbacks: Vec::new(),
            scene: None,
            tracking: energy_tracking,
            frame_loop: None,
        })
    }

    /// Replaces this (empty) world by the scene file at `path`, built as `sprung run` does.
    #[pyo3(signature = (path, dtype=None))]
    fn _load_scene(&mut self, path: &str, dtype: Option<&str>) -> PyResult<()> {
        self.check_empty()?;
        let scene = Scene::from_file(Path::new(path)).map_err(|e| errors::scene(e, None))?;
        *self = Self::from_scene(&scene, dtype)?;
        crate::world_save::keep_text(self, path, std::fs::read_to_string(path).ok());
        Ok(())
    }

    /// Replaces this (empty) world by the scene whose TOML document is the dict `table`.
    /// `source` is where the table was read from, `("file", path)` or `("text", text)`: an
    /// error is then reported at its line and column there (the table is written out as new
    /// TOML text, whose lines are not the user's), or without a line when the source does
    /// not have it (a value changed since it was read).
    #[pyo3(signature = (table, origin, dtype=None, source=None))]
    fn _load_scene_table(
        &mut self,
        table: &Bound<'_, PyDict>,
        origin: &str,
        dtype: Option<&str>,
        source: Option<(String, String)>,
    ) -> PyResult<()> {
        self.check_empty()?;
        let doc = fragment::table(table, "")?;
        let text = toml::to_string(&doc).map_err(|e| PyValueError::new_err(e.to_string()))?;
        let fix = |e: SceneError| locate(e, source.as_ref(), origin, dtype);
        let scene = Scene::from_str(&text, origin).map_err(|e| errors::scene(fix(e), None))?;
        *self = Self::from_scene_with(&scene, dtype, &fix)?;
        crate::world_save::keep_text(self, origin, Some(text));
        Ok(())
    }

    /// Builds the model now (it is otherwise built at the first step or state access).
    fn build(&mut self) -> PyResult<()> {
        self.ensure_built().map(|_| ())
    }

    /// Whether the model is built.
    #[getter]
    fn built(&self) -> bool {
        !matches!(self.stage, Stage::Building(_))
    }

    /// "float32" or "float64".
    #[getter]
    fn dtype(&self) -> &'static str {
        dtype_name(self.dtype)
    }

    /// Number of particles.
    #[getter]
    fn n_particles(&self) -> usize {
        self.particle_count()
    }

    fn __len__(&self) -> usize {
        self.particle_count()
    }

    /// Number of springs (broken ones included).
    #[getter]
    fn n_springs(&self) -> usize {
        match &self.stage {
            Stage::Building(p) => p.builder.spring_count(),
            Stage::Built(inner) => dispatch!(inner, w => w.model().springs.len()),
            Stage::Stepping(s) => s.springs,
        }
    }

    /// The fixed step, seconds; setting it keeps positions and velocities (physics.md §2).
    #[getter]
    pub fn get_dt(&self) -> f64 {
        match &self.stage {
            Stage::Building(p) => p.dt,
            Stage::Built(inner) => dispatch!(inner, w => w.dt()),
            Stage::Stepping(s) => s.dt,
        }
    }

    #[setter]
    fn set_dt(&mut self, dt: f64) -> PyResult<()> {
        match &mut self.stage {
            Stage::Building(p) => {
                if !(dt.is_finite() && dt > 0.0) {
                    return Err(PyValueError::new_err(format!(
                        "dt: must be a positive finite number of seconds, got {dt}"
                    )));
                }
                p.dt = dt;
                Ok(())
            }
            Stage::Built(inner) => dispatch!(inner, w => w.set_dt(dt)).map_err(errors::core),
            Stage::Stepping(_) => Err(busy()),
        }
    }

    /// The integrator's name; setting it keeps positions and whole-step velocities.
    #[getter]
    fn get_integrator(&self) -> &'static str {
        match &self.stage {
            Stage::Building(p) => p.integrator.name(),
            Stage::Built(inner) => dispatch!(inner, w => w.integrator().name()),
            Stage::Stepping(s) => s.integrator.name(),
        }
    }

    #[setter]
    fn set_integrator(&mut self, name: &str) -> PyResult<()> {
        let kind = IntegratorKind::from_name(name).map_err(errors::core)?;
        match &mut self.stage {
            Stage::Building(p) => p.integrator = kind,
            Stage::Built(inner) => dispatch!(inner, w => w.set_integrator(kind)),
            Stage::Stepping(_) => return Err(busy()),
        }
        Ok(())
    }

    /// Whether the energy account (dissipated, injected) is kept.
    #[getter]
    fn get_energy_tracking(&self) -> bool {
        self.tracking
    }

    #[setter]
    fn set_energy_tracking(&mut self, on: bool) -> PyResult<()> {
        match &mut self.stage {
            Stage::Building(p) => p.energy_tracking = on,
            Stage::Built(inner) => dispatch!(inner, w => w.set_energy_tracking(on)),
            Stage::Stepping(_) => return Err(busy()),
        }
        self.tracking = on;
        Ok(())
    }

    /// Sets velocity damping: `drag` per second (`None`: off) with `model` "exact"
    /// (v ← v·(1 − drag)^dt, drag in [0, 1)) or "linear" (v ← v·(1 − dt·drag)).
    #[pyo3(signature = (drag, model="exact"))]
    fn set_damping(&mut self, drag: Option<f64>, model: &str) -> PyResult<()> {
        let d = damping(drag, model)?;
        match &mut self.stage {
            Stage::Building(p) => p.damping = d,
            Stage::Built(inner) => dispatch!(inner, w => w.set_damping(d)).map_err(errors::core)?,
            Stage::Stepping(_) => return Err(busy()),
        }
        Ok(())
    }

    /// The bodies as dicts (`sprung.World.bodies` wraps them in `sprung.Body`).
    fn _bodies<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        self.bodies.iter().map(|b| b.to_dict(py)).collect()
    }

    /// For a world loaded from a scene: its name, steps and record_every; else None.
    #[getter]
    fn scene_info<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        let Some(s) = &self.scene else {
            return Ok(None);
        };
        let d = PyDict::new(py);
        d.set_item("name", &s.name)?;
        d.set_item("steps", s.steps)?;
        d.set_item("record_every", s.record_every)?;
        Ok(Some(d))
    }

    fn __repr__(&self) -> String {
        format!(
            "sprung.World({} particles, {} springs, integrator={}, dt={}, dtype={}{})",
            self.particle_count(),
            self.n_springs(),
            self.get_integrator(),
            self.get_dt(),
            dtype_name(self.dtype),
            if self.built() { "" } else { ", not built yet" }
        )
    }
}
