//! What the model is made of: particles, springs, and bodies (the scene tables of ropes,
//! cloths, soft bodies and hair, parsed by the scene crate), meshes from arrays, and spring
//! limits. All of these only before the model is built.

use numpy::{PyReadonlyArray1, PyReadonlyArray2};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use sprung::{MeshDesc, Particle, SpringLimits, SpringParams};
use sprung_scene::Scene;

use crate::convert::{check_all, column, elements, rows};
use crate::errors;
use crate::fragment::{self, Section};
use crate::ops::Op;
use crate::pending::{BodyInfo, ambient, family};
use crate::world::PyWorld;

/// The one scene that `table` makes in `section`, errors named `what`.
pub(crate) fn parse(section: Section, table: &Bound<'_, PyDict>, what: &str) -> PyResult<Scene> {
    let t = fragment::table(table, what)?;
    fragment::parse(section, t, what).map_err(|e| errors::scene(e, Some(what)))
}

/// The name of the body in a one-body scene.
fn body_name(scene: &Scene, section: Section) -> Option<String> {
    match section {
        Section::Ropes => scene.ropes.first().map(|d| d.name.clone()),
        Section::Cloths => scene.cloths.first().map(|d| d.name.clone()),
        Section::SoftBodies => scene.soft.soft_bodies.first().map(|d| d.name().to_string()),
        Section::Hair => scene.soft.hair.first().map(|h| h.desc.name.clone()),
        _ => None,
    }
}

impl PyWorld {
    fn check_new_body(&self, name: &str, what: &str) -> PyResult<()> {
        if self.bodies.iter().any(|b| b.name == name) {
            return Err(PyValueError::new_err(format!(
                "{what}: a body called '{name}' already exists; body names must be unique"
            )));
        }
        Ok(())
    }

    fn add_info<'py>(&mut self, py: Python<'py>, info: BodyInfo) -> PyResult<Bound<'py, PyDict>> {
        let d = info.to_dict(py)?;
        self.bodies.push(info);
        Ok(d)
    }
}

#[pymethods]
impl PyWorld {
    /// Adds particles (rows of `x`); returns the index of the first.
    #[pyo3(signature = (x, v, mass, radius, pinned, charge))]
    fn _add_particles(
        &mut self,
        x: PyReadonlyArray2<f64>,
        v: Option<PyReadonlyArray2<f64>>,
        mass: PyReadonlyArray1<f64>,
        radius: PyReadonlyArray1<f64>,
        pinned: PyReadonlyArray1<bool>,
        charge: PyReadonlyArray1<f64>,
    ) -> PyResult<usize> {
        let x = rows(&x, None, "add_particles x")?;
        let n = x.len();
        let v = match v {
            Some(v) => rows(&v, Some(n), "add_particles v")?,
            None => vec![[0.0; 3]; n],
        };
        let mass = column(&mass, n, "add_particles mass")?;
        check_all(
            &mass,
            "add_particles mass",
            "a positive finite number of kg",
            |m| m > 0.0,
        )?;
        let radius = column(&radius, n, "add_particles radius")?;
        check_all(
            &radius,
            "add_particles radius",
            "a finite number of metres >= 0",
            |r| r >= 0.0,
        )?;
        let pinned = column(&pinned, n, "add_particles pinned")?;
        let charge = column(&charge, n, "add_particles charge")?;
        check_all(
            &charge,
            "add_particles charge",
            "a finite number of coulombs",
            |_| true,
        )?;
        let b = &mut self.pending("add_particles")?.builder;
        let first = b.particle_count();
        for i in 0..n {
            let p = Particle {
                x: x[i],
                v: v[i],
                mass: mass[i],
                radius: radius[i],
                pinned: pinned[i],
            };
            let k = b.add_particle(p);
            if charge[i] != 0.0 {
                b.set_charge(k, charge[i]);
            }
        }
        Ok(first)
    }

    /// Adds springs between the particle pairs (rows of `pairs`); a NaN rest length means the
    /// current distance. Returns the index of the first spring.
    fn _add_springs(
        &mut self,
        pairs: PyReadonlyArray2<i64>,
        stiffness: PyReadonlyArray1<f64>,
        rest_length: PyReadonlyArray1<f64>,
        damping: PyReadonlyArray1<f64>,
    ) -> PyResult<usize> {
        let n = self.particle_count();
        let pairs = elements::<2>(&pairs, n, "add_springs pairs")?;
        let m = pairs.len();
        let k = column(&stiffness, m, "add_springs stiffness")?;
        check_all(
            &k,
            "add_springs stiffness",
            "a finite number of N/m >= 0",
            |k| k >= 0.0,
        )?;
        let d = column(&damping, m, "add_springs damping")?;
        check_all(
            &d,
            "add_springs damping",
            "a finite number of N·s/m >= 0",
            |d| d >= 0.0,
        )?;
        let rest = column(&rest_length, m, "add_springs rest_length")?;
        let given: Vec<f64> = rest.iter().copied().filter(|r| !r.is_nan()).collect();
        check_all(
            &given,
            "add_springs rest_length",
            "a finite number of metres >= 0 (or None)",
            |r| r >= 0.0,
        )?;
        if let Some(s) = pairs.iter().position(|p| p[0] == p[1]) {
            return Err(PyValueError::new_err(format!(
                "add_springs pairs: spring {s} joins particle {} to itself",
                pairs[s][0]
            )));
        }
        let b = &mut self.pending("add_springs")?.builder;
        let first = b.spring_count();
        for s in 0..m {
            let r = (!rest[s].is_nan()).then_some(rest[s]);
            let [a, c] = pairs[s];
            b.add_spring(a as usize, c as usize, SpringParams::new(k[s], d[s]), r);
        }
        Ok(first)
    }

    /// Adds the body of a scene table: `section` is "ropes", "cloths", "soft_bodies" or "hair".
    fn _add_body<'py>(
        &mut self,
        py: Python<'py>,
        section: &str,
        table: &Bound<'py, PyDict>,
        what: &str,
    ) -> PyResult<Bound<'py, PyDict>> {
        let section = Section::from_key(section)?;
        self.pending(what)?;
        let scene = parse(section, table, what)?;
        let name = body_name(&scene, section)
            .ok_or_else(|| PyValueError::new_err(format!("{what}: the table made no body")))?;
        self.check_new_body(&name, what)?;
        let info = self.pending(what)?.add_body(&scene, section, what)?;
        self.add_info(py, info)
    }

    /// Adds a mesh body from vertex and element arrays (see `World.add_mesh`).
    #[allow(clippy::too_many_arguments)]
    #[pyo3(signature = (vertices, triangles, tetrahedra, name, particle_mass, radius, velocity, structural, bending=None, pressure=None))]
    fn _add_mesh<'py>(
        &mut self,
        py: Python<'py>,
        vertices: PyReadonlyArray2<f64>,
        triangles: PyReadonlyArray2<i64>,
        tetrahedra: PyReadonlyArray2<i64>,
        name: String,
        particle_mass: f64,
        radius: f64,
        velocity: [f64; 3],
        structural: (f64, f64),
        bending: Option<(f64, f64)>,
        pressure: Option<(f64, Bound<'py, PyAny>)>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let what = "add_mesh";
        self.check_new_body(&name, what)?;
        let vertices = rows(&vertices, None, "add_mesh vertices")?;
        let n = vertices.len();
        let d = MeshDesc {
            name: name.clone(),
            triangles: elements::<3>(&triangles, n, "add_mesh triangles")?,
            tetrahedra: elements::<4>(&tetrahedra, n, "add_mesh tetrahedra")?,
            vertices,
            particle_mass,
            radius,
            velocity,
            structural: SpringParams::new(structural.0, structural.1),
            bending: bending.map(|b| SpringParams::new(b.0, b.1)),
        };
        let pressure = match pressure {
            None => None,
            Some((nrt, a)) => {
                if !(nrt.is_finite() && nrt > 0.0) {
                    return Err(PyValueError::new_err(format!(
                        "add_mesh pressure nrt: must be a positive finite number of joules, got {nrt}"
                    )));
                }
                Some((nrt, ambient(&a)?))
            }
        };
        let p = self.pending(what)?;
        let handle = p
            .builder
            .mesh(&d)
            .map_err(|e| PyValueError::new_err(format!("{what}: {e}")))?;
        if let Some((nrt, ambient)) = pressure {
            p.ops.push(Op::Pressure {
                body: name.clone(),
                nrt,
                ambient,
            });
        }
        let info = BodyInfo {
            name,
            kind: "mesh",
            particles: handle.particles,
            springs: handle.springs,
            shape: vec![],
        };
        self.add_info(py, info)
    }

    /// Gives the springs of `body` (of `family`, or all) yield, creep and break limits.
    #[pyo3(signature = (body, family=None, yield_strain=f64::INFINITY, creep_rate=f64::INFINITY, max_plastic_strain=f64::INFINITY, break_strain=f64::INFINITY))]
    fn set_spring_limits(
        &mut self,
        body: &str,
        family: Option<&str>,
        yield_strain: f64,
        creep_rate: f64,
        max_plastic_strain: f64,
        break_strain: f64,
    ) -> PyResult<()> {
        let what = "set_spring_limits";
        let fam = family.map(self::family).transpose()?;
        let Some(b) = self.bodies.iter().find(|b| b.name == body) else {
            let known: Vec<&str> = self.bodies.iter().map(|b| b.name.as_str()).collect();
            return Err(PyValueError::new_err(format!(
                "{what}: unknown body '{body}'; expected one of: {}",
                known.join(", ")
            )));
        };
        let springs = b.springs.clone();
        let limits = SpringLimits {
            yield_strain,
            creep_rate,
            max_plastic_strain,
            break_strain,
        };
        let p = self.pending(what)?;
        p.builder
            .set_spring_limits(springs, fam, limits)
            .map_err(errors::core)
    }
}
