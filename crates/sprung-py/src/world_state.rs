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
use crate::inner::{Checks, Dtype, PyReal, flat, step_n, vec3s};
use crate::live::StopToken;
use crate::record::{AnyRecording, Recorder, energy_dict};
use crate::world::{PyWorld, Stage, busy};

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

/// An (N, 3) array of the world's dtype from flat f64 positions (a copy between two steps).
fn snapshot(py: Python<'_>, flat: Vec<f64>, dtype: Dtype) -> Bound<'_, PyAny> {
    let n = flat.len() / 3;
    match dtype {
        Dtype::F64 => Array2::from_shape_vec((n, 3), flat)
            .unwrap_or_default()
            .into_pyarray(py)
            .into_any(),
        Dtype::F32 => Array2::from_shape_vec((n, 3), flat.iter().map(|&c| c as f32).collect())
            .unwrap_or_default()
            .into_pyarray(py)
            .into_any(),
    }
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
    let ids: Vec<i64> = (0..s.len()).map(|k| i64::from(s.id(k))).collect();
    d.set_item("id", Array1::from(ids).into_pyarray(py))?;
    Ok(d)
}

#[pymethods]
impl PyWorld {
    /// Positions (N, 3), metres: a read-only view of the engine's own buffer (no copy). Its
    /// `base` is this World; it shows the state after every later step as long as the world
    /// lives (the particle count never changes once built). Copy it (`w.x.copy()`) to keep
    /// a snapshot; change positions with `set_x` or `teleport`. A view taken before a `step`
    /// and read from another thread during it shows values in the middle of a step; `x` read
    /// from another thread while `step` or `run` is stepping is instead a copy of the
    /// positions between two steps (the reader waits for the step under way to end).
    #[getter]
    fn x<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyAny>> {
        loop {
            let mut this = slf.try_borrow_mut().map_err(|_| busy())?;
            let live = match &mut this.stage {
                Stage::Stepping(s) => s.live.clone(),
                _ => {
                    let inner = this.ensure_built()?;
                    return dispatch!(inner, w => view(w, slf));
                }
            };
            let dtype = this.dtype;
            drop(this);
            if live.is_stepping_thread() || crate::callback::in_callback() {
                return Err(busy());
            }
            let py = slf.py();
            if let Some(flat) = py.detach(|| live.positions()) {
                return Ok(snapshot(py, flat, dtype));
            }
            // The stepping call returned before the next step: read the world itself.
        }
    }

    /// Whole-step velocities (N, 3), m/s, whatever the integrator stores: a new array (a copy;
    /// leapfrog and verlet do not store whole-step velocities, so no view could be right).
    #[getter]
    fn v<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let inner = self.ensure_built()?;
        Ok(dispatch!(inner, w => velocities(py, w)))
    }

    /// Simulated time, seconds (while another thread steps the world: after the last step
    /// completed).
    #[getter]
    fn t(slf: &Bound<'_, Self>) -> PyResult<f64> {
        let mut this = slf.try_borrow_mut().map_err(|_| busy())?;
        if let Stage::Stepping(s) = &this.stage {
            return Ok(s.live.time());
        }
        let inner = this.ensure_built()?;
        Ok(dispatch!(inner, w => w.time()))
    }

    /// Steps taken (while another thread steps the world: those completed).
    #[getter]
    fn steps(slf: &Bound<'_, Self>) -> PyResult<u64> {
        let mut this = slf.try_borrow_mut().map_err(|_| busy())?;
        if let Stage::Stepping(s) = &this.stage {
            return Ok(s.live.steps());
        }
        let inner = this.ensure_built()?;
        Ok(dispatch!(inner, w => w.steps()))
    }

    /// Force evaluations so far.
    #[getter]
    fn evaluations(&mut self) -> PyResult<u64> {
        let inner = self.ensure_built()?;
        Ok(dispatch!(inner, w => w.evaluations()))
    }

    /// Advances `steps` fixed steps with the GIL released (other Python threads run, and may
    /// read `x`, `t` and `steps` meanwhile). Ctrl-C, or `stop` (a `StopToken`) set from
    /// another thread, stops it between two steps (KeyboardInterrupt); a blow-up raises
    /// `InstabilityError` naming the step and the particle.
    #[pyo3(signature = (steps=1, stop=None))]
    fn step(slf: &Bound<'_, Self>, steps: u64, stop: Option<PyRef<'_, StopToken>>) -> PyResult<()> {
        let py = slf.py();
        let stop = stop.map(|s| s.flag.clone());
        let (mut inner, callbacks, live) = Self::take(slf)?;
        let r = dispatch!(&mut inner, w => py.detach(|| {
            let mut checks = Checks::new(&callbacks, true)
                .with_stop(stop)
                .with_live(Some(live.clone()));
            step_n(w, steps, &mut checks)
        }));
        Self::put_back(slf, inner, &live);
        r.map_err(|e| errors::step(e, None))
    }

    /// Runs `steps` steps recording frame 0, every `record_every` steps and the last; returns
    /// (recording dict, exception or None). The GIL is released while it runs. A recording
    /// larger than the memory available raises `MemoryError` before anything is allocated.
    #[pyo3(signature = (steps, record_every, stop=None))]
    fn _run<'py>(
        slf: &Bound<'py, Self>,
        steps: u64,
        record_every: u64,
        stop: Option<PyRef<'_, StopToken>>,
    ) -> PyResult<(Bound<'py, PyDict>, Option<Bound<'py, PyAny>>)> {
        let py = slf.py();
        if record_every == 0 {
            return Err(PyValueError::new_err("record_every: must be at least 1"));
        }
        let stop = stop.map(|s| s.flag.clone());
        let (mut inner, callbacks, live) = Self::take(slf)?;
        let out = dispatch!(&mut inner, w => {
            let r = py.detach(|| {
                let mut checks = Checks::new(&callbacks, true)
                    .with_stop(stop)
                    .with_live(Some(live.clone()));
                Recorder::start(w, steps, record_every).map(|r| r.run(w, &mut checks))
            });
            r.map(|(rec, err)| (AnyRecording::from(rec), err))
        });
        Self::put_back(slf, inner, &live);
        let (rec, err) = out.map_err(|e| errors::step(e, None))?;
        let err = err.map(|e| {
            errors::step(e, None)
                .into_value(py)
                .into_bound(py)
                .into_any()
        });
        Ok((rec.to_py(py)?, err))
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

    /// The springs: `pairs` (M, 2), `rest_length`, `stiffness`, `damping` (M,), `family` and
    /// `id` (M,), each spring's stable id: its index when the world was built, kept when
    /// springs break (the ids of broken springs are never reused).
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

    /// Springs that broke so far, in order: dicts with `step`, `t`, `a`, `b`, `strain`,
    /// `index` (the spring's index just before it was removed) and `id` (its stable id: its
    /// index when the world was built, as `springs["id"]` gives for the springs that remain).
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
                d.set_item("id", b.id)?;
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
