//! The model: everything the forces read but never change. Only the stages of `World::step`
//! after integration change it: attachments (inv_mass of kinematic and released particles),
//! plasticity (rest lengths) and breaking (springs, triangles, incidence, body ranges).
//!
//! Particle attributes are one contiguous array each (structure of arrays). A particle with
//! `inv_mass == 0` is pinned or kinematic: forces do not move it (physics.md §1 notation).

use crate::error::{Error, Result};
use crate::real::Real;
use crate::spring_plan::SpringPlan;

/// The role a spring plays in a body; each family of a body has its own parameters.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum SpringFamily {
    /// A spring added one by one.
    Custom = 0,
    /// Rope neighbours, cloth rows and columns.
    Structural = 1,
    /// Cloth diagonals.
    Shear = 2,
    /// Two apart: rope i–i+2, cloth i–i+2 along rows and columns.
    Bending = 3,
}

impl SpringFamily {
    /// The lower-case name used in scene files.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            SpringFamily::Custom => "custom",
            SpringFamily::Structural => "structural",
            SpringFamily::Shear => "shear",
            SpringFamily::Bending => "bending",
        }
    }
}

/// Stiffness and damping of a spring (physics.md §4).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpringParams {
    /// Hooke stiffness k, newtons per metre.
    pub stiffness: f64,
    /// Spring damping k_D along the spring, newton-seconds per metre.
    pub damping: f64,
}

impl SpringParams {
    /// Stiffness `k` (N/m) and damping `k_d` (N·s/m).
    #[must_use]
    pub fn new(stiffness: f64, damping: f64) -> Self {
        Self { stiffness, damping }
    }
}

/// All springs, one array per attribute. Spring `s` joins particles `a[s]` and `b[s]`.
#[derive(Clone, Debug, Default)]
pub struct Springs<R: Real> {
    /// First particle.
    pub a: Vec<u32>,
    /// Second particle.
    pub b: Vec<u32>,
    /// Rest length ℓ, metres.
    pub rest_length: Vec<R>,
    /// Stiffness k, N/m.
    pub stiffness: Vec<R>,
    /// Damping k_D, N·s/m.
    pub damping: Vec<R>,
    /// Family of each spring.
    pub family: Vec<SpringFamily>,
    /// Yield, creep and break limits of each spring (physics.md §6); empty when no spring
    /// has any (see `crate::plasticity`).
    pub limits: Vec<crate::plasticity::SpringLimits>,
    /// Rest length ℓ₀ as built, metres, for the plastic-strain cap; empty when `limits` is.
    pub rest_length0: Vec<R>,
    /// The stable id of each spring: its index when the model was made, which it keeps when
    /// springs before it break and are removed (ids increase with the index, and a broken
    /// spring's id is never reused). Empty until a spring is removed: then spring `s` has
    /// id `s`. Read it with [`Springs::id`]; [`Springs::index_of`] goes back.
    pub id: Vec<u32>,
}

impl<R: Real> Springs<R> {
    /// Number of springs.
    #[must_use]
    pub fn len(&self) -> usize {
        self.a.len()
    }
    /// Whether there are no springs.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.a.is_empty()
    }
    /// The stable id of spring `s` (see [`Springs::id`](Springs#structfield.id)).
    #[must_use]
    pub fn id(&self, s: usize) -> u32 {
        self.id.get(s).copied().unwrap_or(s as u32)
    }
    /// The index now of the spring with stable id `id`, if it is still there.
    #[must_use]
    pub fn index_of(&self, id: u32) -> Option<usize> {
        if self.id.is_empty() {
            return ((id as usize) < self.len()).then_some(id as usize);
        }
        self.id.binary_search(&id).ok()
    }
}

/// For each particle, its springs in a fixed order (compressed rows), so that forces are
/// gathered per particle: no two tasks ever write the same particle, and the sum is always
/// taken in the same order, whatever the thread count.
#[derive(Clone, Debug, Default)]
pub struct Incidence {
    /// `entries[offsets[i]..offsets[i + 1]]` are the springs of particle `i`.
    pub offsets: Vec<u32>,
    /// Spring index shifted left by one; the low bit is 1 where the particle is the spring's `b`.
    pub entries: Vec<u32>,
}

impl Incidence {
    /// Builds the incidence of `n` particles from spring end points, springs in index order.
    #[must_use]
    pub fn build(n: usize, a: &[u32], b: &[u32]) -> Self {
        let mut count = vec![0u32; n + 1];
        for (&i, &j) in a.iter().zip(b) {
            count[i as usize + 1] += 1;
            count[j as usize + 1] += 1;
        }
        for i in 0..n {
            count[i + 1] += count[i];
        }
        let offsets = count.clone();
        let mut fill = count;
        let mut entries = vec![0u32; a.len() * 2];
        for (s, (&i, &j)) in a.iter().zip(b).enumerate() {
            let s = s as u32;
            entries[fill[i as usize] as usize] = s << 1;
            fill[i as usize] += 1;
            entries[fill[j as usize] as usize] = (s << 1) | 1;
            fill[j as usize] += 1;
        }
        Self { offsets, entries }
    }
}

/// What kind of body a range of particles is.
#[derive(Clone, Debug, PartialEq)]
pub enum BodyKind {
    /// Particles added one by one.
    Particles,
    /// A rope of `n` particles along a polyline.
    Rope,
    /// A `width × height` cloth grid, row-major: particle `(i, j)` is `first + j·width + i`.
    Cloth {
        /// Particles per row.
        width: usize,
        /// Rows.
        height: usize,
    },
    /// Strands rooted on a scalp: `strands` ropes of `per_strand` particles, root first.
    Hair {
        /// Number of strands.
        strands: usize,
        /// Particles per strand.
        per_strand: usize,
    },
    /// An `nx × ny × nz` lattice: particle `(i, j, k)` is `first + (k·ny + j)·nx + i`.
    Lattice {
        /// Particles along x, y, z.
        size: [usize; 3],
    },
    /// A surface or tetrahedral mesh whose edges are springs; particle `v` is vertex `v`.
    Mesh,
}

/// A named group of particles, springs and triangles that a builder made together.
#[derive(Clone, Debug)]
pub struct Body {
    /// Name given by the user (scene files refer to bodies by it).
    pub name: String,
    /// What it is.
    pub kind: BodyKind,
    /// Its particles.
    pub particles: std::ops::Range<usize>,
    /// Its springs.
    pub springs: std::ops::Range<usize>,
    /// Its triangles.
    pub triangles: std::ops::Range<usize>,
}

/// Everything a step reads and never changes.
#[derive(Clone, Debug)]
pub struct Model<R: Real> {
    /// Mass m_i, kilograms (also kept for pinned particles, for reports).
    pub mass: Vec<R>,
    /// Inverse mass w_i = 1/m_i; 0 for pinned or kinematic particles.
    pub inv_mass: Vec<R>,
    /// Radius, metres (collision, buoyancy and drawing).
    pub radius: Vec<R>,
    /// Electric charge q_i, coulombs (0 for most particles).
    pub charge: Vec<R>,
    /// Springs.
    pub springs: Springs<R>,
    /// Springs of each particle, built when first asked for ([`Model::incidence`]).
    incidence: std::sync::OnceLock<Incidence>,
    /// The chunks the spring sum runs in ([`Model::spring_plan`]).
    spring_plan: SpringPlan,
    /// Triangles of cloths (rendering, wind).
    pub triangles: Vec<[u32; 3]>,
    /// The bodies the builder made.
    pub bodies: Vec<Body>,
}

impl<R: Real> Model<R> {
    /// A model of these particles and springs (and, for drawing and wind, triangles and
    /// bodies), checked as [`Model::validate`] checks it: one entry per particle in `mass`,
    /// `inv_mass`, `radius` and `charge`, one per spring in each spring array, spring ends
    /// and triangle corners that are particle indices, and finite values in range. The
    /// error names the first thing wrong and what is allowed.
    pub fn from_parts(
        mass: Vec<R>,
        inv_mass: Vec<R>,
        radius: Vec<R>,
        charge: Vec<R>,
        springs: Springs<R>,
        triangles: Vec<[u32; 3]>,
        bodies: Vec<Body>,
    ) -> Result<Self> {
        let mut model = Self {
            mass,
            inv_mass,
            radius,
            charge,
            springs,
            incidence: std::sync::OnceLock::new(),
            spring_plan: SpringPlan::default(),
            triangles,
            bodies,
        };
        model.validate()?;
        model.rebuild_topology();
        Ok(model)
    }

    /// Checks what the step relies on and a user can change through the public fields:
    /// - `mass`, `inv_mass`, `radius` and `charge` have one entry per particle (at most
    ///   2³¹ − 1 particles); every mass is finite and > 0, every inverse mass finite and
    ///   >= 0 (0: pinned), every radius finite and >= 0, every charge finite;
    /// - `springs.b`, `rest_length`, `stiffness`, `damping` and `family` have one entry per
    ///   spring of `springs.a` (`limits` and `rest_length0` one each or none); every end is a
    ///   particle index, the two ends differ; rest lengths, stiffnesses and dampings are
    ///   finite and >= 0;
    /// - every triangle corner is a particle index, and every body's ranges lie within the
    ///   particles, springs and triangles.
    ///
    /// [`World::new`](crate::World::new) calls it (the spring sum reads particles by the
    /// spring ends without checking each read, which is sound only because of this).
    pub fn validate(&self) -> Result<()> {
        let n = self.mass.len();
        if n > u32::MAX as usize / 2 {
            return Err(Error::invalid(
                "model",
                format!("at most {} particles are supported, got {n}", u32::MAX / 2),
            ));
        }
        let count = |what: &str, len: usize, per: &str, want: usize| {
            if len == want {
                Ok(())
            } else {
                Err(Error::invalid(
                    "model",
                    format!("{what} has {len} entries but there are {want} {per} (one entry each)"),
                ))
            }
        };
        count("inv_mass", self.inv_mass.len(), "particles", n)?;
        count("radius", self.radius.len(), "particles", n)?;
        count("charge", self.charge.len(), "particles", n)?;
        let sp = &self.springs;
        let m = sp.a.len();
        count("springs.b", sp.b.len(), "springs", m)?;
        count("springs.rest_length", sp.rest_length.len(), "springs", m)?;
        count("springs.stiffness", sp.stiffness.len(), "springs", m)?;
        count("springs.damping", sp.damping.len(), "springs", m)?;
        count("springs.family", sp.family.len(), "springs", m)?;
        if !sp.limits.is_empty() || !sp.rest_length0.is_empty() {
            count("springs.limits", sp.limits.len(), "springs", m)?;
            count("springs.rest_length0", sp.rest_length0.len(), "springs", m)?;
        }
        if !sp.id.is_empty() {
            count("springs.id", sp.id.len(), "springs", m)?;
            if let Some(s) = (1..m).find(|&s| sp.id[s] <= sp.id[s - 1]) {
                return Err(Error::invalid(
                    format!("spring {s} id"),
                    format!(
                        "ids must increase with the index, got {} after {}",
                        sp.id[s],
                        sp.id[s - 1]
                    ),
                ));
            }
        }
        let bad = |what: String, allowed: &str, x: R| {
            Err(Error::invalid(what, format!("must be {allowed}, got {x}")))
        };
        for i in 0..n {
            let (w, r, q) = (self.inv_mass[i], self.radius[i], self.charge[i]);
            if !(self.mass[i].is_finite() && self.mass[i] > R::zero()) {
                return bad(
                    format!("particle {i} mass"),
                    "a positive finite number",
                    self.mass[i],
                );
            }
            if !(w.is_finite() && w >= R::zero()) {
                return bad(
                    format!("particle {i} inv_mass"),
                    "a finite number >= 0 (0: pinned)",
                    w,
                );
            }
            if !(r.is_finite() && r >= R::zero()) {
                return bad(format!("particle {i} radius"), "a finite number >= 0", r);
            }
            if !q.is_finite() {
                return bad(format!("particle {i} charge"), "finite", q);
            }
        }
        for s in 0..m {
            check_spring_ends(s, sp.a[s] as usize, sp.b[s] as usize, n)?;
            let params = [
                ("rest_length", sp.rest_length[s]),
                ("stiffness", sp.stiffness[s]),
                ("damping", sp.damping[s]),
            ];
            for (what, x) in params {
                if !(x.is_finite() && x >= R::zero()) {
                    return bad(format!("spring {s} {what}"), "a finite number >= 0", x);
                }
            }
        }
        for (t, tri) in self.triangles.iter().enumerate() {
            if let Some(&i) = tri.iter().find(|&&i| i as usize >= n) {
                return Err(Error::OutOfRange {
                    what: format!("triangle {t} corner"),
                    index: i as usize,
                    count: n,
                });
            }
        }
        for body in &self.bodies {
            let ranges = [
                ("particles", &body.particles, n),
                ("springs", &body.springs, m),
                ("triangles", &body.triangles, self.triangles.len()),
            ];
            for (what, r, total) in ranges {
                if r.start > r.end || r.end > total {
                    return Err(Error::invalid(
                        format!("body '{}' {what}", body.name),
                        format!("range {r:?} must lie within 0..{total}"),
                    ));
                }
            }
        }
        Ok(())
    }

    /// The springs of each particle (built on first use).
    pub fn incidence(&self) -> &Incidence {
        self.incidence.get_or_init(|| {
            Incidence::build(self.particle_count(), &self.springs.a, &self.springs.b)
        })
    }

    /// The chunks and runs the spring sum follows (see [`crate::spring_plan`]).
    #[must_use]
    pub fn spring_plan(&self) -> &SpringPlan {
        &self.spring_plan
    }

    /// Rebuilds what is derived from the spring end points and parameters (the incidence and
    /// the spring plan): call after adding, removing or reconnecting springs, or changing
    /// their stiffness or damping. [`World::new`](crate::World::new) calls it, after
    /// [`Model::validate`].
    ///
    /// # Panics
    /// If a spring end is not a particle index (which [`Model::validate`] reports as an
    /// error: call it first after changing the ends by hand).
    pub fn rebuild_topology(&mut self) {
        self.incidence = std::sync::OnceLock::new();
        let sp = &self.springs;
        self.spring_plan = SpringPlan::build(
            self.particle_count(),
            &sp.a,
            &sp.b,
            &sp.stiffness,
            &sp.damping,
        );
    }

    /// Number of particles.
    #[must_use]
    pub fn particle_count(&self) -> usize {
        self.inv_mass.len()
    }
    /// Whether particle `i` is pinned (forces do not move it).
    #[must_use]
    pub fn is_pinned(&self, i: usize) -> bool {
        self.inv_mass[i] == R::zero()
    }
    /// The body called `name`.
    #[must_use]
    pub fn body(&self, name: &str) -> Option<&Body> {
        self.bodies.iter().find(|b| b.name == name)
    }
}

/// Spring `s` joining particles `a` and `b` of `n`: both ends exist and differ (the builder and
/// `Model::validate` share this check, and the unchecked reads of the spring sum rely on it).
pub(crate) fn check_spring_ends(s: usize, a: usize, b: usize, n: usize) -> Result<()> {
    if a >= n || b >= n {
        return Err(Error::OutOfRange {
            what: format!("spring {s} end"),
            index: if a >= n { a } else { b },
            count: n,
        });
    }
    if a == b {
        return Err(Error::invalid(
            format!("spring {s}"),
            format!("joins particle {a} to itself"),
        ));
    }
    Ok(())
}
