//! # sprung-py
//!
//! The Python bindings of sprung: the extension module `sprung._sprung` (PyO3 + NumPy) that
//! the pure-Python package in `python/sprung/` wraps. Built and installed with
//! `pip install ./crates/sprung-py` (maturin).
//!
//! - [`world::PyWorld`]: one simulation over `World<f32>` or `World<f64>`; its model is
//!   collected in a `ModelBuilder` and built at the first step or state access.
//! - [`batch::PyBatch`]: many worlds stepped in parallel.
//! - Bodies, forces, colliders and explosions are given as the tables of the scene format and
//!   parsed by `sprung_scene` itself ([`fragment`]), so Python follows the scene format.
//! - Every error is a Python exception ([`errors`]); nothing panics across the FFI boundary.

use pyo3::prelude::*;
use pyo3::types::PyDict;
use sprung::IntegratorKind;

pub mod batch;
pub mod callback;
pub mod convert;
pub mod errors;
pub mod forces;
pub mod fragment;
pub mod inner;
pub mod live;
pub mod ops;
pub mod pending;
pub mod record;
pub mod world;
pub mod world_control;
pub mod world_info;
pub mod world_model;
pub mod world_save;
pub mod world_solve;
pub mod world_state;
pub mod world_xpbd;

pub use forces::FORCE_TYPES;

/// Order, symplecticity and force evaluations per step of the integrator called `name`.
#[pyfunction]
fn integrator_info<'py>(py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyDict>> {
    let k = IntegratorKind::from_name(name).map_err(errors::core)?;
    let d = PyDict::new(py);
    d.set_item("name", k.name())?;
    d.set_item("order", k.order())?;
    d.set_item("symplectic", k.is_symplectic())?;
    d.set_item("evaluations_per_step", k.evaluations_per_step())?;
    Ok(d)
}

/// The extension module `sprung._sprung`.
#[pymodule]
fn _sprung(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add_class::<world::PyWorld>()?;
    m.add_class::<batch::PyBatch>()?;
    m.add_class::<live::StopToken>()?;
    m.add(
        "InstabilityError",
        py.get_type::<errors::InstabilityError>(),
    )?;
    m.add(
        "ModelFrozenError",
        py.get_type::<errors::ModelFrozenError>(),
    )?;
    m.add_function(wrap_pyfunction!(integrator_info, m)?)?;
    m.add("INTEGRATORS", IntegratorKind::names())?;
    m.add("FORCE_TYPES", FORCE_TYPES.to_vec())?;
    m.add("SCENE_FORCE_TYPES", sprung_scene::FORCE_TYPES.to_vec())?;
    m.add("COLLIDER_TYPES", sprung_scene::COLLIDER_TYPES.to_vec())?;
    m.add("ATTACHMENT_TYPES", sprung_scene::ATTACHMENT_TYPES.to_vec())?;
    m.add("SOFT_BODY_TYPES", sprung_scene::SOFT_BODY_TYPES.to_vec())?;
    m.add("EVENT_TYPES", sprung_scene::EVENT_TYPES.to_vec())?;
    m.add("PIN_SETS", sprung_scene::PIN_SETS.to_vec())?;
    m.add("LATTICE_FACES", sprung_scene::LATTICE_FACES.to_vec())?;
    m.add("DAMPING_MODELS", sprung::VelocityDamping::MODELS.to_vec())?;
    m.add("NBODY_METHODS", sprung::forces::NBodyMethod::NAMES.to_vec())?;
    m.add("DTYPES", inner::DTYPE_NAMES.to_vec())?;
    m.add("DEFAULT_RADIUS", sprung_scene::DEFAULT_RADIUS)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
