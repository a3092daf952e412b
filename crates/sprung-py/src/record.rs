//! Recording a run: frame 0, every `record_every` steps, and the last step — the frames
//! `sprung run` writes to trajectory.npz — with the energy of each frame.

use numpy::IntoPyArray;
use numpy::ndarray::{Array1, Array3};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use sprung::{EnergyReport, World};

use crate::errors::StepError;
use crate::inner::{Checks, PyReal, flat, step_n};

/// What a run recorded, in the world's precision.
pub struct Recording<R: PyReal> {
    /// Time of each frame, seconds.
    t: Vec<f64>,
    /// Positions, frames × particles × 3.
    x: Vec<R>,
    /// Whole-step velocities, frames × particles × 3.
    v: Vec<R>,
    /// Particles.
    n: usize,
    /// Energy of each frame.
    energy: Vec<EnergyReport>,
}

/// A recording in either precision.
pub enum AnyRecording {
    /// From a `World<f32>`.
    F32(Recording<f32>),
    /// From a `World<f64>`.
    F64(Recording<f64>),
}

/// A run in progress: `steps` steps, a frame every `every`.
pub struct Recorder<R: PyReal> {
    /// What was recorded so far.
    pub rec: Recording<R>,
    done: u64,
    steps: u64,
    every: u64,
}

impl<R: PyReal> Recorder<R> {
    /// Starts a run of `steps` steps of `w`, recording frame 0.
    pub fn start(w: &mut World<R>, steps: u64, every: u64) -> Self {
        let n = w.model().particle_count();
        let frames = (steps / every.max(1) + 2).min(1 << 20) as usize;
        let mut r = Self {
            rec: Recording {
                t: Vec::with_capacity(frames),
                x: Vec::with_capacity(frames.saturating_mul(3 * n).min(1 << 26)),
                v: Vec::with_capacity(frames.saturating_mul(3 * n).min(1 << 26)),
                n,
                energy: Vec::with_capacity(frames),
            },
            done: 0,
            steps,
            every: every.max(1),
        };
        r.record(w);
        r
    }

    /// Whether every step has been run.
    pub fn finished(&self) -> bool {
        self.done >= self.steps
    }

    /// Steps to the next frame.
    pub fn next_chunk(&self) -> u64 {
        (self.every - self.done % self.every).min(self.steps - self.done)
    }

    /// Runs the steps to the next frame and records it.
    pub fn advance(&mut self, w: &mut World<R>, checks: &mut Checks) -> Result<(), StepError> {
        let k = self.next_chunk();
        step_n(w, k, checks)?;
        self.done += k;
        self.record(w);
        Ok(())
    }

    /// Runs to the end (or the first error).
    pub fn run(
        mut self,
        w: &mut World<R>,
        checks: &mut Checks,
    ) -> (Recording<R>, Option<StepError>) {
        while !self.finished() {
            if let Err(e) = self.advance(w, checks) {
                return (self.rec, Some(e));
            }
        }
        (self.rec, None)
    }

    fn record(&mut self, w: &mut World<R>) {
        let r = &mut self.rec;
        r.t.push(w.time());
        r.x.extend_from_slice(flat(w.positions()));
        r.v.extend_from_slice(flat(&w.velocities()));
        r.energy.push(w.energy());
    }
}

/// The energy reports as named columns: kinetic, each potential term (in the order met),
/// total, dissipated, injected, balance.
pub fn energy_columns(rows: &[EnergyReport]) -> Vec<(String, Vec<f64>)> {
    let mut names: Vec<String> = Vec::new();
    for r in rows {
        for (n, _) in &r.potential {
            if !names.contains(n) {
                names.push(n.clone());
            }
        }
    }
    let mut cols = vec![(
        "kinetic".to_string(),
        rows.iter().map(|r| r.kinetic).collect(),
    )];
    for n in names {
        let c = rows
            .iter()
            .map(|r| r.potential_term(&n).unwrap_or(f64::NAN))
            .collect();
        cols.push((n, c));
    }
    cols.push(("total".into(), rows.iter().map(|r| r.total).collect()));
    cols.push((
        "dissipated".into(),
        rows.iter().map(|r| r.dissipated).collect(),
    ));
    cols.push(("injected".into(), rows.iter().map(|r| r.injected).collect()));
    cols.push((
        "balance".into(),
        rows.iter().map(EnergyReport::balance).collect(),
    ));
    cols
}

/// One energy report as a dict (`World.energy()`).
pub fn energy_dict<'py>(py: Python<'py>, r: &EnergyReport) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (name, col) in energy_columns(std::slice::from_ref(r)) {
        d.set_item(name, col[0])?;
    }
    Ok(d)
}

impl<R: PyReal> Recording<R> {
    /// `{"t": (F,), "x": (F, N, 3), "v": (F, N, 3), "energy": {name: (F,)}}`.
    pub fn to_py<'py>(self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let f = self.t.len();
        let shape = (f, self.n, 3);
        let err = |e: numpy::ndarray::ShapeError| PyValueError::new_err(e.to_string());
        let d = PyDict::new(py);
        let energy = PyDict::new(py);
        for (name, col) in energy_columns(&self.energy) {
            energy.set_item(name, Array1::from_vec(col).into_pyarray(py))?;
        }
        d.set_item("t", Array1::from_vec(self.t).into_pyarray(py))?;
        d.set_item(
            "x",
            Array3::from_shape_vec(shape, self.x)
                .map_err(err)?
                .into_pyarray(py),
        )?;
        d.set_item(
            "v",
            Array3::from_shape_vec(shape, self.v)
                .map_err(err)?
                .into_pyarray(py),
        )?;
        d.set_item("energy", energy)?;
        Ok(d)
    }
}

impl AnyRecording {
    /// As [`Recording::to_py`].
    pub fn to_py<'py>(self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        match self {
            AnyRecording::F32(r) => r.to_py(py),
            AnyRecording::F64(r) => r.to_py(py),
        }
    }
}

impl From<Recording<f32>> for AnyRecording {
    fn from(r: Recording<f32>) -> Self {
        AnyRecording::F32(r)
    }
}

impl From<Recording<f64>> for AnyRecording {
    fn from(r: Recording<f64>) -> Self {
        AnyRecording::F64(r)
    }
}
