//! Where things are in a scene file: byte spans to 1-based line and column, and the error
//! type that names the file, the place, the key and what is allowed.

use std::ops::Range;

/// An error in a scene: where (file, line, column, key path) and what is wrong.
///
/// Displayed as `file:line:column: key: message`, the parts that are unknown left out, e.g.
/// `scenes/x.toml:12:5: simulation.integrator: unknown integrator 'leapfrg'; expected one
/// of: euler, symplectic_euler, leapfrog, velocity_verlet, verlet, rk4`.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub struct SceneError {
    /// The file (or the name the text was given), as written in messages.
    pub file: String,
    /// 1-based line, where known.
    pub line: Option<usize>,
    /// 1-based column (in characters), where known.
    pub column: Option<usize>,
    /// Key path, e.g. `ropes[0].stiffness`, where the error is about one key.
    pub key: Option<String>,
    /// What is wrong and what is allowed.
    pub message: String,
}

impl std::fmt::Display for SceneError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}", self.file)?;
        if let Some(line) = self.line {
            write!(f, ":{line}")?;
            if let Some(col) = self.column {
                write!(f, ":{col}")?;
            }
        }
        f.write_str(": ")?;
        if let Some(key) = self.key.as_deref().filter(|k| !k.is_empty()) {
            write!(f, "{key}: ")?;
        }
        f.write_str(&self.message)
    }
}

impl SceneError {
    /// An error about the whole file (no line, no key).
    #[must_use]
    pub fn file_level(file: &str, message: impl Into<String>) -> Self {
        Self {
            file: file.to_string(),
            line: None,
            column: None,
            key: None,
            message: message.into(),
        }
    }

    /// The place of the error as `line:column`, if known.
    #[must_use]
    pub fn position(&self) -> Option<(usize, usize)> {
        Some((self.line?, self.column.unwrap_or(1)))
    }
}

/// A place in a scene file kept for errors found after parsing (by the engine at build).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Loc {
    /// 1-based line.
    pub line: Option<usize>,
    /// 1-based column.
    pub column: Option<usize>,
    /// Key path.
    pub key: String,
}

impl Loc {
    /// An error at this place in `file`.
    #[must_use]
    pub fn error(&self, file: &str, message: impl Into<String>) -> SceneError {
        SceneError {
            file: file.to_string(),
            line: self.line,
            column: self.column,
            key: (!self.key.is_empty()).then(|| self.key.clone()),
            message: message.into(),
        }
    }
}

/// 1-based (line, column) of byte `offset` in `text`; the column counts characters. An
/// offset past the end or inside a character is clamped, never a panic.
#[must_use]
pub fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let bytes = text.as_bytes();
    let offset = offset.min(bytes.len());
    let before = &bytes[..offset];
    let line_start = before
        .iter()
        .rposition(|&b| b == b'\n')
        .map_or(0, |i| i + 1);
    let line = 1 + before.iter().filter(|&&b| b == b'\n').count();
    // Count characters: every byte that does not continue a UTF-8 sequence starts one.
    let column = 1 + before[line_start..]
        .iter()
        .filter(|&&b| b & 0xC0 != 0x80)
        .count();
    (line, column)
}

/// The text and its name, for turning spans into errors.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Source<'a> {
    /// The scene text.
    pub text: &'a str,
    /// What to call it in messages.
    pub origin: &'a str,
}

impl Source<'_> {
    /// The place of `span` with key path `key`.
    pub fn loc(&self, span: &Range<usize>, key: &str) -> Loc {
        let (line, column) = line_col(self.text, span.start);
        Loc {
            line: Some(line),
            column: Some(column),
            key: key.to_string(),
        }
    }

    /// An error at `span` about `key`.
    pub fn error(&self, span: &Range<usize>, key: &str, message: impl Into<String>) -> SceneError {
        self.loc(span, key).error(self.origin, message)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_and_column_are_one_based_and_count_characters() {
        let text = "ab\ncd\né = 1\n";
        assert_eq!(line_col(text, 0), (1, 1));
        assert_eq!(line_col(text, 1), (1, 2));
        assert_eq!(line_col(text, 3), (2, 1));
        assert_eq!(line_col(text, 6), (3, 1));
        // 'é' is two bytes: the '=' after "é " is column 3.
        assert_eq!(line_col(text, 9), (3, 3));
        // Inside a character, past the end: clamped, no panic.
        assert_eq!(line_col(text, 7).0, 3);
        assert_eq!(line_col(text, 1000), (4, 1));
    }

    #[test]
    fn display_leaves_out_unknown_parts() {
        let e = SceneError::file_level("a.toml", "cannot read");
        assert_eq!(e.to_string(), "a.toml: cannot read");
        let e = Loc {
            line: Some(3),
            column: Some(7),
            key: "simulation.dt".into(),
        }
        .error("a.toml", "must be > 0");
        assert_eq!(e.to_string(), "a.toml:3:7: simulation.dt: must be > 0");
    }
}
