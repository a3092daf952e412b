//! Deterministic data parallelism.
//!
//! Every output element is written by exactly one task, in an order fixed by its index, so
//! a result never depends on the thread count. Reductions sum fixed-size chunks in parallel
//! and then add the chunk sums in index order: the same bits for 1 or 64 threads.
//! Below [`threshold`] elements a loop runs on the calling thread.

use rayon::prelude::*;

/// Below this many elements a loop runs serially: spawning tasks costs more than it saves.
/// Measured with `sprung bench cloth` at 1 and 2 threads (docs/performance.md): a cloth step
/// gains from a second thread from about 16k particles on; below, the tasks cost more than
/// the second core gives.
pub const PARALLEL_THRESHOLD: usize = 16_384;

/// The threshold in use: [`PARALLEL_THRESHOLD`], or the environment variable
/// `SPRUNG_PARALLEL_THRESHOLD` when set to a number (read once; for measuring the crossover).
/// It changes only which loops run in parallel, never a result.
pub fn threshold() -> usize {
    static T: std::sync::OnceLock<usize> = std::sync::OnceLock::new();
    *T.get_or_init(|| {
        std::env::var("SPRUNG_PARALLEL_THRESHOLD")
            .ok()
            .and_then(|s| s.trim().parse().ok())
            .unwrap_or(PARALLEL_THRESHOLD)
    })
}
/// Runs `f` on a thread of rayon's pool, the calling thread waiting, unless it is on one
/// already. A parallel loop started from outside the pool is sent to it and waited for (a
/// wake-up of the waiting thread per loop); from a pool thread the loops of `f` are joined by
/// work stealing. A step of a world large enough for parallel loops runs many of them (an
/// XPBD substep a dozen), so it runs whole in the pool. It changes no result: which thread
/// runs a task never does.
pub fn in_pool<T: Send>(f: impl FnOnce() -> T + Send) -> T {
    if rayon::current_thread_index().is_some() {
        f()
    } else {
        rayon::scope(|_| f())
    }
}

/// Elements per task in a parallel loop, and per partial sum in a reduction.
pub const CHUNK: usize = 4_096;

/// Calls `f(i, &mut out[i])` for every index.
pub fn for_each<T, F>(out: &mut [T], f: F)
where
    T: Send,
    F: Fn(usize, &mut T) + Sync + Send,
{
    if out.len() < threshold() {
        out.iter_mut().enumerate().for_each(|(i, o)| f(i, o));
    } else {
        out.par_chunks_mut(CHUNK)
            .enumerate()
            .for_each(|(c, chunk)| {
                let base = c * CHUNK;
                chunk
                    .iter_mut()
                    .enumerate()
                    .for_each(|(k, o)| f(base + k, o));
            });
    }
}

/// Calls `f(i, &mut out[i])` for every index, in parallel tasks of `chunk` elements whatever
/// the length: for loops whose every element is expensive (a pairwise sum over all particles),
/// where [`PARALLEL_THRESHOLD`] would leave thousands of them on one thread. Each element is
/// still written by one task only, so the result does not depend on the thread count.
pub fn for_each_chunked<T, F>(out: &mut [T], chunk: usize, f: F)
where
    T: Send,
    F: Fn(usize, &mut T) + Sync + Send,
{
    let chunk = chunk.max(1);
    if out.len() <= chunk {
        out.iter_mut().enumerate().for_each(|(i, o)| f(i, o));
    } else {
        out.par_chunks_mut(chunk).enumerate().for_each(|(c, part)| {
            let base = c * chunk;
            part.iter_mut()
                .enumerate()
                .for_each(|(k, o)| f(base + k, o));
        });
    }
}

/// Calls `f(i, &mut a[i], &mut b[i])` for every index; `a` and `b` have the same length.
pub fn for_each2<A, B, F>(a: &mut [A], b: &mut [B], f: F)
where
    A: Send,
    B: Send,
    F: Fn(usize, &mut A, &mut B) + Sync + Send,
{
    debug_assert_eq!(a.len(), b.len());
    if a.len() < threshold() {
        a.iter_mut()
            .zip(b.iter_mut())
            .enumerate()
            .for_each(|(i, (x, y))| f(i, x, y));
    } else {
        a.par_chunks_mut(CHUNK)
            .zip(b.par_chunks_mut(CHUNK))
            .enumerate()
            .for_each(|(c, (ca, cb))| {
                let base = c * CHUNK;
                ca.iter_mut()
                    .zip(cb.iter_mut())
                    .enumerate()
                    .for_each(|(k, (x, y))| f(base + k, x, y));
            });
    }
}

/// Calls `f(i, &mut a[i], &mut b[i], &mut c[i])` for every index.
pub fn for_each3<A, B, C, F>(a: &mut [A], b: &mut [B], c: &mut [C], f: F)
where
    A: Send,
    B: Send,
    C: Send,
    F: Fn(usize, &mut A, &mut B, &mut C) + Sync + Send,
{
    debug_assert!(a.len() == b.len() && b.len() == c.len());
    if a.len() < threshold() {
        for (i, ((x, y), z)) in a.iter_mut().zip(b.iter_mut()).zip(c.iter_mut()).enumerate() {
            f(i, x, y, z);
        }
    } else {
        a.par_chunks_mut(CHUNK)
            .zip(b.par_chunks_mut(CHUNK))
            .zip(c.par_chunks_mut(CHUNK))
            .enumerate()
            .for_each(|(ci, ((ca, cb), cc))| {
                let base = ci * CHUNK;
                for (k, ((x, y), z)) in ca
                    .iter_mut()
                    .zip(cb.iter_mut())
                    .zip(cc.iter_mut())
                    .enumerate()
                {
                    f(base + k, x, y, z);
                }
            });
    }
}

/// The sum over `0..n` of `term(i)`, in `f64`, with the same bits for any thread count.
pub fn sum<F>(n: usize, term: F) -> f64
where
    F: Fn(usize) -> f64 + Sync + Send,
{
    let chunk_sum = |c: usize| -> f64 {
        let start = c * CHUNK;
        let end = (start + CHUNK).min(n);
        let mut s = 0.0;
        for i in start..end {
            s += term(i);
        }
        s
    };
    let chunks = n.div_ceil(CHUNK);
    if n < threshold() {
        (0..chunks).map(chunk_sum).fold(0.0, |a, b| a + b)
    } else {
        let partial: Vec<f64> = (0..chunks).into_par_iter().map(chunk_sum).collect();
        partial.into_iter().fold(0.0, |a, b| a + b)
    }
}

/// The first index in `0..n` for which `bad(i)` holds, if any (same answer for any thread count).
pub fn find_first<F>(n: usize, bad: F) -> Option<usize>
where
    F: Fn(usize) -> bool + Sync + Send,
{
    if n < threshold() {
        (0..n).find(|&i| bad(i))
    } else {
        (0..n)
            .into_par_iter()
            .with_min_len(CHUNK)
            .find_first(|&i| bad(i))
    }
}

/// The smaller of two optional indices (what the chunk loops below reduce with).
fn first_of(x: Option<usize>, y: Option<usize>) -> Option<usize> {
    match (x, y) {
        (Some(a), Some(b)) => Some(a.min(b)),
        (a, b) => a.or(b),
    }
}

/// Calls `f(c, &mut out[c·chunk..])` for each consecutive chunk of `chunk` elements (the last
/// may be shorter), in parallel tasks when `out` has at least [`PARALLEL_THRESHOLD`] elements.
/// The cut depends on `chunk` only, never on the thread count.
pub fn chunks1<T, F>(out: &mut [T], chunk: usize, f: F)
where
    T: Send,
    F: Fn(usize, &mut [T]) + Sync + Send,
{
    let chunk = chunk.max(1);
    if out.len() < threshold() {
        out.chunks_mut(chunk).enumerate().for_each(|(c, s)| f(c, s));
    } else {
        out.par_chunks_mut(chunk)
            .enumerate()
            .for_each(|(c, s)| f(c, s));
    }
}

/// As [`chunks1`], in parallel tasks when `parallel` (the caller's measure of the work, such
/// as the particle count of the model the elements belong to, against [`threshold`]).
pub fn chunks1_if<T, F>(parallel: bool, out: &mut [T], chunk: usize, f: F)
where
    T: Send,
    F: Fn(usize, &mut [T]) + Sync + Send,
{
    let chunk = chunk.max(1);
    if parallel {
        out.par_chunks_mut(chunk)
            .enumerate()
            .for_each(|(c, s)| f(c, s));
    } else {
        out.chunks_mut(chunk).enumerate().for_each(|(c, s)| f(c, s));
    }
}

/// As [`chunks1`] over two arrays of the same length cut alike; returns the smallest index
/// any call returned.
pub fn chunks2<A, B, F>(a: &mut [A], b: &mut [B], chunk: usize, f: F) -> Option<usize>
where
    A: Send,
    B: Send,
    F: Fn(usize, &mut [A], &mut [B]) -> Option<usize> + Sync + Send,
{
    debug_assert_eq!(a.len(), b.len());
    let chunk = chunk.max(1);
    if a.len() < threshold() {
        a.chunks_mut(chunk)
            .zip(b.chunks_mut(chunk))
            .enumerate()
            .fold(None, |acc, (c, (ca, cb))| first_of(acc, f(c, ca, cb)))
    } else {
        a.par_chunks_mut(chunk)
            .zip(b.par_chunks_mut(chunk))
            .enumerate()
            .map(|(c, (ca, cb))| f(c, ca, cb))
            .reduce(|| None, first_of)
    }
}

/// As [`chunks2`] over three arrays.
pub fn chunks3<A, B, C, F>(
    a: &mut [A],
    b: &mut [B],
    c: &mut [C],
    chunk: usize,
    f: F,
) -> Option<usize>
where
    A: Send,
    B: Send,
    C: Send,
    F: Fn(usize, &mut [A], &mut [B], &mut [C]) -> Option<usize> + Sync + Send,
{
    debug_assert!(a.len() == b.len() && b.len() == c.len());
    let chunk = chunk.max(1);
    if a.len() < threshold() {
        a.chunks_mut(chunk)
            .zip(b.chunks_mut(chunk))
            .zip(c.chunks_mut(chunk))
            .enumerate()
            .fold(None, |acc, (i, ((ca, cb), cc))| {
                first_of(acc, f(i, ca, cb, cc))
            })
    } else {
        a.par_chunks_mut(chunk)
            .zip(b.par_chunks_mut(chunk))
            .zip(c.par_chunks_mut(chunk))
            .enumerate()
            .map(|(i, ((ca, cb), cc))| f(i, ca, cb, cc))
            .reduce(|| None, first_of)
    }
}
