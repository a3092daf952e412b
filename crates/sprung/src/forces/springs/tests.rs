//! The chunked spring sum against a spring-by-spring reference, at every SIMD level.

use super::*;
use crate::builder::{ClothDesc, ModelBuilder};
use crate::model::SpringParams;
use crate::real::vec3;
use crate::simd::{Lanes, Level, Wide};
use crate::spring_plan::PlanItem;
use kernels::{SegEnds, block, force_between};
use num_traits::Float;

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
    sum_booked::<R, NoBooks>(model, x, v, at).0
}

/// [`sum`] with books `B`: the forces and the energy booked (crossing tasks, then chunks).
fn sum_booked<R: Real, B: Books<R>>(
    model: &Model<R>,
    x: &[Vec3<R>],
    v: &[Vec3<R>],
    at: Level,
) -> (Vec<Vec3<R>>, SpringEnergy) {
    let mut e = SpringEnergy::default();
    let mut sf = SpringForces::<R>::new();
    let plan = model.spring_plan();
    let sp = &model.springs;
    // The crossing springs at this level too (the list is split as crossing_forces splits it).
    let list = plan.crossing();
    sf.crossing.resize(list.len(), Vec3::<R>::ZERO);
    for (c, out) in sf.crossing.chunks_mut(CROSSING_TASK).enumerate() {
        let ids = &list[c * CROSSING_TASK..c * CROSSING_TASK + out.len()];
        let books = std::marker::PhantomData::<B>;
        let job = CrossingJob {
            sp,
            ids,
            x,
            v,
            out,
            books,
        };
        e = e.plus(simd::run_at(at, job));
    }
    let mut f = vec![Vec3::<R>::ZERO; x.len()];
    for (c, fc) in f.chunks_mut(PLAN_CHUNK).enumerate() {
        let r = c * PLAN_CHUNK..c * PLAN_CHUNK + fc.len();
        let (xc, vc) = (&x[r.clone()], &v[r]);
        let job = SpringChunk {
            sp,
            plan,
            c,
            x: xc,
            v: vc,
            f: fc,
            cross: &sf.crossing,
            books: std::marker::PhantomData::<B>,
        };
        e = e.plus(simd::run_at(at, job));
    }
    (f, e)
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
    // Runs of crossing springs with consecutive ends (taken from contiguous loads), and not.
    let runs = plan
        .crossing()
        .windows(2)
        .filter(|w| {
            w[1] == w[0] + 1 && model.springs.a[w[1] as usize] == model.springs.a[w[0] as usize] + 1
        })
        .count();
    assert!(runs > 100 && runs < plan.crossing().len() - 20, "{runs}");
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
    // The books: spring by spring in f64, ½k(|d| − ℓ)² and k_D·(d̂·(v_b − v_a))².
    let (mut pot, mut diss) = (0.0, 0.0);
    for s in 0..sp.len() {
        let (a, b) = (sp.a[s] as usize, sp.b[s] as usize);
        let d = crate::real::to_f64::<R>(x[b] - x[a]);
        let u = crate::real::to_f64::<R>(v[b] - v[a]);
        let len = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
        let e = len - sp.rest_length[s].as_f64();
        pot += 0.5 * sp.stiffness[s].as_f64() * e * e;
        let rate = (d[0] * u[0] + d[1] * u[1] + d[2] * u[2]) / len;
        diss += sp.damping[s].as_f64() * rate * rate;
    }
    assert!(pot > 1e-3 && diss > 1e-3, "{pot} J, {diss} W");
    let (forces, books) = sum_booked::<R, books::EnergyLanes<R>>(&model, &x, &v, Level::Portable);
    assert!(bits(&forces) == bits(&got), "books change no force");
    assert!(
        (books.potential - pot).abs() <= 10.0 * tol * pot,
        "{books:?} vs {pot}"
    );
    assert!(
        (books.dissipation - diss).abs() <= 10.0 * tol * diss,
        "{books:?} vs {diss}"
    );
    // Every level books the same energy; the last bits may differ where the widest blocks
    // are wider than eight (AVX-512 in f32), which sum the springs in another order.
    for at in [Level::Avx2, Level::Avx512] {
        if at <= Level::available() {
            let (f, e) = sum_booked::<R, books::EnergyLanes<R>>(&model, &x, &v, at);
            assert!(bits(&f) == bits(&got), "{at:?}: books change no force");
            assert!(
                (e.potential - pot).abs() <= 10.0 * tol * pot,
                "{at:?}: {e:?}"
            );
            assert!(
                (e.dissipation - diss).abs() <= 10.0 * tol * diss,
                "{at:?}: {e:?}"
            );
            if at == Level::Avx2 {
                assert_eq!(e, books, "eight lanes wide, AVX2 books the portable bits");
            }
        }
    }
    // The force's own pass books the same, whatever the thread count (`energy`).
    let mut sf = SpringForces::<R>::new();
    let one = sf.energy(&model, &x, &v);
    assert_eq!(
        one, books,
        "the pass and the chunk-by-chunk sum book the same"
    );
}

#[test]
fn the_chunked_sum_is_the_sum_of_every_spring_and_every_simd_level_gives_the_same_bits() {
    check::<f32>(1e-5);
    check::<f64>(1e-12);
}

/// The expression of physics.md §4 for spring q of a block, written out in `R`.
fn reference<R: Real>(
    (xs, vs, i, j): SegEnds<R>,
    k: &[R],
    rest: &[R],
    kd: &[R],
    q: usize,
) -> [R; 3] {
    let (a, b) = (3 * (i + q), 3 * (j + q));
    let d = [0, 1, 2].map(|e| xs[b + e] - xs[a + e]);
    let u = [0, 1, 2].map(|e| vs[b + e] - vs[a + e]);
    let len = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
    let inv = R::one() / len;
    let n = d.map(|c| c * inv);
    let mag = k[q] * (len - rest[q]) + kd[q] * (n[0] * u[0] + n[1] * u[1] + n[2] * u[2]);
    if len > R::min_positive_value() {
        n.map(|c| c * mag)
    } else {
        [R::zero(); 3]
    }
}

/// A block of `W` against [`reference`], bit for bit, on awkward data: ends overlapping,
/// adjacent, identical (zero force, never a NaN), and one coincident pair.
fn check_block<W: Wide>(isa: W::Isa, seed: u64) {
    let mut s = seed;
    let mut r = move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        W::R::lit(((s >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 3.0)
    };
    let l = W::LANES;
    let n = 3 * l + 16; // room for the copied end at j + 2 at every width
    let k: Vec<W::R> = (0..l).map(|q| W::R::lit(1.0 + 7.0 * q as f64)).collect();
    let rest: Vec<W::R> = (0..l).map(|q| W::R::lit(0.05 * q as f64)).collect();
    let kd: Vec<W::R> = (0..l).map(|q| W::R::lit(0.01 * (q % 5) as f64)).collect();
    for (i, j) in [
        (0, l),
        (0, 1),
        (5, 3),
        (l + 4, 2 * l + 12),
        (7, 7),
        (2 * l, 2),
    ] {
        let mut x: Vec<W::R> = (0..3 * n).map(|_| r()).collect();
        let v: Vec<W::R> = (0..3 * n).map(|_| r()).collect();
        x.copy_within(3 * (i + 2)..3 * (i + 3), 3 * (j + 2));
        let mut got = vec![W::R::nan(); 3 * l];
        let ends = (&x[..], &v[..], i, j);
        block::<W>(isa, ends, (&k, &rest, &kd), 0, &mut got);
        for q in 0..l {
            let want = reference(ends, &k, &rest, &kd, q);
            for e in 0..3 {
                let (g, w) = (got[3 * q + e], want[e]);
                assert!(g.is_finite(), "block ({i}, {j}) spring {q}: {g:?}");
                assert_eq!(
                    bytemuck::bytes_of(&g),
                    bytemuck::bytes_of(&w),
                    "{} lanes, block ({i}, {j}) spring {q}: {g:?} vs {w:?}",
                    l
                );
            }
        }
    }
}

#[test]
fn every_block_type_matches_the_scalar_expression_bit_for_bit() {
    for seed in [0x1234_5678_9abc_def1, 0x0bad_5eed_1234_9876] {
        check_block::<Lanes<f32, 1>>((), seed);
        check_block::<Lanes<f32, 8>>((), seed);
        check_block::<Lanes<f64, 8>>((), seed);
        #[cfg(target_arch = "x86_64")]
        {
            use crate::simd::{Avx2, Avx2F32, Avx512, Avx512F32, Avx512F64};
            if let Some(t) = Avx2::detect() {
                check_block::<Avx2F32>(t, seed);
            }
            if let Some(t) = Avx512::detect() {
                check_block::<Avx512F32>(t, seed);
                check_block::<Avx512F64>(t, seed);
            }
        }
    }
}

#[test]
fn force_between_is_hookes_law_with_damping() {
    // Stretched by 0.5 along x, ends separating at 2 m/s: f_a = (k·0.5 + k_D·2)·x̂.
    let v = |x: f64, y: f64, z: f64| crate::real::vec3::<f64>(x, y, z);
    let f = force_between::<f64>(
        v(0.0, 0.0, 0.0),
        v(1.5, 0.0, 0.0),
        v(0.0, 0.0, 0.0),
        v(2.0, 1.0, 0.0),
        10.0,
        1.0,
        0.5,
    );
    assert_eq!(f.to_array(), [10.0 * 0.5 + 0.5 * 2.0, 0.0, 0.0]);
    let z = v(0.0, 0.0, 0.0);
    assert_eq!(
        force_between::<f64>(z, z, z, v(1.0, 0.0, 0.0), 10.0, 1.0, 0.5),
        z,
        "coincident ends"
    );
}
