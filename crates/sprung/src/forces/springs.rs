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
use crate::model::{Model, Springs};
use crate::parallel;
use crate::real::{Real, Vec3, Vector3};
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

    /// Computes the force of every crossing spring of `plan` into the scratch array.
    fn crossing_forces(
        &mut self,
        plan: &SpringPlan,
        sp: &Springs<R>,
        x: &[Vec3<R>],
        v: &[Vec3<R>],
    ) {
        let list = plan.crossing();
        self.crossing.resize(list.len(), Vec3::<R>::ZERO);
        parallel::for_each(&mut self.crossing, |k, out| {
            let s = list[k] as usize;
            let (a, b) = (sp.a[s] as usize, sp.b[s] as usize);
            *out = force_between(
                x[a],
                x[b],
                v[a],
                v[b],
                sp.stiffness[s],
                sp.rest_length[s],
                sp.damping[s],
            );
        });
    }

    /// One pass over the particles, chunk by chunk: each particle's acceleration
    /// a_i = w_i·(base_i + Σ springs) + g (exactly zero for a pinned particle), with the spring
    /// sum taken in the same order as [`Force::accumulate`], is handed to
    /// `update(&mut x_i, &mut v_i, a_i)`, which returns whether the new x_i and v_i are finite.
    /// `base`, when given, holds the other forces on each particle (newtons) and is used as
    /// scratch. Every spring force is computed from the positions and velocities at the start
    /// of the call. Returns the first particle whose update was not finite.
    pub fn fused_update<F>(
        &mut self,
        model: &Model<R>,
        x: &mut [Vec3<R>],
        v: &mut [Vec3<R>],
        base: Option<&mut [Vec3<R>]>,
        g: Vec3<R>,
        update: F,
    ) -> Option<usize>
    where
        F: Fn(&mut Vec3<R>, &mut Vec3<R>, Vec3<R>) -> bool + Sync + Send,
    {
        let plan = model.spring_plan();
        let sp = &model.springs;
        self.crossing_forces(plan, sp, x, v);
        let threads = rayon::current_num_threads().max(1);
        if self.slots.len() < threads && base.is_none() {
            self.slots.resize_with(threads, || Mutex::new(Vec::new()));
        }
        let (cross, slots) = (&self.crossing, &self.slots);
        let w = &model.inv_mass;
        let chunk_pass = |c: usize, xc: &mut [Vec3<R>], vc: &mut [Vec3<R>], acc: &mut [Vec3<R>]| {
            let start = c * PLAN_CHUNK;
            add_internal(sp, plan, c, xc, vc, acc);
            add_crossing::<R>(plan.crossing_ends(c), cross, acc);
            let mut bad = None;
            for (k, ((xi, vi), fi)) in xc.iter_mut().zip(vc.iter_mut()).zip(acc.iter()).enumerate()
            {
                let wi = w[start + k];
                let ai = if wi == R::zero() {
                    Vec3::<R>::ZERO
                } else {
                    *fi * wi + g
                };
                if !update(xi, vi, ai) && bad.is_none() {
                    bad = Some(start + k);
                }
            }
            bad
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

/// Adds the forces of chunk `c`'s internal springs to `f`; `x`, `v` and `f` are the chunk's
/// slices. Springs go [`LANES`] at a time: gather their ends, compute the forces as arrays,
/// then add them in spring order.
#[inline]
fn add_internal<R: Real>(
    sp: &Springs<R>,
    plan: &SpringPlan,
    c: usize,
    x: &[Vec3<R>],
    v: &[Vec3<R>],
    f: &mut [Vec3<R>],
) {
    let len = plan.chunk_len(c);
    assert!(
        x.len() == len && v.len() == len && f.len() == len,
        "chunk slices"
    );
    let mut ends = plan.local_ends(c);
    for &[lo, hi] in plan.runs(c) {
        let r = lo as usize..hi as usize;
        let (k, l, kd) = (
            &sp.stiffness[r.clone()],
            &sp.rest_length[r.clone()],
            &sp.damping[r],
        );
        let n = k.len();
        let (ij, rest) = ends.split_at(n);
        ends = rest;
        // SAFETY: every local index of the plan is below `plan.chunk_len(c)` (SpringPlan::build
        // takes them from ends inside the chunk), and `x`, `v`, `f` have that length
        // (asserted above).
        let at = |s: &[Vec3<R>], i: u16| unsafe { *s.get_unchecked(i as usize) };
        let mut t = 0;
        while t + LANES <= n {
            let z = [R::zero(); LANES];
            let (mut dx, mut dy, mut dz, mut ux, mut uy, mut uz) = (z, z, z, z, z, z);
            let blk: &[[u16; 2]; LANES] = ij[t..t + LANES].try_into().expect("LANES ends");
            for q in 0..LANES {
                let [i, j] = blk[q];
                let (i, j) = (i as usize, j as usize);
                // SAFETY: as for `at`.
                let (dd, vv) = unsafe {
                    (
                        (*x.get_unchecked(j) - *x.get_unchecked(i)).to_array(),
                        (*v.get_unchecked(j) - *v.get_unchecked(i)).to_array(),
                    )
                };
                (dx[q], dy[q], dz[q]) = (dd[0], dd[1], dd[2]);
                (ux[q], uy[q], uz[q]) = (vv[0], vv[1], vv[2]);
            }
            let kk: &[R; LANES] = k[t..t + LANES].try_into().expect("LANES springs");
            let ll: &[R; LANES] = l[t..t + LANES].try_into().expect("LANES springs");
            let dd: &[R; LANES] = kd[t..t + LANES].try_into().expect("LANES springs");
            // The expression of `lane`, one stage at a time over the arrays (so that the
            // compiler vectorises it); dx.. end as the force.
            let mut len = z;
            for q in 0..LANES {
                len[q] = (dx[q] * dx[q] + dy[q] * dy[q] + dz[q] * dz[q]).sqrt();
            }
            let mut inv = z;
            for q in 0..LANES {
                inv[q] = R::one() / len[q];
            }
            for q in 0..LANES {
                dx[q] *= inv[q];
                dy[q] *= inv[q];
                dz[q] *= inv[q];
            }
            let mut mag = z;
            for q in 0..LANES {
                mag[q] = kk[q] * (len[q] - ll[q])
                    + dd[q] * (dx[q] * ux[q] + dy[q] * uy[q] + dz[q] * uz[q]);
            }
            for q in 0..LANES {
                let ok = len[q] > R::min_positive_value();
                dx[q] = if ok { dx[q] * mag[q] } else { R::zero() };
                dy[q] = if ok { dy[q] * mag[q] } else { R::zero() };
                dz[q] = if ok { dz[q] * mag[q] } else { R::zero() };
            }
            // Springs of one `a` end come in a row (builders emit them by particle): their
            // forces on it are summed in a register and added to f once, which keeps the
            // adds to f from waiting on each other. The order is fixed by the plan alone.
            let mut cur = blk[0][0];
            let mut sum = Vec3::<R>::ZERO;
            for q in 0..LANES {
                let [i, j] = blk[q];
                let fs = Vec3::<R>::new(dx[q], dy[q], dz[q]);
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
}

/// Adds the crossing springs' forces to the chunk's ends of them.
#[inline]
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
            let start = c * PLAN_CHUNK;
            let r = start..start + fc.len();
            add_internal(sp, plan, c, &x[r.clone()], &v[r], fc);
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
