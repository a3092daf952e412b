//! Changing dt (physics.md §2: "Leapfrog and Verlet assume a fixed dt"; Verlet's "Change of
//! step dt → dt' (keep position and velocity)").
//!
//! physics.md gives p_old' = p_now·(dt − dt')/dt + p_old·dt'/dt, which keeps the *half-step*
//! velocity (p_now − p_old)/dt: the whole-step velocity then jumps by a·(dt − dt')/2, an
//! O(dt) error that makes a run with a change of dt first order (and free fall inexact).
//! The engine instead rebuilds p_old from the whole-step velocity,
//! p_old' = p_now − v·dt' + a·dt'²/2, exactly as at the start. These tests check the
//! engine's version: velocity kept, free fall exact, second order.

use crate::common::{assert_order, oscillator, oscillator_error};
use sprung::forces::Gravity;
use sprung::{IntegratorKind, ModelBuilder, Particle, World};

const G: [f64; 3] = [0.3, -9.81, 0.2];
const X0: [f64; 3] = [0.1, 0.2, 0.3];
const V0: [f64; 3] = [1.0, 2.0, -0.5];

fn free_fall(kind: IntegratorKind, dt: f64) -> World<f64> {
    let mut b = ModelBuilder::new();
    b.add_particle(Particle::at(X0, 0.7).with_velocity(V0));
    let (model, state) = b.finalize::<f64>().unwrap();
    let mut w = World::new(model, state, kind, dt).unwrap();
    w.add_force(Box::new(Gravity::new(G)));
    w
}

/// |x − (x₀ + v₀t + g t²/2)| and |v − (v₀ + g t)| at the world's time.
fn free_fall_errors(w: &mut World<f64>) -> (f64, f64) {
    let t = w.time();
    let x = w.positions()[0].to_array();
    let v = w.velocities()[0].to_array();
    let (mut ex, mut ev) = (0.0_f64, 0.0_f64);
    for c in 0..3 {
        ex = ex.max((x[c] - (X0[c] + V0[c] * t + 0.5 * G[c] * t * t)).abs());
        ev = ev.max((v[c] - (V0[c] + G[c] * t)).abs());
    }
    (ex, ev)
}

#[test]
fn set_dt_keeps_positions_and_whole_step_velocities() {
    for kind in IntegratorKind::ALL {
        for new_dt in [0.0037, 0.025] {
            let mut w = oscillator::<f64>(kind, 2.0, 0.5, 1.3, 0.01);
            w.step_n(37).unwrap();
            let x = w.positions().to_vec();
            let v = w.velocities();
            let t = w.time();
            w.set_dt(new_dt).unwrap();
            assert_eq!(w.dt(), new_dt);
            assert_eq!(w.positions(), &x[..], "{kind}: set_dt moved a particle");
            let v2 = w.velocities();
            let rel = (v2[1] - v[1]).length() / v[1].length();
            assert!(
                rel < 1e-12,
                "{kind} → dt {new_dt}: whole-step velocity changed by {rel}"
            );
            assert!(
                (w.time() - t).abs() < 1e-15,
                "set_dt must not move the clock"
            );
            // The clock then advances by the new dt.
            w.step_n(10).unwrap();
            assert!(
                (w.time() - (t + 10.0 * new_dt)).abs() < 1e-12,
                "{kind}: t = {}",
                w.time()
            );
        }
    }
}

#[test]
fn verlet_free_fall_is_exact_across_changes_of_dt() {
    // Verlet is exact for a constant acceleration; so is the engine's rebuild of p_old, so
    // the run stays on x₀ + v₀t + g t²/2 through any change of dt. physics.md's formula would
    // leave a velocity error g·(dt − dt')/2 (here up to 8e-2 m/s) and a growing position error.
    let mut w = free_fall(IntegratorKind::Verlet, 0.01);
    for (dt, n) in [(0.01, 50), (0.0037, 100), (0.02, 30), (0.001, 200)] {
        if w.dt() != dt {
            w.set_dt(dt).unwrap();
            let (ex, ev) = free_fall_errors(&mut w);
            assert!(
                ex < 1e-10 && ev < 1e-10,
                "just after set_dt({dt}): {ex}, {ev}"
            );
        }
        for _ in 0..n {
            w.step().unwrap();
            let (ex, ev) = free_fall_errors(&mut w);
            assert!(
                ex < 1e-10,
                "dt {dt}, t = {}: position off by {ex}",
                w.time()
            );
            assert!(
                ev < 1e-10,
                "dt {dt}, t = {}: velocity off by {ev}",
                w.time()
            );
        }
    }
    assert!((w.time() - (0.5 + 0.37 + 0.6 + 0.2)).abs() < 1e-12);
}

#[test]
fn second_order_methods_are_exact_in_free_fall_across_changes_of_dt() {
    // Leapfrog and velocity Verlet are exact for constant acceleration too.
    for kind in [
        IntegratorKind::Leapfrog,
        IntegratorKind::VelocityVerlet,
        IntegratorKind::Rk4,
    ] {
        let mut w = free_fall(kind, 0.01);
        w.step_n(50).unwrap();
        w.set_dt(0.0037).unwrap();
        w.step_n(100).unwrap();
        w.set_dt(0.02).unwrap();
        w.step_n(30).unwrap();
        let (ex, ev) = free_fall_errors(&mut w);
        assert!(ex < 1e-10 && ev < 1e-10, "{kind}: {ex}, {ev}");
    }
}

/// Oscillator error at t = 2 after 1 s at dt1 and 1 s at dt2.
fn changed_dt_error(kind: IntegratorKind, dt1: f64, dt2: f64) -> f64 {
    let mut w = oscillator::<f64>(kind, 1.0, 1.0, 1.0, dt1);
    w.step_n((1.0 / dt1).round() as u64).unwrap();
    w.set_dt(dt2).unwrap();
    w.step_n((1.0 / dt2).round() as u64).unwrap();
    assert!((w.time() - 2.0).abs() < 1e-12);
    oscillator_error(&mut w, 1.0, 1.0)
}

#[test]
fn verlet_with_a_change_of_dt_halfway_is_second_order() {
    // Halve both steps: dt1 = h, dt2 = 0.625·h for h = 0.02, 0.01, 0.005. A rebuild that kept
    // the half-step velocity (physics.md's formula) would add a one-time velocity error
    // a·(dt1 − dt2)/2 = O(h) and show order 1 here.
    let errors: Vec<f64> = [0.02, 0.01, 0.005]
        .iter()
        .map(|&h| changed_dt_error(IntegratorKind::Verlet, h, 0.625 * h))
        .collect();
    assert_order("verlet with set_dt", &errors, 2.0, 0.3);
    // The error is that of a second-order method, not larger: comparable to a run at the
    // larger of the two steps throughout.
    let mut w = oscillator::<f64>(IntegratorKind::Verlet, 1.0, 1.0, 1.0, 0.02);
    w.step_n(100).unwrap();
    let fixed = oscillator_error(&mut w, 1.0, 1.0);
    assert!(
        errors[0] < 1.5 * fixed,
        "with set_dt {} vs fixed dt {fixed}",
        errors[0]
    );
}

#[test]
fn leapfrog_with_a_change_of_dt_halfway_is_second_order() {
    // Leapfrog re-staggers its half-step velocity about the whole-step one.
    let errors: Vec<f64> = [0.02, 0.01, 0.005]
        .iter()
        .map(|&h| changed_dt_error(IntegratorKind::Leapfrog, h, 0.625 * h))
        .collect();
    assert_order("leapfrog with set_dt", &errors, 2.0, 0.3);
}

#[test]
fn many_changes_of_dt_keep_verlet_second_order() {
    // 20 blocks of 0.1 s, dt alternating between h and 0.5·h: 19 changes of dt.
    let run = |h: f64| {
        let mut w = oscillator::<f64>(IntegratorKind::Verlet, 1.0, 1.0, 1.0, h);
        for block in 0..20 {
            let dt = if block % 2 == 0 { h } else { 0.5 * h };
            if w.dt() != dt {
                w.set_dt(dt).unwrap();
            }
            w.step_n((0.1 / dt).round() as u64).unwrap();
        }
        (w.time(), oscillator_error(&mut w, 1.0, 1.0))
    };
    let (t1, e1) = run(0.01);
    let (t2, e2) = run(0.005);
    assert!(
        (t1 - 2.0).abs() < 1e-9 && (t2 - 2.0).abs() < 1e-9,
        "{t1} {t2}"
    );
    let p = (e1 / e2).log2();
    assert!((p - 2.0).abs() < 0.3, "observed order {p} ({e1}, {e2})");
}
