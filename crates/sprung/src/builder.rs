//! Building a model: particles, springs, ropes and cloths, then [`ModelBuilder::finalize`].
//!
//! The builder takes `f64` inputs whatever the precision, validates everything at
//! `finalize` (masses, indices, finiteness) and computes rest lengths from the initial
//! positions where none is given (physics.md §6).

use crate::error::{Error, Result, finite3, non_negative, positive};
use crate::model::{Body, BodyKind, SpringFamily, SpringParams};

mod finalize;
mod hair;
mod lattice;
mod limits;
mod mesh;

pub use hair::{Curl, HairDesc, Scalp};
pub use lattice::LatticeDesc;
pub use mesh::MeshDesc;

/// A particle to add.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Particle {
    /// Position, metres.
    pub x: [f64; 3],
    /// Velocity, metres per second.
    pub v: [f64; 3],
    /// Mass, kilograms (> 0).
    pub mass: f64,
    /// Radius, metres (>= 0).
    pub radius: f64,
    /// Pinned: forces do not move it.
    pub pinned: bool,
}

impl Particle {
    /// A free particle of `mass` at rest at `x`, radius 0.
    #[must_use]
    pub fn at(x: [f64; 3], mass: f64) -> Self {
        Self {
            x,
            v: [0.0; 3],
            mass,
            radius: 0.0,
            pinned: false,
        }
    }
    /// The same particle with velocity `v`.
    #[must_use]
    pub fn with_velocity(mut self, v: [f64; 3]) -> Self {
        self.v = v;
        self
    }
    /// The same particle, pinned.
    #[must_use]
    pub fn pinned(mut self) -> Self {
        self.pinned = true;
        self
    }
}

/// A rope: `segments + 1` particles evenly along `start → end`.
#[derive(Clone, Debug, PartialEq)]
pub struct RopeDesc {
    /// Body name.
    pub name: String,
    /// First end, metres.
    pub start: [f64; 3],
    /// Last end, metres.
    pub end: [f64; 3],
    /// Number of neighbour springs (>= 1).
    pub segments: usize,
    /// Mass of each particle, kilograms.
    pub particle_mass: f64,
    /// Radius of each particle, metres.
    pub radius: f64,
    /// Neighbour springs.
    pub stretch: SpringParams,
    /// Optional bending springs i–i+2.
    pub bending: Option<SpringParams>,
    /// Pin the first particle.
    pub pin_start: bool,
    /// Pin the last particle.
    pub pin_end: bool,
}

/// A cloth: a `width × height` grid, particle `(i, j)` at `origin + i·spacing·u + j·spacing·v`.
#[derive(Clone, Debug, PartialEq)]
pub struct ClothDesc {
    /// Body name.
    pub name: String,
    /// Position of particle (0, 0), metres.
    pub origin: [f64; 3],
    /// Direction of increasing `i` (normalised by the builder).
    pub u: [f64; 3],
    /// Direction of increasing `j` (normalised by the builder).
    pub v: [f64; 3],
    /// Particles per row (>= 2).
    pub width: usize,
    /// Rows (>= 2).
    pub height: usize,
    /// Distance between neighbours, metres.
    pub spacing: f64,
    /// Mass of each particle, kilograms.
    pub particle_mass: f64,
    /// Radius of each particle, metres.
    pub radius: f64,
    /// Rows and columns.
    pub structural: SpringParams,
    /// Both diagonals of each cell.
    pub shear: Option<SpringParams>,
    /// Two apart along rows and columns.
    pub bending: Option<SpringParams>,
    /// Pinned particles as `(i, j)`.
    pub pins: Vec<(usize, usize)>,
}

impl ClothDesc {
    /// The benchmark cloth of bench/cloth.toml (`sprung bench cloth`, the criterion benches):
    /// an `n × n` grid 1 cm apart in the x–z plane, 1 g per particle, structural springs
    /// 50 N/m (0.01 N·s/m), shear 20 N/m (0.005 N·s/m), bending i–i+2 5 N/m, pinned at (0, 0)
    /// and (n − 1, 0). The caller adds gravity.
    #[must_use]
    pub fn bench(n: usize) -> Self {
        ClothDesc {
            name: "cloth".into(),
            origin: [0.0, 0.0, 0.0],
            u: [1.0, 0.0, 0.0],
            v: [0.0, 0.0, 1.0],
            width: n,
            height: n,
            spacing: 0.01,
            particle_mass: 0.001,
            radius: 0.0,
            structural: SpringParams::new(50.0, 0.01),
            shear: Some(SpringParams::new(20.0, 0.005)),
            bending: Some(SpringParams::new(5.0, 0.0)),
            pins: vec![(0, 0), (n.saturating_sub(1), 0)],
        }
    }
}

/// The particles, springs and triangles a body builder made.
#[derive(Clone, Debug, PartialEq)]
pub struct BodyHandle {
    /// Index of the body in `Model::bodies`.
    pub body: usize,
    /// Its particles.
    pub particles: std::ops::Range<usize>,
    /// Its springs.
    pub springs: std::ops::Range<usize>,
}

/// Collects particles, springs and bodies; [`finalize`](Self::finalize) checks and packs them.
#[derive(Clone, Debug, Default)]
pub struct ModelBuilder {
    particles: Vec<Particle>,
    /// Spring end points (an index that does not fit is an error on the spot).
    spring_ends: Vec<[u32; 2]>,
    /// Index of each spring's parameters in `params` (springs share few distinct ones).
    spring_params: Vec<u32>,
    /// The distinct spring parameters.
    params: Vec<SpringParams>,
    /// Rest lengths given explicitly, metres, as (spring, length) in spring order; every
    /// other spring rests at its initial distance (most builders' springs: kept sparse, since
    /// a large cloth would otherwise hold a column of NaNs).
    spring_rest: Vec<(u32, f64)>,
    spring_family: Vec<SpringFamily>,
    triangles: Vec<[u32; 3]>,
    bodies: Vec<Body>,
    /// Charges set with `set_charge`, by particle.
    charges: Vec<(usize, f64)>,
    /// The first error of a call that cannot fail on the spot; `finalize` returns it.
    error: Option<Error>,
    /// Yield, creep and break limits set with `set_spring_limits`, by spring.
    spring_limits: Vec<(usize, crate::plasticity::SpringLimits)>,
}

impl ModelBuilder {
    /// An empty builder.
    #[must_use]
    pub fn new() -> Self {
        Self::default()
    }

    /// Number of particles so far.
    #[must_use]
    pub fn particle_count(&self) -> usize {
        self.particles.len()
    }

    /// Number of springs so far.
    #[must_use]
    pub fn spring_count(&self) -> usize {
        self.spring_ends.len()
    }

    /// Adds a particle and returns its index.
    pub fn add_particle(&mut self, p: Particle) -> usize {
        self.particles.push(p);
        self.particles.len() - 1
    }

    /// Pins particle `i` (checked at `finalize`).
    pub fn pin(&mut self, i: usize) {
        if let Some(p) = self.particles.get_mut(i) {
            p.pinned = true;
        } else if self.error.is_none() {
            self.error = Some(Error::OutOfRange {
                what: "pin".into(),
                index: i,
                count: self.particles.len(),
            });
        }
    }

    /// Gives particle `i` the electric charge `q` coulombs (checked at `finalize`).
    pub fn set_charge(&mut self, i: usize, q: f64) {
        self.charges.push((i, q));
    }

    /// Adds a spring between `a` and `b`; `rest_length: None` takes the initial distance.
    pub fn add_spring(
        &mut self,
        a: usize,
        b: usize,
        params: SpringParams,
        rest_length: Option<f64>,
    ) -> usize {
        self.add_spring_of(a, b, params, rest_length, SpringFamily::Custom)
    }

    fn add_spring_of(
        &mut self,
        a: usize,
        b: usize,
        params: SpringParams,
        rest_length: Option<f64>,
        family: SpringFamily,
    ) -> usize {
        let s = self.spring_ends.len();
        let end = |i: usize| u32::try_from(i).unwrap_or(u32::MAX);
        if self.error.is_none() && (a >= u32::MAX as usize || b >= u32::MAX as usize) {
            self.error = Some(Error::OutOfRange {
                what: format!("spring {s} end"),
                index: a.max(b),
                count: self.particles.len(),
            });
        }
        if let Some(r) = rest_length.filter(|r| r.is_nan())
            && self.error.is_none()
        {
            self.error = non_negative(format!("spring {s} rest_length"), r).err();
        }
        // Builders repeat a handful of parameter sets: look among the last few.
        let same = |q: &SpringParams| {
            q.stiffness.to_bits() == params.stiffness.to_bits()
                && q.damping.to_bits() == params.damping.to_bits()
        };
        let k = match self.params.iter().rev().take(8).position(same) {
            Some(back) => self.params.len() - 1 - back,
            None => {
                self.params.push(params);
                self.params.len() - 1
            }
        };
        self.spring_ends.push([end(a), end(b)]);
        self.spring_params.push(k as u32);
        if let Some(r) = rest_length {
            self.spring_rest.push((s as u32, r));
        }
        self.spring_family.push(family);
        s
    }

    fn begin_body(&self) -> (usize, usize, usize) {
        (
            self.particles.len(),
            self.spring_ends.len(),
            self.triangles.len(),
        )
    }

    fn end_body(&mut self, name: &str, kind: BodyKind, start: (usize, usize, usize)) -> BodyHandle {
        let body = Body {
            name: name.to_string(),
            kind,
            particles: start.0..self.particles.len(),
            springs: start.1..self.spring_ends.len(),
            triangles: start.2..self.triangles.len(),
        };
        let handle = BodyHandle {
            body: self.bodies.len(),
            particles: body.particles.clone(),
            springs: body.springs.clone(),
        };
        self.bodies.push(body);
        handle
    }

    /// Adds a rope (physics.md §6): neighbour springs, optional bending springs i–i+2.
    pub fn rope(&mut self, d: &RopeDesc) -> Result<BodyHandle> {
        let what = |k: &str| format!("rope '{}' {k}", d.name);
        if d.segments < 1 {
            return Err(Error::invalid(
                what("segments"),
                format!("must be at least 1, got {}", d.segments),
            ));
        }
        finite3(what("start"), d.start)?;
        finite3(what("end"), d.end)?;
        positive(what("particle_mass"), d.particle_mass)?;
        non_negative(what("radius"), d.radius)?;
        let start = self.begin_body();
        let n = d.segments + 1;
        let first = self.particles.len();
        for k in 0..n {
            let s = k as f64 / d.segments as f64;
            let x = [0, 1, 2].map(|c| d.start[c] + (d.end[c] - d.start[c]) * s);
            let pinned = (k == 0 && d.pin_start) || (k == n - 1 && d.pin_end);
            self.add_particle(Particle {
                x,
                v: [0.0; 3],
                mass: d.particle_mass,
                radius: d.radius,
                pinned,
            });
        }
        for k in 0..n - 1 {
            self.add_spring_of(
                first + k,
                first + k + 1,
                d.stretch,
                None,
                SpringFamily::Structural,
            );
        }
        if let Some(bend) = d.bending {
            for k in 0..n.saturating_sub(2) {
                self.add_spring_of(first + k, first + k + 2, bend, None, SpringFamily::Bending);
            }
        }
        Ok(self.end_body(&d.name, BodyKind::Rope, start))
    }

    /// Adds a cloth grid (physics.md §6): structural, shear and bending springs, two
    /// triangles per cell, pins.
    pub fn cloth(&mut self, d: &ClothDesc) -> Result<BodyHandle> {
        let what = |k: &str| format!("cloth '{}' {k}", d.name);
        if d.width < 2 || d.height < 2 {
            return Err(Error::invalid(
                what("size"),
                format!(
                    "width and height must be at least 2, got {} x {}",
                    d.width, d.height
                ),
            ));
        }
        finite3(what("origin"), d.origin)?;
        positive(what("spacing"), d.spacing)?;
        positive(what("particle_mass"), d.particle_mass)?;
        non_negative(what("radius"), d.radius)?;
        let unit = |a: [f64; 3], k: &str| -> Result<[f64; 3]> {
            finite3(what(k), a)?;
            let l = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
            if l == 0.0 {
                return Err(Error::invalid(what(k), "must be a non-zero direction"));
            }
            Ok(a.map(|c| c / l))
        };
        let u = unit(d.u, "u")?;
        let v = unit(d.v, "v")?;
        for &(i, j) in &d.pins {
            if i >= d.width || j >= d.height {
                return Err(Error::invalid(
                    what("pins"),
                    format!(
                        "pin ({i}, {j}) is outside the {} x {} grid (i < {}, j < {})",
                        d.width, d.height, d.width, d.height
                    ),
                ));
            }
        }
        let start = self.begin_body();
        let first = self.particles.len();
        let (w, h) = (d.width, d.height);
        let id = |i: usize, j: usize| first + j * w + i;
        for j in 0..h {
            for i in 0..w {
                let (a, b) = (i as f64 * d.spacing, j as f64 * d.spacing);
                let x = [0, 1, 2].map(|c| d.origin[c] + a * u[c] + b * v[c]);
                self.add_particle(Particle {
                    x,
                    v: [0.0; 3],
                    mass: d.particle_mass,
                    radius: d.radius,
                    pinned: false,
                });
            }
        }
        for &(i, j) in &d.pins {
            self.particles[id(i, j)].pinned = true;
        }
        // Springs row by row, and within a row one family (one offset between the ends) at a
        // time: particles i..i+8 of a row joined to i+o..i+o+8 are eight springs whose ends
        // are both consecutive, which the spring sum loads and stores as whole vectors. Each
        // row's springs start at that row, which keeps the memory access local.
        for j in 0..h {
            for i in 0..w.saturating_sub(1) {
                let s = d.structural;
                self.add_spring_of(id(i, j), id(i + 1, j), s, None, SpringFamily::Structural);
            }
            if j + 1 < h {
                for i in 0..w {
                    let s = d.structural;
                    self.add_spring_of(id(i, j), id(i, j + 1), s, None, SpringFamily::Structural);
                }
            }
            if let (Some(s), true) = (d.shear, j + 1 < h) {
                for i in 0..w - 1 {
                    self.add_spring_of(id(i, j), id(i + 1, j + 1), s, None, SpringFamily::Shear);
                }
                for i in 0..w - 1 {
                    self.add_spring_of(id(i + 1, j), id(i, j + 1), s, None, SpringFamily::Shear);
                }
            }
            if let Some(bend) = d.bending {
                for i in 0..w.saturating_sub(2) {
                    self.add_spring_of(id(i, j), id(i + 2, j), bend, None, SpringFamily::Bending);
                }
                if j + 2 < h {
                    for i in 0..w {
                        self.add_spring_of(
                            id(i, j),
                            id(i, j + 2),
                            bend,
                            None,
                            SpringFamily::Bending,
                        );
                    }
                }
            }
        }
        for j in 0..h - 1 {
            for i in 0..w - 1 {
                let (a, b, c, e) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
                self.triangles.push([a as u32, b as u32, c as u32]);
                self.triangles.push([a as u32, c as u32, e as u32]);
            }
        }
        Ok(self.end_body(
            &d.name,
            BodyKind::Cloth {
                width: w,
                height: h,
            },
            start,
        ))
    }
}
