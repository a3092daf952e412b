//! The stages of `World::step` after integration and the discontinuities (physics.md §1:
//! "resolve positional constraints and collisions"), in this order:
//! attachments (attach.rs) → rigid clusters (shape_match.rs) → contacts (collide/) →
//! plasticity and breaking (plasticity.rs).
//! Each is skipped when the world has none of it.

mod snapshot;

use glam::DVec3;

use super::World;
use crate::attach::{AttachTarget, Attachment};
use crate::collide::resolve::{ContactWork, Outcome, Placed};
use crate::collide::{Collider, ParticleCollisions, check_keyframes};
use crate::error::{Error, Result, finite3};
use crate::forces::interpolate;
use crate::integrators::System;
use crate::plasticity::{self, BrokenSpring};
use crate::real::{Real, Vec3, Vector3, to_f64, vec3_from};

/// One attachment and what the stage keeps about it.
#[derive(Clone, Debug)]
struct Attached {
    spec: Attachment,
    /// Position of the particle when attached (paths are offsets from it), metres.
    origin: [f64; 3],
    /// p_i − p_j to keep (particle attachments), metres.
    offset: [f64; 3],
    active: bool,
}

/// State of the post-integration stages.
#[derive(Debug, Default)]
pub(super) struct PostStep<R: Real> {
    colliders: Vec<Collider>,
    particle: Option<ParticleCollisions>,
    attachments: Vec<Attached>,
    work: ContactWork<R>,
    broken: Vec<BrokenSpring>,
    creep_scratch: Vec<f64>,
    contact_dissipated: f64,
    /// Scratch for the attachment stage: whole-step velocities, positions, moved particles.
    v_scratch: Vec<Vec3<R>>,
    x_scratch: Vec<Vec3<R>>,
    touched: Vec<usize>,
    /// Rigid clusters (shape_match.rs), in the order added.
    pub(super) clusters: Vec<crate::shape_match::RigidCluster>,
    /// Energy the clusters removed so far (negative: added), joules.
    pub(super) cluster_dissipated: f64,
}

impl<R: Real> PostStep<R> {
    fn contacts(&self) -> bool {
        !self.colliders.is_empty() || self.particle.is_some()
    }
    /// Whether a stage here puts energy in: a moving collider or a path.
    pub(super) fn adds_energy(&self) -> bool {
        self.colliders.iter().any(Collider::is_moving)
            || self
                .attachments
                .iter()
                .any(|a| matches!(a.spec.target, AttachTarget::Path(_)))
    }
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

impl<R: Real> World<R> {
    /// Adds a static or kinematic collider (physics.md §5); returns its index.
    pub fn add_collider(&mut self, collider: Collider) -> Result<usize> {
        collider
            .material
            .validate(&format!("collider '{}'", collider.name))?;
        check_keyframes(
            &format!("collider '{}' keyframes", collider.name),
            &collider.keyframes,
        )?;
        self.post.colliders.push(collider);
        Ok(self.post.colliders.len() - 1)
    }

    /// The colliders, in the order they are resolved.
    #[must_use]
    pub fn colliders(&self) -> &[Collider] {
        &self.post.colliders
    }

    /// Turns particle–particle collisions on (`Some`) or off (`None`).
    pub fn set_particle_collisions(&mut self, settings: Option<ParticleCollisions>) -> Result<()> {
        if let Some(s) = &settings {
            s.validate()?;
        }
        self.post.particle = settings;
        Ok(())
    }

    /// The particle–particle collision settings, if on.
    #[must_use]
    pub fn particle_collisions(&self) -> Option<&ParticleCollisions> {
        self.post.particle.as_ref()
    }

    /// Pins or attaches a particle (attach.rs); returns the attachment's index. A point or
    /// path attachment makes the particle kinematic at once (w = 0, velocity 0).
    pub fn attach(&mut self, a: Attachment) -> Result<usize> {
        self.check_index(a.particle)?;
        if let Some(t) = a.release.filter(|t| !t.is_finite()) {
            return Err(Error::invalid(
                "attachment release",
                format!("must be a finite time, got {t}"),
            ));
        }
        let i = a.particle;
        let origin = to_f64::<R>(self.state.x[i]);
        let mut offset = [0.0; 3];
        match &a.target {
            AttachTarget::Point(p) => finite3("attachment point", *p)?,
            AttachTarget::Path(keys) => {
                if keys.is_empty() {
                    return Err(Error::invalid(
                        "attachment path",
                        "needs at least one (time, offset) key",
                    ));
                }
                check_keyframes("attachment path", keys)?;
            }
            AttachTarget::Particle { other, offset: o } => {
                self.check_index(*other)?;
                if *other == i {
                    return Err(Error::invalid(
                        "attachment",
                        format!("particle {i} cannot be attached to itself"),
                    ));
                }
                offset = match o {
                    Some(o) => {
                        finite3("attachment offset", *o)?;
                        *o
                    }
                    None => sub(origin, to_f64::<R>(self.state.x[*other])),
                };
            }
        }
        if a.is_kinematic() {
            let mut v = self.velocities();
            v[i] = Vec3::<R>::ZERO;
            self.model.inv_mass[i] = R::zero();
            self.state.v = v;
            self.restart_from_whole_step();
        }
        self.post.attachments.push(Attached {
            spec: a,
            origin,
            offset,
            active: true,
        });
        Ok(self.post.attachments.len() - 1)
    }

    /// The attachments, each with whether it still holds.
    pub fn attachments(&self) -> impl Iterator<Item = (&Attachment, bool)> {
        self.post.attachments.iter().map(|a| (&a.spec, a.active))
    }

    /// The springs that broke so far, in the order they broke.
    #[must_use]
    pub fn broken_springs(&self) -> &[BrokenSpring] {
        &self.post.broken
    }

    /// Energy removed by contacts so far (restitution and friction), joules; part of
    /// `EnergyReport::dissipated`.
    #[must_use]
    pub fn contact_dissipated(&self) -> f64 {
        self.post.contact_dissipated
    }

    /// Before integration: the whole-step velocities the contact stage compares with.
    pub(super) fn post_begin_step(&mut self) {
        if self.post.contacts() {
            let mut v0 = std::mem::take(&mut self.post.work.v0);
            v0.resize(self.state.len(), Vec3::<R>::ZERO);
            self.velocities_into(&mut v0);
            self.post.work.v0 = v0;
        }
    }

    /// Attachments, contacts, plasticity and breaking, in that order. A contact that gives a
    /// non-finite position or velocity (a blow-up reaching the contact stage) is
    /// `Error::Unstable`.
    pub(super) fn post_stages(&mut self) -> Result<()> {
        if !self.post.attachments.is_empty() {
            self.apply_attachments();
        }
        if !self.post.clusters.is_empty() {
            self.apply_shape_matching();
        }
        if self.post.contacts() {
            self.resolve_contacts()?;
        }
        if !self.model.springs.limits.is_empty() {
            self.update_topology();
        }
        Ok(())
    }

    /// The rigid-cluster stage: each cluster moved toward its shape in turn, on whole-step
    /// velocities; the energy it removes (measured: kinetic plus every potential, before
    /// and after) is dissipated, or injected where it adds some.
    fn apply_shape_matching(&mut self) {
        let mut v = std::mem::take(&mut self.post.v_scratch);
        v.resize(self.state.len(), Vec3::<R>::ZERO);
        self.velocities_into(&mut v);
        let mut x = std::mem::take(&mut self.post.x_scratch);
        x.clone_from(&self.state.x);
        let before = self
            .track_energy
            .then(|| self.kinetic_energy_of(&v) + self.potential_at(&x, &v));
        let mut clusters = std::mem::take(&mut self.post.clusters);
        for c in &mut clusters {
            c.project(&self.model, &mut x, &mut v, self.dt);
        }
        self.post.clusters = clusters;
        if let Some(before) = before {
            let net = before - self.kinetic_energy_of(&v) - self.potential_at(&x, &v);
            if net >= 0.0 {
                self.energy.dissipated += net;
            } else {
                self.energy.injected -= net;
            }
            self.post.cluster_dissipated += net;
        }
        let clusters = std::mem::take(&mut self.post.clusters);
        let moved = clusters
            .iter()
            .flat_map(|c| c.particles().iter().map(|&p| p as usize));
        self.set_particles(moved.map(|i| (i, x[i], v[i])));
        self.post.clusters = clusters;
        (self.post.v_scratch, self.post.x_scratch) = (v, x);
    }

    /// Sets positions and whole-step velocities after a stage changed them (or the forces)
    /// and rebuilds the integrator's state from them (leapfrog re-staggers, verlet rebuilds
    /// p_old), so that the whole-step velocity is exactly `v` at the new positions and
    /// forces, as for teleports (physics.md §5).
    fn set_whole_step(&mut self, x: Option<&[Vec3<R>]>, v: Vec<Vec3<R>>) {
        if let Some(x) = x {
            self.state.x.copy_from_slice(x);
        }
        self.state.v = v;
        self.restart_from_whole_step();
    }

    /// Commits what a stage changed: each `(i, x, v)` sets particle i's position and
    /// whole-step velocity, reusing the integrator's last force evaluation
    /// (`Integrator::set_particle`): no evaluation here, so every step costs the
    /// integrator's own evaluations whatever the stages did.
    fn set_particles(&mut self, changes: impl Iterator<Item = (usize, Vec3<R>, Vec3<R>)>) {
        let dt = R::lit(self.dt);
        let mut any = false;
        for (i, x, v) in changes {
            self.integrator
                .set_particle(&mut system!(self), &mut self.state, i, x, v, dt);
            any = true;
        }
        if any {
            self.energy.invalidate();
        }
    }

    fn apply_attachments(&mut self) {
        let (t, dt) = (self.state.t, self.dt);
        let due = |a: &Attached| a.active && a.spec.release.is_some_and(|r| r <= t + 1e-9 * dt);
        let mut list = std::mem::take(&mut self.post.attachments);
        // Where each kinematic particle belongs now, and how far it is from there.
        let moves: Vec<(usize, [f64; 3])> = list
            .iter()
            .enumerate()
            .filter(|(_, a)| a.active && a.spec.is_kinematic())
            .filter_map(|(k, a)| {
                let i = a.spec.particle;
                let target = match &a.spec.target {
                    AttachTarget::Point(p) => *p,
                    AttachTarget::Path(keys) => {
                        let o = interpolate(keys, t);
                        [0, 1, 2].map(|c| a.origin[c] + o[c])
                    }
                    AttachTarget::Particle { .. } => return None,
                };
                let d = sub(target, to_f64::<R>(self.state.x[i]));
                (d != [0.0; 3] || due(a)).then_some((k, d))
            })
            .collect();
        let joins = list.iter().any(|a| a.active && !a.spec.is_kinematic());
        if moves.is_empty() && !joins {
            self.post.attachments = list;
            return;
        }
        // Kinematic moves and releases put energy in from outside: measure it.
        let e0 = (self.track_energy && !moves.is_empty()).then(|| self.energy().total);
        let mut v = std::mem::take(&mut self.post.v_scratch);
        v.resize(self.state.len(), Vec3::<R>::ZERO);
        self.velocities_into(&mut v);
        let mut x = std::mem::take(&mut self.post.x_scratch);
        x.clone_from(&self.state.x);
        let mut touched = std::mem::take(&mut self.post.touched);
        touched.clear();
        let mut released = false;
        for &(k, d) in &moves {
            let a = &mut list[k];
            let i = a.spec.particle;
            x[i] += vec3_from::<R>(d);
            touched.push(i);
            if due(a) {
                a.active = false;
                released = true;
                self.model.inv_mass[i] = R::one() / self.model.mass[i];
                if let AttachTarget::Path(keys) = &a.spec.target {
                    let (p0, p1) = (interpolate(keys, t - dt), interpolate(keys, t));
                    v[i] = vec3_from::<R>([0, 1, 2].map(|c| (p1[c] - p0[c]) / dt));
                }
            }
        }
        let moved_only = self.join_particles(&mut list, t, dt, &mut x, &mut v, &mut touched);
        if released {
            // A released particle starts to feel forces (w was 0): its acceleration is new,
            // so the integrator restarts from whole-step velocities (once, at the release).
            self.set_whole_step(Some(&x), v.clone());
        } else {
            self.set_particles(touched.iter().map(|&i| (i, x[i], v[i])));
        }
        (self.post.v_scratch, self.post.x_scratch, self.post.touched) = (v, x, touched);
        if let Some(e0) = e0 {
            self.energy.injected += self.energy().total - e0 - moved_only;
        }
        self.post.attachments = list;
    }

    /// Particle–particle joins: share the position error by inverse mass, then give both
    /// the common velocity; the kinetic energy lost is dissipated (and returned as negative
    /// change, so the caller's energy measurement does not count it as injected).
    fn join_particles(
        &mut self,
        list: &mut [Attached],
        t: f64,
        dt: f64,
        x: &mut [Vec3<R>],
        v: &mut [Vec3<R>],
        touched: &mut Vec<usize>,
    ) -> f64 {
        let mut lost = 0.0;
        for a in list
            .iter_mut()
            .filter(|a| a.active && !a.spec.is_kinematic())
        {
            let AttachTarget::Particle { other: j, .. } = a.spec.target else {
                continue;
            };
            let i = a.spec.particle;
            if a.spec.release.is_some_and(|r| r <= t + 1e-9 * dt) {
                a.active = false;
                continue;
            }
            let (wi, wj) = (
                self.model.inv_mass[i].as_f64(),
                self.model.inv_mass[j].as_f64(),
            );
            if wi + wj == 0.0 {
                continue;
            }
            let (fi, fj) = (wi / (wi + wj), wj / (wi + wj));
            let err = DVec3::from(sub(sub(to_f64::<R>(x[i]), to_f64::<R>(x[j])), a.offset));
            let u = DVec3::from(to_f64::<R>(v[i])) - DVec3::from(to_f64::<R>(v[j]));
            x[i] += vec3_from::<R>((-err * fi).to_array());
            x[j] += vec3_from::<R>((err * fj).to_array());
            v[i] += vec3_from::<R>((-u * fi).to_array());
            v[j] += vec3_from::<R>((u * fj).to_array());
            lost += 0.5 * u.length_squared() / (wi + wj);
            touched.extend([i, j]);
        }
        self.energy.dissipated += lost;
        -lost
    }

    fn resolve_contacts(&mut self) -> Result<()> {
        let (t, dt, n) = (self.state.t, self.dt, self.state.len());
        let mut w = std::mem::take(&mut self.post.work);
        w.v1.resize(n, Vec3::<R>::ZERO);
        self.velocities_into(&mut w.v1);
        if w.v0.len() != n {
            w.v0.clone_from(&w.v1);
        }
        w.x.clone_from(&self.state.x);
        w.v.clone_from(&w.v1);
        w.out.clear();
        w.out.resize(n, Outcome::default());
        let placed: Vec<Placed> = self
            .post
            .colliders
            .iter()
            .map(|c| Placed {
                shape: c.shape_at(t),
                velocity: DVec3::from(c.velocity_at(t, dt)),
                material: c.material,
            })
            .collect();
        // Colliders, then pairs (against the particles the colliders hold), then colliders
        // again, so that no particle ends the step inside one.
        let (mut dissipated, mut injected) = w.resolve_colliders(&self.model, &placed, dt);
        if let Some(pc) = self.post.particle {
            // Particle pairs: what they removed is measured, kinetic energy plus every
            // potential before and after (shock propagation and position projection in a
            // stack move particles through gravity and springs, which no per-contact estimate
            // follows). A pass that adds energy, as projection can by a little, has it
            // counted as injected.
            let before = self.kinetic_energy_of(&w.v) + self.potential_at(&w.x, &w.v);
            w.resolve_pairs(&self.model, &pc, dt);
            let net = before - self.kinetic_energy_of(&w.v) - self.potential_at(&w.x, &w.v);
            if net >= 0.0 {
                dissipated += net;
            } else {
                injected -= net;
            }
            let (d, i) = w.resolve_colliders(&self.model, &placed, dt);
            dissipated += d;
            injected += i;
        }
        if let Some(i) = w.out.iter().position(|o| o.non_finite) {
            let quantity = if w.x[i].is_finite() {
                "velocity"
            } else {
                "position"
            };
            self.post.work = w;
            return Err(Error::Unstable {
                step: self.steps,
                t: self.state.t,
                particle: i,
                quantity,
            });
        }
        let hits = w.out.iter().enumerate().filter(|(_, o)| o.hit);
        self.set_particles(hits.map(|(i, _)| (i, w.x[i], w.v[i])));
        self.post.work = w;
        self.energy.dissipated += dissipated;
        self.energy.injected += injected;
        self.post.contact_dissipated += dissipated;
        Ok(())
    }

    fn update_topology(&mut self) {
        let broken = plasticity::find_broken(&self.model.springs, &self.state.x);
        // Whole-step velocities with the forces before a spring breaks, kept across it (the
        // integrator restarts from them: a break is rare, and a whole spring's force goes).
        let v = (!broken.is_empty()).then(|| self.velocities());
        if !broken.is_empty() {
            let sp = &self.model.springs;
            for &(s, strain, e) in &broken {
                let (a, b) = (sp.a[s], sp.b[s]);
                self.post.broken.push(BrokenSpring {
                    step: self.steps,
                    t: self.state.t,
                    a,
                    b,
                    strain,
                    index: s,
                    id: sp.id(s),
                });
                self.energy.dissipated += e;
            }
            let idx: Vec<usize> = broken.iter().map(|b| b.0).collect();
            plasticity::remove_springs(&mut self.model, &idx);
        }
        let mut scratch = std::mem::take(&mut self.post.creep_scratch);
        let lost = plasticity::creep(
            &mut self.model.springs,
            &self.state.x,
            self.dt,
            &mut scratch,
        );
        self.post.creep_scratch = scratch;
        if lost > 0.0 {
            // Creep moves rest lengths by a little each step: the integrator keeps its last
            // evaluation, and the next one sees the new rest lengths.
            self.energy.dissipated += lost;
            self.energy.invalidate();
        }
        if let Some(v) = v {
            self.set_whole_step(None, v);
        }
    }
}
