//! Snapshots and checkpoint files from Python: `snapshot()` / `restore(s)` keep a world's
//! state in memory (a game rewinds and replays), `save(path)` / `World.load(path)` write and
//! read a checkpoint file (sprung-scene's checkpoint.rs: the scene's text and the snapshot),
//! `load_state(path)` restores a file into a world built the same way in Python.

use pyo3::exceptions::{PyOSError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyBytes;
use sprung::Snapshot;
use sprung_scene::{Checkpoint, CheckpointError};

use crate::dispatch;
use crate::errors;
use crate::inner::{Dtype, dtype_name};
use crate::world::PyWorld;

/// Keeps the scene's origin and text of a world loaded from a scene (for `save`).
pub fn keep_text(w: &mut PyWorld, origin: &str, text: Option<String>) {
    if let (Some(info), Some(text)) = (&mut w.scene, text) {
        info.text = Some((origin.to_string(), text));
    }
}

fn refused(e: CheckpointError) -> PyErr {
    if e.0.contains("cannot read the checkpoint") || e.0.contains("cannot write the checkpoint") {
        PyOSError::new_err(e.0)
    } else {
        PyValueError::new_err(e.0)
    }
}

impl PyWorld {
    fn restore_bytes(&mut self, bytes: Vec<u8>) -> PyResult<()> {
        let inner = self.ensure_built()?;
        let s = Snapshot::from_bytes(bytes);
        dispatch!(inner, w => w.restore(&s)).map_err(errors::core)
    }
}

#[pymethods]
impl PyWorld {
    /// The world's state as bytes: `restore` them into this world (or one built the same
    /// way) to go back to this step; the steps after give the same bits as the first time.
    /// Python callback forces are not in it (they stay as the world has them).
    fn snapshot<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyBytes>> {
        let inner = self.ensure_built()?;
        let s = dispatch!(&*inner, w => w.snapshot());
        Ok(PyBytes::new(py, s.as_bytes()))
    }

    /// Puts the world back to a `snapshot()`; raises ValueError (changing nothing) for bytes
    /// that are not a snapshot of a world like this one, naming what differs.
    fn restore(&mut self, snapshot: &[u8]) -> PyResult<()> {
        self.restore_bytes(snapshot.to_vec())
    }

    /// Writes a checkpoint file at `path` (whole or not at all): the snapshot, and the scene
    /// this world was loaded from, if any (`World.load` rebuilds it from that). A world with
    /// Python callback forces cannot be saved (a file cannot hold them).
    fn save(&mut self, path: &str) -> PyResult<()> {
        if !self.callbacks.is_empty() {
            return Err(PyValueError::new_err(format!(
                "save: this World has {} Python callback force(s), which a file cannot hold; \
                 snapshot() and restore() keep its state in memory",
                self.callbacks.len()
            )));
        }
        let (origin, text) = self
            .scene
            .as_ref()
            .and_then(|s| s.text.clone())
            .unwrap_or_default();
        let inner = self.ensure_built()?;
        let s = dispatch!(&*inner, w => w.snapshot());
        Checkpoint::new(&origin, &text, s, Vec::new())
            .write(std::path::Path::new(path))
            .map_err(refused)
    }

    /// Replaces this (empty) world by the one a checkpoint file holds (see `World.load`).
    fn _load_checkpoint(&mut self, path: &str) -> PyResult<()> {
        let ck = Checkpoint::read(std::path::Path::new(path)).map_err(refused)?;
        if ck.scene_text.is_empty() {
            return Err(PyValueError::new_err(format!(
                "{path}: was saved from a World built in Python, not loaded from a scene: \
                 build the same World and call its load_state({path:?})"
            )));
        }
        let dtype = match ck.snapshot.as_bytes().get(4) {
            Some(4) => Dtype::F32,
            _ => Dtype::F64,
        };
        let scene = ck
            .scene()
            .map_err(|e| PyValueError::new_err(format!("{path}: its scene: {e}")))?;
        let mut fresh = PyWorld::from_scene(&scene, Some(dtype_name(dtype)))?;
        fresh
            .restore_bytes(ck.snapshot.into_bytes())
            .map_err(|e| PyValueError::new_err(format!("{path}: {e}")))?;
        keep_text(&mut fresh, &ck.scene_path, Some(ck.scene_text));
        *self = fresh;
        Ok(())
    }

    /// Restores the state a checkpoint file holds into this world, built the same way (in
    /// Python, or from the same scene: a different scene is refused).
    fn load_state(&mut self, path: &str) -> PyResult<()> {
        let ck = Checkpoint::read(std::path::Path::new(path)).map_err(refused)?;
        if let Some((origin, text)) = self.scene.as_ref().and_then(|s| s.text.clone())
            && !ck.scene_text.is_empty()
        {
            ck.check_scene(&text, &origin)
                .map_err(|e| PyValueError::new_err(format!("{path}: {e}")))?;
        }
        self.restore_bytes(ck.snapshot.into_bytes())
            .map_err(|e| PyValueError::new_err(format!("{path}: {e}")))
    }
}
