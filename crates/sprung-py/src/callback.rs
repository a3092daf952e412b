//! A control force written in Python: `fn(t, x, v) -> forces` with `x`, `v` and the result
//! NumPy arrays of shape (N, 3). The slow path: each call takes the GIL.
//!
//! The engine asks for forces at every force evaluation of the integrator (once per step for
//! most; rk4 four times) and, with energy tracking on, for the power put in at the end of each
//! step. The result is kept for the (t, x, v) it was computed at, so the same state is never
//! asked twice. An exception in the function stops the step loop and is re-raised; the force
//! is zero for the rest of that step.

use std::sync::{Arc, Mutex, MutexGuard};

use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use sprung::forces::{Force, ForceContext};
use sprung::{Vec3, Vector3};

use crate::inner::{PyReal, flat, vec3s};

/// The Python function and the first error it raised, shared by the force and the world.
pub struct CallbackState {
    func: Py<PyAny>,
    error: Mutex<Option<PyErr>>,
}

impl CallbackState {
    /// State for the function `func`.
    pub fn new(func: Py<PyAny>) -> Arc<Self> {
        Arc::new(Self {
            func,
            error: Mutex::new(None),
        })
    }

    /// The error the function raised since the last call, if any.
    pub fn take_error(&self) -> Option<PyErr> {
        lock(&self.error).take()
    }

    fn has_error(&self) -> bool {
        lock(&self.error).is_some()
    }

    fn set_error(&self, e: PyErr) {
        let mut slot = lock(&self.error);
        if slot.is_none() {
            *slot = Some(e);
        }
    }
}

/// Locks a mutex, ignoring poisoning (the data stays usable: it is replaced whole).
fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(std::sync::PoisonError::into_inner)
}

/// The last forces computed, and the state they were computed at.
struct Cache<R: PyReal> {
    valid: bool,
    t: f64,
    x: Vec<Vec3<R>>,
    v: Vec<Vec3<R>>,
    f: Vec<Vec3<R>>,
}

/// The engine force of a Python function (see the module documentation).
pub struct CallbackForce<R: PyReal> {
    state: Arc<CallbackState>,
    cache: Mutex<Cache<R>>,
}

impl<R: PyReal> CallbackForce<R> {
    /// The force of the function in `state`.
    pub fn new(state: Arc<CallbackState>) -> Self {
        Self {
            state,
            cache: Mutex::new(Cache {
                valid: false,
                t: 0.0,
                x: Vec::new(),
                v: Vec::new(),
                f: Vec::new(),
            }),
        }
    }

    /// The forces at `ctx`, from the cache or from a call.
    fn forces(&self, ctx: &ForceContext<R>) -> MutexGuard<'_, Cache<R>> {
        let mut c = lock(&self.cache);
        if c.valid && c.t == ctx.t && c.x == ctx.x && c.v == ctx.v {
            return c;
        }
        c.valid = false;
        let n = ctx.x.len();
        if !self.state.has_error() {
            match Python::attach(|py| {
                let _inside = InCallback::enter();
                call::<R>(py, &self.state.func, ctx)
            }) {
                Ok(f) => {
                    c.f = f;
                    c.t = ctx.t;
                    c.x.clear();
                    c.x.extend_from_slice(ctx.x);
                    c.v.clear();
                    c.v.extend_from_slice(ctx.v);
                    c.valid = true;
                    return c;
                }
                Err(e) => self.state.set_error(e),
            }
        }
        c.f.clear();
        c.f.resize(n, Vec3::<R>::ZERO);
        c
    }
}

thread_local! {
    /// How many callback forces this thread is inside (a callback may not use its World).
    static DEPTH: std::cell::Cell<u32> = const { std::cell::Cell::new(0) };
}

/// Marks the current thread as inside a callback force while it lives.
struct InCallback;

impl InCallback {
    fn enter() -> Self {
        DEPTH.with(|d| d.set(d.get() + 1));
        InCallback
    }
}

impl Drop for InCallback {
    fn drop(&mut self) {
        DEPTH.with(|d| d.set(d.get().saturating_sub(1)));
    }
}

/// Whether the current thread is running a callback force.
pub fn in_callback() -> bool {
    DEPTH.with(|d| d.get() > 0)
}

/// Calls `func(t, x, v)` and checks that it returned finite forces of shape (N, 3).
fn call<R: PyReal>(
    py: Python<'_>,
    func: &Py<PyAny>,
    ctx: &ForceContext<R>,
) -> PyResult<Vec<Vec3<R>>> {
    let n = ctx.x.len();
    let array = |v: &[Vec3<R>]| -> PyResult<Bound<'_, numpy::PyArray2<R>>> {
        let a = Array2::from_shape_vec((n, 3), flat(v).to_vec())
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
        Ok(a.into_pyarray(py))
    };
    let (x, v) = (array(ctx.x)?, array(ctx.v)?);
    let out = func.bind(py).call1((ctx.t, x, v))?;
    let np = py.import("numpy")?;
    let expected = || {
        PyValueError::new_err(format!(
            "a callback force must return forces as an array of shape ({n}, 3) (newtons on each particle); got {}",
            describe(&out)
        ))
    };
    let arr = np
        .call_method1("asarray", (&out, R::DTYPE))
        .map_err(|_| expected())?;
    let arr: PyReadonlyArray2<R> = arr.extract().map_err(|_| expected())?;
    if arr.shape() != [n, 3] {
        return Err(expected());
    }
    let values: Vec<R> = arr.as_array().iter().copied().collect();
    if let Some(i) = values.iter().position(|c| !c.is_finite()) {
        return Err(PyValueError::new_err(format!(
            "a callback force returned a non-finite force on particle {} at t = {} s",
            i / 3,
            ctx.t
        )));
    }
    Ok(vec3s(&values))
}

/// `shape (2, 2)` for an array, else the type name.
fn describe(o: &Bound<'_, PyAny>) -> String {
    if let Ok(s) = o.getattr("shape").and_then(|shape| shape.str()) {
        return format!("shape {s}");
    }
    o.get_type()
        .name()
        .map_or_else(|_| "an object".to_string(), |n| format!("a {n}"))
}

impl<R: PyReal> Force<R> for CallbackForce<R> {
    fn name(&self) -> &str {
        "callback"
    }

    fn accumulate(&mut self, ctx: &ForceContext<R>, f: &mut [Vec3<R>]) {
        let c = self.forces(ctx);
        for (fi, ci) in f.iter_mut().zip(&c.f) {
            *fi += *ci;
        }
    }

    fn input_power(&self, ctx: &ForceContext<R>) -> f64 {
        let c = self.forces(ctx);
        c.f.iter()
            .zip(ctx.v)
            .map(|(fi, vi)| fi.dot(*vi).as_f64())
            .sum()
    }

    fn is_external(&self) -> bool {
        true
    }

    fn as_any(&self) -> &dyn std::any::Any {
        self
    }
}
