//! Chains solved directly: the structural springs along each cloth row and column, rope and
//! hair strand are projected together, as one linear system per chain, instead of one by
//! one.
//!
//! For a chain of particles p_0 … p_m and constraints C_k = |x_{k+1} − x_k| − ℓ_k with
//! n_k = (x_{k+1} − x_k)/|x_{k+1} − x_k|, the XPBD update of all of them at once solves
//! (J·W·Jᵀ + α̃)·Δλ = −C − α̃·λ (physics.md §2.12), which for a chain is tridiagonal and
//! symmetric: A_kk = w_k + w_{k+1} + α̃_k and A_{k−1,k} = A_{k,k−1} = −w_k·(n_{k−1}·n_k).
//! It is positive definite, so elimination without pivoting (the Thomas algorithm) solves it
//! in O(m). Then x_k += w_k·(n_{k−1}·Δλ_{k−1} − n_k·Δλ_k). One solve carries a load from one
//! end of a chain to the other, where one Gauss–Seidel sweep moves a correction about one
//! constraint along it (Deul, Kugelstadt, Weiler and Bender 2018 solve rods this way). The
//! system is the linearisation at the positions of the solve, so the solver runs it twice
//! per iteration, before and after the other constraints.
//!
//! A constraint of zero length or between two pinned particles is left alone (its row is
//! the identity with Δλ = 0), as the one-by-one projection skips it. Damped springs are not
//! taken into chains (they keep the one-by-one projection, which has their damping term).
//!
//! Layout: chains of equal length are solved [`LANES`] at a time, one per lane, with the
//! operations written once over [`Wide`] (the rest one by one through the same code with one
//! lane), so every lane gives the bits of the one-lane solve. Per group the particle indices,
//! rest lengths, compliances and multipliers are stored step by step (`k·lanes + lane`). A
//! group whose lanes are consecutive particles at every step (a cloth's columns, side by
//! side) loads and stores its positions as whole registers; the others gather them. The
//! chains of one direction (rows, ropes and strands; columns) share no particle, so their
//! groups run in parallel, in fixed tasks, with the same bits for any thread count.

use crate::model::Model;
use crate::parallel;
use crate::real::{Precision, Real, Vec3, Vector3};
use crate::simd::{Lanes, Simd, Wide};

use super::project::Shared;

/// Chains per lane group.
pub(crate) const LANES: usize = 8;

/// Lane groups per parallel task.
const TASK: usize = 2;

/// `lanes` chains of `m` constraints each.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Group {
    /// 1 or [`LANES`].
    lanes: usize,
    /// Constraints per chain.
    m: usize,
    /// Its particles: `particles[p..p + (m + 1)·lanes]`, step by step.
    p: usize,
    /// Its constraints: `k..k + m·lanes`, step by step.
    k: usize,
    /// Whether the lanes of every step are consecutive particles.
    consecutive: bool,
}

/// The chains of a model, by direction.
#[derive(Clone, Debug, Default)]
pub(crate) struct Chains<R: Real> {
    groups: Vec<Group>,
    /// `groups[dir[d]..dir[d + 1]]`: the groups of direction `d`.
    dir: Vec<usize>,
    particles: Vec<u32>,
    /// Per constraint: the spring, rest length ℓ, compliance α and multiplier λ.
    pub(crate) spring: Vec<u32>,
    /// Per constraint: its two particles (for the energy sums).
    ends: Vec<[u32; 2]>,
    rest: Vec<R>,
    alpha: Vec<R>,
    lambda: Vec<R>,
    /// Per constraint: n (3), the elimination's c′ and d′.
    scratch: Vec<R>,
    /// One more than the largest particle index of any chain (checked against the
    /// positions at every solve, in place of every index).
    bound: usize,
}

impl<R: Real> Chains<R> {
    /// The chains of `model`'s cloth rows and columns, ropes and hair strands, over the
    /// structural springs with a finite compliance `alpha[s]` and no damping; a chain is cut
    /// where a spring is not one of those. Chains of fewer than two constraints are left out.
    pub(crate) fn build(model: &Model<R>, alpha: &[f64]) -> Self {
        let sp = &model.springs;
        let take = |s: u32| alpha[s as usize].is_finite() && sp.damping[s as usize] == R::zero();
        let mut out = Chains {
            dir: vec![0],
            ..Default::default()
        };
        for dir in super::limits::chains(model) {
            // Each chain cut into the runs of springs it may take: (particles, springs).
            let mut runs: Vec<(&[u32], &[u32])> = Vec::new();
            for ch in &dir {
                let mut start = 0;
                for k in 0..=ch.springs.len() {
                    if k == ch.springs.len() || !take(ch.springs[k]) {
                        if k >= start + 2 {
                            runs.push((&ch.particles[start..=k], &ch.springs[start..k]));
                        }
                        start = k + 1;
                    }
                }
            }
            // Runs of one length LANES at a time, in order; the rest one by one.
            let mut by_len: Vec<usize> = (0..runs.len()).collect();
            by_len.sort_by_key(|&r| runs[r].1.len());
            let mut i = 0;
            while i < by_len.len() {
                let m = runs[by_len[i]].1.len();
                let mut j = i;
                while j < by_len.len() && runs[by_len[j]].1.len() == m {
                    j += 1;
                }
                let mut at = i;
                while at < j {
                    let lanes = if j - at >= LANES { LANES } else { 1 };
                    out.push(&runs, &by_len[at..at + lanes], m, sp, alpha);
                    at += lanes;
                }
                i = j;
            }
            out.dir.push(out.groups.len());
        }
        out.lambda = vec![R::zero(); out.spring.len()];
        out.scratch = vec![R::zero(); 5 * out.spring.len()];
        out.bound = out
            .particles
            .iter()
            .map(|&p| p as usize + 1)
            .max()
            .unwrap_or(0);
        out
    }

    fn push(
        &mut self,
        runs: &[(&[u32], &[u32])],
        which: &[usize],
        m: usize,
        sp: &crate::model::Springs<R>,
        alpha: &[f64],
    ) {
        let p = self.particles.len();
        for t in 0..=m {
            self.particles.extend(which.iter().map(|&r| runs[r].0[t]));
        }
        let consecutive = self.particles[p..].chunks(which.len()).all(|step| {
            step.iter()
                .enumerate()
                .all(|(l, &q)| q as usize == step[0] as usize + l)
        });
        self.groups.push(Group {
            lanes: which.len(),
            m,
            p,
            k: self.spring.len(),
            consecutive,
        });
        for k in 0..m {
            for &r in which {
                let s = runs[r].1[k];
                self.spring.push(s);
                self.ends.push([runs[r].0[k], runs[r].0[k + 1]]);
                self.rest.push(sp.rest_length[s as usize]);
                self.alpha.push(R::lit(alpha[s as usize]));
            }
        }
    }

    /// Number of constraints.
    pub(crate) fn len(&self) -> usize {
        self.spring.len()
    }

    /// Copies the rest lengths from the springs again (plasticity changes them).
    pub(crate) fn refresh_rest_lengths(&mut self, model: &Model<R>) {
        for (r, &s) in self.rest.iter_mut().zip(&self.spring) {
            *r = model.springs.rest_length[s as usize];
        }
    }

    /// ½·Σ C²/α over the constraints with α > 0, joules.
    pub(crate) fn potential(&self, x: &[Vec3<R>]) -> f64 {
        parallel::sum(self.len(), |k| {
            let alpha = self.alpha[k].as_f64();
            if alpha == 0.0 {
                return 0.0;
            }
            let [a, b] = self.ends[k];
            let l = (x[b as usize] - x[a as usize]).length().as_f64();
            let c = l - self.rest[k].as_f64();
            0.5 * c * c / alpha
        })
    }
}

/// What one solve needs besides the chains.
#[derive(Clone, Copy)]
pub(super) struct Solve<'a, R: Real> {
    /// Inverse masses, one per particle.
    pub(super) w: &'a [R],
    /// 1/h².
    pub(super) inv_h2: R,
    /// Whether λ starts at 0 (the first solve of a substep).
    pub(super) first: bool,
}

/// Solves every chain once, direction after direction; keeps λ.
pub(super) fn solve_all<R: Real>(ch: &mut Chains<R>, x: &mut [Vec3<R>], s: Solve<R>, par: bool) {
    assert_eq!(x.len(), s.w.len(), "one inverse mass per particle");
    assert!(ch.bound <= x.len(), "chain particles are particles");
    let xs = Shared(crate::integrators::flat_mut::<R>(x).as_mut_ptr());
    let lam = Shared(ch.lambda.as_mut_ptr());
    let scr = Shared(ch.scratch.as_mut_ptr());
    let ch = &*ch;
    for d in 0..ch.dir.len() - 1 {
        let groups = &ch.groups[ch.dir[d]..ch.dir[d + 1]];
        super::project::for_chunks_of(TASK, par, groups.len(), |start, end| {
            for g in &groups[start..end] {
                crate::simd::run(Job {
                    ch,
                    g: *g,
                    x: xs,
                    lambda: lam,
                    scratch: scr,
                    s,
                });
            }
        });
    }
}

/// One group's solve, compiled at the SIMD level in use.
struct Job<'a, R: Real> {
    ch: &'a Chains<R>,
    g: Group,
    x: Shared<R>,
    lambda: Shared<R>,
    scratch: Shared<R>,
    s: Solve<'a, R>,
}

impl<R: Real> crate::simd::Job for Job<'_, R> {
    type Out = ();
    #[inline(always)]
    fn run<S: Simd>(self, s: S) {
        // SAFETY: the group's particles are particles (checked in `solve_all`), its
        // constraint range is its own, and no other task touches its particles.
        unsafe {
            match R::PRECISION {
                Precision::F32 => self.solve::<f32, S::F32x8>(s.f32x8()),
                Precision::F64 => self.solve::<f64, S::F64>(s.f64()),
            }
        }
    }
}

impl<R: Real> Job<'_, R> {
    /// The solve in precision `T`, which is `R` (chosen by its precision), eight lanes at a
    /// time in `W` or one at a time.
    ///
    /// # Safety
    /// As [`solve_group`].
    #[inline(always)]
    unsafe fn solve<T: Real, W: Wide<R = T>>(&self, isa: W::Isa) {
        let (g, ch) = (self.g, self.ch);
        let (m, n) = (g.m, g.lanes);
        fn cast<R: Real, T: Real>(v: &[R]) -> &[T] {
            bytemuck::cast_slice(v)
        }
        let f = Flat {
            ps: &ch.particles[g.p..g.p + (m + 1) * n],
            rest: cast(&ch.rest[g.k..g.k + m * n]),
            alpha: cast(&ch.alpha[g.k..g.k + m * n]),
            w: cast(self.s.w).as_ptr(),
            x: self.x.get().cast::<T>(),
            // SAFETY: the group's constraints index λ (one each) and the scratch (five).
            lambda: unsafe { self.lambda.get().add(g.k).cast::<T>() },
            scratch: unsafe { self.scratch.get().add(5 * g.k).cast::<T>() },
            inv_h2: bytemuck::cast::<R, T>(self.s.inv_h2),
            first: self.s.first,
            m,
            consecutive: g.consecutive,
        };
        // SAFETY: the caller's contract.
        unsafe {
            if n == LANES {
                assert_eq!(W::LANES, LANES, "eight lanes");
                solve_group::<W>(isa, &f);
            } else {
                solve_group::<Lanes<T, 1>>((), &f);
            }
        }
    }
}

/// One group's solve in the precision of its wide type.
struct Flat<'a, T> {
    /// The group's particles, step by step.
    ps: &'a [u32],
    rest: &'a [T],
    alpha: &'a [T],
    /// Inverse masses and flat positions of every particle.
    w: *const T,
    x: *mut T,
    /// The group's multipliers (`m·lanes`) and scratch (`5·m·lanes`).
    lambda: *mut T,
    scratch: *mut T,
    inv_h2: T,
    first: bool,
    m: usize,
    consecutive: bool,
}

/// Particle `t` of every lane of a group: position and inverse mass.
///
/// # Safety
/// `f.ps[t·lanes..(t + 1)·lanes]` are particles of `f.x` (3 values each) and `f.w`.
#[inline(always)]
unsafe fn gather<W: Wide>(isa: W::Isa, f: &Flat<W::R>, t: usize) -> ([W; 3], W) {
    let n = W::LANES;
    // SAFETY: the function's contract.
    unsafe {
        let ps = f.ps.get_unchecked(t * n..(t + 1) * n);
        if f.consecutive {
            let p = ps[0] as usize;
            let x = std::slice::from_raw_parts(f.x.add(3 * p), 3 * n);
            let w = std::slice::from_raw_parts(f.w.add(p), n);
            (W::split3(W::load3(isa, x)), W::load(isa, w))
        } else {
            let c = |q: usize| W::from_fn(isa, |l| *f.x.add(3 * ps[l] as usize + q));
            (
                [c(0), c(1), c(2)],
                W::from_fn(isa, |l| *f.w.add(ps[l] as usize)),
            )
        }
    }
}

/// Writes `v` as the positions of particle `t` of every lane.
///
/// # Safety
/// As [`gather`], and no other task reads or writes those particles.
#[inline(always)]
unsafe fn scatter<W: Wide>(f: &Flat<W::R>, t: usize, v: [W; 3]) {
    let n = W::LANES;
    // SAFETY: the function's contract.
    unsafe {
        let ps = f.ps.get_unchecked(t * n..(t + 1) * n);
        if f.consecutive {
            let p = ps[0] as usize;
            W::store3(v, std::slice::from_raw_parts_mut(f.x.add(3 * p), 3 * n));
        } else {
            let mut buf = [W::R::lit(0.0); 3 * LANES];
            W::store3(v, &mut buf[..3 * n]);
            for (l, &p) in ps.iter().enumerate() {
                let p = p as usize;
                *f.x.add(3 * p) = buf[3 * l];
                *f.x.add(3 * p + 1) = buf[3 * l + 1];
                *f.x.add(3 * p + 2) = buf[3 * l + 2];
            }
        }
    }
}

/// Solves one group's chains, `W::LANES` at once.
///
/// # Safety
/// The group has `W::LANES` lanes; its particles index `f.x` (3 values each) and `f.w`;
/// `f.lambda` and `f.scratch` hold its `m·lanes` and `5·m·lanes` values; no other task
/// reads or writes its particles or constraints meanwhile.
#[inline(always)]
unsafe fn solve_group<W: Wide>(isa: W::Isa, f: &Flat<W::R>) {
    let n = W::LANES;
    let m = f.m;
    let splat = |r: f64| W::splat(isa, W::R::lit(r));
    let (zero, one, minus) = (splat(0.0), splat(1.0), splat(-1.0));
    let inv_h2 = W::splat(isa, f.inv_h2);
    let (rest, alpha) = (f.rest, f.alpha);
    let load = |s: &[W::R]| W::load(isa, s);
    // SAFETY (this block): the function's contract; scratch step k holds n_k (3 × lanes),
    // c′_k and d′_k, and λ step k its lanes.
    unsafe {
        let lam = std::slice::from_raw_parts_mut(f.lambda, m * n);
        let scr = std::slice::from_raw_parts_mut(f.scratch, 5 * m * n);
        let (mut xa, mut wa) = gather::<W>(isa, f, 0);
        let mut n_prev = [zero; 3];
        let (mut den_prev, mut d_prev) = (one, zero);
        // Forward: n_k, row k, and the elimination: c′_{k−1} = e_k/den_{k−1},
        // den_k = A_kk − e_k·c′_{k−1}, d′_k = (r_k − e_k·d′_{k−1})/den_k.
        for k in 0..m {
            let (xb, wb) = gather::<W>(isa, f, k + 1);
            let d = [xb[0] - xa[0], xb[1] - xa[1], xb[2] - xa[2]];
            let len2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
            let wsum = wa + wb;
            let (ok_len, ok_w) = (len2.gt(zero), wsum.gt(zero));
            // 1 where the constraint is solved, else 0.
            let valid = one.or_zero(ok_len).or_zero(ok_w);
            let len = len2.sqrt();
            let nk = [
                (d[0] / len).or_zero(ok_len).or_zero(ok_w),
                (d[1] / len).or_zero(ok_len).or_zero(ok_w),
                (d[2] / len).or_zero(ok_len).or_zero(ok_w),
            ];
            let at = load(&alpha[k * n..]) * inv_h2;
            let lam_k = if f.first { zero } else { load(&lam[k * n..]) };
            let rest_k = load(&rest[k * n..]);
            let rhs = ((len - rest_k) * minus - at * lam_k)
                .or_zero(ok_len)
                .or_zero(ok_w);
            let diag = (wsum + at) * valid + (one - valid);
            // e_k = A_{k−1,k} = −w_k·(n_{k−1}·n_k) (0 at k = 0, where n_{−1} = 0).
            let e = wa * (n_prev[0] * nk[0] + n_prev[1] * nk[1] + n_prev[2] * nk[2]) * minus;
            let cp = if k > 0 { e / den_prev } else { zero };
            if k > 0 {
                cp.store(&mut scr[(5 * (k - 1) + 3) * n..]);
            }
            let den = diag - e * cp;
            let dk = (rhs - e * d_prev) / den;
            let at_k = &mut scr[5 * k * n..];
            nk[0].store(&mut at_k[..n]);
            nk[1].store(&mut at_k[n..2 * n]);
            nk[2].store(&mut at_k[2 * n..3 * n]);
            dk.store(&mut at_k[4 * n..5 * n]);
            (den_prev, d_prev, n_prev) = (den, dk, nk);
            (xa, wa) = (xb, wb);
        }
        // Back: Δλ_k = d′_k − c′_k·Δλ_{k+1}, and particle k + 1 moved by
        // w_{k+1}·(n_k·Δλ_k − n_{k+1}·Δλ_{k+1}) once both are known.
        let mut dl_next = zero;
        let mut n_next = [zero; 3];
        for k in (0..m).rev() {
            let at_k = &scr[5 * k * n..5 * (k + 1) * n];
            let c = if k + 1 < m {
                load(&at_k[3 * n..4 * n])
            } else {
                zero
            };
            let dl = load(&at_k[4 * n..]) - c * dl_next;
            let nk = [
                load(&at_k[..n]),
                load(&at_k[n..2 * n]),
                load(&at_k[2 * n..3 * n]),
            ];
            let lp = &mut lam[k * n..(k + 1) * n];
            let total = if f.first { dl } else { load(lp) + dl };
            total.store(lp);
            let (xt, wt) = gather::<W>(isa, f, k + 1);
            let moved = [
                xt[0] + wt * (nk[0] * dl - n_next[0] * dl_next),
                xt[1] + wt * (nk[1] * dl - n_next[1] * dl_next),
                xt[2] + wt * (nk[2] * dl - n_next[2] * dl_next),
            ];
            scatter::<W>(f, k + 1, moved);
            (dl_next, n_next) = (dl, nk);
        }
        // Particle 0: w_0·(0 − n_0·Δλ_0).
        let (x0, w0) = gather::<W>(isa, f, 0);
        let moved = [
            x0[0] + w0 * (zero - n_next[0] * dl_next),
            x0[1] + w0 * (zero - n_next[1] * dl_next),
            x0[2] + w0 * (zero - n_next[2] * dl_next),
        ];
        scatter::<W>(f, 0, moved);
    }
}

#[cfg(test)]
#[path = "chains_tests.rs"]
mod tests;
