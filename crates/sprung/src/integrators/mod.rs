//! Integrators (physics.md §2): one file each, selectable by name.
//!
//! An integrator never computes forces itself: it asks [`System::acceleration`] for
//! a(t, x, v) and updates the state. Each one owns what it stores beyond positions
//! (leapfrog's staggered velocity, verlet's previous positions, cached accelerations),
//! and converts to and from whole-step velocities, so that impulses, teleports, energy
//! and output are the same whatever the integrator.

mod boris;
pub(crate) mod cg;
mod euler;
mod implicit_euler;
mod kept;
mod leapfrog;
mod reversible_leapfrog;
mod rk4;
mod system;
mod velocity_verlet;
mod verlet;

pub use boris::Boris;
pub use euler::{Euler, EulerMethod, SymplecticEuler};
pub use implicit_euler::{ImplicitEuler, SolverReport, SolverSettings};
// The spring blocks and the conjugate-gradient solve, shared with the static solver.
pub(crate) use implicit_euler::{Work as PcgWork, gather, spring_stiffness};
pub use leapfrog::Leapfrog;
pub use reversible_leapfrog::{GRID_BITS, ReversibleLeapfrog, check_reversible, grid_spacing};
pub use rk4::Rk4;
pub use system::{Finite, FusedStep, System};
pub use velocity_verlet::VelocityVerlet;
pub use verlet::Verlet;

use crate::choice::Choice;
use crate::error::Result;
use crate::parallel;
use crate::real::{Real, Vec3, Vector3};
use crate::snapshot::{SnapshotReader, SnapshotWriter};
use crate::state::{State, VelocityLayout};

/// The integrators by name.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum IntegratorKind {
    /// Forward (explicit) Euler: order 1, gains energy.
    Euler,
    /// Semi-implicit Euler: order 1, symplectic.
    SymplecticEuler,
    /// Leapfrog with a staggered velocity: order 2, symplectic, reversible.
    Leapfrog,
    /// Velocity Verlet: order 2, symplectic.
    VelocityVerlet,
    /// Position (Störmer) Verlet: order 2, symplectic, reversible.
    Verlet,
    /// Classic Runge–Kutta: order 4, not symplectic.
    Rk4,
    /// Boris pusher (drift–kick–drift): order 2; rotates velocities exactly in a magnetic field.
    Boris,
    /// Implicit (backward) Euler, one Newton step per dt with a conjugate-gradient solve:
    /// order 1, dissipative, stable for stiff springs at any ω·dt.
    ImplicitEuler,
    /// XPBD with substeps: springs as compliant constraints, stable for any stiffness.
    Xpbd,
    /// Leapfrog on an integer grid (Levesque and Verlet 1993): order 2, symplectic, and
    /// reversible bit for bit for forces of positions alone.
    ReversibleLeapfrog,
}

impl Choice for IntegratorKind {
    const WHAT: &'static str = "integrator";
    const ALL: &'static [Self] = &IntegratorKind::ALL;

    fn name(self) -> &'static str {
        match self {
            IntegratorKind::Euler => "euler",
            IntegratorKind::SymplecticEuler => "symplectic_euler",
            IntegratorKind::Leapfrog => "leapfrog",
            IntegratorKind::VelocityVerlet => "velocity_verlet",
            IntegratorKind::Verlet => "verlet",
            IntegratorKind::Rk4 => "rk4",
            IntegratorKind::Boris => "boris",
            IntegratorKind::ImplicitEuler => "implicit_euler",
            IntegratorKind::Xpbd => "xpbd",
            IntegratorKind::ReversibleLeapfrog => "reversible_leapfrog",
        }
    }
}

impl IntegratorKind {
    /// Every integrator, in the order of physics.md §2.
    pub const ALL: [IntegratorKind; 10] = [
        IntegratorKind::Euler,
        IntegratorKind::SymplecticEuler,
        IntegratorKind::Leapfrog,
        IntegratorKind::VelocityVerlet,
        IntegratorKind::Verlet,
        IntegratorKind::Rk4,
        IntegratorKind::Boris,
        IntegratorKind::ImplicitEuler,
        IntegratorKind::Xpbd,
        IntegratorKind::ReversibleLeapfrog,
    ];

    /// The name used in scene files and on the command line ([`Choice::name`]).
    #[must_use]
    pub fn name(self) -> &'static str {
        Choice::name(self)
    }

    /// All names.
    #[must_use]
    pub fn names() -> Vec<&'static str> {
        <Self as Choice>::names()
    }

    /// The integrator called `name`, or an error listing the allowed names.
    pub fn from_name(name: &str) -> Result<Self> {
        Self::parse(name)
    }

    /// Order of the global error.
    #[must_use]
    pub fn order(self) -> u32 {
        match self {
            IntegratorKind::Euler
            | IntegratorKind::SymplecticEuler
            | IntegratorKind::ImplicitEuler
            | IntegratorKind::Xpbd => 1,
            IntegratorKind::Leapfrog
            | IntegratorKind::VelocityVerlet
            | IntegratorKind::Verlet
            | IntegratorKind::Boris
            | IntegratorKind::ReversibleLeapfrog => 2,
            IntegratorKind::Rk4 => 4,
        }
    }

    /// Whether the method is symplectic (bounded energy error for ω·dt < 2).
    #[must_use]
    pub fn is_symplectic(self) -> bool {
        !matches!(
            self,
            IntegratorKind::Euler
                | IntegratorKind::Rk4
                | IntegratorKind::ImplicitEuler
                | IntegratorKind::Xpbd
        )
    }

    /// Whether its step is the fused pass (`System::fused_step`: the spring sum and the
    /// particle update in one pass over each chunk) when the fused step is on: symplectic
    /// Euler and Euler. Their one force evaluation per step is at the state the step starts
    /// from, fused or not.
    #[must_use]
    pub fn is_fused(self) -> bool {
        matches!(
            self,
            IntegratorKind::SymplecticEuler | IntegratorKind::Euler
        )
    }

    /// Force evaluations per step.
    #[must_use]
    pub fn evaluations_per_step(self) -> u32 {
        if self == IntegratorKind::Rk4 { 4 } else { 1 }
    }

    /// A new integrator of this kind.
    #[must_use]
    pub fn create<R: Real>(self) -> Box<dyn Integrator<R>> {
        match self {
            IntegratorKind::Euler => Box::new(Euler::default()),
            IntegratorKind::SymplecticEuler => Box::new(SymplecticEuler::default()),
            IntegratorKind::Leapfrog => Box::new(Leapfrog::default()),
            IntegratorKind::VelocityVerlet => Box::new(VelocityVerlet::default()),
            IntegratorKind::Verlet => Box::new(Verlet::default()),
            IntegratorKind::Rk4 => Box::new(Rk4::default()),
            IntegratorKind::Boris => Box::new(Boris::default()),
            IntegratorKind::ImplicitEuler => Box::new(ImplicitEuler::default()),
            IntegratorKind::Xpbd => Box::new(crate::xpbd::Xpbd::default()),
            IntegratorKind::ReversibleLeapfrog => Box::new(ReversibleLeapfrog::default()),
        }
    }
}

impl std::fmt::Display for IntegratorKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// One time-stepping method. Called by `World`; users pick one by [`IntegratorKind`].
pub trait Integrator<R: Real>: Send + Sync {
    /// Which integrator this is.
    fn kind(&self) -> IntegratorKind;

    /// Takes `state.x` and whole-step velocities in `state.v` and builds what this
    /// integrator stores (leapfrog: the staggered velocity; verlet: the previous positions).
    /// The default is for integrators that store whole-step velocities: nothing to build
    /// but forgetting what was cached ([`invalidate`](Self::invalidate)).
    fn start(&mut self, _sys: &mut System<R>, state: &mut State<R>, _dt: R) {
        state.layout = VelocityLayout::WholeStep;
        state.x_prev.clear();
        self.invalidate();
    }

    /// Advances positions and stored velocities by `dt` from time `state.t` (the world then
    /// advances `state.t`). `damping` is the velocity factor c of this step (1 = none),
    /// applied as physics.md §2 and §3 say. Says whether it checked the new state for
    /// non-finite values on the way.
    fn step(&mut self, sys: &mut System<R>, state: &mut State<R>, dt: R, damping: R) -> Finite;

    /// Forgets what it keeps from the last step's force evaluation (an acceleration, a
    /// velocity change), because positions or velocities changed since. Default: nothing
    /// kept.
    fn invalidate(&mut self) {}

    /// Writes the whole-step velocity at `state.t` into `out` (physics.md §2). Default:
    /// `state.v` is the whole-step velocity.
    fn velocity(&mut self, _sys: &mut System<R>, state: &State<R>, _dt: R, out: &mut [Vec3<R>]) {
        out.copy_from_slice(&state.v);
    }

    /// Changes particle `i`'s whole-step velocity by `dv` (an impulse J/m, physics.md §5).
    /// Default: `state.v` is the whole-step velocity.
    fn add_velocity(&mut self, state: &mut State<R>, i: usize, dv: Vec3<R>, _dt: R) {
        state.v[i] += dv;
        self.invalidate();
    }

    /// Sets particle `i`'s position to `x` and its whole-step velocity to `v` after a stage
    /// after integration moved it (a contact, an attachment), with no force evaluation:
    /// what the integrator keeps from the step's evaluation is reused for that particle,
    /// and the next step's evaluation sees the new positions. (An exact restart would cost
    /// one more evaluation per step in every scene with contact; the difference is the
    /// change of the particle's acceleration over the stage's small displacement, for one
    /// step.) Default: whole-step velocities stored, nothing to rebuild.
    fn set_particle(
        &mut self,
        _sys: &mut System<R>,
        state: &mut State<R>,
        i: usize,
        x: Vec3<R>,
        v: Vec3<R>,
        _dt: R,
    ) {
        state.x[i] = x;
        state.v[i] = v;
    }

    /// Moves particle `i` by `d`, keeping its velocity (a teleport, physics.md §5).
    fn teleport(&mut self, state: &mut State<R>, i: usize, d: Vec3<R>) {
        state.x[i] += d;
        self.invalidate();
    }

    /// Changes the step from `old` to `new` keeping positions and whole-step velocities.
    /// Default: nothing stored depends on dt.
    fn change_dt(
        &mut self,
        _sys: &mut System<R>,
        _state: &mut State<R>,
        _old: R,
        _new: R,
    ) -> Result<()> {
        Ok(())
    }

    /// Reverses time exactly in what this integrator stores, if it can (the reversible
    /// leapfrog: V ← −(V + A)); returns whether it did. Default: `false`, and the world
    /// flips the whole-step velocities and restarts the integrator instead.
    fn reverse_exactly(&mut self, _sys: &mut System<R>, _state: &mut State<R>) -> bool {
        false
    }

    /// What the linear solve of the last step did, for an integrator that solves one
    /// (implicit Euler); `None` for the others.
    fn solver_report(&self) -> Option<SolverReport> {
        None
    }

    /// Sets the linear solve's tolerance and iteration cap; returns whether this integrator
    /// has a linear solve (the others ignore the settings).
    fn set_solver(&mut self, _settings: SolverSettings) -> bool {
        false
    }

    /// The springs as constraints, for an integrator that solves them so (XPBD): their
    /// potential and the energy the solver removed. `None` (the default): springs are a force.
    fn constraints(&self) -> Option<&dyn SpringConstraints<R>> {
        None
    }

    /// As [`constraints`](Self::constraints), mutable.
    fn constraints_mut(&mut self) -> Option<&mut dyn SpringConstraints<R>> {
        None
    }

    /// Writes what this integrator keeps between steps beyond the `State` (a kept
    /// acceleration, a velocity change, settings that follow the springs) into a snapshot
    /// (`World::snapshot`). Default: nothing kept. An integrator that keeps anything its
    /// next step reads must write it here, or a restored world would step differently.
    fn save_state(&self, _w: &mut SnapshotWriter) {}

    /// Reads what [`save_state`](Self::save_state) wrote, for a world of `particles`
    /// particles; errors for data that does not fit.
    fn load_state(&mut self, _r: &mut SnapshotReader, _particles: usize) -> Result<()> {
        Ok(())
    }
}

/// What the world asks of an integrator that solves the springs as constraints.
pub trait SpringConstraints<R: Real> {
    /// The potential of the constraints at `x` (replaces the springs' own), joules.
    fn potential(&self, x: &[Vec3<R>]) -> f64;
    /// The energy removed since last asked, joules.
    fn take_dissipated(&mut self) -> f64;
    /// Turns the bookkeeping of removed energy on or off.
    fn set_energy_tracking(&mut self, on: bool);
    /// How many constraints are solved chain by chain, directly (0 when none are).
    fn chain_constraints(&self) -> usize {
        0
    }
}

/// `x[i] += v[i]·h` for every particle (a drift when `v` is a velocity).
pub(crate) fn axpy<R: Real>(x: &mut [Vec3<R>], v: &[Vec3<R>], h: R) {
    parallel::for_each(x, |i, xi| *xi += v[i] * h);
}

/// The kick `v[i] ← c·v[i] + a[i]·dt` for every particle (c: the velocity damping factor).
pub(crate) fn kick<R: Real>(v: &mut [Vec3<R>], a: &[Vec3<R>], dt: R, damping: R) {
    parallel::for_each(v, |i, vi| *vi = *vi * damping + a[i] * dt);
}

/// The particle update of a fused step (see [`System::fused_step`]): what symplectic Euler and
/// Euler do with each particle's acceleration. An enum rather than a closure so that the
/// update is compiled into the fused pass itself (at the SIMD level it runs at).
#[derive(Clone, Copy, Debug)]
pub enum FusedUpdate<R: Real> {
    /// v ← c·v + a·dt, then x ← x + v·dt.
    SymplecticEuler {
        /// Time step, s.
        dt: R,
        /// Velocity damping factor c.
        damping: R,
    },
    /// x ← x + v·dt, then v ← c·v + a·dt.
    Euler {
        /// Time step, s.
        dt: R,
        /// Velocity damping factor c.
        damping: R,
    },
}

impl<R: Real> FusedUpdate<R> {
    /// Updates a chunk's `x` and `v` from its accelerations `a`; returns the first particle
    /// (from the chunk's start) whose new position or velocity is not finite.
    #[inline(always)]
    pub(crate) fn apply(
        self,
        x: &mut [Vec3<R>],
        v: &mut [Vec3<R>],
        a: &[Vec3<R>],
    ) -> Option<usize> {
        let (xs, vs) = (flat_mut::<R>(x), flat_mut::<R>(v));
        let acc = flat::<R>(a);
        match self {
            FusedUpdate::SymplecticEuler { dt, damping } => {
                for ((xc, vc), &ac) in xs.iter_mut().zip(vs.iter_mut()).zip(acc) {
                    *vc = *vc * damping + ac * dt;
                    *xc += *vc * dt;
                }
            }
            FusedUpdate::Euler { dt, damping } => {
                for ((xc, vc), &ac) in xs.iter_mut().zip(vs.iter_mut()).zip(acc) {
                    *xc += *vc * dt;
                    *vc = *vc * damping + ac * dt;
                }
            }
        }
        first_non_finite::<R>(x, v)
    }
}

/// The components of a particle array, as one flat array (x0, y0, z0, x1, ...).
#[inline]
pub(crate) fn flat<R: Real>(a: &[Vec3<R>]) -> &[R] {
    bytemuck::cast_slice(a)
}

/// As [`flat`], mutable.
#[inline]
pub(crate) fn flat_mut<R: Real>(a: &mut [Vec3<R>]) -> &mut [R] {
    bytemuck::cast_slice_mut(a)
}

/// The first particle whose position or velocity is not finite (one vectorised pass over
/// the components when every one is, as is usual).
#[inline]
pub(crate) fn first_non_finite<R: Real>(x: &[Vec3<R>], v: &[Vec3<R>]) -> Option<usize> {
    let all = |a: &[R]| a.iter().fold(true, |ok, c| ok & c.is_finite());
    if all(flat(x)) && all(flat(v)) {
        return None;
    }
    x.iter()
        .zip(v)
        .position(|(x, v)| !(x.is_finite() && v.is_finite()))
}

/// A scratch array of `n` zero vectors, reusing `buf`'s allocation.
pub(crate) fn scratch<T: Copy + Default>(buf: &mut Vec<T>, n: usize) {
    if buf.len() != n {
        buf.clear();
        buf.resize(n, T::default());
    }
}
