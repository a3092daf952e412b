//! Named options: the closed sets a user picks one of by name (an integrator, a precision, a
//! static method). Each name is written once, on the type; scene files, the command line,
//! Python and the viewer parse and list them through [`Choice`], with one error message.

use crate::error::{Error, Result};

/// A closed set of options, each with a name.
pub trait Choice: Copy + Eq + Sized + 'static {
    /// What is being chosen, for messages: "integrator", "precision".
    const WHAT: &'static str;

    /// Every option, in the order they are listed.
    const ALL: &'static [Self];

    /// The name of this option, as scene files, the command line and Python write it.
    fn name(self) -> &'static str;

    /// Every name, in the order of [`Choice::ALL`].
    #[must_use]
    fn names() -> Vec<&'static str> {
        Self::ALL.iter().map(|c| c.name()).collect()
    }

    /// The option called `name`, or [`Error::UnknownName`] listing the allowed names.
    fn parse(name: &str) -> Result<Self> {
        Self::ALL
            .iter()
            .copied()
            .find(|c| c.name() == name)
            .ok_or_else(|| Error::UnknownName {
                kind: Self::WHAT,
                name: name.to_string(),
                allowed: Self::names(),
            })
    }
}

#[cfg(test)]
mod tests {
    use super::Choice;
    use crate::{IntegratorKind, Precision, StaticMethod};

    fn round_trip<C: Choice + std::fmt::Debug>() {
        for &c in C::ALL {
            assert_eq!(C::parse(c.name()).unwrap(), c);
        }
        let names = C::names();
        let mut unique = names.clone();
        unique.sort_unstable();
        unique.dedup();
        assert_eq!(unique.len(), names.len(), "{names:?}");
    }

    #[test]
    fn every_name_parses_back_and_names_are_unique() {
        round_trip::<IntegratorKind>();
        round_trip::<Precision>();
        round_trip::<StaticMethod>();
    }

    #[test]
    fn an_unknown_name_lists_the_allowed_ones() {
        assert_eq!(
            Precision::parse("f16").unwrap_err().to_string(),
            "unknown precision 'f16'; expected one of: f32, f64"
        );
        assert_eq!(
            StaticMethod::parse("Newton").unwrap_err().to_string(),
            "unknown static method 'Newton'; expected one of: damped, newton"
        );
    }
}
