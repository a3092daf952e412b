//! Pressure of a gas enclosed by a closed surface (physics.md §6, soft body): an ideal gas
//! at constant temperature, P = nRT/V, against an ambient pressure P_a.
//!
//! With the faces oriented outward, V = Σ_faces p_a·(p_b × p_c)/6 (signed volume). Each face
//! of area A and outward unit normal n̂ gets f = (P − P_a)·A·n̂ = (P − P_a)·(p_b − p_a) ×
//! (p_c − p_a)/2, shared equally by its three particles. This is −∂U/∂p for the potential
//! U = −nRT·ln(V/V₀) + P_a·(V − V₀), which is reported as the `pressure` energy term.
//! Faces are fixed when the force is made (a torn surface keeps its faces). Deterministic:
//! per-face forces into a scratch array, then each particle gathers its faces in order.

use super::{Force, ForceContext};
use crate::error::{Error, Result};
use crate::model::{Incidence, Model};
use crate::parallel;
use crate::real::{Real, Vec3, Vector3};

/// The ambient pressure a [`Pressure`] pushes against.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Ambient {
    /// A fixed pressure, pascals (0: vacuum, the pure P = nRT/V model).
    Pascals(f64),
    /// nRT/V₀: the built shape is in equilibrium with no spring stretched.
    Rest,
}

/// The enclosed-gas force on a closed surface.
#[derive(Clone, Debug)]
pub struct Pressure<R: Real> {
    faces: Vec<[u32; 3]>,
    /// nRT, joules (> 0).
    nrt: f64,
    /// Ambient pressure P_a, pascals.
    ambient: f64,
    /// Enclosed volume at creation V₀, cubic metres.
    rest_volume: f64,
    /// Faces of each particle, in face order (entries are face indices).
    incidence: Incidence,
    per_face: Vec<Vec3<R>>,
}

/// Signed volume of a closed triangle surface, m³ (positive when faces point outward).
#[must_use]
pub fn enclosed_volume<R: Real>(faces: &[[u32; 3]], x: &[Vec3<R>]) -> f64 {
    parallel::sum(faces.len(), |f| {
        let [a, b, c] = faces[f].map(|i| x[i as usize]);
        a.dot(b.cross(c)).as_f64() / 6.0
    })
}

impl<R: Real> Pressure<R> {
    /// The pressure of gas with `nrt` joules (n·R·T) inside the closed surface `faces` at
    /// positions `x`; faces pointing inward are flipped.
    pub fn new(faces: Vec<[u32; 3]>, x: &[Vec3<R>], nrt: f64, ambient: Ambient) -> Result<Self> {
        if !(nrt.is_finite() && nrt > 0.0) {
            return Err(Error::invalid(
                "pressure nrt",
                format!("must be a positive number of joules, got {nrt}"),
            ));
        }
        if let Some(f) = faces
            .iter()
            .find(|f| f.iter().any(|&i| i as usize >= x.len()))
        {
            return Err(Error::invalid(
                "pressure faces",
                format!("face {f:?} names a particle that does not exist"),
            ));
        }
        let mut faces = faces;
        let mut v0 = enclosed_volume::<R>(&faces, x);
        if v0 < 0.0 {
            faces.iter_mut().for_each(|f| f.swap(1, 2));
            v0 = -v0;
        }
        let scale = faces.len().max(1) as f64;
        if v0.is_nan() || v0 <= 1e-12 * scale || faces.len() < 4 {
            return Err(Error::invalid(
                "pressure faces",
                format!("do not enclose a volume (V = {v0} m³): the surface must be closed"),
            ));
        }
        let ambient = match ambient {
            Ambient::Pascals(p) if p.is_finite() && p >= 0.0 => p,
            Ambient::Pascals(p) => {
                return Err(Error::invalid(
                    "pressure ambient",
                    format!("must be >= 0 Pa, got {p}"),
                ));
            }
            Ambient::Rest => nrt / v0,
        };
        let incidence = face_incidence(x.len(), &faces);
        Ok(Self {
            faces,
            nrt,
            ambient,
            rest_volume: v0,
            incidence,
            per_face: Vec::new(),
        })
    }

    /// The pressure of the gas inside the triangles of body `name` of `model`.
    pub fn for_body(
        model: &Model<R>,
        x: &[Vec3<R>],
        name: &str,
        nrt: f64,
        ambient: Ambient,
    ) -> Result<Self> {
        let body = model
            .body(name)
            .ok_or_else(|| Error::invalid("pressure body", format!("no body called '{name}'")))?;
        Self::new(
            model.triangles[body.triangles.clone()].to_vec(),
            x,
            nrt,
            ambient,
        )
    }

    /// Enclosed volume at creation V₀, m³.
    #[must_use]
    pub fn rest_volume(&self) -> f64 {
        self.rest_volume
    }

    /// The faces, oriented outward.
    #[must_use]
    pub fn faces(&self) -> &[[u32; 3]] {
        &self.faces
    }

    /// Net pressure P − P_a at volume `v`, pascals (V clamped above 0).
    #[must_use]
    pub fn net_pressure(&self, v: f64) -> f64 {
        self.nrt / v.max(1e-9 * self.rest_volume) - self.ambient
    }
}

/// For each particle, its faces in order: `entries[offsets[i]..offsets[i + 1]]` are face indices.
fn face_incidence(n: usize, faces: &[[u32; 3]]) -> Incidence {
    let mut count = vec![0u32; n + 1];
    for f in faces {
        for &i in f {
            count[i as usize + 1] += 1;
        }
    }
    for i in 0..n {
        count[i + 1] += count[i];
    }
    let offsets = count.clone();
    let mut fill = count;
    let mut entries = vec![0u32; faces.len() * 3];
    for (k, f) in faces.iter().enumerate() {
        for &i in f {
            entries[fill[i as usize] as usize] = k as u32;
            fill[i as usize] += 1;
        }
    }
    Incidence { offsets, entries }
}

impl<R: Real> Force<R> for Pressure<R> {
    fn name(&self) -> &str {
        "pressure"
    }

    fn accumulate(&mut self, ctx: &ForceContext<R>, f: &mut [Vec3<R>]) {
        let x = ctx.x;
        let p = R::lit(self.net_pressure(enclosed_volume::<R>(&self.faces, x)) / 6.0);
        self.per_face.resize(self.faces.len(), Vec3::<R>::ZERO);
        let faces = &self.faces;
        // (p_b − p_a) × (p_c − p_a) = 2·A·n̂; one third of (P − P_a)·A·n̂ per particle.
        parallel::for_each(&mut self.per_face, |k, out| {
            let [a, b, c] = faces[k].map(|i| x[i as usize]);
            *out = (b - a).cross(c - a) * p;
        });
        let (per_face, inc) = (&self.per_face, &self.incidence);
        parallel::for_each(f, |i, fi| {
            let (lo, hi) = (inc.offsets[i] as usize, inc.offsets[i + 1] as usize);
            let mut sum = Vec3::<R>::ZERO;
            for &k in &inc.entries[lo..hi] {
                sum += per_face[k as usize];
            }
            *fi += sum;
        });
    }

    fn potential_energy(&self, ctx: &ForceContext<R>) -> Option<f64> {
        let v = enclosed_volume::<R>(&self.faces, ctx.x).max(1e-9 * self.rest_volume);
        Some(-self.nrt * (v / self.rest_volume).ln() + self.ambient * (v - self.rest_volume))
    }

    fn as_any(&self) -> &dyn std::any::Any {
        self
    }
}
