//! Convergence orders (physics.md §2: "Halving dt divides the global error by 2^order").
//!
//! The undamped oscillator x'' = −ω²x (a pinned anchor, one bob, a zero-rest-length
//! spring, no gravity) is run to a fixed final time and compared with x(t) = A·cos(ωt),
//! v(t) = −Aω·sin(ωt). The observed order log2(e(dt)/e(dt/2)) over two halvings must be
//! the method's order ± 0.3.

use crate::common::{assert_order, oscillator, oscillator_error, run_to};
use sprung::{IntegratorKind, Real};

/// Errors at `t_end` for dt = dt0, dt0/2, dt0/4 (ω, A and m as given).
fn errors<R: Real>(
    kind: IntegratorKind,
    (omega, amplitude, mass): (f64, f64, f64),
    dt0: f64,
    t_end: f64,
) -> Vec<f64> {
    (0..3)
        .map(|k| {
            let dt = dt0 / f64::from(1u32 << k);
            let mut w = oscillator::<R>(kind, omega, amplitude, mass, dt);
            run_to(&mut w, t_end);
            assert!((w.time() - t_end).abs() < 1e-9, "ran to {}", w.time());
            oscillator_error(&mut w, omega, amplitude)
        })
        .collect()
}

/// The starting dt of each method: in the asymptotic range, and for rk4 large enough that
/// its error (~dt⁴) stays far above rounding.
fn dt0(kind: IntegratorKind) -> f64 {
    match kind {
        IntegratorKind::Euler
        | IntegratorKind::SymplecticEuler
        | IntegratorKind::ImplicitEuler
        | IntegratorKind::Xpbd => 0.01,
        IntegratorKind::Leapfrog
        | IntegratorKind::VelocityVerlet
        | IntegratorKind::Verlet
        | IntegratorKind::Boris
        | IntegratorKind::ReversibleLeapfrog => 0.02,
        IntegratorKind::Rk4 => 0.1,
    }
}

fn expected_order(kind: IntegratorKind) -> f64 {
    match kind {
        IntegratorKind::Euler
        | IntegratorKind::SymplecticEuler
        | IntegratorKind::ImplicitEuler
        | IntegratorKind::Xpbd => 1.0,
        IntegratorKind::Leapfrog
        | IntegratorKind::VelocityVerlet
        | IntegratorKind::Verlet
        | IntegratorKind::Boris
        | IntegratorKind::ReversibleLeapfrog => 2.0,
        IntegratorKind::Rk4 => 4.0,
    }
}

fn check(kind: IntegratorKind, params: (f64, f64, f64), t_end: f64) {
    let e = errors::<f64>(kind, params, dt0(kind), t_end);
    // The errors must be real discretisation errors, far above rounding.
    assert!(e[2] > 1e-11, "{kind}: error {e:?} too close to rounding");
    assert_order(kind.name(), &e, expected_order(kind), 0.3);
}

#[test]
fn euler_is_first_order() {
    check(IntegratorKind::Euler, (1.0, 1.0, 1.0), 2.0);
}

#[test]
fn symplectic_euler_is_first_order() {
    check(IntegratorKind::SymplecticEuler, (1.0, 1.0, 1.0), 2.0);
}

#[test]
fn leapfrog_is_second_order() {
    check(IntegratorKind::Leapfrog, (1.0, 1.0, 1.0), 2.0);
}

#[test]
fn velocity_verlet_is_second_order() {
    check(IntegratorKind::VelocityVerlet, (1.0, 1.0, 1.0), 2.0);
}

#[test]
fn verlet_is_second_order() {
    // physics.md §2: started from p_old = p_0 − v_0·dt + a_0·dt²/2, and reporting
    // (p_now − p_old)/dt + a_now·dt/2, Verlet is second order in position and velocity.
    check(IntegratorKind::Verlet, (1.0, 1.0, 1.0), 2.0);
}

#[test]
fn boris_is_second_order_without_a_magnetic_field() {
    // With no magnetic force the Boris pusher is drift–kick–drift leapfrog.
    check(IntegratorKind::Boris, (1.0, 1.0, 1.0), 2.0);
}

#[test]
fn rk4_is_fourth_order() {
    check(IntegratorKind::Rk4, (1.0, 1.0, 1.0), 2.0);
}

#[test]
fn orders_hold_for_other_frequency_mass_and_amplitude() {
    // ω = 3 rad/s, A = 0.4 m, m = 2.5 kg (k = m·ω²): the dt are scaled by 1/ω so that ω·dt is
    // the same as above; the final time covers about one period.
    for kind in IntegratorKind::ALL {
        let omega = 3.0;
        let e = errors::<f64>(kind, (omega, 0.4, 2.5), dt0(kind) / omega, 6.0 / omega);
        assert_order(kind.name(), &e, expected_order(kind), 0.3);
    }
}

#[test]
fn second_order_methods_beat_first_order_ones_at_equal_dt() {
    // At ω·dt = 0.01 the first-order error is ~ω·dt/2 and the second-order one ~(ω·dt)²·t/24:
    // a factor of a hundred or more apart. (Not at a whole period: there symplectic Euler's
    // first-order error, which oscillates with the phase, happens to vanish.)
    let dt = 0.01;
    let t_end = 2.0;
    let err = |kind| {
        let mut w = oscillator::<f64>(kind, 1.0, 1.0, 1.0, dt);
        w.step_n((t_end / dt).round() as u64).unwrap();
        oscillator_error(&mut w, 1.0, 1.0)
    };
    let e1 = err(IntegratorKind::SymplecticEuler);
    let e2 = err(IntegratorKind::Leapfrog);
    let e4 = err(IntegratorKind::Rk4);
    assert!(e1 > 100.0 * e2, "symplectic_euler {e1} vs leapfrog {e2}");
    assert!(e2 > 1e4 * e4, "leapfrog {e2} vs rk4 {e4}");
}

#[test]
fn f32_leapfrog_is_second_order() {
    // In f32 the rounding floor is ~1e-7 per step; at moderate dt (ω·dt = 0.2 … 0.05) the
    // second-order error (~1e-3 … 1e-4) is far above it.
    let e = errors::<f32>(IntegratorKind::Leapfrog, (1.0, 1.0, 1.0), 0.2, 2.0);
    assert!(e[2] > 1e-5, "f32 errors {e:?} too close to rounding");
    assert_order("leapfrog f32", &e, 2.0, 0.3);
}

#[test]
fn f32_and_f64_leapfrog_agree_to_f32_precision() {
    let mut w32 = oscillator::<f32>(IntegratorKind::Leapfrog, 1.0, 1.0, 1.0, 0.05);
    let mut w64 = oscillator::<f64>(IntegratorKind::Leapfrog, 1.0, 1.0, 1.0, 0.05);
    run_to(&mut w32, 2.0);
    run_to(&mut w64, 2.0);
    let x32 = f64::from(w32.positions()[1].x);
    let x64 = w64.positions()[1].x;
    assert!((x32 - x64).abs() < 1e-5, "f32 {x32} vs f64 {x64}");
}
