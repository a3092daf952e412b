//! Closed-form solutions of the scenes that have one, for `sprung compare`.

use sprung::VelocityDamping;

use crate::format::{ForceSpec, Scene};

/// A scene's closed-form motion.
#[derive(Clone, Debug, PartialEq)]
pub enum Analytic {
    /// Free flight under uniform gravity: x(t) = x0 + v0·t + g·t²/2 for every particle
    /// (the scene has no springs, no pins, no damping, drag, control or events).
    Ballistic {
        /// Total acceleration of gravity, m/s² (zero without gravity).
        g: [f64; 3],
    },
    /// One free particle on one undamped spring from a pinned anchor, moving along the
    /// spring: s(t) = s_eq + (s0 − s_eq)·cos ωt + (v0/ω)·sin ωt, s the distance from the
    /// anchor along `axis`. Every other particle is pinned.
    Oscillator {
        /// The moving particle (global index).
        particle: usize,
        /// Position of the pinned end, metres.
        anchor: [f64; 3],
        /// Unit vector from the anchor to the particle at t = 0.
        axis: [f64; 3],
        /// Angular frequency sqrt(k/m), rad/s.
        omega: f64,
        /// Equilibrium distance from the anchor, metres: rest_length + m·(g·axis)/k.
        equilibrium: f64,
        /// Initial distance from the anchor, metres.
        x0: f64,
        /// Initial velocity along `axis`, m/s.
        v0: f64,
    },
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn add_scaled(a: [f64; 3], b: [f64; 3], s: f64) -> [f64; 3] {
    [a[0] + b[0] * s, a[1] + b[1] * s, a[2] + b[2] * s]
}

/// Whether `v` lies along the unit vector `axis` (up to rounding).
fn along(v: [f64; 3], axis: [f64; 3]) -> bool {
    let off = add_scaled(v, axis, -dot(v, axis));
    dot(off, off).sqrt() <= 1e-9 * dot(v, v).sqrt().max(1e-300)
}

impl Analytic {
    /// The closed-form position at time `t` of `particle`, which started at `x0` with
    /// velocity `v0`; `None` for a particle the solution does not describe.
    ///
    /// For an `Oscillator`, `x0` and `v0` are projected on the axis (a component across it
    /// is carried along unchanged); any particle but the moving one is pinned and stays at `x0`.
    #[must_use]
    pub fn position(
        &self,
        particle: usize,
        x0: [f64; 3],
        v0: [f64; 3],
        t: f64,
    ) -> Option<[f64; 3]> {
        match *self {
            Analytic::Ballistic { g } => {
                Some([0, 1, 2].map(|c| x0[c] + v0[c] * t + 0.5 * g[c] * t * t))
            }
            Analytic::Oscillator {
                particle: p,
                anchor,
                axis,
                omega,
                equilibrium,
                ..
            } => {
                if particle != p {
                    return Some(x0);
                }
                let rel = add_scaled(x0, anchor, -1.0);
                let s0 = dot(rel, axis);
                let u0 = dot(v0, axis);
                let (sin, cos) = (omega * t).sin_cos();
                let s = equilibrium + (s0 - equilibrium) * cos + u0 / omega * sin;
                Some(add_scaled(x0, axis, s - s0))
            }
        }
    }
}

/// The scene's closed form, if it is one of the recognised cases.
pub(crate) fn recognise(scene: &Scene) -> Option<Analytic> {
    let undamped = match scene.simulation.damping {
        VelocityDamping::None => true,
        VelocityDamping::Exact(d) | VelocityDamping::Linear(d) => d == 0.0,
    };
    if !undamped
        || !scene.events.is_empty()
        || !scene.explosions.is_empty()
        || !scene.ropes.is_empty()
        || !scene.cloths.is_empty()
    {
        return None;
    }
    let mut g = [0.0; 3];
    for f in &scene.forces {
        match f {
            ForceSpec::Gravity { g: gi } => g = add_scaled(g, *gi, 1.0),
            _ => return None, // drag, control and the physics.rs forces have no closed form here
        }
    }
    let ps = &scene.particles;
    if scene.springs.is_empty() {
        return (!ps.is_empty() && ps.iter().all(|p| !p.pinned))
            .then_some(Analytic::Ballistic { g });
    }
    let [s] = scene.springs.as_slice() else {
        return None;
    };
    let mut free = ps.iter().enumerate().filter(|(_, p)| !p.pinned);
    let (i, p) = free.next()?;
    if free.next().is_some() || s.params.damping != 0.0 || s.params.stiffness <= 0.0 {
        return None;
    }
    let other = if s.a == i {
        s.b
    } else if s.b == i {
        s.a
    } else {
        return None;
    };
    let anchor = ps[other].x;
    let rel = add_scaled(p.x, anchor, -1.0);
    let dist = dot(rel, rel).sqrt();
    if dist == 0.0 {
        return None;
    }
    let axis = rel.map(|c| c / dist);
    if !along(p.v, axis) || !along(g, axis) {
        return None;
    }
    let k = s.params.stiffness;
    let omega = (k / p.mass).sqrt();
    let equilibrium = s.rest_length.unwrap_or(dist) + p.mass * dot(g, axis) / k;
    let v0 = dot(p.v, axis);
    // The 1-D solution holds while the particle stays on its side of the anchor.
    let amplitude = ((dist - equilibrium).powi(2) + (v0 / omega).powi(2)).sqrt();
    if !(omega.is_finite() && equilibrium - amplitude > 0.0) {
        return None;
    }
    Some(Analytic::Oscillator {
        particle: i,
        anchor,
        axis,
        omega,
        equilibrium,
        x0: dist,
        v0,
    })
}
