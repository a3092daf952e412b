//! The wide projection against the scalar one, bit for bit.

use super::*;
use crate::builder::{ClothDesc, ModelBuilder};
use crate::model::{Model, SpringFamily, SpringParams};
use crate::simd::Portable;

/// A 13 × 11 cloth with every family, pins, pinned neighbours along a row and a column
/// (constraints with both ends pinned) and particles on top of each other along a row and a
/// column (zero-length ones), its positions scrambled a little.
fn model<R: Real>() -> (Model<R>, Vec<Vec3<R>>, Vec<f64>) {
    let mut b = ModelBuilder::new();
    let p = SpringParams::new(100.0, 0.0);
    b.cloth(&ClothDesc {
        name: "c".into(),
        origin: [0.0; 3],
        u: [1.0, 0.0, 0.0],
        v: [0.0, 0.0, 1.0],
        width: 13,
        height: 11,
        spacing: 0.1,
        particle_mass: 1.0,
        radius: 0.0,
        structural: p,
        shear: Some(p),
        bending: Some(p),
        pins: vec![(0, 0), (1, 0), (12, 0), (3, 0), (3, 1)],
    })
    .unwrap();
    let (model, state) = b.finalize::<R>().unwrap();
    let mut x = state.x.clone();
    let mut seed = 12345u64;
    for (i, p) in crate::integrators::flat_mut::<R>(&mut x)
        .iter_mut()
        .enumerate()
    {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        let u = (seed >> 40) as f64 / (1u64 << 24) as f64 - 0.5;
        *p += R::lit(u * 0.03 * ((i / 3) % 3) as f64);
    }
    x[40] = x[41];
    x[19] = x[32];
    let alpha = model
        .springs
        .family
        .iter()
        .map(|f| match f {
            SpringFamily::Bending => 0.01,
            _ => 0.0,
        })
        .collect();
    (model, x, alpha)
}

struct Wide1<'a, R: Real, const K: u8>(&'a Coloured<R>, *mut R, *mut R, Pass<'a, R>, bool);
impl<R: Real, const K: u8> crate::simd::Job for Wide1<'_, R, K> {
    type Out = ();
    fn run<S: Simd>(self, s: S) {
        let (c, x, lam, pass, portable) = (self.0, self.1, self.2, self.3, self.4);
        for g in &c.groups {
            // SAFETY: one group is one colour's constraints; ends are particles.
            unsafe {
                if portable {
                    project_group_wide::<R, Portable, K>(
                        Portable,
                        c,
                        g,
                        g.start..g.end,
                        x,
                        lam,
                        pass,
                    );
                } else {
                    project_group_wide::<R, S, K>(s, c, g, g.start..g.end, x, lam, pass);
                }
            }
        }
    }
}

/// The blocks of eight (the wide kernel's at every level but AVX-512's, in f32) whose
/// a-ends and b-ends are runs of consecutive particles, and how many of those have a lane
/// that the projection skips.
fn runs<R: Real>(c: &Coloured<R>, w: &[R], x: &[Vec3<R>]) -> (usize, usize) {
    let (mut runs, mut skipping) = (0, 0);
    for g in &c.groups {
        for k0 in (g.start..g.end).step_by(8).filter(|k| k + 8 <= g.end) {
            let e = &c.ends[k0..k0 + 8];
            if (0..8).all(|l| e[l] == [e[0][0] + l as u32, e[0][1] + l as u32]) {
                runs += 1;
                skipping += usize::from(e.iter().any(|&[a, b]| {
                    let (a, b) = (a as usize, b as usize);
                    w[a] + w[b] == R::zero() || x[a] == x[b]
                }));
            }
        }
    }
    (runs, skipping)
}

fn same_bits<R: Real, const K: u8>(first: bool, store: bool) {
    let (model, x0, alpha) = model::<R>();
    let c = Coloured::build(model.particle_count(), &model.springs, &alpha);
    let (whole, skipping) = runs(&c, &model.inv_mass, &x0);
    assert!(
        whole >= 4 && skipping >= 2,
        "{whole} blocks of consecutive ends, {skipping} with a skipped lane"
    );
    let xp = crate::integrators::flat::<R>(&x0).to_vec();
    let lam0: Vec<R> = (0..c.len())
        .map(|k| R::lit(1e-4 * (k % 7) as f64))
        .collect();
    let pass = Pass {
        w: &model.inv_mass,
        x_prev: &xp,
        inv_h: R::lit(1200.0),
        inv_h2: R::lit(1200.0 * 1200.0),
        first,
        store,
    };
    let mut scalar = x0.clone();
    let mut lam_s = lam0.clone();
    for g in &c.groups {
        let xs = crate::integrators::flat_mut::<R>(&mut scalar).as_mut_ptr();
        // SAFETY: as above.
        unsafe { project_group::<R, K>(&c, g, g.start..g.end, xs, lam_s.as_mut_ptr(), pass) };
    }
    let bits = |x: &[Vec3<R>]| -> Vec<u64> {
        crate::integrators::flat::<R>(x)
            .iter()
            .map(|v| v.as_f64().to_bits())
            .collect()
    };
    for portable in [true, false] {
        let mut wide = x0.clone();
        let mut lam_w = lam0.clone();
        let xw = crate::integrators::flat_mut::<R>(&mut wide).as_mut_ptr();
        crate::simd::run(Wide1::<R, K>(&c, xw, lam_w.as_mut_ptr(), pass, portable));
        assert_eq!(bits(&wide), bits(&scalar), "positions, portable {portable}");
        let lb = |l: &[R]| l.iter().map(|v| v.as_f64().to_bits()).collect::<Vec<_>>();
        assert_eq!(lb(&lam_w), lb(&lam_s), "λ, portable {portable}");
    }
    assert_ne!(bits(&scalar), bits(&x0), "the projection moved nothing");
}

#[test]
fn the_wide_kernel_gives_the_scalar_bits() {
    same_bits::<f32, 0>(true, false);
    same_bits::<f64, 0>(true, false);
    same_bits::<f32, 1>(true, false);
    same_bits::<f32, 1>(false, true);
    same_bits::<f64, 1>(false, true);
}
