//! Typed reading of a spanned TOML table: every getter knows its key path and span, so
//! every error names the line, the key, what was expected and what was found.

use std::ops::Range;

use toml::Spanned;
use toml::de::{DeTable, DeValue};

use crate::spans::{Loc, SceneError, Source};

/// The result of reading a scene.
pub(crate) type Res<T> = Result<T, SceneError>;

/// `path.key`, or `key` at the top level.
pub(crate) fn join(path: &str, key: &str) -> String {
    if path.is_empty() {
        key.to_string()
    } else {
        format!("{path}.{key}")
    }
}

/// "a string", "an integer", ... for "found ..." messages.
fn found(v: &DeValue<'_>) -> &'static str {
    match v {
        DeValue::String(_) => "a string",
        DeValue::Integer(_) => "an integer",
        DeValue::Float(_) => "a float",
        DeValue::Boolean(_) => "a boolean",
        DeValue::Datetime(_) => "a date-time",
        DeValue::Array(_) => "an array",
        DeValue::Table(_) => "a table",
    }
}

/// Levenshtein distance, for "did you mean" hints (short strings only).
fn distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut prev = row[0];
        row[0] = i + 1;
        for (j, &cb) in b.iter().enumerate() {
            let cur = row[j + 1];
            row[j + 1] = (prev + usize::from(ca != cb)).min(row[j] + 1).min(cur + 1);
            prev = cur;
        }
    }
    row[b.len()]
}

/// ` (did you mean 'x'?)` when one allowed name is close to `given`.
pub(crate) fn suggest(given: &str, allowed: &[&str]) -> String {
    if given.chars().count() > 64 {
        return String::new();
    }
    allowed
        .iter()
        .map(|a| (distance(given, a), *a))
        .filter(|&(d, a)| d > 0 && d <= 2.max(a.len() / 3))
        .min_by_key(|&(d, _)| d)
        .map(|(_, a)| format!(" (did you mean '{a}'?)"))
        .unwrap_or_default()
}

/// One value of the scene with its span and key path.
#[derive(Clone)]
pub(crate) struct Item<'a> {
    pub src: Source<'a>,
    pub value: &'a Spanned<DeValue<'a>>,
    pub path: String,
}

impl<'a> Item<'a> {
    /// The byte span of the value.
    pub fn span(&self) -> Range<usize> {
        self.value.span()
    }
    /// Its place, for errors found later.
    pub fn loc(&self) -> Loc {
        self.src.loc(&self.span(), &self.path)
    }
    /// An error at this value.
    pub fn err(&self, message: impl Into<String>) -> SceneError {
        self.src.error(&self.span(), &self.path, message)
    }
    fn expected(&self, what: &str) -> SceneError {
        self.err(format!(
            "expected {what}, found {}",
            found(self.value.get_ref())
        ))
    }

    /// A number; integers are accepted; it must be finite.
    pub fn number(&self) -> Res<f64> {
        let x = match self.value.get_ref() {
            DeValue::Integer(i) => match i64::from_str_radix(i.as_str(), i.radix()) {
                Ok(n) => n as f64,
                Err(_) => return Err(self.err(format!("the integer {i} is too large"))),
            },
            DeValue::Float(f) => parse_float(f.as_str()),
            _ => return Err(self.expected("a number")),
        };
        if x.is_finite() {
            Ok(x)
        } else {
            let text = self.src.text.get(self.span()).unwrap_or("");
            Err(self.err(format!("must be a finite number, found {text}")))
        }
    }
    /// A finite number > 0.
    pub fn positive(&self) -> Res<f64> {
        let x = self.number()?;
        if x > 0.0 {
            Ok(x)
        } else {
            Err(self.err(format!("must be a positive number (> 0), found {x}")))
        }
    }
    /// A finite number >= 0.
    pub fn non_negative(&self) -> Res<f64> {
        let x = self.number()?;
        if x >= 0.0 {
            Ok(x)
        } else {
            Err(self.err(format!("must be a number >= 0, found {x}")))
        }
    }
    /// An integer (a float is refused: counts and indices are whole).
    pub fn integer(&self) -> Res<i64> {
        match self.value.get_ref() {
            DeValue::Integer(i) => i64::from_str_radix(i.as_str(), i.radix())
                .map_err(|_| self.err(format!("the integer {i} is too large"))),
            _ => Err(self.expected("an integer")),
        }
    }
    /// An integer >= `min`, as usize.
    pub fn count(&self, min: usize) -> Res<usize> {
        let n = self.integer()?;
        match usize::try_from(n) {
            Ok(u) if u >= min => Ok(u),
            _ => Err(self.err(format!("must be an integer >= {min}, found {n}"))),
        }
    }
    /// A string.
    pub fn str(&self) -> Res<&'a str> {
        match self.value.get_ref() {
            DeValue::String(s) => Ok(s.as_ref()),
            _ => Err(self.expected("a string")),
        }
    }
    /// A string that is one of `allowed`; `kind` names it in the message.
    pub fn one_of(&self, kind: &str, allowed: &[&str]) -> Res<&'a str> {
        let s = self.str()?;
        if allowed.contains(&s) {
            Ok(s)
        } else {
            Err(self.err(format!(
                "unknown {kind} '{s}'; expected one of: {}{}",
                allowed.join(", "),
                suggest(s, allowed)
            )))
        }
    }
    /// One of the options of `C`, by name ([`sprung::Choice`]).
    pub fn choice<C: sprung::Choice>(&self) -> Res<C> {
        let name = self.one_of(C::WHAT, &C::names())?;
        C::parse(name).map_err(|e| self.err(e.to_string()))
    }
    /// A boolean.
    pub fn bool(&self) -> Res<bool> {
        match self.value.get_ref() {
            DeValue::Boolean(b) => Ok(*b),
            _ => Err(self.expected("a boolean (true or false)")),
        }
    }
    /// The elements of an array, with their key paths `path[i]`.
    pub fn array(&self) -> Res<Vec<Item<'a>>> {
        match self.value.get_ref() {
            DeValue::Array(a) => Ok(a
                .iter()
                .enumerate()
                .map(|(i, v)| Item {
                    src: self.src,
                    value: v,
                    path: format!("{}[{i}]", self.path),
                })
                .collect()),
            _ => Err(self.expected("an array")),
        }
    }
    /// `N` numbers; `shape` describes them, e.g. `[x, y, z]`.
    pub fn numbers<const N: usize>(&self, shape: &str) -> Res<[f64; N]> {
        let what = format!("{N} numbers {shape}");
        let items = match self.value.get_ref() {
            DeValue::Array(_) => self.array()?,
            _ => return Err(self.expected(&what)),
        };
        if items.len() != N {
            return Err(self.err(format!("expected {what}, found {} element(s)", items.len())));
        }
        let mut out = [0.0; N];
        for (o, it) in out.iter_mut().zip(&items) {
            *o = it.number()?;
        }
        Ok(out)
    }
    /// A 3-vector `[x, y, z]`.
    pub fn vec3(&self) -> Res<[f64; 3]> {
        self.numbers::<3>("[x, y, z]")
    }
    /// A table.
    pub fn table(&self) -> Res<Table<'a>> {
        match self.value.get_ref() {
            DeValue::Table(t) => Ok(Table {
                src: self.src,
                table: t,
                span: self.span(),
                path: self.path.to_string(),
            }),
            _ => Err(self.expected("a table")),
        }
    }
}

/// TOML floats as the parser decoded them (`1.5e3`, `+inf`, `-nan`).
fn parse_float(s: &str) -> f64 {
    s.parse::<f64>().unwrap_or_else(|_| {
        let bare = s.trim_start_matches(['+', '-']);
        match bare {
            "inf" if s.starts_with('-') => f64::NEG_INFINITY,
            "inf" => f64::INFINITY,
            _ => f64::NAN,
        }
    })
}

/// A table of the scene with its span and key path.
pub(crate) struct Table<'a> {
    pub src: Source<'a>,
    pub table: &'a DeTable<'a>,
    pub span: Range<usize>,
    pub path: String,
}

impl<'a> Table<'a> {
    /// The top-level table of a document.
    pub fn root(src: Source<'a>, doc: &'a Spanned<DeTable<'a>>) -> Self {
        Table {
            src,
            table: doc.get_ref(),
            span: doc.span(),
            path: String::new(),
        }
    }
    /// What to call this table in messages.
    pub fn name(&self) -> &str {
        if self.path.is_empty() {
            "the top level"
        } else {
            &self.path
        }
    }
    /// Its place.
    pub fn loc(&self) -> Loc {
        self.src.loc(&self.span, &self.path)
    }
    /// An error about the whole table.
    pub fn err(&self, message: impl Into<String>) -> SceneError {
        self.src.error(&self.span, &self.path, message)
    }
    /// The entries in file order.
    fn entries(
        &self,
    ) -> Vec<(
        &'a Spanned<std::borrow::Cow<'a, str>>,
        &'a Spanned<DeValue<'a>>,
    )> {
        let mut e: Vec<_> = self.table.iter().collect();
        e.sort_by_key(|(k, _)| k.span().start);
        e
    }
    /// Refuses any key not in `allowed`, naming the allowed keys.
    pub fn check_keys(&self, allowed: &[&str]) -> Res<()> {
        for (k, _) in self.entries() {
            let key = k.get_ref().as_ref();
            if !allowed.contains(&key) {
                return Err(self.src.error(
                    &k.span(),
                    &join(&self.path, key),
                    format!(
                        "unknown key '{key}' in {}; allowed keys: {}{}",
                        self.name(),
                        allowed.join(", "),
                        suggest(key, allowed)
                    ),
                ));
            }
        }
        Ok(())
    }
    /// Whether `key` is given.
    pub fn has(&self, key: &str) -> bool {
        self.table.get(key).is_some()
    }
    /// The value of `key`, if given.
    pub fn opt(&self, key: &str) -> Option<Item<'a>> {
        self.table.get(key).map(|v| Item {
            src: self.src,
            value: v,
            path: join(&self.path, key),
        })
    }
    /// The value of `key`, or an error saying it is missing.
    pub fn req(&self, key: &str) -> Res<Item<'a>> {
        self.opt(key).ok_or_else(|| {
            self.src.error(
                &self.span,
                &join(&self.path, key),
                format!("missing key '{key}' in {}", self.name()),
            )
        })
    }
    /// `f` of the value of `key` if given, else `default`.
    pub fn or<T>(&self, key: &str, default: T, f: impl FnOnce(&Item<'a>) -> Res<T>) -> Res<T> {
        match self.opt(key) {
            Some(o) => f(&o),
            None => Ok(default),
        }
    }
    /// `f` of the value of `key` if given.
    pub fn maybe<T>(&self, key: &str, f: impl FnOnce(&Item<'a>) -> Res<T>) -> Res<Option<T>> {
        match self.opt(key) {
            Some(o) => f(&o).map(Some),
            None => Ok(None),
        }
    }
    /// `f` of the value of the required `key`.
    pub fn get<T>(&self, key: &str, f: impl FnOnce(&Item<'a>) -> Res<T>) -> Res<T> {
        f(&self.req(key)?)
    }
    /// The tables of an array of tables (`[[key]]`), or none when `key` is absent.
    pub fn tables(&self, key: &str) -> Res<Vec<Table<'a>>> {
        let Some(it) = self.opt(key) else {
            return Ok(Vec::new());
        };
        match it.value.get_ref() {
            DeValue::Array(_) => {}
            _ => {
                return Err(it.err(format!(
                    "expected an array of tables ([[{key}]]), found {}",
                    found(it.value.get_ref())
                )));
            }
        }
        let mut out = Vec::new();
        for el in it.array()? {
            match el.value.get_ref() {
                DeValue::Table(t) => out.push(Table {
                    src: self.src,
                    table: t,
                    span: el.span(),
                    path: el.path.clone(),
                }),
                _ => return Err(el.expected("a table")),
            }
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn suggestions_find_close_names_only() {
        assert_eq!(
            suggest("stifness", &["stiffness", "damping"]),
            " (did you mean 'stiffness'?)"
        );
        assert_eq!(
            suggest("leapfrg", &["euler", "leapfrog"]),
            " (did you mean 'leapfrog'?)"
        );
        assert_eq!(suggest("zzzzzz", &["euler", "leapfrog"]), "");
    }

    #[test]
    fn floats_parse_as_toml_decodes_them() {
        assert_eq!(parse_float("1.5e3"), 1500.0);
        assert_eq!(parse_float("-inf"), f64::NEG_INFINITY);
        assert!(parse_float("-nan").is_nan());
    }
}
