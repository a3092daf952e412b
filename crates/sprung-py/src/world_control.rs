//! What acts on a world: forces (scene tables, control, Python callbacks), colliders,
//! particle collisions, attachments, scheduled impulses and teleports, explosions. These can
//! be added before or after the model is built.

use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use sprung::forces::ControlForce;
use sprung::{AttachTarget, Attachment, Discontinuity, ScheduledEvent};
use sprung_scene::ControlSpec;

use crate::callback::CallbackState;
use crate::convert::indices;
use crate::errors;
use crate::forces::engine_force;
use crate::fragment::Section;
use crate::ops::Op;
use crate::world::PyWorld;
use crate::world_model::parse;

#[pymethods]
impl PyWorld {
    /// Adds a force from its `[[forces]]` table (`type` and the scene keys).
    fn _add_force_table(&mut self, table: &Bound<'_, PyDict>, what: &str) -> PyResult<()> {
        let scene = parse(Section::Forces, table, what)?;
        let spec = scene
            .forces
            .first()
            .cloned()
            .ok_or_else(|| PyValueError::new_err(format!("{what}: the table made no force")))?;
        engine_force::<f64>(&spec).map_err(errors::core)?;
        self.push_op(Op::Force(spec))
    }

    /// Adds a constant or keyframed (`[[t, fx, fy, fz], ...]`) control force on `particles`.
    #[pyo3(signature = (particles, force=None, keyframes=None))]
    fn _add_control(
        &mut self,
        particles: Vec<i64>,
        force: Option<[f64; 3]>,
        keyframes: Option<Vec<[f64; 4]>>,
    ) -> PyResult<()> {
        let what = "Control";
        let particles = indices(&particles, self.particle_count(), what)?;
        let profile = match (force, keyframes) {
            (Some(f), None) => {
                if !f.iter().all(|c| c.is_finite()) {
                    return Err(PyValueError::new_err(format!(
                        "{what} force: must be finite, got {f:?}"
                    )));
                }
                ControlSpec::Constant(f)
            }
            (None, Some(k)) => {
                let keys: Vec<(f64, [f64; 3])> =
                    k.iter().map(|r| (r[0], [r[1], r[2], r[3]])).collect();
                ControlForce::<f64>::keyframes(particles.clone(), keys.clone())
                    .map_err(errors::core)?;
                ControlSpec::Keyframes(keys)
            }
            _ => {
                return Err(PyValueError::new_err(format!(
                    "{what}: give exactly one of force=[fx, fy, fz] (newtons) or keyframes=[[t, fx, fy, fz], ...]"
                )));
            }
        };
        self.push_op(Op::Control { particles, profile })
    }

    /// Adds a force computed by the Python function `func(t, x, v) -> (N, 3) forces`.
    fn _add_callback(&mut self, func: Bound<'_, PyAny>) -> PyResult<()> {
        if !func.is_callable() {
            return Err(PyTypeError::new_err(format!(
                "Callback: expected a function of (t, x, v), got {}",
                func.get_type().name()?
            )));
        }
        let state = CallbackState::new(func.unbind());
        self.callbacks.push(state.clone());
        self.push_op(Op::Callback(state))
    }

    /// Adds a collider from its `[[colliders]]` table.
    fn _add_collider(&mut self, table: &Bound<'_, PyDict>, what: &str) -> PyResult<()> {
        let scene = parse(Section::Colliders, table, what)?;
        let c =
            scene.contact.colliders.first().cloned().ok_or_else(|| {
                PyValueError::new_err(format!("{what}: the table made no collider"))
            })?;
        self.push_op(Op::Collider(c))
    }

    /// Turns particle–particle collisions on with the `[collisions]` table, or off with None.
    #[pyo3(signature = (table, what))]
    fn _set_collisions(&mut self, table: Option<&Bound<'_, PyDict>>, what: &str) -> PyResult<()> {
        let settings = match table {
            None => None,
            Some(t) => parse(Section::Collisions, t, what)?.contact.collisions,
        };
        self.push_op(Op::Collisions(settings))
    }

    /// Attaches each of `particles`: `kind` "point" (at `point`, or where it is), "particle"
    /// (to particle `to`) or "path" (`keyframes` of offsets); released at `release` seconds.
    #[pyo3(signature = (particles, kind, point=None, to=None, keyframes=None, release=None))]
    fn _attach(
        &mut self,
        particles: Vec<i64>,
        kind: &str,
        point: Option<[f64; 3]>,
        to: Option<i64>,
        keyframes: Option<Vec<[f64; 4]>>,
        release: Option<f64>,
    ) -> PyResult<()> {
        let what = "attach";
        let n = self.particle_count();
        let particles = indices(&particles, n, what)?;
        let target = match kind {
            "point" => {
                if point.is_some() && particles.len() > 1 {
                    return Err(PyValueError::new_err(
                        "attach: one point cannot hold several particles; leave point out to pin each where it is",
                    ));
                }
                AttachTarget::Point(point.unwrap_or([f64::NAN; 3]))
            }
            "particle" => {
                let Some(to) = to else {
                    return Err(PyValueError::new_err(
                        "attach: kind 'particle' needs to=<particle index>",
                    ));
                };
                let other = indices(&[to], n, "attach to")?[0] as usize;
                AttachTarget::Particle {
                    other,
                    offset: None,
                }
            }
            "path" => {
                let Some(k) = keyframes else {
                    return Err(PyValueError::new_err(
                        "attach: kind 'path' needs keyframes=[[t, dx, dy, dz], ...]",
                    ));
                };
                AttachTarget::Path(k.iter().map(|r| (r[0], [r[1], r[2], r[3]])).collect())
            }
            _ => {
                return Err(PyValueError::new_err(format!(
                    "attach: unknown kind '{kind}'; expected one of: {}",
                    sprung_scene::ATTACHMENT_TYPES.join(", ")
                )));
            }
        };
        let list = particles
            .iter()
            .map(|&p| Attachment {
                particle: p as usize,
                target: target.clone(),
                release,
            })
            .collect();
        self.push_op(Op::Attach(list))
    }

    /// Schedules an "impulse" (N·s) or "teleport" (m) `vector` on `particles` at `time` seconds.
    fn _schedule(
        &mut self,
        kind: &str,
        time: f64,
        particles: Vec<i64>,
        vector: [f64; 3],
    ) -> PyResult<()> {
        let particles = indices(&particles, self.particle_count(), "schedule")?;
        let what = match kind {
            "impulse" => Discontinuity::Impulse(vector),
            "teleport" => Discontinuity::Teleport(vector),
            _ => {
                return Err(PyValueError::new_err(format!(
                    "schedule: unknown kind '{kind}'; expected impulse or teleport"
                )));
            }
        };
        if !(time.is_finite() && time >= 0.0 && vector.iter().all(|c| c.is_finite())) {
            return Err(PyValueError::new_err(format!(
                "schedule: time must be a finite number of seconds >= 0 and the vector finite, got {time} and {vector:?}"
            )));
        }
        self.push_op(Op::Event(ScheduledEvent {
            time,
            particles,
            what,
        }))
    }

    /// Schedules an explosion from its `[[events]]` table (type "explosion").
    fn _add_explosion(&mut self, table: &Bound<'_, PyDict>, what: &str) -> PyResult<()> {
        let scene = parse(Section::Events, table, what)?;
        let e = *scene
            .explosions
            .first()
            .ok_or_else(|| PyValueError::new_err(format!("{what}: the table made no explosion")))?;
        e.validate().map_err(errors::core)?;
        self.push_op(Op::Explosion(e))
    }
}
