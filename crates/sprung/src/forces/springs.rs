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
use crate::spring_plan::{PLAN_CHUNK, PlanItem, SpringPlan};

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

/// Springs whose forces are computed together, as arrays the compiler vectorises.
const LANES: usize = 8;

/// Force on the `a` end of a spring whose ends are `d` = x_b − x_a apart and separate at
/// `dv` = v_b − v_a (physics.md §4); zero when the ends coincide (never a NaN). Every spring
/// force in sprung is this expression, lane by lane, so the bits do not depend on which
/// loop computed it.
#[inline(always)]
fn lane<R: Real>(d: [R; 3], dv: [R; 3], k: R, rest: R, kd: R) -> [R; 3] {
    let len = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
    let inv = R::one() / len;
    let u = [d[0] * inv, d[1] * inv, d[2] * inv];
    let mag = k * (len - rest) + kd * (u[0] * dv[0] + u[1] * dv[1] + u[2] * dv[2]);
    if len > R::min_positive_value() {
        [u[0] * mag, u[1] * mag, u[2] * mag]
    } else {
        [R::zero(); 3]
    }
}

/// Force of a spring on its `a` end, from its ends' positions and velocities.
#[inline(always)]
fn force_between<R: Real>(
    xa: Vec3<R>,
    xb: Vec3<R>,
    va: Vec3<R>,
    vb: Vec3<R>,
    k: R,
    rest: R,
    kd: R,
) -> Vec3<R> {
    let (d, dv) = ((xb - xa).to_array(), (vb - va).to_array());
    let f = lane(d, dv, k, rest, kd);
    Vec3::<R>::new(f[0], f[1], f[2])
}

/// The force of [`LANES`] springs on their `a` ends, from their ends' separations `d` and
/// separation speeds `u` (component arrays); the result replaces `d`. The expression of
/// [`lane`], one stage at a time over the arrays, so that the compiler vectorises it.
#[inline(always)]
fn block_forces<R: Real>(
    d: &mut [[R; LANES]; 3],
    u: &[[R; LANES]; 3],
    k: &[R; LANES],
    rest: &[R; LANES],
    kd: &[R; LANES],
) {
    let z = [R::zero(); LANES];
    let mut len = z;
    for q in 0..LANES {
        len[q] = (d[0][q] * d[0][q] + d[1][q] * d[1][q] + d[2][q] * d[2][q]).sqrt();
    }
    let mut inv = z;
    for q in 0..LANES {
        inv[q] = R::one() / len[q];
    }
    for dc in d.iter_mut() {
        for q in 0..LANES {
            dc[q] *= inv[q];
        }
    }
    let mut mag = z;
    for q in 0..LANES {
        mag[q] = k[q] * (len[q] - rest[q])
            + kd[q] * (d[0][q] * u[0][q] + d[1][q] * u[1][q] + d[2][q] * u[2][q]);
    }
    for dc in d.iter_mut() {
        for q in 0..LANES {
            let ok = len[q] > R::min_positive_value();
            dc[q] = if ok { dc[q] * mag[q] } else { R::zero() };
        }
    }
}

/// Springs of a segment whose forces are computed before they are added to their ends.
const SEGMENT_BATCH: usize = 256;

/// Adds the forces of chunk `c`'s internal springs to `f`, item by item in the plan's order;
/// `x`, `v` and `f` are the chunk's slices. `level`: what the CPU has and this code is
/// compiled for ([`simd::level`](crate::simd::level)).
#[inline(always)]
fn add_internal<R: Real>(
    sp: &Springs<R>,
    plan: &SpringPlan,
    c: usize,
    x: &[Vec3<R>],
    v: &[Vec3<R>],
    f: &mut [Vec3<R>],
    level: Level,
) {
    let len = plan.chunk_len(c);
    assert!(
        x.len() == len && v.len() == len && f.len() == len,
        "chunk slices"
    );
    let mut ends = plan.local_ends(c);
    let mut buf = [R::zero(); 3 * SEGMENT_BATCH];
    for item in plan.items(c) {
        match *item {
            PlanItem::Segment {
                first,
                len,
                a,
                b,
                uniform,
            } => {
                let r = first as usize..(first + len) as usize;
                let seg = (r, a.into(), b.into(), uniform);
                add_segment(sp, seg, x, v, f, &mut buf, level);
            }
            PlanItem::Gather { first, len } => {
                let (ij, rest) = ends.split_at(len as usize);
                ends = rest;
                add_gathered(sp, first as usize, ij, x, v, f);
            }
        }
    }
}

/// Adds the forces of springs `springs`, spring `springs.start + q` joining particles
/// `a + q` and `b + q` of the chunk. [`SEGMENT_BATCH`] springs at a time: their forces are
/// computed into `buf` ([`LANES`] at a time, from contiguous loads; in f32 under AVX2 through
/// [`simd::spring_block_f32`](crate::simd), which gives the same bits), then added to the
/// `a` ends and subtracted from the `b` ends, each as one contiguous pass. (Adding each
/// block at once would read ends that the block before has just written, when `b` is close
/// to `a`, and wait on it.) `uniform`: every spring has the first one's stiffness and damping.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn add_segment<R: Real>(
    sp: &Springs<R>,
    (springs, a, b, uniform): (std::ops::Range<usize>, usize, usize, bool),
    x: &[Vec3<R>],
    v: &[Vec3<R>],
    f: &mut [Vec3<R>],
    buf: &mut [R; 3 * SEGMENT_BATCH],
    level: Level,
) {
    let _ = level;
    // A uniform segment's stiffness and damping, repeated: read once from the model, so
    // that only the rest lengths stream in per spring.
    let (mut ku, mut du) = ([R::zero(); SEGMENT_BATCH], [R::zero(); SEGMENT_BATCH]);
    if uniform {
        ku.fill(sp.stiffness[springs.start]);
        du.fill(sp.damping[springs.start]);
    }
    let f32s = std::any::TypeId::of::<R>() == std::any::TypeId::of::<f32>();
    let n = springs.len();
    assert!(
        a + n <= x.len() && b + n <= x.len(),
        "segment ends inside the chunk"
    );
    let (xs, vs): (&[R], &[R]) = (bytemuck::cast_slice(x), bytemuck::cast_slice(v));
    let mut s0 = 0;
    while s0 < n {
        let m = (n - s0).min(SEGMENT_BATCH);
        let r = springs.start + s0..springs.start + s0 + m;
        let l = &sp.rest_length[r.clone()];
        let (k, kd) = if uniform {
            (&ku[..m], &du[..m])
        } else {
            (&sp.stiffness[r.clone()], &sp.damping[r])
        };
        let (ia, ib) = (a + s0, b + s0);
        let ends = (xs, vs, ia, ib);
        // Blocks of sixteen (AVX-512, f32), then eight; a last partial block is computed
        // ending at m, again over springs already done, which gives them the same values.
        let mut q = 0;
        #[cfg(target_arch = "x86_64")]
        if level == Level::Avx512 && f32s && m >= 16 {
            while q + 16 <= m {
                block16(ends, (k, l, kd), q, buf);
                q += 16;
            }
            if q < m {
                block16(ends, (k, l, kd), m - 16, buf);
                q = m;
            }
        }
        if m >= LANES {
            while q + LANES <= m {
                block8(ends, (k, l, kd), q, buf, level);
                q += LANES;
            }
            if q < m {
                block8(ends, (k, l, kd), m - LANES, buf, level);
                q = m;
            }
        }
        for q in q..m {
            let (pa, pb) = (3 * (ia + q), 3 * (ib + q));
            let d = [0, 1, 2].map(|e| xs[pb + e] - xs[pa + e]);
            let u = [0, 1, 2].map(|e| vs[pb + e] - vs[pa + e]);
            buf[3 * q..3 * q + 3].copy_from_slice(&lane(d, u, k[q], l[q], kd[q]));
        }
        let fs: &mut [R] = bytemuck::cast_slice_mut(f);
        for (fc, &bc) in fs[3 * ia..3 * (ia + m)].iter_mut().zip(&buf[..3 * m]) {
            *fc += bc;
        }
        for (fc, &bc) in fs[3 * ib..3 * (ib + m)].iter_mut().zip(&buf[..3 * m]) {
            *fc -= bc;
        }
        s0 += m;
    }
}

/// A segment batch's particle components and ends: `(x, v, a, b)`, spring q of the batch
/// joining particles `a + q` and `b + q`.
type SegEnds<'a, R> = (&'a [R], &'a [R], usize, usize);

/// A segment batch's stiffness, rest length and damping.
type SegParams<'a, R> = (&'a [R], &'a [R], &'a [R]);

/// The forces of batch springs `q..q + 16` into `buf[3q..]`, through the AVX-512 kernel.
/// Only called with R = f32 at [`Level::Avx512`].
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn block16<R: Real>(
    (xs, vs, ia, ib): SegEnds<R>,
    (k, l, kd): SegParams<R>,
    q: usize,
    buf: &mut [R; 3 * SEGMENT_BATCH],
) {
    assert!(
        q + 16 <= k.len() && q + 16 <= SEGMENT_BATCH,
        "block inside the batch"
    );
    assert!(3 * (ia.max(ib) + q + 16) <= xs.len() && xs.len() == vs.len());
    let as32 = |p: &[R]| -> [f32; 16] {
        let p: &[R; 16] = p.try_into().expect("16 springs");
        bytemuck::cast(*p)
    };
    // SAFETY: the caller runs at Level::Avx512 (the CPU has AVX-512F) with R = f32, so the
    // slices hold f32 components; particles ia + q..ia + q + 16 and ib + q..ib + q + 16 are
    // inside x and v, and buf holds 3(q + 16) components (both asserted above).
    unsafe {
        crate::simd::spring_block16_f32(
            xs.as_ptr().cast(),
            vs.as_ptr().cast(),
            buf.as_mut_ptr().add(3 * q).cast(),
            ia + q,
            ib + q,
            &as32(&k[q..q + 16]),
            &as32(&l[q..q + 16]),
            &as32(&kd[q..q + 16]),
        );
    }
}

/// The forces of batch springs `q..q + LANES` into `buf[3q..]`: the AVX-512 kernel in f64
/// at [`Level::Avx512`], the AVX2 kernel in f32 at [`Level::Avx2`] and above (f32 at AVX-512
/// takes blocks of sixteen first), else the portable arrays.
#[inline(always)]
fn block8<R: Real>(
    (xs, vs, ia, ib): SegEnds<R>,
    (k, l, kd): SegParams<R>,
    q: usize,
    buf: &mut [R; 3 * SEGMENT_BATCH],
    level: Level,
) {
    let _ = level;
    let kk: &[R; LANES] = k[q..q + LANES].try_into().expect("LANES springs");
    let ll: &[R; LANES] = l[q..q + LANES].try_into().expect("LANES springs");
    let dd: &[R; LANES] = kd[q..q + LANES].try_into().expect("LANES springs");
    #[cfg(target_arch = "x86_64")]
    if level == Level::Avx512 && std::any::TypeId::of::<R>() == std::any::TypeId::of::<f64>() {
        assert!(q + LANES <= SEGMENT_BATCH, "block inside the batch");
        assert!(3 * (ia.max(ib) + q + LANES) <= xs.len() && xs.len() == vs.len());
        let as64 = |p: &[R; LANES]| -> [f64; LANES] { bytemuck::cast(*p) };
        // SAFETY: the CPU has AVX-512F (`level`); R is f64, so the slices hold f64
        // components; particles ia + q..ia + q + LANES and ib + q..ib + q + LANES are inside x
        // and v, and buf holds 3(q + LANES) components (both asserted above).
        unsafe {
            crate::simd::spring_block8_f64(
                xs.as_ptr().cast(),
                vs.as_ptr().cast(),
                buf.as_mut_ptr().add(3 * q).cast(),
                ia + q,
                ib + q,
                &as64(kk),
                &as64(ll),
                &as64(dd),
            );
        }
        return;
    }
    #[cfg(target_arch = "x86_64")]
    if level >= Level::Avx2 && std::any::TypeId::of::<R>() == std::any::TypeId::of::<f32>() {
        assert!(q + LANES <= SEGMENT_BATCH, "block inside the batch");
        assert!(3 * (ia.max(ib) + q + LANES) <= xs.len() && xs.len() == vs.len());
        let as32 = |p: &[R; LANES]| -> [f32; LANES] { bytemuck::cast(*p) };
        // SAFETY: the CPU has AVX2 (`level`); R is f32, so the slices hold f32 components;
        // particles ia + q..ia + q + LANES and ib + q..ib + q + LANES are inside x and v, and
        // buf holds 3(q + LANES) components (both asserted above).
        unsafe {
            crate::simd::spring_block_f32(
                xs.as_ptr().cast(),
                vs.as_ptr().cast(),
                buf.as_mut_ptr().add(3 * q).cast(),
                ia + q,
                ib + q,
                &as32(kk),
                &as32(ll),
                &as32(dd),
            );
        }
        return;
    }
    let comps = |s: &[R], p: usize| -> [R; 3 * LANES] {
        s[3 * p..3 * (p + LANES)]
            .try_into()
            .expect("LANES particles")
    };
    let (xa, xb, va, vb) = (
        comps(xs, ia + q),
        comps(xs, ib + q),
        comps(vs, ia + q),
        comps(vs, ib + q),
    );
    let z = [R::zero(); LANES];
    let (mut d, mut u) = ([z; 3], [z; 3]);
    for p in 0..LANES {
        for e in 0..3 {
            d[e][p] = xb[3 * p + e] - xa[3 * p + e];
            u[e][p] = vb[3 * p + e] - va[3 * p + e];
        }
    }
    block_forces(&mut d, &u, kk, ll, dd);
    for p in 0..LANES {
        for e in 0..3 {
            buf[3 * (q + p) + e] = d[e][p];
        }
    }
}

/// Adds the forces of springs `first..first + ends.len()`, whose ends within the chunk are
/// `ends`. [`LANES`] at a time: gather their ends, compute the forces as arrays, then add
/// them in spring order.
#[inline(always)]
fn add_gathered<R: Real>(
    sp: &Springs<R>,
    first: usize,
    ij: &[[u16; 2]],
    x: &[Vec3<R>],
    v: &[Vec3<R>],
    f: &mut [Vec3<R>],
) {
    let n = ij.len();
    let r = first..first + n;
    let (k, l, kd) = (
        &sp.stiffness[r.clone()],
        &sp.rest_length[r.clone()],
        &sp.damping[r],
    );
    assert!(x.len() == f.len() && v.len() == f.len(), "chunk slices");
    // SAFETY: every local index of the plan is below the chunk's length (SpringPlan::build
    // takes them from ends inside the chunk), which is the length of x, v and f (asserted by
    // the caller, add_internal, and above).
    let at = |s: &[Vec3<R>], i: u16| unsafe { *s.get_unchecked(i as usize) };
    let mut t = 0;
    while t + LANES <= n {
        let z = [R::zero(); LANES];
        let (mut d, mut u) = ([z; 3], [z; 3]);
        let blk: &[[u16; 2]; LANES] = ij[t..t + LANES].try_into().expect("LANES ends");
        for q in 0..LANES {
            let [i, j] = blk[q];
            let (dd, vv) = (
                (at(x, j) - at(x, i)).to_array(),
                (at(v, j) - at(v, i)).to_array(),
            );
            for e in 0..3 {
                d[e][q] = dd[e];
                u[e][q] = vv[e];
            }
        }
        let kk: &[R; LANES] = k[t..t + LANES].try_into().expect("LANES springs");
        let ll: &[R; LANES] = l[t..t + LANES].try_into().expect("LANES springs");
        let dd: &[R; LANES] = kd[t..t + LANES].try_into().expect("LANES springs");
        block_forces(&mut d, &u, kk, ll, dd);
        // Springs of one `a` end come in a row (builders that emit springs by particle):
        // their forces on it are summed in a register and added to f once, which keeps the
        // adds to f from waiting on each other. The order is fixed by the plan alone.
        let mut cur = blk[0][0];
        let mut sum = Vec3::<R>::ZERO;
        for q in 0..LANES {
            let [i, j] = blk[q];
            let fs = Vec3::<R>::new(d[0][q], d[1][q], d[2][q]);
            if i != cur {
                // SAFETY: as for `at`.
                unsafe { *f.get_unchecked_mut(cur as usize) += sum };
                cur = i;
                sum = fs;
            } else {
                sum += fs;
            }
            // SAFETY: as for `at`.
            unsafe { *f.get_unchecked_mut(j as usize) -= fs };
        }
        // SAFETY: as for `at`.
        unsafe { *f.get_unchecked_mut(cur as usize) += sum };
        t += LANES;
    }
    for t in t..n {
        let [i, j] = ij[t];
        let fs = force_between(at(x, i), at(x, j), at(v, i), at(v, j), k[t], l[t], kd[t]);
        // SAFETY: as for `at`.
        unsafe {
            *f.get_unchecked_mut(i as usize) += fs;
            *f.get_unchecked_mut(j as usize) -= fs;
        }
    }
}

/// Adds the crossing springs' forces to the chunk's ends of them.
#[inline(always)]
fn add_crossing<R: Real>(ends: &[[u32; 2]], cross: &[Vec3<R>], f: &mut [Vec3<R>]) {
    for &[p, e] in ends {
        let fs = cross[(e >> 1) as usize];
        if e & 1 == 0 {
            f[p as usize] += fs;
        } else {
            f[p as usize] -= fs;
        }
    }
}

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
mod tests {
    use super::*;
    use crate::builder::{ClothDesc, ModelBuilder};
    use crate::model::SpringParams;
    use crate::real::vec3;

    /// A cloth over two chunks (segments and crossing springs) plus springs that no grid
    /// emits (gathered), its particles moved off the grid and set moving.
    fn jostled<R: Real>() -> (Model<R>, Vec<Vec3<R>>, Vec<Vec3<R>>) {
        let mut b = ModelBuilder::new();
        b.cloth(&ClothDesc {
            name: "c".into(),
            origin: [0.0; 3],
            u: [1.0, 0.0, 0.0],
            v: [0.0, 0.0, 1.0],
            width: 101,
            height: 97,
            spacing: 0.01,
            particle_mass: 0.001,
            radius: 0.0,
            structural: SpringParams::new(50.0, 0.01),
            shear: Some(SpringParams::new(20.0, 0.005)),
            bending: Some(SpringParams::new(5.0, 0.0)),
            pins: vec![],
        })
        .expect("valid cloth");
        for s in 0..500 {
            let (i, j) = ((s * 37) % 9797, (s * 101 + 13) % 9797);
            if i != j {
                b.add_spring(i, j, SpringParams::new(3.0, 0.02), Some(0.05));
            }
        }
        let (mut model, state) = b.finalize::<R>().expect("valid model");
        // One spring in the middle of a row with its own stiffness, one with its own
        // damping: their segments are not uniform.
        model.springs.stiffness[1000] = R::lit(61.0);
        model.springs.damping[3000] = R::lit(0.02);
        model.rebuild_topology();
        let mut r = 0x2545_f491_4f6c_dd1du64;
        let mut rnd = move || {
            r ^= r << 13;
            r ^= r >> 7;
            r ^= r << 17;
            (r >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let mut j = |p: Vec3<R>, s: f64| p + vec3::<R>(s * rnd(), s * rnd(), s * rnd());
        let x: Vec<_> = state.x.iter().map(|&p| j(p, 0.004)).collect();
        let v: Vec<_> = state.v.iter().map(|&p| j(p, 0.3)).collect();
        (model, x, v)
    }

    /// The spring sum chunk by chunk at a SIMD level (which the CPU must have).
    fn sum<R: Real>(model: &Model<R>, x: &[Vec3<R>], v: &[Vec3<R>], at: Level) -> Vec<Vec3<R>> {
        let mut sf = SpringForces::<R>::new();
        let plan = model.spring_plan();
        sf.crossing_forces(plan, &model.springs, x, v);
        let mut f = vec![Vec3::<R>::ZERO; x.len()];
        for (c, fc) in f.chunks_mut(PLAN_CHUNK).enumerate() {
            let r = c * PLAN_CHUNK..c * PLAN_CHUNK + fc.len();
            let (xc, vc) = (&x[r.clone()], &v[r]);
            let sp = &model.springs;
            match at {
                #[cfg(target_arch = "x86_64")]
                // SAFETY: only asked for when the CPU has it.
                Level::Avx512 => unsafe { springs_avx512(sp, plan, c, xc, vc, fc, &sf.crossing) },
                #[cfg(target_arch = "x86_64")]
                // SAFETY: only asked for when the CPU has it.
                Level::Avx2 => unsafe { springs_avx2(sp, plan, c, xc, vc, fc, &sf.crossing) },
                _ => {
                    add_internal(sp, plan, c, xc, vc, fc, Level::Portable);
                    add_crossing::<R>(plan.crossing_ends(c), &sf.crossing, fc);
                }
            }
        }
        f
    }

    fn check<R: Real>(tol: f64) {
        let (model, x, v) = jostled::<R>();
        let plan = model.spring_plan();
        assert_eq!(plan.chunks(), 2);
        assert!(plan.segment_springs() > model.springs.len() * 9 / 10);
        let uniform = |u: bool| {
            (0..plan.chunks())
                .flat_map(|c| plan.items(c))
                .filter(|it| matches!(it, PlanItem::Segment { uniform, .. } if *uniform == u))
                .count()
        };
        assert!(
            uniform(true) > 100 && uniform(false) == 2,
            "{}",
            uniform(false)
        );
        assert!(!plan.crossing().is_empty());
        let got = sum(&model, &x, &v, Level::Portable);
        // Spring by spring in index order, in f64.
        let sp = &model.springs;
        let mut want = vec![[0.0f64; 3]; x.len()];
        for s in 0..sp.len() {
            let (a, b) = (sp.a[s] as usize, sp.b[s] as usize);
            let f = crate::real::to_f64::<R>(force_between(
                x[a],
                x[b],
                v[a],
                v[b],
                sp.stiffness[s],
                sp.rest_length[s],
                sp.damping[s],
            ));
            (0..3).for_each(|e| {
                want[a][e] += f[e];
                want[b][e] -= f[e];
            });
        }
        let scale = want.iter().flatten().fold(0.0f64, |m, c| m.max(c.abs()));
        assert!(scale > 0.1, "the springs pull ({scale} N)");
        for (g, w) in got.iter().zip(&want) {
            let g = crate::real::to_f64::<R>(*g);
            (0..3).for_each(|e| assert!((g[e] - w[e]).abs() <= tol * scale, "{g:?} vs {w:?}"));
        }
        let bits = |f: &[Vec3<R>]| -> Vec<[u64; 3]> {
            f.iter()
                .map(|p| crate::real::to_f64::<R>(*p).map(f64::to_bits))
                .collect()
        };
        for at in [Level::Avx2, Level::Avx512] {
            if at <= Level::available() {
                let wide = sum(&model, &x, &v, at);
                assert!(bits(&wide) == bits(&got), "{at:?} and portable sums differ");
            }
        }
    }

    #[test]
    fn the_chunked_sum_is_the_sum_of_every_spring_and_every_simd_level_gives_the_same_bits() {
        check::<f32>(1e-5);
        check::<f64>(1e-12);
    }
}
