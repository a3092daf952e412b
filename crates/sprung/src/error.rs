//! Errors of the engine: what is wrong, and what is allowed.

/// An error building a model or driving a world.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Error {
    /// A parameter is outside its allowed range.
    #[error("{what}: {message}")]
    InvalidParameter {
        /// Which parameter (e.g. `particle 3 mass`).
        what: String,
        /// What is wrong and what is allowed.
        message: String,
    },
    /// An index names a particle or spring that does not exist.
    #[error("{what}: index {index} is out of range (there are {count})")]
    OutOfRange {
        /// What the index is for.
        what: String,
        /// The bad index.
        index: usize,
        /// How many there are.
        count: usize,
    },
    /// A name is not one of the allowed names.
    #[error("unknown {kind} '{name}'; expected one of: {}", allowed.join(", "))]
    UnknownName {
        /// What kind of name (`integrator`, `damping model`).
        kind: &'static str,
        /// The name given.
        name: String,
        /// The names allowed.
        allowed: Vec<&'static str>,
    },
    /// An operation the current integrator cannot do.
    #[error("{integrator}: {message}")]
    Unsupported {
        /// The integrator.
        integrator: &'static str,
        /// Why.
        message: String,
    },
    /// The simulation produced a non-finite value.
    #[error(
        "simulation became unstable at step {step} (t = {} s): particle {particle} has a non-finite {quantity}; reduce dt or stiffness (an explicit step needs ω·dt < 2)",
        seconds(*t)
    )]
    Unstable {
        /// The step at which it was detected.
        step: u64,
        /// Simulated time then.
        t: f64,
        /// The first particle with a non-finite value.
        particle: usize,
        /// `position` or `velocity`.
        quantity: &'static str,
    },
    /// The simulation diverged although every value is still finite: the energy grew far
    /// beyond its start with nothing putting energy in, or a particle went far beyond the
    /// scene's bounds.
    #[error(
        "simulation ran away at step {step} (t = {} s): particle {particle}: {cause}",
        seconds(*t)
    )]
    Runaway {
        /// The step at which it was detected.
        step: u64,
        /// Simulated time then.
        t: f64,
        /// The particle named (the fastest for energy growth, the farthest for distance).
        particle: usize,
        /// What grew and the likely cause.
        cause: String,
    },
}

impl Error {
    /// An [`Error::InvalidParameter`].
    pub(crate) fn invalid(what: impl Into<String>, message: impl Into<String>) -> Self {
        Error::InvalidParameter {
            what: what.into(),
            message: message.into(),
        }
    }
}

/// The result type of the engine.
pub type Result<T> = std::result::Result<T, Error>;

/// Checks that `x` is finite and positive.
pub(crate) fn positive(what: impl Into<String>, x: f64) -> Result<()> {
    if x.is_finite() && x > 0.0 {
        Ok(())
    } else {
        Err(Error::invalid(
            what,
            format!("must be a positive finite number, got {x}"),
        ))
    }
}

/// Checks that `x` is finite and not negative.
pub(crate) fn non_negative(what: impl Into<String>, x: f64) -> Result<()> {
    if x.is_finite() && x >= 0.0 {
        Ok(())
    } else {
        Err(Error::invalid(
            what,
            format!("must be a finite number >= 0, got {x}"),
        ))
    }
}

/// Checks that every component is finite.
pub(crate) fn finite3(what: impl Into<String>, v: [f64; 3]) -> Result<()> {
    if v.iter().all(|c| c.is_finite()) {
        Ok(())
    } else {
        Err(Error::invalid(what, format!("must be finite, got {v:?}")))
    }
}

/// A simulated time for messages: rounded to 10 significant digits, so that the sum of many
/// steps reads as the time it stands for (0.104, not 0.10400000000000001).
#[must_use]
pub fn seconds(t: f64) -> f64 {
    format!("{t:.9e}").parse().unwrap_or(t)
}

#[cfg(test)]
mod tests {
    use super::{Error, seconds};

    #[test]
    fn times_in_messages_read_as_the_time_they_stand_for() {
        let t = (0..26).fold(0.0_f64, |t, _| t + 0.004);
        assert_ne!(t, 0.104);
        assert_eq!(seconds(t), 0.104);
        assert_eq!(seconds(2.6e-11), 2.6e-11);
        assert_eq!(seconds(1234.5678901234), 1234.56789);
        assert!(seconds(f64::NAN).is_nan());
        assert_eq!(seconds(f64::INFINITY), f64::INFINITY);
        let e = Error::Unstable {
            step: 26,
            t,
            particle: 1,
            quantity: "velocity",
        };
        assert!(
            e.to_string()
                .starts_with("simulation became unstable at step 26 (t = 0.104 s): particle 1"),
            "{e}"
        );
    }
}
