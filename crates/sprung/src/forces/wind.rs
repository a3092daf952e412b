//! Wind (physics.md §4): air moving at v_wind(t) pushes on what it meets.
//!
//! A triangle of `Model::triangles` with area A and unit normal n, relative air velocity
//! u = v_wind − v_triangle (v_triangle the mean of its corners), feels
//! f = ½·ρ·C·A·(n·u)·|u|·n, shared equally by its three particles: (n·u)·n is the part of u
//! along the normal whichever way n points, so a flag face-on gets the most and edge-on
//! nothing. A particle in no triangle (a lone particle) with exposed area A feels
//! f = ½·ρ·C·A·|u|·u.
//!
//! Deterministic: each triangle's force goes into a scratch array (parallel over triangles),
//! then each particle sums its triangles in a fixed order through a particle → triangle
//! incidence built once. The wind's power Σ f·v is reported as input: it adds energy (or
//! takes it, when the cloth outruns the air).

use std::sync::OnceLock;

use super::control::interpolate;
use super::{Force, ForceContext};
use crate::error::{Error, Result, finite3, non_negative};
use crate::model::Model;
use crate::parallel;
use crate::real::{Real, Vec3, Vector3, vec3_from};

/// A sinusoidal gust: amplitude·sin(2π·frequency·t + phase).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Gust {
    /// Amplitude, m/s (a vector: the gust's direction).
    pub amplitude: [f64; 3],
    /// Frequency, Hz (>= 0).
    pub frequency: f64,
    /// Phase, radians.
    pub phase: f64,
}

/// Parameters of the wind.
#[derive(Clone, Debug, PartialEq)]
pub struct WindParams {
    /// Base wind velocity, m/s.
    pub velocity: [f64; 3],
    /// Keyframed velocity added to the base: `(t, v)` with t strictly increasing, linear in
    /// between, held before the first and after the last key. Empty: none.
    pub keyframes: Vec<(f64, [f64; 3])>,
    /// Sinusoidal gusts added on top.
    pub gusts: Vec<Gust>,
    /// Air density ρ, kg/m³ (1.2 at sea level).
    pub density: f64,
    /// Drag coefficient C (about 1 for a flat plate face-on).
    pub drag_coefficient: f64,
    /// Exposed area of each lone particle, m²; `None`: π·r² from `Model::radius`.
    pub particle_area: Option<f64>,
}

impl WindParams {
    /// A constant wind `velocity` (m/s) in sea-level air (ρ = 1.2 kg/m³, C = 1).
    #[must_use]
    pub fn constant(velocity: [f64; 3]) -> Self {
        Self {
            velocity,
            keyframes: Vec::new(),
            gusts: Vec::new(),
            density: 1.2,
            drag_coefficient: 1.0,
            particle_area: None,
        }
    }

    /// The wind velocity at time `t`, m/s: base + keyframes + gusts.
    #[must_use]
    pub fn velocity_at(&self, t: f64) -> [f64; 3] {
        let mut v = self.velocity;
        if !self.keyframes.is_empty() {
            let k = interpolate(&self.keyframes, t);
            v = [0, 1, 2].map(|c| v[c] + k[c]);
        }
        for g in &self.gusts {
            let s = (std::f64::consts::TAU * g.frequency * t + g.phase).sin();
            v = [0, 1, 2].map(|c| v[c] + g.amplitude[c] * s);
        }
        v
    }

    /// Checks every number; keyframe times must increase strictly.
    pub fn validate(&self) -> Result<()> {
        finite3("wind velocity", self.velocity)?;
        non_negative("wind density", self.density)?;
        non_negative("wind drag_coefficient", self.drag_coefficient)?;
        if let Some(a) = self.particle_area {
            non_negative("wind particle_area", a)?;
        }
        for (k, &(t, v)) in self.keyframes.iter().enumerate() {
            finite3(format!("wind keyframe {k}"), v)?;
            if !t.is_finite() {
                return Err(Error::invalid(
                    format!("wind keyframe {k} time"),
                    format!("must be finite, got {t}"),
                ));
            }
            if k > 0 && t <= self.keyframes[k - 1].0 {
                return Err(Error::invalid(
                    "wind keyframes",
                    format!(
                        "times must increase strictly, got {} then {t}",
                        self.keyframes[k - 1].0
                    ),
                ));
            }
        }
        for (k, g) in self.gusts.iter().enumerate() {
            finite3(format!("wind gust {k} amplitude"), g.amplitude)?;
            non_negative(format!("wind gust {k} frequency"), g.frequency)?;
            if !g.phase.is_finite() {
                return Err(Error::invalid(
                    format!("wind gust {k} phase"),
                    format!("must be finite, got {}", g.phase),
                ));
            }
        }
        Ok(())
    }
}

/// Each particle's triangles (compressed rows, in triangle order) and the lone particles.
#[derive(Debug, Default)]
struct TriangleIncidence {
    particles: usize,
    triangles: usize,
    offsets: Vec<u32>,
    entries: Vec<u32>,
    lone: Vec<u32>,
}

impl TriangleIncidence {
    fn build(n: usize, tris: &[[u32; 3]]) -> Self {
        let mut offsets = vec![0u32; n + 1];
        for t in tris {
            for &p in t {
                offsets[p as usize + 1] += 1;
            }
        }
        for i in 0..n {
            offsets[i + 1] += offsets[i];
        }
        let mut fill = offsets.clone();
        let mut entries = vec![0u32; 3 * tris.len()];
        for (k, t) in tris.iter().enumerate() {
            for &p in t {
                entries[fill[p as usize] as usize] = k as u32;
                fill[p as usize] += 1;
            }
        }
        let lone = (0..n as u32)
            .filter(|&i| offsets[i as usize] == offsets[i as usize + 1])
            .collect();
        Self {
            particles: n,
            triangles: tris.len(),
            offsets,
            entries,
            lone,
        }
    }

    fn fits<R: Real>(&self, m: &Model<R>) -> bool {
        self.particles == m.particle_count() && self.triangles == m.triangles.len()
    }
}

/// Wind on cloth triangles and lone particles.
#[derive(Debug)]
pub struct Wind<R: Real> {
    params: WindParams,
    incidence: OnceLock<TriangleIncidence>,
    /// Force on each triangle, newtons (scratch).
    tri_force: Vec<Vec3<R>>,
}

impl<R: Real> Wind<R> {
    /// Wind with `params` (checked).
    pub fn new(params: WindParams) -> Result<Self> {
        params.validate()?;
        Ok(Self {
            params,
            incidence: OnceLock::new(),
            tri_force: Vec::new(),
        })
    }

    /// The parameters.
    #[must_use]
    pub fn params(&self) -> &WindParams {
        &self.params
    }

    /// The force on triangle `tri`, newtons: ½·ρ·C·A·(n·u)·|u|·n.
    #[must_use]
    pub fn triangle_force(&self, t: f64, x: &[Vec3<R>], v: &[Vec3<R>], tri: [u32; 3]) -> Vec3<R> {
        let half_rho_c = R::lit(0.5 * self.params.density * self.params.drag_coefficient);
        triangle_force::<R>(
            half_rho_c,
            vec3_from::<R>(self.params.velocity_at(t)),
            x,
            v,
            tri,
        )
    }

    /// The incidence of `m`, built on first use (or a fresh one for another model).
    fn with_incidence<T>(&self, m: &Model<R>, f: impl FnOnce(&TriangleIncidence) -> T) -> T {
        let inc = self
            .incidence
            .get_or_init(|| TriangleIncidence::build(m.particle_count(), &m.triangles));
        if inc.fits(m) {
            f(inc)
        } else {
            f(&TriangleIncidence::build(m.particle_count(), &m.triangles))
        }
    }

    /// ½·ρ·C·A of a lone particle of radius `radius`, kg/m.
    fn particle_coefficient(&self, radius: R) -> R {
        let r = radius.as_f64();
        let area = self
            .params
            .particle_area
            .unwrap_or(std::f64::consts::PI * r * r);
        R::lit(0.5 * self.params.density * self.params.drag_coefficient * area)
    }
}

/// ½ρC·A·(n·u)·|u|·n for one triangle, with `k` = ½ρC and `wind` the air velocity.
fn triangle_force<R: Real>(
    k: R,
    wind: Vec3<R>,
    x: &[Vec3<R>],
    v: &[Vec3<R>],
    tri: [u32; 3],
) -> Vec3<R> {
    let [a, b, c] = tri.map(|p| p as usize);
    let cross = (x[b] - x[a]).cross(x[c] - x[a]);
    let twice_area = cross.length();
    if twice_area == R::zero() {
        return Vec3::<R>::ZERO;
    }
    let n = cross / twice_area;
    let u = wind - (v[a] + v[b] + v[c]) / R::lit(3.0);
    n * (k * twice_area * R::lit(0.5) * n.dot(u) * u.length())
}

impl<R: Real> Force<R> for Wind<R> {
    fn name(&self) -> &str {
        "wind"
    }

    fn accumulate(&mut self, ctx: &ForceContext<R>, f: &mut [Vec3<R>]) {
        let m = ctx.model;
        if !self.incidence.get().is_some_and(|inc| inc.fits(m)) {
            self.incidence =
                OnceLock::from(TriangleIncidence::build(m.particle_count(), &m.triangles));
        }
        let k = R::lit(0.5 * self.params.density * self.params.drag_coefficient);
        let wind = vec3_from::<R>(self.params.velocity_at(ctx.t));
        let (x, v) = (ctx.x, ctx.v);
        self.tri_force.clear();
        self.tri_force.resize(m.triangles.len(), Vec3::<R>::ZERO);
        parallel::for_each(&mut self.tri_force, |t, ft| {
            *ft = triangle_force::<R>(k, wind, x, v, m.triangles[t])
        });
        let (Some(inc), tf) = (self.incidence.get(), &self.tri_force) else {
            return;
        };
        let third = R::one() / R::lit(3.0);
        parallel::for_each(f, |i, fi| {
            let (lo, hi) = (inc.offsets[i] as usize, inc.offsets[i + 1] as usize);
            if lo == hi {
                return;
            }
            let mut sum = Vec3::<R>::ZERO;
            for &t in &inc.entries[lo..hi] {
                sum += tf[t as usize];
            }
            *fi += sum * third;
        });
        for &i in &inc.lone {
            let i = i as usize;
            let u = wind - v[i];
            f[i] += u * (self.particle_coefficient(m.radius[i]) * u.length());
        }
    }

    fn input_power(&self, ctx: &ForceContext<R>) -> f64 {
        let m = ctx.model;
        let k = R::lit(0.5 * self.params.density * self.params.drag_coefficient);
        let wind = vec3_from::<R>(self.params.velocity_at(ctx.t));
        let (x, v) = (ctx.x, ctx.v);
        // Σ_corners (f/3)·v_corner = f·v_mean; a pinned corner has v = 0 and takes no work.
        let moving = |p: u32| {
            if m.inv_mass[p as usize] == R::zero() {
                Vec3::<R>::ZERO
            } else {
                v[p as usize]
            }
        };
        let tris = parallel::sum(m.triangles.len(), |t| {
            let tri = m.triangles[t];
            let f = triangle_force::<R>(k, wind, x, v, tri);
            (f.dot(moving(tri[0]) + moving(tri[1]) + moving(tri[2])) / R::lit(3.0)).as_f64()
        });
        let lone = self.with_incidence(m, |inc| {
            let mut p = 0.0;
            for &i in &inc.lone {
                let u = wind - moving(i);
                let f = u * (self.particle_coefficient(m.radius[i as usize]) * u.length());
                p += f.dot(moving(i)).as_f64();
            }
            p
        });
        tris + lone
    }

    fn is_external(&self) -> bool {
        true
    }

    fn as_any(&self) -> &dyn std::any::Any {
        self
    }
}
