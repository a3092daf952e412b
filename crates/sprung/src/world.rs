//! The world: a model, its state, forces, control and an integrator, stepped in fixed steps.
//!
//! One step (physics.md §1) is a short list of named stages:
//! 1. integrate (the integrator gathers forces as it needs them), with velocity damping;
//! 2. advance time;
//! 3. apply the impulses and teleports queued or scheduled for this step;
//! 4. check that every position and velocity is finite;
//! 5. attachments, rigid clusters, contacts, plasticity and breaking (world/post.rs);
//! 6. account the energy removed by damping and put in by control;
//! 7. every few steps, check for runaway growth that is still finite (world/runaway.rs).

use crate::control::Control;
use crate::damping::VelocityDamping;
use crate::error::{Error, Result, positive};
use crate::forces::{ControlForce, Force, ForceSet, SpringForces};
use crate::integrators::{Finite, Integrator, IntegratorKind, SolverSettings, System};
use crate::model::Model;
use crate::parallel;
use crate::real::{Real, Vec3, Vector3, to_f64};
use crate::shape_match::RigidCluster;
use crate::state::State;

/// A simulation: model + state + forces + control + integrator.
pub struct World<R: Real> {
    model: Model<R>,
    state: State<R>,
    /// The forces by kind, control forces included (forces/set.rs).
    forces: ForceSet<R>,
    control: Control,
    integrator: Box<dyn Integrator<R>>,
    dt: f64,
    damping: VelocityDamping,
    steps: u64,
    evaluations: u64,
    track_energy: bool,
    energy: EnergyAccount,
    /// Whole-step velocities (scratch).
    v_whole: Vec<Vec3<R>>,
    /// Positions before the last step of a frame, for interpolated drawing.
    x_before: Vec<Vec3<R>>,
    /// Time and step count at the last change of dt: t = time_origin + (steps − steps_at_origin)·dt,
    /// so that time does not accumulate rounding over long runs.
    time_origin: f64,
    steps_at_origin: u64,
    /// Attachments, colliders, particle collisions, broken springs (world/post.rs).
    post: post::PostStep<R>,
    /// Whether integrators may fuse the spring sum with their update.
    fused: bool,
    /// The linear solve's settings (implicit Euler), kept across changes of integrator.
    solver: SolverSettings,
    /// The runaway check (world/runaway.rs).
    runaway: runaway::Runaway,
}

macro_rules! system {
    ($w:expr) => {
        System {
            model: &$w.model,
            forces: &mut $w.forces,
            evaluations: &mut $w.evaluations,
            fused: $w.fused,
        }
    };
}

// After the macro, which they use.
mod access;
mod any;
mod energy;
mod events;
mod frames;
mod post;
mod runaway;
mod settings;
mod snapshot;
mod statics;

pub use any::AnyWorld;
use energy::EnergyAccount;
pub use settings::{DEFAULT_DT, StepSettings};

impl<R: Real> World<R> {
    /// A world stepping `model` from `state` (whole-step velocities) with `integrator` and
    /// fixed step `dt` seconds, every other setting the default ([`StepSettings`]). The
    /// model's springs are its first force.
    pub fn new(
        model: Model<R>,
        state: State<R>,
        integrator: IntegratorKind,
        dt: f64,
    ) -> Result<Self> {
        Self::with_settings(model, state, integrator, StepSettings::with_dt(dt))
    }

    /// A world stepping `model` from `state` (whole-step velocities) with `integrator` and
    /// `settings` (checked first). The model's springs are its first force.
    pub fn with_settings(
        model: Model<R>,
        state: State<R>,
        integrator: IntegratorKind,
        settings: StepSettings,
    ) -> Result<Self> {
        settings.validate()?;
        let dt = settings.dt;
        // The model's fields are public: what the step relies on (array lengths, spring ends
        // inside the particles, finite parameters) is checked again, and the plan derived
        // from the springs is rebuilt below, as a user may have changed them since it was made.
        model.validate()?;
        if state.len() != model.particle_count() {
            return Err(Error::invalid(
                "state",
                format!(
                    "has {} particles but the model has {}",
                    state.len(),
                    model.particle_count()
                ),
            ));
        }
        let mut model = model;
        model.rebuild_topology();
        let mut forces = ForceSet::new();
        forces.add_springs(SpringForces::<R>::new());
        let mut w = Self {
            model,
            state,
            forces,
            control: Control::default(),
            integrator: integrator.create::<R>(),
            dt,
            damping: settings.damping,
            steps: 0,
            evaluations: 0,
            track_energy: settings.energy_tracking,
            energy: EnergyAccount::default(),
            v_whole: Vec::new(),
            x_before: Vec::new(),
            time_origin: 0.0,
            steps_at_origin: 0,
            post: post::PostStep::default(),
            fused: settings.fused,
            solver: settings.solver,
            runaway: runaway::Runaway::new(settings.runaway),
        };
        w.integrator.set_solver(w.solver);
        if let Some(c) = w.integrator.constraints_mut() {
            c.set_energy_tracking(w.track_energy);
        }
        w.time_origin = w.state.t;
        w.restart_from_whole_step();
        Ok(w)
    }

    /// Adds a force (gravity, drag, …) after those already there, sorted into the force
    /// set by the kind it reports (`Force::kind`).
    pub fn add_force(&mut self, force: Box<dyn Force<R>>) {
        self.settle_books();
        let v = self.velocities();
        self.forces.add(force);
        self.state.v = v;
        self.restart_from_whole_step();
    }

    /// Adds a control force; its particles must exist.
    pub fn add_control_force(&mut self, force: ControlForce<R>) -> Result<()> {
        self.check_particles("control force", &force.particles)?;
        self.settle_books();
        let v = self.velocities();
        self.forces.add_control(force);
        self.state.v = v;
        self.restart_from_whole_step();
        Ok(())
    }

    /// Sets velocity damping.
    pub fn set_damping(&mut self, damping: VelocityDamping) -> Result<()> {
        damping.validate()?;
        self.damping = damping;
        Ok(())
    }

    /// Turns the fused step on (the default) or off. On, symplectic Euler and Euler sum the
    /// springs and update each chunk of particles in one pass; off, they run the generic
    /// path (forces into an array, then the update). Both give the same bits; off is for
    /// checking that and for measuring what the fusion saves.
    pub fn set_fused_step(&mut self, on: bool) {
        self.fused = on;
    }

    /// Turns energy bookkeeping (dissipated and injected energy, and with it the runaway
    /// check) on or off ([`StepSettings::energy_tracking`]). On, the fused step sums the
    /// springs' books in its own pass (about a tenth of a step, docs/performance.md); off is
    /// the benchmark's setting. Positions and velocities are the same either way.
    pub fn set_energy_tracking(&mut self, on: bool) {
        self.settle_books();
        self.track_energy = on;
        self.energy.invalidate();
        if let Some(c) = self.integrator.constraints_mut() {
            c.set_energy_tracking(on);
        }
    }

    /// Advances one fixed step.
    pub fn step(&mut self) -> Result<()> {
        if self.runs_in_pool() {
            crate::parallel::in_pool(|| self.step_here())
        } else {
            self.step_here()
        }
    }

    /// Whether a step runs whole on a thread of the pool: when its particle loops run in
    /// parallel (a world of [`parallel::threshold`](crate::parallel::threshold) particles or
    /// more). A smaller world steps on the calling thread, where sending each step to the
    /// pool would cost more than the step.
    fn runs_in_pool(&self) -> bool {
        self.state.len() >= crate::parallel::threshold()
    }

    /// [`step`](Self::step), on the thread it is called from.
    fn step_here(&mut self) -> Result<()> {
        let dt = R::lit(self.dt);
        let c = self.damping.factor(self.dt);
        // (Before the rates: whether the total cached at the last step is still valid is
        // known from them.)
        let numerical = self.numerical_begin();
        // The powers at the start of the step: known, or (the fused step) the springs' from
        // the step's own force pass and the other forces' now, or computed now.
        let books = self.books_begin();

        self.runaway_begin();
        self.post_begin_step();
        // 1. Integrate (with velocity damping c folded in).
        let finite = self
            .integrator
            .step(&mut system!(self), &mut self.state, dt, R::lit(c));
        let rates_before = self.books_after_integrate(books);
        self.energy.invalidate();
        // 2. Advance time.
        self.steps += 1;
        self.state.t = self.steps_time();
        // 3. Discontinuities due now.
        let events = self.apply_due_events();
        // 4. Stability (the fused step checks on its way; an event may have changed that).
        match finite {
            Finite::Checked(None) if !events => {}
            Finite::Checked(Some(i)) if !events => return Err(self.unstable(i)),
            _ => self.check_finite()?,
        }
        // 5. Attachments, contacts, plasticity and breaking.
        self.post_stages()?;
        // 6. Energy removed and put in over this step (trapezoid rule on the powers).
        if let Some((d0, p0)) = rates_before {
            if let Some(c) = self.integrator.constraints_mut() {
                self.energy.dissipated += c.take_dissipated();
            }
            let h = 0.5 * self.dt;
            self.energy.dissipated += h * d0;
            self.energy.injected += h * p0;
            let ke = if self.books_in_pass() {
                // The powers at the end are those at the start of the next step, which its
                // force pass sums: booked then (or when asked, `settle_books`).
                self.energy.pending = h;
                (c < 1.0).then(|| self.kinetic_energy_of(&self.state.v))
            } else {
                let (d1, p1) = self.current_rates();
                self.energy.dissipated += h * d1;
                self.energy.injected += h * p1;
                // (`current_rates` has just filled `v_whole`.)
                (c < 1.0).then(|| self.kinetic_energy_of(&self.v_whole))
            };
            if let Some(ke) = ke {
                // The step scaled velocities by c: KE_before = KE_after / c².
                self.energy.dissipated += ke * (1.0 / (c * c) - 1.0);
            }
        }
        if let Some(before) = numerical {
            self.numerical_end(before);
        }
        // 7. Runaway growth that is still finite (every `interval` steps).
        self.runaway_after_step()
    }

    /// Advances `n` fixed steps (stops at the first error).
    pub fn step_n(&mut self, n: u64) -> Result<()> {
        let steps = |w: &mut Self| (0..n).try_for_each(|_| w.step_here());
        if self.runs_in_pool() {
            crate::parallel::in_pool(|| steps(self))
        } else {
            steps(self)
        }
    }

    /// Changes the fixed step, keeping positions and velocities (physics.md §2).
    pub fn set_dt(&mut self, dt: f64) -> Result<()> {
        positive("dt", dt)?;
        self.settle_books();
        let (old, new) = (R::lit(self.dt), R::lit(dt));
        self.integrator
            .change_dt(&mut system!(self), &mut self.state, old, new)?;
        self.time_origin = self.state.t;
        self.steps_at_origin = self.steps;
        self.dt = dt;
        Ok(())
    }

    /// Switches integrator, keeping positions and whole-step velocities.
    pub fn set_integrator(&mut self, kind: IntegratorKind) {
        self.settle_books();
        let v = self.velocities();
        self.integrator = kind.create::<R>();
        self.integrator.set_solver(self.solver);
        if let Some(c) = self.integrator.constraints_mut() {
            c.set_energy_tracking(self.track_energy);
        }
        self.state.v = v;
        self.restart_from_whole_step();
    }

    /// Switches to the XPBD solver with these settings, keeping positions and whole-step
    /// velocities ([`set_integrator`](Self::set_integrator) with [`IntegratorKind::Xpbd`]
    /// gives the default settings).
    pub fn set_xpbd(&mut self, settings: crate::xpbd::XpbdSettings) -> Result<()> {
        settings.validate(self.model.springs.len())?;
        self.settle_books();
        let v = self.velocities();
        self.integrator = Box::new(crate::xpbd::Xpbd::new(settings));
        self.integrator
            .constraints_mut()
            .expect("xpbd solves constraints")
            .set_energy_tracking(self.track_energy);
        self.state.v = v;
        self.restart_from_whole_step();
        Ok(())
    }

    /// How many springs the XPBD solver solves chain by chain, directly
    /// ([`XpbdSettings::chains`](crate::xpbd::XpbdSettings::chains)); 0 under another
    /// integrator or with chains off.
    #[must_use]
    pub fn xpbd_chain_constraints(&self) -> usize {
        self.integrator
            .constraints()
            .map_or(0, |c| c.chain_constraints())
    }

    /// Reverses time: flips the whole-step velocities and rebuilds the integrator's state
    /// from them (physics.md §2: re-stagger leapfrog, rebuild verlet's p_old).
    pub fn reverse(&mut self) {
        self.settle_books();
        // The reversible leapfrog flips its integer state exactly (physics.md §2.13).
        if self
            .integrator
            .reverse_exactly(&mut system!(self), &mut self.state)
        {
            self.energy.rates = None;
            return;
        }
        let mut v = self.velocities();
        for vi in &mut v {
            *vi = -*vi;
        }
        self.state.v = v;
        self.restart_from_whole_step();
    }

    /// Replaces all positions (metres), keeping whole-step velocities.
    pub fn set_positions(&mut self, x: &[Vec3<R>]) -> Result<()> {
        self.check_len("positions", x.len())?;
        if let Some(i) = x.iter().position(|p| !p.is_finite()) {
            return Err(Error::invalid(
                format!("position of particle {i}"),
                "must be finite",
            ));
        }
        let e0 = self.track_energy.then(|| self.energy().total);
        let v = self.velocities();
        self.state.x.copy_from_slice(x);
        self.state.v = v;
        self.restart_from_whole_step();
        self.book_injected(e0);
        Ok(())
    }

    /// Replaces all whole-step velocities (m/s); pinned particles keep zero velocity.
    pub fn set_velocities(&mut self, v: &[Vec3<R>]) -> Result<()> {
        self.check_len("velocities", v.len())?;
        if let Some(i) = v.iter().position(|p| !p.is_finite()) {
            return Err(Error::invalid(
                format!("velocity of particle {i}"),
                "must be finite",
            ));
        }
        let e0 = self.track_energy.then(|| self.energy().total);
        self.state.v.clear();
        self.state.v.extend(v.iter().enumerate().map(|(i, &vi)| {
            if self.model.inv_mass[i] == R::zero() {
                Vec3::<R>::ZERO
            } else {
                vi
            }
        }));
        self.restart_from_whole_step();
        self.book_injected(e0);
        Ok(())
    }

    /// Books the energy change since `e0` (the total before a change of state made from
    /// outside, if energy is tracked) as injected, so the balance stays constant.
    fn book_injected(&mut self, e0: Option<f64>) {
        if let Some(e0) = e0 {
            self.energy.injected += self.energy().total - e0;
        }
    }

    /// Makes `particles` a rigid cluster matched to its present shape each step with
    /// `stiffness` in (0, 1] (1: rigid; shape_match.rs); returns its index. Errors for an
    /// empty list, an index out of range, a particle listed twice, a stiffness outside
    /// (0, 1], fewer than 3 particles or all on one line, or all pinned.
    pub fn add_rigid_cluster(&mut self, particles: &[usize], stiffness: f64) -> Result<usize> {
        let c = RigidCluster::new(&self.model, &self.state.x, particles, stiffness)?;
        self.post.clusters.push(c);
        Ok(self.post.clusters.len() - 1)
    }

    /// The rigid clusters, in the order they are projected.
    #[must_use]
    pub fn rigid_clusters(&self) -> &[RigidCluster] {
        &self.post.clusters
    }

    /// Energy removed so far by rigid clusters pulling particles to their shape, joules
    /// (negative where they added more than they removed); part of the dissipated (or
    /// injected) book.
    #[must_use]
    pub fn cluster_dissipated(&self) -> f64 {
        self.post.cluster_dissipated
    }

    // ---- internals ----

    fn steps_time(&self) -> f64 {
        self.time_origin + (self.steps - self.steps_at_origin) as f64 * self.dt
    }

    fn restart_from_whole_step(&mut self) {
        let dt = R::lit(self.dt);
        self.integrator
            .start(&mut system!(self), &mut self.state, dt);
        self.energy.invalidate();
    }

    fn check_finite(&self) -> Result<()> {
        let (x, v) = (&self.state.x, &self.state.v);
        let bad = parallel::find_first(x.len(), |i| !(x[i].is_finite() && v[i].is_finite()));
        match bad {
            None => Ok(()),
            Some(i) => Err(self.unstable(i)),
        }
    }

    /// The error for particle `i` having a non-finite position or velocity now.
    fn unstable(&self, i: usize) -> Error {
        Error::Unstable {
            step: self.steps,
            t: self.state.t,
            particle: i,
            quantity: if self.state.x[i].is_finite() {
                "velocity"
            } else {
                "position"
            },
        }
    }
}

/// Whole-step velocities as `f64` arrays (for outputs).
#[must_use]
pub fn as_f64_arrays<R: Real>(v: &[Vec3<R>]) -> Vec<[f64; 3]> {
    v.iter().map(|&p| to_f64::<R>(p)).collect()
}
