//! The runaway check of `World::step` (energy.rs, `RunawayCheck`): a run whose energy grew
//! far beyond its start with nothing putting energy in, or whose particles went far beyond
//! the scene, stops with `Error::Runaway` long before its numbers overflow. It only reads
//! the state, so it changes no result.

use super::World;
use crate::energy::RunawayCheck;
use crate::error::{Error, Result};
use crate::integrators::IntegratorKind;
use crate::parallel;
use crate::real::{Real, Vector3, to_f64};
use crate::stability;

/// What the check keeps: its settings and the start it compares with.
#[derive(Clone, Debug)]
pub(super) struct Runaway {
    check: Option<RunawayCheck>,
    start: Option<Start>,
}

impl Runaway {
    /// The check with these settings (`None`: off), before its start is taken.
    pub(super) fn new(check: Option<RunawayCheck>) -> Self {
        Self { check, start: None }
    }
}

#[derive(Clone, Copy, Debug)]
pub(super) struct Start {
    /// total + dissipated at the start, joules.
    energy: f64,
    /// The starting energy scale, joules.
    scale: f64,
    /// Centre of the starting bounding box, metres.
    centre: [f64; 3],
    /// Its size (largest edge, at least 1 m), metres.
    size: f64,
}

impl<R: Real> World<R> {
    /// Turns the runaway check on (`Some`, on by default with `RunawayCheck::default()`) or
    /// off (`None`). It runs every `interval` steps while energy tracking is on.
    pub fn set_runaway_check(&mut self, check: Option<RunawayCheck>) -> Result<()> {
        if let Some(c) = &check {
            c.validate()?;
        }
        self.runaway = Runaway { check, start: None };
        Ok(())
    }

    /// The runaway check's settings, if on.
    #[must_use]
    pub fn runaway_check(&self) -> Option<&RunawayCheck> {
        self.runaway.check.as_ref()
    }

    fn runaway_active(&self) -> Option<RunawayCheck> {
        self.runaway.check.filter(|_| self.track_energy)
    }

    /// Before a step: takes the start the check compares with, once.
    pub(super) fn runaway_begin(&mut self) {
        if self.runaway.start.is_some() || self.runaway_active().is_none() {
            return;
        }
        let check = self.runaway.check.unwrap_or_default();
        let e = self.energy();
        let moving_mass: f64 = (0..self.model.particle_count())
            .filter(|&i| self.model.inv_mass[i] != R::zero())
            .map(|i| self.model.mass[i].as_f64())
            .sum();
        let mut scale = e.kinetic.abs().max(e.total.abs());
        for (_, u) in &e.potential {
            scale = scale.max(u.abs());
        }
        scale = scale.max(check.energy_floor_per_kg * moving_mass);
        let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
        let mut grow = |p: [f64; 3], r: f64| {
            for k in 0..3 {
                lo[k] = lo[k].min(p[k] - r);
                hi[k] = hi[k].max(p[k] + r);
            }
        };
        for &x in &self.state.x {
            grow(to_f64::<R>(x), 0.0);
        }
        for c in self.colliders() {
            let (centre, r) = c.shape.bounding_ball();
            grow(centre, r);
            for (_, d) in &c.keyframes {
                grow([0, 1, 2].map(|k| centre[k] + d[k]), r);
            }
        }
        let size = (0..3).map(|k| hi[k] - lo[k]).fold(1.0, f64::max);
        let centre = [0, 1, 2].map(|k| {
            if lo[k] <= hi[k] {
                0.5 * (lo[k] + hi[k])
            } else {
                0.0
            }
        });
        self.runaway.start = Some(Start {
            energy: e.total + e.dissipated,
            scale,
            centre,
            size,
        });
    }

    /// After the first step and every `interval` steps: the distance and (when nothing puts
    /// energy in) the energy against the start.
    pub(super) fn runaway_after_step(&mut self) -> Result<()> {
        let (Some(check), Some(start)) = (self.runaway_active(), self.runaway.start) else {
            return Ok(());
        };
        // The first step too: a step far too long blows a scene apart at once.
        if self.steps != 1 && !self.steps.is_multiple_of(check.interval) {
            return Ok(());
        }
        let limit = check.distance_factor * start.size;
        let c = start.centre;
        let x = &self.state.x;
        let dist = |i: usize| {
            let p = to_f64::<R>(x[i]);
            ((p[0] - c[0]).powi(2) + (p[1] - c[1]).powi(2) + (p[2] - c[2]).powi(2)).sqrt()
        };
        if let Some(i) = parallel::find_first(x.len(), |i| dist(i) > limit) {
            let cause = format!(
                "it is {:.3e} m from the scene's centre, more than {:e} times the scene's size ({:.3e} m): {}",
                dist(i),
                check.distance_factor,
                start.size,
                self.runaway_cause()
            );
            return Err(self.runaway_error(i, cause));
        }
        if self.adds_energy() {
            return Ok(());
        }
        let e = self.energy();
        let now = e.total + e.dissipated;
        if now - start.energy > check.energy_factor * start.scale {
            // `energy` has just filled `v_whole`: the fastest particle.
            let v = &self.v_whole;
            let mut fastest = (0, -1.0_f64);
            for (i, vi) in v.iter().enumerate() {
                let s = vi.length_squared().as_f64();
                if self.model.inv_mass[i] != R::zero() && s > fastest.1 {
                    fastest = (i, s);
                }
            }
            let cause = format!(
                "energy grew from {:.3e} J to {:.3e} J with nothing putting energy in: {}",
                start.energy,
                now,
                self.runaway_cause()
            );
            return Err(self.runaway_error(fastest.0, cause));
        }
        Ok(())
    }

    fn runaway_error(&self, particle: usize, cause: String) -> Error {
        Error::Runaway {
            step: self.steps,
            t: self.state.t,
            particle,
            cause,
        }
    }

    /// The likely cause, from the integrator and the stiffest spring.
    fn runaway_cause(&self) -> String {
        let stiff = stability::stiffest_spring(&self.model, self.dt);
        if self.integrator() == IntegratorKind::Euler {
            let omega = stiff
                .map(|r| format!(" (the stiffest spring has ω·dt = {:.3})", r.omega_dt))
                .unwrap_or_default();
            return format!(
                "forward Euler gains energy every step{omega}; use symplectic_euler, leapfrog or velocity_verlet, or a much smaller dt"
            );
        }
        match stiff {
            Some(r) if r.omega_dt > stability::WARN_OMEGA_DT => format!(
                "the time step is likely too large for the stiffest spring (ω·dt = {:.3} at {}); {}",
                r.omega_dt,
                r.spring_name(),
                r.advice()
            ),
            Some(r) => format!(
                "the time step is likely too large for the forces or contacts (the stiffest spring has ω·dt = {:.3}); try a smaller dt",
                r.omega_dt
            ),
            None => "the time step is likely too large for the forces; try a smaller dt".into(),
        }
    }
}

impl Runaway {
    /// Writes the start the check compares with (its settings are the world's setup).
    pub(super) fn save(&self, w: &mut crate::snapshot::SnapshotWriter) {
        w.bool(self.start.is_some());
        if let Some(s) = &self.start {
            w.f64(s.energy);
            w.f64(s.scale);
            w.f64x3(s.centre);
            w.f64(s.size);
        }
    }

    /// Reads what [`save`](Self::save) wrote; applied by the caller with `set_start`.
    pub(super) fn load(r: &mut crate::snapshot::SnapshotReader) -> Result<Option<Start>> {
        let what = "runaway check";
        Ok(if r.bool(what)? {
            Some(Start {
                energy: r.f64(what)?,
                scale: r.f64(what)?,
                centre: r.f64x3(what)?,
                size: r.f64(what)?,
            })
        } else {
            None
        })
    }

    /// Sets the start (a restored snapshot).
    pub(super) fn set_start(&mut self, start: Option<Start>) {
        self.start = start;
    }
}
