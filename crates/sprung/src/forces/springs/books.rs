//! The springs' energy books, summed inside the force pass: the potential ½k(|d| − ℓ)² and
//! the damping power k_D·(d̂·(v_b − v_a))² (physics.md §7) of every spring whose force is
//! computed, from the same stretch and separation speed as the force.
//!
//! Inside a run of springs (a segment's batch of at most 256, a run of crossing springs),
//! each block width sums its blocks' energies in registers, lane by lane, and books them
//! once into eight lanes (a 16-lane register folds into them), which are added, in lane order,
//! into f64 totals at the end of the run. Runs, and the chunks and tasks that hold them, are
//! fixed by the plan, and their totals are added in plan order: the bits do not depend on the
//! thread count. Levels whose blocks are eight wide (portable, AVX2; f64 at every level) give
//! the same bits; AVX-512 in f32 sums sixteen at a time, in another order, so its last bits
//! may differ (its forces never do).

use crate::real::Real;
use crate::simd::Wide;

/// Energy of a set of springs at one state.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SpringEnergy {
    /// Σ ½k(|d| − ℓ)², joules.
    pub potential: f64,
    /// Σ k_D·(d̂·(v_b − v_a))², the power the spring damping removes, watts (>= 0).
    pub dissipation: f64,
}

impl SpringEnergy {
    /// Both sums, `self` then `o`.
    #[must_use]
    pub fn plus(self, o: SpringEnergy) -> SpringEnergy {
        SpringEnergy {
            potential: self.potential + o.potential,
            dissipation: self.dissipation + o.dissipation,
        }
    }
}

/// Where a pass puts each spring's energy: nowhere ([`NoBooks`]) or into sums
/// ([`EnergyLanes`]). A type rather than a flag, so that a pass without books compiles to
/// the force alone.
pub(crate) trait Books<R: Real>: Default {
    /// Whether anything is booked.
    const ON: bool;
    /// Books lanes of springs from `q` on in a run: lane l holds the doubled potential
    /// k(|d| − ℓ)² and the damping power of spring q + l, or of several springs of the run
    /// summed. `q` is a multiple of 8 when `W::LANES` is.
    fn add<W: Wide<R = R>>(&mut self, q: usize, potential: W, dissipation: W);
    /// Adds the lanes into the totals (the end of a run).
    fn flush(&mut self);
    /// Adds the totals of a run booked apart (in another precision's lanes).
    fn add_total(&mut self, e: SpringEnergy);
    /// Flushes and returns the totals (zero without books).
    fn finish(self) -> SpringEnergy;
}

/// No books: the force alone.
#[derive(Default)]
pub(crate) struct NoBooks;

impl<R: Real> Books<R> for NoBooks {
    const ON: bool = false;
    #[inline(always)]
    fn add<W: Wide<R = R>>(&mut self, _q: usize, _p: W, _d: W) {}
    #[inline(always)]
    fn flush(&mut self) {}
    #[inline(always)]
    fn add_total(&mut self, _e: SpringEnergy) {}
    #[inline(always)]
    fn finish(self) -> SpringEnergy {
        SpringEnergy::default()
    }
}

/// Logical lanes of [`EnergyLanes`].
const LOGICAL: usize = 8;

/// Sums in eight logical lanes, then f64 totals (see the module's documentation).
pub(crate) struct EnergyLanes<R: Real> {
    potential: [R; LOGICAL],
    dissipation: [R; LOGICAL],
    /// What has been flushed.
    total: SpringEnergy,
}

impl<R: Real> Default for EnergyLanes<R> {
    fn default() -> Self {
        Self {
            potential: [R::zero(); LOGICAL],
            dissipation: [R::zero(); LOGICAL],
            total: SpringEnergy::default(),
        }
    }
}

impl<R: Real> Books<R> for EnergyLanes<R> {
    const ON: bool = true;
    #[inline(always)]
    // `a = a + b`: `Real` promises the binary operators, not the assigning ones.
    #[allow(clippy::assign_op_pattern)]
    fn add<W: Wide<R = R>>(&mut self, q: usize, potential: W, dissipation: W) {
        const { assert!(W::LANES <= 16, "at most 16 lanes") };
        let (mut p, mut d) = ([R::zero(); 16], [R::zero(); 16]);
        potential.store(&mut p);
        dissipation.store(&mut d);
        if W::LANES.is_multiple_of(LOGICAL) {
            debug_assert!(q.is_multiple_of(LOGICAL));
            for g in 0..W::LANES / LOGICAL {
                for j in 0..LOGICAL {
                    self.potential[j] = self.potential[j] + p[LOGICAL * g + j];
                    self.dissipation[j] = self.dissipation[j] + d[LOGICAL * g + j];
                }
            }
        } else {
            for l in 0..W::LANES {
                let j = (q + l) % LOGICAL;
                self.potential[j] = self.potential[j] + p[l];
                self.dissipation[j] = self.dissipation[j] + d[l];
            }
        }
    }
    #[inline(always)]
    fn flush(&mut self) {
        for j in 0..LOGICAL {
            // The lanes hold k(|d| − ℓ)²: halved here, exactly.
            self.total.potential += 0.5 * self.potential[j].as_f64();
            self.total.dissipation += self.dissipation[j].as_f64();
        }
        self.potential = [R::zero(); LOGICAL];
        self.dissipation = [R::zero(); LOGICAL];
    }
    #[inline(always)]
    fn add_total(&mut self, e: SpringEnergy) {
        self.flush();
        self.total = self.total.plus(e);
    }
    #[inline(always)]
    fn finish(mut self) -> SpringEnergy {
        self.flush();
        self.total
    }
}
