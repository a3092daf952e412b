//! The order in which springs are summed: fixed chunks of particles, each owning the springs
//! whose two ends it holds.
//!
//! Particles are cut into chunks of [`PLAN_CHUNK`] consecutive indices (a constant, so the
//! cut does not depend on the thread count). A spring with both ends in one chunk is
//! *internal* to it: the task that owns the chunk computes its force once and adds it to both
//! ends, with no other task touching those particles. A spring whose ends lie in two chunks
//! is *crossing*: its force is computed once into a small scratch array before the chunks
//! run, and each chunk then adds it to its own end. Every particle's sum is therefore taken
//! in one fixed order (its chunk's internal springs in index order, then its crossing
//! springs in index order) on one thread: the bits never depend on the thread count, and no
//! atomics or per-spring scratch for internal springs are needed.
//!
//! Builders emit springs in particle order, so a chunk's internal springs are a few long
//! runs of consecutive indices: the plan stores runs, not one index per spring. For a grid
//! cloth, only the springs across a chunk boundary (a few rows' worth) are crossing.

/// Particles per chunk.
pub const PLAN_CHUNK: usize = 8192;

/// Chunks and their springs, built from the spring end points.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SpringPlan {
    particles: usize,
    springs: usize,
    /// Runs of chunk `c`: `runs[run_start[c]..run_start[c + 1]]`.
    run_start: Vec<u32>,
    /// `[first, end)` spring indices, every spring internal to the chunk.
    runs: Vec<[u32; 2]>,
    /// The ends of every internal spring, run after run, as particle indices within the
    /// chunk (each below the chunk's length): the spring sum reads these, not the model's.
    local: Vec<[u16; 2]>,
    /// Internal springs of chunk `c`: `local[local_start[c]..local_start[c + 1]]`.
    local_start: Vec<u32>,
    /// Crossing springs, ascending.
    crossing: Vec<u32>,
    /// Crossing ends of chunk `c`: `cross[cross_start[c]..cross_start[c + 1]]`.
    cross_start: Vec<u32>,
    /// `[particle index within the chunk, crossing index << 1 | (1 if that end is b)]`,
    /// sorted by particle, then by crossing index.
    cross: Vec<[u32; 2]>,
}

impl SpringPlan {
    /// The plan of `particles` particles joined by springs `a[s]`–`b[s]`.
    #[must_use]
    pub fn build(particles: usize, a: &[u32], b: &[u32]) -> Self {
        let chunks = particles.div_ceil(PLAN_CHUNK);
        const { assert!(PLAN_CHUNK <= 1 << 16, "local indices are u16") };
        let mut runs: Vec<Vec<[u32; 2]>> = vec![Vec::new(); chunks];
        let mut local: Vec<Vec<[u16; 2]>> = vec![Vec::new(); chunks];
        let mut cross: Vec<Vec<[u32; 2]>> = vec![Vec::new(); chunks];
        let mut crossing = Vec::new();
        for (s, (&i, &j)) in a.iter().zip(b).enumerate() {
            let (ci, cj) = (i as usize / PLAN_CHUNK, j as usize / PLAN_CHUNK);
            let s = s as u32;
            if ci == cj {
                let list = &mut runs[ci];
                match list.last_mut() {
                    Some(r) if r[1] == s => r[1] = s + 1,
                    _ => list.push([s, s + 1]),
                }
                let base = (ci * PLAN_CHUNK) as u32;
                local[ci].push([(i - base) as u16, (j - base) as u16]);
            } else {
                let k = crossing.len() as u32;
                crossing.push(s);
                cross[ci].push([i % PLAN_CHUNK as u32, k << 1]);
                cross[cj].push([j % PLAN_CHUNK as u32, (k << 1) | 1]);
            }
        }
        let flatten = |lists: Vec<Vec<[u32; 2]>>, sort: bool| {
            let mut start = Vec::with_capacity(lists.len() + 1);
            let mut all = Vec::with_capacity(lists.iter().map(Vec::len).sum());
            start.push(0u32);
            for mut l in lists {
                if sort {
                    l.sort_unstable();
                }
                all.extend_from_slice(&l);
                start.push(all.len() as u32);
            }
            (start, all)
        };
        let (run_start, runs) = flatten(runs, false);
        let mut local_start = Vec::with_capacity(chunks + 1);
        local_start.push(0u32);
        let mut local_all = Vec::with_capacity(local.iter().map(Vec::len).sum());
        for l in local {
            local_all.extend_from_slice(&l);
            local_start.push(local_all.len() as u32);
        }
        let (cross_start, cross) = flatten(cross, true);
        Self {
            particles,
            springs: a.len(),
            run_start,
            runs,
            local: local_all,
            local_start,
            crossing,
            cross_start,
            cross,
        }
    }

    /// Whether the plan was built for this many particles and springs.
    #[must_use]
    pub fn fits(&self, particles: usize, springs: usize) -> bool {
        self.particles == particles && self.springs == springs
    }

    /// Number of chunks.
    #[must_use]
    pub fn chunks(&self) -> usize {
        self.run_start.len().saturating_sub(1)
    }

    /// The internal springs of chunk `c`, as `[first, end)` runs.
    #[must_use]
    pub fn runs(&self, c: usize) -> &[[u32; 2]] {
        &self.runs[self.run_start[c] as usize..self.run_start[c + 1] as usize]
    }

    /// The ends of chunk `c`'s internal springs within the chunk, in the order of
    /// [`runs`](Self::runs).
    #[must_use]
    pub fn local_ends(&self, c: usize) -> &[[u16; 2]] {
        &self.local[self.local_start[c] as usize..self.local_start[c + 1] as usize]
    }

    /// Number of particles in chunk `c`.
    #[must_use]
    pub fn chunk_len(&self, c: usize) -> usize {
        (self.particles - c * PLAN_CHUNK).min(PLAN_CHUNK)
    }

    /// The crossing springs, ascending.
    #[must_use]
    pub fn crossing(&self) -> &[u32] {
        &self.crossing
    }

    /// The crossing ends held by chunk `c`: `[local particle, crossing index << 1 | is_b]`.
    #[must_use]
    pub fn crossing_ends(&self, c: usize) -> &[[u32; 2]] {
        &self.cross[self.cross_start[c] as usize..self.cross_start[c + 1] as usize]
    }

    /// Bytes this plan holds.
    #[must_use]
    pub fn bytes(&self) -> usize {
        4 * (self.run_start.len()
            + self.crossing.len()
            + self.cross_start.len()
            + self.local.len()
            + self.local_start.len())
            + 8 * (self.runs.len() + self.cross.len())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_spring_is_internal_to_one_chunk_or_crossing_with_two_ends() {
        // A chain across three chunks, plus springs in reverse order and a long one.
        let n = 2 * PLAN_CHUNK + 100;
        let mut a: Vec<u32> = (0..n as u32 - 1).collect();
        let mut b: Vec<u32> = (1..n as u32).collect();
        a.extend([5, n as u32 - 1, 7]);
        b.extend([3, 0, 7 + PLAN_CHUNK as u32]);
        let plan = SpringPlan::build(n, &a, &b);
        assert_eq!(plan.chunks(), 3);
        let mut seen = vec![0u32; a.len()];
        for c in 0..plan.chunks() {
            let mut local = plan.local_ends(c).iter();
            for r in plan.runs(c) {
                for s in r[0]..r[1] {
                    let s = s as usize;
                    let [i, j] = *local.next().expect("one local pair per internal spring");
                    assert_eq!(c * PLAN_CHUNK + i as usize, a[s] as usize);
                    assert_eq!(c * PLAN_CHUNK + j as usize, b[s] as usize);
                    assert!((i as usize) < plan.chunk_len(c) && (j as usize) < plan.chunk_len(c));
                    seen[s] += 2;
                }
            }
            assert!(local.next().is_none());
            let ends = plan.crossing_ends(c);
            assert!(ends.windows(2).all(|w| w[0] < w[1]), "sorted");
            for &[p, e] in ends {
                let s = plan.crossing()[(e >> 1) as usize] as usize;
                let end = if e & 1 == 0 { a[s] } else { b[s] };
                assert_eq!(end as usize, c * PLAN_CHUNK + p as usize);
                seen[s] += 1;
            }
        }
        assert!(
            seen.iter().all(|&k| k == 2),
            "each spring has both ends summed once"
        );
        // The chain inside a chunk is one run: chunk 0 holds springs 0..PLAN_CHUNK-1 and 5–3.
        assert_eq!(plan.runs(0).len(), 2);
        assert_eq!(plan.crossing().len(), 2 + 2);
    }
}
