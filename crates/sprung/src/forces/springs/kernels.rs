//! The sums inside one chunk (segments from contiguous loads, gathered springs; the crossing
//! springs in crossing.rs) and the one spring expression they all follow, [`spring_force`].

mod crossing;

pub(super) use crossing::{add_crossing, crossing_block};

use super::books::{Books, EnergyLanes, NoBooks, SpringEnergy};
use crate::model::Springs;
use crate::real::{Precision, Real, Vec3, Vector3};
use crate::simd::{Lanes, Simd, Wide};
use crate::spring_plan::{PlanItem, SpringPlan};

/// Springs whose ends are gathered and whose forces are computed together.
pub(super) const LANES: usize = 8;

/// Force on the `a` ends of [`Wide::LANES`] springs whose ends are `d` = x_b − x_a apart and
/// separate at `u` = v_b − v_a (x, y, z; physics.md §4); zero where the ends coincide (never
/// a NaN). Every spring force in sprung is this expression, at one width or another, so the
/// bits do not depend on which loop, or which SIMD level, computed it. Second, the springs'
/// doubled potential k(|d| − ℓ)² and damping power k_D·(d̂·u)² (zero where the ends coincide), from
/// the same stretch and rate as the force, for the energy books (books.rs); a caller that
/// does not use them does not compute them (they are dead code to the compiler).
#[inline(always)]
pub(super) fn spring_force<W: Wide>(
    isa: W::Isa,
    d: [W; 3],
    u: [W; 3],
    k: W,
    rest: W,
    kd: W,
) -> ([W; 3], [W; 2]) {
    let len = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
    let inv = W::splat(isa, <W::R as num_traits::One>::one()) / len;
    let n = [d[0] * inv, d[1] * inv, d[2] * inv];
    let stretch = len - rest;
    let rate = n[0] * u[0] + n[1] * u[1] + n[2] * u[2];
    let (elastic, damping) = (k * stretch, kd * rate);
    let mag = elastic + damping;
    let ok = len.gt(W::splat(
        isa,
        <W::R as num_traits::Float>::min_positive_value(),
    ));
    let energy = [elastic * stretch, (damping * rate).or_zero(ok)];
    let f = [
        (n[0] * mag).or_zero(ok),
        (n[1] * mag).or_zero(ok),
        (n[2] * mag).or_zero(ok),
    ];
    (f, energy)
}

/// Force of a spring on its `a` end, from its ends' positions and velocities: [`spring_force`]
/// one lane wide.
#[inline(always)]
#[cfg(test)]
pub(super) fn force_between<R: Real>(
    xa: Vec3<R>,
    xb: Vec3<R>,
    va: Vec3<R>,
    vb: Vec3<R>,
    k: R,
    rest: R,
    kd: R,
) -> Vec3<R> {
    force_between_booked(xa, xb, va, vb, (k, rest, kd), &mut NoBooks, 0)
}

/// [`force_between`], booking the spring as spring `q` of its run.
#[inline(always)]
pub(super) fn force_between_booked<R: Real, B: Books<R>>(
    xa: Vec3<R>,
    xb: Vec3<R>,
    va: Vec3<R>,
    vb: Vec3<R>,
    (k, rest, kd): (R, R, R),
    books: &mut B,
    q: usize,
) -> Vec3<R> {
    let one = |c: R| Lanes([c]);
    let (d, dv) = ((xb - xa).to_array(), (vb - va).to_array());
    let (f, e) = spring_force((), d.map(one), dv.map(one), one(k), one(rest), one(kd));
    if B::ON {
        books.add(q, e[0], e[1]);
    }
    Vec3::<R>::new(f[0].0[0], f[1].0[0], f[2].0[0])
}

/// Springs of a segment whose forces are computed before they are added to their ends.
const SEGMENT_BATCH: usize = 256;

/// Adds the forces of chunk `c`'s internal springs to `f`, item by item in the plan's order;
/// `x`, `v` and `f` are the chunk's slices; `s`: the SIMD level.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(super) fn add_internal<S: Simd, R: Real, B: Books<R>>(
    s: S,
    books: &mut B,
    sp: &Springs<R>,
    plan: &SpringPlan,
    c: usize,
    x: &[Vec3<R>],
    v: &[Vec3<R>],
    f: &mut [Vec3<R>],
) {
    let len = plan.chunk_len(c);
    // The invariant that makes the gathered springs' unchecked reads sound: the plan's local
    // ends of chunk c are below its length (see add_gathered), which is these slices' length.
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
                add_segment(s, books, sp, seg, x, v, f, &mut buf);
            }
            PlanItem::Gather { first, len } => {
                let (ij, rest) = ends.split_at(len as usize);
                ends = rest;
                add_gathered(books, sp, first as usize, ij, x, v, f);
            }
        }
    }
}

/// Adds the forces of springs `springs`, spring `springs.start + q` joining particles
/// `a + q` and `b + q` of the chunk. [`SEGMENT_BATCH`] springs at a time: their forces are
/// computed into `buf` ([`contiguous`]), then added to the `a` ends and subtracted from the
/// `b` ends, each as one contiguous pass. (Adding each block at once would read ends that the
/// block before has just written, when `b` is close to `a`, and wait on it.) `uniform`:
/// every spring has the first one's stiffness and damping.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn add_segment<S: Simd, R: Real, B: Books<R>>(
    s: S,
    books: &mut B,
    sp: &Springs<R>,
    (springs, a, b, uniform): (std::ops::Range<usize>, usize, usize, bool),
    x: &[Vec3<R>],
    v: &[Vec3<R>],
    f: &mut [Vec3<R>],
    buf: &mut [R; 3 * SEGMENT_BATCH],
) {
    // A uniform segment's stiffness and damping, repeated: read once from the model, so
    // that only the rest lengths stream in per spring.
    let (mut ku, mut du) = ([R::zero(); SEGMENT_BATCH], [R::zero(); SEGMENT_BATCH]);
    if uniform {
        ku.fill(sp.stiffness[springs.start]);
        du.fill(sp.damping[springs.start]);
    }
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
        contiguous(s, books, (xs, vs, ia, ib), (k, l, kd), &mut buf[..3 * m]);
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

/// Particle components and the first ends of a run of springs: `(x, v, a, b)`, spring q of
/// the run joining particles `a + q` and `b + q`.
pub(super) type SegEnds<'a, R> = (&'a [R], &'a [R], usize, usize);

/// A run's stiffness, rest length and damping, one per spring.
pub(super) type SegParams<'a, R> = (&'a [R], &'a [R], &'a [R]);

/// The forces of a run of `k.len()` springs with consecutive ends on their `a` ends, into
/// `out[3q..3q + 3]`, from contiguous loads: in blocks of the level's widest type for the
/// precision, then of eight, then one by one. The run's energy goes to `books` (flushed at
/// its end).
#[inline(always)]
pub(super) fn contiguous<S: Simd, R: Real, B: Books<R>>(
    s: S,
    books: &mut B,
    (xs, vs, ia, ib): SegEnds<R>,
    (k, l, kd): SegParams<R>,
    out: &mut [R],
) {
    // The run is booked in the precision it is computed in, then added to `books`.
    let mut total = SpringEnergy::default();
    match R::PRECISION {
        Precision::F32 => {
            let c = bytemuck::cast_slice::<R, f32>;
            let args = ((c(xs), c(vs), ia, ib), (c(k), c(l), c(kd)));
            let out = bytemuck::cast_slice_mut(out);
            if B::ON {
                let mut b = EnergyLanes::<f32>::default();
                contiguous_in::<S::F32, S::F32x8, _>(s.f32(), s.f32x8(), &mut b, args, out);
                total = b.finish();
            } else {
                contiguous_in::<S::F32, S::F32x8, _>(s.f32(), s.f32x8(), &mut NoBooks, args, out);
            }
        }
        Precision::F64 => {
            let c = bytemuck::cast_slice::<R, f64>;
            let args = ((c(xs), c(vs), ia, ib), (c(k), c(l), c(kd)));
            let out = bytemuck::cast_slice_mut(out);
            if B::ON {
                let mut b = EnergyLanes::<f64>::default();
                contiguous_in::<S::F64, S::F64, _>(s.f64(), s.f64(), &mut b, args, out);
                total = b.finish();
            } else {
                contiguous_in::<S::F64, S::F64, _>(s.f64(), s.f64(), &mut NoBooks, args, out);
            }
        }
    }
    if B::ON {
        books.add_total(total);
    }
}

/// [`contiguous`] with its types: blocks of `W`, then of `W8`, then of one lane. A last
/// partial block is computed ending at the run's end, again over springs already done,
/// which gives them the same values (not with books on: each spring is booked once).
#[inline(always)]
fn contiguous_in<W: Wide, W8: Wide<R = W::R>, B: Books<W::R>>(
    w: W::Isa,
    w8: W8::Isa,
    books: &mut B,
    (ends, p): (SegEnds<W::R>, SegParams<W::R>),
    out: &mut [W::R],
) {
    let m = p.0.len();
    let mut q = 0;
    blocks::<W, B>(w, books, ends, p, m, &mut q, out);
    blocks::<W8, B>(w8, books, ends, p, m, &mut q, out);
    blocks::<Lanes<W::R, 1>, B>((), books, ends, p, m, &mut q, out);
}

/// Springs `*q..m` of a run in blocks of `W` (none when the run is shorter than a block).
#[inline(always)]
fn blocks<W: Wide, B: Books<W::R>>(
    isa: W::Isa,
    books: &mut B,
    ends: SegEnds<W::R>,
    p: SegParams<W::R>,
    m: usize,
    q: &mut usize,
    out: &mut [W::R],
) {
    let n = W::LANES;
    if m < n || *q >= m {
        return;
    }
    // With books, the energies are summed in registers over the blocks, then booked once.
    let (q0, zero) = (*q, W::splat(isa, <W::R as num_traits::Zero>::zero()));
    let mut sum = [zero, zero];
    while *q + n <= m {
        let e = block_booked::<W>(isa, ends, p, *q, out);
        if B::ON {
            sum = [sum[0] + e[0], sum[1] + e[1]];
        }
        *q += n;
    }
    if *q < m {
        // The last springs in a block ending at the run's end, over springs already done
        // (which gives them the same values); only the new ones are booked.
        let e = block_booked::<W>(isa, ends, p, m - n, out);
        if B::ON {
            let skip = n - (m - *q);
            let lane = W::load(isa, &lane_numbers::<W::R>()[..n]);
            let new = lane.gt(W::splat(isa, <W::R as Real>::lit(skip as f64 - 0.5)));
            sum = [sum[0] + e[0].or_zero(new), sum[1] + e[1].or_zero(new)];
        }
        *q = m;
    }
    if B::ON {
        books.add(q0, sum[0], sum[1]);
    }
}

/// 0, 1, ..., 15: the lane numbers of the widest type.
#[inline(always)]
fn lane_numbers<R: Real>() -> [R; 16] {
    std::array::from_fn(|l| R::lit(l as f64))
}

/// The forces of run springs `q..q + W::LANES` into `out[3q..]`.
#[cfg(test)]
#[inline(always)]
pub(super) fn block<W: Wide>(
    isa: W::Isa,
    ends: SegEnds<W::R>,
    p: SegParams<W::R>,
    q: usize,
    out: &mut [W::R],
) {
    block_booked::<W>(isa, ends, p, q, out);
}

/// [`block`], returning the springs' energies (potential, damping power).
#[inline(always)]
fn block_booked<W: Wide>(
    isa: W::Isa,
    (xs, vs, ia, ib): SegEnds<W::R>,
    (k, l, kd): SegParams<W::R>,
    q: usize,
    out: &mut [W::R],
) -> [W; 2] {
    let (pa, pb) = (3 * (ia + q), 3 * (ib + q));
    let sub = |a: [W; 3], b: [W; 3]| [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
    // Subtracted before the split: both ends are in the same layout.
    let d = W::split3(sub(W::load3(isa, &xs[pa..]), W::load3(isa, &xs[pb..])));
    let u = W::split3(sub(W::load3(isa, &vs[pa..]), W::load3(isa, &vs[pb..])));
    let p = |s: &[W::R]| W::load(isa, &s[q..]);
    let (f, e) = spring_force(isa, d, u, p(k), p(l), p(kd));
    W::store3(f, &mut out[3 * q..]);
    e
}

/// The forces of [`LANES`] springs from their ends' positions and velocities (gathered) and
/// parameters.
#[inline(always)]
pub(super) fn gathered<R: Real, B: Books<R>>(
    (books, q): (&mut B, usize),
    xv: [[Vec3<R>; LANES]; 4],
    k: [R; LANES],
    l: [R; LANES],
    kd: [R; LANES],
) -> [Vec3<R>; LANES] {
    let z = [R::zero(); LANES];
    let (mut d, mut u) = ([Lanes(z); 3], [Lanes(z); 3]);
    let [xa, xb, va, vb] = xv;
    for q in 0..LANES {
        let (dd, vv) = ((xb[q] - xa[q]).to_array(), (vb[q] - va[q]).to_array());
        for e in 0..3 {
            d[e].0[q] = dd[e];
            u[e].0[q] = vv[e];
        }
    }
    let (f, e) = spring_force((), d, u, Lanes(k), Lanes(l), Lanes(kd));
    if B::ON {
        books.add(q, e[0], e[1]);
    }
    std::array::from_fn(|q| Vec3::<R>::new(f[0].0[q], f[1].0[q], f[2].0[q]))
}

/// Adds the forces of springs `first..first + ends.len()`, whose ends within the chunk are
/// `ends`. [`LANES`] at a time: gather their ends, compute the forces together, then add
/// them in spring order.
#[inline(always)]
pub(super) fn add_gathered<R: Real, B: Books<R>>(
    books: &mut B,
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
    // SAFETY: every local end of the plan's chunk is below the chunk's length, which is the
    // length of x, v and f (asserted by the caller, add_internal, and above). The plan
    // enforces it when built: SpringPlan::build refuses (panics on) a spring end at or past
    // the particle count, and takes each local end from an end inside the chunk (i − chunk
    // start, with i < particles). Model::from_parts and World::new check the ends first and
    // return an error instead.
    let at = |s: &[Vec3<R>], i: u16| unsafe { *s.get_unchecked(i as usize) };
    let mut t = 0;
    while t + LANES <= n {
        let blk: &[[u16; 2]; LANES] = ij[t..t + LANES].try_into().expect("LANES ends");
        let end = |s: &[Vec3<R>], e: usize| std::array::from_fn(|q| at(s, blk[q][e]));
        let p = |s: &[R]| -> [R; LANES] { s[t..t + LANES].try_into().expect("LANES springs") };
        let fs = gathered(
            (&mut *books, t % GATHER_RUN),
            [end(x, 0), end(x, 1), end(v, 0), end(v, 1)],
            p(k),
            p(l),
            p(kd),
        );
        // Springs of one `a` end come in a row (builders that emit springs by particle):
        // their forces on it are summed in a register and added to f once, which keeps the
        // adds to f from waiting on each other. The order is fixed by the plan alone.
        let mut cur = blk[0][0];
        let mut sum = Vec3::<R>::ZERO;
        for q in 0..LANES {
            let [i, j] = blk[q];
            if i != cur {
                // SAFETY: as for `at`.
                unsafe { *f.get_unchecked_mut(cur as usize) += sum };
                cur = i;
                sum = fs[q];
            } else {
                sum += fs[q];
            }
            // SAFETY: as for `at`.
            unsafe { *f.get_unchecked_mut(j as usize) -= fs[q] };
        }
        // SAFETY: as for `at`.
        unsafe { *f.get_unchecked_mut(cur as usize) += sum };
        t += LANES;
        if t % GATHER_RUN == 0 {
            books.flush();
        }
    }
    for t in t..n {
        let [i, j] = ij[t];
        let (xa, xb, va, vb) = (at(x, i), at(x, j), at(v, i), at(v, j));
        let fs = force_between_booked(xa, xb, va, vb, (k[t], l[t], kd[t]), books, t % GATHER_RUN);
        // SAFETY: as for `at`.
        unsafe {
            *f.get_unchecked_mut(i as usize) += fs;
            *f.get_unchecked_mut(j as usize) -= fs;
        }
    }
    books.flush();
}

/// Gathered springs booked as one run before the books are flushed (a multiple of 8).
const GATHER_RUN: usize = 256;
