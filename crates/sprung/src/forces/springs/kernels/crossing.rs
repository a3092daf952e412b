//! The crossing springs: their forces computed once per step into a scratch array (runs with
//! consecutive ends from contiguous loads, the others gathered), and each chunk's share
//! added to its ends.

use super::super::books::Books;
use super::{LANES, contiguous, force_between_booked, gathered};
use crate::model::Springs;
use crate::real::{Real, Vec3};
use crate::simd::Simd;

/// Adds the crossing springs' forces to the chunk's ends of them.
#[inline(always)]
pub(in crate::forces::springs) fn add_crossing<R: Real>(
    ends: &[[u32; 2]],
    cross: &[Vec3<R>],
    f: &mut [Vec3<R>],
) {
    for &[p, e] in ends {
        let fs = cross[(e >> 1) as usize];
        if e & 1 == 0 {
            f[p as usize] += fs;
        } else {
            f[p as usize] -= fs;
        }
    }
}

/// The shortest run of crossing springs (consecutive, with consecutive ends) computed from
/// contiguous loads rather than gathered.
const CROSSING_RUN: usize = 8;

/// The forces of springs `ids` on their `a` ends into `out`: runs of at least
/// [`CROSSING_RUN`] consecutive springs with consecutive ends (a grid's springs across a
/// chunk boundary) from contiguous loads ([`contiguous`]), the others gathered [`LANES`] at a
/// time, then one by one.
#[inline(always)]
pub(in crate::forces::springs) fn crossing_block<S: Simd, R: Real, B: Books<R>>(
    s: S,
    books: &mut B,
    sp: &Springs<R>,
    ids: &[u32],
    x: &[Vec3<R>],
    v: &[Vec3<R>],
    out: &mut [Vec3<R>],
) {
    let (xs, vs): (&[R], &[R]) = (bytemuck::cast_slice(x), bytemuck::cast_slice(v));
    let mut t = 0;
    while t < ids.len() {
        let s0 = ids[t] as usize;
        let (a0, b0) = (sp.a[s0], sp.b[s0]);
        let mut n = 1;
        while t + n < ids.len()
            && ids[t + n] as usize == s0 + n
            && sp.a[s0 + n] == a0.wrapping_add(n as u32)
            && sp.b[s0 + n] == b0.wrapping_add(n as u32)
        {
            n += 1;
        }
        if n >= CROSSING_RUN {
            let r = s0..s0 + n;
            let p = (
                &sp.stiffness[r.clone()],
                &sp.rest_length[r.clone()],
                &sp.damping[r],
            );
            let ends = (xs, vs, a0 as usize, b0 as usize);
            contiguous(
                s,
                books,
                ends,
                p,
                bytemuck::cast_slice_mut(&mut out[t..t + n]),
            );
            t += n;
            continue;
        }
        let ends = |q: usize| {
            let s = ids[t + q] as usize;
            (s, sp.a[s] as usize, sp.b[s] as usize)
        };
        if t + LANES <= ids.len() {
            let g = |arr: &[Vec3<R>], e: usize| {
                std::array::from_fn(|q| {
                    let (_, a, b) = ends(q);
                    arr[if e == 0 { a } else { b }]
                })
            };
            let p = |arr: &[R]| std::array::from_fn(|q| arr[ends(q).0]);
            let fs = gathered(
                (&mut *books, 0),
                [g(x, 0), g(x, 1), g(v, 0), g(v, 1)],
                p(&sp.stiffness),
                p(&sp.rest_length),
                p(&sp.damping),
            );
            out[t..t + LANES].copy_from_slice(&fs);
            books.flush();
            t += LANES;
        } else {
            let (s, a, b) = ends(0);
            let (k, l, kd) = (sp.stiffness[s], sp.rest_length[s], sp.damping[s]);
            out[t] = force_between_booked(x[a], x[b], v[a], v[b], (k, l, kd), books, 0);
            books.flush();
            t += 1;
        }
    }
}
