//! The sums inside one chunk: segments from contiguous loads, gathered springs, the
//! crossing springs' share, and the one spring expression they all follow.

use crate::model::Springs;
use crate::real::{Real, Vec3, Vector3};
use crate::simd::Level;
use crate::spring_plan::{PlanItem, SpringPlan};

/// Springs whose forces are computed together, as arrays the compiler vectorises.
pub(super) const LANES: usize = 8;

/// Force on the `a` end of a spring whose ends are `d` = x_b − x_a apart and separate at
/// `dv` = v_b − v_a (physics.md §4); zero when the ends coincide (never a NaN). Every spring
/// force in sprung is this expression, lane by lane, so the bits do not depend on which
/// loop computed it.
#[inline(always)]
pub(super) fn lane<R: Real>(d: [R; 3], dv: [R; 3], k: R, rest: R, kd: R) -> [R; 3] {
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
pub(super) fn force_between<R: Real>(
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
pub(super) fn block_forces<R: Real>(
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
pub(super) fn add_internal<R: Real>(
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
pub(super) fn block16<R: Real>(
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
pub(super) fn block8<R: Real>(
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
pub(super) fn add_gathered<R: Real>(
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
pub(super) fn add_crossing<R: Real>(ends: &[[u32; 2]], cross: &[Vec3<R>], f: &mut [Vec3<R>]) {
    for &[p, e] in ends {
        let fs = cross[(e >> 1) as usize];
        if e & 1 == 0 {
            f[p as usize] += fs;
        } else {
            f[p as usize] -= fs;
        }
    }
}
