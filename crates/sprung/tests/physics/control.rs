//! Control forces (physics.md §4): constant, keyframed with linear interpolation, and a
//! Rust closure — against closed forms, with their work counted as energy put in.

use sprung::forces::{ControlForce, ControlProfile};
use sprung::{IntegratorKind, ModelBuilder, Particle, Vec3, Vector3, World};

fn free_particle(kind: IntegratorKind, mass: f64, dt: f64) -> World<f64> {
    let mut b = ModelBuilder::new();
    b.add_particle(Particle::at([0.0, 0.0, 0.0], mass));
    let (model, state) = b.finalize::<f64>().unwrap();
    World::new(model, state, kind, dt).unwrap()
}

#[test]
fn a_constant_force_accelerates_a_particle_as_f_over_m_and_its_work_is_injected() {
    // x(t) = F·t²/(2m); velocity Verlet and RK4 are exact for constant acceleration.
    let (m, f) = (2.0, [3.0, -1.0, 0.5]);
    for kind in [
        IntegratorKind::VelocityVerlet,
        IntegratorKind::Rk4,
        IntegratorKind::Leapfrog,
    ] {
        let mut w = free_particle(kind, m, 0.01);
        w.add_control_force(ControlForce::constant(vec![0], f))
            .unwrap();
        w.step_n(100).unwrap();
        let t = w.time();
        let x = w.positions()[0];
        for (xc, fc) in x.to_array().into_iter().zip(f) {
            let exact = fc * t * t / (2.0 * m);
            assert!((xc - exact).abs() < 1e-12, "{kind}: {x:?}");
        }
        // The work F·Δx is what the force put in, and it is all kinetic energy now.
        let e = w.energy();
        let work: f64 = x
            .to_array()
            .into_iter()
            .zip(f)
            .map(|(xc, fc)| xc * fc)
            .sum();
        assert!(
            (e.injected - work).abs() < 1e-9 * work,
            "{kind}: injected {} vs work {work}",
            e.injected
        );
        assert!(
            (e.kinetic - work).abs() < 1e-9 * work,
            "{kind}: kinetic {}",
            e.kinetic
        );
        assert!(w.adds_energy());
    }
}

#[test]
fn keyframes_interpolate_linearly_and_hold_outside_their_range() {
    // F(t) = F1·t/T on [0, T], then held at F1: x(t) = F1·t³/(6mT) up to T.
    // RK4 integrates a cubic exactly when the keyframe is met at a step boundary.
    let (m, f1, big_t) = (1.5, 6.0, 1.0);
    let mut w = free_particle(IntegratorKind::Rk4, m, 0.01);
    let keys = vec![(0.0, [0.0, 0.0, 0.0]), (big_t, [f1, 0.0, 0.0])];
    w.add_control_force(ControlForce::keyframes(vec![0], keys).unwrap())
        .unwrap();
    w.step_n(100).unwrap();
    let x_at_t = w.positions()[0].x;
    let exact = f1 * big_t.powi(3) / (6.0 * m);
    assert!((x_at_t - exact).abs() < 1e-12, "{x_at_t} vs {exact}");
    // Held after the last key: constant acceleration from there on.
    let v_at_t = f1 * big_t / (2.0 * m);
    w.step_n(50).unwrap();
    let s = w.time() - big_t;
    let exact = exact + v_at_t * s + f1 * s * s / (2.0 * m);
    assert!((w.positions()[0].x - exact).abs() < 1e-12);
    assert_eq!(
        sprung::forces::interpolate(&[(1.0, [2.0; 3]), (3.0, [4.0; 3])], 2.5),
        [3.5; 3]
    );
    assert_eq!(
        sprung::forces::interpolate(&[(1.0, [2.0; 3]), (3.0, [4.0; 3])], -1.0),
        [2.0; 3]
    );
}

#[test]
fn a_closure_force_can_be_a_spring_and_gives_harmonic_motion() {
    // F = −k·x through a closure: x(t) = A·cos(ωt) with ω = sqrt(k/m).
    let (m, k, a): (f64, f64, f64) = (1.0, 4.0, 0.3);
    let omega = (k / m).sqrt();
    let mut b = ModelBuilder::new();
    b.add_particle(Particle::at([a, 0.0, 0.0], m));
    let (model, state) = b.finalize::<f64>().unwrap();
    let mut w = World::new(model, state, IntegratorKind::Rk4, 1e-3).unwrap();
    let closure = move |_t: f64, _i: usize, x: Vec3<f64>, _v: Vec3<f64>| -> Vec3<f64> { x * -k };
    w.add_control_force(ControlForce::closure(vec![0], Box::new(closure)))
        .unwrap();
    w.step_n(2000).unwrap();
    let exact = a * (omega * w.time()).cos();
    assert!(
        (w.positions()[0].x - exact).abs() < 1e-10,
        "{} vs {exact}",
        w.positions()[0].x
    );
    assert!(matches!(
        w.forces().control()[0].profile,
        ControlProfile::Closure(_)
    ));
}

#[test]
fn control_forces_are_checked() {
    let err = ControlForce::<f64>::keyframes(vec![0], vec![(1.0, [0.0; 3]), (1.0, [1.0; 3])])
        .unwrap_err();
    assert!(
        err.to_string().contains("times must increase strictly"),
        "{err}"
    );
    assert!(
        ControlForce::<f64>::keyframes(vec![0], vec![])
            .unwrap_err()
            .to_string()
            .contains("at least one")
    );
    let mut w = free_particle(IntegratorKind::Leapfrog, 1.0, 0.01);
    let err = w
        .add_control_force(ControlForce::constant(vec![3], [1.0, 0.0, 0.0]))
        .unwrap_err();
    assert!(
        err.to_string()
            .contains("index 3 is out of range (there are 1)"),
        "{err}"
    );
}
