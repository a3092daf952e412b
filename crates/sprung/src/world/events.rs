//! Discontinuities (physics.md §5): impulses and teleports applied at once, queued for the
//! next step or scheduled in time, and explosions; and how the step applies those due. Also
//! the checks of particle indices and per-particle array lengths that these and the other
//! entry points share.

use super::World;
use crate::control::{Discontinuity, ScheduledEvent};
use crate::error::{Error, Result, finite3};
use crate::explosion::{Explosion, ExplosionState};
use crate::real::{Real, vec3_from};
use crate::state::VelocityLayout;

impl<R: Real> World<R> {
    /// Schedules an impulse or teleport on particles at a time.
    pub fn schedule(&mut self, event: ScheduledEvent) -> Result<()> {
        self.check_particles("event", &event.particles)?;
        if !event.time.is_finite() {
            return Err(Error::invalid(
                "event time",
                format!("must be finite, got {}", event.time),
            ));
        }
        let (Discontinuity::Impulse(d) | Discontinuity::Teleport(d)) = event.what;
        finite3("event vector", d)?;
        let at = self
            .control
            .schedule
            .partition_point(|e| e.time <= event.time);
        let at = at.max(self.control.next_event);
        self.control.schedule.insert(at, event);
        Ok(())
    }

    /// Schedules an explosion (physics.md §4): each particle gets its outward impulse at the
    /// end of the step in which the front passes it (explosion.rs).
    pub fn add_explosion(&mut self, explosion: Explosion) -> Result<()> {
        explosion.validate()?;
        self.control.explosions.push(ExplosionState::new(explosion));
        Ok(())
    }

    /// Queues an impulse J (N·s) on particle `i` for the end of the next step.
    pub fn queue_impulse(&mut self, i: usize, j: [f64; 3]) -> Result<()> {
        self.check_index(i)?;
        finite3("impulse", j)?;
        self.control
            .queued
            .push((i as u32, Discontinuity::Impulse(j)));
        Ok(())
    }

    /// Queues a teleport by `d` (m) of particle `i` for the end of the next step.
    pub fn queue_teleport(&mut self, i: usize, d: [f64; 3]) -> Result<()> {
        self.check_index(i)?;
        finite3("teleport", d)?;
        self.control
            .queued
            .push((i as u32, Discontinuity::Teleport(d)));
        Ok(())
    }

    /// Applies an impulse J (N·s) to particle `i` now: v += J/m (physics.md §5). A pinned
    /// particle does not move.
    pub fn apply_impulse(&mut self, i: usize, j: [f64; 3]) -> Result<()> {
        self.check_index(i)?;
        finite3("impulse", j)?;
        self.apply_discontinuities(&[(i as u32, Discontinuity::Impulse(j))]);
        Ok(())
    }

    /// Moves particle `i` by `d` (m) now, keeping its velocity (physics.md §5).
    pub fn teleport(&mut self, i: usize, d: [f64; 3]) -> Result<()> {
        self.check_index(i)?;
        finite3("teleport", d)?;
        self.apply_discontinuities(&[(i as u32, Discontinuity::Teleport(d))]);
        Ok(())
    }

    /// Applies the impulses and teleports due now; returns whether there were any.
    pub(super) fn apply_due_events(&mut self) -> bool {
        let mut due = std::mem::take(&mut self.control.queued);
        let limit = self.state.t + 1e-9 * self.dt;
        while let Some(e) = self.control.schedule.get(self.control.next_event) {
            if e.time > limit {
                break;
            }
            due.extend(e.particles.iter().map(|&p| (p, e.what)));
            self.control.next_event += 1;
        }
        // Explosions whose front passed particles in this step (explosion.rs).
        for ex in &mut self.control.explosions {
            ex.due(self.state.t, &self.state.x, &self.model.inv_mass, &mut due);
        }
        let any = !due.is_empty();
        if any {
            self.apply_discontinuities(&due);
        }
        due.clear();
        self.control.queued = due;
        any
    }

    pub(super) fn apply_discontinuities(&mut self, list: &[(u32, Discontinuity)]) {
        let before = if self.track_energy {
            Some(self.energy().total)
        } else {
            None
        };
        let dt = R::lit(self.dt);
        let teleports = list
            .iter()
            .any(|(_, w)| matches!(w, Discontinuity::Teleport(_)));
        if teleports && self.state.layout != VelocityLayout::WholeStep {
            // Leapfrog and verlet store a velocity half a step off, whose link to the
            // whole-step velocity is the acceleration a(x)·dt/2. A teleport changes x and so
            // a(x): moving only x (and verlet's p_old) would change the whole-step velocity
            // by (a_new − a_old)·dt/2. Instead take whole-step velocities, move, and rebuild
            // the stored state from them at the new positions (physics.md §5).
            let mut v = self.velocities();
            for &(i, what) in list {
                let i = i as usize;
                match what {
                    Discontinuity::Impulse(j) => v[i] += vec3_from::<R>(j) * self.model.inv_mass[i],
                    Discontinuity::Teleport(d) => self.state.x[i] += vec3_from::<R>(d),
                }
            }
            self.state.v = v;
            self.restart_from_whole_step();
            if let Some(e0) = before {
                let e1 = self.energy().total;
                self.energy.injected += e1 - e0;
            }
            return;
        }
        for &(i, what) in list {
            let i = i as usize;
            if self.model.inv_mass[i] == R::zero() && matches!(what, Discontinuity::Impulse(_)) {
                continue; // an impulse does not move a pinned particle
            }
            match what {
                Discontinuity::Impulse(j) => {
                    let dv = vec3_from::<R>(j) * self.model.inv_mass[i];
                    self.integrator.add_velocity(&mut self.state, i, dv, dt);
                }
                Discontinuity::Teleport(d) => {
                    self.integrator
                        .teleport(&mut self.state, i, vec3_from::<R>(d))
                }
            }
        }
        self.energy.invalidate();
        if let Some(e0) = before {
            let e1 = self.energy().total;
            self.energy.injected += e1 - e0;
        }
    }
}

impl<R: Real> World<R> {
    /// Errors unless `i` is a particle of this world.
    pub(super) fn check_index(&self, i: usize) -> Result<()> {
        let n = self.model.particle_count();
        if i < n {
            Ok(())
        } else {
            Err(Error::OutOfRange {
                what: "particle".into(),
                index: i,
                count: n,
            })
        }
    }

    /// Errors unless every particle of `list` (what `what` names) is in this world.
    pub(super) fn check_particles(&self, what: &str, list: &[u32]) -> Result<()> {
        let n = self.model.particle_count();
        match list.iter().find(|&&p| p as usize >= n) {
            Some(&p) => Err(Error::OutOfRange {
                what: format!("{what} particle"),
                index: p as usize,
                count: n,
            }),
            None => Ok(()),
        }
    }

    /// Errors unless `len` (of what `what` names) is the particle count.
    pub(super) fn check_len(&self, what: &str, len: usize) -> Result<()> {
        let n = self.model.particle_count();
        if len == n {
            Ok(())
        } else {
            Err(Error::invalid(
                what,
                format!("expected {n} vectors (one per particle), got {len}"),
            ))
        }
    }
}
