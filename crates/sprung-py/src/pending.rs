//! A Python `World` before its model is built: a `ModelBuilder`, the bodies made so far, the
//! settings, and the operations to apply once the engine world exists.

use std::ops::Range;

use pyo3::prelude::*;
use pyo3::types::PyDict;
use sprung::forces::Ambient;
use sprung::{
    Attachment, BodyKind, IntegratorKind, ModelBuilder, SpringFamily, VelocityDamping, World,
};
use sprung_scene::{Scene, SoftBodySpec};

use crate::fragment::Section;
use crate::inner::PyReal;
use crate::ops::{Op, apply};

/// What Python knows about a body: where its particles and springs are.
#[derive(Clone, Debug, PartialEq)]
pub struct BodyInfo {
    /// Its name.
    pub name: String,
    /// `particles`, `rope`, `cloth`, `lattice`, `mesh`, `hair`.
    pub kind: &'static str,
    /// Its particles (global indices).
    pub particles: Range<usize>,
    /// Its springs.
    pub springs: Range<usize>,
    /// `(width, height)` of a cloth, `[nx, ny, nz]` of a lattice, `(strands, per strand)` of hair.
    pub shape: Vec<usize>,
}

impl BodyInfo {
    /// The body of an engine model.
    pub fn of(b: &sprung::Body) -> Self {
        #[allow(unreachable_patterns)] // a body kind added to the engine later
        let (kind, shape) = match &b.kind {
            BodyKind::Particles => ("particles", vec![]),
            BodyKind::Rope => ("rope", vec![]),
            BodyKind::Cloth { width, height } => ("cloth", vec![*width, *height]),
            BodyKind::Hair {
                strands,
                per_strand,
            } => ("hair", vec![*strands, *per_strand]),
            BodyKind::Lattice { size } => ("lattice", size.to_vec()),
            BodyKind::Mesh => ("mesh", vec![]),
            _ => ("body", vec![]),
        };
        Self {
            name: b.name.clone(),
            kind,
            particles: b.particles.clone(),
            springs: b.springs.clone(),
            shape,
        }
    }

    /// As a Python dict (`sprung.Body` is made from it).
    pub fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        d.set_item("name", &self.name)?;
        d.set_item("kind", self.kind)?;
        d.set_item("first", self.particles.start)?;
        d.set_item("count", self.particles.len())?;
        d.set_item("spring_first", self.springs.start)?;
        d.set_item("spring_count", self.springs.len())?;
        d.set_item("shape", self.shape.clone())?;
        Ok(d)
    }
}

/// The model and settings of a world not yet built.
#[derive(Clone)]
pub struct Pending {
    /// Particles, springs, bodies.
    pub builder: ModelBuilder,
    /// The integrator.
    pub integrator: IntegratorKind,
    /// The step, seconds.
    pub dt: f64,
    /// Velocity damping.
    pub damping: VelocityDamping,
    /// Energy bookkeeping on or off.
    pub energy_tracking: bool,
    /// Applied in order after `World::new`.
    pub ops: Vec<Op>,
}

impl Pending {
    /// An empty model, stepping with `StepSettings`' defaults but for `dt`.
    pub fn new(integrator: IntegratorKind, dt: f64) -> Self {
        let s = sprung::StepSettings::with_dt(dt);
        Self {
            builder: ModelBuilder::new(),
            integrator,
            dt: s.dt,
            damping: s.damping,
            energy_tracking: s.energy_tracking,
            ops: Vec::new(),
        }
    }

    /// The settings the world is built with.
    pub fn settings(&self) -> sprung::StepSettings {
        sprung::StepSettings {
            dt: self.dt,
            damping: self.damping,
            energy_tracking: self.energy_tracking,
            ..sprung::StepSettings::default()
        }
    }

    /// Finalizes the model and builds the world with everything applied.
    pub fn build<R: PyReal>(&self) -> sprung::Result<World<R>> {
        let (model, state) = self.builder.clone().finalize::<R>()?;
        let mut w = World::with_settings(model, state, self.integrator, self.settings())?;
        for op in &self.ops {
            apply(op, &mut w)?;
        }
        Ok(w)
    }

    /// Adds the body of a parsed one-body scene fragment (`section` says which kind) and
    /// returns it; the hair's path and a mesh's pressure model become operations.
    pub fn add_body(&mut self, scene: &Scene, section: Section, what: &str) -> PyResult<BodyInfo> {
        let b = &mut self.builder;
        let first = b.particle_count();
        let err =
            |e: sprung::Error| pyo3::exceptions::PyValueError::new_err(format!("{what}: {e}"));
        let (name, kind, handle) = match section {
            Section::Ropes => {
                let d = &scene.ropes[0];
                (d.name.clone(), "rope", b.rope(d).map_err(err)?)
            }
            Section::Cloths => {
                let d = &scene.cloths[0];
                (d.name.clone(), "cloth", b.cloth(d).map_err(err)?)
            }
            Section::SoftBodies => {
                let spec = &scene.soft.soft_bodies[0];
                let handle = match spec {
                    SoftBodySpec::Lattice(d) => b.lattice(d),
                    SoftBodySpec::Mesh(d, _) => b.mesh(d),
                }
                .map_err(err)?;
                for &p in &scene.soft.pins {
                    b.pin(first + p);
                }
                if let SoftBodySpec::Mesh(d, Some(p)) = spec {
                    self.ops.push(Op::Pressure {
                        body: d.name.clone(),
                        nrt: p.nrt,
                        ambient: p.ambient,
                    });
                }
                let kind = match spec {
                    SoftBodySpec::Lattice(_) => "lattice",
                    SoftBodySpec::Mesh(..) => "mesh",
                };
                (spec.name().to_string(), kind, handle)
            }
            Section::Hair => {
                let h = &scene.soft.hair[0];
                let handle = b.hair(&h.desc).map_err(err)?;
                if let Some(keys) = &h.path {
                    let list = h.desc.roots(&handle).into_iter();
                    let list = list.map(|r| Attachment::path(r, keys.clone())).collect();
                    self.ops.push(Op::Attach(list));
                }
                (h.desc.name.clone(), "hair", handle)
            }
            _ => {
                return Err(pyo3::exceptions::PyValueError::new_err(format!(
                    "{what}: '{}' is not a body section",
                    section.key()
                )));
            }
        };
        for l in &scene.soft.limits {
            self.builder
                .set_spring_limits(handle.springs.clone(), Some(l.family), l.limits)
                .map_err(err)?;
        }
        let shape = match section {
            Section::Cloths => vec![scene.cloths[0].width, scene.cloths[0].height],
            Section::SoftBodies => match &scene.soft.soft_bodies[0] {
                SoftBodySpec::Lattice(d) => d.size.to_vec(),
                SoftBodySpec::Mesh(..) => vec![],
            },
            Section::Hair => {
                let d = &scene.soft.hair[0].desc;
                vec![d.strands, d.segments + 1]
            }
            _ => vec![],
        };
        Ok(BodyInfo {
            name,
            kind,
            particles: handle.particles,
            springs: handle.springs,
            shape,
        })
    }
}

/// A spring family by its scene name (`structural`, `shear`, `bending`, `custom`).
pub fn family(name: &str) -> PyResult<SpringFamily> {
    const ALL: [SpringFamily; 4] = [
        SpringFamily::Custom,
        SpringFamily::Structural,
        SpringFamily::Shear,
        SpringFamily::Bending,
    ];
    ALL.into_iter().find(|f| f.name() == name).ok_or_else(|| {
        pyo3::exceptions::PyValueError::new_err(format!(
            "unknown spring family '{name}'; expected one of: custom, structural, shear, bending"
        ))
    })
}

/// An ambient pressure: a number of pascals (>= 0) or `"rest"`.
pub fn ambient(a: &Bound<'_, PyAny>) -> PyResult<Ambient> {
    if let Ok(s) = a.extract::<String>() {
        return match s.as_str() {
            "rest" => Ok(Ambient::Rest),
            _ => Err(pyo3::exceptions::PyValueError::new_err(format!(
                "pressure ambient: expected a pressure in pascals (>= 0) or \"rest\", got '{s}'"
            ))),
        };
    }
    let p: f64 = a.extract().map_err(|_| {
        pyo3::exceptions::PyTypeError::new_err("pressure ambient: expected a number or \"rest\"")
    })?;
    if p.is_finite() && p >= 0.0 {
        Ok(Ambient::Pascals(p))
    } else {
        Err(pyo3::exceptions::PyValueError::new_err(format!(
            "pressure ambient: must be a finite number >= 0, got {p}"
        )))
    }
}
