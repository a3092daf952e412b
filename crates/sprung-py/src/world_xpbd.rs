//! The XPBD solver's settings on a Python `World`: `set_xpbd(substeps, iterations, tethers,
//! compliance)`. Setting them makes the world's integrator "xpbd";
//! before the model is built they are kept and applied right after `World::new`.

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use sprung::{SpringFamily, World, XpbdSettings};

use crate::inner::PyReal;
use crate::ops::Op;
use crate::world::PyWorld;

/// The families a compliance may be given for, by name.
const FAMILIES: [SpringFamily; 4] = [
    SpringFamily::Structural,
    SpringFamily::Shear,
    SpringFamily::Bending,
    SpringFamily::Custom,
];

/// Most substeps or iterations (as in a scene file).
const MAX_COUNT: u32 = sprung_scene::MAX_SUBSTEPS as u32;

/// XPBD settings as given from Python, with a compliance per spring family.
#[derive(Clone, Debug, PartialEq)]
pub struct XpbdSpec {
    /// Substeps per step.
    pub substeps: u32,
    /// Iterations per substep.
    pub iterations: u32,
    /// Long-range attachments to the pins.
    pub tethers: bool,
    /// Chains (cloth rows and columns, ropes, strands) solved directly.
    pub chains: bool,
    /// Compliance α (m/N) of the families named; the others use 1/k.
    pub compliance: Vec<(SpringFamily, f64)>,
}

impl XpbdSpec {
    /// Applies the settings to `w` (which then runs the XPBD solver).
    pub fn apply<R: PyReal>(&self, w: &mut World<R>) -> sprung::Result<()> {
        let fam = &w.model().springs.family;
        let compliance = if self.compliance.is_empty() {
            Vec::new()
        } else {
            fam.iter()
                .map(|f| {
                    self.compliance
                        .iter()
                        .find(|(g, _)| g == f)
                        .map(|&(_, a)| a)
                })
                .collect()
        };
        w.set_xpbd(XpbdSettings {
            substeps: self.substeps,
            iterations: self.iterations,
            tethers: self.tethers,
            chains: self.chains,
            compliance,
        })
    }
}

/// Checks a count (substeps, iterations).
fn count(what: &str, n: i64) -> PyResult<u32> {
    if n < 1 || n > i64::from(MAX_COUNT) {
        return Err(PyValueError::new_err(format!(
            "{what}: must be an integer from 1 to {MAX_COUNT}, got {n}"
        )));
    }
    Ok(n as u32)
}

/// The compliances of a dict {family: α}.
fn compliances(d: Option<&Bound<'_, PyDict>>) -> PyResult<Vec<(SpringFamily, f64)>> {
    let names = || {
        FAMILIES
            .iter()
            .map(|f| f.name())
            .collect::<Vec<_>>()
            .join(", ")
    };
    let mut out = Vec::new();
    for (k, v) in d.into_iter().flat_map(|d| d.iter()) {
        let key: String = k.extract().map_err(|_| {
            PyValueError::new_err(format!(
                "compliance: keys are spring family names ({}), got {k}",
                names()
            ))
        })?;
        let family = FAMILIES
            .iter()
            .copied()
            .find(|f| f.name() == key)
            .ok_or_else(|| {
                PyValueError::new_err(format!(
                    "compliance: unknown spring family '{key}'; the families are {}",
                    names()
                ))
            })?;
        let a: f64 = v.extract().map_err(|_| {
            PyValueError::new_err(format!(
                "compliance['{key}']: must be a number of metres per newton, got {v}"
            ))
        })?;
        if !(a.is_finite() && a >= 0.0) {
            return Err(PyValueError::new_err(format!(
                "compliance['{key}']: must be finite and >= 0 (m/N; 0 is inextensible), got {a}"
            )));
        }
        out.push((family, a));
    }
    Ok(out)
}

#[pymethods]
impl PyWorld {
    /// Runs the world with the XPBD solver: `substeps` substeps per step, `iterations`
    /// projections per substep, `tethers` (long-range constraints: to the pins and along
    /// cloth rows and ropes) on or off, `chains` (the structural springs along cloth rows
    /// and columns, ropes and strands solved chain by chain, directly) on or off, and
    /// `compliance`, a dict {family: α in m/N}
    /// ("structural", "shear", "bending", "custom"; 0 is inextensible) for the families
    /// named (the others use α = 1/k).
    #[pyo3(signature = (substeps=1, iterations=1, tethers=false, compliance=None, chains=false))]
    fn set_xpbd(
        &mut self,
        substeps: i64,
        iterations: i64,
        tethers: bool,
        compliance: Option<&Bound<'_, PyDict>>,
        chains: bool,
    ) -> PyResult<()> {
        let spec = XpbdSpec {
            substeps: count("substeps", substeps)?,
            iterations: count("iterations", iterations)?,
            tethers,
            chains,
            compliance: compliances(compliance)?,
        };
        // Before the build the op is kept and the integrator set here; after it, the
        // engine's `set_xpbd` switches the integrator.
        self.push_op(Op::Xpbd(spec))?;
        if let crate::world::Stage::Building(p) = &mut self.stage {
            p.integrator = sprung::IntegratorKind::Xpbd;
        }
        Ok(())
    }
}
