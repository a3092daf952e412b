//! Hooke springs with spring damping (physics.md §4).
//!
//! With d = p_b − p_a and d̂ = d/|d|:
//! f_a = [k·(|d| − ℓ) + k_D·d̂·(v_b − v_a)]·d̂, f_b = −f_a.
//! A stretched spring pulls its ends together, a compressed one pushes them apart; the
//! damping term only resists stretching and shrinking, never rigid motion.
//!
//! The sum follows the model's [`SpringPlan`]: particles in fixed chunks, each chunk adding
//! the forces of the springs it holds both ends of (computed once, added to both ends), then
//! those of the springs it shares with another chunk (computed once into a small scratch
//! array beforehand). One task owns each chunk, so no two tasks write the same particle and
//! each particle's sum is taken in one fixed order: the bits do not depend on the thread
//! count. [`SpringForces::fused_update`] runs the same sum and, while a chunk is still in
//! cache, hands each particle's acceleration to an integrator's update: one pass over the
//! particles per step.

use std::sync::Mutex;

use super::{Force, ForceContext};
use crate::integrators::FusedUpdate;
use crate::model::{Model, Springs};
use crate::parallel;
use crate::real::{Real, Vec3, Vector3};
use crate::simd::{self, Job, Simd};
use crate::spring_plan::{PLAN_CHUNK, SpringPlan};

mod kernels;

use kernels::{add_crossing, add_internal, crossing_block};

/// The springs of the model, as a force.
#[derive(Debug, Default)]
pub struct SpringForces<R: Real> {
    /// Force of each crossing spring on its `a` end, newtons (scratch, reused every step).
    crossing: Vec<Vec3<R>>,
    /// Per-thread sums of one chunk (scratch for `fused_update`).
    slots: Vec<Mutex<Vec<Vec3<R>>>>,
}

impl<R: Real> Clone for SpringForces<R> {
    fn clone(&self) -> Self {
        Self::new()
    }
}

impl<R: Real> SpringForces<R> {
    /// The spring force (no allocation until the first step).
    #[must_use]
    pub fn new() -> Self {
        Self {
            crossing: Vec::new(),
            slots: Vec::new(),
        }
    }

    /// Computes the force of every crossing spring of `plan` into the scratch array
    /// ([`kernels::crossing_block`]), in tasks of [`CROSSING_TASK`] springs (in parallel when
    /// the model is above the parallel threshold; a crossing spring's force is the same
    /// whichever task computes it).
    fn crossing_forces(
        &mut self,
        plan: &SpringPlan,
        sp: &Springs<R>,
        x: &[Vec3<R>],
        v: &[Vec3<R>],
    ) {
        let list = plan.crossing();
        self.crossing.resize(list.len(), Vec3::<R>::ZERO);
        let big = x.len() >= parallel::threshold();
        parallel::chunks1_if(big, &mut self.crossing, CROSSING_TASK, |c, out| {
            let ids = &list[c * CROSSING_TASK..c * CROSSING_TASK + out.len()];
            simd::run(CrossingJob { sp, ids, x, v, out });
        });
    }

    /// One pass over the particles, chunk by chunk: each particle's acceleration
    /// a_i = w_i·(base_i + Σ springs) + g (exactly zero for a pinned particle), with the spring
    /// sum taken in the same order as [`Force::accumulate`], is handed, a chunk of particles
    /// at a time, to `update`, which updates the chunk's `x` and `v` from them.
    /// `base`, when given, holds the other forces on each particle (newtons) and is used as
    /// scratch. Every spring force is computed from the positions and velocities at the start
    /// of the call. Returns the first particle whose update was not finite.
    pub fn fused_update(
        &mut self,
        model: &Model<R>,
        x: &mut [Vec3<R>],
        v: &mut [Vec3<R>],
        base: Option<&mut [Vec3<R>]>,
        g: Vec3<R>,
        update: FusedUpdate<R>,
    ) -> Option<usize> {
        let plan = model.spring_plan();
        let sp = &model.springs;
        self.crossing_forces(plan, sp, x, v);
        let threads = rayon::current_num_threads().max(1);
        if self.slots.len() < threads && base.is_none() {
            self.slots.resize_with(threads, || Mutex::new(Vec::new()));
        }
        let (cross, slots) = (&self.crossing, &self.slots);
        let w = &model.inv_mass;
        let pass = FusedPass {
            sp,
            plan,
            cross,
            w,
            g,
            update,
        };
        let chunk_pass = |c: usize, xc: &mut [Vec3<R>], vc: &mut [Vec3<R>], acc: &mut [Vec3<R>]| {
            simd::run(FusedChunk {
                pass: &pass,
                c,
                xc,
                vc,
                acc,
            })
        };
        match base {
            Some(base) => parallel::chunks3(x, v, base, PLAN_CHUNK, |c, xc, vc, bc| {
                chunk_pass(c, xc, vc, bc)
            }),
            None => parallel::chunks2(x, v, PLAN_CHUNK, |c, xc, vc| {
                let slot = rayon::current_thread_index().unwrap_or(0) % slots.len();
                let mut buf = slots[slot].lock().unwrap_or_else(|e| e.into_inner());
                buf.clear();
                buf.resize(xc.len(), Vec3::<R>::ZERO);
                chunk_pass(c, xc, vc, &mut buf)
            }),
        }
    }
}

/// What each chunk of [`SpringForces::fused_update`] reads.
struct FusedPass<'a, R: Real> {
    sp: &'a Springs<R>,
    plan: &'a SpringPlan,
    cross: &'a [Vec3<R>],
    w: &'a [R],
    g: Vec3<R>,
    update: FusedUpdate<R>,
}

/// Chunk `c` of a fused pass: its spring sums into `acc` (which holds the other forces),
/// accelerations, then the integrator's update. Returns the first particle that is not
/// finite.
struct FusedChunk<'a, 'b, R: Real> {
    pass: &'b FusedPass<'a, R>,
    c: usize,
    xc: &'b mut [Vec3<R>],
    vc: &'b mut [Vec3<R>],
    acc: &'b mut [Vec3<R>],
}

impl<R: Real> Job for FusedChunk<'_, '_, R> {
    type Out = Option<usize>;
    #[inline(always)]
    fn run<S: Simd>(self, s: S) -> Option<usize> {
        let Self {
            pass,
            c,
            xc,
            vc,
            acc,
        } = self;
        let start = c * PLAN_CHUNK;
        add_internal(s, pass.sp, pass.plan, c, xc, vc, acc);
        add_crossing::<R>(pass.plan.crossing_ends(c), pass.cross, acc);
        let g = pass.g;
        for (ai, &wi) in acc.iter_mut().zip(&pass.w[start..start + xc.len()]) {
            *ai = if wi == R::zero() {
                Vec3::<R>::ZERO
            } else {
                *ai * wi + g
            };
        }
        pass.update.apply(xc, vc, acc).map(|k| start + k)
    }
}

/// Chunk `c`'s spring sums (internal, then crossing) into `f`.
struct SpringChunk<'a, R: Real> {
    sp: &'a Springs<R>,
    plan: &'a SpringPlan,
    c: usize,
    x: &'a [Vec3<R>],
    v: &'a [Vec3<R>],
    f: &'a mut [Vec3<R>],
    cross: &'a [Vec3<R>],
}

impl<R: Real> Job for SpringChunk<'_, R> {
    type Out = ();
    #[inline(always)]
    fn run<S: Simd>(self, s: S) {
        add_internal(s, self.sp, self.plan, self.c, self.x, self.v, self.f);
        add_crossing::<R>(self.plan.crossing_ends(self.c), self.cross, self.f);
    }
}

/// The forces of crossing springs `ids` on their `a` ends into `out`.
struct CrossingJob<'a, R: Real> {
    sp: &'a Springs<R>,
    ids: &'a [u32],
    x: &'a [Vec3<R>],
    v: &'a [Vec3<R>],
    out: &'a mut [Vec3<R>],
}

impl<R: Real> Job for CrossingJob<'_, R> {
    type Out = ();
    #[inline(always)]
    fn run<S: Simd>(self, s: S) {
        crossing_block(s, self.sp, self.ids, self.x, self.v, self.out);
    }
}

/// Crossing springs per task of [`SpringForces::crossing_forces`].
const CROSSING_TASK: usize = 2048;

impl<R: Real> Force<R> for SpringForces<R> {
    fn name(&self) -> &str {
        "spring"
    }

    fn accumulate(&mut self, ctx: &ForceContext<R>, f: &mut [Vec3<R>]) {
        let model = ctx.model;
        if model.springs.is_empty() {
            return;
        }
        let plan = model.spring_plan();
        let sp = &model.springs;
        let (x, v) = (ctx.x, ctx.v);
        self.crossing_forces(plan, sp, x, v);
        let cross = &self.crossing;
        parallel::chunks1(f, PLAN_CHUNK, |c, fc| {
            let r = c * PLAN_CHUNK..c * PLAN_CHUNK + fc.len();
            let (x, v) = (&x[r.clone()], &v[r]);
            let f = fc;
            simd::run(SpringChunk {
                sp,
                plan,
                c,
                x,
                v,
                f,
                cross,
            });
        });
    }

    fn spring_forces(&mut self) -> Option<&mut SpringForces<R>> {
        Some(self)
    }

    fn potential_energy(&self, ctx: &ForceContext<R>) -> Option<f64> {
        let sp = &ctx.model.springs;
        let x = ctx.x;
        Some(parallel::sum(sp.len(), |s| {
            let d = x[sp.b[s] as usize] - x[sp.a[s] as usize];
            let e = d.length().as_f64() - sp.rest_length[s].as_f64();
            0.5 * sp.stiffness[s].as_f64() * e * e
        }))
    }

    fn dissipation(&self, ctx: &ForceContext<R>) -> f64 {
        // Power of the damping term: f_a·v_a + f_b·v_b = −k_D·(d̂·(v_b − v_a))² <= 0.
        let sp = &ctx.model.springs;
        let (x, v) = (ctx.x, ctx.v);
        parallel::sum(sp.len(), |s| {
            let kd = sp.damping[s].as_f64();
            if kd == 0.0 {
                return 0.0;
            }
            let (a, b) = (sp.a[s] as usize, sp.b[s] as usize);
            let d = x[b] - x[a];
            let len = d.length();
            if len <= R::min_positive_value() {
                return 0.0;
            }
            let rate = (d / len).dot(v[b] - v[a]).as_f64();
            kd * rate * rate
        })
    }

    fn as_any(&self) -> &dyn std::any::Any {
        self
    }
}

#[cfg(test)]
mod tests;
