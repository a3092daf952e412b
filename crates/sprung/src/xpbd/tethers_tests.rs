//! The tethers' rest distances, and their projection in blocks of lanes against one by one.

use super::*;
use crate::builder::{ClothDesc, ModelBuilder};
use crate::model::SpringParams;
use crate::real::Vector3;

/// A flat `width` × `height` sheet `spacing` apart, 1 kg per particle, structural springs
/// and (with `shear`) shear ones, pinned at `pins`.
fn sheet<R: Real>(
    width: usize,
    height: usize,
    spacing: f64,
    shear: bool,
    pins: Vec<(usize, usize)>,
) -> (Model<R>, crate::state::State<R>) {
    let mut b = ModelBuilder::new();
    let p = SpringParams::new(100.0, 0.0);
    b.cloth(&ClothDesc {
        name: "c".into(),
        origin: [0.0; 3],
        u: [1.0, 0.0, 0.0],
        v: [0.0, 0.0, 1.0],
        width,
        height,
        spacing,
        particle_mass: 1.0,
        radius: 0.0,
        structural: p,
        shear: shear.then_some(p),
        bending: None,
        pins,
    })
    .unwrap();
    b.finalize::<R>().unwrap()
}

fn cloth(shear: bool, pins: Vec<(usize, usize)>) -> Model<f64> {
    sheet(5, 4, 0.5, shear, pins).0
}

fn tethers_of(t: &Tethers<f64>, particle: u32) -> Vec<(u32, f64)> {
    let k = t.particle.iter().position(|&p| p == particle).unwrap();
    (t.offsets[k] as usize..t.offsets[k + 1] as usize)
        .map(|e| (t.pin[e], t.length[e]))
        .collect()
}

#[test]
fn without_shear_the_distance_runs_along_the_grid_to_every_pin() {
    // No diagonal springs: the triangles have no spring across them, so the distance
    // is the graph's (steps of 0.5 m along the grid).
    let model = cloth(false, vec![(0, 0), (4, 0)]);
    let t = Tethers::build(&model);
    assert_eq!(t.pins, vec![0, 4]);
    assert_eq!((t.particles(), t.len()), (18, 36));
    // Particle (1, 2) = 11: 1 + 2 steps from pin 0, 3 + 2 from pin 4.
    assert_eq!(tethers_of(&t, 11), vec![(0, 1.5), (4, 2.5)]);
    assert!(t.pins_match(&model));
}

#[test]
fn with_shear_the_distance_is_the_straight_line_across_the_sheet() {
    let model = cloth(true, vec![(0, 0), (4, 0)]);
    let t = Tethers::build(&model);
    // Particle (i, j) = 5j + i lies at (0.5 i, 0, 0.5 j): the straight-line distance,
    // not the grid's path (for (2, 1): 0.5·(1 + √2) = 1.207 along springs, 0.5·√5 =
    // 1.118 straight).
    for j in 0..4usize {
        for i in 0..5usize {
            let p = (5 * j + i) as u32;
            if j == 0 && (i == 0 || i == 4) {
                continue;
            }
            let got = tethers_of(&t, p);
            let want = |pi: f64| 0.5 * ((i as f64 - pi).powi(2) + (j as f64).powi(2)).sqrt();
            assert_eq!(got.len(), 2, "particle {p}");
            assert_eq!((got[0].0, got[1].0), (0, 4));
            for (k, pi) in [0.0, 4.0].into_iter().enumerate() {
                let w = want(pi);
                assert!(
                    (got[k].1 - w).abs() < 1e-12,
                    "particle ({i}, {j}) to pin {k}: {} != {w}",
                    got[k].1
                );
            }
        }
    }
}

#[test]
fn above_four_pins_each_particle_gets_its_nearest() {
    let pins: Vec<_> = (0..5).map(|i| (i, 0)).collect();
    let model = cloth(true, pins);
    let t = Tethers::build(&model);
    assert_eq!((t.particles(), t.len()), (15, 15));
    // Particle (3, 2) = 13: straight down to pin (3, 0), 1 m.
    assert_eq!(tethers_of(&t, 13), vec![(3, 1.0)]);
}

#[test]
fn unfolding_gives_the_planar_distance() {
    // Source at the origin; A = (1, 0), B = (0, 1); C = (1, 1): √2.
    let d = unfold(1.0, 1.0, 2f64.sqrt(), 1.0, 1.0).unwrap();
    assert!((d - 2f64.sqrt()).abs() < 1e-15);
    // The line from the source to C misses AB: no straight path across.
    assert_eq!(unfold(1.0, 2.0, 1.0, 3.0, 2.5), None);
}

/// Projects `x` with `t` one particle at a time, as the blocks must.
fn one_by_one<R: Real>(t: &Tethers<R>, x: &mut [crate::real::Vec3<R>]) {
    let x = crate::integrators::flat_mut::<R>(x).as_mut_ptr();
    for k in 0..t.particles() {
        // SAFETY: the tethers' particles and pins are particles of `x`; one task.
        unsafe { one(t, k, x) };
    }
}

fn blocks_give_the_bits_of_one_by_one<R: Real>() {
    // 21 × 6 with three pins: every free particle has three tethers, in runs of
    // consecutive particles broken by the pins.
    let (model, state) = sheet::<R>(21, 6, 0.1, true, vec![(0, 0), (20, 0), (9, 3)]);
    let t = Tethers::build(&model);
    assert_eq!(t.len(), 3 * t.particles());
    // Stretched unevenly, so that some tethers are slack and some taut.
    let mut x0 = state.x.clone();
    let flat = crate::integrators::flat_mut::<R>(&mut x0);
    for i in 0..flat.len() / 3 {
        let s = 1.0 + 0.4 * ((i as f64) * 0.7).sin();
        flat[3 * i] *= R::lit(s);
        flat[3 * i + 1] = R::lit(0.005 * ((i as f64) * 1.3).cos());
    }
    let mut want = x0.clone();
    one_by_one(&t, &mut want);
    let mut got = x0.clone();
    let xs = Shared(crate::integrators::flat_mut::<R>(&mut got).as_mut_ptr());
    project(&t, xs, false);
    let bits = |x: &[crate::real::Vec3<R>]| -> Vec<u64> {
        crate::integrators::flat::<R>(x)
            .iter()
            .map(|v| v.as_f64().to_bits())
            .collect()
    };
    assert_eq!(bits(&got), bits(&want));
    let taut = (0..t.particles())
        .flat_map(|k| (t.offsets[k]..t.offsets[k + 1]).map(move |q| (k, q as usize)))
        .filter(|&(k, q)| {
            let d = x0[t.particle[k] as usize] - x0[t.pin[q] as usize];
            d.length() > t.length[q]
        })
        .count();
    assert!(
        taut > 20 && taut < t.len() - 20,
        "{taut} of {} tethers taut",
        t.len()
    );
    assert_ne!(bits(&want), bits(&x0), "the tethers moved nothing");
}

#[test]
fn blocks_of_lanes_give_the_bits_of_one_particle_at_a_time() {
    blocks_give_the_bits_of_one_by_one::<f32>();
    blocks_give_the_bits_of_one_by_one::<f64>();
}
