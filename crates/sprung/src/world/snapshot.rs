//! `World::snapshot` and `World::restore` (snapshot.rs has the byte format).
//!
//! A snapshot holds everything the next step reads that a step, an event or a stage can
//! change: the step counter, time origin and dt; the state (t, x, v, x_prev and what v
//! holds); the model's per-particle arrays (pins released), springs (broken ones removed,
//! plastic rest lengths) and triangles (torn ones removed); the control queue, the schedule
//! and how far it has run, explosions in flight; the energy books (and the powers kept
//! from the last step); the positions before the last step; what the stages after
//! integration keep (world/post/snapshot.rs); the runaway check's start; and the
//! integrator's own state (`Integrator::save_state`). What a world is set up with and a
//! step never changes (forces, control forces, colliders, attachments' targets, clusters'
//! rest shapes) is not in it: a snapshot restores into the world it came from, or one built
//! the same way, and names what differs otherwise. Restoring then stepping gives the same
//! bits as never having stopped.

use super::World;
use super::energy::EnergyAccount;
use crate::control::{Discontinuity, ScheduledEvent};
use crate::damping::VelocityDamping;
use crate::error::{Error, Result};
use crate::explosion::{Explosion, ExplosionState};
use crate::integrators::{IntegratorKind, SolverSettings};
use crate::model::SpringFamily;
use crate::plasticity::SpringLimits;
use crate::real::Real;
use crate::snapshot::{
    SNAPSHOT_LAYOUT, Snapshot, SnapshotReader, SnapshotWriter, check_finite, precision_tag,
};
use crate::state::VelocityLayout;

fn save_discontinuity(w: &mut SnapshotWriter, d: &Discontinuity) {
    match d {
        Discontinuity::Impulse(j) => {
            w.u8(0);
            w.f64x3(*j);
        }
        Discontinuity::Teleport(d) => {
            w.u8(1);
            w.f64x3(*d);
        }
    }
}

fn load_discontinuity(r: &mut SnapshotReader, what: &str) -> Result<Discontinuity> {
    let tag = r.u8(what)?;
    let v = r.f64x3(what)?;
    if !v.iter().all(|x| x.is_finite()) {
        return Err(r.error(what, "is not finite"));
    }
    match tag {
        0 => Ok(Discontinuity::Impulse(v)),
        1 => Ok(Discontinuity::Teleport(v)),
        t => Err(r.error(what, format!("unknown kind {t} (0: impulse, 1: teleport)"))),
    }
}

fn check_particle(r: &SnapshotReader, what: &str, p: u32, n: usize) -> Result<()> {
    if (p as usize) < n {
        Ok(())
    } else {
        Err(r.error(
            what,
            format!("particle {p} is out of range (there are {n})"),
        ))
    }
}

impl<R: Real> World<R> {
    /// Everything the next step depends on, as a [`Snapshot`] (see world/snapshot.rs):
    /// [`restore`](Self::restore) it into this world, or one built the same way, and the
    /// steps that follow give the same bits as if the world had never stopped.
    #[must_use]
    pub fn snapshot(&self) -> Snapshot {
        let mut w = SnapshotWriter::new();
        let n = self.state.len();
        w.u32(SNAPSHOT_LAYOUT);
        w.u8(precision_tag(R::PRECISION));
        w.len(n);
        w.str(self.integrator.kind().name());
        // The clock.
        w.u64(self.steps);
        w.u64(self.evaluations);
        w.f64(self.dt);
        w.f64(self.time_origin);
        w.u64(self.steps_at_origin);
        match self.damping {
            VelocityDamping::None => w.u8(0),
            VelocityDamping::Exact(d) => {
                w.u8(1);
                w.f64(d);
            }
            VelocityDamping::Linear(d) => {
                w.u8(2);
                w.f64(d);
            }
        }
        w.bool(self.track_energy);
        w.bool(self.fused);
        w.f64(self.solver.tolerance);
        w.u32(self.solver.max_iterations);
        // The state.
        let s = &self.state;
        w.f64(s.t);
        w.u8(match s.layout {
            VelocityLayout::WholeStep => 0,
            VelocityLayout::HalfStepBehind => 1,
            VelocityLayout::Implicit => 2,
        });
        w.vec3s::<R>(&s.x);
        w.vec3s::<R>(&s.v);
        w.vec3s::<R>(&s.x_prev);
        // The model as the step left it.
        let m = &self.model;
        w.reals(&m.mass);
        w.reals(&m.inv_mass);
        w.reals(&m.radius);
        w.reals(&m.charge);
        let sp = &m.springs;
        w.u32s(&sp.a);
        w.u32s(&sp.b);
        w.reals(&sp.rest_length);
        w.reals(&sp.stiffness);
        w.reals(&sp.damping);
        w.bytes(&sp.family.iter().map(|&f| f as u8).collect::<Vec<_>>());
        w.len(sp.limits.len());
        for l in &sp.limits {
            w.f64(l.yield_strain);
            w.f64(l.creep_rate);
            w.f64(l.max_plastic_strain);
            w.f64(l.break_strain);
        }
        w.reals(&sp.rest_length0);
        w.u32s(&sp.id);
        w.len(m.triangles.len());
        for t in &m.triangles {
            t.iter().for_each(|&c| w.u32(c));
        }
        w.len(m.bodies.len());
        for b in &m.bodies {
            for r in [&b.particles, &b.springs, &b.triangles] {
                w.len(r.start);
                w.len(r.end);
            }
        }
        // The forces (names only: they are the world's setup) and the control.
        w.len(self.forces.len());
        for f in self.forces.iter() {
            w.str(f.name());
        }
        let c = &self.control;
        w.len(self.forces.control().len());
        w.len(c.queued.len());
        for (p, d) in &c.queued {
            w.u32(*p);
            save_discontinuity(&mut w, d);
        }
        w.len(c.schedule.len());
        for e in &c.schedule {
            w.f64(e.time);
            w.u32s(&e.particles);
            save_discontinuity(&mut w, &e.what);
        }
        w.len(c.next_event);
        w.len(c.explosions.len());
        for e in &c.explosions {
            let x = &e.explosion;
            w.f64x3(x.centre);
            for v in [x.time, x.speed, x.strength, x.shell_width, x.min_radius] {
                w.f64(v);
            }
            let (delivered, remaining) = e.progress();
            w.f64s(delivered);
            w.u64(remaining as u64);
        }
        // The books.
        let e = &self.energy;
        w.f64(e.dissipated);
        w.f64(e.injected);
        w.bool(e.rates.is_some());
        if let Some((d, p)) = e.rates {
            w.f64(d);
            w.f64(p);
        }
        w.opt_f64(e.total_now);
        w.f64(e.numerical);
        // The half step the fused pass left to be booked by the next one.
        w.f64(e.pending);
        w.vec3s::<R>(&self.x_before);
        self.post.save(&mut w);
        self.runaway.save(&mut w);
        let mut iw = SnapshotWriter::new();
        self.integrator.save_state(&mut iw);
        w.bytes(&iw.finish());
        Snapshot::from_bytes(w.finish())
    }

    /// Puts this world back where [`snapshot`](Self::snapshot) found it (that world or one
    /// built the same way: the same particles, forces, control forces, colliders,
    /// attachments and clusters). Errors, leaving the world as it was, for bytes that are
    /// not a snapshot of this layout, are truncated or corrupted, or are of a world that
    /// differs; the message names what.
    pub fn restore(&mut self, snapshot: &Snapshot) -> Result<()> {
        let r = &mut SnapshotReader::new(snapshot.as_bytes());
        let layout = r.u32("layout")?;
        if layout != SNAPSHOT_LAYOUT {
            return Err(r.error(
                "layout",
                format!("is {layout}; this sprung reads layout {SNAPSHOT_LAYOUT}"),
            ));
        }
        let tag = r.u8("precision")?;
        if tag != precision_tag(R::PRECISION) {
            return Err(r.error(
                "precision",
                format!(
                    "is of {}-byte reals; this world is {} (build it in the snapshot's precision)",
                    tag,
                    R::NAME
                ),
            ));
        }
        let n = self.state.len();
        let count = r.u64("particles")?;
        if count != n as u64 {
            return Err(r.error(
                "particles",
                format!("has {count} particles but this world has {n}"),
            ));
        }
        let kind = IntegratorKind::from_name(r.str("integrator")?)
            .map_err(|e| r.error("integrator", e.to_string()))?;
        // The clock.
        let steps = r.u64("steps")?;
        let evaluations = r.u64("evaluations")?;
        let dt = r.f64("dt")?;
        let time_origin = r.f64("time origin")?;
        let steps_at_origin = r.u64("steps")?;
        if !(dt.is_finite() && dt > 0.0 && time_origin.is_finite()) || steps_at_origin > steps {
            return Err(r.error("clock", "dt, time origin or step counts are out of range"));
        }
        let damping = match r.u8("damping")? {
            0 => VelocityDamping::None,
            1 => VelocityDamping::Exact(r.f64("damping")?),
            2 => VelocityDamping::Linear(r.f64("damping")?),
            t => return Err(r.error("damping", format!("unknown model {t}"))),
        };
        damping.validate()?;
        let track_energy = r.bool("energy tracking")?;
        let fused = r.bool("fused step")?;
        let solver = SolverSettings {
            tolerance: r.f64("solver settings")?,
            max_iterations: r.u32("solver settings")?,
        };
        solver.validate()?;
        // The state.
        let t = r.f64("time")?;
        let layout = match r.u8("velocity layout")? {
            0 => VelocityLayout::WholeStep,
            1 => VelocityLayout::HalfStepBehind,
            2 => VelocityLayout::Implicit,
            l => return Err(r.error("velocity layout", format!("unknown layout {l}"))),
        };
        let x = r.vec3s_of::<R>("positions", n)?;
        let v = r.vec3s_of::<R>("velocities", n)?;
        let x_prev = r.vec3s::<R>("previous positions")?;
        if !x_prev.is_empty() {
            r.expect_len("previous positions", x_prev.len(), n)?;
        }
        if !t.is_finite() {
            return Err(r.error("time", "is not finite"));
        }
        check_finite::<R>(r, "positions", &x)?;
        check_finite::<R>(r, "velocities", &v)?;
        check_finite::<R>(r, "previous positions", &x_prev)?;
        // The model.
        let mut model = self.model.clone();
        model.mass = r.reals("masses")?;
        model.inv_mass = r.reals("inverse masses")?;
        model.radius = r.reals("radii")?;
        model.charge = r.reals("charges")?;
        let sp = &mut model.springs;
        sp.a = r.u32s("spring ends")?;
        sp.b = r.u32s("spring ends")?;
        sp.rest_length = r.reals("rest lengths")?;
        sp.stiffness = r.reals("stiffnesses")?;
        sp.damping = r.reals("spring damping")?;
        sp.family = r
            .bytes("spring families")?
            .iter()
            .map(|&f| match f {
                0 => Ok(SpringFamily::Custom),
                1 => Ok(SpringFamily::Structural),
                2 => Ok(SpringFamily::Shear),
                3 => Ok(SpringFamily::Bending),
                f => Err(r.error("spring families", format!("unknown family {f}"))),
            })
            .collect::<Result<Vec<_>>>()?;
        let k = r.len("spring limits", 32)?;
        sp.limits = (0..k)
            .map(|_| {
                Ok(SpringLimits {
                    yield_strain: r.f64("spring limits")?,
                    creep_rate: r.f64("spring limits")?,
                    max_plastic_strain: r.f64("spring limits")?,
                    break_strain: r.f64("spring limits")?,
                })
            })
            .collect::<Result<Vec<_>>>()?;
        sp.rest_length0 = r.reals("built rest lengths")?;
        sp.id = r.u32s("spring ids")?;
        let k = r.len("triangles", 12)?;
        model.triangles = (0..k)
            .map(|_| {
                Ok([
                    r.u32("triangles")?,
                    r.u32("triangles")?,
                    r.u32("triangles")?,
                ])
            })
            .collect::<Result<Vec<_>>>()?;
        let k = r.u64("bodies")? as usize;
        r.expect_len("bodies", k, model.bodies.len())?;
        for b in &mut model.bodies {
            let mut range = || -> Result<std::ops::Range<usize>> {
                Ok(r.u64("body ranges")? as usize..r.u64("body ranges")? as usize)
            };
            b.particles = range()?;
            b.springs = range()?;
            b.triangles = range()?;
        }
        model
            .validate()
            .map_err(|e| r.error("model", e.to_string()))?;
        let topology_same = {
            let (old, new) = (&self.model.springs, &model.springs);
            old.a == new.a
                && old.b == new.b
                && old.stiffness == new.stiffness
                && old.damping == new.damping
        };
        // Forces and control.
        let k = r.len("forces", 8)?;
        let names = (0..k)
            .map(|_| r.str("forces"))
            .collect::<Result<Vec<_>>>()?;
        let ours: Vec<&str> = self.forces.iter().map(|f| f.name()).collect();
        if names != ours {
            return Err(r.error(
                "forces",
                format!(
                    "are [{}] but this world's are [{}]",
                    names.join(", "),
                    ours.join(", ")
                ),
            ));
        }
        let k = r.u64("control forces")? as usize;
        r.expect_len("control forces", k, self.forces.control().len())?;
        let k = r.len("queued impulses and teleports", 29)?;
        let queued = (0..k)
            .map(|_| {
                let p = r.u32("queued particle")?;
                check_particle(r, "queued impulses and teleports", p, n)?;
                Ok((p, load_discontinuity(r, "queued impulse or teleport")?))
            })
            .collect::<Result<Vec<_>>>()?;
        let k = r.len("scheduled events", 41)?;
        let schedule = (0..k)
            .map(|_| {
                let time = r.f64("scheduled event")?;
                let particles = r.u32s("scheduled event")?;
                for &p in &particles {
                    check_particle(r, "scheduled event", p, n)?;
                }
                let what = load_discontinuity(r, "scheduled event")?;
                Ok(ScheduledEvent {
                    time,
                    particles,
                    what,
                })
            })
            .collect::<Result<Vec<_>>>()?;
        let next_event = r.u64("next event")? as usize;
        if next_event > schedule.len() {
            return Err(r.error(
                "next event",
                format!("{next_event} is past the {} events", schedule.len()),
            ));
        }
        let k = r.len("explosions", 80)?;
        let explosions = (0..k)
            .map(|_| {
                let what = "explosion";
                let centre = r.f64x3(what)?;
                let [time, speed, strength, shell_width, min_radius] = [(); 5].map(|_| r.f64(what));
                let e = Explosion {
                    centre,
                    time: time?,
                    speed: speed?,
                    strength: strength?,
                    shell_width: shell_width?,
                    min_radius: min_radius?,
                };
                e.validate().map_err(|err| r.error(what, err.to_string()))?;
                let delivered = r.f64s(what)?;
                let remaining = r.u64(what)?;
                if !(delivered.is_empty() || delivered.len() == n) {
                    return Err(r.error(what, "its progress is not one value per particle"));
                }
                let remaining = usize::try_from(remaining).unwrap_or(usize::MAX);
                ExplosionState::with_progress(e, delivered, remaining)
                    .ok_or_else(|| r.error(what, "its progress does not add up"))
            })
            .collect::<Result<Vec<_>>>()?;
        // The books.
        let mut energy = EnergyAccount {
            dissipated: r.f64("energy books")?,
            injected: r.f64("energy books")?,
            ..EnergyAccount::default()
        };
        if r.bool("energy rates")? {
            energy.rates = Some((r.f64("energy rates")?, r.f64("energy rates")?));
        }
        energy.total_now = r.opt_f64("energy total")?;
        energy.numerical = r.f64("energy books")?;
        energy.pending = r.f64("energy books")?;
        if !(energy.pending.is_finite() && energy.pending >= 0.0) {
            return Err(r.error("energy books", "the pending time must be finite and >= 0"));
        }
        let x_before = r.vec3s::<R>("positions before the last step")?;
        if !x_before.is_empty() {
            r.expect_len("positions before the last step", x_before.len(), n)?;
        }
        let post = self.post.load(r)?;
        let runaway_start = super::runaway::Runaway::load(r)?;
        let mut integrator = kind.create::<R>();
        integrator.set_solver(solver);
        let hidden = r.bytes("integrator state")?;
        let mut ir = SnapshotReader::new(hidden);
        integrator.load_state(&mut ir, n)?;
        ir.finish()?;
        r.finish()?;
        if kind == IntegratorKind::Verlet && x_prev.len() != n {
            return Err(Error::invalid(
                "snapshot previous positions",
                "verlet needs one per particle",
            ));
        }

        // Everything is read and checked: commit.
        self.steps = steps;
        self.evaluations = evaluations;
        self.dt = dt;
        self.time_origin = time_origin;
        self.steps_at_origin = steps_at_origin;
        self.damping = damping;
        self.track_energy = track_energy;
        self.fused = fused;
        self.solver = solver;
        self.state.t = t;
        self.state.layout = layout;
        self.state.x = x;
        self.state.v = v;
        self.state.x_prev = x_prev;
        self.model = model;
        if !topology_same {
            self.model.rebuild_topology();
        }
        self.control.queued = queued;
        self.control.schedule = schedule;
        self.control.next_event = next_event;
        self.control.explosions = explosions;
        self.energy = energy;
        self.x_before = x_before;
        self.post.commit(post);
        self.runaway.set_start(runaway_start);
        self.integrator = integrator;
        Ok(())
    }
}
