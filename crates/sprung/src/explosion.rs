//! Explosions: spherical shock waves that give every particle one outward impulse as
//! their front passes it (physics.md §4). An explosion is a discontinuity, not a force:
//! `World` applies its impulses at the end of a step with the other impulses (control
//! stage), through the integrator's `add_velocity`, and counts their energy as injected.
//!
//! The front has radius R(t) = s·(t − t0). A particle at distance r from the centre is hit
//! at the end of the step in which the front reaches it, R(t_n) < r <= R(t_{n+1}), by the
//! radial impulse of magnitude S / max(r, r_min)², once per explosion (a particle that moves
//! after being hit is not hit again). Particles the front has not reached are untouched.
//!
//! Shell width w: the blast is a shell of thickness w behind the front, [R − w, R]. With
//! w = 0 (the default) the whole impulse comes in the one step the front passes. With w > 0
//! it is spread over the steps the shell overlaps the particle: by time t the particle has had
//! the fraction clamp((R(t) − r)/w, 0, 1) of it, so it is still hit exactly once (one passage)
//! and the fractions add to exactly 1; for a particle that stays put the total is
//! S / max(r, r_min)² (one that moves gets each part at its distance of the moment).
//! A particle exactly at the centre has no outward direction: it is passed and gets nothing.

use crate::control::Discontinuity;
use crate::error::{Error, Result, finite3, non_negative, positive};
use crate::real::{Real, Vec3, to_f64};

/// A spherical shock wave.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Explosion {
    /// Centre c, metres.
    pub centre: [f64; 3],
    /// Start time t0, seconds (the front has radius 0 then).
    pub time: f64,
    /// Front speed s, m/s (> 0).
    pub speed: f64,
    /// Strength S, N·s·m²: the impulse at distance r is S / max(r, r_min)² newton-seconds.
    pub strength: f64,
    /// Shell width w, metres (>= 0; 0: the impulse in one step).
    pub shell_width: f64,
    /// Minimum radius r_min, metres (> 0): caps the impulse near the centre at S / r_min².
    pub min_radius: f64,
}

impl Explosion {
    /// The default minimum radius, metres.
    pub const DEFAULT_MIN_RADIUS: f64 = 0.1;

    /// An explosion at `centre` at `time` with front `speed` and `strength`, a thin shell
    /// and r_min = 0.1 m.
    #[must_use]
    pub fn new(centre: [f64; 3], time: f64, speed: f64, strength: f64) -> Self {
        Self {
            centre,
            time,
            speed,
            strength,
            shell_width: 0.0,
            min_radius: Self::DEFAULT_MIN_RADIUS,
        }
    }

    /// Checks every number.
    pub fn validate(&self) -> Result<()> {
        finite3("explosion centre", self.centre)?;
        if !self.time.is_finite() {
            return Err(Error::invalid(
                "explosion time",
                format!("must be finite, got {}", self.time),
            ));
        }
        positive("explosion speed", self.speed)?;
        non_negative("explosion strength", self.strength)?;
        non_negative("explosion shell_width", self.shell_width)?;
        positive("explosion min_radius", self.min_radius)
    }

    /// Front radius R(t) = s·(t − t0), metres (negative before t0).
    #[must_use]
    pub fn front_radius(&self, t: f64) -> f64 {
        self.speed * (t - self.time)
    }

    /// Magnitude of the whole impulse at distance `r`, N·s: S / max(r, r_min)².
    #[must_use]
    pub fn impulse_at(&self, r: f64) -> f64 {
        let r = r.max(self.min_radius);
        self.strength / (r * r)
    }

    /// Fraction of the impulse a particle at `r` has had once the front is at `front`.
    fn fraction(&self, front: f64, r: f64) -> f64 {
        if self.shell_width > 0.0 {
            ((front - r) / self.shell_width).clamp(0.0, 1.0)
        } else if r <= front {
            1.0
        } else {
            0.0
        }
    }
}

/// An explosion and how much of its impulse each particle has had.
#[derive(Clone, Debug, PartialEq)]
pub struct ExplosionState {
    /// The explosion.
    pub explosion: Explosion,
    /// Fraction of its impulse each particle has had, in [0, 1] (empty until it starts).
    delivered: Vec<f64>,
    /// Particles not yet done.
    remaining: usize,
}

impl ExplosionState {
    /// A scheduled explosion nothing has felt yet.
    #[must_use]
    pub fn new(explosion: Explosion) -> Self {
        Self {
            explosion,
            delivered: Vec::new(),
            remaining: usize::MAX,
        }
    }

    /// What it has delivered so far: the fraction of each particle's impulse and how many
    /// particles are not done (for snapshots).
    pub(crate) fn progress(&self) -> (&[f64], usize) {
        (&self.delivered, self.remaining)
    }

    /// An explosion with this progress (a restored snapshot); `None` when the two do not fit.
    pub(crate) fn with_progress(
        explosion: Explosion,
        delivered: Vec<f64>,
        remaining: usize,
    ) -> Option<Self> {
        let started = remaining <= delivered.len()
            && delivered.iter().filter(|&&d| d < 1.0).count() == remaining;
        let fits = if delivered.is_empty() {
            remaining == usize::MAX || remaining == 0
        } else {
            started && delivered.iter().all(|d| d.is_finite())
        };
        fits.then_some(Self {
            explosion,
            delivered,
            remaining,
        })
    }

    /// Whether every particle has had its whole impulse (or cannot move).
    #[must_use]
    pub fn is_done(&self) -> bool {
        self.remaining == 0
    }

    /// Whether particle `i` has had its whole impulse.
    #[must_use]
    pub fn has_hit(&self, i: usize) -> bool {
        self.delivered.get(i).is_some_and(|&d| d >= 1.0)
    }

    /// Appends the impulses due at time `t` (the end of a step) for particles at `x`;
    /// pinned particles (inv_mass 0) are passed over.
    pub(crate) fn due<R: Real>(
        &mut self,
        t: f64,
        x: &[Vec3<R>],
        inv_mass: &[R],
        out: &mut Vec<(u32, Discontinuity)>,
    ) {
        let e = self.explosion;
        let front = e.front_radius(t);
        if self.remaining == 0 || front <= 0.0 {
            return;
        }
        if self.delivered.len() != x.len() {
            self.delivered.clear();
            self.delivered.resize(x.len(), 0.0);
            self.remaining = x.len();
            for (i, w) in inv_mass.iter().enumerate() {
                if *w == R::zero() {
                    self.delivered[i] = 1.0;
                    self.remaining -= 1;
                }
            }
        }
        for (i, done) in self.delivered.iter_mut().enumerate() {
            if *done >= 1.0 {
                continue;
            }
            let p = to_f64::<R>(x[i]);
            let d = [0, 1, 2].map(|c| p[c] - e.centre[c]);
            let r = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
            let now = e.fraction(front, r);
            if now <= *done {
                continue;
            }
            if r > 0.0 {
                let j = e.impulse_at(r) * (now - *done) / r;
                out.push((i as u32, Discontinuity::Impulse(d.map(|c| c * j))));
            }
            *done = now;
            if now >= 1.0 {
                self.remaining -= 1;
            }
        }
    }
}
