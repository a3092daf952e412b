//! Energy bookkeeping (physics.md §7): the report, the kinetic energy of whole-step velocities,
//! and the dissipation and input powers that the step integrates.

use super::World;
use crate::energy::EnergyReport;
use crate::forces::{Force, ForceContext, ForceGroup, SpringEnergy};
use crate::integrators::IntegratorKind;
use crate::parallel;
use crate::real::{Real, Vec3, Vector3};
use crate::state::VelocityLayout;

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
    /// The springs' potential and damping power at the current state, if known (valid
    /// while `rates` would be).
    pub(super) springs: Option<SpringEnergy>,
    /// Seconds by which the powers at the current state are still to be multiplied and
    /// booked (half the last step, when its end was left to the next force pass), else 0.
    pub(super) pending: f64,
}

impl EnergyAccount {
    /// Forgets what is known of the current state (it changed).
    pub(super) fn invalidate(&mut self) {
        self.rates = None;
        self.springs = None;
    }

    /// Books the pending half step with the powers `(d, p)` at the current state.
    fn settle_with(&mut self, (d, p): (f64, f64)) {
        if self.pending != 0.0 {
            self.dissipated += self.pending * d;
            self.injected += self.pending * p;
            self.pending = 0.0;
        }
    }
}

/// The powers at the start of a step, as `World::books_begin` found them.
#[derive(Clone, Copy, Debug)]
pub(super) enum BooksBefore {
    /// Energy is not tracked.
    Off,
    /// Known: (dissipation, input) power, watts.
    Known((f64, f64)),
    /// The other forces' powers; the springs' come from the step's force pass.
    InPass((f64, f64)),
}

impl<R: Real> World<R> {
    /// Whether anything adds energy: control forces, external forces or discontinuities.
    #[must_use]
    pub fn adds_energy(&self) -> bool {
        !self.forces.control().is_empty()
            || !self.control.schedule.is_empty()
            || !self.control.queued.is_empty()
            || !self.control.explosions.is_empty()
            || self.forces.any_external()
            || self.post.adds_energy()
            || self.energy.injected != 0.0
    }

    /// The energy now: kinetic, potentials by name, total, dissipated and injected so far.
    pub fn energy(&mut self) -> EnergyReport {
        self.settle_books();
        let kinetic = self.kinetic_energy_of_whole_step();
        let springs = self.spring_energy_now();
        let ctx = ForceContext {
            model: &self.model,
            t: self.state.t,
            x: &self.state.x,
            v: &self.v_whole,
        };
        let constrained = self.integrator.constraints();
        let mut potential: Vec<(String, f64)> = Vec::new();
        for (group, f) in self.forces.kinds() {
            let u = match (group, constrained) {
                (ForceGroup::Springs, Some(c)) => Some(c.potential(ctx.x)),
                (ForceGroup::Springs, None) => Some(springs.potential),
                _ => f.potential_energy(&ctx),
            };
            if let Some(u) = u {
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
        self.fill_whole_step_velocities();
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
            .kinds()
            .filter_map(|(group, f)| self.potential_of(group, f, &ctx))
            .sum()
    }

    /// The potential of force `f`: that of the constraints the integrator made of the
    /// springs when it solves them as constraints (XPBD), else the force's own.
    fn potential_of(
        &self,
        group: ForceGroup,
        f: &dyn Force<R>,
        ctx: &ForceContext<R>,
    ) -> Option<f64> {
        match self.integrator.constraints() {
            Some(c) if group == ForceGroup::Springs => Some(c.potential(ctx.x)),
            _ => f.potential_energy(ctx),
        }
    }

    /// (dissipation, input) power at the current state, watts.
    pub(super) fn current_rates(&mut self) -> (f64, f64) {
        if let Some(r) = self.energy.rates {
            return r;
        }
        self.fill_whole_step_velocities();
        // Springs solved as constraints book their damping with the solver's losses.
        let springs = if self.integrator.constraints().is_some() {
            0.0
        } else {
            self.spring_energy_now().dissipation
        };
        let (d, p) = self.other_rates(&self.v_whole);
        let r = (springs + d, p);
        self.energy.rates = Some(r);
        r
    }

    /// The (dissipation, input) power of every force but the springs, and of the control
    /// forces, at the current positions and whole-step velocities `v`, watts.
    fn other_rates(&self, v: &[Vec3<R>]) -> (f64, f64) {
        let ctx = ForceContext {
            model: &self.model,
            t: self.state.t,
            x: &self.state.x,
            v,
        };
        let (mut d, mut p) = (0.0, 0.0);
        for (_, f) in self
            .forces
            .kinds()
            .filter(|(group, _)| *group != ForceGroup::Springs)
        {
            d += f.dissipation(&ctx);
            p += f.input_power(&ctx);
        }
        for f in self.forces.control() {
            p += f.input_power(&ctx);
        }
        (d, p)
    }

    /// Puts the whole-step velocities at the current time into `v_whole`.
    fn fill_whole_step_velocities(&mut self) {
        let mut buf = std::mem::take(&mut self.v_whole);
        buf.resize(self.state.len(), Vec3::<R>::ZERO);
        self.velocities_into(&mut buf);
        self.v_whole = buf;
    }

    /// The springs' potential and damping power at the current state (one pass of the
    /// spring kernels with their books on, kept until the state changes); needs `v_whole`
    /// filled.
    fn spring_energy_now(&mut self) -> SpringEnergy {
        if let Some(e) = self.energy.springs {
            return e;
        }
        let (model, x, v) = (&self.model, &self.state.x, &self.v_whole);
        let mut e = SpringEnergy::default();
        for s in self.forces.springs_mut() {
            e = e.plus(s.energy(model, x, v));
        }
        self.energy.springs = Some(e);
        e
    }

    /// Whether this step's force pass sums the springs' powers at the state it starts
    /// from: energy tracked, an integrator whose one evaluation per step is at the start
    /// of the step with whole-step velocities (the Euler pair, fused or not), the model's
    /// springs one force, not solved as constraints.
    pub(super) fn books_in_pass(&self) -> bool {
        self.track_energy
            && self.integrator.kind().is_fused()
            && self.state.layout == VelocityLayout::WholeStep
            && self.integrator.constraints().is_none()
            && self.forces.springs().len() == 1
    }

    /// Before a step: books the pending half of the last step where the powers now are
    /// known, and says where this step's starting powers come from.
    pub(super) fn books_begin(&mut self) -> BooksBefore {
        let in_pass = self.books_in_pass();
        let book = in_pass && self.energy.rates.is_none();
        for s in self.forces.springs_mut() {
            s.set_books(book);
        }
        if !self.track_energy {
            return BooksBefore::Off;
        }
        match self.energy.rates {
            Some(r) => {
                self.energy.settle_with(r);
                BooksBefore::Known(r)
            }
            None if in_pass => BooksBefore::InPass(self.other_rates(&self.state.v)),
            None => {
                let r = self.current_rates();
                self.energy.settle_with(r);
                BooksBefore::Known(r)
            }
        }
    }

    /// After integrating: the powers at the start of the step, with the springs' from the
    /// force pass when it summed them (and the pending half of the last step booked with
    /// them).
    pub(super) fn books_after_integrate(&mut self, before: BooksBefore) -> Option<(f64, f64)> {
        let mut booked = None;
        for s in self.forces.springs_mut() {
            booked = s.take_booked();
        }
        match before {
            BooksBefore::Off => None,
            BooksBefore::Known(r) => Some(r),
            BooksBefore::InPass((d, p)) => {
                let springs = booked.expect("the fused step's force pass books the springs");
                let r = (d + springs.dissipation, p);
                self.energy.settle_with(r);
                Some(r)
            }
        }
    }

    /// Books the half step left pending by the last step (the powers at the current state,
    /// computed now), so that the books are complete before they are read or the state or
    /// the forces change.
    pub(super) fn settle_books(&mut self) {
        if self.energy.pending != 0.0 {
            let r = self.current_rates();
            self.energy.settle_with(r);
        }
    }
}
