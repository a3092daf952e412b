//! What the static solver (crate::statics, physics.md §8) needs from a world: the net force
//! on every particle at rest, the potential energy at any positions, which forces act at
//! rest without a potential, and a run with the scheduled events held back.

use glam::DVec3;

use super::World;
use crate::forces::ForceContext;
use crate::integrators::System;
use crate::real::{Real, Vec3, Vector3, to_f64};

impl<R: Real> World<R> {
    /// The system of forces (springs, other forces, control forces) of this world.
    pub(crate) fn system(&mut self) -> System<'_, R> {
        system!(self)
    }

    /// `out[i]` = the net force (N) on particle i at positions `x` and zero velocity, at the
    /// world's time: m_i·a_i, zero for pinned particles. `a` is scratch.
    pub(crate) fn rest_forces(&mut self, x: &[Vec3<R>], a: &mut Vec<Vec3<R>>, out: &mut [DVec3]) {
        let n = x.len();
        a.resize(n, Vec3::<R>::ZERO);
        let zero = vec![Vec3::<R>::ZERO; n];
        let t = self.state.t;
        self.system().acceleration(t, x, &zero, a);
        let m = &self.model.mass;
        for (i, o) in out.iter_mut().enumerate() {
            *o = DVec3::from(to_f64::<R>(a[i])) * m[i].as_f64();
        }
    }

    /// The potential energy (J) at positions `x`: the sum of every force's
    /// (`Force::potential_energy`); forces without one add nothing.
    pub(crate) fn static_potential(&self, x: &[Vec3<R>]) -> f64 {
        let zero = vec![Vec3::<R>::ZERO; x.len()];
        let ctx = ForceContext {
            model: &self.model,
            t: self.state.t,
            x,
            v: &zero,
        };
        self.forces
            .iter()
            .filter_map(|f| f.potential_energy(&ctx))
            .sum()
    }

    /// The name of the first force that pushes some free particle at rest (at the present
    /// positions, zero velocity) and has no potential energy (wind, a control force, …):
    /// Newton's method has no energy to minimise for it.
    pub(crate) fn force_without_potential(&mut self) -> Option<String> {
        let n = self.state.len();
        let x = self.state.x.clone();
        let zero = vec![Vec3::<R>::ZERO; n];
        let mut f = vec![Vec3::<R>::ZERO; n];
        let ctx = ForceContext {
            model: &self.model,
            t: self.state.t,
            x: &x,
            v: &zero,
        };
        let w = &self.model.inv_mass;
        let pushes = |f: &[Vec3<R>]| {
            f.iter()
                .zip(w)
                .any(|(fi, wi)| *wi != R::zero() && *fi != Vec3::<R>::ZERO)
        };
        for force in self.forces.others_mut() {
            if force.potential_energy(&ctx).is_some() {
                continue;
            }
            f.fill(Vec3::<R>::ZERO);
            force.accumulate(&ctx, &mut f);
            if pushes(&f) {
                return Some(force.name().to_string());
            }
        }
        None
    }

    /// Runs `f` with the queued and scheduled discontinuities and the explosions taken out
    /// (the static problem has no time), and puts them back afterwards.
    pub(crate) fn without_events<T>(&mut self, f: impl FnOnce(&mut Self) -> T) -> T {
        let queued = std::mem::take(&mut self.control.queued);
        let schedule = std::mem::take(&mut self.control.schedule);
        let next = std::mem::take(&mut self.control.next_event);
        let explosions = std::mem::take(&mut self.control.explosions);
        let out = f(self);
        self.control.queued = queued;
        self.control.schedule = schedule;
        self.control.next_event = next;
        self.control.explosions = explosions;
        out
    }
}
