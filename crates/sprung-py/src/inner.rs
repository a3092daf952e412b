//! One Python `World` over `World<f32>` or `World<f64>`, and stepping it with the GIL
//! released, Ctrl-C and callback errors checked between steps.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use pyo3::prelude::*;
use sprung::World;

use crate::callback::CallbackState;
use crate::errors::{StepError, panic_message};
use crate::live::Live;

/// A precision the engine runs in that NumPy has a dtype for.
pub trait PyReal: sprung::Real + numpy::Element {
    /// The NumPy dtype name: `float32` or `float64`.
    const DTYPE: &'static str;
}

impl PyReal for f32 {
    const DTYPE: &'static str = "float32";
}

impl PyReal for f64 {
    const DTYPE: &'static str = "float64";
}

/// The precision of a Python `World`: the engine's [`sprung::Precision`], which NumPy names
/// `float32` and `float64`.
pub use sprung::Precision as Dtype;

/// The dtype names accepted.
pub const DTYPE_NAMES: [&str; 2] = ["float32", "float64"];

/// `float32`, `f32`, `float64`, `f64` (and NumPy's `single`, `double`, `float`).
pub fn parse_dtype(name: &str) -> PyResult<Dtype> {
    match name {
        "float32" | "f32" | "single" => Ok(Dtype::F32),
        "float64" | "f64" | "double" | "float" => Ok(Dtype::F64),
        _ => Err(pyo3::exceptions::PyValueError::new_err(format!(
            "unknown dtype '{name}'; expected one of: float32, float64"
        ))),
    }
}

/// `float32` or `float64`.
pub fn dtype_name(d: Dtype) -> &'static str {
    match d {
        Dtype::F32 => "float32",
        Dtype::F64 => "float64",
    }
}

/// A built world in either precision: the engine's [`sprung::AnyWorld`].
pub type Inner = sprung::AnyWorld;

/// Runs `$body` with `$w` bound to the `World<R>` inside an [`Inner`], for both precisions.
#[macro_export]
macro_rules! dispatch {
    ($inner:expr, $w:ident => $body:expr) => {
        match $inner {
            sprung::AnyWorld::F32($w) => $body,
            sprung::AnyWorld::F64($w) => $body,
        }
    };
}

/// How often the stepping loop looks for Ctrl-C.
const SIGNAL_INTERVAL: Duration = Duration::from_millis(20);

/// Checks between steps: callback errors always, Ctrl-C (which needs the GIL for a moment)
/// every 20 ms when `signals` is on, a `StopToken` and, for readers in other threads, the
/// state published after each step.
pub struct Checks<'a> {
    callbacks: &'a [Arc<CallbackState>],
    signals: bool,
    last: Instant,
    stop: Option<Arc<AtomicBool>>,
    live: Option<Arc<Live>>,
}

impl<'a> Checks<'a> {
    /// Checks of the callbacks `callbacks`, and of Ctrl-C when `signals`.
    pub fn new(callbacks: &'a [Arc<CallbackState>], signals: bool) -> Self {
        Self {
            callbacks,
            signals,
            last: Instant::now(),
            stop: None,
            live: None,
        }
    }

    /// Also stops when `stop` is set (a `StopToken`).
    pub fn with_stop(mut self, stop: Option<Arc<AtomicBool>>) -> Self {
        self.stop = stop;
        self
    }

    /// Also publishes the state after each step to `live`.
    pub fn with_live(mut self, live: Option<Arc<Live>>) -> Self {
        self.live = live;
        self
    }

    /// `Err` when a callback raised, Ctrl-C was pressed or the stop token was set; called
    /// after each step of `w`.
    pub fn check<R: PyReal>(&mut self, w: &World<R>) -> Result<(), StepError> {
        if let Some(live) = &self.live {
            live.publish(w);
        }
        for c in self.callbacks {
            if let Some(e) = c.take_error() {
                return Err(StepError::Python(e));
            }
        }
        if self
            .stop
            .as_ref()
            .is_some_and(|s| s.load(Ordering::Acquire))
        {
            return Err(StepError::Stopped);
        }
        if self.signals && self.last.elapsed() >= SIGNAL_INTERVAL {
            self.last = Instant::now();
            signals()?;
        }
        Ok(())
    }
}

/// Runs Python's signal handlers (KeyboardInterrupt on Ctrl-C), attaching for a moment.
pub fn signals() -> Result<(), StepError> {
    Python::attach(|py| py.check_signals()).map_err(StepError::Python)
}

/// One step, with a panic turned into an error: an instability when the step left a
/// non-finite position or velocity behind or the panic was about a NaN (a blow-up that a
/// later stage of the step tripped over), else an internal error.
pub fn step_once<R: PyReal>(w: &mut World<R>) -> Result<(), StepError> {
    match catch_unwind(AssertUnwindSafe(|| w.step())) {
        Ok(r) => r.map_err(StepError::Core),
        Err(p) => Err(panic_error(w, panic_message(p.as_ref()))),
    }
}

/// The error of a panic of the step of `w` with message `m` (see [`step_once`]).
fn panic_error<R: PyReal>(w: &World<R>, m: String) -> StepError {
    use sprung::Vector3;
    let s = w.state();
    let bad = |v: &[sprung::Vec3<R>]| v.iter().position(|p| !p.is_finite());
    let found = match (bad(&s.x), bad(&s.v)) {
        (Some(i), _) => Some((i, "position")),
        (None, Some(i)) => Some((i, "velocity")),
        (None, None) => None,
    };
    // A NaN among the values the message shows (not in the wording of `f64::clamp`'s
    // "min > max, or either was NaN", which a finite min > max also gives).
    let nan_shown = m.replace("either was NaN", "").contains("NaN");
    if found.is_none() && !nan_shown {
        return StepError::Panic(m);
    }
    StepError::Unstable {
        step: w.steps(),
        t: w.time(),
        particle: found.map(|f| f.0),
        quantity: found.map_or("value", |f| f.1),
        detail: m,
    }
}

/// `n` steps, checking `checks` after each.
pub fn step_n<R: PyReal>(w: &mut World<R>, n: u64, checks: &mut Checks) -> Result<(), StepError> {
    for _ in 0..n {
        step_once(w)?;
        checks.check(w)?;
    }
    Ok(())
}

/// Positions (or any vectors) as a flat `[x0, y0, z0, x1, ...]` slice, without copying.
pub fn flat<R: PyReal>(v: &[sprung::Vec3<R>]) -> &[R] {
    bytemuck::cast_slice(v)
}

/// Vectors from a flat slice of length 3·N.
pub fn vec3s<R: PyReal>(flat: &[R]) -> Vec<sprung::Vec3<R>> {
    use sprung::Vector3;
    flat.chunks_exact(3)
        .map(|c| sprung::Vec3::<R>::new(c[0], c[1], c[2]))
        .collect()
}
