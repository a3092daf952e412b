//! The particle loops of a substep around the projection: the prediction and the velocities
//! from the positions, component by component over the flat arrays, so that they run in
//! whole registers.

use crate::parallel;
use crate::real::{Real, Vec3};

/// Components per parallel task of the substep's particle loops.
const FLAT_TASK: usize = 3 * parallel::CHUNK;

/// The prediction of a substep of h: x_prev = x, v += a·h, x += v·h, component by component
/// over the flat arrays (so that the loop runs in whole registers).
pub(super) fn predict<R: Real>(
    x: &mut [Vec3<R>],
    v: &mut [Vec3<R>],
    x_prev: &mut [Vec3<R>],
    a: &[Vec3<R>],
    h: R,
    par: bool,
) {
    use crate::integrators::{flat, flat_mut};
    use rayon::prelude::*;
    let run = |x: &mut [R], v: &mut [R], xp: &mut [R], a: &[R]| {
        for (((x, v), xp), &a) in x.iter_mut().zip(v.iter_mut()).zip(xp).zip(a) {
            *xp = *x;
            *v += a * h;
            *x += *v * h;
        }
    };
    let (x, v, xp, a) = (flat_mut(x), flat_mut(v), flat_mut(x_prev), flat(a));
    if par {
        x.par_chunks_mut(FLAT_TASK)
            .zip(v.par_chunks_mut(FLAT_TASK))
            .zip(xp.par_chunks_mut(FLAT_TASK).zip(a.par_chunks(FLAT_TASK)))
            .for_each(|((x, v), (xp, a))| run(x, v, xp, a));
    } else {
        run(x, v, xp, a);
    }
}

/// v = (x − x_prev)/h, written as the predicted velocity plus what the projection moved
/// (x − x*, x* recomputed bit for bit as in [`predict`]), so that a particle no constraint
/// moved keeps its velocity exactly; component by component over the flat arrays.
pub(super) fn velocities<R: Real>(
    v: &mut [Vec3<R>],
    x: &[Vec3<R>],
    x_prev: &[Vec3<R>],
    h: R,
    inv_h: R,
    par: bool,
) {
    use crate::integrators::{flat, flat_mut};
    use rayon::prelude::*;
    let run = |v: &mut [R], x: &[R], xp: &[R]| {
        for ((v, &x), &xp) in v.iter_mut().zip(x).zip(xp) {
            *v += (x - (xp + *v * h)) * inv_h;
        }
    };
    let (v, x, xp) = (flat_mut(v), flat(x), flat(x_prev));
    if par {
        v.par_chunks_mut(FLAT_TASK)
            .zip(x.par_chunks(FLAT_TASK).zip(xp.par_chunks(FLAT_TASK)))
            .for_each(|(v, (x, xp))| run(v, x, xp));
    } else {
        run(v, x, xp);
    }
}
