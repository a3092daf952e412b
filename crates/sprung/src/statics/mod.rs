//! The static problem (physics.md §8): the rest state of a pinned structure, where the net
//! force on every free particle is zero, found two ways.
//!
//! - [`StaticMethod::Damped`] (statics/damped.rs): the world's own explicit step
//!   (symplectic Euler, contacts included) with velocity damping kept critical for the
//!   slowest mode, until the residual is below the tolerance (dynamic relaxation, §8.2).
//! - [`StaticMethod::Newton`] (statics/newton.rs): Newton's method on the total potential
//!   energy, the springs' Hessian solved inexactly (Eisenstat–Walker) by block-Jacobi
//!   conjugate gradients restricted to what the colliders allow (statics/pcg.rs,
//!   statics/contact.rs), with a mass-proportional shift and a projected backtracking line
//!   search; the frictionless rest state (§8.3).
//!
//! The residual (§8.1) is the largest net force, in newtons, on a free particle at rest,
//! leaving out what a collider the particle touches can push back (its normal part into the
//! collider and, within the static friction cone, its tangential part).
//!
//! [`solve`] checks first that there is a rest state to find (§8.4), leaves the world where
//! it was (time, integrator, dt, damping) but for its positions, set to the rest state found,
//! and its velocities, set to zero.

mod contact;
mod damped;
mod newton;
mod pcg;

use crate::choice::Choice;
use std::time::Instant;

use glam::DVec3;

use crate::error::{Error, Result};
use crate::real::{Real, Vec3, Vector3, to_f64, vec3_from};
use crate::world::World;

/// How to find the rest state.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StaticMethod {
    /// Explicit steps with critical velocity damping (dynamic relaxation).
    Damped,
    /// Newton's method on the potential energy, with a line search.
    Newton,
}

impl Choice for StaticMethod {
    const WHAT: &'static str = "static method";
    const ALL: &'static [Self] = &[StaticMethod::Damped, StaticMethod::Newton];

    fn name(self) -> &'static str {
        match self {
            StaticMethod::Damped => "damped",
            StaticMethod::Newton => "newton",
        }
    }
}

impl StaticMethod {
    /// The method's name ([`Choice::name`]).
    #[must_use]
    pub fn name(self) -> &'static str {
        Choice::name(self)
    }

    /// The method called `name` ([`Choice::parse`]).
    pub fn from_name(name: &str) -> Result<Self> {
        Self::parse(name)
    }

    /// The default cap: iterations for Newton, steps for damping.
    #[must_use]
    pub fn default_max_iterations(self) -> u64 {
        match self {
            StaticMethod::Damped => 1_000_000,
            StaticMethod::Newton => 200,
        }
    }
}

/// Settings of [`solve`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StaticSettings {
    /// Stop when the residual (the largest net force on a free particle, N) is at most this.
    pub tolerance: f64,
    /// At most this many Newton iterations or damped steps; `None`: the method's default.
    pub max_iterations: Option<u64>,
}

impl Default for StaticSettings {
    fn default() -> Self {
        Self {
            tolerance: 1e-6,
            max_iterations: None,
        }
    }
}

impl StaticSettings {
    /// Checks that the tolerance is a finite number > 0 and the cap at least 1.
    pub fn validate(&self) -> Result<()> {
        if !(self.tolerance.is_finite() && self.tolerance > 0.0) {
            return Err(Error::invalid(
                "solve tolerance",
                format!(
                    "must be a finite force in newtons > 0, got {}",
                    self.tolerance
                ),
            ));
        }
        if self.max_iterations == Some(0) {
            return Err(Error::invalid(
                "solve max_iterations",
                "must be at least 1, got 0",
            ));
        }
        Ok(())
    }
}

/// What [`solve`] found.
#[derive(Clone, Debug, PartialEq)]
pub struct StaticResult {
    /// The method.
    pub method: StaticMethod,
    /// Whether the residual reached the tolerance within the cap.
    pub converged: bool,
    /// Newton iterations, or damped steps.
    pub iterations: u64,
    /// Conjugate-gradient iterations over all Newton iterations (0 for damping).
    pub linear_iterations: u64,
    /// The residual at the end: the largest net force on a free particle, N (§8.1).
    pub residual: f64,
    /// The particle with that largest force.
    pub residual_particle: usize,
    /// The residual at the end with every collider taken as frictionless, N: at most the
    /// tolerance where friction is not what holds the rest state (Newton's always is).
    pub frictionless_residual: f64,
    /// The potential energy at the end, J (every force's that has one).
    pub potential_energy: f64,
    /// The damped step's dt, s (`None` for Newton).
    pub dt: Option<f64>,
    /// Wall-clock time of the solve, s.
    pub wall_seconds: f64,
    /// The positions at the end, m.
    pub positions: Vec<[f64; 3]>,
}

impl StaticResult {
    /// `Ok` if it converged; otherwise the error saying what the residual reached.
    pub fn check(&self, tolerance: f64) -> Result<()> {
        if self.converged {
            return Ok(());
        }
        let what = match self.method {
            StaticMethod::Damped => "steps",
            StaticMethod::Newton => "iterations",
        };
        Err(Error::Unsupported {
            integrator: self.method.name(),
            message: format!(
                "did not converge in {} {what}: the residual reached {:.3e} N (particle {}), above the tolerance {tolerance:e} N; raise --max-iterations or the tolerance",
                self.iterations, self.residual, self.residual_particle
            ),
        })
    }
}

/// Finds the rest state of `world` by `method` (module docs; physics.md §8). Errors before
/// solving for a world with no rest state (§8.4), particle–particle collisions, and, for
/// Newton, moving colliders or a force without a potential that acts at rest (Newton takes
/// fixed colliders as frictionless one-sided constraints, §8.3); a run that does not
/// converge is `Ok` with `converged: false` ([`StaticResult::check`]).
pub fn solve<R: Real>(
    world: &mut World<R>,
    method: StaticMethod,
    settings: &StaticSettings,
) -> Result<StaticResult> {
    settings.validate()?;
    check_solvable(world, method)?;
    let cap = settings
        .max_iterations
        .unwrap_or(method.default_max_iterations());
    let started = Instant::now();
    let kind = world.integrator();
    let (dt, damping, energy) = (
        world.dt(),
        world.damping(),
        world.settings().energy_tracking,
    );
    let snapshot = world.snapshot();
    let outcome = world.without_events(|w| match method {
        StaticMethod::Damped => damped::relax(w, settings.tolerance, cap),
        StaticMethod::Newton => newton::minimise(w, settings.tolerance, cap),
    });
    // Back to the world's own settings and clock, then at the rest state.
    world.set_integrator(kind);
    world.set_dt(dt)?;
    world.set_damping(damping)?;
    world.set_energy_tracking(energy);
    world.restore(&snapshot)?;
    let outcome = outcome?;
    let x: Vec<Vec3<R>> = outcome
        .x
        .iter()
        .map(|p| vec3_from::<R>(p.to_array()))
        .collect();
    world.set_positions(&x)?;
    world.set_velocities(&vec![Vec3::<R>::ZERO; x.len()])?;
    let potential_energy = world.static_potential(&x);
    let mut f = vec![DVec3::ZERO; x.len()];
    world.rest_forces(&x, &mut Vec::new(), &mut f);
    let frictionless_residual = residual(world, &x, &f, false).0;
    Ok(StaticResult {
        method,
        converged: outcome.converged,
        iterations: outcome.iterations,
        linear_iterations: outcome.linear_iterations,
        residual: outcome.residual.0,
        residual_particle: outcome.residual.1,
        frictionless_residual,
        potential_energy,
        dt: outcome.dt,
        wall_seconds: started.elapsed().as_secs_f64(),
        positions: outcome.x.iter().map(|p| p.to_array()).collect(),
    })
}

/// What a method hands back to [`solve`].
struct Outcome {
    x: Vec<DVec3>,
    /// Residual at most the tolerance (and, damped, the motion too).
    converged: bool,
    iterations: u64,
    linear_iterations: u64,
    /// The residual (N) and its particle.
    residual: (f64, usize),
    dt: Option<f64>,
}

/// The checks before solving (physics.md §8.4).
fn check_solvable<R: Real>(world: &mut World<R>, method: StaticMethod) -> Result<()> {
    if world.particle_collisions().is_some() {
        return Err(Error::Unsupported {
            integrator: "solve",
            message: "particle-particle collisions ([collisions]) are impulses between particles, not forces the static residual can balance; remove them to solve for the rest state".into(),
        });
    }
    if method == StaticMethod::Newton {
        if let Some((i, c)) = world
            .colliders()
            .iter()
            .enumerate()
            .find(|(_, c)| c.is_moving())
        {
            return Err(Error::Unsupported {
                integrator: "newton",
                message: format!(
                    "collider {i} '{}' ({}) moves along keyframes, so there is no one surface for a rest state to lie on; Newton's method takes fixed colliders only: remove its keyframes or use the damped method",
                    c.name,
                    c.shape.type_name()
                ),
            });
        }
        if let Some(name) = world.force_without_potential() {
            return Err(Error::Unsupported {
                integrator: "newton",
                message: format!(
                    "the force '{name}' pushes particles at rest but has no potential energy, so Newton's method has nothing to minimise; use the damped method"
                ),
            });
        }
    }
    if world.colliders().is_empty() {
        check_held(world)?;
    }
    Ok(())
}

/// With no collider, every group of free particles joined by springs must be held by a
/// spring to a pinned particle, or feel no net force: otherwise it falls forever.
fn check_held<R: Real>(world: &mut World<R>) -> Result<()> {
    let model = world.model();
    let n = model.particle_count();
    let free: Vec<bool> = model.inv_mass.iter().map(|w| *w != R::zero()).collect();
    // Union-find over the springs between free particles; `held` marks a group with a
    // spring to a pinned particle.
    let mut parent: Vec<usize> = (0..n).collect();
    fn root(parent: &mut [usize], mut i: usize) -> usize {
        while parent[i] != i {
            parent[i] = parent[parent[i]];
            i = parent[i];
        }
        i
    }
    let sp = &model.springs;
    let mut touches_pin = vec![false; n];
    for s in 0..sp.len() {
        let (a, b) = (sp.a[s] as usize, sp.b[s] as usize);
        match (free[a], free[b]) {
            (true, true) => {
                let (ra, rb) = (root(&mut parent, a), root(&mut parent, b));
                parent[ra.max(rb)] = ra.min(rb);
            }
            (true, false) => touches_pin[a] = true,
            (false, true) => touches_pin[b] = true,
            (false, false) => {}
        }
    }
    let pinned_any = free.iter().any(|f| !f);
    let mut held = vec![false; n];
    let mut members = vec![0usize; n];
    for i in (0..n).filter(|&i| free[i]) {
        let r = root(&mut parent, i);
        held[r] |= touches_pin[i];
        members[r] += 1;
    }
    let x = world.positions().to_vec();
    let mut f = vec![DVec3::ZERO; n];
    world.rest_forces(&x, &mut Vec::new(), &mut f);
    let mut net = vec![DVec3::ZERO; n];
    for i in (0..n).filter(|&i| free[i]) {
        net[root(&mut parent, i)] += f[i];
    }
    let scale = f.iter().map(|v| v.length()).fold(0.0, f64::max);
    for r in (0..n).filter(|&r| free[r] && parent[r] == r && !held[r]) {
        let total = net[r].length();
        // Internal forces (springs, pairwise) cancel in the sum up to rounding.
        if total <= 1e-9 * scale.max(f64::MIN_POSITIVE) * members[r] as f64 {
            continue;
        }
        let message = if !pinned_any {
            format!(
                "the scene has no pinned particle and no collider: a net force of {total:.4} N pulls it (gravity?), so it falls forever and has no rest state; pin a particle or add a collider"
            )
        } else {
            format!(
                "particle {r} and the {} free particles joined to it by springs are held by no pin and no collider: a net force of {total:.4} N pulls them, so they fall forever and have no rest state; pin one of them, join them to a pin or add a collider",
                members[r] - 1
            )
        };
        return Err(Error::Unsupported {
            integrator: "solve",
            message,
        });
    }
    Ok(())
}

/// The residual (physics.md §8.1) of the net forces `f` at positions `x`: the largest
/// |f_i| over free particles, less what the colliders touched can take (with `friction`, the
/// tangential part within the static friction cone too; without, the normal part only: the
/// frictionless problem Newton's method solves); and its particle.
fn residual<R: Real>(world: &World<R>, x: &[Vec3<R>], f: &[DVec3], friction: bool) -> (f64, usize) {
    let model = world.model();
    let t = world.time();
    let shapes: Vec<_> = world
        .colliders()
        .iter()
        .map(|c| {
            (
                c.shape_at(t),
                if friction {
                    c.material.static_friction
                } else {
                    0.0
                },
            )
        })
        .collect();
    let mut worst = (0.0, 0);
    for (i, fi) in f.iter().enumerate() {
        if model.inv_mass[i] == R::zero() {
            continue;
        }
        let p = DVec3::from(to_f64::<R>(x[i]));
        let r = model.radius[i].as_f64();
        let mut fi = *fi;
        for (shape, mu) in &shapes {
            let (dist, n) = shape.distance(p, DVec3::ZERO);
            if !contact::touches(dist, r, p) {
                continue;
            }
            let fn_ = fi.dot(n);
            if fn_ >= 0.0 {
                continue;
            }
            let ft = fi - n * fn_;
            let slip = (ft.length() - mu * -fn_).max(0.0);
            fi = if slip > 0.0 {
                ft * (slip / ft.length())
            } else {
                DVec3::ZERO
            };
        }
        let m = fi.length();
        // (A NaN force is the worst.)
        if m > worst.0 || m.is_nan() {
            worst = (m, i);
        }
    }
    worst
}

#[cfg(test)]
mod contact_tests;
#[cfg(test)]
mod tests;
