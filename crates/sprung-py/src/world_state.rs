//! A world's state and stepping: `x` (a read-only zero-copy view), `v` (a copy), the energy,
//! `step` and `run` with the GIL released, impulses, teleports, and the model's arrays.

use numpy::ndarray::{Array1, Array2, ArrayView2};
use numpy::{IntoPyArray, PyArray2, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use sprung::{Real, Vec3, World};

use crate::dispatch;
use crate::errors;
use crate::inner::{Checks, PyReal, flat, step_n, vec3s};
use crate::record::{Recorder, energy_dict};
use crate::world::PyWorld;

/// A read-only (N, 3) NumPy array over the positions of `w`, kept alive by `owner`.
fn view<'py, R: PyReal>(w: &World<R>, owner: &Bound<'py, PyWorld>) -> PyResult<Bound<'py, PyAny>> {
    let v = w.positions();
    let f = flat::<R>(v);
    // SAFETY: `f` is the engine's position buffer, 3·N contiguous values. The array keeps
    // `owner` (the Python World) alive, so the buffer outlives it: the engine world is never
    // replaced once built, and `World` only ever writes positions in place (it never
    // reallocates `state.x`; the zero-copy test checks the pointer stays the same).
    let a = unsafe { ArrayView2::from_shape_ptr((v.len(), 3), f.as_ptr()) };
    let arr = unsafe { PyArray2::<R>::borrow_from_array(&a, owner.clone().into_any()) };
    arr.call_method1("setflags", (false,))?;
    Ok(arr.into_any())
}

/// An owned (N, 3) array of the whole-step velocities of `w`.
fn velocities<'py, R: PyReal>(py: Python<'py>, w: &mut World<R>) -> Bound<'py, PyAny> {
    let v = w.velocities();
    let a = Array2::from_shape_vec((v.len(), 3), flat::<R>(&v).to_vec()).unwrap_or_default();
    a.into_pyarray(py).into_any()
}

/// Vectors for `_w` from an (N, 3) array of its dtype, with N the particle count.
fn input<R: PyReal>(
    _w: &World<R>,
    a: &Bound<'_, PyAny>,
    n: usize,
    what: &str,
) -> PyResult<Vec<Vec3<R>>> {
    let arr: PyReadonlyArray2<R> = a.extract().map_err(|_| {
        PyTypeError::new_err(format!(
            "{what}: expected a {} array of shape ({n}, 3)",
            R::DTYPE
        ))
    })?;
    if arr.shape() != [n, 3] {
        return Err(PyValueError::new_err(format!(
            "{what}: expected shape ({n}, 3) (one row per particle), got {:?}",
            arr.shape()
        )));
    }
    let values: Vec<R> = arr.as_array().iter().copied().collect();
    if let Some(i) = values.iter().position(|c| !c.is_finite()) {
        return Err(PyValueError::new_err(format!(
            "{what}: row {} is not finite",
            i / 3
        )));
    }
    Ok(vec3s(&values))
}

fn column<'py, R: PyReal>(py: Python<'py>, v: &[R]) -> Bound<'py, PyAny> {
    Array1::from_vec(v.iter().map(|x| x.as_f64()).collect())
        .into_pyarray(py)
        .into_any()
}

fn spring_dict<'py, R: PyReal>(py: Python<'py>, w: &World<R>) -> PyResult<Bound<'py, PyDict>> {
    let s = &w.model().springs;
    let d = PyDict::new(py);
    let ab: Vec<i64> =
        s.a.iter()
            .zip(&s.b)
            .flat_map(|(&a, &b)| [a as i64, b as i64])
            .collect();
    let pairs = Array2::from_shape_vec((s.len(), 2), ab).unwrap_or_default();
    d.set_item("pairs", pairs.into_pyarray(py))?;
    d.set_item("rest_length", column(py, &s.rest_length))?;
    d.set_item("stiffness", column(py, &s.stiffness))?;
    d.set_item("damping", column(py, &s.damping))?;
    let fam: Vec<&str> = s.family.iter().map(|f| f.name()).collect();
    d.set_item("family", fam)?;
    Ok(d)
}

#[pymethods]
impl PyWorld {
    /// Positions (N, 3), metres: a read-only view of the engine's own buffer (no copy). Its
    /// `base` is this World; it shows the state after every later step as long as the world
    /// lives (the particle count never changes once built). Copy it (`w.x.copy()`) to keep
    /// a snapshot; change positions with `set_x` or `teleport`. Read from another thread while
    /// this world steps, it shows values in the middle of a step.
    #[getter]
    fn x<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyAny>> {
        let mut this = slf.try_borrow_mut()?;
        let inner = this.ensure_built()?;
        dispatch!(inner, w => view(w, slf))
    }

    /// Whole-step velocities (N, 3), m/s, whatever the integrator stores: a new array (a copy;
    /// leapfrog and verlet do not store whole-step velocities, so no view could be right).
    #[getter]
    fn v<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let inner = self.ensure_built()?;
        Ok(dispatch!(inner, w => velocities(py, w)))
    }

    /// Simulated time, seconds.
    #[getter]
    fn t(&mut self) -> PyResult<f64> {
        let inner = self.ensure_built()?;
        Ok(dispatch!(inner, w => w.time()))
    }

    /// Steps taken.
    #[getter]
    fn steps(&mut self) -> PyResult<u64> {
        let inner = self.ensure_built()?;
        Ok(dispatch!(inner, w => w.steps()))
    }

    /// Force evaluations so far.
    #[getter]
    fn evaluations(&mut self) -> PyResult<u64> {
        let inner = self.ensure_built()?;
        Ok(dispatch!(inner, w => w.evaluations()))
    }

    /// Advances `steps` fixed steps with the GIL released (other Python threads run).
    /// Ctrl-C stops it between two steps (KeyboardInterrupt); a blow-up raises
    /// `InstabilityError` naming the step and the particle.
    #[pyo3(signature = (steps=1))]
    fn step(&mut self, py: Python<'_>, steps: u64) -> PyResult<()> {
        let callbacks = self.callbacks.clone();
        let inner = self.ensure_built()?;
        let r = dispatch!(inner, w => py.detach(|| step_n(w, steps, &mut Checks::new(&callbacks, true))));
        r.map_err(|e| errors::step(e, None))
    }

    /// Runs `steps` steps recording frame 0, every `record_every` steps and the last; returns
    /// (recording dict, exception or None). The GIL is released while it runs.
    fn _run<'py>(
        &mut self,
        py: Python<'py>,
        steps: u64,
        record_every: u64,
    ) -> PyResult<(Bound<'py, PyDict>, Option<Bound<'py, PyAny>>)> {
        if record_every == 0 {
            return Err(PyValueError::new_err("record_every: must be at least 1"));
        }
        let callbacks = self.callbacks.clone();
        let inner = self.ensure_built()?;
        dispatch!(inner, w => {
            let (rec, err) = py.detach(|| {
                let mut checks = Checks::new(&callbacks, true);
                Recorder::start(w, steps, record_every).run(w, &mut checks)
            });
            let err = err.map(|e| errors::step(e, None).into_value(py).into_bound(py).into_any());
            Ok((rec.to_py(py)?, err))
        })
    }

    /// The energy now, joules: kinetic, each potential term, total, dissipated, injected and
    /// balance (total + dissipated − injected, constant for an exact integration).
    fn energy<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let inner = self.ensure_built()?;
        let r = dispatch!(inner, w => w.energy());
        energy_dict(py, &r)
    }

    /// Replaces all positions (N, 3 array of the world's dtype), keeping whole-step velocities.
    fn _set_x(&mut self, x: &Bound<'_, PyAny>) -> PyResult<()> {
        let n = self.particle_count();
        let inner = self.ensure_built()?;
        dispatch!(inner, w => {
            let x = input(w, x, n, "set_x")?;
            w.set_positions(&x).map_err(errors::core)
        })
    }

    /// Replaces all whole-step velocities (pinned particles keep zero).
    fn _set_v(&mut self, v: &Bound<'_, PyAny>) -> PyResult<()> {
        let n = self.particle_count();
        let inner = self.ensure_built()?;
        dispatch!(inner, w => {
            let v = input(w, v, n, "set_v")?;
            w.set_velocities(&v).map_err(errors::core)
        })
    }

    /// Applies an impulse J (N·s) to particle `i` now: v += J/m (a pinned particle stays).
    fn apply_impulse(&mut self, i: usize, impulse: [f64; 3]) -> PyResult<()> {
        let inner = self.ensure_built()?;
        dispatch!(inner, w => w.apply_impulse(i, impulse)).map_err(errors::core)
    }

    /// Moves particle `i` by `offset` metres now, keeping its velocity.
    fn teleport(&mut self, i: usize, offset: [f64; 3]) -> PyResult<()> {
        let inner = self.ensure_built()?;
        dispatch!(inner, w => w.teleport(i, offset)).map_err(errors::core)
    }

    /// Queues an impulse J (N·s) on particle `i` for the end of the next step.
    fn queue_impulse(&mut self, i: usize, impulse: [f64; 3]) -> PyResult<()> {
        let inner = self.ensure_built()?;
        dispatch!(inner, w => w.queue_impulse(i, impulse)).map_err(errors::core)
    }

    /// Queues a teleport of particle `i` by `offset` metres for the end of the next step.
    fn queue_teleport(&mut self, i: usize, offset: [f64; 3]) -> PyResult<()> {
        let inner = self.ensure_built()?;
        dispatch!(inner, w => w.queue_teleport(i, offset)).map_err(errors::core)
    }

    /// Reverses time: flips the whole-step velocities (physics.md §2).
    fn reverse(&mut self) -> PyResult<()> {
        let inner = self.ensure_built()?;
        dispatch!(inner, w => w.reverse());
        Ok(())
    }

    /// Masses (N,), kilograms (a copy).
    #[getter]
    fn mass<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let inner = self.ensure_built()?;
        Ok(dispatch!(inner, w => column(py, &w.model().mass)))
    }

    /// Radii (N,), metres (a copy).
    #[getter]
    fn radius<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let inner = self.ensure_built()?;
        Ok(dispatch!(inner, w => column(py, &w.model().radius)))
    }

    /// Charges (N,), coulombs (a copy).
    #[getter]
    fn charge<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let inner = self.ensure_built()?;
        Ok(dispatch!(inner, w => column(py, &w.model().charge)))
    }

    /// Whether each particle is pinned or kinematic now (inverse mass 0), (N,) bools.
    #[getter]
    fn pinned<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let inner = self.ensure_built()?;
        let p: Vec<bool> =
            dispatch!(inner, w => w.model().inv_mass.iter().map(|m| m.as_f64() == 0.0).collect());
        Ok(Array1::from_vec(p).into_pyarray(py).into_any())
    }

    /// The springs: `pairs` (M, 2), `rest_length`, `stiffness`, `damping` (M,) and `family`.
    #[getter]
    fn springs<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let inner = self.ensure_built()?;
        dispatch!(inner, w => spring_dict(py, w))
    }

    /// Triangles of cloths and meshes (T, 3) particle indices (drawing, wind).
    #[getter]
    fn triangles<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let inner = self.ensure_built()?;
        let t: Vec<i64> = dispatch!(inner, w => w.model().triangles.iter().flatten().map(|&i| i64::from(i)).collect());
        let a = Array2::from_shape_vec((t.len() / 3, 3), t).unwrap_or_default();
        Ok(a.into_pyarray(py).into_any())
    }

    /// Springs that broke so far, in order: dicts with `step`, `t`, `a`, `b`, `strain` and
    /// `index` (the spring's index just before it was removed).
    #[getter]
    fn broken_springs<'py>(&mut self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        let inner = self.ensure_built()?;
        let list: Vec<sprung::BrokenSpring> = dispatch!(inner, w => w.broken_springs().to_vec());
        list.into_iter()
            .map(|b| {
                let d = PyDict::new(py);
                d.set_item("step", b.step)?;
                d.set_item("t", b.t)?;
                d.set_item("a", b.a)?;
                d.set_item("b", b.b)?;
                d.set_item("strain", b.strain)?;
                d.set_item("index", b.index)?;
                Ok(d)
            })
            .collect()
    }

    /// Energy removed by contacts so far, joules.
    #[getter]
    fn contact_dissipated(&mut self) -> PyResult<f64> {
        let inner = self.ensure_built()?;
        Ok(dispatch!(inner, w => w.contact_dissipated()))
    }

    /// Whether anything puts energy in (control, external forces, events, moving colliders).
    #[getter]
    fn adds_energy(&mut self) -> PyResult<bool> {
        let inner = self.ensure_built()?;
        Ok(dispatch!(inner, w => w.adds_energy()))
    }
}
