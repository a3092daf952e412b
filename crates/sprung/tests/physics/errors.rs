//! Bad inputs give clear errors, never a panic, and leave the world as it was; a blow-up is
//! reported as `Error::Unstable` naming the step and the particle.

use crate::common::{oscillator, v3};
use sprung::control::Discontinuity;
use sprung::{
    ClothDesc, Error, IntegratorKind, ModelBuilder, Particle, RopeDesc, ScheduledEvent,
    SpringParams, VelocityDamping, World,
};

fn assert_mentions(err: &Error, words: &[&str]) {
    let msg = err.to_string();
    for w in words {
        assert!(msg.contains(w), "message {msg:?} does not mention {w:?}");
    }
}

fn two_particles() -> ModelBuilder {
    let mut b = ModelBuilder::new();
    b.add_particle(Particle::at([0.0; 3], 1.0));
    b.add_particle(Particle::at([1.0, 0.0, 0.0], 1.0));
    b
}

#[test]
fn zero_or_negative_or_nan_mass_is_rejected() {
    for m in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let mut b = ModelBuilder::new();
        b.add_particle(Particle::at([0.0; 3], 1.0));
        b.add_particle(Particle::at([1.0, 0.0, 0.0], m));
        let err = b.finalize::<f64>().unwrap_err();
        assert_mentions(&err, &["particle 1 mass", "positive"]);
    }
}

#[test]
fn spring_to_a_missing_particle_or_to_itself_is_rejected() {
    let mut b = two_particles();
    b.add_spring(0, 5, SpringParams::new(1.0, 0.0), None);
    let err = b.finalize::<f64>().unwrap_err();
    assert!(
        matches!(
            err,
            Error::OutOfRange {
                index: 5,
                count: 2,
                ..
            }
        ),
        "{err:?}"
    );
    assert_mentions(&err, &["spring 0", "5", "out of range", "2"]);

    let mut b = two_particles();
    b.add_spring(0, 1, SpringParams::new(1.0, 0.0), None);
    b.add_spring(1, 1, SpringParams::new(1.0, 0.0), None);
    let err = b.finalize::<f64>().unwrap_err();
    assert_mentions(&err, &["spring 1", "particle 1", "itself"]);

    let mut b = two_particles();
    b.add_spring(0, 1, SpringParams::new(-3.0, 0.0), None);
    assert_mentions(
        &b.finalize::<f64>().unwrap_err(),
        &["spring 0 stiffness", ">= 0"],
    );
}

#[test]
fn non_positive_dt_is_rejected_by_world_new_and_set_dt() {
    for dt in [0.0, -0.01, f64::NAN, f64::INFINITY] {
        let (model, state) = two_particles().finalize::<f64>().unwrap();
        let err = World::new(model, state, IntegratorKind::Leapfrog, dt)
            .err()
            .expect("an error");
        assert_mentions(&err, &["dt", "positive"]);
        for kind in IntegratorKind::ALL {
            let mut w = oscillator::<f64>(kind, 1.0, 1.0, 1.0, 0.01);
            w.step_n(3).unwrap();
            let (x, v) = (w.positions().to_vec(), w.velocities());
            let err = w.set_dt(dt).unwrap_err();
            assert_mentions(&err, &["dt", "positive"]);
            assert_eq!(w.dt(), 0.01, "{kind}: dt changed by a rejected set_dt");
            assert_eq!(w.positions(), &x[..]);
            assert!((w.velocities()[1] - v[1]).length() < 1e-15, "{kind}");
        }
    }
}

#[test]
fn state_of_another_size_is_rejected() {
    let (model, _) = two_particles().finalize::<f64>().unwrap();
    let mut b = two_particles();
    b.add_particle(Particle::at([2.0, 0.0, 0.0], 1.0));
    let (_, state3) = b.finalize::<f64>().unwrap();
    let err = World::new(model, state3, IntegratorKind::Euler, 0.01)
        .err()
        .expect("an error");
    assert_mentions(&err, &["state", "3", "2"]);
}

#[test]
fn unknown_integrator_name_lists_the_allowed_names() {
    let err = IntegratorKind::from_name("rk5").unwrap_err();
    assert_mentions(&err, &["unknown integrator", "rk5"]);
    for name in IntegratorKind::names() {
        assert_mentions(&err, &[name]);
        assert_eq!(IntegratorKind::from_name(name).unwrap().name(), name);
    }
    assert!(
        IntegratorKind::from_name("Leapfrog").is_err(),
        "names are exact"
    );
}

#[test]
fn damping_drag_out_of_range_is_rejected() {
    let mut w = oscillator::<f64>(IntegratorKind::Leapfrog, 1.0, 1.0, 1.0, 0.01);
    w.set_damping(VelocityDamping::Exact(0.5)).unwrap();
    for bad in [
        VelocityDamping::Exact(1.0),
        VelocityDamping::Exact(-0.1),
        VelocityDamping::Exact(f64::NAN),
        VelocityDamping::Linear(-1.0),
        VelocityDamping::Linear(f64::INFINITY),
    ] {
        let err = w.set_damping(bad).unwrap_err();
        assert_mentions(&err, &["damping drag"]);
        assert_eq!(
            w.damping(),
            VelocityDamping::Exact(0.5),
            "a rejected damping was kept"
        );
    }
    assert_mentions(
        &w.set_damping(VelocityDamping::Exact(1.5)).unwrap_err(),
        &["[0, 1)"],
    );
    let err = VelocityDamping::from_name("cubic", 0.1).unwrap_err();
    assert_mentions(&err, &["cubic", "exact", "linear"]);
    assert!(VelocityDamping::from_name("exact", 2.0).is_err());
}

#[test]
fn impulse_teleport_and_events_on_a_missing_particle_are_rejected() {
    let mut w = oscillator::<f64>(IntegratorKind::Verlet, 1.0, 1.0, 1.0, 0.01);
    let x = w.positions().to_vec();
    let errs = [
        w.apply_impulse(7, [1.0, 0.0, 0.0]).unwrap_err(),
        w.teleport(2, [1.0, 0.0, 0.0]).unwrap_err(),
        w.queue_impulse(9, [1.0, 0.0, 0.0]).unwrap_err(),
        w.queue_teleport(9, [1.0, 0.0, 0.0]).unwrap_err(),
    ];
    for err in &errs {
        assert!(matches!(err, Error::OutOfRange { count: 2, .. }), "{err:?}");
        assert_mentions(err, &["particle", "out of range", "there are 2"]);
    }
    let ev = ScheduledEvent {
        time: 0.1,
        particles: vec![0, 4],
        what: Discontinuity::Impulse([1.0; 3]),
    };
    assert_mentions(&w.schedule(ev).unwrap_err(), &["event particle", "4"]);
    // Non-finite vectors and times.
    assert_mentions(
        &w.apply_impulse(1, [f64::NAN, 0.0, 0.0]).unwrap_err(),
        &["impulse", "finite"],
    );
    assert_mentions(
        &w.teleport(1, [0.0, f64::INFINITY, 0.0]).unwrap_err(),
        &["teleport", "finite"],
    );
    let ev = ScheduledEvent {
        time: f64::NAN,
        particles: vec![1],
        what: Discontinuity::Teleport([0.0; 3]),
    };
    assert_mentions(&w.schedule(ev).unwrap_err(), &["event time", "finite"]);
    assert_eq!(w.positions(), &x[..], "a rejected call changed the state");
    w.step_n(10).unwrap();
}

#[test]
fn set_positions_and_velocities_with_the_wrong_length_or_a_nan_are_rejected() {
    let mut w = oscillator::<f64>(IntegratorKind::Leapfrog, 1.0, 1.0, 1.0, 0.01);
    w.step_n(5).unwrap();
    let x = w.positions().to_vec();
    let v = w.velocities();
    let three = vec![v3::<f64>([0.0; 3]); 3];
    assert_mentions(
        &w.set_positions(&three).unwrap_err(),
        &["positions", "expected 2", "got 3"],
    );
    assert_mentions(
        &w.set_velocities(&three[..1]).unwrap_err(),
        &["velocities", "expected 2", "got 1"],
    );
    let mut bad = x.clone();
    bad[1].y = f64::NAN;
    assert_mentions(
        &w.set_positions(&bad).unwrap_err(),
        &["position of particle 1", "finite"],
    );
    let mut badv = v.clone();
    badv[1].z = f64::INFINITY;
    assert_mentions(
        &w.set_velocities(&badv).unwrap_err(),
        &["velocity of particle 1", "finite"],
    );
    assert_eq!(w.positions(), &x[..]);
    assert!((w.velocities()[1] - v[1]).length() < 1e-15);
}

#[test]
fn builder_body_errors_are_clear() {
    let rope = RopeDesc {
        name: "r".into(),
        start: [0.0; 3],
        end: [1.0, 0.0, 0.0],
        segments: 0,
        particle_mass: 1.0,
        radius: 0.0,
        stretch: SpringParams::new(1.0, 0.0),
        bending: None,
        pin_start: false,
        pin_end: false,
    };
    assert_mentions(
        &ModelBuilder::new().rope(&rope).unwrap_err(),
        &["rope 'r' segments", "at least 1"],
    );
    let cloth = ClothDesc {
        name: "c".into(),
        origin: [0.0; 3],
        u: [1.0, 0.0, 0.0],
        v: [0.0, 0.0, 1.0],
        width: 4,
        height: 3,
        spacing: 0.1,
        particle_mass: 0.1,
        radius: 0.0,
        structural: SpringParams::new(1.0, 0.0),
        shear: None,
        bending: None,
        pins: vec![(4, 0)],
    };
    assert_mentions(
        &ModelBuilder::new().cloth(&cloth).unwrap_err(),
        &["pin (4, 0)", "outside"],
    );
    let narrow = ClothDesc {
        width: 1,
        pins: vec![],
        ..cloth.clone()
    };
    assert_mentions(
        &ModelBuilder::new().cloth(&narrow).unwrap_err(),
        &["at least 2"],
    );
    let flat = ClothDesc {
        u: [0.0; 3],
        pins: vec![],
        ..cloth
    };
    assert_mentions(
        &ModelBuilder::new().cloth(&flat).unwrap_err(),
        &["non-zero direction"],
    );
}

/// Runs until the first error and returns it (panics if none within `max` steps).
fn run_to_error(w: &mut World<f64>, max: u64) -> Error {
    // Followed to its overflow: the runaway check, which stops it earlier, is off.
    w.set_runaway_check(None).unwrap();
    for _ in 0..max {
        if let Err(e) = w.step() {
            return e;
        }
    }
    panic!("no error after {max} steps");
}

#[test]
fn blow_up_is_reported_as_unstable_naming_the_step_and_particle() {
    // Particle 0 rests on its own; particles 1 and 2 are free and joined by a spring with
    // ω·dt = 3 > 2 (ω² = k/μ, μ = ½ kg): they blow up together, particle 1 first in order.
    let mut b = ModelBuilder::new();
    b.add_particle(Particle::at([5.0, 0.0, 0.0], 1.0));
    b.add_particle(Particle::at([0.0; 3], 1.0));
    b.add_particle(Particle::at([1.1, 0.0, 0.0], 1.0));
    let dt = 0.01;
    let k = 0.5 * (3.0 / dt) * (3.0 / dt);
    b.add_spring(1, 2, SpringParams::new(k, 0.0), Some(1.0));
    let (model, state) = b.finalize::<f64>().unwrap();
    let mut w = World::new(model, state, IntegratorKind::SymplecticEuler, dt).unwrap();
    let err = run_to_error(&mut w, 10_000);
    let Error::Unstable {
        step,
        particle,
        t,
        quantity,
    } = err.clone()
    else {
        panic!("expected Error::Unstable, got {err:?}");
    };
    assert_eq!(step, w.steps(), "the step at which it happened");
    assert!((t - step as f64 * dt).abs() < 1e-9);
    assert_eq!(particle, 1, "the first particle that went non-finite");
    assert!(quantity == "position" || quantity == "velocity");
    // Growth |λ| ≈ 6.85 per step: it cannot overflow before |d| passes 1e100 (n >= 119).
    assert!(
        step > 100,
        "reported at step {step}, too early for a growth of 6.85 per step"
    );
    assert_mentions(
        &err,
        &[
            "unstable",
            &format!("step {step}"),
            &format!("particle {particle}"),
            "dt",
        ],
    );
    assert_eq!(
        w.positions()[0],
        v3::<f64>([5.0, 0.0, 0.0]),
        "the resting particle moved"
    );
}

#[test]
fn blow_up_names_a_moving_particle_and_never_moves_a_pinned_one() {
    // A pinned anchor (particle 0) with a bob (particle 1) at ω·dt = 3. Forces do not move
    // a pinned particle (physics.md §1, w = 0): when the bob's spring force overflows to NaN
    // the anchor must still have zero velocity, and the error must name the bob.
    let mut w = oscillator::<f64>(IntegratorKind::SymplecticEuler, 300.0, 1.0, 1.0, 0.01);
    let err = run_to_error(&mut w, 10_000);
    let Error::Unstable { particle, .. } = err else {
        panic!("expected Unstable, got {err:?}")
    };
    let v0 = w.state().v[0];
    assert!(
        v0.is_finite() && v0.length() == 0.0,
        "pinned anchor got velocity {v0:?}"
    );
    assert!(
        w.positions()[0].is_finite(),
        "pinned anchor moved to {:?}",
        w.positions()[0]
    );
    assert_eq!(
        particle, 1,
        "Unstable names particle {particle}, which is pinned"
    );
}
