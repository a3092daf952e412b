//! The chunked spring sum against a spring-by-spring reference, at every SIMD level.

use super::*;
use crate::builder::{ClothDesc, ModelBuilder};
use crate::model::SpringParams;
use crate::real::vec3;
use crate::spring_plan::PlanItem;

/// A cloth over two chunks (segments and crossing springs) plus springs that no grid
/// emits (gathered), its particles moved off the grid and set moving.
fn jostled<R: Real>() -> (Model<R>, Vec<Vec3<R>>, Vec<Vec3<R>>) {
    let mut b = ModelBuilder::new();
    b.cloth(&ClothDesc {
        name: "c".into(),
        origin: [0.0; 3],
        u: [1.0, 0.0, 0.0],
        v: [0.0, 0.0, 1.0],
        width: 101,
        height: 97,
        spacing: 0.01,
        particle_mass: 0.001,
        radius: 0.0,
        structural: SpringParams::new(50.0, 0.01),
        shear: Some(SpringParams::new(20.0, 0.005)),
        bending: Some(SpringParams::new(5.0, 0.0)),
        pins: vec![],
    })
    .expect("valid cloth");
    for s in 0..500 {
        let (i, j) = ((s * 37) % 9797, (s * 101 + 13) % 9797);
        if i != j {
            b.add_spring(i, j, SpringParams::new(3.0, 0.02), Some(0.05));
        }
    }
    let (mut model, state) = b.finalize::<R>().expect("valid model");
    // One spring in the middle of a row with its own stiffness, one with its own
    // damping: their segments are not uniform.
    model.springs.stiffness[1000] = R::lit(61.0);
    model.springs.damping[3000] = R::lit(0.02);
    model.rebuild_topology();
    let mut r = 0x2545_f491_4f6c_dd1du64;
    let mut rnd = move || {
        r ^= r << 13;
        r ^= r >> 7;
        r ^= r << 17;
        (r >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    let mut j = |p: Vec3<R>, s: f64| p + vec3::<R>(s * rnd(), s * rnd(), s * rnd());
    let x: Vec<_> = state.x.iter().map(|&p| j(p, 0.004)).collect();
    let v: Vec<_> = state.v.iter().map(|&p| j(p, 0.3)).collect();
    (model, x, v)
}

/// The spring sum chunk by chunk at a SIMD level (which the CPU must have).
fn sum<R: Real>(model: &Model<R>, x: &[Vec3<R>], v: &[Vec3<R>], at: Level) -> Vec<Vec3<R>> {
    let mut sf = SpringForces::<R>::new();
    let plan = model.spring_plan();
    sf.crossing_forces(plan, &model.springs, x, v);
    let mut f = vec![Vec3::<R>::ZERO; x.len()];
    for (c, fc) in f.chunks_mut(PLAN_CHUNK).enumerate() {
        let r = c * PLAN_CHUNK..c * PLAN_CHUNK + fc.len();
        let (xc, vc) = (&x[r.clone()], &v[r]);
        let sp = &model.springs;
        match at {
            #[cfg(target_arch = "x86_64")]
            // SAFETY: only asked for when the CPU has it.
            Level::Avx512 => unsafe { springs_avx512(sp, plan, c, xc, vc, fc, &sf.crossing) },
            #[cfg(target_arch = "x86_64")]
            // SAFETY: only asked for when the CPU has it.
            Level::Avx2 => unsafe { springs_avx2(sp, plan, c, xc, vc, fc, &sf.crossing) },
            _ => {
                add_internal(sp, plan, c, xc, vc, fc, Level::Portable);
                add_crossing::<R>(plan.crossing_ends(c), &sf.crossing, fc);
            }
        }
    }
    f
}

fn check<R: Real>(tol: f64) {
    let (model, x, v) = jostled::<R>();
    let plan = model.spring_plan();
    assert_eq!(plan.chunks(), 2);
    assert!(plan.segment_springs() > model.springs.len() * 9 / 10);
    let uniform = |u: bool| {
        (0..plan.chunks())
            .flat_map(|c| plan.items(c))
            .filter(|it| matches!(it, PlanItem::Segment { uniform, .. } if *uniform == u))
            .count()
    };
    assert!(
        uniform(true) > 100 && uniform(false) == 2,
        "{}",
        uniform(false)
    );
    assert!(!plan.crossing().is_empty());
    let got = sum(&model, &x, &v, Level::Portable);
    // Spring by spring in index order, in f64.
    let sp = &model.springs;
    let mut want = vec![[0.0f64; 3]; x.len()];
    for s in 0..sp.len() {
        let (a, b) = (sp.a[s] as usize, sp.b[s] as usize);
        let f = crate::real::to_f64::<R>(force_between(
            x[a],
            x[b],
            v[a],
            v[b],
            sp.stiffness[s],
            sp.rest_length[s],
            sp.damping[s],
        ));
        (0..3).for_each(|e| {
            want[a][e] += f[e];
            want[b][e] -= f[e];
        });
    }
    let scale = want.iter().flatten().fold(0.0f64, |m, c| m.max(c.abs()));
    assert!(scale > 0.1, "the springs pull ({scale} N)");
    for (g, w) in got.iter().zip(&want) {
        let g = crate::real::to_f64::<R>(*g);
        (0..3).for_each(|e| assert!((g[e] - w[e]).abs() <= tol * scale, "{g:?} vs {w:?}"));
    }
    let bits = |f: &[Vec3<R>]| -> Vec<[u64; 3]> {
        f.iter()
            .map(|p| crate::real::to_f64::<R>(*p).map(f64::to_bits))
            .collect()
    };
    for at in [Level::Avx2, Level::Avx512] {
        if at <= Level::available() {
            let wide = sum(&model, &x, &v, at);
            assert!(bits(&wide) == bits(&got), "{at:?} and portable sums differ");
        }
    }
}

#[test]
fn the_chunked_sum_is_the_sum_of_every_spring_and_every_simd_level_gives_the_same_bits() {
    check::<f32>(1e-5);
    check::<f64>(1e-12);
}
