//! The static solver and the integrator lab from Python: `World._solve` (sprung::statics
//! through sprung_scene::solve, the table `sprung solve` prints) and `World._lab`
//! (sprung_scene::lab, the table `sprung lab` prints). The package's `sprung.solve` and
//! `sprung.lab` (python/sprung/_lab.py) wrap them.

use numpy::IntoPyArray;
use numpy::ndarray::Array2;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use sprung::statics::{StaticResult, StaticSettings};
use sprung_scene::Scene;
use sprung_scene::lab::{LabReport, LabSettings, default_integrators, parse_integrators, run_lab};
use sprung_scene::solve::{parse_methods, solve_world};

use crate::dispatch;
use crate::world::PyWorld;

fn row<'py>(py: Python<'py>, r: &StaticResult) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("method", r.method.name())?;
    d.set_item("converged", r.converged)?;
    d.set_item("iterations", r.iterations)?;
    d.set_item("linear_iterations", r.linear_iterations)?;
    d.set_item("residual", r.residual)?;
    d.set_item("residual_particle", r.residual_particle)?;
    d.set_item("frictionless_residual", r.frictionless_residual)?;
    d.set_item("potential_energy", r.potential_energy)?;
    d.set_item("dt", r.dt)?;
    d.set_item("wall_seconds", r.wall_seconds)?;
    let flat: Vec<f64> = r.positions.iter().flatten().copied().collect();
    let x = Array2::from_shape_vec((r.positions.len(), 3), flat)
        .map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    d.set_item("positions", x.into_pyarray(py))?;
    Ok(d)
}

fn nan_to_none(x: f64) -> Option<f64> {
    x.is_finite().then_some(x)
}

fn lab_rows<'py>(py: Python<'py>, r: &LabReport) -> PyResult<Bound<'py, PyList>> {
    let list = PyList::empty(py);
    for row in &r.rows {
        let d = PyDict::new(py);
        d.set_item("integrator", row.integrator.name())?;
        d.set_item("expected_order", row.expected_order)?;
        d.set_item("observed_order", nan_to_none(row.observed_order))?;
        let errors: Vec<(f64, Option<f64>)> = row
            .errors
            .iter()
            .map(|&(dt, e)| (dt, nan_to_none(e)))
            .collect();
        d.set_item("errors", errors)?;
        d.set_item(
            "energy_drift_per_second",
            nan_to_none(row.energy_drift_per_second),
        )?;
        d.set_item("reversibility_error", nan_to_none(row.reversibility_error))?;
        d.set_item("reversal_steps", row.reversal_steps)?;
        d.set_item("stable_dt", row.stable_dt)?;
        d.set_item("predicted_dt", row.predicted_dt)?;
        d.set_item("note", row.note.clone())?;
        list.append(d)?;
    }
    Ok(list)
}

#[pymethods]
impl PyWorld {
    /// Finds the rest state by `method` ("damped", "newton" or "both") to the residual `tol`
    /// (N); leaves the world there with zero velocities. Returns (rows, refused,
    /// max_difference, table, failure): the rows as dicts, [(method, reason)], the largest
    /// distance between two methods' rest states (m) or None, the printed table, and the
    /// message of the first method that did not converge, or None.
    #[pyo3(signature = (method, tol, max_iterations=None))]
    #[allow(clippy::type_complexity)]
    fn _solve<'py>(
        &mut self,
        py: Python<'py>,
        method: &str,
        tol: f64,
        max_iterations: Option<u64>,
    ) -> PyResult<(
        Bound<'py, PyList>,
        Vec<(String, String)>,
        Option<f64>,
        String,
        Option<String>,
    )> {
        let methods =
            parse_methods(method).map_err(|e| PyValueError::new_err(format!("method: {e}")))?;
        let settings = StaticSettings {
            tolerance: tol,
            max_iterations,
        };
        settings.validate().map_err(|e| {
            PyValueError::new_err(
                e.to_string()
                    .replace("solve tolerance", "tol")
                    .replace("solve max_iterations", "max_iterations"),
            )
        })?;
        let name = self
            .scene
            .as_ref()
            .map_or_else(|| "world".to_string(), |s| s.name.clone());
        let inner = self.ensure_built()?;
        let report = dispatch!(inner, w => solve_world(w, &name, &methods, &settings))
            .map_err(PyValueError::new_err)?;
        let rows = PyList::empty(py);
        for r in &report.rows {
            rows.append(row(py, r)?)?;
        }
        let refused = report
            .refused
            .iter()
            .map(|(m, why)| (m.name().to_string(), why.clone()))
            .collect();
        Ok((
            rows,
            refused,
            report.max_difference,
            report.table(),
            report.failure(),
        ))
    }

    /// The integrator lab on the scene this world was loaded from (f64, fresh worlds from
    /// the scene's text): (rows as dicts, the table `sprung lab` prints).
    #[pyo3(signature = (integrators=None, duration=None))]
    fn _lab<'py>(
        &mut self,
        py: Python<'py>,
        integrators: Option<Vec<String>>,
        duration: Option<f64>,
    ) -> PyResult<(Bound<'py, PyList>, String)> {
        let Some((origin, text)) = self.scene.as_ref().and_then(|s| s.text.clone()) else {
            return Err(PyValueError::new_err(
                "lab: this World was built in Python, not loaded from a scene, and the lab \
                 builds fresh worlds from a scene; pass a scene file, a sprung.Scene, or a \
                 World from sprung.load_scene",
            ));
        };
        let scene =
            Scene::from_str(&text, &origin).map_err(|e| PyValueError::new_err(e.to_string()))?;
        let integrators = match integrators {
            Some(names) => parse_integrators(&names.join(","))
                .map_err(|e| PyValueError::new_err(format!("integrators: {e}")))?,
            None => default_integrators(),
        };
        let settings = LabSettings {
            integrators,
            duration,
            ..LabSettings::default()
        };
        let report =
            run_lab(&scene, &settings, &mut |_, _, _| {}).map_err(PyValueError::new_err)?;
        Ok((lab_rows(py, &report)?, report.table()))
    }
}
