//! Shared scenes and measurements for the physics tests of sprung.
//!
//! Every scene here has a closed form or an invariant the tests check against; nothing is
//! compared with an earlier output of the engine.

#![allow(dead_code)]

use sprung::forces::Gravity;
use sprung::real::to_f64;
use sprung::{
    ClothDesc, IntegratorKind, ModelBuilder, Particle, Real, SpringParams, Vec3, World, vec3,
};

/// A pinned anchor at the origin and one free bob of mass `mass` at (A, 0, 0), joined by a
/// spring of zero rest length and stiffness k = m·ω², so that the bob obeys x'' = −ω²x
/// exactly (physics.md §4 with ℓ = 0). No gravity, no damping. Particle 1 is the bob.
pub fn oscillator<R: Real>(
    kind: IntegratorKind,
    omega: f64,
    amplitude: f64,
    mass: f64,
    dt: f64,
) -> World<R> {
    let mut b = ModelBuilder::new();
    let anchor = b.add_particle(Particle::at([0.0, 0.0, 0.0], 1.0).pinned());
    let bob = b.add_particle(Particle::at([amplitude, 0.0, 0.0], mass));
    b.add_spring(
        anchor,
        bob,
        SpringParams::new(mass * omega * omega, 0.0),
        Some(0.0),
    );
    let (model, state) = b.finalize::<R>().expect("valid oscillator");
    World::new(model, state, kind, dt).expect("valid world")
}

/// The unit oscillator: ω = 1, A = 1, m = 1.
pub fn unit_oscillator<R: Real>(kind: IntegratorKind, dt: f64) -> World<R> {
    oscillator::<R>(kind, 1.0, 1.0, 1.0, dt)
}

/// Runs whole steps until `t_end` (which must be a whole number of steps away).
pub fn run_to<R: Real>(w: &mut World<R>, t_end: f64) {
    let n = ((t_end - w.time()) / w.dt()).round();
    assert!(n >= 0.0, "t_end {t_end} is before t = {}", w.time());
    w.step_n(n as u64).expect("stable run");
}

/// Phase-space error of the bob against x(t) = A·cos(ωt), v(t) = −Aω·sin(ωt):
/// sqrt(|x − x_exact|² + |v − v_exact|²/ω²), at the world's current time.
pub fn oscillator_error<R: Real>(w: &mut World<R>, omega: f64, amplitude: f64) -> f64 {
    let t = w.time();
    let x = to_f64::<R>(w.positions()[1]);
    let v = to_f64::<R>(w.velocities()[1]);
    let (xe, ve) = (
        amplitude * (omega * t).cos(),
        -amplitude * omega * (omega * t).sin(),
    );
    let dx = [x[0] - xe, x[1], x[2]];
    let dv = [v[0] - ve, v[1], v[2]].map(|c| c / omega);
    norm(dx).hypot(norm(dv))
}

/// Observed orders log2(e_k / e_{k+1}) of a sequence of errors at dt, dt/2, dt/4, …
pub fn observed_orders(errors: &[f64]) -> Vec<f64> {
    errors.windows(2).map(|w| (w[0] / w[1]).log2()).collect()
}

/// Asserts every observed order lies within ±`tol` of `order`.
pub fn assert_order(what: &str, errors: &[f64], order: f64, tol: f64) {
    let orders = observed_orders(errors);
    for &p in &orders {
        assert!(
            (p - order).abs() <= tol,
            "{what}: observed orders {orders:?} (errors {errors:?}), expected {order} ± {tol}"
        );
    }
}

/// Euclidean norm of an array.
pub fn norm(a: [f64; 3]) -> f64 {
    (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt()
}

/// a − b.
pub fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

/// Largest distance between corresponding points.
pub fn max_distance<R: Real>(a: &[Vec3<R>], b: &[Vec3<R>]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(&p, &q)| norm(sub(to_f64::<R>(p), to_f64::<R>(q))))
        .fold(0.0, f64::max)
}

/// A deterministic "random-ish" velocity for particle `i`, components in [−scale, scale],
/// with a non-zero mean so that the total momentum is not zero.
pub fn wiggle(i: usize, scale: f64) -> [f64; 3] {
    let k = i as f64;
    [
        scale * (0.3 + 0.7 * (1.7 * k + 0.3).sin()),
        scale * (2.3 * k).cos(),
        scale * (0.9 * k + 1.1).sin(),
    ]
}

/// A deterministic mass in {1, 1.25, 1.5, 1.75, 2} kg for particle `i`.
pub fn wiggle_mass(i: usize) -> f64 {
    1.0 + 0.25 * ((i * 7 + 3) % 5) as f64
}

/// A free chain of `n` particles along x, centred on the origin, `spacing` apart, joined by
/// neighbour springs of stiffness `k` at rest length; masses and velocities from
/// [`wiggle_mass`] and [`wiggle`]. No pins, no gravity, no damping.
pub fn chain<R: Real>(
    n: usize,
    spacing: f64,
    k: f64,
    speed: f64,
    kind: IntegratorKind,
    dt: f64,
) -> World<R> {
    let mut b = ModelBuilder::new();
    let x0 = -0.5 * spacing * (n - 1) as f64;
    for i in 0..n {
        let p = Particle::at([x0 + spacing * i as f64, 0.0, 0.0], wiggle_mass(i))
            .with_velocity(wiggle(i, speed));
        b.add_particle(p);
    }
    for i in 0..n - 1 {
        b.add_spring(i, i + 1, SpringParams::new(k, 0.0), None);
    }
    let (model, state) = b.finalize::<R>().expect("valid chain");
    World::new(model, state, kind, dt).expect("valid world")
}

/// A `w × h` cloth in the x–z plane at height 0 with every spring family, optional pins,
/// and gravity; `spacing` 0.02 m, particle mass 0.01 kg.
pub fn cloth<R: Real>(
    w: usize,
    h: usize,
    pins: Vec<(usize, usize)>,
    kind: IntegratorKind,
    dt: f64,
) -> World<R> {
    let mut b = ModelBuilder::new();
    b.cloth(&ClothDesc {
        name: "cloth".into(),
        origin: [0.0, 0.0, 0.0],
        u: [1.0, 0.0, 0.0],
        v: [0.0, 0.0, 1.0],
        width: w,
        height: h,
        spacing: 0.02,
        particle_mass: 0.01,
        radius: 0.0,
        structural: SpringParams::new(20.0, 0.01),
        shear: Some(SpringParams::new(5.0, 0.005)),
        bending: Some(SpringParams::new(1.0, 0.0)),
        pins,
    })
    .expect("valid cloth");
    let (model, state) = b.finalize::<R>().expect("valid model");
    let mut world = World::new(model, state, kind, dt).expect("valid world");
    world.add_force(Box::new(Gravity::earth()));
    world
}

/// Total momentum Σ m·v over the moving particles, from whole-step velocities.
pub fn momentum<R: Real>(w: &mut World<R>) -> [f64; 3] {
    let v = w.velocities();
    let m = &w.model().mass;
    let mut p = [0.0; 3];
    for (i, vi) in v.iter().enumerate() {
        if w.model().is_pinned(i) {
            continue;
        }
        let vi = to_f64::<R>(*vi);
        for c in 0..3 {
            p[c] += m[i].as_f64() * vi[c];
        }
    }
    p
}

/// Σ m·|v| at the current state: the scale of the momentum.
pub fn momentum_scale<R: Real>(w: &mut World<R>) -> f64 {
    let v = w.velocities();
    let m = &w.model().mass;
    v.iter()
        .enumerate()
        .map(|(i, vi)| m[i].as_f64() * norm(to_f64::<R>(*vi)))
        .sum()
}

/// A vector of precision R.
pub fn v3<R: Real>(a: [f64; 3]) -> Vec3<R> {
    vec3::<R>(a[0], a[1], a[2])
}
