//! Distance constraints grouped by colour: no two constraints of a colour share a particle,
//! so a colour's constraints can be projected at once, in any order, with the same bits.
//!
//! The colouring is greedy in spring order (each spring takes the smallest colour neither of
//! its ends has yet), so it depends on the springs alone: the same model always gets the same
//! colours. Within a colour the constraints are grouped by their compliance and damping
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
        let words = (2 * max_degree).div_ceil(64).max(1);
        let mut used = vec![0u64; n * words];
        let mut by_colour: Vec<Vec<u32>> = Vec::new();
        for s in (0..m).filter(|&s| keep(s)) {
            let (a, b) = (sp.a[s] as usize * words, sp.b[s] as usize * words);
            let c = (0..words)
                .find_map(|k| {
                    let free = !(used[a + k] | used[b + k]);
                    (free != 0).then_some(k * 64 + free.trailing_zeros() as usize)
                })
                .expect("2·Δ − 1 colours suffice");
            used[a + c / 64] |= 1 << (c % 64);
            used[b + c / 64] |= 1 << (c % 64);
            if by_colour.len() <= c {
                by_colour.resize(c + 1, Vec::new());
            }
            by_colour[c].push(s as u32);
        }
        let alpha_r = |s: u32| R::lit(alpha[s as usize]);
        let beta = |s: u32| sp.damping[s as usize];
        let key = |s: u32| (alpha_r(s).as_f64().to_bits(), beta(s).as_f64().to_bits());
        let mut out = Self {
            colour: vec![0],
            ..Self::default()
        };
        for mut springs in by_colour {
            // Stable: spring order within a group.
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
    }
}
