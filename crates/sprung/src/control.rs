//! Control: what the user applies — impulses and teleports queued for the next step
//! (physics.md §5), events scheduled in time and explosions. Control forces
//! (`forces::ControlForce`) are forces: the world's force set holds them.

use crate::explosion::ExplosionState;

/// An impulse or a teleport.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Discontinuity {
    /// v += J/m: an impulse J in newton-seconds.
    Impulse([f64; 3]),
    /// p += d, velocity kept: a teleport d in metres.
    Teleport([f64; 3]),
}

/// A discontinuity on a set of particles at a time.
#[derive(Clone, Debug, PartialEq)]
pub struct ScheduledEvent {
    /// When, seconds. It is applied at the end of the first step that reaches this time
    /// (t_{n+1} >= time, with a tolerance of 1e-9·dt for rounding).
    pub time: f64,
    /// Which particles.
    pub particles: Vec<u32>,
    /// What.
    pub what: Discontinuity,
}

/// What the user applies to a world.
#[derive(Debug, Default)]
pub struct Control {
    /// Discontinuities to apply at the end of the next step, after integration.
    pub queued: Vec<(u32, Discontinuity)>,
    /// Events by time (kept sorted by time).
    pub schedule: Vec<ScheduledEvent>,
    /// Index of the first event of `schedule` not yet applied.
    pub next_event: usize,
    /// Explosions (shock waves), applied with the impulses (explosion.rs).
    pub explosions: Vec<ExplosionState>,
}
