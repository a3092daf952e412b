//! One sweep over the constraints: the colours one after another, each in parallel in fixed
//! chunks, each chunk group by group (one compliance and damping per group, so the inner
//! loop streams only ends and rest lengths), after the long-range limits and the tethers.

use super::Built;
use super::colour::{Coloured, Group};
use super::limits::Limits;
use crate::real::Precision;
use crate::real::{Real, Vec3};
use crate::simd::{Simd, Wide};

/// Constraints per parallel task: a colour is cut into chunks of this many, whatever the
/// thread count.
pub(super) const TASK: usize = 2048;

/// A shared view of an array (positions, multipliers, scratch) that tasks write at disjoint
/// places.
#[derive(Clone, Copy)]
pub(super) struct Shared<R>(pub(super) *mut R);
// SAFETY: the tasks sharing it write disjoint particles (a colour has each particle at most
// once; a tether's free particle has one tether; the chains of one direction share no
// particle, and each owns its constraints' multipliers and scratch), and read only what no
// other task writes.
unsafe impl<R> Sync for Shared<R> {}
// SAFETY: as above.
unsafe impl<R> Send for Shared<R> {}

impl<R> Shared<R> {
    /// The pointer (a method, so that closures capture the whole `Shared`).
    pub(super) fn get(self) -> *mut R {
        self.0
    }
}

/// What one projection pass needs.
#[derive(Clone, Copy)]
pub(super) struct Pass<'a, R: Real> {
    /// Inverse masses.
    pub(super) w: &'a [R],
    /// Flat positions at the start of the substep.
    pub(super) x_prev: &'a [R],
    /// 1/h.
    pub(super) inv_h: R,
    /// 1/h².
    pub(super) inv_h2: R,
    /// Whether λ starts at 0 (the first iteration of a substep).
    pub(super) first: bool,
    /// Whether to keep λ (more iterations follow).
    pub(super) store: bool,
}

/// The kind of a group's projection, known for the whole loop.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Kind {
    /// α = 0 and no λ kept: Δλ = −C/(w_a + w_b).
    Rigid,
    /// α > 0 or λ kept, no damping: Δλ = (−C − α̃·λ)/(w_a + w_b + α̃).
    Compliant,
    /// α > 0 and β > 0.
    Damped,
}

/// Most lanes of a wide type.
const MAX_LANES: usize = 16;

/// What the wide kernel reads, cast to the precision of its wide type.
struct Flat<'a, T> {
    ends: &'a [[u32; 2]],
    rest: &'a [T],
    w: &'a [T],
    x: *mut T,
    lambda: *mut T,
}

/// Projects constraints `range` of one group, `W::LANES` at a time: the particles of that
/// many constraints of one colour are loaded into lanes, the projection is computed with
/// the operations of [`project_group`] in its order (−C as C·(−1), which is exact), and the
/// lanes that the scalar loop would change are stored back, so the result is the scalar
/// one bit for bit. A block whose a-ends are consecutive particles and whose b-ends are too
/// (a cloth's shear and bending springs along a row) is loaded and stored as whole
/// registers; the others are gathered lane by lane. Returns where the whole blocks ended;
/// the rest goes through [`project_group`].
///
/// # Safety
/// As [`project_group`], for `f`.
#[inline(always)]
unsafe fn project_wide<W: Wide, const KIND: u8>(
    isa: W::Isa,
    f: &Flat<W::R>,
    range: std::ops::Range<usize>,
    at: W::R,
    pass: (bool, bool),
) -> usize {
    let n = W::LANES;
    debug_assert!(n <= MAX_LANES);
    let (first, store) = pass;
    let zero = W::R::lit(0.0);
    let splat = |r| W::splat(isa, r);
    let (zeros, at_v, minus) = (splat(zero), splat(at), splat(W::R::lit(-1.0)));
    let blocks = range.len() / n;
    let mut out = [zero; 3 * MAX_LANES];
    let mut idx = [[0usize; 2]; MAX_LANES];
    for blk in 0..blocks {
        let k0 = range.start + blk * n;
        // SAFETY: the caller's contract: indices in bounds, particles owned by this task,
        // and the constraints of a block share no particle (one colour), so a block's
        // consecutive a-ends and b-ends are two disjoint runs of particles.
        unsafe {
            let ends = f.ends.get_unchecked(k0..k0 + n);
            let [a0, b0] = ends[0];
            let run = (1..n).all(|l| ends[l] == [a0 + l as u32, b0 + l as u32]);
            let (a0, b0) = (a0 as usize, b0 as usize);
            let (wa, wb, pa, pb) = if run {
                let xa = std::slice::from_raw_parts(f.x.add(3 * a0), 3 * n);
                let xb = std::slice::from_raw_parts(f.x.add(3 * b0), 3 * n);
                (
                    W::load(isa, f.w.get_unchecked(a0..a0 + n)),
                    W::load(isa, f.w.get_unchecked(b0..b0 + n)),
                    W::split3(W::load3(isa, xa)),
                    W::split3(W::load3(isa, xb)),
                )
            } else {
                for l in 0..n {
                    let [a, b] = ends[l];
                    idx[l] = [a as usize, b as usize];
                }
                let x = f.x;
                let comp = |e: usize, q: usize| W::from_fn(isa, |l| *x.add(3 * idx[l][e] + q));
                (
                    W::from_fn(isa, |l| *f.w.get_unchecked(idx[l][0])),
                    W::from_fn(isa, |l| *f.w.get_unchecked(idx[l][1])),
                    [comp(0, 0), comp(0, 1), comp(0, 2)],
                    [comp(1, 0), comp(1, 1), comp(1, 2)],
                )
            };
            let r = W::load(isa, f.rest.get_unchecked(k0..k0 + n));
            let wsum = wa + wb;
            let d = [pa[0] - pb[0], pa[1] - pb[1], pa[2] - pb[2]];
            let len2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
            let len = len2.sqrt();
            let neg = (len - r) * minus;
            let dl = if KIND == Kind::Rigid as u8 {
                neg / wsum
            } else {
                let lam = if first {
                    zeros
                } else {
                    W::load(isa, std::slice::from_raw_parts(f.lambda.add(k0), n))
                };
                let dl = (neg - at_v * lam) / (wsum + at_v);
                if store {
                    W::store3([lam + dl, wsum, len2], &mut out[..3 * n]);
                    for l in 0..n {
                        if out[3 * l + 1] != zero && out[3 * l + 2] != zero {
                            *f.lambda.add(k0 + l) = out[3 * l];
                        }
                    }
                }
                dl
            };
            let s = dl / len;
            let (sa, sb) = (wa * s, wb * s);
            let na = [pa[0] + sa * d[0], pa[1] + sa * d[1], pa[2] + sa * d[2]];
            let nb = [pb[0] - sb * d[0], pb[1] - sb * d[1], pb[2] - sb * d[2]];
            if run {
                // The scalar loop skips a constraint whose ends are both pinned or
                // coincide: those lanes keep their positions.
                let (ok_w, ok_len) = (wsum.ne(zeros), len2.ne(zeros));
                let keep = |new: [W; 3], old: [W; 3]| {
                    std::array::from_fn(|q| {
                        W::select(ok_w, W::select(ok_len, new[q], old[q]), old[q])
                    })
                };
                let xa = std::slice::from_raw_parts_mut(f.x.add(3 * a0), 3 * n);
                W::store3(keep(na, pa), xa);
                let xb = std::slice::from_raw_parts_mut(f.x.add(3 * b0), 3 * n);
                W::store3(keep(nb, pb), xb);
                continue;
            }
            // The scalar loop skips a constraint whose ends are both pinned or coincide.
            W::store3([wsum, len2, zeros], &mut out[..3 * n]);
            let skip: [bool; MAX_LANES] =
                std::array::from_fn(|l| l < n && (out[3 * l] == zero || out[3 * l + 1] == zero));
            W::store3(na, &mut out[..3 * n]);
            for l in 0..n {
                if !skip[l] {
                    let a = 3 * idx[l][0];
                    for q in 0..3 {
                        *f.x.add(a + q) = out[3 * l + q];
                    }
                }
            }
            W::store3(nb, &mut out[..3 * n]);
            for l in 0..n {
                if !skip[l] {
                    let b = 3 * idx[l][1];
                    for q in 0..3 {
                        *f.x.add(b + q) = out[3 * l + q];
                    }
                }
            }
        }
    }
    range.start + blocks * n
}

/// [`project_wide`] at level `s` in the precision `R` is, then [`project_group`] for the
/// rest.
///
/// # Safety
/// As [`project_group`].
#[inline(always)]
unsafe fn project_group_wide<R: Real, S: Simd, const KIND: u8>(
    s: S,
    c: &Coloured<R>,
    g: &Group<R>,
    range: std::ops::Range<usize>,
    x: *mut R,
    lambda: *mut R,
    pass: Pass<R>,
) {
    let at = g.alpha * pass.inv_h2;
    let flags = (pass.first, pass.store);
    // SAFETY: the caller's contract; the casts are to R itself (checked by its precision).
    let done = unsafe {
        match R::PRECISION {
            Precision::F32 => {
                let f = Flat {
                    ends: &c.ends,
                    rest: bytemuck::cast_slice::<R, f32>(&c.rest),
                    w: bytemuck::cast_slice::<R, f32>(pass.w),
                    x: x.cast::<f32>(),
                    lambda: lambda.cast::<f32>(),
                };
                let at = bytemuck::cast::<R, f32>(at);
                project_wide::<S::F32, KIND>(s.f32(), &f, range.clone(), at, flags)
            }
            Precision::F64 => {
                let f = Flat {
                    ends: &c.ends,
                    rest: bytemuck::cast_slice::<R, f64>(&c.rest),
                    w: bytemuck::cast_slice::<R, f64>(pass.w),
                    x: x.cast::<f64>(),
                    lambda: lambda.cast::<f64>(),
                };
                let at = bytemuck::cast::<R, f64>(at);
                project_wide::<S::F64, KIND>(s.f64(), &f, range.clone(), at, flags)
            }
        }
    };
    // SAFETY: the caller's contract.
    unsafe { project_group::<R, KIND>(c, g, done..range.end, x, lambda, pass) }
}

/// Projects constraints `range` of group `g` of `c` once.
///
/// With α = 0 (and λ = 0 at the start of the substep, the first iteration) the compliant
/// expression is −C/(w_a + w_b) bit for bit: α̃·λ = 0 and adding 0 changes nothing, so the
/// rigid kind computes exactly what the compliant one would.
///
/// # Safety
/// `x` points to the flat positions of `pass.w.len()` particles, every end of `c` is below
/// that, `lambda` to `c.len()` values, and no other task writes the particles of `range`
/// or their λ while this runs.
#[inline(always)]
unsafe fn project_group<R: Real, const KIND: u8>(
    c: &Coloured<R>,
    g: &Group<R>,
    range: std::ops::Range<usize>,
    x: *mut R,
    lambda: *mut R,
    pass: Pass<R>,
) {
    let zero = R::zero();
    let one = R::one();
    let at = g.alpha * pass.inv_h2;
    let gamma = g.alpha * g.beta * pass.inv_h;
    let w = pass.w.as_ptr();
    let xp = pass.x_prev.as_ptr();
    let ends = &c.ends[range.clone()];
    let rest = &c.rest[range.clone()];
    for (j, (&[ia, ib], &rest)) in ends.iter().zip(rest).enumerate() {
        let k = range.start + j;
        let (ia, ib) = (ia as usize, ib as usize);
        // SAFETY: the caller's contract: indices in bounds, particles owned by this task.
        unsafe {
            let (wa, wb) = (*w.add(ia), *w.add(ib));
            let wsum = wa + wb;
            if wsum == zero {
                continue;
            }
            let pa = x.add(3 * ia);
            let pb = x.add(3 * ib);
            let d = [*pa - *pb, *pa.add(1) - *pb.add(1), *pa.add(2) - *pb.add(2)];
            let len2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
            if len2 == zero {
                continue;
            }
            let len = len2.sqrt();
            let cval = len - rest;
            let dl = if KIND == Kind::Rigid as u8 {
                -cval / wsum
            } else {
                let lam = if pass.first { zero } else { *lambda.add(k) };
                let dl = if KIND == Kind::Damped as u8 {
                    let (qa, qb) = (xp.add(3 * ia), xp.add(3 * ib));
                    let rel = (d[0] - (*qa - *qb)) * d[0]
                        + (d[1] - (*qa.add(1) - *qb.add(1))) * d[1]
                        + (d[2] - (*qa.add(2) - *qb.add(2))) * d[2];
                    (-cval - at * lam - gamma * rel / len) / ((one + gamma) * wsum + at)
                } else {
                    (-cval - at * lam) / (wsum + at)
                };
                if pass.store {
                    *lambda.add(k) = lam + dl;
                }
                dl
            };
            let s = dl / len;
            let (sa, sb) = (wa * s, wb * s);
            *pa += sa * d[0];
            *pa.add(1) += sa * d[1];
            *pa.add(2) += sa * d[2];
            *pb -= sb * d[0];
            *pb.add(1) -= sb * d[1];
            *pb.add(2) -= sb * d[2];
        }
    }
}

/// Projects the constraints `range` (within one colour) once, group by group.
///
/// # Safety
/// As [`project_group`].
#[inline(always)]
unsafe fn project_range<R: Real, S: Simd>(
    simd: S,
    c: &Coloured<R>,
    groups: &[Group<R>],
    range: std::ops::Range<usize>,
    x: *mut R,
    lambda: *mut R,
    pass: Pass<R>,
) {
    for g in groups {
        let (s, e) = (g.start.max(range.start), g.end.min(range.end));
        if s >= e {
            continue;
        }
        let kind = if g.alpha > R::zero() && g.beta > R::zero() {
            Kind::Damped
        } else if g.alpha == R::zero() && !pass.store {
            Kind::Rigid
        } else {
            Kind::Compliant
        };
        // SAFETY: the caller's contract.
        unsafe {
            match kind {
                Kind::Rigid => project_group_wide::<R, S, 0>(simd, c, g, s..e, x, lambda, pass),
                Kind::Compliant => project_group_wide::<R, S, 1>(simd, c, g, s..e, x, lambda, pass),
                Kind::Damped => project_group::<R, 2>(c, g, s..e, x, lambda, pass),
            }
        }
    }
}

/// One chunk of a colour, as work at a SIMD level (so that its lanes are compiled for the
/// widest vectors the CPU has; the operations, and so the bits, are the same at every level).
struct Chunk<'a, R: Real> {
    c: &'a Coloured<R>,
    groups: &'a [Group<R>],
    range: std::ops::Range<usize>,
    x: Shared<R>,
    lambda: Shared<R>,
    pass: Pass<'a, R>,
}

impl<R: Real> crate::simd::Job for Chunk<'_, R> {
    type Out = ();
    #[inline(always)]
    fn run<S: Simd>(self, simd: S) {
        // SAFETY: `project_all` made the chunk: ends checked when built, one colour has
        // each particle at most once, and the chunks of a colour are disjoint.
        unsafe {
            project_range(
                simd,
                self.c,
                self.groups,
                self.range,
                self.x.get(),
                self.lambda.get(),
                self.pass,
            );
        }
    }
}

/// Runs `f(start, end)` over `0..len` cut into chunks of [`TASK`], in parallel when `par`.
pub(super) fn for_chunks(par: bool, len: usize, f: impl Fn(usize, usize) + Sync + Send) {
    for_chunks_of(TASK, par, len, f);
}

/// Runs `f(start, end)` over `0..len` cut into chunks of `size`, in parallel when `par`.
pub(super) fn for_chunks_of(
    size: usize,
    par: bool,
    len: usize,
    f: impl Fn(usize, usize) + Sync + Send,
) {
    use rayon::prelude::*;
    let chunks = len.div_ceil(size);
    let run = |c: usize| f(c * size, ((c + 1) * size).min(len));
    if par && chunks > 1 {
        (0..chunks).into_par_iter().for_each(run);
    } else {
        (0..chunks).for_each(run);
    }
}

/// Projects every constraint once: the long-range limits (coarsest span first) and the
/// tethers, then the distance constraints, colour by colour. Each spring is projected last,
/// so a pass ends with the local shape right (on the stiff-cloth bench this order gave a
/// lower maximum and mean strain than limits-last at every setting tried).
pub(super) fn project_all<R: Real>(
    built: &mut Built<R>,
    x: &mut [Vec3<R>],
    pass: Pass<R>,
    par: bool,
) {
    // The ends were checked against the particle count when built.
    assert_eq!(x.len(), pass.w.len(), "one inverse mass per particle");
    assert_eq!(
        3 * x.len(),
        pass.x_prev.len(),
        "one start position per particle"
    );
    let xs = Shared(crate::integrators::flat_mut::<R>(x).as_mut_ptr());
    if let Some(l) = &built.limits {
        project_limits(l, xs, pass.w, par);
    }
    super::tethers::project(&built.tethers, xs, par);
    let c = &mut built.constraints;
    let lam = Shared(c.lambda.as_mut_ptr());
    let c = &*c;
    assert_eq!(c.lambda.len(), c.len(), "one λ per constraint");
    for col in 0..c.colours() {
        let range = c.colour_range(col);
        let groups = c.colour_groups(col);
        let lo = range.start;
        for_chunks(par, range.len(), |s, e| {
            crate::simd::run(Chunk {
                c,
                groups,
                range: lo + s..lo + e,
                x: xs,
                lambda: lam,
                pass,
            });
        });
    }
}

/// |x_b − x_a| ≤ L for each limit, colour by colour: the ends moved along their line in
/// proportion to their inverse masses.
fn project_limits<R: Real>(l: &Limits<R>, xs: Shared<R>, w: &[R], par: bool) {
    for col in 0..l.colours() {
        let lo = l.colour[col];
        for_chunks(par, l.colour[col + 1] - lo, |s, e| {
            let x = xs.get();
            for k in lo + s..lo + e {
                let [a, b] = l.ends[k];
                let (a, b) = (a as usize, b as usize);
                let (wa, wb) = (w[a], w[b]);
                let wsum = wa + wb;
                // SAFETY: the limits of a colour share no particle (one task writes each),
                // and their ends are particles (built from the model's bodies).
                unsafe {
                    let pa = x.add(3 * a);
                    let pb = x.add(3 * b);
                    let d = [*pb - *pa, *pb.add(1) - *pa.add(1), *pb.add(2) - *pa.add(2)];
                    let len2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
                    let length = l.length[k];
                    if len2 > length * length && wsum > R::zero() {
                        let len = len2.sqrt();
                        let f = (len - length) / (len * wsum);
                        for (q, dq) in d.into_iter().enumerate() {
                            *pa.add(q) += wa * f * dq;
                            *pb.add(q) -= wb * f * dq;
                        }
                    }
                }
            }
        });
    }
}

#[cfg(test)]
#[path = "project_tests.rs"]
mod tests;
