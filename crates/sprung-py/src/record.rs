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

/// The frames a run of `steps` steps recording every `every` makes: frame 0, each
/// `every`-th step, and the last.
pub fn frames(steps: u64, every: u64) -> u64 {
    1 + steps.div_ceil(every.max(1))
}

/// Bytes that recording `frames` frames of `w` takes: t, x, v, the energy reports, and the
/// energy columns made of them at the end.
pub fn estimate<R: PyReal>(w: &mut World<R>, frames: u64) -> u128 {
    let n = w.model().particle_count() as u128;
    let e = w.energy();
    let terms: u128 = e
        .potential
        .iter()
        .map(|(name, _)| (std::mem::size_of::<(String, f64)>() + name.len()) as u128)
        .sum();
    let columns = (e.potential.len() + 5) as u128 * 8;
    let per_frame = 8
        + 2 * 3 * n * std::mem::size_of::<R>() as u128
        + std::mem::size_of::<EnergyReport>() as u128
        + terms
        + columns;
    u128::from(frames) * per_frame
}

/// The memory available now, bytes (Linux: MemAvailable of /proc/meminfo), if known.
pub fn available_memory() -> Option<u128> {
    let info = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = info.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kb: u128 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

/// Refuses a recording of `bytes` (of `frames` frames of `what`) that the memory available
/// cannot hold.
pub fn check_memory(bytes: u128, frames: u64, what: &str) -> Result<(), StepError> {
    let Some(avail) = available_memory() else {
        return Ok(());
    };
    if bytes <= avail {
        return Ok(());
    }
    let gb = |b: u128| b as f64 / 1e9;
    Err(StepError::Memory(format!(
        "run: recording {frames} frames of {what} needs about {:.1} GB ({bytes} bytes), more \
         than the {:.1} GB of memory available; record fewer frames (a larger record_every) or \
         run in pieces (several run or step calls)",
        gb(bytes),
        gb(avail)
    )))
}

/// `Vec::with_capacity(n)`, or a `MemoryError` instead of an abort.
fn reserve<T>(n: u128) -> Result<Vec<T>, StepError> {
    let mut v = Vec::new();
    let n = usize::try_from(n)
        .map_err(|_| StepError::Memory(format!("run: {n} values do not fit in memory")))?;
    v.try_reserve_exact(n).map_err(|e| {
        StepError::Memory(format!(
            "run: cannot allocate the recording ({n} values of {} bytes): {e}",
            std::mem::size_of::<T>()
        ))
    })?;
    Ok(v)
}

impl<R: PyReal> Recorder<R> {
    /// Starts a run of `steps` steps of `w`, recording frame 0; refuses (`StepError::Memory`,
    /// before allocating) a recording the memory available cannot hold.
    pub fn start(w: &mut World<R>, steps: u64, every: u64) -> Result<Self, StepError> {
        let n = w.model().particle_count();
        let frames = frames(steps, every);
        let what = format!("{n} particles");
        check_memory(estimate(w, frames), frames, &what)?;
        let values = u128::from(frames) * 3 * n as u128;
        let mut r = Self {
            rec: Recording {
                t: reserve(u128::from(frames))?,
                x: reserve(values)?,
                v: reserve(values)?,
                n,
                energy: reserve(u128::from(frames))?,
            },
            done: 0,
            steps,
            every: every.max(1),
        };
        r.record(w);
        Ok(r)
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
