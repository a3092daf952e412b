//! Distance constraints grouped by colour: no two constraints of a colour share a particle,
//! so a colour's constraints can be projected at once, in any order, with the same bits.
//!
//! The colouring is greedy in spring order (each spring takes the smallest colour neither of
//! its ends has yet), so it depends on the springs alone: the same model always gets the same
//! colours, and a colour's constraints keep spring order. The arrays are flat, one per
//! attribute (ends, rest length, compliance, damping), with the colours as ranges of them.

use crate::model::Springs;
use crate::real::Real;

/// Distance constraints |x_a − x_b| = ℓ, sorted by colour.
#[derive(Clone, Debug, Default)]
pub(crate) struct Coloured<R: Real> {
    /// First particle.
    pub(crate) a: Vec<u32>,
    /// Second particle.
    pub(crate) b: Vec<u32>,
    /// Rest length ℓ, metres.
    pub(crate) rest: Vec<R>,
    /// Compliance α, metres per newton (0: inextensible).
    pub(crate) alpha: Vec<R>,
    /// Damping β (the spring's k_D, N·s/m).
    pub(crate) beta: Vec<R>,
    /// The spring each constraint comes from.
    pub(crate) spring: Vec<u32>,
    /// Colour `c` is `offsets[c]..offsets[c + 1]`.
    pub(crate) offsets: Vec<usize>,
    /// The Lagrange multiplier of each constraint in the current substep.
    pub(crate) lambda: Vec<R>,
    /// Whether any constraint has both α > 0 and β > 0 (damping to apply).
    pub(crate) damped: bool,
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
        let mut colour = vec![u32::MAX; m];
        let mut count: Vec<usize> = Vec::new();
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
            colour[s] = c as u32;
            if count.len() <= c {
                count.resize(c + 1, 0);
            }
            count[c] += 1;
        }
        let mut offsets = vec![0usize];
        for &k in &count {
            offsets.push(offsets[offsets.len() - 1] + k);
        }
        let total = offsets[count.len()];
        let mut fill = offsets.clone();
        let mut order = vec![0u32; total];
        for (s, &c) in colour.iter().enumerate() {
            if c != u32::MAX {
                let c = c as usize;
                order[fill[c]] = s as u32;
                fill[c] += 1;
            }
        }
        let pick =
            |f: &dyn Fn(usize) -> R| -> Vec<R> { order.iter().map(|&s| f(s as usize)).collect() };
        let alpha_r = pick(&|s: usize| R::lit(alpha[s]));
        let beta = pick(&|s: usize| sp.damping[s]);
        let damped = alpha_r
            .iter()
            .zip(&beta)
            .any(|(&a, &b)| a > R::zero() && b > R::zero());
        Self {
            a: order.iter().map(|&s| sp.a[s as usize]).collect(),
            b: order.iter().map(|&s| sp.b[s as usize]).collect(),
            rest: pick(&|s: usize| sp.rest_length[s]),
            alpha: alpha_r,
            beta,
            spring: order,
            offsets,
            lambda: vec![R::zero(); total],
            damped,
        }
    }

    /// Number of constraints.
    pub(crate) fn len(&self) -> usize {
        self.a.len()
    }

    /// Number of colours.
    pub(crate) fn colours(&self) -> usize {
        self.offsets.len() - 1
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
        let alpha = vec![0.01; sp.len()];
        let c = Coloured::build(model.particle_count(), sp, &alpha);
        assert_eq!(c.len(), sp.len());
        for k in 0..c.colours() {
            let range = c.offsets[k]..c.offsets[k + 1];
            let mut seen = vec![false; model.particle_count()];
            for i in range.clone() {
                for p in [c.a[i], c.b[i]] {
                    assert!(!seen[p as usize], "colour {k} has particle {p} twice");
                    seen[p as usize] = true;
                }
            }
            assert!(c.spring[range].windows(2).all(|w| w[0] < w[1]));
        }
        // Each particle has at most 12 constraints; greedy needs at most 23 colours.
        assert!(c.colours() <= 23, "{} colours", c.colours());
        // The same springs give the same colouring.
        let again = Coloured::build(model.particle_count(), sp, &alpha);
        assert_eq!(again.spring, c.spring);
        assert_eq!(again.offsets, c.offsets);
    }
}
