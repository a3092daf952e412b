//! Softened pairwise 1/r² sums shared by n-body gravity and Coulomb (physics.md §4):
//! the pull g_i = Σ_{j≠i} s_j (p_j − p_i)/(|p_j − p_i|² + ε²)^{3/2} and the energy
//! Σ_{i<j} s_i s_j / sqrt(r² + ε²), with strengths s (masses or charges), by direct
//! summation or Barnes–Hut.
//!
//! Gravity is f_i = G·m_i·g_i, U = −G·Σ m_i m_j/d; Coulomb is f_i = −k_e·q_i·g_i,
//! U = +k_e·Σ q_i q_j/d. Both are `f_i += coef·s_i·g_i`, `U = −coef·Σ_{i<j} s_i s_j/d`.
//! Only particles with s ≠ 0 are sources or feel a force.

use std::sync::Mutex;

use super::octree::Octree;
use crate::error::{Error, Result};
use crate::parallel;
use crate::real::{Real, Vec3, Vector3, to_f64};

/// Below this many sources a Barnes–Hut potential energy is summed directly (exact).
pub const DIRECT_POTENTIAL_MAX: usize = 20_000;
/// Targets per parallel task: each one is a sum over many sources, so even a few thousand
/// particles are worth spreading over threads.
const HEAVY_CHUNK: usize = 64;

/// How a pairwise sum is computed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum NBodyMethod {
    /// Every pair: O(N²), exact, parallel over target particles.
    Direct,
    /// An octree with opening angle θ (0 = exact; 0.5 is usual): O(N log N).
    BarnesHut {
        /// Opening angle θ, in [0, 1].
        theta: f64,
    },
}

impl NBodyMethod {
    /// The names used in scene files.
    pub const NAMES: [&'static str; 2] = ["direct", "barnes_hut"];
    /// The default opening angle.
    pub const DEFAULT_THETA: f64 = 0.5;

    /// `"direct"` or `"barnes_hut"`.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            NBodyMethod::Direct => "direct",
            NBodyMethod::BarnesHut { .. } => "barnes_hut",
        }
    }

    /// Checks θ ∈ [0, 1].
    pub fn validate(self, what: &str) -> Result<()> {
        match self {
            NBodyMethod::BarnesHut { theta } if !(0.0..=1.0).contains(&theta) => {
                Err(Error::invalid(
                    format!("{what} theta"),
                    format!("must be in [0, 1], got {theta}"),
                ))
            }
            _ => Ok(()),
        }
    }
}

/// Checks a softening length ε >= 0.
pub(crate) fn check_softening(what: &str, eps: f64) -> Result<()> {
    crate::error::non_negative(format!("{what} softening"), eps)
}

/// The pairwise solver with its reusable buffers.
#[derive(Debug)]
pub(crate) struct Pairwise<R: Real> {
    method: NBodyMethod,
    eps2: R,
    eps2_f64: f64,
    tree: Octree<R>,
    /// Tree for potential energies, which are asked through `&self`.
    energy_tree: Mutex<Octree<R>>,
    /// Pull of each source, Morton order.
    pull: Vec<Vec3<R>>,
    /// Morton index of each particle (u32::MAX: not a source).
    rank: Vec<u32>,
    /// Direct method: the sources (s ≠ 0), their strengths and particle indices.
    src_x: Vec<Vec3<R>>,
    src_s: Vec<R>,
    src_i: Vec<u32>,
}

impl<R: Real> Pairwise<R> {
    /// A solver with softening ε (metres).
    pub fn new(method: NBodyMethod, softening: f64) -> Self {
        Self {
            method,
            eps2: R::lit(softening * softening),
            eps2_f64: softening * softening,
            tree: Octree::default(),
            energy_tree: Mutex::new(Octree::default()),
            pull: Vec::new(),
            rank: Vec::new(),
            src_x: Vec::new(),
            src_s: Vec::new(),
            src_i: Vec::new(),
        }
    }

    /// f_i += coef·s_i·g_i for every particle with s_i ≠ 0.
    pub fn accumulate(&mut self, x: &[Vec3<R>], s: &[R], coef: R, f: &mut [Vec3<R>]) {
        match self.method {
            NBodyMethod::Direct => self.direct(x, s, coef, f),
            NBodyMethod::BarnesHut { theta } => self.barnes_hut(x, s, coef, R::lit(theta), f),
        }
    }

    fn direct(&mut self, x: &[Vec3<R>], s: &[R], coef: R, f: &mut [Vec3<R>]) {
        self.src_x.clear();
        self.src_s.clear();
        self.src_i.clear();
        for (i, (&p, &q)) in x.iter().zip(s).enumerate() {
            if q != R::zero() {
                self.src_x.push(p);
                self.src_s.push(q);
                self.src_i.push(i as u32);
            }
        }
        let (sx, ss, si, eps2) = (&self.src_x, &self.src_s, &self.src_i, self.eps2);
        let pull = |xi: Vec3<R>, range: std::ops::Range<usize>, g: &mut Vec3<R>| {
            for k in range {
                let d = sx[k] - xi;
                let r2 = d.dot(d) + eps2;
                let inv = R::one() / r2.sqrt();
                *g += d * (ss[k] * inv * inv * inv);
            }
        };
        parallel::for_each_chunked(f, HEAVY_CHUNK, |i, fi| {
            if s[i] == R::zero() {
                return;
            }
            // Particle i is source `me` (sources are in index order): the sources before and
            // after it, in order, without a branch per pair.
            let me = si.partition_point(|&j| (j as usize) < i);
            let mut g = Vec3::<R>::ZERO;
            pull(x[i], 0..me, &mut g);
            pull(x[i], me + 1..sx.len(), &mut g);
            *fi += g * (coef * s[i]);
        });
    }

    fn barnes_hut(&mut self, x: &[Vec3<R>], s: &[R], coef: R, theta: R, f: &mut [Vec3<R>]) {
        self.tree.build(x, s);
        let (tree, eps2) = (&self.tree, self.eps2);
        self.pull.clear();
        self.pull.resize(tree.len(), Vec3::<R>::ZERO);
        // Targets in Morton order: neighbours walk the same nodes (cache-friendly).
        parallel::for_each_chunked(&mut self.pull, HEAVY_CHUNK, |k, g| {
            *g = tree.eval(k, tree.x[k], theta, eps2).0
        });
        self.rank.clear();
        self.rank.resize(x.len(), u32::MAX);
        for (k, &i) in tree.index.iter().enumerate() {
            self.rank[i as usize] = k as u32;
        }
        let (pull, rank) = (&self.pull, &self.rank);
        parallel::for_each(f, |i, fi| {
            let k = rank[i];
            if k != u32::MAX {
                *fi += pull[k as usize] * (coef * s[i]);
            }
        });
    }

    /// U = −coef·Σ_{i<j} s_i s_j / sqrt(r² + ε²), joules.
    pub fn potential(&self, x: &[Vec3<R>], s: &[R], coef: f64) -> f64 {
        let sources = s.iter().filter(|&&q| q != R::zero()).count();
        match self.method {
            NBodyMethod::BarnesHut { theta } if sources > DIRECT_POTENTIAL_MAX => {
                let mut guard = self
                    .energy_tree
                    .lock()
                    .unwrap_or_else(std::sync::PoisonError::into_inner);
                let tree = &mut *guard;
                tree.build(x, s);
                let (theta, eps2) = (R::lit(theta), self.eps2);
                // Σ_i s_i Φ_{−i}(x_i) counts every pair twice.
                let twice = parallel::sum(tree.len(), |k| {
                    (tree.s[k] * tree.eval(k, tree.x[k], theta, eps2).1).as_f64()
                });
                -coef * 0.5 * twice
            }
            _ => {
                let eps2 = self.eps2_f64;
                let sum = parallel::sum(x.len(), |i| {
                    if s[i] == R::zero() {
                        return 0.0;
                    }
                    let pi = to_f64::<R>(x[i]);
                    let mut e = 0.0;
                    for j in i + 1..x.len() {
                        if s[j] == R::zero() {
                            continue;
                        }
                        let pj = to_f64::<R>(x[j]);
                        let r2 = (0..3).map(|c| (pj[c] - pi[c]).powi(2)).sum::<f64>() + eps2;
                        e += s[j].as_f64() / r2.sqrt();
                    }
                    s[i].as_f64() * e
                });
                -coef * sum
            }
        }
    }
}
