//! Distance constraints grouped by colour: no two constraints of a colour share a particle,
//! so a colour's constraints can be projected at once, in any order, with the same bits.
//!
//! The colouring is greedy in spring order over runs: a run is a spring and the springs
//! after it whose ends are each one particle further on (a cloth row's shear or bending
//! springs), of one compliance and damping, as long as its first ends and its second ends
//! are two disjoint ranges of particles; it takes the smallest colour free at all of its
//! particles (where that would pass greedy's bound of 2·Δ − 1 colours, its springs are
//! coloured one by one). A colour then holds whole runs, which the projection loads and
//! stores as whole registers. It depends on the springs alone: the same model always gets
//! the same colours. Within a colour the constraints are grouped by their compliance and damping
//! (spring order within a group), so that a group streams only its ends and rest lengths
//! and its projection has no per-constraint branch on the kind of constraint; since the
//! constraints of a colour are independent, the grouping changes no result.

use crate::model::Springs;
use crate::real::Real;

/// A run of constraints of one colour with one compliance and one damping.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Group<R: Real> {
    /// Its constraints: `start..end`.
    pub(crate) start: usize,
    /// One past its last constraint.
    pub(crate) end: usize,
    /// Compliance α, metres per newton (0: inextensible).
    pub(crate) alpha: R,
    /// Damping β (the springs' k_D, N·s/m).
    pub(crate) beta: R,
}

/// Distance constraints |x_a − x_b| = ℓ, sorted by colour, then by compliance and damping.
#[derive(Clone, Debug, Default)]
pub(crate) struct Coloured<R: Real> {
    /// The two particles of each constraint.
    pub(crate) ends: Vec<[u32; 2]>,
    /// Rest length ℓ, metres.
    pub(crate) rest: Vec<R>,
    /// The spring each constraint comes from.
    pub(crate) spring: Vec<u32>,
    /// The groups, colour after colour.
    pub(crate) groups: Vec<Group<R>>,
    /// Colour `c` is `groups[colour[c]..colour[c + 1]]`, constraints
    /// `groups[colour[c]].start..groups[colour[c + 1] - 1].end`.
    pub(crate) colour: Vec<usize>,
    /// The Lagrange multiplier of each constraint in the current substep.
    pub(crate) lambda: Vec<R>,
    /// Every constraint and its compliance colour by colour in spring order: the order the
    /// energy sums follow (as they did before the constraints were grouped).
    pub(crate) listed: Vec<(u32, R)>,
}

impl<R: Real> Coloured<R> {
    /// Constraints from the springs of `n` particles, with compliance `alpha[s]` for spring
    /// `s` (a spring with infinite compliance, such as one of stiffness 0, is no constraint).
    pub(crate) fn build(n: usize, sp: &Springs<R>, alpha: &[f64]) -> Self {
        let m = sp.len();
        let keep = |s: usize| alpha[s].is_finite() && sp.a[s] != sp.b[s];
        let mut degree = vec![0u32; n];
        for s in (0..m).filter(|&s| keep(s)) {
            degree[sp.a[s] as usize] += 1;
            degree[sp.b[s] as usize] += 1;
        }
        // Greedy edge colouring needs at most 2·Δ − 1 colours.
        let max_degree = degree.iter().copied().max().unwrap_or(0) as usize;
        let limit = (2 * max_degree).saturating_sub(1).max(1);
        let words = limit.div_ceil(64);
        let mut used = vec![0u64; n * words];
        let mut by_colour: Vec<Vec<u32>> = Vec::new();
        let kept: Vec<u32> = (0..m).filter(|&s| keep(s)).map(|s| s as u32).collect();
        let key = |s: u32| {
            let s = s as usize;
            (
                R::lit(alpha[s]).as_f64().to_bits(),
                sp.damping[s].as_f64().to_bits(),
            )
        };
        let mut u = 0;
        while u < kept.len() {
            // A run: the springs after `kept[u]` whose ends are each one particle on, of one
            // compliance and damping, while the a-ends and b-ends stay two disjoint ranges.
            let (a0, b0) = (sp.a[kept[u] as usize], sp.b[kept[u] as usize]);
            let mut len = 1;
            while u + len < kept.len() && (len as u32) < a0.abs_diff(b0) {
                let s = kept[u + len];
                if (sp.a[s as usize], sp.b[s as usize]) != (a0 + len as u32, b0 + len as u32)
                    || key(s) != key(kept[u])
                {
                    break;
                }
                len += 1;
            }
            let run = &kept[u..u + len];
            // The smallest colour free at every particle of the run; one spring at a time
            // where the run would need more than greedy's bound.
            let free = |used: &[u64], run: &[u32]| {
                (0..words).find_map(|k| {
                    let taken = run.iter().fold(0, |acc, &s| {
                        let (a, b) = (sp.a[s as usize] as usize, sp.b[s as usize] as usize);
                        acc | used[a * words + k] | used[b * words + k]
                    });
                    let c = k * 64 + (!taken).trailing_zeros() as usize;
                    (taken != u64::MAX && c < limit).then_some(c)
                })
            };
            let one_by_one: Vec<&[u32]>;
            let parts: &[&[u32]] = match free(&used, run) {
                Some(_) => std::slice::from_ref(&run),
                None => {
                    one_by_one = run.chunks(1).collect();
                    &one_by_one
                }
            };
            for part in parts {
                let c = free(&used, part).expect("2·Δ − 1 colours suffice for one spring");
                for &s in *part {
                    let (a, b) = (sp.a[s as usize] as usize, sp.b[s as usize] as usize);
                    used[a * words + c / 64] |= 1 << (c % 64);
                    used[b * words + c / 64] |= 1 << (c % 64);
                }
                if by_colour.len() <= c {
                    by_colour.resize(c + 1, Vec::new());
                }
                by_colour[c].extend_from_slice(part);
            }
            u += len;
        }
        let alpha_r = |s: u32| R::lit(alpha[s as usize]);
        let beta = |s: u32| sp.damping[s as usize];
        let mut out = Self {
            colour: vec![0],
            ..Self::default()
        };
        for mut springs in by_colour {
            // Spring order within a group (runs are coloured in spring order, so a colour
            // holds its springs in spring order already).
            springs.sort_by_key(|&s| key(s));
            for (i, &s) in springs.iter().enumerate() {
                let k = out.spring.len();
                if i == 0 || key(springs[i - 1]) != key(s) {
                    out.groups.push(Group {
                        start: k,
                        end: k,
                        alpha: alpha_r(s),
                        beta: beta(s),
                    });
                }
                out.groups.last_mut().expect("pushed").end = k + 1;
                out.ends.push([sp.a[s as usize], sp.b[s as usize]]);
                out.rest.push(sp.rest_length[s as usize]);
                out.spring.push(s);
            }
            let first = out.colour[out.colour.len() - 1];
            out.colour.push(out.groups.len());
            let mut listed: Vec<(u32, u32, R)> = out.groups[first..]
                .iter()
                .flat_map(|g| (g.start..g.end).map(move |k| (k, g.alpha)))
                .map(|(k, a)| (out.spring[k], k as u32, a))
                .collect();
            listed.sort_unstable_by_key(|&(s, _, _)| s);
            out.listed
                .extend(listed.into_iter().map(|(_, k, a)| (k, a)));
        }
        out.lambda = vec![R::zero(); out.spring.len()];
        out
    }

    /// Number of constraints.
    pub(crate) fn len(&self) -> usize {
        self.ends.len()
    }

    /// Number of colours.
    pub(crate) fn colours(&self) -> usize {
        self.colour.len() - 1
    }

    /// The constraints of colour `c`.
    pub(crate) fn colour_range(&self, c: usize) -> std::ops::Range<usize> {
        let g = &self.groups[self.colour[c]..self.colour[c + 1]];
        g.first().map_or(0, |g| g.start)..g.last().map_or(0, |g| g.end)
    }

    /// The groups of colour `c`.
    pub(crate) fn colour_groups(&self, c: usize) -> &[Group<R>] {
        &self.groups[self.colour[c]..self.colour[c + 1]]
    }

    /// Copies the rest lengths from the springs again (plasticity changes them).
    pub(crate) fn refresh_rest_lengths(&mut self, sp: &Springs<R>) {
        for (r, &s) in self.rest.iter_mut().zip(&self.spring) {
            *r = sp.rest_length[s as usize];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::builder::{ClothDesc, ModelBuilder};
    use crate::model::SpringParams;

    #[test]
    fn no_colour_has_two_constraints_on_one_particle_and_order_is_kept() {
        let mut b = ModelBuilder::new();
        let p = SpringParams::new(100.0, 0.0);
        b.cloth(&ClothDesc {
            name: "c".into(),
            origin: [0.0; 3],
            u: [1.0, 0.0, 0.0],
            v: [0.0, 0.0, 1.0],
            width: 9,
            height: 7,
            spacing: 0.1,
            particle_mass: 1.0,
            radius: 0.0,
            structural: p,
            shear: Some(p),
            bending: Some(p),
            pins: vec![],
        })
        .unwrap();
        let (model, _) = b.finalize::<f64>().unwrap();
        let sp = &model.springs;
        // One compliance per family, so that each colour has up to three groups.
        let alpha: Vec<f64> = sp
            .family
            .iter()
            .map(|f| match f {
                crate::model::SpringFamily::Structural => 0.0,
                crate::model::SpringFamily::Shear => 0.001,
                _ => 0.01,
            })
            .collect();
        let c = Coloured::build(model.particle_count(), sp, &alpha);
        assert_eq!(c.len(), sp.len());
        for k in 0..c.colours() {
            let range = c.colour_range(k);
            let mut seen = vec![false; model.particle_count()];
            for i in range.clone() {
                for p in c.ends[i] {
                    assert!(!seen[p as usize], "colour {k} has particle {p} twice");
                    seen[p as usize] = true;
                }
            }
            for g in c.colour_groups(k) {
                assert!(c.spring[g.start..g.end].windows(2).all(|w| w[0] < w[1]));
                for i in g.start..g.end {
                    let s = c.spring[i] as usize;
                    assert_eq!((g.alpha, g.beta), (alpha[s], sp.damping[s]));
                }
            }
        }
        // Three families of distinct compliance: at most three groups per colour.
        assert!(c.groups.len() <= 3 * c.colours());
        // Each particle has at most 12 constraints; greedy needs at most 23 colours.
        assert!(c.colours() <= 23, "{} colours", c.colours());
        // The same springs give the same colouring.
        let again = Coloured::build(model.particle_count(), sp, &alpha);
        assert_eq!(again.spring, c.spring);
        assert_eq!(again.colour, c.colour);
        // Runs: each row's eight springs of one family and one offset between the ends
        // (shear either way, bending along the row's neighbours two rows on, structural
        // across) are consecutive constraints of one colour.
        let w = 9u32;
        let mut runs = 0;
        for (j, (da, db)) in (0..6).flat_map(|j| [(0, w + 1), (1, w), (0, w)].map(|o| (j, o))) {
            let (a0, b0) = (j * w + da, j * w + db);
            let at: Vec<usize> = (0..8)
                .map(|l| {
                    c.ends
                        .iter()
                        .position(|&e| e == [a0 + l, b0 + l])
                        .expect("a spring of the row")
                })
                .collect();
            assert!(
                at.windows(2).all(|p| p[1] == p[0] + 1),
                "row {j}, ends {a0}-{b0}: {at:?}"
            );
            runs += 1;
        }
        assert_eq!(runs, 18);
    }
}
