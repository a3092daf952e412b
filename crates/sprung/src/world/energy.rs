//! Energy bookkeeping (physics.md §7): the report, the kinetic energy of whole-step velocities,
//! and the dissipation and input powers that the step integrates.

use super::World;
use crate::energy::EnergyReport;
use crate::forces::{Force, ForceContext, SpringForces};
use crate::integrators::IntegratorKind;
use crate::parallel;
use crate::real::{Real, Vec3, Vector3};

/// Energy bookkeeping between steps.
#[derive(Clone, Debug, Default)]
pub(super) struct EnergyAccount {
    /// Joules removed so far.
    pub(super) dissipated: f64,
    /// Joules put in so far.
    pub(super) injected: f64,
    /// (dissipation, input) power at the current state, watts, if known.
    pub(super) rates: Option<(f64, f64)>,
    /// Total energy at the end of the last step, joules; valid while `rates` is `Some`
    /// (whatever changes the state clears `rates`).
    pub(super) total_now: Option<f64>,
    /// Energy the integrator itself removed so far (implicit Euler), joules; part of
    /// `dissipated` (or, where negative, of `injected`).
    pub(super) numerical: f64,
}

impl<R: Real> World<R> {
    /// Whether anything adds energy: control forces, external forces or discontinuities.
    #[must_use]
    pub fn adds_energy(&self) -> bool {
        !self.control.forces.is_empty()
            || !self.control.schedule.is_empty()
            || !self.control.queued.is_empty()
            || !self.control.explosions.is_empty()
            || self.forces.iter().any(|f| f.is_external())
            || self.post.adds_energy()
            || self.energy.injected != 0.0
    }

    /// The energy now: kinetic, potentials by name, total, dissipated and injected so far.
    pub fn energy(&mut self) -> EnergyReport {
        let kinetic = self.kinetic_energy_of_whole_step();
        let ctx = ForceContext {
            model: &self.model,
            t: self.state.t,
            x: &self.state.x,
            v: &self.v_whole,
        };
        let mut potential: Vec<(String, f64)> = Vec::new();
        for f in &self.forces {
            if let Some(u) = self.potential_of(&**f, &ctx) {
                match potential.iter_mut().find(|(n, _)| n == f.name()) {
                    Some((_, e)) => *e += u,
                    None => potential.push((f.name().to_string(), u)),
                }
            }
        }
        let total = kinetic + potential.iter().map(|(_, e)| e).sum::<f64>();
        EnergyReport {
            t: self.state.t,
            kinetic,
            potential,
            total,
            dissipated: self.energy.dissipated,
            injected: self.energy.injected,
        }
    }

    /// Energy removed by the integrator itself so far (implicit Euler's numerical
    /// dissipation), joules; counted in `EnergyReport::dissipated`. A step that gained
    /// energy (which the linearised step can, by a little, on a nonlinear spring) has the
    /// gain counted as injected instead, and subtracted here.
    #[must_use]
    pub fn numerical_dissipated(&self) -> f64 {
        self.energy.numerical
    }

    /// Before a step of an integrator that dissipates energy numerically (implicit Euler):
    /// the total energy and the dissipated and injected books now.
    pub(super) fn numerical_begin(&mut self) -> Option<[f64; 3]> {
        if !self.track_energy || self.integrator.kind() != IntegratorKind::ImplicitEuler {
            return None;
        }
        let total = match (self.energy.rates, self.energy.total_now) {
            (Some(_), Some(total)) => total,
            _ => self.energy().total,
        };
        Some([total, self.energy.dissipated, self.energy.injected])
    }

    /// After the step: the energy lost beyond what the other books counted over it is the
    /// integrator's own (measured, as implicit Euler has no per-step closed form for it).
    pub(super) fn numerical_end(&mut self, before: [f64; 3]) {
        let total = self.energy().total;
        let counted = (self.energy.dissipated - before[1]) - (self.energy.injected - before[2]);
        let net = before[0] - total - counted;
        if net >= 0.0 {
            self.energy.dissipated += net;
        } else {
            self.energy.injected -= net;
        }
        self.energy.numerical += net;
        self.energy.total_now = Some(total);
    }

    /// Fills `v_whole` and returns ½·Σ m|v|² over moving particles.
    pub(super) fn kinetic_energy_of_whole_step(&mut self) -> f64 {
        let mut buf = std::mem::take(&mut self.v_whole);
        buf.resize(self.state.len(), Vec3::<R>::ZERO);
        self.velocities_into(&mut buf);
        self.v_whole = buf;
        self.kinetic_energy_of(&self.v_whole)
    }

    /// ½·Σ m|v|² over moving particles.
    pub(super) fn kinetic_energy_of(&self, v: &[Vec3<R>]) -> f64 {
        let m = &self.model;
        parallel::sum(v.len(), |i| {
            if m.inv_mass[i] == R::zero() {
                0.0
            } else {
                0.5 * m.mass[i].as_f64() * v[i].length_squared().as_f64()
            }
        })
    }

    /// The sum of every force's potential energy at positions `x` (velocities `v`), joules.
    pub(super) fn potential_at(&self, x: &[Vec3<R>], v: &[Vec3<R>]) -> f64 {
        let ctx = ForceContext {
            model: &self.model,
            t: self.state.t,
            x,
            v,
        };
        self.forces
            .iter()
            .filter_map(|f| self.potential_of(&**f, &ctx))
            .sum()
    }

    /// The potential of force `f`: that of the constraints the integrator made of the
    /// springs when it solves them as constraints (XPBD), else the force's own.
    fn potential_of(&self, f: &dyn Force<R>, ctx: &ForceContext<R>) -> Option<f64> {
        match self.integrator.constraints() {
            Some(c) if is_springs(f) => Some(c.potential(ctx.x)),
            _ => f.potential_energy(ctx),
        }
    }

    /// (dissipation, input) power at the current state, watts.
    pub(super) fn current_rates(&mut self) -> (f64, f64) {
        if let Some(r) = self.energy.rates {
            return r;
        }
        self.kinetic_energy_of_whole_step();
        let ctx = ForceContext {
            model: &self.model,
            t: self.state.t,
            x: &self.state.x,
            v: &self.v_whole,
        };
        let mut d = 0.0;
        let mut p = 0.0;
        // Springs solved as constraints book their damping with the solver's losses.
        let constrained = self.integrator.constraints().is_some();
        for f in self
            .forces
            .iter()
            .filter(|f| !(constrained && is_springs(&***f)))
        {
            d += f.dissipation(&ctx);
            p += f.input_power(&ctx);
        }
        for f in &self.control.forces {
            p += f.input_power(&ctx);
        }
        self.energy.rates = Some((d, p));
        (d, p)
    }
}

/// Whether a force is the model's springs.
fn is_springs<R: Real>(f: &dyn Force<R>) -> bool {
    f.as_any().is::<SpringForces<R>>()
}
