//! The game loop (`advance_frame`, interpolated positions) and what a world holds: its forces,
//! damping, colliders, particle collisions and attachments.

use numpy::IntoPyArray;
use numpy::ndarray::Array2;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use sprung::{FixedStepLoop, VelocityDamping, World};

use crate::dispatch;
use crate::errors;
use crate::inner::{PyReal, flat};
use crate::world::PyWorld;

/// Positions between the last two states of `w`, as a new (N, 3) array.
fn between<'py, R: PyReal>(py: Python<'py>, w: &World<R>, alpha: f64) -> Bound<'py, PyAny> {
    let mut out = Vec::new();
    w.interpolated_positions(alpha, &mut out);
    let a = Array2::from_shape_vec((out.len(), 3), flat::<R>(&out).to_vec()).unwrap_or_default();
    a.into_pyarray(py).into_any()
}

#[pymethods]
impl PyWorld {
    /// The game loop: takes one frame's duration (seconds) and runs the whole fixed steps it
    /// calls for (at most `max_steps_per_frame`; time beyond that is dropped, so one slow frame
    /// cannot slow the next). Returns `{"steps", "dropped", "alpha"}`: draw
    /// `interpolated_x(alpha)` for a smooth picture between the last two states. A negative
    /// or non-finite `frame_time` raises ValueError.
    #[pyo3(signature = (frame_time, max_steps_per_frame=8))]
    fn advance_frame<'py>(
        &mut self,
        py: Python<'py>,
        frame_time: f64,
        max_steps_per_frame: u32,
    ) -> PyResult<Bound<'py, PyDict>> {
        let dt = self.get_dt();
        let mut lp = match self.frame_loop.take() {
            Some(l) if l.dt == dt && l.max_steps_per_frame == max_steps_per_frame => l,
            _ => FixedStepLoop::new(dt, max_steps_per_frame).map_err(errors::core)?,
        };
        let result = match self.ensure_built() {
            Ok(inner) => {
                dispatch!(inner, w => w.advance_frame(&mut lp, frame_time)).map_err(errors::core)
            }
            Err(e) => Err(e),
        };
        self.frame_loop = Some(lp);
        let f = result?;
        let d = PyDict::new(py);
        d.set_item("steps", f.steps)?;
        d.set_item("dropped", f.dropped)?;
        d.set_item("alpha", f.alpha)?;
        Ok(d)
    }

    /// Positions between the state before the last step of the last frame and now,
    /// x_before + alpha·(x − x_before), as a new (N, 3) array (for drawing).
    fn interpolated_x<'py>(&mut self, py: Python<'py>, alpha: f64) -> PyResult<Bound<'py, PyAny>> {
        if !alpha.is_finite() {
            return Err(PyValueError::new_err(format!(
                "alpha: must be finite, got {alpha}"
            )));
        }
        let inner = self.ensure_built()?;
        Ok(dispatch!(inner, w => between(py, w, alpha)))
    }

    /// The names of the forces, in the order they act (springs first, control forces last).
    #[getter]
    fn forces(&mut self) -> PyResult<Vec<String>> {
        let inner = self.ensure_built()?;
        Ok(dispatch!(inner, w => {
            let mut names: Vec<String> = w.forces().iter().map(|f| f.name().to_string()).collect();
            names.extend(w.forces().control().iter().map(|_| "control".to_string()));
            names
        }))
    }

    /// Velocity damping: `{"model": "exact" | "linear", "drag": per second}`, or None.
    #[getter]
    fn damping<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        let d = match &self.stage {
            crate::world::Stage::Building(p) => p.damping,
            crate::world::Stage::Built(inner) => dispatch!(inner, w => w.damping()),
            crate::world::Stage::Stepping(s) => s.damping,
        };
        let (model, drag) = match d {
            VelocityDamping::None => return Ok(None),
            VelocityDamping::Exact(c) => ("exact", c),
            VelocityDamping::Linear(c) => ("linear", c),
        };
        let out = PyDict::new(py);
        out.set_item("model", model)?;
        out.set_item("drag", drag)?;
        Ok(Some(out))
    }

    /// The colliders, in the order they are resolved: dicts with `name` and `type`.
    #[getter]
    fn colliders<'py>(&mut self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        let inner = self.ensure_built()?;
        let list: Vec<(String, &'static str, bool)> = dispatch!(inner, w => w
            .colliders()
            .iter()
            .map(|c| (c.name.clone(), c.shape.type_name(), c.is_moving()))
            .collect());
        list.into_iter()
            .map(|(name, ty, moving)| {
                let d = PyDict::new(py);
                d.set_item("name", name)?;
                d.set_item("type", ty)?;
                d.set_item("moving", moving)?;
                Ok(d)
            })
            .collect()
    }

    /// Particle–particle collisions: `{"thickness", "iterations", "restitution"}`, or None.
    #[getter]
    fn collisions<'py>(&mut self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        let inner = self.ensure_built()?;
        let Some(c) = dispatch!(inner, w => w.particle_collisions().copied()) else {
            return Ok(None);
        };
        let d = PyDict::new(py);
        d.set_item("thickness", c.thickness)?;
        d.set_item("iterations", c.iterations)?;
        d.set_item("restitution", c.material.restitution)?;
        Ok(Some(d))
    }

    /// The attachments: dicts with `particle`, `type` ("point", "particle", "path"),
    /// `release` (seconds or None) and `active` (whether it still holds).
    #[getter]
    fn attachments<'py>(&mut self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        let inner = self.ensure_built()?;
        let list: Vec<(usize, &'static str, Option<f64>, bool)> = dispatch!(inner, w => w
            .attachments()
            .map(|(a, active)| (a.particle, a.type_name(), a.release, active))
            .collect());
        list.into_iter()
            .map(|(particle, ty, release, active)| {
                let d = PyDict::new(py);
                d.set_item("particle", particle)?;
                d.set_item("type", ty)?;
                d.set_item("release", release)?;
                d.set_item("active", active)?;
                Ok(d)
            })
            .collect()
    }
}
