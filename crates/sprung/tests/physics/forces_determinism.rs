//! Bit-identical results for any thread count (the core's guarantee) for n-body gravity, both
//! methods, and wind on a large cloth. Pairwise sums run in parallel tasks of 64 targets
//! (`parallel::for_each_chunked`); the other loops here are above `PARALLEL_THRESHOLD`, so
//! everything really runs on several threads when it can.

use sprung::forces::{Gust, NBodyGravity, NBodyMethod, NBodyParams, Wind, WindParams};
use sprung::parallel::PARALLEL_THRESHOLD;
use sprung::{ClothDesc, IntegratorKind, ModelBuilder, Particle, SpringParams, Vec3, World};

fn in_pool<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(f)
}

/// A fixed simple PRNG (splitmix64), uniform in [0, 1).
fn uniform(state: &mut u64) -> f64 {
    *state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
}

/// `n` bodies in a cube with small random velocities, stepped `steps` times under n-body
/// gravity by `method`; the positions, velocities and energy afterwards.
fn nbody_run(
    n: usize,
    method: NBodyMethod,
    kind: IntegratorKind,
    steps: u64,
) -> (Vec<Vec3<f64>>, Vec<Vec3<f64>>, f64) {
    let mut s = 42;
    let mut b = ModelBuilder::new();
    for _ in 0..n {
        let x = [uniform(&mut s), uniform(&mut s), uniform(&mut s)];
        let v = [
            uniform(&mut s) - 0.5,
            uniform(&mut s) - 0.5,
            uniform(&mut s) - 0.5,
        ];
        b.add_particle(Particle::at(x, 1.0 / n as f64).with_velocity(v));
    }
    let (model, state) = b.finalize::<f64>().unwrap();
    let mut w = World::new(model, state, kind, 1e-3).unwrap();
    w.add_force(Box::new(
        NBodyGravity::<f64>::new(NBodyParams::new(1.0, 0.01, method)).unwrap(),
    ));
    w.step_n(steps).unwrap();
    let e = w.energy().total;
    (w.positions().to_vec(), w.velocities(), e)
}

#[test]
fn nbody_direct_is_bit_identical_on_one_and_two_threads() {
    // 4,000 bodies: 63 parallel tasks per force evaluation; three steps of symplectic Euler.
    let n = 4000;
    let one = in_pool(1, || {
        nbody_run(n, NBodyMethod::Direct, IntegratorKind::SymplecticEuler, 3)
    });
    let two = in_pool(2, || {
        nbody_run(n, NBodyMethod::Direct, IntegratorKind::SymplecticEuler, 3)
    });
    assert!(one == two, "direct n-body differs between 1 and 2 threads");
    assert_eq!(one.2.to_bits(), two.2.to_bits());
}

#[test]
fn nbody_barnes_hut_is_bit_identical_on_one_and_two_threads() {
    // Above DIRECT_POTENTIAL_MAX, so the energy also comes from the (parallel) tree.
    let n = sprung::forces::DIRECT_POTENTIAL_MAX + 1000;
    let bh = NBodyMethod::BarnesHut { theta: 0.5 };
    let one = in_pool(1, || nbody_run(n, bh, IntegratorKind::Leapfrog, 3));
    let two = in_pool(2, || nbody_run(n, bh, IntegratorKind::Leapfrog, 3));
    assert!(
        one == two,
        "Barnes–Hut n-body differs between 1 and 2 threads"
    );
    assert_eq!(one.2.to_bits(), two.2.to_bits());
}

#[test]
fn wind_on_a_large_cloth_is_bit_identical_on_one_and_two_threads() {
    // 130 × 130 particles (16,900) and 33,282 triangles, in a gusty wind.
    let run = || {
        let mut b = ModelBuilder::new();
        b.cloth(&ClothDesc {
            name: "flag".into(),
            origin: [0.0, 2.0, 0.0],
            u: [1.0, 0.0, 0.0],
            v: [0.0, -1.0, 0.0],
            width: 130,
            height: 130,
            spacing: 0.01,
            particle_mass: 1e-3,
            radius: 0.0,
            structural: SpringParams::new(100.0, 0.01),
            shear: None,
            bending: None,
            pins: (0..130).map(|i| (i, 0)).collect(),
        })
        .unwrap();
        let (model, state) = b.finalize::<f32>().unwrap();
        assert!(
            model.particle_count() > PARALLEL_THRESHOLD
                && model.triangles.len() > PARALLEL_THRESHOLD
        );
        let mut w = World::new(model, state, IntegratorKind::SymplecticEuler, 1e-3).unwrap();
        let mut p = WindParams::constant([1.0, 0.0, 6.0]);
        p.gusts.push(Gust {
            amplitude: [0.0, 1.0, 3.0],
            frequency: 2.0,
            phase: 0.3,
        });
        w.add_force(Box::new(Wind::<f32>::new(p).unwrap()));
        w.step_n(5).unwrap();
        let e = w.energy();
        (
            w.positions().to_vec(),
            w.velocities(),
            e.total.to_bits(),
            e.injected.to_bits(),
        )
    };
    let one = in_pool(1, run);
    let two = in_pool(2, run);
    assert!(one == two, "wind differs between 1 and 2 threads");
}
