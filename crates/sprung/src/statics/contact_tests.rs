//! Newton's method with colliders (physics.md §8.3): closed forms on a frictionless incline
//! and under a lifting spring, the particle radius kept off the ground, agreement with
//! damping where the rest state does not depend on friction, and the refusal of a moving
//! collider.

use glam::DVec3;

use super::*;
use crate::builder::{LatticeDesc, ModelBuilder, Particle};
use crate::collide::{Collider, Material, Shape};
use crate::model::SpringParams;

use super::tests::{G, settings, world};

fn both(make: impl Fn() -> World<f64>, tol: f64) -> (StaticResult, StaticResult) {
    let mut wn = make();
    let newton = solve(&mut wn, StaticMethod::Newton, &settings(tol)).unwrap();
    let mut wd = make();
    let damped = solve(&mut wd, StaticMethod::Damped, &settings(tol)).unwrap();
    for r in [&newton, &damped] {
        assert!(r.converged && r.residual <= tol, "{r:?}");
    }
    (newton, damped)
}

fn farthest(a: &StaticResult, b: &StaticResult) -> f64 {
    a.positions
        .iter()
        .zip(&b.positions)
        .map(|(p, q)| (DVec3::from(*p) - DVec3::from(*q)).length())
        .fold(0.0, f64::max)
}

/// A particle of radius `r` on a spring from a pin up an incline of angle `theta`, both a
/// radius off the surface, the particle `start` metres down the slope from the pin.
fn incline(theta: f64, r: f64, start: f64, friction: f64) -> World<f64> {
    let n = DVec3::new(-theta.sin(), theta.cos(), 0.0);
    let up = DVec3::new(theta.cos(), theta.sin(), 0.0);
    let mut b = ModelBuilder::new();
    let pin = n * r + up * 2.0;
    let mut p = Particle::at(pin.to_array(), 0.2).pinned();
    p.radius = r;
    let a = b.add_particle(p);
    let mut q = Particle::at((pin - up * start).to_array(), 0.2);
    q.radius = r;
    let c = b.add_particle(q);
    b.add_spring(a, c, SpringParams::new(40.0, 0.0), Some(1.0));
    let mut w = world(b);
    let plane = Shape::plane([0.0; 3], n.to_array()).unwrap();
    let slope = Collider::new("slope", plane).with_material(Material::new(0.0, friction));
    w.add_collider(slope).unwrap();
    w
}

#[test]
fn a_particle_on_a_frictionless_incline_stretches_its_spring_by_mg_sin_theta_over_k() {
    // At rest on the incline the spring along the slope carries the weight's component
    // along it: k·e = m·g·sin θ; the centre stays a radius off the surface.
    let (theta, r, k, m, tol) = (0.35f64, 0.05, 40.0, 0.2, 1e-9);
    let (newton, damped) = both(|| incline(theta, r, 1.3, 0.0), tol);
    let n = DVec3::new(-theta.sin(), theta.cos(), 0.0);
    let up = DVec3::new(theta.cos(), theta.sin(), 0.0);
    for res in [&newton, &damped] {
        let (pin, p) = (DVec3::from(res.positions[0]), DVec3::from(res.positions[1]));
        assert!((p.dot(n) - r).abs() <= 1e-12, "{p:?}");
        let e = (pin - p).dot(up) - 1.0;
        // A residual of tol along the slope moves it by tol/k.
        assert!((e - m * G * theta.sin() / k).abs() <= tol / k * 1.01, "{e}");
    }
    assert!(farthest(&newton, &damped) <= 2.0 * tol / k, "{newton:?}");
}

#[test]
fn newton_finds_the_frictionless_rest_state_whatever_the_friction() {
    // Friction μ = 0.5 > tan θ could hold the particle anywhere in its cone; Newton takes
    // the collider as frictionless and finds the one rest state without friction.
    let (theta, r, k, m, tol) = (0.35f64, 0.05, 40.0, 0.2, 1e-9);
    let mut w = incline(theta, r, 1.3, 0.5);
    let res = solve(&mut w, StaticMethod::Newton, &settings(tol)).unwrap();
    assert!(res.converged, "{res:?}");
    let up = DVec3::new(theta.cos(), theta.sin(), 0.0);
    let e = (DVec3::from(res.positions[0]) - DVec3::from(res.positions[1])).dot(up) - 1.0;
    assert!((e - m * G * theta.sin() / k).abs() <= tol / k * 1.01, "{e}");
}

#[test]
fn a_spring_that_lifts_a_particle_off_the_ground_releases_it() {
    // The particle starts on the ground, but the spring pulls harder than gravity: at rest
    // it hangs at 1 − L − mg/k, off the ground, by both methods.
    let (k, m, tol) = (100.0, 0.1, 1e-9);
    let make = || {
        let mut b = ModelBuilder::new();
        let a = b.add_particle(Particle::at([0.0, 1.0, 0.0], m).pinned());
        let mut q = Particle::at([0.1, 0.02, 0.0], m);
        q.radius = 0.02;
        let c = b.add_particle(q);
        b.add_spring(a, c, SpringParams::new(k, 0.0), Some(0.5));
        let mut w = world(b);
        let ground = Shape::plane([0.0; 3], [0.0, 1.0, 0.0]).unwrap();
        w.add_collider(Collider::new("ground", ground)).unwrap();
        w
    };
    let (newton, damped) = both(make, tol);
    for res in [&newton, &damped] {
        let p = res.positions[1];
        assert!((p[1] - (0.5 - m * G / k)).abs() <= tol / k * 1.01, "{p:?}");
        assert!(p[0].abs() <= 1e-9, "{p:?}");
    }
}

fn soft_cube() -> World<f64> {
    let mut b = ModelBuilder::new();
    b.lattice(&LatticeDesc {
        name: "cube".into(),
        origin: [0.0, 0.08, 0.0],
        size: [3, 3, 3],
        spacing: 0.1,
        particle_mass: 0.01,
        radius: 0.02,
        velocity: [0.0; 3],
        structural: Some(SpringParams::new(300.0, 0.0)),
        shear: Some(SpringParams::new(100.0, 0.0)),
        bending: None,
        jitter: 0.0,
    })
    .unwrap();
    let mut w = world(b);
    let ground = Shape::plane([0.0; 3], [0.0, 1.0, 0.0]).unwrap();
    w.add_collider(Collider::new("ground", ground)).unwrap();
    w
}

#[test]
fn a_soft_cube_rests_on_the_ground_a_radius_up_by_both_methods() {
    let tol = 1e-9;
    let (newton, damped) = both(soft_cube, tol);
    // The bottom layer (j = 0) rests on the ground, a radius up; the cube squats under
    // its weight, so the top layer is below its unloaded height 0.2 + r.
    for res in [&newton, &damped] {
        for (idx, p) in res.positions.iter().enumerate() {
            let j = (idx / 3) % 3;
            assert!(p[1] >= 0.02 - 1e-12, "{idx}: {p:?}");
            if j == 0 {
                assert!((p[1] - 0.02).abs() <= 1e-12, "{idx}: {p:?}");
            }
        }
        let top = res.positions.iter().map(|p| p[1]).fold(0.0, f64::max);
        assert!(top < 0.22 && top > 0.2, "{top}");
    }
    // The same rest state: the softest constrained mode of the cube is far stiffer than
    // tol/1e-7 m.
    let far = farthest(&newton, &damped);
    assert!(far < 1e-7, "the methods' rest states differ by {far} m");
}

#[test]
fn a_rope_draped_over_a_frictionless_sphere_rests_the_same_by_both_methods() {
    // Pinned at both ends below the top of a sphere, it lies over it; without friction the
    // rest state is one, and every particle stays a radius off the sphere.
    let tol = 1e-9;
    let (rad, centre) = (0.5, DVec3::new(0.0, -0.3, 0.0));
    let make = || {
        let mut b = ModelBuilder::new();
        let n = 21;
        let mut prev = b.add_particle(Particle::at([-1.0, 0.0, 0.0], 0.02).pinned());
        for i in 1..n {
            let x = -1.0 + 2.0 * i as f64 / n as f64;
            let mut p = Particle::at([x, 0.4, 0.0], 0.02);
            p.radius = 0.01;
            if i == n - 1 {
                p.x = [1.0, 0.0, 0.0];
                p.pinned = true;
            }
            let q = b.add_particle(p);
            b.add_spring(prev, q, SpringParams::new(200.0, 0.0), Some(0.1));
            prev = q;
        }
        let mut w = world(b);
        let ball = Shape::sphere(centre.to_array(), rad).unwrap();
        w.add_collider(Collider::new("ball", ball)).unwrap();
        w
    };
    let (newton, damped) = both(make, tol);
    let mut on = 0;
    for res in [&newton, &damped] {
        for p in &res.positions[1..res.positions.len() - 1] {
            let d = (DVec3::from(*p) - centre).length() - rad;
            assert!(d >= 0.01 - 1e-12, "{p:?}: {d}");
            on += usize::from(d <= 0.01 + 1e-12);
        }
    }
    assert!(on >= 4, "only {on} particles on the sphere");
    let far = farthest(&newton, &damped);
    assert!(far < 1e-7, "the methods' rest states differ by {far} m");
}

#[test]
fn a_moving_collider_is_refused_by_newton_by_name_and_shape() {
    let mut w = soft_cube();
    let ball = Shape::sphere([0.0, -1.0, 0.0], 0.5).unwrap();
    let keys = vec![(0.0, [0.0; 3]), (1.0, [1.0, 0.0, 0.0])];
    let moving = Collider::new("wrecker", ball).with_keyframes(keys).unwrap();
    w.add_collider(moving).unwrap();
    let err = solve(&mut w, StaticMethod::Newton, &settings(1e-6)).unwrap_err();
    assert_eq!(
        err.to_string(),
        "newton: collider 1 'wrecker' (sphere) moves along keyframes, so there is no one surface for a rest state to lie on; Newton's method takes fixed colliders only: remove its keyframes or use the damped method"
    );
}
