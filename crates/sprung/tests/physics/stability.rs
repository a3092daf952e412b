//! Stability limits (physics.md §2: "Symplectic Euler, leapfrog and both Verlets keep the
//! energy error bounded … for ω·dt < 2; beyond that they blow up"; §6: "an explicit step is
//! stable only for ω·dt < 2").
//!
//! On x'' = −ω²x all four symplectic methods produce positions with
//! x_{n+1} − (2 − h²)·x_n + x_{n−1} = 0 (h = ω·dt), whose roots are on the unit circle for
//! h < 2 and real, with the larger |λ| = ((h² − 2) + sqrt((h² − 2)² − 4))/2, for h > 2.

use crate::common::unit_oscillator;
use sprung::{Error, IntegratorKind, World};

const SYMPLECTIC: [IntegratorKind; 4] = [
    IntegratorKind::SymplecticEuler,
    IntegratorKind::Leapfrog,
    IntegratorKind::VelocityVerlet,
    IntegratorKind::Verlet,
];

fn bob_x(w: &World<f64>) -> f64 {
    w.positions()[1].x
}

/// Max |x| over `n` steps.
fn max_abs_x(w: &mut World<f64>, n: usize) -> f64 {
    let mut m: f64 = 0.0;
    for _ in 0..n {
        w.step().expect("stable");
        m = m.max(bob_x(w).abs());
    }
    m
}

#[test]
fn symplectic_euler_is_bounded_at_omega_dt_1_9_on_its_invariant_ellipse() {
    // Symplectic Euler conserves Q = v² + ω²x² − ω²·dt·x·v exactly (ω = 1 here), so from
    // x₀ = A, v₀ = 0 the orbit stays on an ellipse with max |x| = A / sqrt(1 − h²/4), and the
    // rotation per step (arccos(1 − h²/2), not a rational multiple of 2π) fills it.
    let h = 1.9;
    let mut w = unit_oscillator::<f64>(IntegratorKind::SymplecticEuler, h);
    let bound = 1.0 / (1.0 - h * h / 4.0).sqrt();
    let first = max_abs_x(&mut w, 10_000);
    let _ = max_abs_x(&mut w, 80_000);
    let last = max_abs_x(&mut w, 10_000);
    for m in [first, last] {
        assert!(
            m <= bound * (1.0 + 1e-9),
            "max |x| {m} above the ellipse bound {bound}"
        );
        assert!(
            m >= 0.999 * bound,
            "max |x| {m} well inside the ellipse bound {bound}"
        );
    }
    // And Q itself is conserved to rounding.
    let x = bob_x(&w);
    let v = w.velocities()[1].x;
    let q = v * v + x * x - h * x * v;
    assert!((q - 1.0).abs() < 1e-10, "Q = {q}");
}

#[test]
fn symplectic_euler_blows_up_at_omega_dt_2_1() {
    let h: f64 = 2.1;
    let lambda = -((h * h - 2.0) + ((h * h - 2.0).powi(2) - 4.0).sqrt()) / 2.0; // ≈ −1.877
    let mut w = unit_oscillator::<f64>(IntegratorKind::SymplecticEuler, h);
    // Followed to its overflow: the runaway check, which stops it earlier, is off.
    w.set_runaway_check(None).unwrap();
    w.step_n(100).expect("still finite after 100 steps");
    let x = bob_x(&w);
    assert!(x.abs() > 1e20, "amplitude after 100 steps only {x}");
    // Growth per step is the dominant root (the other one, ≈ −0.53, has died out).
    w.step().unwrap();
    let ratio = bob_x(&w) / x;
    assert!(
        (ratio - lambda).abs() < 1e-9,
        "x_(n+1)/x_n = {ratio}, expected λ = {lambda}"
    );
    // Eventually the numbers overflow and World::step reports it as Error::Unstable; not
    // before the amplitude has passed 1e150 (|λ|^n, n >= 548).
    let min_step = (150.0 / lambda.abs().log10()).floor() as u64;
    let err = loop {
        match w.step() {
            Ok(()) => assert!(w.steps() < 5_000, "no overflow after 5000 steps of growth"),
            Err(e) => break e,
        }
    };
    match err {
        Error::Unstable { step, .. } => {
            assert!(
                step >= min_step,
                "unstable at step {step}, before |x| could reach 1e150"
            );
            assert_eq!(step, w.steps());
        }
        e => panic!("expected Error::Unstable, got {e}"),
    }
}

#[test]
fn all_symplectic_methods_bounded_below_and_growing_above_omega_dt_2() {
    for kind in SYMPLECTIC {
        let mut w = unit_oscillator::<f64>(kind, 1.9);
        let m = max_abs_x(&mut w, 20_000);
        assert!(
            (0.99..10.0).contains(&m),
            "{kind} at ω·dt = 1.9: max |x| = {m}"
        );

        let h: f64 = 2.1;
        let lambda = -((h * h - 2.0) + ((h * h - 2.0).powi(2) - 4.0).sqrt()) / 2.0;
        let mut w = unit_oscillator::<f64>(kind, h);
        w.set_runaway_check(None).unwrap();
        w.step_n(100).unwrap();
        let x = bob_x(&w);
        w.step().unwrap();
        let ratio = bob_x(&w) / x;
        assert!(
            x.abs() > 1e20,
            "{kind} at ω·dt = 2.1: |x| = {x} after 100 steps"
        );
        assert!(
            (ratio - lambda).abs() < 1e-9,
            "{kind}: growth {ratio} vs λ = {lambda}"
        );
    }
}

#[test]
fn rk4_stability_limit_is_beyond_two() {
    // RK4's amplification is |R(ih)|² = 1 − h⁶/72 + h⁸/576 per step for the energy (its map
    // is a scaled rotation of (ωx, v)): < 1 at h = 2.1 (stable, it decays), > 1 at h = 3
    // (beyond its limit 2·sqrt(2)).
    for (h, n) in [(2.1_f64, 20), (3.0, 20)] {
        let mut w = unit_oscillator::<f64>(IntegratorKind::Rk4, h);
        let e0 = w.energy().total;
        w.step_n(n).unwrap();
        let g = 1.0 - h.powi(6) / 72.0 + h.powi(8) / 576.0;
        let expected = g.powi(n as i32);
        let got = w.energy().total / e0;
        assert!(
            (got / expected - 1.0).abs() < 1e-9,
            "h = {h}: {got} vs {expected}"
        );
        if h < 2.5 {
            assert!(
                got < 1e-5,
                "rk4 must be damped at h = {h}, energy ratio {got}"
            );
        } else {
            assert!(got > 1e6, "rk4 must grow at h = {h}, energy ratio {got}");
        }
    }
}

#[test]
fn forward_euler_grows_even_at_tiny_dt() {
    // physics.md §2: "Forward Euler gains energy on an undamped oscillator at every dt."
    for dt in [1e-1, 1e-2, 1e-3] {
        let mut w = unit_oscillator::<f64>(IntegratorKind::Euler, dt);
        // The closed form past ×1e3 (dt = 0.1): the runaway check, which stops it, is off.
        w.set_runaway_check(None).unwrap();
        let e0 = w.energy().total;
        w.step_n(1_000).unwrap();
        let ratio = w.energy().total / e0;
        let expected = (1.0 + dt * dt).powi(1_000);
        assert!(ratio > 1.0, "dt = {dt}: energy ratio {ratio}");
        assert!(
            (ratio / expected - 1.0).abs() < 1e-9,
            "dt = {dt}: {ratio} vs {expected}"
        );
    }
}
