//! The static solver against closed forms (physics.md §8): a hanging spring, a hanging
//! chain, a cloth pinned at its corners; and its refusals.

use super::*;
use crate::builder::{ClothDesc, ModelBuilder, Particle};
use crate::forces::Gravity;
use crate::integrators::IntegratorKind;
use crate::model::SpringParams;

pub(super) const G: f64 = 9.81;

/// A world of `b` under Earth's gravity.
pub(super) fn world(b: ModelBuilder) -> World<f64> {
    let (model, state) = b.finalize::<f64>().unwrap();
    let mut w = World::new(model, state, IntegratorKind::SymplecticEuler, 1e-3).unwrap();
    w.add_force(Box::new(Gravity::earth()));
    w
}

/// Settings with `tolerance` and the default cap.
pub(super) fn settings(tolerance: f64) -> StaticSettings {
    StaticSettings {
        tolerance,
        max_iterations: None,
    }
}

/// A chain of `n` masses `m` below a pin at the origin, springs of `k` and rest length 1,
/// laid out sideways (far from rest: each spring must swing down and stretch).
fn chain(n: usize, m: f64, k: f64) -> World<f64> {
    let mut b = ModelBuilder::new();
    let mut prev = b.add_particle(Particle::at([0.0, 0.0, 0.0], m).pinned());
    for i in 1..=n {
        let p = b.add_particle(Particle::at([i as f64 * 0.7, 0.1 * i as f64, 0.0], m));
        b.add_spring(prev, p, SpringParams::new(k, 0.0), Some(1.0));
        prev = p;
    }
    world(b)
}

#[test]
fn one_spring_stretches_by_mg_over_k_by_both_methods() {
    // physics.md §8: at rest k·e = m·g, e = mg/k, straight below the pin.
    let (m, k, tol) = (0.3, 40.0, 1e-9);
    for method in [StaticMethod::Newton, StaticMethod::Damped] {
        let mut w = chain(1, m, k);
        let r = solve(&mut w, method, &settings(tol)).unwrap();
        assert!(r.converged, "{method:?}: {r:?}");
        assert!(r.residual <= tol);
        let p = r.positions[1];
        let e = -p[1] - 1.0;
        // A residual force of at most tol moves the mass by at most tol/k along the spring
        // and tol·L/(mg) across it.
        assert!((e - m * G / k).abs() <= tol / k * 1.01, "{method:?}: {e}");
        assert!(
            p[0].abs() <= tol * (1.0 + e) / (m * G) * 1.01,
            "{method:?}: {p:?}"
        );
        // The world is left at the rest state, at rest, at its own time and integrator.
        assert_eq!(w.positions()[1].to_array(), p);
        assert_eq!(w.velocities()[1].to_array(), [0.0; 3]);
        assert_eq!(w.time(), 0.0);
        assert_eq!(w.integrator(), IntegratorKind::SymplecticEuler);
        assert_eq!(w.dt(), 1e-3);
    }
}

#[test]
fn each_spring_of_a_chain_carries_the_weight_below_it() {
    // Spring j (from the pin, 1-based) holds the n − j + 1 masses below it: e_j = (n−j+1)·mg/k.
    let (n, m, k, tol) = (8, 0.05, 25.0, 1e-9);
    for method in [StaticMethod::Newton, StaticMethod::Damped] {
        let mut w = chain(n, m, k);
        let r = solve(&mut w, method, &settings(tol)).unwrap();
        assert!(r.converged, "{method:?}: {r:?}");
        for j in 1..=n {
            let (a, b) = (DVec3::from(r.positions[j - 1]), DVec3::from(r.positions[j]));
            let e = (b - a).length() - 1.0;
            let expect = (n - j + 1) as f64 * m * G / k;
            // Each spring's tension is off by at most the residuals below it: n·tol.
            assert!(
                (e - expect).abs() <= n as f64 * tol / k,
                "{method:?} spring {j}: {e} vs {expect}"
            );
        }
    }
}

fn corner_cloth(n: usize) -> World<f64> {
    let mut b = ModelBuilder::new();
    b.cloth(&ClothDesc {
        pins: vec![(0, 0), (n - 1, 0), (0, n - 1), (n - 1, n - 1)],
        structural: SpringParams::new(50.0, 0.0),
        shear: Some(SpringParams::new(20.0, 0.0)),
        bending: None,
        ..ClothDesc::bench(n)
    })
    .unwrap();
    world(b)
}

#[test]
fn a_cloth_pinned_at_its_corners_sags_to_one_state_by_both_methods() {
    let tol = 1e-8;
    let mut wn = corner_cloth(12);
    let newton = solve(&mut wn, StaticMethod::Newton, &settings(tol)).unwrap();
    let mut wd = corner_cloth(12);
    let damped = solve(&mut wd, StaticMethod::Damped, &settings(tol)).unwrap();
    for r in [&newton, &damped] {
        assert!(r.converged && r.residual <= tol, "{r:?}");
    }
    // It sags: the middle is well below the pins.
    let mid = 6 * 12 + 6;
    assert!(
        newton.positions[mid][1] < -0.005,
        "{:?}",
        newton.positions[mid]
    );
    // The same rest state: the smallest spring stiffness mode of this cloth is well above
    // 1 N/m, so a residual of tol puts each particle within ~tol·n²/1 N/m of it.
    let far = newton
        .positions
        .iter()
        .zip(&damped.positions)
        .map(|(a, b)| (DVec3::from(*a) - DVec3::from(*b)).length())
        .fold(0.0, f64::max);
    assert!(far < 1e-5, "the methods' rest states differ by {far} m");
    let du = (newton.potential_energy - damped.potential_energy).abs();
    assert!(du <= 1e-9 * newton.potential_energy.abs(), "{du}");
    // Newton's iterations are few, and far fewer than the relaxation's steps.
    assert!(newton.iterations <= 50, "{newton:?}");
    assert!(
        damped.iterations >= 10 * newton.iterations,
        "{} steps against {} iterations",
        damped.iterations,
        newton.iterations
    );
}

#[test]
fn a_scene_without_pin_or_collider_is_refused_before_solving() {
    let mut b = ModelBuilder::new();
    let a = b.add_particle(Particle::at([0.0, 0.0, 0.0], 1.0));
    let c = b.add_particle(Particle::at([1.0, 0.0, 0.0], 1.0));
    b.add_spring(a, c, SpringParams::new(10.0, 0.0), None);
    let mut w = world(b);
    for method in [StaticMethod::Newton, StaticMethod::Damped] {
        let err = solve(&mut w, method, &settings(1e-6)).unwrap_err();
        assert_eq!(
            err.to_string(),
            "solve: the scene has no pinned particle and no collider: a net force of 19.6200 N pulls it (gravity?), so it falls forever and has no rest state; pin a particle or add a collider"
        );
    }
    // Without gravity the same pair is at rest where it is.
    let mut b = ModelBuilder::new();
    let a = b.add_particle(Particle::at([0.0, 0.0, 0.0], 1.0));
    let c = b.add_particle(Particle::at([1.0, 0.0, 0.0], 1.0));
    b.add_spring(a, c, SpringParams::new(10.0, 0.0), None);
    let (model, state) = b.finalize::<f64>().unwrap();
    let mut w = World::new(model, state, IntegratorKind::Leapfrog, 1e-3).unwrap();
    let r = solve(&mut w, StaticMethod::Newton, &settings(1e-6)).unwrap();
    assert!(r.converged && r.iterations == 0, "{r:?}");
}

#[test]
fn a_group_held_by_no_pin_is_named() {
    let mut b = ModelBuilder::new();
    let pin = b.add_particle(Particle::at([0.0, 0.0, 0.0], 1.0).pinned());
    let a = b.add_particle(Particle::at([1.0, 0.0, 0.0], 1.0));
    b.add_spring(pin, a, SpringParams::new(10.0, 0.0), None);
    let c = b.add_particle(Particle::at([3.0, 0.0, 0.0], 1.0));
    let d = b.add_particle(Particle::at([4.0, 0.0, 0.0], 1.0));
    b.add_spring(c, d, SpringParams::new(10.0, 0.0), None);
    let mut w = world(b);
    let err = solve(&mut w, StaticMethod::Damped, &settings(1e-6)).unwrap_err();
    assert_eq!(
        err.to_string(),
        "solve: particle 2 and the 1 free particles joined to it by springs are held by no pin and no collider: a net force of 19.6200 N pulls them, so they fall forever and have no rest state; pin one of them, join them to a pin or add a collider"
    );
}

#[test]
fn a_solve_stopped_by_its_cap_says_the_residual_it_reached() {
    let mut w = chain(8, 0.05, 25.0);
    let s = StaticSettings {
        tolerance: 1e-9,
        max_iterations: Some(2),
    };
    let r = solve(&mut w, StaticMethod::Newton, &s).unwrap();
    assert!(
        !r.converged && r.iterations == 2 && r.residual > 1e-9,
        "{r:?}"
    );
    let msg = r.check(1e-9).unwrap_err().to_string();
    let expect = format!(
        "newton: did not converge in 2 iterations: the residual reached {:.3e} N (particle {}), above the tolerance 1e-9 N; raise --max-iterations or the tolerance",
        r.residual, r.residual_particle
    );
    assert_eq!(msg, expect);
    let r = solve(&mut w, StaticMethod::Damped, &s).unwrap();
    assert!(!r.converged && r.iterations == 2, "{r:?}");
    assert!(
        r.check(1e-9)
            .unwrap_err()
            .to_string()
            .starts_with("damped: did not converge in 2 steps: the residual reached ")
    );
}

#[test]
fn bad_settings_and_names_are_refused() {
    let mut w = chain(1, 1.0, 10.0);
    for tol in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let err = solve(&mut w, StaticMethod::Newton, &settings(tol)).unwrap_err();
        assert_eq!(
            err.to_string(),
            format!("solve tolerance: must be a finite force in newtons > 0, got {tol}")
        );
    }
    let s = StaticSettings {
        tolerance: 1e-6,
        max_iterations: Some(0),
    };
    let err = solve(&mut w, StaticMethod::Damped, &s).unwrap_err();
    assert_eq!(
        err.to_string(),
        "solve max_iterations: must be at least 1, got 0"
    );
    let err = StaticMethod::from_name("gradient").unwrap_err();
    assert_eq!(
        err.to_string(),
        "unknown static method 'gradient'; expected one of: damped, newton"
    );
}
