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
use crate::simd::{Level, level};
use crate::spring_plan::{PLAN_CHUNK, SpringPlan};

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

    /// Computes the force of every crossing spring of `plan` into the scratch array:
    /// [`LANES`] at a time, from ends gathered across the whole model, in tasks of
    /// [`CROSSING_TASK`] springs (in parallel when the model is above the parallel threshold;
    /// a crossing spring's force is the same whichever task computes it).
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
            #[cfg(target_arch = "x86_64")]
            match level() {
                // SAFETY: the CPU has AVX-512F and AVX2 (the level says so).
                Level::Avx512 => return unsafe { crossing_avx512(sp, ids, x, v, out) },
                // SAFETY: the CPU has AVX2 (the level says so).
                Level::Avx2 => return unsafe { crossing_avx2(sp, ids, x, v, out) },
                Level::Portable => {}
            }
            crossing_block(sp, ids, x, v, out, Level::Portable);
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
            #[cfg(target_arch = "x86_64")]
            match level() {
                // SAFETY: the CPU has AVX-512F and AVX2 (the level says so).
                Level::Avx512 => return unsafe { pass.chunk_avx512(c, xc, vc, acc) },
                // SAFETY: the CPU has AVX2 (the level says so).
                Level::Avx2 => return unsafe { pass.chunk_avx2(c, xc, vc, acc) },
                Level::Portable => {}
            }
            pass.chunk(c, xc, vc, acc, Level::Portable)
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

impl<R: Real> FusedPass<'_, R> {
    /// Chunk `c`: its spring sums into `acc` (which holds the other forces), accelerations,
    /// then the integrator's update. Returns the first particle that is not finite.
    #[inline(always)]
    fn chunk(
        &self,
        c: usize,
        xc: &mut [Vec3<R>],
        vc: &mut [Vec3<R>],
        acc: &mut [Vec3<R>],
        level: Level,
    ) -> Option<usize> {
        let start = c * PLAN_CHUNK;
        add_internal(self.sp, self.plan, c, xc, vc, acc, level);
        add_crossing::<R>(self.plan.crossing_ends(c), self.cross, acc);
        let g = self.g;
        for (ai, &wi) in acc.iter_mut().zip(&self.w[start..start + xc.len()]) {
            *ai = if wi == R::zero() {
                Vec3::<R>::ZERO
            } else {
                *ai * wi + g
            };
        }
        self.update.apply(xc, vc, acc).map(|k| start + k)
    }

    /// [`chunk`](Self::chunk) compiled for AVX2.
    ///
    /// # Safety
    /// The CPU must have AVX2.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn chunk_avx2(
        &self,
        c: usize,
        xc: &mut [Vec3<R>],
        vc: &mut [Vec3<R>],
        acc: &mut [Vec3<R>],
    ) -> Option<usize> {
        self.chunk(c, xc, vc, acc, Level::Avx2)
    }

    /// [`chunk`](Self::chunk) compiled for AVX-512F.
    ///
    /// # Safety
    /// The CPU must have AVX-512F and AVX2.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,avx512f")]
    unsafe fn chunk_avx512(
        &self,
        c: usize,
        xc: &mut [Vec3<R>],
        vc: &mut [Vec3<R>],
        acc: &mut [Vec3<R>],
    ) -> Option<usize> {
        self.chunk(c, xc, vc, acc, Level::Avx512)
    }
}

/// Chunk `c`'s spring sums (internal, then crossing) into `f`, compiled for AVX2.
///
/// # Safety
/// The CPU must have AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn springs_avx2<R: Real>(
    sp: &Springs<R>,
    plan: &SpringPlan,
    c: usize,
    x: &[Vec3<R>],
    v: &[Vec3<R>],
    f: &mut [Vec3<R>],
    cross: &[Vec3<R>],
) {
    add_internal(sp, plan, c, x, v, f, Level::Avx2);
    add_crossing::<R>(plan.crossing_ends(c), cross, f);
}

/// Chunk `c`'s spring sums (internal, then crossing) into `f`, compiled for AVX-512F.
///
/// # Safety
/// The CPU must have AVX-512F and AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,avx512f")]
unsafe fn springs_avx512<R: Real>(
    sp: &Springs<R>,
    plan: &SpringPlan,
    c: usize,
    x: &[Vec3<R>],
    v: &[Vec3<R>],
    f: &mut [Vec3<R>],
    cross: &[Vec3<R>],
) {
    add_internal(sp, plan, c, x, v, f, Level::Avx512);
    add_crossing::<R>(plan.crossing_ends(c), cross, f);
}

/// Crossing springs per task of [`SpringForces::crossing_forces`].
const CROSSING_TASK: usize = 2048;

/// The forces of springs `ids` on their `a` ends into `out`, [`LANES`] at a time; under
/// AVX-512 in f32, sixteen consecutive springs with consecutive ends (a grid's springs across
/// a chunk boundary) go through the contiguous kernel instead.
#[inline(always)]
fn crossing_block<R: Real>(
    sp: &Springs<R>,
    ids: &[u32],
    x: &[Vec3<R>],
    v: &[Vec3<R>],
    out: &mut [Vec3<R>],
    level: Level,
) {
    let _ = level;
    let mut t = 0;
    while t + LANES <= ids.len() {
        #[cfg(target_arch = "x86_64")]
        if level == Level::Avx512
            && std::any::TypeId::of::<R>() == std::any::TypeId::of::<f32>()
            && t + 16 <= ids.len()
        {
            let s0 = ids[t] as usize;
            let (a0, b0) = (sp.a[s0] as usize, sp.b[s0] as usize);
            let run = s0 + 16 <= sp.len()
                && (1..16).all(|q| {
                    ids[t + q] as usize == s0 + q
                        && sp.a[s0 + q] as usize == a0 + q
                        && sp.b[s0 + q] as usize == b0 + q
                });
            if run {
                let p16 = |p: &[R]| -> [f32; 16] {
                    let p: &[R; 16] = p.try_into().expect("16 springs");
                    bytemuck::cast(*p)
                };
                let r = s0..s0 + 16;
                let (xs, vs): (&[R], &[R]) = (bytemuck::cast_slice(x), bytemuck::cast_slice(v));
                let os: &mut [R] = bytemuck::cast_slice_mut(&mut out[t..t + 16]);
                // SAFETY: the CPU has AVX-512F (`level`); R is f32; particles a0..a0 + 16 and
                // b0..b0 + 16 are spring ends, so inside x and v (the model's particles); os
                // holds 48 components.
                unsafe {
                    crate::simd::spring_block16_f32(
                        xs.as_ptr().cast(),
                        vs.as_ptr().cast(),
                        os.as_mut_ptr().cast(),
                        a0,
                        b0,
                        &p16(&sp.stiffness[r.clone()]),
                        &p16(&sp.rest_length[r.clone()]),
                        &p16(&sp.damping[r]),
                    );
                }
                t += 16;
                continue;
            }
        }
        let z = [R::zero(); LANES];
        let (mut d, mut u) = ([z; 3], [z; 3]);
        let (mut k, mut l, mut kd) = (z, z, z);
        for q in 0..LANES {
            let s = ids[t + q] as usize;
            let (a, b) = (sp.a[s] as usize, sp.b[s] as usize);
            let (dd, vv) = ((x[b] - x[a]).to_array(), (v[b] - v[a]).to_array());
            for e in 0..3 {
                d[e][q] = dd[e];
                u[e][q] = vv[e];
            }
            (k[q], l[q], kd[q]) = (sp.stiffness[s], sp.rest_length[s], sp.damping[s]);
        }
        block_forces(&mut d, &u, &k, &l, &kd);
        for q in 0..LANES {
            out[t + q] = Vec3::<R>::new(d[0][q], d[1][q], d[2][q]);
        }
        t += LANES;
    }
    for t in t..ids.len() {
        let s = ids[t] as usize;
        let (a, b) = (sp.a[s] as usize, sp.b[s] as usize);
        out[t] = force_between(
            x[a],
            x[b],
            v[a],
            v[b],
            sp.stiffness[s],
            sp.rest_length[s],
            sp.damping[s],
        );
    }
}

/// [`crossing_block`] compiled for AVX2.
///
/// # Safety
/// The CPU must have AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn crossing_avx2<R: Real>(
    sp: &Springs<R>,
    ids: &[u32],
    x: &[Vec3<R>],
    v: &[Vec3<R>],
    out: &mut [Vec3<R>],
) {
    crossing_block(sp, ids, x, v, out, Level::Avx2);
}

/// [`crossing_block`] compiled for AVX-512F.
///
/// # Safety
/// The CPU must have AVX-512F and AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,avx512f")]
unsafe fn crossing_avx512<R: Real>(
    sp: &Springs<R>,
    ids: &[u32],
    x: &[Vec3<R>],
    v: &[Vec3<R>],
    out: &mut [Vec3<R>],
) {
    crossing_block(sp, ids, x, v, out, Level::Avx512);
}

mod kernels;

use kernels::{LANES, add_crossing, add_internal, block_forces, force_between};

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
            let (xc, vc) = (&x[r.clone()], &v[r]);
            #[cfg(target_arch = "x86_64")]
            match level() {
                // SAFETY: the CPU has AVX-512F and AVX2 (the level says so).
                Level::Avx512 => return unsafe { springs_avx512(sp, plan, c, xc, vc, fc, cross) },
                // SAFETY: the CPU has AVX2 (the level says so).
                Level::Avx2 => return unsafe { springs_avx2(sp, plan, c, xc, vc, fc, cross) },
                Level::Portable => {}
            }
            add_internal(sp, plan, c, xc, vc, fc, Level::Portable);
            add_crossing::<R>(plan.crossing_ends(c), cross, fc);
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
