//! Python keyword arguments → a scene table → the scene crate's parser.
//!
//! A body, force, collider or explosion given from Python is written as the table a scene
//! file would have (`add_cloth(width=8, ...)` → `[[cloths]] width = 8 ...`), placed in a
//! minimal scene and parsed by `sprung_scene`: the keys, defaults, checks and messages are the
//! scene file's, and whatever the scene format learns (a new force type, a new key) Python
//! gets too.

use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use sprung_scene::{Scene, SceneError};
use toml::{Table, Value};

/// Where in a scene a table goes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Section {
    /// `[[ropes]]`.
    Ropes,
    /// `[[cloths]]`.
    Cloths,
    /// `[[soft_bodies]]`.
    SoftBodies,
    /// `[[hair]]`.
    Hair,
    /// `[[forces]]`.
    Forces,
    /// `[[colliders]]`.
    Colliders,
    /// `[collisions]` (one table, not an array).
    Collisions,
    /// `[[events]]` (explosions).
    Events,
}

impl Section {
    /// The section called `name` (the scene file's key).
    pub fn from_key(name: &str) -> PyResult<Self> {
        Ok(match name {
            "ropes" => Section::Ropes,
            "cloths" => Section::Cloths,
            "soft_bodies" => Section::SoftBodies,
            "hair" => Section::Hair,
            "forces" => Section::Forces,
            "colliders" => Section::Colliders,
            "collisions" => Section::Collisions,
            "events" => Section::Events,
            _ => {
                return Err(PyValueError::new_err(format!(
                    "unknown scene section '{name}'"
                )));
            }
        })
    }

    /// The scene file's key.
    pub fn key(self) -> &'static str {
        match self {
            Section::Ropes => "ropes",
            Section::Cloths => "cloths",
            Section::SoftBodies => "soft_bodies",
            Section::Hair => "hair",
            Section::Forces => "forces",
            Section::Colliders => "colliders",
            Section::Collisions => "collisions",
            Section::Events => "events",
        }
    }
}

/// Parses `table` as the only entry of `section` of an otherwise empty scene; `origin` is what
/// messages call it.
pub fn parse(section: Section, table: Table, origin: &str) -> Result<Scene, SceneError> {
    let mut sim = Table::new();
    sim.insert("integrator".into(), Value::String("euler".into()));
    sim.insert("dt".into(), Value::Float(1.0));
    sim.insert("steps".into(), Value::Integer(1));
    let mut root = Table::new();
    root.insert("simulation".into(), Value::Table(sim));
    let entry = if section == Section::Collisions {
        Value::Table(table)
    } else {
        Value::Array(vec![Value::Table(table)])
    };
    root.insert(section.key().into(), entry);
    let text = toml::to_string(&root).map_err(|e| SceneError::file_level(origin, e.to_string()))?;
    Scene::from_str(&text, origin)
}

/// A Python dict of scene keys as a TOML table; keys whose value is `None` are left out
/// (they take the scene default).
pub fn table(d: &Bound<'_, PyDict>, path: &str) -> PyResult<Table> {
    let mut t = Table::new();
    for (k, v) in d.iter() {
        let key: String = k.extract().map_err(|_| {
            PyTypeError::new_err(format!(
                "{path}: keys must be strings, got {}",
                type_name(&k)
            ))
        })?;
        if v.is_none() {
            continue;
        }
        let here = if path.is_empty() {
            key.clone()
        } else {
            format!("{path}.{key}")
        };
        t.insert(key, value(&v, &here)?);
    }
    Ok(t)
}

fn type_name(o: &Bound<'_, PyAny>) -> String {
    o.get_type()
        .name()
        .map_or_else(|_| "?".to_string(), |n| n.to_string())
}

/// A Python value as a TOML value: bool, int, float, str, dict, list, tuple, NumPy arrays
/// and scalars.
pub fn value(o: &Bound<'_, PyAny>, path: &str) -> PyResult<Value> {
    if o.is_instance_of::<PyBool>() {
        return Ok(Value::Boolean(o.extract()?));
    }
    if o.is_instance_of::<PyInt>() {
        let i: i64 = o
            .extract()
            .map_err(|_| PyValueError::new_err(format!("{path}: the integer {o} is too large")))?;
        return Ok(Value::Integer(i));
    }
    if o.is_instance_of::<PyFloat>() {
        return Ok(Value::Float(o.extract()?));
    }
    if o.is_instance_of::<PyString>() {
        return Ok(Value::String(o.extract()?));
    }
    if let Ok(d) = o.cast::<PyDict>() {
        return Ok(Value::Table(table(d, path)?));
    }
    if o.is_instance_of::<PyList>() || o.is_instance_of::<PyTuple>() {
        let mut out = Vec::new();
        for (i, e) in o.try_iter()?.enumerate() {
            let e = e?;
            if e.is_none() {
                return Err(PyTypeError::new_err(format!(
                    "{path}[{i}]: None is not a value"
                )));
            }
            out.push(value(&e, &format!("{path}[{i}]"))?);
        }
        return Ok(Value::Array(out));
    }
    // NumPy arrays and scalars (and anything else with `tolist`), ranges.
    if o.hasattr("tolist")? {
        let plain = o.call_method0("tolist")?;
        if !plain.is(o) {
            return value(&plain, path);
        }
    }
    if o.hasattr("__index__")? {
        return value(&o.call_method0("__index__")?, path);
    }
    if o.hasattr("__float__")? && !o.hasattr("__len__")? {
        return Ok(Value::Float(o.extract()?));
    }
    if o.hasattr("__iter__")? && o.hasattr("__len__")? {
        let list = PyList::empty(o.py());
        for e in o.try_iter()? {
            list.append(e?)?;
        }
        return value(list.as_any(), path);
    }
    Err(PyTypeError::new_err(format!(
        "{path}: a {} cannot be a scene value (expected a number, string, bool, list or dict)",
        type_name(o)
    )))
}
