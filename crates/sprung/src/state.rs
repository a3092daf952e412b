//! The state: what a step changes. One array per attribute.

use crate::real::{Real, Vec3};

/// What `State::v` holds; set by the integrator that owns the state.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VelocityLayout {
    /// The velocity at the current time (euler, symplectic_euler, velocity_verlet, rk4, boris).
    WholeStep,
    /// The velocity half a step ago, v_{n−1/2} (leapfrog, physics.md §2).
    HalfStepBehind,
    /// Scratch: the velocity is implicit in `x − x_prev` (verlet, physics.md §2); `v` holds
    /// only a prediction that velocity-dependent forces use.
    Implicit,
}

/// Positions, velocities (or previous positions) and time.
#[derive(Clone, Debug)]
pub struct State<R: Real> {
    /// Simulated time, seconds (kept in f64 whatever the precision, so long runs keep time).
    pub t: f64,
    /// Positions, metres.
    pub x: Vec<Vec3<R>>,
    /// Velocities, metres per second; what they mean is `layout`.
    pub v: Vec<Vec3<R>>,
    /// Previous positions (verlet only; empty otherwise).
    pub x_prev: Vec<Vec3<R>>,
    /// What `v` holds.
    pub layout: VelocityLayout,
}

impl<R: Real> State<R> {
    /// A state at t = 0 with whole-step velocities.
    #[must_use]
    pub fn new(x: Vec<Vec3<R>>, v: Vec<Vec3<R>>) -> Self {
        Self {
            t: 0.0,
            x,
            v,
            x_prev: Vec::new(),
            layout: VelocityLayout::WholeStep,
        }
    }
    /// Number of particles.
    #[must_use]
    pub fn len(&self) -> usize {
        self.x.len()
    }
    /// Whether there are no particles.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }
}
