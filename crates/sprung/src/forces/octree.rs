//! A deterministic octree over signed point sources, for Barnes–Hut sums of softened
//! 1/r² interactions (n-body gravity and Coulomb, physics.md §4).
//!
//! Build: the sources' Morton keys (21 bits per axis in the bounding cube) are sorted with the
//! particle index as tie-break — a unique order, so the tree is the same for any thread count —
//! and nodes are cut from the sorted run top-down, children stored contiguously. Every buffer is
//! kept between builds (`clear` keeps the capacity): no allocation per step once warm.
//!
//! Moments of a node: total strength Q = Σ s, weight W = Σ |s|, centre c = Σ |s|·x / W, and,
//! only when both signs occur (charges), the dipole p = Σ s·(x − c). With one sign c is the
//! centre of mass and p vanishes, so gravity uses the monopole alone. The softened potential
//! of a node seen from x, with r = x − c and σ² = |r|² + ε², is Φ ≈ Q/σ + p·r/σ³ (the first
//! two terms of the expansion of Σ s/sqrt(|r − δ|² + ε²) in δ), and its gradient
//! g = ∇Φ ≈ −Q·r/σ³ + p/σ³ − 3(p·r)·r/σ⁵ is the "pull" Σ s_j (x_j − x)/(r_j² + ε²)^{3/2}.
//!
//! Opening: a node is used as a whole when the target lies outside its cube and
//! |x − c| > side/θ + |c − cube centre| (Barnes' criterion with the centre offset, which
//! keeps the error bounded when the centre sits near a corner). θ = 0 opens every node: the
//! sum is then the direct one, in another order.

use rayon::slice::ParallelSliceMut;

use crate::parallel;
use crate::real::{Real, Vec3, Vector3};

/// Sources per leaf at most (unless all share one Morton key).
const LEAF_SIZE: usize = 8;
/// Bits per axis of a Morton key, and the deepest level.
const LEVELS: usize = 21;
/// Traversal stack: at most 7 siblings wait per level, plus the children of the last one.
const STACK: usize = 8 * (LEVELS + 2);

#[derive(Clone, Copy, Debug, Default)]
struct Node<R: Real> {
    /// |s|-weighted centre c, metres.
    centre: Vec3<R>,
    /// Q = Σ s.
    strength: R,
    /// W = Σ |s|.
    weight: R,
    /// p = Σ s·(x − c) (zero unless both signs occur).
    dipole: Vec3<R>,
    /// Centre of the node's cube.
    cube: [R; 3],
    /// Half the side of the cube.
    half: R,
    /// |c − cube centre|.
    offset: R,
    /// Sources `start..end` (in Morton order).
    start: u32,
    end: u32,
    /// Children `first_child..first_child + children`; no children: a leaf.
    first_child: u32,
    children: u32,
}

/// An octree over the sources with s ≠ 0; sources are kept in Morton order.
#[derive(Debug, Default)]
pub(crate) struct Octree<R: Real> {
    keys: Vec<(u64, u32)>,
    /// Source positions, Morton order.
    pub x: Vec<Vec3<R>>,
    /// Source strengths (mass or charge), Morton order.
    pub s: Vec<R>,
    /// Particle index of each source.
    pub index: Vec<u32>,
    nodes: Vec<Node<R>>,
    /// Both signs occur: dipoles are used.
    mixed: bool,
}

/// Spreads the low 21 bits of `v` to every third bit.
fn spread(v: u64) -> u64 {
    let mut x = v & 0x1f_ffff;
    x = (x | x << 32) & 0x001f_0000_0000_ffff;
    x = (x | x << 16) & 0x001f_0000_ff00_00ff;
    x = (x | x << 8) & 0x100f_00f0_0f00_f00f;
    x = (x | x << 4) & 0x10c3_0c30_c30c_30c3;
    x = (x | x << 2) & 0x1249_2492_4924_9249;
    x
}

impl<R: Real> Octree<R> {
    /// Number of sources in the tree.
    pub fn len(&self) -> usize {
        self.x.len()
    }

    /// Rebuilds the tree over the particles with `s[j] != 0`, at positions `x`.
    pub fn build(&mut self, x: &[Vec3<R>], s: &[R]) {
        self.keys.clear();
        self.x.clear();
        self.s.clear();
        self.index.clear();
        self.nodes.clear();
        // Bounding box of the sources (min/max are exact: the same for any order).
        let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
        let (mut pos, mut neg) = (false, false);
        for (p, &q) in x.iter().zip(s) {
            if q == R::zero() {
                continue;
            }
            pos |= q > R::zero();
            neg |= q < R::zero();
            for (c, &a) in p.to_array().iter().enumerate() {
                lo[c] = lo[c].min(a.as_f64());
                hi[c] = hi[c].max(a.as_f64());
            }
        }
        if !(pos || neg) {
            return;
        }
        self.mixed = pos && neg;
        let centre = [0, 1, 2].map(|c| 0.5 * (lo[c] + hi[c]));
        let mut half = (0..3).map(|c| 0.5 * (hi[c] - lo[c])).fold(0.0, f64::max);
        if !(half > 0.0 && half.is_finite()) {
            half = 1.0;
        }
        let cells = (1u64 << LEVELS) as f64;
        let scale = cells / (2.0 * half);
        for (j, (p, &q)) in x.iter().zip(s).enumerate() {
            if q == R::zero() {
                continue;
            }
            let a = p.to_array();
            let cell = |c: usize| {
                ((a[c].as_f64() - (centre[c] - half)) * scale)
                    .floor()
                    .clamp(0.0, cells - 1.0) as u64
            };
            let key = spread(cell(0)) << 2 | spread(cell(1)) << 1 | spread(cell(2));
            self.keys.push((key, j as u32));
        }
        // (key, index) pairs are unique: the sorted order does not depend on the sort.
        if self.keys.len() >= parallel::threshold() {
            self.keys.par_sort_unstable();
        } else {
            self.keys.sort_unstable();
        }
        for &(_, j) in &self.keys {
            self.x.push(x[j as usize]);
            self.s.push(s[j as usize]);
            self.index.push(j);
        }
        let root = Node {
            cube: centre.map(R::lit),
            half: R::lit(half),
            start: 0,
            end: self.keys.len() as u32,
            ..Node::default()
        };
        self.nodes.push(root);
        self.split(0, 0);
    }

    /// Cuts node `ni` (at depth `level`) into children and computes its moments.
    fn split(&mut self, ni: usize, level: usize) {
        let Node {
            start,
            end,
            cube,
            half,
            ..
        } = self.nodes[ni];
        let (start, end) = (start as usize, end as usize);
        if end - start > LEAF_SIZE && level < LEVELS {
            let shift = 3 * (LEVELS - 1 - level);
            let digit = |k: &(u64, u32)| (k.0 >> shift) & 7;
            let first = self.nodes.len();
            let quarter = half * R::lit(0.5);
            let mut a = start;
            for d in 0..8u64 {
                let b = a + self.keys[a..end].partition_point(|k| digit(k) <= d);
                if b > a {
                    let sign = |bit: u64| if d >> bit & 1 == 1 { quarter } else { -quarter };
                    let child_cube = [cube[0] + sign(2), cube[1] + sign(1), cube[2] + sign(0)];
                    let child = Node {
                        cube: child_cube,
                        half: quarter,
                        start: a as u32,
                        end: b as u32,
                        ..Node::default()
                    };
                    self.nodes.push(child);
                }
                a = b;
            }
            let count = self.nodes.len() - first;
            self.nodes[ni].first_child = first as u32;
            self.nodes[ni].children = count as u32;
            for c in first..first + count {
                self.split(c, level + 1);
            }
        }
        self.moments(ni);
    }

    /// Q, W, c and p of node `ni`, from its sources (leaf) or its children.
    fn moments(&mut self, ni: usize) {
        let n = self.nodes[ni];
        let (mut q, mut w, mut wx) = (R::zero(), R::zero(), Vec3::<R>::ZERO);
        let parts = if n.children == 0 {
            n.start..n.end
        } else {
            n.first_child..n.first_child + n.children
        };
        for k in parts.clone() {
            let k = k as usize;
            let (sk, wk, xk) = if n.children == 0 {
                (self.s[k], self.s[k].abs(), self.x[k])
            } else {
                let c = &self.nodes[k];
                (c.strength, c.weight, c.centre)
            };
            q += sk;
            w += wk;
            wx += xk * wk;
        }
        let centre = wx / w;
        let mut p = Vec3::<R>::ZERO;
        if self.mixed {
            for k in parts {
                let k = k as usize;
                p += if n.children == 0 {
                    (self.x[k] - centre) * self.s[k]
                } else {
                    let c = &self.nodes[k];
                    c.dipole + (c.centre - centre) * c.strength
                };
            }
        }
        let cube = Vec3::<R>::new(n.cube[0], n.cube[1], n.cube[2]);
        let node = &mut self.nodes[ni];
        node.strength = q;
        node.weight = w;
        node.centre = centre;
        node.dipole = p;
        node.offset = (centre - cube).length();
    }

    /// Adds the pull and potential of sources `range` at `xt`, one by one.
    #[inline]
    fn direct(
        &self,
        range: std::ops::Range<usize>,
        xt: Vec3<R>,
        eps2: R,
        g: &mut Vec3<R>,
        phi: &mut R,
    ) {
        for b in range {
            let d = self.x[b] - xt;
            let s2 = d.dot(d) + eps2;
            let inv = R::one() / s2.sqrt();
            *g += d * (self.s[b] * inv * inv * inv);
            *phi += self.s[b] * inv;
        }
    }

    /// The pull g = Σ s_j (x_j − xt)/(r² + ε²)^{3/2} and the potential Φ = Σ s_j/sqrt(r² + ε²)
    /// at `xt`, leaving out source `skip` (Morton index; `usize::MAX` for none).
    pub fn eval(&self, skip: usize, xt: Vec3<R>, theta: R, eps2: R) -> (Vec3<R>, R) {
        let (mut g, mut phi) = (Vec3::<R>::ZERO, R::zero());
        if self.nodes.is_empty() {
            return (g, phi);
        }
        let inv_theta = if theta > R::zero() {
            R::one() / theta
        } else {
            R::infinity()
        };
        let t = xt.to_array();
        let mut stack = [0u32; STACK];
        let mut top = 1;
        while top > 0 {
            top -= 1;
            let n = &self.nodes[stack[top] as usize];
            let r = xt - n.centre;
            let d2 = r.dot(r);
            let reach = (n.half + n.half) * inv_theta + n.offset;
            let outside = (0..3).any(|c| (t[c] - n.cube[c]).abs() > n.half);
            if d2 > reach * reach && outside {
                let s2 = d2 + eps2;
                let inv = R::one() / s2.sqrt();
                let inv3 = inv / s2;
                g -= r * (n.strength * inv3);
                phi += n.strength * inv;
                if self.mixed {
                    let pr = n.dipole.dot(r);
                    g += n.dipole * inv3 - r * (R::lit(3.0) * pr * inv3 / s2);
                    phi += pr * inv3;
                }
            } else if n.children == 0 {
                let (start, end) = (n.start as usize, n.end as usize);
                if (start..end).contains(&skip) {
                    self.direct(start..skip, xt, eps2, &mut g, &mut phi);
                    self.direct(skip + 1..end, xt, eps2, &mut g, &mut phi);
                } else {
                    self.direct(start..end, xt, eps2, &mut g, &mut phi);
                }
            } else {
                // Children in reverse so that the first is visited first (any fixed order would do).
                for c in (n.first_child..n.first_child + n.children).rev() {
                    stack[top] = c;
                    top += 1;
                }
            }
        }
        (g, phi)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn morton_spread_interleaves_bits() {
        assert_eq!(spread(0b1), 0b1);
        assert_eq!(spread(0b11), 0b1001);
        assert_eq!(spread(0x1f_ffff).count_ones(), 21);
    }

    #[test]
    fn tree_holds_every_source_once_and_sums_match() {
        let mut x = Vec::new();
        let mut s = Vec::new();
        for i in 0..1000u32 {
            let f = |k: u32| {
                f64::from((i.wrapping_mul(2_654_435_761).wrapping_add(k * 97)) % 1000) / 1000.0
            };
            x.push(Vec3::<f64>::new(f(1), f(2), f(3)));
            s.push(if i % 3 == 0 { 0.0 } else { 1.0 + f(4) });
        }
        let mut t = Octree::<f64>::default();
        t.build(&x, &s);
        let mut seen = t.index.clone();
        seen.sort_unstable();
        seen.dedup();
        assert_eq!(seen.len(), s.iter().filter(|&&q| q != 0.0).count());
        let total: f64 = s.iter().sum();
        assert!((t.nodes[0].strength - total).abs() < 1e-9 * total);
    }
}
