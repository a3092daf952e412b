//! `sprung.Batch`: many independent worlds stepped in parallel (rayon), with the GIL released.
//! Each world takes exactly the steps it would take alone, so the results are bit-identical to
//! stepping each world by itself.

use std::time::{Duration, Instant};

use numpy::IntoPyArray;
use numpy::ndarray::{Array1, Array3};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rayon::prelude::*;

use crate::callback::CallbackState;
use crate::dispatch;
use crate::errors::{self, StepError};
use crate::inner::{Checks, Dtype, Inner, flat, signals, step_n};
use crate::record::{self, AnyRecording, Recorder};
use crate::world::PyWorld;

/// Independent worlds stepped together in parallel.
#[pyclass(subclass, module = "sprung._sprung", name = "Batch")]
pub struct PyBatch {
    worlds: Vec<Py<PyWorld>>,
}

/// A recording dict and the exception that stopped the run, if any.
type RunResult<'py> = (Bound<'py, PyDict>, Option<Bound<'py, PyAny>>);

/// A world of the batch while it is borrowed: its engine world and callbacks.
type Part<'a> = (&'a mut Inner, Vec<std::sync::Arc<CallbackState>>);

/// How long a parallel round may run before Ctrl-C is looked at again.
const ROUND: Duration = Duration::from_millis(20);

impl PyBatch {
    /// Borrows every world (mutably) for one call.
    fn borrow<'py>(&self, py: Python<'py>) -> PyResult<Vec<PyRefMut<'py, PyWorld>>> {
        self.worlds
            .iter()
            .enumerate()
            .map(|(i, w)| {
                w.bind(py).try_borrow_mut().map_err(|_| {
                    PyValueError::new_err(format!(
                        "world {i} of the batch is in use (stepping in another thread?)"
                    ))
                })
            })
            .collect()
    }
}

/// The engine worlds (built now if need be) and their callbacks.
fn parts<'a>(guards: &'a mut [PyRefMut<'_, PyWorld>]) -> PyResult<Vec<Part<'a>>> {
    guards
        .iter_mut()
        .map(|g| {
            let cbs = g.callbacks.clone();
            Ok((g.ensure_built()?, cbs))
        })
        .collect()
}

/// The first error of a round, naming its world.
fn first_error(results: Vec<Result<(), StepError>>) -> PyResult<()> {
    for (i, r) in results.into_iter().enumerate() {
        r.map_err(|e| errors::step(e, Some(i)))?;
    }
    Ok(())
}

#[pymethods]
impl PyBatch {
    /// A batch of distinct `worlds` (`sprung.World`s; each may be built or not).
    #[new]
    fn new(worlds: Vec<Bound<'_, PyWorld>>) -> PyResult<Self> {
        for (i, w) in worlds.iter().enumerate() {
            if let Some(j) = worlds[..i].iter().position(|o| o.is(w)) {
                return Err(PyValueError::new_err(format!(
                    "Batch: worlds {j} and {i} are the same World; a batch steps distinct worlds"
                )));
            }
        }
        Ok(Self {
            worlds: worlds.into_iter().map(Bound::unbind).collect(),
        })
    }

    /// The worlds, in order.
    #[getter]
    fn worlds<'py>(&self, py: Python<'py>) -> Vec<Bound<'py, PyWorld>> {
        self.worlds.iter().map(|w| w.bind(py).clone()).collect()
    }

    fn __len__(&self) -> usize {
        self.worlds.len()
    }

    /// Advances every world `steps` steps, in parallel, with the GIL released. Ctrl-C stops
    /// it between rounds; a blow-up raises `InstabilityError` with `world` set.
    #[pyo3(signature = (steps=1))]
    fn step(&self, py: Python<'_>, steps: u64) -> PyResult<()> {
        let mut guards = self.borrow(py)?;
        let mut parts = parts(&mut guards)?;
        let (mut done, mut chunk) = (0u64, 1u64);
        while done < steps {
            let k = chunk.min(steps - done);
            let start = Instant::now();
            let results: Vec<Result<(), StepError>> = py.detach(|| {
                parts
                    .par_iter_mut()
                    .map(|(inner, cbs)| {
                        let mut checks = Checks::new(cbs, false);
                        dispatch!(&mut **inner, w => step_n(w, k, &mut checks))
                    })
                    .collect()
            });
            first_error(results)?;
            signals().map_err(|e| errors::step(e, None))?;
            done += k;
            if start.elapsed() < ROUND / 2 {
                chunk = chunk.saturating_mul(2);
            }
        }
        Ok(())
    }

    /// Runs every world `steps` steps in parallel, recording as `World.run`; returns a list of
    /// (recording dict, exception or None), one per world.
    fn _run<'py>(
        &self,
        py: Python<'py>,
        steps: u64,
        record_every: u64,
    ) -> PyResult<Vec<RunResult<'py>>> {
        if record_every == 0 {
            return Err(PyValueError::new_err("record_every: must be at least 1"));
        }
        enum Run {
            F32(Recorder<f32>),
            F64(Recorder<f64>),
        }
        let mut guards = self.borrow(py)?;
        let mut parts = parts(&mut guards)?;
        // The recordings together must fit in memory (each world checks its own as it starts).
        let frames = record::frames(steps, record_every);
        let bytes: u128 = parts
            .iter_mut()
            .map(|(inner, _)| dispatch!(&mut **inner, w => record::estimate(w, frames)))
            .sum();
        let what = format!("{} worlds", parts.len());
        record::check_memory(bytes, frames, &what).map_err(|e| errors::step(e, None))?;
        let started: Vec<Result<Run, StepError>> = py.detach(|| {
            parts
                .par_iter_mut()
                .map(|(inner, _)| match &mut **inner {
                    Inner::F32(w) => Recorder::start(w, steps, record_every).map(Run::F32),
                    Inner::F64(w) => Recorder::start(w, steps, record_every).map(Run::F64),
                })
                .collect()
        });
        let mut runs: Vec<(Run, Option<StepError>)> = Vec::with_capacity(started.len());
        for (i, r) in started.into_iter().enumerate() {
            runs.push((r.map_err(|e| errors::step(e, Some(i)))?, None));
        }
        let finished = |runs: &[(Run, Option<StepError>)]| {
            runs.iter().all(|(r, e)| {
                e.is_some()
                    || match r {
                        Run::F32(r) => r.finished(),
                        Run::F64(r) => r.finished(),
                    }
            })
        };
        while !finished(&runs) {
            py.detach(|| {
                parts.par_iter_mut().zip(runs.par_iter_mut()).for_each(
                    |((inner, cbs), (run, err))| {
                        let start = Instant::now();
                        let mut checks = Checks::new(cbs, false);
                        while err.is_none() && start.elapsed() < ROUND {
                            let r = match (&mut **inner, &mut *run) {
                                (Inner::F32(w), Run::F32(r)) if !r.finished() => {
                                    r.advance(w, &mut checks)
                                }
                                (Inner::F64(w), Run::F64(r)) if !r.finished() => {
                                    r.advance(w, &mut checks)
                                }
                                _ => break,
                            };
                            *err = r.err();
                        }
                    },
                );
            });
            signals().map_err(|e| errors::step(e, None))?;
        }
        runs.into_iter()
            .enumerate()
            .map(|(i, (run, err))| {
                let rec: AnyRecording = match run {
                    Run::F32(r) => r.rec.into(),
                    Run::F64(r) => r.rec.into(),
                };
                let err = err.map(|e| {
                    errors::step(e, Some(i))
                        .into_value(py)
                        .into_bound(py)
                        .into_any()
                });
                Ok((rec.to_py(py)?, err))
            })
            .collect()
    }

    /// Positions of every world stacked, (B, N, 3) (a copy; the worlds must have the same
    /// particle count and dtype).
    #[getter]
    fn x<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.stacked(py, false)
    }

    /// Whole-step velocities of every world stacked, (B, N, 3) (a copy).
    #[getter]
    fn v<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.stacked(py, true)
    }

    /// Simulated time of each world, (B,).
    #[getter]
    fn t<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let mut guards = self.borrow(py)?;
        let t: Vec<f64> = parts(&mut guards)?
            .into_iter()
            .map(|(inner, _)| dispatch!(inner, w => w.time()))
            .collect();
        Ok(Array1::from_vec(t).into_pyarray(py).into_any())
    }
}

impl PyBatch {
    fn stacked<'py>(&self, py: Python<'py>, velocities: bool) -> PyResult<Bound<'py, PyAny>> {
        let mut guards = self.borrow(py)?;
        let parts = parts(&mut guards)?;
        let b = parts.len();
        let counts: Vec<usize> = parts
            .iter()
            .map(|(i, _)| dispatch!(&**i, w => w.model().particle_count()))
            .collect();
        let n = counts.first().copied().unwrap_or(0);
        if counts.iter().any(|&c| c != n) {
            return Err(PyValueError::new_err(format!(
                "Batch: the worlds have different particle counts {counts:?}; use [w.x for w in batch.worlds]"
            )));
        }
        let dtypes: Vec<Dtype> = parts.iter().map(|(i, _)| i.precision()).collect();
        let mut out32: Vec<f32> = Vec::new();
        let mut out64: Vec<f64> = Vec::new();
        for (inner, _) in parts {
            match inner {
                Inner::F32(w) if velocities => out32.extend_from_slice(flat(&w.velocities())),
                Inner::F32(w) => out32.extend_from_slice(flat(w.positions())),
                Inner::F64(w) if velocities => out64.extend_from_slice(flat(&w.velocities())),
                Inner::F64(w) => out64.extend_from_slice(flat(w.positions())),
            }
        }
        let err = |e: numpy::ndarray::ShapeError| PyValueError::new_err(e.to_string());
        if dtypes.iter().all(|d| *d == Dtype::F32) && b > 0 {
            Ok(Array3::from_shape_vec((b, n, 3), out32)
                .map_err(err)?
                .into_pyarray(py)
                .into_any())
        } else if dtypes.iter().all(|d| *d == Dtype::F64) {
            Ok(Array3::from_shape_vec((b, n, 3), out64)
                .map_err(err)?
                .into_pyarray(py)
                .into_any())
        } else {
            Err(PyValueError::new_err(
                "Batch: the worlds mix float32 and float64; stack [w.x for w in batch.worlds] yourself",
            ))
        }
    }
}
