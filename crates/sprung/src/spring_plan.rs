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
//! Within a chunk, the internal springs are summed as *items*, in spring order. A
//! [`PlanItem::Segment`] is a run of consecutive springs joining particles `a + q` to
//! `b + q` (a grid's springs of one offset along a row, as the cloth and lattice builders
//! emit them): its ends are read and written as contiguous vectors, and it stores no index per
//! spring. Every other internal spring is in a [`PlanItem::Gather`]: consecutive springs whose
//! ends the plan keeps as indices within the chunk (u16), gathered one by one.

/// Particles per chunk.
pub const PLAN_CHUNK: usize = 8192;

/// The shortest run of springs with consecutive ends that the plan makes a segment.
pub const MIN_SEGMENT: usize = 8;

/// A piece of a chunk's internal springs, summed as a unit.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PlanItem {
    /// Springs `first..first + len`; spring `first + q` joins the chunk's particles `a + q`
    /// and `b + q`.
    Segment {
        /// First spring (model index).
        first: u32,
        /// Number of springs.
        len: u32,
        /// Its `a` end within the chunk.
        a: u16,
        /// Its `b` end within the chunk.
        b: u16,
        /// Whether every spring of it has the first one's stiffness and damping (bit for
        /// bit): the sum then reads those two once, and only the rest lengths per spring.
        uniform: bool,
    },
    /// Springs `first..first + len`, whose ends are the next `len` of
    /// [`SpringPlan::local_ends`].
    Gather {
        /// First spring (model index).
        first: u32,
        /// Number of springs.
        len: u32,
    },
}

/// Chunks and their springs, built from the spring end points.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SpringPlan {
    particles: usize,
    springs: usize,
    /// Items of chunk `c`: `items[item_start[c]..item_start[c + 1]]`.
    item_start: Vec<u32>,
    items: Vec<PlanItem>,
    /// The ends of every gathered spring, item after item, as particle indices within the
    /// chunk (each below the chunk's length): the spring sum reads these, not the model's.
    local: Vec<[u16; 2]>,
    /// Gathered springs of chunk `c`: `local[local_start[c]..local_start[c + 1]]`.
    local_start: Vec<u32>,
    /// Crossing springs, ascending.
    crossing: Vec<u32>,
    /// Crossing ends of chunk `c`: `cross[cross_start[c]..cross_start[c + 1]]`.
    cross_start: Vec<u32>,
    /// `[particle index within the chunk, crossing index << 1 | (1 if that end is b)]`,
    /// sorted by particle, then by crossing index.
    cross: Vec<[u32; 2]>,
}

/// Chunk items under construction.
#[derive(Default)]
struct ChunkItems {
    items: Vec<PlanItem>,
    local: Vec<[u16; 2]>,
    /// The open segment candidate: springs `first..first + len` joining `a + q`, `b + q`.
    open: Option<(u32, u32, u16, u16)>,
}

impl ChunkItems {
    /// Adds internal spring `s` joining `i` and `j`; `same[s]`: whether springs s and s + 1
    /// have the same parameters.
    fn push(&mut self, s: u32, i: u16, j: u16, same: &[bool]) {
        if let Some((first, len, a, b)) = &mut self.open {
            let q = *len;
            if *first + q == s
                && u32::from(*a) + q == u32::from(i)
                && u32::from(*b) + q == u32::from(j)
            {
                *len += 1;
                return;
            }
        }
        self.close(same);
        self.open = Some((s, 1, i, j));
    }

    /// Ends the open candidate: a segment if long enough, else gathered springs.
    fn close(&mut self, same: &[bool]) {
        let Some((first, len, a, b)) = self.open.take() else {
            return;
        };
        if len as usize >= MIN_SEGMENT {
            let r = first as usize..(first + len - 1) as usize;
            let uniform = same.get(r).is_some_and(|s| s.iter().all(|&q| q));
            self.items.push(PlanItem::Segment {
                first,
                len,
                a,
                b,
                uniform,
            });
            return;
        }
        for q in 0..len {
            let s = first + q;
            match self.items.last_mut() {
                Some(PlanItem::Gather { first, len }) if *first + *len == s => *len += 1,
                _ => self.items.push(PlanItem::Gather { first: s, len: 1 }),
            }
            self.local.push([a + q as u16, b + q as u16]);
        }
    }
}

impl SpringPlan {
    /// The plan of `particles` particles joined by springs `a[s]`–`b[s]` of stiffness
    /// `k[s]` and damping `kd[s]` (which say which segments are uniform).
    ///
    /// Every local end the plan keeps is below its chunk's length ([`SpringPlan::chunk_len`]):
    /// the spring sum reads particles by them unchecked, which this makes sound.
    ///
    /// # Panics
    /// If `a` and `b` differ in length, or a spring end is not below `particles`
    /// ([`Model::validate`](crate::Model::validate) reports both as errors first).
    #[must_use]
    pub fn build<R: bytemuck::Pod>(
        particles: usize,
        a: &[u32],
        b: &[u32],
        k: &[R],
        kd: &[R],
    ) -> Self {
        let chunks = particles.div_ceil(PLAN_CHUNK);
        const { assert!(PLAN_CHUNK <= 1 << 16, "local indices are u16") };
        // The invariant of the plan: with every end below `particles`, an end i of chunk
        // i / PLAN_CHUNK is, as i − chunk start, below that chunk's length.
        assert_eq!(a.len(), b.len(), "spring ends: as many a as b");
        if let Some(s) =
            (0..a.len()).find(|&s| a[s] as usize >= particles || b[s] as usize >= particles)
        {
            panic!(
                "spring {s} joins particles {} and {}, but there are {particles}",
                a[s], b[s]
            );
        }
        fn bits<R: bytemuck::Pod>(p: &R) -> &[u8] {
            bytemuck::bytes_of(p)
        }
        let known = k.len() == a.len() && kd.len() == a.len();
        let same: Vec<bool> = (0..a.len().saturating_sub(1))
            .map(|s| known && bits(&k[s]) == bits(&k[s + 1]) && bits(&kd[s]) == bits(&kd[s + 1]))
            .collect();
        let mut per: Vec<ChunkItems> = (0..chunks).map(|_| ChunkItems::default()).collect();
        let mut cross: Vec<Vec<[u32; 2]>> = vec![Vec::new(); chunks];
        let mut crossing = Vec::new();
        for (s, (&i, &j)) in a.iter().zip(b).enumerate() {
            let (ci, cj) = (i as usize / PLAN_CHUNK, j as usize / PLAN_CHUNK);
            let s = s as u32;
            if ci == cj {
                let base = (ci * PLAN_CHUNK) as u32;
                per[ci].push(s, (i - base) as u16, (j - base) as u16, &same);
            } else {
                let k = crossing.len() as u32;
                crossing.push(s);
                cross[ci].push([i % PLAN_CHUNK as u32, k << 1]);
                cross[cj].push([j % PLAN_CHUNK as u32, (k << 1) | 1]);
            }
        }
        let mut item_start = Vec::with_capacity(chunks + 1);
        let mut local_start = Vec::with_capacity(chunks + 1);
        let (mut items, mut local) = (Vec::new(), Vec::new());
        item_start.push(0u32);
        local_start.push(0u32);
        for mut c in per {
            c.close(&same);
            items.extend_from_slice(&c.items);
            local.extend_from_slice(&c.local);
            item_start.push(items.len() as u32);
            local_start.push(local.len() as u32);
        }
        let mut cross_start = Vec::with_capacity(chunks + 1);
        let mut cross_all = Vec::with_capacity(cross.iter().map(Vec::len).sum());
        cross_start.push(0u32);
        for mut l in cross {
            l.sort_unstable();
            cross_all.extend_from_slice(&l);
            cross_start.push(cross_all.len() as u32);
        }
        Self {
            particles,
            springs: a.len(),
            item_start,
            items,
            local,
            local_start,
            crossing,
            cross_start,
            cross: cross_all,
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
        self.item_start.len().saturating_sub(1)
    }

    /// The internal springs of chunk `c`, as items in spring order.
    #[must_use]
    pub fn items(&self, c: usize) -> &[PlanItem] {
        &self.items[self.item_start[c] as usize..self.item_start[c + 1] as usize]
    }

    /// The ends of chunk `c`'s gathered springs within the chunk, in the order of its
    /// [`PlanItem::Gather`] items.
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

    /// Number of internal springs summed as segments.
    #[must_use]
    pub fn segment_springs(&self) -> usize {
        self.items
            .iter()
            .map(|it| match *it {
                PlanItem::Segment { len, .. } => len as usize,
                PlanItem::Gather { .. } => 0,
            })
            .sum()
    }

    /// Bytes this plan holds.
    #[must_use]
    pub fn bytes(&self) -> usize {
        4 * (self.item_start.len()
            + self.crossing.len()
            + self.cross_start.len()
            + self.local.len()
            + self.local_start.len())
            + 8 * self.cross.len()
            + std::mem::size_of::<PlanItem>() * self.items.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every spring is summed once per end: by its chunk's items, or as a crossing spring.
    fn check_cover(plan: &SpringPlan, a: &[u32], b: &[u32]) {
        let mut seen = vec![0u32; a.len()];
        for c in 0..plan.chunks() {
            let base = c * PLAN_CHUNK;
            let mut local = plan.local_ends(c).iter();
            let mut next = None;
            for it in plan.items(c) {
                let (first, len) = match *it {
                    PlanItem::Segment {
                        first,
                        len,
                        a: i,
                        b: j,
                        ..
                    } => {
                        assert!(len as usize >= MIN_SEGMENT);
                        for q in 0..len as usize {
                            let s = first as usize + q;
                            assert_eq!(base + i as usize + q, a[s] as usize);
                            assert_eq!(base + j as usize + q, b[s] as usize);
                            assert!(i as usize + q < plan.chunk_len(c));
                            assert!(j as usize + q < plan.chunk_len(c));
                        }
                        (first, len)
                    }
                    PlanItem::Gather { first, len } => {
                        for s in first as usize..(first + len) as usize {
                            let [i, j] = *local.next().expect("one local pair per gathered spring");
                            assert_eq!(base + i as usize, a[s] as usize);
                            assert_eq!(base + j as usize, b[s] as usize);
                        }
                        (first, len)
                    }
                };
                assert!(next.is_none_or(|n| first >= n), "items in spring order");
                next = Some(first + len);
                for s in first..first + len {
                    seen[s as usize] += 2;
                }
            }
            assert!(local.next().is_none());
            let ends = plan.crossing_ends(c);
            assert!(ends.windows(2).all(|w| w[0] < w[1]), "sorted");
            for &[p, e] in ends {
                let s = plan.crossing()[(e >> 1) as usize] as usize;
                let end = if e & 1 == 0 { a[s] } else { b[s] };
                assert_eq!(end as usize, base + p as usize);
                seen[s] += 1;
            }
        }
        assert!(
            seen.iter().all(|&k| k == 2),
            "each spring has both ends summed once"
        );
    }

    #[test]
    fn every_spring_is_internal_to_one_chunk_or_crossing_with_two_ends() {
        // A chain across three chunks, plus springs in reverse order and a long one.
        let n = 2 * PLAN_CHUNK + 100;
        let mut a: Vec<u32> = (0..n as u32 - 1).collect();
        let mut b: Vec<u32> = (1..n as u32).collect();
        a.extend([5, n as u32 - 1, 7]);
        b.extend([3, 0, 7 + PLAN_CHUNK as u32]);
        let plan = SpringPlan::build::<f32>(n, &a, &b, &[], &[]);
        assert_eq!(plan.chunks(), 3);
        check_cover(&plan, &a, &b);
        // The chain inside chunk 0 is one segment, then spring 5–3 is gathered.
        assert_eq!(
            plan.items(0),
            &[
                PlanItem::Segment {
                    first: 0,
                    len: PLAN_CHUNK as u32 - 1,
                    a: 0,
                    b: 1,
                    uniform: false
                },
                PlanItem::Gather {
                    first: n as u32 - 1,
                    len: 1
                }
            ]
        );
        assert_eq!(plan.crossing().len(), 2 + 2);
    }

    #[test]
    fn short_runs_and_scattered_springs_are_gathered() {
        // Springs by particle, as a mesh reader emits them: no run of consecutive ends.
        let n = 300u32;
        let (mut a, mut b) = (Vec::new(), Vec::new());
        for i in 0..n - 20 {
            for o in [1, 7, 19] {
                a.push(i);
                b.push(i + o);
            }
        }
        // A run of 7 consecutive ends (one short of a segment), then one of 8.
        for q in 0..7 {
            a.push(q);
            b.push(100 + q);
        }
        for q in 0..8 {
            a.push(q);
            b.push(200 + q);
        }
        let k = vec![1.0f32; a.len()];
        let plan = SpringPlan::build(n as usize, &a, &b, &k, &k);
        check_cover(&plan, &a, &b);
        let m = 3 * (n as usize - 20);
        assert_eq!(
            plan.items(0),
            &[
                PlanItem::Gather {
                    first: 0,
                    len: m as u32 + 7
                },
                PlanItem::Segment {
                    first: m as u32 + 7,
                    len: 8,
                    a: 0,
                    b: 200,
                    uniform: true
                }
            ]
        );
        assert_eq!(plan.segment_springs(), 8);
    }
}
