//! The bit-reversible leapfrog (physics.md §2.13): N steps forward, `World::reverse`, N steps
//! back return the start state bit for bit, for any thread count; the float leapfrog does
//! not. Forces of velocity are refused by `check_reversible`, naming them.

use sprung::forces::{Drag, Gravity};
use sprung::integrators::{GRID_BITS, check_reversible, grid_spacing};
use sprung::real::to_f64;
use sprung::{ClothDesc, IntegratorKind, ModelBuilder, SpringParams, VelocityDamping, World};

/// A 6 × 6 cloth pinned at two corners under gravity, springs without damping (so that
/// every force depends on positions alone), with a sideways push so that it swings.
fn cloth(kind: IntegratorKind) -> World<f64> {
    let mut b = ModelBuilder::new();
    b.cloth(&ClothDesc {
        name: "cloth".into(),
        origin: [0.0, 0.0, 0.0],
        u: [1.0, 0.0, 0.0],
        v: [0.0, 0.0, 1.0],
        width: 6,
        height: 6,
        spacing: 0.02,
        particle_mass: 0.01,
        radius: 0.0,
        structural: SpringParams::new(20.0, 0.0),
        shear: Some(SpringParams::new(5.0, 0.0)),
        bending: Some(SpringParams::new(1.0, 0.0)),
        pins: vec![(0, 0), (5, 0)],
    })
    .expect("valid cloth");
    let (model, mut state) = b.finalize::<f64>().expect("valid model");
    for (i, v) in state.v.iter_mut().enumerate() {
        if model.inv_mass[i] != 0.0 {
            *v = sprung::vec3::<f64>(0.05, 0.0, 0.02 * (i % 3) as f64);
        }
    }
    let mut w = World::new(model, state, kind, 1e-3).expect("valid world");
    w.add_force(Box::new(Gravity::earth()));
    // (The energy books are not what is tested: off, the steps are faster.)
    w.set_energy_tracking(false);
    w
}

/// Every position and whole-step velocity as bits.
fn bits(w: &mut World<f64>) -> (Vec<u64>, Vec<u64>) {
    let x: Vec<u64> = w
        .positions()
        .iter()
        .flat_map(|&p| to_f64::<f64>(p))
        .map(f64::to_bits)
        .collect();
    let v = w.velocities();
    let v = v.iter().flat_map(|&p| to_f64::<f64>(p)).map(f64::to_bits);
    (x, v.collect())
}

/// (state after `n` steps, state after `n` back, max distance moved, max |x_back − x₀|).
struct RoundTrip {
    start: (Vec<u64>, Vec<u64>),
    forward: (Vec<u64>, Vec<u64>),
    back: (Vec<u64>, Vec<u64>),
    moved: f64,
    error: f64,
    v_back: Vec<f64>,
}

fn round_trip(kind: IntegratorKind, n: u64) -> RoundTrip {
    let mut w = cloth(kind);
    let start = bits(&mut w);
    let x0: Vec<_> = w.positions().to_vec();
    w.step_n(n).expect("stable");
    let forward = bits(&mut w);
    let dist = |a: &[sprung::Vec3<f64>]| {
        a.iter()
            .zip(&x0)
            .map(|(p, q)| (*p - *q).length())
            .fold(0.0, f64::max)
    };
    let moved = dist(w.positions());
    w.reverse();
    w.step_n(n).expect("stable");
    let error = dist(w.positions());
    let back = bits(&mut w);
    let v_back = w
        .velocities()
        .iter()
        .flat_map(|&p| to_f64::<f64>(p))
        .collect();
    RoundTrip {
        start,
        forward,
        back,
        moved,
        error,
        v_back,
    }
}

fn in_pool<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("pool")
        .install(f)
}

fn check_round_trip(r: &RoundTrip) {
    assert!(
        r.moved > 0.01,
        "the cloth should swing (moved {} m)",
        r.moved
    );
    assert_eq!(r.back.0, r.start.0, "positions differ after the round trip");
    assert_eq!(r.error, 0.0);
    // The whole-step velocities come back exactly reversed.
    let v0 = r.start.1.iter().map(|&b| f64::from_bits(b));
    for (k, (a, b)) in r.v_back.iter().zip(v0).enumerate() {
        assert_eq!(*a, -b, "velocity component {k}: {a} against −{b}");
    }
}

#[test]
fn returns_to_its_start_bit_for_bit_after_1e5_steps_on_1_thread() {
    check_round_trip(&in_pool(1, || {
        round_trip(IntegratorKind::ReversibleLeapfrog, 100_000)
    }));
}

#[test]
fn returns_to_its_start_bit_for_bit_after_1e5_steps_on_2_threads() {
    let two = in_pool(2, || {
        round_trip(IntegratorKind::ReversibleLeapfrog, 100_000)
    });
    check_round_trip(&two);
    // The same bits on 1 and 2 threads (10⁴ steps forward and back).
    let a = in_pool(1, || round_trip(IntegratorKind::ReversibleLeapfrog, 10_000));
    let b = in_pool(2, || round_trip(IntegratorKind::ReversibleLeapfrog, 10_000));
    assert_eq!(a.forward, b.forward);
    assert_eq!(a.back, b.back);
}

#[test]
fn the_float_leapfrog_misses_its_start() {
    let r = round_trip(IntegratorKind::Leapfrog, 20_000);
    assert!(
        r.moved > 0.01,
        "the cloth should swing (moved {} m)",
        r.moved
    );
    assert_ne!(
        r.back.0, r.start.0,
        "the float leapfrog came back bit for bit"
    );
    // Rounding errors of the float step are not undone, and the swinging cloth amplifies
    // them (it is chaotic over 20 s): the error is nonzero.
    assert!(r.error > 0.0, "error {}", r.error);
}

#[test]
fn the_grid_is_a_power_of_two_below_the_scene_size() {
    let w = cloth(IntegratorKind::ReversibleLeapfrog);
    // The cloth reaches 0.1 m: 2^e = 0.125, Δx = 2^(−3 − 40).
    assert_eq!(
        grid_spacing::<f64>(w.positions()),
        2f64.powi(-3 - GRID_BITS)
    );
    // Positions are on the grid.
    let g = grid_spacing::<f64>(w.positions());
    for p in w.positions() {
        for c in to_f64::<f64>(*p) {
            assert_eq!((c / g).fract(), 0.0, "{c} is not on the grid {g}");
        }
    }
}

#[test]
fn it_is_second_order_on_the_oscillator() {
    // x'' = −x from x = 1: error at t = 2 for dt and dt/2 (closed form cos t).
    let err = |dt: f64| {
        let mut b = ModelBuilder::new();
        let a = b.add_particle(sprung::Particle::at([0.0, 0.0, 0.0], 1.0).pinned());
        let m = b.add_particle(sprung::Particle::at([1.0, 0.0, 0.0], 1.0));
        b.add_spring(a, m, SpringParams::new(1.0, 0.0), Some(0.0));
        let (model, state) = b.finalize::<f64>().unwrap();
        let mut w = World::new(model, state, IntegratorKind::ReversibleLeapfrog, dt).unwrap();
        w.step_n((2.0 / dt).round() as u64).unwrap();
        (w.positions()[1].x - 2f64.cos()).abs()
    };
    let (e1, e2) = (err(0.02), err(0.01));
    let order = (e1 / e2).log2();
    assert!((order - 2.0).abs() < 0.1, "order {order} ({e1}, {e2})");
}

#[test]
fn velocity_dependent_forces_are_refused_by_name() {
    let w = cloth(IntegratorKind::ReversibleLeapfrog);
    assert_eq!(check_reversible(&w), Ok(()));
    let mut d = cloth(IntegratorKind::ReversibleLeapfrog);
    d.add_force(Box::new(Drag::new(0.1, 0.0)));
    let e = check_reversible(&d).unwrap_err().to_string();
    assert!(
        e.starts_with("reversible_leapfrog: force `drag` depends on velocity or time"),
        "{e}"
    );
    assert!(e.contains("allowed are forces of positions alone: gravity, springs without damping"));
    let mut c = cloth(IntegratorKind::ReversibleLeapfrog);
    c.set_damping(VelocityDamping::Exact(0.1)).unwrap();
    let e = check_reversible(&c).unwrap_err().to_string();
    assert!(
        e.contains("velocity damping (drag) depends on velocity"),
        "{e}"
    );
    let common = crate::common::cloth::<f64>(4, 4, vec![(0, 0)], IntegratorKind::Leapfrog, 1e-3);
    let e = check_reversible(&common).unwrap_err().to_string();
    assert!(e.contains("spring 0 has damping 0.01 N·s/m"), "{e}");
}

#[test]
fn a_blow_up_is_an_unstable_error_not_a_panic() {
    // ω·dt = 3 > 2: the integers grow until they leave the grid's range.
    let mut b = ModelBuilder::new();
    let a = b.add_particle(sprung::Particle::at([0.0, 0.0, 0.0], 1.0).pinned());
    let m = b.add_particle(sprung::Particle::at([1.0, 0.0, 0.0], 1.0));
    b.add_spring(a, m, SpringParams::new(9.0, 0.0), Some(0.0));
    let (model, state) = b.finalize::<f64>().unwrap();
    let mut w = World::new(model, state, IntegratorKind::ReversibleLeapfrog, 1.0).unwrap();
    let e = w.step_n(10_000).unwrap_err();
    assert!(
        matches!(
            e,
            sprung::Error::Unstable { particle: 1, .. }
                | sprung::Error::Runaway { particle: 1, .. }
        ),
        "{e}"
    );
}
