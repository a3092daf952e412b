//! Reading a world while another thread steps it, and stopping a run from another thread.
//!
//! `World.step` and `World.run` take the engine world out of the Python object for the
//! duration of the call and step it with the GIL released, so other threads can still use
//! the object. What a step is in the middle of writing cannot be read consistently, so the
//! stepping loop publishes between two steps: the step count and time after every step, and
//! a copy of the positions when a reader asks for one (the reader waits at most one step).
//! Nothing else is copied, so a step costs two atomic stores and one atomic load more.

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Condvar, Mutex, MutexGuard};
use std::thread::ThreadId;

use pyo3::prelude::*;
use sprung::World;

use crate::inner::{PyReal, flat};

/// The positions copied between two steps, and the step they are after.
#[derive(Default)]
struct Snapshot {
    /// How many snapshots were taken so far (a reader waits for this to change).
    generation: u64,
    /// Steps taken when it was copied.
    steps: u64,
    /// Simulated time then, seconds.
    t: f64,
    /// Positions, flat `[x0, y0, z0, x1, ...]`, in f64 (exact for an f32 world).
    x: Vec<f64>,
    /// Whether the stepping call has returned (readers stop waiting).
    done: bool,
}

/// What the stepping thread publishes for other threads (see the module documentation).
pub struct Live {
    steps: AtomicU64,
    t_bits: AtomicU64,
    wanted: AtomicBool,
    snapshot: Mutex<Snapshot>,
    ready: Condvar,
    thread: ThreadId,
}

/// Locks a mutex, ignoring poisoning (the data is replaced whole).
fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(std::sync::PoisonError::into_inner)
}

impl Live {
    /// What the current thread, about to step `w`, publishes.
    pub fn new<R: PyReal>(w: &World<R>) -> Arc<Self> {
        Arc::new(Self {
            steps: AtomicU64::new(w.steps()),
            t_bits: AtomicU64::new(w.time().to_bits()),
            wanted: AtomicBool::new(false),
            snapshot: Mutex::new(Snapshot::default()),
            ready: Condvar::new(),
            thread: std::thread::current().id(),
        })
    }

    /// Called by the stepping loop after each step of `w`.
    pub fn publish<R: PyReal>(&self, w: &World<R>) {
        self.steps.store(w.steps(), Ordering::Release);
        self.t_bits.store(w.time().to_bits(), Ordering::Release);
        if self.wanted.swap(false, Ordering::AcqRel) {
            let mut s = lock(&self.snapshot);
            s.generation += 1;
            s.steps = w.steps();
            s.t = w.time();
            s.x.clear();
            s.x.extend(flat::<R>(w.positions()).iter().map(|c| c.as_f64()));
            self.ready.notify_all();
        }
    }

    /// Called when the stepping call returns: readers waiting for a snapshot stop waiting.
    pub fn finish(&self) {
        lock(&self.snapshot).done = true;
        self.ready.notify_all();
    }

    /// Steps taken, as of the last step completed.
    pub fn steps(&self) -> u64 {
        self.steps.load(Ordering::Acquire)
    }

    /// Simulated time, seconds, as of the last step completed.
    pub fn time(&self) -> f64 {
        f64::from_bits(self.t_bits.load(Ordering::Acquire))
    }

    /// Whether the current thread is the one stepping (a callback force reading the world).
    pub fn is_stepping_thread(&self) -> bool {
        std::thread::current().id() == self.thread
    }

    /// The positions after the next step completes (flat, f64), or `None` when the stepping
    /// call returned first. Blocks: call it with the GIL released.
    pub fn positions(&self) -> Option<Vec<f64>> {
        let mut s = lock(&self.snapshot);
        if s.done {
            return None;
        }
        let generation = s.generation;
        self.wanted.store(true, Ordering::Release);
        while s.generation == generation && !s.done {
            s = self
                .ready
                .wait(s)
                .unwrap_or_else(std::sync::PoisonError::into_inner);
        }
        (s.generation != generation).then(|| s.x.clone())
    }
}

/// `sprung.StopToken`: ends a `World.step` or `World.run` (given as `stop=`) between two
/// steps when `stop()` is called from any thread; the call then raises `KeyboardInterrupt`
/// as Ctrl-C would (after `run`, with the frames recorded so far as its `trajectory`).
#[pyclass(module = "sprung._sprung", name = "StopToken", frozen)]
pub struct StopToken {
    /// Set by `stop()`.
    pub flag: Arc<AtomicBool>,
}

#[pymethods]
impl StopToken {
    /// A token not yet stopped.
    #[new]
    fn new() -> Self {
        Self {
            flag: Arc::new(AtomicBool::new(false)),
        }
    }

    /// Asks every run given this token to stop after its current step.
    fn stop(&self) {
        self.flag.store(true, Ordering::Release);
    }

    /// Whether `stop()` was called.
    #[getter]
    fn stopped(&self) -> bool {
        self.flag.load(Ordering::Acquire)
    }

    fn __repr__(&self) -> String {
        format!("sprung.StopToken(stopped={})", self.stopped())
    }
}
