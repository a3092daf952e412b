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

use rayon::prelude::*;

use super::{Force, ForceContext, ForceKind};
use crate::integrators::FusedUpdate;
use crate::model::{Model, Springs};
use crate::parallel;
use crate::real::{Real, Vec3, Vector3};
use crate::simd::{self, Job, Simd};
use crate::spring_plan::{PLAN_CHUNK, SpringPlan};

mod books;
mod kernels;

pub use books::SpringEnergy;
use books::{Books, EnergyLanes, NoBooks};
use kernels::{add_crossing, add_internal, crossing_block};

/// Runs `$pass(c, item)` over the chunks of a particle array (the items of `$par` in
/// parallel at or above the parallel threshold of `$n` particles, else those of `$seq`, the
/// same items) into `$out`, and gives the first non-finite particle any returned and the
/// chunks' energy, added in chunk order.
macro_rules! over_chunks {
    ($out:expr, $n:expr, $par:expr, $seq:expr, $pass:expr $(,)?) => {{
        let out: &mut Vec<(Option<usize>, SpringEnergy)> = $out;
        let pass = $pass;
        if $n >= parallel::threshold() {
            $par.enumerate()
                .map(|(c, t)| pass(c, t))
                .collect_into_vec(out);
        } else {
            out.clear();
            out.extend($seq.enumerate().map(|(c, t)| pass(c, t)));
        }
        first_and_total(out)
    }};
}

/// The springs of the model, as a force.
#[derive(Debug, Default)]
pub struct SpringForces<R: Real> {
    /// Force of each crossing spring on its `a` end, newtons (scratch, reused every step).
    crossing: Vec<Vec3<R>>,
    /// Per-thread sums of one chunk (scratch for `fused_update`).
    slots: Vec<Mutex<Vec<Vec3<R>>>>,
    /// Each crossing task's energy, then each chunk's first non-finite particle and energy
    /// (scratch).
    task_energy: Vec<SpringEnergy>,
    chunk_out: Vec<(Option<usize>, SpringEnergy)>,
    /// Forces of [`SpringForces::energy`], discarded (scratch).
    energy_scratch: Vec<Vec3<R>>,
    /// Whether each sum books the springs' energy ([`SpringForces::set_books`]).
    books: bool,
    /// The energy the last sum booked, until taken.
    booked: Option<SpringEnergy>,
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
        Self::default()
    }

    /// Turns the energy books of every later sum on or off: with them on, the pass that sums
    /// the forces also sums the springs' potential and damping power at the positions and
    /// velocities it reads ([`take_booked`](Self::take_booked)). It changes no force.
    pub fn set_books(&mut self, on: bool) {
        self.books = on;
        self.booked = None;
    }

    /// The energy booked by the last sum since it was last taken (books on), at the
    /// positions and velocities that sum read.
    pub fn take_booked(&mut self) -> Option<SpringEnergy> {
        self.booked.take()
    }

    /// The springs' potential and damping power at positions `x` and whole-step velocities
    /// `v`, by the sum of the forces with its books on (the same kernels; the forces are
    /// discarded).
    pub fn energy(&mut self, model: &Model<R>, x: &[Vec3<R>], v: &[Vec3<R>]) -> SpringEnergy {
        let mut f = std::mem::take(&mut self.energy_scratch);
        f.clear();
        f.resize(x.len(), Vec3::<R>::ZERO);
        let e = self.sum::<EnergyLanes<R>>(model, x, v, &mut f);
        self.energy_scratch = f;
        e
    }

    /// Computes the force of every crossing spring of `plan` into the scratch array
    /// ([`kernels::crossing_block`]), in tasks of [`CROSSING_TASK`] springs (in parallel when
    /// the model is above the parallel threshold; a crossing spring's force is the same
    /// whichever task computes it).
    /// With books (`B::ON`), returns the crossing springs' energy (the tasks' totals in
    /// task order).
    fn crossing_forces<B: Books<R>>(
        &mut self,
        plan: &SpringPlan,
        sp: &Springs<R>,
        x: &[Vec3<R>],
        v: &[Vec3<R>],
    ) -> SpringEnergy {
        let list = plan.crossing();
        self.crossing.resize(list.len(), Vec3::<R>::ZERO);
        let big = x.len() >= parallel::threshold();
        let task = |(c, out): (usize, &mut [Vec3<R>])| {
            let ids = &list[c * CROSSING_TASK..c * CROSSING_TASK + out.len()];
            simd::run(CrossingJob::<R, B> {
                sp,
                ids,
                x,
                v,
                out,
                books: std::marker::PhantomData,
            })
        };
        if !B::ON {
            parallel::chunks1_if(big, &mut self.crossing, CROSSING_TASK, |c, out| {
                task((c, out));
            });
            return SpringEnergy::default();
        }
        let e = &mut self.task_energy;
        if big {
            self.crossing
                .par_chunks_mut(CROSSING_TASK)
                .enumerate()
                .map(task)
                .collect_into_vec(e);
        } else {
            e.clear();
            e.extend(
                self.crossing
                    .chunks_mut(CROSSING_TASK)
                    .enumerate()
                    .map(task),
            );
        }
        e.iter().fold(SpringEnergy::default(), |a, &b| a.plus(b))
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
        if self.books {
            let (bad, e) = self.fused_with::<EnergyLanes<R>>(model, x, v, base, g, update);
            self.booked = Some(e);
            bad
        } else {
            self.fused_with::<NoBooks>(model, x, v, base, g, update).0
        }
    }

    // (The closures name their chunk types: a zip of three mutable slices.)
    #[allow(clippy::type_complexity)]
    fn fused_with<B: Books<R>>(
        &mut self,
        model: &Model<R>,
        x: &mut [Vec3<R>],
        v: &mut [Vec3<R>],
        base: Option<&mut [Vec3<R>]>,
        g: Vec3<R>,
        update: FusedUpdate<R>,
    ) -> (Option<usize>, SpringEnergy) {
        let plan = model.spring_plan();
        let sp = &model.springs;
        let cross_energy = self.crossing_forces::<B>(plan, sp, x, v);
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
            simd::run(FusedChunk::<R, B> {
                pass: &pass,
                c,
                xc,
                vc,
                acc,
                books: std::marker::PhantomData,
            })
        };
        let n = x.len();
        let out = &mut self.chunk_out;
        let (bad, e) = match base {
            Some(base) => over_chunks!(
                out,
                n,
                x.par_chunks_mut(PLAN_CHUNK)
                    .zip(v.par_chunks_mut(PLAN_CHUNK))
                    .zip(base.par_chunks_mut(PLAN_CHUNK)),
                x.chunks_mut(PLAN_CHUNK)
                    .zip(v.chunks_mut(PLAN_CHUNK))
                    .zip(base.chunks_mut(PLAN_CHUNK)),
                |c, ((xc, vc), bc): ((&mut [Vec3<R>], &mut [Vec3<R>]), &mut [Vec3<R>])| {
                    chunk_pass(c, xc, vc, bc)
                },
            ),
            None => over_chunks!(
                out,
                n,
                x.par_chunks_mut(PLAN_CHUNK)
                    .zip(v.par_chunks_mut(PLAN_CHUNK)),
                x.chunks_mut(PLAN_CHUNK).zip(v.chunks_mut(PLAN_CHUNK)),
                |c, (xc, vc): (&mut [Vec3<R>], &mut [Vec3<R>])| {
                    let slot = rayon::current_thread_index().unwrap_or(0) % slots.len();
                    let mut buf = slots[slot].lock().unwrap_or_else(|e| e.into_inner());
                    buf.clear();
                    buf.resize(xc.len(), Vec3::<R>::ZERO);
                    chunk_pass(c, xc, vc, &mut buf)
                },
            ),
        };
        (bad, cross_energy.plus(e))
    }

    /// The spring forces at (`x`, `v`) added into `f`, chunk by chunk; with books
    /// (`B::ON`), returns their energy (the crossing springs', then each chunk's, in order).
    fn sum<B: Books<R>>(
        &mut self,
        model: &Model<R>,
        x: &[Vec3<R>],
        v: &[Vec3<R>],
        f: &mut [Vec3<R>],
    ) -> SpringEnergy {
        if model.springs.is_empty() {
            return SpringEnergy::default();
        }
        let plan = model.spring_plan();
        let sp = &model.springs;
        let cross_energy = self.crossing_forces::<B>(plan, sp, x, v);
        let cross = &self.crossing;
        let chunk = |c: usize, fc: &mut [Vec3<R>]| {
            let r = c * PLAN_CHUNK..c * PLAN_CHUNK + fc.len();
            let (x, v) = (&x[r.clone()], &v[r]);
            simd::run(SpringChunk::<R, B> {
                sp,
                plan,
                c,
                x,
                v,
                f: fc,
                cross,
                books: std::marker::PhantomData,
            })
        };
        if !B::ON {
            parallel::chunks1(f, PLAN_CHUNK, |c, fc| {
                chunk(c, fc);
            });
            return SpringEnergy::default();
        }
        let (_, e) = over_chunks!(
            &mut self.chunk_out,
            f.len(),
            f.par_chunks_mut(PLAN_CHUNK),
            f.chunks_mut(PLAN_CHUNK),
            |c, fc: &mut [Vec3<R>]| (None, chunk(c, fc)),
        );
        cross_energy.plus(e)
    }
}

/// The first non-finite particle of any chunk, and the chunks' energy added in order.
fn first_and_total(out: &[(Option<usize>, SpringEnergy)]) -> (Option<usize>, SpringEnergy) {
    out.iter()
        .fold((None, SpringEnergy::default()), |(bad, e), &(b, ce)| {
            let first = match (bad, b) {
                (Some(p), Some(q)) => Some(p.min(q)),
                (p, q) => p.or(q),
            };
            (first, e.plus(ce))
        })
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
struct FusedChunk<'a, 'b, R: Real, B> {
    pass: &'b FusedPass<'a, R>,
    c: usize,
    xc: &'b mut [Vec3<R>],
    vc: &'b mut [Vec3<R>],
    acc: &'b mut [Vec3<R>],
    books: std::marker::PhantomData<B>,
}

impl<R: Real, B: Books<R>> Job for FusedChunk<'_, '_, R, B> {
    type Out = (Option<usize>, SpringEnergy);
    #[inline(always)]
    fn run<S: Simd>(self, s: S) -> (Option<usize>, SpringEnergy) {
        let Self {
            pass,
            c,
            xc,
            vc,
            acc,
            ..
        } = self;
        let start = c * PLAN_CHUNK;
        let mut books = B::default();
        add_internal(s, &mut books, pass.sp, pass.plan, c, xc, vc, acc);
        add_crossing::<R>(pass.plan.crossing_ends(c), pass.cross, acc);
        let g = pass.g;
        for (ai, &wi) in acc.iter_mut().zip(&pass.w[start..start + xc.len()]) {
            *ai = if wi == R::zero() {
                Vec3::<R>::ZERO
            } else {
                *ai * wi + g
            };
        }
        let bad = pass.update.apply(xc, vc, acc).map(|k| start + k);
        (bad, books.finish())
    }
}

/// Chunk `c`'s spring sums (internal, then crossing) into `f`.
struct SpringChunk<'a, R: Real, B> {
    sp: &'a Springs<R>,
    plan: &'a SpringPlan,
    c: usize,
    x: &'a [Vec3<R>],
    v: &'a [Vec3<R>],
    f: &'a mut [Vec3<R>],
    cross: &'a [Vec3<R>],
    books: std::marker::PhantomData<B>,
}

impl<R: Real, B: Books<R>> Job for SpringChunk<'_, R, B> {
    type Out = SpringEnergy;
    #[inline(always)]
    fn run<S: Simd>(self, s: S) -> SpringEnergy {
        let mut books = B::default();
        let (sp, plan, c) = (self.sp, self.plan, self.c);
        add_internal(s, &mut books, sp, plan, c, self.x, self.v, self.f);
        add_crossing::<R>(self.plan.crossing_ends(self.c), self.cross, self.f);
        books.finish()
    }
}

/// The forces of crossing springs `ids` on their `a` ends into `out`.
struct CrossingJob<'a, R: Real, B> {
    sp: &'a Springs<R>,
    ids: &'a [u32],
    x: &'a [Vec3<R>],
    v: &'a [Vec3<R>],
    out: &'a mut [Vec3<R>],
    books: std::marker::PhantomData<B>,
}

impl<R: Real, B: Books<R>> Job for CrossingJob<'_, R, B> {
    type Out = SpringEnergy;
    #[inline(always)]
    fn run<S: Simd>(self, s: S) -> SpringEnergy {
        let mut books = B::default();
        crossing_block(s, &mut books, self.sp, self.ids, self.x, self.v, self.out);
        books.finish()
    }
}

/// Crossing springs per task of [`SpringForces::crossing_forces`].
const CROSSING_TASK: usize = 2048;

impl<R: Real> Force<R> for SpringForces<R> {
    fn name(&self) -> &str {
        "spring"
    }

    fn accumulate(&mut self, ctx: &ForceContext<R>, f: &mut [Vec3<R>]) {
        if self.books {
            let e = self.sum::<EnergyLanes<R>>(ctx.model, ctx.x, ctx.v, f);
            self.booked = Some(e);
        } else {
            self.sum::<NoBooks>(ctx.model, ctx.x, ctx.v, f);
        }
    }

    fn kind(&self) -> ForceKind<'_> {
        ForceKind::Springs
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
