//! Engine and scene errors as Python exceptions, and the errors of a run of steps.
//!
//! | Rust | Python |
//! |---|---|
//! | `sprung::Error::InvalidParameter` | `ValueError` |
//! | `sprung::Error::OutOfRange` | `IndexError` |
//! | `sprung::Error::UnknownName` | `ValueError` |
//! | `sprung::Error::Unsupported` | `ValueError` |
//! | `sprung::Error::Unstable` | `sprung.InstabilityError` (attributes `step`, `t`, `particle`, `quantity`) |
//! | a panic in a step that left a non-finite position or velocity, or met a NaN | `sprung.InstabilityError` |
//! | a scene key of the wrong type | `TypeError` |
//! | any other `SceneError` | `ValueError` |
//! | any other panic in the engine | `RuntimeError` (never unwinds into Python) |
//! | a run stopped by its `StopToken` | `KeyboardInterrupt` |
//! | a recording larger than the memory available | `MemoryError` (before allocating) |
//!
//! Every variant of `sprung::Error` is matched by name (no catch-all), so a new variant must be
//! given its Python exception here before the bindings compile.

use pyo3::exceptions::{
    PyIndexError, PyKeyboardInterrupt, PyMemoryError, PyRuntimeError, PyTypeError, PyValueError,
};
use pyo3::prelude::*;
use pyo3::{PyErr, create_exception};
use sprung_scene::SceneError;

create_exception!(
    _sprung,
    InstabilityError,
    PyRuntimeError,
    "The simulation blew up: a position or velocity became non-finite.\n\nAttributes: `step` \
     (the step at which it was detected), `t` (seconds), `particle` (the first bad particle, or \
     None when a NaN arose in a stage after the integration before reaching one), \
     `quantity` ('position' or 'velocity'), `world` (index in a Batch, else None) and, after \
     `World.run`, `trajectory` (what was recorded until then)."
);

create_exception!(
    _sprung,
    ModelFrozenError,
    PyRuntimeError,
    "The model of a World is built at its first step or state access (x, v, energy, ...); \
     particles, springs and bodies cannot be added after that."
);

/// Why a run of steps stopped early.
pub enum StepError {
    /// The engine refused or the state blew up.
    Core(sprung::Error),
    /// A Python callback force raised, or Ctrl-C (KeyboardInterrupt) arrived.
    Python(PyErr),
    /// The engine panicked (a bug): the message.
    Panic(String),
    /// The run's `StopToken` was set.
    Stopped,
    /// A recording would not fit in memory: why.
    Memory(String),
    /// The engine panicked in a step that had blown up (see `inner::step_once`).
    Unstable {
        /// The step.
        step: u64,
        /// Simulated time then, seconds.
        t: f64,
        /// The first particle with a non-finite position or velocity, if any.
        particle: Option<usize>,
        /// `position`, `velocity`, or `value` when no particle is known.
        quantity: &'static str,
        /// The panic's message.
        detail: String,
    },
}

impl From<sprung::Error> for StepError {
    fn from(e: sprung::Error) -> Self {
        StepError::Core(e)
    }
}

/// The Python exception of an engine error.
pub fn core(e: sprung::Error) -> PyErr {
    core_in(e, None)
}

/// The Python exception of an engine error in world `world` of a batch (if any).
pub fn core_in(e: sprung::Error, world: Option<usize>) -> PyErr {
    let text = match world {
        Some(i) => format!("world {i}: {e}"),
        None => e.to_string(),
    };
    match e {
        sprung::Error::InvalidParameter { .. }
        | sprung::Error::UnknownName { .. }
        | sprung::Error::Unsupported { .. } => PyValueError::new_err(text),
        sprung::Error::OutOfRange { .. } => PyIndexError::new_err(text),
        sprung::Error::Unstable {
            step,
            t,
            particle,
            quantity,
        } => instability(text, step, t, Some(particle), quantity, world),
        // Growth that stayed finite (the runaway check) is an instability too.
        sprung::Error::Runaway {
            step, t, particle, ..
        } => instability(text, step, t, Some(particle), "runaway", world),
    }
}

/// A `sprung.InstabilityError` with its attributes (`particle` None where none is known).
pub fn instability(
    text: String,
    step: u64,
    t: f64,
    particle: Option<usize>,
    quantity: &str,
    world: Option<usize>,
) -> PyErr {
    Python::attach(|py| {
        let err = InstabilityError::new_err(text);
        let value = err.value(py);
        let set = || -> PyResult<()> {
            value.setattr("step", step)?;
            value.setattr("t", t)?;
            value.setattr("particle", particle)?;
            value.setattr("quantity", quantity)?;
            value.setattr("world", world)?;
            value.setattr("trajectory", py.None())?;
            Ok(())
        };
        match set() {
            Ok(()) => err,
            Err(e) => e,
        }
    })
}

/// The Python exception of a run that stopped early.
pub fn step(e: StepError, world: Option<usize>) -> PyErr {
    match e {
        StepError::Core(e) => core_in(e, world),
        StepError::Python(e) => e,
        StepError::Panic(m) => PyRuntimeError::new_err(format!(
            "internal error in the sprung engine (please report it): {m}; this world may be inconsistent"
        )),
        StepError::Stopped => PyKeyboardInterrupt::new_err("stopped by its sprung.StopToken"),
        StepError::Memory(m) => PyMemoryError::new_err(m),
        StepError::Unstable {
            step,
            t,
            particle,
            quantity,
            detail,
        } => {
            let what = match particle {
                Some(p) => format!("particle {p} has a non-finite {quantity}"),
                None => "a NaN arose".to_string(),
            };
            let mut text = format!(
                "simulation became unstable at step {step} (t = {} s): {what} (in a stage after \
                 the integration: {detail}); reduce dt or stiffness (an explicit step needs ω·dt < 2)",
                sprung::error::seconds(t)
            );
            if let Some(i) = world {
                text = format!("world {i}: {text}");
            }
            instability(text, step, t, particle, quantity, world)
        }
    }
}

/// The Python exception of a scene error. `what` names the call (`add_cloth`) for a table
/// the bindings wrote (its lines mean nothing to the user) and is `None` for a scene file.
pub fn scene(e: SceneError, what: Option<&str>) -> PyErr {
    let Some(what) = what else {
        return PyValueError::new_err(e.to_string());
    };
    // `cloths[0].structural.stiffness` -> `structural.stiffness`; the table the bindings
    // wrote (`cloths[0]`) is the call's own keyword arguments, so it is not named.
    let prefix = e
        .key
        .as_deref()
        .and_then(|k| k.split_once("]").map(|(p, _)| format!("{p}]")));
    let key = e
        .key
        .as_deref()
        .and_then(|k| k.split_once("].").map(|(_, rest)| rest.to_string()));
    let mut message = e.message.clone();
    if let Some(p) = &prefix {
        message = message
            .replace(&format!(" in {p}"), "")
            .replace(&format!("{p}."), "");
    }
    let text = match key.filter(|k| !k.is_empty()) {
        Some(k) => format!("{what}: {k}: {message}"),
        None => format!("{what}: {message}"),
    };
    if is_type_error(&e.message) {
        PyTypeError::new_err(text)
    } else {
        PyValueError::new_err(text)
    }
}

/// Whether a scene message says a value has the wrong type ("expected a number, found a string").
fn is_type_error(message: &str) -> bool {
    const KINDS: [&str; 7] = [
        "a string",
        "an integer",
        "a float",
        "a boolean",
        "a date-time",
        "an array",
        "a table",
    ];
    message.starts_with("expected ")
        && KINDS
            .iter()
            .any(|k| message.ends_with(&format!("found {k}")))
}

/// The text of a panic payload.
pub fn panic_message(p: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = p.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = p.downcast_ref::<String>() {
        s.clone()
    } else {
        "a panic without a message".to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::is_type_error;

    #[test]
    fn type_errors_are_recognised() {
        assert!(is_type_error("expected a number, found a string"));
        assert!(is_type_error("expected 3 numbers [x, y, z], found a table"));
        assert!(!is_type_error(
            "expected 3 numbers [x, y, z], found 2 element(s)"
        ));
        assert!(!is_type_error("must be a positive finite number, got -1"));
    }
}
